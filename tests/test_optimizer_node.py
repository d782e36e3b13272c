"""The `optimizer` node on a real ROS graph (DDS isolated per run by conftest.py). No mocks.

The installed executables run as subprocesses: an `optimizer` with small sizes (set as
--ros-args parameters; a run takes well under a second) and a seat_sim `simulator` (not
started: it only serves its parameters). A probe node in this process, spun by its own
MultiThreadedExecutor, calls the services and subscribes to the outputs. The tests run in
file order on one pair of nodes (apply-before-any-result first).
"""

import json
import math
import threading
import time
from pathlib import Path

import pytest
from background_node import BackgroundNode
from diagnostic_msgs.msg import DiagnosticArray
from node_processes import start_node, stop_node
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import (
    DescribeParameters,
    GetParameters,
    SetParameters,
    SetParametersAtomically,
)
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger
from waiting import holds_within, wait_until

from seat_optimizer import pipeline
from seat_sim.params import SeatParams, save_params_yaml

pytestmark = pytest.mark.ros

BIN = Path(__file__).resolve().parents[1] / ".venv" / "bin"
NS = "/seat"
STATUS = f"{NS}/optimizer: optimizer"  # "<fully qualified node name>: optimizer"
SMALL = {
    "problem": "paper",
    "samples": 12,
    "ga_population": 10,
    "ga_generations": 5,
    "bp_epochs": 50,
    "accuracy_seeds": 2,
    "cv_folds": 3,
    "cv_repeats": 1,
    "holdout_samples": 10,
    "nsga_population": 12,
    "nsga_generations": 5,
    "verify_points": 8,
    "reference_front": False,
}
# the paper's sizes, with GA and BP long enough that a run cannot end before the cancel
LONG = {
    "problem": "paper",
    "samples": 30,
    "ga_population": 50,
    "ga_generations": 2000,
    "bp_epochs": 100000,
    "accuracy_seeds": 10,
    "cv_folds": 5,
    "cv_repeats": 2,
    "holdout_samples": 100,
    "nsga_population": 50,
    "nsga_generations": 100,
    "verify_points": 50,
}
SCHEMA_KEYS = {
    "config",
    "samples",
    "surrogate",
    "pareto_front",
    "selected",
    "baseline",
    "hypervolume",
    "timing_s",
    "sample_points",
}
DESIGN_KEYS = ("K1_N_per_mm", "C1_Ns_per_mm", "K2_N_per_mm", "C2_Ns_per_mm")


def _ros_value(value) -> ParameterValue:
    if isinstance(value, bool):
        return ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
    if isinstance(value, int):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
    if isinstance(value, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)


def _ros_arg(name, value) -> list[str]:
    text = str(value).lower() if isinstance(value, bool) else str(value)
    return ["-p", f"{name}:={text}"]


def start(executable, *ros_args):
    return start_node(BIN / executable, *ros_args)


stop_process = stop_node


class Probe(BackgroundNode):
    def __init__(self):
        super().__init__("optimizer_probe", threads=4, daemon=True)
        self.lock = threading.Lock()
        self.progress: list[dict] = []
        self.diagnostics: list[tuple[int, str, dict]] = []
        self.node.create_subscription(
            DiagnosticArray, f"{NS}/optimizer/progress", self._on_progress, 100
        )
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 50)
        self._service_clients = {}
        self.clients = {
            name: self.node.create_client(Trigger, f"{NS}/{name}")
            for name in ("optimize", "cancel", "apply")
        }
        self.start()

    def _on_progress(self, msg):
        with self.lock:
            for s in msg.status:
                self.progress.append(
                    {kv.key: kv.value for kv in s.values} | {"_message": s.message, "_name": s.name}
                )

    def _on_diag(self, msg):
        with self.lock:
            for s in msg.status:
                if s.name == STATUS:
                    self.diagnostics.append(
                        (s.level, s.message, {kv.key: kv.value for kv in s.values})
                    )

    def wait_for(self, predicate, timeout):
        def check():
            with self.lock:
                return predicate()

        return bool(holds_within(check, timeout, poll_s=0.01))

    def call_async(self, client, request):
        return client.call_async(request)

    @staticmethod
    def result(future, timeout):
        wait_until(future.done, timeout, "an answer", poll_s=0.002)
        return future.result()

    def trigger(self, name, timeout=30.0):
        t0 = time.monotonic()
        answer = self.result(self.clients[name].call_async(Trigger.Request()), timeout)
        return answer, time.monotonic() - t0

    def service(self, srv_type, name, request, timeout=10.0):
        # clients are kept: destroying one while the executor spins races with its wait set
        client = self._service_clients.get(name)
        if client is None:
            client = self._service_clients[name] = self.node.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=timeout), name
        return self.result(client.call_async(request), timeout)

    def set_parameters(self, node, values: dict, atomically=False):
        msgs = [ParameterMsg(name=k, value=_ros_value(v)) for k, v in values.items()]
        if atomically:
            return [
                self.service(
                    SetParametersAtomically,
                    f"{node}/set_parameters_atomically",
                    SetParametersAtomically.Request(parameters=msgs),
                ).result
            ]
        return self.service(
            SetParameters, f"{node}/set_parameters", SetParameters.Request(parameters=msgs)
        ).results

    def get_parameters(self, node, names):
        values = self.service(
            GetParameters, f"{node}/get_parameters", GetParameters.Request(names=list(names))
        ).values
        out = {}
        for name, v in zip(names, values):
            out[name] = {
                ParameterType.PARAMETER_DOUBLE: v.double_value,
                ParameterType.PARAMETER_INTEGER: v.integer_value,
                ParameterType.PARAMETER_BOOL: v.bool_value,
                ParameterType.PARAMETER_STRING: v.string_value,
            }.get(v.type)
        return out

    def latched(self, msg_type, topic, timeout=5.0):
        """Subscribe now (a late subscriber) and return the first message."""
        got = []
        qos = QoSProfile(
            depth=1,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        self.node.create_subscription(msg_type, topic, got.append, qos)
        assert self.wait_for(lambda: bool(got), timeout), f"nothing on {topic}"
        return got[0]


@pytest.fixture(scope="module")
def graph():
    sim = start("simulator", *_ros_arg("autostart", False))
    args = [a for k, v in SMALL.items() for a in _ros_arg(k, v)]
    opt = start("optimizer", *args)
    probe = Probe()
    try:
        for name, client in probe.clients.items():
            assert client.wait_for_service(timeout_sec=60), f"{NS}/{name} did not come up"
        probe.service(
            GetParameters,
            f"{NS}/simulator/get_parameters",
            GetParameters.Request(names=["K1"]),
            timeout=30,
        )
        yield probe, opt
    finally:
        probe.close()
        opt_rc, opt_log = stop_process(opt)
        sim_rc, sim_log = stop_process(sim)
    assert opt_rc == 0 and "Traceback" not in opt_log, opt_log
    assert sim_rc == 0 and "Traceback" not in sim_log, sim_log


@pytest.fixture(scope="module")
def first_result(graph):
    probe, _ = graph
    answer, seconds = probe.trigger("optimize")
    assert answer.success, answer.message
    return json.loads(answer.message), seconds


def test_parameters_are_declared_with_descriptors(graph):
    probe, _ = graph
    names = [
        "samples",
        "nsga_population",
        "learning_rate",
        "surrogate",
        "simulator_node",
        "apply_timeout_s",
    ]
    desc = {
        d.name: d
        for d in probe.service(
            DescribeParameters,
            f"{NS}/optimizer/describe_parameters",
            DescribeParameters.Request(names=names),
        ).descriptors
    }
    assert desc["samples"].integer_range[0].from_value == 4
    assert desc["samples"].integer_range[0].to_value == 10000
    assert desc["learning_rate"].floating_point_range[0].to_value == 10.0
    assert "gabp" in desc["surrogate"].additional_constraints
    assert "[s]" in desc["apply_timeout_s"].description
    values = probe.get_parameters(
        f"{NS}/optimizer", ["samples", "simulator_node", "nsga_generations", "seed"]
    )
    assert values == {
        "samples": 12,
        "simulator_node": "/seat/simulator",
        "nsga_generations": 5,
        "seed": 0,
    }


def test_apply_before_any_result_fails_with_reason(graph):
    probe, _ = graph
    answer, seconds = probe.trigger("apply")
    assert not answer.success
    assert "no result" in answer.message
    assert seconds < 1.0


def test_cancel_without_a_run_fails(graph):
    probe, _ = graph
    answer, _ = probe.trigger("cancel")
    assert not answer.success and "no optimization" in answer.message


def test_absurd_sizes_are_refused_with_a_reason(graph):
    probe, _ = graph
    node = f"{NS}/optimizer"
    (r,) = probe.set_parameters(node, {"nsga_population": 10**7})
    assert not r.successful and "nsga_population" in r.reason
    # each value in range, the combination absurd: the core's reason
    (r,) = probe.set_parameters(node, {"ga_population": 10000, "samples": 10000}, atomically=True)
    assert not r.successful and "GA's batched tensor" in r.reason
    (r,) = probe.set_parameters(node, {"seat_params_file": "/nonexistent/seat.yaml"})
    assert not r.successful and "cannot read params file" in r.reason
    (r,) = probe.set_parameters(node, {"K1_min_N_per_mm": 95.0})
    assert not r.successful and "K1_min_N_per_mm" in r.reason
    # nothing changed, the node runs on
    assert probe.get_parameters(node, ["nsga_population", "ga_population", "samples"]) == {
        "nsga_population": 12,
        "ga_population": 10,
        "samples": 12,
    }


def test_optimize_answers_with_the_result_json(graph, first_result):
    _probe, _ = graph
    result, seconds = first_result
    assert set(result) >= SCHEMA_KEYS
    assert result["samples"] == 12 and result["config"]["samples"] == 12
    for obj in ("tr", "f_hz"):
        assert {"r2", "mae", "rmse"} <= set(result["surrogate"][obj])
    assert result["pareto_front"]
    for row in result["pareto_front"]:
        assert {*DESIGN_KEYS, "tr", "f_hz"} <= set(row)
    sel = result["selected"]
    assert set(DESIGN_KEYS) <= set(sel["params"])
    assert {"tr", "f_hz"} <= set(sel["predicted"]) and {"tr", "f_hz"} <= set(sel["simulated"])
    assert {"params", "tr", "f_hz"} <= set(result["baseline"])
    assert len(result["sample_points"]) == 12
    assert {*DESIGN_KEYS, "tr", "f_hz"} <= set(result["sample_points"][0])
    assert seconds < 20
    # the same core as the CLI: the same config gives the same numbers in this process
    again = pipeline.run_optimization(pipeline.OptimizerConfig.from_mapping(result["config"]))
    assert again["pareto_front"] == result["pareto_front"]
    assert again["selected"] == result["selected"]


def test_progress_messages_carry_stage_generation_fraction(graph, first_result):
    probe, _ = graph
    assert probe.wait_for(lambda: any(p.get("state") == "done" for p in probe.progress), 5)
    with probe.lock:
        msgs = list(probe.progress)
    assert len(msgs) >= 3
    for p in msgs:
        assert {"stage", "generation", "fraction"} <= set(p)
        assert 0.0 <= float(p["fraction"]) <= 1.0
        int(p["generation"])
    stages = [p["stage"] for p in msgs]
    assert "sampling" in stages or "ga" in stages
    final = [p for p in msgs if p["state"] == "done"][-1]
    assert float(final["fraction"]) == 1.0 and final["_name"] == STATUS


def test_diagnostics_report_the_last_result(graph, first_result):
    probe, _ = graph
    assert probe.wait_for(lambda: any("last result" in m for _, m, _ in probe.diagnostics), 5)
    with probe.lock:
        _level, _message, values = [d for d in probe.diagnostics if "last result" in d[1]][-1]
    assert values["state"] == "idle" and int(values["runs_completed"]) >= 1
    # problem:=paper alone (the SMALL sizes): the paper's pipeline, GA-BP
    assert (values["pipeline"], values["surrogate"]) == ("paper", "gabp")
    assert first_result[0]["config"]["surrogate"] == "gabp"
    assert float(values["selected_tr"]) == pytest.approx(
        first_result[0]["selected"]["simulated"]["tr"], rel=1e-5
    )


def test_late_subscriber_gets_result_and_front(graph, first_result):
    probe, _ = graph
    result, _ = first_result
    text = probe.latched(String, f"{NS}/optimizer/result")
    assert json.loads(text.data)["selected"] == result["selected"]
    front = probe.latched(Float64MultiArray, f"{NS}/optimizer/pareto_front")
    dims = front.layout.dim
    n = len(result["pareto_front"])
    assert [d.label for d in dims] == ["quantity", "design"]
    assert dims[0].size == 6 and dims[1].size == n and len(front.data) == 6 * n
    rows = [front.data[i * n : (i + 1) * n] for i in range(6)]
    for j, p in enumerate(result["pareto_front"]):
        for i, key in enumerate(DESIGN_KEYS):
            assert rows[i][j] == pytest.approx(p[key] * 1000.0, rel=1e-12)  # SI
        assert rows[4][j] == pytest.approx(p["tr"]) and rows[5][j] == pytest.approx(p["f_hz"])


def test_apply_sets_the_simulator_parameters(graph, first_result):
    probe, _ = graph
    result, _ = first_result
    answer, seconds = probe.trigger("apply")
    assert answer.success, answer.message
    assert seconds < 5
    got = probe.get_parameters(f"{NS}/simulator", ["K1", "C1", "K2", "C2"])
    params = result["selected"]["params"]
    for var, key in zip(("K1", "C1", "K2", "C2"), DESIGN_KEYS):
        assert got[var] == pytest.approx(params[key] * 1000.0, rel=1e-12)


def test_apply_reports_an_unavailable_simulator(graph, first_result):
    probe, _ = graph
    node = f"{NS}/optimizer"
    results = probe.set_parameters(
        node, {"simulator_node": "/nowhere/simulator", "apply_timeout_s": 0.5}
    )
    assert all(r.successful for r in results)
    try:
        answer, seconds = probe.trigger("apply")
        assert not answer.success
        assert "/nowhere/simulator/set_parameters is not available" in answer.message
        assert 0.4 < seconds < 2.0
    finally:
        probe.set_parameters(node, {"simulator_node": "/seat/simulator", "apply_timeout_s": 5.0})


def test_apply_reports_the_targets_refusals(graph, first_result):
    """A node without K1..C2 (the optimizer itself, whose parameter service runs in another
    callback group than apply: no deadlock) refuses them: apply fails with its reasons.
    """
    probe, _ = graph
    node = f"{NS}/optimizer"
    assert all(r.successful for r in probe.set_parameters(node, {"simulator_node": "optimizer"}))
    try:
        answer, seconds = probe.trigger("apply")
        assert not answer.success
        assert "/seat/optimizer/set_parameters refused 4 of 4" in answer.message
        assert "K1:" in answer.message and "C2:" in answer.message
        assert seconds < 5
    finally:
        probe.set_parameters(node, {"simulator_node": "/seat/simulator"})


def test_busy_then_cancel_within_a_generation(graph, first_result):
    probe, _ = graph
    node = f"{NS}/optimizer"
    assert all(r.successful for r in probe.set_parameters(node, LONG))
    try:
        with probe.lock:
            probe.progress.clear()
        running = probe.clients["optimize"].call_async(Trigger.Request())
        assert probe.wait_for(
            lambda: any(p.get("state") == "running" and p["stage"] == "ga" for p in probe.progress),
            15,
        )
        busy, busy_s = probe.trigger("optimize", timeout=5)
        assert not busy.success and busy.message.startswith("busy")
        assert busy_s < 1.0
        t0 = time.monotonic()
        cancel, _ = probe.trigger("cancel", timeout=10)
        answer = probe.result(running, 5)
        latency = time.monotonic() - t0
        assert cancel.success, cancel.message
        assert not answer.success and answer.message.startswith("cancelled")
        assert latency < 2.0
        assert probe.wait_for(lambda: any(p.get("state") == "cancelled" for p in probe.progress), 5)
    finally:
        assert all(r.successful for r in probe.set_parameters(node, SMALL))
    # the node goes on: the next run works and still gives the first result (same seed)
    answer, _ = probe.trigger("optimize")
    assert answer.success, answer.message
    assert json.loads(answer.message)["selected"] == first_result[0]["selected"]


def test_a_config_that_fails_at_run_time_answers_with_the_reason(graph, tmp_path):
    probe, _ = graph
    node = f"{NS}/optimizer"
    seat_file = tmp_path / "seat.yaml"
    save_params_yaml(seat_file, SeatParams(load_mass=90.0))
    (r,) = probe.set_parameters(node, {"seat_params_file": str(seat_file)})
    assert r.successful, r.reason
    seat_file.unlink()
    try:
        answer, _ = probe.trigger("optimize")
        assert not answer.success
        assert "cannot read params file" in answer.message and str(seat_file) in answer.message
    finally:
        (r,) = probe.set_parameters(node, {"seat_params_file": ""})
        assert r.successful
    answer, _ = probe.trigger("optimize")
    assert answer.success and math.isfinite(json.loads(answer.message)["baseline"]["tr"])
