"""Daily vibration exposure: A(8) and the daily VDV of the seat's weighted axes (ISO 2631-1
clause 6 and Annex B, Directive 2002/44/EC Art. 3 and Annex B), and the seat's horizontal
axes (Wd) beside the analysed vertical one (no ROS). docs/analysis.md, "Daily exposure".
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import ClassVar

from . import ingest
from .comfort import ComfortMetrics
from .weighting import WeightingFilter

REFERENCE_H = 8.0  # T0 of A(8) [h]
AXIS_FACTORS = {"x": 1.4, "y": 1.4, "z": 1.0}  # k of ISO 2631-1 clause 8.2.2 (seated)
HORIZONTAL = ("x", "y")
# Directive 2002/44/EC Art. 3(2): whole-body exposure action and limit values
A8_ACTION_MPS2, A8_LIMIT_MPS2 = 0.5, 1.15
VDV_ACTION_MPS175, VDV_LIMIT_MPS175 = 9.1, 21.0


def a8(aw: float, exposure_h: float) -> float:
    """A(8) = a_w sqrt(T / T0) [m/s^2] of a (k-scaled) a_w over a daily exposure T [h]."""
    return aw * math.sqrt(exposure_h / REFERENCE_H)


def vdv_day(vdv: float, measured_s: float, exposure_h: float) -> float:
    """VDV_day = VDV_meas (T_day / T_meas)^(1/4) [m/s^1.75] (ISO 2631-1 Annex B.3)."""
    if not measured_s > 0:
        return math.nan
    return vdv * (exposure_h * 3600.0 / measured_s) ** 0.25


def hours_to_a8(aw: float, value: float) -> float:
    """Daily exposure [h] at which A(8) of the (k-scaled) a_w reaches `value` (inf at 0)."""
    if not math.isfinite(aw):
        return math.nan
    return math.inf if aw <= 0 else REFERENCE_H * (value / aw) ** 2


def hours_to_vdv(vdv: float, measured_s: float, value: float) -> float:
    """Daily exposure [h] at which the extrapolated VDV reaches `value` (inf at 0)."""
    if not (math.isfinite(vdv) and measured_s > 0):
        return math.nan
    return math.inf if vdv <= 0 else measured_s / 3600.0 * (value / vdv) ** 4


def axis_values(result) -> dict[str, dict]:
    """axis -> {"aw", "vdv", "measured_s"} (k-scaled) of every axis the result holds: z from
    the analysed seat stream when it is Wk weighted, x/y from ``result.seat_axes``.
    """
    out = {}
    if result.weighting == "Wk":
        out["z"] = {
            "aw": result.seat.aw,
            "vdv": result.seat.vdv,
            "measured_s": result.seat_measured_s,
        }
    for axis, v in result.seat_axes.items():
        k = AXIS_FACTORS[axis]
        out[axis] = {"aw": k * v["aw"], "vdv": k * v["vdv"], "measured_s": v["measured_s"]}
    return {a: v for a, v in out.items() if math.isfinite(v["aw"]) and v["measured_s"] > 0}


def dominant(result, key: str) -> tuple[str, dict] | None:
    """(axis, values) of the axis with the highest k-scaled `key` ("aw" or "vdv")."""
    axes = axis_values(result)
    if not axes:
        return None
    axis = max(axes, key=lambda a: (axes[a][key], a == "z"))
    return axis, axes[axis]


class HorizontalAxes:
    """The seat's x and y accelerations (same stamps as the analysed axis), through the
    ingestion (alignment, rejection, gaps, DC removal) and Wd into ComfortMetrics. The
    aligner's two streams carry x and y here.
    """

    STREAMS: ClassVar[dict[str, str]] = dict(zip(HORIZONTAL, ingest.STREAMS))  # axis -> stream

    def __init__(self, aligner: ingest.StreamAligner) -> None:
        self._aligner = aligner
        self._filters: dict[str, WeightingFilter] = {}
        self._metrics: dict[str, ComfortMetrics] = {}

    def push(self, axis: str, stamps_s, values) -> None:
        self._aligner.push(self.STREAMS[axis], stamps_s, values)

    def push_sample(self, axis: str, stamp_s: float, value: float) -> None:
        self._aligner.push_sample(self.STREAMS[axis], stamp_s, value)

    def process(self, final: bool = False) -> None:
        blocks = self._aligner.flush() if final else self._aligner.pull()
        for b in blocks:
            if not self._metrics:
                for axis in HORIZONTAL:
                    self._filters[axis] = WeightingFilter("Wd", b.fs)
                    self._metrics[axis] = ComfortMetrics(b.fs, history_rate_hz=None)
            for axis, stream in self.STREAMS.items():
                if b.starts_new_segment:
                    self._filters[axis].reset()
                self._metrics[axis].update(self._filters[axis].process(getattr(b, stream)))

    def values(self) -> Mapping[str, dict]:
        """axis -> {"aw", "vdv", "measured_s"} (Wd weighted, before the factor k)."""
        return {
            axis: {"aw": m.aw, "vdv": m.vdv, "measured_s": m.duration_s}
            for axis, m in self._metrics.items()
        }
