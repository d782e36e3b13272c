"""The seat analysis pipeline: one code path for the live analyzer node and analyze_bag (no ROS).

    samples (stamp, value) per stream
      -> ingest.StreamAligner      (stamp alignment, resampling, gaps, rejections, DC removal)
      -> spectral.TransmissibilityEstimator  (H1, H2, coherence; Welch or whole-record)
      -> comfort.WeightedStreams (weighting.WeightingFilter + ComfortMetrics per stream)
      -> AnalysisResult (transmissibility.fill, then every metric of the metric registry)

Settings: settings.analysis_settings() (the node's parameters, analyze_bag's -p).
"""

from __future__ import annotations

import collections
import copy
import dataclasses
import math

import numpy as np

from . import comfort, ingest, metrics, spectral, transmissibility
from . import status as _status
from .exposure import HORIZONTAL, HorizontalAxes
from .result import AnalysisResult
from .settings import (
    RESTART_ALL,
    RESTART_ESTIMATOR,
    analysis_settings,
    check_settings,
    default_settings,
    parse_frequencies,
)
from .status import MIN_FLOOR_AW

__all__ = [
    "MIN_FLOOR_AW",
    "AnalysisResult",
    "SeatAnalysis",
    "aligner_for",
    "aligner_kwargs",
    "analysis_settings",
    "analyze_records",
    "check_settings",
    "default_settings",
    "estimator_for",
    "parse_frequencies",
]

_HINT_VALUES = 40  # excitation frequencies noted before the track becomes a hint


def aligner_kwargs(settings: dict) -> dict:
    """The StreamAligner arguments of (validated) analysis settings."""
    return {
        "rate_hz": settings["rate_hz"] or None,
        "max_interp_gap_s": settings["max_interp_gap_s"] or None,
        "dc_cutoff_hz": settings["dc_cutoff_hz"],
        "latency_s": settings["latency_s"],
    }


def aligner_for(settings: dict) -> ingest.StreamAligner:
    """The stream aligner of (validated) analysis settings."""
    return ingest.StreamAligner(**aligner_kwargs(settings))


def estimator_for(
    settings: dict, fs: float, method: str | None = None
) -> spectral.TransmissibilityEstimator:
    """The transmissibility estimator of (validated) analysis settings at `fs`."""
    s = settings
    if s["band_high_hz"] >= fs / 2:
        raise ValueError(
            f"band_high_hz ({s['band_high_hz']:g} Hz) is above the Nyquist "
            f"frequency of the {fs:g} Hz input"
        )
    return spectral.TransmissibilityEstimator(
        fs,
        resolution_hz=s["resolution_hz"],
        window=s["window"],
        overlap=s["overlap"],
        averaging=s["averaging"],
        forgetting_time_s=s["forgetting_time_s"],
        method=method or s["method"],
        f_max_hz=min(fs / 2, max(s["spectrum_max_hz"], s["band_high_hz"]) * 1.5),
    )


class SeatAnalysis:
    """Streaming seat analysis. Push samples, call `process()`, read `result()`."""

    def __init__(self, settings: dict | None = None, record_s: float = 0.0):
        """record_s: keep the newest aligned samples of this many seconds for `record()`."""
        self.settings = check_settings(settings or {})
        self._record_s = float(record_s)
        self._hint_track: list[float] = []
        self._hint: str | None = None
        self._swept = [math.inf, -math.inf]  # lowest/highest excitation frequency noted [Hz]
        self._transmissibility: tuple[tuple, dict] | None = None  # see _spectral_fields
        self._build_aligner()

    # ------------------------------------------------------------------ configuration
    def configure(self, settings: dict) -> set[str]:
        """Apply (validated) settings; returns the changed names. Changing the spectral
        settings restarts the averaging cleanly; rate/DC/gap/weighting settings restart all.
        """
        new = check_settings({**self.settings, **settings})
        changed = {k for k in new if new[k] != self.settings[k]}
        self.settings = new
        self._transmissibility = None  # fill's fields depend on the settings
        if changed & RESTART_ALL:
            self._build_aligner()
        elif changed & RESTART_ESTIMATOR:
            self._estimator = None  # rebuilt at the next block
        return changed

    def _build_aligner(self) -> None:
        self._aligner = aligner_for(self.settings)
        self._horizontal = (
            HorizontalAxes(aligner_for(self.settings))
            if self.settings["exposure_axes"] == "xyz"
            else None
        )
        self._estimator = None
        self._transmissibility = None
        self._streams: comfort.WeightedStreams | None = None
        self._fs = None
        self._t_first = None
        self._t_last = None
        self._kept: collections.deque[ingest.AlignedBlock] = collections.deque()
        self._kept_n = 0

    def reset(self) -> None:
        """Clear data, averages, counters and the excitation hint (settings kept)."""
        self._hint_track = []
        self._hint = None
        self._swept = [math.inf, -math.inf]
        self._build_aligner()

    def _build_estimator(self, fs: float) -> None:
        self._estimator = estimator_for(self.settings, fs)
        self._transmissibility = None
        if self._hint is not None:
            self._estimator.set_excitation_hint(self._hint)

    # ------------------------------------------------------------------ input
    def push(self, stream: str, stamps_s, values) -> None:
        """Samples of "floor", "seat" or the seat's horizontal axes "seat_x", "seat_y"
        (used with exposure_axes = xyz, ignored otherwise).
        """
        axis = _horizontal_axis(stream)
        if axis is None:
            self._aligner.push(stream, stamps_s, values)
        elif self._horizontal is not None:
            self._horizontal.push(axis, stamps_s, values)

    def push_sample(self, stream: str, stamp_s: float, value: float) -> None:
        axis = _horizontal_axis(stream)
        if axis is None:
            self._aligner.push_sample(stream, stamp_s, value)
        elif self._horizontal is not None:
            self._horizontal.push_sample(axis, stamp_s, value)

    @property
    def wants_horizontal(self) -> bool:
        """True when the seat's x and y are analysed (exposure_axes = xyz)."""
        return self._horizontal is not None

    def note_excitation_frequency(self, frequency_hz: float) -> None:
        """Instantaneous excitation frequency (simulator's `excitation/frequency`), NaN for
        random inputs: after ~2 s worth of values it becomes the estimator's sweep hint.
        """
        self._hint_track.append(float(frequency_hz))
        if math.isfinite(frequency_hz):
            self._swept = [min(self._swept[0], frequency_hz), max(self._swept[1], frequency_hz)]
        if len(self._hint_track) >= _HINT_VALUES:
            hint = spectral.classify_frequency_track(self._hint_track)
            self._hint_track = self._hint_track[-_HINT_VALUES // 2 :]
            if hint is not None and hint != self._hint:
                self._hint = hint
                if self._estimator is not None:
                    self._estimator.set_excitation_hint(hint)

    def note_excitation_frequencies(self, frequency_hz) -> None:
        """`note_excitation_frequency` for each value in turn (a whole record offline), to
        the same state: without an estimator to tell, only the last full window of the track
        decides the hint, so it is the one classified.
        """
        values = np.asarray(frequency_hz, float).ravel()
        if self._estimator is not None:  # every change of hint reaches the estimator
            for f in values:
                self.note_excitation_frequency(f)
            return
        finite = values[np.isfinite(values)]
        if finite.size:  # first-found extremes, as the one-by-one min/max
            self._swept = [min([self._swept[0], *finite]), max([self._swept[1], *finite])]
        track = self._hint_track + values.tolist()
        if len(track) < _HINT_VALUES:
            self._hint_track = track
            return
        half = _HINT_VALUES // 2  # a window classified at 40 values, then every 20 more
        end = _HINT_VALUES + (len(track) - _HINT_VALUES) // half * half
        hint = spectral.classify_frequency_track(track[end - _HINT_VALUES : end])
        self._hint_track = track[end - half :]
        if hint is not None and hint != self._hint:
            self._hint = hint

    def process(self, final: bool = False) -> int:
        """Fold every newly aligned block into the averages; returns samples processed."""
        blocks = self._aligner.flush() if final else self._aligner.pull()
        for b in blocks:
            self._fold(b)
        if self._horizontal is not None:
            self._horizontal.process(final)
        return sum(len(b) for b in blocks)

    def _fold(self, b: ingest.AlignedBlock) -> None:
        if self._fs is None:
            self._fs = b.fs
            self._streams = comfort.WeightedStreams(self.settings["weighting"], b.fs)
        if self._estimator is None:
            self._build_estimator(b.fs)
        if b.starts_new_segment:
            self._estimator.break_continuity()
        self._estimator.update(b.floor, b.seat)
        self._streams.update(b)
        if self._record_s > 0:
            self._keep(b)
        if self._t_first is None:
            self._t_first = b.t0_s
        self._t_last = b.t0_s + len(b) / b.fs

    def keep_record(self, seconds: float) -> None:
        """Keep the newest `seconds` of aligned samples for `record()` from now (0: none)."""
        self._record_s = float(seconds)
        if self._record_s <= 0:
            self._kept.clear()
            self._kept_n = 0

    def _keep(self, b: ingest.AlignedBlock) -> None:
        self._kept.append(b)
        self._kept_n += len(b)
        while self._kept and self._kept_n - len(self._kept[0]) >= self._record_s * b.fs:
            self._kept_n -= len(self._kept.popleft())

    def record(self):
        """The kept aligned samples as a condition.record.Record (None before any)."""
        from .condition.record import Record

        if not self._kept:
            return None
        starts, pos = [0], 0
        for b in self._kept:
            if b.starts_new_segment and pos:
                starts.append(pos)
            pos += len(b)
        return Record(
            self._fs,
            np.concatenate([b.floor for b in self._kept]),
            np.concatenate([b.seat for b in self._kept]),
            np.asarray(starts, dtype=np.int64),
            self._aligner.counters,
        )

    # ------------------------------------------------------------------ output
    @property
    def sample_rate_hz(self) -> float | None:
        return self._fs

    @property
    def counters(self) -> dict:
        return self._aligner.counters

    @property
    def segments_done(self) -> int:
        return 0 if self._estimator is None else self._estimator.n_segments

    def result(self) -> AnalysisResult:
        """The result so far: counters, stream metrics, the transmissibility once the first
        spectral segment is complete (gaps shorter than a segment leave none), and the pair
        metrics.
        """
        s = self.settings
        c = self._aligner.counters
        res = AnalysisResult(
            samples=int(c["samples"]),
            gaps=int(c["gaps"]),
            rejected_samples=int(c["rejected_samples"]),
            counters=c,
            spectrum_max_hz=s["spectrum_max_hz"],
        )
        if self._fs is None or self._estimator is None:
            return res
        res.sample_rate_hz = self._fs
        res.duration_s = float(self._t_last - self._t_first)
        res.floor = metrics.stream_values("floor", self._streams.metrics["floor"], s)
        res.seat = metrics.stream_values("seat", self._streams.metrics["seat"], s)
        res.weighting = s["weighting"]
        res.seat_measured_s = self._streams.metrics["seat"].duration_s
        if self._horizontal is not None:
            res.seat_axes = dict(self._horizontal.values())
        if self._estimator.samples >= self._estimator.nperseg:
            for name, value in self._spectral_fields().items():
                setattr(res, name, value)
            if res.spectrum is not None:
                res.spectrum = dataclasses.replace(
                    res.spectrum, duration_s=self._estimator.duration_s
                )
        metrics.fill_pairs(res, s)
        return res

    def _spectral_fields(self) -> dict:
        """transmissibility.fill's fields of the current estimate ({} before a complete Welch
        segment: gaps break them), computed once per estimate (its peak and SDOF fits are
        what a result costs): a Welch estimate changes only when a segment completes.
        """
        key = (self._estimator.version, tuple(self._swept))
        cached = self._transmissibility
        if cached is None or cached[0] != key:
            spectrum = self._estimator.result()
            found = (
                transmissibility.fields(spectrum, self.settings, self._swept)
                if spectrum.n_segments >= 1
                else {}
            )
            cached = self._transmissibility = (key, found)
        return copy.deepcopy(cached[1])  # a result's fields are its own

    def assess(self, res: AnalysisResult, extra=()) -> tuple[str, str, list[str]]:
        """(level, message, warnings), level OK, WARN or ERROR (the node adds STALE);
        `extra` the caller's own warnings (several publishers on a topic).
        """
        est = self._estimator
        progress = (est.samples, est.nperseg) if est is not None else (0, 0)
        counters = self._aligner.counters
        return _status.assess(res, self.settings, counters, self._fs, progress, tuple(extra))

    def status(self, res: AnalysisResult) -> tuple[str, str]:
        """(level, message) of :meth:`assess`."""
        level, message, _ = self.assess(res)
        return level, message


def _horizontal_axis(stream: str) -> str | None:
    """The axis of a seat stream: "x" for "seat_x", "y" for "seat_y", else None."""
    axis = stream[5:] if stream.startswith("seat_") else ""
    return axis if axis in HORIZONTAL else None


def analyze_records(
    floor_stamps,
    floor_values,
    seat_stamps,
    seat_values,
    settings: dict | None = None,
    excitation_frequency=None,
    seat_horizontal: dict | None = None,
) -> AnalysisResult:
    """Offline: the same pipeline over whole records (analyze_bag), assessed. `seat_horizontal`:
    axis ("x", "y") -> (stamps, values) of the seat's horizontal axes (exposure_axes xyz).
    """
    a = SeatAnalysis(settings)
    if excitation_frequency is not None:
        a.note_excitation_frequencies(excitation_frequency)
    a.push("floor", floor_stamps, floor_values)
    a.push("seat", seat_stamps, seat_values)
    for axis, (stamps, values) in (seat_horizontal or {}).items():
        a.push(f"seat_{axis}", stamps, values)
    a.process(final=True)
    res = a.result()
    res.status, res.status_message, res.warnings = a.assess(res)
    return res
