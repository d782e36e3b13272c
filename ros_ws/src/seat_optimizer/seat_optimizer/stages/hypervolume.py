"""Stage hypervolume: pymoo's indicator of the verified front, normalised by the baseline
(the reference point is the base seat), and against a reference front on the true model
when one is computed (docs/optimizer.md).
"""

from __future__ import annotations

import math

import numpy as np

from ..fronts import hypervolume
from ..nsga import reference_front
from .context import RunContext
from .decide import Decision
from .infill import InfillResult
from .sample import Samples
from .verify import Verified


def hypervolume_report(
    ctx: RunContext,
    samples: Samples,
    grown: InfillResult,
    verified: Verified,
    decision: Decision,
) -> dict:
    cfg, problem = ctx.config, ctx.problem
    k = problem.n_obj
    names = problem.output_names[:k]
    F_base = np.asarray(samples.F_base[:k], float)
    Fv, front = verified.F[:, :k], decision.front
    hv: dict = {}
    if np.all(np.isfinite(F_base)) and np.all(F_base > 0):
        ref_pt, ideal, nadir = F_base, np.zeros(k), F_base
        symbols = ", ".join(q.symbol for q in problem.objectives)
        ones = ", ".join(["1"] * k)
        hv["normalization"] = (
            f"objectives divided by the base seat's ({symbols}); reference "
            f"point = the base seat, ({ones}) normalised"
        )
    else:
        allF = np.vstack([Fv, samples.Y[:, :k]])
        allF = allF[np.all(np.isfinite(allF), axis=1)]
        ref_pt = allF.max(axis=0) * 1.1
        ideal, nadir = np.zeros(k), ref_pt
        hv["normalization"] = "base seat not evaluable: 1.1 x the worst simulated values"
    hv["reference_point"] = dict(zip(names, ref_pt))
    hv["verified"] = hypervolume(Fv[front], ref_pt, ideal, nadir) if len(front) else 0.0
    all_sim = np.vstack([samples.Y, verified.F_final, grown.Y_train[len(samples.Y) :]])
    hv["all_simulated"] = hypervolume(all_sim[problem.front(all_sim), :k], ref_pt, ideal, nadir)
    with ctx.timed("reference"):
        if cfg.reference_front:
            hv.update(_against_reference(ctx, Fv[front], ref_pt, ideal, nadir, hv["verified"]))
    ctx.tracker.finish("reference")
    return hv


def _against_reference(ctx: RunContext, F_front, ref_pt, ideal, nadir, hv_verified) -> dict:
    cfg = ctx.config
    names = ctx.problem.output_names[: ctx.problem.n_obj]
    _, F_ref, secs = reference_front(
        cfg, lambda g, f: ctx.tracker.report("reference", g, f), ctx.cancel
    )
    out: dict = {"reference": hypervolume(F_ref, ref_pt, ideal, nadir)}
    out["ratio"] = hv_verified / out["reference"] if out["reference"] > 0 else math.nan
    out["reference_points"] = len(F_ref)
    out["reference_evaluations"] = cfg.reference_population * cfg.reference_generations
    out["reference_compute_s"] = secs
    lo, hi = F_ref.min(axis=0), F_ref.max(axis=0)
    rp = hi + 0.1 * (hi - lo)
    v_n = hypervolume(F_front, rp, lo, hi) if len(F_front) else 0.0
    r_n = hypervolume(F_ref, rp, lo, hi)
    out["front_normalized"] = {
        "description": "normalised by the reference front's ideal and nadir, reference "
        "point 1.1 in each normalised objective",
        "reference_point": dict(zip(names, rp)),
        "verified": v_n,
        "reference": r_n,
        "ratio": v_n / r_n if r_n > 0 else math.nan,
    }
    return out
