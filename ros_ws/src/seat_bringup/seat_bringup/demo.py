"""`demo [--output DIR]`: the suite end to end, as real ROS 2 nodes talking over DDS.

More: docs/modules.md (`seat_bringup.demo`).
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import rclpy

from seat_analysis.node_settings import NODE_SETTINGS
from seat_common import topics
from seat_common.cli import CliError, CliParser, check_inputs_kept, enclosing_bag, print_error
from seat_common.settings import check_setting
from seat_optimizer.problems.floor_input import is_em_class
from seat_optimizer.settings import OPTIMIZER_SETTINGS
from seat_sim import simulation

from . import demo_nodes, report
from .demo_nodes import (
    NS,
    PROG,
    SERVICE_OWNER,
    DemoError,
    Monitor,
    Processes,
    call,
    drain,
    pause,
    set_simulator,
    spin_until,
)

OPTIMIZER_FRICTION = "coulomb"  # the comfort problem's true model: the friction model
INPUT_SEED = OPTIMIZER_SETTINGS["input_seed"].default  # the optimizer's EM realisation
# --paper-pipeline: the optimizer's parameter that runs the paper's GA-BP pipeline (the
# default is the improved one, GP + infill)
PAPER_PIPELINE = {"pipeline": "paper"}
RETRYABLE = demo_nodes.RETRYABLE  # the services asked again (the tests read it here)
QUEUE_S = 30.0  # wall seconds of samples DDS holds for a reader that is behind
_QOS_DEPTH = NODE_SETTINGS["qos_depth"]
assert _QOS_DEPTH.maximum is not None  # declared with a range (node_settings)
QUEUE_MAX = int(_QOS_DEPTH.maximum)  # the analyzer refuses a deeper qos_depth
RECORD_SLACK_S = 0.05  # analyzer record longer than the stage by more: it held older samples
PEAK_VALUE = ("peak_transmissibility", "peak transmissibility")  # what a sweep must report
SEAT_VALUE = ("seat_value", "SEAT")  # what a floor-input stage must report


def input_stage(spec: str, duration_s: float) -> dict:
    """The simulator parameters, length [s] and label of the floor-input stage: an EM class
    (the optimizer's realisation: same rate and seed) or a bag replayed once.
    """
    if is_em_class(spec):
        if not duration_s >= 20.0:
            raise ValueError("need --input-duration >= 20")
        key = spec.strip().upper()
        params = {"excitation": "em", "em_class": key, "seed": int(INPUT_SEED)}
        return {"params": params, "duration_s": float(duration_s), "label": key}
    from seat_sim.excitations.replay import load_replay

    bag_dir = str(Path(spec).resolve())
    samples, fs = load_replay(bag_dir, str(OPTIMIZER_SETTINGS["input_topic"].default))
    params = {"excitation": "replay", "replay_bag": bag_dir}
    return {"params": params, "duration_s": (len(samples) - 1) / fs, "label": bag_dir}


def measure(
    node: Monitor,
    procs: Processes,
    name: str,
    sweep_s: float,
    seat: dict,
    timeout_s: float,
    quiet: bool,
    needs: tuple[str, str] = PEAK_VALUE,
) -> report.StageMeasurement:
    """Run one sweep from rest and return the analyzer's final numbers.

    A swept-sine transmissibility is only right when the analyzer holds the whole sweep from
    its start and nothing before it (missing the first 0.5 s of a 40 s sweep moved the peak
    by 1-10 %, docs/analysis.md). So: stop the simulator (its /clock stops too), restart its
    sweep (it stays stopped), wait until the analyzer has taken what is still in flight,
    reset it, start the simulator; afterwards check that the analyzer's record spans no
    more than the run, and run the stage once more if it does.
    """
    for attempt in (1, 2):
        st = _one_sweep(node, procs, name, sweep_s, seat, timeout_s, quiet, needs)
        extra_s = st.value("duration_s") - (st.t_end_s - st.t_start_s)
        gaps = st.value("gaps")
        if gaps > 0 or extra_s < -RECORD_SLACK_S:  # samples lost: the numbers are off
            problem = (
                f"the analyzer's {name} record has {int(gaps)} gaps ({_missing(st)} samples "
                "missing)"
            )
        elif extra_s > RECORD_SLACK_S:
            problem = f"the analyzer's {name} record holds {extra_s:.2f} s from before the run"
        else:
            return st
        print(
            f"{PROG}: {problem}{': measuring again' if attempt == 1 else ''}",
            file=sys.stderr,
            flush=True,
        )
    raise DemoError(
        f"{problem}, twice: the analyzer cannot keep up with the simulator on this machine "
        "now (try a lower --speed)"
    )


def _missing(st: report.StageMeasurement) -> int:
    counts = [st.value(f"missing_samples_{s}") for s in ("floor", "seat")]
    return int(max((c for c in counts if math.isfinite(c)), default=0))


def _one_sweep(
    node, procs, name, sweep_s, seat, timeout_s, quiet, needs
) -> report.StageMeasurement:
    if not node.sim_time() > 0:
        raise DemoError("no /clock from the simulator")
    for service in ("sim_stop", "sim_reset"):
        call(node, procs, service, 30.0)
    drain(node, procs)  # else the reset leaves the previous stage's queued samples
    call(node, procs, "analyzer_reset", 30.0)
    t0 = node.sim_time()  # the clock stands still until the start
    call(node, procs, "sim_start", 30.0)
    last_print = [0.0]

    def progress():
        procs.check()
        now = time.monotonic()
        if quiet or now - last_print[0] < 1.0:
            return
        last_print[0] = now
        m = node.metrics
        print(
            f"  [{name}] t={node.sim_time() - t0:6.1f}/{sweep_s:g} s  excitation "
            f"{node.frequency:5.2f} Hz  peak TR {node.peak:6.3f} at {node.resonance:5.2f} Hz"
            f"  samples {int(m.get('samples', 0) or 0):7d}",
            flush=True,
        )

    spin_until(
        node,
        lambda: node.sim_time() - t0 >= sweep_s + 0.5,
        timeout_s,
        f"the {name} sweep did not finish",
        progress,
    )
    call(node, procs, "sim_stop", 30.0)  # the rig rests until the next stage
    pause(node, procs, 0.3)  # the clock's last tick: the end of all the analyzer has seen
    drain(node, procs)  # the analyzer holds the whole run: its flushed result is final
    metrics = dict(node.metrics)
    st = report.StageMeasurement(
        name=name, metrics=metrics, seat=seat, t_start_s=t0, t_end_s=node.sim_time()
    )
    if len(node.spectrum) == 4:
        st.frequency_hz, st.magnitude, _, st.coherence = node.spectrum
    key, what = needs  # the number the stage is for
    if not math.isfinite(st.value(key)):
        raise DemoError(f"the analyzer reported no {what} for the {name} stage")
    return st


def _stage(
    node: Monitor,
    procs: Processes,
    args,
    timing: dict,
    number: str,
    when: str,
    seat: dict,
    params: dict | None = None,
    sweep: bool = False,
) -> report.StageMeasurement:
    """One stage on the seat `before` or `after` the optimization: the rig sweep or the
    floor input (after setting the simulator's `params`), timed into `timing`, told.
    """
    label = args.input_stage["label"]
    seat_name = {"before": "default", "after": "optimized"}[when]
    what = "rig sweep" if sweep else f"floor input {label}"
    print(f"{PROG}: stage {number}: {what} on the {seat_name} seat", flush=True)
    t = time.monotonic()
    if params is not None:
        set_simulator(node, procs, params)
    if sweep:
        name, duration_s, needs = when, args.sweep_duration, PEAK_VALUE
    else:
        name, duration_s, needs = f"{when}_input", args.input_stage["duration_s"], SEAT_VALUE
    timeout_s = duration_s / args.speed * 4 + 60
    st = measure(node, procs, name, duration_s, seat, timeout_s, args.quiet, needs)
    timing[f"sweep_{when}" if sweep else f"input_{when}"] = time.monotonic() - t
    if sweep:
        told = (
            f"peak TR {st.value('peak_transmissibility'):.3f} at "
            f"{st.value('resonance_frequency_hz'):.3f} Hz ({_intake(st)})"
        )
        print(f"{PROG}: {seat_name} seat: {told}", flush=True)
    else:
        print(f"{PROG}: {seat_name} seat under {label}: {_comfort(st)}", flush=True)
    return st


def _selection(sel: dict) -> str:
    """The selected design and its objectives, predicted and simulated."""
    design = ", ".join(f"{k.split('_')[0]} {v:.3g}" for k, v in (sel.get("params") or {}).items())
    pred, sim = sel.get("predicted") or {}, sel.get("simulated") or {}
    keys = [k for k in ("seat", "travel_mm") if k in sim] or [k for k in ("tr", "f_hz") if k in sim]
    values = "; ".join(
        f"{k} {pred.get(k, math.nan):.4g} predicted, {sim[k]:.4g} simulated" for k in keys
    )
    return f"selected {design} (N/mm, N s/mm): {values}"


def _comfort(st: report.StageMeasurement) -> str:
    return (
        f"SEAT {st.value('seat_value'):.3f}, seat a_w {st.value('seat_aw'):.3f} m/s^2, VDV "
        f"{st.value('seat_vdv'):.3f} m/s^1.75 ({_intake(st)})"
    )


def _intake(st: report.StageMeasurement) -> str:
    text = (
        f"{int(st.value('samples'))} aligned samples, {int(st.value('gaps'))} gaps, "
        f"{int(st.value('interpolated_samples'))} interpolated"
    )
    if st.metrics.get("_level", 0) != 0:  # the analyzer's WARN/ERROR, word for word
        text += f"; analyzer: {st.metrics.get('_message', '')}"
    return text


def main(argv=None) -> int:
    ap = CliParser(prog=PROG, description=__doc__.split("\n\n")[0])
    ap.add_argument("--output", default="out", help="output folder (default out/)")
    ap.add_argument(
        "--sweep-duration",
        type=float,
        default=90.0,
        help="rig sweep length in simulated seconds (default 90)",
    )
    ap.add_argument("--rate", type=float, default=200.0, help="simulator rate [Hz]")
    ap.add_argument(
        "--speed", type=float, default=3.0, help="simulated seconds per wall second (default 3)"
    )
    ap.add_argument(
        "--input",
        default=OPTIMIZER_SETTINGS["input"].default,
        help="floor input the seat is optimized for: an ISO 7096 class EM1..EM9 or a bag "
        f"directory (default {OPTIMIZER_SETTINGS['input'].default})",
    )
    ap.add_argument(
        "--input-duration",
        type=float,
        default=120.0,
        help="simulated seconds of an EM class input per stage (a bag: its length)",
    )
    ap.add_argument("--optimize-timeout", type=float, default=600.0)
    ap.add_argument(
        "--paper-pipeline",
        action="store_true",
        help="optimize with the paper's GA-BP pipeline (Table 3) instead of the default, "
        "improved GP + infill one",
    )
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    why = check_args(args)
    if why:
        return print_error(PROG, why, 2)
    try:
        args.input_stage = input_stage(args.input, args.input_duration)
    except ValueError as exc:
        return print_error(PROG, exc)
    out = Path(args.output)
    try:  # the demo reads the bag it records; it writes into no other bag
        check_inputs_kept({"output": out}, [enclosing_bag(out)])
    except CliError as exc:
        return print_error(PROG, exc)
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / "logs").mkdir(exist_ok=True)
    except OSError as exc:
        return print_error(PROG, f"cannot create {out}: {exc.strerror}")
    try:
        return run(args, out)
    except DemoError as exc:
        return print_error(PROG, exc)


def check_args(args) -> str:
    """Why the flags cannot make a run ('' if they can), before any process starts: the
    simulator's own limits for --rate, --sweep-duration and --speed, plus the demo's.
    """
    if not (args.sweep_duration >= 20 and args.rate >= 100):
        return "need --sweep-duration >= 20 and --rate >= 100"
    specs = simulation.run_settings()
    try:
        for flag, name, value in (
            ("--rate", "rate", args.rate),
            ("--sweep-duration", "sweep_duration", args.sweep_duration),
            ("--speed", "speed_factor", args.speed),
        ):
            try:
                check_setting(name, value, specs)
            except ValueError as exc:
                raise ValueError(f"{flag}: {exc}") from None
        simulation.check_tick(args.rate, float(specs["tick_period"].default))
    except ValueError as exc:
        return str(exc)
    t = args.optimize_timeout
    if not (math.isfinite(t) and t > 0):
        return f"--optimize-timeout must be a positive number of seconds, got {t:g}"
    return ""


def run(args, out: Path) -> int:
    t_begin = time.monotonic()
    timing = {}
    bag = out / "demo_bag"
    procs = Processes(out / "logs")
    # messages per topic, within the analyzer's qos_depth range
    queue = min(int(math.ceil(QUEUE_S * args.rate * args.speed)), QUEUE_MAX)
    sim_params = [
        "-p",
        f"rate:={args.rate}",
        # the seat the optimizer verifies its answers on: the default seat in the
        # optimizer's friction mode, so before, after and the verification agree
        "-p",
        f"friction:={OPTIMIZER_FRICTION}",
        "-p",
        "excitation:=rms_sweep",
        "-p",
        f"sweep_duration:={args.sweep_duration}",
        "-p",
        "loop:=false",
        "-p",
        "realtime:=false",
        "-p",
        f"speed_factor:={args.speed}",
        # the measured streams reliable, with room for QUEUE_S of them: the recorder and
        # the analyzer (reliable and as deep, below) get every sample back from DDS while
        # a loaded machine keeps them behind
        *(
            arg
            for topic in (topics.FLOOR_TOPIC, topics.CUSHION_TOPIC, topics.JOINTS_TOPIC)
            for policy, value in (("reliability", "reliable"), ("depth", queue))
            for arg in ("-p", f"qos_overrides.{NS}/{topic}.publisher.{policy}:={value}")
        ),
    ]
    rclpy.init()
    node = None
    try:
        print(
            f"{PROG}: starting simulator, analyzer, optimizer and record_bag "
            f"(logs in {out / 'logs'})",
            flush=True,
        )
        procs.start("simulator", ["simulator", "--ros-args", *sim_params])
        reliable = (
            arg
            for topic in (topics.FLOOR_TOPIC, topics.CUSHION_TOPIC)
            for arg in ("-p", f"qos_overrides.{NS}/{topic}.subscription.reliability:=reliable")
        )
        procs.start(
            "analyzer",
            ["analyzer", "--ros-args", "-p", "use_sim_time:=true", "-p", f"qos_depth:={queue}"]
            + list(reliable),
        )
        opt_values = {"input": args.input_stage["params"].get("replay_bag", args.input)}
        if args.paper_pipeline:
            opt_values.update(PAPER_PIPELINE)
        opt_params = [arg for k, v in opt_values.items() for arg in ("-p", f"{k}:={v}")]
        procs.start("optimizer", ["optimizer", "--ros-args", *opt_params])
        procs.start(
            "record_bag",
            [
                "record_bag",
                "-o",
                str(bag),
                "--overwrite",
                "--use-sim-time",
                "--compression",
                "zstd",
            ],
        )
        node = Monitor()
        spin_until(
            node,
            lambda: (
                node.count_publishers(f"{NS}/floor/imu") > 0
                and node.count_publishers(f"{NS}/transmissibility") > 0
            ),
            60.0,
            "the simulator or the analyzer did not come up",
            procs.check,
        )

        def recording(topic: str) -> bool:  # the sweeps are in the bag from their start
            infos = node.get_subscriptions_info_by_topic(f"{NS}/{topic}")
            return any(i.node_name == "record_bag" for i in infos)

        spin_until(
            node,
            lambda: recording("floor/imu") and recording("cushion/imu"),
            60.0,
            "record_bag did not subscribe to the simulator's topics",
            procs.check,
        )
        for name, client in node.trigger_clients.items():
            if not client.wait_for_service(timeout_sec=60.0):
                srv = node.resolve_service_name(client.srv_name)
                raise DemoError(f"service '{srv}' did not come up{procs.tail(SERVICE_OWNER[name])}")
        # the stages take their start from the simulator's /clock (0 until one has come),
        # and a stopped simulator publishes none
        spin_until(
            node, lambda: node.sim_time() > 0, 60.0, "no /clock from the simulator", procs.check
        )
        timing["startup"] = time.monotonic() - t_begin

        default_seat = {
            k: v for k, v in report.SeatParams().to_dict().items() if k in ("K1", "C1", "K2", "C2")
        }
        stage = args.input_stage
        before = _stage(node, procs, args, timing, "1", "before", default_seat, sweep=True)
        before_input = _stage(
            node, procs, args, timing, "1b", "before", default_seat, params=stage["params"]
        )

        pipeline_name = "GA-BP" if args.paper_pipeline else "GP + infill"
        print(
            f"{PROG}: stage 2: calling the optimizer (comfort problem under "
            f"{stage['label']}, {pipeline_name} surrogate, NSGA-II)",
            flush=True,
        )
        t = time.monotonic()
        try:
            optimization = json.loads(call(node, procs, "optimize", args.optimize_timeout))
        except json.JSONDecodeError:
            raise DemoError(
                "the optimize service answered with a message that is not JSON"
            ) from None
        timing["optimize"] = time.monotonic() - t
        sel = optimization.get("selected", {})
        print(f"{PROG}: {_selection(sel)}", flush=True)
        call(node, procs, "apply", 60.0)
        params = sel.get("params", {})
        applied = {
            "K1": params.get("K1_N_per_mm", math.nan) * 1e3,
            "C1": params.get("C1_Ns_per_mm", math.nan) * 1e3,
            "K2": params.get("K2_N_per_mm", math.nan) * 1e3,
            "C2": params.get("C2_Ns_per_mm", math.nan) * 1e3,
        }

        after_input = _stage(node, procs, args, timing, "3", "after", applied)
        rig = {"excitation": "rms_sweep"}
        after = _stage(node, procs, args, timing, "3b", "after", applied, rig, sweep=True)

        rc = procs.stop("record_bag")
        if rc not in (0, None):
            raise DemoError(f"record_bag exited with {rc} (see {out / 'logs/record_bag.log'})")
        procs.stop_all()
        t = time.monotonic()
        summary = report.write_outputs(
            out,
            before,
            after,
            optimization,
            timing,
            str(bag),
            inputs=(before_input, after_input),
            input_label=stage["label"],
        )
        timing["report"] = time.monotonic() - t
        timing["total"] = time.monotonic() - t_begin
        c = summary["input_change_pct"]
        print(
            f"{PROG}: done in {timing['total']:.0f} s: under {stage['label']} SEAT "
            f"{before_input.value('seat_value'):.3f} -> {after_input.value('seat_value'):.3f} "
            f"({c['seat_value']:+.1f} %), seat a_w {c['seat_aw']:+.1f} %, peak TR "
            f"{before.value('peak_transmissibility'):.3f} -> "
            f"{after.value('peak_transmissibility'):.3f}; report {out / 'report.md'}"
        )
        return 0
    finally:
        procs.stop_all()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
