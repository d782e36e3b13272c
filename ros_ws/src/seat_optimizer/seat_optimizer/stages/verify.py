"""Stage verify: the true model on part of the final predicted front (spread evenly along
it, or the decision rule's design and those predicted to add the most hypervolume to the
designs verified before, plus the predicted front's choice when the rule decides on
predictions), joined to the pool of designs simulated in the infill rounds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..fronts import hypervolume_subset, spread_subset
from .context import RunContext
from .infill import Pool
from .search import Proposals


@dataclass(frozen=True)
class Verified:
    """Every verified design: X, the proposing surrogate's predictions P, the true outputs
    F, the source of each; the final verification is the rows from n_prev on (F_final);
    chosen: the row of the predicted front's choice (decide_on predicted), else None.
    """

    X: np.ndarray
    P: np.ndarray
    F: np.ndarray
    source: list
    n_prev: int
    F_final: np.ndarray
    chosen: int | None


def verify_pick(ctx: RunContext, proposals: Proposals, pool: Pool) -> np.ndarray:
    """Rows of the final predicted front to simulate: verify_points of the simulated region
    spread evenly, or (verify_selection = hypervolume, with the base seat's objectives as
    the reference point) the decision rule's design on it, then those adding the most
    predicted hypervolume to it and the feasible front of the pool, then evenly spread ones
    for what is left.
    """
    k = ctx.config.verify_points
    rows = ctx.simulated_region(proposals.P)
    F = proposals.F[rows]
    ref = ctx.baseline_objectives
    hv_ok = ref is not None and bool(np.all(np.isfinite(ref)))
    if ctx.config.verify_selection != "hypervolume" or not hv_ok or k <= 0 or k >= len(rows):
        return rows[spread_subset(F, k)]
    base = None
    if len(pool):
        Y = np.vstack(pool.F)
        base = Y[ctx.problem.front(Y), : ctx.problem.n_obj]
    first = int(ctx.select(F))  # the rule's design on the predicted front, verified first
    base = F[[first]] if base is None else np.vstack([base, F[[first]]])
    pick = [first, *hypervolume_subset(F, k - 1, ref, base)]  # first adds nothing twice
    rest = np.setdiff1d(np.arange(len(rows)), pick)
    if len(pick) < k and len(rest):
        pick += list(rest[spread_subset(F[rest], k - len(pick))])
    return rows[np.sort(np.array(pick, dtype=int))]


def verify(ctx: RunContext, proposals: Proposals, pool: Pool) -> Verified:
    cfg = ctx.config
    with ctx.timed("verification"):
        pick = verify_pick(ctx, proposals, pool)
        chosen = None
        if cfg.decide_on == "predicted" and len(proposals.F):
            choice = ctx.select(proposals.F)
            if choice not in pick:
                pick = np.append(pick, choice)
            chosen = len(pool) + int(np.flatnonzero(pick == choice)[0])
        F_final = ctx.evaluate(
            proposals.X[pick],
            ctx.cancel,
            "verification",
            lambda i, n: ctx.tracker.report("verification", i, i / n),
        )
        ctx.counts["verification"] = len(pick)
        verified = Verified(
            np.vstack(pool.X + [proposals.X[pick]]),
            np.vstack(pool.P + [proposals.P[pick]]),
            np.vstack(pool.F + [F_final]),
            pool.source + ["verification"] * len(pick),
            len(pool),
            F_final,
            chosen,
        )
    ctx.tracker.finish("verification")
    return verified
