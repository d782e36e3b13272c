"""`analyze_fleet`: analyze_bag's analysis over a fleet's bags on Dask.

    analyze_fleet BAGS... --out DIR [--scheduler tcp://HOST:8786] [--workers N] [--threads]
                  [--vehicle-from RULE] [--daily-exposure-h H] [analyze_bag's topic and
                  analysis flags, -p NAME=VALUE ...]

BAGS: bag directories, .mcap/.db3 files, or folders searched for bags. Writes DIR/
fleet.parquet (one row per bag, table.py), DIR/fleet_report.md and its PNG plots, all or
nothing (DIR is staged and renamed into place). A bag that cannot be analysed is a row with
its error, never a failed run. Errors: one line `analyze_fleet: error: ...`, exit 2 (usage)
or 1 (no bags, an unreachable scheduler, an unwritable DIR); nothing left behind.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from collections.abc import Callable
from pathlib import Path

from seat_common import bag as bag_io
from seat_common.cli import CliError, CliParser, StagedOutputs, add_number, run_staged
from seat_common.dask_cluster import dask_client

from .. import analysis, cli_analyze_bag
from . import engine, plots, report, table
from .discover import VEHICLE_RULES, VehicleRule, find_bags
from .drift import vehicle_drift

PROG = "analyze_fleet"
DAILY_EXPOSURE = "daily_exposure_h"  # the exposure metrics' analysis setting
DEFAULT_WORKERS = max(1, min(4, os.cpu_count() or 1))
PARQUET, REPORT = "fleet.parquet", "fleet_report.md"


def build_parser() -> argparse.ArgumentParser:
    p = CliParser(
        prog=PROG,
        description="analyze_bag's analysis over many bags in parallel on Dask (an embedded "
        "LocalCluster or an existing cluster): fleet.parquet, a Markdown report and plots.",
    )
    p.add_argument("bags", nargs="+", metavar="BAG", help="bag, .mcap/.db3, or folder of bags")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (new)")
    p.add_argument(
        "--overwrite", action="store_true", help="replace DIR if it holds a previous fleet run"
    )
    e = p.add_argument_group("engine (dask.distributed)")
    e.add_argument("--scheduler", metavar="ADDRESS", help="existing cluster, tcp://host:8786")
    workers = "workers of the embedded cluster"
    add_number(e, "--workers", "-", 1, workers, integer=True, default=DEFAULT_WORKERS)
    e.add_argument(
        "--threads", action="store_true", help="embedded workers as threads of this process"
    )
    f = p.add_argument_group("fleet")
    f.add_argument(
        "--vehicle-from",
        default="tag:vehicle",
        metavar="RULE",
        help=f"how a bag names its vehicle: {VEHICLE_RULES}",
    )
    drift = "flag a vehicle whose resonance, damping or peak TR moved more"
    add_number(f, "--drift-warn-pct", "%", 0, drift, strict=True, default=10.0)
    daily = f"daily exposure duration (the analysis setting {DAILY_EXPOSURE})"
    add_number(f, "--daily-exposure-h", "h", 0, daily, strict=True)
    cli_analyze_bag._add_topic_flags(p)
    cli_analyze_bag._add_analysis_flags(p, analysis.analysis_settings())
    o = p.add_argument_group("output")
    o.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    o.add_argument("--quiet", action="store_true", help="no summary on stdout")
    return p


def fleet_settings(args: argparse.Namespace) -> dict:
    """analyze_bag's settings of the command line, with --daily-exposure-h."""
    if args.daily_exposure_h is not None:
        if DAILY_EXPOSURE not in analysis.analysis_settings():
            raise CliError(f"--daily-exposure-h: the analysis has no {DAILY_EXPOSURE} setting")
        args.overrides = [*args.overrides, f"{DAILY_EXPOSURE}={args.daily_exposure_h!r}"]
    return cli_analyze_bag.settings_from_args(args)


def _replace_previous(path: Path) -> None:
    """Remove a previous fleet run's DIR (checked before the work)."""
    shutil.rmtree(path)


def _check_out(args: argparse.Namespace) -> None:
    out = Path(args.out)
    if not (out.exists() or out.is_symlink()):
        return
    if not out.is_dir() or out.is_symlink():
        raise CliError(f"--out '{out}' exists and is not a directory")
    if not any(out.iterdir()):
        return
    if not args.overwrite:
        raise CliError(f"--out '{out}' exists; --overwrite replaces a previous fleet run")
    if not (out / PARQUET).is_file():
        raise CliError(f"--out '{out}' is not a previous fleet run (no {PARQUET}): not replaced")


def _rows_with_vehicles(bags, rows, rule: VehicleRule) -> list[dict]:
    out = []
    for bag, row in zip(bags, rows, strict=True):
        row = dict(row)
        row["bag"] = str(bag)
        row["vehicle"] = rule.vehicle(Path(bag), row.get("custom_data"))
        out.append(row)
    return out


def _png_writer(fig, path: Path) -> Callable[[Path], object]:
    """A `write_with` writer saving `fig` as `path` (the staged directory's file)."""
    return lambda _: fig.savefig(path, dpi=100)


def run(args: argparse.Namespace, outputs: StagedOutputs) -> dict:
    settings = fleet_settings(args)
    rule = VehicleRule.parse(args.vehicle_from)
    bags = find_bags(args.bags)
    outputs.protect(*bags)
    _check_out(args)
    outputs.reserve()
    topics = {
        "floor_topic": args.floor_topic,
        "seat_topic": args.seat_topic,
        "axis": args.axis,
        "excitation_topic": args.excitation_topic,
    }
    if topics["floor_topic"] == topics["seat_topic"]:
        raise CliError(f"the floor and seat topics are the same ('{args.floor_topic}')")
    progress = engine.Progress(PROG, enabled=not args.no_progress)
    with dask_client(args.scheduler, args.workers, not args.threads) as client:
        n = engine.worker_count(client)
        where = f"Dask cluster at {args.scheduler}" if args.scheduler else "embedded LocalCluster"
        kind = "worker thread" if args.threads and not args.scheduler else "worker"
        engine_text = f"{where}, {n} {kind}{'s' if n != 1 else ''}"
        rows = engine.run(client, bags, settings, topics, progress)
    rows = _rows_with_vehicles(bags, rows, rule)
    meta = {"settings": settings, "topics": topics, "vehicle_from": str(rule)}
    tab = table.build_table(rows, meta)
    out_dir = outputs.tmp("out")
    out_dir.mkdir()
    outputs.write_with("out", lambda _: table.write_parquet(tab, out_dir / PARQUET))
    listed = tab.to_pylist()
    drifts = vehicle_drift(listed)
    figures = {
        "bags.png": plots.bags_figure(listed),
        "exposure.png": plots.exposure_figure(listed),
        "drift.png": plots.drift_figure(drifts),
    }
    written = []
    for name, fig in figures.items():
        if fig is not None:
            outputs.write_with("out", _png_writer(fig, out_dir / name))
            written.append(name)
    facts = {
        "engine": engine_text,
        "vehicle_from": str(rule),
        "drift_warn_pct": args.drift_warn_pct,
        "daily_exposure_h": settings.get(DAILY_EXPOSURE),
    }
    text = report.report_markdown(listed, drifts, facts, written)
    outputs.write_with("out", lambda _: (out_dir / REPORT).write_text(text, encoding="utf-8"))
    outputs.commit()
    failed = sum(1 for r in listed if r["error"])
    return {"bags": len(listed), "failed": failed, "files": [PARQUET, REPORT, *written]}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    expected = (CliError, ValueError, bag_io.BagError, OSError)
    rc, done = run_staged(
        PROG,
        {"out": args.out},
        lambda outputs: run(args, outputs),
        expected,
        directories={"out": _replace_previous},
    )  # the bags found are protected in run(): DIR may lie beside them in their folder
    if rc:
        return rc
    assert done is not None  # rc 0: run's result
    if not args.quiet:
        n, bad = done["bags"], done["failed"]
        print(
            f"{PROG}: {n} bag(s), {n - bad} analysed, {bad} with an error -> {args.out} "
            f"({', '.join(done['files'])})"
        )
        if n and bad == n:
            print(f"{PROG}: WARNING no bag could be analysed (see {REPORT})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
