"""Fronts of objective vectors (minimisation): non-dominated filter, an even spread along a
front or the subset adding the most hypervolume, the decision rules (knee, pymoo's ASF) and
pymoo's hypervolume indicator.
"""

from __future__ import annotations

import math

import numpy as np
from pymoo.decomposition.asf import ASF
from pymoo.indicators.hv import Hypervolume

DECISION_RULES = ("auto", "knee", "asf", "improve")  # auto: the problem's own rule


def non_dominated(F, mask=None) -> np.ndarray:
    """Indices of the non-dominated rows of F (minimisation) among the finite rows (and
    those `mask` keeps), duplicates kept once, sorted by the first objective.
    """
    F = np.asarray(F, float)
    ok = np.all(np.isfinite(F), axis=1)
    if mask is not None:
        ok &= np.asarray(mask, bool)
    idx = np.flatnonzero(ok)
    keep = []
    for i in idx:
        le = np.all(F[idx] <= F[i], axis=1)
        lt = np.any(F[idx] < F[i], axis=1)
        if np.any(le & lt):
            continue
        if any(np.array_equal(F[i], F[j]) for j in keep):
            continue
        keep.append(i)
    keep = np.array(keep, dtype=int)
    return keep[np.argsort(F[keep, 0], kind="stable")] if len(keep) else keep


def spread_subset(F, k: int) -> np.ndarray:
    """Indices of at most k rows of a front spread evenly along it (sorted by the first
    objective, equally spaced ranks, both extremes included).
    """
    F = np.asarray(F, float)
    order = np.argsort(F[:, 0], kind="stable")
    if k <= 0 or k >= len(F):
        return order
    ranks = np.unique(np.round(np.linspace(0, len(F) - 1, k)).astype(int))
    return order[ranks]


def hypervolume_subset(F, k: int, ref_point, base=None) -> np.ndarray:
    """Indices of at most k rows of F picked one at a time, each the row adding the most
    hypervolume (pymoo, reference point `ref_point`) to the rows `base` and those picked
    before it: greedy hypervolume subset selection (Guerreiro, Fonseca & Paquete 2016).
    Stops early when no row adds any (dominated, or not better than the reference point).
    """
    F = np.asarray(F, float)
    ref = np.asarray(ref_point, float)
    cur = np.zeros((0, F.shape[1])) if base is None else np.asarray(base, float)
    cur = cur[np.all(cur < ref, axis=1)]
    hv = Hypervolume(ref_point=ref)
    h_cur = hv.do(cur) if len(cur) else 0.0
    left = [i for i in range(len(F)) if np.all(np.isfinite(F[i])) and np.all(F[i] < ref)]
    picked: list[int] = []
    while left and len(picked) < k:
        gains = [hv.do(np.vstack([cur, F[i]])) - h_cur for i in left]
        j = int(np.argmax(gains))
        if gains[j] <= 0.0:
            break
        i = left.pop(j)
        picked.append(i)
        cur = np.vstack([cur, F[i]])
        h_cur += gains[j]
    return np.array(picked, dtype=int)


def relative_error_pct(predicted, simulated) -> float:
    if not (math.isfinite(predicted) and math.isfinite(simulated)) or simulated == 0:
        return math.nan
    return 100.0 * abs(predicted - simulated) / abs(simulated)


def _normalize(F):
    F = np.asarray(F, float)
    lo, hi = F.min(axis=0), F.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return (F - lo) / span


def knee_point(F) -> int:
    """Index of the knee of a 2-objective front: normalised to [0, 1] by its own range, the
    point with the largest distance below the line through the two extreme points.
    """
    F = np.asarray(F, float)
    if len(F) <= 2:
        return int(np.argmin(_normalize(F).sum(axis=1))) if len(F) else -1
    Fn = _normalize(F)
    a = int(np.lexsort((Fn[:, 1], Fn[:, 0]))[0])  # best f1 (ties: best f2)
    b = int(np.lexsort((Fn[:, 0], Fn[:, 1]))[0])  # best f2
    d = Fn[b] - Fn[a]
    norm = math.hypot(*d)
    if norm == 0:
        return a
    # signed distance, positive on the side of the ideal point (0, 0)
    dist = (d[0] * (Fn[:, 1] - Fn[a, 1]) - d[1] * (Fn[:, 0] - Fn[a, 0])) / norm
    side = np.sign(d[0] * (0 - Fn[a, 1]) - d[1] * (0 - Fn[a, 0])) or 1.0
    return int(np.argmax(side * dist))


def asf_point(F, weights) -> int:
    """Index minimising pymoo's ASF max_i(f_i / w_i) on the front normalised to [0, 1]."""
    F = np.asarray(F, float)
    if len(F) == 0:
        return -1
    vals = ASF().do(_normalize(F), np.asarray(weights, float))
    return int(np.argmin(vals))


def improve_point(F, baseline) -> int:
    """Index of the lowest first objective among the designs no worse than `baseline` in
    every other objective (better on what is optimised, giving up nothing else); the knee
    when none is.
    """
    F = np.asarray(F, float)
    if len(F) == 0:
        return -1
    ok = np.flatnonzero(np.all(F[:, 1:] <= np.asarray(baseline, float)[1:], axis=1))
    if len(ok) == 0:
        return knee_point(F)
    return int(ok[np.argmin(F[ok, 0])])


def select(F, rule: str, weights=(0.5, 0.5), baseline=None) -> int:
    """Index of the design `rule` (knee, asf or improve: needs the baseline's objectives)
    picks from front F (with one objective: its minimum).
    """
    F = np.asarray(F, float)
    if F.ndim == 2 and F.shape[1] == 1 and len(F):
        return int(np.argmin(F[:, 0]))
    if rule == "knee":
        return knee_point(F)
    if rule == "asf":
        return asf_point(F, weights)
    if rule == "improve":
        if baseline is None:
            raise ValueError("decision rule 'improve' needs the baseline's objectives")
        return improve_point(F, baseline)
    raise ValueError(f"unknown decision rule {rule!r}")


def hypervolume(F, ref_point, ideal, nadir) -> float:
    """pymoo Hypervolume of F (minimisation) after normalising with (ideal, nadir); the
    reference point is given in the original units. Points not better than the reference
    point in every objective add nothing.
    """
    F = np.atleast_2d(np.asarray(F, float))
    F = F[np.all(np.isfinite(F), axis=1)]
    if len(F) == 0:
        return 0.0
    ind = Hypervolume(
        ref_point=np.asarray(ref_point, float),
        ideal=np.asarray(ideal, float),
        nadir=np.asarray(nadir, float),
        norm_ref_point=True,
        zero_to_one=True,
    )
    return float(ind.do(F))
