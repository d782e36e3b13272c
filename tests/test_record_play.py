"""record_bag and play_bag: the cores without ROS, then the real executables on a real ROS
graph (DDS isolated per run by conftest.py), no mocks. Every bag written here is read back by
the independent readers of test_bags_roundtrip.check_bag. Every process started is stopped
(SIGINT, then SIGKILL if it hangs) by the `procs` fixture.
"""

from __future__ import annotations

import contextlib
import json
import math
import re
import resource
import signal
import sqlite3
import struct
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from background_node import BackgroundNode
from diagnostic_msgs.msg import DiagnosticArray
from mcap.exceptions import McapError
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader
from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64, Int64, String
from test_bags_roundtrip import check_bag, load_metadata
from waiting import wait_until

from seat_bringup import player, recorder
from seat_bringup.cli_play_bag import _restamper
from seat_bringup.record_node import qos_spec_from_rclpy, rclpy_qos
from seat_bringup.recorder import TopicSelection
from seat_common import bag as bag_io
from seat_common.bag import QosSpec, SplitPolicy
from seat_common.bag.records import typestore

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[1]
BIN = REPO / ".venv" / "bin"
RECORD_BAG, PLAY_BAG = str(BIN / "record_bag"), str(BIN / "play_bag")
NS = 1_000_000_000
IMU = "sensor_msgs/msg/Imu"


# =============================================================================================
# cores (no ROS graph)
# =============================================================================================
@pytest.mark.unit
def test_default_topics_are_the_interfaces_topics():
    assert recorder.default_topics() == [
        "/seat/floor/imu",
        "/seat/cushion/imu",
        "/seat/joint_states",
        "/seat/excitation/frequency",
        "/seat/transmissibility",
        "/seat/transmissibility/peak",
        "/seat/transmissibility/resonance_frequency",
        "/seat/seat_value",
        "/diagnostics",
    ]
    assert recorder.default_topics("/seat_b")[0] == "/seat_b/floor/imu"
    assert recorder.default_topics("")[0] == "/floor/imu"


@pytest.mark.unit
def test_topic_selection():
    sel = TopicSelection(["/a", "b/c"], regex="^/x", exclude="secret")
    assert [sel.matches(t) for t in ("/a", "/b/c", "/x/1", "/x/secret", "/y", "/x/_hid")] == [
        True,
        True,
        True,
        False,
        False,
        False,
    ]
    graph = [
        ("/a", ["std_msgs/msg/Float64", "std_msgs/msg/Int64"]),
        ("/y", ["x/msg/Y"]),
        ("/x/1", ["std_msgs/msg/String"]),
        ("/b/c", []),
    ]
    chosen = sel.choose(graph, known=["/x/1"])
    assert [(t, ty) for t, ty, _ in chosen] == [("/a", "std_msgs/msg/Float64")]
    assert "several types" in chosen[0][2]
    assert sel.missing(["/a"]) == ["/b/c"]
    everything = TopicSelection(all_topics=True)
    assert everything.matches("/rosout") and not everything.matches("/_hidden/t")
    assert TopicSelection(all_topics=True, include_hidden=True).matches("/_hidden/t")
    for bad in ({"topics": ["/a//b"]}, {"regex": "("}, {}):
        with pytest.raises(ValueError):
            TopicSelection(**bad)


@pytest.mark.unit
def test_qos_rules():
    be = QosSpec(reliability="best_effort", depth=0, history="unknown")
    rel = QosSpec(depth=0, history="unknown")
    tl = QosSpec(durability="transient_local", depth=0, history="unknown")
    # what the recorder requests: matches every offer
    assert bag_io.subscription_qos([rel, be]).reliability == "best_effort"
    assert bag_io.subscription_qos([rel]).reliability == "reliable"
    assert bag_io.subscription_qos([tl]).durability == "transient_local"
    assert bag_io.subscription_qos([tl, rel]).durability == "volatile"
    assert bag_io.subscription_qos([rel], depth=7).depth == 7
    for offers in ([rel, be], [tl], [tl, rel], [be]):
        req = bag_io.subscription_qos(offers)
        assert all(bag_io.qos_compatible(req, o) for o in offers)
    assert not bag_io.qos_compatible(QosSpec(), be)
    assert not bag_io.qos_compatible(QosSpec(durability="transient_local"), rel)
    # what the player offers: as recorded
    assert bag_io.playback_qos([be]).reliability == "best_effort"
    assert bag_io.playback_qos([be]).depth == 100  # the graph said depth 0
    assert bag_io.playback_qos([tl]).durability == "transient_local"
    assert bag_io.playback_qos([tl]).depth == 1
    assert bag_io.playback_qos([QosSpec(depth=1000, reliability="best_effort")]).depth == 1000
    assert bag_io.playback_qos([]) == QosSpec(depth=100)
    # the bag format round trip (rosbag2 v9 names)
    text = bag_io.offered_qos_yaml([be, tl])
    assert "best_effort" in text and "transient_local" in text and "unknown" in text
    assert bag_io.parse_offered_qos(text) == [be, tl]
    assert bag_io.sensor_data_qos() == QosSpec(depth=5, reliability="best_effort")
    assert bag_io.parse_offered_qos(
        bag_io.qos_profile_yaml(reliability="best_effort", depth=5)
    ) == [QosSpec(depth=5, reliability="best_effort")]
    assert bag_io.parse_offered_qos("") == []
    with pytest.raises(ValueError):
        QosSpec(reliability="sometimes")


@pytest.mark.unit
def test_rclpy_qos_conversion():
    spec = qos_spec_from_rclpy(qos_profile_sensor_data)
    assert (spec.reliability, spec.durability, spec.history, spec.depth) == (
        "best_effort",
        "volatile",
        "keep_last",
        5,
    )
    assert spec.deadline == bag_io.INFINITE or spec.deadline == (0, 0)
    back = rclpy_qos(spec)
    assert back.reliability == ReliabilityPolicy.BEST_EFFORT and back.depth == 5
    latched = rclpy_qos(QosSpec(durability="transient_local", depth=1))
    assert latched.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert rclpy_qos(QosSpec(history="unknown", depth=0)).history == HistoryPolicy.KEEP_LAST
    assert bag_io.duration_pair(2**63 - 1) == bag_io.INFINITE
    assert bag_io.duration_pair(1_500_000_000) == (1, 500_000_000)


@pytest.mark.unit
def test_split_policy():
    p = SplitPolicy.from_options(200_000, 2.0)
    assert p.active and p.max_duration_ns == 2 * NS
    assert not p.due(500_000, 0, 10 * NS, 0)  # never before the first message of a file
    assert p.due(200_000, 0, 1, 1) and not p.due(199_999, 0, 1, 1)
    assert p.due(0, 5 * NS, 7 * NS, 1) and not p.due(0, 5 * NS, 7 * NS - 1, 1)
    assert not SplitPolicy().active
    with pytest.raises(ValueError):
        SplitPolicy.from_options(-1, 0)
    with pytest.raises(ValueError):
        SplitPolicy.from_options(0, float("nan"))


@pytest.mark.unit
def test_restamp_matches_rclpy_serialization():
    msg = Imu()
    msg.header.frame_id = "floor_imu_link"
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    msg.linear_acceleration.z = 9.81
    raw = serialize_message(msg)
    stamp = 1_700_000_123 * NS + 456_789
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, NS)
    expected = serialize_message(msg)
    assert player.patch_header_stamp(raw, stamp) == expected
    from rclpy.serialization import deserialize_message

    full = _restamper("full", Imu, serialize_message, deserialize_message)
    assert full(raw, stamp) == expected
    assert player.header_kind(Imu.get_fields_and_field_types()) == "patch"
    assert player.header_kind(Float64.get_fields_and_field_types()) == ""
    assert player.header_kind({"a": "int32", "header": "std_msgs/Header"}) == "full"
    with pytest.raises(ValueError):
        player.patch_header_stamp(b"\x00\x01", stamp)


def small_bag(
    path: Path, *, n=200, rate=100.0, storage="mcap", stamp_offset_ns=0, latched=True
) -> Path:
    """Imu at `rate` (header stamp = record time - stamp_offset), a Float64 every 10th sample,
    one transient-local String a third into the bag.
    """
    stamps = 5 * NS + np.round(np.arange(n) * NS / rate).astype(np.int64)
    ts = typestore()
    with bag_io.BagWriter(path, storage=storage) as bag:
        bag.add_topic("/t/imu", IMU, "sensor_data")
        bag.add_topic("/t/value", "std_msgs/msg/Float64", "reliable")
        if latched:  # a third into the bag
            bag.add_topic("/t/latched", "std_msgs/msg/String", "transient_local")
            bag.write(
                "/t/latched", int(stamps[n // 3]), ts.types["std_msgs/msg/String"](data="hello")
            )
        recs = bag_io.imu_records(stamps - stamp_offset_ns, np.sin(np.arange(n) / 9.0), "f")
        bag.write_interleaved(
            {
                "/t/imu": ((s, d) for s, (_, d) in zip(stamps.tolist(), recs, strict=True)),
                "/t/value": bag_io.float64_records(stamps[::10], np.arange(n // 10, dtype=float)),
            }
        )
    return path


def test_player_schedule_offset_rate_loop_clock(tmp_path):
    bag = small_bag(tmp_path / "b", n=100, rate=200.0)
    reader = bag_io.open_bag(bag)
    with reader:
        plans = player.plan_topics(reader, ["/t/imu", "/t/value"], ["/t/imu:=/u/imu"])
        assert [(p.topic, p.out_topic, p.qos.reliability) for p in plans] == [
            ("/t/imu", "/u/imu", "best_effort"),
            ("/t/value", "/t/value", "reliable"),
        ]
        got = []
        ticks = []
        engine = player.Player(reader, plans, rate=4.0, start_offset_s=0.1, clock_hz=200.0)
        result = engine.run(
            lambda i, raw, ts, now: got.append((time.monotonic_ns(), i, ts)), ticks.append
        )
        assert not result.stopped and result.passes == 1
        rec = np.array([g[2] for g in got])
        assert rec[0] == 5 * NS + 100_000_000 and np.all(np.diff(rec) >= 0)
        assert sum(1 for g in got if g[1] == 0) == 80  # 100 imu minus the first 0.1 s
        wall = np.array([g[0] for g in got])
        err = (wall - wall[0]) - (rec - rec[0]) / 4.0
        assert np.median(np.abs(err)) < 2e6
        assert result.timing.summary()["median_ms"] < 2.0
        assert ticks == sorted(ticks) and ticks[0] == 5 * NS + 100_000_000
        assert len(ticks) >= 0.3 * (rec[-1] - rec[0]) / 4.0 / NS * 200
        # loop until stopped
        count = [0]
        looped = player.Player(reader, plans, rate=20.0, loop=True)
        res = looped.run(
            lambda *a: count.__setitem__(0, count[0] + 1), should_stop=lambda: count[0] >= 250
        )
        assert res.stopped and res.passes >= 2 and count[0] == 250
        with pytest.raises(ValueError, match="past the end"):
            player.Player(reader, plans, start_offset_s=10.0)
        with pytest.raises(ValueError, match="rate"):
            player.Player(reader, plans, rate=0.0)
        with pytest.raises(ValueError, match="not a played topic"):
            player.plan_topics(reader, ["/t/imu"], ["/t/value:=/x"])
        with pytest.raises(bag_io.BagError, match="not in bag"):
            player.plan_topics(reader, ["/nope"])


def run_cli(*cmd, timeout=60, **kw):
    return subprocess.run([*cmd], capture_output=True, text=True, timeout=timeout, **kw)


def one_line_error(done, prog):
    assert done.returncode != 0, done.stdout
    assert done.stderr.count("\n") == 1 and done.stderr.startswith(f"{prog}: error: "), done.stderr
    return done.stderr


def test_cli_errors_are_one_line(tmp_path):
    existing = small_bag(tmp_path / "existing", n=10)
    before = sorted(p.name for p in existing.iterdir())
    cases = [  # (argv, needle), all run in parallel
        ([RECORD_BAG, "-o", str(existing)], "already exists"),
        ([RECORD_BAG, "-o", "/proc/seatvib/bag"], "cannot create bag"),
        *[
            ([RECORD_BAG, *args, "-o", str(tmp_path / "n")], "")
            for args in (
                ["--max-bag-size", "-5"],
                ["--compression", "lz4"],
                ["-e", "("],
                ["--flush-interval", "0"],
                ["--reindex", str(tmp_path), "/x"],
            )
        ],
        ([PLAY_BAG, "/nonexistent"], "not found"),
        ([PLAY_BAG, str(existing), "--topics", "/nope"], "not in bag"),
        ([PLAY_BAG, str(existing), "--remap", "nope"], "FROM:=TO"),
        ([PLAY_BAG, str(existing), "--remap", "/x:=/y"], "not a played topic"),
        ([PLAY_BAG, str(existing), "--start-offset", "99"], "past the end"),
        ([PLAY_BAG, str(existing), "--rate", "0"], "must be > 0"),
    ]
    running = [
        subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for argv, _ in cases
    ]
    for (argv, needle), proc in zip(cases, running, strict=True):
        out, err = proc.communicate(timeout=60)
        done = subprocess.CompletedProcess(argv, proc.returncode, out, err)
        assert needle in one_line_error(done, Path(argv[0]).name), argv
    assert sorted(p.name for p in existing.iterdir()) == before
    assert not (tmp_path / "n").exists() and not Path("/proc/seatvib").exists()


# =============================================================================================
# on a live graph
# =============================================================================================
class Graph(BackgroundNode):
    """A node in this process (own context) spinning in a thread. Its spin period is only
    how soon close() is noticed: rclpy wakes the executor for a new entity and takes every
    ready message without waiting.
    """

    def __init__(self, name: str = "record_play_probe"):
        super().__init__(name)
        self.subs: list = []
        self.start()

    def collect(self, msg_type, topic, qos) -> list:
        """Subscribe; returns the list (monotonic ns, message) grows into."""
        got: list = []

        def cb(msg):
            got.append((time.monotonic_ns(), msg))

        self.subs.append(self.node.create_subscription(msg_type, topic, cb, qos))
        return got

    def collect_received(self, msg_type, topic, qos) -> list:
        """Like collect, with the DDS reception time (MessageInfo received_timestamp, system
        clock ns) instead of the callback time: executor backlog does not count.
        """
        got: list = []

        def cb(msg, info):
            got.append((info["received_timestamp"], msg))

        self.subs.append(self.node.create_subscription(msg_type, topic, cb, qos))
        return got

    def subscribers(self, topic: str) -> int:
        return self.node.count_subscribers(topic)


class Ticker(threading.Thread):
    """Publishes fn(i) on a publisher at hz until stopped; keeps the publish times. Behind
    schedule (a stalled process) it does not catch up in a burst, which could overflow a
    subscriber's queue: the rate never exceeds hz.
    """

    def __init__(self, publisher, make, hz: float):
        super().__init__(daemon=True)
        self.publisher, self.make, self.period = publisher, make, 1.0 / hz
        self.times: list[float] = []
        self.halt = threading.Event()

    def run(self):
        nxt = time.monotonic()
        i = 0
        while not self.halt.is_set():
            self.publisher.publish(self.make(i))
            self.times.append(time.monotonic())
            i += 1
            nxt += self.period
            delay = nxt - time.monotonic()
            if delay > 0:
                time.sleep(delay)  # the publishing rate
            else:
                nxt = time.monotonic()

    def stop(self) -> int:
        self.halt.set()
        self.join()
        return len(self.times)

    def wait_published(self, n: int, what: str, timeout: float = 30.0) -> None:
        """Until `n` more messages than now are published (time on the wire, not a sleep)."""
        target = len(self.times) + n
        wait_until(lambda: len(self.times) >= target, timeout, f"{n} {what} published")


def wait_for(predicate, timeout=30.0, what="condition"):
    wait_until(predicate, timeout, what)


class Procs:
    def __init__(self):
        self.all: list[subprocess.Popen] = []

    def start(self, *cmd, **kw) -> subprocess.Popen:
        out, err = tempfile.TemporaryFile("w+"), tempfile.TemporaryFile("w+")
        proc = subprocess.Popen([*cmd], stdout=out, stderr=err, text=True, **kw)
        proc.out_file, proc.err_file = out, err
        self.all.append(proc)
        return proc

    def finish(self, proc, sig=signal.SIGINT, timeout=20.0) -> tuple[int, str, str]:
        if proc.poll() is None and sig is not None:
            proc.send_signal(sig)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            raise AssertionError(f"{proc.args[0]} did not stop on {sig}") from None
        proc.out_file.seek(0)
        proc.err_file.seek(0)
        return proc.returncode, proc.out_file.read(), proc.err_file.read()

    def cleanup(self):
        for proc in self.all:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
            for f in (proc.out_file, proc.err_file):
                f.close()


@pytest.fixture(scope="module")
def graph():
    g = Graph()
    yield g
    g.close()


@pytest.fixture
def procs():
    p = Procs()
    yield p
    p.cleanup()


RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
SENSOR = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)


def int64(i):
    return Int64(data=i)


def imu_at(i, hz=200.0, t0=1000 * NS):
    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t0 + int(i * NS / hz), NS)
    msg.header.frame_id = "probe_imu"
    msg.orientation_covariance[0] = -1.0
    msg.linear_acceleration.z = 9.80665 + math.sin(i / 10.0)
    return msg


def summary_counts(out: str) -> tuple[int, int]:
    m = re.search(r"recorded (\d+) messages \(received (\d+)\)", out)
    assert m, out
    return int(m.group(1)), int(m.group(2))


def flushed_count(bag: Path, topic: str) -> int:
    """Messages on `topic` that a running recorder has already flushed to its bag's first
    file (what a kill -9 would leave): the committed sqlite3 rows, or the complete MCAP
    records read with the mcap library.
    """
    db, mcap_file = bag / f"{bag.name}_0.db3", bag / f"{bag.name}_0.mcap"
    if db.exists():
        query = (
            "SELECT COUNT(*) FROM messages JOIN topics ON topics.id = messages.topic_id "
            "WHERE topics.name = ?"
        )
        try:
            with contextlib.closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True)) as conn:
                return int(conn.execute(query, (topic,)).fetchone()[0])
        except sqlite3.Error:  # no tables yet, or locked by a commit
            return 0
    n, channels = 0, {}
    try:
        with open(mcap_file, "rb") as fh:
            for record in StreamReader(fh).records:
                if isinstance(record, Channel):
                    channels[record.id] = record.topic
                elif isinstance(record, Message) and channels.get(record.channel_id) == topic:
                    n += 1
    except (OSError, McapError, struct.error):  # not there yet, or the record being written
        pass
    return n


def seq_values(path: Path, topic: str) -> list[int]:
    with bag_io.open_bag(path) as reader:
        return [
            reader.deserialize(raw, "std_msgs/msg/Int64").data
            for _, _, _, raw in reader.messages([topic])
        ]


def test_record_sigint_keeps_every_received_message(graph, procs, tmp_path):
    """Reliable Int64 at 1 kHz, best-effort Imu, a transient-local String latched before the
    recorder starts, a topic that appears while it runs and a best-effort publisher joining a
    reliable one (the recorder re-subscribes best effort); Ctrl-C while publishing.
    """
    node = graph.node
    mixed_rel = node.create_publisher(Int64, "/rec/mixed", RELIABLE)
    latched = node.create_publisher(String, "/rec/latched", LATCHED)
    latched.publish(String(data="latched before recording"))
    seq_pub = node.create_publisher(Int64, "/rec/seq", RELIABLE)
    imu_pub = node.create_publisher(Imu, "/rec/imu", qos_profile_sensor_data)
    seq, imu = Ticker(seq_pub, int64, 1000.0), Ticker(imu_pub, imu_at, 200.0)
    seq.start()
    imu.start()
    bag = tmp_path / "rec"
    rec = procs.start(
        RECORD_BAG,
        "/rec/seq",
        "/rec/imu",
        "/rec/latched",
        "/rec/late",
        "/rec/mixed",
        "-o",
        str(bag),
        "--compression",
        "zstd",
        "--discovery-interval",
        "0.1",
    )
    tickers = [seq, imu]
    try:
        wait_for(
            lambda: (
                seq_pub.get_subscription_count() > 0
                and imu_pub.get_subscription_count() > 0
                and latched.get_subscription_count() > 0
                and mixed_rel.get_subscription_count() > 0
            ),
            what="the recorder's subscriptions",
        )
        for i in range(5):
            mixed_rel.publish(Int64(data=i))
        # received by the recorder before the best-effort publisher joins (polled: a blocking
        # wait_for_all_acked holds the GIL until the next heartbeat, up to 3 s)
        wait_for(lambda: mixed_rel.wait_for_all_acked(Duration()), what="the recorder's acks")
        late_pub = node.create_publisher(Float64, "/rec/late", RELIABLE)
        mixed_be = node.create_publisher(Int64, "/rec/mixed", qos_profile_sensor_data)
        tickers.append(Ticker(late_pub, lambda i: Float64(data=float(i)), 50.0))
        tickers.append(Ticker(mixed_be, lambda i: Int64(data=1000 + i), 50.0))
        tickers[-2].start()
        tickers[-1].start()
        wait_for(lambda: late_pub.get_subscription_count() > 0, what="late topic pick-up")
        wait_for(lambda: mixed_be.get_subscription_count() > 0, what="best-effort re-subscribe")
        tickers[-2].wait_published(50, "late messages")  # 1 s at 50 Hz
        tickers[-1].wait_published(50, "best-effort messages")
        rc, out, err = procs.finish(rec, signal.SIGINT)  # while everything still publishes
    finally:
        sent = seq.stop()
        for t in tickers[1:]:
            t.stop()
    assert rc == 0, err
    recorded, received = summary_counts(out)
    assert recorded == received
    counts = check_bag(bag)  # mcap + AnyReader, counts == metadata, Imu stamps increasing
    assert sum(counts.values()) == recorded
    assert counts["/rec/latched"] == 1 and counts["/rec/late"] > 10
    # per publisher: the reliable one's 5 all there, in order; the best-effort one's in
    # order (how the two interleave is not part of the contract)
    mixed = seq_values(bag, "/rec/mixed")
    assert [v for v in mixed if v < 1000] == list(range(5))
    best_effort = [v for v in mixed if v >= 1000]
    assert len(best_effort) > 10 and np.all(np.diff(best_effort) > 0)
    assert "re-subscribing best_effort" in err
    values = seq_values(bag, "/rec/seq")
    assert values == list(range(values[0], values[0] + len(values)))  # reliable: no gap
    assert 500 < len(values) <= sent
    info = load_metadata(bag)
    qos = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"][0]
        for t in info["topics_with_message_count"]
    }
    assert qos["/rec/imu"]["reliability"] == "best_effort"
    assert qos["/rec/seq"]["reliability"] == "reliable"
    assert qos["/rec/latched"]["durability"] == "transient_local"
    assert info["relative_file_paths"] == ["rec_0.mcap"]
    with bag_io.open_bag(bag) as reader:
        text = reader.deserialize(
            next(reader.messages(["/rec/latched"]))[3], "std_msgs/msg/String"
        ).data
    assert text == "latched before recording"
    node.destroy_publisher(latched)
    node.destroy_publisher(seq_pub)
    node.destroy_publisher(imu_pub)
    for pub in (late_pub, mixed_rel, mixed_be):
        node.destroy_publisher(pub)


def test_resubscription_records_what_the_old_subscription_received(graph, tmp_path):
    """A best-effort publisher joins a topic recorded reliably: the recorder re-subscribes
    best effort, and what the old subscription had received but not yet taken is recorded
    (it used to be dropped with the subscription). Deterministic: the recorder node runs
    here without spinning, so all 900 messages are received (acknowledged) and untaken when
    its scan re-subscribes.
    """
    import rclpy
    from rclpy.node import Node

    from seat_bringup.record_node import Recorder

    topic = "/resub/x"
    reliable = graph.node.create_publisher(Int64, topic, RELIABLE)
    bag = bag_io.RecordingBag(tmp_path / "resub")
    bag.open()
    context = rclpy.Context()
    rclpy.init(context=context)
    node = None
    try:
        node = Node("resub_recorder", context=context)
        wait_for(lambda: node.get_publishers_info_by_topic(topic), what="the reliable publisher")
        rec = Recorder(node, bag, TopicSelection([topic]), discovery_interval=3600.0)
        wait_for(lambda: reliable.get_subscription_count() > 0, what="the recorder's subscription")
        for i in range(900):  # within its queue (depth 1000)
            reliable.publish(Int64(data=i))
        wait_for(lambda: reliable.wait_for_all_acked(Duration()), what="the recorder's acks")
        best_effort = graph.node.create_publisher(Int64, topic, qos_profile_sensor_data)
        wait_for(lambda: len(node.get_publishers_info_by_topic(topic)) == 2, what="both publishers")
        rec.scan()  # re-subscribes best effort
        assert {t: r.msgtype for t, r in rec.recorded.items()} == {topic: "std_msgs/msg/Int64"}
        assert rec.received[topic] == 900
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
        bag.close()
    assert seq_values(tmp_path / "resub", topic) == list(range(900))
    graph.node.destroy_publisher(reliable)
    graph.node.destroy_publisher(best_effort)


def test_sim_time_recorder_never_writes_time_zero(graph, tmp_path):
    """With use_sim_time, messages that arrive before the first /clock are written with the
    first valid clock time, in order (they used to get record time 0: a bag 'starting' in
    1970). Deterministic: the recorder's node is spun here until each step is seen.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from seat_bringup.record_node import Recorder

    topic, clock_ns = "/early/x", 7 * NS
    pub = graph.node.create_publisher(Int64, topic, RELIABLE)
    clock_pub = graph.node.create_publisher(Clock, "/clock", RELIABLE)
    bag = bag_io.RecordingBag(tmp_path / "early")
    bag.open()
    context = rclpy.Context()
    rclpy.init(context=context)
    node = None
    try:
        node = Node(
            "early_recorder",
            context=context,
            parameter_overrides=[Parameter("use_sim_time", value=True)],
        )
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)

        def spin_until(predicate, what):
            wait_for(lambda: executor.spin_once(timeout_sec=0.02) or predicate(), what=what)

        spin_until(lambda: node.get_publishers_info_by_topic(topic), "the publisher")
        rec = Recorder(node, bag, TopicSelection([topic]), discovery_interval=3600.0)
        spin_until(lambda: pub.get_subscription_count() > 0, "the recorder's subscription")
        for i in range(5):
            pub.publish(Int64(data=i))
        spin_until(lambda: rec.received[topic] == 5, "five messages before any /clock")
        assert node.get_clock().now().nanoseconds == 0
        spin_until(lambda: clock_pub.get_subscription_count() > 0, "the node's /clock")
        stamp = Clock()
        stamp.clock.sec = clock_ns // NS
        # /clock is best effort on the time source's side: sent until it is seen
        spin_until(
            lambda: clock_pub.publish(stamp) or node.get_clock().now().nanoseconds == clock_ns,
            "the first /clock",
        )
        pub.publish(Int64(data=5))
        spin_until(lambda: rec.received[topic] == 6, "a message after the clock")
        pub.publish(Int64(data=6))
        spin_until(lambda: rec.received[topic] == 7, "another one")
        rec.finish()
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
        bag.close()
    assert seq_values(tmp_path / "early", topic) == list(range(7))
    with bag_io.open_bag(tmp_path / "early") as reader:
        times = [t for _, _, t, _ in reader.messages()]
    assert times == [clock_ns] * 7
    graph.node.destroy_publisher(pub)
    graph.node.destroy_publisher(clock_pub)


def test_record_split_sqlite3_by_duration_and_mcap_by_size_then_sigterm(graph, procs, tmp_path):
    node = graph.node
    imu_pub = node.create_publisher(Imu, "/split/imu", qos_profile_sensor_data)
    seq_pub = node.create_publisher(Int64, "/split/seq", RELIABLE)
    imu, seq = Ticker(imu_pub, lambda i: imu_at(i, 500.0), 500.0), Ticker(seq_pub, int64, 200.0)
    imu.start()
    seq.start()
    a = procs.start(
        RECORD_BAG,
        "/split/imu",
        "/split/seq",
        "-o",
        str(tmp_path / "dur"),
        "-s",
        "sqlite3",
        "--max-bag-duration",
        "0.6",
        "--flush-interval",
        "0.2",
    )
    b = procs.start(
        RECORD_BAG,
        "/split/imu",
        "/split/seq",
        "-o",
        str(tmp_path / "size"),
        "--max-bag-size",
        "150000",
    )
    try:
        wait_for(
            lambda: seq_pub.get_subscription_count() >= 2 and imu_pub.get_subscription_count() >= 2,
            what="both recorders",
        )
        for path, suffix in ((tmp_path / "dur", ".db3"), (tmp_path / "size", ".mcap")):
            third = path / f"{path.name}_2{suffix}"  # both bags split twice
            wait_for(third.exists, timeout=30, what=f"{third.name}")
        results = [procs.finish(p, signal.SIGTERM) for p in (a, b)]
    finally:
        imu.stop()
        seq.stop()
    for (rc, out, err), name, suffix in zip(
        results, ("dur", "size"), (".db3", ".mcap"), strict=True
    ):
        assert rc == 0, err
        recorded, received = summary_counts(out)
        path = tmp_path / name
        info = load_metadata(path)
        files = info["relative_file_paths"]
        assert len(files) >= 3, files
        assert files == [f"{name}_{i}{suffix}" for i in range(len(files))]
        assert sorted(p.name for p in path.iterdir()) == sorted([*files, "metadata.yaml"])
        counts = check_bag(path)
        assert sum(counts.values()) == recorded == received
        values = seq_values(path, "/split/seq")
        assert values == list(range(values[0], values[0] + len(values)))
        if name == "dur":
            assert all(f["duration"]["nanoseconds"] < 0.6e9 for f in info["files"])
        else:
            sizes = [(path / f).stat().st_size for f in files]
            assert all(s >= 0.5 * 150000 for s in sizes[:-1]) and max(sizes) < 300000, (
                sizes,
                info["files"],
            )
    node.destroy_publisher(imu_pub)
    node.destroy_publisher(seq_pub)


def test_sigkill_then_reindex(graph, procs, tmp_path):
    """kill -9 two recorders (MCAP zstd, sqlite3) mid-run; --reindex; read back."""
    node = graph.node
    seq_pub = node.create_publisher(Int64, "/kill/seq", RELIABLE)
    imu_pub = node.create_publisher(Imu, "/kill/imu", qos_profile_sensor_data)
    seq, imu = Ticker(seq_pub, int64, 1000.0), Ticker(imu_pub, imu_at, 200.0)
    seq.start()
    imu.start()
    bags = {"mcap": tmp_path / "km", "sqlite3": tmp_path / "ks"}
    rec = {
        s: procs.start(
            RECORD_BAG,
            "/kill/seq",
            "/kill/imu",
            "-o",
            str(p),
            "-s",
            s,
            "--compression",
            "zstd",
            "--flush-interval",
            "0.2",
        )
        for s, p in bags.items()
    }
    try:
        wait_for(
            lambda: seq_pub.get_subscription_count() >= 2 and imu_pub.get_subscription_count() >= 2,
            what="both recorders",
        )
        for path in bags.values():  # everything flushed is what the kill leaves
            wait_until(
                lambda path=path: (
                    flushed_count(path, "/kill/seq") > 1200
                    and flushed_count(path, "/kill/imu") > 250
                ),
                30.0,
                f"1200 sequence numbers and 250 Imu flushed to {path.name}",
                poll_s=0.1,
            )
        sent_before_kill = len(seq.times)
        for proc in rec.values():
            proc.kill()
        for proc in rec.values():
            assert procs.finish(proc, None)[0] == -9
    finally:
        seq.stop()
        imu.stop()
    for storage, path in bags.items():
        assert not (path / "metadata.yaml").exists()
        done = run_cli(RECORD_BAG, "--reindex", str(path))
        assert done.returncode == 0, done.stderr
        assert "reindexed" in done.stdout
        counts = check_bag(path)
        values = seq_values(path, "/kill/seq")
        assert values == list(range(values[0], values[0] + len(values)))
        # everything up to about the last flush (0.2 s) before the kill is there
        assert 1000 < len(values) <= sent_before_kill + 50, (storage, len(values))
        assert counts["/kill/imu"] > 200
        if storage == "mcap":
            assert "repaired" in done.stdout
    node.destroy_publisher(seq_pub)
    node.destroy_publisher(imu_pub)


def test_full_disk_and_overwrite(graph, procs, tmp_path):
    """A file-size limit (EFBIG, what a full disk looks like to the recorder): one line, exit
    1, the part written reindexable. --overwrite replaces an old bag.
    """
    node = graph.node
    imu_pub = node.create_publisher(Imu, "/full/imu", qos_profile_sensor_data)
    imu = Ticker(imu_pub, lambda i: imu_at(i, 1000.0), 1000.0)
    imu.start()
    old = small_bag(tmp_path / "old", n=10)

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))

    # the overwriting recorder subscribes first and stops 500 messages after the full one
    # has failed, so it records at least what that one did (~600 messages in 200 kB)
    over = procs.start(RECORD_BAG, "/full/imu", "-o", str(old), "--overwrite")
    try:
        wait_for(
            lambda: graph.subscribers("/full/imu") >= 1, timeout=30, what="the overwriting recorder"
        )
        full = procs.start(
            RECORD_BAG,
            "/full/imu",
            "-o",
            str(tmp_path / "full"),
            "--flush-interval",
            "0.1",
            preexec_fn=limit,
        )
        rc, out, err = procs.finish(full, None, timeout=30)
        imu.wait_published(500, "Imu messages after the full recorder failed")
        rc2, _out2, err2 = procs.finish(over, signal.SIGINT, timeout=30)
    finally:
        imu.stop()
    assert rc == 1, (out, err)
    lines = [line for line in err.splitlines() if line.startswith("record_bag: error: ")]
    assert len(lines) == 1 and "File too large" in lines[0] and "--reindex" in lines[0]
    assert not [line for line in err.splitlines() if "Traceback" in line]
    m = re.search(r"; (\d+) of the (\d+) messages written are on disk", lines[0])
    assert m, lines[0]
    result = bag_io.reindex(tmp_path / "full")
    assert result.counts["/full/imu"] > 100
    assert result.message_count == int(m.group(1)) <= int(m.group(2))  # what it said
    check_bag(tmp_path / "full")
    assert rc2 == 0, err2
    counts = check_bag(old)
    assert set(counts) == {"/full/imu"} and counts["/full/imu"] > 200
    node.destroy_publisher(imu_pub)


def test_play_1khz_timing(graph, procs, tmp_path):
    """A 1 kHz Imu bag played while a subscriber here timestamps the arrivals (DDS reception
    time): the player's own median |publish - due| within 2 ms, the median |arrival -
    recorded| (constant latency removed) within 10 ms: the arrival is timed by this
    process's DDS thread, late by whatever else the machine runs (5 ms at load 10 on 2
    cores); a player that sent in bursts would be off by the burst's length.
    """
    n = 3000
    stamps = 2000 * NS + np.arange(n, dtype=np.int64) * 1_000_000
    path = tmp_path / "khz"
    with bag_io.BagWriter(path, compression="zstd") as bag:
        bag.write_imu_series("/khz/imu", stamps, np.zeros(n), "k", qos=bag_io.sensor_data_qos(1000))
    got = graph.collect_received(
        Imu, "/khz/imu", QoSProfile(depth=5000, reliability=SENSOR.reliability)
    )
    report = tmp_path / "timing.json"
    proc = procs.start(
        PLAY_BAG, str(path), "--wait-for-subscribers", "10", "--timing-json", str(report)
    )
    rc, out, err = procs.finish(proc, None, timeout=60)
    assert rc == 0, err
    wait_for(lambda: len(got) >= n, timeout=30.0, what="all 1 kHz messages")
    timing = json.loads(report.read_text())
    assert timing["published"] == n
    assert timing["median_ms"] <= 2.0, timing
    arrival = np.array([a for a, _ in got], dtype=np.int64)
    recorded = np.array([m.header.stamp.sec * NS + m.header.stamp.nanosec for _, m in got])
    offset = arrival - recorded
    err_ms = np.abs(offset - np.median(offset)) / 1e6
    assert np.median(err_ms) <= 10.0, np.median(err_ms)
    assert "median" in out and "p95" in out


def test_play_remap_topics_offset_rate_clock_restamp_latched(graph, procs, tmp_path):
    """--topics, --remap, --start-offset, --rate, --clock, --restamp, QoS as recorded (a
    transient-local topic reaches a subscriber that joins after it was published).
    """
    offset = 3 * NS  # header stamps 3 s before the record times
    bag = small_bag(tmp_path / "opts", n=300, rate=100.0, stamp_offset_ns=offset)
    imu = graph.collect_received(Imu, "/o/imu", SENSOR)  # DDS arrival: no executor backlog
    orig = graph.collect(Imu, "/t/imu", SENSOR)
    clock = graph.collect(Clock, "/clock", SENSOR)  # ClockQoS is best effort
    early = graph.collect(String, "/t/latched", QoSProfile(depth=10))  # volatile, from the start
    proc = procs.start(
        PLAY_BAG,
        str(bag),
        "--topics",
        "/t/imu",
        "/t/latched",
        "--remap",
        "/t/imu:=/o/imu",
        "--start-offset",
        "1",
        "--rate",
        "2",
        "--clock",
        "50",
        "--restamp",
        "--wait-for-subscribers",
        "10",
        "--delay",
        "1.5",
        "--timing-json",
        str(tmp_path / "timing.json"),
    )
    wait_for(lambda: len(early) == 1, what="the latched message")  # published at 1 s = the
    late = graph.collect(String, "/t/latched", LATCHED)  # start offset; this one joins later
    rc, _out, err = procs.finish(proc, None, timeout=30)
    assert rc == 0, err
    assert not orig and len(imu) == 200  # 300 at 100 Hz minus the first second
    assert [m.data for _, m in early] == ["hello"]
    assert [m.data for _, m in late] == ["hello"]  # transient local, as recorded
    # on the recorded schedule at rate 2, give or take the player's own |publish - due|,
    # which it reports (a loaded machine delays a process now and then)
    timing = json.loads((tmp_path / "timing.json").read_text())
    worst_ns, median_ns = timing["max_ms"] * 1e6, timing["median_ms"] * 1e6
    wall = np.array([a for a, _ in imu]) / 1e9
    assert (wall[-1] - wall[0]) == pytest.approx(199 / 100 / 2, abs=0.15 + worst_ns / 1e9)
    record = 5 * NS + 1 * NS + np.arange(200) * 10_000_000  # what was recorded, after 1 s
    stamps = np.array([m.header.stamp.sec * NS + m.header.stamp.nanosec for _, m in imu])
    # restamped with the /clock time, i.e. the record times, not the older header stamps
    late = np.abs(stamps - record)  # bag-time lateness of each publish (x rate 2 on the wall)
    assert np.median(late) < 4_000_000 + 2 * median_ns, (late, timing)
    assert np.max(late) < 200_000_000 + 2 * worst_ns, (late, timing)
    ticks = np.array([m.clock.sec * NS + m.clock.nanosec for _, m in clock])
    assert len(ticks) > 30 and np.all(np.diff(ticks) > 0)
    assert ticks[0] == pytest.approx(record[0], abs=30_000_000)


def test_play_clock_drives_a_use_sim_time_recorder(graph, procs, tmp_path):
    """A recorder with --use-sim-time takes its record times from play_bag's /clock. The
    recorder is the played topic's only subscriber, so --wait-for-subscribers waits for it
    (it subscribes once it sees the player's publisher).
    """
    bag = small_bag(tmp_path / "opts", n=300, rate=100.0, latched=False)
    simrec = procs.start(
        RECORD_BAG,
        "/t/imu",
        "-o",
        str(tmp_path / "simtime"),
        "--use-sim-time",
        "--discovery-interval",
        "0.05",
    )
    proc = procs.start(
        PLAY_BAG,
        str(bag),
        "--topics",
        "/t/imu",
        "--start-offset",
        "1",
        "--rate",
        "2",
        "--clock",
        "50",
        "--wait-for-subscribers",
        "60",
    )
    rc, _out, err = procs.finish(proc, None, timeout=90)
    assert rc == 0, err
    assert "no subscriber" not in err
    rc, _out, err = procs.finish(simrec, signal.SIGINT)
    assert rc == 0, err
    # of the 200 played, those sent before the recorder's side of discovery had settled
    # (play_bag allows 0.2 s for it) are missing: a loaded machine takes longer
    assert check_bag(tmp_path / "simtime")["/t/imu"] > 0
    record = 5 * NS + 1 * NS + np.arange(200) * 10_000_000  # what was recorded, after 1 s
    with bag_io.open_bag(tmp_path / "simtime") as reader:
        times = np.array([t for _, _, t, _ in reader.messages()])
    assert np.all(np.diff(times) >= 0)
    assert record[0] - 0.1 * NS <= times[0] and times[-1] <= record[-1] + 0.1 * NS


def plain_rosbags_bag(path: Path, n: int = 200) -> Path:
    """A bag written with rosbags' own Writer: metadata version 8, no offered QoS stored,
    rosbags' file naming (NAME.mcap), header stamps from 0 s at 200 Hz.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    t = store.types
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/plain/imu", IMU, typestore=store)
        for i in range(n):
            ns = i * 5_000_000
            msg = t[IMU](
                header=t["std_msgs/msg/Header"](
                    stamp=t["builtin_interfaces/msg/Time"](sec=ns // NS, nanosec=ns % NS),
                    frame_id="plain",
                ),
                orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
                orientation_covariance=np.zeros(9),
                angular_velocity=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                angular_velocity_covariance=np.zeros(9),
                linear_acceleration=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=9.8),
                linear_acceleration_covariance=np.zeros(9),
            )
            writer.write(conn, ns, store.serialize_cdr(msg, IMU))
    return path


def test_play_sqlite3_and_plain_rosbags_bags_with_loop(graph, procs, tmp_path):
    """A sqlite3 bag (BagWriter), looped until Ctrl-C, and a bag from rosbags' own Writer
    (v8, no QoS stored: played reliable); header stamps stay as recorded without --restamp.
    """
    sq = small_bag(
        tmp_path / "sq", n=50, rate=100.0, storage="sqlite3", latched=False, stamp_offset_ns=2 * NS
    )
    plain = plain_rosbags_bag(tmp_path / "plain")
    assert (plain / "plain.mcap").is_file()
    with bag_io.open_bag(plain) as reader:
        assert reader.offered_qos("/plain/imu") == ""
        (plan,) = player.plan_topics(reader)
        assert (plan.qos.reliability, plan.qos.durability) == ("reliable", "volatile")
    got = graph.collect(Imu, "/t/imu", SENSOR)
    floor = graph.collect(Imu, "/plain/imu", QoSProfile(depth=1000))  # reliable request
    loop = procs.start(
        PLAY_BAG,
        str(sq),
        "--loop",
        "--rate",
        "4",
        "--topics",
        "/t/imu",
        "--wait-for-subscribers",
        "10",
    )
    played = procs.start(PLAY_BAG, str(plain), "--rate", "5", "--wait-for-subscribers", "10")
    wait_for(lambda: len(got) >= 120, what="three passes of the sqlite3 bag")
    rc, out, err = procs.finish(loop, signal.SIGINT)
    assert rc == 0, err
    assert "stopped" in out and int(re.search(r"\((\d+) pass", out).group(1)) >= 2
    first = [m.header.stamp.sec * NS + m.header.stamp.nanosec for _, m in got[:50]]
    assert set(first) <= {3 * NS + k * 10_000_000 for k in range(50)}  # kept: record - 2 s
    rc, out, err = procs.finish(played, None, timeout=30)
    assert rc == 0, err
    wait_for(lambda: len(floor) == 200, timeout=3.0, what="the plain rosbags bag")
    stamps = [m.header.stamp.sec * NS + m.header.stamp.nanosec for _, m in floor]
    assert stamps == [i * 5_000_000 for i in range(200)]  # reliable: every one, in order


def _analyzer_result(graph, ns: str) -> dict:
    vals: dict[str, list] = {}
    for key, topic in (
        ("peak", "transmissibility/peak"),
        ("resonance", "transmissibility/resonance_frequency"),
        ("seat", "seat_value"),
    ):
        vals[key] = graph.collect(Float64, f"{ns}/{topic}", QoSProfile(depth=100))
    return vals


@pytest.mark.skipif(
    not (BIN / "analyzer").exists() or not (BIN / "analyze_bag").exists(),
    reason="needs the analyzer and analyze_bag executables (seat_analysis)",
)
@pytest.mark.parametrize("clock", [False, True], ids=["wall_clock", "bag_clock"])
def test_roundtrip_simulator_record_play_analyzer(graph, procs, tmp_path, clock):
    """simulator -> record_bag -> play_bag -> analyzer gives what analyze_bag gives on the
    recorded bag: once the replay has ended (idle_flush_s), the analyzer's result includes
    the samples it held back for alignment, so with every message delivered the results
    agree to 1e-9. Best effort may lose a message on a loaded machine, and then the record
    is another one (a gap splits it): such a replay is played again, into a new analyzer.
    bag_clock: the README's way, play_bag --clock and the analyzer on use_sim_time.
    """
    bag = tmp_path / "round"
    sim = procs.start(
        str(BIN / "simulator"),
        "--ros-args",
        "-p",
        "rate:=200.0",
        "-p",
        "excitation:=em",
        "-p",
        "em_class:=EM6",
    )
    rec = procs.start(RECORD_BAG, "-o", str(bag))  # the suite's default topics
    # 4.25 s at 200 Hz in the bag (it flushes every second), then about 1 s more: 1 s
    # segments, 0.5 s hops, the record is not a whole number of hops
    wait_until(
        lambda: flushed_count(bag, "/seat/floor/imu") >= 850,
        60.0,
        "4.25 s of floor samples in the bag",
        poll_s=0.2,
    )
    rc, _out, err = procs.finish(rec, signal.SIGINT)
    assert rc == 0, err
    procs.finish(sim, signal.SIGINT)
    counts = check_bag(bag)
    assert counts["/seat/floor/imu"] > 700
    expected_json = tmp_path / "expected.json"
    expect = procs.start(
        str(BIN / "analyze_bag"),
        str(bag),
        "--resolution",
        "1.0",
        "--json",
        str(expected_json),
        "--quiet",
    )
    diagnostics = graph.collect(DiagnosticArray, "/diagnostics", QoSProfile(depth=100))

    def replay_status(ns):
        for _, msg in reversed(diagnostics):
            for status in msg.status:
                if status.hardware_id == f"{ns}/analyzer":
                    return {kv.key: kv.value for kv in status.values}
        return {}

    def replay(ns):
        """The bag played into a new analyzer in `ns`: (analyzer, results, its status once
        it has published the result of the whole replay).
        """
        analyzer = procs.start(
            str(BIN / "analyzer"),
            "--ros-args",
            "-r",
            f"__ns:={ns}",
            "-p",
            "resolution_hz:=1.0",
            "-p",
            "update_rate_hz:=5.0",
            "-p",
            f"use_sim_time:={str(clock).lower()}",
        )
        results = _analyzer_result(graph, ns)
        wait_for(lambda: graph.subscribers(f"{ns}/floor/imu") >= 1, what="the analyzer")
        done = run_cli(
            PLAY_BAG,
            str(bag),
            "--topics",
            "/seat/floor/imu",
            "/seat/cushion/imu",
            "--remap",
            f"/seat/floor/imu:={ns}/floor/imu",
            "--remap",
            f"/seat/cushion/imu:={ns}/cushion/imu",
            "--rate",
            "4",
            "--wait-for-subscribers",
            "30",
            *(["--clock"] if clock else []),
        )
        assert done.returncode == 0, done.stderr
        wait_for(
            lambda: replay_status(ns).get("idle_flushes") == "1",
            timeout=30,
            what="the analyzer's result of the whole replay",
        )
        return analyzer, results, replay_status(ns)

    def every_message(status):
        return (
            int(status["received_floor"]) == counts["/seat/floor/imu"]
            and int(status["received_seat"]) == counts["/seat/cushion/imu"]
        )

    for attempt in range(3):
        analyzer, results, status = replay(f"/replay{attempt or ''}")
        if every_message(status):
            break
        procs.finish(analyzer, signal.SIGINT)
    assert every_message(status), f"three replays lost messages: {status}"
    rc, _, err = procs.finish(expect, None, timeout=60)
    assert rc == 0, err
    expected = json.loads(expected_json.read_text())
    offline = {
        "peak": expected["peak_transmissibility"],
        "resonance": expected["resonance_frequency_hz"],
        "seat": expected["seat_value"],
    }

    def latest():  # the last value on each result topic
        return {k: v[-1][1].data for k, v in results.items() if v}

    # the idle result is published just before its status, on other topics (the update
    # before it, without the held-back samples, differs by about 1e-7)
    wait_until(
        lambda: all(
            math.isclose(latest().get(k, math.nan), x, rel_tol=1e-9) for k, x in offline.items()
        ),
        30.0,
        lambda: f"the result of analyze_bag {offline}; live {latest()}, {status}",
    )
    procs.finish(analyzer, signal.SIGINT)
