"""Calibration against the paper's tables, and recovery of known seats."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from seat_sim import calibration, excitations, model, rig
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
    seat = SeatParams()
    assert table1.excitation == {"kind": "sine", "amplitude_m": 0.005}
    mean, worst = errors(calibration.model_transmissibility(seat, table1), table1)
    assert mean <= 5.6 and worst <= 8.8
    mean_none, worst_none = errors(
        calibration.model_transmissibility(seat.replace(friction="none"), table1), table1
    )
    assert mean_none > mean and worst_none > worst
    # plausible values inside Eq. 16's ranges
    for name, (lo, hi) in calibration.DEFAULT_BOUNDS.items():
        if name in ("K1", "C1", "K2", "C2"):
            assert lo <= getattr(seat, name) <= hi


@pytest.mark.ros
def test_calibrate_cli_regenerates_the_default_seat(tmp_path):
    out = tmp_path / "seat.yaml"
    cmd = [
        sys.executable,
        "-m",
        "seat_sim.cli_calibrate",
        str(CONFIG / "paper_table1.csv"),
        "--params-file",
        str(CONFIG / "seat_geometry.yaml"),
        "--free",
        "K1,C1,K2,C2,frame_mass,load_mass",
        "-o",
        str(out),
        "--report",
        str(tmp_path / "r.md"),
        "--plot",
        str(tmp_path / "r.png"),
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert params_from_mapping(load_params_yaml(out)) == SeatParams()
    assert "| 10 | 0.270 |" in (tmp_path / "r.md").read_text()
    assert (tmp_path / "r.png").stat().st_size > 10000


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


def test_fit_recovers_a_known_seat_from_its_table():
    truth = SeatParams(K1=60e3, C1=9e3, K2=22e3, C2=900.0, frame_mass=25.0, load_mass=80.0)
    f = np.linspace(0.8, 12, 25)
    table = calibration.MeasuredTable(f, np.abs(model.frequency_response(truth, f)))
    start = truth.replace(K1=30e3, C1=3e3, K2=40e3, C2=300.0)
    res = calibration.fit_table(table, start, ["K1", "C1", "K2", "C2"], starts=8)
    for name in ("K1", "C1", "K2", "C2"):
        assert getattr(res.params, name) == pytest.approx(getattr(truth, name), rel=0.01)
    assert res.max_error_pct < 0.1


def test_fit_from_records_recovers_stiffness():
    truth = SeatParams(K1=50e3)
    fs = 200.0
    exc = excitations.BandLimitedRandom(fs, 0.5, 20.0, 1.0, seed=3)
    floor, _ = exc.generate(int(600 * fs))
    seat = model.simulate(truth, floor, fs).cushion_acceleration
    table = calibration.table_from_records(floor, seat, fs)
    res = calibration.fit_table(table, truth.replace(K1=25e3), ["K1"], starts=4)
    assert res.params.K1 == pytest.approx(50e3, rel=0.03)


def test_coulomb_table_uses_simulated_dwells(table1):
    seat = SeatParams(friction="coulomb")
    tr = calibration.model_transmissibility(seat, table1)
    lin = np.abs(model.frequency_response(seat.replace(friction="none"), table1.frequency_hz))
    assert np.all(np.isfinite(tr)) and not np.allclose(tr, lin, rtol=0.01)


@pytest.mark.slow  # nine simulated rig sweeps
def test_table2_conditions_beat_the_paper_and_rig_matches_exact():
    res = calibration.fit_table2(
        SeatParams(), TABLES["table2_seat_conditions"]["rows"], rig_duration_s=60.0
    )
    tr_err, f_err = res.mean_errors_pct("rig")
    assert tr_err < 7.9 and f_err < 7.4
    c1 = [res.damper_C1[k] for k in calibration.LEVELS]
    h = [res.suspension_height[k] for k in calibration.HEIGHTS]
    assert c1 == sorted(c1) and h == sorted(h)
    for r in res.rows:
        assert r["tr_rig"] == pytest.approx(r["tr_exact"], rel=0.01)
        assert r["f_rig_hz"] == pytest.approx(r["f_exact_hz"], rel=0.01)
    # raising C1 moves the resonance from the suspension mode towards the cushion mode
    f_min = np.mean([r["f_rig_hz"] for r in res.rows if r["damping_level"] == "min"])
    f_max = np.mean([r["f_rig_hz"] for r in res.rows if r["damping_level"] == "max"])
    assert 1.7 < f_min < 2.4 and 3.2 < f_max < 3.9


def test_damping_valley_in_peak_transmissibility():
    seat = SeatParams(C2=1100.0)
    peaks = [model.resonance(seat.replace(C1=c))[1] for c in np.linspace(1e3, 15e3, 15)]
    i = int(np.argmin(peaks))
    assert 0 < i < len(peaks) - 1  # a valley, not a monotone trend


def test_rig_sweep_reads_the_exact_peak():
    seat = SeatParams()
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
