"""The transmissibility part of a result: the search band (within what a sweep has covered),
resonance, peak, damping, low-coherence count and the report table (docs/analysis.md).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math

import numpy as np

from . import spectral
from .result import AnalysisResult
from .settings import parse_frequencies

UNEXCITED_DB = 80.0  # bins whose input PSD is this far below the band's maximum ...
UNEXCITED_COHERENCE = 1e-3  # ... get this coherence for the peak search (excluded)
SWEEP_FRONT_DB = 30.0  # a sweep has covered the bins whose input PSD is within this of the max


def search_band(spec: spectral.Spectrum, settings: dict, swept) -> tuple[float, float]:
    """The search band, within the frequencies a sweep has covered so far (+-3 bins):
    while a sweep is on its way, the bins it has not reached hold only leakage.
    """
    lo, hi = settings["band_low_hz"], settings["band_high_hz"]
    f_min, f_max = swept
    if spec.excitation != "sweep" or not f_min <= f_max:
        return lo, hi
    margin = 3.0 * float(spec.frequency_hz[1] - spec.frequency_hz[0])
    # `swept` comes from excitation/frequency, whose messages arrive as they are sent, while
    # the acceleration samples may still queue for seconds (a busy analyzer): bound the top
    # by what the record itself holds, the highest bin the input excites within
    # SWEEP_FRONT_DB of the band's maximum (the PSD falls 30-50 dB beyond the front).
    f = spec.frequency_hz
    sel = (f >= lo) & (f <= min(hi, f_max + margin)) & np.isfinite(spec.gxx)
    if np.any(sel):
        strong = sel & (spec.gxx >= np.nanmax(spec.gxx[sel]) * 10 ** (-SWEEP_FRONT_DB / 10))
        f_max = min(f_max, float(f[strong][-1]))
    band = (max(lo, f_min - margin), min(hi, f_max + margin))
    return band if band[1] - band[0] > 2 * margin else (lo, hi)


def without_unexcited_bins(spec: spectral.Spectrum, band) -> spectral.Spectrum:
    """The spectrum with bins the input barely excites marked incoherent: their H is a
    ratio of leakage and noise (e.g. everywhere but the tone of a sine dwell).
    """
    sel = (spec.frequency_hz >= band[0]) & (spec.frequency_hz <= band[1])
    if not np.any(sel):
        return spec
    weak = spec.gxx < np.nanmax(spec.gxx[sel]) * 10 ** (-UNEXCITED_DB / 10)
    if not np.any(weak & sel):
        return spec
    return dataclasses.replace(spec, coherence=np.where(weak, 0.0, spec.coherence))


def band_edge(spec: spectral.Spectrum, band, f_peak: float) -> str:
    """Either "low"/"high" when f_peak is the first/last bin the peak search used, else ""."""
    f = spec.frequency_hz
    usable = (
        (f >= band[0])
        & (f <= band[1])
        & np.isfinite(spec.magnitude)
        & (spec.magnitude > 0)
        & (np.nan_to_num(spec.coherence, nan=0.0) >= UNEXCITED_COHERENCE)
    )
    if not np.any(usable) or not math.isfinite(f_peak):
        return ""
    first, last = f[usable][0], f[usable][-1]
    if f_peak <= first + 1e-9 * first:
        return "low"
    if f_peak >= last - 1e-9 * last:
        return "high"
    return ""


def _peak(res: AnalysisResult, spec: spectral.Spectrum, peak_spec, band) -> None:
    try:
        res.resonance_frequency_hz, res.peak_transmissibility = spectral.resonance(
            peak_spec, band, min_coherence=UNEXCITED_COHERENCE
        )
        res.coherence_at_peak = float(
            np.interp(res.resonance_frequency_hz, spec.frequency_hz, spec.coherence)
        )
        res.peak_at_band_edge = band_edge(peak_spec, band, res.resonance_frequency_hz)
    except ValueError:
        pass
    with contextlib.suppress(ValueError):
        res.damping_ratio = spectral.damping_ratio(peak_spec, band)


def report_rows(spec: spectral.Spectrum, settings: dict) -> list[dict]:
    """|H1|, phase and coherence at the report frequencies, low coherence flagged."""
    pts = spectral.transmissibility_at(spec, parse_frequencies(settings["report_frequencies_hz"]))
    threshold = settings["coherence_threshold"]
    return [
        {
            "frequency_hz": float(f),
            "transmissibility": float(m),
            "phase_rad": float(p),
            "coherence": float(g),
            "low_coherence": bool(not g >= threshold),
        }
        for f, m, p, g in zip(pts.frequency_hz, pts.magnitude, pts.phase_rad, pts.coherence)
    ]


FIELDS = (  # what `fill` writes
    "spectrum",
    "method",
    "excitation",
    "segments",
    "search_band_hz",
    "low_coherence_bins",
    "resonance_frequency_hz",
    "peak_transmissibility",
    "coherence_at_peak",
    "peak_at_band_edge",
    "damping_ratio",
    "report",
)


def fields(spec: spectral.Spectrum, settings: dict, swept) -> dict:
    """`fill`'s fields of a result, name -> value."""
    res = AnalysisResult()
    fill(res, spec, settings, swept)
    return {name: getattr(res, name) for name in FIELDS}


def fill(res: AnalysisResult, spec: spectral.Spectrum, settings: dict, swept) -> None:
    """The transmissibility fields of `res` from a spectrum estimate."""
    res.spectrum = spec
    res.method = spec.method
    res.excitation = spec.excitation
    res.segments = int(spec.n_segments)
    band = res.search_band_hz = search_band(spec, settings, swept)
    in_band = (spec.frequency_hz >= band[0]) & (spec.frequency_hz <= band[1])
    low = spec.low_coherence_mask(settings["coherence_threshold"])[in_band]
    res.low_coherence_bins = int(np.count_nonzero(low))
    _peak(res, spec, without_unexcited_bins(spec, band), band)
    res.report = report_rows(spec, settings)
