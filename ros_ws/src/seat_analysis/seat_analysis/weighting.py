"""ISO 2631-1 whole-body frequency weightings Wk and Wd (Annex A, ISO 8041), exact (no ROS).

`weighting_response` is the analog H; `WeightingFilter` weights a stream block by block
with a causal FIR sampled from H (exact up to 0.4 fs, rolled off to Nyquist), run as a
zero-latency partitioned FFT convolution; `weight` weights a whole record offline.
Design and accuracy: docs/analysis.md, ISO 2631-1 weighting.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import scipy.fft
import scipy.signal

__all__ = [
    "ISO2631_TABLE3",
    "TABLE3_MISPRINTS",
    "THIRD_OCTAVE_HZ",
    "WEIGHTINGS",
    "WeightingFilter",
    "band_limited_response",
    "weight",
    "weighting_factor",
    "weighting_response",
]

_Q_BUTTERWORTH = 1.0 / math.sqrt(2.0)

# ISO 2631-1:1997 Table A.2 / ISO 8041: band-limiting (f1, Q1, f2, Q2),
# a-v transition (f3, f4, Q4), upward step (f5, Q5, f6, Q6), gain K. Frequencies in Hz.
# A stage whose constants are '-' in the standard is None here and is left out of H.
WEIGHTINGS: dict[str, dict[str, float | None]] = {
    "Wk": {  # vertical (z), seat surface
        "f1": 0.4,
        "Q1": _Q_BUTTERWORTH,
        "f2": 100.0,
        "Q2": _Q_BUTTERWORTH,
        "f3": 12.5,
        "f4": 12.5,
        "Q4": 0.63,
        "f5": 2.37,
        "Q5": 0.91,
        "f6": 3.35,
        "Q6": 0.91,
        "K": 1.0,
    },
    "Wd": {  # horizontal (x, y), seat surface
        "f1": 0.4,
        "Q1": _Q_BUTTERWORTH,
        "f2": 100.0,
        "Q2": _Q_BUTTERWORTH,
        "f3": 2.0,
        "f4": 2.0,
        "Q4": 0.63,
        "f5": None,
        "Q5": None,
        "f6": None,
        "Q6": None,
        "K": 1.0,
    },
}

# Nominal one-third-octave centre frequencies of ISO 2631-1's range, 0.5 .. 80 Hz
# (preferred numbers; the exact centres are 10**(n/10)).
THIRD_OCTAVE_HZ: tuple[float, ...] = (
    0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0,
    25.0, 31.5, 40.0, 50.0, 63.0, 80.0,
)  # fmt: skip

# ISO 2631-1:1997 Table 3, weighting factors x 1000 at the nominal band frequencies.
# Values as printed; cross-checked against three independent public transcriptions of
# the table, which agree with each other digit for digit. Every entry equals the Annex A
# formula evaluated at the *nominal* frequency, rounded to the printed digits (3
# significant figures, integers above 1000), with one exception: Wd at 10 Hz is printed
# 212 but the formula gives 201.7 (its neighbours 253 and 161 fit the formula to 0.1 %),
# so 212 looks like a misprint of 202; use `weighting_factor` for computation.
ISO2631_TABLE3: dict[str, dict[float, float]] = {
    "Wk": dict(zip(THIRD_OCTAVE_HZ, (
        418, 459, 477, 482, 484, 494, 531, 631, 804, 967, 1039, 1054, 1036, 988, 902, 768, 636,
        513, 405, 314, 246, 186, 132,
    ), strict=True)),
    "Wd": dict(zip(THIRD_OCTAVE_HZ, (
        853, 944, 992, 1011, 1008, 968, 890, 776, 642, 512, 409, 323, 253, 212, 161, 125, 100,
        80.0, 63.2, 49.4, 38.8, 29.5, 21.1,
    ), strict=True)),
}  # fmt: skip
# (kind, nominal Hz) -> the Annex A formula's value x 1000, rounded like the table.
TABLE3_MISPRINTS: dict[tuple[str, float], float] = {("Wd", 10.0): 202}

_MIN_FS = 10.0  # Hz: the weighting starts at 0.5 Hz; below ~10 Hz the delay grows to seconds
_IR_DURATION_S = 10.0  # FIR length: the slowest pole pair (0.4 Hz, Q 1/sqrt2) decays 2e-8
_TAPER_START = 0.4  # band-limit roll-off from 0.4 fs ...
_TAPER_END = 0.5  # ... to zero at the Nyquist frequency
_MAX_PRE_RINGING = 256  # samples of pre-ringing the filter may keep (the delay search range)
_ACCURACY = 2.0e-4  # target max |R e^{jwD} / H - 1| over 0.5 Hz .. min(80 Hz, 0.4 fs)


# --------------------------------------------------------------------------- validation
def check_kind(kind) -> str:
    if kind not in WEIGHTINGS:
        raise ValueError(f"unknown weighting {kind!r} (known: {', '.join(WEIGHTINGS)})")
    return kind


def check_positive(name: str, value, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number [{unit}], got {value!r}")
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive finite number [{unit}], got {value}")
    return value


def check_fs(fs, minimum: float = 0.0) -> float:
    fs = check_positive("fs", fs, "Hz")
    if fs < minimum:
        raise ValueError(f"fs = {fs:g} Hz is below {minimum:g} Hz (the weighting starts at 0.5 Hz)")
    return fs


def as_1d(name: str, x) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(x, dtype=float))
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {arr.shape}")
    return arr


# ------------------------------------------------------------------------ exact weighting
def weighting_response(kind: str, f_hz) -> np.ndarray:
    """Exact complex frequency weighting H(j 2 pi f) of ISO 2631-1 Annex A (ISO 8041).

    kind: "Wk" or "Wd". f_hz: frequency [Hz], scalar or array (negative frequencies give
    the complex conjugate). Returns a complex ndarray of f_hz's shape, dimensionless
    (weighted acceleration per unweighted acceleration).
    """
    c = WEIGHTINGS[check_kind(kind)]
    s = 2j * np.pi * np.asarray(f_hz, dtype=float)

    def w(name):
        return 2.0 * np.pi * c[name]

    # Band limiting, ISO 2631-1 Eq. (A.1), (A.2): 2nd-order Butterworth high- and low-pass.
    w1, w2 = w("f1"), w("f2")
    h = s**2 / (s**2 + w1 * s / c["Q1"] + w1**2)
    h = h * w2**2 / (s**2 + w2 * s / c["Q2"] + w2**2)
    # Acceleration-velocity transition, Eq. (A.3).
    if c["f3"] is not None:
        w3, w4 = w("f3"), w("f4")
        h = h * c["K"] * (1.0 + s / w3) / (1.0 + s / (c["Q4"] * w4) + (s / w4) ** 2)
    # Upward step, Eq. (A.4): |Hs| = (f5/f6)^2 at DC, 1 at high frequency.
    if c["f5"] is not None:
        w5, w6 = w("f5"), w("f6")
        h = h * (s**2 + w5 * s / c["Q5"] + w5**2) / (s**2 + w6 * s / c["Q6"] + w6**2)
    return np.asarray(h, dtype=complex)


def weighting_factor(kind: str, f_hz) -> np.ndarray:
    """|H(j 2 pi f)|: the ISO 2631-1 weighting factor at f_hz [Hz] (Table 3 is 1000 x this)."""
    return np.abs(weighting_response(kind, f_hz))


def _taper(f_hz: np.ndarray, fs: float) -> np.ndarray:
    """Smooth roll-off 1 -> 0 from 0.4 fs to fs/2 (C3-continuous 7th-order smoothstep)."""
    u = np.clip((np.abs(f_hz) - _TAPER_START * fs) / ((_TAPER_END - _TAPER_START) * fs), 0, 1)
    return 1.0 - u**4 * (35.0 - 84.0 * u + 70.0 * u**2 - 20.0 * u**3)


def band_limited_response(kind: str, f_hz, fs: float) -> np.ndarray:
    """The response the digital weighting realises at sample rate fs [Hz]: the exact H up
    to 0.4 fs, rolled smoothly to zero at fs/2 (a real sampled filter cannot have the
    complex value H(fs/2) at the Nyquist frequency; the standard's band ends at 80 Hz).
    """
    fs = check_fs(fs, _MIN_FS)
    f = np.asarray(f_hz, dtype=float)
    return weighting_response(kind, f) * _taper(f, fs)


# ------------------------------------------------------------------------ FIR design
@functools.lru_cache(maxsize=32)
def _design(kind: str, fs: float) -> tuple[np.ndarray, int, float]:
    """(taps, delay in samples, realised max relative error) for (kind, fs).

    Taps = inverse DFT of the band-limited exact H on an N-point grid (period N/fs >= 20 s,
    so the 10 s impulse response does not alias), keeping the first L = 10 s of it and
    the last D samples (negative times: the pre-ringing of the Nyquist roll-off), D the
    smallest delay for which the response over 0.5 Hz .. min(80 Hz, 0.4 fs) is within
    _ACCURACY of H (complex relative error, so magnitude and phase).
    """
    n_ir = int(math.ceil(_IR_DURATION_S * fs))
    n_pre = _MAX_PRE_RINGING
    nfft = 1 << int(math.ceil(math.log2(2 * (n_ir + n_pre))))
    grid = np.fft.rfftfreq(nfft, 1.0 / fs)
    hb = band_limited_response(kind, grid, fs)
    hb[-1] = hb[-1].real  # Nyquist bin of a real sequence (the taper makes it 0 anyway)
    h = np.fft.irfft(hb, nfft)

    # Error of discarding the pre-ringing before -D, for every D at once: cumulative sums
    # of its DTFT terms over the band where the filter must be exact.
    f_chk = np.geomspace(0.5, min(80.0, _TAPER_START * fs), 160)
    h_chk = weighting_response(kind, f_chk)
    m = np.arange(-n_pre, 0)
    terms = h[nfft - n_pre :][None, :] * np.exp(-2j * np.pi * np.outer(f_chk, m) / fs)
    dropped = np.cumsum(terms, axis=1)  # column j: sum over m = -n_pre .. -n_pre + j
    rel = np.max(np.abs(dropped / h_chk[:, None]), axis=0)  # drop all m < -D: col n_pre-D-1
    delay = n_pre
    for d in range(n_pre):
        if rel[n_pre - d - 1] <= _ACCURACY:
            delay = d
            break
    taps = np.concatenate([h[nfft - delay :], h[:n_ir]]) if delay else h[:n_ir].copy()
    _, realised = scipy.signal.freqz(taps, worN=f_chk, fs=fs)
    err = float(np.max(np.abs(realised * np.exp(2j * np.pi * f_chk * delay / fs) / h_chk - 1)))
    taps.setflags(write=False)
    return taps, delay, err


_BULK_BLOCKS = 8  # whole blocks in one process() call from which they are batched
_BULK_GROUP = 256  # blocks per batched product (memory: group x partitions x bins)


def _partition_size(n_taps: int) -> int:
    """Power of two near sqrt(n_taps): balances direct head cost and partition count."""
    return int(min(1024, max(32, 2 ** round(math.log2(math.sqrt(n_taps))))))


class WeightingFilter:
    """Streaming ISO 2631-1 frequency weighting (exact analog H, docs/analysis.md).

    WeightingFilter(kind, fs): kind "Wk" or "Wd", fs the sample rate [Hz] (>= 10 Hz).
    process(x_block) -> y_block: acceleration [m/s^2] in, weighted acceleration [m/s^2]
    out, same length, any block sizes (the state carries over: the output does not depend
    on how the stream is cut into blocks). Starts from rest, like the analog filter.

    Attributes:
      delay_s / delay_samples: pure delay of the output beyond the analog weighting's own
        phase (0 where the Nyquist frequency is far above 80 Hz; docs/analysis.md).
        The weighting's own phase is realised exactly: y(t) = (h_iso * x)(t - delay_s).
      taps: the FIR (read-only), P: partition size, settling_time_s: time after which the
        impulse response stays below 1e-4 of its peak (start transient of a record).
      accuracy: max complex relative error of the realised response vs H over
        0.5 Hz .. min(80 Hz, 0.4 fs), delay removed (<= 2e-4).

    Cost per sample O(P + L/P) (bench/); taps cached per kind and fs.
    Memory: a few hundred kB.
    """

    def __init__(self, kind: str, fs: float):
        self.kind = check_kind(kind)
        self.fs = check_fs(fs, _MIN_FS)
        taps, delay, err = _design(self.kind, self.fs)
        self.taps = taps
        self.delay_samples = int(delay)
        self.delay_s = delay / self.fs
        self.accuracy = err
        big = np.abs(taps) > 1e-4 * np.max(np.abs(taps))
        self.settling_time_s = (int(np.nonzero(big)[0][-1]) + 1) / self.fs

        P = _partition_size(len(taps))
        self.P = P
        self._head = np.zeros(P)  # taps 0 .. P-1, applied directly (zero latency)
        self._head[: min(P, len(taps))] = taps[:P]
        rest = np.asarray(taps[P:])  # taps P .. L-1, in K partitions of P
        K = max(1, int(math.ceil(len(rest) / P)))
        parts = np.zeros((K, 2 * P))
        padded = np.zeros(K * P)
        padded[: len(rest)] = rest
        parts[:, :P] = padded.reshape(K, P)
        self._G = np.fft.rfft(parts, axis=1)  # spectra of the tail partitions
        self._K = K
        self._order = np.arange(K)
        self.reset()

    def reset(self) -> None:
        """Back to rest (all past input zero)."""
        P, K = self.P, self._K
        self._hist = np.zeros(P - 1)  # last P-1 inputs, for the direct head
        self._blk = np.zeros(P)  # block being filled
        self._fill = 0
        self._prev = np.zeros(P)  # last complete block
        self._fdl = np.zeros((K, P + 1), dtype=complex)  # spectra of past 2P segments
        self._ptr = 0
        self._tail = np.zeros(P)  # tail-partition output for the block being filled

    def _advance(self) -> None:
        # Uniformly partitioned overlap-save: the block just completed (with the one
        # before) enters the frequency-domain delay line; the tail taps' contribution to
        # the *next* block only needs inputs up to this one, so it is ready in advance.
        P = self.P
        self._ptr = (self._ptr + 1) % self._K
        self._fdl[self._ptr] = np.fft.rfft(np.concatenate([self._prev, self._blk]))
        idx = (self._ptr - self._order) % self._K
        acc = np.einsum("kf,kf->f", self._G, self._fdl[idx])
        self._tail = np.fft.irfft(acc, 2 * P)[P:]
        self._prev, self._blk = self._blk, self._prev

    def _advance_bulk(self, x: np.ndarray, y: np.ndarray) -> None:
        # _advance over whole blocks at once (a record offline): the same rfft, einsum and
        # irfft per block, batched, so the output is bit-identical to block by block
        # (tests/test_weighting.py); y += each block's tail contribution, in place.
        P, K = self.P, self._K
        blocks = x.reshape(-1, P)
        m = len(blocks)
        segs = np.empty((m, 2 * P))
        segs[0, :P] = self._prev
        segs[1:, :P] = blocks[:-1]
        segs[:, P:] = blocks
        spectra = np.fft.rfft(segs, axis=1)
        past = (self._ptr - np.arange(K - 1, -1, -1)) % K  # the delay line, oldest first
        line = np.concatenate([self._fdl[past], spectra])
        y[:P] += self._tail
        out = y.reshape(-1, P)
        # window[s, :, k] = line[L-1-s-k] (a view, no copy): block j needs line[K+j-k]
        L = len(line)
        window = np.lib.stride_tricks.sliding_window_view(line[::-1], K, axis=0)
        for j0 in range(0, m, _BULK_GROUP):
            j = np.arange(j0, min(m, j0 + _BULK_GROUP))
            s0, s1 = L - 1 - K - j0, L - 1 - K - j[-1]
            lagged = window[s0 : s1 - 1 if s1 > 0 else None : -1]
            acc = np.einsum("kf,jfk->jf", self._G, lagged)
            tails = np.fft.irfft(acc, 2 * P, axis=1)[:, P:]
            inner = j < m - 1
            out[j[inner] + 1] += tails[inner]
            if not inner[-1]:
                self._tail = tails[-1].copy()
        first = max(0, m - K)
        self._fdl[(self._ptr + 1 + np.arange(first, m)) % K] = spectra[first:]
        self._ptr = (self._ptr + m) % K
        self._prev = blocks[-1].copy()
        self._blk = np.zeros(P)

    def process(self, x_block) -> np.ndarray:
        """Weight the next samples of the stream; returns as many output samples."""
        x = as_1d("x_block", x_block)
        n = len(x)
        if n == 0:
            return np.zeros(0)
        P = self.P
        ext = np.concatenate([self._hist, x])
        with np.errstate(invalid="ignore", over="ignore"):
            if n > 4096:
                y = scipy.signal.oaconvolve(ext, self._head, mode="valid")
            else:
                y = np.convolve(ext, self._head, mode="valid")
            self._hist = ext[len(ext) - (P - 1) :]
            pos = 0
            while pos < n:
                whole = (n - pos) // P
                if self._fill == 0 and whole >= _BULK_BLOCKS:
                    self._advance_bulk(x[pos : pos + whole * P], y[pos : pos + whole * P])
                    pos += whole * P
                    continue
                r = min(P - self._fill, n - pos)
                y[pos : pos + r] += self._tail[self._fill : self._fill + r]
                self._blk[self._fill : self._fill + r] = x[pos : pos + r]
                self._fill += r
                pos += r
                if self._fill == P:
                    self._advance()
                    self._fill = 0
        return y

    def frequency_response(self, f_hz) -> np.ndarray:
        """Realised complex response of the taps at f_hz [Hz] (includes delay_s)."""
        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
        return scipy.signal.freqz(self.taps, worN=f, fs=self.fs)[1]


def weight(x, fs: float, kind: str = "Wk", axis: int = -1) -> np.ndarray:
    """Frequency-weight a whole record offline [m/s^2 -> m/s^2], with no delay.

    Multiplies the record's rfft, zero-padded by the impulse response's 10 s (so nothing
    wraps around), by the band-limited exact H (see `band_limited_response`); the record
    is taken to start from rest, as in `WeightingFilter`. Equals WeightingFilter(kind,
    fs).process(x) advanced by its delay_samples, to its accuracy (2e-4).
    """
    kind = check_kind(kind)
    fs = check_fs(fs, _MIN_FS)
    x = np.asarray(x, dtype=float)
    if x.ndim == 0:
        raise ValueError("x must be an array of samples, got a scalar")
    n = x.shape[axis]
    if n == 0:
        return np.zeros_like(x)
    pad = int(math.ceil(_IR_DURATION_S * fs)) + _MAX_PRE_RINGING
    nfft = scipy.fft.next_fast_len(n + pad, real=True)
    hb = band_limited_response(kind, np.fft.rfftfreq(nfft, 1.0 / fs), fs)
    hb[-1] = hb[-1].real
    shape = [1] * x.ndim
    shape[axis] = len(hb)
    with np.errstate(invalid="ignore", over="ignore"):
        spec = scipy.fft.rfft(x, nfft, axis=axis) * hb.reshape(shape)
        y = scipy.fft.irfft(spec, nfft, axis=axis)
    return np.take(y, np.arange(n), axis=axis)
