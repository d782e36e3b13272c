"""An aligned record of floor and seat acceleration (the analysis' ingestion), and its
transmissibility through the analysis' one estimator: what identification and
``calibrate --bag`` fit a model to (no ROS, no model).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .. import ingest, spectral, transmissibility
from ..analysis import aligner_kwargs, check_settings, estimator_for
from ..result import AnalysisResult

MIN_SEGMENTS = 2  # Welch segments a record must hold to be fitted


@dataclass(frozen=True, eq=False)
class Record:
    """Aligned uniform samples at fs, gravity/DC removed; ``segment_starts`` the indices
    where a continuous piece begins (after a gap nothing is interpolated across).
    """

    fs: float
    floor: np.ndarray
    seat: np.ndarray
    segment_starts: np.ndarray
    counters: dict

    @property
    def duration_s(self) -> float:
        return self.floor.size / self.fs

    def pieces(self) -> list[slice]:
        """The continuous pieces, in order."""
        edges = [int(i) for i in self.segment_starts if 0 < i < self.floor.size]
        bounds = [0, *edges, self.floor.size]
        return [slice(a, b) for a, b in itertools.pairwise(bounds) if b > a]


def record_of(
    floor_stamps, floor_values, seat_stamps, seat_values, settings: dict | None = None
) -> Record:
    """The record of two (stamp [s], acceleration [m/s^2]) series, aligned by the analysis'
    ingestion. ValueError with one line when the input cannot be fitted: NaN/Inf, duplicate
    or backward stamps, or less than MIN_SEGMENTS spectral segments of data.
    """
    s = check_settings(settings or {})
    fs, floor, seat, counters, starts = ingest.align_records(
        floor_stamps, floor_values, seat_stamps, seat_values, **aligner_kwargs(s)
    )
    for key, what in (
        ("rejected_nan", "NaN/Inf or absurd values or stamps"),
        ("rejected_duplicate", "duplicate stamps"),
        ("rejected_out_of_order", "stamps going backwards"),
    ):
        bad = counters[key]
        if bad["floor"] or bad["seat"]:
            raise ValueError(
                f"the record has {what}: {bad['floor']} floor and {bad['seat']} seat samples"
            )
    if fs is None:
        raise ValueError(
            f"too few samples to detect the rate: {np.size(floor_values)} floor and "
            f"{np.size(seat_values)} seat samples"
        )
    need = MIN_SEGMENTS / s["resolution_hz"]
    if floor.size / fs < need:
        raise ValueError(
            f"the record is too short: {floor.size / fs:.3g} s aligned at {fs:g} Hz, "
            f"at least {need:g} s ({MIN_SEGMENTS} spectral segments at resolution_hz "
            f"{s['resolution_hz']:g}) are needed"
        )
    return Record(float(fs), floor, seat, starts, counters)


def not_ready(record: Record, settings: dict) -> str:
    """Why the record cannot be fitted yet ("" when it can): it needs MIN_SEGMENTS spectral
    segments of data, one of them continuous.
    """
    segment = 1.0 / settings["resolution_hz"]
    longest = max((p.stop - p.start for p in record.pieces()), default=0) / record.fs
    if record.duration_s < MIN_SEGMENTS * segment or longest < segment:
        return (
            f"{record.duration_s:.3g} s of aligned data, the longest continuous piece "
            f"{longest:.3g} s ({len(record.pieces())} pieces); {MIN_SEGMENTS * segment:g} s "
            f"with one continuous piece of {segment:g} s are needed"
        )
    return ""


def spectrum_of(
    record: Record, seat=None, settings: dict | None = None, method: str | None = None
) -> spectral.Spectrum:
    """The transmissibility floor -> `seat` (default the record's own) of the record, piece by
    piece through the analysis' estimator (continuity broken at every gap).
    """
    s = check_settings(settings or {})
    y = record.seat if seat is None else np.asarray(seat, float)
    est = estimator_for(s, record.fs, method)
    for i, piece in enumerate(record.pieces()):
        if i:
            est.break_continuity()
        est.update(record.floor[piece], y[piece])
    return est.result()


def response_of(spectrum: spectral.Spectrum, settings: dict | None = None) -> AnalysisResult:
    """Resonance, peak TR and damping ratio of a spectrum, as the analysis reads them."""
    s = check_settings(settings or {})
    res = AnalysisResult()
    transmissibility.fill(res, spectrum, s, (math.inf, -math.inf))
    return res


def fit_bins(spectrum: spectral.Spectrum, settings: dict | None = None) -> np.ndarray:
    """Mask of the bins a model is fitted on: in the search band, coherent (at least
    coherence_threshold) and excited (input PSD within 40 dB of the band's maximum).
    """
    s = check_settings(settings or {})
    f = spectrum.frequency_hz
    band = (f >= s["band_low_hz"]) & (f <= s["band_high_hz"])
    good = band & np.isfinite(spectrum.magnitude) & (spectrum.magnitude > 0)
    if not np.any(good):
        return good
    excited = spectrum.gxx >= np.nanmax(spectrum.gxx[good]) * 1e-4
    return good & excited & (np.nan_to_num(spectrum.coherence) >= s["coherence_threshold"])
