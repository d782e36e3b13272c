"""The two ways a bag's storage is read: MCAP files with the ``mcap`` library (chunk CRCs
checked, whole chunks decoded in bulk), and everything else with rosbags' AnyReader
(sqlite3, rosbag2 message/file compression). Both give the same messages in the same
order: per storage file, in log-time order (ties in file order), files one after another.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from contextlib import suppress
from pathlib import Path
from typing import Any

import numpy as np

from . import records
from .chunks import message_table
from .errors import BagError, reason, reindex_hint
from .metadata import BagInfo, TopicInfo
from .qos import QosSpec, parse_offered_qos
from .storage_mcap import McapFileReader


class Storage:
    """What BagReader needs of a storage: topics, times, messages, bulk collection."""

    bag: Path
    topics: list[TopicInfo]
    start_ns: int
    end_ns: int

    def messages(self, topics: Sequence[str], start=None, stop=None) -> Iterator[tuple]:
        raise NotImplementedError

    def collect(self, collectors: dict[str, Any]) -> None:
        raise NotImplementedError

    def verify(self) -> dict[str, int]:
        raise NotImplementedError

    def deserialize(self, raw: bytes | memoryview, msgtype: str) -> Any:
        store = self.typestore
        try:
            return store.deserialize_cdr(raw, msgtype)
        except Exception as exc:
            raise BagError(f"cannot decode {msgtype} from '{self.bag}': {reason(exc)}") from None

    @property
    def typestore(self) -> Any:
        raise NotImplementedError

    def close(self) -> None:
        pass


# --------------------------------------------------------------------------------------------
# MCAP, with the mcap library
# --------------------------------------------------------------------------------------------
class McapStorage(Storage):
    """The MCAP files of a bag (``info`` from metadata.yaml, None for a bare file)."""

    def __init__(self, bag: Path, files: Sequence[Path], info: BagInfo | None) -> None:
        self.bag = bag
        self.files: list[McapFileReader] = []
        try:
            for f in files:
                if not f.is_file():
                    raise BagError(f"cannot read bag '{bag}': storage file '{f.name}' is missing")
                self.files.append(McapFileReader(f, bag))
        except BaseException:
            self.close()
            raise
        self._typestore: Any = None
        self.topics = self._topics(info)
        types = {t.name: t.msgtype for t in self.topics}
        # per file: channel id -> topic, for the channels of the bag's topics
        self.channels = [
            {
                cid: ch.topic
                for cid, ch in f.channels.items()
                if types.get(ch.topic) == _schema_name(f, ch)
            }
            for f in self.files
        ]
        if info is not None and info.message_count:
            self.start_ns, self.end_ns = info.start_ns, info.start_ns + info.duration_ns
        else:
            stats = [
                f.statistics for f in self.files if f.statistics and f.statistics.message_count
            ]
            self.start_ns = min((s.message_start_time for s in stats), default=0)
            self.end_ns = max((s.message_end_time for s in stats), default=0)

    def _topics(self, info: BagInfo | None) -> list[TopicInfo]:
        found: dict[str, TopicInfo] = {}
        for f in self.files:
            counts = f.message_counts() or {}
            for cid, ch in sorted(f.channels.items()):
                schema = f.schemas.get(ch.schema_id)
                t = found.get(ch.topic)
                if t is None:
                    t = found[ch.topic] = TopicInfo(
                        ch.topic,
                        _schema_name(f, ch),
                        digest=ch.metadata.get("topic_type_hash", ""),
                        msgdef=schema.data.decode("utf-8") if schema else "",
                        encoding=schema.encoding if schema else "",
                        serialization_format=ch.message_encoding,
                    )
                    if info is None:  # else metadata.yaml has them, already parsed
                        text = ch.metadata.get("offered_qos_profiles")
                        try:
                            t.offers = parse_offered_qos(text)
                        except ValueError as exc:
                            raise BagError(f"cannot read bag '{self.bag}': {exc}") from None
                t.count += counts.get(cid, 0)
        if info is None:
            return list(found.values())
        for t in info.topics:  # metadata.yaml decides; definitions come from the files
            stored = found.get(t.name)
            if stored is not None and stored.msgtype == t.msgtype:
                t.msgdef, t.encoding = stored.msgdef, stored.encoding
        return info.topics

    @property
    def typestore(self) -> Any:
        if self._typestore is None:
            self._typestore = _typestore_of(self.topics, self.bag)
        return self._typestore

    def _wanted(self, i: int, topics: Iterable[str]) -> dict[int, str]:
        names = set(topics)
        return {cid: t for cid, t in self.channels[i].items() if t in names}

    def messages(self, topics, start=None, stop=None):
        for i, f in enumerate(self.files):
            chans = self._wanted(i, topics)
            for cid, ts, data in f.messages(chans, start, stop):
                yield chans[cid], ts, data

    def collect(self, collectors: dict[str, Any]) -> None:
        for i, f in enumerate(self.files):
            chans = self._wanted(i, collectors)
            if not chans:
                continue
            for c in collectors.values():
                c.begin_file()
            if f.indexed:
                for index, data, index_records in f.chunks(chans):
                    self._collect_chunk(data, index_records, index, chans, collectors)
            else:
                for cid, ts, raw in f.messages(chans):
                    collectors[chans[cid]].add(ts, raw)
            for c in collectors.values():
                c.end_file()

    @staticmethod
    def _collect_chunk(data, index_records, index, chans, collectors) -> None:
        table = message_table(data, index_records, index)
        if table is None:  # the index does not describe the chunk: mcap's parser
            for m in McapFileReader.chunk_messages(data):
                if m.channel_id in chans:
                    collectors[chans[m.channel_id]].add(m.log_time, m.data)
            return
        buf = np.frombuffer(data, np.uint8)
        by_topic: dict[str, list[int]] = {}
        for cid, topic in chans.items():
            by_topic.setdefault(topic, []).append(cid)
        for topic, cids in by_topic.items():
            sel = np.isin(table.channel, cids) if len(cids) > 1 else table.channel == cids[0]
            if sel.any():
                collectors[topic].add_block(
                    data, buf, table.log_time[sel], table.start[sel], table.size[sel]
                )

    def verify(self) -> dict[str, int]:
        """Read every chunk (CRC, decompression, message index) and count per topic."""
        counts = {t.name: 0 for t in self.topics}
        for i, f in enumerate(self.files):
            chans = self.channels[i]
            if not f.indexed:
                for cid, _, _ in f.messages(chans):
                    counts[chans[cid]] += 1
                continue
            for index, data, index_records in f.chunks(chans):
                table = message_table(data, index_records, index)
                ids = (
                    [m.channel_id for m in f.chunk_messages(data)]
                    if table is None
                    else table.channel
                )
                found, n = np.unique(np.asarray(ids, dtype=np.int64), return_counts=True)
                for cid, k in zip(found.tolist(), n.tolist(), strict=True):
                    if cid in chans:
                        counts[chans[cid]] += k
        return counts

    def close(self) -> None:
        for f in self.files:
            with suppress(Exception):
                f.close()


def _schema_name(f: McapFileReader, channel: Any) -> str:
    schema = f.schemas.get(channel.schema_id)
    return schema.name if schema is not None else ""


def _typestore_of(topics: Sequence[TopicInfo], bag: Path) -> Any:
    """A typestore of the bag's own definitions (the Jazzy one if it has none), each stored
    type hash checked, as rosbags' AnyReader builds it.
    """
    from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore

    types: dict[str, Any] = {}
    try:
        for t in topics:
            if not t.msgdef:
                continue
            if t.encoding == "ros2idl":
                sep = "=" * 80 + "\n"
                parts = t.msgdef.split(sep)[1:] if t.msgdef.startswith(sep) else [t.msgdef]
                for part in parts:
                    types.update(
                        get_types_from_idl(
                            part.split("\n", 1)[1] if part.startswith("IDL: ") else part
                        )
                    )
            else:
                types.update(get_types_from_msg(t.msgdef, t.msgtype))
        if not types:
            return records.typestore()
        store = get_typestore(Stores.EMPTY)
        store.register(types)
    except Exception as exc:
        raise BagError(f"cannot read the message definitions of '{bag}': {reason(exc)}") from None
    for t in topics:
        if t.msgdef and t.digest and store.hash_rihs01(t.msgtype) != t.digest:
            raise BagError(f"bag '{bag}': {t.msgtype} does not match its type hash {t.digest}")
    return store


# --------------------------------------------------------------------------------------------
# anything else, with rosbags
# --------------------------------------------------------------------------------------------
class RosbagsStorage(Storage):
    """A bag (or a bare .db3) read by rosbags' AnyReader."""

    def __init__(self, bag: Path, target: Path) -> None:
        from rosbags.highlevel import AnyReader

        self.bag = bag
        try:
            reader = AnyReader([target], default_typestore=records.typestore())
            reader.open()
        except Exception as exc:
            raise BagError(f"cannot read bag '{bag}': {reason(exc)}") from None
        self._reader = reader
        self._conns: dict[str, list[Any]] = {}
        for conn in reader.connections:
            self._conns.setdefault(conn.topic, []).append(conn)
        self.topics = [
            TopicInfo(
                topic,
                conns[0].msgtype,
                offers=[
                    QosSpec.from_rosbags(q)
                    for q in getattr(conns[0].ext, "offered_qos_profiles", None) or []
                ],
                digest=conns[0].digest or "",
                msgdef=conns[0].msgdef.data,
                encoding="ros2idl" if conns[0].msgdef.format.name == "IDL" else "ros2msg",
                count=sum(c.msgcount for c in conns),
            )
            for topic, conns in sorted(self._conns.items())
        ]
        has = bool(reader.message_count)
        self.start_ns = int(reader.start_time) if has else 0
        self.end_ns = int(reader.end_time) - 1 if has else 0

    @property
    def typestore(self) -> Any:
        return self._reader.typestore

    def messages(self, topics, start=None, stop=None):
        conns = [c for t in topics for c in self._conns.get(t, [])]
        if not conns:
            return
        try:
            for c, ts, raw in self._reader.messages(connections=conns, start=start, stop=stop):
                yield c.topic, ts, raw
        except BagError:
            raise
        except Exception as exc:
            raise BagError(
                f"cannot read bag '{self.bag}': {reason(exc)}; {reindex_hint(self.bag)}"
            ) from None

    def collect(self, collectors: dict[str, Any]) -> None:
        for c in collectors.values():
            c.begin_file()
        for topic, ts, raw in self.messages(list(collectors)):
            collectors[topic].add(ts, raw)
        for c in collectors.values():
            c.end_file(sort=False)

    def verify(self) -> dict[str, int]:
        counts = {t.name: 0 for t in self.topics}
        for topic, _, _ in self.messages(list(counts)):
            counts[topic] += 1
        return counts

    def close(self) -> None:
        with suppress(Exception):
            self._reader.close()
