"""The one transmissibility estimator (H1, H2, coherence) behind the analyzer node and
analyze_bag: Welch and whole-record spectra kept side by side, "auto" picks per record.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal as _signal

from seat_common.validation import one_of as _choice
from seat_common.validation import positive_number as _positive
from seat_common.validation import real_number as _real

from .spectrum import Spectrum, as_block
from .sweep_detect import SweepDetector
from .welch import WelchSpectra
from .whole_record import WholeRecordSpectra

METHODS = ("auto", "welch", "whole_record")
AVERAGING_MODES = ("linear", "exponential")
EXCITATION_HINTS = ("sweep", "random", "sine")
_MAX_NPERSEG = 1 << 24  # memory guard: fs / resolution above 16.7 M samples is refused


class TransmissibilityEstimator:
    """Incremental transmissibility estimator (H1, H2, coherence) for floor -> seat.

    Parameters
    ----------
    fs : float
        Sample rate [Hz] of both signals.
    resolution_hz : float
        Requested bin spacing [Hz]; ``nperseg = round(fs / resolution_hz)`` (>= 8), the
        realised spacing is ``df_hz = fs / nperseg``. Welch segments last 1/df_hz s.
    window : str or tuple
        Any ``scipy.signal.get_window`` spec (periodic), default "hann".
    overlap : float
        Segment overlap fraction in [0, 1); ``noverlap = floor(overlap nperseg)``.
    averaging : {"linear", "exponential"}
        Welch averaging: cumulative mean, or forgetting with ``forgetting_time_s``.
    forgetting_time_s : float
        Time constant [s] of exponential averaging (> 0).
    method : {"auto", "welch", "whole_record"}
        Which estimate ``result()`` returns; "auto" decides per record (docs/analysis.md).
    f_max_hz : float or None
        Highest bin kept [Hz] (default fs/2).
    detrend : {"constant", "linear", False}
        Per Welch segment (as scipy); for the whole record the record's mean or linear trend
        is removed analytically.
    whole_record_oversample : int
        M, fine DTFT bins per output bin in whole-record mode (1..64).

    ``update(x, y)`` never raises on finite 1-D blocks of equal length and ignores empty ones.

    Cost: Welch 2 rffts of nperseg per segment step; the whole record one rfft of M nperseg
    per M nperseg samples plus one per ``result()``; the detector one short FFT per second
    (bench/). Memory ~ 2 (M + 1) nperseg floats.
    """

    def __init__(
        self,
        fs: float,
        resolution_hz: float = 0.05,
        window="hann",
        overlap: float = 0.5,
        averaging: str = "linear",
        forgetting_time_s: float = 60.0,
        method: str = "auto",
        f_max_hz: float | None = None,
        detrend="constant",
        whole_record_oversample: int = 4,
    ):
        self._fs = _positive("fs", fs)
        ov = _real("overlap", overlap)
        if not 0.0 <= ov < 1.0:
            raise ValueError(f"overlap must be in [0, 1), got {overlap!r}")
        self._overlap = ov
        self._averaging = _choice("averaging", averaging, AVERAGING_MODES)
        self._forgetting_time_s = _positive("forgetting_time_s", forgetting_time_s)
        self._method = _choice("method", method, METHODS)
        if f_max_hz is None:
            self._f_max = self._fs / 2.0
        else:
            self._f_max = _positive("f_max_hz", f_max_hz)
            if self._f_max > self._fs / 2.0:
                raise ValueError(f"f_max_hz = {f_max_hz!r} is above fs/2 = {self._fs / 2.0:g} Hz")
        if detrend is not False and detrend not in ("constant", "linear"):
            raise ValueError(f"detrend must be 'constant', 'linear' or False, got {detrend!r}")
        self._detrend = detrend
        if (
            isinstance(whole_record_oversample, bool)
            or not isinstance(whole_record_oversample, int | np.integer)
            or not 1 <= whole_record_oversample <= 64
        ):
            raise ValueError(
                f"whole_record_oversample must be an integer 1..64, got {whole_record_oversample!r}"
            )
        self._oversample = int(whole_record_oversample)
        try:
            _signal.get_window(window, 16)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"bad window {window!r}: {exc}") from None
        self._window = window
        self._hint: str | None = None
        self._configure(resolution_hz)

    # ------------------------------------------------------------------ configuration
    def _configure(self, resolution_hz) -> None:
        res = _positive("resolution_hz", resolution_hz)
        nper = int(round(self._fs / res))
        if nper < 8:
            raise ValueError(
                f"resolution_hz = {resolution_hz!r} is too coarse for fs = "
                f"{self._fs:g} Hz (needs fs / resolution >= 8)"
            )
        if nper * self._oversample > _MAX_NPERSEG:
            raise ValueError(
                f"resolution_hz = {resolution_hz!r} is too fine for fs = "
                f"{self._fs:g} Hz (fs / resolution * oversample > {_MAX_NPERSEG})"
            )
        noverlap = int(math.floor(self._overlap * nper))
        if noverlap >= nper:
            raise ValueError(f"overlap {self._overlap!r} leaves no step at nperseg = {nper}")
        df = self._fs / nper
        n_bins = min(nper // 2, int(math.floor(self._f_max / df + 1e-9))) + 1
        if n_bins < 2:
            raise ValueError(f"f_max_hz = {self._f_max:g} Hz is below one bin ({df:g} Hz)")
        self._resolution = res
        self._nperseg, self._noverlap, self._n_bins = nper, noverlap, n_bins
        nstep = nper - noverlap
        lam = 1.0
        if self._averaging == "exponential":
            lam = math.exp(-(nstep / self._fs) / self._forgetting_time_s)
        self._welch = WelchSpectra(
            self._fs, nper, noverlap, self._window, self._detrend, n_bins, lam
        )
        self._whole = None
        if self._method != "welch":
            self._whole = WholeRecordSpectra(
                self._fs, nper, self._oversample, n_bins, self._detrend
            )
        self._detector = SweepDetector(self._fs, nper / self._fs)
        self._samples = 0
        self._breaks = 0
        self._epoch = getattr(self, "_epoch", 0) + 1  # see `version`

    def reset(self) -> None:
        """Clear all averages, buffers and the sweep detector (the excitation hint is kept)."""
        self._welch.reset()
        if self._whole is not None:
            self._whole.reset()
        self._detector.reset()
        self._samples = 0
        self._breaks = 0
        self._epoch += 1

    def set_resolution(self, resolution_hz: float) -> None:
        """Change the bin spacing [Hz]; restarts averaging cleanly (like ``reset()``).
        On a bad value nothing changes.
        """
        self._configure(resolution_hz)  # validates everything before changing anything

    def set_excitation_hint(self, hint: str | None) -> None:
        """Tell "auto" what the input is: "sweep" (use the whole-record estimate), "random"
        or "sine" (use Welch), or None (let the detector decide). Averages are kept.
        """
        if hint is not None:
            _choice("hint", hint, EXCITATION_HINTS)
        self._hint = hint

    # ------------------------------------------------------------------ streaming
    def update(self, x_block, y_block) -> None:
        """Append aligned blocks of input (floor) and output (seat) acceleration.

        Raises ValueError (and changes nothing) only for non-1-D, unequal-length or
        non-finite blocks; empty blocks are ignored.
        """
        x = as_block("x_block", x_block)
        y = as_block("y_block", y_block)
        if x.size != y.size:
            raise ValueError(f"x_block and y_block differ in length ({x.size} vs {y.size})")
        if x.size == 0:
            return
        self._welch.feed(x, y)
        if self._whole is not None:
            self._whole.feed(x, y)
        self._detector.feed(x)
        self._samples += x.size

    def break_continuity(self) -> None:
        """A gap in the input: drop the partially filled Welch segment (and detector frame),
        keep the averages. The whole-record DTFT simply continues (the samples around the gap
        are joined; for a linear system that costs only the transient at the join).
        """
        self._welch.discard_partial()
        self._detector.discard_partial()
        self._breaks += 1

    # ------------------------------------------------------------------ state
    @property
    def fs(self) -> float:
        """Sample rate [Hz]."""
        return self._fs

    @property
    def resolution_hz(self) -> float:
        """Requested resolution [Hz]."""
        return self._resolution

    @property
    def df_hz(self) -> float:
        """Realised bin spacing fs / nperseg [Hz]."""
        return self._fs / self._nperseg

    @property
    def nperseg(self) -> int:
        return self._nperseg

    @property
    def noverlap(self) -> int:
        return self._noverlap

    @property
    def frequency_hz(self) -> np.ndarray:
        """Output bin frequencies [Hz] (both methods)."""
        return np.arange(self._n_bins) * self.df_hz

    @property
    def method(self) -> str:
        """The configured method ("auto", "welch" or "whole_record")."""
        return self._method

    @property
    def active_method(self) -> str:
        """The estimate ``result()`` returns now: "welch" or "whole_record"."""
        if self._method != "auto":
            return self._method
        return "whole_record" if self.excitation == "sweep" else "welch"

    @property
    def excitation(self) -> str:
        """The hint if set, else the detector's "sweep", "narrowband", "random" or "unknown"."""
        return self._hint if self._hint is not None else self._detector.kind

    @property
    def excitation_source(self) -> str:
        """One of "hint", "detector" (the detector has seen enough frames) or "none"."""
        if self._hint is not None:
            return "hint"
        return "detector" if self._detector.kind != "unknown" else "none"

    @property
    def n_segments(self) -> int:
        """Welch segments folded into the averages since the last reset."""
        return self._welch.n

    @property
    def n_effective(self) -> float:
        """Equivalent independent Welch averages ((sum w)^2 / sum w^2; = n_segments if linear)."""
        w = self._welch
        return w.w1 * w.w1 / w.w2 if w.n else 0.0

    @property
    def samples(self) -> int:
        """Samples accepted since the last reset."""
        return self._samples

    @property
    def duration_s(self) -> float:
        return self._samples / self._fs

    @property
    def pending_samples(self) -> int:
        """Samples waiting in the partially filled Welch segment."""
        return self._welch.p

    @property
    def n_breaks(self) -> int:
        """break_continuity() calls since the last reset."""
        return self._breaks

    @property
    def version(self) -> tuple:
        """Equal between two calls only if `result()` is the same but for its duration_s: a
        Welch estimate changes when a segment completes, a whole-record one with every sample.
        """
        m = self.active_method
        return (self._epoch, m, self.excitation, self._welch.n if m == "welch" else self._samples)

    # ------------------------------------------------------------------ results
    def result(self, method: str | None = None) -> Spectrum:
        """The current estimate; ``method`` overrides the active one ("welch" is always
        available, "whole_record" unless the estimator was built with method="welch").
        Before any complete Welch segment (or sample) the arrays are NaN, n_segments 0.
        """
        m = (
            self.active_method
            if method is None
            else _choice("method", method, ("welch", "whole_record"))
        )
        if m == "whole_record":
            if self._whole is None:
                raise ValueError("the whole-record estimate is not kept with method='welch'")
            gxx, gyy, gxy, n, neff = self._whole.spectra()
        else:
            gxx, gyy, gxy, n, neff = self._welch.spectra()
        return Spectrum.from_spectra(
            self.frequency_hz,
            gxx,
            gyy,
            gxy,
            n_segments=n,
            n_effective=neff,
            method=m,
            excitation=self.excitation,
            fs=self._fs,
            df_hz=self.df_hz,
            duration_s=self.duration_s,
        )


def estimate_transmissibility(x, y, fs: float, **kwargs) -> Spectrum:
    """One-shot estimate over whole records (``TransmissibilityEstimator(fs, **kwargs)``,
    one ``update``, ``result``); for offline use.
    """
    est = TransmissibilityEstimator(fs, **kwargs)
    est.update(x, y)
    return est.result()
