"""seat_common.bag: rosbag2 writing/reading, checked against independent readers."""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path

import numpy as np
import pytest
import yaml
import zstandard
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from seat_common import bag as bag_io
from seat_common.bag import BagError, BagWriter

pytestmark = pytest.mark.ros

G = 9.80665
RATE = 500
N = 2000
T0_NS = 1_700_000_000_123_456_789  # not representable in float64 seconds to the ns
STAMPS = T0_NS + np.arange(N, dtype=np.int64) * (1_000_000_000 // RATE)
T = np.arange(N) / RATE
FLOOR_Z = 0.8 * np.sin(2 * np.pi * 3.0 * T)
CUSHION_Z = 1.3 * np.sin(2 * np.pi * 3.0 * T + 0.4)
CUSHION_XY = np.column_stack([0.01 * np.cos(T), -0.02 * np.sin(T)])
FREQ = 3.0 + 0.001 * np.arange(N)
JOINT_NAMES = ["suspension", "cushion"]
JOINT_POS = np.column_stack([0.01 * np.sin(T), 0.002 * np.cos(T)])
JOINT_VEL = np.column_stack([0.1 * np.cos(T), -0.02 * np.sin(T)])
JOINT_EFF = np.column_stack([100.0 + T, 50.0 - T])

FLOOR, CUSHION = "/seat/floor/imu", "/seat/cushion/imu"
FREQ_TOPIC, JOINTS = "/seat/excitation/frequency", "/seat/joint_states"
RESULT = "/seat/optimizer/result"
TOPICS = {
    FLOOR: "sensor_msgs/msg/Imu",
    CUSHION: "sensor_msgs/msg/Imu",
    FREQ_TOPIC: "std_msgs/msg/Float64",
    JOINTS: "sensor_msgs/msg/JointState",
    RESULT: "std_msgs/msg/String",
}
COUNTS = {FLOOR: N, CUSHION: N, FREQ_TOPIC: N, JOINTS: N, RESULT: 1}
VARIANTS = [
    ("mcap", None),
    ("mcap", "zstd"),
    ("sqlite3", None),
    ("sqlite3", "zstd"),
    ("mcap", "zstd-message"),
    ("sqlite3", "zstd-file"),
]
JAZZY = get_typestore(Stores.ROS2_JAZZY)


def write_suite(path: Path, storage: str, compression: str | None) -> Path:
    with BagWriter(path, storage=storage, compression=compression) as bag:
        bag.add_topic(FLOOR, "sensor_msgs/msg/Imu", qos="sensor_data")
        bag.add_topic(CUSHION, "sensor_msgs/msg/Imu", qos=bag_io.sensor_data_qos())
        bag.add_topic(FREQ_TOPIC, "std_msgs/msg/Float64", qos="reliable")
        bag.add_topic(JOINTS, "sensor_msgs/msg/JointState", qos="reliable")
        bag.add_topic(RESULT, "std_msgs/msg/String", qos="transient_local")
        # one topic written on its own, the rest interleaved in time
        assert bag.write_imu_series(FLOOR, STAMPS, FLOOR_Z, "floor_imu") == N
        written = bag.write_interleaved(
            {
                CUSHION: bag_io.imu_records(
                    STAMPS,
                    CUSHION_Z,
                    "cushion_imu",
                    CUSHION_XY,
                    add_gravity=False,
                    accel_noise_variance=0.04,
                ),
                FREQ_TOPIC: bag_io.float64_records(STAMPS, FREQ),
                JOINTS: bag_io.joint_state_records(
                    STAMPS, JOINT_NAMES, JOINT_POS, JOINT_VEL, JOINT_EFF
                ),
            }
        )
        assert written == 3 * N
        bag.write(RESULT, int(STAMPS[0]), JAZZY.types["std_msgs/msg/String"](data='{"ok": 1}'))
        assert bag.message_counts == COUNTS
    return path


@pytest.fixture(scope="module", params=VARIANTS, ids=lambda v: f"{v[0]}-{v[1] or 'plain'}")
def suite(request, tmp_path_factory):
    storage, compression = request.param
    path = tmp_path_factory.mktemp("bags") / f"{storage}_{compression or 'plain'}"
    return write_suite(path, storage, compression), storage, compression


def storage_file(path: Path) -> Path:
    (f,) = [x for x in path.iterdir() if x.name != "metadata.yaml"]
    return f


def load_metadata(path: Path) -> dict:
    with open(path / "metadata.yaml", encoding="utf-8") as fh:
        return yaml.safe_load(fh)["rosbag2_bagfile_information"]


# ---------------------------------------------------------------------------------------------
# (a) our own reader
# ---------------------------------------------------------------------------------------------
def test_own_reader_round_trip(suite):
    path, _, _ = suite
    assert bag_io.list_topics(path) == TOPICS
    assert bag_io.bag_message_counts(path) == COUNTS

    floor = bag_io.read_acceleration(path, FLOOR)
    assert floor.topic == FLOOR and floor.msgtype == "sensor_msgs/msg/Imu"
    assert floor.frame_id == "floor_imu" and len(floor) == N
    assert floor.stamp_ns.dtype == np.int64
    np.testing.assert_array_equal(floor.stamp_ns, STAMPS)  # exact to the nanosecond
    np.testing.assert_array_equal(floor.receive_ns, STAMPS)
    np.testing.assert_array_equal(floor.value, FLOOR_Z + G)  # gravity added, not removed
    np.testing.assert_allclose(floor.stamp_s, STAMPS / 1e9, rtol=0, atol=1e-6)
    assert abs(float(np.mean(floor.value)) - G) < 0.01

    cushion = bag_io.read_acceleration(path, CUSHION)
    np.testing.assert_array_equal(cushion.value, CUSHION_Z)  # add_gravity=False
    np.testing.assert_array_equal(
        bag_io.read_acceleration(path, CUSHION, "x").value, CUSHION_XY[:, 0]
    )
    np.testing.assert_array_equal(
        bag_io.read_acceleration(path, CUSHION, "y").value, CUSHION_XY[:, 1]
    )

    stamp_s, values = bag_io.read_float64(path, FREQ_TOPIC)
    np.testing.assert_array_equal(values, FREQ)
    np.testing.assert_array_equal(stamp_s, STAMPS / 1e9)


def test_own_reader_messages_and_deserialize(suite):
    path, _, _ = suite
    with bag_io.open_bag(path) as bag:
        assert bag.message_count == 4 * N + 1
        assert bag.start_ns == STAMPS[0] and bag.end_ns == STAMPS[-1]
        joints = [bag.deserialize(raw, t) for _, t, _, raw in bag.messages([JOINTS])]
        assert len(joints) == N
        assert list(joints[7].name) == JOINT_NAMES
        np.testing.assert_array_equal(np.array([m.position for m in joints]), JOINT_POS)
        np.testing.assert_array_equal(np.array([m.velocity for m in joints]), JOINT_VEL)
        np.testing.assert_array_equal(np.array([m.effort for m in joints]), JOINT_EFF)
        stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in joints]
        assert stamps == STAMPS.tolist()

        cushion = next(bag.deserialize(raw, t) for _, t, _, raw in bag.messages([CUSHION]))
        assert cushion.header.frame_id == "cushion_imu"
        assert cushion.orientation_covariance[0] == -1.0
        assert list(cushion.angular_velocity_covariance) == [0.0] * 9
        assert (
            cushion.angular_velocity.x,
            cushion.angular_velocity.y,
            cushion.angular_velocity.z,
        ) == (0.0, 0.0, 0.0)
        np.testing.assert_array_equal(
            cushion.linear_acceleration_covariance, np.diag([0.04] * 3).ravel()
        )
        floor = next(bag.deserialize(raw, t) for _, t, _, raw in bag.messages([FLOOR]))
        assert list(floor.linear_acceleration_covariance) == [0.0] * 9

        assert "best_effort" in bag.offered_qos(FLOOR)
        assert "transient_local" in bag.offered_qos(RESULT)
        msgdef, digest = bag.message_definition(FLOOR)
        assert "geometry_msgs/Vector3 linear_acceleration" in msgdef
        assert digest == JAZZY.hash_rihs01("sensor_msgs/msg/Imu")

    # all topics merged in record-time order
    times = [ts for _, _, ts, _ in bag_io.iter_messages(path)]
    assert len(times) == 4 * N + 1 and times == sorted(times)
    topics = {t for t, _, _, _ in bag_io.iter_messages(path, [FLOOR, FREQ_TOPIC])}
    assert topics == {FLOOR, FREQ_TOPIC}


# ---------------------------------------------------------------------------------------------
# (b) independent MCAP reader, sqlite3 directly
# ---------------------------------------------------------------------------------------------
def test_independent_storage_readers(suite):
    path, storage, compression = suite
    meta_counts = {
        x["topic_metadata"]["name"]: x["message_count"]
        for x in load_metadata(path)["topics_with_message_count"]
    }
    assert meta_counts == COUNTS
    if compression == "zstd-message":  # every payload is a zstd frame holding the CDR
        assert storage == "mcap"
        with open(storage_file(path), "rb") as fh:
            counts: dict[str, int] = {}
            for _, channel, message in make_reader(fh).iter_messages(topics=[FLOOR, CUSHION]):
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
                assert message.data[:4] == b"\x28\xb5\x2f\xfd"
                if channel.topic == FLOOR and counts[FLOOR] == 3:
                    msg = JAZZY.deserialize_cdr(
                        zstandard.decompress(message.data), "sensor_msgs/msg/Imu"
                    )
                    assert msg.linear_acceleration.z == FLOOR_Z[2] + G
        assert counts == {FLOOR: N, CUSHION: N}
        return

    if storage == "sqlite3":
        db_file = storage_file(path)
        if compression == "zstd-file":  # the whole .db3 is one zstd stream
            assert db_file.name.endswith(".db3.zstd")
            plain = db_file.parent.parent / f"{db_file.parent.name}_unpacked.db3"
            with open(db_file, "rb") as src, open(plain, "wb") as dst:
                zstandard.ZstdDecompressor().copy_stream(src, dst)
            db_file = plain
        db = sqlite3.connect(db_file)
        try:
            rows = db.execute(
                "SELECT t.name, count(*) FROM messages m JOIN topics t ON m.topic_id = t.id"
                " GROUP BY t.name"
            ).fetchall()
            assert dict(rows) == meta_counts
            qos = dict(db.execute("SELECT name, offered_qos_profiles FROM topics").fetchall())
            assert all(qos[t] for t in TOPICS) and "best_effort" in qos[FLOOR]
            defs = dict(
                db.execute("SELECT topic_type, encoded_message_definition FROM message_definitions")
            )
            assert "geometry_msgs/Vector3 linear_acceleration" in defs["sensor_msgs/msg/Imu"]
            (blob,) = db.execute("SELECT data FROM messages LIMIT 1").fetchone()
            is_zstd = bytes(blob[:4]) == b"\x28\xb5\x2f\xfd"
            assert is_zstd == (compression == "zstd")
        finally:
            db.close()
        return

    with open(storage_file(path), "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        schemas = {s.name: s for s in summary.schemas.values()}
        assert set(schemas) == set(TOPICS.values())
        for schema in schemas.values():
            assert schema.encoding == "ros2msg" and schema.data
        assert b"geometry_msgs/Vector3 linear_acceleration" in schemas["sensor_msgs/msg/Imu"].data
        assert b"string[] name" in schemas["sensor_msgs/msg/JointState"].data
        channels = {c.topic: c for c in summary.channels.values()}
        assert set(channels) == set(TOPICS)
        for ch in channels.values():
            assert ch.message_encoding == "cdr"
            assert yaml.safe_load(ch.metadata["offered_qos_profiles"])
        assert {c.compression for c in summary.chunk_indexes} == {"zstd" if compression else ""}

        counts: dict[str, int] = {}
        imu: dict[str, list] = {FLOOR: [], CUSHION: []}
        for _, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic in imu:
                stamp = decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec
                assert message.log_time == stamp
                imu[channel.topic].append(
                    (
                        stamp,
                        decoded.linear_acceleration.z,
                        decoded.orientation_covariance[0],
                        decoded.header.frame_id,
                    )
                )
    assert counts == meta_counts
    for topic, expected_z, frame in (
        (FLOOR, FLOOR_Z + G, "floor_imu"),
        (CUSHION, CUSHION_Z, "cushion_imu"),
    ):
        stamps = np.array([x[0] for x in imu[topic]])
        assert np.all(np.diff(stamps) > 0)  # strictly increasing header stamps
        np.testing.assert_array_equal(stamps, STAMPS)
        np.testing.assert_array_equal([x[1] for x in imu[topic]], expected_z)
        assert {x[2] for x in imu[topic]} == {-1.0}
        assert {x[3] for x in imu[topic]} == {frame}


# ---------------------------------------------------------------------------------------------
# (c) rosbags AnyReader, and metadata.yaml
# ---------------------------------------------------------------------------------------------
def test_anyreader_and_metadata(suite):
    path, storage, compression = suite
    with AnyReader([path]) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == TOPICS
        conns = [c for c in reader.connections if c.topic == FLOOR]
        z = [
            reader.deserialize(raw, c.msgtype).linear_acceleration.z
            for c, _, raw in reader.messages(connections=conns)
        ]
        np.testing.assert_array_equal(z, FLOOR_Z + G)
        conns = [c for c in reader.connections if c.topic == FREQ_TOPIC]
        data = [
            reader.deserialize(raw, c.msgtype).data
            for c, _, raw in reader.messages(connections=conns)
        ]
        np.testing.assert_array_equal(data, FREQ)

    meta = load_metadata(path)
    assert meta["version"] == 9
    assert meta["storage_identifier"] == storage
    assert meta["message_count"] == 4 * N + 1
    assert meta["starting_time"]["nanoseconds_since_epoch"] == STAMPS[0]
    assert meta["duration"]["nanoseconds"] == STAMPS[-1] - STAMPS[0]
    expected_mode = {
        None: "",
        "zstd": "" if storage == "mcap" else "message",
        "zstd-message": "message",
        "zstd-file": "file",
    }[compression]
    assert meta["compression_mode"] == expected_mode
    assert meta["compression_format"] == ("zstd" if expected_mode else "")
    for entry in meta["topics_with_message_count"]:
        tm = entry["topic_metadata"]
        assert tm["serialization_format"] == "cdr"
        assert tm["type"] == TOPICS[tm["name"]]
        assert tm["type_description_hash"].startswith("RIHS01_")
        profiles = tm["offered_qos_profiles"]
        assert isinstance(profiles, list) and len(profiles) == 1
        p = profiles[0]
        assert set(p) == {
            "history",
            "depth",
            "reliability",
            "durability",
            "deadline",
            "lifespan",
            "liveliness",
            "liveliness_lease_duration",
            "avoid_ros_namespace_conventions",
        }
        assert p["deadline"] == {"sec": 9223372036, "nsec": 854775807}
        want = {
            FLOOR: ("best_effort", "volatile", 5),
            CUSHION: ("best_effort", "volatile", 5),
            FREQ_TOPIC: ("reliable", "volatile", 10),
            JOINTS: ("reliable", "volatile", 10),
            RESULT: ("reliable", "transient_local", 1),
        }[tm["name"]]
        assert (p["reliability"], p["durability"], p["depth"]) == want
        assert p["history"] == "keep_last" and p["liveliness"] == "automatic"


# ---------------------------------------------------------------------------------------------
# Writer behaviour and errors
# ---------------------------------------------------------------------------------------------
def small_bag(path: Path, n: int = 10, **kw) -> Path:
    with BagWriter(path, **kw) as bag:
        bag.write_imu_series(FLOOR, STAMPS[:n], FLOOR_Z[:n], "floor_imu")
    return path


def test_overwrite(tmp_path):
    path = small_bag(tmp_path / "bag", 10)
    with pytest.raises(BagError, match="already exists") as err:
        BagWriter(path).open()
    assert "\n" not in str(err.value)
    assert bag_io.bag_message_counts(path) == {FLOOR: 10}  # untouched
    small_bag(path, 20, overwrite=True, storage="sqlite3")
    assert bag_io.bag_message_counts(path) == {FLOOR: 20}
    assert [x.suffix for x in path.iterdir() if x.name != "metadata.yaml"] == [".db3"]

    other = tmp_path / "not_a_bag"
    other.mkdir()
    (other / "notes.txt").write_text("keep me")
    with pytest.raises(BagError, match="not a rosbag2 bag directory"):
        BagWriter(other, overwrite=True).open()
    assert (other / "notes.txt").read_text() == "keep me"
    with pytest.raises(BagError, match="not a rosbag2 bag directory"):
        bag_io.remove_bag(other)
    assert (other / "notes.txt").exists()


def test_unwritable_parent(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(BagError, match="cannot create bag") as err:
        small_bag(blocker / "bag")
    assert "\n" not in str(err.value)
    assert blocker.read_text() == "x"


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores directory permissions")
def test_unwritable_parent_permissions(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(BagError, match="Permission denied"):
            small_bag(locked / "bag")
    finally:
        locked.chmod(0o700)


def test_exception_inside_with_still_finalises_bag_and_remove_bag(tmp_path):
    path = tmp_path / "partial"
    with pytest.raises(RuntimeError, match="boom"), BagWriter(path) as bag:
        bag.write_imu_series(FLOOR, STAMPS[:5], FLOOR_Z[:5], "floor_imu")
        raise RuntimeError("boom")
    assert bag_io.bag_message_counts(path) == {FLOOR: 5}
    assert len(bag_io.read_acceleration(path, FLOOR)) == 5
    assert bag_io.remove_bag(path) is True
    assert not path.exists()
    assert bag_io.remove_bag(path) is False

    path = tmp_path / "discarded"
    with pytest.raises(RuntimeError), BagWriter(path, remove_on_error=True) as bag:
        bag.write_imu_series(FLOOR, STAMPS[:5], FLOOR_Z[:5], "floor_imu")
        raise RuntimeError("boom")
    assert not path.exists()


def test_writer_argument_errors(tmp_path):
    with pytest.raises(ValueError, match="storage"):
        BagWriter(tmp_path / "b", storage="rosbag1")
    with pytest.raises(ValueError, match="compression"):
        BagWriter(tmp_path / "b", compression="lz4")
    with BagWriter(tmp_path / "b") as bag:
        bag.add_topic(FLOOR, "sensor_msgs/msg/Imu", qos="sensor_data")
        with pytest.raises(BagError, match="already added"):
            bag.add_topic(FLOOR, "sensor_msgs/msg/Imu")
        with pytest.raises(BagError, match="must be absolute"):
            bag.add_topic("seat/imu", "sensor_msgs/msg/Imu")
        with pytest.raises(BagError, match="unknown message type"):
            bag.add_topic("/x", "nope_msgs/msg/Nope")
        with pytest.raises(ValueError):
            bag.add_topic("/y", "std_msgs/msg/Float64", qos="fastest")
        with pytest.raises(BagError, match="was not added"):
            bag.write_raw("/z", 1, b"\x00\x01\x00\x00" + bytes(8))
        with pytest.raises(BagError, match="has type sensor_msgs/msg/Imu"):
            bag.write_float64_series(FLOOR, STAMPS[:3], FREQ[:3])
        with pytest.raises(ValueError, match="integer nanoseconds"):
            bag.write_imu_series(FLOOR, STAMPS[:3] / 1e9, FLOOR_Z[:3], "f")
        with pytest.raises(ValueError, match="shape"):
            bag.write_imu_series(FLOOR, STAMPS[:3], FLOOR_Z[:4], "f")
        with pytest.raises(ValueError, match="NaN"):
            bag.write_imu_series(FLOOR, STAMPS[:2], [0.0, float("nan")], "f")
        with pytest.raises(ValueError, match="non-decreasing"):
            bag.write_imu_series(FLOOR, STAMPS[:3][::-1], FLOOR_Z[:3], "f")
        with pytest.raises(ValueError, match="shape"):
            bag.write_joint_states(JOINTS, STAMPS[:3], JOINT_NAMES, JOINT_POS[:3, :1])
        assert bag.message_counts == {FLOOR: 0}


def test_raw_qos_yaml_round_trip(tmp_path):
    custom = bag_io.qos_profile_yaml(
        reliability="best_effort", durability="transient_local", depth=42, deadline=(1, 500)
    )
    with BagWriter(tmp_path / "b", storage="sqlite3") as bag:
        bag.add_topic("/custom", "std_msgs/msg/Float64", qos=custom)
        bag.write_float64_series("/custom", [1, 2, 3], [1.0, 2.0, 3.0])
    with bag_io.open_bag(tmp_path / "b") as reader:
        again = reader.offered_qos("/custom")
    assert yaml.safe_load(again) == yaml.safe_load(custom)
    (p,) = yaml.safe_load(again)
    assert (p["depth"], p["durability"], p["deadline"]) == (
        42,
        "transient_local",
        {"sec": 1, "nsec": 500},
    )
    with pytest.raises(ValueError, match="lacks"):
        bag_io.parse_offered_qos("- history: keep_last\n  depth: 1", strict=True)


def test_reader_decodes_without_full_deserialisation(suite, monkeypatch):
    from seat_common.bag.storage import Storage

    path, _, _ = suite
    calls = []
    original = Storage.deserialize

    def counting(self, raw, msgtype):
        calls.append(msgtype)
        return original(self, raw, msgtype)

    monkeypatch.setattr(Storage, "deserialize", counting)
    floor = bag_io.read_acceleration(path, FLOOR)
    assert len(floor) == N and floor.frame_id == "floor_imu"
    assert len(bag_io.read_float64(path, FREQ_TOPIC)[1]) == N
    assert calls == []  # not even the first message: its frame id comes straight from the CDR


def test_accel_stamped_and_fast_path_equivalence(tmp_path):
    """Header-skipping decoder == full deserialisation, for any frame_id length and BE CDR."""
    t = JAZZY.types
    path = tmp_path / "b"
    expected = {}
    with BagWriter(path) as bag:
        for k in range(10):
            topic = f"/imu{k}"
            stamps, z = STAMPS[:20], FLOOR_Z[:20] + k
            bag.write_imu_series(topic, stamps, z, "f" * k, np.column_stack([z * 2, z * 3]))
            expected[topic] = z
        bag.add_topic("/be", "sensor_msgs/msg/Imu")
        for ts, raw in bag_io.imu_records(STAMPS[:5], FLOOR_Z[:5], "big_endian"):
            msg = JAZZY.deserialize_cdr(raw, "sensor_msgs/msg/Imu")
            bag.write_raw(
                "/be", ts, JAZZY.serialize_cdr(msg, "sensor_msgs/msg/Imu", little_endian=False)
            )
        bag.add_topic("/accel", "geometry_msgs/msg/AccelStamped")
        for i in range(7):
            ns = int(STAMPS[i])
            msg = t["geometry_msgs/msg/AccelStamped"](
                header=t["std_msgs/msg/Header"](
                    stamp=t["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9),
                    frame_id="ab" * i,
                ),
                accel=t["geometry_msgs/msg/Accel"](
                    linear=t["geometry_msgs/msg/Vector3"](x=i + 0.1, y=i + 0.2, z=i + 0.3),
                    angular=t["geometry_msgs/msg/Vector3"](x=9.0, y=9.0, z=9.0),
                ),
            )
            bag.write("/accel", ns + 5, msg)

    with bag_io.open_bag(path) as reader:
        for topic, z in expected.items():
            series = reader.read_acceleration(topic)
            assert series.frame_id == "f" * int(topic[4:])
            np.testing.assert_array_equal(series.value, z + G)
            np.testing.assert_array_equal(series.stamp_ns, STAMPS[:20])
            np.testing.assert_array_equal(reader.read_acceleration(topic, "x").value, 2 * z)
            np.testing.assert_array_equal(reader.read_acceleration(topic, "y").value, 3 * z)
            full = [
                reader.deserialize(raw, t).linear_acceleration.y
                for _, t, _, raw in reader.messages([topic])
            ]
            np.testing.assert_array_equal(full, 3 * z)
    be = bag_io.read_acceleration(path, "/be")
    np.testing.assert_array_equal(be.value, FLOOR_Z[:5] + G)
    np.testing.assert_array_equal(be.stamp_ns, STAMPS[:5])
    accel = bag_io.read_acceleration(path, "/accel", "y")
    assert accel.msgtype == "geometry_msgs/msg/AccelStamped"
    np.testing.assert_array_equal(accel.value, np.arange(7) + 0.2)
    np.testing.assert_array_equal(accel.stamp_ns, STAMPS[:7])
    np.testing.assert_array_equal(accel.receive_ns, STAMPS[:7] + 5)
    with pytest.raises(ValueError, match="axis"):
        bag_io.read_acceleration(path, "/accel", "w")


# ---------------------------------------------------------------------------------------------
# Reader errors
# ---------------------------------------------------------------------------------------------
def assert_bag_error(func, match: str) -> None:
    with pytest.raises(BagError, match=match) as err:
        func()
    assert "\n" not in str(err.value) and str(err.value)


def test_missing_topic_and_wrong_type(tmp_path):
    path = tmp_path / "b"
    with BagWriter(path) as bag:
        bag.write_imu_series(FLOOR, STAMPS[:3], FLOOR_Z[:3], "floor_imu")
        bag.write_float64_series(FREQ_TOPIC, STAMPS[:3], FREQ[:3])
    with pytest.raises(BagError) as err:
        bag_io.read_acceleration(path, "/x")
    assert str(err.value) == (f"topic '/x' not in bag (topics: {FREQ_TOPIC}, {FLOOR})")
    with pytest.raises(BagError) as err:
        bag_io.read_acceleration(path, FREQ_TOPIC)
    assert str(err.value) == (
        f"topic '{FREQ_TOPIC}' has type std_msgs/msg/Float64, "
        "expected sensor_msgs/msg/Imu or geometry_msgs/msg/AccelStamped"
    )
    assert_bag_error(lambda: bag_io.read_float64(path, FLOOR), "expected std_msgs/msg/Float64")
    assert_bag_error(lambda: bag_io.iter_messages(path, ["/nope"]), "not in bag")


def test_missing_and_corrupt_bags(tmp_path):
    assert_bag_error(lambda: bag_io.open_bag(tmp_path / "nothing"), "bag not found")
    assert_bag_error(lambda: bag_io.bag_message_counts(tmp_path / "nothing"), "no metadata")

    empty = tmp_path / "empty"
    empty.mkdir()
    assert_bag_error(lambda: bag_io.list_topics(empty), "not a rosbag2 bag")

    garbage = tmp_path / "garbage"
    garbage.mkdir()
    (garbage / "data.bin").write_bytes(os.urandom(500))
    assert_bag_error(lambda: bag_io.list_topics(garbage), "not a rosbag2 bag")
    assert_bag_error(lambda: bag_io.open_bag(garbage / "data.bin"), "not a rosbag2 bag")

    fake_mcap = tmp_path / "fake_mcap"
    fake_mcap.mkdir()
    (fake_mcap / "fake_mcap.mcap").write_bytes(b"\x89MCAP0\r\n" + os.urandom(300))
    assert_bag_error(lambda: bag_io.list_topics(fake_mcap), "cannot read bag")

    bad_yaml = small_bag(tmp_path / "bad_yaml")
    (bad_yaml / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n  - :")
    assert_bag_error(lambda: bag_io.list_topics(bad_yaml), "cannot read bag")
    assert_bag_error(lambda: bag_io.bag_message_counts(bad_yaml), "invalid metadata.yaml")

    truncated = small_bag(tmp_path / "truncated", 500)
    f = storage_file(truncated)
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    assert_bag_error(lambda: bag_io.read_acceleration(truncated, FLOOR), "cannot read bag")

    missing_file = small_bag(tmp_path / "missing_file")
    storage_file(missing_file).unlink()
    assert_bag_error(lambda: bag_io.list_topics(missing_file), "cannot read bag")

    corrupt_db = small_bag(tmp_path / "corrupt_db", storage="sqlite3")
    storage_file(corrupt_db).write_bytes(os.urandom(4096))
    assert_bag_error(lambda: bag_io.read_acceleration(corrupt_db, FLOOR), "cannot read bag")

    # compressed chunk damaged in the middle: found while iterating, still a BagError
    damaged = small_bag(tmp_path / "damaged", 2000, compression="zstd")
    f = storage_file(damaged)
    data = bytearray(f.read_bytes())
    mid = len(data) // 3
    data[mid : mid + 64] = bytes(64)
    f.write_bytes(bytes(data))
    assert_bag_error(lambda: bag_io.read_acceleration(damaged, FLOOR), "cannot read bag")


def test_bare_mcap_file_and_dir_without_metadata(tmp_path):
    path = small_bag(tmp_path / "b", 25)
    f = storage_file(path)
    assert len(bag_io.read_acceleration(f, FLOOR)) == 25
    (path / "metadata.yaml").unlink()
    np.testing.assert_array_equal(bag_io.read_acceleration(path, FLOOR).stamp_ns, STAMPS[:25])


def test_read_series_in_one_pass_equals_one_topic_at_a_time():
    bag = Path(__file__).resolve().parents[1] / "bags" / "rig_sweep"
    topics = ("/seat/floor/imu", "/seat/cushion/imu")
    with bag_io.open_bag(bag) as reader:
        many = reader.read_series(
            accel_topics=topics, axis="z", float64_topics=("/seat/excitation/frequency",)
        )
        for topic in topics:
            one = reader.read_acceleration(topic, "z")
            assert np.array_equal(many[topic].stamp_ns, one.stamp_ns)
            assert np.array_equal(many[topic].value, one.value)
            assert many[topic].frame_id == one.frame_id and len(one) > 1000
        _t, f = reader.read_float64("/seat/excitation/frequency")
        assert np.array_equal(many["/seat/excitation/frequency"][1], f) and f.size > 100
        with pytest.raises(BagError, match="not in bag"):
            reader.read_series(accel_topics=("/seat/floor/imu", "/nope"))


@pytest.mark.unit
def test_open_file_size_estimate_is_not_inflated_by_a_schema_in_the_first_chunk(tmp_path):
    """record_bag splits at --max-bag-size on this estimate: a first chunk of one message
    plus a ~5 kB schema used to read as a compression ratio of ~15, so the next file split
    at a fifth of its size (seen on a loaded machine: 30 kB files for a 150 kB limit).
    """
    from seat_common.bag.metadata import TopicInfo
    from seat_common.bag.storage_mcap import McapFileWriter

    rng = np.random.default_rng(1)
    w = McapFileWriter(tmp_path / "f.mcap", zstd=False, chunk_bytes=1 << 20)
    channel = w.add_topic(TopicInfo("/t", "std_msgs/msg/String", msgdef="string data\n" * 400))
    w.write(channel, 1, rng.bytes(300))
    w.flush()  # the first chunk: one message and the schema and channel records
    for i in range(200):
        w.write(channel, 2 + i, rng.bytes(300))
    estimate = w.size()
    w.flush()
    on_disk = (tmp_path / "f.mcap").stat().st_size
    assert estimate == pytest.approx(on_disk, rel=0.15)
    w.close()
