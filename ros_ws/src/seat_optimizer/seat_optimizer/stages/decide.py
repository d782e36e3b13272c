"""Stage decide: the front of the verified designs, the decision rule's design on it, and
the baselines it is compared with (the base seat, the best LHS sample).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..fronts import relative_error_pct
from ..space import design_dict, design_si
from .context import RunContext
from .sample import Samples
from .verify import Verified


@dataclass(frozen=True)
class Decision:
    front: np.ndarray  # rows of the verified designs on the feasible non-dominated front
    index: int  # the selected row (-1: none)
    selected: dict | None
    baseline: dict


def reduction_pct(names, before, after) -> dict:
    """Percent reduction of each objective from `before` to `after`."""
    return {
        name: (100.0 * (before[j] - after[j]) / before[j] if before[j] else math.nan)
        for j, name in enumerate(names)
    }


def choose(ctx: RunContext, verified: Verified, front: np.ndarray) -> int:
    """The selected row: the predicted front's choice, or the rule's pick among the front
    designs of the final verification (proposed by the final surrogate, so their prediction
    errors are out-of-sample); if none of them is on the front, among the whole front.
    """
    if verified.chosen is not None:
        return verified.chosen
    if not len(front):
        return -1
    cand = front[front >= verified.n_prev]
    if len(cand) == 0:
        cand = front
    F = verified.F[:, : ctx.problem.n_obj]
    return int(cand[ctx.select(F[cand])])


def decide(ctx: RunContext, samples: Samples, verified: Verified) -> Decision:
    cfg, problem = ctx.config, ctx.problem
    names = problem.output_names
    objectives = names[: problem.n_obj]
    with ctx.timed("decision"):
        front = problem.front(verified.F)
        iv = choose(ctx, verified, front)
        selected = None
        if iv >= 0:
            pred, sim = verified.P[iv], verified.F[iv]
            selected = {
                "params": design_dict(verified.X[iv]),
                "params_si": design_si(verified.X[iv]),
                "predicted": dict(zip(names, pred)),
                "simulated": dict(zip(names, sim)),
                "relative_error_pct": {
                    n: relative_error_pct(p, s) for n, p, s in zip(names, pred, sim)
                },
                "rule": ctx.decision_rule,
                "decided_on": cfg.decide_on,
                "on_verified_front": bool(iv in front),
                "source": verified.source[iv],
            }
        samp_front = problem.front(samples.Y)
        best = None
        if len(samp_front):
            Fs = samples.Y[samp_front, : problem.n_obj]
            best = int(samp_front[ctx.select(Fs)])
        baseline = {
            "params": design_dict(samples.x_base),
            **dict(zip(names, samples.F_base)),
            "description": "the base seat (default: the calibrated default seat)",
            "best_sample": None
            if best is None
            else {"params": design_dict(samples.X[best]), **dict(zip(names, samples.Y[best]))},
        }
        if selected is not None:
            sim = verified.F[iv]
            baseline["reduction_pct"] = {
                "vs_baseline": reduction_pct(objectives, samples.F_base, sim)
            }
            if best is not None:
                baseline["reduction_pct"]["vs_best_sample"] = reduction_pct(
                    objectives, samples.Y[best], sim
                )
    return Decision(front, iv, selected, baseline)
