"""Seeded Gaussian noise through a digital shaping filter: the base of the random kinds."""

from __future__ import annotations

import math

import numpy as np
from scipy import signal

from .base import Excitation, seed


def sos_noise_gain(sos) -> float:
    """Exact white-noise power gain sum_n h[n]^2 of a stable digital filter in SOS form.

    The impulse response is run through ``sosfilt`` (the realisation the generators use) in
    blocks of at least one time constant of the slowest pole, until a block adds less than
    1e-17 of the sum: the rest of the tail is then below about 1.2 times that. (A cascaded
    state-space Lyapunov solution loses every digit for poles near z = 1, e.g. EM7's
    8th-order filters at 1 kHz, and tf2ss strips numerators below 1e-8.)
    For unit-variance white input this is the output variance.
    """
    sos = np.atleast_2d(np.asarray(sos, dtype=float))
    if sos.ndim != 2 or sos.shape[1] != 6 or sos.shape[0] == 0:
        raise ValueError("sos must have shape (n_sections, 6)")
    radius = max(float(np.max(np.abs(np.roots(section[3:])), initial=0.0)) for section in sos)
    if not radius < 1.0:
        raise ValueError("filter is not stable: its noise gain is unbounded")
    block = max(1024, math.ceil(1.0 / (1.0 - radius)))
    impulse = np.zeros(block)
    impulse[0] = 1.0
    h, zi = signal.sosfilt(sos, impulse, zi=np.zeros((sos.shape[0], 2)))
    total = part = float(np.dot(h, h))
    zeros = np.zeros(block)
    while part > 1e-17 * total:
        h, zi = signal.sosfilt(sos, zeros, zi=zi)
        part = float(np.dot(h, h))
        total += part
    return total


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
