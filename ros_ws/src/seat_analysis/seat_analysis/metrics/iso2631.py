"""ISO 2631-1 clause 6 metrics of each weighted stream (values of comfort.ComfortMetrics)."""

from __future__ import annotations

from operator import attrgetter

from .registry import Metric, register


def _weighted_value(name: str, unit: str, description: str, label: str, fmt: str) -> Metric:
    """The stream metric that is the weighted stream's ComfortMetrics attribute `name`."""
    value = attrgetter(name)
    return Metric(
        name, unit, description, "both", lambda weighted, settings: value(weighted), "", label, fmt
    )


register(
    _weighted_value(
        "aw", "m/s^2", "frequency-weighted r.m.s. acceleration (ISO 2631-1 Eq. 1)", "a_w", ".4f"
    )
)
register(
    _weighted_value("vdv", "m/s^1.75", "vibration dose value (ISO 2631-1 Eq. 8)", "VDV", ".3f")
)
register(
    _weighted_value(
        "mtvv",
        "m/s^2",
        "maximum transient vibration value, tau = 1 s (ISO 2631-1 Eq. 6)",
        "MTVV",
        ".3f",
    )
)
register(
    _weighted_value(
        "crest_factor",
        "1",
        "peak / a_w of the weighted acceleration (ISO 2631-1 6.2.1)",
        "crest factor",
        ".3f",
    )
)
