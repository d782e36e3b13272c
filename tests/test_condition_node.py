"""The analyzer's daily exposure and condition outputs on a real ROS graph: a simulator with
a worn damper (C1 -50 %) feeds an analyzer whose `baseline` is the default seat YAML; the
exposure topics and status appear, and the condition topic and status WARN 'damper worn'.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from node_processes import GraphProbe, start_node, stop_node
from std_msgs.msg import Float64, String

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[1]
BIN = REPO / ".venv" / "bin"
DEFAULT_SEAT = REPO / "ros_ws/src/seat_sim/config/default_seat.yaml"
NS = "/seat_condition"


class Probe(GraphProbe):
    def __init__(self):
        super().__init__("probe_condition", NS, {"a8": [], "condition": [], "status": []})
        sub = self.node.create_subscription
        sub(Float64, f"{NS}/exposure/a8", lambda m: self._add("a8", m.data), 10)
        sub(String, f"{NS}/condition", lambda m: self._add("condition", json.loads(m.data)), 10)
        sub(DiagnosticArray, "/diagnostics", self._diag, 50)
        self.start()

    def _diag(self, msg):
        for s in msg.status:
            if s.hardware_id == f"{NS}/analyzer":
                self._add("status", (s.name, s.level, s.message))


def test_live_exposure_and_condition_of_a_worn_damper():
    analyzer = start_node(
        str(BIN / "analyzer"),
        "-r",
        f"__ns:={NS}",
        "-p",
        "use_sim_time:=true",
        "-p",
        f"baseline:={DEFAULT_SEAT}",
        "-p",
        "condition_period_s:=5.0",
        "-p",
        "condition_window_s:=40.0",
        "-p",
        "resolution_hz:=0.1",  # 2 segments: 20 s of data before the first assessment
    )
    probe = Probe()
    sim = start_node(
        str(BIN / "simulator"),
        "-r",
        f"__ns:={NS}",
        "-p",
        "rate:=50.0",
        "-p",
        "excitation:=random",
        "-p",
        "realtime:=false",
        "-p",
        "speed_factor:=5.0",
        "-p",
        "C1:=1799.0",
    )
    try:
        assert probe.wait_for(lambda d: d["a8"], timeout=60.0), "no exposure/a8"

        def exposure_status(d):
            return any(name.endswith(" exposure") for name, _, msg in d["status"])

        assert probe.wait_for(exposure_status, timeout=30.0)
        assert probe.wait_for(lambda d: d["condition"], timeout=300.0), "no condition"
        cond = probe.snapshot()["condition"][-1]
        assert cond["identification"] == "ok", cond
        assert cond["status"] == "WARN"
        assert any(f.startswith("damper worn") for f in cond["findings"]), cond["findings"]

        def warned(d):
            return any(
                name.endswith(" condition")
                and level == DiagnosticStatus.WARN
                and "damper worn" in msg
                for name, level, msg in d["status"]
            )

        assert probe.wait_for(warned, timeout=30.0)
    finally:
        probe.close()
        sim_rc, sim_out = stop_node(sim)
        rc, out = stop_node(analyzer)
    assert rc == 0, out
    assert sim_rc == 0, sim_out
