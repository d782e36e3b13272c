"""Stage sample: the baseline design, the Latin-hypercube training samples and the hold-out
set (an independent LHS), all simulated on the true model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .context import RunContext


@dataclass(frozen=True)
class Samples:
    """x_base / F_base: the baseline design and its outputs; X, Y: the LHS samples with
    finite outputs (the training set); X_hold, Y_hold: the usable hold-out designs.
    """

    x_base: np.ndarray
    F_base: np.ndarray
    X: np.ndarray
    Y: np.ndarray
    X_hold: np.ndarray
    Y_hold: np.ndarray


def _finite(Y) -> np.ndarray:
    return np.all(np.isfinite(Y), axis=1)


def sample(ctx: RunContext) -> Samples:
    cfg, space, tr = ctx.config, ctx.problem.space, ctx.tracker
    with ctx.timed("baseline"):
        x_base = ctx.problem.baseline_design()
        F_base = ctx.evaluate(x_base[None], ctx.cancel, "baseline")[0]
        ctx.baseline_objectives = F_base[: ctx.problem.n_obj]
        ctx.counts["baseline"] = 1
    tr.finish("baseline")

    with ctx.timed("sampling"):
        X = space.latin_hypercube(cfg.samples, np.random.default_rng(ctx.seeds.lhs))
        Y = ctx.evaluate(X, ctx.cancel, "sampling", lambda i, n: tr.report("sampling", i, i / n))
        ctx.counts["samples"] = len(X)
        good = _finite(Y)
        if np.count_nonzero(good) < max(4, cfg.cv_folds if cfg.cv_repeats else 0):
            raise ValueError(
                f"only {np.count_nonzero(good)} of {len(X)} sampled designs "
                f"{ctx.problem.invalid_hint}"
            )
    tr.finish("sampling")

    with ctx.timed("holdout"):
        n_out = len(ctx.problem.outputs)
        X_h, Y_h = np.zeros((0, space.n_var)), np.zeros((0, n_out))
        if cfg.holdout_samples:
            X_h = space.latin_hypercube(
                cfg.holdout_samples, np.random.default_rng(ctx.seeds.holdout)
            )
            Y_h = ctx.evaluate(
                X_h, ctx.cancel, "holdout", lambda i, n: tr.report("holdout", i, i / n)
            )
            ctx.counts["holdout"] = len(X_h)
            ok = _finite(Y_h)
            X_h, Y_h = X_h[ok], Y_h[ok]
    tr.finish("holdout")
    return Samples(x_base, F_base, X[good], Y[good], X_h, Y_h)
