"""The one QoS model of the bag layer: `QosSpec`, the offered_qos_profiles text rosbag2
stores (metadata v9, Jazzy), presets, and rosbag2's recording and playback rules.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

INFINITE_NS = 2**63 - 1
INFINITE = (9223372036, 854775807)  # RMW_DURATION_INFINITE as rosbag2 writes it
_NS = 1_000_000_000

# policy -> names in rmw enum order (metadata v8 stored the integers)
POLICIES: dict[str, tuple[str, ...]] = {
    "history": ("system_default", "keep_last", "keep_all", "unknown"),
    "reliability": ("system_default", "reliable", "best_effort", "unknown", "best_available"),
    "durability": ("system_default", "transient_local", "volatile", "unknown", "best_available"),
    "liveliness": (
        "system_default",
        "automatic",
        "manual_by_node",
        "manual_by_topic",
        "unknown",
        "best_available",
    ),
}
DURATIONS = ("deadline", "lifespan", "liveliness_lease_duration")
KEYS = (
    "history",
    "depth",
    "reliability",
    "durability",
    "deadline",
    "lifespan",
    "liveliness",
    "liveliness_lease_duration",
    "avoid_ros_namespace_conventions",
)


def duration_pair(ns: int | None) -> tuple[int, int]:
    """Nanoseconds -> (sec, nsec) as rosbag2 stores a QoS duration (infinite -> INFINITE)."""
    if ns is None or ns >= INFINITE_NS or ns < 0:
        return INFINITE
    return divmod(int(ns), _NS)


def pair_ns(pair: tuple[int, int]) -> int:
    """(sec, nsec) -> nanoseconds; INFINITE (or more) -> INFINITE_NS."""
    value = int(pair[0]) * _NS + int(pair[1])
    return INFINITE_NS if value >= INFINITE_NS else value


@dataclass(frozen=True)
class QosSpec:
    """One QoS profile as plain values (lower-case policy names as in metadata.yaml)."""

    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline: tuple[int, int] = INFINITE
    lifespan: tuple[int, int] = INFINITE
    liveliness: str = "automatic"
    liveliness_lease_duration: tuple[int, int] = INFINITE
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        for key, choices in POLICIES.items():
            if getattr(self, key) not in choices:
                raise ValueError(
                    f"invalid QoS {key} {getattr(self, key)!r}; choose from {list(choices)}"
                )
        if isinstance(self.depth, bool) or not isinstance(self.depth, int) or self.depth < 0:
            raise ValueError(f"invalid QoS depth {self.depth!r}")
        for key in DURATIONS:
            value = getattr(self, key)
            if not (len(value) == 2 and all(isinstance(v, int) and v >= 0 for v in value)):
                raise ValueError(f"QoS {key} must be (sec, nsec) integers >= 0, got {value!r}")
            object.__setattr__(self, key, (int(value[0]), int(value[1])))

    def to_dict(self) -> dict:
        """The metadata v9 mapping (what ``ros2 bag play`` parses)."""
        out: dict[str, Any] = {}
        for key in KEYS:
            value = getattr(self, key)
            out[key] = {"sec": value[0], "nsec": value[1]} if key in DURATIONS else value
        return out

    @classmethod
    def from_rosbags(cls, q: Any) -> QosSpec:
        """From a rosbags ``Qos`` (what rosbags' readers return)."""
        return cls(
            history=q.history.name.lower(),
            depth=int(q.depth),
            reliability=q.reliability.name.lower(),
            durability=q.durability.name.lower(),
            deadline=tuple(q.deadline),
            lifespan=tuple(q.lifespan),
            liveliness=q.liveliness.name.lower(),
            liveliness_lease_duration=tuple(q.liveliness_lease_duration),
            avoid_ros_namespace_conventions=bool(q.avoid_ros_namespace_conventions),
        )


def offered_qos_yaml(profiles: Sequence[QosSpec]) -> str:
    """offered_qos_profiles as rosbag2 writes it into MCAP channels and db3 topics: a YAML
    list of mappings ('' for none).
    """
    lines: list[str] = []
    for p in profiles:
        for i, key in enumerate(KEYS):
            lead = "- " if i == 0 else "  "
            value = getattr(p, key)
            if key in DURATIONS:
                lines += [f"{lead}{key}:", f"    sec: {value[0]}", f"    nsec: {value[1]}"]
            elif isinstance(value, bool):
                lines.append(f"{lead}{key}: {'true' if value else 'false'}")
            else:
                lines.append(f"{lead}{key}: {value}")
    return "\n".join(lines)


def qos_profile_yaml(**policies: Any) -> str:
    """One offered profile (``QosSpec`` keywords) as offered_qos_profiles YAML."""
    return offered_qos_yaml([QosSpec(**policies)])


def sensor_data_qos(depth: int = 5) -> QosSpec:
    """rclpy ``qos_profile_sensor_data``: best effort, volatile, keep last 5."""
    return QosSpec(reliability="best_effort", depth=depth)


def reliable_qos(depth: int = 10) -> QosSpec:
    """The rclpy default profile: reliable, volatile, keep last 10."""
    return QosSpec(depth=depth)


def transient_local_qos(depth: int = 1) -> QosSpec:
    """Latched topics: reliable, transient local, keep last 1."""
    return QosSpec(durability="transient_local", depth=depth)


QOS_PRESETS: dict[str, QosSpec] = {
    "sensor_data": sensor_data_qos(),
    "reliable": reliable_qos(),
    "transient_local": transient_local_qos(),
}


def _policy(key: str, value: Any, strict: bool) -> str:
    choices = POLICIES[key]
    if isinstance(value, int) and not isinstance(value, bool) and 0 <= value < len(choices):
        return choices[value]
    if isinstance(value, str) and value.lower() in choices:
        return value.lower()
    if strict:
        raise ValueError(f"invalid QoS {key} {value!r}")
    return "unknown"


def _duration(key: str, value: Any, strict: bool) -> tuple[int, int]:
    if isinstance(value, Mapping):
        sec, nsec = value.get("sec"), value.get("nsec")
        if all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in (sec, nsec)):
            return sec, nsec
    if strict:
        raise ValueError(f"QoS {key} must be a mapping with integer sec and nsec")
    return INFINITE


def qos_from_mapping(item: Any, strict: bool = True) -> QosSpec:
    """One profile mapping (metadata v9 names or v8 integers) -> QosSpec. ``strict``: every
    key present and valid (ValueError); else what is missing or unknown reads as unknown /
    infinite, as rosbag2 reads it.
    """
    if not isinstance(item, Mapping):
        raise ValueError(f"a QoS profile must be a mapping, got {item!r}")
    if strict and (missing := [k for k in KEYS if k not in item]):
        raise ValueError(f"QoS profile lacks {', '.join(missing)}")
    depth = item.get("depth", 0)
    if isinstance(depth, bool) or not isinstance(depth, int) or depth < 0:
        if strict:
            raise ValueError(f"invalid QoS depth {depth!r}")
        depth = 0
    return QosSpec(
        history=_policy("history", item.get("history"), strict),
        depth=depth,
        reliability=_policy("reliability", item.get("reliability"), strict),
        durability=_policy("durability", item.get("durability"), strict),
        deadline=_duration("deadline", item.get("deadline"), strict),
        lifespan=_duration("lifespan", item.get("lifespan"), strict),
        liveliness=_policy("liveliness", item.get("liveliness"), strict),
        liveliness_lease_duration=_duration(
            "liveliness_lease_duration", item.get("liveliness_lease_duration"), strict
        ),
        avoid_ros_namespace_conventions=bool(item.get("avoid_ros_namespace_conventions", False)),
    )


def parse_offered_qos(profiles: str | Sequence[Any] | None, strict: bool = False) -> list[QosSpec]:
    """offered_qos_profiles (YAML text, or the list metadata v9 holds) -> QosSpec list;
    '' or None -> []. ValueError with the reason.
    """
    if profiles is None or (isinstance(profiles, str) and not profiles.strip()):
        return []
    items: Any = profiles
    if isinstance(profiles, str):
        from ruamel.yaml import YAML
        from ruamel.yaml.error import YAMLError

        try:
            items = YAML(typ="safe").load(profiles)
        except YAMLError as exc:
            text = " ".join(str(exc).split())
            raise ValueError(f"offered_qos_profiles is not valid YAML: {text}") from None
    if not isinstance(items, list):
        raise ValueError("offered_qos_profiles must be a YAML list of profiles")
    return [qos_from_mapping(item, strict) for item in items]


def resolve_qos(qos: str | QosSpec | Sequence[QosSpec]) -> list[QosSpec]:
    """What a writer is given as a topic's offered QoS: a preset name, offered_qos_profiles
    YAML, one QosSpec or a list of them (possibly empty). ValueError if none of these.
    """
    if isinstance(qos, QosSpec):
        return [qos]
    if isinstance(qos, str):
        if qos in QOS_PRESETS:
            return [QOS_PRESETS[qos]]
        profiles = parse_offered_qos(qos, strict=True)
        if not profiles:
            raise ValueError(f"qos {qos!r} is neither a preset {sorted(QOS_PRESETS)} nor YAML")
        return profiles
    profiles = list(qos)
    if not all(isinstance(p, QosSpec) for p in profiles):
        raise ValueError(f"qos must be a preset {sorted(QOS_PRESETS)}, YAML or QosSpec values")
    return profiles


# --------------------------------------------------------------------------------------------
# rosbag2's rules for a recorder's subscription and a player's publisher
# --------------------------------------------------------------------------------------------
def subscription_qos(offers: Sequence[QosSpec], depth: int = 1000) -> QosSpec:
    """What a recorder requests so it matches every offer (rosbag2's adaptation): reliable
    only if every publisher is reliable (else best effort), transient local only if every
    publisher is transient local (else volatile); keep last ``depth``.
    """
    reliable = all(o.reliability == "reliable" for o in offers)
    transient = bool(offers) and all(o.durability == "transient_local" for o in offers)
    return QosSpec(
        history="keep_last",
        depth=max(1, int(depth)),
        reliability="reliable" if reliable else "best_effort",
        durability="transient_local" if transient else "volatile",
    )


def qos_compatible(request: QosSpec, offer: QosSpec) -> bool:
    """True when a subscription with ``request`` receives from a publisher with ``offer``."""
    if request.reliability == "reliable" and offer.reliability == "best_effort":
        return False
    return not (request.durability == "transient_local" and offer.durability == "volatile")


def playback_qos(offers: Sequence[QosSpec], default_depth: int = 100) -> QosSpec:
    """What a player offers for a topic recorded with ``offers`` (rosbag2's rule): reliable
    unless a recorded publisher was best effort, transient local if every recorded publisher
    was; keep last the largest recorded depth (``default_depth`` for volatile topics when the
    depth is unknown - the graph reports 0 -, 1 for transient local ones); deadline, lifespan
    and liveliness as recorded when all publishers agree.
    """
    if not offers:
        return QosSpec(depth=default_depth)
    reliable = all(o.reliability != "best_effort" for o in offers)
    transient = all(o.durability == "transient_local" for o in offers)
    depth = max(int(o.depth) for o in offers)
    if depth <= 0:
        depth = 1 if transient else default_depth
    first = offers[0]
    timing = (first.deadline, first.lifespan, first.liveliness, first.liveliness_lease_duration)
    same = all(
        (o.deadline, o.lifespan, o.liveliness, o.liveliness_lease_duration) == timing
        for o in offers
    )
    liveliness = (
        first.liveliness
        if same and first.liveliness in ("automatic", "manual_by_topic")
        else "automatic"
    )
    return QosSpec(
        history="keep_last",
        depth=depth,
        reliability="reliable" if reliable else "best_effort",
        durability="transient_local" if transient else "volatile",
        deadline=first.deadline if same else INFINITE,
        lifespan=first.lifespan if same else INFINITE,
        liveliness=liveliness,
        liveliness_lease_duration=first.liveliness_lease_duration if same else INFINITE,
    )
