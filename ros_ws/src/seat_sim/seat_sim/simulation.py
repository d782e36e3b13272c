"""A simulation run around the model: settings, excitation source, statistics (no ROS).

Shared by the `simulator` node and the `simulate` CLI, so both build the same excitation
from the same names and report the same figures:

- `RUN_SETTINGS`: every run setting beside the seat parameters (params.PARAM_SPECS) with
  unit, default, range and description (seat_common.settings.SettingSpec). The node declares
  them as ROS parameters; `simulate` reads them from a params file and maps its flags onto them.
- `build_source(settings, fs)`: the settings -> an `ExcitationSource` (an
  excitations.Excitation that optionally restarts when it ends).
- `load_replay(bag, topic)`: a recorded floor acceleration and its sample rate.
- `sample_stamps_ns`, `all_finite`, `RollingRms`, `RunStatistics`: sample times and the
  figures the node's diagnostics and the CLI's JSON summary report (gravity-free: the model's
  accelerations never include g; REP 145 adds it only on the wire).

Excitation settings per kind (unused ones are ignored; `simulate` refuses flags that do not
apply to the chosen kind):

| kind | settings |
|---|---|
| sine | frequency [Hz], amplitude_mm (floor displacement amplitude) |
| sweep | ADAMS SWEEP displacement chirp: amplitude_mm, f_start -> f_end over sweep_duration |
| rms_sweep | constant r.m.s. sine sweep (rig protocol): rms_mps2, f_start -> f_end over sweep_duration |
| random | band-limited Gaussian noise: band f_start..f_end, rms_mps2, seed |
| em | ISO 7096 input spectral class: em_class, seed |
| replay | floor acceleration from a bag: replay_bag, replay_topic (mean removed, resampled) |

`loop` restarts a finite excitation at its end (sweeps, replay); without it the floor rests
after the end (acceleration 0, frequency NaN).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from seat_common import bag as bag_io
from seat_common import settings as _settings
from seat_common.settings import SettingSpec

from . import excitations
from .model import SimulationResult

_NS = 1_000_000_000

# Sensor-data QoS history depth: the largest batch the node publishes in one tick
# (2000 Hz x 0.5 s), so a batch never overruns the writer's history.
HISTORY_DEPTH = 1000


_ALL_KINDS = excitations.EXCITATION_KINDS
_SWEEPS = ("sweep", "rms_sweep")

RUN_SETTINGS: dict[str, SettingSpec] = {
    s.name: s
    for s in (
        SettingSpec(
            "rate",
            500.0,
            "Hz",
            "sample rate of the simulation and of every published sample",
            50.0,
            2000.0,
        ),
        SettingSpec(
            "excitation",
            "rms_sweep",
            "-",
            "floor input: sine (dwell), sweep (ADAMS "
            "SWEEP displacement chirp), rms_sweep (rig protocol: constant r.m.s. sine "
            "sweep), random (band-limited noise), em (ISO 7096 class), replay (from a bag)",
            choices=_ALL_KINDS,
            kinds=_ALL_KINDS,
        ),
        SettingSpec("frequency", 2.0, "Hz", "sine dwell frequency", 0.01, 500.0, kinds=("sine",)),
        SettingSpec(
            "amplitude_mm",
            5.0,
            "mm",
            "floor displacement amplitude (sine, sweep)",
            0.0,
            500.0,
            kinds=("sine", "sweep"),
        ),
        SettingSpec(
            "rms_mps2",
            2.0,
            "m/s^2",
            "floor acceleration r.m.s. (rms_sweep, random)",
            0.0,
            100.0,
            kinds=("rms_sweep", "random"),
        ),
        SettingSpec(
            "f_start",
            0.5,
            "Hz",
            "sweep start frequency; lower band edge of random",
            0.01,
            500.0,
            kinds=(*_SWEEPS, "random"),
        ),
        SettingSpec(
            "f_end",
            20.0,
            "Hz",
            "sweep end frequency; upper band edge of random",
            0.01,
            500.0,
            kinds=(*_SWEEPS, "random"),
        ),
        SettingSpec(
            "sweep_duration",
            60.0,
            "s",
            "length of one sweep (sweep, rms_sweep)",
            0.1,
            86400.0,
            kinds=_SWEEPS,
        ),
        SettingSpec(
            "em_class",
            "EM1",
            "-",
            "ISO 7096 input spectral class (em)",
            choices=tuple(excitations.ISO7096_CLASSES),
            kinds=("em",),
        ),
        SettingSpec(
            "seed",
            0,
            "-",
            "random generator seed (random, em); reset replays it",
            0,
            2**31 - 1,
            kinds=("random", "em"),
        ),
        SettingSpec(
            "loop",
            True,
            "-",
            "restart a finite excitation (sweeps, replay) when it "
            "ends; false: the floor rests after the end",
            kinds=_ALL_KINDS,
        ),
        SettingSpec(
            "replay_bag",
            "",
            "-",
            "rosbag2 bag (directory, .mcap or .db3) holding the "
            "floor acceleration to replay (replay)",
            kinds=("replay",),
        ),
        SettingSpec(
            "replay_topic",
            "/seat/floor/imu",
            "-",
            "sensor_msgs/Imu or geometry_msgs/AccelStamped topic in replay_bag, z axis (replay)",
            kinds=("replay",),
        ),
        SettingSpec(
            "realtime",
            True,
            "-",
            "true: publish in step with the clock; false: run "
            "speed_factor times faster and publish the simulated time on /clock",
        ),
        SettingSpec(
            "speed_factor",
            10.0,
            "1",
            "simulated seconds per wall-clock second when realtime is false",
            0.01,
            1000.0,
        ),
        SettingSpec(
            "tick_period",
            0.02,
            "s",
            "publishing period: the samples due are published in one batch per tick",
            0.001,
            1.0,
        ),
        SettingSpec(
            "autostart",
            True,
            "-",
            "start publishing at launch (else wait for the start service)",
            read_only=True,
        ),
        SettingSpec("floor_frame_id", "floor_imu_link", "-", "header.frame_id of floor/imu"),
        SettingSpec("cushion_frame_id", "cushion_imu_link", "-", "header.frame_id of cushion/imu"),
    )
}

EXCITATION_SETTINGS = tuple(name for name, s in RUN_SETTINGS.items() if s.kinds)


def default_settings() -> dict:
    return _settings.defaults(RUN_SETTINGS)


def check_setting(name: str, value) -> None:
    """Raise ValueError with a one-line reason if `value` is not valid for run setting `name`."""
    _settings.check_setting(name, value, RUN_SETTINGS)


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


def load_replay(path: str, topic: str) -> tuple[np.ndarray, float]:
    """(floor acceleration as recorded [m/s^2], sample rate [Hz]) of a bag topic's z axis.

    The rate comes from the header stamps, which must be increasing and evenly spaced (a gap
    or a jitter beyond half a period would distort the replayed time base). Raises ValueError
    (BagError included) with a one-line reason.
    """
    if not path:
        raise ValueError("excitation replay needs replay_bag (a bag with the floor acceleration)")
    try:
        series = bag_io.read_acceleration(path, topic)
    except bag_io.BagError as exc:
        raise ValueError(str(exc)) from None
    if len(series) < 2:
        raise ValueError(f"topic '{topic}' in '{path}' has {len(series)} message(s), need >= 2")
    steps = np.diff(series.stamp_ns)
    if np.any(steps <= 0):
        raise ValueError(f"topic '{topic}' in '{path}': header stamps are not increasing")
    period = float(np.median(steps))
    worst = int(np.argmax(np.abs(steps - period)))
    if abs(steps[worst] - period) > 0.5 * period:
        raise ValueError(
            f"topic '{topic}' in '{path}' is not evenly sampled: step of "
            f"{steps[worst] / 1e6:g} ms at sample {worst + 1} (typical {period / 1e6:g} ms)"
        )
    fs = (len(series) - 1) * 1e9 / float(series.stamp_ns[-1] - series.stamp_ns[0])
    return series.value, fs


def excitation_arguments(settings: Mapping, fs: float) -> tuple[str, dict]:
    """(kind, excitations.make_excitation keyword arguments) from run settings."""
    kind = settings["excitation"]
    s = settings
    if kind == "sine":
        return kind, {"frequency_hz": s["frequency"], "amplitude_m": s["amplitude_mm"] * 1e-3}
    if kind == "sweep":
        return kind, {
            "amplitude": s["amplitude_mm"],
            "amplitude_unit_scale": 1e-3,
            "x0": 0.0,
            "f0": s["f_start"],
            "x1": s["sweep_duration"],
            "f1": s["f_end"],
            "dx": 0.01,
            "duration_s": None,
        }
    if kind == "rms_sweep":
        return kind, {
            "f_start_hz": s["f_start"],
            "f_end_hz": s["f_end"],
            "rms_mps2": s["rms_mps2"],
            "duration_s": s["sweep_duration"],
            "ramp_s": min(1.0, 0.25 * s["sweep_duration"]),
        }
    if kind == "random":
        return kind, {
            "f_low_hz": s["f_start"],
            "f_high_hz": s["f_end"],
            "rms_mps2": s["rms_mps2"],
            "seed": s["seed"],
        }
    if kind == "em":
        return kind, {"em_class": s["em_class"], "seed": s["seed"]}
    if kind == "replay":
        samples, source_fs = load_replay(s["replay_bag"], s["replay_topic"])
        return kind, {"samples_mps2": samples, "source_fs": source_fs}
    raise ValueError(f"unknown excitation {kind!r}: choose one of {', '.join(_ALL_KINDS)}")


def build_source(settings: Mapping, fs: float) -> ExcitationSource:
    """The excitation of `settings` at `fs`; ValueError with a one-line reason if invalid."""
    for name in EXCITATION_SETTINGS:
        check_setting(name, settings[name])
    kind, kwargs = excitation_arguments(settings, fs)
    return ExcitationSource(excitations.make_excitation(kind, fs, **kwargs), settings["loop"])


# --------------------------------------------------------------------------- samples


def sample_stamps_ns(start_ns: int, first: int, n: int, rate: float) -> np.ndarray:
    """Times [ns] of samples first .. first+n-1 of a run starting at start_ns: start + k/rate,
    rounded to the nanosecond (exact for rates dividing 1e9, e.g. 500, 1000, 2000 Hz)."""
    k = np.arange(first, first + n, dtype=np.float64)
    return start_ns + np.rint(k * (_NS / rate)).astype(np.int64)


_RESULT_ARRAYS = tuple(f for f in SimulationResult.__dataclass_fields__ if f != "fs")


def all_finite(result: SimulationResult) -> bool:
    """True if every output sample of the result is finite."""
    return all(np.isfinite(getattr(result, name)).all() for name in _RESULT_ARRAYS)


class RollingRms:
    """r.m.s. of floor and cushion acceleration over exactly the last `window` samples (all of
    them before `window` have come), whatever the batch sizes: a ring of squared samples."""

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
