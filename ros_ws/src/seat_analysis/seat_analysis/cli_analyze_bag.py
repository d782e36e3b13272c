"""`analyze_bag`: the seat analysis (transmissibility, resonance, ISO 2631-1, SEAT) over a bag.

More: docs/modules.md (`seat_analysis.cli_analyze_bag`).
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from seat_common import bag as bag_io
from seat_common import cli, topics
from seat_common.cli import CliError, CliParser, StagedOutputs, run_staged
from seat_common.jsonable import json_text
from seat_common.settings import parse_overrides

from . import analysis, exposure, metrics, status
from .condition import assess
from .condition import record as crecord
from .condition.baseline import Baseline, load_baseline

PROG = "analyze_bag"
DEFAULT_FLOOR_TOPIC = topics.absolute(topics.FLOOR_TOPIC)
DEFAULT_SEAT_TOPIC = topics.absolute(topics.CUSHION_TOPIC)
DEFAULT_EXCITATION_TOPIC = topics.absolute(topics.FREQUENCY_TOPIC)
CSV_COLUMNS = ("frequency_hz", "magnitude", "phase_rad", "coherence", "low_coherence")
# flag dest -> analysis setting
FLAG_SETTINGS = {
    "resolution": "resolution_hz",
    "method": "method",
    "averaging": "averaging",
    "band_low": "band_low_hz",
    "band_high": "band_high_hz",
    "weighting": "weighting",
    "coherence_threshold": "coherence_threshold",
    "rate": "rate_hz",
}


def _add_topic_flags(p: argparse.ArgumentParser) -> None:
    t = p.add_argument_group("topics")
    t.add_argument(
        "--floor-topic",
        default=DEFAULT_FLOOR_TOPIC,
        metavar="T",
        help=f"floor (input) Imu/AccelStamped topic (default {DEFAULT_FLOOR_TOPIC})",
    )
    t.add_argument(
        "--seat-topic",
        default=DEFAULT_SEAT_TOPIC,
        metavar="T",
        help=f"seat (output) Imu/AccelStamped topic (default {DEFAULT_SEAT_TOPIC})",
    )
    t.add_argument(
        "--axis", choices=("x", "y", "z"), default="z", help="acceleration axis (default z)"
    )
    t.add_argument(
        "--excitation-topic",
        default=None,
        metavar="T",
        help="std_msgs/Float64 excitation frequency used as the sweep hint "
        f"(default {DEFAULT_EXCITATION_TOPIC} if the bag has it; '' = none)",
    )


def _add_analysis_flags(p: argparse.ArgumentParser, specs: dict) -> None:
    a = p.add_argument_group("analysis settings (analysis.analysis_settings())")

    def choice_flag(flag: str, what: str) -> None:  # a choice setting of the flag's name
        spec = specs[flag.removeprefix("--")]
        a.add_argument(flag, choices=spec.choices, help=f"{what} (default {spec.default})")

    a.add_argument(
        "--resolution",
        type=float,
        metavar="HZ",
        help=f"frequency resolution (default {specs['resolution_hz'].default:g})",
    )
    choice_flag("--method", "spectral method")
    choice_flag("--averaging", "segment averaging")
    a.add_argument(
        "--band",
        type=float,
        nargs=2,
        metavar=("LO", "HI"),
        help="resonance search band [Hz] (default "
        f"{specs['band_low_hz'].default:g} {specs['band_high_hz'].default:g})",
    )
    a.add_argument("--band-low", type=float, metavar="HZ", help="lower edge of the band")
    a.add_argument("--band-high", type=float, metavar="HZ", help="upper edge of the band")
    choice_flag("--weighting", "ISO 2631-1 weighting")
    a.add_argument(
        "--coherence-threshold",
        type=float,
        metavar="C",
        help=f"flag bins below this coherence (default {specs['coherence_threshold'].default:g})",
    )
    a.add_argument(
        "--rate",
        type=float,
        metavar="HZ",
        help="analysis sample rate (default: detected from the stamps)",
    )
    a.add_argument(
        "-p",
        dest="overrides",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help=f"any analysis setting ({', '.join(specs)}); repeatable",
    )


def build_parser() -> argparse.ArgumentParser:
    p = CliParser(
        prog=PROG,
        description="Seat transmissibility, resonance, damping, ISO 2631-1 "
        "weighted metrics and SEAT of a recorded rosbag2 bag (MCAP or sqlite3), with "
        "the live analyzer's pipeline.",
    )
    p.add_argument("bag", metavar="BAG_DIR", help="rosbag2 bag directory (or .mcap/.db3 file)")
    _add_topic_flags(p)
    _add_analysis_flags(p, analysis.analysis_settings())
    c = p.add_argument_group("condition")
    c.add_argument(
        "--baseline",
        metavar="REF",
        help="the healthy seat: an analyze_bag JSON or a calibrated seat YAML; adds the "
        "'condition' object (shifts, identified K1/C1, findings)",
    )
    o = p.add_argument_group("output")
    o.add_argument("--json", metavar="FILE", help="write the JSON result here")
    o.add_argument("--plot", metavar="PNG", help="write the three-panel figure here")
    o.add_argument("--csv", metavar="FILE", help="write the spectrum table here")
    o.add_argument("--quiet", action="store_true", help="no summary on stdout")
    return p


# --------------------------------------------------------------------------- settings


def _overrides(items: list[str]) -> dict:
    try:
        return parse_overrides(items, analysis.analysis_settings(), "analysis setting")
    except ValueError as exc:
        raise CliError(str(exc)) from None


def settings_from_args(args: argparse.Namespace) -> dict:
    """The complete, validated analysis settings of a command line."""
    if args.band is not None:
        if args.band_low is not None or args.band_high is not None:
            raise CliError("give either --band LO HI or --band-low/--band-high, not both")
        args.band_low, args.band_high = args.band
    given = cli.add_flag_values(_overrides(args.overrides), args, FLAG_SETTINGS)
    try:
        return analysis.check_settings(given)
    except ValueError as exc:
        raise CliError(str(exc)) from None


# --------------------------------------------------------------------------- input


@dataclass
class BagData:
    floor: bag_io.AccelSeries
    seat: bag_io.AccelSeries
    excitation_topic: str | None  # the topic used as the hint, None if none
    excitation_frequency: np.ndarray | None
    seat_horizontal: dict | None = None  # axis -> AccelSeries of the seat's x, y (or None)


def read_bag(
    path: str,
    floor_topic: str,
    seat_topic: str,
    axis: str = "z",
    excitation_topic: str | None = None,
    horizontal: bool = False,
) -> BagData:
    """The two acceleration series and the optional excitation frequency track.

    excitation_topic None: the default topic if the bag has it as std_msgs/Float64; '' none;
    anything else must be in the bag (BagError otherwise). `horizontal`: also the seat
    topic's x and y axes (exposure_axes = xyz).
    """
    if floor_topic == seat_topic:
        raise CliError(f"the floor and seat topics are the same ('{floor_topic}')")
    with bag_io.open_bag(path) as bag:
        topic = excitation_topic
        if topic is None:
            topic = (
                DEFAULT_EXCITATION_TOPIC
                if bag.topics.get(DEFAULT_EXCITATION_TOPIC) == bag_io.FLOAT64
                else ""
            )
        series = bag.read_series(
            accel_topics=(floor_topic, seat_topic),
            axis=axis,
            float64_topics=(topic,) if topic else (),
        )
        floor, seat = series[floor_topic], series[seat_topic]
        freq = series[topic][1] if topic else None
        side = None
        if horizontal:
            side = {a: bag.read_acceleration(seat_topic, a) for a in exposure.HORIZONTAL}
    if freq is not None and freq.size == 0 and excitation_topic is None:
        topic, freq = "", None  # the default topic is there but empty (random excitation)
    return BagData(floor, seat, topic or None, freq, side)


def analyse(data: BagData, settings: dict) -> analysis.AnalysisResult:
    """analysis.analyze_records over the bag's arrays; CliError when there is nothing to
    analyse (too few samples for one spectral segment, or a floor that does not move).
    """
    for series, what in ((data.floor, "floor"), (data.seat, "seat")):
        if len(series) == 0:
            raise CliError(f"no messages on the {what} topic '{series.topic}'")
    try:
        res = analysis.analyze_records(
            data.floor.stamp_s,
            data.floor.value,
            data.seat.stamp_s,
            data.seat.value,
            settings,
            data.excitation_frequency,
            {a: (x.stamp_s, x.value) for a, x in (data.seat_horizontal or {}).items()},
        )
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if not math.isfinite(res.sample_rate_hz):
        rejected = status.detection_error(res.counters)
        if rejected:
            raise CliError(rejected)
        raise CliError(
            f"too few samples to analyse: {len(data.floor)} floor and "
            f"{len(data.seat)} seat messages are not enough to detect the rate "
            "and align the streams"
        )
    if res.spectrum is None:
        need = 1.0 / settings["resolution_hz"]
        have = res.samples / res.sample_rate_hz
        pieces = int(res.counters.get("segments", 1))
        if have >= need and pieces > 1:
            raise CliError(
                f"no continuous stretch of {need:g} s for one spectral segment at "
                f"resolution_hz {settings['resolution_hz']:g}: gaps split the {have:.3g} s "
                f"of aligned samples into {pieces} pieces ({'; '.join(res.warnings)}); "
                "a coarser resolution_hz uses them"
            )
        raise CliError(
            f"too few samples to analyse: {res.samples} aligned samples "
            f"({have:.3g} s at {res.sample_rate_hz:g} "
            f"Hz), one spectral segment at resolution_hz "
            f"{settings['resolution_hz']:g} needs {need:g} s"
        )
    if not res.floor.aw > status.MIN_FLOOR_AW:
        raise CliError(
            f"the floor acceleration on '{data.floor.topic}' ({data.floor.axis}) "
            "does not vary: no excitation to analyse"
        )
    return res


# --------------------------------------------------------------------------- outputs


def condition_of(
    res: analysis.AnalysisResult, data: BagData, settings: dict, baseline: Baseline
) -> dict:
    """The `condition` object of a result against a baseline; the record for identification
    goes through the analysis' ingestion (a record it refuses is reported, not raised).
    """
    try:
        rec = crecord.record_of(
            data.floor.stamp_s, data.floor.value, data.seat.stamp_s, data.seat.value, settings
        )
        why = ""
    except ValueError as exc:
        rec, why = None, " ".join(str(exc).split())
    return assess.condition(res, baseline, assess.identify(rec, baseline, settings, why), settings)


def result_json(
    res: analysis.AnalysisResult,
    data: BagData,
    settings: dict,
    bag: str,
    condition: dict | None = None,
) -> dict:
    """The analyze_bag JSON document (with `condition` when one is given)."""
    doc = res.to_json(data.floor.topic, data.seat.topic)
    doc.update(
        {
            "bag": str(bag),
            "axis": data.floor.axis,
            "floor_msgtype": data.floor.msgtype,
            "seat_msgtype": data.seat.msgtype,
            "excitation_topic": data.excitation_topic,
            "settings": dict(settings),
        }
    )
    if condition is not None:
        doc["condition"] = condition
    return doc


def bag_document(
    bag: str,
    settings: dict | None = None,
    *,
    floor_topic: str = DEFAULT_FLOOR_TOPIC,
    seat_topic: str = DEFAULT_SEAT_TOPIC,
    axis: str = "z",
    excitation_topic: str | None = None,
    baseline: str | Baseline | None = None,
) -> dict:
    """analyze_bag's JSON document of one bag (what --json writes), for scripts and the
    fleet: read_bag -> analyse -> result_json, with `exposure` and, given a baseline (path
    or Baseline), `condition`. CliError/ValueError/BagError/OSError with one line.
    """
    s = analysis.check_settings(settings or {})
    if s["exposure_axes"] == "xyz" and axis != "z":
        raise CliError("exposure_axes xyz takes the analysed axis as z: use axis z with it")
    if isinstance(baseline, str | Path):
        baseline = load_baseline(baseline)
    data = read_bag(
        bag, floor_topic, seat_topic, axis, excitation_topic, s["exposure_axes"] == "xyz"
    )
    res = analyse(data, s)
    cond = None if baseline is None else condition_of(res, data, s, baseline)
    return result_json(res, data, s, bag, cond)


def spectrum_csv(res: analysis.AnalysisResult, threshold: float) -> str:
    sp = res.spectrum_arrays()
    low = ~(np.asarray(sp["coherence"], float) >= threshold)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for f, m, ph, c, lc in zip(
        sp["frequency_hz"], sp["magnitude"], sp["phase_rad"], sp["coherence"], low
    ):
        w.writerow([repr(float(f)), repr(float(m)), repr(float(ph)), repr(float(c)), int(lc)])
    return buf.getvalue()


def _fmt(value: float, spec: str = ".3f", unit: str = "") -> str:
    return "n/a" if not math.isfinite(value) else f"{value:{spec}}{unit}"


def summary_text(res: analysis.AnalysisResult, data: BagData, settings: dict, bag: str) -> str:
    c = res.counters
    interp = c.get("interpolated_samples", 0) if isinstance(c, dict) else 0
    hint = f", hint from {data.excitation_topic}" if data.excitation_topic else ""
    lines = [
        f"{PROG}: {bag}: {data.floor.topic} -> {data.seat.topic} ({data.floor.axis} axis)",
        f"  samples        {res.samples} aligned ({res.duration_s:.6g} s at "
        f"{res.sample_rate_hz:g} Hz), {res.gaps} gaps, {res.rejected_samples} rejected, "
        f"{interp} interpolated",
        f"  method         {res.method} (excitation {res.excitation}{hint}), {res.segments} "
        f"segment{'s' if res.segments != 1 else ''}, resolution {settings['resolution_hz']:g} Hz",
        f"  resonance      {_fmt(res.resonance_frequency_hz, '.3f', ' Hz')} in "
        f"{settings['band_low_hz']:g}-{settings['band_high_hz']:g} Hz, coherence there "
        f"{_fmt(res.coherence_at_peak, '.3f')}",
        f"  peak TR        {_fmt(res.peak_transmissibility, '.4f')}",
        f"  damping ratio  {_fmt(res.damping_ratio, '.3f')}",
        f"  weighting      {settings['weighting']}",
        *metrics.summary_lines(res),
        f"  low coherence  {res.low_coherence_bins} bins in the band below "
        f"{settings['coherence_threshold']:g}",
    ]
    lines.append(f"  status         {res.status}: {res.status_message}")
    lines.extend(f"  WARNING        {w}" for w in res.warnings)
    return "\n".join(lines)


def condition_text(cond: dict) -> str:
    """The summary lines of a `condition` object."""

    def pct(key: str) -> str:
        v = cond.get(key)
        return "n/a" if v is None else f"{v:+.1f} %"

    est = cond["estimate"]
    ident = (
        ", ".join(f"{k} {est[k]:.4g} ({cond['change_pct'][k]:+.1f} %)" for k in est)
        if cond["identification"] == "ok"
        else cond["identification"]
    )
    lines = [
        f"  condition      {cond['status']} against {cond['baseline']['source']}: resonance "
        f"{pct('resonance_shift_pct')}, damping {pct('damping_change_pct')}, peak TR "
        f"{pct('peak_change_pct')}",
        f"  identified     {ident}",
    ]
    lines.extend(f"  FINDING        {f}" for f in cond["findings"])
    return "\n".join(lines)


# --------------------------------------------------------------------------- main


def run(
    args: argparse.Namespace, outputs: StagedOutputs
) -> tuple[analysis.AnalysisResult, BagData, dict, dict | None]:
    settings = settings_from_args(args)
    if settings["exposure_axes"] == "xyz" and args.axis != "z":
        raise CliError("exposure_axes xyz takes the analysed axis as z: use --axis z with it")
    baseline = load_baseline(args.baseline) if args.baseline else None
    outputs.reserve()
    data = read_bag(
        args.bag,
        args.floor_topic,
        args.seat_topic,
        args.axis,
        args.excitation_topic,
        horizontal=settings["exposure_axes"] == "xyz",
    )
    res = analyse(data, settings)
    cond = None if baseline is None else condition_of(res, data, settings, baseline)
    if "json" in outputs.targets:
        doc = result_json(res, data, settings, args.bag, cond)
        outputs.write_text("json", json_text(doc))
    if "csv" in outputs.targets:
        outputs.write_text("csv", spectrum_csv(res, settings["coherence_threshold"]))
    if "plot" in outputs.targets:
        from . import plots

        hist = plots.weighted_histories(
            data.floor.stamp_s, data.floor.value, data.seat.stamp_s, data.seat.value, settings
        )
        fig = plots.analysis_figure(
            res, settings, hist, title=f"{args.bag}: {data.floor.topic} -> {data.seat.topic}"
        )
        outputs.write_with("plot", lambda path: plots.save_png(fig, path))
    outputs.commit()
    return res, data, settings, cond


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    targets = {"json": args.json, "plot": args.plot, "csv": args.csv}
    expected = (CliError, ValueError, bag_io.BagError, OSError)
    rc, done = run_staged(
        PROG,
        targets,
        lambda outputs: run(args, outputs),
        expected,
        inputs=[args.bag, *([args.baseline] if args.baseline else [])],
    )
    if rc:
        return rc
    res, data, settings, cond = done
    if not args.quiet:
        print(summary_text(res, data, settings, args.bag))
        if cond is not None:
            print(condition_text(cond))
        cli.print_written(targets, "  written        ")
    return 0


if __name__ == "__main__":
    sys.exit(main())
