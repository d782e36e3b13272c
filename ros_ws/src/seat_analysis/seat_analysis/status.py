"""The status of a result: OK, WARN or ERROR with a one-line reason (the analyzer's
diagnostics add STALE), and the warnings behind a WARN.
"""

from __future__ import annotations

import math

from .result import AnalysisResult

MIN_FLOOR_AW = 1e-6  # m/s^2: a weighted floor r.m.s. below this is "no excitation"


def warnings(res: AnalysisResult, settings: dict) -> list[str]:
    """What makes a result with a resonance doubtful, one line each."""
    out = []
    if res.excitation == "narrowband":
        out.append(
            "narrowband input (a sine dwell?): the transmissibility is only "
            "valid near the excited frequency"
        )
    threshold = settings["coherence_threshold"]
    if not res.coherence_at_peak >= threshold:
        out.append(f"coherence at the peak {res.coherence_at_peak:.2f} < {threshold:g}")
    if res.peak_at_band_edge:
        lo, hi = res.search_band_hz
        out.append(
            f"the peak is at the {res.peak_at_band_edge} edge of the search "
            f"band {lo:g}-{hi:g} Hz ({res.resonance_frequency_hz:.3f} Hz): the "
            "resonance may lie outside it or be poorly excited there"
        )
    limit = settings["peak_tr_limit"]
    if limit > 0 and res.peak_transmissibility > limit:
        out.append(
            f"peak transmissibility {res.peak_transmissibility:.3f} exceeds the limit {limit:g}"
        )
    return out


def status(
    res: AnalysisResult, settings: dict, received: dict, fs: float | None, progress: tuple
) -> tuple[str, str]:
    """(level, message) of a result; `received` per stream, `fs` the aligned rate (None
    before it is known), `progress` (samples, nperseg) of the first spectral segment.
    """
    if received["floor"] == 0 or received["seat"] == 0:
        missing = [k for k in ("floor", "seat") if received[k] == 0]
        return "ERROR", f"no samples on the {' and '.join(missing)} stream"
    if fs is None:
        return "OK", "waiting for enough samples to detect the rate and align"
    if res.floor.aw == 0 or (res.samples > 10 * fs and not res.floor.aw > MIN_FLOOR_AW):
        return "ERROR", "floor acceleration is zero: no excitation to analyse"
    if res.spectrum is None:
        return "OK", (f"averaging: {progress[0]} of {progress[1]} samples for the first segment")
    if not math.isfinite(res.peak_transmissibility):
        return "ERROR", "no resonance found in the search band"
    found = warnings(res, settings)
    if found:
        return "WARN", "; ".join(found)
    return "OK", (
        f"TR {res.peak_transmissibility:.3f} at {res.resonance_frequency_hz:.3f} "
        f"Hz, SEAT {res.seat_value:.3f}"
    )
