"""Seeded Gaussian noise through a digital shaping filter: the base of the random kinds."""

from __future__ import annotations

import numpy as np
from scipy import linalg, signal

from .base import Excitation, seed


def sos_noise_gain(sos) -> float:
    """Exact white-noise power gain sum_n h[n]^2 of a digital filter in SOS form.

    The sections are cascaded in state space and the discrete Lyapunov equation
    A P A^T - P + B B^T = 0 gives the stationary state covariance, so the gain is
    C P C^T + D^2. For unit-variance white input this is the output variance.
    """
    sos = np.atleast_2d(np.asarray(sos, dtype=float))
    if sos.ndim != 2 or sos.shape[1] != 6 or sos.shape[0] == 0:
        raise ValueError("sos must have shape (n_sections, 6)")
    a_m = b_m = c_m = d_m = None
    for section in sos:
        a_s, b_s, c_s, d_s = signal.tf2ss(section[:3], section[3:])
        if a_m is None:
            a_m, b_m, c_m, d_m = a_s, b_s, c_s, d_s
            continue
        # Series connection: the previous cascade output feeds this section.
        n_prev, n_s = a_m.shape[0], a_s.shape[0]
        a_m = np.block([[a_m, np.zeros((n_prev, n_s))], [b_s @ c_m, a_s]])
        b_m = np.vstack([b_m, b_s @ d_m])
        c_m = np.hstack([d_s @ c_m, c_s])
        d_m = d_s @ d_m
    if a_m.shape[0] == 0:
        return float(d_m[0, 0] ** 2)
    if np.max(np.abs(np.linalg.eigvals(a_m))) >= 1.0:
        raise ValueError("filter is not stable: its noise gain is unbounded")
    p = linalg.solve_discrete_lyapunov(a_m, b_m @ b_m.T)
    return float((c_m @ p @ c_m.T + d_m @ d_m.T)[0, 0])


class ShapedNoise(Excitation):
    """White Gaussian noise of standard deviation ``sigma`` through ``sos``, chunkable.

    One ``numpy.random.Generator`` draws the noise in order and the filter state is carried
    between calls, so chunking does not change the stream. With ``oversample`` m > 1 the
    noise is shaped at m fs, low-passed by ``aa_sos`` and every m-th sample kept. The filter
    starts at rest: its first few time constants are a build-up.
    """

    def __init__(self, fs, duration_s, seed_value, sos, sigma, oversample=1, aa_sos=None) -> None:
        super().__init__(fs, duration_s)
        self.seed = seed(seed_value)
        self._sos = np.asarray(sos, dtype=float)
        self._sigma = float(sigma)
        self._m = int(oversample)
        self._aa_sos = None if aa_sos is None else np.asarray(aa_sos, dtype=float)
        self._restart_noise()

    def reset(self) -> None:
        super().reset()
        self._restart_noise()

    def _restart_noise(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._zi = np.zeros((self._sos.shape[0], 2))
        self._zi_aa = None if self._aa_sos is None else np.zeros((self._aa_sos.shape[0], 2))

    def _block(self, k0: int, n: int):
        w = self._rng.standard_normal(n * self._m) * self._sigma
        y, self._zi = signal.sosfilt(self._sos, w, zi=self._zi)
        if self._aa_sos is not None:
            y, self._zi_aa = signal.sosfilt(self._aa_sos, y, zi=self._zi_aa)
        if self._m > 1:
            y = y[:: self._m]
        return y, np.full(n, np.nan)
