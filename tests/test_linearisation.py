"""The friction model's frequency-domain path against the time-domain friction model."""

import math

import numpy as np
import pytest

from seat_analysis import weighting
from seat_sim import excitations, linearisation, model, rig
from seat_sim.params import SeatParams

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def seat():
    return SeatParams()


def test_dahl_first_harmonic_closed_form_matches_quadrature():
    xi = np.array([1e-3, 0.1, 1.0, 3.0, 30.0, 3000.0])
    a, b = linearisation.dahl_first_harmonic(xi)
    # the steady Dahl loop for x = X sin(th), integrated numerically (F in units of F_c)
    th = (np.arange(20000) + 0.5) / 20000 * np.pi - np.pi / 2
    zs = np.tanh(xi)[:, None]
    z_up = 1 - (1 + zs) * np.exp(-(np.sin(th) + 1) * xi[:, None])
    dth = np.pi / len(th)
    np.testing.assert_allclose(a, 2 / np.pi * np.sum(z_up * np.sin(th), 1) * dth, atol=1e-7)
    np.testing.assert_allclose(b, 2 / np.pi * np.sum(z_up * np.cos(th), 1) * dth, atol=1e-7)
    assert a[0] / xi[0] == pytest.approx(1.0, rel=1e-3)  # stick: a spring F_c / z_max
    # the solvers' table (and asymptotes) against the closed form
    wide = np.geomspace(1e-7, 1e7, 5001)
    for exact, tab in zip(
        linearisation.dahl_first_harmonic(wide), linearisation._dahl_tabulated(wide)
    ):
        np.testing.assert_allclose(tab, exact, rtol=1e-3, atol=1e-12)
    assert b[-1] == pytest.approx(4 / np.pi, rel=1e-3)  # slip: c_eq = 4 F_c / (pi w X)


def test_large_amplitudes_give_the_coulomb_describing_function(seat):
    f = np.array([3.0, 6.0])
    r = linearisation.sine_response(seat, f, 0.05)
    x = r.travel_amplitude_m
    expected = 4 * model.friction_force(seat) / (np.pi * 2 * np.pi * f * x)
    np.testing.assert_allclose(r.friction_damping, expected, rtol=0.03)


@pytest.mark.parametrize("amplitude_mm", [1.0, 5.0, 20.0])
def test_sine_response_matches_time_domain_dwells(seat, amplitude_mm):
    """Harmonic balance vs settled dwells of the time-domain model (r.m.s. ratio)."""
    f = np.array([1.0, 2.0, 3.0, 5.0, 8.0])
    if amplitude_mm > 10:
        f = f[:3]  # stay inside the stroke
    fast = linearisation.sine_response(seat, f, amplitude_mm * 1e-3).transmissibility
    slow = rig.sine_dwell_transmissibility(seat, f, amplitude_mm * 1e-3)
    np.testing.assert_allclose(fast, slow, rtol=0.02)


def test_sweep_matches_the_time_domain_rig_sweep(seat):
    """The Table 2 protocol: harmonic balance at the sweep's amplitude a_peak / omega^2 vs
    the simulated rig sweep read as a rig reads it (the peak is flat: compare the curve)."""
    f_fast, tr_fast = linearisation.sine_peak(seat, rms_mps2=2.0, f_low=0.5, f_high=20.0)
    curve, f_rig, tr_rig = rig.sweep_transmissibility(seat, fs=200.0, duration_s=120.0)
    f = np.geomspace(0.8, 12.0, 40)
    fast = linearisation.sine_response(seat, f, math.sqrt(2) * 2.0 / (2 * np.pi * f) ** 2)
    np.testing.assert_allclose(
        fast.transmissibility, np.interp(f, curve.frequency_hz, curve.magnitude), rtol=0.03
    )
    assert tr_fast == pytest.approx(tr_rig, rel=0.02)
    assert f_fast == pytest.approx(f_rig, rel=0.08)


def test_friction_modes_without_friction_pass_through(seat):
    f = np.geomspace(0.5, 20, 50)
    lin = seat.replace(friction="none")
    np.testing.assert_allclose(
        linearisation.sine_response(lin, f, 0.005).transmissibility,
        np.abs(model.frequency_response(lin, f)),
        rtol=1e-12,
    )
    g = excitations.iso7096_target_psd("EM3", f)
    r = linearisation.random_response(lin, f, g)
    np.testing.assert_allclose(r.cushion, model.frequency_response(lin, f), rtol=1e-12)


@pytest.mark.parametrize("em_class,tol", [("EM3", 0.05), ("EM6", 0.05), ("EM8", 0.05)])
def test_random_response_matches_time_domain_seat_value(seat, em_class, tol):
    """SEAT and travel from the Gaussian linearisation vs a 400 s time-domain run."""
    fs, n = 500.0, int(400 * 500)
    u, _ = excitations.Iso7096Em(fs, em_class, seed=5).generate(n)
    res = model.simulate(seat, u, fs)
    sl = slice(int(20 * fs), None)
    aw_f = weighting.weight(u[sl], fs)
    aw_s = weighting.weight(res.cushion_acceleration[sl], fs)
    seat_td = math.sqrt(np.mean(aw_s**2) / np.mean(aw_f**2))
    f = np.geomspace(0.2, 80.0, 600)
    lin = linearisation.random_response(seat, f, excitations.iso7096_target_psd(em_class, f))
    w = np.abs(weighting.weighting_response("Wk", f))
    assert lin.seat_value(w) == pytest.approx(seat_td, rel=tol)
    assert lin.travel_rms_m == pytest.approx(np.std(res.suspension_deflection[sl]), rel=0.1)
    # friction matters here: the frictionless seat is clearly different
    none = linearisation.random_response(seat.replace(friction="none"), f, lin.floor_psd)
    assert abs(none.seat_value(w) / seat_td - 1) > 1.5 * tol


def test_a_recorded_floor_gives_the_same_answer_as_its_spectrum(seat):
    """'Tune the seat to this vehicle': the PSD of a recorded floor drives the same
    linearisation as the class's target spectrum."""
    fs = 200.0
    u, _ = excitations.Iso7096Em(fs, "EM3", seed=2).generate(int(600 * fs))
    f = np.geomspace(0.3, 60.0, 400)
    w = np.abs(weighting.weighting_response("Wk", f))
    recorded = linearisation.floor_psd_of_record(u, fs, f)
    target = excitations.iso7096_target_psd("EM3", f)
    a = linearisation.random_response(seat, f, recorded).seat_value(w)
    b = linearisation.random_response(seat, f, target).seat_value(w)
    assert a == pytest.approx(b, rel=0.02)


def test_random_response_statistics_are_consistent(seat):
    f = np.geomspace(0.2, 80.0, 600)
    g = excitations.iso7096_target_psd("EM3", f)
    r = linearisation.random_response(seat, f, g)
    rms = excitations.iso7096_spectrum_rms("EM3", (0.2, 80))
    assert r.floor_rms_mps2 == pytest.approx(rms, rel=1e-4)
    assert r.end_stop_contacts_per_s(seat.stroke) < r.end_stop_contacts_per_s(seat.stroke / 3)
    assert r.expected_peak_travel_m(3600.0) > 3 * r.travel_rms_m
    assert 0 < r.bristle_stiffness <= model.friction_force(seat) / seat.presliding_displacement
    with pytest.raises(ValueError, match="increasing"):
        linearisation.random_response(seat, f[::-1], g)


def test_modes_sag_and_damping_ratios(seat):
    lin = seat.replace(friction="none")
    modes = linearisation.modes(lin)
    A, _ = model.state_space(lin)
    lam = np.linalg.eigvals(A)
    assert sorted(m.frequency_hz for m in modes) == pytest.approx(
        sorted(abs(x) / (2 * np.pi) for x in lam if x.imag > 0)
    )
    assert linearisation.cushion_sag_m(seat) == pytest.approx(
        seat.load_mass * seat.gravity / seat.K2
    )
    ratios = linearisation.subsystem_damping_ratios(seat)
    assert ratios["cushion"] == pytest.approx(0.1, rel=1e-3)  # the calibrated foam
    stuck = linearisation.modes(seat, (1e6, math.inf))  # a locked slider stiffens the seat
    assert stuck[0].frequency_hz > modes[0].frequency_hz
