"""The floor input of the comfort problem: an ISO 7096 input spectral class (EM1..EM9) or
the floor acceleration of a recorded bag ("tune the seat to this vehicle").

Both give the same two views of one input: the time record the friction model is simulated
under (the true model) and its one-sided PSD, the input of the equivalent linearisation
(seat_sim.linearisation.random_response, the fast path). An EM class is realised by
seat_sim's `Iso7096Em` with a fixed seed (every design sees the same record) and its PSD is
the realised stream's exact PSD; a bag's record is its floor topic's z axis, mean removed
and resampled (seat_sim's replay excitation), its PSD a Welch estimate of that record.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from seat_sim.excitations.iso7096 import ISO7096_CLASSES, Iso7096Em
from seat_sim.excitations.replay import ReplayExcitation, load_replay
from seat_sim.linearisation import floor_psd_of_record

MIN_RECORD_S = 20.0  # shortest usable record: a Welch segment and a few suspension periods
PSD_SEGMENT_S = 20.0  # Welch segment of a bag's floor PSD (0.05 Hz resolution)


def is_em_class(spec: str) -> bool:
    return spec.strip().upper() in ISO7096_CLASSES


@dataclass(frozen=True, eq=False)
class FloorInput:
    """One floor input at rate `fs` [Hz]: `record` [m/s^2] (DC-free, at fs) and `psd(f)`."""

    name: str  # "EM3" or the bag's path
    kind: str  # "em" or "bag"
    fs: float
    record: np.ndarray = field(repr=False)
    source: dict = field(default_factory=dict)  # what the JSON says about the input
    _em: Iso7096Em | None = field(default=None, repr=False)

    @property
    def duration_s(self) -> float:
        return len(self.record) / self.fs

    @property
    def rms_mps2(self) -> float:
        return float(np.sqrt(np.mean(self.record**2)))

    def psd(self, frequency_hz) -> np.ndarray:
        """One-sided floor acceleration PSD [(m/s^2)^2/Hz] on `frequency_hz`."""
        f = np.asarray(frequency_hz, float)
        if self._em is not None:
            return self._em.realised_psd(f)
        return floor_psd_of_record(self.record, self.fs, f, PSD_SEGMENT_S)

    def describe(self) -> dict:
        return {
            "input": self.name,
            "kind": self.kind,
            "rate_hz": self.fs,
            "duration_s": self.duration_s,
            "rms_mps2": self.rms_mps2,
            **self.source,
        }


def em_input(em_class: str, fs: float, duration_s: float, seed: int) -> FloorInput:
    """An ISO 7096 class realised for `duration_s` at `fs` with `seed` (same record for
    every design).
    """
    em = Iso7096Em(fs, em_class, duration_s=duration_s, seed=seed)
    n = int(round(duration_s * fs))
    record, _ = em.generate(n)
    source = {
        "seed": int(seed),
        "nominal_band_rms_mps2": em.nominal_band_rms_mps2,
        "spectrum_band_rms_mps2": em.spectrum_band_rms_mps2,
        "band_hz": list(em.band_hz),
    }
    return FloorInput(em.em_class, "em", float(fs), np.asarray(record, float), source, em)


def bag_input(path: str, topic: str, fs: float) -> FloorInput:
    """The floor acceleration of `topic` (z axis) in the bag at `path`, resampled to `fs`;
    ValueError with a one-line reason (missing bag or topic, gaps, too short).
    """
    if not Path(path).exists():
        raise ValueError(f"input {path!r} is neither an ISO 7096 class (EM1..EM9) nor a bag")
    samples, source_fs = load_replay(path, topic)
    replay = ReplayExcitation(fs, samples, source_fs=source_fs)
    record = replay.record
    duration = len(record) / fs
    if duration < MIN_RECORD_S:
        raise ValueError(
            f"input bag {path!r}: {topic} holds {duration:.1f} s, need >= {MIN_RECORD_S:g} s"
        )
    source = {
        "topic": topic,
        "source_rate_hz": float(source_fs),
        "offset_removed_mps2": replay.offset_removed_mps2,
    }
    return FloorInput(str(path), "bag", float(fs), record, source)


def floor_input(spec: str, topic: str, fs: float, duration_s: float, seed: int) -> FloorInput:
    """`spec` EM1..EM9 (case-insensitive) -> `em_input`, else a bag path -> `bag_input`."""
    spec = str(spec).strip()
    if not spec:
        raise ValueError("input must be an ISO 7096 class EM1..EM9 or a bag directory")
    if is_em_class(spec):
        return em_input(spec.upper(), fs, duration_s, seed)
    if math.isfinite(fs):
        return bag_input(spec, topic, fs)
    raise ValueError(f"input rate must be finite, got {fs}")
