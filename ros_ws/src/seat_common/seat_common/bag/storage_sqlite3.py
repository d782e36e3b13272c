"""One sqlite3 storage file written in rosbag2's schema (version 4, Jazzy); bags in it are read
back with rosbags. ``flush`` commits: a killed writer keeps every committed message.
"""

from __future__ import annotations

import sqlite3
from contextlib import suppress
from pathlib import Path

from .metadata import METADATA_VERSION, ROS_DISTRO, TopicInfo, dump_yaml
from .qos import offered_qos_yaml

SCHEMA = f"""
CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL,
  metadata TEXT NOT NULL);
CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
  serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL,
  type_description_hash TEXT NOT NULL);
CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL,
  encoding TEXT NOT NULL, encoded_message_definition TEXT NOT NULL,
  type_description_hash TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
  timestamp INTEGER NOT NULL, data BLOB NOT NULL);
CREATE INDEX timestamp_idx ON messages (timestamp ASC);
INSERT INTO schema(schema_version, ros_distro) VALUES (4, '{ROS_DISTRO}');
"""
PAGE_OVERHEAD = 32768  # an empty rosbag2 db3 file
ROW_OVERHEAD = 40  # bytes per message row beyond its data (estimate, for splitting)


class Sqlite3FileWriter:
    """One db3 file of a bag; ``added`` messages given, ``durable`` those committed."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise FileExistsError(17, "File exists", str(self.path))
        self._conn = sqlite3.connect(f"file:{self.path}", uri=True)
        try:
            self._conn.executescript(SCHEMA)
        except BaseException:
            self._conn.close()
            raise
        self._types: set[str] = set()
        self._topics = 0
        self._bytes = 0
        self.added = 0
        self.durable = 0

    def add_topic(self, topic: TopicInfo) -> int:
        if topic.msgtype not in self._types:
            self._conn.execute(
                "INSERT INTO message_definitions (topic_type, encoding, "
                "encoded_message_definition, type_description_hash) VALUES (?, ?, ?, ?)",
                (topic.msgtype, topic.encoding, topic.msgdef, topic.digest),
            )
            self._types.add(topic.msgtype)
        self._topics += 1
        self._conn.execute(
            "INSERT INTO topics VALUES (?, ?, ?, ?, ?, ?)",
            (
                self._topics,
                topic.name,
                topic.msgtype,
                topic.serialization_format,
                offered_qos_yaml(topic.offers),
                topic.digest,
            ),
        )
        return self._topics

    def add_metadata(self, doc: dict) -> None:
        self._conn.execute(
            "INSERT INTO metadata (metadata_version, metadata) VALUES (?, ?)",
            (METADATA_VERSION, dump_yaml(doc["rosbag2_bagfile_information"])),
        )

    def write(self, topic_id: int, timestamp_ns: int, data: bytes | memoryview) -> None:
        self._conn.execute(
            "INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)",
            (topic_id, timestamp_ns, bytes(data)),
        )
        self.added += 1
        self._bytes += len(data) + ROW_OVERHEAD

    def flush(self) -> None:
        self._conn.commit()
        self.durable = self.added

    def size(self) -> int:
        return PAGE_OVERHEAD + self._bytes

    def close(self, doc: dict | None = None) -> None:
        try:
            if doc is not None:
                self.add_metadata(doc)
            self.flush()
        finally:
            self._conn.close()

    def abort(self) -> None:
        with suppress(sqlite3.Error):
            self._conn.close()
