"""The analysis' metrics: a registry (a metric is one function plus one declaration, see
:func:`metric`) and the built-in ones, ISO 2631-1 clause 6 per stream and SEAT. A new metric
is one new module of this package (found and imported here) or any module imported before
the analysis runs.
"""

from __future__ import annotations

import importlib
import pkgutil

from .registry import (
    SIGNALS,
    Metric,
    get,
    metric,
    metrics,
    of_stream,
    pair_metrics,
    register,
    settings,
    unregister,
)
from .values import (
    StreamMetrics,
    diagnostic_values,
    fill_pairs,
    place_in_json,
    stream_values,
    summary_lines,
)

for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")

__all__ = [
    "SIGNALS",
    "Metric",
    "StreamMetrics",
    "diagnostic_values",
    "fill_pairs",
    "get",
    "metric",
    "metrics",
    "of_stream",
    "pair_metrics",
    "place_in_json",
    "register",
    "settings",
    "stream_values",
    "summary_lines",
    "unregister",
]
