"""`bringup SUITE.yaml`: start the seatvib nodes of a suite file as separate processes.

Each node gets the suite's params file, its namespace and remappings; Ctrl-C (SIGINT) or
SIGTERM stops them all; if one exits with an error, the others are stopped and bringup
exits non-zero. `--dry-run` prints the commands. --namespace, --use-sim-time and
--params-file are the launch files' namespace:=, use_sim_time:= and params_file:=.
Executables are found as `ros2 run` finds them (seat_common.executables).
"""

from __future__ import annotations

import os
import shlex
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from seat_common.cli import CliParser, add_number, print_error
from seat_common.params_file import load_ros_parameters

from .suite import load_suite

PROG = "bringup"


def main(argv=None) -> int:
    ap = CliParser(prog=PROG, description=__doc__.split("\n\n")[0])
    ap.add_argument("suite", help="suite YAML (ROS 2 params file + seatvib_nodes list)")
    ap.add_argument("--dry-run", action="store_true", help="print the commands and exit")
    stop = "stop everything after this many seconds (0 = until Ctrl-C)"
    add_number(ap, "--duration", "s", 0, stop, default=0.0)
    ap.add_argument(
        "--namespace", default="", help="push every node under this namespace (as namespace:=)"
    )
    ap.add_argument(
        "--use-sim-time",
        choices=("true", "false"),
        help="set use_sim_time on every node (as use_sim_time:=)",
    )
    ap.add_argument(
        "--params-file",
        help="ROS 2 params file given to every node after the suite's (as params_file:=)",
    )
    args = ap.parse_args(argv)
    try:
        sim_time = None if args.use_sim_time is None else args.use_sim_time == "true"
        suite = load_suite(args.suite).with_arguments(args.namespace, sim_time)
        if args.params_file:
            load_ros_parameters(args.params_file)  # a params file, or one line and exit 1
    except ValueError as exc:
        return print_error(PROG, exc)
    extra = (str(Path(args.params_file).resolve()),) if args.params_file else ()
    with tempfile.TemporaryDirectory(prefix="seatvib-bringup-") as tmp:
        params = str(Path(tmp) / "params.yaml")
        suite.write_params_file(params)
        commands = [n.command(params if suite.parameters else None, extra) for n in suite.nodes]
        if args.dry_run:
            for c in commands:
                print(shlex.join(c))
            return 0
        return _run(commands, args.duration)


def _run(commands: list[list[str]], duration: float) -> int:
    procs: list[subprocess.Popen] = []
    stop = {"signal": None}

    def on_signal(signum, _frame):
        stop["signal"] = signum

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    rc = 0
    try:
        for c in commands:
            try:
                procs.append(subprocess.Popen(c, start_new_session=True))
            except OSError as exc:
                return print_error(PROG, f"cannot start {c[0]}: {exc.strerror}")
            print(f"{PROG}: started {shlex.join(c)} (pid {procs[-1].pid})", file=sys.stderr)
        t_end = time.monotonic() + duration if duration > 0 else None
        while stop["signal"] is None:
            if t_end is not None and time.monotonic() >= t_end:
                break
            failed = [p for p in procs if p.poll() not in (None, 0)]
            if failed:
                p = failed[0]
                print(
                    f"{PROG}: error: {Path(p.args[0]).name} exited with {p.returncode}; "
                    "stopping the suite",
                    file=sys.stderr,
                )
                rc = 1
                break
            if all(p.poll() is not None for p in procs):
                break
            time.sleep(0.1)
        return rc
    finally:
        _stop_all(procs)
        for s, h in old.items():
            signal.signal(s, h)


def _stop_all(procs: list[subprocess.Popen], timeout: float = 10.0) -> None:
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT)
    deadline = time.monotonic() + timeout
    for p in procs:
        try:
            p.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


if __name__ == "__main__":
    sys.exit(main())
