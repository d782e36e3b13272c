"""`--qos-profile-overrides-path` of record_bag / play_bag, as `ros2 bag` reads it: a YAML
mapping of topic -> QoS policies (history, depth, reliability, durability, deadline, lifespan,
liveliness, liveliness_lease_duration as {sec, nsec}); a policy not given is the ROS default.
"""

from __future__ import annotations

from pathlib import Path

from seat_common.bag import QosSpec
from seat_common.bag.qos import INFINITE, KEYS, qos_from_mapping
from seat_common.cli import add_number
from seat_common.params_file import load_yaml

_DEFAULTS = {
    "history": "keep_last",
    "depth": 10,
    "reliability": "reliable",
    "durability": "volatile",
    "deadline": {"sec": INFINITE[0], "nsec": INFINITE[1]},
    "lifespan": {"sec": INFINITE[0], "nsec": INFINITE[1]},
    "liveliness": "automatic",
    "liveliness_lease_duration": {"sec": INFINITE[0], "nsec": INFINITE[1]},
    "avoid_ros_namespace_conventions": False,
}


def add_qos_arguments(group, endpoint: str, verb: str, depth: int, depth_help: str) -> None:
    """ros2 bag's QoS flags of record_bag / play_bag: --qos-profile-overrides-path (the QoS
    of each `endpoint`, as `ros2 bag <verb>`) and --qos-depth (default `depth`).
    """
    group.add_argument(
        "--qos-profile-overrides-path",
        metavar="FILE",
        help=f"YAML: topic -> QoS profile of {endpoint} (as ros2 bag {verb})",
    )
    add_number(group, "--qos-depth", "-", 1, depth_help, integer=True, default=depth)


def load_qos_overrides(path: str | Path | None) -> dict[str, QosSpec]:
    """topic -> QosSpec from an overrides file (None: no overrides); ValueError naming the
    file and the topic.
    """
    if not path:
        return {}
    doc = load_yaml(path, "QoS overrides file")
    if not isinstance(doc, dict):
        raise ValueError(f"QoS overrides file {path} must map topic names to QoS profiles")
    out = {}
    for topic, policies in doc.items():
        where = f"QoS overrides file {path}, topic '{topic}'"
        if not isinstance(policies, dict):
            raise ValueError(f"{where}: must be a mapping of QoS policies")
        unknown = set(policies) - set(KEYS)
        if unknown:
            raise ValueError(f"{where}: unknown QoS keys {', '.join(sorted(map(str, unknown)))}")
        try:
            out[str(topic)] = qos_from_mapping({**_DEFAULTS, **policies}, strict=True)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
    return out
