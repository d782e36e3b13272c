"""ISO 2631-1 clause 6 metrics of each weighted stream (values of comfort.ComfortMetrics)."""

from __future__ import annotations

from .registry import metric


@metric(
    "aw",
    "m/s^2",
    "frequency-weighted r.m.s. acceleration (ISO 2631-1 Eq. 1)",
    "both",
    label="a_w",
    fmt=".4f",
)
def aw(weighted, settings) -> float:
    return weighted.aw


@metric(
    "vdv", "m/s^1.75", "vibration dose value (ISO 2631-1 Eq. 8)", "both", label="VDV", fmt=".3f"
)
def vdv(weighted, settings) -> float:
    return weighted.vdv


@metric(
    "mtvv",
    "m/s^2",
    "maximum transient vibration value, tau = 1 s (ISO 2631-1 Eq. 6)",
    "both",
    label="MTVV",
    fmt=".3f",
)
def mtvv(weighted, settings) -> float:
    return weighted.mtvv


@metric(
    "crest_factor",
    "1",
    "peak / a_w of the weighted acceleration (ISO 2631-1 6.2.1)",
    "both",
    label="crest factor",
    fmt=".3f",
)
def crest_factor(weighted, settings) -> float:
    return weighted.crest_factor
