"""Plain JSON data from results holding numpy values: NaN and infinities become null."""

from __future__ import annotations

import json
import math

import numpy as np


def finite_or_none(value) -> float | None:
    """`value` as a float, None if it is NaN or infinite."""
    value = float(value)
    return value if math.isfinite(value) else None


def jsonable(obj):
    """`obj` with numpy arrays and scalars as Python lists and numbers, tuples as lists and
    every non-finite float as None (recursively through dicts and lists).
    """
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [jsonable(v) for v in obj.tolist()]
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return finite_or_none(obj)
    if isinstance(obj, np.generic):
        return jsonable(obj.item())
    return obj


def json_text(obj) -> str:
    """`jsonable(obj)` as indented JSON text with a final newline (strict: no NaN)."""
    return json.dumps(jsonable(obj), indent=2, allow_nan=False) + "\n"
