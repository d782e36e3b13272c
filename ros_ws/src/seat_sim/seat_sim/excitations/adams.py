"""The ADAMS ``STEP5`` and ``SWEEP`` functions with their exact x-derivatives, vectorised
(definitions in docs/model.md, Excitations).
"""

from __future__ import annotations

import numpy as np


def step5_derivatives(x, x0: float, h0: float, x1: float, h1: float):
    """ADAMS ``STEP5(x, x0, h0, x1, h1)`` and its first two x-derivatives.

    STEP5 = h0 + dh L^3 (10 - 15 L + 6 L^2), dh = h1 - h0, L = (x - x0)/(x1 - x0) clipped to
    [0, 1]; both derivatives vanish at the ends. Returns (h, dh/dx, d2h/dx2) shaped like x.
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
    """ADAMS ``STEP5(x, x0, h0, x1, h1)`` (see :func:`step5_derivatives`)."""
    return step5_derivatives(x, x0, h0, x1, h1)[0]


def adams_sweep_phase(x, x0: float, f0: float, x1: float, f1: float):
    """Phase of ADAMS SWEEP [cycles] and its x-derivatives (instantaneous frequency, its rate).

    phi = f0 x before x0; f0 (x - x0) + (f1 - f0) (x - x0)^2 / (2 (x1 - x0)) + f0 x0 between;
    f1 x - (f1 - f0)(x1 + x0)/2 after x1: continuous with a continuous slope.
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

    SWEEP = a r(x) sin(theta), r = STEP5(x, x0, 0, x0 + dx, 1), theta = 2 pi phi(x); the
    derivatives by the product rule. Returns (value, d/dx, d2/dx2) shaped like x.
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
    """The raw ADAMS ``SWEEP`` value: a constant-amplitude linear chirp f0 (at x0) -> f1 (at
    x1), faded in by a STEP5 ramp over dx from x0 (zero before x0).
    """
    return adams_sweep_derivatives(x, a, x0, f0, x1, f1, dx)[0]
