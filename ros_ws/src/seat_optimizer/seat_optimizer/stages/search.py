"""NSGA-II on the surrogate: the designs it proposes (each infill round and the final run);
with front_region improving only designs predicted to improve on the base seat in every
objective (the whole front when none is); with nsga_start front each run starts from the
simulated front designs.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..fronts import spread_subset
from ..nsga import SurrogateProblem, nsga_settings, run_nsga2
from ..surrogates import Surrogate
from .context import RunContext


@dataclass(frozen=True)
class Proposals:
    """X: the predicted front (sorted by the first objective); F: the objectives NSGA-II
    ranked it by (the predictions, or their pessimistic side with surrogate_sd_penalty);
    P: the predicted outputs (objectives, then constrained quantities); SD: their
    predictive sds (None without); seconds of NSGA-II.
    """

    X: np.ndarray
    F: np.ndarray
    P: np.ndarray
    seconds: float
    SD: np.ndarray | None = None


def start_designs(ctx: RunContext, X, Y) -> np.ndarray | None:
    """With nsga_start = front: the simulated designs (X, true outputs Y) on the feasible
    non-dominated front, in the searched region, at most half the run's population (spread
    evenly); an NSGA-II run on the surrogate starts from them. None with random.
    """
    if ctx.config.nsga_start != "front" or not len(X):
        return None
    Y = np.asarray(Y, float)
    idx = ctx.problem.front(Y)
    idx = idx[ctx.simulated_region(Y[idx])] if len(idx) else idx
    k = max(1, ctx.config.nsga_population // 2)
    idx = idx[spread_subset(Y[idx, : ctx.problem.n_obj], k)] if len(idx) > k else idx
    return np.asarray(X, float)[idx]


def search(
    ctx: RunContext,
    model: Surrogate,
    run: int,
    progress: Callable[[int, float], None] | None = None,
    start=None,
) -> Proposals:
    """NSGA-II run number `run` (its own seed) on `model`; the last run (the one the
    verification picks from) with nsga_final_population when that is set; the initial
    population random with `start` designs first.
    """
    t0 = time.perf_counter()
    final = ctx.config.nsga_final_population if run == ctx.n_runs - 1 else 0
    caps = None
    if ctx.config.front_region == "improving" and ctx.baseline_objectives is not None:
        caps = np.asarray(ctx.baseline_objectives, float)

    def nsga(caps):
        return run_nsga2(
            SurrogateProblem(ctx.problem, model, ctx.config.surrogate_sd_penalty, caps),
            nsga_settings(ctx.config, final or None),
            ctx.seeds.nsga[run],
            "nsga2",
            progress,
            ctx.cancel,
            start,
        )

    X, F = nsga(caps)
    if caps is not None and not len(X):  # nothing predicted to improve: the whole front
        X, F = nsga(None)
    SD = None
    if model.has_std and len(X):
        P, SD = (np.asarray(a, float) for a in model.predict(X, return_std=True))
    else:
        P = (
            np.asarray(model.predict(X), float)
            if len(X)
            else np.zeros((0, len(ctx.problem.outputs)))
        )
    return Proposals(X, F, P, time.perf_counter() - t0, SD)


def final_search(
    ctx: RunContext, model: Surrogate, infill_seconds: float = 0.0, start=None
) -> Proposals:
    """The last NSGA-II run, on the final surrogate (timing "nsga2" = all runs)."""
    n = ctx.n_runs
    prop = search(
        ctx,
        model,
        n - 1,
        lambda g, f: ctx.tracker.report("nsga2", g, (n - 1 + f) / n, key="optimize"),
        start,
    )
    ctx.timing["nsga2"] = infill_seconds + prop.seconds
    ctx.tracker.finish("optimize")
    return prop
