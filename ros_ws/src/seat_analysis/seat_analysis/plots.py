"""Figures of a seat analysis (matplotlib, Agg; no pyplot, no global state).

More: docs/modules.md (`seat_analysis.plots`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seat_common import figures
from seat_common.figures import agg_figure

from . import analysis, comfort

__all__ = [
    "WeightedHistories",
    "analysis_figure",
    "plot_coherence",
    "plot_transmissibility",
    "plot_weighted_histories",
    "save_png",
    "weighted_histories",
]

FLOOR_COLOR = "tab:blue"
SEAT_COLOR = "tab:orange"
LOW_COHERENCE_COLOR = "tab:red"


@dataclass
class WeightedHistories:
    """Running r.m.s. of the weighted floor and seat accelerations on one time axis.

    t_s: time since the first aligned sample [s] (gaps keep their real length);
    floor_rms / seat_rms: running r.m.s. [m/s^2] at t_s (history_rate_hz); aw / mtvv per
    stream (dicts keyed "floor", "seat"), kind: the weighting, tau_s: integration time.
    """

    t_s: np.ndarray
    floor_rms: np.ndarray
    seat_rms: np.ndarray
    aw: dict
    mtvv: dict
    kind: str
    tau_s: float


def weighted_histories(
    floor_stamps,
    floor_values,
    seat_stamps,
    seat_values,
    settings: dict | None = None,
    history_rate_hz: float = 10.0,
    tau_s: float = 1.0,
) -> WeightedHistories:
    """Weighted running r.m.s. histories of two raw records (stamps [s], as-recorded values)
    through the analysis' own aligner/weighting (see the module docstring).
    """
    s = analysis.check_settings(settings or {})
    al = analysis.aligner_for(s)
    al.push("floor", floor_stamps, floor_values)
    al.push("seat", seat_stamps, seat_values)
    blocks = al.flush()
    kind = s["weighting"]
    if not blocks:
        empty = np.zeros(0)
        nan = {"floor": math.nan, "seat": math.nan}
        return WeightedHistories(empty, empty, empty, nan, dict(nan), kind, tau_s)
    fs = blocks[0].fs
    streams = comfort.WeightedStreams(kind, fs, tau_s, history_rate_hz)
    metrics = streams.metrics
    step = max(1, int(round(fs / history_rate_hz)))
    t0 = blocks[0].t0_s
    times, done = [], 0
    for b in blocks:
        streams.update(b)
        # ComfortMetrics keeps every step-th sample (global index g with (g+1) % step == 0)
        g = done + np.arange(len(b))
        keep = (g + 1) % step == 0
        times.append(b.t0_s - t0 + (g[keep] - done + 1) / fs)
        done += len(b)
    _, floor_rms = metrics["floor"].running_rms_history()
    _, seat_rms = metrics["seat"].running_rms_history()
    return WeightedHistories(
        np.concatenate(times),
        floor_rms,
        seat_rms,
        {k: m.aw for k, m in metrics.items()},
        {k: m.mtvv for k, m in metrics.items()},
        kind,
        tau_s,
    )


def _low_mask(coherence: np.ndarray, threshold: float) -> np.ndarray:
    return ~(np.asarray(coherence, float) >= threshold)


def plot_transmissibility(
    ax, result: analysis.AnalysisResult, band: tuple[float, float], threshold: float
) -> None:
    """|H1| vs frequency, band shaded, resonance marked, low-coherence bins flagged."""
    sp = result.spectrum_arrays()
    f, mag = np.asarray(sp["frequency_hz"]), np.asarray(sp["magnitude"])
    low = _low_mask(sp["coherence"], threshold)
    ax.axvspan(
        band[0], band[1], color="0.92", zorder=0, label=f"search band {band[0]:g}-{band[1]:g} Hz"
    )
    ax.plot(f, mag, color="k", lw=1.2, label="|H1| (seat / floor)")
    if np.any(low):
        ax.plot(
            f[low],
            mag[low],
            "x",
            color=LOW_COHERENCE_COLOR,
            ms=4,
            mew=1.0,
            label=f"coherence < {threshold:g} ({int(np.count_nonzero(low))} bins)",
        )
    fr, tr = result.resonance_frequency_hz, result.peak_transmissibility
    if math.isfinite(fr) and math.isfinite(tr):
        ax.plot([fr], [tr], "o", mfc="none", mec="tab:green", ms=9, mew=2, label="resonance")
        ax.axvline(fr, color="tab:green", lw=0.8, ls=":")
        text = f"{fr:.3f} Hz, TR {tr:.3f}"
        if math.isfinite(result.damping_ratio):
            text += f", zeta {result.damping_ratio:.3f}"
        ax.annotate(
            text,
            (fr, tr),
            xytext=(14, -4),
            textcoords="offset points",
            ha="left",
            va="top",
            color="tab:green",
            fontsize=9,
            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.8},
        )
    ax.axhline(1.0, color="0.5", lw=0.6)
    ax.set_xlim(0.0, result.spectrum_max_hz)
    finite = mag[np.isfinite(mag)]
    ax.set_ylim(0.0, 1.12 * max(float(finite.max()) if finite.size else 1.0, 1.0))
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("transmissibility [-]")
    ax.set_title(
        f"Transmissibility ({result.method or 'n/a'}, {result.excitation or 'n/a'}, "
        f"{result.segments} segment{'s' if result.segments != 1 else ''})",
        fontsize=10,
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")


def plot_coherence(ax, result: analysis.AnalysisResult, threshold: float) -> None:
    """Coherence vs frequency with the threshold line; low bins in red."""
    sp = result.spectrum_arrays()
    f, coh = np.asarray(sp["frequency_hz"]), np.asarray(sp["coherence"])
    low = _low_mask(coh, threshold)
    ax.plot(f, coh, color="k", lw=1.0, label="coherence")
    if np.any(low):
        ax.plot(
            f[low],
            np.nan_to_num(coh[low], nan=0.0),
            "x",
            color=LOW_COHERENCE_COLOR,
            ms=4,
            mew=1.0,
            label="below threshold",
        )
    ax.axhline(
        threshold, color=LOW_COHERENCE_COLOR, ls="--", lw=1.0, label=f"threshold {threshold:g}"
    )
    ax.set_xlim(0.0, result.spectrum_max_hz)
    ax.set_ylim(0.0, 1.05)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("coherence [-]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")


def plot_weighted_histories(
    ax, hist: WeightedHistories, result: analysis.AnalysisResult | None = None
) -> None:
    """Running r.m.s. of the weighted floor and seat accelerations, a_w and MTVV annotated
    (from ``result`` when given, else from the histories' own metrics).
    """
    for key, rms, color in (
        ("floor", hist.floor_rms, FLOOR_COLOR),
        ("seat", hist.seat_rms, SEAT_COLOR),
    ):
        metrics = getattr(result, key) if result is not None else None
        aw = metrics.aw if metrics is not None else hist.aw[key]
        mtvv = metrics.mtvv if metrics is not None else hist.mtvv[key]
        ax.plot(
            hist.t_s,
            rms,
            color=color,
            lw=1.0,
            label=f"{key}: a_w {aw:.3f} m/s², MTVV {mtvv:.3f} m/s²",
        )
        if math.isfinite(aw):
            ax.axhline(aw, color=color, ls="--", lw=0.8)
        if math.isfinite(mtvv) and rms.size:
            i = int(np.argmax(rms))
            ax.plot([hist.t_s[i]], [mtvv], "v", color=color, ms=7)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"{hist.kind} weighted running r.m.s. [m/s²]")
    if result is not None and math.isfinite(result.seat_value):
        ax.set_title(
            f"ISO 2631-1 {hist.kind} weighted acceleration, running r.m.s. "
            f"(tau {hist.tau_s:g} s): SEAT {result.seat_value:.3f}",
            fontsize=10,
        )
    else:
        ax.set_title(
            f"ISO 2631-1 {hist.kind} weighted acceleration, running r.m.s. (tau {hist.tau_s:g} s)",
            fontsize=10,
        )
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")


def analysis_figure(
    result: analysis.AnalysisResult,
    settings: dict,
    hist: WeightedHistories | None = None,
    title: str | None = None,
):
    """The three-panel figure (matplotlib Figure, Agg canvas). ``settings`` supplies the band
    and the coherence threshold (analysis.check_settings fills in defaults).
    """
    s = analysis.check_settings(settings or {})
    band = (s["band_low_hz"], s["band_high_hz"])
    n = 3 if hist is not None else 2
    fig = agg_figure((10, 3.6 * n))
    axes = fig.subplots(n, 1)
    plot_transmissibility(axes[0], result, band, s["coherence_threshold"])
    plot_coherence(axes[1], result, s["coherence_threshold"])
    if hist is not None:
        plot_weighted_histories(axes[2], hist, result)
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


def save_png(fig, path) -> None:
    """Write ``fig`` as PNG to ``path`` (format fixed, whatever the file name)."""
    figures.save_png(fig, path, dpi=100)
