"""Seat condition against a baseline: baselines (analyze_bag JSON, seat YAML), the
identification plugin (entry point group seat_analysis.identifiers, filled by seat_sim),
the named findings, and simulated seats with a worn damper (C1 -50 %) and a leaking air
spring (K1 -30 %) read by analyze_bag --baseline; a healthy run with another seed reads OK.
Also calibrate --bag through the analysis' ingestion (issue 12): floor and seat at different
rates paired by stamp, and too-short, duplicate-stamp and NaN bags refused in one line.
"""

from __future__ import annotations

import ast
import json
import math
from pathlib import Path

import numpy as np
import pytest

from seat_analysis import cli_analyze_bag
from seat_analysis.condition import assess, plugins
from seat_analysis.condition.baseline import load_baseline
from seat_analysis.condition.record import Record, record_of
from seat_common.jsonable import json_text

pytestmark = pytest.mark.unit

REPO = Path(__file__).resolve().parents[1]
DEFAULT_SEAT = REPO / "ros_ws/src/seat_sim/config/default_seat.yaml"
GEOMETRY = REPO / "ros_ws/src/seat_sim/config/seat_geometry.yaml"
K1, C1 = 21660.0, 3598.0  # the default seat (docs/calibration.md)
NS = 1_000_000_000


class FakeResult:
    def __init__(self, f, zeta, peak):
        self.resonance_frequency_hz = f
        self.damping_ratio = zeta
        self.peak_transmissibility = peak


def seat_baseline():
    return load_baseline(DEFAULT_SEAT)


# ------------------------------------------------------------------------------ unit


def test_seat_analysis_never_imports_seat_sim():
    """Layering seat_common <- seat_analysis <- seat_sim: the model reaches the analysis
    only through the entry point.
    """
    root = REPO / "ros_ws/src/seat_analysis/seat_analysis"
    for path in root.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            assert not any(n.split(".")[0] == "seat_sim" for n in names), path


def test_seat_sim_fills_the_entry_point_group():
    assert "model" in plugins.available()
    identifier, why = plugins.load()
    assert identifier is not None and why == ""
    missing, why = plugins.load("nope")
    assert missing is None and "no identifier 'nope'" in why


def test_baselines_load_and_bad_ones_are_refused(tmp_path):
    b = seat_baseline()
    assert b.kind == "seat" and b.reference == {"K1": K1, "C1": C1}
    plain = tmp_path / "ref.json"
    plain.write_text(json.dumps({"resonance_frequency_hz": 1.5, "damping_ratio": 0.6}))
    ref = load_baseline(plain)
    assert ref.kind == "analysis" and ref.seat is None
    assert ref.response["resonance_frequency_hz"] == 1.5
    assert math.isnan(ref.response["peak_transmissibility"])
    cases = {
        "missing.json": (None, "does not exist"),
        "bad.json": ("{", "is not JSON"),
        "other.json": ('{"a": 1}', "not an analyze_bag JSON"),
        "text.json": ('{"damping_ratio": "x"}', "must be a number"),
        "seat.yaml": ("/**:\n  ros__parameters:\n    K2: 1.0\n", "names no K1 or C1"),
        "seat.txt": ("", "give an analyze_bag .json or a seat .yaml"),
    }
    for name, (text, reason) in cases.items():
        path = tmp_path / name
        if text is not None:
            path.write_text(text)
        with pytest.raises(ValueError, match=reason):
            load_baseline(path)


def test_findings_are_named_by_what_changed():
    settings = cli_analyze_bag.analysis.check_settings({})
    base = seat_baseline()
    base.response = {
        "resonance_frequency_hz": 2.0,
        "damping_ratio": 0.5,
        "peak_transmissibility": 1.2,
    }
    worn = {"estimate": {"K1": K1 * 0.98, "C1": C1 * 0.5}, "seat": {}, "fit": {}}
    c = assess.condition(FakeResult(2.02, 0.49, 1.21), base, worn, settings)
    assert c["status"] == "WARN"
    assert [f.split(":")[0] for f in c["findings"]] == ["damper worn"]
    assert c["change_pct"]["C1"] == pytest.approx(-50.0)
    assert c["estimate"] == worn["estimate"]
    leak = {"estimate": {"K1": K1 * 0.7, "C1": C1}, "seat": {}, "fit": {}}
    c = assess.condition(FakeResult(1.6, 0.5, 1.2), base, leak, settings)
    assert c["findings"][0].startswith("resonance frequency shifted -20.0 %")
    assert c["findings"][1].startswith("air spring leaking: K1 -30.0 %")
    ok = {"estimate": {"K1": K1 * 0.9, "C1": C1 * 1.3}, "seat": {}, "fit": {}}
    c = assess.condition(FakeResult(2.0, 0.5, 1.2), base, ok, settings)
    assert c["status"] == "OK" and c["findings"] == []
    # thresholds are settings
    strict = {**settings, "air_spring_leak_pct": 5.0}
    assert assess.condition(FakeResult(2.0, 0.5, 1.2), base, ok, strict)["findings"]


def test_without_an_identifier_the_condition_says_so(monkeypatch):
    monkeypatch.setattr(plugins, "entry_points", lambda group: [])
    settings = cli_analyze_bag.analysis.check_settings({})
    fs, n = 100.0, 6000
    rec = Record(fs, np.ones(n), np.ones(n), np.array([0]), {})
    ident = assess.identify(rec, seat_baseline(), settings)
    assert ident["error"].startswith("identification not available: no identifier is installed")
    c = assess.condition(FakeResult(2.0, 0.5, 1.2), seat_baseline(), ident, settings)
    assert c["identification"] == ident["error"]
    assert c["estimate"] == {"K1": None, "C1": None}


@pytest.mark.parametrize(
    ("change", "reason"),
    [
        ("short", "too short: 0.5 s aligned"),
        ("duplicate", "duplicate stamps"),
        ("nan", "NaN/Inf"),
        ("backwards", "stamps going backwards"),
    ],
)
def test_records_that_cannot_be_fitted_are_refused(change, reason):
    fs = 100.0
    n = 50 if change == "short" else 6000
    t = np.arange(n) / fs
    x = np.random.default_rng(0).normal(size=n)
    y = x.copy()
    if change == "duplicate":
        t = np.repeat(t[: n // 2], 2)
    if change == "nan":
        y[100] = np.nan
    if change == "backwards":
        t = t.copy()
        t[3000:3010] -= 5.0
    with pytest.raises(ValueError, match=reason):
        record_of(t, x, t, y)


# ------------------------------------------------------------------------------ calibrate --bag


def nan_imu(typestore, stamp_ns: int):
    """A sensor_msgs/Imu with a NaN acceleration (the series writer refuses them)."""
    t = typestore.types
    vec = t["geometry_msgs/msg/Vector3"]
    return t["sensor_msgs/msg/Imu"](
        header=t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](sec=stamp_ns // NS, nanosec=stamp_ns % NS),
            frame_id="cushion",
        ),
        orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=np.zeros(9),
        angular_velocity=vec(x=0.0, y=0.0, z=0.0),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=vec(x=0.0, y=0.0, z=math.nan),
        linear_acceleration_covariance=np.zeros(9),
    )


def write_bag(path: Path, floor: tuple, seat: tuple) -> Path:
    """Floor and seat Imu series; seat values that are NaN go in as single messages."""
    from seat_common.bag import BagWriter

    stamps, values = seat
    bad = ~np.isfinite(values)
    with BagWriter(path) as bag:
        bag.write_imu_series("/seat/floor/imu", *floor, "floor")
        bag.write_imu_series("/seat/cushion/imu", stamps[~bad], values[~bad], "cushion")
        for stamp in stamps[bad]:
            bag.write("/seat/cushion/imu", int(stamp), nan_imu(bag.typestore, int(stamp)))
    return path


def linear_seat_record(k1: float, fs: float = 1000.0, seconds: float = 120.0):
    """A frictionless seat (the geometry seat, K1 = k1) under random floor input."""
    from seat_sim import excitations, model
    from seat_sim.params import load_params_yaml, params_from_mapping

    p = params_from_mapping({**load_params_yaml(GEOMETRY), "K1": k1, "friction": "none"})
    floor, _ = excitations.BandLimitedRandom(fs, 0.5, 20.0, 1.0, seed=5).generate(int(seconds * fs))
    seat = model.simulate(p, floor, fs).cushion_acceleration
    stamps = 1_700_000_000 * NS + np.arange(floor.size, dtype=np.int64) * int(NS / fs)
    return stamps, floor, seat


def calibrate(args, capsys) -> tuple[int, str]:
    from seat_sim import cli_calibrate

    rc = cli_calibrate.main(args)
    return rc, capsys.readouterr().err.strip()


@pytest.mark.ros
def test_calibrate_bag_pairs_floor_and_seat_by_stamp(tmp_path, capsys):
    """Floor at 200 Hz, seat at 500 Hz: paired by index this read 600 % off; through the
    ingestion (resampling onto one grid) K1 comes back.
    """
    stamps, floor, seat = linear_seat_record(30e3)
    bag = write_bag(tmp_path / "mixed", (stamps[::5], floor[::5]), (stamps[::2], seat[::2]))
    out = tmp_path / "fit.json"
    args = ["--bag", str(bag), "--friction", "none", "--params-file", str(GEOMETRY)]
    rc, err = calibrate([*args, "--free", "K1", "--starts", "2", "--json", str(out)], capsys)
    assert rc == 0, err
    doc = json.loads(out.read_text())
    assert doc["params"]["K1"] == pytest.approx(30e3, rel=0.03)
    assert doc["in_sample"]["max_pct"] < 5.0


@pytest.mark.ros
@pytest.mark.parametrize(
    ("change", "reason"),
    [
        ("short", "the record is too short"),
        ("duplicate", "duplicate stamps"),
        ("nan", "NaN/Inf"),
    ],
)
def test_calibrate_bag_refuses_unfit_bags_in_one_line(tmp_path, capsys, change, reason):
    stamps, floor, seat = linear_seat_record(30e3, fs=200.0, seconds=60.0)
    if change == "short":
        stamps, floor, seat = stamps[:100], floor[:100], seat[:100]
    if change == "duplicate":
        stamps = np.repeat(stamps[::2], 2)
    if change == "nan":
        seat = seat.copy()
        seat[500:510] = np.nan
    bag = write_bag(tmp_path / "bad", (stamps, floor), (stamps, seat))
    out = tmp_path / "fit.json"
    rc, err = calibrate(["--bag", str(bag), "--json", str(out)], capsys)
    assert rc == 1
    assert len(err.splitlines()) == 1 and reason in err, err
    assert err.startswith("calibrate: error: bag ")
    assert not out.exists()


# ------------------------------------------------------------------------------ simulated seats


@pytest.fixture(scope="module")
def seats(tmp_path_factory):
    """Bags of the default seat (two seeds), with C1 -50 % and with K1 -30 %: 90 s of random
    floor input at 200 Hz.
    """
    from seat_sim import cli_simulate

    root = tmp_path_factory.mktemp("seats")
    runs = {
        "healthy": (1, []),
        "healthy_other_seed": (2, []),
        "damper_worn": (3, ["-p", f"C1={C1 * 0.5:g}"]),
        "air_spring_leaking": (4, ["-p", f"K1={K1 * 0.7:g}"]),
    }
    for name, (seed, extra) in runs.items():
        args = ["--excitation", "random", "--rms", "1.0", "--seed", str(seed)]
        args += ["--duration", "90", "--rate", "200", "--output", str(root / name), "--quiet"]
        assert cli_simulate.main([*args, *extra]) == 0
    return root


def analyze(bag: Path, baseline: Path, out: Path) -> dict:
    rc = cli_analyze_bag.main(
        [str(bag), "--baseline", str(baseline), "--json", str(out), "--quiet"]
    )
    assert rc == 0
    return json.loads(out.read_text())["condition"]


@pytest.mark.slow
def test_simulated_seats_read_their_condition(seats, tmp_path):
    ref = tmp_path / "healthy.json"
    healthy = analyze(seats / "healthy", DEFAULT_SEAT, ref)
    assert healthy["status"] == "OK", healthy["findings"]
    assert healthy["identification"] == "ok" and healthy["seat"]["K1"] > 0
    for param, truth in (("K1", K1), ("C1", C1)):
        assert healthy["estimate"][param] == pytest.approx(truth, rel=0.10)

    # against the healthy run's JSON (its identified seat) and against the seat YAML
    for baseline in (ref, DEFAULT_SEAT):
        other = analyze(seats / "healthy_other_seed", baseline, tmp_path / "other.json")
        assert other["status"] == "OK", (baseline, other["findings"])

        worn = analyze(seats / "damper_worn", baseline, tmp_path / "worn.json")
        assert worn["status"] == "WARN"
        named = [f.split(":")[0] for f in worn["findings"]]
        assert "damper worn" in named and "air spring leaking" not in named
        assert worn["estimate"]["C1"] == pytest.approx(C1 * 0.5, rel=0.10)

        leak = analyze(seats / "air_spring_leaking", baseline, tmp_path / "leak.json")
        assert leak["status"] == "WARN"
        named = [f.split(":")[0] for f in leak["findings"]]
        assert "air spring leaking" in named and "damper worn" not in named
        assert leak["estimate"]["K1"] == pytest.approx(K1 * 0.7, rel=0.10)


@pytest.mark.ros
def test_bag_document_is_the_json_of_the_cli(seats, tmp_path):
    """The per-bag entry point scripts and analyze_fleet call: the --json document."""
    out = tmp_path / "cli.json"
    assert cli_analyze_bag.main([str(seats / "healthy"), "--json", str(out), "--quiet"]) == 0
    doc = cli_analyze_bag.bag_document(str(seats / "healthy"))
    assert json.loads(out.read_text()) == json.loads(json_text(doc))
    assert set(doc["exposure"]) >= {"a8_mps2", "vdv_mps175", "eav_exceeded", "elv_exceeded"}
    assert "condition" not in doc
