"""The friction model (`coulomb` mode, the default): slider friction with stick, end stops.

More: docs/modules.md (`seat_sim.coulomb`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .model import SimulationResult, _outputs, suspension_coefficients
from .params import SeatParams
from .scissor import slider_friction_factor


@numba.njit(cache=True, fastmath=False)
def _deriv(z1, z2, v1, v2, u, ff, c):
    ks, cd, K2, C2, m1, m2, stroke, kb = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    stop = 0.0
    if z1 > stroke:
        stop = kb * (z1 - stroke)
    elif z1 < -stroke:
        stop = kb * (z1 + stroke)
    fc = K2 * (z1 - z2) + C2 * (v1 - v2)
    a1 = (-(ks * z1 + cd * v1 + ff + stop) - fc) / m1 - u
    a2 = fc / m2 - u
    return v1, v2, a1, a2


@numba.njit(cache=True, fastmath=False)
def _deriv_along(z1, z2, v1, v2, k, step, u, ff, c):
    """_deriv at the state moved `step` along the slopes `k` (an RK4 stage)."""
    return _deriv(z1 + step * k[0], z2 + step * k[1], v1 + step * k[2], v2 + step * k[3], u, ff, c)


@numba.njit(cache=True, fastmath=False)
def _run(u, u_last, state, c, nsub, h):
    """Integrate; state = [z1, z2, v1, v2, zf] is updated in place. Returns X, F_f, F_stop."""
    n = u.shape[0]
    X = np.empty((4, n))
    Ff = np.empty(n)
    Fst = np.empty(n)
    ks, cd, stroke, kb = c[0], c[1], c[6], c[7]
    weight, phis, zmax = c[8], c[9], c[10]
    z1, z2, v1, v2, zf = state[0], state[1], state[2], state[3], state[4]
    ua = u_last
    dt = h / nsub
    for k in range(n):
        ub = u[k]
        for j in range(nsub):
            s0 = j / nsub
            s1 = (j + 0.5) / nsub
            s2 = (j + 1.0) / nsub
            u0 = ua + (ub - ua) * s0
            um = ua + (ub - ua) * s1
            u1 = ua + (ub - ua) * s2
            load = abs(weight - ks * z1 - cd * v1)
            fcoul = phis * load
            ff = fcoul * zf / zmax
            k1 = _deriv(z1, z2, v1, v2, u0, ff, c)
            k2 = _deriv_along(z1, z2, v1, v2, k1, 0.5 * dt, um, ff, c)
            k3 = _deriv_along(z1, z2, v1, v2, k2, 0.5 * dt, um, ff, c)
            k4 = _deriv_along(z1, z2, v1, v2, k3, dt, u1, ff, c)
            z1n = z1 + dt / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
            z2 = z2 + dt / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
            v1 = v1 + dt / 6.0 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
            v2 = v2 + dt / 6.0 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3])
            # Dahl bristle, exact for the substep's mean slider velocity
            vm = (z1n - z1) / dt
            z1 = z1n
            if vm != 0.0:
                sgn = 1.0 if vm > 0.0 else -1.0
                zf = sgn * zmax + (zf - sgn * zmax) * math.exp(-abs(vm) * dt / zmax)
        load = abs(weight - ks * z1 - cd * v1)
        X[0, k] = z1
        X[1, k] = z2
        X[2, k] = v1
        X[3, k] = v2
        Ff[k] = phis * load * zf / zmax
        stop = 0.0
        if z1 > stroke:
            stop = kb * (z1 - stroke)
        elif z1 < -stroke:
            stop = kb * (z1 + stroke)
        Fst[k] = stop
        ua = ub
    state[0], state[1], state[2], state[3], state[4] = z1, z2, v1, v2, zf
    return X, Ff, Fst


class CoulombSimulator:
    """Streaming simulator of the `coulomb` friction mode (same interface as LinearSimulator)."""

    def __init__(self, params: SeatParams, fs: float):
        if not (fs > 0 and math.isfinite(fs)):
            raise ValueError(f"sample rate must be positive, got {fs}")
        self.fs = float(fs)
        self.state = np.zeros(5)
        self.u_last = 0.0
        self.set_params(params)

    def set_params(self, params: SeatParams, friction: str | None = None) -> None:
        if (friction or "coulomb") != "coulomb":
            raise ValueError("CoulombSimulator runs only the coulomb friction mode")
        self.params, self.friction = params, "coulomb"
        ks, cd = suspension_coefficients(params, "coulomb")
        weight = (params.frame_mass + params.load_mass) * params.gravity
        phis = float(slider_friction_factor(params.mu, params.alpha)) * params.slider_load_share
        zmax = params.presliding_displacement
        self._c = np.array(
            [
                ks,
                cd,
                params.K2,
                params.C2,
                params.frame_mass,
                params.load_mass,
                params.stroke,
                params.buffer_stiffness,
                weight,
                phis,
                zmax,
            ]
        )
        # substeps: RK4 well inside its stability region for the stiffest mode
        m_min = min(params.frame_mass, params.load_mass)
        stick = phis * weight * 2.0 / zmax
        omega = math.sqrt((ks + params.K2 + params.buffer_stiffness + stick) / m_min)
        rate = (cd + params.C2) / m_min + omega
        self.nsub = max(1, math.ceil(rate / (0.4 * self.fs)))

    def reset(self) -> None:
        self.state = np.zeros(5)
        self.u_last = 0.0

    @property
    def x(self) -> np.ndarray:
        return self.state[:4].copy()

    def step(self, floor_acceleration) -> SimulationResult:
        u = np.ascontiguousarray(floor_acceleration, dtype=float)
        X, Ff, Fst = _run(u, self.u_last, self.state, self._c, self.nsub, 1.0 / self.fs)
        if len(u):
            self.u_last = float(u[-1])
        return _outputs(self.params, "coulomb", u, X, self.fs, friction_force=Ff, stop_force=Fst)
