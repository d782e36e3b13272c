"""SEAT, the seat effective amplitude transmissibility (ISO 10326-1)."""

from __future__ import annotations

import math

from .. import comfort
from .registry import metric


@metric(
    "seat_value",
    "1",
    "SEAT = a_w(seat) / a_w(floor), both weighted alike (ISO 10326-1)",
    "pair",
    label="SEAT",
    fmt=".4f",
)
def seat_value(result, settings) -> float:
    floor, seat = result.floor.aw, result.seat.aw
    return comfort.seat_value(seat, floor) if floor > 0 else math.nan
