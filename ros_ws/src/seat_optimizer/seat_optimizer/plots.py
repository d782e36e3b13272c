"""Figures of an optimization result (matplotlib, Agg; no pyplot, no global state).

More: docs/modules.md (`seat_optimizer.plots`).
"""

from __future__ import annotations

import numpy as np

from seat_common import figures
from seat_common.figures import agg_figure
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


def objective_axes(result: dict) -> tuple[str, str, str, str]:
    """(x key, y key, x label, y label): the comfort problem's (travel, SEAT) or the
    paper's (f, TR).
    """
    if "seat" in (result.get("baseline") or {}):
        return "travel_mm", "seat", "r.m.s. suspension travel [mm]", "SEAT (Wk) [1]"
    return "f_hz", "tr", "resonance frequency f [Hz]", "maximum transmissibility TR [1]"


def _points(rows, xk: str = "f_hz", yk: str = "tr") -> tuple[list, list]:
    rows = [r for r in rows or [] if r.get(yk) is not None and r.get(xk) is not None]
    return [r[xk] for r in rows], [r[yk] for r in rows]


def plot_objectives(ax, result: dict) -> None:
    """Samples, predicted and verified fronts, baseline and selected design on `ax`."""
    xk, yk, xlabel, ylabel = objective_axes(result)
    samples = result.get("sample_points") or result.get("sample_designs") or []
    f, tr = _points(samples, xk, yk)
    if f:
        ax.plot(f, tr, ".", color="0.6", label=f"LHS samples ({len(f)}, true model)")
    pred = sorted(result.get("predicted_front") or [], key=lambda p: p[xk])
    f, tr = _points(pred, xk, yk)
    if f:
        ax.plot(f, tr, "-", color="tab:green", lw=1, alpha=0.7, label="predicted front (surrogate)")
    front = sorted(result.get("pareto_front") or [], key=lambda p: p[xk])
    f, tr = _points(front, xk, yk)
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
    if base.get(yk) is not None and base.get(xk) is not None:
        ax.plot([base[xk]], [base[yk]], "ks", ms=7, label="baseline (default seat)")
    sel = result.get("selected") or {}
    sim, prd = sel.get("simulated") or {}, sel.get("predicted") or {}
    if sim.get(yk) is not None:
        ax.plot([sim[xk]], [sim[yk]], "r*", ms=14, label="selected (simulated)")
    if prd.get(yk) is not None:
        ax.plot([prd[xk]], [prd[yk]], "rx", ms=9, label="selected (prediction)")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)


def transmissibility_curves(result: dict, frequency_hz=None) -> dict:
    """{"frequency_hz", "before", "after" (None without a selected design), "friction"}:
    |H| of the cushion for the base seat and for it with the selected design.
    """
    cfg = OptimizerConfig.from_mapping(result["config"])
    base = base_seat_from_settings(cfg)
    f = (
        np.geomspace(F_MIN_HZ, F_MAX_HZ, 600)
        if frequency_hz is None
        else np.asarray(frequency_hz, float)
    )
    if cfg.problem == "comfort":  # the friction model under the damping test's sine
        from seat_sim.linearisation import sine_response

        base = base.replace(friction="coulomb", load_mass=cfg.damping_test_mass_kg)
        amp = 1e-3 * cfg.damping_test_amplitude_mm
        friction = (
            f"coulomb, harmonic balance: {cfg.damping_test_mass_kg:g} kg, "
            f"{cfg.damping_test_amplitude_mm:g} mm sine"
        )

        def magnitude(p):
            return sine_response(p, f, amp).transmissibility
    else:
        friction = cfg.friction if cfg.friction in model.LINEAR_MODES else "equivalent"

        def magnitude(p):
            return np.abs(model.frequency_response(p, f, friction))

    before = magnitude(base)
    after = None
    sel = result.get("selected") or {}
    if sel.get("params"):
        after = magnitude(seat_with(base, design_from_dict(sel["params"])))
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
    ax.set_title(f"frequency response ({c['friction']})", fontsize=9)


def optimization_figure(result: dict, title: str | None = None):
    """The two-panel figure of a result (a matplotlib Figure, not attached to pyplot)."""
    fig = agg_figure((12, 4.8), layout=None)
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
    """Write ``fig`` as PNG to ``path`` (format fixed, whatever the file name)."""
    figures.save_png(fig, path, dpi=110)
