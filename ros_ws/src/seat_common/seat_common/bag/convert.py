"""Copying a bag message for message into a new one (another storage or compression)."""

from __future__ import annotations

from pathlib import Path

from .reader import open_bag
from .writer import BagWriter


def copy_bag(
    src: str | Path,
    dst: str | Path,
    *,
    storage: str = "mcap",
    compression: str | None = "zstd",
    overwrite: bool = False,
) -> dict[str, int]:
    """Re-write a bag (any storage the reader takes) into a new bag with the same topics,
    definitions, offered QoS, record times and custom data; returns the per-topic counts.
    ``dst`` may not overwrite ``src``; nothing is left at ``dst`` on failure.
    """
    from ..cli import check_inputs_kept
    from .errors import BagError
    from .metadata import read_metadata

    src_p = Path(src)
    check_inputs_kept({"dst": dst}, [src_p], BagError)
    with open_bag(src_p) as reader:
        custom = {}
        if src_p.is_dir() and (src_p / "metadata.yaml").is_file():
            try:
                custom = read_metadata(src_p).custom_data or {}
            except BagError:
                custom = {}
        with BagWriter(
            dst, storage=storage, compression=compression, overwrite=overwrite, remove_on_error=True
        ) as bag:
            for topic, msgtype in reader.topics.items():
                msgdef, digest = reader.message_definition(topic)
                qos = reader.offered_qos(topic) or []
                bag.add_topic(topic, msgtype, qos, msgdef=msgdef or None, rihs01=digest or None)
            for key, value in custom.items():
                bag.set_custom_data(key, value)
            for topic, _, ts, raw in reader.messages():
                bag.write_raw(topic, ts, raw)
            return bag.message_counts
