"""`record_bag`: record topics of a running ROS graph to a rosbag2 bag.

More: docs/modules.md (`seat_bringup.cli_record_bag`).
"""

from __future__ import annotations

import contextlib
import sys
import time

from seat_common.bag import BagError, RecordingBag, SplitPolicy, reindex, remove_bag
from seat_common.cli import (
    CliError,
    CliParser,
    StopFlag,
    add_number,
    check_inputs_kept,
    enclosing_bag,
    print_error,
    split_ros_args,
)

from . import recorder
from .qos_overrides import add_qos_arguments, load_qos_overrides

PROG = "record_bag"


def build_parser() -> CliParser:
    p = CliParser(
        prog=PROG,
        description="Record topics to a rosbag2 bag (MCAP or sqlite3, "
        "metadata version 9, message definitions and offered QoS stored).",
        epilog="ROS arguments go after --ros-args (e.g. -r __node:=recorder2).",
    )
    sel = p.add_argument_group("topics")
    sel.add_argument(
        "topics",
        nargs="*",
        metavar="TOPIC",
        help="topics to record (default: the suite's topics and /diagnostics)",
    )
    sel.add_argument(
        "--topics",
        nargs="+",
        default=[],
        dest="topics_option",
        metavar="TOPIC",
        help="topics to record (ros2 bag's spelling of the positional TOPICs)",
    )
    sel.add_argument("-a", "--all", action="store_true", help="record every topic")
    sel.add_argument("-e", "--regex", metavar="REGEX", help="record topics matching REGEX")
    sel.add_argument(
        "-x", "--exclude-regex", metavar="REGEX", help="do not record topics matching REGEX"
    )
    sel.add_argument(
        "--include-hidden-topics",
        action="store_true",
        help="with -a/-e also record hidden topics (a name part starting '_')",
    )
    sel.add_argument(
        "--namespace",
        default=recorder.DEFAULT_NAMESPACE,
        metavar="NS",
        help="namespace of the default topics (default /seat)",
    )
    out = p.add_argument_group("bag")
    out.add_argument(
        "-o",
        "--output",
        metavar="BAG",
        help="bag directory to create (default rosbag2_YYYY_MM_DD-HH_MM_SS)",
    )
    out.add_argument(
        "-s",
        "--storage",
        choices=("mcap", "sqlite3"),
        default="mcap",
        help="storage plugin (default mcap)",
    )
    out.add_argument(
        "--compression",
        choices=("none", "zstd"),
        default="none",
        help="zstd: MCAP chunk compression / sqlite3 per-message (default none)",
    )
    out.add_argument(
        "--compression-mode",
        choices=("none", "message", "file"),
        help="rosbag2's compression mode (with --compression-format zstd)",
    )
    out.add_argument(
        "--compression-format",
        choices=("zstd",),
        help="rosbag2's compression format (with --compression-mode)",
    )
    out.add_argument(
        "--storage-preset-profile",
        choices=tuple(STORAGE_PRESETS),
        help="mcap: none, zstd_fast or zstd_small (zstd chunk compression); sqlite3: none",
    )
    size = "split when a file reaches BYTES (0 = never; else at least 131072)"
    add_number(out, ("-b", "--max-bag-size"), "B", 0, size, integer=True, default=0)
    span = "split when a file spans S seconds (0 = never; else at least 0.1)"
    add_number(out, ("-d", "--max-bag-duration"), "s", 0, span, default=0.0)
    out.add_argument("--overwrite", action="store_true", help="replace an existing bag")
    flush = "close the MCAP chunk / commit sqlite3 this often: what a crash can lose"
    add_number(out, "--flush-interval", "s", 0, flush, strict=True, default=1.0)
    run = p.add_argument_group("recording")
    run.add_argument(
        "--use-sim-time", action="store_true", help="record times from /clock (use_sim_time)"
    )
    rescan = "re-scan the graph for new topics this often"
    add_number(run, "--discovery-interval", "s", 0, rescan, strict=True, default=0.25)
    add_qos_arguments(run, "the subscription", "record", 1000, "subscription queue depth")
    add_number(run, "--duration", "s", 0, "stop (cleanly) after S s of wall time", strict=True)
    run.add_argument("--quiet", action="store_true", help="no summary line on stdout")
    p.add_argument(
        "--reindex", metavar="BAG", help="rebuild BAG's metadata.yaml (after a crash) and exit"
    )
    return p


def _reindex(path: str) -> int:
    try:
        result = reindex(path)
    except BagError as exc:
        return print_error(PROG, str(exc))
    print(f"{PROG}: reindexed {result.summary()}")
    return 0


# --storage-preset-profile -> the bag layer's compression (None: the preset is not for it)
STORAGE_PRESETS = {"none": None, "zstd_fast": "zstd", "zstd_small": "zstd"}


def _compression(args) -> str:
    """The bag layer's compression from --compression or ros2 bag's spellings (mode +
    format, storage preset); ValueError when they disagree.
    """
    chosen = {"--compression": args.compression} if args.compression != "none" else {}
    mode, fmt = args.compression_mode, args.compression_format
    if (mode not in (None, "none")) != (fmt is not None):
        raise ValueError(
            "--compression-mode message|file and --compression-format zstd go together"
        )
    if fmt is not None:
        chosen["--compression-mode"] = f"zstd-{mode}"
    preset = args.storage_preset_profile
    if preset not in (None, "none"):
        if args.storage != "mcap":
            raise ValueError(
                f"storage preset '{preset}' is an mcap preset (storage {args.storage})"
            )
        chosen["--storage-preset-profile"] = STORAGE_PRESETS[preset]
    if len(set(chosen.values())) > 1:
        raise ValueError(f"{' and '.join(chosen)} ask for different compressions")
    return next(iter(chosen.values()), "none")


def main(argv: list[str] | None = None) -> int:
    argv, ros_args = split_ros_args(argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.reindex:
        extra = args.topics or args.all or args.regex or args.output
        if extra:
            parser.error("--reindex takes only the bag")
        return _reindex(args.reindex)
    try:
        args.topics = [*args.topics, *args.topics_option]
        compression = _compression(args)
        args.qos_overrides = load_qos_overrides(args.qos_profile_overrides_path)
        topics = args.topics or (
            [] if (args.all or args.regex) else recorder.default_topics(args.namespace)
        )
        selection = recorder.TopicSelection(
            topics,
            all_topics=args.all,
            regex=args.regex,
            exclude=args.exclude_regex,
            include_hidden=args.include_hidden_topics,
        )
        split = SplitPolicy.from_options(args.max_bag_size, args.max_bag_duration)
        bag = RecordingBag(
            args.output or recorder.default_bag_name(),
            storage=args.storage,
            compression=compression,
            split=split,
            overwrite=args.overwrite,
            flush_interval_s=args.flush_interval,
        )
    except ValueError as exc:
        return print_error(PROG, str(exc), 2)
    try:  # a new bag goes beside other bags, never into one
        check_inputs_kept({"output": bag.path}, [enclosing_bag(bag.path.absolute().parent)])
    except CliError as exc:
        return print_error(PROG, str(exc))

    stop = StopFlag().install()
    try:
        bag.open()
    except BagError as exc:
        return print_error(PROG, str(exc))
    return _record(bag, selection, args, ros_args, stop)


def _record(bag, selection, args, ros_args, stop: StopFlag) -> int:
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from seat_common.ros import start_cli_node, stop_cli_node

    from .record_node import NODE_NAME, Recorder

    node = None
    failure: str | None = None
    try:
        try:
            overrides = [Parameter("use_sim_time", value=True)] if args.use_sim_time else []
            node = start_cli_node(PROG, ros_args, NODE_NAME, parameter_overrides=overrides)
            context = node.context
            rec = Recorder(
                node,
                bag,
                selection,
                discovery_interval=args.discovery_interval,
                qos_depth=args.qos_depth,
                qos_overrides=args.qos_overrides,
            )
        except Exception as exc:  # bad --ros-args, rmw failure: nothing recorded yet
            bag.abort()
            with contextlib.suppress(BagError):
                remove_bag(bag.path)
            return print_error(PROG, f"cannot start: {exc}")
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = None if args.duration is None else time.monotonic() + args.duration
        try:
            while not stop.requested() and context.ok():
                if deadline is not None and time.monotonic() >= deadline:
                    break
                executor.spin_once(timeout_sec=0.05)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except (OSError, BagError, ValueError) as exc:
            failure = _write_failure(bag, exc)
        except Exception as exc:
            import sqlite3

            if not isinstance(exc, sqlite3.Error):
                raise
            failure = _write_failure(bag, exc)
        finally:
            executor.shutdown(timeout_sec=0)
        if failure is None:
            try:
                rec.finish()
            except (OSError, BagError, ValueError) as exc:
                failure = _write_failure(bag, exc)
        received = rec.received_total
        missing = selection.missing(rec.recorded_topics)
    finally:
        if node is not None:
            stop_cli_node(node)
    if failure is not None:
        return print_error(PROG, failure)
    try:
        files = bag.close()
    except BagError as exc:
        return print_error(PROG, str(exc))
    if missing and args.topics:
        print(f"{PROG}: warning: never saw {', '.join(missing)}", file=sys.stderr)
    if not args.quiet:
        counts = ", ".join(f"{t} {n}" for t, n in bag.message_counts.items())
        print(
            f"{PROG}: recorded {bag.message_count} messages (received {received}) in "
            f"{len(files)} file(s) to {bag.path}" + (f": {counts}" if counts else "")
        )
    return 0


def _write_failure(bag, exc: BaseException) -> str:
    """The disk refused a write: keep what is there, say what a reindex recovers."""
    reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
    kept, given = bag.durable_count, bag.message_count
    bag.abort()
    lost = f", the last {given - kept} were lost" if given > kept else ""
    return (
        f"cannot write bag '{bag.path}': {reason}; {kept} of the {given} messages written "
        f"are on disk{lost} (recover them with: {PROG} --reindex {bag.path})"
    )


if __name__ == "__main__":
    sys.exit(main())
