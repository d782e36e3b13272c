"""`simulate`: the simulator's model and excitations offline, faster than real time.

More: docs/modules.md (`seat_sim.cli_simulate`).
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
from pathlib import Path

import numpy as np

from seat_common import bag as bag_io
from seat_common import topics
from seat_common.cli import CliError, CliParser, StagedOutputs, run_staged
from seat_common.jsonable import json_text, jsonable
from seat_common.params_file import load_ros_parameters
from seat_common.settings import check_setting, coerce, defaults, parse_overrides

from . import model, simulation
from .params import FRICTION_MODES, PARAM_SPECS, params_from_mapping

PROG = "simulate"
DEFAULT_ENDLESS_DURATION_S = 30.0
MAX_SAMPLES = 10**9  # one run: beyond this it does not finish in reasonable time
BAG_BYTES_PER_SAMPLE = 100  # a lower bound of the compressed bag per sample (4 topics)
FLAG_ALIASES = {"rms_mps2": "--rms"}  # flags older than the setting's name
_METAVARS = {"Hz": "HZ", "s": "S", "mm": "MM", "m/s^2": "MPS2"}
_IGNORED_FILE_KEYS = {"use_sim_time"}


def _choice(choices):
    """A flag value matched case-insensitively to one of `choices` (else as given)."""

    def parse(text: str) -> str:
        return next((c for c in choices if c.lower() == text.lower()), text)

    return parse


def _flag_arguments(spec) -> dict:
    """argparse keyword arguments of the flag of a run setting."""
    metavar = _METAVARS.get(spec.unit)
    unit = f" [{spec.unit}]" if metavar is None and spec.unit not in ("-", "1") else ""
    kw = {"dest": spec.name, "help": f"{spec.description}{unit}"}
    if isinstance(spec.default, bool):
        return {**kw, "action": argparse.BooleanOptionalAction, "default": None}
    if spec.choices:
        many = len(spec.choices) > 4
        names = f"{spec.choices[0]}..{spec.choices[-1]}" if many else "|".join(spec.choices)
        return {**kw, "type": _choice(spec.choices), "metavar": names}
    kind = type(spec.default)
    word = "N" if kind is int else spec.name.rsplit("_", 1)[-1].upper()
    return {**kw, "type": kind, "metavar": metavar or word}


def excitation_flags() -> dict[str, str]:
    """setting name -> flag of every excitation setting (generated from the registry)."""
    names = simulation.excitation_settings()
    return {n: FLAG_ALIASES.get(n, "--" + n.replace("_", "-")) for n in names}


def build_parser() -> argparse.ArgumentParser:
    specs = simulation.run_settings()
    p = CliParser(
        prog=PROG,
        description="Run the seat model offline, faster than real time, to a "
        "rosbag2 bag and/or a JSON summary (the simulator node's topics and model).",
    )
    g = p.add_argument_group("excitation (one flag per setting of the excitation registry)")
    for name, flag in excitation_flags().items():
        spec = specs[name]
        if name == "excitation":  # the kind: a usage error when unknown
            text = f"{spec.description} (default {spec.default})"
            g.add_argument(flag, dest=name, choices=spec.choices, help=text)
        else:
            g.add_argument(flag, **_flag_arguments(spec))
    r = p.add_argument_group("run")
    r.add_argument("--duration", type=float, metavar="S", help="length of the run")
    r.add_argument(
        "--rate", type=float, metavar="HZ", dest="rate", help="sample rate (default 500)"
    )
    r.add_argument("--friction", choices=FRICTION_MODES, help="friction model")
    r.add_argument(
        "--params-file",
        metavar="YAML",
        help="ROS 2 params file (seat parameters and simulator settings)",
    )
    r.add_argument(
        "-p",
        dest="overrides",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a seat parameter (SI) or simulator setting; repeatable",
    )
    o = p.add_argument_group("output")
    o.add_argument("--output", metavar="BAG_DIR", help="rosbag2 bag directory to write")
    o.add_argument(
        "--storage", choices=("mcap", "sqlite3"), default="mcap", help="bag storage (default mcap)"
    )
    o.add_argument("--overwrite", action="store_true", help="replace an existing --output bag")
    o.add_argument("--json", metavar="FILE", help="write the JSON summary here")
    o.add_argument("--quiet", action="store_true", help="no summary line on stdout")
    return p


# --------------------------------------------------------------------------- configuration


def _file_values(path: str, specs: dict) -> tuple[dict, dict]:
    """(seat values, settings) from a params file; unknown keys are an error."""
    try:
        raw = load_ros_parameters(path, "simulator")
    except ValueError as exc:
        raise CliError(str(exc)) from None
    seat, settings = {}, {}
    for name, value in raw.items():
        if name in PARAM_SPECS:
            seat[name] = value
        elif name in specs:
            settings[name] = coerce(name, value, specs)
        elif name not in _IGNORED_FILE_KEYS:
            raise CliError(f"params file {path}: unknown parameter '{name}'")
    return seat, settings


def _overrides(items: list[str], specs: dict) -> tuple[dict, dict]:
    """(seat values, settings) of the -p items."""
    try:
        values = parse_overrides(items, {**PARAM_SPECS, **specs}, "parameter")
    except ValueError as exc:
        raise CliError(str(exc)) from None
    seat = {k: v for k, v in values.items() if k in PARAM_SPECS}
    return seat, {k: v for k, v in values.items() if k not in PARAM_SPECS}


def _flag_values(args: argparse.Namespace, p_settings: dict) -> dict:
    """The settings given as flags (setting name -> value), checked against -p."""
    flags = {**excitation_flags(), "rate": "--rate"}
    given = {name: getattr(args, name) for name in flags}
    given = {name: value for name, value in given.items() if value is not None}
    for name, value in given.items():
        if name in p_settings and p_settings[name] != value:
            raise CliError(f"{name} is given both as {flags[name]} and as -p")
    return given


def _settings(args: argparse.Namespace, specs: dict) -> tuple[dict, dict, set]:
    """(seat values, run settings, names given explicitly) of the file, -p and the flags."""
    seat_values, settings = {}, defaults(specs)
    given: set[str] = set()
    if args.params_file:
        file_seat, file_settings = _file_values(args.params_file, specs)
        seat_values.update(file_seat)
        settings.update(file_settings)
        given.update(file_settings)
    p_seat, p_settings = _overrides(args.overrides, specs)
    flags = _flag_values(args, p_settings)
    if args.friction is not None:
        if "friction" in p_seat and p_seat["friction"] != args.friction:
            raise CliError("friction is given both as --friction and as -p")
        p_seat["friction"] = args.friction
    seat_values.update(p_seat)
    settings.update({**p_settings, **flags})
    given.update(p_settings, flags)
    kind = settings["excitation"]
    for name, flag in excitation_flags().items():
        kinds = specs[name].kinds
        if name in flags and kind not in kinds:
            raise CliError(
                f"{flag} does not apply to --excitation {kind} (it is for {', '.join(kinds)})"
            )
    return seat_values, settings, given


def configure(args: argparse.Namespace):
    """(seat params, settings, samples, excitation source) from the command line, validated."""
    specs = simulation.run_settings()
    seat_values, settings, given = _settings(args, specs)
    try:
        seat = params_from_mapping(seat_values)
        for name, value in settings.items():
            check_setting(name, value, specs)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    duration = args.duration
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise CliError(f"--duration must be a positive number of seconds, got {duration:g}")
    sweeps = specs["sweep_duration"].kinds if "sweep_duration" in specs else ()
    if settings["excitation"] in sweeps and duration is not None and "sweep_duration" not in given:
        settings["sweep_duration"] = duration  # one sweep over the run
    try:
        source = simulation.build_source(settings, settings["rate"])
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if duration is None:
        finite = source.excitation.n_samples is not None
        duration = source.excitation.duration_s if finite else DEFAULT_ENDLESS_DURATION_S
    n = int(round(duration * settings["rate"]))
    if n < 1:
        raise CliError(
            f"--duration {duration:g} s is shorter than one sample at {settings['rate']:g} Hz"
        )
    if n > MAX_SAMPLES:
        raise CliError(
            f"--duration {duration:g} s at {settings['rate']:g} Hz is {n:.3g} samples; one run "
            f"takes at most {MAX_SAMPLES:.0e} ({MAX_SAMPLES / settings['rate']:.6g} s at this rate)"
        )
    return seat, settings, n, source


def check_space(bag: str | None, n_total: int) -> None:
    """Refuse an --output bag that cannot fit on its file system (estimated from below)."""
    if not bag:
        return
    p = Path(bag).resolve().parent
    while not p.exists() and p != p.parent:
        p = p.parent
    need = n_total * BAG_BYTES_PER_SAMPLE
    try:
        free = shutil.disk_usage(p).free
    except OSError:
        return  # reserve() reports the unusable directory
    if need > free:
        raise CliError(
            f"--output '{bag}' needs at least {need / 1e9:.3g} GB for {n_total:.3g} samples; "
            f"'{p}' has {free / 1e9:.3g} GB free"
        )


# --------------------------------------------------------------------------- outputs


def check_output(bag: str | None, overwrite: bool) -> None:
    """An existing --output is replaced only with --overwrite, and only if it is a bag."""
    if not bag:
        return
    path = Path(bag)
    if path.exists() or path.is_symlink():
        if not overwrite:
            raise CliError(f"output '{path}' already exists (use --overwrite)")
        if not path.is_dir() or not (path / "metadata.yaml").is_file():
            raise CliError(f"refusing to overwrite '{path}': not a rosbag2 bag")


# --------------------------------------------------------------------------- run


_TOPICS = {
    "floor": (topics.FLOOR_TOPIC, bag_io.IMU),
    "cushion": (topics.CUSHION_TOPIC, bag_io.IMU),
    "joints": (topics.JOINTS_TOPIC, bag_io.JOINT_STATE),
    "frequency": (topics.FREQUENCY_TOPIC, bag_io.FLOAT64),
}


def _open_topics(bag: bag_io.BagWriter, seat, settings: dict) -> dict:
    """The simulator node's topics in `bag` (key -> absolute name), the run in custom data."""
    qos = bag_io.sensor_data_qos(simulation.HISTORY_DEPTH)
    names = {}
    for key, (topic, msgtype) in _TOPICS.items():
        names[key] = topics.absolute(topic)
        bag.add_topic(names[key], msgtype, qos)
    bag.set_custom_data(
        "seat_sim.simulate",
        json.dumps({"settings": settings, "seat": seat.to_dict()}, sort_keys=True),
    )
    return names


def _records(names: dict, settings: dict, stamps, result, freq, ticks) -> dict:
    """topic -> records of one chunk (the frequency once per tick where it is defined)."""
    pairs = np.column_stack
    return {
        names["floor"]: bag_io.imu_records(
            stamps, result.floor_acceleration, settings["floor_frame_id"]
        ),
        names["cushion"]: bag_io.imu_records(
            stamps, result.cushion_acceleration, settings["cushion_frame_id"]
        ),
        names["joints"]: bag_io.joint_state_records(
            stamps,
            topics.JOINT_NAMES,
            pairs([result.suspension_deflection, result.cushion_deflection]),
            pairs([result.suspension_velocity, result.cushion_velocity]),
            pairs([result.suspension_force, result.cushion_force]),
        ),
        names["frequency"]: bag_io.float64_records(stamps[ticks], freq[ticks]),
    }


def run(
    seat,
    settings: dict,
    n_total: int,
    source: simulation.ExcitationSource,
    bag: bag_io.BagWriter | None,
) -> dict:
    """Simulate n_total samples in 1 s chunks; write them to `bag`; return the summary."""
    rate = settings["rate"]
    sim = model.make_simulator(seat, rate)
    stats = simulation.RunStatistics(rate, n_total)
    names = None if bag is None else _open_topics(bag, seat, settings)
    per_tick = max(1, int(round(rate * settings["tick_period"])))
    chunk = max(per_tick, int(math.ceil(rate)))
    k = 0
    while k < n_total:
        m = min(chunk, n_total - k)
        floor, freq = source.generate(m)
        result = sim.step(floor)
        if not simulation.all_finite(result):
            raise CliError(
                f"the model produced non-finite values within {k / rate:g}-"
                f"{(k + m) / rate:g} s (check the seat parameters)"
            )
        stats.update(result)
        if bag is not None:
            stamps = simulation.sample_stamps_ns(0, k, m, rate)
            ticks = np.arange(per_tick - 1 - k % per_tick, m, per_tick)
            ticks = ticks[np.isfinite(freq[ticks])]
            bag.write_interleaved(_records(names, settings, stamps, result, freq, ticks))
        k += m
    summary = stats.summary()
    summary.update({"excitation": source.kind, "friction": seat.friction})
    return jsonable(summary)


def _describe(settings: dict, summary: dict) -> str:
    kind = settings["excitation"]
    specs = simulation.run_settings()
    own = [n for n, spec in specs.items() if spec.kinds and kind in spec.kinds and n != "loop"]
    own = [n for n in own if n != "excitation"]
    values = ", ".join(f"{n} {settings[n]}" for n in own)
    tr = summary["transmissibility_rms"]
    tr_text = "n/a (no floor motion)" if tr is None else f"{tr:.4f}"
    return (
        f"{kind}{f' ({values})' if values else ''}, {summary['duration_s']:g} s at "
        f"{summary['sample_rate_hz']:g} Hz ({summary['samples']} samples), friction "
        f"{summary['friction']}: transmissibility {tr_text} (cushion "
        f"{summary['cushion_rms_mps2']:.4g} / floor {summary['floor_rms_mps2']:.4g} m/s^2 "
        f"r.m.s. from {summary['settled_from_s']:g} s), max suspension travel "
        f"{summary['max_suspension_travel_m'] * 1e3:.3g} mm"
    )


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)

    def work(outputs: StagedOutputs):
        seat, settings, n_total, source = configure(args)
        outputs.protect(settings.get("replay_bag") or None, args.params_file)
        check_output(args.output, args.overwrite)
        check_space(args.output, n_total)
        outputs.reserve()
        if "output" in outputs.targets:
            with bag_io.BagWriter(
                outputs.tmp("output"), storage=args.storage, remove_on_error=True
            ) as bag:
                summary = run(seat, settings, n_total, source, bag)
        else:
            summary = run(seat, settings, n_total, source, None)
        if "json" in outputs.targets:
            outputs.write_text("json", json_text(summary))
        outputs.commit()
        return settings, summary

    targets = {"output": args.output, "json": args.json}
    expected = (CliError, ValueError, bag_io.BagError, OSError)
    rc, done = run_staged(PROG, targets, work, expected, directories={"output": bag_io.remove_bag})
    if rc:
        return rc
    settings, summary = done
    if not args.quiet:
        where = [str(p) for p in targets.values() if p]
        print(
            f"{PROG}: {_describe(settings, summary)}" + (f" -> {', '.join(where)}" if where else "")
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
