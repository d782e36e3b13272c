"""``record_bag --reindex``: rebuild a bag's metadata.yaml from its storage files (after a
crash or kill -9 of the recorder), recovering damaged MCAP files.

MCAP files are read record by record with mcap's StreamReader. A complete file whose
chunks all pass their CRC is only read; any other (truncated, unfinished, a chunk that fails
its CRC or does not decompress) is rewritten as a complete MCAP file with every intact
chunk's messages, its definitions and offered QoS (same compression), and the summary says
what was dropped. sqlite3 files keep every committed transaction. The bag's custom_data and
ros_distro come from the old metadata.yaml, else from the ``rosbag2`` metadata records the
writer stored in its files.
"""

from __future__ import annotations

import os
import re
import sqlite3
from contextlib import suppress
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import BagError, reason
from .metadata import (
    ROS_DISTRO,
    FileStats,
    TopicInfo,
    load_yaml,
    metadata_doc,
    parse_metadata,
    write_metadata,
)
from .qos import parse_offered_qos
from .storage_mcap import METADATA_NAME, McapFileWriter

_ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"


@dataclass
class ReindexResult:
    path: Path
    storage: str
    files: list[str]
    message_count: int
    counts: dict[str, int]
    repaired: dict[str, int] = field(default_factory=dict)  # file -> bytes dropped
    recovered: dict[str, int] = field(default_factory=dict)  # file -> messages recovered
    damaged: dict[str, int] = field(default_factory=dict)  # file -> damaged chunks dropped

    def summary(self) -> str:
        text = (
            f"{self.path}: {self.message_count} messages in {len(self.files)} "
            f"{self.storage} file(s)"
        )
        for name, dropped in self.repaired.items():
            text += f"; repaired {name} ({self.recovered.get(name, 0)} messages recovered"
            if self.damaged.get(name):
                text += f", {self.damaged[name]} damaged chunk(s) dropped"
            text += f", {dropped} trailing bytes dropped)"
        return text


@dataclass
class _Bag:
    """What the files of a bag say, gathered file by file."""

    topics: dict[str, TopicInfo] = field(default_factory=dict)
    stats: list[FileStats] = field(default_factory=list)
    custom_data: dict[str, str] | None = None
    ros_distro: str = ""

    def topic(self, info: TopicInfo) -> TopicInfo:
        return self.topics.setdefault(info.name, info)

    def note_metadata(self, text: str | None) -> None:
        """A ``rosbag2`` serialized_metadata record (the last one wins)."""
        try:
            doc = load_yaml(text or "")
            custom = doc.get("custom_data")
            self.custom_data = {str(k): str(v) for k, v in custom.items()} if custom else None
            self.ros_distro = str(doc.get("ros_distro") or self.ros_distro)
        except Exception:
            pass


def _split_index(path: Path) -> tuple:
    m = re.search(r"_(\d+)$", path.stem)
    return (path.stem[: m.start()] if m else path.stem, int(m.group(1)) if m else -1, path.name)


def reindex(path: str | Path) -> ReindexResult:
    """Rebuild a bag's metadata.yaml (``ros2 bag reindex``); BagError with a one-line reason."""
    p = Path(path)
    if not p.is_dir():
        raise BagError(f"bag directory not found: '{p}'")
    mcaps = sorted(p.glob("*.mcap"), key=_split_index)
    dbs = sorted(p.glob("*.db3"), key=_split_index)
    if mcaps and dbs:
        raise BagError(f"'{p}' holds both .mcap and .db3 files; not one bag")
    if not mcaps and not dbs:
        zipped = sorted(p.glob("*.zstd"))
        hint = " (file-compressed: decompress the .zstd first)" if zipped else ""
        raise BagError(f"no .mcap or .db3 storage files in '{p}'{hint}")
    old = _old_metadata(p)
    try:
        if mcaps:
            bag, result = _Bag(), ReindexResult(p, "mcap", [f.name for f in mcaps], 0, {})
            for file in mcaps:
                _reindex_mcap_file(file, bag, result)
            compression = ("", "")
        else:
            bag, result = _Bag(), ReindexResult(p, "sqlite3", [f.name for f in dbs], 0, {})
            zipped = [_reindex_sqlite_file(file, bag) for file in dbs]
            compression = ("zstd", "message") if any(zipped) else ("", "")
    except BagError:
        raise
    except (OSError, sqlite3.Error, ValueError) as exc:
        raise BagError(f"cannot reindex '{p}': {reason(exc)}") from None
    if old is not None:
        bag.custom_data, bag.ros_distro = old.custom_data, old.ros_distro or bag.ros_distro
        if old.storage == result.storage and old.compression_mode:
            compression = (old.compression_format, old.compression_mode)
    doc = metadata_doc(
        result.storage,
        bag.stats,
        bag.topics.values(),
        *compression,
        custom_data=bag.custom_data,
        ros_distro=bag.ros_distro or ROS_DISTRO,
    )
    write_metadata(p, doc)
    result.counts = {name: t.count for name, t in bag.topics.items()}
    result.message_count = sum(result.counts.values())
    return result


def _old_metadata(p: Path):
    try:
        return parse_metadata(load_yaml((p / "metadata.yaml").read_text(encoding="utf-8")))
    except Exception:
        return None


# --------------------------------------------------------------------------------------------
# MCAP
# --------------------------------------------------------------------------------------------
@dataclass
class _Scan:
    """One pass over an MCAP file with mcap's StreamReader."""

    complete: bool = False  # footer and closing magic read
    damaged: int = 0  # chunks failing their CRC or decompression
    good_end: int = 0  # file offset after the last intact record
    compression: str = ""
    statistics: Any = None
    schemas: dict = field(default_factory=dict)
    channels: dict = field(default_factory=dict)


def _readable(fh, scan: _Scan):
    """mcap's records of the file up to the first unreadable one (a truncated record,
    garbage after a crash: ``scan.complete`` False then).
    """
    from mcap.stream_reader import StreamReader

    fh.seek(0)
    records = StreamReader(fh, emit_chunks=True).records
    while True:
        try:
            record = next(records)
        except StopIteration:
            return
        except Exception:
            scan.complete = False
            return
        yield record


def _records(fh, scan: _Scan, on_chunk_data=None, on_message=None):
    """Walk the file's readable records; chunks are checked (CRC, decompression) and, if
    intact, broken up for ``on_message`` (whose errors propagate).
    """
    from mcap.records import Channel, Chunk, Footer, Message, Metadata, Schema, Statistics
    from mcap.stream_reader import breakup_chunk, get_chunk_data_stream

    for record in _readable(fh, scan):
        if isinstance(record, Chunk):
            try:
                get_chunk_data_stream(record, validate_crc=True)
                inner = breakup_chunk(record) if on_message else []
            except Exception:
                scan.damaged += 1
                scan.good_end = fh.tell()
                continue
            scan.compression = scan.compression or record.compression
            for r in inner:
                _note(scan, r, on_message)
        elif isinstance(record, Schema | Channel | Message):
            _note(scan, record, on_message)
        elif isinstance(record, Statistics):
            scan.statistics = record
        elif isinstance(record, Metadata) and record.name == METADATA_NAME and on_chunk_data:
            on_chunk_data(record.metadata.get("serialized_metadata"))
        elif isinstance(record, Footer):
            scan.good_end = fh.tell()
            scan.complete = True  # unless the closing magic is missing (_readable)
            continue
        scan.good_end = fh.tell()


def _note(scan: _Scan, record, on_message) -> None:
    from mcap.records import Channel, Schema

    if isinstance(record, Schema):
        scan.schemas[record.id] = record
    elif isinstance(record, Channel):
        scan.channels[record.id] = record
    elif on_message is not None:
        on_message(record)


def _topic_of(scan: _Scan, channel) -> TopicInfo:
    from .records import message_definition

    schema = scan.schemas.get(channel.schema_id)
    name = schema.name if schema else ""
    digest = channel.metadata.get("topic_type_hash", "")
    if not digest:
        with suppress(BagError):
            digest = message_definition(name)[1]
    return TopicInfo(
        channel.topic,
        name,
        offers=parse_offered_qos(channel.metadata.get("offered_qos_profiles")),
        digest=digest,
        msgdef=schema.data.decode("utf-8") if schema else "",
        encoding=schema.encoding if schema else "ros2msg",
        serialization_format=channel.message_encoding,
    )


def _reindex_mcap_file(file: Path, bag: _Bag, result: ReindexResult) -> None:
    from mcap.writer import MCAP0_MAGIC

    with open(file, "rb") as fh:
        head = fh.read(len(MCAP0_MAGIC))
        scan = _Scan(good_end=len(head))
        if head != MCAP0_MAGIC and not (
            len(head) < len(MCAP0_MAGIC) and MCAP0_MAGIC.startswith(head)
        ):
            raise BagError(f"'{file}' is not an MCAP file (bad magic)")
        if head == MCAP0_MAGIC:  # (else killed while creating the file: nothing in it)
            _records(fh, scan, on_chunk_data=bag.note_metadata)
    counts = scan.statistics.channel_message_counts if scan.statistics is not None else None
    if (
        scan.complete
        and not scan.damaged
        and counts is not None
        and all(cid in scan.channels for cid in counts)
    ):
        stats = FileStats(file.name)
        s = scan.statistics
        stats.merge_range(s.message_start_time, s.message_end_time, s.message_count)
        for cid, channel in sorted(scan.channels.items()):
            bag.topic(_topic_of(scan, channel)).count += counts.get(cid, 0)
        bag.stats.append(stats)
        return
    stats, n, dropped = _rewrite(file, scan, bag)
    bag.stats.append(stats)
    result.repaired[file.name] = dropped
    result.recovered[file.name] = n
    result.damaged[file.name] = scan.damaged


def _rewrite(file: Path, first: _Scan, bag: _Bag) -> tuple[FileStats, int, int]:
    """Write the intact part of ``file`` as a complete MCAP file in its place: (file stats,
    messages recovered, bytes dropped at the end).
    """
    tmp = file.with_name(file.name + ".reindex.tmp")
    tmp.unlink(missing_ok=True)
    size = file.stat().st_size
    stats = FileStats(file.name)
    scan = _Scan(schemas=dict(first.schemas), channels=dict(first.channels))
    out = McapFileWriter(tmp, zstd=first.compression == "zstd")
    ids: dict[int, int] = {}  # channel id in the old file -> in the new one

    def channel(cid: int) -> int:
        if cid not in ids:
            topic = bag.topic(_topic_of(scan, scan.channels[cid]))
            ids[cid] = out.add_topic(topic)
        return ids[cid]

    def on_message(m) -> None:
        if m.channel_id in scan.channels:
            out.write(channel(m.channel_id), m.log_time, m.data)
            bag.topics[scan.channels[m.channel_id].topic].count += 1
            stats.add(m.log_time)

    try:
        with open(file, "rb") as fh:
            _records(fh, scan, on_message=on_message)
        for cid in scan.channels:  # topics without recovered messages stay listed
            channel(cid)
        doc = metadata_doc("mcap", [stats], [], custom_data=bag.custom_data)
        out.close(doc)
        os.replace(tmp, file)
    except BaseException:
        out.abort()
        tmp.unlink(missing_ok=True)
        raise
    return stats, stats.message_count, max(0, size - first.good_end)


# --------------------------------------------------------------------------------------------
# sqlite3
# --------------------------------------------------------------------------------------------
def _reindex_sqlite_file(file: Path, bag: _Bag) -> bool:
    """Add one db3 file's topics and counts to ``bag``; True if its messages are zstd."""
    conn = sqlite3.connect(f"file:{file}", uri=True)  # rolls a hot journal back
    try:
        defs = {}
        with suppress(sqlite3.Error):
            for ttype, enc, text in conn.execute(
                "SELECT topic_type, encoding, encoded_message_definition FROM message_definitions"
            ):
                defs[ttype] = (enc, text)
        with suppress(sqlite3.Error):
            row = conn.execute("SELECT metadata FROM metadata ORDER BY id DESC LIMIT 1").fetchone()
            if row is not None:
                bag.note_metadata(row[0])
        cols = [r[1] for r in conn.execute("PRAGMA table_info(topics)")]
        hashed = "type_description_hash" in cols
        rows = conn.execute(
            "SELECT id, name, type, serialization_format, offered_qos_profiles"
            + (", type_description_hash" if hashed else "")
            + " FROM topics"
        ).fetchall()
        per = {
            tid: (n, lo, hi)
            for tid, n, lo, hi in conn.execute(
                "SELECT topic_id, COUNT(*), MIN(timestamp), MAX(timestamp) FROM messages "
                "GROUP BY topic_id"
            )
        }
        first = conn.execute("SELECT data FROM messages LIMIT 1").fetchone()
    finally:
        conn.close()
    stats = FileStats(file.name)
    for row in rows:
        tid, name, ttype, sfmt, qos_text = row[:5]
        n, lo, hi = per.get(tid, (0, 0, 0))
        stats.merge_range(lo, hi, n)
        enc, text = defs.get(ttype, ("ros2msg", ""))
        digest = row[5] if hashed else ""
        if not digest:
            from .records import message_definition

            with suppress(BagError):
                digest = message_definition(ttype)[1]
        info = TopicInfo(name, ttype, parse_offered_qos(qos_text), digest, text, enc, sfmt or "cdr")
        bag.topic(info).count += n
    bag.stats.append(stats)
    return first is not None and bytes(first[0][:4]) == _ZSTD_MAGIC
