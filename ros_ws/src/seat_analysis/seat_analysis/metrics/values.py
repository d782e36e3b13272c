"""Metric values: computed from the weighted streams and the result, and laid out for the
analyze_bag JSON, the /diagnostics KeyValues and the analyze_bag summary.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from seat_common.jsonable import finite_or_none

from .registry import STREAMS, metrics, of_stream, pair_metrics


class StreamMetrics:
    """The stream metrics of one stream: ``.aw``, ``.vdv``, ... (NaN before there is data)."""

    def __init__(self, stream: str, values: Mapping | None = None) -> None:
        self.stream = stream
        self.values = dict(values or {})

    def __getattr__(self, name: str):
        if name.startswith("__") or name in ("stream", "values"):
            raise AttributeError(name)
        if name in self.values:
            return self.values[name]
        if any(m.name == name for m in of_stream(self.stream)):
            return math.nan
        raise AttributeError(f"no metric '{name}' of the {self.stream} stream")

    def as_dict(self) -> dict:
        """name -> value of every metric of the stream, in registry order."""
        return {m.name: self.values.get(m.name, math.nan) for m in of_stream(self.stream)}

    def __repr__(self) -> str:
        return f"StreamMetrics({self.stream!r}, {self.as_dict()!r})"


def stream_values(stream: str, weighted, settings: Mapping) -> StreamMetrics:
    """The metrics of one stream from its comfort.ComfortMetrics."""
    return StreamMetrics(stream, {m.name: m.compute(weighted, settings) for m in of_stream(stream)})


def fill_pairs(result, settings: Mapping) -> None:
    """The pair metrics into ``result.metrics``, in registration order (a pair metric sees
    the stream metrics, the transmissibility and the pair metrics registered before it).
    """
    result.metrics = {}
    for m in pair_metrics():
        result.metrics[m.name] = m.compute(result, settings)


def _value_of(result, m, stream: str | None):
    holder = getattr(result, stream) if stream else result
    return getattr(holder, m.name)


def _entries(result):
    for m in metrics():
        for stream in m.streams or (None,):
            yield m, stream, _value_of(result, m, stream)


def place_in_json(doc: dict, result) -> dict:
    """Every metric value at its JSON key in `doc` (NaN as null); returns doc. ValueError
    if a key is one of doc's own.
    """
    own = set(doc)
    for m, stream, value in _entries(result):
        *parents, leaf = m.path(stream)
        if (parents or [leaf])[0] in own:
            raise ValueError(f"metric '{m.name}': JSON key {'.'.join(m.path(stream))} is taken")
        node = doc
        for key in parents:
            node = node.setdefault(key, {})
            if not isinstance(node, dict):
                raise ValueError(f"metric '{m.name}': JSON key {'.'.join(parents)} is a value")
        node[leaf] = finite_or_none(value) if isinstance(value, float) else value
    return doc


def diagnostic_values(result) -> dict:
    """Diagnostics key -> value of every metric."""
    return {m.key(stream): value for m, stream, value in _entries(result)}


def summary_lines(result) -> list[str]:
    """One line per metric (and stream) for the analyze_bag summary."""
    lines = []
    for m, stream, value in _entries(result):
        label = f"{m.label or m.name}{' ' + stream if stream else ''}"
        unit = "" if m.unit in ("1", "-", "") else f" {m.unit}"
        if value is None or (isinstance(value, float) and not math.isfinite(value)):
            text = "n/a"
        elif isinstance(value, float):
            text = f"{value:{m.fmt}}{unit}"
        else:
            text = f"{value}{unit}"
        lines.append(f"  {label:<14} {text}")
    return lines


__all__ = [
    "STREAMS",
    "StreamMetrics",
    "diagnostic_values",
    "fill_pairs",
    "place_in_json",
    "stream_values",
    "summary_lines",
]
