"""Streaming transmissibility estimation (H1, H2, coherence), resonance and damping (no ROS).

The one estimator behind the live analyzer and analyze_bag, in modules of one purpose:
spectrum (the result type), welch and whole_record (the two running estimates),
sweep_detect, estimator (TransmissibilityEstimator), resonance and sdof (peak and damping).
The methods are described in docs/analysis.md.
"""

from __future__ import annotations

from .estimator import (
    AVERAGING_MODES,
    EXCITATION_HINTS,
    METHODS,
    TransmissibilityEstimator,
    estimate_transmissibility,
)
from .resonance import TransmissibilityPoints, resonance, transmissibility_at
from .sdof import SdofFit, damping_ratio, fit_sdof, sdof_peak, sdof_transmissibility, zeta_from_peak
from .spectrum import Spectrum
from .sweep_detect import classify_frequency_track

__all__ = [
    "AVERAGING_MODES",
    "EXCITATION_HINTS",
    "METHODS",
    "SdofFit",
    "Spectrum",
    "TransmissibilityEstimator",
    "TransmissibilityPoints",
    "classify_frequency_track",
    "damping_ratio",
    "estimate_transmissibility",
    "fit_sdof",
    "resonance",
    "sdof_peak",
    "sdof_transmissibility",
    "transmissibility_at",
    "zeta_from_peak",
]
