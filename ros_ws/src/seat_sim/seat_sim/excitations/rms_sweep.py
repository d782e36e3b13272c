"""Constant acceleration r.m.s. sine sweep, the rig protocol (paper Section 4.2)."""

from __future__ import annotations

import math

import numpy as np

from seat_common.validation import nonnegative_number as _nonnegative
from seat_common.validation import positive_number as _positive

from .adams import step5
from .base import Excitation, below_nyquist, duration, settings_below_nyquist
from .common import F_END, F_START, RMS_MPS2, SWEEP_DURATION
from .registry import register

_LAWS = ("linear", "log")


@register
class RmsSweep(Excitation):
    """a(t) = sqrt(2) rms w(t) sin(2 pi phi(t)), phi the analytic integral of the frequency
    (linear: f0 + (f1 - f0) t/T; log: f0 (f1/f0)^(t/T)), so the phase is continuous and
    chunking-exact. w(t): STEP5 ramp-in over [0, ramp_s] times a ramp-out over
    [T - ramp_s, T]; between them the acceleration r.m.s. is ``rms_mps2``.

    f_start_hz, f_end_hz [Hz] at t = 0 and T (down-sweeps allowed), below fs/2; rms_mps2
    [m/s^2]; duration_s T [s], finite; law "linear" or "log"; ramp_s, 0 <= 2 ramp_s <= T.
    """

    name = "rms_sweep"
    position = 30
    summary = "rig protocol: constant r.m.s. sine sweep"
    run_settings = (RMS_MPS2, F_START, F_END, SWEEP_DURATION)

    def __init__(
        self,
        fs: float,
        f_start_hz: float = 0.5,
        f_end_hz: float = 20.0,
        rms_mps2: float = 2.0,
        duration_s: float = 60.0,
        law: str = "linear",
        ramp_s: float = 1.0,
    ) -> None:
        duration_s = duration(duration_s)
        if math.isinf(duration_s):
            raise ValueError("an rms sweep needs a finite duration_s")
        super().__init__(fs, duration_s)
        self.f_start_hz = _positive("f_start_hz", f_start_hz)
        self.f_end_hz = _positive("f_end_hz", f_end_hz)
        below_nyquist("f_start_hz", self.f_start_hz, self.fs)
        below_nyquist("f_end_hz", self.f_end_hz, self.fs)
        self.rms_mps2 = _nonnegative("rms_mps2", rms_mps2)
        if law not in _LAWS:
            raise ValueError(f"law must be 'linear' or 'log', got {law!r}")
        self.law = law
        self.ramp_s = _nonnegative("ramp_s", ramp_s)
        if 2.0 * self.ramp_s > self.duration_s:
            raise ValueError(
                f"ramp_s = {self.ramp_s:g} s is too long: 2 ramps exceed duration_s = "
                f"{self.duration_s:g} s"
            )

    @classmethod
    def arguments(cls, settings, fs):
        settings_below_nyquist(settings, fs, "f_start", "f_end")
        return {
            "f_start_hz": settings["f_start"],
            "f_end_hz": settings["f_end"],
            "rms_mps2": settings["rms_mps2"],
            "duration_s": settings["sweep_duration"],
            "ramp_s": min(1.0, 0.25 * settings["sweep_duration"]),
        }

    @property
    def amplitude_mps2(self) -> float:
        """Acceleration amplitude rms sqrt(2) [m/s^2]."""
        return self.rms_mps2 * math.sqrt(2.0)

    def _u(self, t) -> np.ndarray:
        return np.clip(np.asarray(t, dtype=float), 0.0, self.duration_s) / self.duration_s

    def frequency_at(self, t) -> np.ndarray:
        """Instantaneous frequency [Hz] at times ``t`` [s] (clipped to [0, duration_s])."""
        u = self._u(t)
        f0, f1 = self.f_start_hz, self.f_end_hz
        if self.law == "linear":
            return f0 + (f1 - f0) * u
        return f0 * (f1 / f0) ** u

    def phase_at(self, t) -> np.ndarray:
        """Phase [cycles] at times ``t`` [s] (t clipped to [0, duration_s])."""
        u = self._u(t)
        f0, f1, big_t = self.f_start_hz, self.f_end_hz, self.duration_s
        if self.law == "linear" or f0 == f1:
            return big_t * (f0 * u + 0.5 * (f1 - f0) * u**2)
        ln_k = math.log(f1 / f0)
        return f0 * big_t * np.expm1(ln_k * u) / ln_k

    def envelope_at(self, t) -> np.ndarray:
        """Ramp envelope w(t) in [0, 1]."""
        t = np.asarray(t, dtype=float)
        if self.ramp_s == 0.0:
            return np.ones_like(t)
        big_t = self.duration_s
        return step5(t, 0.0, 0.0, self.ramp_s, 1.0) * step5(t, big_t - self.ramp_s, 1.0, big_t, 0.0)

    def _block(self, k0: int, n: int):
        t = self._times(k0, n)
        theta = 2.0 * np.pi * np.mod(self.phase_at(t), 1.0)
        acc = self.amplitude_mps2 * self.envelope_at(t) * np.sin(theta)
        return acc, self.frequency_at(t)
