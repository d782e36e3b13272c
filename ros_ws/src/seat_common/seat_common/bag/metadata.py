"""rosbag2's metadata.yaml: written as version 9 (Jazzy), read back from versions 1-9."""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from io import StringIO
from pathlib import Path
from typing import Any

from .errors import BagError, reason
from .qos import QosSpec, parse_offered_qos

METADATA_VERSION = 9
ROS_DISTRO = "jazzy"
NO_TIME = 2**63 - 1


@dataclass
class FileStats:
    """One storage file of a bag (metadata.yaml ``files``)."""

    name: str
    message_count: int = 0
    start_ns: int = NO_TIME
    end_ns: int = 0

    def add(self, timestamp_ns: int) -> None:
        self.message_count += 1
        if timestamp_ns < self.start_ns:
            self.start_ns = timestamp_ns
        if timestamp_ns > self.end_ns:
            self.end_ns = timestamp_ns

    def merge_range(self, start_ns: int, end_ns: int, count: int) -> None:
        self.message_count += count
        if count:
            self.start_ns = min(self.start_ns, start_ns)
            self.end_ns = max(self.end_ns, end_ns)

    def as_dict(self) -> dict:
        start = self.start_ns if self.message_count else 0
        span = max(0, self.end_ns - start) if self.message_count else 0
        return {
            "path": self.name,
            "starting_time": {"nanoseconds_since_epoch": start},
            "duration": {"nanoseconds": span},
            "message_count": self.message_count,
        }


@dataclass
class TopicInfo:
    """One topic of a bag: type, definition, hash, offered QoS and message count."""

    name: str
    msgtype: str
    offers: list[QosSpec] = field(default_factory=list)
    digest: str = ""  # RIHS01 type hash ('' if unknown)
    msgdef: str = ""  # message definition text ('' if the bag has none)
    encoding: str = "ros2msg"  # of msgdef: ros2msg or ros2idl
    serialization_format: str = "cdr"
    count: int = 0

    def as_dict(self) -> dict:
        return {
            "topic_metadata": {
                "name": self.name,
                "type": self.msgtype,
                "serialization_format": self.serialization_format,
                "offered_qos_profiles": [o.to_dict() for o in self.offers],
                "type_description_hash": self.digest,
            },
            "message_count": self.count,
        }


@dataclass
class BagInfo:
    """What a metadata.yaml says."""

    storage: str
    files: list[str]
    topics: list[TopicInfo]
    file_stats: list[FileStats] = field(default_factory=list)
    message_count: int = 0
    start_ns: int = 0
    duration_ns: int = 0
    compression_format: str = ""
    compression_mode: str = ""
    custom_data: dict[str, str] | None = None
    ros_distro: str = ""
    version: int = METADATA_VERSION


def metadata_doc(
    storage: str,
    files: Sequence[FileStats],
    topics: Iterable[TopicInfo],
    compression_format: str = "",
    compression_mode: str = "",
    custom_data: Mapping[str, str] | None = None,
    ros_distro: str = ROS_DISTRO,
) -> dict:
    """rosbag2 metadata version 9 (what ``ros2 bag info`` prints and rosbags reads)."""
    counted = [f for f in files if f.message_count]
    start = min((f.start_ns for f in counted), default=0)
    end = max((f.end_ns for f in counted), default=0)
    total = sum(f.message_count for f in files)
    return {
        "rosbag2_bagfile_information": {
            "version": METADATA_VERSION,
            "storage_identifier": storage,
            "duration": {"nanoseconds": max(0, end - start) if total else 0},
            "starting_time": {"nanoseconds_since_epoch": start if total else 0},
            "message_count": total,
            "topics_with_message_count": [t.as_dict() for t in topics],
            "compression_format": compression_format,
            "compression_mode": compression_mode,
            "relative_file_paths": [f.name for f in files],
            "files": [f.as_dict() for f in files],
            "custom_data": dict(custom_data) if custom_data else None,
            "ros_distro": ros_distro or ROS_DISTRO,
        }
    }


def dump_yaml(doc: Any) -> str:
    from ruamel.yaml import YAML

    yaml = YAML(typ="safe")
    yaml.default_flow_style = False
    out = StringIO()
    yaml.dump(doc, out)
    return out.getvalue()


def write_metadata(bag_dir: Path, doc: dict) -> None:
    """metadata.yaml, atomically (a temporary, then rename); no temporary left on failure."""
    target = Path(bag_dir) / "metadata.yaml"
    tmp = target.with_name("metadata.yaml.tmp")
    try:
        tmp.write_text(dump_yaml(doc), encoding="utf-8")
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


def _ns(node: Any, key: str) -> int:
    value = node.get(key, 0) if isinstance(node, Mapping) else node
    return int(value or 0)


def _topic(entry: Mapping) -> TopicInfo:
    md = entry["topic_metadata"]
    offers = parse_offered_qos(md.get("offered_qos_profiles") or None)
    return TopicInfo(
        name=str(md["name"]),
        msgtype=str(md["type"]),
        offers=offers,
        digest=str(md.get("type_description_hash") or ""),
        serialization_format=str(md.get("serialization_format") or "cdr"),
        count=int(entry.get("message_count", 0)),
    )


def parse_metadata(doc: Any) -> BagInfo:
    """The ``rosbag2_bagfile_information`` of a loaded metadata.yaml (KeyError, TypeError or
    ValueError when it is not one).
    """
    info = doc["rosbag2_bagfile_information"]
    version = int(info["version"])
    if version > METADATA_VERSION:
        raise ValueError(f"metadata version {version} is newer than {METADATA_VERSION}")
    files = [str(p) for p in info.get("relative_file_paths") or []]
    stats = [
        FileStats(
            str(f["path"]),
            int(f.get("message_count", 0)),
            _ns(f.get("starting_time"), "nanoseconds_since_epoch"),
            _ns(f.get("starting_time"), "nanoseconds_since_epoch")
            + _ns(f.get("duration"), "nanoseconds"),
        )
        for f in info.get("files") or []
    ]
    custom = info.get("custom_data")
    return BagInfo(
        storage=str(info.get("storage_identifier") or ""),
        files=files,
        topics=[_topic(e) for e in info.get("topics_with_message_count") or []],
        file_stats=stats,
        message_count=int(info.get("message_count", 0)),
        start_ns=_ns(info.get("starting_time"), "nanoseconds_since_epoch"),
        duration_ns=_ns(info.get("duration"), "nanoseconds"),
        compression_format=str(info.get("compression_format") or ""),
        compression_mode=str(info.get("compression_mode") or "").lower(),
        custom_data={str(k): str(v) for k, v in custom.items()} if custom else None,
        ros_distro=str(info.get("ros_distro") or ""),
        version=version,
    )


def load_yaml(text: str) -> Any:
    from ruamel.yaml import YAML

    return YAML(typ="safe").load(text)


def read_metadata(path: str | Path) -> BagInfo:
    """metadata.yaml of a bag directory (or the file itself); BagError with the reason."""
    p = Path(path)
    meta = p / "metadata.yaml" if p.is_dir() else p
    if not meta.is_file():
        raise BagError(f"no metadata.yaml for bag '{p}'")
    try:
        return parse_metadata(load_yaml(meta.read_text(encoding="utf-8")))
    except Exception as exc:
        raise BagError(f"invalid metadata.yaml '{meta}': {reason(exc)}") from None


def bag_message_counts(path: str | Path) -> dict[str, int]:
    """topic -> message_count from metadata.yaml (``path`` is the bag dir or the yaml file)."""
    counts: dict[str, int] = {}
    for topic in read_metadata(path).topics:
        counts[topic.name] = counts.get(topic.name, 0) + topic.count
    return counts
