"""analyze_fleet: a fleet's bags on Dask. The table has one row per bag with analyze_bag's
values, a bad bag is an error row, vehicles come from tags, folders or a regex, the report
and plots are written all or nothing, and the table is identical on the embedded
LocalCluster (processes or threads) and on a two-worker cluster started as separate
`dask scheduler` / `dask worker` processes.
"""

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import scipy.signal

from seat_analysis.fleet import cli, discover, drift, per_bag, report, table
from seat_common import bag as bag_io
from seat_common import dask_cluster
from seat_common.cli import CliError

pytestmark = pytest.mark.ros

BIN = Path(sys.executable).parent
FLEET = str(BIN / "analyze_fleet")
FLOOR, SEAT = "/seat/floor/imu", "/seat/cushion/imu"
REQUIRED = (
    "bag",
    "duration_s",
    "a8_mps2",
    "vdv_mps175",
    "seat_value",
    "resonance_frequency_hz",
    "peak_transmissibility",
    "status",
)


def seat_bag(path: Path, f_hz: float, zeta: float, seed: int, vehicle: str | None, **kw):
    """A 40 s, 200 Hz bag of a single-mass seat (resonance near f_hz) on random floor input."""
    fs, n = 200.0, 8000
    rng = np.random.default_rng(seed)
    b, a = scipy.signal.butter(4, [0.5, 15.0], "bandpass", fs=fs)
    floor = scipy.signal.lfilter(b, a, rng.standard_normal(n))
    w = 2 * np.pi * f_hz
    sys_c = scipy.signal.TransferFunction([2 * zeta * w, w * w], [1, 2 * zeta * w, w * w])
    num, den, _ = scipy.signal.cont2discrete((sys_c.num, sys_c.den), 1 / fs, "bilinear")
    seat = scipy.signal.lfilter(np.ravel(num), den, floor)
    stamps = kw.get("t0_ns", 0) + np.arange(n, dtype=np.int64) * 5_000_000
    with bag_io.BagWriter(path) as bag:
        if vehicle:
            bag.set_custom_data("vehicle", vehicle)
        bag.write_imu_series(FLOOR, stamps, floor, "floor_imu_link")
        if kw.get("seat", True):
            bag.write_imu_series(SEAT, stamps, seat, "cushion_imu_link")
    return path


@pytest.fixture(scope="module")
def fleet(tmp_path_factory) -> Path:
    """fleet/{A,B}/...: vehicle A two healthy bags a day apart, vehicle B a softer seat,
    an untagged bag, a truncated bag and a bag without its seat topic.
    """
    root = tmp_path_factory.mktemp("fleet") / "fleet"
    day = 86_400 * 10**9
    seat_bag(root / "A" / "day1", 1.6, 0.3, 1, "A", t0_ns=day)
    seat_bag(root / "A" / "day2", 1.6, 0.3, 2, "A", t0_ns=2 * day)
    seat_bag(root / "B" / "day1", 1.2, 0.3, 3, "B", t0_ns=day)
    seat_bag(root / "C" / "untagged", 1.8, 0.3, 4, None)
    broken = seat_bag(root / "C" / "truncated", 1.8, 0.3, 5, "C")
    mcap = next(broken.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    seat_bag(root / "C" / "no_seat", 1.8, 0.3, 6, "C", seat=False)
    return root


def analyze_fleet(*args, timeout=300):
    return subprocess.run(
        [FLEET, "--no-progress", *map(str, args)], capture_output=True, text=True, timeout=timeout
    )


def run_main(capsys, *args) -> tuple[int, str, str]:
    """analyze_fleet's main in this process (the imports are paid once): (rc, stdout, stderr)."""
    capsys.readouterr()
    rc = cli.main(["--no-progress", *map(str, args)])
    out, err = capsys.readouterr()
    return rc, out, err


def rows_of(out: Path) -> dict:
    return {
        r["bag"].rsplit("fleet/", 1)[-1]: r
        for r in pq.read_table(out / "fleet.parquet").to_pylist()
    }


@pytest.fixture(scope="module")
def embedded(fleet, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("out") / "report"
    proc = analyze_fleet(fleet, "--out", out, "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    assert "6 bag(s), 4 analysed, 2 with an error" in proc.stdout
    return out


def test_one_row_per_bag_with_analyze_bags_values(fleet, embedded, tmp_path):
    tab = pq.read_table(embedded / "fleet.parquet")
    assert all(c in tab.column_names for c in REQUIRED)
    rows = rows_of(embedded)
    assert sorted(rows) == sorted(
        ["A/day1", "A/day2", "B/day1", "C/untagged", "C/truncated", "C/no_seat"]
    )
    # the same numbers as analyze_bag on that bag (one code path)
    ref = tmp_path / "ref.json"
    proc = subprocess.run(
        [str(BIN / "analyze_bag"), fleet / "A" / "day1", "--json", ref, "--quiet"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(ref.read_text())
    row = rows["A/day1"]
    for key in ("resonance_frequency_hz", "peak_transmissibility", "damping_ratio", "seat_value"):
        assert row[key] == doc[key], key
    assert row["seat_aw"] == doc["seat"]["aw"] and row["samples"] == doc["samples"]
    assert row["duration_s"] == pytest.approx(40.0, abs=0.01)
    assert row["error"] is None and row["status"] in ("OK", "WARN")
    # the softer seat of vehicle B resonates lower
    assert rows["B/day1"]["resonance_frequency_hz"] < rows["A/day1"]["resonance_frequency_hz"] - 0.2
    assert row["start_time"].timestamp() == pytest.approx(86_400.0)


def test_bad_bags_are_error_rows(embedded):
    rows = rows_of(embedded)
    for name, why in (("C/truncated", "record_bag --reindex"), ("C/no_seat", "/seat/cushion/imu")):
        row = rows[name]
        assert row["status"] == "ERROR" and why in row["error"], row["error"]
        assert "\n" not in row["error"]
        assert row["resonance_frequency_hz"] is None


def test_vehicles_from_tags_and_drift_in_the_report(embedded):
    rows = rows_of(embedded)
    assert rows["A/day1"]["vehicle"] == "A" and rows["B/day1"]["vehicle"] == "B"
    assert rows["C/untagged"]["vehicle"] is None
    text = (embedded / "fleet_report.md").read_text()
    assert "| A | 2 |" in text and "| B | 1 |" in text
    assert "C/truncated" in text and "ERROR" in text
    for png in ("bags.png", "drift.png"):
        assert (embedded / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in embedded.parent.iterdir() if p.name.startswith(".")]  # no temporaries


def test_vehicle_from_parent_folder_and_regex(fleet, tmp_path, capsys):
    rc, _, err = run_main(
        capsys,
        fleet / "A", fleet / "B" / "day1", "--out", tmp_path / "p", "--threads",
        "--vehicle-from", "parent",
    )  # fmt: skip
    assert rc == 0, err
    assert {r["vehicle"] for r in rows_of(tmp_path / "p").values()} == {"A", "B"}
    rule = discover.VehicleRule.parse(r"regex:fleet/(\w+)/")
    assert rule.vehicle(Path("/x/fleet/B/day1"), None) == "B"
    assert rule.vehicle(Path("/x/other/day1"), None) is None


def test_identical_on_threads(fleet, embedded, tmp_path, capsys):
    rc, _, err = run_main(capsys, fleet, "--out", tmp_path / "t", "--threads", "--workers", "1")
    assert rc == 0, err
    assert_same_table(embedded, tmp_path / "t")


def assert_same_table(a: Path, b: Path) -> None:
    ta, tb = (pq.read_table(p / "fleet.parquet") for p in (a, b))
    assert ta.schema.equals(tb.schema, check_metadata=True)
    assert ta.to_pylist() == tb.to_pylist()  # NaN never reaches the table (JSON null)


def wait_for(condition, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def scheduler_address(info: Path) -> str | None:
    """The address in the scheduler file once it is completely written."""
    try:
        return json.loads(info.read_text())["address"]
    except (OSError, ValueError, KeyError):
        return None


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A scheduler and two single-threaded workers, each its own process, on localhost at
    random ports: the scheduler's address once both workers are there.
    """
    from distributed import Client

    tmp = tmp_path_factory.mktemp("cluster")
    info = tmp / "scheduler.json"
    dask = str(BIN / "dask")
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [
        subprocess.Popen(
            [dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(info)],
            **quiet,
        )
    ]  # fmt: skip
    try:
        address = wait_for(lambda: scheduler_address(info), 60, "the scheduler file")
        for i in range(2):
            procs.append(
                subprocess.Popen(
                    [dask, "worker", "--scheduler-file", str(info), "--nthreads", "1",
                     "--no-dashboard", "--name", f"w{i}", "--local-directory", str(tmp)],
                    **quiet,
                )
            )  # fmt: skip
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=120)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


@pytest.mark.slow
def test_identical_on_a_two_worker_cluster_of_separate_processes(
    fleet, embedded, cluster, tmp_path
):
    proc = analyze_fleet(fleet, "--out", tmp_path / "c", "--scheduler", cluster)
    assert proc.returncode == 0, proc.stderr
    assert (
        f"Dask cluster at {cluster}, 2 workers" in (tmp_path / "c" / "fleet_report.md").read_text()
    )
    assert_same_table(embedded, tmp_path / "c")


@pytest.mark.slow
def test_optimize_on_the_cluster_gives_the_same_result(cluster, tmp_path):
    from test_optimize_cli import SMALL, _numbers, _ros_params_file

    config = _ros_params_file(tmp_path / "small.yaml", SMALL)
    runs = {}
    for name, extra in (("here", []), ("cluster", ["--scheduler", cluster])):
        out = tmp_path / f"{name}.json"
        proc = subprocess.run(
            [str(BIN / "optimize"), "--config", config, "--json", out, "--quiet", *extra],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert proc.returncode == 0, proc.stderr
        runs[name] = json.loads(out.read_text())
    assert runs["cluster"]["true_simulations"].pop("parallel") == "executor Client"
    runs["here"]["true_simulations"].pop("parallel")
    assert _numbers(runs["cluster"]) == _numbers(runs["here"])


def test_optimize_with_an_unreachable_scheduler_is_one_line(tmp_path, capsys, monkeypatch):
    from seat_optimizer import cli_optimize

    monkeypatch.setattr(dask_cluster, "CONNECT_TIMEOUT_S", 1.0)
    out = tmp_path / "r.json"
    rc = cli_optimize.main(["--scheduler", "tcp://127.0.0.1:9", "--json", str(out), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1 and "cannot connect to the Dask scheduler" in err[0]
    assert not out.exists()


def test_errors_are_one_line_and_write_nothing(fleet, embedded, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(dask_cluster, "CONNECT_TIMEOUT_S", 2.0)
    out = tmp_path / "o"
    cases = [
        ((tmp_path / "missing", "--out", out), "no such bag or folder"),
        ((tmp_path, "--out", out), "no bags in"),
        ((fleet / "A" / "day1", "--out", fleet / "A" / "day1" / "r"), "would overwrite"),
        ((fleet / "A", "--out", fleet), "would overwrite"),
        ((fleet / "A", "--out", embedded), "--overwrite"),
        ((fleet / "A", "--out", out, "--vehicle-from", "colour"), "unknown rule"),
        ((fleet / "A", "--out", out, "--scheduler", "tcp://127.0.0.1:9"), "cannot connect"),
        ((fleet / "A", "--out", out, "--workers", "0"), "must be >= 1"),
        ((fleet / "A", "--out", out, "-p", "resolution_hz=-1"), "resolution_hz"),
    ]
    for args, why in cases:
        try:
            rc, _, err = run_main(capsys, *args)
        except SystemExit as exc:  # a usage error (argparse)
            rc, err = exc.code, capsys.readouterr().err
        assert rc in (1, 2), (args, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("analyze_fleet: error: "), err
        assert why in lines[0], (why, lines[0])
        assert not out.exists()
    assert sorted(p.name for p in (fleet / "A" / "day1").iterdir()) == [
        "day1.mcap",
        "metadata.yaml",
    ]


def test_overwrite_replaces_only_a_previous_fleet_run(fleet, tmp_path, capsys):
    out = tmp_path / "o"
    assert run_main(capsys, fleet / "B", "--out", out, "--threads")[0] == 0
    before = pq.read_table(out / "fleet.parquet").num_rows
    rc, _, err = run_main(capsys, fleet / "A", "--out", out, "--threads", "--overwrite")
    assert rc == 0, err
    assert before == 1 and pq.read_table(out / "fleet.parquet").num_rows == 2
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    rc, _, err = run_main(capsys, fleet / "A", "--out", other, "--threads", "--overwrite")
    assert rc == 1 and "not a previous fleet run" in err
    assert (other / "notes.txt").read_text() == "mine"


# ------------------------------------------------------------------------------ pure parts


@pytest.mark.unit
def test_find_bags_dedupes_and_keeps_input_order(tmp_path):
    for name in ("b", "a", "a/inner_not_a_bag"):
        (tmp_path / "f" / name).mkdir(parents=True, exist_ok=True)
    (tmp_path / "f" / "b" / "metadata.yaml").write_text("x")
    (tmp_path / "f" / "a" / "metadata.yaml").write_text("x")
    (tmp_path / "f" / "loose.mcap").write_bytes(b"")
    found = discover.find_bags([str(tmp_path / "f" / "b"), str(tmp_path / "f")])
    names = [p.relative_to(tmp_path / "f").as_posix() for p in found]
    assert names == ["b", "a", "loose.mcap"]
    with pytest.raises(CliError, match="no such bag"):
        discover.find_bags([str(tmp_path / "nope")])


@pytest.mark.unit
def test_vehicle_rules():
    assert discover.VehicleRule.parse("tag").vehicle(Path("x"), {"vehicle": "V1"}) == "V1"
    assert discover.VehicleRule.parse("tag:truck").vehicle(Path("x"), {"truck": "T"}) == "T"
    assert discover.VehicleRule.parse("tag").vehicle(Path("x"), None) is None
    assert discover.VehicleRule.parse("none").vehicle(Path("/a/b"), {"vehicle": "V"}) is None
    assert discover.VehicleRule.parse("regex:v-\\d+").vehicle(Path("/d/v-12_run"), None) == "v-12"
    for bad in ("regex:(", "regex:", "parent:x", "colour"):
        with pytest.raises(CliError, match="--vehicle-from"):
            discover.VehicleRule.parse(bad)


@pytest.mark.unit
def test_flatten_and_table_types():
    doc = {
        "duration_s": 10.0,
        "samples": 5,
        "seat": {"aw": 0.5, "vdv": 1.0},
        "exposure": {"a8_mps2": 0.6, "vdv_mps175": 9.5, "eav_exceeded": True},
        "condition": {"status": "WARN", "findings": ["damper worn"], "estimate": {"K1": 1.0}},
        "spectrum": {"frequency_hz": [1.0]},
        "settings": {"x": 1},
    }
    row = per_bag.flatten(doc)
    assert row == {
        "duration_s": 10.0,
        "samples": 5,
        "seat_aw": 0.5,
        "seat_vdv": 1.0,
        "a8_mps2": 0.6,
        "vdv_mps175": 9.5,
        "eav_exceeded": True,
        "condition_status": "WARN",
        "condition_findings": ["damper worn"],
        "condition_estimate_K1": 1.0,
    }
    rows = [
        {"bag": "a", "status": "OK", "error": None, "start_ns": 0, **row},
        {"bag": "b", "status": "ERROR", "error": "bad", "start_ns": None},
    ]
    tab = table.build_table(rows, {"k": 1})
    assert tab.column_names[: len(table.LEADING)] == list(table.LEADING)
    types = {f.name: str(f.type) for f in tab.schema}
    assert types["samples"] == "int64" and types["eav_exceeded"] == "bool"
    assert types["condition_findings"] == "list<item: string>"
    assert types["error"] == "string" and types["a8_mps2"] == "double"
    assert tab.to_pylist()[1]["a8_mps2"] is None


@pytest.mark.unit
def test_drift_and_exposure_judgement():
    rows = [
        {"bag": "x2", "vehicle": "V", "start_time": None, "resonance_frequency_hz": 1.8},
        {"bag": "x1", "vehicle": "V", "start_time": None, "resonance_frequency_hz": 1.5},
        {"bag": "y", "vehicle": "W", "error": "bad", "resonance_frequency_hz": 9.0},
    ]
    (d,) = drift.vehicle_drift(rows)
    assert [r["bag"] for r in d.rows] == ["x1", "x2"]
    assert d.change["resonance_frequency_hz"] == pytest.approx(20.0)
    assert math.isnan(d.change["damping_ratio"])
    assert d.flagged(10.0) == ["resonance"] and d.flagged(25.0) == []
    assert report.judge(0.49, 0.5, 1.15) == "ok" and report.judge(0.5, 0.5, 1.15) == "ACTION"
    assert report.judge(1.2, 0.5, 1.15) == "LIMIT" and report.judge(None, 0.5, 1.15) == "n/a"
