"""The fleet report's figures (matplotlib, Agg, no pyplot): per bag resonance and peak TR,
exposure against the action/limit values, drift per vehicle. Each returns a Figure or None
when the table has nothing to draw.
"""

from __future__ import annotations

import math

from seat_common.figures import agg_figure

from .drift import QUANTITIES, VehicleDrift
from .report import A8_ACTION, A8_LIMIT, VDV_ACTION, VDV_LIMIT


def _figure(n: int, width: float = 10.0):
    fig = agg_figure((width, 3.2 * n))
    return fig, fig.subplots(n, 1, squeeze=False)[:, 0]


def _value(row: dict, key: str) -> float:
    v = row.get(key)
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else math.nan


def _bar_panel(ax, rows, key, label, lines=()) -> None:
    names = [r["bag"] for r in rows]
    values = [_value(r, key) for r in rows]
    ax.bar(range(len(rows)), [0 if math.isnan(v) else v for v in values], color="tab:blue")
    for level, text, color in lines:
        ax.axhline(level, color=color, linestyle="--", linewidth=1)
        ax.annotate(
            text,
            (1.0, level),
            xycoords=("axes fraction", "data"),
            ha="right",
            va="bottom",
            fontsize=8,
            color=color,
        )
    ax.set_ylabel(label)
    ax.set_xticks(
        range(len(rows)), [n.rsplit("/", 1)[-1] for n in names], rotation=30, ha="right", fontsize=7
    )
    ax.grid(axis="y", alpha=0.3)


def bags_figure(rows: list[dict]):
    """Resonance frequency and peak transmissibility of every analysed bag."""
    ok = [r for r in rows if not r.get("error")]
    if not ok:
        return None
    fig, (a, b) = _figure(2)
    _bar_panel(a, ok, "resonance_frequency_hz", "resonance [Hz]")
    _bar_panel(b, ok, "peak_transmissibility", "peak TR")
    fig.suptitle("Transmissibility per bag", fontsize=11)
    return fig


def exposure_figure(rows: list[dict]):
    """A(8) and VDV per bag against the action and limit values; None without exposure."""
    ok = [r for r in rows if not r.get("error")]
    if not any(math.isfinite(_value(r, "a8_mps2")) for r in ok):
        return None
    fig, (a, b) = _figure(2)
    _bar_panel(
        a,
        ok,
        "a8_mps2",
        "A(8) [m/s^2]",
        [(A8_ACTION, "action value", "tab:orange"), (A8_LIMIT, "limit value", "tab:red")],
    )
    _bar_panel(
        b,
        ok,
        "vdv_mps175",
        "VDV [m/s^1.75]",
        [(VDV_ACTION, "action value", "tab:orange"), (VDV_LIMIT, "limit value", "tab:red")],
    )
    fig.suptitle("Daily exposure per bag (Directive 2002/44/EC)", fontsize=11)
    return fig


def drift_figure(drifts: list[VehicleDrift]):
    """Per quantity, each vehicle's values over its bags in time order; None without
    vehicles.
    """
    if not drifts:
        return None
    fig, axes = _figure(len(QUANTITIES))
    for ax, (key, label, unit) in zip(axes, QUANTITIES, strict=True):
        for d in drifts:
            ax.plot(
                range(1, len(d.rows) + 1),
                [_value(r, key) for r in d.rows],
                marker="o",
                label=d.vehicle,
            )
        ax.set_ylabel(f"{label} [{unit}]" if unit else label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("bag of the vehicle (time order)")
    axes[0].legend(fontsize=8, ncol=min(4, len(drifts)))
    fig.suptitle("Drift per vehicle", fontsize=11)
    return fig
