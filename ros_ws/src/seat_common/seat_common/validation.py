"""Argument checks shared by the core modules: one-line ValueError reasons naming the
argument. Plain Python, no rclpy.
"""

from __future__ import annotations

import math


def real_number(name: str, value) -> float:
    """`value` as a finite float, else ValueError naming `name`."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return out


def positive_number(name: str, value) -> float:
    out = real_number(name, value)
    if out <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return out


def nonnegative_number(name: str, value) -> float:
    out = real_number(name, value)
    if out < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return out


def one_of(name: str, value, choices) -> str:
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(str, choices))}, got {value!r}")
    return value
