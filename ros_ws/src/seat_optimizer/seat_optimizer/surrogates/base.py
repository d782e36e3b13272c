"""The surrogate protocol: a model of the true model's outputs that NSGA-II optimises on,
and its accuracy assessment (repeated k-fold CV on the samples, a fresh hold-out set).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from seat_common.settings import SettingSpec

from ..cancel import Cancel, check_cancel
from .metrics import kfold_masks, mean_over_repeats, output_metrics, summarize_metrics

Progress = Callable[[str, int, float], None]


@dataclass(frozen=True)
class AssessPlan:
    """How accuracy is measured: `runs` independent training runs (their own seeds), each
    with `repeats` k-fold partitions (from `rng`) into `folds`, and each run's model on all
    samples tested on the hold-out set (X_hold, Y_hold; may be empty).
    """

    runs: int
    folds: int
    repeats: int
    rng: np.random.Generator
    X_hold: np.ndarray
    Y_hold: np.ndarray
    names: Sequence[str]
    # targets x these = outputs, for the training samples and the hold-out set (a trend's
    # ratios: surrogates/trend.py); None: the targets are the outputs
    scale: np.ndarray | None = None
    scale_hold: np.ndarray | None = None

    @property
    def has_holdout(self) -> bool:
        return len(self.X_hold) > 0

    def metrics(self, Y, P, hold: bool = False) -> dict:
        """Accuracy per output of predictions P of targets Y (training samples, or the
        hold-out set with `hold`), in the outputs' units.
        """
        s = self.scale_hold if hold else self.scale
        if s is not None:
            Y, P = np.asarray(Y, float) * s, np.asarray(P, float) * s
        return output_metrics(Y, P, self.names)


class LastBatch:
    """`fn` of a batch of designs with the last batch's result kept: the pessimistic NSGA-II
    asks a wrapped surrogate for both sides of one population.
    """

    def __init__(self, fn: Callable[[np.ndarray], np.ndarray]) -> None:
        self.fn = fn
        self._key: bytes | None = None
        self._value = np.zeros(0)

    def __call__(self, X) -> np.ndarray:
        X = np.atleast_2d(np.asarray(X, float))
        key = X.tobytes() + str(X.shape).encode()
        if key != self._key:
            self._key, self._value = key, np.asarray(self.fn(X), float)
        return self._value


class Surrogate(ABC):
    """A regression model of the problem's outputs on designs in paper units.

    Subclasses set ``name`` (the `surrogate` setting's value) and their own ``settings``
    (added to the optimizer's table), implement `create`, `fit` and `predict`, and register
    with `register_surrogate`. ``seed_stream`` names the run's random stream their seeds
    come from; ``has_std`` says whether `predict(X, return_std=True)` works.
    """

    name: ClassVar[str]
    summary: ClassVar[str] = ""  # one phrase for the `surrogate` setting's description
    settings: ClassVar[tuple[SettingSpec, ...]] = ()
    seed_stream: ClassVar[str] = "model"
    has_std: bool = False  # a class default; a model may set its own (gabp: by ensemble)
    # set by fit: per output, True where the predictive sd is that of log y (a relative one)
    log_outputs: np.ndarray | None = None

    @classmethod
    @abstractmethod
    def create(cls, settings: Mapping, bounds, seed: int) -> Surrogate:
        """An unfitted model from the optimizer settings, the design bounds and a seed."""

    @abstractmethod
    def fit(
        self, X, Y, progress: Progress | None = None, cancel: Cancel | None = None
    ) -> Surrogate:
        """Train on X (n, n_var), Y (n, n_outputs); returns self."""

    @abstractmethod
    def predict(self, X, return_std: bool = False):
        """(n, n_outputs) predictions; with return_std also their standard deviations."""

    def predict_shifted(self, X, z) -> np.ndarray:
        """(n, n_outputs) predictions moved by z predictive sds (scalar or one per output) in
        the model's own units: mean + z sd, or mean exp(z sd) where `log_outputs`.
        """
        mu, sd = self.predict(X, return_std=True)
        z = np.broadcast_to(np.asarray(z, float), mu.shape[-1:])
        logs = self.log_outputs
        logs = np.zeros(mu.shape[-1], bool) if logs is None else np.asarray(logs, bool)
        return np.where(logs, mu * np.exp(z * sd), mu + z * sd)

    def fitted_info(self) -> dict:
        """What fitting chose (transforms, hyperparameters), for the result's report."""
        return {}

    @classmethod
    def check_settings(cls, settings: Mapping, n_train_max: int, models: int) -> None:
        """Refuse absurd sizes (at most `n_train_max` training samples, `models` fits for
        the accuracy figures); ValueError with a reason.
        """
        return None

    @classmethod
    def describe(cls, settings: Mapping, n_in: int, n_out: int) -> dict:
        """Extra entries of the result's `surrogate` block."""
        return {}

    @classmethod
    def assess(
        cls,
        settings: Mapping,
        bounds,
        X,
        Y,
        seed: int,
        plan: AssessPlan,
        progress: Progress | None = None,
        cancel: Cancel | None = None,
    ) -> tuple[Surrogate, dict]:
        """The model to optimise on (fitted on all samples with `seed`) and its accuracy.

        Run s of the plan uses seeds from seed + 1000 (s + 1), so the assessment never
        changes the model. Per run, CV metrics pool the out-of-fold predictions of all
        samples of one repeat, then average over the repeats; summaries give mean and sd
        over the runs. Returns (model, {"cv", "holdout", "final_holdout", "train"}).
        """
        X, Y = np.asarray(X, float), np.asarray(Y, float)
        test = kfold_masks(len(X), plan.folds, plan.repeats, plan.rng)
        total = 1 + plan.runs * (plan.repeats * plan.folds + 1)
        model = cls.create(settings, bounds, seed).fit(X, Y, cancel=cancel)
        done = 1
        if progress is not None:
            progress(cls.name, done, done / total)
        report = initial_report(model, X, Y, plan)
        cv_runs, hold_runs = [], []
        for s in range(plan.runs):
            base = seed + 1000 * (s + 1)
            check_cancel(cancel, cls.name, done)
            full = cls.create(settings, bounds, base).fit(X, Y, cancel=cancel)
            done += 1
            if plan.has_holdout:
                hold_runs.append(plan.metrics(plan.Y_hold, full.predict(plan.X_hold), True))
            reps = []
            for r in range(plan.repeats):
                oof = np.empty_like(Y)
                for k in range(plan.folds):
                    check_cancel(cancel, cls.name, done)
                    tr, te = ~test[r, k], test[r, k]
                    m = cls.create(settings, bounds, base + 1 + r * plan.folds + k)
                    oof[te] = m.fit(X[tr], Y[tr], cancel=cancel).predict(X[te])
                    done += 1
                    if progress is not None:
                        progress(cls.name, done, done / total)
                reps.append(plan.metrics(Y, oof))
            if reps:
                cv_runs.append(mean_over_repeats(reps))
        report["cv"] = summarize_metrics(cv_runs) if cv_runs else None
        report["holdout"] = summarize_metrics(hold_runs) if hold_runs else None
        return model, report


def initial_report(model: Surrogate, X, Y, plan: AssessPlan) -> dict:
    """The accuracy report with the optimised model's own figures filled in."""
    return {
        "cv": None,
        "holdout": None,
        "final_holdout": plan.metrics(plan.Y_hold, model.predict(plan.X_hold), True)
        if plan.has_holdout
        else None,
        "train": plan.metrics(Y, model.predict(X)),
    }
