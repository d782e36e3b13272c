"""The seat design problem: design space, true-model objectives, pymoo problems (no ROS).

Design vector (paper Section 5.2, Eq. 14-16), always in the paper's units in this package:

    x = [K1 N/mm, C1 N s/mm, K2 N/mm, C2 N s/mm]

K1 the air spring, C1 the damper (Eq. 16 labels its 1-15 N s/mm range "C2"; it is C1), K2/C2
the cushion. ``SI_PER_PAPER_UNIT`` (1000) converts to the model's SI (N/m, N s/m); every
other seat parameter comes from a base `SeatParams` (default: the calibrated default seat).

Objectives (both minimised), of the cushion (seat-surface) response in [f_low, f_high] Hz:

    F = [TR, f_hz] = [peak transmissibility |a_cushion / a_floor| [1], resonance frequency [Hz]]

- linear friction modes (``none``, ``equivalent``): the exact frequency response,
  `seat_sim.model.resonance` (dense grid + bounded refinement). `exact_objectives_batch`
  gives the same numbers for many designs at once (the stationary points of the rational
  |H(j w)|^2 in u = w^2 as companion-matrix eigenvalues; equal to model.resonance within
  ~1e-7 Hz and ~1e-14 relative on TR, tested) and serves the large reference runs.
- ``coulomb``: the rig sweep (Table 2 protocol: constant r.m.s. sine sweep f_low -> f_high,
  default 2 m/s^2, 120 s at 200 Hz) through the nonlinear model, analysed exactly as
  seat_analysis defines TR and resonance: `seat_analysis.analysis.analyze_records` on the
  simulated floor/cushion arrays (whole-record H1 for sweeps, sub-bin rational peak fit).

Robustness: a `Scenario` replaces the test mass (``load_mass``) and/or the suspension height;
with several scenarios each objective is its worst case (maximum) over them, evaluated
independently per objective (the worst TR and the worst f may come from different scenarios).

Cost: linear ~0.4 ms per design and scenario (a process pool does not pay: starting one
costs more than a whole 30-design sample); coulomb ~0.13 s (a 120 s sweep at 200 Hz:
~0.01 s simulation + ~0.11 s analysis), where `TrueModelEvaluator` uses a process pool.
"""

from __future__ import annotations

import concurrent.futures
import concurrent.futures.process
import ctypes
import math
import multiprocessing
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from pymoo.core.problem import Problem

from seat_sim import air_spring, model
from seat_sim.params import FRICTION_MODES, SeatParams

DESIGN_VARIABLES = ("K1", "C1", "K2", "C2")
# keys of a design in the JSON outputs (the paper's units, the unit in the key)
DESIGN_KEYS = ("K1_N_per_mm", "C1_Ns_per_mm", "K2_N_per_mm", "C2_Ns_per_mm")
PAPER_UNITS = ("N/mm", "N s/mm", "N/mm", "N s/mm")
SI_UNITS = ("N/m", "N s/m", "N/m", "N s/m")
SI_PER_PAPER_UNIT = 1000.0  # N/mm -> N/m and N s/mm -> N s/m
OBJECTIVES = ("tr", "f_hz")
OBJECTIVE_UNITS = ("1", "Hz")
# Eq. 16 (manufacturer ranges), paper units
PAPER_BOUNDS = ((20.0, 90.0), (1.0, 15.0), (10.0, 50.0), (0.1, 3.0))


class OptimizationCancelled(Exception):
    """Raised when the `cancel` callable returned True; carries where it stopped."""

    def __init__(self, stage: str, generation: int = 0):
        super().__init__(f"optimization cancelled during {stage} (generation {generation})")
        self.stage = stage
        self.generation = generation


# --------------------------------------------------------------------------- design space


@dataclass(frozen=True)
class DesignSpace:
    """Box bounds of x = [K1, C1, K2, C2] in the paper's units (N/mm, N s/mm)."""

    lower: tuple[float, float, float, float] = tuple(b[0] for b in PAPER_BOUNDS)
    upper: tuple[float, float, float, float] = tuple(b[1] for b in PAPER_BOUNDS)

    def __post_init__(self):
        lo, hi = np.asarray(self.lower, float), np.asarray(self.upper, float)
        if lo.shape != (4,) or hi.shape != (4,):
            raise ValueError("design bounds need 4 lower and 4 upper values (K1, C1, K2, C2)")
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise ValueError("design bounds must be finite")
        for name, unit, a, b in zip(DESIGN_VARIABLES, PAPER_UNITS, lo, hi):
            if not 0.0 < a < b:
                raise ValueError(
                    f"{name} bounds must satisfy 0 < min < max [{unit}], got {a:g}..{b:g}"
                )

    @property
    def xl(self) -> np.ndarray:
        return np.asarray(self.lower, float)

    @property
    def xu(self) -> np.ndarray:
        return np.asarray(self.upper, float)

    def to_unit(self, x) -> np.ndarray:
        """Paper units -> [0, 1]^4."""
        return (np.asarray(x, float) - self.xl) / (self.xu - self.xl)

    def from_unit(self, u) -> np.ndarray:
        """[0, 1]^4 -> paper units."""
        return self.xl + np.asarray(u, float) * (self.xu - self.xl)

    def contains(self, x, tol: float = 1e-9) -> np.ndarray:
        u = self.to_unit(np.atleast_2d(x))
        return np.all((u >= -tol) & (u <= 1 + tol), axis=-1)

    def latin_hypercube(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n designs by Latin hypercube sampling (scipy.stats.qmc, one stratum per design
        and variable, random position inside it), shape (n, 4), paper units."""
        from scipy.stats import qmc  # imported here: 0.6 s that pool workers do not need

        if n < 1:
            raise ValueError(f"need at least one sample, got {n}")
        return self.from_unit(qmc.LatinHypercube(d=4, rng=rng).random(n))


def to_si(x) -> np.ndarray:
    """Paper units (N/mm, N s/mm) -> SI (N/m, N s/m), same shape."""
    return np.asarray(x, float) * SI_PER_PAPER_UNIT


def from_si(x_si) -> np.ndarray:
    return np.asarray(x_si, float) / SI_PER_PAPER_UNIT


def design_of(params: SeatParams) -> np.ndarray:
    """The design vector (paper units) of a seat."""
    return from_si([params.K1, params.C1, params.K2, params.C2])


def seat_with(base: SeatParams, x) -> SeatParams:
    """`base` with K1, C1, K2, C2 replaced by design x (paper units)."""
    k1, c1, k2, c2 = (float(v) for v in to_si(x))
    return base.replace(K1=k1, C1=c1, K2=k2, C2=c2)


def design_dict(x) -> dict:
    """{"K1_N_per_mm": ..., "C1_Ns_per_mm": ..., ...} of one design."""
    return {k: float(v) for k, v in zip(DESIGN_KEYS, np.asarray(x, float))}


def design_from_dict(d: dict) -> np.ndarray:
    return np.array([float(d[k]) for k in DESIGN_KEYS])


# --------------------------------------------------------------------------- objectives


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

    The sweep's floor and cushion accelerations, with their sample stamps and the
    excitation-frequency track (what the simulator publishes), go through
    `seat_analysis.analysis.analyze_records` with the search band set to [f_low, f_high]
    and every other analysis setting at its default. NaN if no resonance is found."""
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


# --------------------------------------------------------------------------- evaluation


_BLAS_SETTERS: list | None = None


def _blas_setters() -> list:
    """openblas_set_num_threads_local of every OpenBLAS loaded (numpy's and scipy's)."""
    global _BLAS_SETTERS
    if _BLAS_SETTERS is None:
        import scipy.linalg  # noqa: F401  (make sure scipy's OpenBLAS is loaded too)

        _BLAS_SETTERS = []
        try:
            with open("/proc/self/maps") as fh:
                paths = sorted(
                    {
                        ln.split()[-1]
                        for ln in fh
                        if "openblas" in ln.lower() and ln.split()[-1].startswith("/")
                    }
                )
        except OSError:
            paths = []
        for p in paths:
            try:
                fn = ctypes.CDLL(p).openblas_set_num_threads_local
            except (OSError, AttributeError):
                continue
            fn.restype, fn.argtypes = ctypes.c_int, [ctypes.c_int]
            _BLAS_SETTERS.append(fn)
    return _BLAS_SETTERS


class single_threaded_blas:
    """Context manager: OpenBLAS on one thread, for the calling thread only.

    The GP's matrices are 10-200 wide; OpenBLAS's worker threads make such calls 10-20x
    slower on a 2-core machine (measured: five 24-sample GP fits 3.5 s -> 0.2 s). Uses the
    thread-local ``openblas_set_num_threads_local`` (OpenBLAS >= 0.3.27) of every OpenBLAS in
    /proc/self/maps; a no-op where that is unavailable. Nests.
    """

    def __enter__(self):
        self._restore = [(fn, fn(1)) for fn in _blas_setters()]
        return self

    def __exit__(self, *exc):
        for fn, prev in reversed(self._restore):
            fn(prev)
        return False


def _evaluate_in_worker(objectives: SeatObjectives, x) -> np.ndarray:
    return objectives.evaluate_one(x)


def _warm_up_worker() -> None:
    """Pool initializer: OpenBLAS on one thread in this single-threaded worker (two workers
    with two spinning BLAS threads each would fight over two cores), then one short sweep so
    that the numba caches and the analysis code are loaded before the first design."""
    from seat_analysis import analysis  # noqa: F401

    for fn in _blas_setters():
        fn(1)
    coulomb_objectives(SeatParams(), 0.5, 20.0, SweepSettings(100.0, 10.0, 2.0))


class TrueModelEvaluator:
    """Evaluates designs on the true model and counts the simulations.

    Linear modes: serial (0.4 ms per design; a process pool would cost more to start than
    it saves). Coulomb: a process pool of `workers` processes (spawn context, safe beside
    torch and ROS threads), started lazily on first use and kept for the evaluator's life.
    ``parallel`` overrides the choice (True: a pool whenever workers > 1, False: serial).
    The spawn start method re-imports the caller's main module in each worker: scripts need
    the ``if __name__ == "__main__":`` guard; without it the pool breaks and the evaluator
    falls back to serial evaluation with a RuntimeWarning (``pool_error`` says why).
    Use as a context manager (or call close()).
    """

    def __init__(self, objectives: SeatObjectives, workers: int = 2, parallel: bool | None = None):
        self.objectives = objectives
        self.workers = max(1, int(workers))
        self.parallel = parallel
        self.count = 0
        self.pool_error: str | None = None
        self._pool_done = 0
        self._pool: concurrent.futures.ProcessPoolExecutor | None = None

    @property
    def uses_pool(self) -> bool:
        wanted = (not self.objectives.linear) if self.parallel is None else self.parallel
        return wanted and self.workers > 1

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        if self._pool is not None:
            try:
                self._pool.shutdown(wait=True, cancel_futures=True)
            finally:
                self._pool = None

    def _get_pool(self):
        if self._pool is None:
            self._pool = concurrent.futures.ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=_warm_up_worker,
            )
        return self._pool

    def __call__(
        self,
        X,
        cancel: Callable[[], bool] | None = None,
        stage: str = "evaluation",
        progress: Callable[[int, int], None] | None = None,
    ) -> np.ndarray:
        """[TR, f_hz] per design, shape (n, 2). `cancel` is polled between designs."""
        X = np.atleast_2d(np.asarray(X, float))
        out = np.empty((len(X), 2))
        if len(X) == 0:
            return out
        if not self.uses_pool or self.pool_error is not None:
            return self._serial(X, out, cancel, stage, progress)
        try:
            return self._pooled(X, out, cancel, stage, progress)
        except concurrent.futures.process.BrokenProcessPool as exc:
            # typically a script without an `if __name__ == "__main__":` guard (the spawn
            # start method re-imports the main module); the designs are recomputed serially
            self.pool_error = f"process pool failed ({exc}); evaluating serially"
            warnings.warn(self.pool_error, RuntimeWarning, stacklevel=2)
            self.close()
            self.count -= int(self._pool_done)
            return self._serial(X, out, cancel, stage, progress)

    def _serial(self, X, out, cancel, stage, progress):
        for i, x in enumerate(X):
            if cancel is not None and cancel():
                raise OptimizationCancelled(stage, i)
            out[i] = self.objectives.evaluate_one(x)
            self.count += 1
            if progress is not None:
                progress(i + 1, len(X))
        return out

    def _pooled(self, X, out, cancel, stage, progress):
        pool = self._get_pool()
        futures = {pool.submit(_evaluate_in_worker, self.objectives, x): i for i, x in enumerate(X)}
        self._pool_done = 0
        try:
            pending = set(futures)
            while pending:
                finished, pending = concurrent.futures.wait(
                    pending, timeout=0.05, return_when=concurrent.futures.FIRST_COMPLETED
                )
                for fut in finished:
                    out[futures[fut]] = fut.result()
                    self._pool_done += 1
                    self.count += 1
                    if progress is not None:
                        progress(self._pool_done, len(X))
                if pending and cancel is not None and cancel():
                    raise OptimizationCancelled(stage, self._pool_done)
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise
        return out


# --------------------------------------------------------------------------- pymoo problems


class TrueModelProblem(Problem):
    """pymoo Problem on the true model. Linear modes: vectorised exact evaluation
    (`exact_objectives_batch`); coulomb: through a `TrueModelEvaluator`."""

    def __init__(
        self,
        space: DesignSpace,
        objectives: SeatObjectives,
        evaluator: TrueModelEvaluator | None = None,
    ):
        super().__init__(n_var=4, n_obj=2, xl=space.xl, xu=space.xu)
        self.objectives = objectives
        self.evaluator = evaluator
        self.n_evaluated = 0

    def _evaluate(self, X, out, *args, **kwargs):
        if self.objectives.linear:
            F = self.objectives.evaluate_batch_exact(X)
        else:
            ev = self.evaluator or TrueModelEvaluator(self.objectives, workers=1)
            F = ev(X)
        self.n_evaluated += len(X)
        out["F"] = F


class SurrogateProblem(Problem):
    """pymoo Problem on a surrogate: anything with predict(X (n, 4) paper units) -> (n, 2)."""

    def __init__(self, space: DesignSpace, surrogate):
        super().__init__(n_var=4, n_obj=2, xl=space.xl, xu=space.xu)
        self.surrogate = surrogate
        self.n_evaluated = 0

    def _evaluate(self, X, out, *args, **kwargs):
        self.n_evaluated += len(X)
        out["F"] = np.asarray(self.surrogate.predict(X), float)


# --------------------------------------------------------------------------- fronts


def non_dominated(F) -> np.ndarray:
    """Indices of the non-dominated rows of F (minimisation), duplicates kept once,
    sorted by the first objective."""
    F = np.asarray(F, float)
    ok = np.all(np.isfinite(F), axis=1)
    idx = np.flatnonzero(ok)
    keep = []
    for i in idx:
        le = np.all(F[idx] <= F[i], axis=1)
        lt = np.any(F[idx] < F[i], axis=1)
        if np.any(le & lt):
            continue
        if any(np.array_equal(F[i], F[j]) for j in keep):
            continue
        keep.append(i)
    keep = np.array(keep, dtype=int)
    return keep[np.argsort(F[keep, 0], kind="stable")] if len(keep) else keep


def spread_subset(F, k: int) -> np.ndarray:
    """Indices of at most k rows of a 2-objective front spread evenly along it (sorted by
    the first objective, equally spaced ranks, both extremes included)."""
    F = np.asarray(F, float)
    order = np.argsort(F[:, 0], kind="stable")
    if k <= 0 or k >= len(F):
        return order
    ranks = np.unique(np.round(np.linspace(0, len(F) - 1, k)).astype(int))
    return order[ranks]


def is_finite_objectives(F) -> bool:
    return bool(np.all(np.isfinite(np.asarray(F, float))))


def relative_error_pct(predicted, simulated) -> float:
    if not (math.isfinite(predicted) and math.isfinite(simulated)) or simulated == 0:
        return math.nan
    return 100.0 * abs(predicted - simulated) / abs(simulated)
