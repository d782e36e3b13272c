"""Writing rosbag2 bags (metadata version 9, Jazzy): :class:`BagDirectory`, what every
writer shares (the bag directory, topics with definitions, type hashes and offered QoS,
storage files, metadata.yaml), and :class:`BagWriter`, the one-file writer of typed series.

MCAP files go through the mcap library (storage_mcap.py), sqlite3 files through rosbag2's
schema (storage_sqlite3.py). Compression ``"zstd"``: MCAP zstd *chunk* compression (the file
stays a standard MCAP that any reader decodes; metadata says ``compression_mode: ''``, as
rosbag2's zstd storage presets) and per-message zstd for sqlite3 (``compression_mode:
message``). ``"zstd-message"`` / ``"zstd-file"`` force rosbag2's message / file compression
for either storage (then only rosbag2 and rosbags read the files).
"""

from __future__ import annotations

import heapq
import operator
import shutil
import sqlite3
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import suppress
from pathlib import Path
from types import TracebackType
from typing import Any, Literal

import numpy as np

from . import records
from .compression import compress_file, compress_message
from .errors import BagError, reason, reindex_hint
from .metadata import FileStats, TopicInfo, metadata_doc, write_metadata
from .qos import QosSpec, resolve_qos
from .records import FLOAT64, IMU, JOINT_STATE, message_definition
from .storage_mcap import CHUNK_BYTES, McapFileWriter
from .storage_sqlite3 import Sqlite3FileWriter

COMPRESSIONS = (None, "zstd", "zstd-message", "zstd-file")
_BAG_SUFFIXES = {".mcap", ".db3", ".zstd", ".tmp", ".db3-journal", ".db3-wal", ".db3-shm"}


def is_bag_dir(path: Path) -> bool:
    """A directory holding only rosbag2 files (metadata.yaml, storage files) - or nothing."""
    if not path.is_dir():
        return False
    for entry in path.iterdir():
        if not entry.is_file():
            return False
        if entry.name != "metadata.yaml" and not any(entry.name.endswith(s) for s in _BAG_SUFFIXES):
            return False
    return True


def remove_bag(path: str | Path) -> bool:
    """Delete a (possibly partial) bag directory or bare .mcap/.db3 file.

    Returns False when nothing was there. Refuses (BagError) to delete a directory holding
    anything but rosbag2 files, so a mistyped output path cannot wipe unrelated data.
    """
    p = Path(path)
    if not p.exists() and not p.is_symlink():
        return False
    try:
        if p.is_file() and p.suffix in {".mcap", ".db3"}:
            p.unlink()
            return True
        if not is_bag_dir(p) or p.is_symlink():
            raise BagError(f"refusing to remove '{p}': not a rosbag2 bag directory")
        shutil.rmtree(p)
    except OSError as exc:
        raise BagError(f"cannot remove bag '{p}': {reason(exc)}") from None
    return True


def check_time(timestamp_ns: Any) -> int:
    if isinstance(timestamp_ns, float | np.floating) or not isinstance(
        timestamp_ns, int | np.integer
    ):
        raise ValueError(f"timestamp_ns must be integer nanoseconds, got {timestamp_ns!r}")
    value = int(timestamp_ns)
    if value < 0:
        raise ValueError(f"timestamp_ns must be >= 0, got {value}")
    return value


class BagDirectory:
    """A bag directory being written: topics added, raw CDR messages written, storage files
    opened by :meth:`_open_file` (named by :meth:`file_name`), metadata.yaml at close.
    Not thread-safe.
    """

    overwrite_hint = "overwrite"

    def __init__(
        self,
        path: str | Path,
        storage: str = "mcap",
        compression: str | None = None,
        overwrite: bool = False,
        *,
        custom_data: Mapping[str, str] | None = None,
        chunk_bytes: int = CHUNK_BYTES,
    ) -> None:
        if storage not in ("mcap", "sqlite3"):
            raise ValueError(f"storage must be 'mcap' or 'sqlite3', got {storage!r}")
        compression = None if compression in ("", "none") else compression
        if compression not in COMPRESSIONS:
            raise ValueError(
                "compression must be None, 'zstd', 'zstd-message' or 'zstd-file', "
                f"got {compression!r}"
            )
        self.path = Path(path)
        self.storage = storage
        self.compression = compression
        self.overwrite = bool(overwrite)
        self.custom_data = dict(custom_data or {})
        self.chunk_bytes = int(chunk_bytes)
        self._topics: dict[str, TopicInfo] = {}
        self._channels: dict[str, int] = {}  # topic -> id in the open file
        self._files: list[FileStats] = []
        self._file: Any = None
        self._durable_before = 0  # messages in files already closed
        self._state = "new"

    # -- lifecycle ---------------------------------------------------------------------------
    def file_name(self, index: int) -> str:
        suffix = ".mcap" if self.storage == "mcap" else ".db3"
        return f"{self.path.name}{suffix}"

    def open(self):
        """Create the bag directory and its first storage file; BagError (one line) if the
        path exists (without overwrite) or cannot be created. Nothing is left on failure.
        """
        if self._state != "new":
            raise BagError(f"bag '{self.path}' was already opened")
        p = self.path
        if p.exists() or p.is_symlink():
            if not self.overwrite:
                raise BagError(
                    f"output '{p}' already exists (use {self.overwrite_hint} to replace it)"
                )
            if not is_bag_dir(p) or p.is_symlink():
                raise BagError(f"refusing to overwrite '{p}': not a rosbag2 bag directory")
            remove_bag(p)
        created: list[Path] = []
        parent = p.parent if str(p.parent) else Path(".")
        try:
            for d in reversed([d for d in (parent, *parent.parents) if not d.exists()]):
                d.mkdir()
                created.append(d)
            p.mkdir(mode=0o755)
            created.append(p)
            self._open_file()
        except (OSError, sqlite3.Error) as exc:
            self._abort_file()
            if p in created:
                for f in p.iterdir():
                    with suppress(OSError):
                        f.unlink()
            for d in reversed(created):
                with suppress(OSError):
                    d.rmdir()
            filename = getattr(exc, "filename", None)
            where = f" ({filename})" if filename else ""
            raise BagError(f"cannot create bag '{p}': {reason(exc)}{where}") from None
        self._state = "open"
        return self

    def _open_file(self) -> None:
        name = self.file_name(len(self._files))
        if self.storage == "mcap":
            zstd = self.compression == "zstd"
            self._file = McapFileWriter(self.path / name, zstd, self.chunk_bytes)
        else:
            self._file = Sqlite3FileWriter(self.path / name)
        self._files.append(FileStats(name))
        self._channels = {t.name: self._file.add_topic(t) for t in self._topics.values()}
        if self.custom_data:
            self._file.add_metadata(self._doc())

    def _close_file(self) -> None:
        f = self._file
        f.close(self._doc())  # if this raises, the file stays open for abort()
        self._file = None
        self._durable_before += f.added
        if self.compression == "zstd-file":
            stats = self._files[-1]
            compress_file(self.path / stats.name)
            stats.name += ".zstd"

    def _roll(self) -> None:
        """Finish the open storage file and start the next one."""
        self._close_file()
        self._open_file()

    def _abort_file(self) -> None:
        f, self._file = self._file, None
        if f is not None:
            f.abort()

    def _doc(self) -> dict:
        mode = {"zstd-message": "message", "zstd-file": "file"}.get(self.compression, "")
        if self.compression == "zstd" and self.storage == "sqlite3":
            mode = "message"
        return metadata_doc(
            self.storage,
            self._files,
            self._topics.values(),
            "zstd" if mode else "",
            mode,
            self.custom_data,
        )

    def close(self) -> list[Path]:
        """Finish the open storage file and write metadata.yaml; returns the storage files.
        Idempotent; BagError if the disk refuses (what is written stays: reindex).
        """
        if self._state != "open":
            return self.files
        self._state = "closed"
        try:
            self._close_file()
            write_metadata(self.path, self._doc())
        except Exception as exc:
            self._abort_file()
            raise BagError(
                f"cannot finish bag '{self.path}': {reason(exc)}; {reindex_hint(self.path)}"
            ) from None
        return self.files

    def abort(self) -> None:
        """Stop writing without metadata (the files stay as written)."""
        if self._state == "open":
            self._state = "closed"
            self._abort_file()

    def _require_open(self) -> Any:
        if self._state != "open":
            raise BagError(f"bag '{self.path}' is not open for writing")
        return self._file

    # -- topics ------------------------------------------------------------------------------
    def add_topic(
        self,
        name: str,
        msgtype: str,
        qos: str | QosSpec | Sequence[QosSpec] = "reliable",
        *,
        msgdef: str | None = None,
        rihs01: str | None = None,
    ) -> None:
        """Register a topic with its message definition and offered QoS.

        ``qos``: a preset (``"sensor_data"``, ``"reliable"``, ``"transient_local"``), raw
        offered_qos_profiles YAML (as :meth:`BagReader.offered_qos` returns), a QosSpec or a
        list of them (the publishers' offers; may be empty). ``msgdef``/``rihs01`` are only
        needed for types outside the Jazzy typestore.
        """
        self._require_open()
        if not isinstance(name, str) or not name.startswith("/") or name.endswith("/"):
            raise BagError(f"topic name {name!r} must be absolute, e.g. '/seat/floor/imu'")
        if name in self._topics:
            raise BagError(f"topic '{name}' was already added")
        offers = resolve_qos(qos)
        if msgdef is None or rihs01 is None:
            known_def, known_hash = message_definition(msgtype)
            msgdef = known_def if msgdef is None else msgdef
            rihs01 = known_hash if rihs01 is None else rihs01
        idl = msgdef.startswith("=" * 80 + "\nIDL: ")
        topic = TopicInfo(name, msgtype, offers, rihs01, msgdef, "ros2idl" if idl else "ros2msg")
        try:
            channel = self._file.add_topic(topic)
        except Exception as exc:
            raise BagError(f"cannot add topic '{name}' to '{self.path}': {reason(exc)}") from None
        self._topics[name] = topic
        self._channels[name] = channel

    def set_custom_data(self, key: str, value: str) -> None:
        """A string key/value for metadata.yaml ``custom_data`` (also stored in the open
        storage file at once, so a reindex after a crash keeps it).
        """
        self._require_open()
        self.custom_data[str(key)] = str(value)
        self._file.add_metadata(self._doc())

    @property
    def topics(self) -> dict[str, str]:
        """Registered topics -> message type."""
        return {name: t.msgtype for name, t in self._topics.items()}

    def offers(self, topic: str) -> list[QosSpec]:
        return list(self._topics[topic].offers)

    # -- writing -----------------------------------------------------------------------------
    def _write(self, topic: str, timestamp_ns: int, data: bytes | memoryview) -> None:
        """One CDR message with its record time (checked by the caller)."""
        channel = self._channels.get(topic)
        if channel is None:
            self._require_open()
            raise BagError(f"topic '{topic}' was not added to bag '{self.path}'")
        if self.compression == "zstd-message" or (
            self.compression == "zstd" and self.storage == "sqlite3"
        ):
            data = compress_message(data)
        self._file.write(channel, timestamp_ns, data)
        self._files[-1].add(timestamp_ns)
        self._topics[topic].count += 1

    def write_raw(self, topic: str, timestamp_ns: int, data: bytes | memoryview) -> None:
        """Write an already CDR-serialised message (recorder / player / bag filters)."""
        self._require_open()
        self._write(topic, check_time(timestamp_ns), data)

    def flush(self) -> None:
        """Write the open chunk out / commit now."""
        self._require_open().flush()

    # -- state -------------------------------------------------------------------------------
    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written so far per topic."""
        return {name: t.count for name, t in self._topics.items()}

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self._topics.values())

    @property
    def durable_count(self) -> int:
        """Messages on disk: in closed files, closed chunks, committed transactions (what a
        reindex recovers after a crash now).
        """
        return self._durable_before + (self._file.durable if self._file is not None else 0)

    @property
    def files(self) -> list[Path]:
        return [self.path / f.name for f in self._files]


class BagWriter(BagDirectory):
    """Write a rosbag2 bag with one storage file ``<name>.mcap|.db3``.

    Use as a context manager::

        with BagWriter("out/run1", storage="mcap") as bag:
            bag.add_topic("/seat/floor/imu", IMU, qos="sensor_data")
            bag.write_imu_series("/seat/floor/imu", stamps_ns, accel_z, "floor_imu")

    ``overwrite`` removes an existing bag at ``path`` first (only a rosbag2 directory is
    ever removed); ``remove_on_error``: if the ``with`` block raises, delete the bag instead
    of finalising it. Leaving the block otherwise closes the bag and writes metadata.yaml,
    also when an exception is propagating (a stopped recorder leaves a complete bag).
    """

    def __init__(self, *args, remove_on_error: bool = False, **kwargs) -> None:
        """path, storage, compression, overwrite (and the keywords) as BagDirectory."""
        super().__init__(*args, **kwargs)
        self.remove_on_error = bool(remove_on_error)

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> Literal[False]:
        if exc_type is not None and self.remove_on_error:
            self.abort()
            with suppress(Exception):
                remove_bag(self.path)
            return False
        if exc_type is None:
            self.close()
        else:
            try:
                self.close()
            except BagError:
                self.abort()
        return False

    @property
    def typestore(self) -> Any:
        """The rosbags ROS 2 Jazzy typestore used for definitions and serialisation."""
        return records.typestore()

    def _topic_for(self, topic: str, msgtype: str | None = None, qos: Any = None) -> None:
        """Check ``topic`` was added (with ``msgtype``: add it if new, QoS sensor_data for
        Imu, reliable otherwise).
        """
        t = self._topics.get(topic)
        if t is None:
            if msgtype is None:
                self._require_open()
                raise BagError(f"topic '{topic}' was not added to bag '{self.path}'")
            self.add_topic(topic, msgtype, qos or ("sensor_data" if msgtype == IMU else "reliable"))
        elif msgtype is not None and t.msgtype != msgtype:
            raise BagError(f"topic '{topic}' has type {t.msgtype}, not {msgtype}")

    def write(self, topic: str, timestamp_ns: int, msg: object) -> None:
        """Serialise a rosbags message object (of the topic's type) and write it."""
        self._require_open()
        self._topic_for(topic)
        msgtype = self._topics[topic].msgtype
        try:
            data = records.typestore().serialize_cdr(msg, msgtype, little_endian=True)
        except Exception as exc:
            raise BagError(
                f"cannot serialise message for '{topic}' as {msgtype}: {reason(exc)}"
            ) from None
        self._write(topic, check_time(timestamp_ns), data)

    def write_records(self, topic: str, stream: Iterable[tuple[int, bytes | memoryview]]) -> int:
        """Write (timestamp_ns, CDR bytes) records to one added topic; returns the count."""
        self._require_open()
        self._topic_for(topic)
        count = 0
        for ts, data in stream:
            self._write(topic, ts, data)
            count += 1
        return count

    def write_interleaved(
        self, streams: Mapping[str, Iterable[tuple[int, bytes | memoryview]]]
    ) -> int:
        """Write several record streams merged in timestamp order (ties keep ``streams``
        order), so the file is in time order. Every topic must be added first; each stream
        must be in non-decreasing time.
        """
        self._require_open()
        for topic in streams:
            self._topic_for(topic)
        tagged = [_tag(topic, stream) for topic, stream in streams.items()]
        count = 0
        for ts, topic, data in heapq.merge(*tagged, key=operator.itemgetter(0)):
            self._write(topic, ts, data)
            count += 1
        return count

    def write_imu_series(self, topic: str, *args, qos: Any = None, **kwargs) -> int:
        """Write sensor_msgs/msg/Imu samples, the arguments after ``topic`` those of
        :func:`records.imu_records` (stamps_ns, accel_z_mps2, frame_id, accel_xy, ...); adds
        the topic if new (default QoS ``sensor_data``). Returns the number written.
        """
        stream = records.imu_records(*args, **kwargs)
        self._topic_for(topic, IMU, qos)
        return self.write_records(topic, stream)

    def write_float64_series(self, topic: str, stamps_ns: Any, values: Any, *, qos=None) -> int:
        """Write std_msgs/msg/Float64 samples; adds the topic if new (default QoS reliable)."""
        stream = records.float64_records(stamps_ns, values)
        self._topic_for(topic, FLOAT64, qos)
        return self.write_records(topic, stream)

    def write_joint_states(self, topic: str, *args, qos: Any = None, **kwargs) -> int:
        """Write sensor_msgs/msg/JointState samples, the arguments after ``topic`` those of
        :func:`records.joint_state_records` (stamps_ns, names, position, velocity, effort:
        arrays (n, len(names)) or None; frame_id); adds the topic if new.
        """
        stream = records.joint_state_records(*args, **kwargs)
        self._topic_for(topic, JOINT_STATE, qos)
        return self.write_records(topic, stream)


def _tag(topic: str, stream: Iterable[tuple[int, Any]]) -> Iterator[tuple[int, str, Any]]:
    for ts, data in stream:
        yield ts, topic, data
