"""Calibration against the paper's tables, and recovery of known seats."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from seat_sim import calibration, excitations, model, rig, table2
from seat_sim.params import SeatParams, load_params_yaml, params_from_mapping

pytestmark = pytest.mark.unit

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "ros_ws/src/seat_sim/config"
TABLES = json.loads((CONFIG / "paper_tables.json").read_text())  # copy of shared/paper


@pytest.fixture(scope="module")
def table1():
    return calibration.read_table_csv(CONFIG / "paper_table1.csv")


def errors(values, table):
    e = 100 * np.abs(np.asarray(values) / table.transmissibility - 1)
    return e.mean(), e.max()


def test_default_seat_is_the_calibrated_preset():
    preset = params_from_mapping(load_params_yaml(CONFIG / "default_seat.yaml"))
    assert preset == SeatParams()


def test_default_seat_reproduces_table1_and_friction_none_fits_worse(table1):
    """Issue 9 targets on the true (time-domain) model: in-sample mean <= 3 %, max <= 7 %."""
    seat = SeatParams()
    assert seat.friction == "coulomb"
    assert table1.excitation == {"kind": "sine", "amplitude_m": 0.005}
    mean, worst = errors(calibration.model_transmissibility(seat, table1), table1)
    assert mean <= 3.0 and worst <= 7.0
    fast = calibration.model_transmissibility(seat, table1, fast=True)
    np.testing.assert_allclose(fast, calibration.model_transmissibility(seat, table1), rtol=0.01)
    mean_none, worst_none = errors(
        calibration.model_transmissibility(seat.replace(friction="none"), table1), table1
    )
    assert mean_none > 2 * mean and worst_none > 2 * worst
    # the cushion is foam at its damping ratio, K1 and C1 inside Eq. 16's ranges
    assert (
        pytest.approx(
            2 * calibration.FOAM_DAMPING_RATIO * np.sqrt(seat.K2 * seat.load_mass), rel=1e-3
        )
        == seat.C2
    )
    assert 20e3 <= seat.K1 <= 90e3 and 1e3 <= seat.C1 <= 15e3


def test_paper_friction_effect_at_2_to_4_hz():
    """Table 1 'with' minus 'without friction' is +0.08 / +0.20 / +0.13: the default seat
    against the same seat with friction none raises TR at 2-4 Hz, most at 3-4 Hz by about
    the paper's amounts (docs/calibration.md discusses 2 Hz).
    """
    seat = SeatParams()
    f = np.array([2.0, 3.0, 4.0])
    with_friction = rig.sine_dwell_transmissibility(seat, f, 0.005)
    without = rig.sine_dwell_transmissibility(seat.replace(friction="none"), f, 0.005)
    delta = with_friction - without
    assert np.all(delta > 0.05)
    assert delta[1:] == pytest.approx([0.20, 0.13], abs=0.04)


@pytest.mark.slow
def test_calibrate_cli_defaults_regenerate_the_default_seat(tmp_path):
    """`calibrate paper_table1.csv --json R.json` is the command that made the default seat;
    it reports in-sample and leave-one-out errors inside issue 9's targets.
    """
    out, js = tmp_path / "seat.yaml", tmp_path / "R.json"
    cmd = [
        sys.executable,
        "-m",
        "seat_sim.cli_calibrate",
        str(CONFIG / "paper_table1.csv"),
        "--json",
        str(js),
        "-o",
        str(out),
        "--report",
        str(tmp_path / "r.md"),
        "--plot",
        str(tmp_path / "r.png"),
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert params_from_mapping(load_params_yaml(out)) == SeatParams()
    doc = json.loads(js.read_text())
    assert params_from_mapping(doc["params"]) == SeatParams()
    assert doc["in_sample"]["mean_pct"] <= 3.0 and doc["in_sample"]["max_pct"] <= 7.0
    assert doc["leave_one_out"]["mean_pct"] <= 5.6 and doc["leave_one_out"]["max_pct"] <= 12.0
    assert len(doc["leave_one_out"]["errors_pct"]) == 10
    assert doc["on_bound"] == [] and doc["status"] == "OK"
    assert "| 10 | 0.270 |" in (tmp_path / "r.md").read_text()
    assert (tmp_path / "r.png").stat().st_size > 10000


def test_parameters_ending_on_a_bound_are_reported(tmp_path, table1):
    res = calibration.fit_table(
        table1,
        SeatParams(),
        ["K1", "C1", "K2"],
        {"K2": (5e3, 30e3)},
        starts=3,
        cushion_damping_ratio=0.1,
    )
    k2 = [b for b in res.on_bound if b["name"] == "K2"]
    assert k2 and k2[0]["bound"] == 30e3 and res.params.K2 == 30e3


@pytest.mark.ros
@pytest.mark.parametrize(
    "argv,needle",
    [
        (["/no/such.csv", "-o", "{out}"], "cannot read table"),
        (["{csv}", "-o", "{out}", "--free", "K1,nonsense"], "cannot fit 'nonsense'"),
        (["{csv}", "-o", "{out}", "-p", "K1=-4"], "K1"),
        (["{csv}", "-o", "{out}", "--bound", "K1=9"], "--bound"),
    ],
)
def test_calibrate_cli_errors_are_one_line(tmp_path, argv, needle):
    out = tmp_path / "seat.yaml"
    argv = [a.format(out=out, csv=CONFIG / "paper_table1.csv") for a in argv]
    done = subprocess.run(
        [sys.executable, "-m", "seat_sim.cli_calibrate", *argv],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode != 0
    assert len(done.stderr.strip().splitlines()) == 1 and needle in done.stderr
    assert not out.exists()


@pytest.mark.ros
def test_calibrate_writes_only_the_json_when_only_the_json_is_asked(tmp_path):
    """-o is optional: `calibrate TABLE --json R.json` is the documented command."""
    js = tmp_path / "R.json"
    argv = [str(CONFIG / "paper_table1.csv"), "--json", str(js), "--free", "K1", "--starts", "1"]
    done = subprocess.run(
        [sys.executable, "-m", "seat_sim.cli_calibrate", *argv, "--leave-one-out", "off"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(js.read_text())["free"] == ["K1"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["R.json"]


def test_fit_recovers_a_known_seat_from_its_table():
    truth = SeatParams(
        K1=60e3, C1=9e3, K2=22e3, C2=900.0, frame_mass=25.0, load_mass=80.0, friction="none"
    )
    f = np.linspace(0.8, 12, 25)
    table = calibration.MeasuredTable(f, np.abs(model.frequency_response(truth, f)))
    start = truth.replace(K1=30e3, C1=3e3, K2=40e3, C2=300.0)
    res = calibration.fit_table(table, start, ["K1", "C1", "K2", "C2"], starts=8)
    for name in ("K1", "C1", "K2", "C2"):
        assert getattr(res.params, name) == pytest.approx(getattr(truth, name), rel=0.01)
    assert res.max_error_pct < 0.1


@pytest.mark.slow  # a whole fit: kept out of `make test-fast`
def test_fit_recovers_a_friction_seat_from_simulated_dwells():
    """A friction seat's Table-1-style table from time-domain dwells: the fit (harmonic
    balance) recovers K1, C1 and mu, and leave-one-out predicts every point.
    """
    truth = SeatParams(K1=40e3, C1=3e3, mu=0.15)
    f = np.arange(1.0, 11.0)
    table = calibration.MeasuredTable(f, rig.sine_dwell_transmissibility(truth, f, 0.005))
    start = truth.replace(K1=25e3, C1=5e3, mu=0.05)
    res = calibration.fit_table(table, start, ["K1", "C1", "mu"], starts=4)
    for name in ("K1", "C1", "mu"):
        assert getattr(res.params, name) == pytest.approx(getattr(truth, name), rel=0.05)
    predicted, _ = calibration.leave_one_out(res, starts=1)
    assert np.max(calibration.errors_pct(predicted, table.transmissibility)) < 2.0


def test_fit_from_records_recovers_stiffness():
    truth = SeatParams(K1=50e3, friction="none")
    fs = 200.0
    exc = excitations.BandLimitedRandom(fs, 0.5, 20.0, 1.0, seed=3)
    floor, _ = exc.generate(int(600 * fs))
    seat = model.simulate(truth, floor, fs).cushion_acceleration
    table = calibration.table_from_records(floor, seat, fs)
    res = calibration.fit_table(table, truth.replace(K1=25e3), ["K1"], starts=4)
    assert pytest.approx(50e3, rel=0.03) == res.params.K1


def test_coulomb_table_uses_simulated_dwells(table1):
    seat = SeatParams(friction="coulomb")
    tr = calibration.model_transmissibility(seat, table1)
    lin = np.abs(model.frequency_response(seat.replace(friction="none"), table1.frequency_hz))
    assert np.all(np.isfinite(tr)) and not np.allclose(tr, lin, rtol=0.01)


def doc_rows(first_header: str) -> list[dict]:
    """The rows of the docs/calibration.md table whose header starts with `first_header`."""
    lines = (REPO / "docs/calibration.md").read_text().splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith(first_header))
    head = [c.strip() for c in lines[k].strip("|").split("|")]
    out = []
    for ln in lines[k + 2 :]:
        if not ln.startswith("|"):
            break
        out.append(dict(zip(head, (c.strip() for c in ln.strip("|").split("|")))))
    return out


def test_table1_numbers_in_the_docs_are_recomputed(table1):
    rows = doc_rows("| f [Hz] | experimental |")[:10]
    ours = calibration.model_transmissibility(SeatParams(), table1)
    none = calibration.model_transmissibility(SeatParams(friction="none"), table1)
    for row, v, n, e in zip(rows, ours, none, table1.transmissibility):
        assert row["ours, friction (default)"] == f"{v:.3f} ({100 * abs(v / e - 1):.1f} %)"
        assert row["ours, none"].startswith(f"{n:.3f} ")


@pytest.mark.slow  # three simulated rig sweeps
def test_table2_numbers_in_the_docs_are_recomputed():
    """config/table2_conditions.yaml on the default seat gives the documented fit and rig
    values; one seat: C1 and heights ordered, cushion shared by all nine.
    """
    conditions = yaml.safe_load((CONFIG / "table2_conditions.yaml").read_text())
    rows = doc_rows("| damping | height |")
    assert len(rows) == 9 and len(conditions) == 9
    shared = {k: v for k, v in next(iter(conditions.values())).items() if k in ("K2", "C2")}
    by_level, by_height = {}, {}
    for i, row in enumerate(rows):
        cond = conditions[f"{row['damping']}_damping_{row['height']}_height"]
        assert {k: cond[k] for k in shared} == shared
        by_level.setdefault(row["damping"], set()).add(cond["C1"])
        by_height.setdefault(row["height"], set()).add(cond["suspension_height"])
        seat = SeatParams().replace(**cond)
        f, tr = table2.peak(seat)
        assert row["TR fit"] == f"{tr:.3f}" and row["f fit"] == f"{f:.3f}"
        assert row["C1 [N s/mm]"] == f"{cond['C1'] / 1e3:.2f}"
        if i in (0, 4, 8):  # the simulated rig (time domain) on the diagonal
            _, f_r, tr_r = rig.sweep_transmissibility(seat, fs=200.0, duration_s=120.0)
            assert row["TR rig"] == f"{tr_r:.3f}" and row["f rig"] == f"{f_r:.3f}"
            assert tr_r == pytest.approx(tr, rel=0.03)
    c1 = [by_level[k].pop() for k in table2.LEVELS]
    h = [by_height[k].pop() for k in table2.HEIGHTS]
    assert c1 == sorted(c1) and h == sorted(h)
    assert all(not v for v in (*by_level.values(), *by_height.values()))  # one value each
    tr_err = np.mean([abs(float(r["TR fit"]) / float(r["TR exp"]) - 1) for r in rows])
    f_err = np.mean([abs(float(r["f fit"]) / float(r["f exp [Hz]"]) - 1) for r in rows])
    assert tr_err < 0.079 and f_err < 0.074  # the paper's own Table 2 errors


@pytest.mark.slow  # a whole fit: kept out of `make test-fast`
def test_table2_fit_is_one_seat_and_refuses_nothing_silently():
    rows = TABLES["table2_seat_conditions"]["rows"]
    res = table2.fit_table2(SeatParams(), rows, starts=1, rig_duration_s=None)
    assert len(res.rows) == 9 and set(res.shared) == {"K2", "C2"}
    assert table2.ZETA_RANGE[0] <= res.cushion_damping_ratio <= table2.ZETA_RANGE[1]
    c1 = [res.damper_C1[k] for k in table2.LEVELS]
    assert c1 == sorted(c1) and table2.C1_RANGE[0] <= c1[0] and c1[-1] <= table2.C1_RANGE[1]


def test_damping_valley_in_peak_transmissibility():
    """Section 4.1: past an optimum, more damper raises the peak TR (rig sweep, Table 2's
    seat-test cushion).
    """
    conditions = yaml.safe_load((CONFIG / "table2_conditions.yaml").read_text())
    cond = dict(conditions["min_damping_intermediate_height"])
    cond.pop("C1")
    seat = SeatParams().replace(**cond)
    peaks = [table2.peak(seat.replace(C1=c))[1] for c in np.linspace(1e3, 15e3, 15)]
    i = int(np.argmin(peaks))
    assert 0 < i < len(peaks) - 1  # a valley, not a monotone trend


def test_rig_sweep_reads_the_exact_peak_of_a_linear_seat():
    seat = SeatParams(friction="equivalent")
    _, f_r, tr_r = rig.sweep_transmissibility(seat, duration_s=60.0)
    f_x, tr_x = rig.exact_peak(seat)
    assert f_r == pytest.approx(f_x, rel=0.01) and tr_r == pytest.approx(tr_x, rel=0.01)


def test_bad_table_is_refused(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("freq,value\n1,2\n")
    with pytest.raises(ValueError, match="frequency_hz,tr"):
        calibration.read_table_csv(p)
    p.write_text("frequency_hz,tr\n1,-2\n")
    with pytest.raises(ValueError, match="positive"):
        calibration.read_table_csv(p)


def test_bundled_paper_tables_match_the_shared_copy():
    shared = REPO.parent / "shared/paper/tables.json"
    if not shared.exists():
        pytest.skip("no ../shared beside this clone")
    assert json.loads(shared.read_text()) == TABLES
