"""A run's surrogate when the problem computes some outputs in closed form (the comfort
problem's cushion sag m g / K2 and damping ratios C / (2 sqrt(K m))): the fitted model
predicts the other outputs, the problem gives these exactly (predictive sd 0), so NSGA-II
meets a closed-form limit exactly instead of on a fit of it. Not a registered surrogate:
the `closed_forms` setting wraps whichever surrogate the run uses (stages/context.py).
"""

from __future__ import annotations

import numpy as np

from .base import LastBatch, Surrogate


class WithClosedForms(Surrogate):
    """`inner` (fitted on the outputs `learned`, indices into the problem's outputs) joined
    with the problem's exact `closed_form` outputs, in the problem's output order.
    """

    name = "closed_form"

    def __init__(self, inner: Surrogate, problem, learned, exact) -> None:
        self.inner, self.problem = inner, problem
        self.learned = np.asarray(learned, int)
        self.exact = np.asarray(exact, int)
        self.n_out = len(self.learned) + len(self.exact)
        self.has_std = inner.has_std
        logs = np.zeros(self.n_out, bool)
        if inner.log_outputs is not None:
            logs[self.learned] = np.asarray(inner.log_outputs, bool)
        self.log_outputs = logs
        self._exact = LastBatch(problem.evaluate_closed_form)

    @classmethod
    def create(cls, settings, bounds, seed):
        raise TypeError("WithClosedForms wraps a fitted surrogate (RunContext.fit_surrogate)")

    def fit(self, X, Y, progress=None, cancel=None) -> WithClosedForms:
        Y = np.atleast_2d(np.asarray(Y, float))
        self.inner.fit(X, Y[:, self.learned], progress, cancel)
        return self

    def closed_form(self, X) -> np.ndarray:
        """The exact outputs of X (the last batch's kept)."""
        return self._exact(X)

    def predict(self, X, return_std: bool = False):
        X = np.atleast_2d(np.asarray(X, float))
        mu = np.empty((len(X), self.n_out))
        mu[:, self.exact] = self.closed_form(X)
        if not return_std:
            mu[:, self.learned] = self.inner.predict(X)
            return mu
        m, s = self.inner.predict(X, return_std=True)
        mu[:, self.learned] = m
        sd = np.zeros_like(mu)
        sd[:, self.learned] = s
        return mu, sd

    def fitted_info(self) -> dict:
        names = self.problem.output_names
        return {
            **self.inner.fitted_info(),
            "closed_form": [names[j] for j in self.exact],
            "modelled": [names[j] for j in self.learned],
        }
