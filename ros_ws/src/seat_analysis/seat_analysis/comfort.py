"""ISO 2631-1 clause 6 metrics of a weighted acceleration (a_w, running r.m.s., MTVV, VDV,
crest factor) and SEAT (ISO 10326-1), streaming and over whole records (no ROS).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.integrate
import scipy.signal

from .weighting import (
    WeightingFilter,
    as_1d,
    check_fs,
    check_kind,
    check_positive,
    weight,
    weighting_factor,
)

__all__ = [
    "ComfortMetrics",
    "WeightedStreams",
    "metrics_of_record",
    "seat_value",
    "seat_value_from_spectra",
]


class ComfortMetrics:
    """ISO 2631-1 clause 6 metrics of a weighted-acceleration stream a_w(t) [m/s^2].

    ComfortMetrics(fs, tau_s=1.0, running="linear", history_rate_hz=10.0); feed it with
    update(aw_block) (any block sizes; results do not depend on the cut).

    - aw: overall weighted r.m.s. since reset [m/s^2] (Eq. 1).
    - running r.m.s. with integration time tau (Eq. 4, "linear": the mean square over the
      last round(tau fs) samples; or "exponential", ISO 8041 / Eq. 5: mean square through
      the first-order lag m[n] = a m[n-1] + (1 - a) a_w[n]^2, a = exp(-1/(tau fs)), unit
      DC gain). Before a full tau has elapsed the linear window is zero-padded.
    - mtvv: maximum of the running r.m.s. [m/s^2] (Eq. 6), only counted once a full tau
      has elapsed (NaN before).
    - vdv: (sum a_w^4 / fs)^(1/4), the discrete integral of Eq. 8 [m/s^1.75].
    - peak = max |a_w| [m/s^2]; crest_factor = peak / aw (NaN while aw == 0).
    - duration_s, samples; running_rms (latest value); running_rms_history() for plots.
    A NaN/inf sample makes aw, vdv, peak NaN until reset() (the caller's problem).
    """

    RUNNING_MODES = ("linear", "exponential")

    def __init__(
        self,
        fs: float,
        tau_s: float = 1.0,
        running: str = "linear",
        history_rate_hz: float | None = 10.0,
    ):
        self.fs = check_fs(fs)
        self.tau_s = check_positive("tau_s", tau_s, "s")
        if running not in self.RUNNING_MODES:
            raise ValueError(
                f"running must be one of {', '.join(self.RUNNING_MODES)}, got {running!r}"
            )
        self.running = running
        self._m = max(1, int(round(self.tau_s * self.fs)))  # samples in tau
        self._alpha = math.exp(-1.0 / (self.tau_s * self.fs))
        if history_rate_hz is None:
            self._step = 0
        else:
            rate = check_positive("history_rate_hz", history_rate_hz, "Hz")
            self._step = max(1, int(round(self.fs / rate)))
        self.reset()

    def reset(self) -> None:
        self.samples = 0
        self._sum2 = 0.0
        self._sum4 = 0.0
        self._peak = 0.0
        self._mtvv_ms = -np.inf
        self._win = np.zeros(self._m)  # last m squares (linear)
        self._ms = 0.0  # running mean square (latest)
        self._hist_t: list[np.ndarray] = []
        self._hist_v: list[np.ndarray] = []

    def update(self, aw_block) -> np.ndarray:
        """Add weighted-acceleration samples [m/s^2]; returns their running r.m.s."""
        a = as_1d("aw_block", aw_block)
        n = len(a)
        if n == 0:
            return np.zeros(0)
        with np.errstate(invalid="ignore", over="ignore"):
            sq = a * a
            self._sum2 += float(np.sum(sq))
            self._sum4 += float(np.sum(sq * sq))
            self._peak = float(np.maximum(self._peak, np.max(np.abs(a))))
            if self.running == "linear":
                ext = np.concatenate([self._win, sq])
                c = np.concatenate([[0.0], np.cumsum(ext)])
                m = self._m
                ms = (c[m + 1 :] - c[1 : n + 1]) / m  # window ending at each new sample
                self._win = ext[len(ext) - m :]
            else:
                al = self._alpha
                ms, _ = scipy.signal.lfilter([1.0 - al], [1.0, -al], sq, zi=[al * self._ms])
            ms = np.maximum(ms, 0.0)  # (cumsum differences can round below zero)
            self._ms = float(ms[-1])
            g = self.samples + np.arange(n)  # global sample indices
            full = g >= self._m - 1
            if np.any(full):
                self._mtvv_ms = float(np.maximum(self._mtvv_ms, np.max(ms[full])))
            rms = np.sqrt(ms)
            if self._step:
                keep = (g + 1) % self._step == 0
                if np.any(keep):
                    self._hist_t.append((g[keep] + 1) / self.fs)
                    self._hist_v.append(rms[keep])
        self.samples += n
        return rms

    @property
    def aw(self) -> float:
        """Overall weighted r.m.s. acceleration since reset [m/s^2] (0 before any sample)."""
        return math.sqrt(self._sum2 / self.samples) if self.samples else 0.0

    @property
    def vdv(self) -> float:
        """Vibration dose value (integral a_w^4 dt)^(1/4) [m/s^1.75]."""
        return (self._sum4 / self.fs) ** 0.25

    @property
    def mtvv(self) -> float:
        """Maximum transient vibration value [m/s^2]; NaN until a full tau has elapsed."""
        return math.sqrt(self._mtvv_ms) if self._mtvv_ms >= 0 else float("nan")

    @property
    def peak(self) -> float:
        """max |a_w| [m/s^2]."""
        return self._peak

    @property
    def crest_factor(self) -> float:
        """peak / aw [-]; NaN while aw is 0."""
        aw = self.aw
        return self._peak / aw if aw > 0 else float("nan")

    @property
    def running_rms(self) -> float:
        """Latest running r.m.s. [m/s^2]."""
        return math.sqrt(self._ms)

    @property
    def duration_s(self) -> float:
        return self.samples / self.fs

    def running_rms_history(self) -> tuple[np.ndarray, np.ndarray]:
        """(t [s] since reset, running r.m.s. [m/s^2]), decimated to history_rate_hz."""
        if not self._hist_t:
            return np.zeros(0), np.zeros(0)
        return np.concatenate(self._hist_t), np.concatenate(self._hist_v)

    def as_dict(self) -> dict:
        return {
            "aw": self.aw,
            "vdv": self.vdv,
            "mtvv": self.mtvv,
            "crest_factor": self.crest_factor,
            "peak": self.peak,
            "duration_s": self.duration_s,
            "samples": self.samples,
        }


def metrics_of_record(
    x,
    fs: float,
    kind: str | None = "Wk",
    tau_s: float = 1.0,
    running: str = "linear",
    remove_mean: bool = True,
) -> dict:
    """{aw, vdv, mtvv, crest_factor} of a whole acceleration record x [m/s^2] at fs [Hz].

    The record's mean (gravity, REP 145) is removed first unless remove_mean=False, then
    it is weighted offline with `weight` (kind "Wk"/"Wd"; None: x is already weighted).
    mtvv is NaN for a record shorter than tau_s.
    """
    x = as_1d("x", x)
    fs = check_fs(fs)
    if remove_mean and len(x):
        x = x - np.mean(x)
    aw = x if kind is None else weight(x, fs, kind)
    m = ComfortMetrics(fs, tau_s, running, history_rate_hz=None)
    m.update(aw)
    return {"aw": m.aw, "vdv": m.vdv, "mtvv": m.mtvv, "crest_factor": m.crest_factor}


def seat_value(aw_seat: float, aw_floor: float) -> float:
    """SEAT = aw(seat) / aw(platform), ISO 10326-1 (both weighted alike) [-].

    NaN when aw_floor is 0 (no floor vibration yet); ValueError for negative or
    non-finite values.
    """
    vals = []
    for name, v in (("aw_seat", aw_seat), ("aw_floor", aw_floor)):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise ValueError(f"{name} must be a number [m/s^2], got {v!r}")
        v = float(v)
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be a finite r.m.s. >= 0 [m/s^2], got {v}")
        vals.append(v)
    return vals[0] / vals[1] if vals[1] > 0 else float("nan")


def seat_value_from_spectra(f, G_ff, H, kind: str = "Wk") -> float:
    """SEAT from spectra: sqrt( int G_ff |H|^2 W^2 df / int G_ff W^2 df ) [-].

    f: frequencies [Hz] (increasing), G_ff: floor acceleration PSD [(m/s^2)^2/Hz],
    H: seat transmissibility (complex or magnitude) at f, kind: weighting W (exact |H_w|).
    Trapezoidal integration over the given grid. NaN if the weighted floor power is 0.
    """
    kind = check_kind(kind)
    f = as_1d("f", f)
    G = as_1d("G_ff", G_ff)
    T = np.abs(np.atleast_1d(np.asarray(H)))
    if not (len(f) == len(G) == len(T)) or T.ndim != 1:
        raise ValueError(
            f"f, G_ff and H must be 1-D of one length, got {len(f)}, {len(G)}, {T.shape}"
        )
    if len(f) < 2:
        raise ValueError("need at least two frequencies to integrate")
    if not np.all(np.isfinite(f)) or np.any(np.diff(f) <= 0) or f[0] < 0:
        raise ValueError("f must be finite, non-negative and strictly increasing")
    if not np.all(np.isfinite(G)) or np.any(G < 0):
        raise ValueError("G_ff must be a finite PSD >= 0")
    if not np.all(np.isfinite(T)):
        raise ValueError("H must be finite")
    w2 = weighting_factor(kind, f) ** 2
    den = scipy.integrate.trapezoid(G * w2, f)
    if den <= 0:
        return float("nan")
    return float(np.sqrt(scipy.integrate.trapezoid(G * T**2 * w2, f) / den))


class WeightedStreams:
    """The floor and seat streams of aligned blocks, each through its WeightingFilter (restarted
    at every segment start) into its ComfortMetrics (``metrics["floor"]``, ``["seat"]``).
    """

    STREAMS = ("floor", "seat")

    def __init__(self, kind: str, fs: float, tau_s: float = 1.0, history_rate_hz=None):
        self.filters = {k: WeightingFilter(kind, fs) for k in self.STREAMS}
        self.metrics = {
            k: ComfortMetrics(fs, tau_s, history_rate_hz=history_rate_hz) for k in self.STREAMS
        }

    def update(self, block) -> None:
        """One ingest.AlignedBlock."""
        if block.starts_new_segment:
            for f in self.filters.values():
                f.reset()
        for k in self.STREAMS:
            self.metrics[k].update(self.filters[k].process(getattr(block, k)))
