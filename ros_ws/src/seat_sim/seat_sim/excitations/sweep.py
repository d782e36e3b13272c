"""The ADAMS ``SWEEP(time, a, x0, f0, x1, f1, dx)`` as a floor motion, and the paper's
floor input (Section 4.1, Eq. 13).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from seat_common.validation import nonnegative_number as _nonnegative
from seat_common.validation import positive_number as _positive
from seat_common.validation import real_number as _real

from .adams import adams_sweep_derivatives, adams_sweep_phase
from .base import Excitation, below_nyquist, settings_below_nyquist
from .common import AMPLITUDE_MM, F_END, F_START, SWEEP_DURATION
from .registry import register

# The paper's drive function (Section 4.1, Eq. 13): sweep(time, 5.0, 0.0, 0.1, 20.0, 20.0, 0.01).
PAPER_SWEEP_ARGS = {"amplitude": 5.0, "x0": 0.0, "f0": 0.1, "x1": 20.0, "f1": 20.0, "dx": 0.01}
_QUANTITIES = ("displacement", "velocity", "acceleration")


@register
class AdamsSweep(Excitation):
    """An ADAMS ``SWEEP(time, a, x0, f0, x1, f1, dx)`` used as a floor MOTION.

    amplitude, x0, f0, x1, f1, dx: the SWEEP arguments with x = time: amplitude ``a`` in
    model units (times ``amplitude_unit_scale``, default 1e-3: mm as in an ADAMS mm-kg-s
    model), start time x0 [s] and frequency f0 [Hz], end time x1 [s] and frequency f1 [Hz],
    ramp-in length dx [s]; after x1 it dwells at f1. ``quantity``: what the SWEEP drives; an
    ADAMS MOTION is a displacement by default, so the acceleration is its exact analytic
    second derivative. ``duration_s``: None (default) ends at x1. The instantaneous
    frequency is d phi/dx.
    """

    name = "sweep"
    position = 20
    summary = "ADAMS SWEEP displacement chirp"
    run_settings = (AMPLITUDE_MM, F_START, F_END, SWEEP_DURATION)
    defaults: ClassVar[dict] = {**PAPER_SWEEP_ARGS, "duration_s": 20.0}

    def __init__(
        self,
        fs: float,
        amplitude: float,
        x0: float,
        f0: float,
        x1: float,
        f1: float,
        dx: float,
        quantity: str = "displacement",
        amplitude_unit_scale: float = 1e-3,
        duration_s: float | None = None,
    ) -> None:
        x0 = _real("x0", x0)
        x1 = _real("x1", x1)
        if not x1 > x0:
            raise ValueError(f"SWEEP needs x1 > x0, got x0={x0:g}, x1={x1:g}")
        super().__init__(fs, x1 if duration_s is None else duration_s)
        self.amplitude = _real("amplitude", amplitude)
        self.x0, self.x1 = x0, x1
        self.f0 = _nonnegative("f0", f0)
        self.f1 = _nonnegative("f1", f1)
        below_nyquist("SWEEP frequency max(f0, f1)", max(self.f0, self.f1), self.fs)
        self.dx = _positive("dx", dx)
        if quantity not in _QUANTITIES:
            raise ValueError(f"quantity must be one of {', '.join(_QUANTITIES)}, got {quantity!r}")
        self.quantity = quantity
        self.amplitude_unit_scale = _positive("amplitude_unit_scale", amplitude_unit_scale)
        self.displacement_known = quantity == "displacement"

    @classmethod
    def arguments(cls, settings, fs):
        settings_below_nyquist(settings, fs, "f_start", "f_end")
        return {
            "amplitude": settings["amplitude_mm"],
            "amplitude_unit_scale": 1e-3,
            "x0": 0.0,
            "f0": settings["f_start"],
            "x1": settings["sweep_duration"],
            "f1": settings["f_end"],
            "dx": 0.01,
            "duration_s": None,
        }

    @property
    def amplitude_si(self) -> float:
        """SWEEP amplitude in SI (m, m/s or m/s^2 depending on ``quantity``)."""
        return self.amplitude * self.amplitude_unit_scale

    def _derivatives(self, t):
        return adams_sweep_derivatives(
            t, self.amplitude_si, self.x0, self.f0, self.x1, self.f1, self.dx
        )

    def sweep_at(self, t) -> np.ndarray:
        """The SWEEP value in SI (the driven ``quantity``) at times ``t`` [s]."""
        return self._derivatives(t)[0]

    def frequency_at(self, t) -> np.ndarray:
        """Instantaneous frequency d phi/dt [Hz] at times ``t`` [s]."""
        return adams_sweep_phase(t, self.x0, self.f0, self.x1, self.f1)[1]

    def acceleration_at(self, t) -> np.ndarray:
        """Floor acceleration [m/s^2] at times ``t`` [s]."""
        v, d1, d2 = self._derivatives(t)
        return {"displacement": d2, "velocity": d1, "acceleration": v}[self.quantity]

    def kinematics_at(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Floor displacement [m], velocity [m/s], acceleration [m/s^2] at times ``t`` [s];
        only when ``quantity == "displacement"``.
        """
        if self.quantity != "displacement":
            raise ValueError("kinematics_at needs quantity='displacement'")
        return self._derivatives(t)

    def _block(self, k0: int, n: int):
        t = self._times(k0, n)
        return self.acceleration_at(t), self.frequency_at(t)


def paper_sweep(fs: float, duration_s: float = 20.0) -> AdamsSweep:
    """The paper's floor input ``sweep(time, 5.0, 0.0, 0.1, 20.0, 20.0, 0.01)`` (Eq. 13): a
    5 mm floor DISPLACEMENT chirp 0.1 -> 20 Hz over 20 s (peak acceleration at 20 Hz
    (2 pi 20)^2 0.005 = 79 m/s^2). The paper simulates 10 s of it: ``duration_s=10.0``.
    """
    return AdamsSweep(fs, **PAPER_SWEEP_ARGS, duration_s=duration_s)
