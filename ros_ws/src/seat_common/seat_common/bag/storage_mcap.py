"""One MCAP storage file, written and read with the ``mcap`` library.

More: docs/modules.md (`seat_common.bag.storage_mcap`).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from contextlib import suppress
from pathlib import Path
from typing import Any

from .errors import BagError, reason, reindex_hint
from .metadata import TopicInfo, dump_yaml
from .qos import offered_qos_yaml

CHUNK_BYTES = 1 << 20  # mcap's default chunk size (uncompressed)
METADATA_NAME = "rosbag2"  # the metadata record rosbag2 writes (key serialized_metadata)


class _Sink:
    """The stream mcap's Writer writes to: each write goes straight to the OS (no buffer
    that a SIGKILL could lose); ``on_write`` runs after every write that succeeded.
    """

    def __init__(self, path: Path) -> None:
        self._file = open(path, "xb", buffering=0)  # noqa: SIM115 (closed by close())
        self.bytes = 0
        self.on_write = None

    def write(self, data: bytes | memoryview) -> int:
        view = memoryview(data).cast("B")
        while view.nbytes:
            n = self._file.write(view)
            if not n:
                raise OSError(5, "short write")
            self.bytes += n
            view = view[n:]
        if len(data) and self.on_write is not None:
            self.on_write(len(data))
        return len(data)

    def tell(self) -> int:
        return self.bytes

    def flush(self) -> None:
        pass

    def close(self) -> None:
        self._file.close()


class _MappedFile:
    """A file opened for reading, memory-mapped: ``read`` returns views of the mapping (no
    copy; short at the end of the file, as a file's read). The mapping goes away with its
    last view.
    """

    def __init__(self, fh: Any) -> None:
        import mmap

        size = os.fstat(fh.fileno()).st_size
        self._view = memoryview(mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) if size else b"")
        self._pos = 0

    def seek(self, pos: int) -> None:
        self._pos = pos

    def read(self, n: int) -> memoryview:
        view = self._view[self._pos : self._pos + n]
        self._pos += len(view)
        return view


class McapFileWriter:
    """One MCAP file of a bag. ``zstd``: chunk compression. ``added`` counts the messages
    given, ``durable`` those in chunks already written out.
    """

    def __init__(self, path: Path, zstd: bool, chunk_bytes: int = CHUNK_BYTES) -> None:
        from mcap.writer import CompressionType, Writer

        self.path = Path(path)
        self._sink = _Sink(self.path)
        try:
            self._writer = Writer(
                self._sink,
                chunk_size=int(chunk_bytes),
                compression=CompressionType.ZSTD if zstd else CompressionType.NONE,
                enable_crcs=True,
            )
            self._writer.start(profile="ros2", library="seatvib seat_common.bag (mcap-python)")
        except BaseException:
            self._sink.close()
            raise
        self._schemas: dict[str, int] = {}
        self.added = 0
        self.durable = 0
        self._pending = 0  # bytes given since the last chunk went out
        self._ratio = 0.3 if zstd else 1.0  # written / given, of the last chunk
        self._metadata = False
        self._sink.on_write = self._written

    def _written(self, nbytes: int) -> None:
        if self._metadata:  # a metadata record: the open chunk is still open
            return
        if self._pending:
            self._ratio = max(0.01, nbytes / self._pending)
            self._pending = 0
        self.durable = self.added

    def add_topic(self, topic: TopicInfo) -> int:
        """Register the topic's schema (once per type) and channel; returns the channel id."""
        schema = self._schemas.get(topic.msgtype)
        if schema is None:
            data = topic.msgdef.encode("utf-8")
            # the Schema record goes into the open chunk too: counted as the messages are,
            # or a first chunk of a few messages and a schema reads as a ratio > 1
            self._pending += 23 + len(topic.msgtype) + len(topic.encoding) + len(data)
            schema = self._writer.register_schema(topic.msgtype, topic.encoding, data)
            self._schemas[topic.msgtype] = schema
        meta = {"offered_qos_profiles": offered_qos_yaml(topic.offers)}
        if topic.digest:
            meta["topic_type_hash"] = topic.digest
        self._pending += 25 + len(topic.name) + len(topic.serialization_format)
        self._pending += sum(8 + len(k) + len(v) for k, v in meta.items())  # Channel record
        return self._writer.register_channel(topic.name, topic.serialization_format, schema, meta)

    def add_metadata(self, doc: dict) -> None:
        """The bag information (a metadata.yaml document) as a ``rosbag2`` metadata record."""
        text = dump_yaml(doc["rosbag2_bagfile_information"])
        self._metadata = True
        try:
            self._writer.add_metadata(METADATA_NAME, {"serialized_metadata": text})
        finally:
            self._metadata = False

    def write(self, channel: int, timestamp_ns: int, data: bytes | memoryview) -> None:
        self.added += 1
        self._pending += 31 + len(data)
        self._writer.add_message(channel, timestamp_ns, data, timestamp_ns)

    def flush(self) -> None:
        """Write the open chunk out now."""
        self._writer.flush()

    def size(self) -> int:
        """Bytes on disk plus the open chunk (at the last chunk's compression ratio)."""
        return self._sink.bytes + int(self._pending * self._ratio)

    def close(self, doc: dict | None = None) -> None:
        """Finish the file (last chunk, metadata record, summary, footer)."""
        try:
            self._writer.flush()
            if doc is not None:
                self.add_metadata(doc)
            self._writer.finish()
        finally:
            self._sink.close()

    def abort(self) -> None:
        """Stop without finishing (what is on disk stays: record_bag --reindex)."""
        with suppress(OSError):
            self._sink.close()


# --------------------------------------------------------------------------------------------
# reading
# --------------------------------------------------------------------------------------------
class McapFileReader:
    """One MCAP file opened for reading: header, summary (schemas, channels, statistics,
    chunk indexes). BagError (one line, naming the file) for anything that is not a complete
    MCAP file.
    """

    def __init__(self, path: Path, bag: object) -> None:
        from mcap.reader import SeekingReader

        self.path = Path(path)
        self.bag = bag
        self._fh = open(self.path, "rb")  # noqa: SIM115 (closed by close())
        try:
            self._reader = SeekingReader(self._fh, validate_crcs=True)
            self.profile = self._reader.get_header().profile
            summary = self._reader.get_summary()
        except Exception as exc:
            self._fh.close()
            raise self.error(exc, "is not a complete MCAP file") from None
        if summary is None:  # valid but without summary: collect it in one pass
            summary = self._scan_summary()
        self.schemas = dict(summary.schemas)
        self.channels = dict(summary.channels)
        self.statistics = summary.statistics
        self.chunk_indexes = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
        self.indexed = bool(self.chunk_indexes)

    def error(self, exc: BaseException | None, what: str) -> BagError:
        why = f": {reason(exc)}" if exc is not None else ""
        return BagError(
            f"cannot read bag '{self.bag}': '{self.path.name}' {what}{why}; "
            f"{reindex_hint(self.bag)}"
        )

    def _scan_summary(self) -> Any:
        from mcap.records import Channel, Schema, Statistics
        from mcap.stream_reader import StreamReader
        from mcap.summary import Summary

        summary = Summary()
        self._fh.seek(0)
        try:
            for record in StreamReader(self._fh, validate_crcs=True).records:
                if isinstance(record, Schema):
                    summary.schemas[record.id] = record
                elif isinstance(record, Channel):
                    summary.channels[record.id] = record
                elif isinstance(record, Statistics):
                    summary.statistics = record
        except Exception as exc:
            raise self.error(exc, "is damaged") from None
        return summary

    def close(self) -> None:
        self._fh.close()

    def message_counts(self) -> dict[int, int] | None:
        """channel id -> messages, from the summary statistics (None without statistics)."""
        if self.statistics is None:
            return None
        return dict(self.statistics.channel_message_counts)

    def messages(
        self, channels: Iterable[int], start: int | None = None, stop: int | None = None
    ) -> Iterator[tuple[int, int, bytes]]:
        """(channel id, log time, data) of the channels in log-time order (ties in file
        order). A file without chunk index must be in time order (as rosbags wants it).
        """
        from mcap.reader import NonSeekingReader

        wanted = set(channels)
        topics = {self.channels[c].topic for c in wanted if c in self.channels}
        if not topics:
            return
        self._fh.seek(0)
        if self.indexed:
            found = self._reader.iter_messages(topics, starting_at=start, ending_before=stop)
        else:
            found = NonSeekingReader(self._fh, validate_crcs=True).iter_messages(
                topics, log_time_order=False, starting_at=start, ending_before=stop
            )
        last = -1
        try:
            for _, channel, message in found:
                if not self.indexed and message.log_time < last:
                    raise BagError(
                        f"cannot read bag '{self.bag}': '{self.path.name}' has no chunk index "
                        "and its messages are not in time order"
                    )
                last = message.log_time
                if channel.id in wanted:
                    yield channel.id, message.log_time, message.data
        except BagError:
            raise
        except Exception as exc:
            raise self.error(exc, "is corrupt") from None

    def chunks(
        self, channels: Iterable[int] | None = None
    ) -> Iterator[tuple[Any, memoryview | bytes, memoryview]]:
        """(chunk index, decompressed CRC-checked content, the message index records after
        the chunk) of every chunk in file order; with ``channels``, only chunks that may
        hold one of them. The file is mapped, not read: an uncompressed chunk and the index
        records are views of the mapping (valid while referenced).
        """
        from isal.isal_zlib import crc32
        from mcap.data_stream import ReadDataStream
        from mcap.records import Chunk
        from mcap.stream_reader import CRCValidationError, get_chunk_data_stream

        wanted = None if channels is None else set(channels)
        mapped = _MappedFile(self._fh)
        for index in self.chunk_indexes:
            listed = index.message_index_offsets
            if wanted is not None and listed and wanted.isdisjoint(listed):
                continue
            try:
                mapped.seek(index.chunk_start_offset + 9)  # past opcode and length
                chunk = Chunk.read(ReadDataStream(mapped))
                if chunk.compression:  # decompressed by mcap; an uncompressed one as mapped
                    stream, size = get_chunk_data_stream(chunk, validate_crc=False)
                    data = stream.read(size)
                else:
                    data = chunk.data
                if len(data) != index.uncompressed_size:
                    raise ValueError(
                        f"{len(data)} bytes where the index says {index.uncompressed_size}"
                    )
                # the chunk CRC as mcap checks it (0: not computed), with ISA-L's crc32
                if chunk.uncompressed_crc and crc32(data) != chunk.uncompressed_crc:
                    raise CRCValidationError(chunk.uncompressed_crc, crc32(data), chunk)
                mapped.seek(index.chunk_start_offset + index.chunk_length)
                message_index = mapped.read(index.message_index_length)
            except Exception as exc:
                at = index.chunk_start_offset
                crc = type(exc).__name__ == "CRCValidationError"
                what = (
                    f"is corrupt: its chunk at byte {at} fails its CRC check"
                    if crc
                    else f"has a corrupt chunk at byte {at}"
                )
                raise self.error(exc, what) from None
            yield index, data, message_index

    @staticmethod
    def chunk_messages(data: bytes | memoryview) -> list[Any]:
        """mcap's Message records of a decompressed chunk (mcap's own parser)."""
        from mcap.records import Chunk, Message
        from mcap.stream_reader import breakup_chunk

        chunk = Chunk(
            compression="",
            data=data,
            message_end_time=0,
            message_start_time=0,
            uncompressed_crc=0,
            uncompressed_size=len(data),
        )
        return [r for r in breakup_chunk(chunk) if isinstance(r, Message)]
