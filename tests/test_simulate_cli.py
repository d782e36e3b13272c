"""The installed `simulate` CLI, end to end: bag and JSON contents, replay, bad input."""

import json
import math
import subprocess
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from seat_common import bag as bag_io
from seat_common.topics import STANDARD_GRAVITY
from seat_sim import linearisation, model, rig
from seat_sim.params import SeatParams

pytestmark = pytest.mark.ros

SIMULATE = str(Path(__file__).resolve().parents[1] / ".venv" / "bin" / "simulate")
JSON_KEYS = {
    "duration_s",
    "sample_rate_hz",
    "samples",
    "floor_rms_mps2",
    "cushion_rms_mps2",
    "transmissibility_rms",
    "max_suspension_travel_m",
}
TOPICS = {
    "/seat/floor/imu": "sensor_msgs/msg/Imu",
    "/seat/cushion/imu": "sensor_msgs/msg/Imu",
    "/seat/joint_states": "sensor_msgs/msg/JointState",
    "/seat/excitation/frequency": "std_msgs/msg/Float64",
}


def simulate(*args):
    return subprocess.run([SIMULATE, *map(str, args)], capture_output=True, text=True, timeout=120)


def read_mcap(bag_dir: Path):
    """Every message of the bag's MCAP file, decoded by the independent mcap reader."""
    (path,) = bag_dir.glob("*.mcap")
    out = defaultdict(list)
    schemas = {}
    with path.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for schema, channel, message, ros in reader.iter_decoded_messages():
            schemas[channel.topic] = schema.name
            out[channel.topic].append((message.log_time, ros))
    return schemas, out


@pytest.fixture(scope="module")
def dwell(tmp_path_factory):
    """A 30 s sine dwell at 2 Hz (5 mm) at 500 Hz, to a bag and JSON."""
    out = tmp_path_factory.mktemp("dwell")
    proc = simulate(
        "--excitation",
        "sine",
        "--frequency",
        2,
        "--duration",
        30,
        "--output",
        out / "bag",
        "--json",
        out / "dwell.json",
    )
    assert proc.returncode == 0, proc.stderr
    return out, proc


def test_json_summary_matches_a_settled_dwell_of_the_model(dwell):
    out, proc = dwell
    summary = json.loads((out / "dwell.json").read_text())
    assert JSON_KEYS <= set(summary)
    assert summary["duration_s"] == 30.0
    assert summary["sample_rate_hz"] == 500.0
    assert summary["samples"] == 15000
    # the default seat's friction model: the rig's settled dwell, and within 1 % the harmonic
    # balance (the r.m.s. also holds the friction's harmonics)
    dwell_tr = rig.sine_dwell_transmissibility(SeatParams(), [2.0], 0.005)[0]
    assert summary["transmissibility_rms"] == pytest.approx(dwell_tr, rel=0.005)
    fast = linearisation.sine_response(SeatParams(), 2.0, 0.005).transmissibility[0]
    assert summary["transmissibility_rms"] == pytest.approx(fast, rel=0.01)
    assert summary["cushion_rms_mps2"] / summary["floor_rms_mps2"] == pytest.approx(
        summary["transmissibility_rms"], rel=1e-12
    )
    # gravity-free r.m.s. of a 5 mm, 2 Hz displacement sine
    assert summary["floor_rms_mps2"] == pytest.approx(
        (2 * math.pi * 2.0) ** 2 * 0.005 / math.sqrt(2), rel=1e-4
    )
    assert 0 < summary["max_suspension_travel_m"] < 0.05
    line = proc.stdout.strip()
    assert "\n" not in line and f"{summary['transmissibility_rms']:.4f}" in line
    assert proc.stderr == ""


def test_bag_read_back_with_the_mcap_reader(dwell):
    out, _ = dwell
    assert sorted(p.name for p in (out / "bag").iterdir()) == ["bag.mcap", "metadata.yaml"]
    schemas, msgs = read_mcap(out / "bag")
    assert schemas == TOPICS
    counts = Counter({t: len(v) for t, v in msgs.items()})
    assert counts["/seat/floor/imu"] == counts["/seat/cushion/imu"] == 500 * 30
    assert counts["/seat/joint_states"] == 500 * 30
    assert counts["/seat/excitation/frequency"] == 30 / 0.02  # once per tick_period

    t = np.arange(15000) / 500.0
    accel = -((2 * np.pi * 2.0) ** 2) * 0.005 * np.sin(2 * np.pi * 2.0 * t)
    for topic, frame in (
        ("/seat/floor/imu", "floor_imu_link"),
        ("/seat/cushion/imu", "cushion_imu_link"),
    ):
        log_times = np.array([lt for lt, _ in msgs[topic]])
        stamps = np.array(
            [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m in msgs[topic]]
        )
        np.testing.assert_array_equal(stamps, np.arange(15000) * 2_000_000)
        np.testing.assert_array_equal(log_times, stamps)
        first = msgs[topic][0][1]
        assert first.header.frame_id == frame
        assert first.orientation_covariance[0] == -1.0
    floor_z = np.array([m.linear_acceleration.z for _, m in msgs["/seat/floor/imu"]])
    np.testing.assert_allclose(floor_z - STANDARD_GRAVITY, accel, rtol=0, atol=1e-9)
    cushion_z = np.array([m.linear_acceleration.z for _, m in msgs["/seat/cushion/imu"]])
    assert np.mean(cushion_z[3000:]) == pytest.approx(STANDARD_GRAVITY, abs=0.01)

    joints = [m for _, m in msgs["/seat/joint_states"]]
    assert list(joints[0].name) == ["suspension", "cushion"]
    position = np.array([m.position for m in joints])
    assert np.max(np.abs(position[:, 0])) == pytest.approx(
        json.loads((out / "dwell.json").read_text())["max_suspension_travel_m"], rel=1e-12
    )
    assert {m.data for _, m in msgs["/seat/excitation/frequency"]} == {2.0}


def test_replay_of_a_recorded_floor_reproduces_the_run(tmp_path):
    rec = simulate(
        "--excitation",
        "sine",
        "--frequency",
        3,
        "--duration",
        12,
        "--output",
        tmp_path / "rec",
        "--json",
        tmp_path / "rec.json",
        "--quiet",
    )
    assert rec.returncode == 0 and rec.stdout == "", rec.stderr
    rep = simulate(
        "--excitation",
        "replay",
        "--replay-bag",
        tmp_path / "rec",
        "--json",
        tmp_path / "rep.json",
        "--storage",
        "sqlite3",
        "--output",
        tmp_path / "rep",
    )
    assert rep.returncode == 0, rep.stderr
    a = json.loads((tmp_path / "rec.json").read_text())
    b = json.loads((tmp_path / "rep.json").read_text())
    assert b["samples"] == a["samples"] == 6000
    assert b["transmissibility_rms"] == pytest.approx(a["transmissibility_rms"], rel=1e-6)
    with bag_io.open_bag(tmp_path / "rep") as bag:  # the sqlite3 bag
        assert bag.topics == TOPICS
        assert bag.message_counts["/seat/floor/imu"] == 6000


@pytest.mark.parametrize(
    "args,status,words",
    [
        (["--excitation", "bogus"], 2, "invalid choice"),
        (["-p", "K1=-3"], 1, "K1"),
        (["--params-file", "missing.yaml"], 1, "missing.yaml"),
        (["-p", "nosuch=1"], 1, "nosuch"),
        (["--rate", "0"], 1, "rate = 0 Hz is below its minimum"),
        (["--excitation", "em", "--frequency", "3"], 1, "--frequency does not apply"),
        (["--excitation", "sine", "--frequency", "300"], 1, "Nyquist"),
        (["--excitation", "replay", "--replay-bag", "nowhere"], 1, "nowhere"),
        (["--duration", "-1"], 1, "duration"),
    ],
)
def test_bad_input_is_one_line_and_leaves_nothing(tmp_path, args, status, words):
    out = tmp_path / "out"
    out.mkdir()
    extra = [] if "--duration" in args else ["--duration", 2]
    proc = simulate(*args, *extra, "--output", out / "sub" / "bag", "--json", out / "run.json")
    assert proc.returncode == status
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("simulate: error: "), proc.stderr
    assert words in lines[0]
    assert proc.stdout == ""
    assert list(out.iterdir()) == []  # no bag, no JSON, no temporary, no created folder


def test_existing_output_is_kept_unless_overwrite(tmp_path):
    bag = tmp_path / "bag"
    first = simulate("--excitation", "sine", "--duration", 1, "--output", bag, "--quiet")
    assert first.returncode == 0, first.stderr
    before = {p.name: p.stat().st_mtime_ns for p in bag.iterdir()}
    again = simulate("--excitation", "sine", "--duration", 1, "--output", bag)
    assert again.returncode == 1 and "already exists" in again.stderr
    assert {p.name: p.stat().st_mtime_ns for p in bag.iterdir()} == before
    replaced = simulate(
        "--excitation", "sine", "--duration", 2, "--output", bag, "--overwrite", "--quiet"
    )
    assert replaced.returncode == 0, replaced.stderr
    assert bag_io.bag_message_counts(bag)["/seat/floor/imu"] == 1000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]


def test_rate_flag_and_rms_sweep_spanning_the_duration(tmp_path):
    proc = simulate(
        "--excitation",
        "rms_sweep",
        "--rate",
        1000,
        "--duration",
        8,
        "--output",
        tmp_path / "bag",
        "--json",
        tmp_path / "s.json",
        "--quiet",
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["sample_rate_hz"] == 1000.0 and summary["samples"] == 8000
    freq = bag_io.read_float64(tmp_path / "bag", "/seat/excitation/frequency")[1]
    assert freq[0] == pytest.approx(0.5, abs=0.1) and freq[-1] == pytest.approx(20.0, abs=0.1)
    assert np.all(np.diff(freq) > 0)  # one 0.5 -> 20 Hz sweep over the 8 s run


def test_params_file_then_p_overrides(tmp_path):
    params = tmp_path / "seat.yaml"
    params.write_text(
        "/**:\n  ros__parameters:\n    K1: 60000\n    rate: 1000\n    friction: none\n"
    )
    proc = simulate(
        "--excitation",
        "sine",
        "--frequency",
        2.5,
        "--duration",
        12,
        "--params-file",
        params,
        "-p",
        "C1=3000",
        "--json",
        tmp_path / "s.json",
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["sample_rate_hz"] == 1000.0 and summary["friction"] == "none"
    assert summary["samples"] == 12000
    seat = SeatParams().replace(K1=60000.0, C1=3000.0, friction="none")
    exact = abs(complex(model.frequency_response(seat, 2.5)))
    assert summary["transmissibility_rms"] == pytest.approx(exact, rel=0.005)
