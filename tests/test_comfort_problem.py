"""The comfort problem's quantities, each against an independent computation: SEAT and
travel from a separate time-domain run read by seat_analysis, the linearised fast path
against the time domain, the damping test against neighbouring dwells, the closed-form
sag and damping ratios, and the settings' refusals.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import trapezoid

from seat_analysis.comfort import metrics_of_record
from seat_optimizer.problems import PROBLEMS, build_problem
from seat_optimizer.problems.comfort_model import OUTPUT_KEYS
from seat_optimizer.problems.floor_input import em_input
from seat_optimizer.settings import check_settings
from seat_sim import linearisation, model
from seat_sim.excitations.sine import SineDwell
from seat_sim.params import SeatParams

pytestmark = pytest.mark.unit

SHORT = {"input": "EM3", "input_duration_s": 120.0}
DEFAULT_X = np.array([21.66, 3.598, 56.47, 0.3361])
SOFT_X = np.array([20.0, 1.0, 40.0, 1.0])  # little damping: reaches the end stops


@pytest.fixture(scope="module")
def problem():
    return build_problem(check_settings(SHORT))


def test_comfort_is_the_default_problem_and_lists_its_outputs(problem):
    assert check_settings({})["problem"] == "comfort"
    assert "comfort" in PROBLEMS and "paper" in PROBLEMS
    assert problem.output_names == OUTPUT_KEYS
    assert [q.name for q in problem.objectives] == ["seat", "travel_mm"]
    assert all(c.source for c in problem.constraints)
    assert problem.parallel and problem.scenarios_per_design == 3


def test_seat_and_travel_match_a_separate_time_domain_run(problem):
    """SEAT = a_w(seat) / a_w(floor) by seat_analysis on a run of our own (ISO 10326-1)."""
    m = problem.model
    fl = m.floor
    for mass in m.occupant_masses_kg:
        p = SeatParams().replace(load_mass=mass)
        r = model.simulate(p, fl.record, fl.fs, "coulomb")
        k = int(m.settle_s * fl.fs)
        aw_seat = metrics_of_record(r.cushion_acceleration[k:], fl.fs)["aw"]
        aw_floor = metrics_of_record(fl.record[k:], fl.fs)["aw"]
        got = m.input_time_domain(DEFAULT_X, mass)
        # the record-level weighting (from rest) and the settled-part weighting differ by
        # the filter's start-up only
        assert got["seat"] == pytest.approx(aw_seat / aw_floor, rel=0.01)
        travel = r.suspension_deflection[k:]
        assert got["travel_peak_mm"] == pytest.approx(1e3 * np.max(np.abs(travel)), rel=1e-9)
        assert got["travel_mm"] == pytest.approx(1e3 * np.std(travel), rel=1e-9)


def test_worst_case_over_the_occupants(problem):
    per = problem.model.per_occupant(DEFAULT_X)
    out = problem.model.outputs(DEFAULT_X)
    for key in ("seat", "travel_mm", "travel_peak_mm"):
        assert out[key] == max(d[key] for d in per)
    assert len(per) == 2 and per[0]["load_mass_kg"] == 52.0 and per[1]["load_mass_kg"] == 103.0


def test_the_linearised_path_agrees_with_the_time_domain_within_the_stroke(problem):
    """Gaussian equivalent linearisation vs the friction model simulated (docs/model.md
    4.4): a few percent while the travel stays off the end stops.
    """
    lin = problem.model.outputs(DEFAULT_X, "linearised")
    td = problem.model.outputs(DEFAULT_X, "time_domain")
    assert td["travel_peak_mm"] < 50.0
    assert lin["seat"] == pytest.approx(td["seat"], rel=0.05)
    assert lin["travel_mm"] == pytest.approx(td["travel_mm"], rel=0.05)
    assert lin["tr"] == pytest.approx(td["tr"], rel=0.02)


def test_end_stop_contact_breaks_the_travel_limit_and_raises_seat(problem):
    """A lightly damped seat reaches the buffers: the time domain sees the impacts the
    linearisation cannot (it has no end stops), and the stroke limit is broken.
    """
    td = problem.model.outputs(SOFT_X, "time_domain")
    lin = problem.model.outputs(SOFT_X, "linearised")
    assert td["travel_peak_mm"] > 50.0
    assert td["seat"] > 1.05 * lin["seat"]
    y = problem.evaluate(SOFT_X)
    names = problem.output_names
    g = dict(zip([c.quantity.name for c in problem.constraints], problem.violations(y)[0]))
    assert g["travel_peak_mm"] > 0 and y[names.index("travel_peak_mm")] == td["travel_peak_mm"]


def test_damping_test_tr_is_the_peak_of_time_domain_dwells(problem):
    """ISO 7096 damping test: 75 kg, 20 mm sine at resonance. The TR the problem reports
    is not exceeded by dwells at neighbouring frequencies, and matches harmonic balance.
    """
    m = problem.model
    f_res, tr = m.damping_test_time_domain(DEFAULT_X)
    f_hb, tr_hb = m.damping_test_linearised(DEFAULT_X)
    assert f_res == f_hb and tr == pytest.approx(tr_hb, rel=0.02)
    p = m.seat(DEFAULT_X, 75.0)
    fs = 200.0
    for f in (0.8 * f_res, 1.25 * f_res):
        dwell = SineDwell(fs, f, 0.02, 40 / f, 3 / f)
        u, _ = dwell.generate(int(40 / f * fs))
        r = model.simulate(p, u, fs, "coulomb")
        h = len(u) // 2
        tr_f = math.sqrt(np.mean(r.cushion_acceleration[h:] ** 2) / np.mean(u[h:] ** 2))
        assert tr_f < tr
    assert tr < 1.5  # the default seat passes the damping test


def test_sag_and_damping_ratios_in_closed_form(problem):
    m = problem.model
    out = m.static_checks(DEFAULT_X)
    g = SeatParams().gravity
    assert out["sag_mm"] == pytest.approx(1e3 * 103.0 * g / 56470.0)
    ratios = [
        linearisation.subsystem_damping_ratios(SeatParams().replace(load_mass=mass))
        for mass in (52.0, 103.0)
    ]
    cushion = [336.1 / (2 * math.sqrt(56470.0 * mass)) for mass in (52.0, 103.0)]
    assert out["zeta_cushion_min"] == pytest.approx(min(cushion), rel=1e-3)
    assert out["zeta_cushion_max"] == pytest.approx(max(cushion), rel=1e-3)
    assert out["zeta_suspension_min"] == min(r["suspension"] for r in ratios)
    # the levelled air spring stiffens with the load: the heavy occupant has the lower ratio
    assert out["zeta_suspension_max"] == ratios[0]["suspension"]


def test_closed_forms_of_many_designs_are_the_single_design_values(problem):
    assert problem.closed_form == (
        "sag_mm",
        "zeta_suspension_min",
        "zeta_suspension_max",
        "zeta_cushion_min",
        "zeta_cushion_max",
    )
    X = problem.space.from_unit(np.random.default_rng(5).random((40, 4)))
    X = np.vstack([X, DEFAULT_X, SOFT_X])
    got = problem.evaluate_closed_form(X)
    want = [[problem.model.static_checks(x)[k] for k in problem.closed_form] for x in X]
    np.testing.assert_allclose(got, want, rtol=1e-13)
    # the same columns as the true model's outputs
    cols = [problem.output_names.index(k) for k in problem.closed_form]
    np.testing.assert_allclose(got[-2], problem.evaluate(DEFAULT_X)[cols], rtol=1e-13)


def test_constraints_report_limit_value_and_activity(problem):
    y = problem.evaluate(DEFAULT_X)
    sim = dict(zip(problem.output_names, y))
    rows = [c.report(sim[c.quantity.name]) for c in problem.constraints]
    assert [r["name"] for r in rows] == [
        "tr",
        "travel_peak_mm",
        "sag_mm",
        "zeta_suspension_min",
        "zeta_suspension_max",
        "zeta_cushion_min",
        "zeta_cushion_max",
    ]
    assert all(r["met"] for r in rows)  # the default seat meets every limit
    limits = {r["name"]: r["limit"] for r in rows}
    assert limits["travel_peak_mm"] == 50.0 and limits["tr"] == 1.5


def test_em_input_psd_is_the_records_spectrum():
    """The PSD the linearisation sees is the spectrum of the record the time domain runs:
    band powers of a Welch estimate of the record within 10 %.
    """
    from seat_sim.linearisation import floor_psd_of_record

    fl = em_input("EM3", 200.0, 600.0, 3)
    f = np.linspace(0.5, 12.0, 800)
    est, exact = floor_psd_of_record(fl.record, fl.fs, f, 20.0), fl.psd(f)
    for lo, hi in ((1.0, 2.0), (2.0, 4.0), (4.0, 8.0)):
        band = (f >= lo) & (f <= hi)
        assert trapezoid(est[band], f[band]) == pytest.approx(
            trapezoid(exact[band], f[band]), rel=0.1
        )
    assert fl.rms_mps2 == pytest.approx(fl.source["spectrum_band_rms_mps2"], rel=0.1)


@pytest.mark.parametrize(
    "values, reason",
    [
        ({"input": "EM12"}, "neither an ISO 7096 class"),
        ({"input": ""}, "ISO 7096 class EM1..EM9 or a bag"),
        ({"damping_ratio_min": 0.5, "damping_ratio_max": 0.4}, "must be below"),
        ({"occupant_masses_kg": "52,x"}, "comma-separated numbers"),
        ({"occupant_masses_kg": ""}, "at least one mass"),
        ({"friction": "none"}, "always the friction model"),
        ({"reference_front": True}, "comfort_evaluation linearised"),
    ],
)
def test_bad_settings_are_refused_with_a_reason(values, reason):
    with pytest.raises(ValueError, match=reason):
        build_problem(check_settings({**SHORT, **values}))


def test_the_problem_pickles_without_its_record(problem):
    import pickle

    blob = pickle.dumps(problem)
    assert len(blob) < 20000  # rebuilt from its settings in a worker
    again = pickle.loads(blob)
    assert np.array_equal(again.model.floor.record, problem.model.floor.record)
    assert again.evaluate(DEFAULT_X) == pytest.approx(problem.evaluate(DEFAULT_X))


@pytest.mark.parametrize(
    "argv, reason",
    [
        (["--input", "EM0"], "neither an ISO 7096 class"),
        (["--input", "EM3", "-p", "input=EM4"], "input is given both as --input and as -p"),
        (["--problem", "nope"], "invalid choice"),
    ],
)
def test_optimize_refuses_a_bad_input_in_one_line(argv, reason, tmp_path, capsys):
    from seat_optimizer import cli_optimize

    out = tmp_path / "o.json"
    try:
        rc = cli_optimize.main([*argv, "--json", str(out)])
    except SystemExit as exc:  # argparse's usage errors
        rc = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert rc in (1, 2) and reason in err[-1] and err[-1].startswith("optimize: error:")
    assert not out.exists()


def test_the_trend_is_the_linearised_path_of_those_outputs(problem):
    assert problem.trend == ("seat", "travel_mm", "tr", "travel_peak_mm", "f_hz")
    linear = build_problem(check_settings({**SHORT, "comfort_evaluation": "linearised"}))
    assert linear.trend == ()  # the linearised true model is its own trend
    X = np.vstack([DEFAULT_X, SOFT_X])
    cols = [linear.output_names.index(k) for k in problem.trend]
    want = np.array([linear.evaluate(x)[cols] for x in X])
    stroke_mm = 1e3 * problem.model.base.stroke
    assert want[1, 3] > stroke_mm > want[0, 3]  # the soft seat's linearised peak: beyond it
    want[:, 3] = np.minimum(want[:, 3], stroke_mm)  # the end stops stop the travel there
    np.testing.assert_allclose(problem.evaluate_trend(X), want, rtol=1e-12)
    assert PROBLEMS["paper"].from_settings(check_settings({"problem": "paper"})).trend == ()
