"""The analysis settings (the analyzer node's parameters, analyze_bag's -p): name, default,
unit, range, description; the metrics' own settings are added from the metric registry.
"""

from __future__ import annotations

import numpy as np

from seat_common.settings import SettingSpec, defaults, merge_settings

from . import metrics, weighting
from .condition.settings import CONDITION_SETTINGS

_BASE: dict[str, SettingSpec] = {
    s.name: s
    for s in (
        SettingSpec(
            "rate_hz",
            0.0,
            "Hz",
            "analysis sample rate; 0 = detect from the header stamps",
            0.0,
            10000.0,
        ),
        SettingSpec(
            "resolution_hz",
            0.05,
            "Hz",
            "frequency resolution of the spectra (Welch segment = 1/resolution seconds)",
            0.005,
            2.0,
        ),
        SettingSpec(
            "window",
            "hann",
            "-",
            "Welch segment window",
            choices=("hann", "hamming", "blackman", "boxcar"),
        ),
        SettingSpec("overlap", 0.5, "1", "Welch segment overlap fraction", 0.0, 0.95),
        SettingSpec(
            "averaging",
            "linear",
            "-",
            "linear (cumulative) or exponential (forgetting) averaging of segments",
            choices=("linear", "exponential"),
        ),
        SettingSpec(
            "forgetting_time_s", 60.0, "s", "time constant of exponential averaging", 1.0, 36000.0
        ),
        SettingSpec(
            "method",
            "auto",
            "-",
            "spectral method: auto (whole-record for sweeps, Welch otherwise), welch, whole_record",
            choices=("auto", "welch", "whole_record"),
        ),
        SettingSpec(
            "band_low_hz", 0.5, "Hz", "lower edge of the resonance search band", 0.05, 100.0
        ),
        SettingSpec(
            "band_high_hz", 20.0, "Hz", "upper edge of the resonance search band", 0.1, 500.0
        ),
        SettingSpec(
            "spectrum_max_hz",
            30.0,
            "Hz",
            "highest frequency reported in the spectrum outputs",
            0.5,
            1000.0,
        ),
        SettingSpec(
            "coherence_threshold",
            0.8,
            "1",
            "bins below this coherence are flagged; WARN when the peak is below it",
            0.0,
            1.0,
        ),
        SettingSpec(
            "peak_tr_limit",
            0.0,
            "1",
            "WARN when peak transmissibility exceeds it (0 = no limit)",
            0.0,
            100.0,
        ),
        SettingSpec(
            "weighting",
            "Wk",
            "-",
            "ISO 2631-1 frequency weighting of a_w, VDV, MTVV and SEAT",
            choices=tuple(weighting.WEIGHTINGS),
        ),
        SettingSpec(
            "exposure_axes",
            "z",
            "-",
            "seat axes of the daily exposure: z (the analysed stream, Wk) or xyz (also the "
            "seat message's x and y, Wd, k = 1.4)",
            choices=("z", "xyz"),
        ),
        SettingSpec(
            "dc_cutoff_hz",
            0.1,
            "Hz",
            "high-pass removing gravity/DC from both streams",
            0.005,
            0.45,
        ),
        SettingSpec(
            "max_interp_gap_s",
            0.0,
            "s",
            "longest stamp gap interpolated through "
            "(0 = 5 sample periods); longer gaps end the segment",
            0.0,
            10.0,
        ),
        SettingSpec(
            "latency_s",
            5.0,
            "s",
            "largest lead of one stream over the other before the lagging one is treated as a gap",
            0.1,
            600.0,
        ),
        SettingSpec(
            "report_frequencies_hz",
            "1,2,3,4,5,6,7,8,9,10",
            "Hz",
            "comma-separated frequencies of the transmissibility report table",
        ),
    )
}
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
