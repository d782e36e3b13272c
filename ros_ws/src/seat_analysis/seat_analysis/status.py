"""The status of a result: OK, WARN or ERROR with a one-line reason (the analyzer's
diagnostics add STALE), and the warnings behind a WARN.
"""

from __future__ import annotations

import math

from .result import AnalysisResult

MIN_FLOOR_AW = 1e-6  # m/s^2: a weighted floor r.m.s. below this is "no excitation"
MIN_DETECT_RECEIVED = 100  # received samples per stream before a failed detection is an ERROR
_REJECTIONS = (  # counter -> reason
    ("rejected_nan", "NaN or out of range"),
    ("rejected_out_of_order", "out of order"),
    ("rejected_duplicate", "duplicate stamps"),
    ("rejected_future", "stamped in the future"),
    ("rejected_late", "too late"),
)
_STREAMS = ("floor", "seat")


def _count(counters: dict, key: str, stream: str) -> int:
    value = counters.get(key, {})
    return int(value.get(stream, 0)) if isinstance(value, dict) else 0


def rejections(counters: dict, stream: str) -> tuple[int, str]:
    """(samples of `stream` rejected, "N reason, ..." of the non-zero reasons)."""
    parts = [(_count(counters, k, stream), why) for k, why in _REJECTIONS]
    parts = [(n, why) for n, why in parts if n]
    return sum(n for n, _ in parts), ", ".join(f"{n} {why}" for n, why in parts)


def input_warnings(counters: dict) -> list[str]:
    """What makes the input doubtful, one line each: rejected samples, samples missing in
    the stamps (lost in transport or at the source), backward stamp jumps, stamps that
    interleave like several publishers on one topic.
    """
    out = []
    for s in _STREAMS:
        received = _count(counters, "received", s)
        n, why = rejections(counters, s)
        if n:
            out.append(f"{n} of {received} {s} samples rejected ({why})")
        interleaved = counters.get("interleaved_stamps", {})
        if isinstance(interleaved, dict) and interleaved.get(s):
            alternating = _count(counters, "alternating_intervals", s)
            out.append(
                f"the {s} stamps interleave like two publishers on one topic ({alternating} "
                "alternating intervals): samples of different sources are mixed"
            )
            continue  # its rate, and so its missing samples, mean nothing
        missing = _count(counters, "missing_samples", s)
        if missing:
            gaps = _count(counters, "stream_gaps", s)
            out.append(
                f"{missing} {s} samples missing in the stamps (lost in transport or at "
                f"the source; {gaps} gap{'s' if gaps != 1 else ''} ended a segment)"
            )
        jumps = _count(counters, "stamp_jumps", s)
        if jumps:
            out.append(
                f"{jumps} backward stamp jump{'s' if jumps != 1 else ''} on the {s} stream "
                "(clock reset?): the segment was broken there"
            )
    return out


def detection_error(counters: dict) -> str:
    """Why the rate cannot be detected when most received samples are rejected; ''."""
    for s in _STREAMS:
        received = _count(counters, "received", s)
        n, why = rejections(counters, s)
        if received >= MIN_DETECT_RECEIVED and n >= 0.5 * received:
            return f"{n} of {received} {s} samples rejected ({why}): the rate cannot be detected"
    return ""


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


def assess(
    res: AnalysisResult,
    settings: dict,
    counters: dict,
    fs: float | None,
    progress: tuple,
    extra: tuple[str, ...] = (),
) -> tuple[str, str, list[str]]:
    """(level, message, warnings) of a result: level OK, WARN or ERROR; `counters` the
    aligner's, `fs` the aligned rate (None before it is known), `progress` (samples,
    nperseg) of the first spectral segment, `extra` warnings of the caller (publishers).
    """
    received = counters["received"]
    if received["floor"] == 0 or received["seat"] == 0:
        missing = [k for k in _STREAMS if received[k] == 0]
        return "ERROR", f"no samples on the {' and '.join(missing)} stream", []
    found = [*extra, *input_warnings(counters)]
    if fs is None:
        why = detection_error(counters)
        if why:
            return "ERROR", why, found
        return _level("OK", "waiting for enough samples to detect the rate and align", found)
    if res.floor.aw == 0 or (res.samples > 10 * fs and not res.floor.aw > MIN_FLOOR_AW):
        return "ERROR", "floor acceleration is zero: no excitation to analyse", found
    if res.spectrum is None:
        progress_text = f"averaging: {progress[0]} of {progress[1]} samples for the first segment"
        return _level("OK", progress_text, found)
    if not math.isfinite(res.peak_transmissibility):
        return "ERROR", "no resonance found in the search band", found
    found = [*warnings(res, settings), *found]
    return _level(
        "OK",
        f"TR {res.peak_transmissibility:.3f} at {res.resonance_frequency_hz:.3f} "
        f"Hz, SEAT {res.seat_value:.3f}",
        found,
    )


def _level(level: str, message: str, found: list[str]) -> tuple[str, str, list[str]]:
    """WARN with the warnings as its message when there are any."""
    if found:
        return "WARN", "; ".join(found), found
    return level, message, found


def status(
    res: AnalysisResult, settings: dict, counters: dict, fs: float | None, progress: tuple
) -> tuple[str, str]:
    """(level, message) of :func:`assess`."""
    level, message, _ = assess(res, settings, counters, fs, progress)
    return level, message
