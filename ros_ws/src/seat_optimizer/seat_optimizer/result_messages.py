"""What the optimizer node publishes of a result: the Pareto front as a Float64MultiArray,
the selected design in SI for `apply`, and the summary and KeyValues of its diagnostics.
"""

from __future__ import annotations

import math

from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from .space import DESIGN_KEYS, DESIGN_VARIABLES, SI_PER_PAPER_UNIT

FRONT_ROWS = ("K1", "C1", "K2", "C2", "tr", "f_hz")


def fmt(value) -> str:
    """A diagnostic value as text (n/a for None and non-finite numbers)."""
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:.6g}" if math.isfinite(value) else "n/a"
    return str(value)


def selected_si(result: dict | None) -> dict[str, float] | None:
    """K1, C1, K2, C2 [N/m, N s/m] of the result's selected design (None if there is none)."""
    sel = (result or {}).get("selected")
    if not sel or not sel.get("params"):
        return None
    params = sel["params"]
    return {
        var: float(params[key]) * SI_PER_PAPER_UNIT
        for var, key in zip(DESIGN_VARIABLES, DESIGN_KEYS)
    }


def pareto_front_message(result: dict) -> Float64MultiArray:
    """The 6 x n front: rows K1, C1, K2, C2 (SI), tr, f_hz; NaN for a missing value."""
    front = result.get("pareto_front") or []
    n = len(front)
    rows = []
    for key in DESIGN_KEYS:
        rows.append([float(p[key]) * SI_PER_PAPER_UNIT for p in front])
    for key in ("tr", "f_hz"):
        rows.append([math.nan if p.get(key) is None else float(p[key]) for p in front])
    msg = Float64MultiArray()
    msg.layout.dim = [
        MultiArrayDimension(label="quantity", size=len(FRONT_ROWS), stride=len(FRONT_ROWS) * n),
        MultiArrayDimension(label="design", size=n, stride=n),
    ]
    msg.layout.data_offset = 0
    msg.data = [v for row in rows for v in row]
    return msg


def result_summary(result: dict) -> str:
    sel = result.get("selected") or {}
    sim = sel.get("simulated") or {}
    base = result.get("baseline") or {}
    return (
        f"selected TR {fmt(sim.get('tr'))} at {fmt(sim.get('f_hz'))} Hz (baseline "
        f"TR {fmt(base.get('tr'))} at {fmt(base.get('f_hz'))} Hz), "
        f"{len(result.get('pareto_front') or [])} front designs"
    )


def result_values(result: dict) -> dict:
    """The diagnostics' KeyValues of a result: the selected design, each of its outputs
    (simulated, predicted, baseline, reduction) and the front's size and hypervolume.
    """
    values: dict = {}
    sel = result.get("selected") or {}
    base = result.get("baseline") or {}
    for key, v in (sel.get("params") or {}).items():
        values[f"selected_{key}"] = v
    red = (base.get("reduction_pct") or {}).get("vs_baseline") or {}
    for key in sel.get("simulated") or ("tr", "f_hz"):
        values[f"selected_{key}"] = (sel.get("simulated") or {}).get(key)
        values[f"selected_predicted_{key}"] = (sel.get("predicted") or {}).get(key)
        values[f"baseline_{key}"] = base.get(key)
        values[f"reduction_{key}_pct"] = red.get(key)
    values["front_designs"] = len(result.get("pareto_front") or [])
    values["hypervolume_verified"] = (result.get("hypervolume") or {}).get("verified")
    values["result_time_s"] = (result.get("timing_s") or {}).get("total")
    return values
