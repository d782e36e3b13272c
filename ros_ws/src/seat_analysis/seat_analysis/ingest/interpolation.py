"""Local cubic Lagrange interpolation on the real (jittered, non-uniform) stamps of a stream,
linear at segment edges, exact where a grid time meets a stamp.
"""

from __future__ import annotations

import numpy as np


def interpolate(rel, val, brk, tau, tol, gap_thresh):
    """Values at times ``tau`` (all inside segments of the stream) and a drop-gap flag each.

    rel, val: the buffered stamps (relative) and values; brk: segment break per interval;
    a time within ``tol`` of a stamp takes that sample; 4-point Lagrange inside a segment,
    linear in its first and last interval; the flag marks an interval > ``gap_thresh``.
    """
    n_s = rel.size
    if n_s == 1:
        return np.full(tau.shape, val[0]), np.zeros(tau.shape, dtype=bool)
    i = np.searchsorted(rel, tau, side="right") - 1
    np.clip(i, 0, n_s - 2, out=i)
    x1 = rel[i]
    x2 = rel[i + 1]
    b = tau - x1
    c = tau - x2
    snap0 = np.abs(b) <= tol
    snap1 = ~snap0 & (np.abs(c) <= tol)
    inner = ~(snap0 | snap1)
    v1 = val[i]
    v2 = val[i + 1]
    out = v1 + (v2 - v1) * (b / (x2 - x1))
    out[snap0] = v1[snap0]
    out[snap1] = v2[snap1]
    cub = inner & (i >= 1) & (i <= n_s - 3)
    if cub.any():
        im1 = np.maximum(i - 1, 0)
        ip1 = np.minimum(i + 1, n_s - 2)
        cub &= ~brk[im1] & ~brk[ip1]
        if cub.any():
            ic = i[cub]
            x0, x1c, x2c, x3 = rel[ic - 1], x1[cub], x2[cub], rel[ic + 2]
            tc = tau[cub]
            a, bb, cc, d = tc - x0, tc - x1c, tc - x2c, tc - x3
            w0 = bb * cc * d / ((x0 - x1c) * (x0 - x2c) * (x0 - x3))
            w1 = a * cc * d / ((x1c - x0) * (x1c - x2c) * (x1c - x3))
            w2 = a * bb * d / ((x2c - x0) * (x2c - x1c) * (x2c - x3))
            w3 = a * bb * cc / ((x3 - x0) * (x3 - x1c) * (x3 - x2c))
            out[cub] = (w0 * val[ic - 1] + w1 * val[ic]) + (w2 * val[ic + 1] + w3 * val[ic + 2])
    flag = inner & ((x2 - x1) > gap_thresh)
    return out, flag
