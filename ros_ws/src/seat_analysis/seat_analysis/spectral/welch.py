"""Running Welch auto and cross spectra, folded once per complete segment (docs/analysis.md)."""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from scipy import signal as _signal

from .spectrum import onesided_scale

_GROUP_SAMPLES = 1 << 22  # batch at most this many segment samples per vectorised step


class WelchSpectra:
    """Running Welch auto/cross spectra, one fold per complete segment."""

    def __init__(self, fs, nperseg, noverlap, window, detrend, n_bins, lam):
        self.fs, self.nperseg, self.noverlap = fs, nperseg, noverlap
        self.nstep = nperseg - noverlap
        self.win = _signal.get_window(window, nperseg)
        self.detrend = detrend
        self.n_bins = n_bins
        self.lam = lam
        self.scale = onesided_scale(nperseg, n_bins, fs * float(np.sum(self.win**2)))
        self.bx = np.empty(nperseg)
        self.by = np.empty(nperseg)
        self.reset()

    def reset(self):
        self.p = 0
        self.sxx = np.zeros(self.n_bins)
        self.syy = np.zeros(self.n_bins)
        self.sxy = np.zeros(self.n_bins, dtype=complex)
        self.w1 = 0.0
        self.w2 = 0.0
        self.n = 0

    def discard_partial(self):
        self.p = 0

    def feed(self, x, y):
        n = x.size
        if self.p + n < self.nperseg:
            self.bx[self.p : self.p + n] = x
            self.by[self.p : self.p + n] = y
            self.p += n
            return
        dx = np.concatenate([self.bx[: self.p], x])
        dy = np.concatenate([self.by[: self.p], y])
        m = 1 + (dx.size - self.nperseg) // self.nstep
        group = max(1, _GROUP_SAMPLES // self.nperseg)
        vx = sliding_window_view(dx, self.nperseg)[:: self.nstep]
        vy = sliding_window_view(dy, self.nperseg)[:: self.nstep]
        for i0 in range(0, m, group):
            self._fold(vx[i0 : min(m, i0 + group)], vy[i0 : min(m, i0 + group)])
        rest = dx.size - m * self.nstep
        self.bx[:rest] = dx[m * self.nstep :]
        self.by[:rest] = dy[m * self.nstep :]
        self.p = rest

    def _prepare(self, segs):
        if self.detrend == "constant":
            segs = segs - segs.mean(axis=-1, keepdims=True)
        elif self.detrend == "linear":
            segs = _signal.detrend(segs, axis=-1, type="linear")
        return np.fft.rfft(segs * self.win, axis=-1)[:, : self.n_bins]

    def _fold(self, sx, sy):
        X = self._prepare(sx)
        Y = self._prepare(sy)
        pxx = (X.real**2 + X.imag**2) * self.scale
        pyy = (Y.real**2 + Y.imag**2) * self.scale
        pxy = (np.conj(X) * Y) * self.scale
        m = X.shape[0]
        if self.lam == 1.0:
            self.sxx += pxx.sum(axis=0)
            self.syy += pyy.sum(axis=0)
            self.sxy += pxy.sum(axis=0)
            self.w1 += m
            self.w2 += m
        else:
            # S <- lam^m S + sum_i lam^(m-1-i) P_i: the same as m sequential folds.
            w = self.lam ** np.arange(m - 1, -1, -1, dtype=float)
            lm = self.lam**m
            self.sxx = lm * self.sxx + w @ pxx
            self.syy = lm * self.syy + w @ pyy
            self.sxy = lm * self.sxy + w @ pxy
            self.w1 = lm * self.w1 + float(w.sum())
            self.w2 = lm * lm * self.w2 + float(np.sum(w * w))
        self.n += m

    def spectra(self):
        if self.n == 0:
            nan = np.full(self.n_bins, np.nan)
            return nan, nan.copy(), nan + 0j, 0, 0.0
        return (
            self.sxx / self.w1,
            self.syy / self.w1,
            self.sxy / self.w1,
            self.n,
            self.w1 * self.w1 / self.w2,
        )
