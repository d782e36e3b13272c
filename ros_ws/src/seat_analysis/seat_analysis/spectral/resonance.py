"""Resonance frequency and peak transmissibility (sub-bin, single-mode rational fit) and |H1|
at report frequencies (docs/analysis.md, Resonance and peak).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy import optimize

from seat_common.validation import positive_number as _positive
from seat_common.validation import real_number as _real

from .spectrum import Spectrum, check_band


def f_mag(spectrum_or_f_mag):
    """(f, |H|, weights) from a Spectrum or an (f, magnitude) pair."""
    if isinstance(spectrum_or_f_mag, Spectrum):
        s = spectrum_or_f_mag
        f, mag = np.asarray(s.frequency_hz, float), np.asarray(s.magnitude, float)
        # weights ~ 1 / random error of |H1|: sqrt(2 n gamma^2 / (1 - gamma^2)) (Bendat-Piersol)
        g = np.clip(np.nan_to_num(s.coherence, nan=0.0), 0.0, 0.9999)
        w = np.sqrt(g / (1.0 - g))
        return f, mag, w
    try:
        f, mag = spectrum_or_f_mag
    except (TypeError, ValueError):
        raise ValueError("expected a Spectrum or an (frequency_hz, magnitude) pair") from None
    f = np.asarray(f, dtype=float)
    mag = np.abs(np.asarray(mag))
    if f.ndim != 1 or f.shape != mag.shape:
        raise ValueError("frequency_hz and magnitude must be 1-D of the same length")
    if f.size > 1 and np.any(np.diff(f) <= 0):
        raise ValueError("frequency_hz must increase strictly")
    return f, mag.astype(float), np.ones_like(f)


def _rational_peak(f, mag, w, fc):
    """Fit |H|^2 ~ (a0 + a1 u)/(1 + b1 u + b2 u^2), u = (f/fc)^2 (exact for a single-mass
    base-excited system) by weighted least squares on |H| (linearised start,
    then Gauss-Newton via scipy.optimize.least_squares); return (f_peak, peak) of the fit
    or None if the fit has no interior maximum with a positive denominator.
    """
    u = (f / fc) ** 2
    g = mag**2
    A = np.column_stack([np.ones_like(u), u, -g * u, -g * u * u]) * (w / g)[:, None]
    c0, *_ = np.linalg.lstsq(A, w, rcond=None)

    def model(c, uu):
        return (c[0] + c[1] * uu) / (1.0 + c[2] * uu + c[3] * uu * uu)

    def resid(c):
        v = model(c, u)
        return w * (np.sqrt(np.abs(v)) - mag) / mag

    try:
        c = optimize.least_squares(resid, c0, method="lm", max_nfev=200).x
    except (ValueError, np.linalg.LinAlgError):
        return None
    uu = np.linspace(u.min(), u.max(), 4001)
    den = 1.0 + c[2] * uu + c[3] * uu * uu
    if np.any(den <= 0.0):
        return None
    v = model(c, uu)
    j = int(np.argmax(v))
    if j == 0 or j == uu.size - 1 or not np.isfinite(v[j]) or v[j] <= 0:
        return None
    # refine the maximum of the smooth fitted curve
    r = optimize.minimize_scalar(
        lambda q: -model(c, q),
        bounds=(uu[j - 1], uu[j + 1]),
        method="bounded",
        options={"xatol": 1e-10},
    )
    return fc * math.sqrt(r.x), math.sqrt(-r.fun)


def _quadratic_peak(f, mag, w):
    c = np.polyfit(f, mag, 2, w=w)
    if c[0] >= 0:
        return None
    fp = -c[1] / (2 * c[0])
    if not f.min() <= fp <= f.max():
        return None
    return float(fp), float(np.polyval(c, fp))


def _recentred_fit(f, mag, w, fc: float, frac: float, fit_bins):
    """The rational fit around fc, then once more around its peak; None if it fails."""
    out = None
    for _ in range(2):
        if fit_bins is not None:
            j = int(np.argmin(np.abs(f - fc)))
            sel = slice(max(0, j - fit_bins), j + fit_bins + 1)
            ff, mm, ww = f[sel], mag[sel], w[sel]
        else:
            s = np.abs(f - fc) <= frac * fc
            ff, mm, ww = f[s], mag[s], w[s]
        if ff.size < 5 or not np.any(ww > 0):
            break
        fit = _rational_peak(ff, mm, ww, fc)
        if fit is None:
            break
        out = fit
        if abs(fit[0] - fc) < 1e-6 * fc:
            break
        fc = fit[0]
    return out


def resonance(
    spectrum_or_f_mag,
    band=(0.5, 20.0),
    fit_fraction: float = 0.5,
    fit_bins: int | None = None,
    min_coherence: float = 0.0,
) -> tuple[float, float]:
    """Resonance frequency [Hz] and peak transmissibility [1] of |H1| in ``band`` [Hz].

    Sub-bin: the flat peak of a heavily damped seat is not the argmax. |H|^2 over the bins
    within +-``fit_fraction`` x f of the argmax (or +-``fit_bins`` bins) is fitted by the
    single-mode rational form (a0 + a1 u)/(1 + b1 u + b2 u^2), u = f^2 (exact for a
    base-excited single mass), coherence-weighted when a Spectrum is given, re-centred on
    the fitted peak once; else a weighted quadratic over +-20 %, else the largest bin.
    Accuracy in docs/analysis.md.
    Bins below ``min_coherence`` are left out. No finite data in band -> (nan, nan).
    """
    f, mag, w = f_mag(spectrum_or_f_mag)
    lo, hi = check_band(band)
    frac = _positive("fit_fraction", fit_fraction)
    if fit_bins is not None and (
        isinstance(fit_bins, bool) or not isinstance(fit_bins, int) or fit_bins < 2
    ):
        raise ValueError(f"fit_bins must be an integer >= 2, got {fit_bins!r}")
    mc = _real("min_coherence", min_coherence)
    keep = (f >= lo) & (f <= hi) & np.isfinite(mag) & (mag > 0)
    if isinstance(spectrum_or_f_mag, Spectrum) and mc > 0:
        keep &= np.nan_to_num(spectrum_or_f_mag.coherence, nan=0.0) >= mc
    if isinstance(spectrum_or_f_mag, Spectrum) and not np.any(w[keep] > 0):
        w = np.ones_like(w)
    if not np.any(keep):
        return math.nan, math.nan
    f, mag, w = f[keep], mag[keep], w[keep]
    i = int(np.argmax(mag))
    if i == 0 or i == f.size - 1:
        return float(f[i]), float(mag[i])  # at the band edge: no interior peak
    out = _recentred_fit(f, mag, w, float(f[i]), frac, fit_bins)
    if out is None:
        s = np.abs(f - f[i]) <= 0.2 * f[i]
        if np.count_nonzero(s) >= 3:
            out = _quadratic_peak(f[s], mag[s], w[s] if np.any(w[s] > 0) else None)
    if out is None:
        out = (float(f[i]), float(mag[i]))
    return float(out[0]), float(out[1])


class TransmissibilityPoints(NamedTuple):
    """|H1| [1], phase [rad] and coherence interpolated at requested frequencies [Hz]."""

    frequency_hz: np.ndarray
    magnitude: np.ndarray
    phase_rad: np.ndarray
    coherence: np.ndarray


def transmissibility_at(spectrum: Spectrum, frequencies_hz) -> TransmissibilityPoints:
    """|H1|, phase (unwrapped, then linear interpolation) and coherence at ``frequencies_hz``
    [Hz], linearly interpolated between bins (error ~ df^2 |H''| / 8, < 1e-3 at 0.05 Hz for
    seats), for a Table-1 style report. Frequencies must lie inside the spectrum's grid.
    """
    if not isinstance(spectrum, Spectrum):
        raise ValueError("transmissibility_at needs a Spectrum")
    q = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
    if q.ndim != 1 or not np.all(np.isfinite(q)):
        raise ValueError("frequencies_hz must be finite numbers")
    f = spectrum.frequency_hz
    if q.size and (q.min() < f[0] or q.max() > f[-1]):
        raise ValueError(f"frequencies_hz must lie in [{f[0]:g}, {f[-1]:g}] Hz")
    ph = spectrum.phase_rad.copy()
    good = np.isfinite(ph)
    ph[good] = np.unwrap(ph[good])
    return TransmissibilityPoints(
        q,
        np.interp(q, f, spectrum.magnitude),
        np.interp(q, f, ph),
        np.interp(q, f, spectrum.coherence),
    )
