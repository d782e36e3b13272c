"""`optimize`: the optimizer node's pipeline without ROS.

More: docs/modules.md (`seat_optimizer.cli_optimize`), docs/optimizer.md.
"""

from __future__ import annotations

import argparse
import sys
import time

from seat_common import cli
from seat_common.cli import CliError, CliParser, StagedOutputs, run_staged
from seat_common.jsonable import json_text
from seat_common.settings import parse_overrides

from . import pipeline
from .config import PRESETS, OptimizerConfig, config_file_values, load_config_file
from .problems import PROBLEMS
from .settings import OPTIMIZER_SETTINGS, default_settings

PROG = "optimize"
BAR_WIDTH = 30


def build_parser() -> argparse.ArgumentParser:
    p = CliParser(
        prog=PROG,
        description="Surrogate + NSGA-II optimisation of the seat's K1, C1, K2, C2, "
        "verified on the true model (the optimizer node's pipeline, without ROS).",
    )
    p.add_argument(
        "--config",
        metavar="YAML",
        help="settings: a ROS 2 params file (optimizer or /** section) or a plain "
        "mapping of OPTIMIZER_SETTINGS names",
    )
    p.add_argument("--seed", type=int, metavar="N", help="seed of every random choice")
    p.add_argument(
        "-p",
        dest="overrides",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="one setting; repeatable",
    )
    p.add_argument(
        "--improved",
        action="store_true",
        help="the GP + infill pipeline (-p pipeline=improved), on the paper problem too; "
        "the default pipeline of the comfort problem (kept for compatibility)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the true-model evaluations on this Dask cluster (tcp://host:8786; its "
        "workers need seatvib installed)",
    )
    p.add_argument(
        "--problem",
        choices=PROBLEMS.names(),
        help="the problem (default comfort: SEAT under --input within a seat's limits, by "
        "the GP + infill pipeline; paper: the paper's TR and f, by its GA-BP pipeline "
        "unless --improved or -p pipeline=...)",
    )
    p.add_argument(
        "--input",
        metavar="EM1..EM9|BAG_DIR",
        help="comfort: the floor input, an ISO 7096 class or a bag with the floor acceleration",
    )
    p.add_argument("--json", metavar="FILE", help="write the result JSON here")
    p.add_argument("--plot", metavar="PNG", help="write the figure here")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary line")
    return p


# --------------------------------------------------------------------------- configuration


def complete_result(result: dict) -> dict:
    """The core's result plus what the node and CLI layer add, only when missing:
    `sample_points`, the LHS samples with their true tr/f_hz (paper units), i.e. the core's
    `sample_designs` under the name the demo reads. Here, not in the node, so the CLI
    imports no ROS; the node imports it from here.
    """
    if "sample_points" not in result and "sample_designs" in result:
        result["sample_points"] = result["sample_designs"]
    return result


def _overrides(items: list[str]) -> dict:
    try:
        return parse_overrides(items, OPTIMIZER_SETTINGS)
    except ValueError as exc:
        raise CliError(str(exc)) from None


def configure(args: argparse.Namespace) -> OptimizerConfig:
    """The validated config of the command line: the settings it sets explicitly (the
    pipeline supplies the others, then the defaults); CliError / ValueError with a reason.
    """
    values: dict = {}
    if args.improved:
        values.update(PRESETS["improved"])
    if args.config:
        file_values = config_file_values(args.config)
        load_config_file(args.config)  # the file alone must be a valid config
        defaults = default_settings()
        # the file's settings: those it moved off the defaults (they win over --improved),
        # as the node counts its parameters
        values.update({k: v for k, v in file_values.items() if v != defaults.get(k)})
    flags = {name: name for name in ("seed", "problem", "input")}
    values.update(cli.add_flag_values(_overrides(args.overrides), args, flags))
    return OptimizerConfig.from_mapping(values)


# --------------------------------------------------------------------------- progress


class ProgressBar:
    """A one-line text bar on a terminal stream, redrawn at most `rate_hz` times a second."""

    def __init__(self, stream, rate_hz: float = 10.0) -> None:
        self.stream = stream
        self.period = 1.0 / rate_hz
        self._last = 0.0
        self._stage = ""
        self._shown = False
        self._t0 = time.monotonic()

    def __call__(self, stage: str, generation: int, fraction: float) -> None:
        now = time.monotonic()
        if stage == self._stage and now - self._last < self.period and fraction < 1.0:
            return
        self._last, self._stage = now, stage
        filled = int(round(BAR_WIDTH * min(1.0, max(0.0, fraction))))
        bar = "#" * filled + "." * (BAR_WIDTH - filled)
        self.stream.write(
            f"\r{PROG}: [{bar}] {100 * fraction:5.1f} %  {stage:<12} "
            f"{generation:>6}  {now - self._t0:6.1f} s "
        )
        self.stream.flush()
        self._shown = True

    def close(self) -> None:
        if self._shown:
            self.stream.write("\n")
            self.stream.flush()
            self._shown = False


# --------------------------------------------------------------------------- run


def _f(value, spec: str = ".4g") -> str:
    return "n/a" if value is None else format(value, spec)


def summary_text(result: dict) -> str:
    sel = result.get("selected") or {}
    base = result.get("baseline") or {}
    sim = sel.get("simulated") or {}
    params = sel.get("params") or {}
    design = ", ".join(f"{k.split('_')[0]}={_f(v)}" for k, v in params.items())
    sur = result.get("surrogate") or {}
    r2 = (sur.get("r2") or {}).get("tr") or {}
    total = (result.get("timing_s") or {}).get("total")
    warns = [f"{PROG}: WARN: {w}" for w in result.get("warnings") or []]
    if "seat" in sim:  # the comfort problem
        r2s = (sur.get("r2") or {}).get("seat") or {}
        unmet = [c["name"] for c in result.get("constraints") or [] if not c["met"]]
        text = (
            f"{PROG}: selected {design or 'none'} (N/mm, N s/mm): SEAT {_f(sim.get('seat'))}, "
            f"travel {_f(sim.get('travel_mm'))} mm r.m.s.; baseline SEAT "
            f"{_f(base.get('seat'))}, travel {_f(base.get('travel_mm'))} mm; "
            f"{'constraints met' if not unmet else 'NOT met: ' + ', '.join(unmet)}; "
            f"{len(result.get('pareto_front') or [])} front designs, surrogate R2(seat) "
            f"train {_f(r2s.get('train'), '.3f')} / hold-out "
            f"{_f(r2s.get('model_holdout'), '.3f')}, {_f(total, '.2f')} s"
        )
        return "\n".join([text, *warns])
    text = (
        f"{PROG}: selected {design or 'none'} (N/mm, N s/mm): TR {_f(sim.get('tr'))} at "
        f"{_f(sim.get('f_hz'))} Hz; baseline TR {_f(base.get('tr'))} at "
        f"{_f(base.get('f_hz'))} Hz; {len(result.get('pareto_front') or [])} front designs, "
        f"surrogate R2(tr) train {_f(r2.get('train'), '.3f')} / hold-out "
        f"{_f(r2.get('model_holdout'), '.3f')}, {_f(total, '.2f')} s"
    )
    return "\n".join([text, *warns])


def run(args: argparse.Namespace, outputs: StagedOutputs, bar: ProgressBar | None) -> dict:
    config = configure(args)
    outputs.reserve()
    if args.scheduler:
        from seat_common.dask_cluster import dask_client

        with dask_client(args.scheduler) as client:
            result = pipeline.run_optimization(config, progress=bar, executor=client)
    else:
        result = pipeline.run_optimization(config, progress=bar)
    result = complete_result(result)
    if bar is not None:
        bar.close()
    if "json" in outputs.targets:
        outputs.write_text("json", json_text(result))
    if "plot" in outputs.targets:
        from . import plots

        fig = plots.optimization_figure(result)
        outputs.write_with("plot", lambda path: plots.save_png(fig, path))
    outputs.commit()
    return result


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    bar = ProgressBar(sys.stderr) if not args.quiet and sys.stderr.isatty() else None
    targets = {"json": args.json, "plot": args.plot}
    close_bar = bar.close if bar is not None else None
    rc, result = run_staged(
        PROG, targets, lambda outputs: run(args, outputs, bar), on_failure=close_bar
    )
    if rc:
        return rc
    if not args.quiet:
        print(summary_text(result))
        cli.print_written(targets, f"{PROG}: written ")
    return 0


if __name__ == "__main__":
    sys.exit(main())
