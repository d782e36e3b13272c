"""Aligned output: continuous segments of the grid, gravity/DC removed with one filter on both
streams and restarted per segment, emitted as AlignedBlocks (docs/analysis.md, Ingestion).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

DC_MODES = ("highpass", "mean", "none")


@dataclass(frozen=True, eq=False)
class AlignedBlock:
    """Aligned uniform samples: ``floor[i]`` and ``seat[i]`` at time ``t0_s + i / fs``.

    ``starts_new_segment``: the block does not continue the previous one (first block, or a
    long gap in either stream came before it); estimators must not overlap windows across it.
    """

    t0_s: float
    fs: float
    floor: np.ndarray
    seat: np.ndarray
    starts_new_segment: bool

    def __len__(self) -> int:
        return int(self.floor.size)

    @property
    def times_s(self) -> np.ndarray:
        return self.t0_s + np.arange(self.floor.size) / self.fs


class _Segment:
    __slots__ = ("count", "csum", "key", "last_n", "new", "pend", "pend_count", "ready", "zi")

    def __init__(self, key):
        self.key = key
        self.last_n = None
        self.new = True  # next emitted block starts the segment
        self.ready = False  # DC state initialised
        self.pend: list = []  # (n0, floor, seat, flags) held back until DC init
        self.pend_count = 0
        self.zi = None  # [floor_zi, seat_zi] for "highpass"
        self.csum = None  # [floor_sum, seat_sum] for "mean"
        self.count = 0


class SegmentWriter:
    """Turns aligned grid ranges into blocks: one segment per continuous run of grid indices
    of one pair of stream segments; DC removal started at the mean of its first ``init_s``
    (held back until complete); counts samples, interpolated samples, segments and gaps.
    """

    def __init__(self, mode: str, cutoff_hz: float, order: int, init_s: float) -> None:
        self.mode, self.cutoff_hz, self.order, self.init_s = mode, cutoff_hz, order, init_s
        self.reset()

    def reset(self) -> None:
        self.fs: float | None = None
        self.anchor = math.nan
        self.sos = None
        self.zi = None
        self.n_init = 1
        self.seg: _Segment | None = None
        self.n_out = 0
        self.n_interp = 0
        self.n_segments = 0
        self.n_gaps = 0

    def start(self, fs: float, anchor: float) -> None:
        """The grid is known: t = anchor + n / fs."""
        self.fs, self.anchor = fs, anchor
        if self.mode == "highpass":
            fc = min(self.cutoff_hz, 0.4 * fs)
            self.sos = signal.butter(self.order, fc, "highpass", fs=fs, output="sos")
            self.zi = signal.sosfilt_zi(self.sos)
        self.n_init = max(1, int(round(self.init_s * fs)))

    def open_before(self, n: int) -> bool:
        """A segment is open that ended before grid index n - 1."""
        return self.seg is not None and self.seg.last_n < n - 1

    def feed(self, n1, fv, sv, flag, key, blocks) -> None:
        """Values of grid indices n1.. of both streams (segment ids `key`) into `blocks`."""
        seg = self.seg
        if seg is None or seg.key != key or seg.last_n != n1 - 1:
            if seg is not None:
                self.end_segment(blocks)
            seg = self.seg = _Segment(key)
            if self.n_segments:
                self.n_gaps += 1
            self.n_segments += 1
        seg.last_n = n1 + fv.size - 1
        if self.mode == "none" or seg.ready:
            self._emit(seg, n1, fv, sv, flag, blocks)
            return
        seg.pend.append((n1, fv, sv, flag))
        seg.pend_count += fv.size
        if seg.pend_count >= self.n_init:
            self._init_segment(seg, blocks)

    def end_segment(self, blocks) -> None:
        seg = self.seg
        if seg is not None and not seg.ready and seg.pend_count:
            self._init_segment(seg, blocks)
        self.seg = None

    def _init_segment(self, seg: _Segment, blocks) -> None:
        n1 = seg.pend[0][0]
        fv = np.concatenate([p[1] for p in seg.pend])
        sv = np.concatenate([p[2] for p in seg.pend])
        flag = np.concatenate([p[3] for p in seg.pend])
        seg.pend = []
        w = min(self.n_init, fv.size)
        mf, ms = float(np.mean(fv[:w])), float(np.mean(sv[:w]))
        if self.mode == "highpass":
            seg.zi = [self.zi * mf, self.zi * ms]
        else:
            seg.csum = [0.0, 0.0]
            seg.count = 0
        seg.ready = True
        self._emit(seg, n1, fv, sv, flag, blocks, window=(w, mf, ms))

    def _emit(self, seg: _Segment, n1, fv, sv, flag, blocks, window=None) -> None:
        if self.mode == "highpass":
            fv, seg.zi[0] = signal.sosfilt(self.sos, fv, zi=seg.zi[0])
            sv, seg.zi[1] = signal.sosfilt(self.sos, sv, zi=seg.zi[1])
        elif self.mode == "mean":
            fv, sv = (self._minus_mean(seg, i, x, window) for i, x in enumerate((fv, sv)))
            seg.count += fv.size
        blocks.append(AlignedBlock(self.anchor + n1 / self.fs, self.fs, fv, sv, seg.new))
        seg.new = False
        self.n_out += int(fv.size)
        self.n_interp += int(np.count_nonzero(flag))

    @staticmethod
    def _minus_mean(seg: _Segment, idx: int, x, window):
        """x minus the running mean since the segment start (the first window's mean within
        the window).
        """
        cs = np.cumsum(np.concatenate(([seg.csum[idx]], x)))[1:]
        cnt = seg.count + np.arange(1, x.size + 1, dtype=float)
        y = x - cs / cnt
        if window is not None:
            w, m = window[0], window[1 + idx]
            y[:w] = x[:w] - m
        seg.csum[idx] = float(cs[-1])
        return y
