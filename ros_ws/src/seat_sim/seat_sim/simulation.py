"""A simulation run around the model: settings, excitation source, statistics (no ROS).

Shared by the `simulator` node and the `simulate` CLI, so both build the same excitation
from the same names and report the same figures. `run_settings()` is every run setting
beside the seat parameters: `rate`, the `excitation` kind and each registered kind's own
settings (seat_sim.excitations), `loop`, and the node's pacing and frame settings.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from seat_common import settings as _settings
from seat_common.settings import SettingSpec, load_specs

from . import excitations
from .excitations import load_replay
from .model import SimulationResult

__all__ = [
    "HISTORY_DEPTH",
    "MAX_TICK_SAMPLES",
    "ExcitationSource",
    "RollingRms",
    "RunStatistics",
    "all_finite",
    "build_source",
    "check_setting",
    "check_tick",
    "default_settings",
    "excitation_arguments",
    "excitation_settings",
    "load_replay",
    "run_settings",
    "sample_stamps_ns",
    "settle_time_s",
]

_NS = 1_000_000_000

# Sensor-data QoS history depth: the largest batch the node publishes in one tick, so a
# batch never overruns the writer's history. A tick's nominal batch (rate x tick_period) is
# at most half of it, so a late tick catches up in one batch and nothing is dropped.
HISTORY_DEPTH = 1000
MAX_TICK_SAMPLES = HISTORY_DEPTH // 2


_DEFAULT_KIND = "rms_sweep"
# simulation.yaml: rate, loop (every kind's) and the node's own settings
_OWN = load_specs("seat_sim", "simulation.yaml")
_RUN = ("rate", "loop")


def run_settings() -> dict[str, SettingSpec]:
    """name -> SettingSpec of every run setting, generated from the excitation registry (a
    setting with `kinds` belongs to the excitation: changing it rebuilds the source).
    """
    kinds = excitations.kinds()
    summaries = ", ".join(f"{k} ({excitations.kind_class(k).summary})" for k in kinds)
    selector = SettingSpec(
        "excitation", _DEFAULT_KIND, "-", f"floor input: {summaries}", choices=kinds, kinds=kinds
    )
    table = excitations.settings_table()
    clash = sorted({*_OWN, selector.name} & set(table))
    if clash:
        raise ValueError(f"an excitation declares run setting(s) {', '.join(clash)} of the run")
    loop = dataclasses.replace(_OWN["loop"], kinds=kinds)
    node = {name: spec for name, spec in _OWN.items() if name not in _RUN}
    return {"rate": _OWN["rate"], "excitation": selector, **table, "loop": loop, **node}


def check_tick(rate_hz: float, tick_period_s: float) -> None:
    """ValueError unless a tick's batch, rate x tick_period, fits MAX_TICK_SAMPLES."""
    n = rate_hz * tick_period_s
    if n > MAX_TICK_SAMPLES * (1 + 1e-12):
        raise ValueError(
            f"tick_period {tick_period_s:g} s at rate {rate_hz:g} Hz makes batches of "
            f"{n:g} samples; at most {MAX_TICK_SAMPLES} fit (tick_period <= "
            f"{MAX_TICK_SAMPLES / rate_hz:g} s at this rate)"
        )


def excitation_settings() -> tuple[str, ...]:
    """The run settings that define the excitation (a change rebuilds it)."""
    return tuple(name for name, spec in run_settings().items() if spec.kinds)


def default_settings() -> dict:
    return _settings.defaults(run_settings())


def check_setting(name: str, value) -> None:
    """Raise ValueError with a one-line reason if `value` is not valid for run setting `name`."""
    _settings.check_setting(name, value, run_settings())


# --------------------------------------------------------------------------- excitation


class ExcitationSource:
    """An excitation stream that, with `loop`, restarts a finite excitation at its end."""

    def __init__(self, excitation: excitations.Excitation, loop: bool = False) -> None:
        self.excitation = excitation
        self.loop = bool(loop) and excitation.n_samples is not None

    @property
    def kind(self) -> str:
        return self.excitation.name

    @property
    def finished(self) -> bool:
        """True once a non-looping finite excitation is over (the floor then rests)."""
        return not self.loop and self.excitation.finished

    def reset(self) -> None:
        self.excitation.reset()

    def generate(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The next n samples: (floor acceleration [m/s^2], instantaneous frequency [Hz])."""
        exc = self.excitation
        if not self.loop:
            return exc.generate(n)
        acc, freq = np.empty(n), np.empty(n)
        i = 0
        while i < n:
            left = exc.n_samples - exc.samples_done
            if left <= 0:
                exc.reset()
                continue
            m = min(left, n - i)
            acc[i : i + m], freq[i : i + m] = exc.generate(m)
            i += m
        return acc, freq


def excitation_arguments(settings: Mapping, fs: float) -> tuple[str, dict]:
    """(kind, constructor keyword arguments) of the excitation of run settings."""
    cls = excitations.kind_class(settings["excitation"])
    return cls.name, cls.arguments(settings, fs)


def build_source(settings: Mapping, fs: float) -> ExcitationSource:
    """The excitation of `settings` at `fs`; ValueError with a one-line reason if invalid."""
    specs = run_settings()
    for name, spec in specs.items():
        if spec.kinds:
            _settings.check_setting(name, settings[name], specs)
    return ExcitationSource(excitations.build(settings, fs), settings["loop"])


# --------------------------------------------------------------------------- samples


def sample_stamps_ns(start_ns: int, first: int, n: int, rate: float) -> np.ndarray:
    """Times [ns] of samples first .. first+n-1 of a run starting at start_ns: start + k/rate,
    rounded to the nanosecond (exact for rates dividing 1e9, e.g. 500, 1000, 2000 Hz).
    """
    k = np.arange(first, first + n, dtype=np.float64)
    return start_ns + np.rint(k * (_NS / rate)).astype(np.int64)


_RESULT_ARRAYS = tuple(f for f in SimulationResult.__dataclass_fields__ if f != "fs")


def all_finite(result: SimulationResult) -> bool:
    """True if every output sample of the result is finite."""
    return all(np.isfinite(getattr(result, name)).all() for name in _RESULT_ARRAYS)


class RollingRms:
    """r.m.s. of floor and cushion acceleration over exactly the last `window` samples (all of
    them before `window` have come), whatever the batch sizes: a ring of squared samples.
    """

    def __init__(self, window: int) -> None:
        self.window = max(1, int(window))
        self.clear()

    def clear(self) -> None:
        self._squares = np.zeros((2, self.window))
        self._n = 0  # samples held, <= window
        self._next = 0  # ring index of the next sample

    def update(self, floor: np.ndarray, cushion: np.ndarray) -> None:
        n = len(floor)
        keep = min(n, self.window)
        index = (self._next + n - keep + np.arange(keep)) % self.window
        self._squares[0, index] = np.square(floor[n - keep :])
        self._squares[1, index] = np.square(cushion[n - keep :])
        self._next = (self._next + n) % self.window
        self._n = min(self.window, self._n + n)

    def rms(self) -> tuple[float, float]:
        """(floor, cushion) r.m.s. [m/s^2]; NaN before the first sample."""
        if self._n == 0:
            return math.nan, math.nan
        held = self._squares if self._n == self.window else self._squares[:, : self._n]
        f, c = np.sqrt(np.sum(held, axis=1) / self._n)
        return float(f), float(c)


def settle_time_s(duration_s: float) -> float:
    """Start of the settled part of a run: max(2 s, 20 %), at most half the run."""
    return min(max(2.0, 0.2 * duration_s), 0.5 * duration_s)


class RunStatistics:
    """The `simulate --json` figures of a run of `n_total` samples, fed chunk by chunk.

    floor/cushion r.m.s. and their ratio (transmissibility_rms) over the settled part
    (from `settle_time_s`), as a rig reads a sine dwell; max suspension travel over the run.
    """

    def __init__(self, fs: float, n_total: int) -> None:
        self.fs = float(fs)
        self.n_total = int(n_total)
        self.settle_s = settle_time_s(self.n_total / self.fs)
        self.settle_index = int(math.ceil(self.settle_s * self.fs - 1e-9))
        self._k = 0
        self._n_settled = 0
        self._ss = np.zeros(2)
        self._travel = 0.0

    def update(self, result: SimulationResult) -> None:
        lo = max(0, self.settle_index - self._k)
        floor, cushion = result.floor_acceleration[lo:], result.cushion_acceleration[lo:]
        self._ss += (np.dot(floor, floor), np.dot(cushion, cushion))
        self._n_settled += len(floor)
        if result.n:
            self._travel = max(self._travel, float(np.max(np.abs(result.suspension_deflection))))
        self._k += result.n

    def summary(self) -> dict:
        floor_rms, cushion_rms = (
            np.sqrt(self._ss / self._n_settled) if self._n_settled else (math.nan, math.nan)
        )
        ratio = cushion_rms / floor_rms if floor_rms > 0 else math.nan
        return {
            "duration_s": self._k / self.fs,
            "sample_rate_hz": self.fs,
            "samples": self._k,
            "floor_rms_mps2": float(floor_rms),
            "cushion_rms_mps2": float(cushion_rms),
            "transmissibility_rms": float(ratio),
            "max_suspension_travel_m": self._travel,
            "settled_from_s": self.settle_index / self.fs,
        }
