"""Virtual test rig: run the paper's test protocols on the model and read TR and f.

- `sine_dwell_transmissibility`: settled sine dwells (Table 1 protocol: 5 mm, 1-10 Hz),
  r.m.s. ratio of cushion to floor acceleration over the settled part.
- `sweep_transmissibility`: the rig sweep (Table 2 protocol: 0.5-20 Hz at 2 m/s^2 r.m.s.),
  read with whole-record spectra H1 = sum(Y X*) / sum(|X|^2) over narrow frequency bands
  (NOTES.md: whole-record ratios stay within ~1 % on sweeps where Welch segments leak).
- `peak_of_curve`: resonance frequency and peak TR with a quadratic fit over several bins
  (heavily damped seats have flat peaks: NOTES.md).
For the linear friction modes `exact_peak` gives the same numbers from H(f) directly; for
the friction model (the default) linearisation.sine_response / sine_peak is the fast
counterpart (harmonic balance), checked against these read-outs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import excitations, model
from .params import SeatParams


@dataclass
class TransmissibilityCurve:
    frequency_hz: np.ndarray
    magnitude: np.ndarray


def sine_dwell_transmissibility(
    params: SeatParams,
    frequencies_hz,
    amplitude_m: float,
    fs: float = 400.0,
    settle_s: float = 8.0,
    measure_s: float = 4.0,
    friction: str | None = None,
) -> np.ndarray:
    """TR at each frequency from a settled sine dwell of floor displacement amplitude."""
    mode = friction or params.friction
    out = []
    for f in np.atleast_1d(frequencies_hz):
        if mode in model.LINEAR_MODES:
            out.append(abs(complex(model.frequency_response(params, f, mode))))
            continue
        # whole cycles in the measured window keep the r.m.s. exact
        cycles = max(1, round(measure_s * f))
        n_meas = int(round(cycles / f * fs))
        n_settle = int(round(settle_s * fs))
        exc = excitations.SineDwell(fs, frequency_hz=float(f), amplitude_m=amplitude_m)
        u, _ = exc.generate(n_settle + n_meas)
        res = model.simulate(params, u, fs, mode)
        seat = res.cushion_acceleration[n_settle:]
        floor = u[n_settle:]
        out.append(float(np.sqrt(np.mean(seat**2) / np.mean(floor**2))))
    return np.array(out)


def spectral_ratio(
    floor: np.ndarray,
    seat: np.ndarray,
    fs: float,
    resolution_hz: float = 0.05,
    f_low: float = 0.3,
    f_high: float = 25.0,
) -> TransmissibilityCurve:
    """|H1| from whole-record spectra, averaged over bands of `resolution_hz`."""
    floor = np.asarray(floor, float) - np.mean(floor)
    seat = np.asarray(seat, float) - np.mean(seat)
    X = np.fft.rfft(floor)
    Y = np.fft.rfft(seat)
    f = np.fft.rfftfreq(len(floor), 1.0 / fs)
    edges = np.arange(f_low, f_high + resolution_hz, resolution_hz)
    idx = np.digitize(f, edges) - 1
    ok = (idx >= 0) & (idx < len(edges) - 1)
    gxy = np.bincount(
        idx[ok], weights=(Y * np.conj(X)).real[ok], minlength=len(edges) - 1
    ) + 1j * np.bincount(idx[ok], weights=(Y * np.conj(X)).imag[ok], minlength=len(edges) - 1)
    gxx = np.bincount(idx[ok], weights=np.abs(X[ok]) ** 2, minlength=len(edges) - 1)
    fc = np.bincount(idx[ok], weights=f[ok], minlength=len(edges) - 1)
    cnt = np.bincount(idx[ok], minlength=len(edges) - 1)
    good = (cnt > 0) & (gxx > 0)
    return TransmissibilityCurve(fc[good] / cnt[good], np.abs(gxy[good] / gxx[good]))


def peak_of_curve(
    curve: TransmissibilityCurve, f_low: float = 0.5, f_high: float = 20.0, half_width: int = 3
) -> tuple[float, float]:
    """(f_peak, TR_peak): quadratic least-squares fit over 2*half_width+1 points at the max."""
    sel = (curve.frequency_hz >= f_low) & (curve.frequency_hz <= f_high)
    f, m = curve.frequency_hz[sel], curve.magnitude[sel]
    if len(f) < 3:
        raise ValueError("too few points in the search band to locate a peak")
    i = int(np.argmax(m))
    lo, hi = max(0, i - half_width), min(len(f), i + half_width + 1)
    if hi - lo < 3 or i in (0, len(f) - 1):
        return float(f[i]), float(m[i])
    a, b, c = np.polyfit(f[lo:hi] - f[i], m[lo:hi], 2)
    if a >= 0:
        return float(f[i]), float(m[i])
    df = float(np.clip(-b / (2 * a), f[lo] - f[i], f[hi - 1] - f[i]))
    return float(f[i] + df), float(a * df**2 + b * df + c)


def sweep_transmissibility(
    params: SeatParams,
    friction: str | None = None,
    fs: float = 200.0,
    f_start: float = 0.5,
    f_end: float = 20.0,
    rms_mps2: float = 2.0,
    duration_s: float = 120.0,
    resolution_hz: float = 0.05,
):
    """Run the rig sweep through the model; return (curve, f_peak, tr_peak)."""
    exc = excitations.RmsSweep(
        fs, f_start_hz=f_start, f_end_hz=f_end, rms_mps2=rms_mps2, duration_s=duration_s
    )
    u, _ = exc.generate(int(round(duration_s * fs)))
    res = model.simulate(params, u, fs, friction)
    curve = spectral_ratio(
        u, res.cushion_acceleration, fs, resolution_hz, f_low=max(0.05, f_start * 0.8), f_high=f_end
    )
    f_pk, tr_pk = peak_of_curve(curve, f_start, f_end)
    return curve, f_pk, tr_pk


def exact_peak(
    params: SeatParams, f_low: float = 0.5, f_high: float = 20.0, friction: str | None = None
) -> tuple[float, float]:
    """(f_peak, TR_peak) of the exact cushion response (linear modes)."""
    return model.resonance(params, f_low, f_high, friction)
