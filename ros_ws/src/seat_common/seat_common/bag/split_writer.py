"""A bag being recorded, split the rosbag2 way: ONE directory ``NAME/`` with ``NAME_0.mcap``,
``NAME_1.mcap``, ... and one metadata.yaml listing every file (``ros2 bag play NAME`` and
rosbags read it as one bag). Files are named so also when nothing is split.

More: docs/modules.md (`seat_common.bag.split_writer`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from .storage_mcap import CHUNK_BYTES
from .writer import BagDirectory, check_time

MIN_CHUNK_BYTES = 64 * 1024
MIN_SPLIT_BYTES = 2 * MIN_CHUNK_BYTES  # a file holds at least one chunk and its index
MIN_SPLIT_DURATION_S = 0.1
_NS = 1_000_000_000


def _check_split(max_bytes: int, max_duration_ns: int, size_flag: str, duration_flag: str):
    if max_bytes < 0 or max_duration_ns < 0:
        raise ValueError("split limits must be >= 0")
    if 0 < max_bytes < MIN_SPLIT_BYTES:
        raise ValueError(
            f"{size_flag} {max_bytes} is too small: a storage file must hold at least one "
            f"{MIN_CHUNK_BYTES // 1024} KiB chunk and its index ({MIN_SPLIT_BYTES} bytes); "
            "smaller files would split every few messages and lose data"
        )
    if 0 < max_duration_ns < MIN_SPLIT_DURATION_S * _NS:
        raise ValueError(
            f"{duration_flag} {max_duration_ns / _NS:g} s is too short: at least "
            f"{MIN_SPLIT_DURATION_S:g} s (shorter files would split every few messages and "
            "lose data)"
        )


@dataclass(frozen=True)
class SplitPolicy:
    """Start a new storage file when the open one reached ``max_bytes`` or spans
    ``max_duration_ns`` of record time (0 = no limit).
    """

    max_bytes: int = 0
    max_duration_ns: int = 0

    def __post_init__(self) -> None:
        _check_split(int(self.max_bytes), int(self.max_duration_ns), "split size", "split duration")

    @classmethod
    def from_options(
        cls, max_bag_size: int | None, max_bag_duration_s: float | None
    ) -> SplitPolicy:
        size = int(max_bag_size or 0)
        dur = float(max_bag_duration_s or 0.0)
        if size < 0:
            raise ValueError(f"--max-bag-size must be >= 0 bytes, got {max_bag_size}")
        if not math.isfinite(dur) or dur < 0:
            raise ValueError(f"--max-bag-duration must be >= 0 s, got {max_bag_duration_s}")
        ns = int(round(dur * _NS))
        _check_split(size, ns, "--max-bag-size", "--max-bag-duration")
        return cls(size, ns)

    @property
    def active(self) -> bool:
        return bool(self.max_bytes or self.max_duration_ns)

    @property
    def chunk_bytes(self) -> int:
        """MCAP chunk size: the default, or half the file size limit."""
        return min(CHUNK_BYTES, self.max_bytes // 2) if self.max_bytes else CHUNK_BYTES

    def due(
        self, file_bytes: int, file_start_ns: int, timestamp_ns: int, file_messages: int
    ) -> bool:
        """True when the bag splits before writing a message with ``timestamp_ns``."""
        if file_messages == 0:
            return False
        if self.max_bytes and file_bytes >= self.max_bytes:
            return True
        return bool(self.max_duration_ns and timestamp_ns - file_start_ns >= self.max_duration_ns)


class RecordingBag(BagDirectory):
    """A rosbag2 bag being recorded: topics added as they are discovered, raw CDR messages
    written as they arrive, split into several storage files on request.

    ``clock`` (monotonic seconds) paces :meth:`flush_if_due`; tests pass a fake one. One
    thread writes (the recorder's executor thread).
    """

    overwrite_hint = "--overwrite"

    def __init__(
        self,
        path: str | Path,
        *,
        storage: str = "mcap",
        compression: str | None = None,
        split: SplitPolicy | None = None,
        overwrite: bool = False,
        flush_interval_s: float = 1.0,
        custom_data: Mapping[str, str] | None = None,
        clock=time.monotonic,
    ) -> None:
        if compression in ("", "none"):
            compression = None
        if compression not in (None, "zstd"):
            raise ValueError(f"compression must be 'none' or 'zstd', got {compression!r}")
        if not (math.isfinite(flush_interval_s) and flush_interval_s > 0):
            raise ValueError(f"flush interval must be > 0 s, got {flush_interval_s}")
        self.split = split or SplitPolicy()
        super().__init__(
            path,
            storage,
            compression,
            overwrite,
            custom_data=custom_data,
            chunk_bytes=self.split.chunk_bytes,
        )
        self.flush_interval_s = float(flush_interval_s)
        self._clock = clock
        self._last_flush = 0.0

    def file_name(self, index: int) -> str:
        suffix = ".mcap" if self.storage == "mcap" else ".db3"
        return f"{self.path.name}_{index}{suffix}"

    def open(self) -> RecordingBag:
        super().open()
        self._last_flush = self._clock()
        return self

    def __enter__(self) -> RecordingBag:
        return self.open()

    def __exit__(self, exc_type, exc, tb) -> Literal[False]:
        if exc_type is None:
            self.close()
        else:
            try:
                self.close()
            except Exception:
                self.abort()
        return False

    def write(self, topic: str, timestamp_ns: int, data: bytes | memoryview) -> None:
        """Write one CDR message (as received) with its record time; OSError / BagError when
        the disk refuses.
        """
        f = self._require_open()
        ts = check_time(timestamp_ns)
        stats = self._files[-1]
        if self.split.active and self.split.due(f.size(), stats.start_ns, ts, stats.message_count):
            self._roll()
        self._write(topic, ts, data)
        self.flush_if_due()

    def flush_if_due(self, now: float | None = None) -> bool:
        """Write the open MCAP chunk out / commit sqlite3 once per flush interval."""
        if self._state != "open":
            return False
        now = self._clock() if now is None else now
        if now - self._last_flush < self.flush_interval_s:
            return False
        self._last_flush = now
        self._file.flush()
        return True

    def flush(self) -> None:
        self._require_open()
        self._last_flush = self._clock()
        self._file.flush()
