"""The single-mass base-excitation transmissibility: its exact peak, and the equivalent
damping ratio of a measured |H1| fitted to it (docs/analysis.md, Damping).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy import optimize

from seat_common.validation import one_of as _choice
from seat_common.validation import positive_number as _positive
from seat_common.validation import real_number as _real

from .resonance import f_mag, resonance
from .spectrum import Spectrum, check_band


class SdofFit(NamedTuple):
    """Least-squares fit of the single-mass base-excitation transmissibility."""

    natural_frequency_hz: float
    damping_ratio: float
    rms_relative_error: float
    n_bins: int


def sdof_transmissibility(frequency_hz, natural_frequency_hz: float, zeta: float):
    """|(1 + 2j zeta r) / (1 - r^2 + 2j zeta r)|, r = f / f_n: base-excited single mass."""
    r = np.asarray(frequency_hz, dtype=float) / natural_frequency_hz
    return np.abs((1.0 + 2j * zeta * r) / (1.0 - r * r + 2j * zeta * r))


def sdof_peak(zeta: float) -> tuple[float, float]:
    """Exact (r_peak = f_peak / f_n, peak) of the base-excitation transmissibility:
    r^2 = (sqrt(1 + 8 zeta^2) - 1) / (4 zeta^2); the peak is about sqrt(1 + 4 zeta^2)/(2 zeta)
    for light damping.
    """
    z = _positive("zeta", zeta)
    r = math.sqrt((math.sqrt(1.0 + 8.0 * z * z) - 1.0) / (4.0 * z * z))
    return r, float(sdof_transmissibility(r, 1.0, z))


def zeta_from_peak(peak: float) -> float:
    """Damping ratio whose exact single-mass peak transmissibility is ``peak`` (> 1)."""
    p = _real("peak", peak)
    if p <= 1.0:
        return math.nan
    return float(optimize.brentq(lambda z: sdof_peak(z)[1] - p, 1e-6, 50.0, xtol=1e-12))


def fit_sdof(
    spectrum_or_f_mag, band=(0.5, 20.0), fit_range=(0.5, 1.6), min_coherence: float = 0.8
) -> SdofFit:
    """Least-squares fit of f_n [Hz] and zeta of the exact SDOF base-excitation
    transmissibility to |H1| over ``fit_range`` x f_peak (relative residuals, coherence
    weights, bins below ``min_coherence`` left out). Right for heavy damping, unlike the
    half-power method. NaN fields when there is no usable peak.
    """
    f, mag, w = f_mag(spectrum_or_f_mag)
    r0, r1 = check_band(fit_range)
    mc = _real("min_coherence", min_coherence)
    if r0 <= 0.0:
        raise ValueError(f"fit_range must be positive multiples of f_peak, got {fit_range!r}")
    fr, pk = resonance(spectrum_or_f_mag, band=band)
    nan = SdofFit(math.nan, math.nan, math.nan, 0)
    if not (math.isfinite(fr) and math.isfinite(pk)) or pk <= 1.0:
        return nan
    lo, hi = check_band(band)
    keep = (f >= max(lo, r0 * fr)) & (f <= min(hi, r1 * fr)) & np.isfinite(mag) & (mag > 0)
    if isinstance(spectrum_or_f_mag, Spectrum):
        keep &= np.nan_to_num(spectrum_or_f_mag.coherence, nan=0.0) >= mc
    if np.count_nonzero(keep) < 4:
        return nan
    f, mag, w = f[keep], mag[keep], w[keep]
    if not np.any(w > 0):
        w = np.ones_like(w)
    z0 = zeta_from_peak(pk)
    fn0 = fr / sdof_peak(z0)[0]

    def resid(p):
        return w * (sdof_transmissibility(f, p[0], p[1]) - mag) / mag

    sol = optimize.least_squares(
        resid, [fn0, z0], bounds=([0.2 * fn0, 1e-4], [5 * fn0, 20.0]), x_scale=[fn0, max(z0, 0.05)]
    )
    rel = (sdof_transmissibility(f, *sol.x) - mag) / mag
    return SdofFit(float(sol.x[0]), float(sol.x[1]), float(np.sqrt(np.mean(rel**2))), int(f.size))


def damping_ratio(
    spectrum_or_f_mag,
    band=(0.5, 20.0),
    method: str = "fit",
    fit_range=(0.5, 1.6),
    min_coherence: float = 0.8,
) -> float:
    """Damping ratio of the dominant mode, as an equivalent single-mass base-excited system.

    method "fit" (default): :func:`fit_sdof` (f_n and zeta from the shape around the peak);
    "peak": invert the exact SDOF peak transmissibility (:func:`zeta_from_peak`) at the
    sub-bin peak of :func:`resonance`. Both are exact for a single mass at any damping
    (the half-power method overestimates heavy damping). For the
    two-mass seat the value is an equivalent zeta. NaN if there is no peak above 1.
    """
    m = _choice("method", method, ("fit", "peak"))
    if m == "peak":
        peak = resonance(spectrum_or_f_mag, band=band)[1]
        return zeta_from_peak(peak) if math.isfinite(peak) else math.nan
    return fit_sdof(
        spectrum_or_f_mag, band=band, fit_range=fit_range, min_coherence=min_coherence
    ).damping_ratio
