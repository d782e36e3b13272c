"""A run's surrogate on a physical trend (surrogate_trend = physical): for the outputs the
problem approximates cheaply (`Problem.trend`: the comfort problem's equivalent
linearisation), the fitted model learns the ratio of the true output to the trend and
predicts trend x ratio, so where the samples are sparse the physics extrapolates and the
model only corrects it (a low-fidelity trend, as in multi-fidelity surrogates). Not a
registered surrogate: it wraps whichever surrogate the run uses (stages/context.py).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .base import LastBatch, Surrogate


def trend_scale(Y, T, cols) -> tuple[np.ndarray, np.ndarray]:
    """(S, Y / S): S is 1 but at the columns `cols`, their trend T (n, len(cols))."""
    Y = np.atleast_2d(np.asarray(Y, float))
    S = np.ones_like(Y)
    S[:, cols] = np.asarray(T, float)
    return S, Y / S


class WithTrend(Surrogate):
    """`inner` fitted on the outputs with columns `cols` divided by `trend(X)`; predicts
    them as trend x inner (sds: unchanged where the inner's are relative, log outputs;
    scaled by the trend elsewhere); the last batch's trend kept (`LastBatch`).
    """

    name = "trend"

    def __init__(self, inner: Surrogate, trend: Callable[[np.ndarray], np.ndarray], cols):
        self.inner = inner
        self.cols = np.asarray(cols, int)
        self.has_std = inner.has_std
        self.log_outputs = inner.log_outputs
        self._trend = LastBatch(trend)

    @classmethod
    def create(cls, settings, bounds, seed):
        raise TypeError("WithTrend wraps a surrogate (RunContext.fit_surrogate)")

    def of(self, X) -> np.ndarray:
        """The trend of designs X, (n, len(cols))."""
        X = np.atleast_2d(np.asarray(X, float))
        return self._trend(X).reshape(len(X), len(self.cols))

    def fit(self, X, Y, progress=None, cancel=None) -> WithTrend:
        Y = np.atleast_2d(np.asarray(Y, float))
        self.inner.fit(X, trend_scale(Y, self.of(X), self.cols)[1], progress, cancel)
        self.log_outputs = self.inner.log_outputs
        return self

    def predict(self, X, return_std: bool = False):
        T = self.of(X)
        if not return_std:
            mu = np.array(self.inner.predict(X), float)
            mu[:, self.cols] *= T
            return mu
        m, s = (np.array(a, float) for a in self.inner.predict(X, return_std=True))
        m[:, self.cols] *= T
        logs = self.log_outputs
        relative = np.zeros(m.shape[1], bool) if logs is None else np.asarray(logs, bool)
        scale = np.where(relative[self.cols], 1.0, T)
        s[:, self.cols] *= scale
        return m, s

    def fitted_info(self) -> dict:
        return self.inner.fitted_info()
