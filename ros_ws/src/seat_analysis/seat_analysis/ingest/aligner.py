"""StreamAligner: floor and seat (stamp, acceleration) samples in any batching -> aligned
uniform blocks, final and batch-invariant, never raising on data (docs/analysis.md).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .rate import MAX_RATE_HZ, MIN_RATE_HZ, estimate_rate, snap_rate
from .segments import DC_MODES, AlignedBlock, SegmentWriter
from .stream import JUMP_BACK_S, MAX_ABS_STAMP_S, MAX_ABS_VALUE, Stream

STREAMS = ("floor", "seat")
_ALIASES = {"floor": "floor", "seat": "seat", "cushion": "seat"}
_REJECTIONS = ("n_nan", "n_ooo", "n_dup", "n_future", "n_late")


def _number(name, x, allow_none=True, allow_zero=False):
    if x is None and allow_none:
        return None
    try:
        xf = float(x)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {x!r}") from None
    if not math.isfinite(xf) or xf < 0 or (xf == 0 and not allow_zero):
        what = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be a finite {what} number, got {x!r}")
    return xf


class StreamAligner:
    """Turns floor and seat sample streams into aligned uniform :class:`AlignedBlock` s.

    rate_hz: output rate; None = the detected rate of the faster stream.
    max_interp_gap_s: longest stamp interval interpolated through; None = 5 periods of each
    stream; longer intervals end the segment. dc_removal: "highpass" (Butterworth,
    ``dc_order`` 1 or 2, ``dc_cutoff_hz``, clamped to 0.4 x the output rate), "mean" or
    "none"; dc_init_s: window [s] whose mean starts the DC state of each segment.
    latency_s: largest lead [s of stamp time] of one stream over the other before the
    lagging one is treated as having a gap (None: wait forever). max_future_s: reject
    stamps this far ahead of the other stream's newest (None: off). detect_samples:
    samples per stream for rate detection. Not thread-safe: push and pull from one thread.
    """

    def __init__(
        self,
        rate_hz: float | None = None,
        max_interp_gap_s: float | None = None,
        dc_removal: str = "highpass",
        dc_cutoff_hz: float = 0.1,
        latency_s: float | None = 5.0,
        *,
        dc_order: int = 2,
        dc_init_s: float = 2.0,
        max_future_s: float | None = 3600.0,
        detect_samples: int = 128,
    ):
        self._rate_cfg = _number("rate_hz", rate_hz)
        self._gap_cfg = _number("max_interp_gap_s", max_interp_gap_s)
        if dc_removal not in DC_MODES:
            raise ValueError(f"dc_removal must be 'highpass', 'mean' or 'none', got {dc_removal!r}")
        dc_cutoff = _number("dc_cutoff_hz", dc_cutoff_hz, allow_none=False)
        self._latency = _number("latency_s", latency_s)
        if dc_order not in (1, 2):
            raise ValueError(f"dc_order must be 1 or 2, got {dc_order!r}")
        dc_init = _number("dc_init_s", dc_init_s, allow_none=False, allow_zero=True)
        self._max_future = _number("max_future_s", max_future_s)
        if (
            not isinstance(detect_samples, int)
            or isinstance(detect_samples, bool)
            or detect_samples < 3
        ):
            raise ValueError(f"detect_samples must be an integer >= 3, got {detect_samples!r}")
        self._detect_n = detect_samples
        self._writer = SegmentWriter(dc_removal, dc_cutoff, int(dc_order), dc_init)
        self._floor = Stream("floor")
        self._seat = Stream("seat")
        self._floor.other = self._seat
        self._seat.other = self._floor
        self._lookup = {name: getattr(self, "_" + target) for name, target in _ALIASES.items()}
        self.reset()

    # ------------------------------------------------------------------ public API
    def reset(self) -> None:
        """Forget all data, state, counters and the detected rate (configuration is kept)."""
        self._floor.reset()
        self._seat.reset()
        self._writer.reset()
        self._fs = None
        self._detected = None
        self._anchor = math.nan
        self._n_next = 0

    def push(self, stream: str, stamps_s: Any, values: Any) -> None:
        """Queue samples of one stream (arrays of equal length, stamps in seconds)."""
        s = self._stream(stream)
        try:
            t = np.atleast_1d(np.asarray(stamps_s, dtype=float))
            v = np.atleast_1d(np.asarray(values, dtype=float))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"stamps and values must be numeric arrays ({exc})") from None
        if t.ndim != 1 or v.ndim != 1:
            raise ValueError(f"stamps and values must be 1-D, got shapes {t.shape} and {v.shape}")
        if t.size != v.size:
            raise ValueError(f"{t.size} stamps but {v.size} values")
        if t.size:
            s.accept(t, v, self._max_future)

    def push_sample(self, stream: str, stamp_s: float, value: float) -> None:
        """Queue one sample; cheap enough for per-message callbacks (a few list appends)."""
        s = self._lookup.get(stream)
        if s is None:
            raise ValueError(f"unknown stream {stream!r}; expected one of {STREAMS}")
        s.n_received += 1
        try:
            if not (
                -MAX_ABS_STAMP_S <= stamp_s <= MAX_ABS_STAMP_S
                and -MAX_ABS_VALUE <= value <= MAX_ABS_VALUE
            ):  # NaN/Inf fail too
                s.n_nan += 1
                return
        except TypeError:
            s.n_nan += 1
            return
        if stamp_s > s.max_seen:
            s.max_seen = stamp_s
        lim = self._max_future
        if lim is not None:
            ref = s.other.max_seen
            if stamp_s > ref + lim and ref > -math.inf:
                s.n_future += 1
                return
        if stamp_s <= s.last:
            if stamp_s == s.last:
                s.n_dup += 1
            else:
                s.n_ooo += 1
                if stamp_s < s.last - JUMP_BACK_S:
                    s.jump_run += 1
            return
        if s.jump_run:
            s._resume(s.jump_run, s.last)
            s.jump_run = 0
        s.last = stamp_s
        s.pt.append(stamp_s)
        s.pv.append(value)

    def pull(self) -> list[AlignedBlock]:
        """All newly final aligned samples, as blocks (empty list if none)."""
        return self._process(final=False)

    def flush(self) -> list[AlignedBlock]:
        """End of record: emit everything buffered (last intervals linear, short DC window).

        Later pushes continue with a new segment.
        """
        return self._process(final=True)

    @property
    def rate_hz(self) -> float | None:
        """Output rate [Hz] (configured or detected), None until known."""
        return self._fs

    @property
    def detected_rate_hz(self) -> float | None:
        return self._detected

    @property
    def counters(self) -> dict:
        """Counts since construction/reset (per-stream ones as {"floor": n, "seat": n})."""
        f, s, w = self._floor, self._seat, self._writer

        def per(attr):
            return {"floor": getattr(f, attr), "seat": getattr(s, attr)}

        return {
            "samples": w.n_out,
            "received": per("n_received"),
            "rejected_nan": per("n_nan"),
            "rejected_out_of_order": per("n_ooo"),
            "rejected_duplicate": per("n_dup"),
            "rejected_future": per("n_future"),
            "rejected_late": per("n_late"),
            "rejected_samples": sum(getattr(x, a) for x in (f, s) for a in _REJECTIONS),
            "gaps": w.n_gaps,
            "stream_gaps": per("n_gaps"),
            "missing_samples": per("n_missing"),
            "stamp_jumps": per("n_jumps"),
            "alternating_intervals": per("n_alternating"),
            "interleaved_stamps": per("interleaved"),
            "segments": w.n_segments,
            "interpolated_samples": w.n_interp,
            "detected_rate_hz": self._detected,
            "rate_hz": self._fs,
            "stream_rate_hz": per("rate"),
        }

    # ------------------------------------------------------------------ internals
    def _stream(self, name: str) -> Stream:
        s = self._lookup.get(name)
        if s is None:
            raise ValueError(f"unknown stream {name!r}; expected one of {STREAMS}")
        return s

    def _try_detect(self, final: bool) -> bool:
        streams = (self._floor, self._seat)
        need = 3 if final else self._detect_n
        if any(s.tb.size < need for s in streams):
            if not final and self._latency is not None:
                self._bound_silent_partner(streams)
            return False
        for s in streams:
            r = estimate_rate(s.tb[: self._detect_n])
            if not MIN_RATE_HZ <= r <= MAX_RATE_HZ:
                # garbage stamps at the start: forget the oldest half and try again later
                cut = max(1, min(s.tb.size, self._detect_n) // 2)
                s.tb, s.vb = s.tb[cut:], s.vb[cut:]
                return False
        for s in streams:
            s.rate = snap_rate(estimate_rate(s.tb[: self._detect_n]))
        self._detected = max(s.rate for s in streams)
        fs = self._rate_cfg if self._rate_cfg is not None else self._detected
        self._fs = fs
        self._anchor = max(float(s.tb[0]) for s in streams)
        mag = max(float(np.max(np.abs(s.tb))) for s in streams)
        for s in streams:
            s.configure(fs, self._gap_cfg, mag)
        self._writer.start(fs, self._anchor)
        self._n_next = 0
        return True

    def _bound_silent_partner(self, streams) -> None:
        """Before detection, keep only the newest latency_s of a stream whose partner has
        not delivered enough samples yet (memory stays bounded).
        """
        for s in streams:
            if (
                s.other.tb.size < self._detect_n
                and s.tb.size > self._detect_n
                and s.tail - s.tb[0] > self._latency
            ):
                cut = min(
                    int(np.searchsorted(s.tb, s.tail - self._latency)),
                    s.tb.size - self._detect_n,
                )
                if cut > 0:
                    s.tb, s.vb = s.tb[cut:], s.vb[cut:]

    def _n_ge(self, x):
        """Smallest n with n / fs >= x (elementwise, x finite)."""
        fs = self._fs
        n = np.ceil(x * fs)
        n = np.where(n / fs < x, n + 1, n)
        return np.where((n - 1) / fs >= x, n - 1, n)

    def _n_gt(self, x):
        """Smallest n with n / fs > x."""
        fs = self._fs
        n = np.floor(x * fs) + 1
        n = np.where(n / fs <= x, n + 1, n)
        return np.where((n - 1) / fs > x, n - 1, n)

    def _n_dec(self, s: Stream) -> int:
        """Grid indices below this are final for stream s."""
        h = float(s.tb[-2]) if s.tb.size >= 2 else -math.inf
        h = max(h, s.closed_until)
        if h == -math.inf:
            return self._n_next
        x = (h - self._anchor) - s.tol - s.Ds
        return max(self._n_next, int(self._n_ge(np.array([x]))[0]))

    def _ranges(self, s: Stream, rel, brk, n_lo: int, n_hi: int) -> list:
        """Valid grid index ranges [lo, hi) of stream s within [n_lo, n_hi), with segment id."""
        if rel.size == 0:
            return []
        starts = np.flatnonzero(np.concatenate(([True], brk)))
        ends = np.flatnonzero(np.concatenate((brk, [True])))
        a = rel[starts] + (s.Ds - s.tol)
        b = rel[ends] - (s.Ds - s.tol)
        lo_t = (n_lo - 1) / self._fs
        hi_t = (n_hi + 1) / self._fs
        if not s.head_is_start:
            a[0] = lo_t
        if not s.closed_at_tail:
            b[-1] = hi_t  # the newest segment is still open
        lo = self._n_ge(np.clip(a, lo_t, hi_t)).astype(np.int64)
        hi = self._n_gt(np.clip(b, lo_t, hi_t)).astype(np.int64)
        np.clip(lo, n_lo, n_hi, out=lo)
        np.clip(hi, n_lo, n_hi, out=hi)
        ok = np.flatnonzero(lo < hi)
        base = s.seg_base
        return [(int(lo[j]), int(hi[j]), base + int(j)) for j in ok]

    def _close(self, final: bool) -> None:
        """At the end of a record close both streams at their newest sample; live, close a
        stream that lags the other by more than latency_s.
        """
        for s in (self._floor, self._seat):
            if not s.tb.size:
                continue
            if final:
                if not s.closed_at_tail:
                    s.forced.append(s.tail)
                s.closed_until = max(s.closed_until, s.tail + s.Ds + 3 * s.tol)
            elif self._latency is not None and s.other.tail - s.tail > self._latency:
                cu = s.other.tail - self._latency
                if cu > s.closed_until:
                    s.closed_until = cu
                    if not s.closed_at_tail:
                        s.forced.append(s.tail)

    def _process(self, final: bool) -> list[AlignedBlock]:
        F, S = self._floor, self._seat
        F.merge(self._fs is not None)
        S.merge(self._fs is not None)
        if self._fs is None and not self._try_detect(final):
            return []
        self._close(final)
        blocks: list[AlignedBlock] = []
        n_dec = min(self._n_dec(F), self._n_dec(S))
        if n_dec > self._n_next:
            self._emit_until(n_dec, blocks)
        if final:
            self._writer.end_segment(blocks)
            for s in (F, S):  # later samples (after the flushed end) start a new segment
                if s.tb.size:
                    s.closed_until = s.tail
        return blocks

    def _emit_until(self, n_dec: int, blocks: list) -> None:
        """Interpolate both streams at the grid indices n_next..n_dec-1 where both have a
        segment; feed them to the segment writer; trim the buffers.
        """
        F, S, n0 = self._floor, self._seat, self._n_next
        relF, relS = F.tb - self._anchor, S.tb - self._anchor
        brkF, brkS = F.breaks(), S.breaks()
        ra = self._ranges(F, relF, brkF, n0, n_dec)
        rb = self._ranges(S, relS, brkS, n0, n_dec)
        i = j = 0
        while i < len(ra) and j < len(rb):
            lo = max(ra[i][0], rb[j][0])
            hi = min(ra[i][1], rb[j][1])
            if lo < hi:
                fv, ff = F.values(relF, brkF, lo, hi, self._fs)
                sv, sf = S.values(relS, brkS, lo, hi, self._fs)
                self._writer.feed(lo, fv, sv, ff | sf, (ra[i][2], rb[j][2]), blocks)
            if ra[i][1] < rb[j][1]:
                i += 1
            else:
                j += 1
        self._n_next = n_dec
        if self._writer.open_before(n_dec):
            self._writer.end_segment(blocks)  # decided past its end: the segment is over
        F.trim(relF, brkF, n_dec)
        S.trim(relS, brkS, n_dec)


def align_records(
    floor_stamps: Any, floor_values: Any, seat_stamps: Any, seat_values: Any, **kw: Any
) -> tuple:
    """Align two whole records (offline): ``(fs, floor, seat, counters, segment_starts)``.

    ``fs`` is the output rate (None if too short to detect one), ``floor``/``seat`` the
    concatenated aligned samples, ``segment_starts`` the indices where a segment begins.
    ``kw`` go to :class:`StreamAligner`; identical to feeding the samples in any batching.
    """
    al = StreamAligner(**kw)
    al.push("floor", floor_stamps, floor_values)
    al.push("seat", seat_stamps, seat_values)
    blocks = al.flush()
    if blocks:
        floor = np.concatenate([b.floor for b in blocks])
        seat = np.concatenate([b.seat for b in blocks])
    else:
        floor = np.empty(0)
        seat = np.empty(0)
    starts, pos = [], 0
    for b in blocks:
        if b.starts_new_segment:
            starts.append(pos)
        pos += len(b)
    return al.rate_hz, floor, seat, al.counters, np.asarray(starts, dtype=np.int64)
