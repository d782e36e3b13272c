"""The GA-BP surrogate: the paper's network and training (Table 3, gabp.py) made hard for
NSGA-II to exploit: positive outputs modelled as log y, a bounded output layer, the weight
decay and the number of BP epochs (early stopping) chosen by k-fold cross-validation on the
training samples, and an ensemble of networks whose spread is the predictive sd.
docs/optimizer.md, "GA-BP".
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..parsing import parse_list
from . import register_surrogate
from .base import AssessPlan, Progress, Surrogate, initial_report
from .gabp import (
    GABP_SETTINGS,
    MAX_BP_WORK,
    MAX_GA_WORK,
    MAX_TENSOR_ELEMENTS,
    GABPNetworks,
    GABPSettings,
    n_weights,
    train_gabp,
)
from .metrics import kfold_masks, mean_over_repeats, summarize_metrics

SELECTION_SEED_OFFSET = 500  # the selection's networks and partition: seed + this
MAX_WEIGHT_DECAY = 10.0


def log_columns(Y, transform: str) -> np.ndarray:
    """Which outputs are modelled as log y: with transform "log", every output positive on
    all training samples (a prediction of it is then positive too).
    """
    Y = np.atleast_2d(np.asarray(Y, float))
    if transform == "none":
        return np.zeros(Y.shape[1], bool)
    return np.all(Y > 0, axis=0)


def to_model_units(Y, logs) -> np.ndarray:
    Z = np.array(Y, float)
    Z[..., logs] = np.log(Z[..., logs])
    return Z


def from_model_units(Z, logs) -> np.ndarray:
    Y = np.array(Z, float)
    Y[..., logs] = np.exp(Y[..., logs])
    return Y


def weight_decays(text: str) -> tuple[float, ...]:
    """The candidate decays of `gabp_weight_decays`; ValueError with a reason."""
    vals = parse_list("gabp_weight_decays", text, "1", 0.0, MAX_WEIGHT_DECAY)
    if not vals:
        raise ValueError("gabp_weight_decays needs at least one value (0: no decay)")
    return tuple(vals)


@dataclass(frozen=True)
class Regularisation:
    """The weight decay and BP epochs a GA-BP model trains with; `folds` > 0 when chosen by
    k-fold CV, with `cv_mse` the lowest mean validation MSE (normalised outputs) of each
    candidate decay.
    """

    decay: float
    epochs: int
    folds: int = 0
    candidates: tuple[float, ...] = ()
    cv_mse: tuple[float, ...] = ()

    def as_dict(self) -> dict:
        return {
            "weight_decay": self.decay,
            "bp_epochs": self.epochs,
            "chosen_by": f"{self.folds}-fold cross-validation" if self.folds else "settings",
            "candidates": list(self.candidates),
            "cv_mse": list(self.cv_mse),
        }


def selection_folds(settings: GABPSettings, n: int) -> int:
    """k of the selection CV on n samples (0: no selection: too few samples or switched
    off); every fold keeps at least 3 training samples.
    """
    k = min(settings.gabp_selection_folds, n)
    if k < 2 or n - math.ceil(n / k) < 3:
        return 0
    return k


def select_regularisation(
    X, Z, bounds, settings: GABPSettings, seed: int, progress=None, cancel=None
) -> Regularisation:
    """The (decay, epochs) pair of the lowest mean validation MSE over k folds: one network
    per candidate decay and fold, trained as one batch, validated at every BP epoch.
    """
    decays = weight_decays(settings.gabp_weight_decays)
    n = len(X)
    k = selection_folds(settings, n)
    if k == 0:
        return Regularisation(decays[0], settings.bp_epochs)
    test = kfold_masks(n, k, 1, np.random.default_rng(seed + SELECTION_SEED_OFFSET))[0]
    L = len(decays)
    nets = train_gabp(
        X,
        Z,
        bounds,
        settings,
        seed + SELECTION_SEED_OFFSET,
        np.tile((~test).astype(float), (L, 1)),
        progress,
        cancel,
        np.repeat(decays, k),
        np.tile(test.astype(float), (L, 1)),
    )
    val = nets.val_history.reshape(L, k, -1).mean(axis=1)  # (decays, epochs + 1)
    li, ei = np.unravel_index(int(np.argmin(val)), val.shape)
    return Regularisation(decays[li], int(ei), k, decays, tuple(float(v) for v in val.min(axis=1)))


def _phase(progress: Progress | None, lo: float, hi: float) -> Progress | None:
    """Maps a training run's per-phase progress (ga 0..1, then bp 0..1) onto [lo, hi]."""
    if progress is None:
        return None

    def report(stage, gen, frac):
        part = 0.5 * frac if stage == "ga" else 0.5 + 0.5 * frac
        progress(stage, gen, lo + (hi - lo) * part)

    return report


@register_surrogate
class GABPSurrogate(Surrogate):
    """An ensemble of `gabp_ensemble` GA-BP networks on all samples (different seeds), with
    the regularisation chosen by cross-validation; prediction = the members' mean in model
    units (log y for positive outputs), predictive sd = their spread.
    """

    name = "gabp"
    summary = "the paper's GA-BP network (log outputs, bounded, CV-chosen decay, ensemble)"
    settings = tuple(GABP_SETTINGS.values())
    seed_stream = "torch"
    has_std = True

    def __init__(self, settings, bounds, seed: int = 0) -> None:
        self.gabp = settings
        self.bounds = tuple(np.asarray(b, float) for b in bounds)
        self.seed = int(seed)
        self.networks: GABPNetworks | None = None
        self.reg: Regularisation | None = None
        self.has_std = settings.gabp_ensemble > 1

    @classmethod
    def create(cls, settings: Mapping, bounds, seed: int) -> GABPSurrogate:
        return cls(GABPSettings.from_settings(settings), bounds, seed)

    def fit(self, X, Y, progress=None, cancel=None) -> GABPSurrogate:
        X, Y = np.atleast_2d(np.asarray(X, float)), np.atleast_2d(np.asarray(Y, float))
        self.log_outputs = log_columns(Y, self.gabp.gabp_output_transform)
        Z = to_model_units(Y, self.log_outputs)
        sel = selection_folds(self.gabp, len(X)) > 0
        mid = 0.5 if sel else 0.0
        self.reg = select_regularisation(
            X, Z, self.bounds, self.gabp, self.seed, _phase(progress, 0.0, mid), cancel
        )
        self.networks = train_gabp(
            X,
            Z,
            self.bounds,
            dataclasses.replace(self.gabp, bp_epochs=self.reg.epochs),
            self.seed,
            np.ones((self.gabp.gabp_ensemble, len(X))),
            _phase(progress, mid, 1.0),
            cancel,
            self.reg.decay,
        )
        return self

    def predict(self, X, return_std: bool = False):
        assert self.networks is not None, "predict before fit"
        Zs = self.networks.predict_all(X)  # (members, n, n_out), model units
        mu = from_model_units(Zs.mean(axis=0), self.log_outputs)
        if not return_std:
            return mu
        if not self.has_std:
            raise ValueError("one GA-BP network (gabp_ensemble = 1) gives no predictive sd")
        return mu, Zs.std(axis=0, ddof=1)

    def fitted_info(self) -> dict:
        assert self.log_outputs is not None and self.reg is not None, "fitted_info before fit"
        return {
            "log_outputs": [bool(v) for v in self.log_outputs],
            "output_layer": self.gabp.gabp_output_layer,
            "ensemble": self.gabp.gabp_ensemble,
            **self.reg.as_dict(),
        }

    @classmethod
    def check_settings(cls, s: Mapping, n_train_max: int, models: int) -> None:
        decays = weight_decays(s["gabp_weight_decays"])
        h = s["hidden_neurons"]
        nets = max(models, len(decays) * s["gabp_selection_folds"], s["gabp_ensemble"])
        el = nets * s["ga_population"] * n_train_max * max(h, 2)
        if el > MAX_TENSOR_ELEMENTS:
            raise ValueError(
                f"the GA's batched tensor would hold {el:.3g} elements ({nets} networks x "
                f"population {s['ga_population']} x samples {n_train_max} x hidden {h}); "
                f"the limit is {MAX_TENSOR_ELEMENTS:.0e}: lower accuracy_seeds, cv_repeats, "
                "gabp_ensemble, gabp_selection_folds, ga_population or samples"
            )
        if el * s["ga_generations"] > MAX_GA_WORK:
            raise ValueError(
                f"GA work {el * s['ga_generations']:.3g} exceeds {MAX_GA_WORK:.0e} "
                "(population x generations x networks x samples too large)"
            )
        bp = nets * n_train_max * h * s["bp_epochs"]
        if bp > MAX_BP_WORK:
            raise ValueError(
                f"BP work {bp:.3g} exceeds {MAX_BP_WORK:.0e} (epochs x networks "
                "x samples too large)"
            )

    @classmethod
    def describe(cls, s: Mapping, n_in: int, n_out: int) -> dict:
        h = s["hidden_neurons"]
        return {"network": {"layers": [n_in, h, n_out], "weights": n_weights(n_in, h, n_out)}}

    @classmethod
    def assess(cls, settings, bounds, X, Y, seed, plan: AssessPlan, progress=None, cancel=None):
        """The protocol of `Surrogate.assess` with every network of the assessment (per run:
        one per CV fold and repeat, one on all samples) trained in one batch with seed + 1:
        single networks (the paper's Table 4 protocol; an ensemble per model would cost
        `gabp_ensemble` times more), with the output transform and regularisation of the
        model optimised on (chosen on all samples: the CV figures are slightly optimistic;
        the hold-out takes no part). The ensemble's own hold-out figures are the report's
        `final_holdout`.
        """
        X, Y = np.asarray(X, float), np.asarray(Y, float)
        n = len(X)
        batch = plan.runs * (plan.folds * plan.repeats + 1)
        share = 1.0 / (1 + batch) if batch else 1.0
        model = cls.create(settings, bounds, seed).fit(X, Y, _phase(progress, 0.0, share), cancel)
        assert model.reg is not None  # set by fit
        report = initial_report(model, X, Y, plan)
        if plan.runs == 0:
            return model, report
        test = kfold_masks(n, plan.folds, plan.repeats, plan.rng)
        per_run = np.vstack([np.ones((1, n)), (~test).reshape(-1, n).astype(float)])
        k = len(per_run)
        nets = train_gabp(
            X,
            to_model_units(Y, model.log_outputs),
            model.bounds,
            dataclasses.replace(model.gabp, bp_epochs=model.reg.epochs),
            seed + 1,
            np.tile(per_run, (plan.runs, 1)),
            _phase(progress, share, 1.0),
            cancel,
            model.reg.decay,
        )

        def predict(Xq):  # (runs, k, n, n_out)
            Zs = nets.predict_all(Xq).reshape(plan.runs, k, len(Xq), -1)
            return from_model_units(Zs, model.log_outputs)

        P = predict(X)
        cv_runs = []
        for s in range(plan.runs):
            block = P[s, 1:].reshape(plan.repeats, plan.folds, n, -1)
            reps = [
                plan.metrics(Y, np.einsum("kn,knj->nj", test[r].astype(float), block[r]))
                for r in range(plan.repeats)
            ]
            if reps:
                cv_runs.append(mean_over_repeats(reps))
        report["cv"] = summarize_metrics(cv_runs) if cv_runs else None
        if plan.has_holdout:
            Ph = predict(plan.X_hold)
            report["holdout"] = summarize_metrics(
                [plan.metrics(plan.Y_hold, Ph[s, 0], True) for s in range(plan.runs)]
            )
        return model, report
