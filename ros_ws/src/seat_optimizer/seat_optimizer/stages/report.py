"""Stage report: the result JSON (INTERFACES.md schema plus extras, docs/optimizer.md)."""

from __future__ import annotations

import math

import numpy as np

from seat_common.jsonable import jsonable

from ..fronts import relative_error_pct
from ..space import design_dict
from ..surrogates.metrics import output_metrics
from .assess import Assessment
from .context import RunContext
from .decide import Decision
from .infill import InfillResult
from .sample import Samples
from .search import Proposals
from .verify import Verified


def design_rows(names, X, F, P=None) -> list[dict]:
    """One row per design: its parameters, its outputs F (and predictions P with their
    relative errors in percent).
    """
    rows = []
    for i in range(len(X)):
        r = design_dict(X[i])
        r.update({n: float(F[i, j]) for j, n in enumerate(names)})
        if P is not None:
            r.update({f"{n}_predicted": float(P[i, j]) for j, n in enumerate(names)})
            r.update(
                {
                    f"{n}_error_pct": relative_error_pct(P[i, j], F[i, j])
                    for j, n in enumerate(names)
                }
            )
        rows.append(r)
    return rows


def surrogate_report(
    ctx: RunContext, samples: Samples, assessment: Assessment, grown: InfillResult
) -> dict:
    """The `surrogate` block: headline accuracy (hold-out, else CV, else the model's own
    figures), every figure behind it, and the final (post-infill) model on the hold-out.
    """
    cfg, cols = ctx.config, ctx.modelled  # closed-form outputs: exact, not modelled
    names = [ctx.problem.output_names[j] for j in cols]
    acc = assessment.accuracy
    final_hold = None
    if len(samples.X_hold):
        P_hold = grown.model.predict(samples.X_hold)[:, cols]
        final_hold = output_metrics(samples.Y_hold[:, cols], P_hold, names)
    if acc["holdout"]:
        headline, source = acc["holdout"], "holdout"
    elif acc["cv"]:
        headline, source = acc["cv"], "cv"
    else:
        headline = acc["final_holdout"] or acc["train"]
        source = "initial_model_holdout" if acc["final_holdout"] else "train"
    if source in ("holdout", "cv"):
        source += (
            f": mean and sd over {cfg.accuracy_seeds} independent training runs "
            f"on the {len(samples.X)} samples"
        )
    out = {
        "model": cfg.surrogate,
        **{n: headline[n] for n in names},
        "source": source,
        "cv": None
        if acc["cv"] is None
        else {**acc["cv"], "folds": cfg.cv_folds, "repeats": cfg.cv_repeats},
        "holdout": None if acc["holdout"] is None else {**acc["holdout"], "n": len(samples.X_hold)},
        "train": acc["train"],
        "initial_model_holdout": acc["final_holdout"],
        "final_model": {
            "train_samples": len(grown.X_train),
            "holdout": final_hold,
            "fitted": grown.model.fitted_info(),
        },
        "r2": r2_table(acc, final_hold, names),
        "fitted": assessment.model.fitted_info(),
    }
    out.update(ctx.surrogate.describe(cfg, ctx.problem.space.n_var, len(names)))
    exact = [ctx.problem.output_names[j] for j in ctx.exact_outputs]
    if exact:
        out["closed_form"] = exact  # computed by the problem on every design, not modelled
    if len(ctx.trend_columns):  # modelled as ratios to the problem's physical trend
        out["trend"] = [names[c] for c in ctx.trend_columns]
    return out


def r2_table(acc: dict, final_hold: dict | None, names) -> dict:
    """R^2 per output on the training samples next to the out-of-sample figures: CV and
    hold-out (means over the accuracy runs), the hold-out of the model optimised on, and
    that of the final (post-infill) model.
    """

    def r2(block, name):
        return None if not block else block[name]["r2"]

    return {
        n: {
            "train": r2(acc["train"], n),
            "cv": r2(acc["cv"], n),
            "holdout": r2(acc["holdout"], n),
            "model_holdout": r2(acc["final_holdout"], n),
            "final_model_holdout": r2(final_hold, n),
        }
        for n in names
    }


R2_WARN = 0.5  # out-of-sample R^2 below this: the surrogate is not trusted
SELECTED_ERROR_WARN_PCT = 5.0  # the selected design's prediction error


def judge(
    ctx: RunContext, surrogate: dict, selected: dict | None, predicted, front_size, positive
) -> list:
    """One-line reasons why the result is doubtful (empty: none found); `positive`: per
    output, whether every training sample of it is positive (a prediction <= 0 of such an
    output is non-physical).
    """
    names, out = ctx.problem.output_names, []
    for n, row in surrogate["r2"].items():
        kind = next((k for k in ("model_holdout", "holdout", "cv") if row[k] is not None), None)
        oos = None if kind is None else row[kind]
        if oos is not None and not oos >= R2_WARN:
            kind = "cross-validated" if kind == "cv" else "hold-out"
            out.append(
                f"surrogate: {kind} R^2 of {n} is {oos:.2f} (train {row['train']:.2f}): its "
                "predictions are not to be trusted away from the simulated designs"
            )
    if selected is not None:
        for n, e in selected["relative_error_pct"].items():
            if e is not None and math.isfinite(e) and e > SELECTED_ERROR_WARN_PCT:
                out.append(
                    f"selected design: predicted {n} is {e:.1f} % off its simulation "
                    f"(more than {SELECTED_ERROR_WARN_PCT:g} %)"
                )
    P = np.asarray(predicted, float).reshape(-1, len(names))
    for j, n in enumerate(names):
        bad = int(np.count_nonzero(P[:, j] <= 0))
        if bad and positive[j]:
            out.append(f"predicted front: {bad} designs with {n} <= 0 predicted (non-physical)")
    if ctx.problem.n_obj > 1 and front_size < 3:
        out.append(f"front: only {front_size} verified non-dominated designs")
    return out


def simulation_counts(ctx: RunContext) -> dict:
    c = dict(ctx.counts)
    c["optimization_total"] = c["samples"] + c["infill"] + c["verification"]
    c["all"] = sum(c[k] for k in ("baseline", "samples", "holdout", "infill", "verification"))
    c["scenarios_per_design"] = ctx.problem.scenarios_per_design
    c["parallel"] = ctx.evaluate.describe()
    return c


def report(
    ctx: RunContext,
    samples: Samples,
    assessment: Assessment,
    grown: InfillResult,
    proposals: Proposals,
    verified: Verified,
    decision: Decision,
    hv: dict,
) -> dict:
    """The result as plain JSON data (NaN -> null)."""
    names = ctx.problem.output_names
    front = decision.front
    rows = design_rows(names, verified.X[front], verified.F[front], verified.P[front])
    sur = surrogate_report(ctx, samples, assessment, grown)
    predicted = design_rows(names, proposals.X, proposals.P)
    if proposals.SD is not None:
        for row, sd in zip(predicted, proposals.SD):
            row.update({f"{n}_sd": float(v) for n, v in zip(names, sd)})
    positive = np.all(samples.Y > 0, axis=0)
    warnings = judge(ctx, sur, decision.selected, proposals.P, len(front), positive)
    result = {
        "status": "WARN" if warnings else "OK",
        "warnings": warnings,
        "config": ctx.config.to_dict(),
        "samples": int(len(samples.X)),
        "surrogate": sur,
        "pareto_front": [{**row, "source": verified.source[i]} for i, row in zip(front, rows)],
        "selected": decision.selected,
        "baseline": decision.baseline,
        "hypervolume": hv,
        "timing_s": ctx.timing,
        "true_simulations": simulation_counts(ctx),
        "predicted_front": predicted,
        "sample_designs": design_rows(names, samples.X, samples.Y),
        "infill": grown.log,
        **ctx.problem.describe(),
    }
    if ctx.problem.constraints and decision.index >= 0:
        sim = dict(zip(names, verified.F[decision.index]))
        result["constraints"] = [c.report(sim[c.quantity.name]) for c in ctx.problem.constraints]
    return jsonable(result)


__all__ = ["design_rows", "judge", "r2_table", "report", "simulation_counts", "surrogate_report"]
