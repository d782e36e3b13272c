"""The installed `analyze_bag` CLI: accuracy on simulated bags against the exact model, the
INTERFACES.md JSON, PNG and CSV outputs, storage/topic/type variants, one code path with
analysis.analyze_records, and bad input (one stderr line, exit 1, nothing written)."""

import csv
import json
import math
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest
import scipy.signal

from seat_analysis import analysis, cli_analyze_bag, comfort
from seat_common import bag as bag_io
from seat_sim import model
from seat_sim.params import SeatParams

pytestmark = pytest.mark.ros
# bags compared with an exact response are simulated with linear friction
LINEAR_SEAT = SeatParams(friction="equivalent")

BIN = Path(__file__).resolve().parents[1] / ".venv" / "bin"
ANALYZE = str(BIN / "analyze_bag")
SIMULATE = str(BIN / "simulate")
FLOOR, SEAT, FREQ = "/seat/floor/imu", "/seat/cushion/imu", "/seat/excitation/frequency"
TOP_KEYS = {
    "floor_topic",
    "seat_topic",
    "duration_s",
    "sample_rate_hz",
    "samples",
    "gaps",
    "rejected_samples",
    "resonance_frequency_hz",
    "peak_transmissibility",
    "damping_ratio",
    "seat_value",
    "floor",
    "seat",
    "spectrum",
}
NUMBER_KEYS = {
    "duration_s",
    "sample_rate_hz",
    "resonance_frequency_hz",
    "peak_transmissibility",
    "damping_ratio",
    "seat_value",
}
COUNT_KEYS = {"samples", "gaps", "rejected_samples"}
STREAM_KEYS = {"aw", "vdv", "mtvv", "crest_factor"}
SPECTRUM_KEYS = {"frequency_hz", "magnitude", "phase_rad", "coherence"}


def analyze_bag(*args):
    return subprocess.run([ANALYZE, *map(str, args)], capture_output=True, text=True, timeout=120)


def simulate(*args):
    proc = subprocess.run(
        [SIMULATE, "--quiet", *map(str, args)], capture_output=True, text=True, timeout=180
    )
    assert proc.returncode == 0, proc.stderr


def strict_json(path: Path) -> dict:
    """JSON that must be standard (no NaN/Infinity)."""

    def bad(name):
        raise AssertionError(f"non-standard JSON constant {name} in {path}")

    return json.loads(path.read_text(), parse_constant=bad)


def numbers_of(doc: dict) -> dict:
    """The INTERFACES numbers of an analyze_bag JSON (spectrum as arrays)."""
    out = {k: doc[k] for k in NUMBER_KEYS | COUNT_KEYS}
    for s in ("floor", "seat"):
        out.update({f"{s}.{k}": doc[s][k] for k in STREAM_KEYS})
    out.update({f"spectrum.{k}": doc["spectrum"][k] for k in SPECTRUM_KEYS})
    return out


def expected_json(floor, seat, settings=None, excitation=None) -> dict:
    res = analysis.analyze_records(
        floor.stamp_s, floor.value, seat.stamp_s, seat.value, settings, excitation
    )
    # through the same JSON encoding as the CLI, so None/float conventions match
    return json.loads(json.dumps(res.to_json(floor.topic, seat.topic)))


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


# --------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """The rig protocol (constant r.m.s. 0.5-20 Hz sweep, 120 s at 500 Hz) analysed with
    every output."""
    d = tmp_path_factory.mktemp("sweep")
    simulate(
        "--excitation",
        "rms_sweep",
        "--duration",
        120,
        "--rate",
        500,
        "--friction",
        "equivalent",
        "--output",
        d / "bag",
    )
    out = d / "out" / "new"  # created by analyze_bag
    proc = analyze_bag(
        d / "bag", "--json", out / "r.json", "--plot", out / "r.png", "--csv", out / "r.csv"
    )
    assert proc.returncode == 0, proc.stderr
    return {"bag": d / "bag", "out": out, "proc": proc, "doc": strict_json(out / "r.json")}


@pytest.fixture(scope="module")
def random_run(tmp_path_factory):
    """Band-limited random 0.5-20 Hz, 300 s at 200 Hz."""
    d = tmp_path_factory.mktemp("random")
    simulate(
        "--excitation",
        "random",
        "--duration",
        300,
        "--rate",
        200,
        "--friction",
        "equivalent",
        "--output",
        d / "bag",
    )
    proc = analyze_bag(d / "bag", "--json", d / "r.json", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""
    return {"bag": d / "bag", "dir": d, "doc": strict_json(d / "r.json")}


@pytest.fixture(scope="module")
def random_series(random_run):
    """The first 120 s of the random bag's floor and seat series (as recorded)."""
    with bag_io.open_bag(random_run["bag"]) as bag:
        floor = bag.read_acceleration(FLOOR)
        seat = bag.read_acceleration(SEAT)
    n = 120 * 200
    return floor.stamp_ns[:n], floor.value[:n], seat.stamp_ns[:n], seat.value[:n]


@pytest.fixture(scope="module")
def short_bag(tmp_path_factory):
    """5 s of Imu data: too short for one 20 s spectral segment."""
    path = tmp_path_factory.mktemp("short") / "bag"
    stamps = np.arange(1000, dtype=np.int64) * 5_000_000
    accel = np.sin(2 * np.pi * 2.0 * stamps / 1e9)
    with bag_io.BagWriter(path) as bag:
        bag.write_imu_series(FLOOR, stamps, accel, "floor")
        bag.write_imu_series(SEAT, stamps, 1.2 * accel, "seat")
    return path


# --------------------------------------------------------------------------- sweep


def test_sweep_resonance_and_peak(sweep):
    f_r, tr = model.resonance(LINEAR_SEAT)
    doc = sweep["doc"]
    assert abs(doc["resonance_frequency_hz"] - f_r) < 0.06
    assert abs(doc["peak_transmissibility"] / tr - 1) < 0.03
    assert doc["method"] == "whole_record" and doc["excitation"] == "sweep"
    assert doc["excitation_topic"] == FREQ
    assert doc["samples"] == 60000 and doc["sample_rate_hz"] == 500.0
    assert doc["gaps"] == 0 and doc["rejected_samples"] == 0


def test_json_has_every_interfaces_key_with_types(sweep):
    doc = sweep["doc"]
    assert TOP_KEYS <= doc.keys()
    assert doc["floor_topic"] == FLOOR and doc["seat_topic"] == SEAT
    for k in NUMBER_KEYS:
        assert isinstance(doc[k], float) and math.isfinite(doc[k]), k
    for k in COUNT_KEYS:
        assert isinstance(doc[k], int) and not isinstance(doc[k], bool), k
    for s in ("floor", "seat"):
        assert set(doc[s]) == STREAM_KEYS
        for k in STREAM_KEYS:
            assert isinstance(doc[s][k], float) and doc[s][k] > 0, (s, k)
    assert set(doc["spectrum"]) == SPECTRUM_KEYS
    lengths = {len(doc["spectrum"][k]) for k in SPECTRUM_KEYS}
    assert len(lengths) == 1 and lengths.pop() > 100
    for k in SPECTRUM_KEYS:
        assert all(isinstance(v, float) for v in doc["spectrum"][k]), k
    f = np.array(doc["spectrum"]["frequency_hz"])
    assert np.all(np.diff(f) > 0) and f[0] > 0 and f[-1] <= 30.0
    assert doc["seat_value"] == pytest.approx(doc["seat"]["aw"] / doc["floor"]["aw"])


def test_png_is_a_real_image(sweep):
    png = sweep["out"] / "r.png"
    w, h = png_size(png)
    assert 600 <= w <= 3000 and 600 <= h <= 3000
    assert png.stat().st_size > 30_000
    import matplotlib.image

    img = matplotlib.image.imread(png)
    assert img.shape[:2] == (h, w)
    assert img[..., :3].std() > 0.05  # not a blank canvas


def test_csv_is_the_spectrum(sweep):
    doc = sweep["doc"]
    with (sweep["out"] / "r.csv").open(newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == cli_analyze_bag.CSV_COLUMNS
    table = np.array([[float(x) for x in r] for r in rows[1:]])
    assert table.shape == (len(doc["spectrum"]["frequency_hz"]), 5)
    for i, k in enumerate(("frequency_hz", "magnitude", "phase_rad", "coherence")):
        assert np.array_equal(table[:, i], np.array(doc["spectrum"][k], float)), k
    assert np.array_equal(table[:, 4], (table[:, 3] < 0.8).astype(float))
    assert table[:, 4].sum() > 0  # above the sweep's 20 Hz end there is no input


def test_outputs_are_exactly_the_requested_files(sweep):
    assert sorted(p.name for p in sweep["out"].iterdir()) == ["r.csv", "r.json", "r.png"]


def test_summary_on_stdout(sweep):
    out = sweep["proc"].stdout
    doc = sweep["doc"]
    for word in (
        "resonance",
        "peak TR",
        "damping ratio",
        "SEAT",
        "a_w floor",
        "a_w seat",
        "samples",
        "gaps",
        "rejected",
        "method",
        "whole_record",
    ):
        assert word in out, word
    assert f"{doc['resonance_frequency_hz']:.3f} Hz" in out
    assert f"{doc['seat_value']:.4f}" in out
    assert sweep["proc"].stderr == ""


def test_one_code_path_with_analyze_records(sweep):
    """The CLI's numbers are analysis.analyze_records' on the arrays bag_io reads, exactly."""
    with bag_io.open_bag(sweep["bag"]) as bag:
        floor = bag.read_acceleration(FLOOR)
        seat = bag.read_acceleration(SEAT)
        _, freq = bag.read_float64(FREQ)
    want = expected_json(floor, seat, {}, freq)
    assert numbers_of(sweep["doc"]) == numbers_of(want)
    assert sweep["doc"]["report"] == want["report"]


def test_plot_histories_match_the_result(sweep):
    from seat_analysis import plots

    with bag_io.open_bag(sweep["bag"]) as bag:
        floor = bag.read_acceleration(FLOOR)
        seat = bag.read_acceleration(SEAT)
    hist = plots.weighted_histories(floor.stamp_s, floor.value, seat.stamp_s, seat.value)
    doc = sweep["doc"]
    for k in ("floor", "seat"):
        assert hist.aw[k] == pytest.approx(doc[k]["aw"], rel=1e-12)
        assert hist.mtvv[k] == pytest.approx(doc[k]["mtvv"], rel=1e-12)
    assert len(hist.t_s) == len(hist.floor_rms) == len(hist.seat_rms)
    assert hist.t_s[-1] == pytest.approx(120.0, abs=0.2)


# --------------------------------------------------------------------------- random


def test_random_transmissibility_matches_exact_response(random_run):
    doc = random_run["doc"]
    assert doc["method"] == "welch" and doc["excitation_topic"] is None
    f = np.array(doc["spectrum"]["frequency_hz"])
    mag = np.array(doc["spectrum"]["magnitude"])
    sel = (f >= 1.0) & (f <= 8.0)
    exact = np.abs(model.frequency_response(LINEAR_SEAT, f[sel]))
    err = np.max(np.abs(mag[sel] / exact - 1))
    assert err < 0.02, f"max |H| error over 1-8 Hz {err:.4f}"


def test_random_seat_matches_spectral_seat(random_run):
    floor = bag_io.read_acceleration(random_run["bag"], FLOOR)
    fs = random_run["doc"]["sample_rate_hz"]
    f, g_ff = scipy.signal.welch(floor.value - floor.value.mean(), fs, nperseg=int(20 * fs))
    exact = comfort.seat_value_from_spectra(f, g_ff, model.frequency_response(LINEAR_SEAT, f))
    seat = random_run["doc"]["seat_value"]
    assert abs(seat / exact - 1) < 0.03, (seat, exact)


# --------------------------------------------------------------------------- variants


def test_sqlite3_bag_with_custom_topics(random_series, tmp_path):
    fn, fv, sn, sv = random_series
    bag_path = tmp_path / "rig_db3"
    with bag_io.BagWriter(bag_path, storage="sqlite3") as bag:
        bag.write_imu_series("/rig/platform/imu", fn, fv, "platform", add_gravity=False)
        bag.write_imu_series("/rig/seat_pad/imu", sn, sv, "pad", add_gravity=False)
    assert list(bag_path.glob("*.db3"))
    out = tmp_path / "r.json"
    proc = analyze_bag(
        bag_path,
        "--floor-topic",
        "/rig/platform/imu",
        "--seat-topic",
        "/rig/seat_pad/imu",
        "--json",
        out,
    )
    assert proc.returncode == 0, proc.stderr
    doc = strict_json(out)
    assert doc["floor_topic"] == "/rig/platform/imu"
    assert doc["seat_topic"] == "/rig/seat_pad/imu"
    with bag_io.open_bag(bag_path) as bag:
        want = expected_json(
            bag.read_acceleration("/rig/platform/imu"), bag.read_acceleration("/rig/seat_pad/imu")
        )
    assert numbers_of(doc) == numbers_of(want)
    assert abs(doc["resonance_frequency_hz"] - model.resonance(LINEAR_SEAT)[0]) < 0.06


def _write_accel_stamped(bag, topic, stamps_ns, values, axis):
    t = bag.typestore.types
    vec, hdr, time_t = (
        t["geometry_msgs/msg/Vector3"],
        t["std_msgs/msg/Header"],
        t["builtin_interfaces/msg/Time"],
    )
    bag.add_topic(topic, bag_io.ACCEL_STAMPED, "sensor_data")
    zero = vec(x=0.0, y=0.0, z=0.0)
    for ns, v in zip(stamps_ns.tolist(), values.tolist()):
        sec, nsec = divmod(ns, 1_000_000_000)
        lin = vec(**{a: (v if a == axis else 0.0) for a in "xyz"})
        msg = t[bag_io.ACCEL_STAMPED](
            header=hdr(stamp=time_t(sec=sec, nanosec=nsec), frame_id="rig"),
            accel=t["geometry_msgs/msg/Accel"](linear=lin, angular=zero),
        )
        bag.write(topic, ns, msg)


def test_accel_stamped_topics_and_axis(random_series, tmp_path):
    fn, fv, sn, sv = random_series
    n = 60 * 200  # 60 s is plenty for 20 s Welch segments
    bag_path = tmp_path / "accel"
    with bag_io.BagWriter(bag_path) as bag:
        _write_accel_stamped(bag, "/platform/accel", fn[:n], fv[:n], "y")
        _write_accel_stamped(bag, "/seat/accel", sn[:n], sv[:n], "y")
    out = tmp_path / "r.json"
    rc = cli_analyze_bag.main(
        [
            str(bag_path),
            "--floor-topic",
            "/platform/accel",
            "--seat-topic",
            "/seat/accel",
            "--axis",
            "y",
            "--json",
            str(out),
            "--quiet",
        ]
    )
    assert rc == 0
    doc = strict_json(out)
    assert doc["floor_msgtype"] == doc["seat_msgtype"] == bag_io.ACCEL_STAMPED
    floor = bag_io.read_acceleration(bag_path, "/platform/accel", "y")
    seat = bag_io.read_acceleration(bag_path, "/seat/accel", "y")
    assert np.array_equal(floor.value, fv[:n])
    assert numbers_of(doc) == numbers_of(expected_json(floor, seat))
    # the z axis of these messages is all zeros: nothing to analyse
    rc = cli_analyze_bag.main(
        [
            str(bag_path),
            "--floor-topic",
            "/platform/accel",
            "--seat-topic",
            "/seat/accel",
            "--quiet",
        ]
    )
    assert rc == 1


def test_settings_flags_reach_the_analysis(random_run, tmp_path, capsys):
    out = tmp_path / "r.json"
    argv = [
        str(random_run["bag"]),
        "--resolution",
        "0.1",
        "--method",
        "welch",
        "--band",
        "1",
        "12",
        "--weighting",
        "Wd",
        "--coherence-threshold",
        "0.9",
        "--averaging",
        "exponential",
        "-p",
        "spectrum_max_hz=15",
        "-p",
        "forgetting_time_s=120",
        "--excitation-topic",
        "",
        "--json",
        str(out),
    ]
    assert cli_analyze_bag.main(argv) == 0
    doc = strict_json(out)
    s = doc["settings"]
    assert (
        s["resolution_hz"],
        s["method"],
        s["band_low_hz"],
        s["band_high_hz"],
        s["weighting"],
        s["coherence_threshold"],
        s["averaging"],
        s["spectrum_max_hz"],
        s["forgetting_time_s"],
    ) == (0.1, "welch", 1.0, 12.0, "Wd", 0.9, "exponential", 15.0, 120.0)
    f = np.array(doc["spectrum"]["frequency_hz"])
    assert f[-1] <= 15.0 and np.allclose(np.diff(f), 0.1)
    assert "Wd" in capsys.readouterr().out
    with bag_io.open_bag(random_run["bag"]) as bag:
        want = expected_json(bag.read_acceleration(FLOOR), bag.read_acceleration(SEAT), s)
    assert numbers_of(doc) == numbers_of(want)


# --------------------------------------------------------------------------- errors


def _corrupt_copy(src: Path, dst: Path, how: str) -> Path:
    dst.mkdir()
    (dst / "metadata.yaml").write_bytes((src / "metadata.yaml").read_bytes())
    (mcap,) = src.glob("*.mcap")
    data = mcap.read_bytes()
    if how == "truncated":
        data = data[: len(data) // 2]
    else:  # garbage in the middle
        mid = len(data) // 2
        data = data[:mid] + bytes(range(256)) * 16 + data[mid + 4096 :]
    (dst / mcap.name).write_bytes(data)
    return dst


def _check_failed(rc: int, err: str, out_dir: Path, status: int = 1) -> None:
    assert rc == status
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("analyze_bag: error: ")
    assert not out_dir.exists() or sorted(p.name for p in out_dir.iterdir()) == ["old.json"]
    if out_dir.exists():
        assert (out_dir / "old.json").read_text() == "old\n"


@pytest.mark.parametrize("case", ["missing", "not_a_bag", "truncated", "resolution0"])
def test_errors_of_the_executable(case, sweep, tmp_path):
    bag, extra = sweep["bag"], []
    if case == "missing":
        bag = tmp_path / "no_such_bag"
    elif case == "not_a_bag":
        bag = tmp_path / "notes"
        bag.mkdir()
        (bag / "readme.txt").write_text("not a bag\n")
    elif case == "truncated":
        bag = _corrupt_copy(sweep["bag"], tmp_path / "trunc", "truncated")
    else:
        extra = ["--resolution", "0"]
    out = tmp_path / "out" / "sub"
    proc = analyze_bag(
        bag, *extra, "--json", out / "r.json", "--plot", out / "r.png", "--csv", out / "r.csv"
    )
    _check_failed(proc.returncode, proc.stderr, tmp_path / "out")
    assert proc.stdout == ""


@pytest.mark.parametrize(
    "case,argv,message",
    [
        ("garbage", [], "corrupt"),
        ("missing_topic", ["--seat-topic", "/seat/nope"], "not in bag"),
        ("wrong_type", ["--floor-topic", "/seat/joint_states"], "has type"),
        ("wrong_hint_type", ["--excitation-topic", "/seat/floor/imu"], "has type"),
        ("same_topics", ["--seat-topic", "/seat/floor/imu"], "are the same"),
        ("too_few", [], "too few samples"),
        ("resolution0", ["--resolution", "0"], "resolution_hz"),
        ("band", ["--band", "5", "2"], "band_low_hz"),
        ("band_twice", ["--band", "1", "5", "--band-low", "1"], "either --band"),
        ("conflict", ["--resolution", "0.1", "-p", "resolution_hz=0.2"], "both"),
        ("unknown_p", ["-p", "colour=red"], "unknown analysis setting"),
        ("bad_p", ["-p", "overlap=lots"], "must be a number"),
        ("p_range", ["-p", "overlap=0.99"], "overlap"),
        ("nyquist", ["--band-high", "300"], "Nyquist"),
    ],
)
def test_errors_in_process(case, argv, message, sweep, short_bag, tmp_path, capsys):
    bag = sweep["bag"]
    if case == "garbage":
        bag = _corrupt_copy(sweep["bag"], tmp_path / "garbage", "garbage")
    elif case == "too_few":
        bag = short_bag
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.json").write_text("old\n")
    rc = cli_analyze_bag.main(
        [
            str(bag),
            *argv,
            "--json",
            str(out / "old.json"),
            "--plot",
            str(out / "new" / "r.png"),
            "--csv",
            str(out / "r.csv"),
        ]
    )
    err = capsys.readouterr().err
    _check_failed(rc, err, out)
    assert message in err


def test_unwritable_and_clashing_outputs(sweep, tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for outputs in (
        ["--json", str(blocker / "r.json")],
        ["--plot", str(tmp_path)],
        ["--json", str(tmp_path / "a"), "--csv", str(tmp_path / "a")],
    ):
        rc = cli_analyze_bag.main([str(sweep["bag"]), "--quiet", *outputs])
        err = capsys.readouterr().err
        assert rc == 1 and len(err.splitlines()) == 1 and err.startswith("analyze_bag: error"), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_usage_errors_exit_2(sweep, capsys):
    for argv in (
        [str(sweep["bag"]), "--method", "fourier"],
        [str(sweep["bag"]), "--axis", "w"],
        [str(sweep["bag"]), "--resolution", "fine"],
        [],
    ):
        with pytest.raises(SystemExit) as exc:
            cli_analyze_bag.main(argv)
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert len(err.splitlines()) == 1 and err.startswith("analyze_bag: error: "), err
