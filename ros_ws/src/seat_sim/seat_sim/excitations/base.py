"""The base class of every excitation: a deterministic, chunkable stream of floor acceleration
[m/s^2] at ``fs`` Hz, and the argument checks the kinds share (docs/model.md, Excitations).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from seat_common.settings import SettingSpec
from seat_common.validation import positive_number as _positive
from seat_common.validation import real_number as _real


def duration(value, name: str = "duration_s") -> float:
    """A duration in s: > 0, finite or ``math.inf`` (endless)."""
    if isinstance(value, int | float) and not isinstance(value, bool) and value == math.inf:
        return math.inf
    out = _real(name, value)
    if out <= 0.0:
        raise ValueError(f"{name} must be > 0 (or inf for endless), got {value!r}")
    return out


def integer(name: str, value, low: int, high: int | None = None) -> int:
    """An integer in low..high (bool refused)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    out = int(value)
    if out < low or (high is not None and out > high):
        rng = f">= {low}" if high is None else f"in {low}..{high}"
        raise ValueError(f"{name} must be {rng}, got {value!r}")
    return out


def below_nyquist(name: str, freq_hz: float, fs: float, rate_name: str = "fs") -> None:
    """ValueError naming `name` unless freq_hz < fs / 2."""
    if freq_hz >= fs / 2.0:
        raise ValueError(
            f"{name} = {freq_hz:g} Hz is not below the Nyquist frequency {fs / 2.0:g} Hz "
            f"({rate_name} = {fs:g} Hz)"
        )


def settings_below_nyquist(settings, fs: float, *names: str) -> None:
    """ValueError naming the first of the frequency run settings `names` not below rate / 2."""
    for name in names:
        below_nyquist(name, settings[name], fs, "rate")


def seed(value) -> int:
    """Seed for ``numpy.random.default_rng``: an int >= 0, or None for fresh entropy that is
    then kept, so ``reset()`` still replays the same stream.
    """
    if value is None:
        return int(np.random.SeedSequence().entropy)
    return integer("seed", value, 0)


class Excitation(ABC):
    """A deterministic, chunkable stream of floor acceleration.

    ``generate(a)`` then ``generate(b)`` returns exactly the samples of ``generate(a + b)``;
    ``reset()`` restarts it (random kinds replay their seed). After ``duration_s`` a finite
    stream is silent (acceleration 0, frequency NaN). Subclasses implement ``_block(k0, n)``
    for samples inside the active part, requested in order.

    A kind registered with ``registry.register`` also declares, as class attributes:
    ``name`` (its `excitation` setting value), ``summary`` (a few words for that setting's
    description), ``position`` (its place among the choices), ``run_settings`` (the SettingSpec
    entries it reads), ``defaults`` (make_excitation's keyword defaults) and the classmethod
    ``arguments(settings, fs)``.
    ``displacement_known``: the kind is a floor displacement and offers ``kinematics_at(t)``.
    """

    name: ClassVar[str] = "excitation"
    summary: ClassVar[str] = ""
    position: ClassVar[int] = 100
    run_settings: ClassVar[tuple[SettingSpec, ...]] = ()
    defaults: ClassVar[dict] = {}
    displacement_known: bool = False

    def __init__(self, fs: float, duration_s: float) -> None:
        self._fs = _positive("fs", fs)
        self._duration_s = duration(duration_s)
        if math.isinf(self._duration_s):
            self._n_samples: int | None = None
        else:
            self._n_samples = max(1, round(self._duration_s * self._fs))
        self._silent_after_end = True
        self._k = 0

    @classmethod
    def arguments(cls, settings: Mapping, fs: float) -> dict:
        """Constructor keyword arguments (besides fs) from run settings; ValueError with a
        reason that names the settings, never the constructor's arguments.
        """
        raise NotImplementedError(f"excitation '{cls.name}' does not read run settings")

    @property
    def fs(self) -> float:
        """Sample rate [Hz]."""
        return self._fs

    @property
    def duration_s(self) -> float:
        """Length of the stream [s]; ``math.inf`` for an endless one."""
        return self._duration_s

    @property
    def n_samples(self) -> int | None:
        """Number of samples in ``duration_s`` (``round(duration_s * fs)``), None if endless."""
        return self._n_samples

    @property
    def samples_done(self) -> int:
        """Samples handed out since construction or the last ``reset()``."""
        return self._k

    @property
    def finished(self) -> bool:
        """True once the stream is past its end (it then returns zeros)."""
        return self._silent_after_end and self._n_samples is not None and self._k >= self._n_samples

    def generate(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The next ``n`` samples: (acceleration [m/s^2], 0 after the end of a finite stream;
        instantaneous frequency [Hz], NaN where undefined).
        """
        n = integer("n", n, 0)
        k0 = self._k
        n_active = n
        if self._silent_after_end and self._n_samples is not None:
            n_active = min(n, max(0, self._n_samples - k0))
        acc = np.zeros(n)
        freq = np.full(n, np.nan)
        if n_active > 0:
            a, f = self._block(k0, n_active)
            acc[:n_active] = a
            freq[:n_active] = f
        self._k = k0 + n
        return acc, freq

    def reset(self) -> None:
        """Restart the stream at t = 0 (random kinds restart their seeded generator)."""
        self._k = 0

    def _times(self, k0: int, n: int) -> np.ndarray:
        # Element-wise k / fs, so the time of sample k does not depend on chunking.
        return np.arange(k0, k0 + n, dtype=np.int64) / self._fs

    @abstractmethod
    def _block(self, k0: int, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Acceleration [m/s^2] and frequency [Hz] of samples k0 .. k0+n-1."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(fs={self._fs:g}, duration_s={self._duration_s:g})"
