"""The analysis settings (the analyzer node's parameters, analyze_bag's -p): name, default,
unit, range, description (settings.yaml); the metrics' own settings are added from the
metric registry.
"""

from __future__ import annotations

import numpy as np

from seat_common.settings import SettingSpec, defaults, load_specs, merge_settings

from . import metrics, weighting
from .condition.settings import CONDITION_SETTINGS

_BASE = load_specs(
    "seat_analysis", "settings.yaml", {"weighting": {"choices": tuple(weighting.WEIGHTINGS)}}
)

# settings whose change restarts the averaging (a new estimator / new aligner)
RESTART_ESTIMATOR = {
    "resolution_hz",
    "window",
    "overlap",
    "averaging",
    "forgetting_time_s",
    "method",
}
RESTART_ALL = {
    "rate_hz",
    "dc_cutoff_hz",
    "max_interp_gap_s",
    "latency_s",
    "weighting",
    "exposure_axes",
}


def analysis_settings() -> dict[str, SettingSpec]:
    """name -> SettingSpec of every analysis setting: the pipeline's, the condition's and the
    metrics' own.
    """
    base = {**_BASE, **CONDITION_SETTINGS}
    extra = metrics.settings()
    clash = sorted(set(extra) & set(base))
    if clash:
        raise ValueError(f"a metric declares analysis setting(s) {', '.join(clash)} again")
    return {**base, **extra}


def default_settings() -> dict:
    return defaults(analysis_settings())


def parse_frequencies(text: str) -> np.ndarray:
    try:
        f = np.array([float(x) for x in str(text).replace(" ", "").split(",") if x], float)
    except ValueError:
        raise ValueError(
            f"report_frequencies_hz must be comma-separated numbers, got {text!r}"
        ) from None
    if f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ValueError("report_frequencies_hz needs at least one positive frequency")
    return f


def check_settings(values: dict) -> dict:
    """A complete, validated settings dict (defaults filled in); ValueError with a reason."""
    merged = merge_settings(values, analysis_settings(), "analysis")
    if merged["band_low_hz"] >= merged["band_high_hz"]:
        raise ValueError(
            f"band_low_hz ({merged['band_low_hz']:g}) must be below band_high_hz "
            f"({merged['band_high_hz']:g})"
        )
    if merged["rate_hz"] and merged["band_high_hz"] >= merged["rate_hz"] / 2:
        raise ValueError(
            f"band_high_hz ({merged['band_high_hz']:g} Hz) must be below the "
            f"Nyquist frequency of rate_hz ({merged['rate_hz'] / 2:g} Hz)"
        )
    if (
        1.0 / merged["resolution_hz"] > merged["forgetting_time_s"]
        and merged["averaging"] == "exponential"
    ):
        raise ValueError("forgetting_time_s must be at least one segment (1/resolution_hz)")
    parse_frequencies(merged["report_frequencies_hz"])
    for action, limit in (
        ("a8_action_mps2", "a8_limit_mps2"),
        ("vdv_action_mps175", "vdv_limit_mps175"),
    ):
        if action in merged and limit in merged and not merged[action] < merged[limit]:
            raise ValueError(
                f"{action} ({merged[action]:g}) must be below {limit} ({merged[limit]:g})"
            )
    return merged
