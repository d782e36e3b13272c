"""`play_bag`: publish a rosbag2 bag's topics with their recorded timing.

More: docs/modules.md (`seat_bringup.cli_play_bag`).
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import replace

from seat_common.bag import BagError, open_bag
from seat_common.cli import (
    CliError,
    CliParser,
    StagedOutputs,
    StopFlag,
    add_number,
    print_error,
    split_ros_args,
)

from . import player
from .qos_overrides import add_qos_arguments, load_qos_overrides
from .recorder import TopicSelection, import_message_class

PROG = "play_bag"
NODE_NAME = "play_bag"


def build_parser() -> CliParser:
    p = CliParser(
        prog=PROG,
        description="Publish a rosbag2 bag's topics with their recorded timing and QoS.",
        epilog="ROS arguments go after --ros-args.",
    )
    p.add_argument("bag", help="bag directory (or a .mcap/.db3 file)")
    p.add_argument("--topics", nargs="+", metavar="TOPIC", help="play only these topics")
    p.add_argument(
        "-e", "--regex", metavar="REGEX", help="play the topics matching REGEX (and --topics)"
    )
    p.add_argument(
        "-x", "--exclude-regex", metavar="REGEX", help="do not play topics matching REGEX"
    )
    p.add_argument(
        "-m",
        "--remap",
        action="extend",
        nargs="+",
        default=[],
        metavar="FROM:=TO",
        help="publish bag topic FROM as TO (several, repeatable)",
    )
    add_qos_arguments(
        p, "its publisher", "play", 100, "publisher depth when the recording does not say"
    )
    add_number(p, ("-r", "--rate"), "1", 0, "playback speed factor", strict=True, default=1.0)
    add_number(p, "--start-offset", "s", 0, "start S seconds into the bag", default=0.0)
    p.add_argument("-l", "--loop", action="store_true", help="play again and again")
    clock = "publish /clock at HZ with the bag time, for use_sim_time consumers"
    const = player.DEFAULT_CLOCK_HZ
    add_number(p, "--clock", "Hz", 0, clock, strict=True, nargs="?", const=const)
    p.add_argument(
        "--restamp",
        action="store_true",
        help="set header stamps to the publish time (system time, or the /clock time with --clock)",
    )
    delay = "wait S seconds after creating the publishers (discovery)"
    add_number(p, ("-d", "--delay"), "s", 0, delay, default=0.0)
    wait = (
        "first wait (up to S s) until every played topic has a subscriber "
        "(then 0.2 s more for discovery to settle)"
    )
    add_number(p, "--wait-for-subscribers", "s", 0, wait, nargs="?", const=10.0)
    p.add_argument("--timing-json", metavar="FILE", help="write the timing summary as JSON")
    p.add_argument("--quiet", action="store_true", help="no summary line on stdout")
    return p


def main(argv: list[str] | None = None) -> int:
    argv, ros_args = split_ros_args(argv)
    args = build_parser().parse_args(argv)
    try:
        outputs = StagedOutputs({"timing-json": args.timing_json}, inputs=[args.bag])
        outputs.reserve()
    except CliError as exc:
        return print_error(PROG, str(exc))
    stop = StopFlag().install()
    try:
        return _main(args, ros_args, stop, outputs)
    finally:
        outputs.discard()


def _topics(reader, args) -> list[str] | None:
    """--topics, widened by -e and narrowed by -x as ros2 bag play does (None: all)."""
    if not (args.regex or args.exclude_regex):
        return args.topics
    selection = TopicSelection(
        args.topics or (),
        all_topics=not (args.topics or args.regex),
        regex=args.regex,
        exclude=args.exclude_regex,
        include_hidden=True,
    )
    chosen = [t for t in reader.topics if selection.matches(t)]
    if not chosen:
        raise ValueError("no topic of the bag is selected by --topics, -e and -x")
    return chosen


def _main(args, ros_args, stop: StopFlag, outputs: StagedOutputs) -> int:
    try:
        reader = open_bag(args.bag)
        reader.verify()
    except BagError as exc:
        return print_error(PROG, str(exc))
    try:
        try:
            plans = player.plan_topics(reader, _topics(reader, args), args.remap, args.qos_depth)
            overrides = load_qos_overrides(args.qos_profile_overrides_path)
            plans = [replace(p, qos=overrides.get(p.topic, p.qos)) for p in plans]
            classes = []
            for plan in plans:
                classes.append(import_message_class(plan.msgtype))
            engine = player.Player(
                reader,
                plans,
                rate=args.rate,
                start_offset_s=args.start_offset,
                loop=args.loop,
                clock_hz=args.clock or 0.0,
            )
        except (BagError, ValueError) as exc:
            return print_error(PROG, str(exc))
        return _play(engine, plans, classes, args, ros_args, stop, outputs)
    finally:
        reader.close()


def _play(engine: player.Player, plans, classes, args, ros_args, stop, outputs) -> int:
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message, serialize_message
    from rosgraph_msgs.msg import Clock

    from seat_common.ros import start_cli_node, stop_cli_node

    from .record_node import rclpy_qos

    node = None
    try:
        try:
            node = start_cli_node(PROG, ros_args, NODE_NAME)
        except Exception as exc:
            return print_error(PROG, f"cannot start: {exc}")
        pubs = [
            node.create_publisher(cls, plan.out_topic, rclpy_qos(plan.qos))
            for plan, cls in zip(plans, classes, strict=True)
        ]
        clock_pub = None
        if args.clock:
            # rosbag2's /clock: rclcpp::ClockQoS (keep last 1, best effort)
            clock_pub = node.create_publisher(
                Clock, "/clock", QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
            )
        for plan in plans:
            node.get_logger().info(
                f"'{plan.topic}'"
                + (f" -> '{plan.out_topic}'" if plan.out_topic != plan.topic else "")
                + f" [{plan.msgtype}] {plan.count} messages "
                f"({plan.qos.reliability}, {plan.qos.durability}, depth {plan.qos.depth})"
            )

        if args.wait_for_subscribers is not None:
            deadline = time.monotonic() + args.wait_for_subscribers
            while not stop.requested() and time.monotonic() < deadline:
                if all(p.get_subscription_count() > 0 for p in pubs):
                    time.sleep(0.2)  # let the subscribers' side of discovery finish too
                    break
                time.sleep(0.02)
            else:
                if not stop.requested():
                    lonely = [
                        pl.out_topic
                        for pl, p in zip(plans, pubs, strict=True)
                        if p.get_subscription_count() == 0
                    ]
                    node.get_logger().warning(
                        f"no subscriber on {', '.join(lonely)}; playing anyway"
                    )
        if args.delay:
            end = time.monotonic() + args.delay
            while not stop.requested() and time.monotonic() < end:
                time.sleep(0.02)

        clock = node.get_clock()
        stamp_fn = []
        for cls in classes:
            kind = player.header_kind(cls.get_fields_and_field_types()) if args.restamp else ""
            stamp_fn.append(_restamper(kind, cls, serialize_message, deserialize_message))
        publish = [p.publish for p in pubs]
        use_bag_time = bool(args.clock)

        def emit(i: int, raw: bytes, ts: int, bag_now: int) -> None:
            fix = stamp_fn[i]
            if fix is not None:
                raw = fix(raw, bag_now if use_bag_time else clock.now().nanoseconds)
            publish[i](raw)

        def emit_clock(bag_ns: int) -> None:
            msg = Clock()
            msg.clock.sec, msg.clock.nanosec = divmod(bag_ns, 1_000_000_000)
            clock_pub.publish(msg)

        result = None
        if not stop.requested():
            try:
                result = engine.run(
                    emit, emit_clock if clock_pub is not None else None, stop.requested
                )
            except BagError as exc:  # the bag broke while playing: one line
                return print_error(PROG, str(exc))
            for p, plan in zip(pubs, plans, strict=True):
                if plan.qos.reliability == "reliable":
                    from rclpy.duration import Duration

                    p.wait_for_all_acked(Duration(seconds=1.0))
            time.sleep(0.1)  # best-effort samples still in the transport
    finally:
        if node is not None:
            stop_cli_node(node)
    if result is None:
        return 0
    extra = {"rate": args.rate, "topics": [p.out_topic for p in plans]}
    if args.timing_json:
        try:
            doc = player.timing_doc(result, extra)
            outputs.write_text("timing-json", json.dumps(doc, indent=2) + "\n")
            outputs.commit()
        except CliError as exc:
            return print_error(PROG, str(exc))
    if not args.quiet:
        how = "stopped" if result.stopped else "done"
        print(
            f"{PROG}: published {result.published} messages of {len(plans)} topic(s) in "
            f"{result.wall_s:.2f} s ({result.passes} pass(es), {how}); "
            f"{result.timing.text()}"
        )
    return 0


def _restamper(kind: str, cls, serialize_message, deserialize_message):
    if kind == "patch":
        return player.patch_header_stamp
    if kind == "full":

        def full(raw: bytes, stamp_ns: int) -> bytes:
            msg = deserialize_message(raw, cls)
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
            return serialize_message(msg)

        return full
    return None


if __name__ == "__main__":
    sys.exit(main())
