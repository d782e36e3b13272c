"""Frequency-domain path of the friction model: one fast evaluation per design (no ROS).

More: docs/modules.md (`seat_sim.linearisation`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize
import scipy.special
from scipy.integrate import trapezoid

from . import model
from .params import SeatParams

_SQRT_2_PI = math.sqrt(2.0 / math.pi)
_LOG_X_RANGE = (math.log(1e-12), math.log(10.0))  # relative amplitudes searched [m]
_BISECTIONS = 34  # log-amplitude bracket of 30 -> 2e-9 relative precision


def dahl_first_harmonic(xi):
    """(a, b) per unit F_c of the Dahl friction's first harmonic for x = X sin(theta),
    xi = X / z_max: F_1 = F_c (a sin(theta) + b cos(theta)) (M11, closed form).

    a = 2 (1 + tanh xi) e^-xi I_1(xi) (stick stiffness: a/xi -> 1 for small xi),
    b = (2/pi) [2 - (1 + tanh xi)(1 - e^-2 xi) / xi]  (-> 4/pi: Coulomb).
    """
    xi = np.maximum(np.asarray(xi, dtype=float), 1e-300)
    t1 = 1.0 + np.tanh(xi)
    a = 2.0 * t1 * scipy.special.i1e(xi)
    b = (2.0 / math.pi) * (2.0 - t1 * (-np.expm1(-2.0 * xi)) / xi)
    return a, np.maximum(b, 0.0)


# (a, b) tabulated on log(xi) for the solvers (np.interp is 10x faster than the Bessel
# function); asymptotes outside: a = xi, b = 4 xi^2 / (3 pi) below, Coulomb above.
_TABLE_LOG_XI = np.linspace(math.log(1e-5), math.log(1e5), 6001)
_TABLE_A, _TABLE_B = dahl_first_harmonic(np.exp(_TABLE_LOG_XI))


def _dahl_tabulated(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lx = np.log(xi)
    a = np.interp(lx, _TABLE_LOG_XI, _TABLE_A)
    b = np.interp(lx, _TABLE_LOG_XI, _TABLE_B)
    small, large = lx < _TABLE_LOG_XI[0], lx > _TABLE_LOG_XI[-1]
    if small.any():
        a = np.where(small, xi, a)
        b = np.where(small, 4.0 * xi * xi / (3.0 * math.pi), b)
    if large.any():
        a = np.where(large, 4.0 / np.sqrt(2.0 * math.pi * xi), a)
        b = np.where(large, (4.0 / math.pi) * (1.0 - 1.0 / xi), b)
    return a, b


def _linear_parts(p: SeatParams) -> tuple[float, float, float]:
    """(k_s, c_s, F_c): the suspension's linear part and the friction force it adds."""
    if p.friction in model.LINEAR_MODES:
        ks, cs = model.suspension_coefficients(p)
        return ks, cs, 0.0
    ks, cd = model.suspension_coefficients(p, "coulomb")
    return ks, cd, model.friction_force(p)


# --------------------------------------------------------------------------- sines


@dataclass
class SineResponse:
    """Steady state under floor sines, one per frequency (harmonic balance)."""

    frequency_hz: np.ndarray
    floor_amplitude_m: np.ndarray  # floor displacement amplitude
    cushion: np.ndarray  # complex cushion / floor acceleration (the paper's TR is |.|)
    frame: np.ndarray  # complex frame / floor acceleration
    travel_amplitude_m: np.ndarray  # suspension relative displacement amplitude
    friction_stiffness: np.ndarray  # k_eq of the slider [N/m] (seat top)
    friction_damping: np.ndarray  # c_eq of the slider [N s/m] (seat top)

    @property
    def transmissibility(self) -> np.ndarray:
        return np.abs(self.cushion)


def sine_response(p: SeatParams, frequency_hz, amplitude_m) -> SineResponse:
    """Harmonic balance of the seat under floor displacement sines `amplitude_m` [m] (a
    scalar or one per frequency, e.g. a constant-r.m.s. sweep's a_peak / omega^2).
    """
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    y0 = np.broadcast_to(np.asarray(amplitude_m, dtype=float), f.shape).astype(float)
    if np.any(f <= 0) or np.any(y0 < 0):
        raise ValueError("sine frequencies must be positive and amplitudes non-negative")
    s = 2j * np.pi * f
    ks, cs, fc = _linear_parts(p)
    zero = np.zeros_like(f)
    if fc == 0.0:
        hf, hc = model.two_mass_response(p, s, ks + cs * s)
        return SineResponse(f, y0, hc, hf, np.abs(hf - 1.0) * y0, zero, zero)
    zmax = p.presliding_displacement

    def solve(log_x):
        x = np.exp(log_x)
        a, b = _dahl_tabulated(x / zmax)
        k_eq, c_eq = fc * a / x, fc * b / (x * np.abs(s))
        hf, hc = model.two_mass_response(p, s, ks + k_eq + (cs + c_eq) * s)
        return hf, hc, k_eq, c_eq

    lo = np.full(f.shape, _LOG_X_RANGE[0])
    hi = np.full(f.shape, _LOG_X_RANGE[1])
    with np.errstate(divide="ignore"):
        log_y0 = np.log(y0)
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        hf = solve(mid)[0]
        above = np.log(np.abs(hf - 1.0)) + log_y0 > mid  # response exceeds the guess
        lo = np.where(above, mid, lo)
        hi = np.where(above, hi, mid)
    hf, hc, k_eq, c_eq = solve(0.5 * (lo + hi))
    return SineResponse(f, y0, hc, hf, np.abs(hf - 1.0) * y0, k_eq, c_eq)


def sine_peak(
    p: SeatParams,
    amplitude_m=None,
    rms_mps2: float | None = None,
    f_low: float = 0.5,
    f_high: float = 20.0,
    points: int = 240,
) -> tuple[float, float]:
    """(f_peak [Hz], peak TR) of the harmonic-balance cushion response in [f_low, f_high]
    under a constant displacement amplitude, or a constant-r.m.s. acceleration sweep
    (`rms_mps2`, the Table 2 rig protocol). One solve on a log grid, then a parabola
    through the three points at the maximum (in log f).
    """
    if (amplitude_m is None) == (rms_mps2 is None):
        raise ValueError("give exactly one of amplitude_m and rms_mps2")
    f = np.geomspace(f_low, f_high, points)
    amp = (
        amplitude_m if amplitude_m is not None else math.sqrt(2.0) * rms_mps2 / (2 * np.pi * f) ** 2
    )
    tr = sine_response(p, f, amp).transmissibility
    i = int(np.argmax(tr))
    if i in (0, points - 1):
        return float(f[i]), float(tr[i])
    x = np.log(f[i - 1 : i + 2] / f[i])
    a, b, c = np.polyfit(x, tr[i - 1 : i + 2], 2)
    if a >= 0:
        return float(f[i]), float(tr[i])
    dx = float(np.clip(-b / (2 * a), x[0], x[2]))
    return float(f[i] * math.exp(dx)), float(a * dx * dx + b * dx + c)


# --------------------------------------------------------------------------- random


@dataclass
class RandomResponse:
    """Linearised response to a stationary Gaussian floor acceleration (one-sided PSD)."""

    frequency_hz: np.ndarray
    floor_psd: np.ndarray  # floor acceleration PSD [(m/s^2)^2/Hz]
    cushion: np.ndarray  # complex cushion / floor acceleration
    frame: np.ndarray  # complex frame / floor acceleration
    travel: np.ndarray  # complex suspension relative displacement / floor acceleration [s^2]
    slider_damping: float  # damper of the linearised slider [N s/m]; inf: stuck
    friction_force: float  # F_c [N]
    bristle_stiffness: float  # spring of the linearised slider k0 C_e [N/m]

    def _integral(self, h) -> float:
        return float(trapezoid(np.abs(h) ** 2 * self.floor_psd, self.frequency_hz))

    @property
    def floor_rms_mps2(self) -> float:
        return math.sqrt(float(trapezoid(self.floor_psd, self.frequency_hz)))

    @property
    def cushion_rms_mps2(self) -> float:
        return math.sqrt(self._integral(self.cushion))

    @property
    def travel_rms_m(self) -> float:
        return math.sqrt(self._integral(self.travel))

    @property
    def travel_velocity_rms_mps(self) -> float:
        return math.sqrt(self._integral(self.travel * 2j * np.pi * self.frequency_hz))

    def seat_value(self, weighting) -> float:
        """SEAT (ISO 10326-1) from spectra: sqrt(int G |H|^2 W^2 / int G W^2), with the
        frequency weighting's magnitude |W(f)| on this grid (e.g. Wk from seat_analysis).
        """
        w2 = np.abs(np.asarray(weighting, dtype=float)) ** 2
        g = self.floor_psd * w2
        num = trapezoid(np.abs(self.cushion) ** 2 * g, self.frequency_hz)
        return math.sqrt(float(num / trapezoid(g, self.frequency_hz)))

    def travel_crossing_rate_hz(self) -> float:
        """Zero up-crossings per second of the suspension travel (Rice)."""
        return self.travel_velocity_rms_mps / (2.0 * math.pi * self.travel_rms_m)

    def end_stop_contacts_per_s(self, stroke_m: float) -> float:
        """Expected end-stop contacts per second, both stops (Rice's level crossings)."""
        s = self.travel_rms_m
        return 2.0 * self.travel_crossing_rate_hz() * math.exp(-0.5 * (stroke_m / s) ** 2)

    def expected_peak_travel_m(self, duration_s: float) -> float:
        """Expected largest |travel| in `duration_s` (Davenport's peak factor)."""
        n = max(2.0 * self.travel_crossing_rate_hz() * duration_s, math.e)
        root = math.sqrt(2.0 * math.log(n))
        return self.travel_rms_m * (root + 0.5772 / root)


def _maxwell(k: float, c: float, s):
    """Impedance of a spring k in series with a damper c (c = inf: the spring alone)."""
    if math.isinf(c):
        return np.full(np.shape(s), k, dtype=complex)
    return k * c * s / (k + c * s)


def random_response(p: SeatParams, frequency_hz, psd) -> RandomResponse:
    """Gaussian equivalent linearisation under a floor acceleration PSD on a grid (M12).

    The Dahl bristle z' = v - |v| z / z_max becomes z' = C_e v - a z with
    a = sqrt(2/pi) sigma_v / z_max and C_e = 1 - sqrt(2/pi) E[v z] / (sigma_v z_max) for a
    Gaussian relative velocity v (Wen's linearisation of the Bouc-Wen/Dahl hysteresis): a
    spring k0 C_e (k0 = F_c / z_max) in series with a damper k0 C_e / a. The two unknowns
    (sigma_v, C_e) are solved together (scipy.optimize.root).
    """
    f = np.asarray(frequency_hz, dtype=float)
    g = np.asarray(psd, dtype=float)
    if f.ndim != 1 or f.shape != g.shape or len(f) < 2 or np.any(np.diff(f) <= 0):
        raise ValueError("frequency_hz must be increasing and match psd in length")
    if np.any(f <= 0) or np.any(g < 0) or not np.all(np.isfinite(g)):
        raise ValueError("frequencies must be positive and the PSD finite and non-negative")
    s = 2j * np.pi * f
    w2 = (2.0 * np.pi * f) ** 2
    ks, cs, fc = _linear_parts(p)
    zmax = p.presliding_displacement
    k0 = fc / zmax

    def response(kb, cb):
        zs = ks + cs * s + (_maxwell(kb, cb, s) if fc > 0 else 0.0)
        hf, hc = model.two_mass_response(p, s, zs)
        return hf, hc, (hf - 1.0) / s**2

    kb, cb = 0.0, math.inf
    if fc > 0:

        def moments(log_a, ce):
            a = math.exp(log_a)
            v2 = np.abs(response(k0 * ce, k0 * ce / a)[2] * s) ** 2 * g
            sigma_v = math.sqrt(max(float(trapezoid(v2, f)), 1e-300))
            evz = ce * float(trapezoid(v2 * a / (w2 + a * a), f))
            return sigma_v, evz

        def equations(x):
            sigma_v, evz = moments(x[0], x[1])
            return [
                math.log(_SQRT_2_PI * sigma_v / zmax) - x[0],
                1.0 - _SQRT_2_PI * evz / (sigma_v * zmax) - x[1],
            ]

        # start from the frictionless response's velocity (sliding) and C_e = 1/2
        v0 = np.abs(response(0.0, math.inf)[2] * s) ** 2 * g
        x0 = [math.log(_SQRT_2_PI * math.sqrt(float(trapezoid(v0, f))) / zmax + 1e-9), 0.5]
        sol = scipy.optimize.root(equations, x0, method="hybr", options={"xtol": 1e-10})
        x = sol.x
        if not sol.success or not 0.0 < x[1] <= 1.0:
            x = _damped_iteration(equations, x0)
        kb, cb = k0 * x[1], k0 * x[1] / math.exp(x[0])
    hf, hc, travel = response(kb, cb)
    return RandomResponse(f, g, hc, hf, travel, cb, fc, kb)


def _damped_iteration(equations, x0, iterations: int = 400):
    """Fallback fixed point x <- x + F(x)/2 (the equations are x = G(x) in residual form)."""
    x = np.array(x0, dtype=float)
    for _ in range(iterations):
        step = 0.5 * np.asarray(equations(x))
        x = x + step
        x[1] = min(max(x[1], 1e-6), 1.0)
        if np.max(np.abs(step)) < 1e-10:
            break
    return x


def floor_psd_of_record(acceleration, fs: float, frequency_hz, segment_s: float = 20.0):
    """One-sided PSD [(m/s^2)^2/Hz] of a recorded floor acceleration (mean removed; Welch,
    Hann segments of `segment_s`), interpolated onto `frequency_hz`: the input of
    `random_response` for "this vehicle's floor" (a bag's floor/imu, gravity removed).
    """
    import scipy.signal

    x = np.asarray(acceleration, dtype=float)
    n = min(len(x), int(round(segment_s * fs)))
    if n < 16 or not np.all(np.isfinite(x)):
        raise ValueError("the floor record is too short or not finite for a spectrum")
    f, g = scipy.signal.welch(x - x.mean(), fs, nperseg=n)
    return np.interp(np.asarray(frequency_hz, dtype=float), f, g, right=0.0)


# --------------------------------------------------------------------------- design checks


def cushion_sag_m(p: SeatParams) -> float:
    """Static cushion compression under the load: m2 g / K2 [m]."""
    return p.load_mass * p.gravity / p.K2


@dataclass(frozen=True)
class Mode:
    frequency_hz: float  # undamped natural frequency |lambda| / 2 pi
    damping_ratio: float  # -Re(lambda) / |lambda|


def modes(p: SeatParams, slider: tuple[float, float] | None = None) -> list[Mode]:
    """The seat's oscillatory modes, lowest first (overdamped ones have no frequency: see
    `subsystem_damping_ratios`). Linear friction modes: exact. `coulomb`: without friction,
    or with the linearised slider `slider` = (spring, damper) in series, e.g.
    (RandomResponse.bristle_stiffness, RandomResponse.slider_damping).
    """
    ks, cs, _ = _linear_parts(p)
    m1, m2, K2, C2 = p.frame_mass, p.load_mass, p.K2, p.C2
    kb, cb = slider if slider is not None else (0.0, math.inf)
    if kb and math.isinf(cb):
        ks, kb = ks + kb, 0.0
    A = np.zeros((5, 5))
    A[0, 2] = A[1, 3] = 1.0
    A[2] = [-(ks + K2) / m1, K2 / m1, -(cs + C2) / m1, C2 / m1, -kb / m1]
    A[3] = [K2 / m2, -K2 / m2, C2 / m2, -C2 / m2, 0.0]
    n = 4
    if kb:
        A[4] = [0.0, 0.0, 1.0, 0.0, -kb / cb]  # spring deflection of the slider element
        n = 5
    lam = np.linalg.eigvals(A[:n, :n])
    osc = sorted((x for x in lam if x.imag > 1e-9), key=abs)
    return [Mode(abs(x) / (2 * math.pi), -x.real / abs(x)) for x in osc]


def subsystem_damping_ratios(p: SeatParams, slider_damping: float = 0.0) -> dict[str, float]:
    """Damping ratios of the two subsystems, each on its own: the suspension carrying the
    whole load on a rigid cushion, c / (2 sqrt(k_s (m1 + m2))) with the slider's equivalent
    damping added, and the cushion under the load, C2 / (2 sqrt(K2 m2)).
    """
    ks, cs, _ = _linear_parts(p)
    c = cs + (0.0 if math.isinf(slider_damping) else slider_damping)
    return {
        "suspension": c / (2.0 * math.sqrt(ks * (p.frame_mass + p.load_mass))),
        "cushion": p.C2 / (2.0 * math.sqrt(p.K2 * p.load_mass)),
    }
