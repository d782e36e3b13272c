"""The sample rate of a stream from its header stamps: robust median period, snapped to a
round rate (docs/analysis.md, Ingestion).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

_MANTISSAS = (1.0, 1.2, 1.25, 1.5, 1.6, 2.0, 2.5, 3.0, 3.2, 4.0, 5.0, 6.0, 6.4, 8.0)
ROUND_RATES_HZ = tuple(
    sorted(
        {round(m * 10.0**e, 9) for m in _MANTISSAS for e in range(-1, 6)}
        | {2.0**p for p in range(-3, 18)}
    )
)
SNAP_REL_TOL = 0.005  # snap a detected rate to a round rate within 0.5 %
MAX_RATE_HZ = 1e5  # a detected rate outside [MIN_RATE_HZ, MAX_RATE_HZ] is refused
MIN_RATE_HZ = 1e-2


def snap_rate(rate_hz: float, rel_tol: float = SNAP_REL_TOL) -> float:
    """The nearest round rate of ROUND_RATES_HZ if within ``rel_tol``, else ``rate_hz``."""
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        return rate_hz
    best = min(ROUND_RATES_HZ, key=lambda r: abs(math.log(rate_hz / r)))
    return best if abs(rate_hz / best - 1.0) <= rel_tol else rate_hz


def estimate_rate(stamps_s: Any) -> float:
    """Robust sample rate [Hz] of increasing stamps: median period, refined by the mean of the
    differences within 0.5..1.5 x median (drops and gaps excluded). NaN if undeterminable.
    """
    t = np.asarray(stamps_s, dtype=float).ravel()
    d = np.diff(t[np.isfinite(t)])
    d = d[d > 0]
    if d.size == 0:
        return float("nan")
    med = float(np.median(d))
    inl = d[(d > 0.5 * med) & (d < 1.5 * med)]
    return 1.0 / float(inl.mean())
