"""Floor (base) excitations for the seat model.

Pure numpy/scipy: no ROS import. Every excitation is a deterministic, chunkable stream of
floor ACCELERATION in m/s^2 sampled at ``fs`` Hz; sample ``k`` is at time ``k / fs`` s from
the start. ``generate(a)`` followed by ``generate(b)`` returns exactly the samples of
``generate(a + b)``, and ``reset()`` restarts the stream (random kinds replay the same seed).

Kinds (``make_excitation`` names in brackets):

* :class:`SineDwell` ["sine"]: floor displacement ``X sin(2 pi f t)``, optional STEP5 ramp-in.
* :class:`AdamsSweep` ["sweep"]: the ADAMS ``SWEEP(x, a, x0, f0, x1, f1, dx)`` function as a
  floor motion (displacement by default), differentiated analytically; :func:`paper_sweep` is
  the paper's ``sweep(time, 5.0, 0.0, 0.1, 20.0, 20.0, 0.01)``.
* :class:`RmsSweep` ["rms_sweep"]: the rig protocol, constant acceleration r.m.s. sine sweep
  (default 0.5-20 Hz at 2 m/s^2 r.m.s., paper Section 4.2).
* :class:`Iso7096Em` ["em"]: ISO 7096 input spectral classes EM1..EM9 (Gaussian random).
* :class:`BandLimitedRandom` ["random"]: Gaussian random, flat PSD between two band edges.
* :class:`ReplayExcitation` ["replay"]: a recorded floor acceleration, resampled, DC removed.

After ``duration_s`` a finite stream is silent: acceleration 0 and frequency NaN (a looping
replay is the exception). The instantaneous frequency returned next to each sample is NaN
where it is not defined (random and replayed inputs).

Formulas are cited from ``NOTES.md`` (reading notes on Hu et al., Appl. Sci. 2025, 15, 5817,
and the standards it uses).
"""

from __future__ import annotations

import inspect
import math
from abc import ABC, abstractmethod
from fractions import Fraction

import numpy as np
from scipy import integrate, signal
from scipy.interpolate import CubicSpline

from seat_common.validation import nonnegative_number as _nonnegative
from seat_common.validation import positive_number as _positive
from seat_common.validation import real_number as _real

__all__ = [
    "EXCITATION_DEFAULTS",
    "EXCITATION_KINDS",
    "ISO7096_BAND_HZ",
    "ISO7096_CLASSES",
    "PAPER_SWEEP_ARGS",
    "AdamsSweep",
    "BandLimitedRandom",
    "Excitation",
    "Iso7096Em",
    "ReplayExcitation",
    "RmsSweep",
    "SineDwell",
    "adams_sweep",
    "adams_sweep_derivatives",
    "adams_sweep_phase",
    "iso7096_band_rms",
    "iso7096_spectrum_rms",
    "iso7096_target_psd",
    "make_excitation",
    "paper_sweep",
    "sos_noise_gain",
    "step5",
    "step5_derivatives",
]


# --------------------------------------------------------------------------- validation


def _duration(value) -> float:
    """A duration in s: > 0, finite or ``math.inf`` (endless)."""
    if isinstance(value, bool):
        raise ValueError(f"duration_s must be a number, got {value!r}")
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"duration_s must be a number, got {value!r}") from None
    if math.isnan(out) or out <= 0.0:
        raise ValueError(f"duration_s must be > 0 (or inf for endless), got {value!r}")
    return out


def _integer(name: str, value, low: int, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    out = int(value)
    if out < low or (high is not None and out > high):
        rng = f">= {low}" if high is None else f"in {low}..{high}"
        raise ValueError(f"{name} must be {rng}, got {value!r}")
    return out


def _below_nyquist(name: str, freq_hz: float, fs: float) -> None:
    if freq_hz >= fs / 2.0:
        raise ValueError(
            f"{name} = {freq_hz:g} Hz is not below the Nyquist frequency {fs / 2.0:g} Hz "
            f"(fs = {fs:g} Hz)"
        )


def _seed(value) -> int:
    """Seed for ``numpy.random.default_rng``: an int >= 0, or None for fresh entropy that is
    then kept, so ``reset()`` still replays the same stream."""
    if value is None:
        return int(np.random.SeedSequence().entropy)
    return _integer("seed", value, 0)


# --------------------------------------------------------------------------- base class


class Excitation(ABC):
    """A deterministic, chunkable stream of floor acceleration.

    Subclasses implement ``_block(k0, n)``: the acceleration [m/s^2] and instantaneous
    frequency [Hz] (NaN where undefined) of samples ``k0 .. k0+n-1``, which are always inside
    the active part of the stream and requested in order.

    Attributes
    ----------
    name : str
        The kind, as accepted by :func:`make_excitation`.
    displacement_known : bool
        True where the excitation is defined as a floor displacement; those classes also
        offer ``kinematics_at(t) -> (displacement_m, velocity_mps, acceleration_mps2)``.
    """

    name: str = "excitation"
    displacement_known: bool = False

    def __init__(self, fs: float, duration_s: float) -> None:
        self._fs = _positive("fs", fs)
        self._duration_s = _duration(duration_s)
        if math.isinf(self._duration_s):
            self._n_samples: int | None = None
        else:
            self._n_samples = max(1, round(self._duration_s * self._fs))
        self._silent_after_end = True
        self._k = 0

    # -- public properties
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
    def time_s(self) -> float:
        """Time of the next sample [s]."""
        return self._k / self._fs

    @property
    def finished(self) -> bool:
        """True once the stream is past its end (it then returns zeros)."""
        return self._silent_after_end and self._n_samples is not None and self._k >= self._n_samples

    # -- stream
    def generate(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Return the next ``n`` samples.

        Returns
        -------
        acceleration_mps2 : ndarray, shape (n,)
            Floor acceleration [m/s^2]; 0 after the end of a finite stream.
        frequency_hz : ndarray, shape (n,)
            Instantaneous excitation frequency [Hz]; NaN where undefined.
        """
        n = _integer("n", n, 0)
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


# --------------------------------------------------------------------------- ADAMS helpers


def step5_derivatives(x, x0: float, h0: float, x1: float, h1: float):
    """ADAMS ``STEP5(x, x0, h0, x1, h1)`` and its first two derivatives with respect to x.

    STEP5 = h0 + dh L^3 (10 - 15 L + 6 L^2), dh = h1 - h0, L = (x - x0)/(x1 - x0) clipped to
    [0, 1] (NOTES.md, ADAMS SWEEP). Its first and second derivatives vanish at both ends.

    Returns
    -------
    (h, dh_dx, d2h_dx2) : ndarrays shaped like ``x``.
    """
    if not x1 > x0:
        raise ValueError(f"STEP5 needs x1 > x0, got x0={x0!r}, x1={x1!r}")
    width = x1 - x0
    dh = h1 - h0
    lam = np.clip((np.asarray(x, dtype=float) - x0) / width, 0.0, 1.0)
    h = h0 + dh * lam**3 * (10.0 - 15.0 * lam + 6.0 * lam**2)
    d1 = dh * 30.0 * lam**2 * (1.0 - lam) ** 2 / width
    d2 = dh * 60.0 * lam * (1.0 - lam) * (1.0 - 2.0 * lam) / width**2
    return h, d1, d2


def step5(x, x0: float, h0: float, x1: float, h1: float):
    """ADAMS ``STEP5(x, x0, h0, x1, h1)``, vectorised (see :func:`step5_derivatives`)."""
    return step5_derivatives(x, x0, h0, x1, h1)[0]


def adams_sweep_phase(x, x0: float, f0: float, x1: float, f1: float):
    """Phase of ADAMS SWEEP in cycles and its derivatives with respect to x.

    Piecewise phase from NOTES.md (continuous with continuous slope at x0 and x1)::

        phi = f0 x                                                     x <= x0
        phi = f0 (x-x0) + (f1-f0)/(2 (x1-x0)) (x-x0)^2 + f0 x0          x0 < x < x1
        phi = f1 x - (f1-f0)(x1+x0)/2                                  x >= x1

    Returns
    -------
    (phi, dphi_dx, d2phi_dx2) : cycles, instantaneous frequency (cycles per unit of x, i.e. Hz
    when x is time) and its rate (Hz/s).
    """
    if not x1 > x0:
        raise ValueError(f"SWEEP needs x1 > x0, got x0={x0!r}, x1={x1!r}")
    x = np.asarray(x, dtype=float)
    rate = (f1 - f0) / (x1 - x0)
    u = x - x0
    before = x <= x0
    after = x >= x1
    phi = np.where(
        before,
        f0 * x,
        np.where(after, f1 * x - (f1 - f0) * (x1 + x0) / 2.0, f0 * u + 0.5 * rate * u**2 + f0 * x0),
    )
    dphi = np.where(before, f0, np.where(after, f1, f0 + rate * u))
    d2phi = np.where(before | after, 0.0, rate)
    return phi, dphi, d2phi


def adams_sweep_derivatives(x, a: float, x0: float, f0: float, x1: float, f1: float, dx: float):
    """ADAMS ``SWEEP(x, a, x0, f0, x1, f1, dx)`` and its exact first and second x-derivatives.

    SWEEP = a r(x) sin(theta), r = STEP5(x, x0, 0, x0+dx, 1), theta = 2 pi phi(x)
    (NOTES.md). By the product rule, with theta' = 2 pi phi' and theta'' = 2 pi phi''::

        SWEEP'  = a [r' sin + r theta' cos]
        SWEEP'' = a [r'' sin + 2 r' theta' cos + r (theta'' cos - theta'^2 sin)]

    Returns
    -------
    (value, d_dx, d2_dx2) : ndarrays shaped like ``x``.
    """
    if not dx > 0:
        raise ValueError(f"SWEEP needs dx > 0, got {dx!r}")
    r, r1, r2 = step5_derivatives(x, x0, 0.0, x0 + dx, 1.0)
    phi, dphi, d2phi = adams_sweep_phase(x, x0, f0, x1, f1)
    theta = 2.0 * np.pi * np.mod(phi, 1.0)  # whole cycles removed: exact, keeps sin accurate
    w1 = 2.0 * np.pi * dphi
    w2 = 2.0 * np.pi * d2phi
    s, c = np.sin(theta), np.cos(theta)
    value = a * r * s
    d1 = a * (r1 * s + r * w1 * c)
    d2 = a * (r2 * s + 2.0 * r1 * w1 * c + r * (w2 * c - w1**2 * s))
    return value, d1, d2


def adams_sweep(x, a: float, x0: float, f0: float, x1: float, f1: float, dx: float):
    """The raw ADAMS ``SWEEP(x, a, x0, f0, x1, f1, dx)`` value, vectorised over ``x``.

    Constant amplitude ``a`` linear chirp from ``f0`` (at x0) to ``f1`` (at x1), faded in by
    a STEP5 ramp over ``dx`` starting at x0 (zero before x0); see NOTES.md.
    """
    return adams_sweep_derivatives(x, a, x0, f0, x1, f1, dx)[0]


# --------------------------------------------------------------------------- deterministic kinds


class SineDwell(Excitation):
    """Sinusoidal floor displacement ``X s(t) sin(2 pi f t)`` (a sine dwell).

    Parameters
    ----------
    fs : float
        Sample rate [Hz].
    frequency_hz : float
        Dwell frequency f [Hz], 0 < f < fs/2.
    amplitude_m : float
        Floor DISPLACEMENT amplitude X [m] (the paper's 5 mm is 0.005).
    duration_s : float
        Length [s]; ``math.inf`` (default) for endless.
    ramp_s : float
        Length [s] of a smooth amplitude ramp-in s(t) = STEP5(t, 0, 0, ramp_s, 1); 0 (default)
        means none, and the acceleration is exactly -(2 pi f)^2 X sin(2 pi f t).

    The acceleration is the exact second derivative of the displacement, ramp included, so
    floor velocity and displacement start at 0 when ``ramp_s > 0``.
    """

    name = "sine"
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
        _below_nyquist("frequency_hz", self.frequency_hz, self.fs)
        self.amplitude_m = _nonnegative("amplitude_m", amplitude_m)
        self.ramp_s = _nonnegative("ramp_s", ramp_s)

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


_SWEEP_QUANTITIES = ("displacement", "velocity", "acceleration")


class AdamsSweep(Excitation):
    """An ADAMS ``SWEEP(time, a, x0, f0, x1, f1, dx)`` used as a floor MOTION.

    Parameters
    ----------
    fs : float
        Sample rate [Hz].
    amplitude, x0, f0, x1, f1, dx :
        The SWEEP arguments with x = time: amplitude ``a`` in model units (see
        ``amplitude_unit_scale``), start time x0 [s] and frequency f0 [Hz], end time x1 [s]
        and frequency f1 [Hz], ramp-in length dx [s]. After x1 the SWEEP dwells at f1.
    quantity : {"displacement", "velocity", "acceleration"}
        What the SWEEP drives. An ADAMS MOTION is a displacement by default (NOTES.md), so the
        default makes the SWEEP the floor displacement and the output acceleration is its
        exact analytic second time derivative (:func:`adams_sweep_derivatives`).
    amplitude_unit_scale : float
        Factor from model units to SI: 1e-3 (default) reads ``a`` in mm (or mm/s, mm/s^2 for
        the other quantities), as in an ADAMS mm-kg-s model; use 1.0 for metres.
    duration_s : float or None
        Stream length [s]; None (default) ends at x1, the end of the sweep.

    The instantaneous frequency is d phi/d x (f0 before x0, f1 after x1).
    """

    name = "sweep"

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
        _below_nyquist("SWEEP frequency max(f0, f1)", max(self.f0, self.f1), self.fs)
        self.dx = _positive("dx", dx)
        if quantity not in _SWEEP_QUANTITIES:
            raise ValueError(
                f"quantity must be one of {', '.join(_SWEEP_QUANTITIES)}, got {quantity!r}"
            )
        self.quantity = quantity
        self.amplitude_unit_scale = _positive("amplitude_unit_scale", amplitude_unit_scale)
        self.displacement_known = quantity == "displacement"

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
        only when ``quantity == "displacement"``."""
        if self.quantity != "displacement":
            raise ValueError("kinematics_at needs quantity='displacement'")
        return self._derivatives(t)

    def _block(self, k0: int, n: int):
        t = self._times(k0, n)
        return self.acceleration_at(t), self.frequency_at(t)


# The paper's drive function (Section 4.1, Eq. 13): sweep(time, 5.0, 0.0, 0.1, 20.0, 20.0, 0.01).
PAPER_SWEEP_ARGS = {"amplitude": 5.0, "x0": 0.0, "f0": 0.1, "x1": 20.0, "f1": 20.0, "dx": 0.01}


def paper_sweep(fs: float, duration_s: float = 20.0) -> AdamsSweep:
    """The paper's floor input, ``sweep(time, 5.0, 0.0, 0.1, 20.0, 20.0, 0.01)`` (Eq. 13).

    Read as a 5 mm floor DISPLACEMENT chirp 0.1 -> 20 Hz over 20 s with a 0.01 s STEP5 ramp
    (NOTES.md). The paper simulates only 10 s of it (so it reaches about 10 Hz, where the
    acceleration amplitude is already about 20 m/s^2); the default here is the full 20 s,
    pass ``duration_s=10.0`` to reproduce the paper's run. Peak acceleration at 20 Hz is
    (2 pi 20)^2 * 0.005 = 79 m/s^2.
    """
    return AdamsSweep(fs, **PAPER_SWEEP_ARGS, duration_s=duration_s)


_SWEEP_LAWS = ("linear", "log")


class RmsSweep(Excitation):
    """Constant acceleration r.m.s. sine sweep, the rig protocol (paper Section 4.2).

    a(t) = sqrt(2) rms w(t) sin(2 pi phi(t)), with phi the analytic integral of the
    instantaneous frequency (so the phase is continuous and chunking-exact):

    * linear: f(t) = f0 + (f1 - f0) t/T,  phi = f0 t + (f1 - f0) t^2 / (2 T)
    * log:    f(t) = f0 k^(t/T), k = f1/f0,  phi = f0 T (k^(t/T) - 1) / ln k

    w(t) is a STEP5 ramp-in over [0, ramp_s] times a STEP5 ramp-out over [T - ramp_s, T];
    between them the acceleration r.m.s. is ``rms_mps2``.

    Parameters
    ----------
    fs : float
        Sample rate [Hz].
    f_start_hz, f_end_hz : float
        Frequencies at t = 0 and t = T [Hz] (down-sweeps allowed), below fs/2.
    rms_mps2 : float
        Acceleration r.m.s. [m/s^2] in the steady part (amplitude rms sqrt(2)).
    duration_s : float
        Sweep length T [s], finite.
    law : {"linear", "log"}
        Frequency law.
    ramp_s : float
        Length of each smooth ramp [s], 0 <= 2 ramp_s <= T.
    """

    name = "rms_sweep"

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
        duration_s = _duration(duration_s)
        if math.isinf(duration_s):
            raise ValueError("an rms sweep needs a finite duration_s")
        super().__init__(fs, duration_s)
        self.f_start_hz = _positive("f_start_hz", f_start_hz)
        self.f_end_hz = _positive("f_end_hz", f_end_hz)
        _below_nyquist("f_start_hz", self.f_start_hz, self.fs)
        _below_nyquist("f_end_hz", self.f_end_hz, self.fs)
        self.rms_mps2 = _nonnegative("rms_mps2", rms_mps2)
        if law not in _SWEEP_LAWS:
            raise ValueError(f"law must be 'linear' or 'log', got {law!r}")
        self.law = law
        self.ramp_s = _nonnegative("ramp_s", ramp_s)
        if 2.0 * self.ramp_s > self.duration_s:
            raise ValueError(
                f"ramp_s = {self.ramp_s:g} s is too long: 2 ramps exceed duration_s = "
                f"{self.duration_s:g} s"
            )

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


# --------------------------------------------------------------------------- random kinds


def sos_noise_gain(sos) -> float:
    """Exact white-noise power gain sum_n h[n]^2 of a stable digital filter in SOS form.

    The impulse response is run through ``sosfilt`` (the realisation the generators use) in
    blocks of at least one time constant of the slowest pole, until a block adds less than
    1e-17 of the sum: the rest of the tail is then below about 1.2 times that. (A cascaded
    state-space Lyapunov solution loses every digit for poles near z = 1, e.g. EM7's
    8th-order filters at 1 kHz, and tf2ss strips numerators below 1e-8.)
    For unit-variance white input this is the output variance.
    """
    sos = np.atleast_2d(np.asarray(sos, dtype=float))
    if sos.ndim != 2 or sos.shape[1] != 6 or sos.shape[0] == 0:
        raise ValueError("sos must have shape (n_sections, 6)")
    radius = max(float(np.max(np.abs(np.roots(section[3:])), initial=0.0)) for section in sos)
    if not radius < 1.0:
        raise ValueError("filter is not stable: its noise gain is unbounded")
    block = max(1024, math.ceil(1.0 / (1.0 - radius)))
    impulse = np.zeros(block)
    impulse[0] = 1.0
    h, zi = signal.sosfilt(sos, impulse, zi=np.zeros((sos.shape[0], 2)))
    total = part = float(np.dot(h, h))
    zeros = np.zeros(block)
    while part > 1e-17 * total:
        h, zi = signal.sosfilt(sos, zeros, zi=zi)
        part = float(np.dot(h, h))
        total += part
    return total


class _ShapedNoise(Excitation):
    """Seeded white Gaussian noise through a digital shaping filter, chunkable.

    The noise is drawn sequentially from one ``numpy.random.Generator`` and the filter state
    (``sosfilt`` zi) is carried between calls, so chunking does not change the stream. With
    ``oversample`` m > 1 the noise is generated and shaped at m fs, low-passed by
    ``aa_sos`` and every m-th sample is kept (sample k is internal sample m k). The filter
    starts at rest, so the first few time constants of the shaping filter are a build-up.
    """

    def __init__(self, fs, duration_s, seed, sos, sigma, oversample=1, aa_sos=None) -> None:
        super().__init__(fs, duration_s)
        self.seed = _seed(seed)
        self._sos = np.asarray(sos, dtype=float)
        self._sigma = float(sigma)
        self._m = int(oversample)
        self._aa_sos = None if aa_sos is None else np.asarray(aa_sos, dtype=float)
        self._restart_noise()

    def reset(self) -> None:
        super().reset()
        self._restart_noise()

    def _restart_noise(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._zi = np.zeros((self._sos.shape[0], 2))
        self._zi_aa = None if self._aa_sos is None else np.zeros((self._aa_sos.shape[0], 2))

    def _block(self, k0: int, n: int):
        w = self._rng.standard_normal(n * self._m) * self._sigma
        y, self._zi = signal.sosfilt(self._sos, w, zi=self._zi)
        if self._aa_sos is not None:
            y, self._zi_aa = signal.sosfilt(self._aa_sos, y, zi=self._zi_aa)
        if self._m > 1:
            y = y[:: self._m]
        return y, np.full(n, np.nan)


class BandLimitedRandom(_ShapedNoise):
    """Gaussian random floor acceleration with a flat PSD between two band edges.

    White noise through a digital Butterworth band-pass (``butter(order, [f_low, f_high])``,
    so 2 order poles). The white-noise standard deviation is rms / sqrt(g), g the filter's
    exact noise gain (:func:`sos_noise_gain`), so the stationary acceleration r.m.s. is
    ``rms_mps2`` by construction, not by normalising a generated record.

    Parameters
    ----------
    fs : float
        Sample rate [Hz].
    f_low_hz, f_high_hz : float
        Band edges (-3 dB) [Hz], 0 < f_low < f_high < fs/2.
    rms_mps2 : float
        Acceleration r.m.s. [m/s^2].
    duration_s : float
        Length [s]; ``math.inf`` (default) for endless.
    seed : int or None
        Generator seed (None: fresh entropy, kept in ``.seed``).
    order : int
        Butterworth order of each band edge, 1..10.
    """

    name = "random"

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
        _below_nyquist("f_high_hz", self.f_high_hz, fs_v)
        self.rms_mps2 = _nonnegative("rms_mps2", rms_mps2)
        self.order = _integer("order", order, 1, 10)
        sos = signal.butter(
            self.order, [self.f_low_hz, self.f_high_hz], btype="bandpass", fs=fs_v, output="sos"
        )
        self.noise_gain = sos_noise_gain(sos)
        sigma = self.rms_mps2 / math.sqrt(self.noise_gain)
        super().__init__(fs_v, duration_s, seed, sos, sigma)

    @property
    def psd_level(self) -> float:
        """One-sided PSD in the pass band [(m/s^2)^2/Hz]: 2 sigma^2 / fs."""
        return 2.0 * self._sigma**2 / self.fs

    @property
    def sos(self) -> np.ndarray:
        """The band-pass shaping filter (copy)."""
        return self._sos.copy()


# ISO 7096 input spectral classes, as in NOTES.md (ISVR HVLab toolbox implementation):
# G(f) = Gp |HP(f) LP(f)|^2, Butterworth sections (order, corner Hz); band r.m.s. [m/s^2]
# checked over 0.89-11.22 Hz (EM5 to 17.78 Hz).
ISO7096_BAND_HZ = (0.89, 11.22)
ISO7096_CLASSES: dict[str, dict] = {
    "EM1": {"hp_order": 4, "hp_fc_hz": 1.5, "lp_order": 4, "lp_fc_hz": 2.5, "gp": 2.82,
            "band_rms_mps2": 1.71, "band_hz": (0.89, 11.22)},
    "EM2": {"hp_order": 4, "hp_fc_hz": 1.5, "lp_order": 4, "lp_fc_hz": 3.0, "gp": 2.72,
            "band_rms_mps2": 2.05, "band_hz": (0.89, 11.22)},
    "EM3": {"hp_order": 4, "hp_fc_hz": 1.5, "lp_order": 4, "lp_fc_hz": 3.0, "gp": 1.93,
            "band_rms_mps2": 1.73, "band_hz": (0.89, 11.22)},
    "EM4": {"hp_order": 4, "hp_fc_hz": 1.5, "lp_order": 4, "lp_fc_hz": 3.0, "gp": 0.60,
            "band_rms_mps2": 0.96, "band_hz": (0.89, 11.22)},
    "EM5": {"hp_order": 4, "hp_fc_hz": 1.5, "lp_order": 1, "lp_fc_hz": 3.5, "gp": 1.11,
            "band_rms_mps2": 1.94, "band_hz": (0.89, 17.78)},
    "EM6": {"hp_order": 2, "hp_fc_hz": 6.5, "lp_order": 2, "lp_fc_hz": 9.0, "gp": 0.79,
            "band_rms_mps2": 1.65, "band_hz": (0.89, 11.22)},
    # EM7: its own spectrum integrates to about 2.26 m/s^2, not the nominal 2.36 (NOTES.md).
    "EM7": {"hp_order": 8, "hp_fc_hz": 3.0, "lp_order": 8, "lp_fc_hz": 3.5, "gp": 9.25,
            "band_rms_mps2": 2.36, "band_hz": (0.89, 11.22)},
    "EM8": {"hp_order": 4, "hp_fc_hz": 3.0, "lp_order": 2, "lp_fc_hz": 3.0, "gp": 1.45,
            "band_rms_mps2": 1.05, "band_hz": (0.89, 11.22)},
    "EM9": {"hp_order": 4, "hp_fc_hz": 3.5, "lp_order": 2, "lp_fc_hz": 4.0, "gp": 2.10,
            "band_rms_mps2": 1.63, "band_hz": (0.89, 11.22)},
}  # fmt: skip


def _em_class(em_class) -> tuple[str, dict]:
    key = em_class.strip().upper() if isinstance(em_class, str) else None
    if key not in ISO7096_CLASSES:
        raise ValueError(
            f"unknown ISO 7096 class {em_class!r}: choose one of {', '.join(ISO7096_CLASSES)}"
        )
    return key, ISO7096_CLASSES[key]


def iso7096_target_psd(em_class: str, f) -> np.ndarray:
    """Target one-sided acceleration PSD [(m/s^2)^2/Hz] of an ISO 7096 class at ``f`` [Hz].

    G(f) = Gp |HP(f) LP(f)|^2 with analog Butterworth magnitudes (NOTES.md):
    |HP|^2 = r^(2n)/(1 + r^(2n)), r = f/fc_hp; |LP|^2 = 1/(1 + (f/fc_lp)^(2m)).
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

    ``band_hz`` defaults to the class band; pass ``(0, math.inf)`` for the whole spectrum.
    This is what :class:`Iso7096Em` generates; it differs from the nominal
    :func:`iso7096_band_rms` for EM7 (2.26 vs 2.36) and EM6 (1.42 vs 1.65 over
    0.89-11.22 Hz; 1.65 is its integral over 0.89-17.78 Hz).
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
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        total += integrate.quad(lambda f: float(iso7096_target_psd(key, f)), a, b, limit=200)[0]
    if hi > top:
        total += integrate.quad(lambda f: float(iso7096_target_psd(key, f)), top, hi, limit=200)[0]
    return math.sqrt(total)


# Internal shaping rate for the EM classes: with a plain bilinear design at fs = 200 Hz the
# realised PSD of EM5 (first-order low-pass) is about 5 % low at 17.78 Hz and EM6 about 14 %
# off near 40 Hz; at >= 1 kHz every class is within 0.3 % over its band.
_EM_MIN_INTERNAL_FS = 1000.0


class Iso7096Em(_ShapedNoise):
    """ISO 7096 input spectral class EM1..EM9 as Gaussian random floor acceleration.

    White Gaussian noise of variance sigma^2 = Gp fs_i / 2 (one-sided PSD 2 sigma^2/fs_i = Gp)
    through the class's digital Butterworth high-pass and low-pass (unit pass-band gain), so
    the output one-sided PSD is Gp |HP LP|^2 = :func:`iso7096_target_psd`. The spectrum is
    generated exactly as defined by Gp and the filters; the nominal band r.m.s. of the table
    is reported next to it (``nominal_band_rms_mps2`` vs ``spectrum_band_rms_mps2``), they
    differ for EM7 and EM6 (see :func:`iso7096_spectrum_rms`).

    Bilinear warping: ``butter(fs=...)`` pre-warps each corner, yet away from the corners the
    digital response drifts (several % for EM5/EM6 at fs = 200 Hz, worse below). So the noise
    is shaped at fs_i = m fs >= 1 kHz (``oversample`` m, default the smallest integer giving
    1 kHz), then an 8th-order Butterworth anti-alias low-pass at 0.4 fs and every m-th sample.
    :meth:`realised_psd` gives the exact PSD of the resulting stream.

    Parameters
    ----------
    fs : float
        Output sample rate [Hz], at least 4x the upper band edge (44.9 Hz; EM5 71.1 Hz).
    em_class : str
        "EM1" .. "EM9" (case-insensitive).
    duration_s : float
        Length [s]; ``math.inf`` (default) for endless.
    seed : int or None
        Generator seed (None: fresh entropy, kept in ``.seed``).
    oversample : int or None
        Internal oversampling factor m >= 1; None for automatic.
    """

    name = "em"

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
            m = _integer("oversample", oversample, 1, 64)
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

    def target_psd(self, f) -> np.ndarray:
        """Target one-sided PSD [(m/s^2)^2/Hz] at ``f`` [Hz]."""
        return iso7096_target_psd(self.em_class, f)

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


# --------------------------------------------------------------------------- replay


class ReplayExcitation(Excitation):
    """Replay a recorded floor acceleration [m/s^2].

    Parameters
    ----------
    fs : float
        Output sample rate [Hz].
    samples_mps2 : array_like, 1-D
        The record, at least 2 finite samples (e.g. ``linear_acceleration.z`` from a bag).
    source_fs : float or None
        Sample rate of the record [Hz]; None means ``fs``. A rational ratio fs/source_fs
        (numerator and denominator <= 1000) is resampled with ``scipy.signal.resample_poly``
        (polyphase, anti-aliased); any other ratio with a cubic spline, after a zero-phase
        Butterworth anti-alias low-pass at 0.45 fs when downsampling.
    loop : bool
        After the end, start again (the stream is then endless); otherwise output zeros.
    remove_dc : bool
        Subtract the record's mean before resampling (default True). REP 145 accelerometers
        report +9.81 m/s^2 on z at rest; the mean removes gravity and any sensor offset without
        touching the low-frequency content (a high-pass would distort the seat-resonance band
        and its phase). A slowly drifting offset is not removed.

    ``duration_s`` is the resampled record's length, ``len(record) / fs``.
    """

    name = "replay"

    def __init__(
        self,
        fs: float,
        samples_mps2,
        source_fs: float | None = None,
        loop: bool = False,
        remove_dc: bool = True,
    ) -> None:
        fs_v = _positive("fs", fs)
        src_fs = fs_v if source_fs is None else _positive("source_fs", source_fs)
        try:
            x = np.asarray(samples_mps2, dtype=float)
        except (TypeError, ValueError):
            raise ValueError("samples_mps2 must be a 1-D array of numbers") from None
        if x.ndim != 1 or x.size < 2:
            raise ValueError(f"samples_mps2 must be 1-D with >= 2 samples, got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError("samples_mps2 contains NaN or Inf")
        self.source_fs = src_fs
        self.offset_removed_mps2 = float(np.mean(x)) if remove_dc else 0.0
        x = x - self.offset_removed_mps2
        self._record = self._resample(x, src_fs, fs_v)
        self.loop = bool(loop)
        super().__init__(fs_v, self._record.size / fs_v)
        self._n_samples = self._record.size
        self._silent_after_end = not self.loop

    @staticmethod
    def _resample(x: np.ndarray, src_fs: float, fs: float) -> np.ndarray:
        ratio = fs / src_fs
        if ratio == 1.0:
            return x.copy()
        frac = Fraction(ratio).limit_denominator(1000)
        if frac.numerator <= 1000 and abs(float(frac) - ratio) <= 1e-9 * ratio:
            return signal.resample_poly(x, frac.numerator, frac.denominator)
        # Irrational-looking ratio: cubic spline on the time axis.
        if fs < src_fs:
            aa = signal.butter(8, 0.45 * fs, "lowpass", fs=src_fs, output="sos")
            pad = min(x.size - 1, 3 * (2 * aa.shape[0] + 1))
            x = signal.sosfiltfilt(aa, x, padlen=pad)
        t_src = np.arange(x.size) / src_fs
        n_out = int(math.floor((x.size - 1) * ratio + 1e-9)) + 1
        return CubicSpline(t_src, x)(np.arange(n_out) / fs)

    @property
    def record(self) -> np.ndarray:
        """The resampled, DC-free record at ``fs`` [m/s^2] (copy)."""
        return self._record.copy()

    def _block(self, k0: int, n: int):
        idx = np.arange(k0, k0 + n, dtype=np.int64)
        if self.loop:
            idx %= self._record.size
        return self._record[idx], np.full(n, np.nan)


# --------------------------------------------------------------------------- factory

EXCITATION_KINDS: tuple[str, ...] = ("sine", "sweep", "rms_sweep", "random", "em", "replay")

# Defaults the factory fills in (callers override any of them).
EXCITATION_DEFAULTS: dict[str, dict] = {
    "sine": {"frequency_hz": 2.0, "amplitude_m": 0.005},
    "sweep": {**PAPER_SWEEP_ARGS, "duration_s": 20.0},
    "rms_sweep": {},
    "random": {"f_low_hz": 0.5, "f_high_hz": 20.0, "rms_mps2": 1.0},
    "em": {"em_class": "EM1"},
    "replay": {},
}

_KIND_CLASSES = {
    "sine": SineDwell,
    "sweep": AdamsSweep,
    "rms_sweep": RmsSweep,
    "random": BandLimitedRandom,
    "em": Iso7096Em,
    "replay": ReplayExcitation,
}


def make_excitation(kind: str, fs: float, **params) -> Excitation:
    """Build an excitation by kind name.

    ``kind`` is one of :data:`EXCITATION_KINDS`: "sine" (:class:`SineDwell`, default 2 Hz,
    5 mm), "sweep" (:class:`AdamsSweep` with the paper preset, see :func:`paper_sweep`),
    "rms_sweep" (:class:`RmsSweep`), "random" (:class:`BandLimitedRandom`, default 0.5-20 Hz,
    1 m/s^2), "em" (:class:`Iso7096Em`, default EM1), "replay" (:class:`ReplayExcitation`,
    needs ``samples_mps2``). ``params`` are the constructor's keyword arguments and override
    :data:`EXCITATION_DEFAULTS`. Unknown kinds or parameters raise ValueError.
    """
    key = kind.strip().lower() if isinstance(kind, str) else None
    if key not in _KIND_CLASSES:
        raise ValueError(
            f"unknown excitation {kind!r}: choose one of {', '.join(EXCITATION_KINDS)}"
        )
    cls = _KIND_CLASSES[key]
    sig = inspect.signature(cls.__init__)
    accepted = [p for p in sig.parameters if p not in ("self", "fs")]
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        raise ValueError(
            f"unknown parameter(s) for excitation '{key}': {', '.join(unknown)} "
            f"(accepted: {', '.join(accepted)})"
        )
    kwargs = {**EXCITATION_DEFAULTS[key], **params}
    missing = [
        p for p in accepted
        if sig.parameters[p].default is inspect.Parameter.empty and p not in kwargs
    ]  # fmt: skip
    if missing:
        raise ValueError(f"excitation '{key}' needs parameter(s): {', '.join(missing)}")
    return cls(fs, **kwargs)
