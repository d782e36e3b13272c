"""The demo's outputs: JSON summary, PNG figures and a Markdown report (no rclpy).

Inputs are plain data gathered live by the demo (the analyzer's published spectra and
metrics before and after the optimization, the optimizer's result JSON) plus the recorded
bag, whose floor/cushion streams give the ISO 2631-1 weighted time histories.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from seat_analysis import plots
from seat_common.resources import config_path
from seat_sim.calibration import read_table_csv
from seat_sim.params import SeatParams


@dataclass
class StageMeasurement:
    """What the live analyzer reported at the end of one sweep."""

    name: str
    frequency_hz: list = field(default_factory=list)
    magnitude: list = field(default_factory=list)
    coherence: list = field(default_factory=list)
    metrics: dict = field(default_factory=dict)  # diagnostics KeyValues (floats where numeric)
    seat: dict = field(default_factory=dict)  # K1, C1, K2, C2 in SI during the stage
    t_start_s: float = math.nan  # sim time window of the stage (bag record time)
    t_end_s: float = math.nan

    def value(self, key: str) -> float:
        v = self.metrics.get(key, math.nan)
        try:
            return float(v)
        except (TypeError, ValueError):
            return math.nan

    def summary(self) -> dict:
        keys = (
            "resonance_frequency_hz",
            "peak_transmissibility",
            "seat_value",
            "damping_ratio",
            "floor_aw",
            "seat_aw",
            "floor_vdv",
            "seat_vdv",
            "samples",
        )
        out = {k: _num(self.value(k)) for k in keys}
        out["seat_params_SI"] = self.seat
        out["analyzer_status"] = str(self.metrics.get("_message", ""))
        return out


def _num(v):
    return v if isinstance(v, (int, float)) and math.isfinite(v) else None


def table1_points():
    """The paper's Table 1 experimental transmissibility (the bundled CSV)."""
    t = read_table_csv(config_path("seat_sim", "paper_table1.csv"))
    return t.frequency_hz, t.transmissibility


def _change(b: dict, a: dict, key: str):
    if b.get(key) and a.get(key) is not None:
        return 100.0 * (a[key] / b[key] - 1.0)
    return None


def constraint_rows(optimization: dict) -> list[dict]:
    """Each limit of the optimization with the default seat's and the selected design's
    values and margins (positive: met with room; the sign follows the limit's sense).
    """
    rows = []
    base = optimization.get("baseline") or {}
    for c in optimization.get("constraints") or []:
        sign = 1.0 if c.get("sense", "<=") == "<=" else -1.0
        b = base.get(c["name"])
        rows.append(
            {
                **c,
                "baseline_value": b,
                "baseline_margin": None if b is None else sign * (c["limit"] - b),
                "margin": sign * (c["limit"] - c["value"]),
            }
        )
    return rows


@dataclass
class DemoRun:
    """What a demo run gathered: the rig sweeps before and after the optimization, its
    result, the timing [s], the recorded bag and the floor-input stages (with their label).
    """

    before: StageMeasurement
    after: StageMeasurement
    optimization: dict
    timing: dict
    bag: str
    inputs: tuple[StageMeasurement, StageMeasurement] | None = None
    input_label: str = ""


def summary_json(run: DemoRun) -> dict:
    optimization = run.optimization
    b, a = run.before.summary(), run.after.summary()

    def change(key):
        return _change(b, a, key)

    selected = optimization.get("selected", {})
    return {
        "before": b,
        "after": a,
        "change_pct": {
            k: change(k)
            for k in ("peak_transmissibility", "resonance_frequency_hz", "seat_value", "seat_aw")
        },
        "selected": selected,
        "optimizer": {
            k: optimization.get(k)
            for k in (
                "samples",
                "surrogate",
                "baseline",
                "hypervolume",
                "constraints",
                "timing_s",
            )
        },
        "bag": run.bag,
        "timing_s": run.timing,
        **_input_summary(run.inputs, run.input_label),
        "constraints": constraint_rows(optimization),
    }


def _input_summary(inputs, label: str) -> dict:
    if not inputs:
        return {}
    bi, ai = (st.summary() for st in inputs)
    keys = ("seat_value", "seat_aw", "seat_vdv", "floor_aw")
    return {
        "input": label,
        "before_input": bi,
        "after_input": ai,
        "input_change_pct": {k: _change(bi, ai, k) for k in keys},
    }


def plot_transmissibility(path: Path, before: StageMeasurement, after: StageMeasurement) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.8))
    ax = fig.add_subplot()
    f1, tr1 = table1_points()
    for st, style in ((before, "-"), (after, "-")):
        if st.frequency_hz:
            ax.plot(
                st.frequency_hz,
                st.magnitude,
                style,
                lw=1.5,
                label=f"{st.name}: peak {st.value('peak_transmissibility'):.3f} at "
                f"{st.value('resonance_frequency_hz'):.2f} Hz",
            )
            ax.plot(
                [st.value("resonance_frequency_hz")],
                [st.value("peak_transmissibility")],
                "kv",
                ms=6,
            )
    ax.plot(f1, tr1, "ko", mfc="none", label="paper Table 1, experimental (5 mm dwell)")
    shown = [
        m
        for st in (before, after)
        for f, m in zip(st.frequency_hz, st.magnitude)
        if 0.3 <= f <= 20 and math.isfinite(m)
    ] + list(tr1)
    ax.set_ylim(0, 1.2 * max(shown))
    ax.set_xlim(0.3, 20)
    ax.set_xscale("log")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("transmissibility |H1| (cushion / floor)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Live analyzer, rig sweep 0.5-20 Hz at 2 m/s^2 r.m.s.")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _front_axes(optimization: dict) -> tuple[str, str, str, str]:
    """(x key, y key, x label, y label) of the objective space: the comfort problem's
    (travel, SEAT) or the paper's (f, TR).
    """
    if "seat" in ((optimization.get("baseline") or {}) | (optimization.get("selected") or {})):
        return "travel_mm", "seat", "r.m.s. suspension travel [mm]", "SEAT (Wk)"
    return "f_hz", "tr", "resonance frequency f [Hz]", "maximum transmissibility TR"


def plot_pareto(path: Path, optimization: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    xk, yk, xlabel, ylabel = _front_axes(optimization)
    fig = Figure(figsize=(7, 4.8))
    ax = fig.add_subplot()
    samples = optimization.get("sample_points") or []
    if samples:
        ax.plot(
            [s[xk] for s in samples],
            [s[yk] for s in samples],
            ".",
            color="0.6",
            label=f"sampled designs ({len(samples)}, true model)",
        )
    front = sorted(optimization.get("pareto_front") or [], key=lambda p: p[xk])
    if front:
        ax.plot(
            [p[xk] for p in front],
            [p[yk] for p in front],
            "o-",
            ms=4,
            label=f"verified Pareto front ({len(front)} designs, true model)",
        )
    base = optimization.get("baseline") or {}
    if base.get(yk) is not None:
        ax.plot([base[xk]], [base[yk]], "ks", label="baseline (default seat)")
    sel = optimization.get("selected") or {}
    if sel.get("simulated"):
        for key, style, size, what in (
            ("simulated", "r*", 14, "simulated"),
            ("predicted", "rx", 9, "surrogate prediction"),
        ):
            point = sel[key]
            ax.plot([point[xk]], [point[yk]], style, ms=size, label=f"selected ({what})")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    surrogate = (optimization.get("config") or {}).get("surrogate", "gabp")
    ax.set_title(
        f"Seat optimization: {'GA-BP' if surrogate == 'gabp' else surrogate.upper()}"
        " surrogate + NSGA-II, verified on the true model"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def suspension_travel(bag: str, stages: list[StageMeasurement]) -> dict:
    """r.m.s. and largest suspension deflection [mm] of each stage, from the recorded
    /seat/joint_states (joint `suspension`).
    """
    from seat_common import bag as bag_io

    stamps, travel = [], []
    with bag_io.open_bag(bag) as reader:
        for _, msgtype, _, raw in reader.messages(["/seat/joint_states"]):
            msg = reader.deserialize(raw, msgtype)
            if "suspension" in msg.name:
                stamps.append(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
                travel.append(msg.position[list(msg.name).index("suspension")])
    t, x = np.asarray(stamps), np.asarray(travel)
    out = {}
    for st in stages:
        sel = x[(t >= st.t_start_s) & (t <= st.t_end_s)]
        if len(sel) < 100:
            continue
        out[st.name] = {
            "travel_rms_mm": 1e3 * float(np.std(sel)),
            "travel_peak_mm": 1e3 * float(np.max(np.abs(sel))),
        }
    return out


def plot_weighted(path: Path, bag: str, stages: list[StageMeasurement]) -> dict:
    """Weighted running r.m.s. of floor and seat per stage, from the recorded bag."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from seat_common import bag as bag_io

    series = bag_io.read_series(bag, ("/seat/floor/imu", "/seat/cushion/imu"))
    floor, seat = series["/seat/floor/imu"], series["/seat/cushion/imu"]
    fig = Figure(figsize=(8, 3.2 * len(stages)))
    out = {}
    for i, st in enumerate(stages):
        ax = fig.add_subplot(len(stages), 1, i + 1)
        sf = (floor.stamp_s >= st.t_start_s) & (floor.stamp_s <= st.t_end_s)
        ss = (seat.stamp_s >= st.t_start_s) & (seat.stamp_s <= st.t_end_s)
        if sf.sum() < 100 or ss.sum() < 100:
            ax.set_title(f"{st.name}: not enough recorded samples")
            continue
        hist = plots.weighted_histories(
            floor.stamp_s[sf], floor.value[sf], seat.stamp_s[ss], seat.value[ss], {}
        )
        plots.plot_weighted_histories(ax, hist)
        ax.set_title(f"{st.name}: ISO 2631-1 Wk weighted running r.m.s. (recorded bag)")
        out[st.name] = {
            "floor_aw": hist.aw["floor"],
            "seat_aw": hist.aw["seat"],
            "floor_mtvv": hist.mtvv["floor"],
            "seat_mtvv": hist.mtvv["seat"],
        }
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return out


def _fmt(v, spec=".3f"):
    return "n/a" if v is None else format(v, spec)


def _input_lines(summary: dict) -> list[str]:
    if "before_input" not in summary:
        return []
    bi, ai, c = summary["before_input"], summary["after_input"], summary["input_change_pct"]
    tb, ta = summary.get("before_input_travel") or {}, summary.get("after_input_travel") or {}
    rows = [
        ("SEAT (Wk)", "seat_value", bi, ai, c.get("seat_value")),
        ("seat a_w [m/s^2]", "seat_aw", bi, ai, c.get("seat_aw")),
        ("seat VDV [m/s^1.75]", "seat_vdv", bi, ai, c.get("seat_vdv")),
        ("floor a_w [m/s^2]", "floor_aw", bi, ai, c.get("floor_aw")),
        ("suspension travel r.m.s. [mm]", "travel_rms_mm", tb, ta, None),
        ("suspension travel, largest [mm]", "travel_peak_mm", tb, ta, None),
    ]
    lines = [
        f"## Under the floor input {summary['input']}",
        "",
        "Measured live by the analyzer (SEAT, a_w, VDV) and from the recorded joint states "
        "(travel), the default seat and the optimized seat under the same input.",
        "",
        "| | before (default seat) | after (optimized) | change |",
        "|---|---|---|---|",
    ]
    for label, key, b, a, ch in rows:
        if ch is None and b.get(key) and a.get(key) is not None:
            ch = 100.0 * (a[key] / b[key] - 1.0)
        lines.append(
            f"| {label} | {_fmt(b.get(key))} | {_fmt(a.get(key))} | {_fmt(ch, '+.1f')} % |"
        )
    return [*lines, ""]


def _unit(unit: str) -> str:
    return "" if unit in ("", "1", "-") else f" {unit}"


def _constraint_lines(summary: dict) -> list[str]:
    rows = summary.get("constraints") or []
    if not rows:
        return []
    lines = [
        "## Constraints (true model: the friction model simulated)",
        "",
        "| limit | default seat | optimized | margin | met | active | source |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['name']} {r['sense']} {r['limit']:g}{_unit(r.get('unit', ''))} | "
            f"{_fmt(r['baseline_value'])} | {_fmt(r['value'])} | {_fmt(r['margin'], '+.3f')} "
            f"| {'yes' if r['met'] else 'NO'} | {'**active**' if r['active'] else '-'} | "
            f"{r.get('source', '')} |"
        )
    active = [r["name"] for r in rows if r["active"]]
    unmet = [r["name"] for r in rows if not r["met"]]
    lines += [
        "",
        f"Active constraints: {', '.join(active) if active else 'none'}. "
        + (f"NOT met: {', '.join(unmet)}." if unmet else "Every constraint is met."),
        "",
    ]
    return lines


def _prediction_lines(sel: dict) -> list[str]:
    p, s = sel.get("predicted") or {}, sel.get("simulated") or {}
    keys = [k for k in ("seat", "travel_mm", "tr", "f_hz") if k in p and k in s]
    if not keys:
        return []
    lines = ["| | surrogate prediction | true model | error |", "|---|---|---|---|"]
    for k in keys:
        err = 100 * (p[k] / s[k] - 1) if s[k] else None
        lines.append(f"| {k} | {_fmt(p[k])} | {_fmt(s[k])} | {_fmt(err, '+.2f')} % |")
    return [*lines, ""]


def markdown(summary: dict, images: dict[str, str]) -> str:
    b, a, c = summary["before"], summary["after"], summary["change_pct"]
    sel = summary.get("selected") or {}
    params = sel.get("params") or {}
    fmt = _fmt
    under = f" and under the floor input {summary['input']}" if "input" in summary else ""
    lines = [
        "# seatvib demo report",
        "",
        "The simulator ran the rig protocol (0.5-20 Hz sine sweep, 2 m/s^2 r.m.s.)"
        f"{under} on the default seat while the analyzer measured it live and record_bag "
        "recorded it; the optimizer's `optimize` service returned a design, `apply` pushed "
        "it to the simulator, and the same stages were measured again.",
        "",
        *_input_lines(summary),
        "## Rig sweep",
        "",
        "| | before (default seat) | after (optimized) | change |",
        "|---|---|---|---|",
        f"| peak transmissibility | {fmt(b['peak_transmissibility'])} | "
        f"{fmt(a['peak_transmissibility'])} | {fmt(c['peak_transmissibility'], '+.1f')} % |",
        f"| resonance frequency [Hz] | {fmt(b['resonance_frequency_hz'])} | "
        f"{fmt(a['resonance_frequency_hz'])} | {fmt(c['resonance_frequency_hz'], '+.1f')} % |",
        f"| SEAT (Wk) | {fmt(b['seat_value'])} | {fmt(a['seat_value'])} | "
        f"{fmt(c['seat_value'], '+.1f')} % |",
        f"| seat a_w [m/s^2] | {fmt(b['seat_aw'])} | {fmt(a['seat_aw'])} | "
        f"{fmt(c['seat_aw'], '+.1f')} % |",
        "",
        *_constraint_lines(summary),
        "## Selected design",
        "",
        "| K1 [N/mm] | C1 [N s/mm] | K2 [N/mm] | C2 [N s/mm] |",
        "|---|---|---|---|",
        "| "
        + " | ".join(
            fmt(params.get(k), ".2f")
            for k in ("K1_N_per_mm", "C1_Ns_per_mm", "K2_N_per_mm", "C2_Ns_per_mm")
        )
        + " |",
        "",
        *_prediction_lines(sel),
    ]
    for title, name in images.items():
        lines += [f"## {title}", "", f"![{title}]({name})", ""]
    lines += [
        f"Recorded bag: `{summary['bag']}`. Timing [s]: "
        + ", ".join(f"{k} {v:.1f}" for k, v in summary["timing_s"].items()),
        "",
    ]
    return "\n".join(lines)


def write_outputs(out: Path, *args, **kwargs) -> dict:
    """summary.json, optimization.json, report.md and the figures in `out` of a demo run
    (the arguments after `out` those of DemoRun); returns the summary.
    """
    run = DemoRun(*args, **kwargs)
    images = {
        "Transmissibility before and after": "transmissibility.png",
        "Pareto front": "pareto_front.png",
        "ISO 2631-1 weighted time histories": "weighted_histories.png",
    }
    plot_transmissibility(out / images["Transmissibility before and after"], run.before, run.after)
    plot_pareto(out / images["Pareto front"], run.optimization)
    stages = list(run.inputs) if run.inputs else [run.before, run.after]
    weighted = plot_weighted(out / images["ISO 2631-1 weighted time histories"], run.bag, stages)
    summary = summary_json(run)
    summary["recorded_weighted"] = weighted
    if run.inputs:
        travel = suspension_travel(run.bag, list(run.inputs))
        for st in run.inputs:
            summary[f"{st.name}_travel"] = travel.get(st.name)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=_json_default))
    (out / "optimization.json").write_text(
        json.dumps(run.optimization, indent=2, default=_json_default)
    )
    (out / "report.md").write_text(markdown(summary, images))
    return summary


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, SeatParams):
        return o.to_dict()
    raise TypeError(type(o).__name__)
