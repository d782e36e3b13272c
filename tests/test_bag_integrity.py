"""The bag layer's guarantees: CRCs written and checked, corrupt bags refused (never read as
data), the bulk decoder bit-identical to rosbags' full deserialisation on odd and bad
bags, no output overwriting an input bag, split limits refused with a reason, reindex
keeping custom_data/ros_distro, and a disk-full count that reindex recovers exactly.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import struct
import subprocess
import sys
import textwrap
import time
import zlib
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.records import Chunk
from mcap.stream_reader import StreamReader, get_chunk_data_stream
from mcap.writer import CompressionType, IndexType
from mcap.writer import Writer as McapWriter
from rosbags.highlevel import AnyReader

from seat_common import bag as bag_io
from seat_common.bag import BagError, BagWriter, QosSpec, RecordingBag, SplitPolicy
from seat_common.bag.records import typestore

pytestmark = pytest.mark.ros  # bag files written and read back, executables run

REPO = Path(__file__).resolve().parents[1]
BAGS = REPO / "bags"
BIN = REPO / ".venv" / "bin"
IMU, ACCEL = "sensor_msgs/msg/Imu", "geometry_msgs/msg/AccelStamped"
NS = 1_000_000_000
N = 3000
STAMPS = 1_700_000_000 * NS + 7 + np.arange(N, dtype=np.int64) * (NS // 500)
Z = np.sin(np.arange(N) / 7.0)
MAGIC_Z = 1234.5678125  # exactly representable; found and patched in the file


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def reference(path: Path, topic: str, axis: str = "z") -> dict:
    """What the pre-mcap reader returned: rosbags' order, every message fully deserialised."""
    out = {"stamp": [], "receive": [], "value": [], "frame": None}
    with AnyReader([Path(path)], default_typestore=typestore()) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        for conn, ts, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            vec = msg.linear_acceleration if conn.msgtype == IMU else msg.accel.linear
            out["stamp"].append(msg.header.stamp.sec * NS + msg.header.stamp.nanosec)
            out["receive"].append(ts)
            out["value"].append(getattr(vec, axis))
            if out["frame"] is None:
                out["frame"] = msg.header.frame_id
    return out


def assert_same_as_reference(path: Path, topic: str, axis: str = "z", ref_path=None) -> None:
    ref = reference(ref_path or path, topic, axis)
    got = bag_io.read_acceleration(path, topic, axis)
    np.testing.assert_array_equal(got.stamp_ns, np.asarray(ref["stamp"], dtype=np.int64))
    np.testing.assert_array_equal(got.receive_ns, np.asarray(ref["receive"], dtype=np.int64))
    # bit for bit, NaN payloads and signed zeros included
    assert got.value.view(np.uint64).tolist() == np.asarray(ref["value"]).view(np.uint64).tolist()
    assert got.frame_id == (ref["frame"] or "")
    np.testing.assert_array_equal(got.stamp_s, got.stamp_ns / 1e9)


def mcap_file(bag: Path) -> Path:
    (f,) = sorted(bag.glob("*.mcap"))
    return f


def chunks(file: Path) -> list:
    with open(file, "rb") as fh:
        return [r for r in StreamReader(fh, emit_chunks=True).records if isinstance(r, Chunk)]


def assert_chunk_crcs(bag: Path) -> None:
    for file in sorted(bag.glob("*.mcap")):
        found = chunks(file)
        assert found, file
        for chunk in found:
            stream, size = get_chunk_data_stream(chunk)
            assert chunk.uncompressed_crc == zlib.crc32(stream.read(size)) != 0, file


def digest(path: Path) -> dict:
    return {
        f.name: hashlib.sha256(f.read_bytes()).hexdigest()
        for f in sorted(Path(path).iterdir())
        if f.is_file()
    }


def imu_bag(path: Path, **kw) -> Path:
    with BagWriter(path, **kw) as bag:
        bag.write_imu_series("/imu", STAMPS, Z, "imu_link")
        bag.write_float64_series("/f", STAMPS[::10], Z[::10])
    return path


def raw_imu(stamp_ns: int, z: float, frame: str, little: bool = True) -> bytes:
    t = typestore().types
    msg = t[IMU](
        header=t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](sec=stamp_ns // NS, nanosec=stamp_ns % NS),
            frame_id=frame,
        ),
        orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=np.zeros(9),
        angular_velocity=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=t["geometry_msgs/msg/Vector3"](x=z / 2, y=-z, z=z),
        linear_acceleration_covariance=np.zeros(9),
    )
    return bytes(typestore().serialize_cdr(msg, IMU, little_endian=little))


def raw_accel(stamp_ns: int, v: float, frame: str) -> bytes:
    t = typestore().types
    msg = t[ACCEL](
        header=t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](sec=stamp_ns // NS, nanosec=stamp_ns % NS),
            frame_id=frame,
        ),
        accel=t["geometry_msgs/msg/Accel"](
            linear=t["geometry_msgs/msg/Vector3"](x=v, y=2 * v, z=3 * v),
            angular=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
        ),
    )
    return bytes(typestore().serialize_cdr(msg, ACCEL, little_endian=True))


def write_mcap(
    path: Path, messages, *, index=IndexType.ALL, chunking=True, chunk=4096, topics=None
):
    """A bare MCAP (ros2 profile) from (topic, log_time, data) records with mcap's Writer;
    ``topics``: topic -> msgtype (one channel each; '/two' gets two channels).
    """
    from seat_common.bag.records import message_definition

    topics = topics or {"/imu": IMU}
    with open(path, "wb") as fh:
        w = McapWriter(
            fh, chunk_size=chunk, compression=CompressionType.ZSTD, index_types=index,
            use_chunking=chunking,
        )  # fmt: skip
        w.start(profile="ros2", library="test")
        channels = {}
        for topic, msgtype in topics.items():
            schema = w.register_schema(msgtype, "ros2msg", message_definition(msgtype)[0].encode())
            meta = {"offered_qos_profiles": bag_io.offered_qos_yaml([QosSpec()])}
            channels[topic] = [w.register_channel(topic, "cdr", schema, meta)]
            if topic == "/two":
                channels[topic].append(w.register_channel(topic, "cdr", schema, meta))
        for i, (topic, ts, data) in enumerate(messages):
            ids = channels[topic]
            w.add_message(ids[i % len(ids)], ts, data, ts)
        w.finish()
    return path


# ---------------------------------------------------------------------------------------------
# CRCs: written everywhere, checked when reading
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("compression", [None, "zstd"])
def test_bag_writer_recorder_and_copy_write_chunk_crcs(compression, tmp_path):
    assert_chunk_crcs(imu_bag(tmp_path / "w", compression=compression))
    rec = RecordingBag(tmp_path / "r", compression=compression).open()
    rec.add_topic("/imu", IMU, [QosSpec()])
    for ts, data in bag_io.imu_records(STAMPS, Z, "f"):
        rec.write("/imu", ts, data)
    rec.close()
    assert_chunk_crcs(tmp_path / "r")
    # what tools/make_sample_bags.sh does to old (CRC 0) sample bags
    bag_io.copy_bag(BAGS / "paper_sweep", tmp_path / "c", compression="zstd")
    assert_chunk_crcs(tmp_path / "c")
    with pytest.raises(BagError, match="would overwrite the input"):
        bag_io.copy_bag(tmp_path / "c", tmp_path / "c", overwrite=True)


def test_simulate_writes_chunk_crcs(tmp_path):
    done = subprocess.run(
        [str(BIN / "simulate"), "--excitation", "sine", "--duration", "3", "--rate", "500",
         "--output", str(tmp_path / "sim"), "--quiet"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert_chunk_crcs(tmp_path / "sim")


def patch_value(file: Path, old: float, new: float) -> None:
    data = bytearray(file.read_bytes())
    at = data.find(struct.pack("<d", old))
    assert at > 0
    data[at : at + 8] = struct.pack("<d", new)
    file.write_bytes(bytes(data))


def test_a_patched_value_is_an_error_naming_the_file_and_reindex(tmp_path):
    z = Z.copy()
    z[N // 2] = MAGIC_Z - bag_io.STANDARD_GRAVITY
    with BagWriter(tmp_path / "b") as bag:  # uncompressed: the value is in the file as is
        bag.write_imu_series("/imu", STAMPS, z, "imu_link")
        bag.write_imu_series("/seat", STAMPS, 0.5 * Z, "seat_link")
    f = mcap_file(tmp_path / "b")
    patch_value(f, MAGIC_Z, 3.0)
    with pytest.raises(BagError) as err:
        bag_io.read_acceleration(tmp_path / "b", "/imu")
    text = str(err.value)
    assert f.name in text and "record_bag --reindex" in text and "\n" not in text
    with pytest.raises(BagError, match="record_bag --reindex"):
        list(bag_io.iter_messages(tmp_path / "b"))
    # analyze_bag says so in one line, rc 1 (it read 3.0 with rc 0 before)
    done = subprocess.run(
        [str(BIN / "analyze_bag"), str(tmp_path / "b"), "--floor-topic", "/imu",
         "--seat-topic", "/seat"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 1 and done.stderr.count("\n") == 1, done.stderr
    assert "CRC" in done.stderr and "--reindex" in done.stderr
    # reindex drops the damaged chunk and says so; what is left reads and is what was written
    result = bag_io.reindex(tmp_path / "b")
    assert result.damaged[f.name] == 1 and "damaged chunk" in result.summary()
    series = bag_io.read_acceleration(tmp_path / "b", "/imu")
    assert 0 < len(series) < N and MAGIC_Z not in series.value and 3.0 not in series.value
    kept = np.isin(STAMPS, series.stamp_ns)
    np.testing.assert_array_equal(series.value, (z + bag_io.STANDARD_GRAVITY)[kept])


def test_a_flipped_byte_in_a_zstd_chunk_is_an_error(tmp_path):
    f = mcap_file(imu_bag(tmp_path / "b", compression="zstd"))
    chunk_at = list(chunks(f))[1]
    data = bytearray(f.read_bytes())
    at = data.find(chunk_at.data[100:140])
    data[at + 3] ^= 0x40
    f.write_bytes(bytes(data))
    with pytest.raises(BagError, match=f"{f.name}.*record_bag --reindex"):
        bag_io.read_acceleration(tmp_path / "b", "/imu")
    with pytest.raises(BagError, match=r"corrupt chunk|fails its CRC"):
        bag_io.open_bag(tmp_path / "b").verify()


def test_crc_zero_bags_of_other_writers_still_read(tmp_path):
    """rosbags' writer leaves chunk CRCs 0 ("not computed", MCAP spec): read, unchecked."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

    path = tmp_path / "rosbags"
    w = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    w.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    with w:
        conn = w.add_connection("/imu", IMU, typestore=typestore())
        for ts, data in bag_io.imu_records(STAMPS, Z, "ros"):
            w.write(conn, ts, data)
    assert {c.uncompressed_crc for c in chunks(mcap_file(path))} == {0}
    assert_same_as_reference(path, "/imu")
    assert bag_io.open_bag(path).verify() == {"/imu": N}
    for name in ("rig_sweep", "em6_random"):  # the sample bags (old main wrote them so)
        assert_same_as_reference(BAGS / name, "/seat/floor/imu")


# ---------------------------------------------------------------------------------------------
# the bulk decoder against rosbags' full deserialisation
# ---------------------------------------------------------------------------------------------
def odd_messages():
    """Frame ids of every length (and non-ASCII), big-endian messages, NaN/-0.0/inf values,
    duplicate and backward record times, backward header stamps.
    """
    out = []
    for i in range(600):
        ts = int(STAMPS[i])
        if 200 <= i < 220:
            ts = int(STAMPS[150])  # duplicate record times
        if 300 <= i < 310:
            ts = int(STAMPS[i]) - 2 * NS  # record time goes back (recorder clock jumped)
        stamp = int(STAMPS[i]) - (5 * NS if 400 <= i < 450 else 0)
        z = [np.nan, -0.0, np.inf, float(Z[i])][i % 4] if i % 50 < 4 else float(Z[i])
        frame = ["", "a", "imu", "é-link", "x" * 7, "y" * 8, "z" * 9][i % 7]
        out.append(("/imu", ts, raw_imu(stamp, z, frame, little=i % 13 != 5)))
    return out


@pytest.mark.parametrize(
    "variant",
    ["indexed", "no_message_index", "unchunked", "one_chunk", "two_channels", "patched_index"],
)
def test_bulk_decoder_is_bit_identical_to_full_deserialisation(variant, tmp_path):
    messages = odd_messages()
    kw = {}
    if variant == "no_message_index":
        kw["index"] = IndexType.CHUNK
    elif variant == "unchunked":  # rosbags (and this reader) want such files in time order
        kw["chunking"] = False
        messages.sort(key=lambda m: m[1])
    elif variant == "one_chunk":
        kw["chunk"] = 10_000_000
    elif variant == "two_channels":
        messages = [("/two", ts, d) for _, ts, d in messages]
        kw["topics"] = {"/two": IMU}
    f = write_mcap(tmp_path / "x.mcap", messages, **kw)
    if variant == "patched_index":  # the index (no CRC) lies: the chunk (CRC) decides
        data = bytearray(f.read_bytes())
        with open(f, "rb") as fh:
            records = StreamReader(fh, emit_chunks=True).records
            index = next(r for r in records if type(r).__name__ == "MessageIndex")
        entry = struct.pack("<QQ", *index.records[3])
        at = data.find(entry)
        data[at + 8 : at + 16] = struct.pack("<Q", index.records[3][1] + 1)
        f.write_bytes(bytes(data))
    topic = "/two" if variant == "two_channels" else "/imu"
    # rosbags reads nothing from chunks without message index (and today's reader said
    # "corrupt"): their reference is the same messages in an indexed file
    ref = write_mcap(tmp_path / "ref.mcap", messages) if variant == "no_message_index" else f
    for axis in ("x", "y", "z"):
        assert_same_as_reference(f, topic, axis, ref)
    if variant == "unchunked":
        g = write_mcap(tmp_path / "y.mcap", odd_messages(), chunking=False)
        with pytest.raises(BagError, match="not in time order"):
            bag_io.read_acceleration(g, "/imu")


@pytest.mark.parametrize("name", sorted(p.name for p in BAGS.iterdir() if p.is_dir()))
def test_sample_bags_read_bit_identical_to_full_deserialisation(name):
    """The bulk reader (memory-mapped chunks, CRCs checked, numpy over the CDR) gives what
    rosbags' full deserialisation gives, on every committed sample bag, every axis, and
    the Float64 track too.
    """
    bag = BAGS / name
    with bag_io.open_bag(bag) as b:
        accel = [t for t, m in b.topics.items() if m in bag_io.ACCEL_MSGTYPES]
        floats = [t for t, m in b.topics.items() if m == bag_io.FLOAT64]
    assert accel
    for topic in accel:
        for axis in ("x", "y", "z"):
            assert_same_as_reference(bag, topic, axis)
    for topic in floats:
        t, v = bag_io.read_float64(bag, topic)
        with AnyReader([bag], default_typestore=typestore()) as reader:
            conns = [c for c in reader.connections if c.topic == topic]
            ref = [
                (ts, reader.deserialize(raw, c.msgtype).data)
                for c, ts, raw in reader.messages(connections=conns)
            ]
        assert t.tolist() == [ts / 1e9 for ts, _ in ref]
        assert v.view(np.uint64).tolist() == np.array([x for _, x in ref]).view(np.uint64).tolist()


def test_accel_stamped_split_and_sqlite_bags_are_bit_identical(tmp_path):
    pairs = enumerate(zip(STAMPS[:500], Z[:500]))
    msgs = [("/acc", int(t), raw_accel(int(t), float(v), "a" * (i % 5))) for i, (t, v) in pairs]
    f = write_mcap(tmp_path / "a.mcap", msgs, topics={"/acc": ACCEL})
    for axis in ("x", "y", "z"):
        assert_same_as_reference(f, "/acc", axis)
    for storage in ("mcap", "sqlite3"):
        rec = RecordingBag(
            tmp_path / storage, storage=storage, split=SplitPolicy(max_bytes=200_000)
        ).open()
        rec.add_topic("/imu", IMU, [QosSpec()])
        for topic, ts, data in odd_messages() * 3:
            rec.write(topic, ts, data)
        assert len(rec.close()) >= 2
        assert_same_as_reference(tmp_path / storage, "/imu")


def test_a_truncated_message_is_an_error_as_before(tmp_path):
    msgs = [("/imu", int(t), raw_imu(int(t), 1.0, "f")) for t in STAMPS[:50]]
    msgs[20] = ("/imu", msgs[20][1], msgs[20][2][:40])
    f = write_mcap(tmp_path / "t.mcap", msgs)
    with pytest.raises(Exception):  # noqa: B017 (rosbags' own error type)
        reference(f, "/imu")
    with pytest.raises(BagError, match="cannot decode"):
        bag_io.read_acceleration(f, "/imu")


# ---------------------------------------------------------------------------------------------
# corrupt bags: play_bag refuses them up front, in one line
# ---------------------------------------------------------------------------------------------
def play_bag(*args, timeout=60):
    return subprocess.run(
        [str(BIN / "play_bag"), *map(str, args)], capture_output=True, text=True, timeout=timeout
    )


def test_play_bag_refuses_corrupt_bags_in_one_line(tmp_path):
    patched = imu_bag(tmp_path / "patched")
    patch_value(mcap_file(patched), float(Z[1000] + bag_io.STANDARD_GRAVITY), 0.5)
    zipped = imu_bag(tmp_path / "zipped", compression="zstd")
    f = mcap_file(zipped)
    data = bytearray(f.read_bytes())
    second = chunks(f)[1]
    at = data.find(second.data[50:90])
    data[at : at + 40] = bytes(40)
    f.write_bytes(bytes(data))
    short = imu_bag(tmp_path / "short")  # metadata lists more messages than the file holds
    meta = yaml.safe_load((short / "metadata.yaml").read_text())
    for entry in meta["rosbag2_bagfile_information"]["topics_with_message_count"]:
        entry["message_count"] += 5
    (short / "metadata.yaml").write_text(yaml.safe_dump(meta))
    for bag, needle in ((patched, "CRC"), (zipped, "corrupt chunk|CRC"), (short, "holds")):
        done = play_bag(bag)
        assert done.returncode == 1, (bag, done.stdout)
        assert done.stderr.count("\n") == 1 and done.stderr.startswith("play_bag: error: ")
        assert re.search(needle, done.stderr) and "Traceback" not in done.stderr
        assert "published" not in done.stdout


def test_play_bag_timing_json_fails_up_front(tmp_path):
    t0 = time.monotonic()
    done = play_bag(BAGS / "rig_sweep", "--timing-json", "/proc/seatvib/t.json")  # 120 s bag
    assert done.returncode == 1 and "/proc/seatvib" in done.stderr, done.stderr
    assert time.monotonic() - t0 < 30 and "published" not in done.stdout
    assert not Path("/proc/seatvib").exists()


# ---------------------------------------------------------------------------------------------
# no output may overwrite an input bag
# ---------------------------------------------------------------------------------------------
@pytest.fixture
def input_bag(tmp_path):
    bag = tmp_path / "in_bag"
    shutil.copytree(BAGS / "paper_sweep", bag)
    (tmp_path / "link.json").symlink_to(bag / "paper_sweep.mcap")
    os.link(bag / "metadata.yaml", tmp_path / "hard.yaml")
    (tmp_path / "bag_link").symlink_to(bag)
    return bag


def _analyze(argv):
    from seat_analysis.cli_analyze_bag import main

    return main(argv)


def _calibrate(argv):
    from seat_sim.cli_calibrate import main

    return main(argv)


def _simulate(argv):
    from seat_sim.cli_simulate import main

    return main(argv)


def _play(argv):
    from seat_bringup.cli_play_bag import main

    return main(argv)


def _record(argv):
    from seat_bringup.cli_record_bag import main

    return main(argv)


def _demo(argv):
    from seat_bringup.demo import main

    return main(argv)


REPLAY = ["--excitation", "replay", "--duration", "2", "--quiet", "--replay-bag"]
INPUT_CASES = {  # (CLI, argv with B = the input bag, T = its directory's parent)
    "analyze_bag --json B/B.mcap": (_analyze, ["B", "--json", "B/paper_sweep.mcap"]),
    "analyze_bag --csv B/metadata.yaml": (_analyze, ["B", "--csv", "B/metadata.yaml"]),
    "analyze_bag B/metadata.yaml --json B/x": (_analyze, ["B/metadata.yaml", "--json", "B/x"]),
    "analyze_bag --json symlink into B": (_analyze, ["B", "--json", "T/link.json"]),
    "analyze_bag --json hard link to B's file": (_analyze, ["B", "--json", "T/hard.yaml"]),
    "analyze_bag linked B --plot B/x.png": (_analyze, ["T/bag_link", "--plot", "B/x.png"]),
    "calibrate --bag B -o B/metadata.yaml": (
        _calibrate,
        ["--bag", "B", "-o", "B/metadata.yaml", "--free", "K1"],
    ),
    "simulate replay --json B/x.mcap": (_simulate, [*REPLAY, "B", "--json", "B/x.mcap"]),
    "simulate replay --output B": (_simulate, [*REPLAY, "B", "--output", "B", "--overwrite"]),
    "simulate replay --output T": (_simulate, [*REPLAY, "B", "--output", "T", "--overwrite"]),
    "play_bag --timing-json B/t.json": (_play, ["B", "--timing-json", "B/t.json"]),
    "demo --output B": (_demo, ["--output", "B"]),
    "record_bag -o B/new": (_record, ["/x", "-o", "B/new"]),
}


@pytest.mark.parametrize("case", list(INPUT_CASES))
def test_no_output_overwrites_an_input_bag(case, input_bag, capsys):
    func, argv = INPUT_CASES[case]
    before = digest(input_bag)
    sub = {"B": str(input_bag), "T": str(input_bag.parent)}
    argv = [a.replace("B", sub["B"], 1) if a.startswith("B") else a for a in argv]
    argv = [a.replace("T", sub["T"], 1) if a.startswith("T") else a for a in argv]
    rc = func(argv)
    err = capsys.readouterr().err
    assert rc == 1, err
    assert err.count("\n") == 1 and ("input" in err or "inside the bag" in err), err
    assert digest(input_bag) == before
    assert sorted(p.name for p in input_bag.iterdir()) == ["metadata.yaml", "paper_sweep.mcap"]


def test_outputs_beside_the_input_bag_are_fine(input_bag, capsys):
    out = input_bag.parent / "a.json"
    assert _analyze([str(input_bag), "--json", str(out), "--quiet"]) == 0
    assert out.is_file()


# ---------------------------------------------------------------------------------------------
# split limits, reindex keeping custom data, disk full
# ---------------------------------------------------------------------------------------------
def test_split_sizes_that_cannot_hold_a_chunk_are_refused(tmp_path):
    for args, needle in (
        (["--max-bag-size", "1"], "too small"),
        (["--max-bag-size", str(bag_io.MIN_SPLIT_BYTES - 1)], "too small"),
        (["--max-bag-duration", "0.001"], "too short"),
    ):
        done = subprocess.run(
            [str(BIN / "record_bag"), "/x", "-o", str(tmp_path / "n"), *args],
            capture_output=True, text=True, timeout=60,
        )  # fmt: skip
        assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
        assert needle in done.stderr and "lose data" in done.stderr
    assert not (tmp_path / "n").exists()
    with pytest.raises(ValueError, match="too small"):
        SplitPolicy(max_bytes=1)


def test_the_smallest_split_size_loses_nothing(tmp_path):
    clock = [0.0]
    rec = RecordingBag(
        tmp_path / "s", split=SplitPolicy(max_bytes=bag_io.MIN_SPLIT_BYTES), clock=lambda: clock[0]
    ).open()
    rec.add_topic("/imu", IMU, [QosSpec()])
    for ts, data in bag_io.imu_records(STAMPS, Z, "f"):
        clock[0] += 0.002
        rec.write("/imu", ts, data)
    files = rec.close()
    assert len(files) >= 4
    assert all(f.stat().st_size < 2 * bag_io.MIN_SPLIT_BYTES for f in files)
    series = bag_io.read_acceleration(tmp_path / "s", "/imu")
    np.testing.assert_array_equal(series.stamp_ns, STAMPS)


def test_reindex_keeps_custom_data_and_ros_distro(tmp_path):
    bag = imu_bag(tmp_path / "b")
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    info["custom_data"], info["ros_distro"] = {"seat": '{"K1": 40000}'}, "humble"
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta))
    bag_io.reindex(bag)
    after = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert after["custom_data"] == {"seat": '{"K1": 40000}'} and after["ros_distro"] == "humble"
    # without metadata.yaml: from what the writer stored in its files
    for storage in ("mcap", "sqlite3"):
        path = tmp_path / storage
        with BagWriter(path, storage=storage) as w:
            w.set_custom_data("seat_sim.simulate", '{"seed": 1}')
            w.write_imu_series("/imu", STAMPS[:100], Z[:100], "f")
        (path / "metadata.yaml").unlink()
        bag_io.reindex(path)
        doc = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        assert doc["custom_data"] == {"seat_sim.simulate": '{"seed": 1}'}, storage


KILLED = textwrap.dedent("""
    import os, sys
    import numpy as np
    from seat_common import bag
    rec = bag.RecordingBag(sys.argv[1], storage=sys.argv[2], compression=sys.argv[3] or None,
                           custom_data={"run": "42"}, flush_interval_s=1e-9)
    rec.open()
    rec.add_topic("/imu", "sensor_msgs/msg/Imu", [bag.QosSpec()])
    stamps = 10**18 + np.arange(5000, dtype=np.int64) * 2_000_000
    for i, (ts, data) in enumerate(bag.imu_records(stamps, np.zeros(5000), "f")):
        rec.write("/imu", ts, data)
        if i == 3000:
            os.kill(os.getpid(), 9)
""")


def test_reindex_after_a_kill_recovers_custom_data(tmp_path):
    path = tmp_path / "killed"
    proc = subprocess.run(
        [sys.executable, "-c", KILLED, str(path), "mcap", "zstd"], capture_output=True, timeout=120
    )
    assert proc.returncode == -9
    result = bag_io.reindex(path)
    assert result.repaired and result.counts["/imu"] > 2000
    assert bag_io.read_metadata(path).custom_data == {"run": "42"}


FULL = textwrap.dedent("""
    import resource, sys
    import numpy as np
    from seat_common import bag
    resource.setrlimit(resource.RLIMIT_FSIZE, (300_000, 300_000))
    now = [0.0]
    def clock():  # 1 ms a message: a flush every 50 messages
        now[0] += 0.001
        return now[0]
    rec = bag.RecordingBag(sys.argv[1], storage=sys.argv[2], compression=sys.argv[3] or None,
                           flush_interval_s=0.05, clock=clock)
    rec.open()
    rec.add_topic("/imu", "sensor_msgs/msg/Imu", [bag.QosSpec()])
    stamps = 10**18 + np.arange(20000, dtype=np.int64) * 1_000_000
    try:
        for ts, data in bag.imu_records(stamps, np.sin(np.arange(20000.0)), "f"):
            rec.write("/imu", ts, data)
    except Exception as exc:
        print(rec.durable_count, rec.message_count, type(exc).__name__)
        rec.abort()
""")


@pytest.mark.parametrize("storage,compression", [("mcap", ""), ("mcap", "zstd"), ("sqlite3", "")])
def test_a_full_disk_reports_what_reindex_recovers(storage, compression, tmp_path):
    path = tmp_path / "full"
    proc = subprocess.run(
        [sys.executable, "-c", FULL, str(path), storage, compression],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    durable, given, error = proc.stdout.split()
    assert error in ("OSError", "OperationalError", "DatabaseError"), proc.stderr
    assert 0 < int(durable) < int(given)
    assert bag_io.reindex(path).message_count == int(durable)
