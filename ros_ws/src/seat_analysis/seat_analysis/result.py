"""AnalysisResult: everything the analyzer publishes and analyze_bag writes (SI units)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from seat_common.jsonable import finite_or_none, jsonable

from . import metrics as _metrics
from . import spectral
from .metrics import StreamMetrics


@dataclass
class AnalysisResult:
    """The result of the analysis so far.

    The stream metrics of the metric registry are ``floor``/``seat`` (``res.floor.aw``),
    the pair metrics ``metrics`` and attributes (``res.seat_value``); NaN before data.
    ``peak_at_band_edge``: "low"/"high" when the largest |H| is the first/last usable bin of
    the search band (the resonance may lie outside it); ``search_band_hz``: the band
    searched, within the part a sweep has covered so far. ``status``, ``status_message``,
    ``warnings``: SeatAnalysis.assess of the result (analyze_records fills them).
    ``weighting``: the weighting of the stream metrics; ``seat_measured_s``: the weighted seat
    record's duration (samples / fs, gaps excluded); ``seat_axes``: axis -> {"aw", "vdv",
    "measured_s"} of the seat's Wd weighted x and y (exposure.HorizontalAxes; empty unless
    exposure_axes is xyz).
    """

    duration_s: float = 0.0
    sample_rate_hz: float = math.nan
    samples: int = 0
    gaps: int = 0
    rejected_samples: int = 0
    resonance_frequency_hz: float = math.nan
    peak_transmissibility: float = math.nan
    damping_ratio: float = math.nan
    coherence_at_peak: float = math.nan
    peak_at_band_edge: str = ""
    search_band_hz: tuple = (math.nan, math.nan)
    floor: StreamMetrics = field(default_factory=lambda: StreamMetrics("floor"))
    seat: StreamMetrics = field(default_factory=lambda: StreamMetrics("seat"))
    metrics: dict = field(default_factory=dict)
    spectrum: spectral.Spectrum | None = None
    spectrum_max_hz: float = 30.0
    method: str = ""
    excitation: str = ""
    segments: int = 0
    low_coherence_bins: int = 0
    report: list = field(default_factory=list)
    counters: dict = field(default_factory=dict)
    status: str = ""  # OK/WARN/ERROR as the analyzer's diagnostics ("" if not assessed)
    status_message: str = ""
    warnings: list = field(default_factory=list)  # what makes the result doubtful
    weighting: str = ""
    seat_measured_s: float = 0.0
    seat_axes: dict = field(default_factory=dict)

    def __getattr__(self, name: str):
        """A pair metric by name (NaN until computed)."""
        m = _metrics.get(name) if not name.startswith("__") else None
        if m is None or m.streams:
            raise AttributeError(f"{type(self).__name__} has no attribute or metric '{name}'")
        return self.__dict__.get("metrics", {}).get(name, math.nan)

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
        """The analyze_bag JSON of INTERFACES.md (NaN becomes null) plus extras; every
        metric at its JSON key.
        """
        doc = {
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
        }
        _metrics.place_in_json(doc, self)
        extras = {
            "spectrum": {
                k: [finite_or_none(v) for v in np.asarray(a, float)]
                for k, a in self.spectrum_arrays().items()
            },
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
            "status": self.status or None,
            "status_message": self.status_message,
            "warnings": list(self.warnings),
        }
        clash = sorted(set(doc) & set(extras))
        if clash:
            raise ValueError(f"metric JSON key(s) {', '.join(clash)} clash with the result's")
        doc.update(extras)
        return doc
