"""Stage report: the result JSON (INTERFACES.md schema plus extras, docs/optimizer.md)."""

from __future__ import annotations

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
    cfg, names = ctx.config, ctx.problem.output_names
    acc = assessment.accuracy
    final_hold = None
    if len(samples.X_hold):
        final_hold = output_metrics(samples.Y_hold, grown.model.predict(samples.X_hold), names)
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
        "final_model": {"train_samples": len(grown.X_train), "holdout": final_hold},
    }
    out.update(ctx.surrogate.describe(cfg, ctx.problem.space.n_var, len(names)))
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
    result = {
        "config": ctx.config.to_dict(),
        "samples": int(len(samples.X)),
        "surrogate": surrogate_report(ctx, samples, assessment, grown),
        "pareto_front": [{**row, "source": verified.source[i]} for i, row in zip(front, rows)],
        "selected": decision.selected,
        "baseline": decision.baseline,
        "hypervolume": hv,
        "timing_s": ctx.timing,
        "true_simulations": simulation_counts(ctx),
        "predicted_front": design_rows(names, proposals.X, proposals.P),
        "sample_designs": design_rows(names, samples.X, samples.Y),
        "infill": grown.log,
        **ctx.problem.describe(),
    }
    if ctx.problem.constraints and decision.index >= 0:
        sim = dict(zip(names, verified.F[decision.index]))
        result["constraints"] = [c.report(sim[c.quantity.name]) for c in ctx.problem.constraints]
    return jsonable(result)


__all__ = ["design_rows", "report", "simulation_counts", "surrogate_report"]
