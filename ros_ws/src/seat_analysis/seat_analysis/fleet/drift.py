"""Resonance and damping drift per vehicle: each vehicle's bags in time order against its
first analysed bag (the reference).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

QUANTITIES = (
    ("resonance_frequency_hz", "resonance", "Hz"),
    ("damping_ratio", "damping ratio", ""),
    ("peak_transmissibility", "peak TR", ""),
)


def _finite(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def change_pct(value, reference) -> float:
    """(value - reference) / reference in %, NaN when either is missing or the reference 0."""
    if not (_finite(value) and _finite(reference)) or reference == 0:
        return math.nan
    return 100.0 * (value - reference) / reference


@dataclass
class VehicleDrift:
    """One vehicle: its bags (row dicts, time order) and, per quantity, the reference value
    (first bag with one), the last value and their change in %.
    """

    vehicle: str
    rows: list = field(default_factory=list)
    first: dict = field(default_factory=dict)
    last: dict = field(default_factory=dict)
    change: dict = field(default_factory=dict)

    def flagged(self, warn_pct: float) -> list[str]:
        """The quantities whose last value moved more than warn_pct from the reference."""
        return [
            label
            for key, label, _ in QUANTITIES
            if _finite(self.change.get(key)) and abs(self.change[key]) > warn_pct
        ]


def _order(row: dict):
    t = row.get("start_time")
    return (t is None, t.timestamp() if t is not None else 0.0, row["bag"])


def vehicle_drift(rows: list[dict]) -> list[VehicleDrift]:
    """Per vehicle (sorted by name) the drift of its analysed bags (rows without error)."""
    by: dict[str, list[dict]] = {}
    for row in rows:
        if row.get("vehicle") and not row.get("error"):
            by.setdefault(row["vehicle"], []).append(row)
    out = []
    for vehicle in sorted(by):
        d = VehicleDrift(vehicle, sorted(by[vehicle], key=_order))
        for key, _, _ in QUANTITIES:
            values = [r.get(key) for r in d.rows if _finite(r.get(key))]
            d.first[key] = values[0] if values else math.nan
            d.last[key] = values[-1] if values else math.nan
            d.change[key] = change_pct(d.last[key], d.first[key])
        out.append(d)
    return out
