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


def summary_json(
    before: StageMeasurement, after: StageMeasurement, optimization: dict, timing: dict, bag: str
) -> dict:
    b, a = before.summary(), after.summary()

    def change(key):
        if b.get(key) and a.get(key) is not None:
            return 100.0 * (a[key] / b[key] - 1.0)
        return None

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
            for k in ("samples", "surrogate", "baseline", "hypervolume", "timing_s")
        },
        "bag": bag,
        "timing_s": timing,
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


def plot_pareto(path: Path, optimization: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4.8))
    ax = fig.add_subplot()
    samples = optimization.get("sample_points") or []
    if samples:
        ax.plot(
            [s["f_hz"] for s in samples],
            [s["tr"] for s in samples],
            ".",
            color="0.6",
            label=f"sampled designs ({len(samples)}, true model)",
        )
    front = sorted(optimization.get("pareto_front") or [], key=lambda p: p["f_hz"])
    if front:
        ax.plot(
            [p["f_hz"] for p in front],
            [p["tr"] for p in front],
            "o-",
            ms=4,
            label="verified Pareto front (true model)",
        )
    base = optimization.get("baseline") or {}
    if base.get("tr") is not None:
        ax.plot([base["f_hz"]], [base["tr"]], "ks", label="baseline (default seat)")
    sel = optimization.get("selected") or {}
    if sel.get("simulated"):
        ax.plot(
            [sel["simulated"]["f_hz"]],
            [sel["simulated"]["tr"]],
            "r*",
            ms=14,
            label="selected (simulated)",
        )
        ax.plot(
            [sel["predicted"]["f_hz"]],
            [sel["predicted"]["tr"]],
            "rx",
            ms=9,
            label="selected (surrogate prediction)",
        )
    ax.set_xlabel("resonance frequency f [Hz]")
    ax.set_ylabel("maximum transmissibility TR")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    surrogate = (optimization.get("config") or {}).get("surrogate", "gabp")
    ax.set_title(
        f"Seat optimization: {'GA-BP' if surrogate == 'gabp' else surrogate.upper()}"
        " surrogate + NSGA-II, verified on the true model"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)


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


def markdown(summary: dict, images: dict[str, str]) -> str:
    b, a, c = summary["before"], summary["after"], summary["change_pct"]
    sel = summary.get("selected") or {}
    params = sel.get("params") or {}

    def fmt(v, spec=".3f"):
        return "n/a" if v is None else format(v, spec)

    lines = [
        "# seatvib demo report",
        "",
        "The simulator ran the rig protocol (0.5-20 Hz sine sweep, 2 m/s^2 r.m.s.) on the "
        "default seat while the analyzer measured it live and record_bag recorded it; the "
        "optimizer's `optimize` service returned a design, `apply` pushed it to the "
        "simulator, and the same sweep was measured again.",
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
    ]
    if sel.get("predicted") and sel.get("simulated"):
        p, s = sel["predicted"], sel["simulated"]
        lines += [
            "| | surrogate prediction | true model | error |",
            "|---|---|---|---|",
            f"| TR | {fmt(p['tr'])} | {fmt(s['tr'])} | "
            f"{fmt(100 * (p['tr'] / s['tr'] - 1), '+.2f')} % |",
            f"| f [Hz] | {fmt(p['f_hz'])} | {fmt(s['f_hz'])} | "
            f"{fmt(100 * (p['f_hz'] / s['f_hz'] - 1), '+.2f')} % |",
            "",
        ]
    for title, name in images.items():
        lines += [f"## {title}", "", f"![{title}]({name})", ""]
    lines += [
        f"Recorded bag: `{summary['bag']}`. Timing [s]: "
        + ", ".join(f"{k} {v:.1f}" for k, v in summary["timing_s"].items()),
        "",
    ]
    return "\n".join(lines)


def write_outputs(
    out: Path,
    before: StageMeasurement,
    after: StageMeasurement,
    optimization: dict,
    timing: dict,
    bag: str,
) -> dict:
    images = {
        "Transmissibility before and after": "transmissibility.png",
        "Pareto front": "pareto_front.png",
        "ISO 2631-1 weighted time histories": "weighted_histories.png",
    }
    plot_transmissibility(out / images["Transmissibility before and after"], before, after)
    plot_pareto(out / images["Pareto front"], optimization)
    weighted = plot_weighted(
        out / images["ISO 2631-1 weighted time histories"], bag, [before, after]
    )
    summary = summary_json(before, after, optimization, timing, bag)
    summary["recorded_weighted"] = weighted
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=_json_default))
    (out / "optimization.json").write_text(
        json.dumps(optimization, indent=2, default=_json_default)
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
