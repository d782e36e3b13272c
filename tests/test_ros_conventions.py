"""ROS conventions a ROS user relies on: sim time from a self-clocked simulator, sensor_msgs/Imu
covariance flags, QoS override parameters, diagnostics names unique per node, and nodes that
end cleanly (exit 0, no traceback) on the two SIGINTs of a `ros2 launch` Ctrl-C.
"""

import signal
import threading
import time
from pathlib import Path

import pytest
from node_processes import start_node, stop_node
from waiting import wait_until

pytestmark = pytest.mark.ros

BIN = Path(__file__).resolve().parents[1] / ".venv" / "bin"
SIMULATOR, ANALYZER = str(BIN / "simulator"), str(BIN / "analyzer")


class Probe:
    def __init__(self, ns: str):
        from background_node import BackgroundNode
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Imu

        self.lock = threading.Lock()
        self.imu, self.clock, self.diag = [], [], []
        self.bg = BackgroundNode("conventions_probe")
        node = self.bg.node
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
        node.create_subscription(Imu, f"{ns}/floor/imu", self._add(self.imu), qos)
        node.create_subscription(Clock, "/clock", self._add(self.clock), qos)
        node.create_subscription(DiagnosticArray, "/diagnostics", self._add(self.diag), 50)
        self.bg.start()

    def _add(self, into):
        def callback(msg):
            with self.lock:
                into.append(msg)

        return callback

    def get(self, what):
        with self.lock:
            return list(getattr(self, what))

    def close(self):
        self.bg.close()


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def test_self_clocked_simulator_runs_on_sim_time_and_stamps_everything_in_it():
    ns = "/conv_sim"
    proc = start_node(
        SIMULATOR,
        "-r",
        f"__ns:={ns}",
        "-p",
        "use_sim_time:=true",
        "-p",
        "realtime:=false",
        "-p",
        "speed_factor:=5.0",
        "-p",
        "rate:=200.0",
        "-p",
        f"qos_overrides.{ns}/floor/imu.publisher.reliability:=reliable",
    )
    probe = Probe(ns)
    try:
        name = f"{ns}/simulator: simulator"
        wait_until(
            lambda: (
                len(probe.get("imu")) > 400
                and any(s.name == name for m in probe.get("diag") for s in m.status)
            ),
            60,
            "samples and a simulator status in sim time",
        )
        imus, clocks = probe.get("imu"), probe.get("clock")
        # sim time starts at 0 (no clock before the node's own) and runs faster than the wall
        first, last = _ns(imus[0].header.stamp), _ns(imus[-1].header.stamp)
        assert first < 60e9 and last > first
        assert all(m.orientation_covariance[0] == -1.0 for m in imus)
        assert all(m.angular_velocity_covariance[0] == -1.0 for m in imus)
        assert max(_ns(c.clock) for c in clocks) >= last - 1e9
        wall = time.time_ns()
        for m in probe.get("diag"):
            for s in m.status:
                if s.name == name:  # stamped in sim time, not wall time
                    assert abs(_ns(m.header.stamp) - wall) > 1e15
                    assert _ns(m.header.stamp) <= max(_ns(c.clock) for c in clocks) + 2e9
        from rclpy.qos import ReliabilityPolicy

        def offered(topic):
            infos = probe.bg.node.get_publishers_info_by_topic(topic)
            return infos[0].qos_profile.reliability if infos else None

        assert offered(f"{ns}/floor/imu") == ReliabilityPolicy.RELIABLE  # overridden
        assert offered(f"{ns}/cushion/imu") == ReliabilityPolicy.BEST_EFFORT
    finally:
        probe.close()
        rc, out = stop_node(proc)
    assert rc == 0, out


def test_diagnostics_names_are_unique_per_node():
    procs = [
        start_node(SIMULATOR, "-r", f"__ns:={ns}", "-p", "rate:=100.0")
        for ns in ("/conv_a", "/conv_b")
    ]
    probe = Probe("/conv_a")
    try:
        wanted = {"/conv_a/simulator: simulator", "/conv_b/simulator: simulator"}

        def names():
            return {s.name for m in probe.get("diag") for s in m.status} & wanted

        wait_until(lambda: names() == wanted, 60, lambda: f"both statuses (saw {names()})")
        by_name = {s.name: s.hardware_id for m in probe.get("diag") for s in m.status}
        assert by_name["/conv_a/simulator: simulator"] == "/conv_a/simulator"
    finally:
        probe.close()
        results = [stop_node(p) for p in procs]
    assert all(rc == 0 for rc, _ in results), results


@pytest.mark.parametrize("executable", [SIMULATOR, ANALYZER], ids=["simulator", "analyzer"])
def test_two_sigints_end_a_node_with_exit_0_and_no_traceback(executable):
    """The terminal's SIGINT, then launch's own, a moment apart."""
    ns = "/conv_sig"
    proc = start_node(executable, "-r", f"__ns:={ns}")
    probe = Probe(ns)
    try:
        name = f"{ns}/{Path(executable).name}: {Path(executable).name}"
        wait_until(
            lambda: any(s.name == name for m in probe.get("diag") for s in m.status),
            60,
            f"{name} on /diagnostics",
        )
    finally:
        probe.close()
    proc.send_signal(signal.SIGINT)
    time.sleep(0.01)  # the second signal comes while the node is stopping, not with the first
    proc.send_signal(signal.SIGINT)
    rc, out = stop_node(proc, timeout=20)
    assert rc == 0 and "Traceback" not in out, out
