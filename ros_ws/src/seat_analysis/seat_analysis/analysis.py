"""The seat analysis pipeline: one code path for the live analyzer node and analyze_bag.

    samples (stamp, value) per stream
      -> ingest.StreamAligner      (stamp alignment, resampling, gaps, rejections, DC removal)
      -> spectral.TransmissibilityEstimator  (H1, H2, coherence; Welch or whole-record)
      -> weighting.WeightingFilter + ComfortMetrics per stream (ISO 2631-1 a_w, VDV, MTVV)
      -> AnalysisResult (resonance, peak TR, damping ratio, SEAT, report table)

No rclpy import. `ANALYSIS_SETTINGS` declares every setting with unit, range and
description; the node declares them as ROS parameters and the CLI maps flags onto them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from seat_common.jsonable import finite_or_none, jsonable
from seat_common.settings import SettingSpec, merge_settings

from . import comfort, ingest, spectral, weighting

ANALYSIS_SETTINGS: dict[str, SettingSpec] = {
    s.name: s
    for s in (
        SettingSpec(
            "rate_hz",
            0.0,
            "Hz",
            "analysis sample rate; 0 = detect from the header stamps",
            0.0,
            10000.0,
        ),
        SettingSpec(
            "resolution_hz",
            0.05,
            "Hz",
            "frequency resolution of the spectra (Welch segment = 1/resolution seconds)",
            0.005,
            2.0,
        ),
        SettingSpec(
            "window",
            "hann",
            "-",
            "Welch segment window",
            choices=("hann", "hamming", "blackman", "boxcar"),
        ),
        SettingSpec("overlap", 0.5, "1", "Welch segment overlap fraction", 0.0, 0.95),
        SettingSpec(
            "averaging",
            "linear",
            "-",
            "linear (cumulative) or exponential (forgetting) averaging of segments",
            choices=("linear", "exponential"),
        ),
        SettingSpec(
            "forgetting_time_s", 60.0, "s", "time constant of exponential averaging", 1.0, 36000.0
        ),
        SettingSpec(
            "method",
            "auto",
            "-",
            "spectral method: auto (whole-record for sweeps, Welch otherwise), welch, whole_record",
            choices=("auto", "welch", "whole_record"),
        ),
        SettingSpec(
            "band_low_hz", 0.5, "Hz", "lower edge of the resonance search band", 0.05, 100.0
        ),
        SettingSpec(
            "band_high_hz", 20.0, "Hz", "upper edge of the resonance search band", 0.1, 500.0
        ),
        SettingSpec(
            "spectrum_max_hz",
            30.0,
            "Hz",
            "highest frequency reported in the spectrum outputs",
            0.5,
            1000.0,
        ),
        SettingSpec(
            "coherence_threshold",
            0.8,
            "1",
            "bins below this coherence are flagged; WARN when the peak is below it",
            0.0,
            1.0,
        ),
        SettingSpec(
            "peak_tr_limit",
            0.0,
            "1",
            "WARN when peak transmissibility exceeds it (0 = no limit)",
            0.0,
            100.0,
        ),
        SettingSpec(
            "weighting",
            "Wk",
            "-",
            "ISO 2631-1 frequency weighting of a_w, VDV, MTVV and SEAT",
            choices=tuple(weighting.WEIGHTINGS),
        ),
        SettingSpec(
            "dc_cutoff_hz",
            0.1,
            "Hz",
            "high-pass removing gravity/DC from both streams",
            0.005,
            0.45,
        ),
        SettingSpec(
            "max_interp_gap_s",
            0.0,
            "s",
            "longest stamp gap interpolated through "
            "(0 = 5 sample periods); longer gaps end the segment",
            0.0,
            10.0,
        ),
        SettingSpec(
            "latency_s",
            5.0,
            "s",
            "largest lead of one stream over the other before the lagging one is treated as a gap",
            0.1,
            600.0,
        ),
        SettingSpec(
            "report_frequencies_hz",
            "1,2,3,4,5,6,7,8,9,10",
            "Hz",
            "comma-separated frequencies of the transmissibility report table",
        ),
    )
}
# settings whose change restarts the averaging (a new estimator / new aligner)
_RESTART_ESTIMATOR = {
    "resolution_hz",
    "window",
    "overlap",
    "averaging",
    "forgetting_time_s",
    "method",
}
MIN_FLOOR_AW = 1e-6  # m/s^2: a weighted floor r.m.s. below this is "no excitation"
_RESTART_ALL = {"rate_hz", "dc_cutoff_hz", "max_interp_gap_s", "latency_s", "weighting"}


def default_settings() -> dict:
    return {name: spec.default for name, spec in ANALYSIS_SETTINGS.items()}


def parse_frequencies(text: str) -> np.ndarray:
    try:
        f = np.array([float(x) for x in str(text).replace(" ", "").split(",") if x], float)
    except ValueError:
        raise ValueError(
            f"report_frequencies_hz must be comma-separated numbers, got {text!r}"
        ) from None
    if f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ValueError("report_frequencies_hz needs at least one positive frequency")
    return f


def check_settings(values: dict) -> dict:
    """A complete, validated settings dict (defaults filled in); ValueError with a reason."""
    merged = merge_settings(values, ANALYSIS_SETTINGS, "analysis")
    if merged["band_low_hz"] >= merged["band_high_hz"]:
        raise ValueError(
            f"band_low_hz ({merged['band_low_hz']:g}) must be below band_high_hz "
            f"({merged['band_high_hz']:g})"
        )
    if merged["rate_hz"] and merged["band_high_hz"] >= merged["rate_hz"] / 2:
        raise ValueError(
            f"band_high_hz ({merged['band_high_hz']:g} Hz) must be below the "
            f"Nyquist frequency of rate_hz ({merged['rate_hz'] / 2:g} Hz)"
        )
    if (
        1.0 / merged["resolution_hz"] > merged["forgetting_time_s"]
        and merged["averaging"] == "exponential"
    ):
        raise ValueError("forgetting_time_s must be at least one segment (1/resolution_hz)")
    parse_frequencies(merged["report_frequencies_hz"])
    return merged


@dataclass
class StreamMetrics:
    aw: float = math.nan
    vdv: float = math.nan
    mtvv: float = math.nan
    crest_factor: float = math.nan

    def as_dict(self) -> dict:
        return {
            "aw": self.aw,
            "vdv": self.vdv,
            "mtvv": self.mtvv,
            "crest_factor": self.crest_factor,
        }


@dataclass
class AnalysisResult:
    """Everything the node publishes and analyze_bag writes (SI units)."""

    duration_s: float = 0.0
    sample_rate_hz: float = math.nan
    samples: int = 0
    gaps: int = 0
    rejected_samples: int = 0
    resonance_frequency_hz: float = math.nan
    peak_transmissibility: float = math.nan
    damping_ratio: float = math.nan
    coherence_at_peak: float = math.nan
    # "low"/"high" when the largest |H| is the first/last usable bin of the search band: no
    # interior peak was found, the true resonance may lie outside the band (or the edge bins
    # are biased, e.g. by the start transient of a sweep that begins there)
    peak_at_band_edge: str = ""
    search_band_hz: tuple = (math.nan, math.nan)  # searched: the band, or the part swept so far
    seat_value: float = math.nan
    floor: StreamMetrics = field(default_factory=StreamMetrics)
    seat: StreamMetrics = field(default_factory=StreamMetrics)
    spectrum: spectral.Spectrum | None = None
    spectrum_max_hz: float = 30.0
    method: str = ""
    excitation: str = ""
    segments: int = 0
    low_coherence_bins: int = 0
    report: list = field(default_factory=list)
    counters: dict = field(default_factory=dict)

    def spectrum_arrays(self) -> dict:
        """frequency_hz, magnitude, phase_rad, coherence up to spectrum_max_hz."""
        if self.spectrum is None:
            return {"frequency_hz": [], "magnitude": [], "phase_rad": [], "coherence": []}
        s = self.spectrum
        sel = (s.frequency_hz > 0) & (s.frequency_hz <= self.spectrum_max_hz)
        return {
            "frequency_hz": s.frequency_hz[sel],
            "magnitude": s.magnitude[sel],
            "phase_rad": s.phase_rad[sel],
            "coherence": s.coherence[sel],
        }

    def to_json(self, floor_topic: str, seat_topic: str) -> dict:
        """The analyze_bag JSON of INTERFACES.md (NaN becomes null) plus extras."""
        spec = {
            k: [finite_or_none(v) for v in np.asarray(a, float)]
            for k, a in self.spectrum_arrays().items()
        }
        return {
            "floor_topic": floor_topic,
            "seat_topic": seat_topic,
            "duration_s": self.duration_s,
            "sample_rate_hz": finite_or_none(self.sample_rate_hz),
            "samples": self.samples,
            "gaps": self.gaps,
            "rejected_samples": self.rejected_samples,
            "resonance_frequency_hz": finite_or_none(self.resonance_frequency_hz),
            "peak_transmissibility": finite_or_none(self.peak_transmissibility),
            "damping_ratio": finite_or_none(self.damping_ratio),
            "seat_value": finite_or_none(self.seat_value),
            "floor": {k: finite_or_none(v) for k, v in self.floor.as_dict().items()},
            "seat": {k: finite_or_none(v) for k, v in self.seat.as_dict().items()},
            "spectrum": spec,
            "coherence_at_peak": finite_or_none(self.coherence_at_peak),
            "peak_at_band_edge": self.peak_at_band_edge or None,
            "low_coherence_bins": self.low_coherence_bins,
            "method": self.method,
            "excitation": self.excitation,
            "segments": self.segments,
            "report": [
                {k: finite_or_none(v) if isinstance(v, float) else v for k, v in r.items()}
                for r in self.report
            ],
            "counters": jsonable(self.counters),
        }


class SeatAnalysis:
    """Streaming seat analysis. Push samples, call `process()`, read `result()`."""

    def __init__(self, settings: dict | None = None):
        self.settings = check_settings(settings or {})
        self._hint_track: list[float] = []
        self._hint: str | None = None
        self._swept = [math.inf, -math.inf]  # lowest/highest excitation frequency noted [Hz]
        self._build_aligner()

    # ------------------------------------------------------------------ configuration
    def configure(self, settings: dict) -> set[str]:
        """Apply (validated) settings; returns the changed names. Changing the spectral
        settings restarts the averaging cleanly; rate/DC/gap/weighting settings restart all."""
        new = check_settings({**self.settings, **settings})
        changed = {k for k in new if new[k] != self.settings[k]}
        self.settings = new
        if changed & _RESTART_ALL:
            self._build_aligner()
        elif changed & _RESTART_ESTIMATOR:
            self._estimator = None  # rebuilt at the next block
        return changed

    def _build_aligner(self) -> None:
        s = self.settings
        self._aligner = ingest.StreamAligner(
            rate_hz=s["rate_hz"] or None,
            max_interp_gap_s=s["max_interp_gap_s"] or None,
            dc_cutoff_hz=s["dc_cutoff_hz"],
            latency_s=s["latency_s"],
        )
        self._estimator = None
        self._filters = None
        self._metrics = None
        self._fs = None
        self._t_first = None
        self._t_last = None

    def reset(self) -> None:
        """Clear data, averages, counters and the excitation hint (settings kept)."""
        self._hint_track = []
        self._hint = None
        self._swept = [math.inf, -math.inf]
        self._build_aligner()

    def _build_estimator(self, fs: float) -> None:
        s = self.settings
        if s["band_high_hz"] >= fs / 2:
            raise ValueError(
                f"band_high_hz ({s['band_high_hz']:g} Hz) is above the Nyquist "
                f"frequency of the {fs:g} Hz input"
            )
        self._estimator = spectral.TransmissibilityEstimator(
            fs,
            resolution_hz=s["resolution_hz"],
            window=s["window"],
            overlap=s["overlap"],
            averaging=s["averaging"],
            forgetting_time_s=s["forgetting_time_s"],
            method=s["method"],
            f_max_hz=min(fs / 2, max(s["spectrum_max_hz"], s["band_high_hz"]) * 1.5),
        )
        if self._hint is not None:
            self._estimator.set_excitation_hint(self._hint)

    # ------------------------------------------------------------------ input
    def push(self, stream: str, stamps_s, values) -> None:
        self._aligner.push(stream, stamps_s, values)

    def push_sample(self, stream: str, stamp_s: float, value: float) -> None:
        self._aligner.push_sample(stream, stamp_s, value)

    def note_excitation_frequency(self, frequency_hz: float) -> None:
        """Instantaneous excitation frequency (simulator's `excitation/frequency`), NaN for
        random inputs: after ~2 s worth of values it becomes the estimator's sweep hint."""
        self._hint_track.append(float(frequency_hz))
        if math.isfinite(frequency_hz):
            self._swept = [min(self._swept[0], frequency_hz), max(self._swept[1], frequency_hz)]
        if len(self._hint_track) >= 40:
            hint = spectral.classify_frequency_track(self._hint_track)
            self._hint_track = self._hint_track[-20:]
            if hint is not None and hint != self._hint:
                self._hint = hint
                if self._estimator is not None:
                    self._estimator.set_excitation_hint(hint)

    def process(self, final: bool = False) -> int:
        """Fold every newly aligned block into the averages; returns samples processed."""
        blocks = self._aligner.flush() if final else self._aligner.pull()
        n = 0
        for b in blocks:
            if self._fs is None:
                self._fs = b.fs
                self._filters = {
                    k: weighting.WeightingFilter(self.settings["weighting"], b.fs)
                    for k in ("floor", "seat")
                }
                self._metrics = {k: comfort.ComfortMetrics(b.fs) for k in ("floor", "seat")}
            if self._estimator is None:
                self._build_estimator(b.fs)
            if b.starts_new_segment:
                self._estimator.break_continuity()
                for f in self._filters.values():
                    f.reset()
            self._estimator.update(b.floor, b.seat)
            self._metrics["floor"].update(self._filters["floor"].process(b.floor))
            self._metrics["seat"].update(self._filters["seat"].process(b.seat))
            if self._t_first is None:
                self._t_first = b.t0_s
            self._t_last = b.t0_s + len(b) / b.fs
            n += len(b)
        return n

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
        for k in ("floor", "seat"):
            m = self._metrics[k]
            setattr(res, k, StreamMetrics(m.aw, m.vdv, m.mtvv, m.crest_factor))
        res.seat_value = (
            comfort.seat_value(res.seat.aw, res.floor.aw) if res.floor.aw > 0 else math.nan
        )
        if self._estimator.samples < self._estimator.nperseg:
            return res
        spec = self._estimator.result()
        res.spectrum = spec
        res.method = spec.method
        res.excitation = spec.excitation
        res.segments = int(spec.n_segments)
        band = res.search_band_hz = self._search_band(spec)
        peak_spec = _without_unexcited_bins(spec, band)
        res.low_coherence_bins = int(
            np.count_nonzero(
                spec.low_coherence_mask(s["coherence_threshold"])[
                    (spec.frequency_hz >= band[0]) & (spec.frequency_hz <= band[1])
                ]
            )
        )
        try:
            res.resonance_frequency_hz, res.peak_transmissibility = spectral.resonance(
                peak_spec, band, min_coherence=UNEXCITED_COHERENCE
            )
            res.coherence_at_peak = float(
                np.interp(res.resonance_frequency_hz, spec.frequency_hz, spec.coherence)
            )
            res.peak_at_band_edge = _band_edge(peak_spec, band, res.resonance_frequency_hz)
        except ValueError:
            pass
        try:
            res.damping_ratio = spectral.damping_ratio(peak_spec, band)
        except ValueError:
            pass
        pts = spectral.transmissibility_at(spec, parse_frequencies(s["report_frequencies_hz"]))
        res.report = [
            {
                "frequency_hz": float(f),
                "transmissibility": float(m),
                "phase_rad": float(p),
                "coherence": float(g),
                "low_coherence": bool(not g >= s["coherence_threshold"]),
            }
            for f, m, p, g in zip(pts.frequency_hz, pts.magnitude, pts.phase_rad, pts.coherence)
        ]
        return res

    def _search_band(self, spec: spectral.Spectrum) -> tuple[float, float]:
        """The search band, within the frequencies a sweep has covered so far (+-3 bins):
        while a sweep is on its way, the bins it has not reached hold only leakage."""
        lo, hi = self.settings["band_low_hz"], self.settings["band_high_hz"]
        f_min, f_max = self._swept
        if spec.excitation != "sweep" or not f_min <= f_max:
            return lo, hi
        margin = 3.0 * float(spec.frequency_hz[1] - spec.frequency_hz[0])
        swept = (max(lo, f_min - margin), min(hi, f_max + margin))
        return swept if swept[1] - swept[0] > 2 * margin else (lo, hi)

    def status(self, res: AnalysisResult) -> tuple[str, str]:
        """(level, message) with level OK, WARN or ERROR for a result (the node adds STALE)."""
        s = self.settings
        received = self._aligner.counters["received"]
        if received["floor"] == 0 or received["seat"] == 0:
            missing = [k for k in ("floor", "seat") if received[k] == 0]
            return "ERROR", f"no samples on the {' and '.join(missing)} stream"
        if self._fs is None:
            return "OK", "waiting for enough samples to detect the rate and align"
        if res.floor.aw == 0 or (res.samples > 10 * self._fs and not res.floor.aw > MIN_FLOOR_AW):
            return "ERROR", "floor acceleration is zero: no excitation to analyse"
        if res.spectrum is None:
            return "OK", (
                f"averaging: {self._estimator.samples if self._estimator else 0} of "
                f"{self._estimator.nperseg if self._estimator else 0} samples for "
                "the first segment"
            )
        if not math.isfinite(res.peak_transmissibility):
            return "ERROR", "no resonance found in the search band"
        warnings = []
        if res.excitation == "narrowband":
            warnings.append(
                "narrowband input (a sine dwell?): the transmissibility is only "
                "valid near the excited frequency"
            )
        if not res.coherence_at_peak >= s["coherence_threshold"]:
            warnings.append(
                f"coherence at the peak {res.coherence_at_peak:.2f} < {s['coherence_threshold']:g}"
            )
        if res.peak_at_band_edge:
            lo, hi = res.search_band_hz
            warnings.append(
                f"the peak is at the {res.peak_at_band_edge} edge of the search "
                f"band {lo:g}-{hi:g} Hz ({res.resonance_frequency_hz:.3f} Hz): the "
                "resonance may lie outside it or be poorly excited there"
            )
        if s["peak_tr_limit"] > 0 and res.peak_transmissibility > s["peak_tr_limit"]:
            warnings.append(
                f"peak transmissibility {res.peak_transmissibility:.3f} exceeds "
                f"the limit {s['peak_tr_limit']:g}"
            )
        if warnings:
            return "WARN", "; ".join(warnings)
        return "OK", (
            f"TR {res.peak_transmissibility:.3f} at {res.resonance_frequency_hz:.3f} "
            f"Hz, SEAT {res.seat_value:.3f}"
        )


UNEXCITED_DB = 80.0  # bins whose input PSD is this far below the band's maximum ...
UNEXCITED_COHERENCE = 1e-3  # ... get this coherence for the peak search (excluded)


def _band_edge(spec: spectral.Spectrum, band, f_peak: float) -> str:
    """ "low"/"high" when f_peak is the first/last bin the peak search used, else ""."""
    f = spec.frequency_hz
    usable = (
        (f >= band[0])
        & (f <= band[1])
        & np.isfinite(spec.magnitude)
        & (spec.magnitude > 0)
        & (np.nan_to_num(spec.coherence, nan=0.0) >= UNEXCITED_COHERENCE)
    )
    if not np.any(usable) or not math.isfinite(f_peak):
        return ""
    first, last = f[usable][0], f[usable][-1]
    if f_peak <= first + 1e-9 * first:
        return "low"
    if f_peak >= last - 1e-9 * last:
        return "high"
    return ""


def _without_unexcited_bins(spec: spectral.Spectrum, band) -> spectral.Spectrum:
    """The spectrum with bins the input barely excites marked incoherent: their H is a
    ratio of leakage and noise (e.g. everywhere but the tone of a sine dwell)."""
    sel = (spec.frequency_hz >= band[0]) & (spec.frequency_hz <= band[1])
    if not np.any(sel):
        return spec
    weak = spec.gxx < np.nanmax(spec.gxx[sel]) * 10 ** (-UNEXCITED_DB / 10)
    if not np.any(weak & sel):
        return spec
    return dataclasses.replace(spec, coherence=np.where(weak, 0.0, spec.coherence))


def analyze_records(
    floor_stamps,
    floor_values,
    seat_stamps,
    seat_values,
    settings: dict | None = None,
    excitation_frequency=None,
) -> AnalysisResult:
    """Offline: the same pipeline over whole records (analyze_bag)."""
    a = SeatAnalysis(settings)
    if excitation_frequency is not None:
        for f in np.asarray(excitation_frequency, float):
            a.note_excitation_frequency(f)
    a.push("floor", floor_stamps, floor_values)
    a.push("seat", seat_stamps, seat_values)
    a.process(final=True)
    return a.result()
