"""Stage assess: the surrogate to optimise on, fitted on the samples, and its accuracy
(repeated k-fold CV on the samples, the hold-out set), by the surrogate's `assess`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..surrogates import AssessPlan, Surrogate
from ..surrogates.trend import trend_scale
from .context import RunContext
from .sample import Samples


@dataclass(frozen=True)
class Assessment:
    model: Surrogate
    accuracy: dict  # {"cv", "holdout", "final_holdout", "train"}


def assess(ctx: RunContext, samples: Samples) -> Assessment:
    cfg = ctx.config
    with ctx.timed("surrogate"):
        cols = ctx.modelled  # the closed-form outputs are not the surrogate's to model
        Y, Y_hold = samples.Y[:, cols], samples.Y_hold[:, cols]
        scale = scale_hold = None
        if len(trend := ctx.trend_columns):  # the ratios to the trend are what is modelled
            scale, Y = trend_scale(Y, ctx.trend_of(samples.X), trend)
            if len(Y_hold):
                scale_hold, Y_hold = trend_scale(Y_hold, ctx.trend_of(samples.X_hold), trend)
        plan = AssessPlan(
            cfg.accuracy_seeds,
            cfg.cv_folds,
            cfg.cv_repeats,
            np.random.default_rng(ctx.seeds.cv),
            samples.X_hold,
            Y_hold,
            [ctx.problem.output_names[j] for j in cols],
            scale,
            scale_hold,
        )
        model, accuracy = ctx.surrogate.assess(
            cfg,
            ctx.problem.space.bounds,
            samples.X,
            Y,
            ctx.seeds.surrogate_seed(ctx.surrogate),
            plan,
            lambda stage, gen, frac: ctx.tracker.report(stage, gen, frac, key="surrogate"),
            ctx.cancel,
        )
    ctx.tracker.finish("surrogate")
    return Assessment(ctx.with_closed_forms(ctx.with_trend(model)), accuracy)
