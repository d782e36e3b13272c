"""Seat model core: exact frequency response vs time-domain simulation, mode consistency."""

import numpy as np
import pytest

from seat_sim import model, scissor
from seat_sim.params import SeatParams

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def seat():
    return SeatParams()


@pytest.mark.parametrize("mode", ["none", "equivalent"])
@pytest.mark.parametrize(
    "freq,fs",
    [(1.0, 500.0), (2.0, 500.0), (3.5, 500.0), (6.0, 500.0), (10.0, 500.0), (20.0, 1000.0)],
)
def test_sine_dwell_rms_ratio_matches_frequency_response(seat, mode, freq, fs):
    # the first-order hold of a sampled sine loses about (2 pi f / fs)^2 / 12 of amplitude
    settle, measure = 20.0, 10.0
    t = np.arange(int((settle + measure) * fs)) / fs
    floor = -((2 * np.pi * freq) ** 2) * 0.005 * np.sin(2 * np.pi * freq * t)
    out = model.simulate(seat, floor, fs, mode)
    sl = slice(int(settle * fs), None)
    ratio = np.sqrt(np.mean(out.cushion_acceleration[sl] ** 2) / np.mean(floor[sl] ** 2))
    exact = abs(complex(model.frequency_response(seat, freq, mode)))
    assert ratio == pytest.approx(exact, rel=0.005)


def test_chunked_simulation_equals_whole_record(seat):
    u = np.random.default_rng(1).standard_normal(5000)
    whole = model.simulate(seat, u, 500.0)
    sim = model.make_simulator(seat, 500.0)
    parts = [sim.step(u[a:b]) for a, b in [(0, 1), (1, 1234), (1234, 1234), (1234, 5000)]]
    joined = model.SimulationResult.concatenate(parts)
    np.testing.assert_allclose(
        joined.cushion_acceleration, whole.cushion_acceleration, rtol=0, atol=1e-12
    )


def test_coulomb_without_friction_reproduces_linear_model(seat):
    fs = 1000.0
    u = np.random.default_rng(2).standard_normal(20000)
    lin = model.simulate(seat, u, fs, "none")
    nl = model.simulate(seat.replace(mu=0.0, buffer_stiffness=0.0), u, fs, "coulomb")
    scale = np.max(np.abs(lin.cushion_acceleration))
    assert np.max(np.abs(nl.cushion_acceleration - lin.cushion_acceleration)) < 1e-6 * scale


def test_coulomb_friction_is_amplitude_dependent(seat):
    """Coulomb friction matters more at small amplitude (c_eq = 4 F_c / (pi w X))."""
    fs, f = 500.0, 6.0
    t = np.arange(int(20 * fs)) / fs
    ratios = []
    for amp in (0.0005, 0.02):
        u = -((2 * np.pi * f) ** 2) * amp * np.sin(2 * np.pi * f * t)
        out = model.simulate(seat, u, fs, "coulomb")
        sl = slice(int(10 * fs), None)
        ratios.append(np.std(out.cushion_acceleration[sl]) / np.std(u[sl]))
    linear = abs(complex(model.frequency_response(seat, f, "none")))
    assert ratios[0] > ratios[1] * 1.05  # small amplitude: more stick, more transmission
    assert ratios[1] > 0.5 * linear


def test_end_stops_limit_travel(seat):
    fs, f = 500.0, 1.5
    t = np.arange(int(20 * fs)) / fs
    u = -((2 * np.pi * f) ** 2) * 0.15 * np.sin(2 * np.pi * f * t)
    free = model.simulate(seat.replace(buffer_stiffness=0.0), u, fs, "coulomb")
    stopped = model.simulate(seat.replace(buffer_stiffness=5e5), u, fs, "coulomb")
    assert np.max(np.abs(free.suspension_deflection)) > seat.stroke * 1.2
    assert np.max(np.abs(stopped.suspension_deflection)) < np.max(
        np.abs(free.suspension_deflection)
    )
    assert np.all(np.isfinite(stopped.cushion_acceleration))


def test_equivalent_friction_adds_damping(seat):
    ks, c_none = model.suspension_coefficients(seat, "none")
    _, c_eq = model.suspension_coefficients(seat, "equivalent")
    phi = scissor.slider_friction_factor(seat.mu, seat.alpha)
    assert c_eq == pytest.approx(c_none * (1 + phi))
    assert ks == pytest.approx(seat.K1 * (seat.l2 / (seat.l1 + seat.l2)) ** 2)


def test_static_limits_of_frequency_response(seat):
    h = model.frequency_response(seat, np.array([1e-4, 500.0]), "none")
    assert abs(h[0]) == pytest.approx(1.0, abs=1e-6)
    assert abs(h[1]) < 0.01


def test_slider_friction_follows_the_normal_force_with_gravity_and_dynamic_load(seat):
    """F_f at the seat top never exceeds phi share |W - k_s z1 - c_d z1'| and reaches it
    while the slider slides (Eq. M10); with no gravity there is no friction to speak of."""
    fs, f = 1000.0, 2.0
    t = np.arange(int(6 * fs)) / fs
    u = -((2 * np.pi * f) ** 2) * 0.02 * np.sin(2 * np.pi * f * t)
    out = model.simulate(seat, u, fs)
    ks, cd = model.suspension_coefficients(seat)
    z1, v1 = -out.suspension_deflection, -out.suspension_velocity
    friction = -out.suspension_force - ks * z1 - cd * v1
    bound = model.coulomb_friction_factor(seat) * np.abs(
        model.supported_weight(seat) - ks * z1 - cd * v1
    )
    assert np.all(np.abs(friction) <= bound * (1 + 1e-9))
    # a few presliding travels after each reversal the bristle is saturated: sliding
    assert np.mean(np.abs(friction) > 0.98 * bound) > 0.4
    assert np.ptp(bound) > 0.5 * model.friction_force(seat)  # the dynamic load modulates it
    weightless = model.simulate(seat.replace(gravity=0.0), u, fs)
    z1w, v1w = -weightless.suspension_deflection, -weightless.suspension_velocity
    fw = -weightless.suspension_force - ks * z1w - cd * v1w
    assert np.max(np.abs(fw)) < 0.5 * np.max(np.abs(friction))


def test_damper_velocity_ratio_matches_finite_difference():
    l1, l2, theta = 0.2, 0.25, 1.3
    L = l1 + l2

    def damper_length(alpha):
        # damper from a base point to O; O at l2 along the bar from the fixed lower pivot
        o = np.array([l2 * np.cos(alpha), l2 * np.sin(alpha)])
        base = o - 0.3 * np.array([np.cos(theta), np.sin(theta)])  # at alpha0
        return base

    alpha0 = 0.4
    base = damper_length(alpha0)
    d = 1e-6

    def length(alpha):
        o = np.array([l2 * np.cos(alpha), l2 * np.sin(alpha)])
        return np.linalg.norm(o - base)

    dl = (length(alpha0 + d) - length(alpha0 - d)) / (2 * d)
    dy = L * np.cos(alpha0)
    assert scissor.damper_velocity_ratio(l1, l2, alpha0, theta) == pytest.approx(dl / dy, rel=1e-6)


def test_invalid_parameters_are_refused():
    with pytest.raises(ValueError, match="K1"):
        SeatParams(K1=-5.0)
    with pytest.raises(ValueError, match="friction"):
        SeatParams(friction="viscous")
    with pytest.raises(ValueError, match="suspension_height"):
        SeatParams(suspension_height=1.0, l1=0.2, l2=0.2)
