"""ISO 7096 input spectral classes EM1..EM9 as Gaussian random floor acceleration.

G(f) = Gp |HP(f) LP(f)|^2 with Butterworth sections (order, corner Hz), as in the ISVR
HVLab toolbox; nominal band r.m.s. [m/s^2] over 0.89-11.22 Hz (EM5 to 17.78 Hz).
"""

from __future__ import annotations

import itertools
import math
from typing import ClassVar

import numpy as np
from scipy import integrate, signal

from seat_common.settings import load_specs
from seat_common.validation import positive_number as _positive

from .base import integer
from .common import SEED
from .noise import ShapedNoise
from .registry import register

_BAND_HZ = (0.89, 11.22)  # the nominal band of every class but EM5


def _em(hp_order, hp_fc_hz, lp_order, lp_fc_hz, gp, band_rms_mps2, band_hz=_BAND_HZ) -> dict:
    """One class: Butterworth high- and low-pass (order, corner [Hz]), Gp [(m/s^2)^2/Hz] and
    the nominal r.m.s. [m/s^2] over its band [Hz].
    """
    return {
        "hp_order": hp_order,
        "hp_fc_hz": hp_fc_hz,
        "lp_order": lp_order,
        "lp_fc_hz": lp_fc_hz,
        "gp": gp,
        "band_rms_mps2": band_rms_mps2,
        "band_hz": band_hz,
    }


ISO7096_CLASSES: dict[str, dict] = {
    #          HP order, fc  LP order, fc  Gp    band r.m.s.
    "EM1": _em(4, 1.5,       4, 2.5,       2.82, 1.71),
    "EM2": _em(4, 1.5,       4, 3.0,       2.72, 2.05),
    "EM3": _em(4, 1.5,       4, 3.0,       1.93, 1.73),
    "EM4": _em(4, 1.5,       4, 3.0,       0.60, 0.96),
    "EM5": _em(4, 1.5,       1, 3.5,       1.11, 1.94, band_hz=(0.89, 17.78)),
    "EM6": _em(2, 6.5,       2, 9.0,       0.79, 1.65),
    # EM7: its own spectrum integrates to about 2.26 m/s^2, not the nominal 2.36.
    "EM7": _em(8, 3.0,       8, 3.5,       9.25, 2.36),
    "EM8": _em(4, 3.0,       2, 3.0,       1.45, 1.05),
    "EM9": _em(4, 3.5,       2, 4.0,       2.10, 1.63),
}  # fmt: skip

EM_CLASS = load_specs(
    "seat_sim.excitations", "iso7096.yaml", {"em_class": {"choices": tuple(ISO7096_CLASSES)}}
)["em_class"]


def _em_class(em_class) -> tuple[str, dict]:
    key = em_class.strip().upper() if isinstance(em_class, str) else None
    if key not in ISO7096_CLASSES:
        raise ValueError(
            f"unknown ISO 7096 class {em_class!r}: choose one of {', '.join(ISO7096_CLASSES)}"
        )
    return key, ISO7096_CLASSES[key]


def iso7096_target_psd(em_class: str, f) -> np.ndarray:
    """Target one-sided acceleration PSD [(m/s^2)^2/Hz] of an ISO 7096 class at ``f`` [Hz]:
    Gp |HP|^2 |LP|^2, |HP|^2 = r^(2n)/(1 + r^(2n)), r = f/fc_hp; |LP|^2 = 1/(1 + (f/fc_lp)^(2m)).
    """
    _, c = _em_class(em_class)
    f = np.abs(np.asarray(f, dtype=float))
    r_hp = (f / c["hp_fc_hz"]) ** (2 * c["hp_order"])
    r_lp = (f / c["lp_fc_hz"]) ** (2 * c["lp_order"])
    return c["gp"] * r_hp / (1.0 + r_hp) / (1.0 + r_lp)


def iso7096_band_rms(em_class: str) -> float:
    """Nominal band r.m.s. [m/s^2] of a class from the table (band in ``ISO7096_CLASSES``)."""
    return float(_em_class(em_class)[1]["band_rms_mps2"])


def iso7096_spectrum_rms(em_class: str, band_hz: tuple[float, float] | None = None) -> float:
    """r.m.s. [m/s^2] of the class's own target spectrum, sqrt(integral of G over a band).

    ``band_hz`` defaults to the class band; ``(0, math.inf)`` is the whole spectrum. This is
    what :class:`Iso7096Em` generates; it differs from the nominal :func:`iso7096_band_rms`
    for EM7 (2.26 vs 2.36) and EM6 (1.42 vs 1.65 over 0.89-11.22 Hz; 1.65 is its integral
    over 0.89-17.78 Hz).
    """
    key, c = _em_class(em_class)
    lo, hi = c["band_hz"] if band_hz is None else band_hz
    lo, hi = float(lo), float(hi)
    if not (lo >= 0.0 and hi > lo):
        raise ValueError(f"band_hz must be (low, high) with 0 <= low < high, got {band_hz!r}")
    # Split at the corners so quad sees the knees; above 1 kHz only a negligible tail is left.
    top = min(hi, 1.0e3)
    pts = sorted({lo, top} | {fc for fc in (c["hp_fc_hz"], c["lp_fc_hz"]) if lo < fc < top})
    total = 0.0
    for a, b in itertools.pairwise(pts):
        total += integrate.quad(lambda f: float(iso7096_target_psd(key, f)), a, b, limit=200)[0]
    if hi > top:
        total += integrate.quad(lambda f: float(iso7096_target_psd(key, f)), top, hi, limit=200)[0]
    return math.sqrt(total)


# Internal shaping rate for the EM classes: with a plain bilinear design at fs = 200 Hz the
# realised PSD of EM5 (first-order low-pass) is about 5 % low at 17.78 Hz and EM6 about 14 %
# off near 40 Hz; at >= 1 kHz every class is within 0.3 % over its band.
_EM_MIN_INTERNAL_FS = 1000.0


@register
class Iso7096Em(ShapedNoise):
    """ISO 7096 class EM1..EM9 (case-insensitive ``em_class``) as Gaussian random floor
    acceleration of one-sided PSD :func:`iso7096_target_psd`.

    White noise of variance Gp fs_i / 2 through the class's Butterworth high- and low-pass at
    fs_i = m fs >= 1 kHz (``oversample`` m, None: the smallest m giving 1 kHz; bilinear
    warping drifts by several % at 200 Hz), then an 8th-order anti-alias low-pass at 0.4 fs
    and every m-th sample; :meth:`realised_psd` is the exact PSD of the stream. fs must be
    at least 4x the upper band edge (44.9 Hz; EM5 71.1 Hz). duration_s [s], inf (default)
    endless; seed (None: fresh entropy, kept in ``.seed``). The table's nominal band r.m.s.
    (``nominal_band_rms_mps2``) differs from the generated one (``spectrum_band_rms_mps2``)
    for EM6 and EM7.
    """

    name = "em"
    position = 50
    summary = "ISO 7096 class"
    run_settings = (EM_CLASS, SEED)
    defaults: ClassVar[dict] = {"em_class": "EM1"}

    def __init__(
        self,
        fs: float,
        em_class: str,
        duration_s: float = math.inf,
        seed: int | None = 0,
        oversample: int | None = None,
    ) -> None:
        fs_v = _positive("fs", fs)
        self.em_class, c = _em_class(em_class)
        self.band_hz = tuple(c["band_hz"])
        if fs_v < 4.0 * self.band_hz[1]:
            # The anti-alias corner 0.4 fs must clear the band edge by a margin.
            raise ValueError(
                f"{self.em_class} needs fs >= {4.0 * self.band_hz[1]:g} Hz (4x its upper band "
                f"edge {self.band_hz[1]:g} Hz), got {fs_v:g} Hz"
            )
        if oversample is None:
            m = max(1, math.ceil(_EM_MIN_INTERNAL_FS / fs_v - 1e-9))
        else:
            m = integer("oversample", oversample, 1, 64)
        self.oversample = m
        self.internal_fs = m * fs_v
        sos = np.vstack([
            signal.butter(c["hp_order"], c["hp_fc_hz"], "highpass", fs=self.internal_fs,
                          output="sos"),
            signal.butter(c["lp_order"], c["lp_fc_hz"], "lowpass", fs=self.internal_fs,
                          output="sos"),
        ])  # fmt: skip
        aa = None
        if m > 1:
            aa = signal.butter(8, 0.4 * fs_v, "lowpass", fs=self.internal_fs, output="sos")
        self.gp = float(c["gp"])
        sigma = math.sqrt(self.gp * self.internal_fs / 2.0)
        super().__init__(fs_v, duration_s, seed, sos, sigma, oversample=m, aa_sos=aa)
        self.nominal_band_rms_mps2 = float(c["band_rms_mps2"])
        self.spectrum_band_rms_mps2 = iso7096_spectrum_rms(self.em_class)

    @classmethod
    def arguments(cls, settings, fs):
        key, c = _em_class(settings["em_class"])
        if fs < 4.0 * c["band_hz"][1]:
            raise ValueError(
                f"em_class {key} needs rate >= {4.0 * c['band_hz'][1]:g} Hz (4x its upper band "
                f"edge {c['band_hz'][1]:g} Hz), got {fs:g} Hz"
            )
        return {"em_class": key, "seed": settings["seed"]}

    def realised_psd(self, f) -> np.ndarray:
        """Exact one-sided PSD [(m/s^2)^2/Hz] of the generated stream at ``f`` [Hz], 0..fs/2.

        Decimation by m folds the internal PSD: G_out(f) = sum_{k<m} Gp |H(f + k fs)|^2, H
        the internal shaping (and anti-alias) response at fs_i.
        """
        f = np.asarray(f, dtype=float)
        total = np.zeros(f.shape)
        for k in range(self.oversample):
            fk = (f + k * self.fs).ravel()
            _, h = signal.sosfreqz(self._sos, worN=fk, fs=self.internal_fs)
            if self._aa_sos is not None:
                _, h_aa = signal.sosfreqz(self._aa_sos, worN=fk, fs=self.internal_fs)
                h = h * h_aa
            total += (self.gp * np.abs(h) ** 2).reshape(f.shape)
        return total
