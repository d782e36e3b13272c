"""A transmissibility estimate on a frequency grid (H1, H2, coherence from Gxx, Gyy, Gxy), and
the argument checks the spectral modules share.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seat_common.validation import real_number as _real


def check_band(band) -> tuple[float, float]:
    """(low, high) [Hz] of a band, 0 <= low < high; ValueError otherwise."""
    try:
        lo, hi = band
    except (TypeError, ValueError):
        raise ValueError(f"band must be (low_hz, high_hz), got {band!r}") from None
    lo, hi = _real("band low", lo), _real("band high", hi)
    if not 0.0 <= lo < hi:
        raise ValueError(f"band must satisfy 0 <= low < high, got {band!r}")
    return lo, hi


def as_block(name: str, value) -> np.ndarray:
    """A finite 1-D float array (a scalar becomes one sample); ValueError otherwise."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 1-D array of numbers") from None
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or Inf")
    return a


def spectra_to_h(gxx, gyy, gxy):
    """H1, H2, coherence from one-sided spectra; bins without input (or output) power,
    and NaN spectra (no data yet), give NaN.
    """
    gxx = np.asarray(gxx, dtype=float)
    gyy = np.asarray(gyy, dtype=float)
    gxy = np.asarray(gxy, dtype=complex)
    ok_x, ok_y = gxx > 0.0, gyy > 0.0
    ok_h2 = ok_y & (np.abs(gxy) > 0.0)
    ok_c = ok_x & ok_y
    h1 = np.full(gxx.shape, np.nan + 0j)
    h2 = np.full(gxx.shape, np.nan + 0j)
    coh = np.full(gxx.shape, np.nan)
    h1[ok_x] = gxy[ok_x] / gxx[ok_x]
    h2[ok_h2] = gyy[ok_h2] / np.conj(gxy[ok_h2])  # H2 = Gyy / Gyx, Gyx = conj(Gxy)
    # Cauchy-Schwarz bounds it by 1; rounding may exceed that by an ulp
    coh[ok_c] = np.minimum(np.abs(gxy[ok_c]) ** 2 / (gxx[ok_c] * gyy[ok_c]), 1.0)
    return h1, h2, coh


@dataclass(frozen=True, eq=False)
class Spectrum:
    """A transmissibility estimate on the grid ``frequency_hz = k df_hz``, k = 0..K-1.

    Attributes
    ----------
    frequency_hz : (K,) bin centres [Hz].
    h1, h2 : (K,) complex H1 = Gxy/Gxx and H2 = Gyy/Gyx [1] (NaN where undefined).
    coherence : (K,) |Gxy|^2 / (Gxx Gyy) [1] (NaN where undefined).
    gxx, gyy : (K,) one-sided auto spectral densities [(m/s^2)^2/Hz], as ``scipy.signal.welch``.
    gxy : (K,) complex one-sided cross density, as ``scipy.signal.csd(x, y)`` = E[conj(X) Y].
    magnitude : (K,) |H1| [1].  phase_rad : (K,) angle(H1) [rad] (output lag is negative).
    n_segments : Welch segments averaged (1 for a whole-record estimate, 0 before any data).
    n_effective : equivalent number of independent averages (exponential: (sum w)^2/sum w^2;
        whole record: clip(T df_hz, 1, M)).
    method : "welch" or "whole_record".
    excitation : "sweep", "random", "sine" (hints), "narrowband" (detected tonal, not moving)
        or "unknown": what the estimator believed when the result was taken.
    fs : sample rate [Hz].  df_hz : bin spacing [Hz].  duration_s : signal used [s].

    The DC bin is not meaningful after detrending (its Gxx is ~0).
    """

    frequency_hz: np.ndarray
    h1: np.ndarray
    h2: np.ndarray
    coherence: np.ndarray
    gxx: np.ndarray
    gyy: np.ndarray
    gxy: np.ndarray
    magnitude: np.ndarray
    phase_rad: np.ndarray
    n_segments: int
    n_effective: float
    method: str
    excitation: str = "unknown"
    fs: float = math.nan
    df_hz: float = math.nan
    duration_s: float = 0.0

    @classmethod
    def from_spectra(
        cls,
        frequency_hz,
        gxx,
        gyy,
        gxy,
        n_segments: int = 1,
        n_effective: float | None = None,
        method: str = "welch",
        **meta,
    ) -> Spectrum:
        """Build a Spectrum (H1, H2, coherence, magnitude, phase) from Gxx, Gyy, Gxy."""
        f = np.asarray(frequency_hz, dtype=float)
        gxx = np.asarray(gxx, dtype=float)
        gyy = np.asarray(gyy, dtype=float)
        gxy = np.asarray(gxy, dtype=complex)
        if not (f.ndim == 1 and f.shape == gxx.shape == gyy.shape == gxy.shape):
            raise ValueError("frequency_hz, gxx, gyy and gxy must be 1-D of the same length")
        h1, h2, coh = spectra_to_h(gxx, gyy, gxy)
        return cls(
            f,
            h1,
            h2,
            coh,
            gxx,
            gyy,
            gxy,
            np.abs(h1),
            np.angle(h1),
            int(n_segments),
            float(n_segments if n_effective is None else n_effective),
            method,
            **meta,
        )

    def low_coherence_mask(self, threshold: float = 0.8) -> np.ndarray:
        """True where coherence < threshold or undefined: such bins are FLAGGED (unreliable,
        e.g. output noise or no input power there), they are still present in the arrays.
        """
        t = _real("threshold", threshold)
        if not 0.0 <= t <= 1.0:
            raise ValueError(f"threshold must be in [0, 1], got {threshold!r}")
        return ~(self.coherence >= t)

    def rows(self) -> np.ndarray:
        """(4, K) array with rows frequency_hz, magnitude, phase_rad, coherence: the layout of
        the ``transmissibility`` Float64MultiArray (INTERFACES.md).
        """
        return np.vstack([self.frequency_hz, self.magnitude, self.phase_rad, self.coherence])


def onesided_scale(nperseg: int, n_bins: int, norm: float) -> np.ndarray:
    """Density scale 1/norm per bin, doubled except DC and (even nperseg) Nyquist, as scipy."""
    s = np.full(n_bins, 2.0 / norm)
    s[0] = 1.0 / norm
    if nperseg % 2 == 0 and n_bins == nperseg // 2 + 1:
        s[-1] = 1.0 / norm
    return s
