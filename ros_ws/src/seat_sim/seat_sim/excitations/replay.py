"""Replay of a recorded floor acceleration (a bag topic's z axis), resampled, DC removed."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
from scipy import signal
from scipy.interpolate import CubicSpline

from seat_common.settings import load_specs
from seat_common.validation import positive_number as _positive

from .base import Excitation
from .registry import register


def load_replay(path: str, topic: str) -> tuple[np.ndarray, float]:
    """(floor acceleration as recorded [m/s^2], sample rate [Hz]) of a bag topic's z axis.

    The header stamps must be increasing and evenly spaced (a gap or a jitter beyond half a
    period would distort the replayed time base) and the values finite. ValueError (BagError
    included) with a one-line reason naming replay_bag / replay_topic.
    """
    from seat_common import bag as bag_io  # the bag layer only when a bag is replayed

    if not path:
        raise ValueError("excitation replay needs replay_bag (a bag with the floor acceleration)")
    try:
        series = bag_io.read_acceleration(path, topic)
    except bag_io.BagError as exc:
        raise ValueError(str(exc)) from None
    where = f"replay_topic '{topic}' in replay_bag '{path}'"
    if len(series) < 2:
        raise ValueError(f"{where} has {len(series)} message(s), need >= 2")
    bad = np.flatnonzero(~np.isfinite(series.value))
    if bad.size:
        raise ValueError(
            f"{where} holds {bad.size} non-finite value(s) (first at message {bad[0] + 1}): "
            "nothing to replay there"
        )
    steps = np.diff(series.stamp_ns)
    if np.any(steps <= 0):
        raise ValueError(f"{where}: header stamps are not increasing")
    period = float(np.median(steps))
    worst = int(np.argmax(np.abs(steps - period)))
    if abs(steps[worst] - period) > 0.5 * period:
        raise ValueError(
            f"{where} is not evenly sampled: step of {steps[worst] / 1e6:g} ms at sample "
            f"{worst + 1} (typical {period / 1e6:g} ms)"
        )
    fs = (len(series) - 1) * 1e9 / float(series.stamp_ns[-1] - series.stamp_ns[0])
    return series.value, fs


@register
class ReplayExcitation(Excitation):
    """Replay a recorded floor acceleration ``samples_mps2`` [m/s^2] (1-D, >= 2 finite).

    source_fs: its rate [Hz] (None: fs). A rational fs/source_fs (terms <= 1000) is resampled
    with ``scipy.signal.resample_poly``, any other ratio with a cubic spline after a
    zero-phase anti-alias low-pass at 0.45 fs when downsampling. loop: start again after the
    end (endless), else zeros. remove_dc: subtract the record's mean first (default; removes
    gravity and offset without touching the resonance band, unlike a high-pass).
    ``duration_s`` is the resampled record's length.
    """

    name = "replay"
    position = 60
    summary = "from a bag"
    run_settings = tuple(load_specs("seat_sim.excitations", "replay.yaml").values())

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

    @classmethod
    def arguments(cls, settings, fs):
        samples, source_fs = load_replay(settings["replay_bag"], settings["replay_topic"])
        return {"samples_mps2": samples, "source_fs": source_fs}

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
