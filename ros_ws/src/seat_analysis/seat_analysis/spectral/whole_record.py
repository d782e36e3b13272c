"""The whole record's DTFT on a fine grid, chunk by chunk, band-averaged to the output bins:
the estimate for sweeps (docs/analysis.md, Whole-record spectra).
"""

from __future__ import annotations

import numpy as np

from .spectrum import onesided_scale


class WholeRecordSpectra:
    """DTFT of the whole record on the fine grid j fs / L, L = M nperseg, chunk by chunk.

    The record's end is tapered (raised cosine over TAPER_S, at most 5 % of the record)
    when the spectra are read: a sweep that stops at full amplitude (the paper's ADAMS
    SWEEP) otherwise leaks its last, strongest tone into every bin of the input spectrum and
    ruins the ratio at low frequencies. Input and output get the same taper. The start is
    left as it is: a record that starts at rest satisfies Y = H X exactly there.
    """

    TAPER_S = 1.0

    def __init__(self, fs, nperseg, oversample, n_bins, detrend):
        self.fs, self.nperseg, self.M = fs, nperseg, oversample
        self.L = oversample * nperseg
        self.n_bins = n_bins
        self.half = oversample // 2
        # fine bins needed: up to (n_bins-1) M + M/2, at most L/2 (beyond: conjugate mirror)
        self.nf = min(self.L // 2, (n_bins - 1) * oversample + self.half) + 1
        self.detrend = detrend
        self.scale = onesided_scale(nperseg, n_bins, 1.0)
        self.bx = np.empty(self.L)
        self.by = np.empty(self.L)
        if oversample % 2 == 0:
            self.weights = np.ones(oversample + 1)
            self.weights[[0, -1]] = 0.5
        else:
            self.weights = np.ones(oversample)
        self.reset()

    def reset(self):
        self.p = 0
        self.N = 0
        self.X = np.zeros(self.nf, dtype=complex)
        self.Y = np.zeros(self.nf, dtype=complex)
        self.sums = np.zeros(4)  # sum x, sum y, sum n x, sum n y (for the analytic detrend)
        self.n_taper = max(1, int(round(self.TAPER_S * self.fs)))
        self.tail = np.empty((2, 0))  # the last n_taper samples

    def feed(self, x, y):
        n = x.size
        self.tail = np.hstack([self.tail, np.vstack([x, y])])[:, -self.n_taper :]
        idx = self.N + np.arange(n, dtype=float)
        self.sums += (x.sum(), y.sum(), idx @ x, idx @ y)
        self.N += n
        i = 0
        while i < n:
            take = min(self.L - self.p, n - i)
            if self.p == 0 and take == self.L:  # a whole chunk straight from the input
                self._add(x[i : i + take], y[i : i + take])
            else:
                self.bx[self.p : self.p + take] = x[i : i + take]
                self.by[self.p : self.p + take] = y[i : i + take]
                self.p += take
                if self.p == self.L:
                    self._add(self.bx, self.by)
                    self.p = 0
            i += take

    def _add(self, cx, cy):
        # The chunk starts at a multiple of L: exp(-2 pi i j n0 / L) = 1.
        self.X += np.fft.rfft(cx, self.L)[: self.nf]
        self.Y += np.fft.rfft(cy, self.L)[: self.nf]

    def _trend_dtft(self):
        """DTFT of 1 and of n over n = 0..N-1 at the fine bins j / L (cycles per sample)."""
        N, L = self.N, self.L
        j = np.arange(self.nf, dtype=np.int64)
        z = np.exp(-2j * np.pi * j / L)
        zN = np.exp(-2j * np.pi * ((j * (N % L)) % L) / L)
        zN1 = np.exp(-2j * np.pi * ((j * ((N - 1) % L)) % L) / L)
        d0 = np.empty(self.nf, dtype=complex)
        d1 = np.empty(self.nf, dtype=complex)
        d0[0], d1[0] = N, N * (N - 1) / 2.0
        zz = z[1:]
        d0[1:] = (1.0 - zN[1:]) / (1.0 - zz)
        d1[1:] = zz * (1.0 - N * zN1[1:] + (N - 1) * zN[1:]) / (1.0 - zz) ** 2
        return d0, d1

    def spectra(self):
        N = self.N
        if N == 0:
            nan = np.full(self.n_bins, np.nan)
            return nan, nan.copy(), nan + 0j, 0, 0.0
        X, Y = self.X.copy(), self.Y.copy()
        if self.p:
            X += np.fft.rfft(self.bx[: self.p], self.L)[: self.nf]
            Y += np.fft.rfft(self.by[: self.p], self.L)[: self.nf]
        coef = np.zeros((2, 2))  # (a, b) of the removed trend a + b n, for x and y
        if self.detrend:
            d0, d1 = self._trend_dtft()
            sx, sy, snx, sny = self.sums
            if self.detrend == "linear" and N > 1:
                sn, snn = N * (N - 1) / 2.0, (N - 1) * N * (2 * N - 1) / 6.0
                den = N * snn - sn * sn
                bx, by = (N * snx - sn * sx) / den, (N * sny - sn * sy) / den
                coef[:] = [[(sx - bx * sn) / N, bx], [(sy - by * sn) / N, by]]
            else:
                coef[:, 0] = sx / N, sy / N
            X -= coef[0, 0] * d0 + coef[0, 1] * d1
            Y -= coef[1, 0] * d0 + coef[1, 1] * d1
        m = min(self.n_taper, N // 20)
        if m >= 2:
            # subtract (1 - w) x over the (detrended) end: X_tapered = X - DTFT((1 - w) x)
            ramp = 0.5 * (1.0 - np.cos(np.pi * (np.arange(m) + 0.5) / m))  # 0 -> 1
            end = N - m + np.arange(m)
            tail = self.tail[:, -m:] - (coef[:, :1] + coef[:, 1:] * end)
            cut = np.zeros((2, self.L))
            np.add.at(cut, (slice(None), end % self.L), tail * ramp)
            C = np.fft.rfft(cut, self.L, axis=1)[:, : self.nf]
            X -= C[0]
            Y -= C[1]
        pxx = X.real**2 + X.imag**2
        pyy = Y.real**2 + Y.imag**2
        pxy = np.conj(X) * Y
        bxx, byy, bxy = (self._band(p) for p in (pxx, pyy, pxy))
        s = self.scale / (self.fs * N)
        t = N / self.fs
        n_eff = float(min(max(t * self.fs / self.nperseg, 1.0), self.M))
        return bxx * s, byy * s, bxy * s, 1, n_eff

    def _band(self, p):
        """Weighted mean of fine bins kM - h .. kM + h for each output bin k (conjugate
        mirror below 0 and above L/2: the record is real).
        """
        h = self.half if self.M % 2 == 0 else (self.M - 1) // 2
        K, M = self.n_bins, self.M
        hi_needed = (K - 1) * M + h
        top = self.L // 2
        idx = np.arange(-h, hi_needed + 1)
        src = np.abs(idx)
        conj = idx < 0
        over = src > top
        src = np.where(over, self.L - src, src)
        conj = conj ^ over
        vals = p[src]
        if np.iscomplexobj(p):
            vals = np.where(conj, np.conj(vals), vals)
        out = np.zeros(K, dtype=p.dtype)
        for i, w in enumerate(self.weights):
            out += w * vals[i::M][:K]
        return out / self.weights.sum()
