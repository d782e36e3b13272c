"""Sine dwell: floor displacement X s(t) sin(2 pi f t) with an optional STEP5 ramp-in s(t)."""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from seat_common.settings import load_specs
from seat_common.validation import nonnegative_number as _nonnegative
from seat_common.validation import positive_number as _positive

from .adams import step5_derivatives
from .base import Excitation, below_nyquist, settings_below_nyquist
from .common import AMPLITUDE_MM
from .registry import register

FREQUENCY = load_specs("seat_sim.excitations", "sine.yaml")["frequency"]


@register
class SineDwell(Excitation):
    """Sinusoidal floor displacement ``X s(t) sin(2 pi f t)`` (a sine dwell).

    fs [Hz]; frequency_hz f, 0 < f < fs/2; amplitude_m X, floor DISPLACEMENT amplitude [m]
    (the paper's 5 mm is 0.005); duration_s [s], inf (default) for endless; ramp_s [s]:
    s(t) = STEP5(t, 0, 0, ramp_s, 1), 0 (default) for none, so the acceleration is exactly
    -(2 pi f)^2 X sin(2 pi f t). The acceleration is the exact second derivative of the
    displacement, ramp included.
    """

    name = "sine"
    position = 10
    summary = "dwell"
    run_settings = (FREQUENCY, AMPLITUDE_MM)
    defaults: ClassVar[dict] = {"frequency_hz": 2.0, "amplitude_m": 0.005}
    displacement_known = True

    def __init__(
        self,
        fs: float,
        frequency_hz: float,
        amplitude_m: float,
        duration_s: float = math.inf,
        ramp_s: float = 0.0,
    ) -> None:
        super().__init__(fs, duration_s)
        self.frequency_hz = _positive("frequency_hz", frequency_hz)
        below_nyquist("frequency_hz", self.frequency_hz, self.fs)
        self.amplitude_m = _nonnegative("amplitude_m", amplitude_m)
        self.ramp_s = _nonnegative("ramp_s", ramp_s)

    @classmethod
    def arguments(cls, settings, fs):
        settings_below_nyquist(settings, fs, "frequency")
        return {
            "frequency_hz": settings["frequency"],
            "amplitude_m": settings["amplitude_mm"] * 1e-3,
        }

    @property
    def acceleration_amplitude_mps2(self) -> float:
        """Steady acceleration amplitude (2 pi f)^2 X [m/s^2]."""
        return (2.0 * np.pi * self.frequency_hz) ** 2 * self.amplitude_m

    def kinematics_at(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Floor displacement [m], velocity [m/s] and acceleration [m/s^2] at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        if self.ramp_s > 0.0:
            r, r1, r2 = step5_derivatives(t, 0.0, 0.0, self.ramp_s, 1.0)
        else:
            r, r1, r2 = np.ones_like(t), np.zeros_like(t), np.zeros_like(t)
        w = 2.0 * np.pi * self.frequency_hz
        theta = 2.0 * np.pi * np.mod(self.frequency_hz * t, 1.0)
        s, c = np.sin(theta), np.cos(theta)
        x_amp = self.amplitude_m
        disp = x_amp * r * s
        vel = x_amp * (r1 * s + r * w * c)
        acc = x_amp * (r2 * s + 2.0 * r1 * w * c - r * w**2 * s)
        return disp, vel, acc

    def _block(self, k0: int, n: int):
        acc = self.kinematics_at(self._times(k0, n))[2]
        return acc, np.full(n, self.frequency_hz)
