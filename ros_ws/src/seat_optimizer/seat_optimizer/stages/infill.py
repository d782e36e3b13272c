"""Stage infill: rounds of NSGA-II on the surrogate, the true model on part of its front,
those designs added to the training set, the surrogate refitted. Every simulated proposal
keeps the prediction of the surrogate that proposed it (the verified pool).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..fronts import spread_subset
from ..space import DesignSpace
from ..surrogates import Surrogate
from .context import RunContext
from .sample import Samples
from .search import Proposals, search, start_designs


@dataclass
class Pool:
    """Simulated proposals: designs X, predictions P of the surrogate that proposed them,
    true outputs F, and where each came from ("infill 1", ..., "verification").
    """

    X: list = field(default_factory=list)
    P: list = field(default_factory=list)
    F: list = field(default_factory=list)
    source: list = field(default_factory=list)

    def add(self, X, P, F, source: str) -> None:
        self.X.append(X)
        self.P.append(P)
        self.F.append(F)
        self.source += [source] * len(X)

    def __len__(self) -> int:
        return len(self.source)


@dataclass(frozen=True)
class InfillResult:
    model: Surrogate  # the final surrogate
    X_train: np.ndarray
    Y_train: np.ndarray
    pool: Pool
    log: list
    nsga_seconds: float


def dedupe(X_new, X_old, space: DesignSpace, tol: float = 1e-9) -> np.ndarray:
    """Rows of X_new that are not (within tol in unit coordinates) in X_old or earlier rows."""
    keep = []
    U_old = list(space.to_unit(X_old))
    for i, u in enumerate(space.to_unit(X_new)):
        if all(np.max(np.abs(u - v)) > tol for v in U_old):
            keep.append(i)
            U_old.append(u)
    return np.array(keep, dtype=int)


def infill_pick(ctx: RunContext, model: Surrogate, prop: Proposals) -> np.ndarray:
    """Which proposals a round simulates: spread evenly along the front, or (surrogates
    with a predictive sd) the most uncertain ones plus each objective's extreme.
    """
    k = ctx.config.infill_points
    rows = ctx.simulated_region(prop.P)
    F = prop.F[rows]
    if ctx.config.infill_selection == "uncertainty" and model.has_std and k < len(rows):
        _, sd = model.predict(prop.X[rows], return_std=True)
        score = (sd / np.maximum(sd.max(axis=0), 1e-300)).max(axis=1)
        ends = [int(np.argmin(F[:, j])) for j in range(F.shape[1])]
        rest = [i for i in np.argsort(-score, kind="stable") if i not in ends]
        return rows[np.array(list(dict.fromkeys(ends)) + rest)[:k]]
    return rows[spread_subset(F, k)]


def round_log(r: int, n_before: int, ok, P, Y, names) -> dict:
    """One round's entry of the result's `infill` list (errors of the proposing surrogate)."""
    err = np.abs(P[ok] - Y[ok]) / np.abs(Y[ok]) * 100 if np.any(ok) else None

    def per_output(fn):
        return None if err is None else {n: float(fn(err[:, j])) for j, n in enumerate(names)}

    return {
        "round": r + 1,
        "train_samples_before": n_before,
        "added": int(ok.sum()),
        "mean_relative_error_pct": per_output(np.mean),
        "max_relative_error_pct": per_output(np.max),
    }


def infill(ctx: RunContext, model: Surrogate, samples: Samples) -> InfillResult:
    cfg, tr = ctx.config, ctx.tracker
    t0 = time.perf_counter()
    t_nsga = 0.0
    X_train, Y_train = samples.X, samples.Y
    pool, log = Pool(), []
    n = ctx.n_runs
    for r in range(cfg.infill_rounds):
        prop = search(
            ctx,
            model,
            r,
            lambda g, f, r=r: tr.report("nsga2", g, (r + 0.9 * f) / n, key="optimize"),
            start_designs(ctx, X_train, Y_train),
        )
        t_nsga += prop.seconds
        pick = infill_pick(ctx, model, prop)
        pick = pick[dedupe(prop.X[pick], X_train, ctx.problem.space)]
        Xn, Pn = prop.X[pick], prop.P[pick]
        Yn = ctx.evaluate(
            Xn,
            ctx.cancel,
            "infill",
            lambda i, m, r=r: tr.report("infill", i, (r + 0.9 + 0.1 * i / m) / n, key="optimize"),
        )
        ctx.counts["infill"] += len(Xn)
        ok = np.all(np.isfinite(Yn), axis=1)
        log.append(round_log(r, len(X_train), ok, Pn, Yn, ctx.problem.output_names))
        X_train = np.vstack([X_train, Xn[ok]])
        Y_train = np.vstack([Y_train, Yn[ok]])
        if cfg.front_pool == "all_verified":
            pool.add(Xn[ok], Pn[ok], Yn[ok], f"infill {r + 1}")
        model = ctx.fit_surrogate(X_train, Y_train, r + 1)
    ctx.timing["infill"] = time.perf_counter() - t0 - t_nsga
    return InfillResult(model, X_train, Y_train, pool, log, t_nsga)
