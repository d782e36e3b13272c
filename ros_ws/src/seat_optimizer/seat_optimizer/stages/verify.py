"""Stage verify: the true model on part of the final predicted front (spread evenly along
it, plus the predicted front's choice when the rule decides on predictions), joined to the
pool of designs simulated in the infill rounds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..fronts import spread_subset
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


def verify(ctx: RunContext, proposals: Proposals, pool: Pool) -> Verified:
    cfg = ctx.config
    with ctx.timed("verification"):
        rows = ctx.simulated_region(proposals.P)
        pick = rows[spread_subset(proposals.F[rows], cfg.verify_points)]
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
