"""An exact Gaussian-process surrogate: independent GPs per output on designs scaled to
[0, 1]^d, ARD Matern/RBF kernel, marginal-likelihood fit (L-BFGS-B with the analytic
gradient, random restarts). Details and the kernel choice: docs/optimizer.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import scipy.linalg
import scipy.linalg.lapack as _lapack
import scipy.optimize

from seat_common.settings import load_specs

from ..blas import single_threaded_blas
from . import register_surrogate
from .base import Surrogate

MAX_GP_SAMPLES = 2000  # exact GP: O(n^3)
MAX_GP_FITS = 5000  # accuracy assessment fits


def _sqdist_scaled(A, B, ls):
    """Per-dimension squared differences scaled by the lengthscales: (d, n, m)."""
    return (((A[:, None, :] - B[None, :, :]) / ls) ** 2).transpose(2, 0, 1)


def _kernel(d2, kernel: str):
    """Correlation k(r) for per-dimension scaled squared distances d2 (d, n, m); also the
    factor g with dk/dlog l_d = g * d2[d].
    """
    r2 = d2.sum(0)
    if kernel == "rbf":
        k = np.exp(-0.5 * r2)
        return k, k
    r = np.sqrt(np.maximum(r2, 0.0))
    if kernel == "matern32":
        e = np.exp(-math.sqrt(3.0) * r)
        return (1.0 + math.sqrt(3.0) * r) * e, 3.0 * e
    s5 = math.sqrt(5.0) * r
    e = np.exp(-s5)
    k = (1.0 + s5 + 5.0 / 3.0 * r2) * e
    return k, 5.0 / 3.0 * (1.0 + s5) * e


GP_KERNELS = ("matern52", "matern32", "rbf")


class GaussianProcess:
    """Exact GP regression for one output on inputs in [0, 1]^d."""

    LOG_LS_BOUNDS = (math.log(1e-2), math.log(1e2))
    LOG_SF2_BOUNDS = (math.log(1e-3), math.log(1e3))
    LOG_SN2_BOUNDS = (math.log(1e-10), math.log(1e-2))

    def __init__(self, kernel: str = "matern52", restarts: int = 3, seed: int = 0):
        if kernel not in GP_KERNELS:
            raise ValueError(f"GP kernel must be one of {', '.join(GP_KERNELS)}, got {kernel!r}")
        self.kernel = kernel
        self.restarts = int(restarts)
        self.seed = int(seed)

    def _nll(self, theta, X, y, d2=None):
        """Negative log marginal likelihood and its gradient in the log-hyperparameters
        theta = [log l_1..d, log sf2, log sn2]; d2 = the unscaled per-dimension squared
        differences (d, n, n), precomputed by fit.
        """
        d = X.shape[1]
        ls, sf2, sn2 = np.exp(theta[:d]), math.exp(theta[d]), math.exp(theta[d + 1])
        if d2 is None:
            d2 = _sqdist_scaled(X, X, np.ones(d))
        d2s = d2 / (ls**2)[:, None, None]
        k, g = _kernel(d2s, self.kernel)
        n = len(y)
        K = sf2 * k
        K.flat[:: n + 1] += sn2 + 1e-10
        L, info = _lapack.dpotrf(K, lower=1, clean=1)
        if info != 0:
            return 1e25, np.zeros_like(theta)
        alpha, _ = _lapack.dpotrs(L, y, lower=1)
        Kinv, _ = _lapack.dpotri(L, lower=1)
        Kinv = np.tril(Kinv) + np.tril(Kinv, -1).T
        nll = 0.5 * y @ alpha + np.log(np.diag(L)).sum() + 0.5 * n * math.log(2 * math.pi)
        W = np.outer(alpha, alpha) - Kinv  # d nll / d theta = -0.5 tr(W dK)
        Wg = W * (sf2 * g)
        grad = np.empty_like(theta)
        grad[:d] = -0.5 * np.einsum("ij,dij->d", Wg, d2s)
        grad[d] = -0.5 * np.sum(W * (sf2 * k))
        grad[d + 1] = -0.5 * sn2 * np.trace(W)
        return float(nll), grad

    def fit(self, X, y) -> GaussianProcess:
        with single_threaded_blas():
            return self._fit(X, y)

    def _fit(self, X, y) -> GaussianProcess:
        X = np.atleast_2d(np.asarray(X, float))
        y = np.asarray(y, float).ravel()
        self.X = X
        self.mean, self.scale = float(y.mean()), float(y.std()) or 1.0
        ys = (y - self.mean) / self.scale
        d = X.shape[1]
        bounds = [self.LOG_LS_BOUNDS] * d + [self.LOG_SF2_BOUNDS, self.LOG_SN2_BOUNDS]
        rng = np.random.default_rng(self.seed)
        starts = [np.r_[np.full(d, math.log(0.5)), 0.0, math.log(1e-6)]]
        for _ in range(self.restarts):
            starts.append(
                np.r_[
                    rng.uniform(math.log(0.1), math.log(3.0), d),
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(math.log(1e-8), math.log(1e-3)),
                ]
            )
        d2 = _sqdist_scaled(X, X, np.ones(d))
        best = None
        for s in starts:
            res = scipy.optimize.minimize(
                self._nll,
                s,
                args=(X, ys, d2),
                jac=True,
                method="L-BFGS-B",
                bounds=bounds,
                options={"maxiter": 200},
            )
            if best is None or res.fun < best.fun:
                best = res
        self.theta = best.x
        self.nll = float(best.fun)
        ls, sf2, sn2 = np.exp(self.theta[:d]), math.exp(self.theta[d]), math.exp(self.theta[d + 1])
        self.lengthscales, self.signal_var, self.noise_var = ls, sf2, sn2
        k, _ = _kernel(_sqdist_scaled(X, X, ls), self.kernel)
        K = sf2 * k + (sn2 + 1e-10) * np.eye(len(ys))
        self._L = scipy.linalg.cholesky(K, lower=True)
        self._alpha = scipy.linalg.cho_solve((self._L, True), ys)
        return self

    def predict(self, Xs, return_std: bool = False):
        Xs = np.atleast_2d(np.asarray(Xs, float))
        ks, _ = _kernel(_sqdist_scaled(Xs, self.X, self.lengthscales), self.kernel)
        ks = self.signal_var * ks
        mu = ks @ self._alpha * self.scale + self.mean
        if not return_std:
            return mu
        v = scipy.linalg.solve_triangular(self._L, ks.T, lower=True)
        var = np.maximum(self.signal_var - (v**2).sum(0), 0.0)
        return mu, np.sqrt(var) * self.scale


@register_surrogate
class GPSurrogate(Surrogate):
    """One independent GP per output on designs scaled to [0, 1]^d by the design bounds.

    output_transform "log" models the logarithms of the (positive) outputs, e.g. log TR and
    log f (TR has a long tail towards low damping), "none" the values themselves.
    """

    name = "gp"
    summary = "exact Gaussian process (ARD kernel, marginal-likelihood fit)"
    has_std = True
    settings = tuple(
        load_specs(
            "seat_optimizer.surrogates", "gp.yaml", {"gp_kernel": {"choices": GP_KERNELS}}
        ).values()
    )

    def __init__(
        self,
        bounds,
        kernel: str = "matern52",
        restarts: int = 3,
        seed: int = 0,
        output_transform: str = "log",
    ):
        if output_transform not in ("log", "none"):
            raise ValueError(f"output_transform must be log or none, got {output_transform!r}")
        self.lo, self.hi = (np.asarray(b, float) for b in bounds)
        self.kernel, self.restarts, self.seed = kernel, restarts, seed
        self.output_transform = output_transform

    def _unit(self, X):
        return (np.atleast_2d(np.asarray(X, float)) - self.lo) / (self.hi - self.lo)

    @classmethod
    def create(cls, s: Mapping, bounds, seed: int) -> GPSurrogate:
        return cls(bounds, s["gp_kernel"], s["gp_restarts"], seed, s["gp_output_transform"])

    @classmethod
    def check_settings(cls, s: Mapping, n_train_max: int, models: int) -> None:
        if n_train_max > MAX_GP_SAMPLES:
            raise ValueError(
                f"an exact GP on {n_train_max} samples is too large (at most {MAX_GP_SAMPLES})"
            )
        if models > MAX_GP_FITS:
            raise ValueError(f"{models} GP fits for the accuracy figures exceed {MAX_GP_FITS}")

    def fit(self, X, Y, progress=None, cancel=None) -> GPSurrogate:
        U = self._unit(X)
        Y = np.atleast_2d(np.asarray(Y, float))
        if self.output_transform == "log":
            if np.any(Y <= 0):
                raise ValueError("log output transform needs positive targets")
            Y = np.log(Y)
        self.gps = [
            GaussianProcess(self.kernel, self.restarts, self.seed + 7919 * j).fit(U, Y[:, j])
            for j in range(Y.shape[1])
        ]
        self.log_outputs = np.full(Y.shape[1], self.output_transform == "log")
        return self

    def fitted_info(self) -> dict:
        return {
            "log_outputs": [bool(v) for v in self.log_outputs],
            "lengthscales_unit": [[float(v) for v in gp.lengthscales] for gp in self.gps],
        }

    def predict(self, X, return_std: bool = False):
        """(n, n_out) predictions in physical units; with return_std also the predictive standard
        deviation (for the log transform: of log y, i.e. a relative uncertainty).
        """
        U = self._unit(X)
        out = [gp.predict(U, return_std=True) for gp in self.gps]
        mu = np.column_stack([o[0] for o in out])
        if self.output_transform == "log":
            mu = np.exp(mu)
        if not return_std:
            return mu
        return mu, np.column_stack([o[1] for o in out])
