"""The demo's side of the ROS graph: its Monitor node, the suite's node processes and the
service and parameter calls it makes on them (seat_bringup.demo runs the stages).
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import Float64, Float64MultiArray
from std_srvs.srv import Trigger

from seat_common.executables import find_executable

from .suite import EXECUTABLES

PROG = "demo"
NS = "/seat"
DRAIN_TIMEOUT_S = 60.0  # wall time the analyzer gets to take the samples in flight
ANALYZER_STATUS = f"{NS}/analyzer: analyzer"  # seat_common.ros.status_name


class DemoError(Exception):
    pass


class Monitor(Node):
    """The demo's own node: watches the analyzer and calls the services."""

    def __init__(self):
        super().__init__(
            "demo_monitor",
            namespace=NS,
            parameter_overrides=[Parameter("use_sim_time", value=True)],
        )
        self.frequency = math.nan
        self.peak = math.nan
        self.resonance = math.nan
        self.spectrum: list = []
        self.spectrum_count = 0
        self.metrics: dict = {}
        self.flushed = False  # the newest analyzer status is an idle flush (input drained)
        self.create_subscription(
            Float64, "excitation/frequency", self._on_freq, qos_profile_sensor_data
        )
        self.create_subscription(
            Float64, "transmissibility/peak", lambda m: setattr(self, "peak", m.data), 10
        )
        self.create_subscription(
            Float64,
            "transmissibility/resonance_frequency",
            lambda m: setattr(self, "resonance", m.data),
            10,
        )
        self.create_subscription(Float64MultiArray, "transmissibility", self._on_tr, 10)
        self.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 50)
        self.trigger_clients = {
            name: self.create_client(Trigger, srv)
            for name, srv in (
                ("optimize", "optimize"),
                ("apply", "apply"),
                ("sim_reset", "simulator/reset"),
                ("sim_stop", "simulator/stop"),
                ("sim_start", "simulator/start"),
                ("analyzer_reset", "analyzer/reset"),
            )
        }

    def _on_freq(self, msg):
        self.frequency = msg.data

    def _on_tr(self, msg):
        k = msg.layout.dim[1].size if len(msg.layout.dim) > 1 else len(msg.data) // 4
        d = list(msg.data)
        self.spectrum = [d[i * k : (i + 1) * k] for i in range(4)]
        self.spectrum_count += 1

    def _on_diag(self, msg):
        for st in msg.status:
            if st.name == ANALYZER_STATUS:
                flushes = self.metrics.get("idle_flushes", 0) or 0
                self.metrics = {kv.key: _maybe_float(kv.value) for kv in st.values}
                self.flushed = (self.metrics.get("idle_flushes", 0) or 0) > flushes
                self.metrics["_level"] = (
                    int.from_bytes(st.level, "little")
                    if isinstance(st.level, bytes)
                    else int(st.level)
                )
                self.metrics["_message"] = st.message

    def sim_time(self) -> float:
        return self.get_clock().now().nanoseconds / 1e9


def _maybe_float(text: str):
    try:
        return float(text)
    except ValueError:
        return text


def spin_until(node: Node, predicate, timeout_s: float, what: str, tick=None) -> None:
    t_end = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > t_end:
            raise DemoError(f"{what} (waited {timeout_s:g} s)")
        rclpy.spin_once(node, timeout_sec=0.05)
        if tick is not None:
            tick()


# which process serves each of the demo's services (for its log tail on failure)
SERVICE_OWNER = {
    "optimize": "optimizer",
    "apply": "optimizer",
    "sim_reset": "simulator",
    "sim_stop": "simulator",
    "sim_start": "simulator",
    "analyzer_reset": "analyzer",
}
# services that may be asked again when an answer is lost (same request, same effect);
# optimize is not: a second request would start a second run
RETRYABLE = {
    "sim_reset": 5.0,
    "sim_stop": 5.0,
    "sim_start": 5.0,
    "analyzer_reset": 5.0,
    "apply": 20.0,
}


def drain(node: Monitor, procs: Processes) -> None:
    """With the simulator stopped: spin until the analyzer has taken every sample in flight.
    A busy analyzer runs seconds behind (its input queues hold qos_depth = 5000 samples);
    once it has received nothing new for idle_flush_s (steady time) it publishes the
    flushed result and a status with idle_flushes raised (no timer status follows while
    /clock stands still). Returns at once when the analyzer was idle already.
    """
    spin_until(
        node,
        lambda: node.flushed,
        DRAIN_TIMEOUT_S,
        "the analyzer did not catch up with the stopped simulator",
        procs.check,
    )


def pause(node: Node, procs: Processes, seconds: float) -> None:
    """Spin the node for `seconds` of wall time, watching the processes."""
    t_end = time.monotonic() + seconds
    spin_until(node, lambda: time.monotonic() >= t_end, seconds + 5.0, "", procs.check)


def call(node: Monitor, procs: Processes, name: str, timeout_s: float) -> str:
    """Call a Trigger service; ask again (retryable ones) when no answer comes in time.

    DDS can lose a service answer when the server's reply writer has not yet matched this
    client's reader (discovery under load), so one lost reply must not fail the demo.
    """
    client = node.trigger_clients[name]
    owner = SERVICE_OWNER[name]
    srv = node.resolve_service_name(client.srv_name)
    if not client.wait_for_service(timeout_sec=min(timeout_s, 30.0)):
        raise DemoError(f"service '{srv}' is not available{procs.tail(owner)}")
    deadline = time.monotonic() + timeout_s
    attempt_s = RETRYABLE.get(name, timeout_s)
    requests = 0
    while True:
        requests += 1
        future = client.call_async(Trigger.Request())
        wait_s = max(0.0, min(attempt_s, deadline - time.monotonic()))
        try:
            spin_until(node, future.done, wait_s, "", procs.check)
            break
        except DemoError:
            client.remove_pending_request(future)
            if time.monotonic() >= deadline - 1e-3:
                raise DemoError(
                    f"service '{srv}' did not answer in time (waited "
                    f"{timeout_s:g} s, {requests} request{'s' if requests > 1 else ''})"
                    f"{procs.tail(owner)}"
                ) from None
            print(
                f"{PROG}: no answer from '{srv}' in {attempt_s:g} s: asking again",
                file=sys.stderr,
                flush=True,
            )
    res = future.result()
    if not res.success:
        raise DemoError(f"service '{srv}' failed: {res.message.splitlines()[0]}")
    return res.message


def set_simulator(node: Monitor, procs: Processes, values: dict, timeout_s: float = 30.0):
    """Set simulator parameters through its set_parameters service (all must be accepted)."""
    client = AsyncParameterClient(node, f"{NS}/simulator")
    if not client.wait_for_services(timeout_sec=timeout_s):
        raise DemoError(
            f"the simulator's parameter services are not available{procs.tail('simulator')}"
        )
    future = client.set_parameters([Parameter(k, value=v) for k, v in values.items()])
    spin_until(
        node, future.done, timeout_s, "the simulator did not answer set_parameters", procs.check
    )
    refused = [
        f"{k}: {r.reason}" for k, r in zip(values, future.result().results) if not r.successful
    ]
    if refused:
        raise DemoError(f"the simulator refused {'; '.join(refused)}")


class Processes:
    """The suite's node processes, their logs in DIR/logs."""

    def __init__(self, logs: Path):
        self.logs = logs
        self.procs: dict[str, subprocess.Popen] = {}

    def start(self, name: str, cmd: list[str]) -> None:
        exe = find_executable(EXECUTABLES[cmd[0]], cmd[0])
        if exe is None:
            raise DemoError(
                f"executable '{cmd[0]}' not found (run tools/bootstrap.sh, or source the "
                "install space)"
            )
        log = open(self.logs / f"{name}.log", "w")  # noqa: SIM115 - closed with the process
        self.procs[name] = subprocess.Popen(
            [exe, *cmd[1:]], stdout=log, stderr=subprocess.STDOUT, start_new_session=True
        )

    def check(self) -> None:
        for name, p in self.procs.items():
            if p.poll() is not None:
                raise DemoError(
                    f"the {name} process exited with {p.returncode} (see "
                    f"{self.logs / (name + '.log')})"
                )

    def tail(self, name: str, lines: int = 3) -> str:
        """The last lines of a node's log, as a suffix for an error message."""
        log = self.logs / f"{name}.log"
        try:
            last = [
                ln.strip() for ln in log.read_text(errors="replace").splitlines() if ln.strip()
            ][-lines:]
        except OSError:
            return ""
        return f"; {name} log ({log}) ends: " + " | ".join(last) if last else ""

    def stop(self, name: str, timeout_s: float = 15.0) -> int | None:
        p = self.procs.pop(name, None)
        if p is None:
            return None
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT)
            try:
                p.wait(timeout_s)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        return p.returncode

    def stop_all(self) -> None:
        for name in list(self.procs):
            self.stop(name)
