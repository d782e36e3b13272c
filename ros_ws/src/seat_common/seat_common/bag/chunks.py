"""Where the messages of one MCAP chunk are, for the bulk decoders (numpy, no per-message
Python).

The chunk's message index (the records after it, which rosbag2, rosbags and mcap's Writer
write) lists every message's offset. It is outside the chunk CRC, so it is trusted only
when it describes the CRC-checked chunk exactly: every listed record is a message of that
channel at that log time, and the records it lists, plus non-message records (schemas,
channels) between them, tile the chunk from its first byte to its last. Otherwise None: the
caller reads the chunk through mcap's own record parser.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Any

import numpy as np

from .records import at

MESSAGE_OPCODE = 0x05
MESSAGE_INDEX_OPCODE = 0x07
RECORD = np.dtype([("opcode", "u1"), ("length", "<u8")])  # every MCAP record starts so
MESSAGE = np.dtype(
    [
        *RECORD.descr,
        ("channel", "<u2"),
        ("sequence", "<u4"),
        ("log_time", "<u8"),
        ("publish_time", "<u8"),
    ]
)
INDEX = np.dtype(RECORD.descr + [("channel", "<u2"), ("entries_bytes", "<u4")])
ENTRY = np.dtype([("log_time", "<u8"), ("offset", "<u8")])
_INDEX_HEAD = struct.Struct("<BQHI")  # INDEX as one struct


@dataclass
class MessageTable:
    """The messages of a chunk in file order: channel id, log time, and where each message's
    data lies in the decompressed chunk.
    """

    channel: np.ndarray  # uint16
    log_time: np.ndarray  # int64 ns
    start: np.ndarray  # int64, offset of the message data
    size: np.ndarray  # int64, bytes of message data


def _index_entries(index_records: bytes | memoryview, offsets: dict[int, int], base: int):
    """(channel ids, log times, offsets) of the chunk's message index entries, channel after
    channel; None if the message index records are malformed.
    """
    channels, entries = [], []
    for channel, where in offsets.items():
        o = where - base
        if o < 0 or o + INDEX.itemsize > len(index_records):
            return None
        opcode, length, listed, nbytes = _INDEX_HEAD.unpack_from(index_records, o)
        if (
            opcode != MESSAGE_INDEX_OPCODE
            or listed != channel
            or nbytes % ENTRY.itemsize
            or length != 6 + nbytes
            or o + INDEX.itemsize + nbytes > len(index_records)
        ):
            return None
        n = nbytes // ENTRY.itemsize  # (log_time, offset) pairs of u8, read as flat u8
        entries.append(np.frombuffer(index_records, "<u8", 2 * n, o + INDEX.itemsize))
        channels.append(np.full(n, channel, np.uint16))
    if not entries:
        return None
    pairs = (entries[0] if len(entries) == 1 else np.concatenate(entries)).reshape(-1, 2)
    ids = channels[0] if len(channels) == 1 else np.concatenate(channels)
    return ids, pairs[:, 0], pairs[:, 1]


def _gaps_hold_no_messages(data: bytes, ends: np.ndarray, starts: np.ndarray) -> bool:
    """Every gap [ends[i], starts[i]) is whole non-message records."""
    for a, b in zip(ends.tolist(), starts.tolist(), strict=True):
        while a < b:
            if a + RECORD.itemsize > b:
                return False
            head = np.frombuffer(data, RECORD, 1, a)[0]
            if head["opcode"] == MESSAGE_OPCODE:
                return False
            a += RECORD.itemsize + int(head["length"])
        if a != b:
            return False
    return True


def message_table(data: Any, index_records: Any, chunk_index: Any) -> MessageTable | None:
    """The messages of the decompressed chunk ``data`` as its message index lists them
    (``chunk_index``: mcap's ChunkIndex), or None if the index does not describe the chunk
    exactly.
    """
    found = _index_entries(
        index_records,
        chunk_index.message_index_offsets,
        chunk_index.chunk_start_offset + chunk_index.chunk_length,
    )
    if found is None:
        return None
    channel, log_time, offset = found
    offset = offset.astype(np.int64)
    order = np.argsort(offset, kind="stable")
    offset, channel, log_time = offset[order], channel[order], log_time[order]
    size = len(data)
    if offset[0] < 0 or offset[-1] + MESSAGE.itemsize > size or np.any(np.diff(offset) <= 0):
        return None
    head = at(data, MESSAGE, offset)
    length = head["length"]
    if (
        np.any(head["opcode"] != MESSAGE_OPCODE)
        or np.any(head["channel"] != channel)
        or np.any(head["log_time"] != log_time)
        or np.any(length < MESSAGE.itemsize - RECORD.itemsize)
        or np.any(length > size)
    ):
        return None
    end = offset + RECORD.itemsize + length.astype(np.int64)
    between = offset[1:] - end[:-1]  # bytes from each message to the next
    if end[-1] > size or np.any(between < 0):
        return None
    gap = between != 0
    if offset[0] or end[-1] != size or gap.any():  # records other than messages in between
        ends = np.concatenate([[0], end[:-1][gap], [end[-1]]])
        starts = np.concatenate([[offset[0]], offset[1:][gap], [size]])
        if not _gaps_hold_no_messages(data, ends, starts):
            return None
    return MessageTable(
        channel=channel,
        log_time=log_time.astype(np.int64),
        start=offset + MESSAGE.itemsize,
        size=length.astype(np.int64) - (MESSAGE.itemsize - RECORD.itemsize),
    )
