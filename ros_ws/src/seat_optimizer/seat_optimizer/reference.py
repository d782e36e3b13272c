"""A reference front shown to be near the true Pareto front of a two-objective problem.

For a problem with a cheap true model (the bench's; docs/optimizer.md, "The comfort bench's
reference front"):

1. NSGA-II directly on the true model with an archive of every design it evaluated; the
   hypervolume of the archive's feasible non-dominated set is recorded at growing budgets
   (`checkpoints`, generations);
2. an epsilon-constraint polish in passes: for levels spread over each objective's range on
   the front, minimise one objective subject to the other at most the level and every
   constraint met (SLSQP on the true model in unit coordinates, forward-difference
   gradients), from the front design that best meets the level; every design the polish
   evaluates joins the archive. Each pass has twice the levels of the one before: a finite
   front's hypervolume falls short of the continuous front's by its staircase's gaps, which
   halve with each doubling, so the passes' gains say how close the front is (they level
   off; the last gain is about what is left).

Every design counted here was evaluated on the true model; nothing is predicted.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize

from .cancel import Cancel, check_cancel
from .fronts import hypervolume, spread_subset
from .nsga import TrueModelProblem, _nsga2
from .problems import Problem

FD_STEP = 1e-6  # forward-difference step in unit coordinates (the true model is smooth to
# ~1e-10: its equivalent linearisation is solved to xtol 1e-10)


@dataclass
class Archive:
    """Every design evaluated on the true model (X paper units, Y the problem's outputs)."""

    X: list = field(default_factory=list)
    Y: list = field(default_factory=list)

    def add(self, X, Y) -> None:
        X, Y = np.atleast_2d(np.asarray(X, float)), np.atleast_2d(np.asarray(Y, float))
        self.X.extend(X)
        self.Y.extend(Y)

    def __len__(self) -> int:
        return len(self.X)

    def front(self, problem: Problem) -> tuple[np.ndarray, np.ndarray]:
        """(X, Y) of the feasible non-dominated designs, sorted by the first objective."""
        if not self.X:
            return np.zeros((0, problem.space.n_var)), np.zeros((0, len(problem.outputs)))
        X, Y = np.array(self.X), np.array(self.Y)
        keep = np.flatnonzero(problem.feasible(Y))
        if problem.n_obj != 2 or not len(keep):
            idx = keep[problem.front(Y[keep])]
            return X[idx], Y[idx]
        # two objectives, ~10^5 designs: one sweep in (f1, f2) order keeps a design when its
        # f2 is below every earlier one's (problem.front's set and order, duplicates once)
        F = Y[keep, :2]
        order = np.lexsort((F[:, 1], F[:, 0]))
        best = np.r_[np.inf, np.minimum.accumulate(F[order, 1])[:-1]]
        idx = keep[order[F[order, 1] < best]]
        return X[idx], Y[idx]


class _ArchivingProblem(TrueModelProblem):
    def __init__(self, problem: Problem, archive: Archive):
        super().__init__(problem)
        self.archive = archive

    def _outputs(self, X) -> np.ndarray:
        P = super()._outputs(X)
        self.archive.add(X, P)
        return P


def baseline_hypervolume(F_base) -> Callable[[np.ndarray], float]:
    """HV of objective rows as the pipeline reports it: divided by the base seat's, the
    reference point at the base seat (stages/hypervolume.py).
    """
    F_base = np.asarray(F_base, float)

    def hv(F) -> float:
        F = np.atleast_2d(np.asarray(F, float))
        if not len(F):
            return 0.0
        return hypervolume(F[:, : len(F_base)], F_base, np.zeros(len(F_base)), F_base)

    return hv


@dataclass
class ReferenceFront:
    """The result: the front (X, Y), the archive, and the convergence record: `nsga` =
    [(generation, evaluations, HV)], `passes` = [(pass, evaluations, HV, improved levels)].
    """

    X: np.ndarray
    Y: np.ndarray
    archive: Archive
    nsga: list
    passes: list
    seconds: float


def nsga_archive(
    problem: Problem,
    nsga: dict,
    seed: int,
    checkpoints,
    hv: Callable,
    archive: Archive | None = None,
    cancel: Cancel | None = None,
    log: Callable[[str], None] | None = None,
) -> tuple[Archive, list]:
    """NSGA-II on the true model for max(checkpoints) generations; the archive's front HV at
    each checkpoint generation: [(generation, evaluations, HV)].
    """
    archive = archive if archive is not None else Archive()
    pp = _ArchivingProblem(problem, archive)
    algo = _nsga2(nsga)
    last = max(checkpoints)
    algo.setup(pp, termination=("n_gen", last), seed=int(seed), verbose=False)
    record, gen = [], 0
    while algo.has_next():
        check_cancel(cancel, "reference", gen)
        algo.next()
        gen += 1
        if gen in checkpoints:
            _, Y = archive.front(problem)
            record.append((gen, len(archive), hv(Y)))
            if log:
                n, v = len(archive), record[-1][2]
                log(f"    NSGA-II generation {gen}: {n} evaluations, HV {v:.6f}")
    return archive, record


class _Cached:
    """The true model on unit coordinates, each design evaluated once (and archived)."""

    def __init__(self, problem: Problem, archive: Archive):
        self.problem, self.archive = problem, archive
        self.memo: dict[bytes, np.ndarray] = {}

    def __call__(self, u) -> np.ndarray:
        u = np.clip(np.asarray(u, float), 0.0, 1.0)
        key = u.tobytes()
        y = self.memo.get(key)
        if y is None:
            x = self.problem.space.from_unit(u)
            y = np.asarray(self.problem.evaluate(x), float)
            self.memo[key] = y
            self.archive.add(x, y)
        return y

    def jacobian(self, u) -> np.ndarray:
        """(n_outputs, n_var) forward differences (backward at the upper bound)."""
        u = np.clip(np.asarray(u, float), 0.0, 1.0)
        y0 = self(u)
        J = np.empty((len(y0), len(u)))
        for i in range(len(u)):
            h = FD_STEP if u[i] + FD_STEP <= 1.0 else -FD_STEP
            e = u.copy()
            e[i] += h
            J[:, i] = (self(e) - y0) / h
        return J


def epsilon_constraint(
    problem: Problem, f: _Cached, u0, minimise: int, bounded: int, level: float, max_iter: int
):
    """min objective `minimise` s.t. objective `bounded` <= level and every constraint met
    (SLSQP from u0); -> the unit design it ends at.
    """
    names = problem.output_names
    y0 = f(u0)
    s_min = max(abs(y0[minimise]), 1e-12)
    s_lev = max(abs(level), 1e-12)
    cols = [names.index(c.quantity.name) for c in problem.constraints]
    scales = [max(abs(c.limit), 1e-12) for c in problem.constraints]
    signs = [1.0 if c.sense == ">=" else -1.0 for c in problem.constraints]

    def g(u):  # >= 0 where met (SLSQP's convention)
        y = f(u)
        lim = [
            s * (y[j] - c.limit) / sc
            for s, j, c, sc in zip(signs, cols, problem.constraints, scales)
        ]
        return np.array([(level - y[bounded]) / s_lev, *lim])

    def g_jac(u):
        J = f.jacobian(u)
        rows = [-J[bounded] / s_lev] + [s * J[j] / sc for s, j, sc in zip(signs, cols, scales)]
        return np.array(rows)

    res = scipy.optimize.minimize(
        lambda u: f(u)[minimise] / s_min,
        np.asarray(u0, float),
        jac=lambda u: f.jacobian(u)[minimise] / s_min,
        bounds=[(0.0, 1.0)] * len(u0),
        constraints=[{"type": "ineq", "fun": g, "jac": g_jac}],
        method="SLSQP",
        options={"maxiter": max_iter, "ftol": 1e-9},
    )
    return np.clip(res.x, 0.0, 1.0)


def polish(
    problem: Problem,
    archive: Archive,
    levels: int,
    hv: Callable,
    upper=None,
    max_iter: int = 40,
    cancel: Cancel | None = None,
) -> tuple[int, float]:
    """One epsilon-constraint pass: `levels` levels of each objective over its range on the
    archive's front (capped at `upper`, e.g. the base seat's objectives: beyond it adds no
    hypervolume); -> (levels whose solution improved on the start, HV after the pass).
    """
    assert problem.n_obj == 2, "the epsilon-constraint polish is for two objectives"
    f = _Cached(problem, archive)
    X0, Y0 = archive.front(problem)
    improved = 0
    if not len(X0):
        return 0, hv(Y0)
    for minimise, bounded in ((0, 1), (1, 0)):
        lo = Y0[:, bounded].min()
        hi = Y0[:, bounded].max()
        if upper is not None:
            hi = min(hi, float(upper[bounded]))
        if not hi > lo:
            continue
        for level in np.linspace(lo, hi, levels):
            check_cancel(cancel, "reference", improved)
            ok = Y0[:, bounded] <= level
            i = int(np.flatnonzero(ok)[np.argmin(Y0[ok, minimise])])
            before = Y0[i, minimise]
            u = epsilon_constraint(
                problem, f, problem.space.to_unit(X0[i]), minimise, bounded, level, max_iter
            )
            y = f(u)
            if (
                problem.feasible(y[None])[0]
                and y[bounded] <= level * (1 + 1e-9)
                and y[minimise] < before * (1 - 1e-9)
            ):
                improved += 1
    _, Y = archive.front(problem)
    return improved, hv(Y)


def densify(
    problem: Problem, archive: Archive, points: int, per_gap: int, hv: Callable, upper=None
):
    """`points` designs spread along the archive's front (within `upper` where given, and
    one beyond it at each end), and between each two neighbours among them `per_gap`
    designs interpolated in unit coordinates, evaluated on the true model: on a smooth
    Pareto set they lie (nearly) on the front and fill the staircase's gaps at one
    evaluation each. -> (designs evaluated, HV after).
    """
    X, Y = archive.front(problem)
    if len(X) < 2:
        return 0, hv(Y)
    if upper is not None:
        inside = np.all(Y[:, : len(upper)] <= np.asarray(upper, float), axis=1)
        lo, hi = np.flatnonzero(inside)[[0, -1]] if inside.any() else (0, len(X) - 1)
        X, Y = X[max(lo - 1, 0) : hi + 2], Y[max(lo - 1, 0) : hi + 2]
    X = X[np.sort(spread_subset(Y[:, :2], points))]
    U = problem.space.to_unit(X)
    t = np.arange(1, per_gap + 1) / (per_gap + 1)
    new = (U[:-1, None, :] * (1 - t)[None, :, None] + U[1:, None, :] * t[None, :, None]).reshape(
        -1, U.shape[1]
    )
    if len(new):
        Xn = problem.space.from_unit(new)
        archive.add(Xn, np.array([problem.evaluate(x) for x in Xn]))
    _, Y = archive.front(problem)
    return len(new), hv(Y)


def _gain(now: float, last: float) -> str:
    return f"{100 * (now / last - 1):+.4f} %" if last > 0 else "from 0"


def reference_front(
    problem: Problem,
    nsga: dict,
    seed: int,
    checkpoints,
    F_base,
    levels: int = 25,
    passes: int = 2,
    tol: float = 5e-4,
    densify_rounds: int = 3,
    extra=(),
    cancel: Cancel | None = None,
    log: Callable[[str], None] | None = None,
) -> ReferenceFront:
    """NSGA-II with an archive (HV at `checkpoints`), then up to `passes` polish passes,
    `levels` per objective in the first, twice as many in each next one (warm-started from
    the front so far; stops when a pass gains less than `tol` relative HV), then
    `densify_rounds` rounds of `densify`. `extra`: (X, Y) pairs of designs
    already evaluated on the true model (e.g. every pipeline's verified designs) joined
    to the archive before polishing.
    """
    t0 = time.perf_counter()
    hv = baseline_hypervolume(F_base)
    archive, rec = nsga_archive(problem, nsga, seed, checkpoints, hv, cancel=cancel, log=log)
    for X, Y in extra:
        archive.add(X, Y)
    _, Y = archive.front(problem)
    last = hv(Y)
    rows: list[tuple] = [(0, len(archive), last, 0)]
    if log:
        log(f"    with the extra designs: {len(archive)} evaluations, HV {last:.6f}")
    upper = np.asarray(F_base, float)[: problem.n_obj]
    for p in range(1, passes + 1):
        n = levels * 2 ** (p - 1)  # each pass twice as dense: the staircase's gaps halve
        improved, now = polish(problem, archive, n, hv, upper, cancel=cancel)
        rows.append((p, len(archive), now, improved))
        if log:
            log(
                f"    polish pass {p}: {n} levels per objective, {improved} of {2 * n} "
                f"improved, {len(archive)} evaluations, HV {now:.6f} "
                f"({_gain(now, last)})"
            )
        done = now <= last * (1 + tol)
        last = now
        if done:
            break
    for d in range(1, densify_rounds + 1):
        n_new, now = densify(problem, archive, 100 * 4 ** (d - 1), 3, hv, upper)
        rows.append((f"densify {d}", len(archive), now, n_new))
        if log:
            log(
                f"    densify {d}: 3 designs between each two of {100 * 4 ** (d - 1)} spread "
                f"along the front ({n_new}), "
                f"{len(archive)} evaluations, HV {now:.6f} ({_gain(now, last)})"
            )
        last = now
    X, Y = archive.front(problem)
    return ReferenceFront(X, Y, archive, rec, rows, time.perf_counter() - t0)


def dominated_share(F_ref, F, hv: Callable) -> float:
    """How much hypervolume front F adds to F_ref, relative: HV(F_ref + F) / HV(F_ref) - 1
    (0: F adds nothing; the reference is not dominated anywhere by F).
    """
    base = hv(F_ref)
    both = np.vstack([np.atleast_2d(F_ref), np.atleast_2d(F)]) if len(F) else F_ref
    return hv(both) / base - 1.0 if base > 0 else math.nan
