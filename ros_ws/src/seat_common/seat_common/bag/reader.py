"""Reading rosbag2 bags: :func:`open_bag` -> :class:`BagReader` (MCAP with the mcap library,
sqlite3 and rosbag2-compressed bags with rosbags), the acceleration and Float64 series the
analysis reads, and the raw messages a player republishes.

Every problem (missing path, not a bag, corrupt data, a failed chunk CRC, fewer messages
than the metadata lists, missing topic, wrong type) raises BagError with one line. The
acceleration is returned *as recorded*: a REP 145 sensor at rest reads +9.81 m/s^2 on z.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from . import records
from .errors import BagError, reindex_hint
from .metadata import read_metadata
from .qos import QosSpec, offered_qos_yaml
from .records import ACCEL_MSGTYPES, AXIS_OFFSET, FLOAT64, NS, Fallback
from .storage import McapStorage, RosbagsStorage, Storage


@dataclass
class AccelSeries:
    """One acceleration axis of a topic, as recorded (gravity/DC NOT removed: REP 145 sensors
    at rest read +9.81 m/s^2 on z; every consumer removes it itself).
    """

    topic: str
    msgtype: str
    stamp_s: np.ndarray  # header stamp [s], float64
    receive_s: np.ndarray  # bag record time [s], float64
    value: np.ndarray  # [m/s^2] as recorded
    stamp_ns: np.ndarray = field(repr=False)  # header stamp [ns], int64 (exact)
    receive_ns: np.ndarray = field(repr=False)  # bag record time [ns], int64 (exact)
    axis: str = "z"
    frame_id: str = ""

    def __len__(self) -> int:
        return int(self.value.size)


class _Collector:
    """One topic's values in the reader's order: per storage file sorted by record time
    (stable), files one after another. Fed message by message (``add``) or a chunk's
    messages at once (``add_block``).
    """

    columns: tuple[str, ...] = ()

    def __init__(self, storage: Storage, topic: str, msgtype: str, expected: int) -> None:
        self.storage, self.topic, self.msgtype, self.expected = storage, topic, msgtype, expected
        self.files: list[dict[str, np.ndarray]] = []
        self.first_raw: bytes | None = None  # the first message in the final order

    def begin_file(self) -> None:
        self._parts: list[dict[str, np.ndarray]] = []
        self._single: dict[str, list] = {k: [] for k in ("log", *self.columns)}
        self._file_first: tuple[int, bytes] | None = None

    def _flush_single(self) -> None:
        if self._single["log"]:
            self._parts.append({k: np.asarray(v) for k, v in self._single.items()})
            self._single = {k: [] for k in self._single}

    def _note_first(self, ts: int, raw) -> None:
        if self._file_first is None or ts < self._file_first[0]:
            self._file_first = (ts, bytes(raw))

    def add(self, ts: int, raw) -> None:
        self._note_first(ts, raw)
        self._single["log"].append(ts)
        for key, value in zip(self.columns, self.decode(raw), strict=True):
            self._single[key].append(value)

    def add_block(self, data, buf, log, start, size) -> None:
        self._flush_single()
        i = int(np.argmin(log))  # first of the smallest record time
        self._note_first(int(log[i]), data[start[i] : start[i] + size[i]])
        ok, cols = self.decode_block(buf, start, size)
        for j in np.flatnonzero(~ok).tolist():  # not plain little-endian CDR: one by one
            raw = bytes(data[start[j] : start[j] + size[j]])
            for col, value in zip(cols, self.decode(raw), strict=True):
                col[j] = value
        self._parts.append({"log": log, **dict(zip(self.columns, cols, strict=True))})

    def end_file(self, sort: bool = True) -> None:
        self._flush_single()
        if not self._parts:
            return
        part = {k: np.concatenate([p[k] for p in self._parts]) for k in self._parts[0]}
        log = part["log"]
        if sort and np.any(np.diff(log) < 0):
            order = np.argsort(log, kind="stable")
            part = {k: v[order] for k, v in part.items()}
        self.files.append(part)
        if self.first_raw is None and self._file_first is not None:
            self.first_raw = self._file_first[1]

    def column(self, key: str, dtype) -> np.ndarray:
        parts = [f[key] for f in self.files]
        return np.concatenate(parts).astype(dtype, copy=False) if parts else np.empty(0, dtype)

    def check_complete(self) -> None:
        """rosbags skips a damaged chunk of an unchecked MCAP silently; compare with the
        count the bag's metadata (or summary) recorded.
        """
        n = sum(f["log"].size for f in self.files)
        if self.expected and n != self.expected:
            raise BagError(
                f"bag '{self.storage.bag}' is corrupt: read {n} of the {self.expected} "
                f"messages recorded on '{self.topic}'; {reindex_hint(self.storage.bag)}"
            )

    def decode(self, raw) -> tuple:
        raise NotImplementedError

    def decode_block(self, buf, start, size) -> tuple[np.ndarray, list[np.ndarray]]:
        raise NotImplementedError


class _AccelCollector(_Collector):
    columns = ("sec", "nsec", "value")

    def __init__(self, storage, topic, msgtype, expected, axis) -> None:
        super().__init__(storage, topic, msgtype, expected)
        self.axis = axis

    def decode(self, raw) -> tuple:
        try:
            return records.stamped_vector(raw, self.msgtype, self.axis)
        except Fallback:
            msg = self.storage.deserialize(raw, self.msgtype)
            vec = records.acceleration_vector(msg, self.msgtype)
            return msg.header.stamp.sec, msg.header.stamp.nanosec, getattr(vec, self.axis)

    def decode_block(self, buf, start, size):
        ok, sec, nsec, value = records.accel_block(buf, start, size, self.msgtype, self.axis)
        return ok, [sec, nsec, value]

    def result(self) -> AccelSeries:
        self.check_complete()
        frame_id = ""
        if self.first_raw is not None:
            try:
                frame_id = records.frame_id(self.first_raw)
            except Fallback:
                frame_id = self.storage.deserialize(self.first_raw, self.msgtype).header.frame_id
        stamp_ns = self.column("sec", np.int64) * NS + self.column("nsec", np.int64)
        receive_ns = self.column("log", np.int64)
        return AccelSeries(
            topic=self.topic,
            msgtype=self.msgtype,
            stamp_s=stamp_ns / 1e9,
            receive_s=receive_ns / 1e9,
            value=self.column("value", np.float64),
            stamp_ns=stamp_ns,
            receive_ns=receive_ns,
            axis=self.axis,
            frame_id=frame_id,
        )


class _Float64Collector(_Collector):
    columns = ("value",)

    def decode(self, raw) -> tuple:
        try:
            return (records.float64_value(raw),)
        except Fallback:
            return (self.storage.deserialize(raw, FLOAT64).data,)

    def decode_block(self, buf, start, size):
        ok, value = records.float64_block(buf, start, size)
        return ok, [value]

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        self.check_complete()
        return self.column("log", np.int64) / 1e9, self.column("value", np.float64)


def _storage_for(p: Path) -> Storage:
    """The storage of a bag directory, a bare .mcap/.db3 file or a metadata.yaml."""
    if not p.exists():
        raise BagError(f"bag not found: '{p}'")
    if p.is_file() and p.name == "metadata.yaml":
        p = p.parent
    if p.is_dir():
        if not (p / "metadata.yaml").exists():
            storage = sorted(p.glob("*.mcap"))
            if len(storage) != 1:
                raise BagError(f"not a rosbag2 bag: '{p}' has no metadata.yaml")
            return McapStorage(p, storage, None)  # a bare MCAP file in a directory
        try:
            info = read_metadata(p)
        except BagError as exc:
            raise BagError(f"cannot read bag '{p}': {exc}") from None
        if info.storage == "mcap" and info.compression_mode in ("", "none"):
            return McapStorage(p, [p / name for name in info.files], info)
        return RosbagsStorage(p, p)
    if p.suffix == ".mcap":
        return McapStorage(p, [p], None)
    if p.suffix == ".db3":
        return RosbagsStorage(p, p)
    raise BagError(f"not a rosbag2 bag: '{p}' (expected a bag directory, .mcap or .db3)")


class BagReader:
    """An open bag (MCAP or sqlite3). Prefer :func:`open_bag`; use as a context manager."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._storage: Storage | None = _storage_for(self.path)
        self._topics = {}
        for t in self._storage.topics:
            self._topics.setdefault(t.name, t)
        self._counts: dict[str, int] = {}
        for t in self._storage.topics:
            self._counts[t.name] = self._counts.get(t.name, 0) + t.count

    # -- lifecycle ---------------------------------------------------------------------------
    def close(self) -> None:
        if self._storage is not None:
            storage, self._storage = self._storage, None
            storage.close()

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, exc_type, exc, tb) -> Literal[False]:
        self.close()
        return False

    def _open(self) -> Storage:
        if self._storage is None:
            raise BagError(f"bag '{self.path}' is closed")
        return self._storage

    # -- metadata ----------------------------------------------------------------------------
    @property
    def typestore(self) -> Any:
        """Typestore built from the bag's own message definitions."""
        return self._open().typestore

    @property
    def topics(self) -> dict[str, str]:
        """topic -> message type (sorted by topic)."""
        self._open()
        return {name: t.msgtype for name, t in sorted(self._topics.items())}

    @property
    def message_counts(self) -> dict[str, int]:
        self._open()
        return dict(sorted(self._counts.items()))

    @property
    def message_count(self) -> int:
        self._open()
        return sum(self._counts.values())

    @property
    def start_ns(self) -> int:
        """Record time of the first message."""
        return self._open().start_ns if self.message_count else 0

    @property
    def end_ns(self) -> int:
        """Record time of the last message."""
        return self._open().end_ns if self.message_count else 0

    def offered_qos(self, topic: str) -> str:
        """The topic's recorded offered QoS profiles as YAML ('' if none), for add_topic()."""
        return offered_qos_yaml(self._topic(topic).offers)

    def offers(self, topic: str) -> list[QosSpec]:
        """The topic's recorded offered QoS profiles."""
        return list(self._topic(topic).offers)

    def message_definition(self, topic: str) -> tuple[str, str]:
        """(msgdef text, RIHS01 hash) as stored in the bag."""
        t = self._topic(topic)
        return t.msgdef, t.digest

    def _topic(self, topic: str, expected: Sequence[str] | None = None):
        self._open()
        t = self._topics.get(topic)
        if t is None:
            listing = ", ".join(sorted(self._topics)) or "none"
            raise BagError(f"topic '{topic}' not in bag (topics: {listing})")
        if expected is not None and t.msgtype not in expected:
            raise BagError(
                f"topic '{topic}' has type {t.msgtype}, expected {' or '.join(expected)}"
            )
        return t

    # -- messages ----------------------------------------------------------------------------
    def messages(
        self,
        topics: Iterable[str] | None = None,
        start_ns: int | None = None,
        stop_ns: int | None = None,
    ) -> Iterator[tuple[str, str, int, bytes]]:
        """Yield (topic, msgtype, timestamp_ns, rawdata): per storage file in record-time
        order, files in order. ``topics`` None means all; unknown topics raise BagError.
        """
        storage = self._open()
        names = sorted(self._topics) if topics is None else [self._topic(t).name for t in topics]
        types = {n: self._topics[n].msgtype for n in names}
        return (
            (topic, types[topic], ts, raw)
            for topic, ts, raw in storage.messages(names, start_ns, stop_ns)
        )

    def deserialize(self, rawdata: bytes | memoryview, msgtype: str) -> Any:
        """CDR -> rosbags message object, with the bag's own definitions."""
        return self._open().deserialize(rawdata, msgtype)

    def read_acceleration(self, topic: str, axis: str = "z") -> AccelSeries:
        """One axis of an Imu (linear_acceleration) or AccelStamped (accel.linear) topic."""
        return self.read_series(accel_topics=(topic,), axis=axis)[topic]

    def read_float64(self, topic: str) -> tuple[np.ndarray, np.ndarray]:
        """(record time [s], data) of a std_msgs/msg/Float64 topic (it has no header)."""
        return self.read_series(float64_topics=(topic,))[topic]

    def read_series(
        self, accel_topics: Sequence[str] = (), axis: str = "z", float64_topics: Sequence[str] = ()
    ) -> dict[str, Any]:
        """Several topics in one pass over the bag: topic -> AccelSeries (as
        `read_acceleration`) or (record time [s], data) (as `read_float64`). Unknown topics
        and wrong types raise BagError before reading.
        """
        if axis not in AXIS_OFFSET:
            raise ValueError(f"axis must be 'x', 'y' or 'z', got {axis!r}")
        storage = self._open()
        collectors: dict[str, Any] = {}
        for topic in accel_topics:
            t = self._topic(topic, ACCEL_MSGTYPES)
            collectors[topic] = _AccelCollector(
                storage, topic, t.msgtype, self._counts[topic], axis
            )
        for topic in float64_topics:
            self._topic(topic, (FLOAT64,))
            collectors[topic] = _Float64Collector(storage, topic, FLOAT64, self._counts[topic])
        if collectors:
            storage.collect(collectors)
        return {topic: c.result() for topic, c in collectors.items()}

    def verify(self) -> dict[str, int]:
        """Read every message once (chunk CRCs, decompression) and compare each topic's count
        with the metadata's; BagError if the bag is corrupt. Returns the counts.
        """
        counts = self._open().verify()
        for topic, expected in self._counts.items():
            if expected and counts.get(topic, 0) != expected:
                raise BagError(
                    f"bag '{self.path}' is corrupt: it holds {counts.get(topic, 0)} of the "
                    f"{expected} messages its metadata lists on '{topic}'; "
                    f"{reindex_hint(self.path)}"
                )
        return counts


def open_bag(path: str | Path) -> BagReader:
    """Open a rosbag2 bag (directory with metadata.yaml, or a bare .mcap/.db3) for reading."""
    return BagReader(path)


def list_topics(path: str | Path) -> dict[str, str]:
    """topic -> message type."""
    with open_bag(path) as bag:
        return bag.topics


def read_acceleration(path: str | Path, topic: str, axis: str = "z") -> AccelSeries:
    """See :meth:`BagReader.read_acceleration`."""
    with open_bag(path) as bag:
        return bag.read_acceleration(topic, axis)


def read_series(
    path: str | Path,
    accel_topics: Sequence[str] = (),
    axis: str = "z",
    float64_topics: Sequence[str] = (),
) -> dict[str, Any]:
    """See :meth:`BagReader.read_series`."""
    with open_bag(path) as bag:
        return bag.read_series(accel_topics, axis, float64_topics)


def read_float64(path: str | Path, topic: str) -> tuple[np.ndarray, np.ndarray]:
    """See :meth:`BagReader.read_float64`."""
    with open_bag(path) as bag:
        return bag.read_float64(topic)


def iter_messages(
    path: str | Path, topics: Iterable[str] | None = None
) -> Iterator[tuple[str, str, int, bytes]]:
    """Yield (topic, msgtype, timestamp_ns, rawdata) as :meth:`BagReader.messages`. The bag is
    opened (and topics checked) at the call; it is closed when the iterator ends.
    """
    bag = open_bag(path)
    try:
        inner = bag.messages(topics)
    except BaseException:
        bag.close()
        raise

    def gen() -> Iterator[tuple[str, str, int, bytes]]:
        try:
            yield from inner
        finally:
            bag.close()

    return gen()
