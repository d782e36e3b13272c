"""The recorder's ROS shell: a node that discovers topics and writes their raw messages.

More: docs/modules.md (`seat_bringup.record_node`).
"""

from __future__ import annotations

from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

from seat_common.bag import (
    INFINITE_NS,
    BagError,
    QosSpec,
    RecordingBag,
    duration_pair,
    pair_ns,
    qos_compatible,
    subscription_qos,
)
from seat_common.bag.qos import POLICIES

from .recorder import TopicSelection, import_message_class

NODE_NAME = "record_bag"


def qos_spec_from_rclpy(q: QoSProfile) -> QosSpec:
    """A publisher's offered profile (TopicEndpointInfo.qos_profile) as plain values."""

    def name(key: str, policy) -> str:
        text = getattr(policy, "name", str(policy)).lower()
        return text if text in POLICIES[key] else "unknown"

    return QosSpec(
        history=name("history", q.history),
        depth=max(0, int(q.depth)),
        reliability=name("reliability", q.reliability),
        durability=name("durability", q.durability),
        deadline=duration_pair(q.deadline.nanoseconds),
        lifespan=duration_pair(q.lifespan.nanoseconds),
        liveliness=name("liveliness", q.liveliness),
        liveliness_lease_duration=duration_pair(q.liveliness_lease_duration.nanoseconds),
        avoid_ros_namespace_conventions=bool(q.avoid_ros_namespace_conventions),
    )


def rclpy_qos(spec: QosSpec) -> QoSProfile:
    """QosSpec -> QoSProfile for a publisher or subscription (unknown -> a sane default;
    infinite durations stay the rmw default).
    """
    history = HistoryPolicy.KEEP_ALL if spec.history == "keep_all" else HistoryPolicy.KEEP_LAST
    profile = QoSProfile(
        history=history,
        depth=max(1, int(spec.depth)),
        reliability=(
            ReliabilityPolicy.BEST_EFFORT
            if spec.reliability == "best_effort"
            else ReliabilityPolicy.RELIABLE
        ),
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL
            if spec.durability == "transient_local"
            else DurabilityPolicy.VOLATILE
        ),
    )
    if spec.liveliness == "manual_by_topic":
        profile.liveliness = LivelinessPolicy.MANUAL_BY_TOPIC
    for key in ("deadline", "lifespan", "liveliness_lease_duration"):
        ns = pair_ns(getattr(spec, key))
        if 0 < ns < INFINITE_NS:
            setattr(profile, key, Duration(nanoseconds=ns))
    return profile


class _Recorded:
    __slots__ = ("msg_class", "msgtype", "request", "subscription")

    def __init__(self, msgtype, msg_class, request, subscription):
        self.msgtype = msgtype
        self.msg_class = msg_class
        self.request = request
        self.subscription = subscription


class Recorder:
    """Records the selected topics of ``node``'s graph into an open :class:`RecordingBag`."""

    def __init__(
        self,
        node: Node,
        bag: RecordingBag,
        selection: TopicSelection,
        *,
        discovery_interval: float = 0.25,
        qos_depth: int = 1000,
        qos_overrides: dict[str, QosSpec] | None = None,
    ) -> None:
        self.node = node
        self.bag = bag
        self.selection = selection
        self.qos_depth = int(qos_depth)
        self.qos_overrides = dict(qos_overrides or {})  # topic -> the subscription's QoS
        self.recorded: dict[str, _Recorded] = {}
        self.skipped: set[str] = set()
        self.received: dict[str, int] = {}
        # messages received while the node's clock reads 0 (use_sim_time, no /clock yet):
        # written, in order, with the first valid time (or at finish), never with time 0
        self._early: list[tuple[str, bytes]] = []
        self.scan()
        # discovery and flushing run on steady time: with use_sim_time and no /clock (yet)
        # ROS-time timers would never fire
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        node.create_timer(float(discovery_interval), self.scan, clock=steady)
        node.create_timer(min(0.1, bag.flush_interval_s), bag.flush_if_due, clock=steady)

    # ------------------------------------------------------------------ discovery
    def _offers(self, topic: str) -> list[QosSpec]:
        return [
            qos_spec_from_rclpy(info.qos_profile)
            for info in self.node.get_publishers_info_by_topic(topic)
        ]

    def scan(self) -> None:
        log = self.node.get_logger()
        graph = self.node.get_topic_names_and_types()
        skip = set(self.recorded) | self.skipped
        for topic, msgtype, warning in self.selection.choose(graph, known=skip):
            offers = self._offers(topic)
            if not offers:
                continue  # only subscribers so far: wait for a publisher (and its QoS)
            try:
                msg_class = import_message_class(msgtype)
                self.bag.add_topic(topic, msgtype, offers)
            except (ValueError, BagError) as exc:
                self.skipped.add(topic)
                log.warning(f"not recording '{topic}': {exc}")
                continue
            if warning:
                log.warning(warning)
            self.received[topic] = 0
            request = self.qos_overrides.get(topic) or subscription_qos(offers, self.qos_depth)
            self._subscribe(topic, msgtype, msg_class, request)
        for topic, rec in list(self.recorded.items()):
            if topic in self.qos_overrides:
                continue  # the user's QoS, as ros2 bag keeps it
            offers = self._offers(topic)
            if any(not qos_compatible(rec.request, o) for o in offers):
                request = subscription_qos(offers, self.qos_depth)
                log.warning(
                    f"'{topic}': a publisher offers QoS the subscription cannot receive; "
                    f"re-subscribing {request.reliability}, {request.durability}"
                )
                self._take_pending(topic, rec.subscription)
                self.node.destroy_subscription(rec.subscription)
                self._subscribe(topic, rec.msgtype, rec.msg_class, request)

    def _subscribe(self, topic: str, msgtype: str, msg_class, request: QosSpec) -> None:
        sub = self.node.create_subscription(
            msg_class, topic, self._callback(topic), rclpy_qos(request), raw=True
        )
        self.recorded[topic] = _Recorded(msgtype, msg_class, request, sub)
        self.node.get_logger().info(
            f"recording '{topic}' [{msgtype}] ({request.reliability}, {request.durability})"
        )

    def _take_pending(self, topic: str, subscription) -> None:
        """Record what `subscription` has received but the executor not yet taken: destroying
        it would drop those messages. Taken as rclpy's wait_for_message takes one.
        """
        record = self._callback(topic)
        with subscription.handle:
            while True:
                taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
                if taken is None:
                    return
                record(taken[0])

    def _callback(self, topic: str):
        bag = self.bag
        clock = self.node.get_clock()
        received = self.received

        early = self._early

        def on_message(data: bytes) -> None:
            received[topic] += 1
            t = clock.now().nanoseconds
            if t <= 0:
                early.append((topic, data))
                return
            if early:
                self._write_early(t)
            bag.write(topic, t, data)

        return on_message

    def _write_early(self, t_ns: int) -> None:
        for topic, data in self._early:
            self.bag.write(topic, t_ns, data)
        self._early.clear()

    def finish(self) -> None:
        """Write what arrived before the clock was valid: with the clock's time if it is
        valid now, else (no /clock ever came) at 1 ns, in the order received.
        """
        if self._early:
            self._write_early(max(1, self.node.get_clock().now().nanoseconds))

    # ------------------------------------------------------------------ state
    @property
    def recorded_topics(self) -> dict[str, str]:
        return {t: r.msgtype for t, r in self.recorded.items()}

    @property
    def received_total(self) -> int:
        return sum(self.received.values())
