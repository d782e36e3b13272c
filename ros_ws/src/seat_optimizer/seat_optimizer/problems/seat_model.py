"""The seat as the true model sees a design: base seat, friction mode, operating scenarios,
and the cushion response's (TR, f) by the exact frequency response or a simulated rig sweep.

Objectives of the cushion (seat-surface) response in [f_low, f_high] Hz (docs/optimizer.md):
linear friction modes use the exact response (`seat_sim.model.resonance`;
`exact_objectives_batch` gives the same for many designs at once); ``coulomb`` runs the
Table 2 rig sweep through the nonlinear model and reads it with the seat_analysis estimator.
With several scenarios each objective is its worst case over them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from seat_sim import air_spring, model
from seat_sim.params import FRICTION_MODES, SeatParams, load_params_yaml, params_from_mapping

from ..parsing import parse_list
from ..space import seat_with, to_si


@dataclass(frozen=True)
class Scenario:
    """One operating condition; None keeps the base seat's value."""

    load_mass_kg: float | None = None
    suspension_height_m: float | None = None

    def apply(self, p: SeatParams) -> SeatParams:
        changes = {}
        if self.load_mass_kg is not None:
            changes["load_mass"] = float(self.load_mass_kg)
        if self.suspension_height_m is not None:
            changes["suspension_height"] = float(self.suspension_height_m)
        return p.replace(**changes) if changes else p

    def as_dict(self, base: SeatParams) -> dict:
        p = self.apply(base)
        return {"load_mass_kg": p.load_mass, "suspension_height_m": p.suspension_height}


def scenarios_from_lists(
    load_masses_kg: Sequence[float] = (), suspension_heights_m: Sequence[float] = ()
) -> tuple[Scenario, ...]:
    """Every combination of the given test masses and seat heights (an empty list keeps
    the base value); no lists -> the single nominal scenario."""
    masses = list(load_masses_kg) or [None]
    heights = list(suspension_heights_m) or [None]
    return tuple(Scenario(m, h) for m in masses for h in heights)


def scenarios_from_settings(s: Mapping) -> tuple[Scenario, ...]:
    return scenarios_from_lists(
        parse_list("robust_load_masses_kg", s["robust_load_masses_kg"], "kg"),
        parse_list("robust_suspension_heights_m", s["robust_suspension_heights_m"], "m"),
    )


def base_seat_from_settings(s: Mapping) -> SeatParams:
    """The seat besides the design variables: seat_params_file, or the default seat."""
    if not s["seat_params_file"]:
        return SeatParams()
    return params_from_mapping(load_params_yaml(s["seat_params_file"]))


@dataclass(frozen=True)
class SweepSettings:
    """The rig sweep of the coulomb objectives (Table 2 protocol)."""

    rate_hz: float = 200.0
    duration_s: float = 120.0
    rms_mps2: float = 2.0


@dataclass(frozen=True)
class SeatObjectives:
    """What one design costs: base seat, friction mode, search band, scenarios, sweep."""

    base: SeatParams = field(default_factory=SeatParams)
    friction: str = "equivalent"
    f_low_hz: float = 0.5
    f_high_hz: float = 20.0
    scenarios: tuple[Scenario, ...] = (Scenario(),)
    sweep: SweepSettings = SweepSettings()

    def __post_init__(self):
        if self.friction not in FRICTION_MODES:
            raise ValueError(
                f"friction must be one of {', '.join(FRICTION_MODES)}, got {self.friction!r}"
            )
        if not 0.0 < self.f_low_hz < self.f_high_hz:
            raise ValueError(
                f"band must satisfy 0 < f_low < f_high, got {self.f_low_hz:g}.."
                f"{self.f_high_hz:g} Hz"
            )
        if not self.scenarios:
            raise ValueError("at least one scenario is needed")
        if self.friction == "coulomb" and self.f_high_hz >= self.sweep.rate_hz / 2:
            raise ValueError(
                f"f_high ({self.f_high_hz:g} Hz) must be below the Nyquist "
                f"frequency of the sweep rate ({self.sweep.rate_hz / 2:g} Hz)"
            )
        for s in self.scenarios:  # SeatParams validates (height < l1 + l2, no self-locking)
            s.apply(self.base)

    @property
    def linear(self) -> bool:
        return self.friction in model.LINEAR_MODES

    def seat(self, x, scenario: Scenario | None = None) -> SeatParams:
        p = seat_with(self.base, x)
        return scenario.apply(p) if scenario is not None else p

    def evaluate_one(self, x) -> np.ndarray:
        """[TR, f_hz] of one design (paper units): worst case over the scenarios."""
        out = np.array(
            [
                seat_objectives(
                    self.seat(x, s), self.friction, self.f_low_hz, self.f_high_hz, self.sweep
                )
                for s in self.scenarios
            ]
        )
        return out.max(axis=0)

    def evaluate_batch_exact(self, X) -> np.ndarray:
        """[TR, f_hz] for many designs at once (linear modes only), shape (n, 2)."""
        X = np.atleast_2d(np.asarray(X, float))
        out = None
        for s in self.scenarios:
            F = exact_objectives_batch(
                s.apply(self.base), self.friction, X, self.f_low_hz, self.f_high_hz
            )
            out = F if out is None else np.maximum(out, F)
        return out


def seat_objectives(
    p: SeatParams,
    friction: str,
    f_low_hz: float = 0.5,
    f_high_hz: float = 20.0,
    sweep: SweepSettings = SweepSettings(),
):
    """(TR [1], f [Hz]) of one complete seat in one friction mode (the true model)."""
    if friction in model.LINEAR_MODES:
        f_r, tr = model.resonance(p, f_low_hz, f_high_hz, friction)
        return float(tr), float(f_r)
    if friction == "coulomb":
        return coulomb_objectives(p, f_low_hz, f_high_hz, sweep)
    raise ValueError(f"unknown friction mode '{friction}'")


def simulate_sweep(
    p: SeatParams,
    friction: str,
    f_low_hz: float,
    f_high_hz: float,
    sweep: SweepSettings = SweepSettings(),
):
    """The rig sweep through the model: (stamps [s], floor [m/s^2], cushion [m/s^2],
    instantaneous excitation frequency [Hz])."""
    from seat_sim import excitations

    fs = float(sweep.rate_hz)
    exc = excitations.RmsSweep(
        fs,
        f_start_hz=f_low_hz,
        f_end_hz=f_high_hz,
        rms_mps2=sweep.rms_mps2,
        duration_s=sweep.duration_s,
    )
    u, freq = exc.generate(int(round(sweep.duration_s * fs)))
    res = model.simulate(p, u, fs, friction)
    stamps = np.arange(len(u)) / fs
    return stamps, u, res.cushion_acceleration, freq


def coulomb_objectives(
    p: SeatParams,
    f_low_hz: float = 0.5,
    f_high_hz: float = 20.0,
    sweep: SweepSettings = SweepSettings(),
) -> tuple[float, float]:
    """(TR, f_hz) of the coulomb-mode seat as seat_analysis reads a rig sweep.

    The sweep's floor and cushion accelerations, with their stamps and the excitation
    frequency track (what the simulator publishes), go through
    `seat_analysis.analysis.analyze_records` with the search band [f_low, f_high] and every
    other analysis setting at its default. NaN if no resonance is found."""
    from seat_analysis import analysis

    t, floor, cushion, freq = simulate_sweep(p, "coulomb", f_low_hz, f_high_hz, sweep)
    res = analysis.analyze_records(
        t,
        floor,
        t,
        cushion,
        settings={"band_low_hz": float(f_low_hz), "band_high_hz": float(f_high_hz)},
        excitation_frequency=freq,
    )
    return float(res.peak_transmissibility), float(res.resonance_frequency_hz)


def exact_objectives_batch(
    base: SeatParams, friction: str, X, f_low_hz: float = 0.5, f_high_hz: float = 20.0
) -> np.ndarray:
    """Exact [TR, f_hz] of the cushion response for many designs (paper units), linear modes.

    |H(j w)|^2 = N(u) / D(u) with u = w^2, N of degree 2 and D of degree 4 (the model's
    cushion transfer function z_s z_c / det); its stationary points are the roots of the
    quintic N' D - N D', found as eigenvalues of batched companion matrices (u scaled by the
    band's upper edge for conditioning). The maximum over the real roots inside the band and
    the two band edges is the global peak, as model.resonance finds it on a dense grid.
    """
    if friction not in model.LINEAR_MODES:
        raise ValueError(f"exact objectives need a linear friction mode, not '{friction}'")
    X = np.atleast_2d(np.asarray(X, float))
    # c_s is linear in C1 (damper velocity ratio squared times the friction factor); k_s is
    # the lever ratio squared times the air spring's stiffness at the seat's load and ride
    # height for each design K1 (seat_sim.air_spring): take both from the model itself
    ks1, cs1 = model.suspension_coefficients(base.replace(K1=1.0e4, C1=1.0e3), friction)
    ks = air_spring.stiffness_of_designs(base, to_si(X[:, 0])) * (
        ks1 / air_spring.stiffness(base.replace(K1=1.0e4))
    )
    cs = to_si(X[:, 1]) * (cs1 / 1.0e3)
    K2, C2 = to_si(X[:, 2]), to_si(X[:, 3])
    m1, m2 = base.frame_mass, base.load_mass
    n0, n1, n2 = ks**2 * K2**2, ks**2 * C2**2 + cs**2 * K2**2, cs**2 * C2**2
    # det(j w) = (e u^2 - a u + k0) + j w (b - c u)
    a = (m1 + m2) * K2 + m2 * ks + cs * C2
    b = ks * C2 + cs * K2
    c = (m1 + m2) * C2 + m2 * cs
    e = m1 * m2
    k0 = ks * K2
    N = np.stack([n0, n1, n2], -1)
    D = np.stack(
        [
            k0**2,
            -2 * a * k0 + b**2,
            a**2 + 2 * e * k0 - 2 * b * c,
            -2 * e * a + c**2,
            np.full_like(ks, e * e),
        ],
        -1,
    )
    us = (2 * np.pi * f_high_hz) ** 2  # scale u so that the band is u' in (0, 1]
    Ns = N * us ** np.arange(3)
    Ds = D * us ** np.arange(5)
    P = np.zeros((len(X), 6))
    for i in range(1, 3):
        for j in range(5):
            P[:, i - 1 + j] += i * Ns[:, i] * Ds[:, j]
    for i in range(3):
        for j in range(1, 5):
            P[:, i + j - 1] -= j * Ns[:, i] * Ds[:, j]
    comp = np.zeros((len(X), 5, 5))
    comp[:, 1:, :-1] = np.eye(4)
    comp[:, :, -1] = -P[:, :5] / P[:, 5:6]
    roots = np.linalg.eigvals(comp)
    lo, hi = (f_low_hz / f_high_hz) ** 2, 1.0
    real = np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots.real))
    inside = real & (roots.real >= lo) & (roots.real <= hi)
    cand = np.concatenate(
        [np.where(inside, roots.real, lo), np.full((len(X), 1), lo), np.full((len(X), 1), hi)],
        axis=1,
    )
    num = sum(Ns[:, i : i + 1] * cand**i for i in range(3))
    den = sum(Ds[:, i : i + 1] * cand**i for i in range(5))
    mag2 = num / den
    k = np.argmax(mag2, axis=1)
    rows = np.arange(len(X))
    f = np.sqrt(cand[rows, k] * us) / (2 * np.pi)
    return np.column_stack([np.sqrt(mag2[rows, k]), f])
