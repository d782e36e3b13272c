"""Accuracy of a surrogate per output, in the output's units: R^2 = 1 - SS_res / SS_tot
(SS_tot about the mean of the true values being predicted), MAE, RMSE; k-fold partitions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

METRICS = ("r2", "mae", "rmse")


def regression_metrics(y_true, y_pred) -> dict:
    """{"r2", "mae", "rmse"} of one output (units of y)."""
    y_true = np.asarray(y_true, float).ravel()
    y_pred = np.asarray(y_pred, float).ravel()
    res = y_true - y_pred
    ss_tot = float(np.sum((y_true - y_true.mean()) ** 2))
    ss_res = float(np.sum(res**2))
    return {
        "r2": 1.0 - ss_res / ss_tot if ss_tot > 0 else math.nan,
        "mae": float(np.mean(np.abs(res))),
        "rmse": float(math.sqrt(np.mean(res**2))),
    }


def output_metrics(Y_true, Y_pred, names: Sequence[str]) -> dict:
    """{name: {"r2", "mae", "rmse"}} for (n, len(names)) arrays."""
    Y_true, Y_pred = np.atleast_2d(Y_true), np.atleast_2d(Y_pred)
    return {name: regression_metrics(Y_true[:, j], Y_pred[:, j]) for j, name in enumerate(names)}


def mean_over_repeats(reps: Sequence[dict]) -> dict:
    """The per-output metrics of several CV repeats of one run, averaged."""
    return {
        name: {m: float(np.mean([r[name][m] for r in reps])) for m in METRICS} for name in reps[0]
    }


def summarize_metrics(runs: Sequence[dict]) -> dict:
    """Mean and sample standard deviation (ddof 1) of per-run output metrics:
    {"runs": n, name: {"r2", "r2_sd", "mae", "mae_sd", "rmse", "rmse_sd"}, ...}.
    """
    out: dict = {"runs": len(runs)}
    for name in runs[0] if runs else ():
        d = {}
        for m in METRICS:
            v = np.array([r[name][m] for r in runs], float)
            d[m] = float(np.mean(v))
            d[m + "_sd"] = float(np.std(v, ddof=1)) if len(v) > 1 else 0.0
        out[name] = d
    return out


def kfold_masks(n: int, folds: int, repeats: int, rng: np.random.Generator) -> np.ndarray:
    """Test-fold membership for repeated k-fold CV: (repeats, folds, n) booleans; each
    repeat is a fresh random partition of the n samples into `folds` near-equal folds.
    """
    if repeats <= 0:
        return np.zeros((0, folds, n), bool)
    if not 2 <= folds <= n:
        raise ValueError(
            f"cross-validation needs 2 <= folds <= samples, got {folds} folds for {n} samples"
        )
    out = np.zeros((repeats, folds, n), bool)
    for r in range(repeats):
        perm = rng.permutation(n)
        for k, part in enumerate(np.array_split(perm, folds)):
            out[r, k, part] = True
    return out
