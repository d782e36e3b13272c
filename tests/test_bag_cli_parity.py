"""record_bag / play_bag take `ros2 bag`'s (Jazzy) flags; bag_info prints what `ros2 bag info`
does, checked against the independent mcap reader.
"""

import json
import subprocess
from pathlib import Path
from types import SimpleNamespace

import pytest
from mcap.reader import make_reader

from seat_bringup import cli_bag_info, cli_play_bag, cli_record_bag
from seat_bringup.qos_overrides import load_qos_overrides
from seat_common.bag import open_bag

pytestmark = pytest.mark.unit

REPO = Path(__file__).resolve().parents[1]
BAG = REPO / "bags/rig_sweep"


def record_args(*argv):
    return cli_record_bag.build_parser().parse_args(list(argv))


@pytest.mark.parametrize(
    "argv,expected",
    [
        ((), "none"),
        (("--compression", "zstd"), "zstd"),
        (("--compression-mode", "message", "--compression-format", "zstd"), "zstd-message"),
        (("--compression-mode", "file", "--compression-format", "zstd"), "zstd-file"),
        (("--storage-preset-profile", "zstd_fast"), "zstd"),
        (("--storage-preset-profile", "zstd_small", "--compression", "zstd"), "zstd"),
    ],
)
def test_record_compression_spellings(argv, expected):
    assert cli_record_bag._compression(record_args(*argv)) == expected


@pytest.mark.parametrize(
    "argv,needle",
    [
        (("--compression-mode", "message"), "go together"),
        (("--compression-format", "zstd"), "go together"),
        (("--compression", "zstd", "--compression-mode", "file", "--compression-format", "zstd"),
         "different"),
        (("-s", "sqlite3", "--storage-preset-profile", "zstd_fast"), "mcap preset"),
    ],
)  # fmt: skip
def test_record_compression_conflicts_are_refused(argv, needle):
    with pytest.raises(ValueError, match=needle):
        cli_record_bag._compression(record_args(*argv))


def test_record_short_flags_and_topics_option():
    a = record_args("-b", "200000", "-d", "30", "--topics", "/a", "/b", "/c")
    assert (a.max_bag_size, a.max_bag_duration) == (200000, 30.0)
    assert a.topics_option == ["/a", "/b", "/c"]


def test_qos_overrides_file(tmp_path):
    good = tmp_path / "qos.yaml"
    good.write_text("/seat/floor/imu:\n  reliability: best_effort\n  depth: 50\n")
    (spec,) = load_qos_overrides(good).values()
    assert (spec.reliability, spec.depth, spec.durability) == ("best_effort", 50, "volatile")
    bad = tmp_path / "bad.yaml"
    bad.write_text("/x:\n  reliability: sometimes\n")
    with pytest.raises(ValueError, match=r"/x.*reliability"):
        load_qos_overrides(bad)
    bad.write_text("/x:\n  colour: red\n")
    with pytest.raises(ValueError, match="unknown QoS keys colour"):
        load_qos_overrides(bad)


def test_play_flags_and_regex_selection():
    parser = cli_play_bag.build_parser()
    a = parser.parse_args(
        [str(BAG), "-m", "/a:=/b", "/c:=/d", "-m", "/e:=/f", "-d", "1.5", "-x", "imu$"]
    )
    assert a.remap == ["/a:=/b", "/c:=/d", "/e:=/f"] and a.delay == 1.5
    with open_bag(BAG) as reader:
        assert cli_play_bag._topics(reader, a) == [
            "/seat/excitation/frequency",
            "/seat/joint_states",
        ]
        b = parser.parse_args([str(BAG), "--topics", "/seat/joint_states", "-e", "floor"])
        assert cli_play_bag._topics(reader, b) == ["/seat/floor/imu", "/seat/joint_states"]
        c = parser.parse_args([str(BAG), "-e", "nothing_matches"])
        with pytest.raises(ValueError, match="no topic"):
            cli_play_bag._topics(reader, c)
        assert (
            cli_play_bag._topics(
                reader, SimpleNamespace(topics=None, regex=None, exclude_regex=None)
            )
            is None
        )


def test_bag_info_matches_the_mcap_reader():
    info = cli_bag_info.bag_info(BAG)
    with open(BAG / "rig_sweep.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    channels = {c.id: c.topic for c in summary.channels.values()}
    counts = {channels[i]: n for i, n in summary.statistics.channel_message_counts.items()}
    assert {t["topic"]: t["count"] for t in info["topics"]} == counts
    assert info["messages"] == summary.statistics.message_count
    assert info["start_ns"] == summary.statistics.message_start_time
    assert info["end_ns"] == summary.statistics.message_end_time
    assert info["size_bytes"] == (BAG / "rig_sweep.mcap").stat().st_size
    assert info["storage"] == "mcap" and info["files"] == ["rig_sweep.mcap"]


@pytest.mark.ros
def test_bag_info_command(tmp_path):
    done = subprocess.run(
        ["bag_info", str(BAG), "--json"], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["messages"] == cli_bag_info.bag_info(BAG)["messages"]
    shown = subprocess.run(["bag_info", str(BAG)], capture_output=True, text=True, timeout=60)
    assert "Topic: /seat/floor/imu | Type: sensor_msgs/msg/Imu | Count: 24000" in shown.stdout
    bad = subprocess.run(
        ["bag_info", str(tmp_path / "none")], capture_output=True, text=True, timeout=60
    )
    assert bad.returncode == 1 and len(bad.stderr.strip().splitlines()) == 1


@pytest.mark.ros
def test_record_takes_the_qos_of_the_overrides_file(tmp_path):
    """A reliable publisher; the overrides file makes record_bag's subscription best effort
    (what the graph shows of it), while another topic keeps the offered QoS.
    """
    import signal

    from background_node import BackgroundNode
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String
    from waiting import wait_until

    overrides = tmp_path / "qos.yaml"
    overrides.write_text("/parity/a:\n  reliability: best_effort\n  depth: 7\n")
    bg = BackgroundNode("parity_pub")
    pub_a = bg.node.create_publisher(String, "/parity/a", QoSProfile(depth=10))
    pub_b = bg.node.create_publisher(String, "/parity/b", QoSProfile(depth=10))
    bg.start()
    proc = subprocess.Popen(
        ["record_bag", "/parity/a", "/parity/b", "-o", str(tmp_path / "bag")]
        + ["--qos-profile-overrides-path", str(overrides), "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:

        def subscription(topic):
            infos = bg.node.get_subscriptions_info_by_topic(topic)
            return infos[0].qos_profile if infos else None

        wait_until(
            lambda: subscription("/parity/a") and subscription("/parity/b"),
            60,
            "record_bag's subscriptions",
        )
        a, b = subscription("/parity/a"), subscription("/parity/b")
        assert a.reliability == ReliabilityPolicy.BEST_EFFORT  # (the graph does not show depth)
        assert b.reliability == ReliabilityPolicy.RELIABLE
        pub_a.publish(String(data="x"))
        pub_b.publish(String(data="y"))
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
        bg.close()
    assert proc.returncode == 0, err
