"""Core of ``play_bag`` (no rclpy): what to publish where with which QoS, and when.

More: docs/modules.md (`seat_bringup.player`).
"""

from __future__ import annotations

import math
import queue
import struct
import sys
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from contextlib import suppress
from dataclasses import dataclass

import numpy as np

from seat_common.bag import BagError, BagReader, QosSpec, playback_qos

from .recorder import absolute_topic

SPIN_NS = 400_000  # busy-wait this long before a due time
READ_AHEAD_BATCH = 256  # messages per hand-over from the reader thread
READ_AHEAD_BATCHES = 64  # batches buffered ahead (about 16k messages)
SWITCH_INTERVAL_S = 0.0002  # GIL hand-over while playing (Python's default is 5 ms)
MAX_SLEEP_S = 0.05  # longest single sleep (the stop request is checked in between)
DEFAULT_CLOCK_HZ = 40.0  # rosbag2's default --clock frequency
_NS = 1_000_000_000


def parse_remap(text: str) -> tuple[str, str]:
    """'FROM:=TO' -> (absolute FROM, absolute TO); ValueError with the reason."""
    if ":=" not in text:
        raise ValueError(f"remap {text!r} must look like FROM:=TO")
    src, dst = text.split(":=", 1)
    try:
        return absolute_topic(src), absolute_topic(dst)
    except ValueError as exc:
        raise ValueError(f"remap {text!r}: {exc}") from None


@dataclass(frozen=True)
class TopicPlan:
    """One bag topic and how it is played."""

    topic: str  # in the bag
    out_topic: str  # published as (after --remap)
    msgtype: str
    qos: QosSpec  # what the publisher offers
    recorded_qos: tuple[QosSpec, ...]
    count: int


def plan_topics(
    reader: BagReader,
    topics: Sequence[str] | None = None,
    remaps: Iterable[str] = (),
    default_depth: int = 100,
) -> list[TopicPlan]:
    """The topics to play (all, or ``topics``), their output names and publisher QoS (as
    recorded: seat_common.bag.playback_qos). BagError / ValueError with a one-line reason.
    """
    available = reader.topics
    counts = reader.message_counts
    if topics:
        wanted = []
        for t in topics:
            name = absolute_topic(t)
            if name not in available:
                listing = ", ".join(available) or "none"
                raise BagError(f"topic '{name}' not in bag (topics: {listing})")
            if name not in wanted:
                wanted.append(name)
    else:
        wanted = list(available)
    mapping: dict[str, str] = {}
    for text in remaps:
        src, dst = parse_remap(text)
        if src not in wanted:
            raise ValueError(f"remap {text!r}: '{src}' is not a played topic")
        mapping[src] = dst
    plans = []
    outs: dict[str, str] = {}
    for name in wanted:
        out = mapping.get(name, name)
        if out in outs and available[outs[out]] != available[name]:
            raise ValueError(
                f"'{name}' and '{outs[out]}' would both publish '{out}' with different types"
            )
        outs[out] = name
        recorded = tuple(reader.offers(name))
        plans.append(
            TopicPlan(
                name,
                out,
                available[name],
                playback_qos(recorded, default_depth),
                recorded,
                counts.get(name, 0),
            )
        )
    return plans


# --------------------------------------------------------------------------------------------
# Header stamps
# --------------------------------------------------------------------------------------------
def header_kind(fields: Mapping[str, str]) -> str:
    """How to restamp a type from its fields (``Msg.get_fields_and_field_types()``):
    'patch' (header first), 'full' (a header field elsewhere) or '' (no header).
    """
    items = list(fields.items())
    if (
        items
        and items[0][0] == "header"
        and items[0][1] in ("std_msgs/Header", "std_msgs/msg/Header")
    ):
        return "patch"
    if fields.get("header") in ("std_msgs/Header", "std_msgs/msg/Header"):
        return "full"
    return ""


def patch_header_stamp(raw: bytes | memoryview, stamp_ns: int) -> bytes:
    """CDR bytes of a message whose first field is a std_msgs/Header, with header.stamp set
    to ``stamp_ns`` (the stamp is 4-aligned right after the 4-byte encapsulation header).
    """
    if len(raw) < 12 or raw[0] != 0 or raw[1] not in (0, 1, 2, 3):
        raise ValueError("not a plain CDR message")
    sec, nsec = divmod(int(stamp_ns), _NS)
    if not -(2**31) <= sec < 2**31:
        raise ValueError(f"stamp {stamp_ns} ns does not fit builtin_interfaces/Time")
    out = bytearray(raw)
    struct.pack_into("<iI" if raw[1] & 1 else ">iI", out, 4, sec, nsec)
    return bytes(out)


# --------------------------------------------------------------------------------------------
# Timing
# --------------------------------------------------------------------------------------------
class TimingStats:
    """Publish-time errors (actual - due) of a run, in nanoseconds."""

    def __init__(self) -> None:
        self._errors: list[int] = []

    def add(self, error_ns: int) -> None:
        self._errors.append(int(error_ns))

    def __len__(self) -> int:
        return len(self._errors)

    @property
    def errors_ns(self) -> np.ndarray:
        return np.asarray(self._errors, dtype=np.int64)

    def summary(self) -> dict:
        e = np.abs(self.errors_ns) / 1e6
        if e.size == 0:
            return {
                "messages": 0,
                "median_ms": None,
                "p95_ms": None,
                "max_ms": None,
                "mean_ms": None,
                "late_over_2ms": 0,
            }
        return {
            "messages": int(e.size),
            "median_ms": float(np.median(e)),
            "p95_ms": float(np.percentile(e, 95)),
            "max_ms": float(e.max()),
            "mean_ms": float(e.mean()),
            "late_over_2ms": int(np.sum(e > 2.0)),
        }

    def text(self) -> str:
        s = self.summary()
        if not s["messages"]:
            return "no messages published"
        return (
            f"timing |publish - due| median {s['median_ms']:.3f} ms, p95 "
            f"{s['p95_ms']:.3f} ms, max {s['max_ms']:.3f} ms"
        )


def wait_until(
    due_ns: int,
    should_stop: Callable[[], bool] = lambda: False,
    now: Callable[[], int] = time.monotonic_ns,
    spin_ns: int = SPIN_NS,
) -> bool:
    """Sleep, then busy-wait, until ``now() >= due_ns``; False if a stop was requested."""
    while True:
        if should_stop():  # checked before every message, also when behind schedule
            return False
        remaining = due_ns - now()
        if remaining <= 0:
            return True
        if remaining > spin_ns:
            time.sleep(min((remaining - spin_ns) / 1e9, MAX_SLEEP_S))
            continue
        while now() < due_ns:
            pass
        return True


class _ReadAhead:
    """Iterate a message generator that a background thread reads ahead (MCAP chunks are
    decompressed and parsed there, not in the timing loop).
    """

    _END = object()

    def __init__(self, source: Iterable) -> None:
        self._queue: queue.Queue = queue.Queue(maxsize=READ_AHEAD_BATCHES)
        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=self._fill, args=(iter(source),), daemon=True, name="play_bag-reader"
        )
        self._thread.start()

    def _put(self, item) -> bool:
        while not self._stop.is_set():
            try:
                self._queue.put(item, timeout=0.1)
                return True
            except queue.Full:
                continue
        return False

    def _fill(self, it) -> None:
        batch: list = []
        try:
            for item in it:
                batch.append(item)
                if len(batch) >= READ_AHEAD_BATCH:
                    if not self._put(batch):
                        return
                    batch = []
            if batch and not self._put(batch):
                return
            self._put(self._END)
        except BaseException as exc:  # handed to the consumer
            self._put(exc)
        finally:
            close = getattr(it, "close", None)
            if close is not None:
                with suppress(Exception):
                    close()

    def __iter__(self):
        try:
            while True:
                item = self._queue.get()
                if item is self._END:
                    return
                if isinstance(item, BaseException):
                    raise item
                yield from item
        finally:
            self.close()

    def close(self) -> None:
        self._stop.set()
        with suppress(queue.Empty):
            while True:
                self._queue.get_nowait()
        self._thread.join(timeout=5)


@dataclass
class PlayResult:
    published: int
    passes: int
    stopped: bool
    wall_s: float
    timing: TimingStats
    clock_ticks: int = 0


class Player:
    """Plays a bag's messages on their recorded timeline through caller-given callbacks
    (the ROS shell publishes; tests and benchmarks may count).
    """

    def __init__(
        self,
        reader: BagReader,
        plans: Sequence[TopicPlan],
        *,
        rate: float = 1.0,
        start_offset_s: float = 0.0,
        loop: bool = False,
        clock_hz: float = 0.0,
    ) -> None:
        if not (math.isfinite(rate) and rate > 0):
            raise ValueError(f"--rate must be > 0, got {rate}")
        if not (math.isfinite(start_offset_s) and start_offset_s >= 0):
            raise ValueError(f"--start-offset must be >= 0 s, got {start_offset_s}")
        if not (math.isfinite(clock_hz) and clock_hz >= 0):
            raise ValueError(f"--clock must be >= 0 Hz, got {clock_hz}")
        if not plans:
            raise ValueError("nothing to play: no topics selected")
        self.reader = reader
        self.plans = list(plans)
        self.rate = float(rate)
        self.loop = bool(loop)
        self.clock_period_ns = int(round(_NS / clock_hz)) if clock_hz else 0
        self.index = {p.topic: i for i, p in enumerate(self.plans)}
        if sum(p.count for p in self.plans) == 0:
            raise ValueError("the selected topics hold no messages")
        self.bag_start_ns = reader.start_ns
        self.bag_end_ns = reader.end_ns
        self.start_ns = self.bag_start_ns + int(round(start_offset_s * _NS))
        if self.start_ns > self.bag_end_ns:
            span = (self.bag_end_ns - self.bag_start_ns) / 1e9
            raise ValueError(
                f"--start-offset {start_offset_s:g} s is past the end of the bag "
                f"({span:.3f} s long)"
            )

    def run(
        self,
        emit: Callable[[int, bytes, int, int], None],
        emit_clock: Callable[[int], None] | None = None,
        should_stop: Callable[[], bool] = lambda: False,
        now: Callable[[], int] = time.monotonic_ns,
    ) -> PlayResult:
        """Play (every pass when looping) until done or ``should_stop()``.

        ``emit(plan_index, raw, record_time_ns, bag_time_now_ns)`` publishes one message;
        ``emit_clock(bag_time_ns)`` one /clock tick (only with clock_hz).
        """
        timing = TimingStats()
        published = passes = ticks = 0
        topics = [p.topic for p in self.plans]
        index = self.index
        rate = self.rate
        base = self.start_ns
        period = self.clock_period_ns if emit_clock is not None else 0
        wall0 = now()
        stopped = False
        old_interval = sys.getswitchinterval()
        sys.setswitchinterval(SWITCH_INTERVAL_S)
        try:
            while not stopped:
                stopped, n, k = self._pass(
                    emit, emit_clock, should_stop, now, timing, topics, index, rate, base, period
                )
                published += n
                ticks += k
                if stopped:
                    break
                passes += 1
                if not self.loop or should_stop():
                    stopped = should_stop()
                    break
        finally:
            sys.setswitchinterval(old_interval)
        return PlayResult(published, passes, stopped, (now() - wall0) / 1e9, timing, ticks)

    def _pass(
        self, emit, emit_clock, should_stop, now, timing, topics, index, rate, base, period
    ) -> tuple[bool, int, int]:
        """One pass over the bag: (stopped, messages published, clock ticks)."""
        published = ticks = 0
        stopped = False
        source = iter(_ReadAhead(self.reader.messages(topics, start_ns=base)))
        try:
            first = next(source, None)  # the first chunk is read before the clock starts
            if first is None:
                return False, 0, 0
            t0 = now()
            next_tick = t0 if period else None
            pending = [first]
            for item in _chain(pending, source):
                topic, _, ts, raw = item
                due = t0 + int((ts - base) / rate)
                while next_tick is not None and next_tick <= due:
                    if not wait_until(next_tick, should_stop, now):
                        stopped = True
                        break
                    emit_clock(base + int((next_tick - t0) * rate))
                    ticks += 1
                    next_tick += period
                if stopped or not wait_until(due, should_stop, now):
                    stopped = True
                    break
                t = now()
                emit(
                    index[topic],
                    raw if isinstance(raw, bytes) else bytes(raw),
                    ts,
                    base + int((t - t0) * rate),
                )
                timing.add(t - due)
                published += 1
        finally:
            close = getattr(source, "close", None)
            if close is not None:
                close()
        return stopped, published, ticks


def _chain(first: list, rest):
    yield from first
    yield from rest


def timing_doc(result: PlayResult, extra: Mapping | None = None) -> dict:
    """The --timing-json document: the timing summary and what was played."""
    doc = dict(result.timing.summary())
    doc.update(
        {
            "published": result.published,
            "passes": result.passes,
            "stopped": result.stopped,
            "wall_s": result.wall_s,
            "clock_ticks": result.clock_ticks,
        }
    )
    if extra:
        doc.update(extra)
    return doc
