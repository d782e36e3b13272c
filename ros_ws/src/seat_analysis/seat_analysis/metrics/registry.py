"""The metric registry: a metric is one function plus one declaration, and reaches the
AnalysisResult, the analyze_bag JSON and summary, and the analyzer's /diagnostics from here.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

from seat_common.settings import SettingSpec

SIGNALS = ("floor", "seat", "both", "pair")
STREAMS = ("floor", "seat")


@dataclass(frozen=True)
class Metric:
    """One metric of the analysis.

    name: identifier; the diagnostics key (``<stream>_<name>`` for a stream metric) and the
    attribute of ``AnalysisResult.floor``/``.seat`` (stream) or of the result (pair).
    signal: "floor" or "seat" (that stream), "both" (each stream), "pair" (of the two).
    compute: a stream metric gets (comfort.ComfortMetrics of the weighted stream, settings),
    a pair metric (the AnalysisResult with every stream metric and the transmissibility,
    settings); it returns a number, a bool or a string (NaN: not available yet).
    json_key: dotted path in the analyze_bag JSON, ``{stream}`` replaced by the stream;
    default ``{stream}.<name>`` or ``<name>``. label: the summary's label (default name),
    fmt: its number format. settings: analysis settings the metric reads (SettingSpec).
    """

    name: str
    unit: str
    description: str
    signal: str
    compute: Callable
    json_key: str = ""
    label: str = ""
    fmt: str = ".4g"
    settings: tuple[SettingSpec, ...] = ()

    @property
    def streams(self) -> tuple[str, ...]:
        """The streams a stream metric is computed for; () for a pair metric."""
        return {"both": STREAMS, "pair": ()}.get(self.signal, (self.signal,))

    def path(self, stream: str | None = None) -> tuple[str, ...]:
        """Its keys in the analyze_bag JSON (for `stream`, a stream metric)."""
        default = "{stream}." + self.name if self.streams else self.name
        return tuple((self.json_key or default).replace("{stream}", stream or "").split("."))

    def key(self, stream: str | None = None) -> str:
        """Its diagnostics key."""
        return f"{stream}_{self.name}" if stream else self.name


_METRICS: dict[str, Metric] = {}


def register(m: Metric) -> Metric:
    """Add a metric (ValueError if the name is taken or the declaration is inconsistent)."""
    if not m.name.isidentifier():
        raise ValueError(f"metric name {m.name!r} is not an identifier")
    if m.name in _METRICS:
        raise ValueError(f"metric '{m.name}' is registered already")
    if m.signal not in SIGNALS:
        raise ValueError(f"metric '{m.name}': signal must be one of {', '.join(SIGNALS)}")
    if m.streams and m.json_key and "{stream}" not in m.json_key and len(m.streams) > 1:
        raise ValueError(f"metric '{m.name}': a json_key for both streams needs '{{stream}}'")
    taken = {other.path(s) for other in _METRICS.values() for s in other.streams or (None,)}
    if any(m.path(s) in taken for s in m.streams or (None,)):
        raise ValueError(f"metric '{m.name}': its JSON key is another metric's")
    _METRICS[m.name] = m
    return m


def unregister(name: str) -> None:
    """Remove a metric (a test cleaning up, or a replacement)."""
    del _METRICS[name]


def metric(
    name: str,
    unit: str,
    description: str,
    signal: str,
    *,
    json_key: str = "",
    label: str = "",
    fmt: str = ".4g",
    settings: tuple[SettingSpec, ...] = (),
) -> Callable[[Callable], Callable]:
    """Decorator: declare and register the decorated function as a metric."""

    def declare(fn: Callable) -> Callable:
        register(Metric(name, unit, description, signal, fn, json_key, label, fmt, settings))
        return fn

    return declare


def metrics() -> tuple[Metric, ...]:
    """Every metric: pair metrics first, then stream metrics, each in registration order."""
    pairs = [m for m in _METRICS.values() if not m.streams]
    return (*pairs, *(m for m in _METRICS.values() if m.streams))


def of_stream(stream: str) -> Iterator[Metric]:
    """The metrics computed for one stream."""
    return (m for m in metrics() if stream in m.streams)


def pair_metrics() -> Iterator[Metric]:
    return (m for m in metrics() if not m.streams)


def get(name: str) -> Metric | None:
    return _METRICS.get(name)


def settings() -> dict[str, SettingSpec]:
    """The analysis settings the metrics declare, by name."""
    return {s.name: s for m in _METRICS.values() for s in m.settings}
