"""Core of ``record_bag`` (no rclpy): which topics to record and their message classes.

The ROS shell (record_node.py, cli_record_bag.py) discovers topics and hands the raw CDR
bytes of every message to seat_common.bag.RecordingBag (the split writer); the bag layer
(QoS model, writing, reindex) is seat_common.bag.
"""

from __future__ import annotations

import importlib
import re
import time
from collections.abc import Iterable, Sequence
from typing import Any

from seat_common.topics import DEFAULT_NAMESPACE

__all__ = [
    "ANALYZER_TOPICS",
    "DEFAULT_NAMESPACE",
    "GLOBAL_TOPICS",
    "SIMULATOR_TOPICS",
    "TopicSelection",
    "absolute_topic",
    "default_bag_name",
    "default_topics",
    "import_message_class",
]

# INTERFACES.md: the simulator's and the analyzer's topics, relative to the namespace
SIMULATOR_TOPICS = ("floor/imu", "cushion/imu", "joint_states", "excitation/frequency")
ANALYZER_TOPICS = (
    "transmissibility",
    "transmissibility/peak",
    "transmissibility/resonance_frequency",
    "seat_value",
)
GLOBAL_TOPICS = ("/diagnostics",)


def default_topics(namespace: str = DEFAULT_NAMESPACE) -> list[str]:
    """The simulator's and the analyzer's topics of INTERFACES.md, and /diagnostics."""
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    return [f"{ns}/{t}" for t in (*SIMULATOR_TOPICS, *ANALYZER_TOPICS)] + list(GLOBAL_TOPICS)


_NAME_RE = re.compile(r"^(/[A-Za-z_~{][A-Za-z0-9_{}]*)+$|^/$")


def absolute_topic(name: str) -> str:
    """'/a/b' as is, 'a/b' -> '/a/b'; ValueError for anything that is no topic name."""
    text = str(name).strip()
    if not text.startswith("/"):
        text = "/" + text
    if text == "/" or not _NAME_RE.match(text) or "//" in text or text.endswith("/"):
        raise ValueError(f"invalid topic name {name!r}")
    return text


class TopicSelection:
    """Which graph topics to record: an explicit list, a regex and/or all; minus an exclude
    regex. Hidden topics (a name part starting with '_') only when listed or included.
    """

    def __init__(
        self,
        topics: Iterable[str] = (),
        *,
        all_topics: bool = False,
        regex: str | None = None,
        exclude: str | None = None,
        include_hidden: bool = False,
    ) -> None:
        self.topics = [absolute_topic(t) for t in topics]
        self.all_topics = bool(all_topics)
        self.regex = _compile(regex, "--regex")
        self.exclude = _compile(exclude, "--exclude-regex")
        self.include_hidden = bool(include_hidden)
        if not (self.topics or self.all_topics or self.regex):
            raise ValueError("nothing to record: give topics, a regex or all")

    def matches(self, name: str) -> bool:
        if self.exclude is not None and self.exclude.search(name):
            return False
        if name in self.topics:
            return True
        hidden = any(part.startswith("_") for part in name.split("/"))
        if hidden and not self.include_hidden:
            return False
        return self.all_topics or bool(self.regex is not None and self.regex.search(name))

    def choose(
        self, graph: Iterable[tuple[str, Sequence[str]]], known: Iterable[str] = ()
    ) -> list[tuple[str, str, str]]:
        """New topics to subscribe: [(topic, type, warning or '')] from the graph's
        (name, types) list; a topic with several types records the first (as rosbag2).
        """
        done = set(known)
        out = []
        for name, types in sorted(graph):
            if name in done or not types or not self.matches(name):
                continue
            types = list(types)
            warning = ""
            if len(types) > 1:
                warning = (
                    f"topic '{name}' has several types ({', '.join(types)}); recording {types[0]}"
                )
            out.append((name, types[0], warning))
        return out

    def missing(self, recorded: Iterable[str]) -> list[str]:
        """Explicitly requested topics not recorded (yet)."""
        have = set(recorded)
        return [t for t in self.topics if t not in have]


def _compile(pattern: str | None, what: str) -> re.Pattern | None:
    if pattern in (None, ""):
        return None
    try:
        return re.compile(pattern)
    except re.error as exc:
        raise ValueError(f"{what} {pattern!r} is not a valid regular expression: {exc}") from None


def default_bag_name(now: float | None = None) -> str:
    """rosbag2's default output name, rosbag2_YYYY_MM_DD-HH_MM_SS."""
    return time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S", time.localtime(now))


def import_message_class(msgtype: str) -> Any:
    """'pkg/msg/Name' (or 'pkg/Name') -> the Python class pkg.msg.Name; ValueError if not
    importable.
    """
    parts = str(msgtype).split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"invalid message type {msgtype!r} (expected pkg/msg/Name)")
    pkg, sub, name = parts
    try:
        module = importlib.import_module(f"{pkg}.{sub}")
        return getattr(module, name)
    except (ImportError, AttributeError) as exc:
        text = " ".join(str(exc).split()) or type(exc).__name__
        raise ValueError(f"message type '{msgtype}' is not available here ({text})") from None
