"""Every bag the suite writes, and every bag in bags/, read back by independent readers.

Readers: the `mcap` library with `mcap_ros2.decoder.DecoderFactory` (MCAP) or sqlite3 with
rclpy.serialization (db3), and rosbags' AnyReader. Each check: decoded Imu, strictly
increasing header stamps, per-topic counts equal to metadata.yaml (version 9, every listed
file present, message definitions and offered QoS stored). Writers covered: simulate (mcap,
sqlite3), seat_common.bag.BagWriter, seat_common.bag.RecordingBag (split, zstd,
sqlite3), copy_bag, and reindex after a real SIGKILL of a writing process. No ROS graph here
(test_record_play.py has the recorder/player on a live graph).
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
import struct
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml
import zstandard
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import deserialize_message
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import Imu

from seat_common import bag as bag_io
from seat_common.bag import QosSpec, RecordingBag, SplitPolicy
from seat_common.bag.records import typestore
from seat_sim import simulation

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[1]
BAGS = REPO / "bags"
BIN = REPO / ".venv" / "bin"
SAMPLES = (
    sorted(p.name for p in BAGS.iterdir() if (p / "metadata.yaml").is_file())
    if BAGS.is_dir()
    else []
)
IMU = "sensor_msgs/msg/Imu"
ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
NS = 1_000_000_000
DECODE_EVERY = 25  # full mcap_ros2 decode of every 25th Imu (all are stamp-checked)


# ---------------------------------------------------------------------------------------------
# independent checks (also used by test_record_play.py)
# ---------------------------------------------------------------------------------------------
def load_metadata(path: Path) -> dict:
    doc = yaml.safe_load((Path(path) / "metadata.yaml").read_text())
    return doc["rosbag2_bagfile_information"]


def _stamp(msg) -> int:
    return msg.header.stamp.sec * NS + msg.header.stamp.nanosec


def read_mcap(files, imu_topics) -> tuple[dict, dict]:
    """Per-topic counts and Imu header stamps (file order) with the mcap library."""
    counts: dict[str, int] = {}
    stamps: dict[str, list] = {t: [] for t in imu_topics}
    factory = DecoderFactory()
    for file in files:
        with open(file, "rb") as fh:
            reader = make_reader(fh)
            summary = reader.get_summary()
            assert summary is not None and summary.statistics is not None, f"{file}: no summary"
            for schema in summary.schemas.values():
                assert schema.encoding == "ros2msg" and schema.data, schema.name
            for channel in summary.channels.values():
                assert channel.message_encoding == "cdr"
                assert "offered_qos_profiles" in channel.metadata
            decoders = {}
            for schema, channel, message in reader.iter_messages():
                n = counts[channel.topic] = counts.get(channel.topic, 0) + 1
                if channel.topic in stamps:
                    # header.stamp straight from the CDR (little endian, after 4 bytes of
                    # encapsulation); every DECODE_EVERY-th message fully decoded to agree
                    assert message.data[:2] == b"\x00\x01"
                    sec, nsec = struct.unpack_from("<iI", message.data, 4)
                    stamp = sec * NS + nsec
                    if n % DECODE_EVERY == 1:
                        dec = decoders.get(channel.id)
                        if dec is None:
                            assert schema.name == IMU
                            dec = decoders[channel.id] = factory.decoder_for("cdr", schema)
                        msg = dec(message.data)
                        assert _stamp(msg) == stamp
                        assert msg.orientation_covariance[0] == -1.0
                        assert math.isfinite(msg.linear_acceleration.z)
                    stamps[channel.topic].append(stamp)
    return counts, stamps


def read_sqlite(files, imu_topics, compressed: bool) -> tuple[dict, dict]:
    """Per-topic counts and Imu header stamps straight from the db3 tables (rclpy decode)."""
    counts: dict[str, int] = {}
    stamps: dict[str, list] = {t: [] for t in imu_topics}
    for file in files:
        db = sqlite3.connect(f"file:{file}?mode=ro", uri=True)
        try:
            defs = dict(
                db.execute("SELECT topic_type, encoded_message_definition FROM message_definitions")
            )
            rows = db.execute(
                "SELECT t.name, t.type, t.offered_qos_profiles, m.data FROM "
                "messages m JOIN topics t ON m.topic_id = t.id ORDER BY "
                "m.timestamp, m.id"
            )
            for name, ttype, qos, data in rows:
                assert defs.get(ttype) and qos is not None
                counts[name] = counts.get(name, 0) + 1
                if name in stamps:
                    raw = bytes(data)
                    assert (raw[:4] == ZSTD_MAGIC) == compressed
                    if compressed:
                        raw = zstandard.ZstdDecompressor().decompress(raw)
                    stamps[name].append(_stamp(deserialize_message(raw, Imu)))
        finally:
            db.close()
    return counts, stamps


def read_anyreader(path: Path, imu_topics) -> tuple[dict, dict]:
    counts: dict[str, int] = {}
    stamps: dict[str, list] = {t: [] for t in imu_topics}
    with AnyReader([Path(path)]) as reader:
        for conn, _, raw in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            if conn.topic in stamps:
                stamps[conn.topic].append(_stamp(reader.deserialize(raw, conn.msgtype)))
    return counts, stamps


def check_bag(path: Path) -> dict[str, int]:
    """Read a bag with the independent reader of its storage and with AnyReader; assert
    metadata v9 consistency, decoded Imu with increasing stamps and equal counts.
    """
    path = Path(path)
    info = load_metadata(path)
    assert info["version"] == 9
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    meta_counts = {name: int(t["message_count"]) for name, t in topics.items()}
    assert info["message_count"] == sum(meta_counts.values())
    for t in topics.values():
        md = t["topic_metadata"]
        assert md["serialization_format"] == "cdr"
        assert md["type_description_hash"].startswith("RIHS01_"), md["name"]
        assert isinstance(md["offered_qos_profiles"], list)
    files = [path / name for name in info["relative_file_paths"]]
    assert files and all(f.is_file() for f in files), files
    assert [f["path"] for f in info["files"]] == info["relative_file_paths"]
    assert sum(f["message_count"] for f in info["files"]) == info["message_count"]
    imu_topics = [n for n, t in topics.items() if t["topic_metadata"]["type"] == IMU]
    if info["storage_identifier"] == "mcap":
        assert info["compression_mode"] == ""  # chunk compression: plain MCAP readers work
        counts, stamps = read_mcap(files, imu_topics)
    else:
        counts, stamps = read_sqlite(files, imu_topics, info["compression_mode"] == "message")
    nonzero = {t: n for t, n in meta_counts.items() if n}
    assert counts == nonzero
    any_counts, any_stamps = read_anyreader(path, imu_topics)
    assert any_counts == nonzero
    for topic in imu_topics:
        s = np.asarray(stamps[topic], dtype=np.int64)
        assert s.size == meta_counts[topic]
        assert np.all(np.diff(s) > 0), f"{topic}: header stamps not increasing"
        np.testing.assert_array_equal(s, np.sort(any_stamps[topic]))
    return meta_counts


# ---------------------------------------------------------------------------------------------
# test data
# ---------------------------------------------------------------------------------------------
RATE = 500
N = 3000
T0 = 1_700_000_000 * NS + 123_456_789
STAMPS = T0 + np.arange(N, dtype=np.int64) * (NS // RATE)
Z = 0.7 * np.sin(2 * np.pi * 2.0 * np.arange(N) / RATE)
TOPICS = {
    "/seat/floor/imu": IMU,
    "/seat/cushion/imu": IMU,
    "/seat/excitation/frequency": "std_msgs/msg/Float64",
    "/seat/optimizer/result": "std_msgs/msg/String",
}
SENSOR = QosSpec(history="unknown", depth=0, reliability="best_effort")
LATCHED = QosSpec(history="unknown", depth=0, durability="transient_local")


def feed(bag: RecordingBag, clock: list, flush_every: int = 0, stop_after: int | None = None):
    """Write the test records interleaved; advance the fake clock 1 ms per message."""
    floor = bag_io.imu_records(STAMPS, Z, "floor_imu")
    cushion = bag_io.imu_records(STAMPS, 1.2 * Z, "cushion_imu")
    freq = bag_io.float64_records(STAMPS[::10], np.full(N // 10, 2.0))
    ts = typestore()
    result = ts.serialize_cdr(
        ts.types["std_msgs/msg/String"](data='{"ok": true}'), "std_msgs/msg/String"
    )
    bag.write("/seat/optimizer/result", int(STAMPS[0]), result)
    freq_iter = iter(freq)
    written = 1
    for i, ((t1, a), (t2, b)) in enumerate(zip(floor, cushion, strict=True)):
        clock[0] += 0.001
        bag.write("/seat/floor/imu", t1, a)
        bag.write("/seat/cushion/imu", t2, b)
        written += 2
        if i % 10 == 0:
            bag.write("/seat/excitation/frequency", *next(freq_iter))
            written += 1
        if stop_after is not None and written >= stop_after:
            return written
    return written


def recording(path: Path, **kw) -> tuple[RecordingBag, list]:
    clock = [0.0]
    bag = RecordingBag(path, clock=lambda: clock[0], **kw).open()
    bag.add_topic("/seat/floor/imu", IMU, [SENSOR])
    bag.add_topic("/seat/cushion/imu", IMU, [SENSOR, SENSOR])
    bag.add_topic("/seat/excitation/frequency", "std_msgs/msg/Float64", [SENSOR])
    bag.add_topic("/seat/optimizer/result", "std_msgs/msg/String", [LATCHED])
    return bag, clock


EXPECTED = {
    "/seat/floor/imu": N,
    "/seat/cushion/imu": N,
    "/seat/excitation/frequency": N // 10,
    "/seat/optimizer/result": 1,
}

RECORDING_VARIANTS = {
    "mcap": {},
    "mcap-zstd-split-duration": {
        "compression": "zstd",
        "split": SplitPolicy(max_duration_ns=2 * NS),
    },
    "mcap-split-size": {"split": SplitPolicy(max_bytes=600_000)},
    "sqlite3-split-duration": {"storage": "sqlite3", "split": SplitPolicy(max_duration_ns=2 * NS)},
    "sqlite3-zstd": {"storage": "sqlite3", "compression": "zstd"},
}


# ---------------------------------------------------------------------------------------------
# sample bags
# ---------------------------------------------------------------------------------------------
def test_sample_bags_exist_and_are_small():
    assert {"rig_sweep", "paper_sweep", "sine_dwell_2hz", "em6_random"} <= set(SAMPLES)
    total = sum(f.stat().st_size for f in BAGS.rglob("*") if f.is_file())
    assert total < 20e6, f"bags/ holds {total / 1e6:.1f} MB"
    readme = (BAGS / "README.md").read_text()
    assert "make_sample_bags.sh" in readme
    for name in SAMPLES:
        assert f"`{name}`" in readme


@pytest.mark.parametrize("name", SAMPLES)
def test_sample_bag_reads_back(name):
    path = BAGS / name
    counts = check_bag(path)
    summary = json.loads((BAGS / f"{name}.simulate.json").read_text())
    assert counts["/seat/floor/imu"] == counts["/seat/cushion/imu"] == summary["samples"]
    info = load_metadata(path)
    assert info["storage_identifier"] == "mcap"
    with open(path / info["relative_file_paths"][0], "rb") as fh:
        chunks = make_reader(fh).get_summary().chunk_indexes
    assert chunks and {c.compression for c in chunks} == {"zstd"}
    qos = bag_io.open_bag(path).offered_qos("/seat/floor/imu")
    assert "best_effort" in qos


@pytest.mark.parametrize("name", SAMPLES)
def test_sample_bag_numbers_are_what_analyze_bag_gives(name, tmp_path, capsys):
    """bags/NAME.analysis.json (quoted in bags/README.md) is analyze_bag's current output."""
    from seat_analysis.cli_analyze_bag import main as analyze_bag

    out = tmp_path / "a.json"
    cwd = os.getcwd()
    os.chdir(BAGS)
    try:
        assert analyze_bag([name, "--json", str(out), "--quiet"]) == 0
    finally:
        os.chdir(cwd)
    fresh = json.loads(out.read_text())
    stored = json.loads((BAGS / f"{name}.analysis.json").read_text())
    readme = (BAGS / "README.md").read_text()
    for key in ("resonance_frequency_hz", "peak_transmissibility", "seat_value"):
        assert fresh[key] == pytest.approx(stored[key], rel=1e-6), key
        assert f"{stored[key]:.3f}" in readme, (name, key)


# ---------------------------------------------------------------------------------------------
# what the suite writes
# ---------------------------------------------------------------------------------------------
def test_simulate_bags_read_back(tmp_path):
    procs = {
        storage: subprocess.Popen(
            [
                str(BIN / "simulate"),
                "--excitation",
                "em",
                "--em-class",
                "EM6",
                "--duration",
                "4",
                "--rate",
                "200",
                "--storage",
                storage,
                "--output",
                str(tmp_path / storage),
                "--quiet",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for storage in ("mcap", "sqlite3")
    }
    for storage, proc in procs.items():
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, err
        counts = check_bag(tmp_path / storage)
        assert counts["/seat/floor/imu"] == counts["/seat/cushion/imu"] == 800
        assert load_metadata(tmp_path / storage)["storage_identifier"] == storage


@pytest.mark.parametrize(
    "storage,compression",
    [("mcap", None), ("mcap", "zstd"), ("sqlite3", None), ("sqlite3", "zstd")],
)
def test_bag_writer_reads_back(storage, compression, tmp_path):
    path = tmp_path / "w"
    with bag_io.BagWriter(path, storage=storage, compression=compression) as bag:
        bag.write_imu_series("/seat/floor/imu", STAMPS, Z, "floor_imu")
        bag.write_imu_series("/seat/cushion/imu", STAMPS, Z, "cushion_imu")
    assert check_bag(path) == {"/seat/floor/imu": N, "/seat/cushion/imu": N}


@pytest.mark.parametrize("variant", list(RECORDING_VARIANTS))
def test_recording_bag_reads_back(variant, tmp_path):
    kw = RECORDING_VARIANTS[variant]
    bag, clock = recording(tmp_path / "rec", **kw)
    feed(bag, clock)
    files = bag.close()
    assert check_bag(tmp_path / "rec") == EXPECTED
    info = load_metadata(tmp_path / "rec")
    suffix = ".mcap" if kw.get("storage", "mcap") == "mcap" else ".db3"
    assert info["relative_file_paths"] == [f"rec_{i}{suffix}" for i in range(len(files))]
    if "split" in kw:
        assert len(files) >= 2
        if kw["split"].max_duration_ns:  # each file spans < max duration of record time
            for f in info["files"]:
                assert f["duration"]["nanoseconds"] < kw["split"].max_duration_ns
        else:  # all but the last file reached the size limit, none is much bigger
            sizes = [f.stat().st_size for f in files]
            assert all(s >= 0.5 * kw["split"].max_bytes for s in sizes[:-1])
            assert all(s < 1.5 * kw["split"].max_bytes for s in sizes)
    else:
        assert len(files) == 1
    # the recorded QoS comes back as recorded (rosbag2 v9 names), TL kept
    with bag_io.open_bag(tmp_path / "rec") as reader:
        assert bag_io.parse_offered_qos(reader.offered_qos("/seat/optimizer/result")) == [LATCHED]
        assert len(bag_io.parse_offered_qos(reader.offered_qos("/seat/cushion/imu"))) == 2
    # the simulator's replay excitation reads a recorded (split) bag through bag_io too
    samples, fs = simulation.load_replay(str(tmp_path / "rec"), "/seat/floor/imu")
    assert fs == pytest.approx(RATE) and samples.size == N
    np.testing.assert_allclose(samples, Z + bag_io.STANDARD_GRAVITY)


def test_copy_bag_keeps_everything(tmp_path):
    bag, clock = recording(tmp_path / "src")
    bag.custom_data["k"] = "v"
    feed(bag, clock)
    bag.close()
    counts = bag_io.copy_bag(tmp_path / "src", tmp_path / "dst", compression="zstd")
    assert counts == EXPECTED
    assert check_bag(tmp_path / "dst") == EXPECTED
    src, dst = bag_io.open_bag(tmp_path / "src"), bag_io.open_bag(tmp_path / "dst")
    with src, dst:
        for topic in TOPICS:
            assert src.offered_qos(topic) == dst.offered_qos(topic)
            assert src.message_definition(topic) == dst.message_definition(topic)
        assert list(src.messages()) == list(dst.messages())
    assert load_metadata(tmp_path / "dst")["custom_data"] == {"k": "v"}


def test_reindex_of_a_complete_bag_gives_the_same_metadata(tmp_path):
    bag, clock = recording(tmp_path / "rec", split=SplitPolicy(max_duration_ns=2 * NS))
    feed(bag, clock)
    bag.close()
    before = load_metadata(tmp_path / "rec")
    result = bag_io.reindex(tmp_path / "rec")
    after = load_metadata(tmp_path / "rec")
    assert result.counts == EXPECTED and not result.repaired
    for key in ("message_count", "relative_file_paths", "files", "starting_time", "duration"):
        assert after[key] == before[key], key
    assert sorted(after["topics_with_message_count"], key=str) == sorted(
        before["topics_with_message_count"], key=str
    )


KILL_SCRIPT = textwrap.dedent("""
    import os, sys
    sys.path.insert(0, {tests!r})
    from test_bags_roundtrip import recording, feed
    from seat_common.bag import SplitPolicy
    kw = {kw}
    if "split" in kw:
        kw["split"] = SplitPolicy(**kw["split"])
    bag, clock = recording({path!r}, flush_interval_s=0.25, **kw)
    written = feed(bag, clock, stop_after={stop})
    print(written, flush=True)
    os.kill(os.getpid(), 9)  # no close, no metadata, the open chunk lost
""")


KILL_VARIANTS = {
    "mcap": {},
    "mcap-zstd-split": {"compression": "zstd", "split": {"max_duration_ns": 2 * NS}},
    "sqlite3": {"storage": "sqlite3"},
}


def test_reindex_after_sigkill_recovers_up_to_the_last_flush(tmp_path):
    """Writers killed with SIGKILL mid-run (one process per variant, in parallel): reindex
    recovers every message written before the last flush (the fake clock flushes every 250
    loop iterations, 2.1 messages each) and nothing else.
    """
    stop = 6001  # mid-way in the third file of the split variant
    procs = {}
    for name, kw in KILL_VARIANTS.items():
        script = KILL_SCRIPT.format(
            tests=str(REPO / "tests"), kw=repr(kw), path=str(tmp_path / name), stop=stop
        )
        procs[name] = subprocess.Popen(
            [sys.executable, "-c", script],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
    written = {}
    for name, proc in procs.items():
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == -9, err
        written[name] = int(out.split()[0])
    for name in KILL_VARIANTS:
        path = tmp_path / name
        assert not (path / "metadata.yaml").exists()
        with pytest.raises(bag_io.BagError):
            bag_io.open_bag(path)
        if name == "mcap-zstd-split":  # the CLI once, the function for the rest
            done = subprocess.run(
                [str(BIN / "record_bag"), "--reindex", str(path)],
                capture_output=True,
                text=True,
                timeout=60,
            )
            assert done.returncode == 0, done.stderr
            assert done.stdout.startswith("record_bag: reindexed ")
            assert "repaired mcap-zstd-split_2.mcap" in done.stdout  # the open file only
        else:
            result = bag_io.reindex(path)
            assert (name == "sqlite3") == (not result.repaired)
        counts = check_bag(path)
        total = sum(counts.values())
        assert written[name] - 560 <= total <= written[name], (name, total, written[name])
        assert counts["/seat/optimizer/result"] == 1
        if name == "mcap-zstd-split":
            assert len(load_metadata(path)["relative_file_paths"]) == 3
        with bag_io.open_bag(path) as reader:  # the recovered prefix is the written prefix
            z = reader.read_acceleration("/seat/floor/imu").value
        np.testing.assert_array_equal(z, (Z + bag_io.STANDARD_GRAVITY)[: counts["/seat/floor/imu"]])
        again = bag_io.reindex(path)  # again: nothing left to repair, same numbers
        assert again.counts == counts and not again.repaired


def test_reindex_errors(tmp_path):
    for bad, needle in ((tmp_path / "nope", "not found"), (tmp_path, "no .mcap or .db3")):
        with pytest.raises(bag_io.BagError, match=needle):
            bag_io.reindex(bad)
    junk = tmp_path / "junk"
    junk.mkdir()
    (junk / "junk_0.mcap").write_bytes(b"not an mcap file at all")
    with pytest.raises(bag_io.BagError, match="not an MCAP file"):
        bag_io.reindex(junk)
    done = subprocess.run(
        [str(BIN / "record_bag"), "--reindex", str(junk)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 1 and done.stderr.count("\n") == 1
    assert done.stderr.startswith("record_bag: error: ")


def test_recording_bag_refuses_and_cleans_up(tmp_path):
    existing = tmp_path / "existing"
    existing.mkdir()
    (existing / "notes.txt").write_text("mine")
    with pytest.raises(bag_io.BagError, match="already exists"):
        RecordingBag(existing).open()
    with pytest.raises(bag_io.BagError, match="refusing"):
        RecordingBag(existing, overwrite=True).open()
    assert (existing / "notes.txt").read_text() == "mine"
    # an old bag is replaced with overwrite
    bag, clock = recording(tmp_path / "old")
    bag.close()
    bag, clock = recording(tmp_path / "old", overwrite=True)
    feed(bag, clock, stop_after=10)
    bag.close()
    assert sum(check_bag(tmp_path / "old").values()) >= 10
    # an unwritable place: one line, nothing created
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(bag_io.BagError, match="cannot create bag") as err:
        RecordingBag(blocker / "sub" / "bag").open()
    assert "\n" not in str(err.value)
    assert not (blocker.parent / "sub").exists()
    with pytest.raises(bag_io.BagError, match="unknown message type"):
        bag, _ = recording(tmp_path / "t")
        bag.add_topic("/x", "nope_msgs/msg/Nope")
    with pytest.raises(ValueError):
        RecordingBag(tmp_path / "z", storage="rosbag1")
    with pytest.raises(ValueError):
        RecordingBag(tmp_path / "z", compression="lz4")
