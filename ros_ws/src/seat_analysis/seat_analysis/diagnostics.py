"""The analyzer's /diagnostics KeyValues of a result: transmissibility, every metric of the
metric registry, the report table and the aligner counters (no ROS).
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from . import metrics
from .ingest import flat_counters
from .result import AnalysisResult


def fmt(value) -> str:
    """A diagnostics value: NaN/None as n/a, floats to 6 significant digits."""
    if value is None:
        return "n/a"
    if isinstance(value, bool | np.bool_):
        return str(bool(value)).lower()
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return f"{float(value):.6g}" if math.isfinite(value) else "n/a"
    return str(value)


def result_values(res: AnalysisResult, counters: dict) -> dict:
    """Key -> value (unformatted) of a result and the aligner's current counters."""
    values = {
        "resonance_frequency_hz": res.resonance_frequency_hz,
        "peak_transmissibility": res.peak_transmissibility,
        "damping_ratio": res.damping_ratio,
        "coherence_at_peak": res.coherence_at_peak,
        "low_coherence_bins": res.low_coherence_bins,
        "peak_at_band_edge": res.peak_at_band_edge or "none",
        **metrics.diagnostic_values(res),
        "method": res.method or "n/a",
        "excitation": res.excitation or "n/a",
        "segments": res.segments,
        "duration_s": res.duration_s,
        "sample_rate_hz": res.sample_rate_hz,
        "bins": 0 if res.spectrum is None else len(res.spectrum_arrays()["frequency_hz"]),
    }
    for row in res.report:
        f = f"{row['frequency_hz']:g}"
        values[f"tr_at_{f}_hz"] = row["transmissibility"]
        values[f"phase_at_{f}_hz_rad"] = row["phase_rad"]
        values[f"coherence_at_{f}_hz"] = row["coherence"]
        values[f"low_coherence_at_{f}_hz"] = row["low_coherence"]
    for key, x in flat_counters(counters).items():
        # the aligner's continuous pieces, not to be confused with Welch `segments`
        values["aligned_segments" if key == "segments" else key] = x
    return values


EXPOSURE_KEYS = (
    "a8",
    "a8_axis",
    "vdv_day",
    "vdv_measured",
    "measured_exposure_s",
    "daily_exposure_h",
    "time_to_action_h",
    "time_to_limit_h",
)


def exposure_status(res: AnalysisResult) -> tuple[str, str, dict]:
    """(OK/WARN/ERROR, message, values) of the daily exposure: WARN at an action value,
    ERROR at a limit value (Directive 2002/44/EC).
    """
    values = {k: getattr(res, k) for k in EXPOSURE_KEYS}
    level = res.exposure_status  # NaN before any result, None without a weighted axis
    if level not in ("OK", "WARN", "ERROR"):
        return "OK", "waiting for weighted seat data", values
    text = (
        f"A(8) {res.a8:.3f} m/s^2 ({res.a8_axis}), daily VDV {res.vdv_day:.2f} m/s^1.75 "
        f"for {res.daily_exposure_h:g} h"
    )
    if level == "OK":
        return (
            level,
            f"{text}: below the action values ({res.time_to_action_h:.3g} h reach one)",
            values,
        )
    what = "limit" if level == "ERROR" else "action"
    a8_value, vdv_value = getattr(res, f"a8_{what}_mps2"), getattr(res, f"vdv_{what}_mps175")
    return (
        level,
        f"{text}: at or above the exposure {what} value ({a8_value:g} / {vdv_value:g})",
        values,
    )


def condition_status(condition: dict | None, wait: str, period_s: float) -> tuple[str, str, dict]:
    """(OK/WARN, message, values) of the last condition assessment (None: none yet, `wait`
    saying why when the record cannot be assessed; one every `period_s`).
    """
    if condition is None:
        why = f": {wait}" if wait else ""
        return "OK", f"waiting for the first assessment (every {period_s:g} s){why}", {}
    c = condition
    values = {
        "baseline": c["baseline"]["source"],
        "identification": c["identification"],
        **{k: c.get(k) for k in ("resonance_shift_pct", "damping_change_pct", "peak_change_pct")},
        **{f"{k}_estimate": v for k, v in c["estimate"].items()},
        **{f"{k}_change_pct": v for k, v in c["change_pct"].items()},
    }
    message = "; ".join(c["findings"]) or "as the baseline"
    return c["status"], message, values
