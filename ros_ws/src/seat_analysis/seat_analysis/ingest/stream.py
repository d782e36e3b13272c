"""One input stream of the aligner: intake with rejection counts, the stamp buffer, and its
resampling onto the output grid (docs/analysis.md, Ingestion).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal

from .interpolation import interpolate
from .rate import SNAP_REL_TOL

MAX_ABS_STAMP_S = 1e11  # |stamp| beyond this (3000 years) is not a usable number
MAX_ABS_VALUE = 1e6  # |acceleration| beyond this [m/s^2] is not a usable number
_SNAP_STAMP_PERIODS = 1e-4  # grid time this close (in periods) to a stamp takes the sample
_SNAP_STAMP_ULPS = 2.0  # ... or this close in ulps of the stamps (float64 resolution)
_GAP_PERIODS = 1.5  # an interval longer than this (in periods) is a gap (drop)
_DEFAULT_GAP_PERIODS = 5.0  # default max_interp_gap_s in periods of each stream
_FIR_ATTEN_DB = 80.0
JUMP_BACK_S = 0.1  # a stamp this far [s] before the newest accepted one is a jump back
_IRREGULAR = 0.1  # |d2 - d1| / (d2 + d1) above this: two intervals differ (interleaving)


class Stream:
    """Per-stream intake state, buffer and resampling configuration."""

    __slots__ = (
        "D",
        "Ds",
        "chunks",
        "closed_until",
        "d_last",
        "forced",
        "fw",
        "gap_thresh",
        "h",
        "head_is_start",
        "jump_run",
        "k",
        "last",
        "max_gap",
        "max_seen",
        "n_alternating",
        "n_dup",
        "n_future",
        "n_gaps",
        "n_jumps",
        "n_late",
        "n_missing",
        "n_nan",
        "n_ooo",
        "n_pairs",
        "n_received",
        "name",
        "other",
        "period",
        "pt",
        "pv",
        "r_last",
        "rate",
        "seg_base",
        "tail",
        "tb",
        "tol",
        "vb",
    )

    def __init__(self, name: str):
        self.name = name
        self.other: Stream | None = None
        self.reset()

    def reset(self) -> None:
        self.pt: list = []  # pending accepted scalar samples (push_sample)
        self.pv: list = []
        self.chunks: list = []  # pending accepted arrays (push), in arrival order
        self.last = -math.inf  # last accepted stamp
        self.max_seen = -math.inf  # newest finite stamp received (for max_future_s)
        self.tail = -math.inf  # newest stamp merged into the buffer
        self.tb = np.empty(0)  # retained accepted stamps (absolute) and values
        self.vb = np.empty(0)
        self.head_is_start = True  # tb[0] begins a segment
        self.seg_base = 0  # id of the segment tb[0] belongs to
        self.forced: list = []  # stamps after which a segment break is forced
        self.closed_until = -math.inf
        self.rate = None
        self.period = self.max_gap = self.gap_thresh = self.tol = math.nan
        self.k, self.h, self.D, self.Ds, self.fw = 1, None, 0, 0.0, math.nan
        self.n_received = self.n_nan = self.n_ooo = self.n_dup = 0
        self.n_future = self.n_late = self.n_gaps = 0
        self.n_jumps = 0  # backward stamp jumps (a restarted clock): each breaks the segment
        self.jump_run = 0  # samples of the jump back under way (not yet resumed)
        self.n_missing = 0  # samples missing in the stamps' drops and gaps (estimated)
        # consecutive stamp intervals d1, d2: r = (d2 - d1) / (d2 + d1); two interleaved
        # sources make |r| large with alternating sign (pairs counted, alternating ones)
        self.n_pairs = self.n_alternating = 0
        self.d_last = self.r_last = math.nan

    @property
    def closed_at_tail(self) -> bool:
        """A segment break is forced after the newest buffered sample."""
        return bool(self.forced) and self.forced[-1] == self.tail

    def breaks(self) -> np.ndarray:
        """Bool per buffered interval (i, i+1): a segment break (long gap or forced)."""
        tb = self.tb
        brk = np.diff(tb) > self.max_gap
        if self.forced and tb.size > 1:
            brk |= np.isin(tb[:-1], np.asarray(self.forced))
        return brk

    # ------------------------------------------------------------------ intake
    def accept(self, t: np.ndarray, v: np.ndarray, max_future: float | None) -> None:
        """Queue the acceptable samples of 1-D arrays of equal length, counting the others
        per reason, in arrival order.
        """
        n = t.size
        self.n_received += n
        cand = (np.abs(t) <= MAX_ABS_STAMP_S) & (np.abs(v) <= MAX_ABS_VALUE)  # NaN fails too
        n_ok = int(np.count_nonzero(cand))
        self.n_nan += n - n_ok
        if n_ok == 0:
            return
        ref = self.other.max_seen
        self.max_seen = max(self.max_seen, float(t[cand].max()))
        if max_future is not None and ref > -math.inf:
            fut = cand & (t > ref + max_future)
            n_fut = int(np.count_nonzero(fut))
            if n_fut:
                self.n_future += n_fut
                cand &= ~fut
        tt = np.where(cand, t, -np.inf)
        prev = np.maximum.accumulate(np.concatenate(([self.last], tt)))[:-1]
        acc = cand & (t > prev)
        n_dup = int(np.count_nonzero(cand & (t == prev)))
        self.n_dup += n_dup
        self.n_ooo += int(np.count_nonzero(cand)) - int(np.count_nonzero(acc)) - n_dup
        back = cand & (t < prev - JUMP_BACK_S)
        if self.jump_run or back.any():
            self._track_jumps(back, acc, prev)
        if not acc.any():
            return
        self.last = float(tt.max())
        self._pending_to_chunk()
        self.chunks.append((t[acc], v[acc]))

    def _track_jumps(self, back: np.ndarray, acc: np.ndarray, prev: np.ndarray) -> None:
        """Count the jumps back (runs of >= 2 samples stamped over JUMP_BACK_S before the
        newest accepted one, ended by an accepted sample) and force a segment break after
        the stamp where each resumes; in arrival order, batch-invariant.
        """
        idx = np.flatnonzero(back | acc)
        if idx.size == 0:
            return
        is_back = back[idx]
        edges = np.flatnonzero(np.diff(np.concatenate(([0], is_back.astype(np.int8), [0]))))
        carried, self.jump_run = self.jump_run, 0
        if carried and not is_back[0]:
            self._resume(carried, float(prev[idx[0]]))
            carried = 0
        for a, b in zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True):
            run = b - a + (carried if a == 0 else 0)
            if b < idx.size:  # the accepted sample idx[b] resumes the stream
                self._resume(run, float(prev[idx[b]]))
            else:
                self.jump_run = run

    def _resume(self, run: int, last_stamp: float) -> None:
        if run >= 2:
            self.n_jumps += 1
            if not self.forced or self.forced[-1] != last_stamp:
                self.forced.append(last_stamp)

    def _pending_to_chunk(self) -> None:
        if self.pt:
            self.chunks.append((np.array(self.pt, dtype=float), np.array(self.pv, dtype=float)))
            self.pt = []
            self.pv = []

    def merge(self, aligning: bool) -> None:
        """Move the queued samples into the buffer; once aligning, count gaps and reject
        samples for an interval already given up on (``rejected_late``).
        """
        self._pending_to_chunk()
        if not self.chunks:
            return
        if len(self.chunks) == 1:
            t, v = self.chunks[0]
        else:
            t = np.concatenate([c[0] for c in self.chunks])
            v = np.concatenate([c[1] for c in self.chunks])
        self.chunks = []
        if aligning:
            if t[0] <= self.closed_until:
                keep = t > self.closed_until
                self.n_late += int(t.size - np.count_nonzero(keep))
                t, v = t[keep], v[keep]
                if t.size == 0:
                    return
            dt = np.diff(np.concatenate(([self.tail], t)))
            self._count_intervals(dt if self.tb.size else dt[1:])
            d = dt > self.max_gap
            if self.closed_at_tail:
                d[0] = True
            self.n_gaps += int(np.count_nonzero(d[1:] if self.tb.size == 0 else d))
        self.tb = np.concatenate((self.tb, t)) if self.tb.size else t
        self.vb = np.concatenate((self.vb, v)) if self.vb.size else v
        self.tail = float(t[-1])

    # ------------------------------------------------------------------ resampling
    def configure(self, fs: float, max_gap_s: float | None, stamp_magnitude: float) -> None:
        """Gap thresholds, stamp tolerance and, for a stream faster than the output rate fs,
        the anti-alias FIR (Kaiser, 80 dB, cutoff 0.45 fs) and its decimation factor.
        """
        self.period = 1.0 / self.rate
        self.max_gap = max_gap_s if max_gap_s is not None else _DEFAULT_GAP_PERIODS * self.period
        self.gap_thresh = _GAP_PERIODS * self.period
        self.tol = max(
            _SNAP_STAMP_PERIODS * min(self.period, 1.0 / fs),
            _SNAP_STAMP_ULPS * float(np.spacing(stamp_magnitude)),
        )
        if self.rate > fs * (1.0 + SNAP_REL_TOL):
            k = math.ceil(self.rate / fs - 1e-9)
            fw = k * fs
            numtaps, beta = signal.kaiserord(_FIR_ATTEN_DB, 0.1 * fs / (0.5 * fw))
            numtaps |= 1
            self.k, self.fw = k, fw
            self.h = signal.firwin(numtaps, 0.45 * fs, window=("kaiser", beta), fs=fw)
            self.D = (numtaps - 1) // 2
            self.Ds = self.D / fw
        else:
            self.k, self.fw, self.h, self.D, self.Ds = 1, fs, None, 0, 0.0
        self.n_gaps += int(np.count_nonzero(self.breaks()))
        self._count_intervals(np.diff(self.tb))

    def _count_intervals(self, dt: np.ndarray) -> None:
        """Missing samples in the drops and gaps of stamp intervals `dt`; how often the
        intervals alternate short and long (interleaved sources).
        """
        if dt.size == 0:
            return
        p = dt * self.rate
        drop = p > self.gap_thresh * self.rate
        if drop.any():
            self.n_missing += int(np.sum(np.maximum(np.rint(p[drop]) - 1.0, 0.0)))
        d = np.where(dt > self.max_gap, np.nan, dt)  # a gap ends the run of intervals
        d = np.concatenate(([self.d_last], d))
        r = (d[1:] - d[:-1]) / (d[1:] + d[:-1])
        r2 = np.concatenate(([self.r_last], r))
        alt = (np.abs(r2[1:]) > _IRREGULAR) & (r2[1:] * r2[:-1] < 0)
        self.n_pairs += int(np.count_nonzero(np.isfinite(r)))
        self.n_alternating += int(np.count_nonzero(alt))
        self.d_last, self.r_last = float(d[-1]), float(r[-1])

    @property
    def interleaved(self) -> bool:
        """The stamp intervals alternate short and long, like two interleaved sources, in
        most pairs (a jittery single clock alternates by chance, and by less).
        """
        return self.n_pairs >= 100 and self.n_alternating >= 0.5 * self.n_pairs

    def values(self, rel, brk, n1: int, n2: int, fs: float):
        """Values at the grid indices n1..n2-1 (times relative to the anchor in ``rel``) and
        a drop-gap flag each: interpolated, or interpolated at k fs, FIR-filtered, decimated.
        """
        tau = np.arange(n1, n2) / fs
        if self.k == 1:
            return interpolate(rel, self.vb, brk, tau, self.tol, self.gap_thresh)
        k, D, h = self.k, self.D, self.h
        j = np.arange(n1 * k - D, (n2 - 1) * k + D + 1)
        xw, _ = interpolate(rel, self.vb, brk, j / self.fw, self.tol, self.gap_thresh)
        m = n2 - n1
        span = (m - 1) * k + 1
        acc = h[0] * xw[0:span:k]
        for q in range(1, h.size):
            acc += h[q] * xw[q : q + span : k]
        # drop-gap flag at the output times themselves
        _, flag = interpolate(rel, self.vb, brk, tau, self.tol, self.gap_thresh)
        return acc, flag

    def trim(self, rel, brk, n_next: int) -> None:
        """Drop the buffered samples no grid index from n_next on can need."""
        if self.tb.size < 3:
            return
        tau_min = (n_next * self.k - self.D) / self.fw
        i_min = int(np.searchsorted(rel, tau_min - self.tol, side="right")) - 1
        keep = i_min - 1
        if keep <= 0:
            return
        keep = min(keep, self.tb.size - 2)
        self.seg_base += int(np.count_nonzero(brk[:keep]))
        self.head_is_start = bool(brk[keep - 1])
        self.tb = self.tb[keep:]
        self.vb = self.vb[keep:]
        if self.forced:
            self.forced = [x for x in self.forced if x >= self.tb[0]]
