"""Figures of an optimization result (matplotlib, Agg; no pyplot, no global state).

More: docs/modules.md (`seat_optimizer.plots`).
"""

from __future__ import annotations

import numpy as np

from seat_sim import model

from .config import OptimizerConfig
from .problems.seat_model import base_seat_from_settings
from .space import design_from_dict, seat_with

__all__ = [
    "optimization_figure",
    "plot_objectives",
    "plot_transmissibility",
    "save_png",
    "transmissibility_curves",
]

F_MIN_HZ, F_MAX_HZ = 0.5, 20.0


def _points(rows) -> tuple[list, list]:
    rows = [r for r in rows or [] if r.get("tr") is not None and r.get("f_hz") is not None]
    return [r["f_hz"] for r in rows], [r["tr"] for r in rows]


def plot_objectives(ax, result: dict) -> None:
    """Samples, predicted and verified fronts, baseline and selected design on `ax`."""
    samples = result.get("sample_points") or result.get("sample_designs") or []
    f, tr = _points(samples)
    if f:
        ax.plot(f, tr, ".", color="0.6", label=f"LHS samples ({len(f)}, true model)")
    pred = sorted(result.get("predicted_front") or [], key=lambda p: p["f_hz"])
    f, tr = _points(pred)
    if f:
        ax.plot(f, tr, "-", color="tab:green", lw=1, alpha=0.7, label="predicted front (surrogate)")
    front = sorted(result.get("pareto_front") or [], key=lambda p: p["f_hz"])
    f, tr = _points(front)
    if f:
        ax.plot(
            f,
            tr,
            "o-",
            color="tab:blue",
            ms=4,
            lw=1,
            label=f"verified Pareto front ({len(f)}, true model)",
        )
    base = result.get("baseline") or {}
    if base.get("tr") is not None and base.get("f_hz") is not None:
        ax.plot([base["f_hz"]], [base["tr"]], "ks", ms=7, label="baseline (default seat)")
    sel = result.get("selected") or {}
    sim, prd = sel.get("simulated") or {}, sel.get("predicted") or {}
    if sim.get("tr") is not None:
        ax.plot([sim["f_hz"]], [sim["tr"]], "r*", ms=14, label="selected (simulated)")
    if prd.get("tr") is not None:
        ax.plot([prd["f_hz"]], [prd["tr"]], "rx", ms=9, label="selected (prediction)")
    ax.set_xlabel("resonance frequency f [Hz]")
    ax.set_ylabel("maximum transmissibility TR [1]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)


def transmissibility_curves(result: dict, frequency_hz=None) -> dict:
    """{"frequency_hz", "before", "after" (None without a selected design), "friction"}:
    |H| of the cushion for the base seat and for it with the selected design.
    """
    cfg = OptimizerConfig.from_mapping(result["config"])
    base = base_seat_from_settings(cfg)
    friction = cfg.friction if cfg.friction in model.LINEAR_MODES else "equivalent"
    f = (
        np.geomspace(F_MIN_HZ, F_MAX_HZ, 600)
        if frequency_hz is None
        else np.asarray(frequency_hz, float)
    )
    before = np.abs(model.frequency_response(base, f, friction))
    after = None
    sel = result.get("selected") or {}
    if sel.get("params"):
        seat = seat_with(base, design_from_dict(sel["params"]))
        after = np.abs(model.frequency_response(seat, f, friction))
    return {"frequency_hz": f, "before": before, "after": after, "friction": friction}


def plot_transmissibility(ax, result: dict) -> None:
    """Before/after transmissibility curves on `ax` (log frequency axis)."""
    c = transmissibility_curves(result)
    f = c["frequency_hz"]
    for key, color, label in (
        ("before", "k", "before (default seat)"),
        ("after", "tab:red", "after (selected design)"),
    ):
        mag = c[key]
        if mag is None:
            continue
        i = int(np.argmax(mag))
        ax.plot(f, mag, color=color, label=f"{label}: peak {mag[i]:.3f} at {f[i]:.2f} Hz")
        ax.plot([f[i]], [mag[i]], "o", color=color, ms=5)
    ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
    ax.set_xscale("log")
    ax.set_xlim(F_MIN_HZ, F_MAX_HZ)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("transmissibility |H| (cushion / floor)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"exact frequency response ({c['friction']} friction)", fontsize=9)


def optimization_figure(result: dict, title: str | None = None):
    """The two-panel figure of a result (a matplotlib Figure, not attached to pyplot)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4.8))
    ax1, ax2 = fig.subplots(1, 2)
    plot_objectives(ax1, result)
    cfg = result.get("config") or {}
    ax1.set_title(
        f"{cfg.get('surrogate', 'gabp').upper()} surrogate + NSGA-II "
        f"(seed {cfg.get('seed', 0)}, {result.get('samples', '?')} samples)",
        fontsize=9,
    )
    plot_transmissibility(ax2, result)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def save_png(fig, path) -> None:
    fig.savefig(path, format="png", dpi=110)
