"""Band-limited Gaussian random floor acceleration: a flat PSD between two band edges."""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import numpy as np
from scipy import signal

from seat_common.validation import nonnegative_number as _nonnegative
from seat_common.validation import positive_number as _positive

from .base import below_nyquist, integer, settings_below_nyquist
from .common import F_END, F_START, RMS_MPS2, SEED
from .noise import ShapedNoise, sos_noise_gain
from .registry import register


@register
class BandLimitedRandom(ShapedNoise):
    """White noise through a digital Butterworth band-pass ``butter(order, [f_low, f_high])``
    of standard deviation rms / sqrt(g), g its exact noise gain (:func:`sos_noise_gain`), so
    the stationary r.m.s. is ``rms_mps2`` by construction.

    f_low_hz, f_high_hz: -3 dB band edges [Hz], 0 < f_low < f_high < fs/2; rms_mps2
    [m/s^2]; duration_s [s], inf (default) endless; seed (None: fresh entropy, kept in
    ``.seed``); order 1..10 per band edge.
    """

    name = "random"
    position = 40
    summary = "band-limited noise"
    run_settings = (
        dataclasses.replace(F_START, description="lower band edge"),
        dataclasses.replace(F_END, description="upper band edge"),
        RMS_MPS2,
        SEED,
    )
    defaults: ClassVar[dict] = {"f_low_hz": 0.5, "f_high_hz": 20.0, "rms_mps2": 1.0}

    def __init__(
        self,
        fs: float,
        f_low_hz: float,
        f_high_hz: float,
        rms_mps2: float,
        duration_s: float = math.inf,
        seed: int | None = 0,
        order: int = 4,
    ) -> None:
        fs_v = _positive("fs", fs)
        self.f_low_hz = _positive("f_low_hz", f_low_hz)
        self.f_high_hz = _positive("f_high_hz", f_high_hz)
        if not self.f_high_hz > self.f_low_hz:
            raise ValueError(
                f"f_high_hz ({self.f_high_hz:g}) must be above f_low_hz ({self.f_low_hz:g})"
            )
        below_nyquist("f_high_hz", self.f_high_hz, fs_v)
        self.rms_mps2 = _nonnegative("rms_mps2", rms_mps2)
        self.order = integer("order", order, 1, 10)
        sos = signal.butter(
            self.order, [self.f_low_hz, self.f_high_hz], btype="bandpass", fs=fs_v, output="sos"
        )
        self.noise_gain = sos_noise_gain(sos)
        sigma = self.rms_mps2 / math.sqrt(self.noise_gain)
        super().__init__(fs_v, duration_s, seed, sos, sigma)

    @classmethod
    def arguments(cls, settings, fs):
        low, high = settings["f_start"], settings["f_end"]
        if not high > low:
            raise ValueError(
                f"excitation random: f_end ({high:g} Hz) must be above f_start ({low:g} Hz), "
                "the band's lower edge"
            )
        settings_below_nyquist(settings, fs, "f_end")
        return {
            "f_low_hz": low,
            "f_high_hz": high,
            "rms_mps2": settings["rms_mps2"],
            "seed": settings["seed"],
        }

    @property
    def psd_level(self) -> float:
        """One-sided PSD in the pass band [(m/s^2)^2/Hz]: 2 sigma^2 / fs."""
        return 2.0 * self._sigma**2 / self.fs

    @property
    def sos(self) -> np.ndarray:
        """The band-pass shaping filter (copy)."""
        return self._sos.copy()
