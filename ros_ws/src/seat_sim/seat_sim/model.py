"""Two-mass air-spring scissor seat model (paper sections 3-4), pure numpy/scipy.

Coordinates relative to the floor (docs/model.md, Eq. M8): z1 = frame - floor,
z2 = load - floor, input a0 = floor acceleration [m/s^2]:

    m1 z1'' = -F_s + K2 (z2 - z1) + C2 (z2' - z1') - m1 a0
    m2 z2'' =      - K2 (z2 - z1) - C2 (z2' - z1') - m2 a0

F_s is the suspension force at the seat top: k_s z1 + c_s z1' in the linear friction
modes (`none`: c_s = C1 J^2; `equivalent`: c_s = C1 J^2 / (1 - mu tan(alpha))), and in
`coulomb` mode (the default, coulomb.py) k_s z1 + C1 J^2 z1' + slider friction (mu times the
normal force from the scissor mechanics, Dahl-regularised, with stick) + end-stop buffers.
k_s = K1 r^2 with K1 of the levelled air spring at the seat's load and ride height
(air_spring.py). The cushion-surface acceleration is a0 + z2''.

Outputs per sample (`SimulationResult`): floor and cushion acceleration, suspension and
cushion deflection [m], velocity [m/s] and force [N] (compression positive).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import scipy.linalg

from . import air_spring, scissor
from .params import SeatParams

LINEAR_MODES = ("none", "equivalent")


def suspension_coefficients(p: SeatParams, friction: str | None = None) -> tuple[float, float]:
    """(k_s, c_s) of the suspension seen at the seat top for a friction mode.

    k_s = K1 r^2 with K1 the air spring's stiffness at the seat's load and ride height
    (air_spring.stiffness). For `coulomb`, c_s is the damper alone (friction is a separate
    nonlinear force).
    """
    mode = friction or p.friction
    ks = scissor.equivalent_stiffness(air_spring.stiffness(p), p.l1, p.l2)
    cd = scissor.damper_equivalent_damping(p.C1, p.l1, p.l2, p.alpha, p.theta)
    if mode == "equivalent":
        cd = scissor.equivalent_damping(p.C1, p.l1, p.l2, p.alpha, p.theta, p.mu)
    return float(ks), float(cd)


def coulomb_friction_factor(p: SeatParams) -> float:
    """phi * load share: slider friction force per newton of suspension load (Eq. M10)."""
    return float(scissor.slider_friction_factor(p.mu, p.alpha)) * p.slider_load_share


def supported_weight(p: SeatParams) -> float:
    """W = (m1 + m2) g [N]: the static load the suspension carries."""
    return (p.frame_mass + p.load_mass) * p.gravity


def friction_force(p: SeatParams) -> float:
    """F_c [N]: the slider friction seen at the seat top under the static load (Eq. M10)."""
    return coulomb_friction_factor(p) * supported_weight(p)


def two_mass_response(p: SeatParams, s, zs):
    """(H_frame, H_cushion): frame and cushion acceleration per floor acceleration of the
    two-mass seat whose suspension has the complex impedance `zs` (force per relative
    displacement) at the Laplace variable `s` (Eq. M9)."""
    m1, m2 = p.frame_mass, p.load_mass
    zc = p.K2 + p.C2 * s
    det = (m1 * s**2 + zs + zc) * (m2 * s**2 + zc) - zc**2
    return zs * (m2 * s**2 + zc) / det, zs * zc / det


def state_space(p: SeatParams, friction: str | None = None):
    """Continuous (A, B) for x = [z1, z2, z1', z2'], u = a0, linear friction modes."""
    ks, cs = suspension_coefficients(p, friction)
    m1, m2, K2, C2 = p.frame_mass, p.load_mass, p.K2, p.C2
    A = np.array(
        [
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [-(ks + K2) / m1, K2 / m1, -(cs + C2) / m1, C2 / m1],
            [K2 / m2, -K2 / m2, C2 / m2, -C2 / m2],
        ]
    )
    B = np.array([0.0, 0.0, -1.0, -1.0])
    return A, B


def frequency_response(
    p: SeatParams, frequency_hz, friction: str | None = None, output: str = "cushion"
):
    """Exact complex transmissibility H(f) = output acceleration / floor acceleration.

    output: "cushion" (seat surface, the paper's TR) or "frame" (top of the suspension).
    Only for the linear friction modes; the `coulomb` mode's frequency-domain path is
    seat_sim.linearisation (describing function, Gaussian linearisation).
    """
    mode = friction or p.friction
    if mode not in LINEAR_MODES:
        raise ValueError(f"frequency_response needs a linear friction mode, not '{mode}'")
    ks, cs = suspension_coefficients(p, mode)
    s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
    h_frame, h_cushion = two_mass_response(p, s, ks + cs * s)
    if output == "cushion":
        return h_cushion
    if output == "frame":
        return h_frame
    raise ValueError(f"unknown output '{output}' (cushion or frame)")


def resonance(
    p: SeatParams, f_low: float = 0.5, f_high: float = 20.0, friction: str | None = None
) -> tuple[float, float]:
    """(resonance frequency [Hz], peak |H|) of the cushion response in [f_low, f_high].

    Dense grid, then a bounded scalar refinement of the peak (exact to ~1e-6 Hz).
    """
    import scipy.optimize

    f = np.geomspace(f_low, f_high, 2000)
    mag = np.abs(frequency_response(p, f, friction))
    i = int(np.argmax(mag))
    if i == 0 or i == len(f) - 1:
        return float(f[i]), float(mag[i])
    res = scipy.optimize.minimize_scalar(
        lambda x: -abs(complex(frequency_response(p, x, friction))),
        bounds=(f[i - 1], f[i + 1]),
        method="bounded",
        options={"xatol": 1e-7},
    )
    return float(res.x), float(-res.fun)


@dataclass
class SimulationResult:
    """Time histories of one run, sampled at fs. Arrays are float64, length n."""

    fs: float
    floor_acceleration: np.ndarray
    cushion_acceleration: np.ndarray
    frame_acceleration: np.ndarray
    suspension_deflection: np.ndarray
    suspension_velocity: np.ndarray
    suspension_force: np.ndarray
    cushion_deflection: np.ndarray
    cushion_velocity: np.ndarray
    cushion_force: np.ndarray

    @property
    def n(self) -> int:
        return len(self.floor_acceleration)

    @property
    def time(self) -> np.ndarray:
        return np.arange(self.n) / self.fs

    @staticmethod
    def concatenate(parts: list[SimulationResult]) -> SimulationResult:
        names = [f for f in SimulationResult.__dataclass_fields__ if f != "fs"]
        return SimulationResult(
            parts[0].fs, *[np.concatenate([getattr(r, k) for r in parts]) for k in names]
        )


def _foh_matrices(A: np.ndarray, B: np.ndarray, h: float):
    """Exact first-order-hold discretisation: x[k] = Phi x[k-1] + Ga u[k-1] + Gb u[k]."""
    n = A.shape[0]
    M = np.zeros((n + 2, n + 2))
    M[:n, :n] = A * h
    M[:n, n] = B * h
    M[n, n + 1] = 1.0
    E = scipy.linalg.expm(M)
    Phi, G1, G2 = E[:n, :n], E[:n, n], E[:n, n + 1]
    return Phi, G1 - G2, G2


@numba.njit(cache=True)
def _foh_recursion(Phi, Ga, Gb, x0, u_prev, u):
    """x[k] = Phi x[k-1] + Ga u[k-1] + Gb u[k] for k = 0..n-1 (4 states)."""
    n = u.shape[0]
    X = np.empty((4, n))
    p00, p01, p02, p03 = Phi[0, 0], Phi[0, 1], Phi[0, 2], Phi[0, 3]
    p10, p11, p12, p13 = Phi[1, 0], Phi[1, 1], Phi[1, 2], Phi[1, 3]
    p20, p21, p22, p23 = Phi[2, 0], Phi[2, 1], Phi[2, 2], Phi[2, 3]
    p30, p31, p32, p33 = Phi[3, 0], Phi[3, 1], Phi[3, 2], Phi[3, 3]
    a0, a1, a2, a3 = Ga[0], Ga[1], Ga[2], Ga[3]
    b0, b1, b2, b3 = Gb[0], Gb[1], Gb[2], Gb[3]
    x0_, x1_, x2_, x3_ = x0[0], x0[1], x0[2], x0[3]
    up = u_prev
    for k in range(n):
        uk = u[k]
        y0 = p00 * x0_ + p01 * x1_ + p02 * x2_ + p03 * x3_ + a0 * up + b0 * uk
        y1 = p10 * x0_ + p11 * x1_ + p12 * x2_ + p13 * x3_ + a1 * up + b1 * uk
        y2 = p20 * x0_ + p21 * x1_ + p22 * x2_ + p23 * x3_ + a2 * up + b2 * uk
        y3 = p30 * x0_ + p31 * x1_ + p32 * x2_ + p33 * x3_ + a3 * up + b3 * uk
        x0_, x1_, x2_, x3_ = y0, y1, y2, y3
        X[0, k] = y0
        X[1, k] = y1
        X[2, k] = y2
        X[3, k] = y3
        up = uk
    return X


class LinearSimulator:
    """Streaming exact (first-order-hold) simulation of the linear friction modes.

    The continuous system is discretised exactly for a floor acceleration that is linear
    between samples (block matrix exponential); the recursion is compiled with numba.
    State (x at the last sample, last input) carries across chunks and across parameter
    changes (the physical state is kept, only the matrices change).
    """

    def __init__(self, params: SeatParams, fs: float, friction: str | None = None):
        if not (fs > 0 and math.isfinite(fs)):
            raise ValueError(f"sample rate must be positive, got {fs}")
        self.fs = float(fs)
        self.x = np.zeros(4)
        self.u_last = 0.0
        self.set_params(params, friction)

    def set_params(self, params: SeatParams, friction: str | None = None) -> None:
        mode = friction or params.friction
        if mode not in LINEAR_MODES:
            raise ValueError(f"LinearSimulator needs a linear friction mode, not '{mode}'")
        self.params, self.friction = params, mode
        A, B = state_space(params, mode)
        self._Phi, self._Ga, self._Gb = _foh_matrices(A, B, 1.0 / self.fs)

    def reset(self) -> None:
        self.x = np.zeros(4)
        self.u_last = 0.0

    def step(self, floor_acceleration) -> SimulationResult:
        """Advance by len(floor_acceleration) samples and return their outputs."""
        u = np.ascontiguousarray(floor_acceleration, dtype=float)
        X = _foh_recursion(self._Phi, self._Ga, self._Gb, self.x, self.u_last, u)
        if len(u):
            self.x, self.u_last = X[:, -1].copy(), float(u[-1])
        return _outputs(self.params, self.friction, u, X, self.fs)


def _outputs(
    p: SeatParams,
    mode: str,
    u: np.ndarray,
    X: np.ndarray,
    fs: float,
    friction_force: np.ndarray | None = None,
    stop_force: np.ndarray | None = None,
) -> SimulationResult:
    ks, cs = suspension_coefficients(p, mode)
    z1, z2, v1, v2 = X
    cushion_defl = z1 - z2  # compression of the cushion
    cushion_vel = v1 - v2
    cushion_force = p.K2 * cushion_defl + p.C2 * cushion_vel
    extension_force = ks * z1 + cs * v1  # F_s of Eq. M8, acting downwards on the frame
    if friction_force is not None:
        extension_force = extension_force + friction_force
    if stop_force is not None:
        extension_force = extension_force + stop_force
    a_load = cushion_force / p.load_mass  # = a0 + z2'' (Eq. M8)
    a_frame = (-extension_force - cushion_force) / p.frame_mass
    # deflections, velocities and forces are reported compression-positive
    susp_force = -extension_force
    return SimulationResult(
        fs=fs,
        floor_acceleration=u.copy(),
        cushion_acceleration=a_load,
        frame_acceleration=a_frame,
        suspension_deflection=-z1,
        suspension_velocity=-v1,
        suspension_force=susp_force,
        cushion_deflection=cushion_defl,
        cushion_velocity=cushion_vel,
        cushion_force=cushion_force,
    )


def make_simulator(params: SeatParams, fs: float, friction: str | None = None):
    """A streaming simulator for the parameters' (or the given) friction mode."""
    mode = friction or params.friction
    if mode in LINEAR_MODES:
        return LinearSimulator(params, fs, mode)
    if mode == "coulomb":
        from .coulomb import CoulombSimulator

        return CoulombSimulator(params, fs)
    raise ValueError(f"unknown friction mode '{mode}'")


def simulate(
    params: SeatParams, floor_acceleration, fs: float, friction: str | None = None
) -> SimulationResult:
    """Simulate a whole floor-acceleration record from rest."""
    return make_simulator(params, fs, friction).step(floor_acceleration)
