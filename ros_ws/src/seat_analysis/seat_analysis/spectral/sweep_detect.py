"""Is the input a sweep? A detector on 1 s frames, and the hint from an excitation-frequency
track (docs/analysis.md, Sweep detection).
"""

from __future__ import annotations

import numpy as np
from scipy import signal as _signal

from seat_common.validation import positive_number as _positive


class SweepDetector:
    """Tell whether the input is a sweep (docs/analysis.md, Sweep detection).

    1 s frames of the input, detrended, Hann window, zero-padded 8x. A frame is tonal when
    >= 80 % of its power lies within +-2.5 frame bins of the peak; its peak frequency is
    refined by a parabola through the log power. A sweep is a run of consecutive tonal
    frames whose peak track, over the last 8, 16, 32 or 60 frames, is smooth (quadratic fit
    residual <= 0.1 Hz r.m.s.), monotonic, moves by >= max(1 Hz, 5 x residual) and fast
    enough to cross >= 2 Welch bins within one Welch segment (|rate| >= 2 / T_seg^2), and
    whose frame energy is smooth too (quadratic fit of log energy, residual <= 0.25: a swept
    sine has a smooth envelope, narrowband random a fading one).
    Silent frames (energy < 1e-9 of the largest) are skipped. A detected sweep is latched.
    """

    FRAME_S = 1.0
    TONAL_FRACTION = 0.8
    TONAL_HALF_WIDTH_BINS = 2.5
    WINDOWS = (8, 16, 32, 60)
    MAX_RESIDUAL_HZ = 0.1
    MIN_CHANGE_HZ = 1.0
    MAX_LOG_ENERGY_RESIDUAL = 0.25
    PAD = 8

    def __init__(self, fs, segment_s):
        self.fs = fs
        self.n = max(16, int(round(fs * self.FRAME_S)))
        self.frame_s = self.n / fs
        self.min_rate = 2.0 / segment_s**2
        self.win = _signal.get_window("hann", self.n)
        self.buf = np.empty(self.n)
        self.reset()

    def reset(self):
        self.p = 0
        self.run_t: list[float] = []
        self.run_f: list[float] = []
        self.run_e: list[float] = []
        self.sweep = False
        self.kind = "unknown"
        self.non_tonal = 0
        self.e_max = 0.0
        self.index = 0  # frames seen (including silent ones): the time axis of the track
        self.frames = 0  # non-silent frames judged

    def discard_partial(self):
        self.p = 0

    def feed(self, x):
        n = x.size
        if self.p + n < self.n:
            self.buf[self.p : self.p + n] = x
            self.p += n
            return
        d = np.concatenate([self.buf[: self.p], x])
        m = d.size // self.n
        frames = d[: m * self.n].reshape(m, self.n)
        rest = d.size - m * self.n
        self.buf[:rest] = d[m * self.n :]
        self.p = rest
        for i0 in range(0, m, 256):
            self._frames(frames[i0 : i0 + 256])

    def _frames(self, frames):
        frames = frames - frames.mean(axis=1, keepdims=True)
        energy = np.einsum("ij,ij->i", frames, frames)
        nfft = self.PAD * self.n
        P = np.abs(np.fft.rfft(frames * self.win, nfft, axis=1)) ** 2
        nb = P.shape[1]
        total = P.sum(axis=1)
        ip = np.argmax(P, axis=1)
        hw = int(round(self.TONAL_HALF_WIDTH_BINS * self.PAD))
        c = np.cumsum(P, axis=1)
        rows = np.arange(P.shape[0])
        lo = np.clip(ip - hw, 0, nb - 1)
        hi = np.clip(ip + hw, 0, nb - 1)
        inside = c[rows, hi] - c[rows, lo] + P[rows, lo]
        # parabolic refinement of the peak on log power
        a = np.log(P[rows, np.clip(ip - 1, 0, nb - 1)] + 1e-300)
        b = np.log(P[rows, ip] + 1e-300)
        g = np.log(P[rows, np.clip(ip + 1, 0, nb - 1)] + 1e-300)
        den = a - 2 * b + g
        with np.errstate(divide="ignore", invalid="ignore"):
            delta = np.where((ip > 0) & (ip < nb - 1) & (den < 0), 0.5 * (a - g) / den, 0.0)
        fpk = (ip + np.clip(delta, -0.5, 0.5)) * self.fs / nfft
        for k in range(frames.shape[0]):
            self.index += 1
            self.e_max = max(self.e_max, energy[k])
            if energy[k] <= 1e-9 * self.e_max or total[k] <= 0.0:
                continue  # silence (e.g. after the end of a sweep): neither tonal nor not
            self.frames += 1
            if inside[k] >= self.TONAL_FRACTION * total[k]:
                self.run_t.append(self.index * self.frame_s)
                self.run_f.append(float(fpk[k]))
                self.run_e.append(float(np.log(energy[k])))
                keep = self.WINDOWS[-1]
                del self.run_t[:-keep], self.run_f[:-keep], self.run_e[:-keep]
                self.non_tonal = 0
                self._judge_run()
            else:
                self.run_t, self.run_f, self.run_e = [], [], []
                self.non_tonal += 1
                if not self.sweep and self.non_tonal >= 3:
                    self.kind = "random"

    def _judge_run(self):
        if self.sweep or len(self.run_f) < self.WINDOWS[0]:
            return
        t_all, f_all = np.asarray(self.run_t), np.asarray(self.run_f)
        e_all = np.asarray(self.run_e)
        for w in self.WINDOWS:
            if w > t_all.size:
                break
            t, f, e = t_all[-w:] - t_all[-w:].mean(), f_all[-w:], e_all[-w:]
            c = np.polyfit(t, f, 2)
            resid = float(np.sqrt(np.mean((np.polyval(c, t) - f) ** 2)))
            # a swept sine has a smooth envelope; narrowband random a fading (Rayleigh) one
            ce = np.polyfit(t, e, 2)
            e_resid = float(np.sqrt(np.mean((np.polyval(ce, t) - e) ** 2)))
            span = float(t[-1] - t[0])
            change = float(np.polyval(c, t[-1]) - np.polyval(c, t[0]))
            # monotonic: the fitted slope keeps its sign over the window
            slopes = 2 * c[0] * np.array([t[0], t[-1]]) + c[1]
            monotonic = bool(np.all(slopes * np.sign(change) > 0))
            if (
                resid <= self.MAX_RESIDUAL_HZ
                and monotonic
                and e_resid <= self.MAX_LOG_ENERGY_RESIDUAL
                and abs(change) >= max(self.MIN_CHANGE_HZ, 5.0 * resid)
                and abs(change) / span >= self.min_rate
            ):
                self.sweep = True
                self.kind = "sweep"
                return
        self.kind = "narrowband"


def classify_frequency_track(frequency_hz, tolerance_hz: float = 0.01) -> str | None:
    """Excitation hint from instantaneous-frequency samples [Hz] (the simulator's
    ``excitation/frequency`` topic): all NaN -> "random"; finite and spanning more than
    ``tolerance_hz`` -> "sweep"; finite and constant -> "sine"; nothing -> None.
    """
    f = np.asarray(frequency_hz, dtype=float).ravel()
    if f.size == 0:
        return None
    good = f[np.isfinite(f)]
    if good.size == 0:
        return "random"
    if float(good.max() - good.min()) > _positive("tolerance_hz", tolerance_hz):
        return "sweep"
    return "sine"
