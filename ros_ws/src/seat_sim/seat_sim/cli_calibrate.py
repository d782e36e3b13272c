"""`calibrate`: fit seat model parameters to a measured transmissibility table or a bag.

    calibrate TABLE.csv --excitation sine --amplitude-mm 5 --free K1,C1,K2 -o seat.yaml
    calibrate --bag BAG --floor-topic /seat/floor/imu --seat-topic /seat/cushion/imu -o seat.yaml

Writes a ROS 2 params YAML (all seat parameters, usable as --params-file of `simulator`
and `simulate`), and optionally a JSON summary (in-sample and leave-one-out errors,
parameters that ended on a bound), a Markdown report and a PNG plot. The defaults are the
command that made the default seat: `calibrate config/paper_table1.csv -o ...` starts from
config/seat_geometry.yaml, fits K1, C1, K2 with C2 at the foam's damping ratio.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from seat_common.cli import CliError, CliParser, StagedOutputs, add_number, run_staged
from seat_common.resources import config_path
from seat_common.settings import check_setting, parse_overrides
from seat_common.topics import CUSHION_TOPIC, FLOOR_TOPIC, absolute

from . import calibration, linearisation, model
from .calibration import FOAM_DAMPING_RATIO
from .params import (
    FRICTION_MODES,
    PARAM_SPECS,
    SeatParams,
    load_params_yaml,
    params_from_mapping,
    save_params_yaml,
)

PROG = "calibrate"


def build_parser() -> argparse.ArgumentParser:
    ap = CliParser(prog=PROG, description=__doc__.split("\n\n")[0])
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("table", nargs="?", help="CSV with columns frequency_hz,tr")
    src.add_argument("--bag", help="rosbag2 bag with floor and seat accelerations")
    ap.add_argument("--floor-topic", default=absolute(FLOOR_TOPIC))
    ap.add_argument("--seat-topic", default=absolute(CUSHION_TOPIC))
    ap.add_argument(
        "--excitation",
        choices=("sine", "sweep", "rms_sweep"),
        default=None,
        help="how the table was measured (default: the CSV's '# excitation:' line, else sine)",
    )
    dwell = "sine dwell displacement amplitude (5 when not given)"
    add_number(ap, "--amplitude-mm", "mm", 0, dwell, strict=True, default=None)
    add_number(ap, "--rms", "m/s^2", 0, "sweep acceleration r.m.s.", strict=True, default=2.0)
    ap.add_argument(
        "--free",
        default="K1,C1,K2",
        help="comma-separated parameters to fit (default K1,C1,K2)",
    )
    ap.add_argument(
        "--cushion-damping-ratio",
        default=str(FOAM_DAMPING_RATIO),
        metavar="ZETA|off",
        help="C2 follows K2 and the load at this cushion damping ratio, C2 = 2 zeta "
        f"sqrt(K2 m2) (default {FOAM_DAMPING_RATIO:g}: foam); off keeps or fits C2 itself",
    )
    ap.add_argument(
        "--leave-one-out",
        choices=("auto", "on", "off"),
        default="auto",
        help="refit without each point and predict it (auto: on unless the fit runs "
        "time-domain simulations, i.e. a bag or sweep table in the friction mode)",
    )
    ap.add_argument(
        "--bound",
        action="append",
        default=[],
        metavar="NAME=LO:HI",
        help="fitting bounds in SI (defaults: Eq. 16 for K1..C2)",
    )
    ap.add_argument("--friction", choices=FRICTION_MODES, default=None)
    ap.add_argument(
        "--params-file",
        help="ROS 2 params YAML with the starting seat (default: the package's "
        "config/seat_geometry.yaml)",
    )
    ap.add_argument("-p", dest="overrides", action="append", default=[], metavar="NAME=VALUE")
    add_number(ap, "--starts", "-", 1, "multi-start count", integer=True, default=24)
    add_number(ap, "--seed", "-", 0, "seed of the multi-start points", integer=True, default=0)
    ap.add_argument("-o", "--output", help="params YAML to write")
    ap.add_argument("--report", help="Markdown report to write")
    ap.add_argument("--plot", help="PNG of measured vs fitted transmissibility")
    ap.add_argument("--json", help="JSON summary to write")
    return ap


def _read_excitation_comment(path: Path) -> dict:
    """'# excitation: sine amplitude_mm=5' or '# excitation: rms_sweep rms_mps2=2'."""
    try:
        for line in path.read_text().splitlines():
            line = line.strip()
            if line.startswith("#") and "excitation:" in line:
                words = line.split("excitation:", 1)[1].split()
                out = {"kind": words[0]}
                for w in words[1:]:
                    k, _, v = w.partition("=")
                    out[k] = float(v)
                return out
    except (OSError, ValueError, IndexError):
        pass
    return {}


def _excitation(args, table_path: Path | None) -> dict:
    from_file = _read_excitation_comment(table_path) if table_path else {}
    kind = args.excitation or from_file.get("kind", "sine")
    if kind == "sine":
        amp_mm = (
            args.amplitude_mm
            if args.amplitude_mm is not None
            else from_file.get("amplitude_mm", 5.0)
        )
        if not amp_mm > 0:
            raise CliError("--amplitude-mm must be positive")
        return {"kind": "sine", "amplitude_m": amp_mm * 1e-3}
    if not args.rms > 0:
        raise CliError("--rms must be positive")
    return {"kind": kind, "rms_mps2": from_file.get("rms_mps2", args.rms)}


def _base_params(args) -> SeatParams:
    params_file = args.params_file or config_path("seat_sim", "seat_geometry.yaml")
    values = load_params_yaml(params_file)
    values.update(parse_overrides(args.overrides, PARAM_SPECS, "seat parameter"))
    if args.friction:
        values["friction"] = args.friction
    return params_from_mapping(values)


def _bounds(args) -> dict:
    out = {}
    for item in args.bound:
        name, sep, rng = item.partition("=")
        lo, sep2, hi = rng.partition(":")
        try:
            lo_f, hi_f = float(lo), float(hi)
        except ValueError:
            raise CliError(f"--bound needs NAME=LO:HI, got '{item}'") from None
        if not (sep and sep2 and lo_f < hi_f):
            raise CliError(f"--bound needs NAME=LO:HI with LO < HI, got '{item}'")
        if name not in PARAM_SPECS:
            raise CliError(f"--bound '{item}': unknown seat parameter '{name}'")
        for value in (lo_f, hi_f):
            try:
                check_setting(name, value, PARAM_SPECS, "seat parameter")
            except ValueError as exc:
                raise CliError(f"--bound '{item}': {exc}") from None
        out[name] = (lo_f, hi_f)
    return out


def _load_table(args) -> calibration.MeasuredTable:
    if args.bag:
        return _bag_table(args.bag, args.floor_topic, args.seat_topic)
    path = Path(args.table)
    return calibration.read_table_csv(path, _excitation(args, path))


def _bag_table(bag: str, floor_topic: str, seat_topic: str) -> calibration.MeasuredTable:
    """The bag's record through seat_analysis's ingestion (stamp alignment, resampling,
    rejection) and its transmissibility estimator (condition.record).
    """
    from seat_analysis.condition.record import record_of
    from seat_common import bag as bag_io

    if floor_topic == seat_topic:
        raise CliError(f"the floor and seat topics are the same ('{floor_topic}')")
    try:
        series = bag_io.read_series(bag, (floor_topic, seat_topic))
    except bag_io.BagError as exc:
        raise CliError(str(exc)) from None
    floor, seat = series[floor_topic], series[seat_topic]
    try:
        record = record_of(floor.stamp_s, floor.value, seat.stamp_s, seat.value)
        return calibration.table_from_record(record, source=str(bag))
    except ValueError as exc:
        raise CliError(f"bag {bag}: {' '.join(str(exc).split())}") from None


def write_report(path: Path, result: calibration.CalibrationResult, compare: dict) -> None:
    t = result.table
    lines = [
        f"# Calibration of {t.source or 'a measured table'}",
        "",
        f"Friction mode `{result.friction}`; fitted: {', '.join(result.free)}.",
        "",
        "| f [Hz] | measured | fitted | error % |" + "".join(f" {k} | error % |" for k in compare),
        "|---|---|---|---|" + "---|---|" * len(compare),
    ]
    for i, f in enumerate(t.frequency_hz):
        row = (
            f"| {f:g} | {t.transmissibility[i]:.3f} | {result.fitted[i]:.3f} | "
            f"{result.errors_pct[i]:.1f} |"
        )
        for vals in compare.values():
            row += f" {vals[i]:.3f} | {100 * abs(vals[i] / t.transmissibility[i] - 1):.1f} |"
        lines.append(row)
    lines += [
        "",
        f"Mean |error| {result.mean_error_pct:.2f} %, max {result.max_error_pct:.2f} %.",
        "",
    ]
    for name, vals in compare.items():
        err = 100 * np.abs(vals / t.transmissibility - 1)
        lines.append(f"{name}: mean |error| {err.mean():.2f} %, max {err.max():.2f} %.")
    lines += ["", "Fitted parameters (SI):", ""]
    lines += [f"- {k} = {getattr(result.params, k):.6g}" for k in result.free]
    path.write_text("\n".join(lines) + "\n")


def write_plot(path: Path, result: calibration.CalibrationResult, compare: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = result.table
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(t.frequency_hz, t.transmissibility, "ko", label="measured")
    ax.plot(t.frequency_hz, result.fitted, "s", mfc="none", label=f"fitted ({result.friction})")
    f = np.geomspace(min(0.5, t.frequency_hz.min()), max(20.0, t.frequency_hz.max()), 400)
    if result.friction in model.LINEAR_MODES:
        ax.plot(
            f, np.abs(model.frequency_response(result.params, f)), "-", lw=1, label="fitted |H(f)|"
        )
    elif t.excitation.get("kind") == "sine":
        curve = linearisation.sine_response(result.params, f, t.excitation["amplitude_m"])
        ax.plot(f, curve.transmissibility, "-", lw=1, label="fitted, harmonic balance")
    for name, vals in compare.items():
        ax.plot(t.frequency_hz, vals, "x--", lw=0.8, label=name)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("transmissibility (cushion / floor)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)


def _cushion_ratio(args) -> float | None:
    text = str(args.cushion_damping_ratio).strip().lower()
    if text == "off":
        return None
    try:
        ratio = float(text)
    except ValueError:
        raise CliError(f"--cushion-damping-ratio must be a number or off, got {text!r}") from None
    if not 0.0 < ratio < 5.0:
        raise CliError(f"--cushion-damping-ratio must lie in (0, 5), got {ratio:g}")
    return ratio


def _loo_wanted(args, table, friction: str) -> bool:
    if args.leave_one_out != "auto":
        return args.leave_one_out == "on"
    return friction in model.LINEAR_MODES or table.excitation.get("kind") == "sine"


def _stats(errors) -> dict:
    e = np.asarray(errors, float)
    return {"mean_pct": float(e.mean()), "max_pct": float(e.max()), "errors_pct": e.tolist()}


def run(args, outputs: StagedOutputs) -> dict:
    base = _base_params(args)
    free = [n.strip() for n in args.free.split(",") if n.strip()]
    if not free:
        raise CliError("--free names no parameter")
    if args.starts < 1 or args.starts > 1000:
        raise CliError("--starts must be between 1 and 1000")
    if not (args.output or args.json or args.report or args.plot):
        raise CliError("nothing to write: give -o, --json, --report or --plot")
    ratio = _cushion_ratio(args)
    if ratio is not None and "C2" in free:
        ratio = None  # C2 itself is fitted
    outputs.reserve()
    table = _load_table(args)
    bounds = _bounds(args)
    result = calibration.fit_table(
        table,
        base,
        free,
        bounds,
        starts=args.starts,
        seed=args.seed,
        cushion_damping_ratio=ratio,
    )
    warnings = [
        f"{b['name']} = {b['value']:.5g} ended on its fitting bound {b['bound']:.5g}"
        for b in result.on_bound
    ]
    loo = None
    if _loo_wanted(args, table, result.friction):
        predicted, _ = calibration.leave_one_out(result, bounds, seed=args.seed)
        loo = {
            **_stats(calibration.errors_pct(predicted, table.transmissibility)),
            "predicted": predicted.tolist(),
        }
    compare = {}
    if result.friction != "none":
        compare["same seat, friction none"] = calibration.model_transmissibility(
            result.params.replace(friction="none"), table
        )
    header = (
        f"seat calibrated by: calibrate {' '.join(sys.argv[1:])}\n"
        f"mean |error| {result.mean_error_pct:.2f} %, max {result.max_error_pct:.2f} %"
        + (
            f"; leave-one-out mean {loo['mean_pct']:.2f} %, max {loo['max_pct']:.2f} %"
            if loo
            else ""
        )
    )
    if args.output:
        outputs.write_with("output", lambda p: save_params_yaml(p, result.params, header=header))
    if args.report:
        outputs.write_with("report", lambda p: write_report(p, result, compare))
    if args.plot:
        outputs.write_with("plot", lambda p: write_plot(p, result, compare))
    summary = {
        "source": table.source,
        "friction": result.friction,
        "free": result.free,
        "cushion_damping_ratio": ratio,
        "params": result.params.to_dict(),
        "frequency_hz": table.frequency_hz.tolist(),
        "measured": table.transmissibility.tolist(),
        "fitted": result.fitted.tolist(),
        "in_sample": _stats(result.errors_pct),
        "leave_one_out": loo,
        "on_bound": result.on_bound,
        "status": "WARN" if warnings else "OK",
        "warnings": warnings,
        "mean_error_pct": result.mean_error_pct,
        "max_error_pct": result.max_error_pct,
        "compare": {k: v.tolist() for k, v in compare.items()},
    }
    if result.fitted_fast is not None:
        summary["harmonic_balance"] = result.fitted_fast.tolist()
    if args.json:
        outputs.write_text("json", json.dumps(summary, indent=2))
    outputs.commit()
    return summary


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    targets = {"output": args.output, "report": args.report, "plot": args.plot, "json": args.json}
    inputs = [args.bag, args.table, args.params_file]
    rc, summary = run_staged(PROG, targets, lambda outputs: run(args, outputs), inputs=inputs)
    if rc:
        return rc
    for line in summary["warnings"]:
        print(f"{PROG}: WARN {line}", file=sys.stderr)
    loo = summary["leave_one_out"]
    written = [t for t in (args.output, args.json) if t]
    print(
        f"{PROG}: fitted {', '.join(summary['free'])} ({summary['friction']}): mean |error| "
        f"{summary['mean_error_pct']:.2f} %, max {summary['max_error_pct']:.2f} %"
        + (
            f"; leave-one-out mean {loo['mean_pct']:.2f} %, max {loo['max_pct']:.2f} %"
            if loo
            else ""
        )
        + (f" -> {', '.join(written)}" if written else "")
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
