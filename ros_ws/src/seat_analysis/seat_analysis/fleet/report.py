"""The fleet report (Markdown): the bags, daily exposure against the Directive 2002/44/EC
action and limit values, resonance/damping drift per vehicle, the doubtful bags, plots.
"""

from __future__ import annotations

import math

from .drift import QUANTITIES, VehicleDrift

# Directive 2002/44/EC Art. 3 (whole-body vibration): exposure action / limit values
A8_ACTION, A8_LIMIT = 0.5, 1.15  # m/s^2
VDV_ACTION, VDV_LIMIT = 9.1, 21.0  # m/s^1.75


def _num(value, spec: str = ".3f") -> str:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    return f"{value:{spec}}" if ok else "n/a"


def _pct(value) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:+.1f} %"


def judge(value, action: float, limit: float) -> str:
    """'LIMIT' at or above the limit value, 'ACTION' at or above the action value, else 'ok'
    ('n/a' without a value).
    """
    if not (isinstance(value, int | float) and math.isfinite(value)):
        return "n/a"
    return "LIMIT" if value >= limit else "ACTION" if value >= action else "ok"


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _table(head: list[str], rows: list[list]) -> list[str]:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(_cell(c) for c in r) + " |" for r in rows]
    return lines


def _exposure(rows: list[dict], daily_h) -> list[str]:
    out = ["## Daily exposure", ""]
    if not any(isinstance(r.get("a8_mps2"), float) for r in rows):
        return out + [
            "No exposure values: the per-bag analysis (analyze_bag) gives no A(8)/VDV.",
            "",
        ]
    day = f"{daily_h:g} h" if isinstance(daily_h, int | float) else "the analysis' default"
    out += [
        f"A(8) and VDV of the seat for a daily exposure of {day}, against the action / limit "
        f"values of Directive 2002/44/EC: A(8) {A8_ACTION} / {A8_LIMIT} m/s^2, VDV "
        f"{VDV_ACTION} / {VDV_LIMIT} m/s^1.75.",
        "",
    ]
    body = []
    for r in rows:
        if r.get("error"):
            continue
        a8, vdv = r.get("a8_mps2"), r.get("vdv_mps175")
        body.append(
            [
                r["bag"],
                r.get("vehicle") or "",
                _num(r.get("duration_s"), ".1f"),
                _num(a8),
                judge(a8, A8_ACTION, A8_LIMIT),
                _num(vdv, ".2f"),
                judge(vdv, VDV_ACTION, VDV_LIMIT),
            ]
        )
    head = ["bag", "vehicle", "duration [s]", "A(8) [m/s^2]", "A(8)", "VDV [m/s^1.75]", "VDV"]
    counts = {k: sum(1 for b in body if k in (b[4], b[6])) for k in ("ACTION", "LIMIT")}
    return out + [
        f"{counts['LIMIT']} bag(s) at or above a limit value, {counts['ACTION']} at or above "
        "an action value (and below the limit).",
        "",
        *_table(head, body),
        "",
    ]


def _drift(drifts: list[VehicleDrift], warn_pct: float, rule: str) -> list[str]:
    out = ["## Resonance and damping drift per vehicle", ""]
    if not drifts:
        return out + [
            f"No vehicle names (--vehicle-from {rule}): the bags are not named or tagged per "
            "vehicle.",
            "",
        ]
    out += [
        "Each vehicle's last bag against its first (time order); moves beyond "
        f"+-{warn_pct:g} % are flagged.",
        "",
    ]
    head = ["vehicle", "bags"]
    for _, label, unit in QUANTITIES:
        head += [f"{label} first -> last{f' [{unit}]' if unit else ''}", "change"]
    head.append("flag")
    body = []
    for d in drifts:
        cells: list = [d.vehicle, len(d.rows)]
        for key, _, _ in QUANTITIES:
            cells += [f"{_num(d.first[key])} -> {_num(d.last[key])}", _pct(d.change[key])]
        flags = d.flagged(warn_pct)
        cells.append(("DRIFT: " + ", ".join(flags)) if flags else "ok")
        body.append(cells)
    return out + _table(head, body) + [""]


def _problems(rows: list[dict]) -> list[str]:
    bad = [r for r in rows if r.get("status") != "OK"]
    out = ["## Bags with errors or warnings", ""]
    if not bad:
        return out + ["None: every bag reads OK.", ""]
    body = []
    for r in bad:
        why = r.get("error") or "; ".join(r.get("warnings") or []) or ""
        body.append([r["bag"], r.get("status") or "", why])
    return out + _table(["bag", "status", "why"], body) + [""]


def report_markdown(
    rows: list[dict],
    drifts: list[VehicleDrift],
    facts: dict,
    plots: list[str],
) -> str:
    """The report text. ``rows``: the table's rows (pyarrow to_pylist); ``facts``: engine,
    vehicle_from, drift_warn_pct, daily_exposure_h; ``plots``: PNG names beside it.
    """
    ok = [r for r in rows if not r.get("error")]
    hours = sum(r.get("duration_s") or 0.0 for r in ok) / 3600.0
    vehicles = sorted({r["vehicle"] for r in rows if r.get("vehicle")})
    lines = [
        "# Fleet report",
        "",
        f"{len(rows)} bag(s): {len(ok)} analysed ({hours:.3g} bag-hours), "
        f"{len(rows) - len(ok)} with an error; {len(vehicles)} vehicle(s)"
        f"{': ' + ', '.join(vehicles) if vehicles else ''}. Engine: {facts['engine']}. "
        "Per bag: the analyze_bag analysis; every value is in fleet.parquet.",
        "",
    ]
    lines += _exposure(rows, facts.get("daily_exposure_h"))
    lines += _drift(drifts, facts["drift_warn_pct"], facts["vehicle_from"])
    lines += _problems(rows)
    if plots:
        lines += ["## Plots", ""] + [f"![{p}]({p})" for p in plots] + [""]
    return "\n".join(lines)
