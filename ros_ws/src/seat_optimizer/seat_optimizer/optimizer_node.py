"""`optimizer` node: the GA-BP surrogate + NSGA-II pipeline behind ROS 2 services.

Thin ROS shell over seat_optimizer.pipeline (the same core `optimize` runs): it declares
every pipeline.OPTIMIZER_SETTINGS entry as a parameter (same names, units, ranges, choices),
validates changes with the core's checks and runs `pipeline.run_optimization` on request.

Services (relative to the node namespace, default /seat: /seat/optimize, ...), std_srvs/Trigger:
  optimize  runs one optimization with the node's current parameters (a snapshot taken at
            the call) and answers when it is done: success true, `message` = the result JSON
            (INTERFACES.md schema). success false at once with "busy: ..." while another
            run is going on, "cancelled: ..." when `cancel` stopped it, or the core's reason
            (e.g. "misconfigured: cannot read params file ...").
  cancel    stops a running optimization within one generation / epoch / design (the core
            polls it) and answers once it has stopped (at most CANCEL_WAIT_S); success false
            when nothing runs.
  apply     pushes the last result's selected design (K1, C1, K2, C2; paper units in the
            JSON times 1000 = SI) to `<simulator_node>/set_parameters`
            (rcl_interfaces/srv/SetParameters, one request with the four parameters).
            success only if the simulator accepted every one (its reasons otherwise); false
            with a reason when there is no result yet or the service does not come up or
            answer within apply_timeout_s.

Topics (relative to the namespace):
  optimizer/progress      diagnostic_msgs/DiagnosticArray: stage, generation, fraction
                          (+ state, run, elapsed_s) as KeyValues; at most progress_rate_hz
                          within a stage, the first report of every stage at once, and
                          always the final state (done / cancelled / failed).
  optimizer/result        std_msgs/String, the result JSON       } reliable, transient
  optimizer/pareto_front  std_msgs/Float64MultiArray             } local, depth 1: late
                          dim[0] "quantity" (6 rows K1, C1, K2, C2 [N/m, N s/m], tr [1],
                          f_hz [Hz]), dim[1] "design" (n), data row-major (row stride n)
  /diagnostics            status "seat_optimizer: optimizer": idle / running / last result
                          summary, every diagnostics_period_s and at every state change.

The result JSON is the core's, plus `sample_points` (the LHS samples with their true tr and
f_hz, paper units; the core's `sample_designs` under the name the demo reads) when missing.

Threads: run under a MultiThreadedExecutor (4 threads). `optimize` is in a reentrant
callback group of its own: the first call runs the pipeline in its callback thread (it
blocks that one thread), a concurrent call gets another thread and answers "busy" at once
(a mutually exclusive group would queue it until the run ended). cancel, apply and the
SetParameters client are in a second, reentrant group, so apply can wait for the
simulator's answer (completed by another executor thread) and cancel stays responsive
during a run; the parameter services and timers stay in the node's default group. The
pipeline's progress callback publishes from the run's thread.
"""

from __future__ import annotations

import gc
import json
import math
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue, SetParametersResult
from rcl_interfaces.srv import SetParameters
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String
from std_srvs.srv import Trigger

from seat_common.ros import (
    declare_settings,
    diagnostic_array,
    run_node,
    stage_parameters,
    watch_parameters,
)
from seat_common.settings import SettingSpec, check_setting
from seat_common.topics import DEFAULT_NAMESPACE

from . import pipeline
from .cli_optimize import complete_result
from .pipeline import OPTIMIZER_SETTINGS, OptimizationCancelled, OptimizerConfig
from .space import DESIGN_KEYS, DESIGN_VARIABLES, SI_PER_PAPER_UNIT

NODE_NAME = "optimizer"
STATUS_NAME = "seat_optimizer: optimizer"
PROGRESS_TOPIC = "optimizer/progress"
RESULT_TOPIC = "optimizer/result"
FRONT_TOPIC = "optimizer/pareto_front"
FRONT_ROWS = ("K1", "C1", "K2", "C2", "tr", "f_hz")
CANCEL_WAIT_S = 5.0  # cancel answers once the run stopped, or after this long
SHUTDOWN_WAIT_S = 2.0  # destroy_node waits this long for a cancelled run to stop
EXECUTOR_THREADS = 4
APPLY_RETRY_S = 2.0  # apply sends set_parameters again after this long without an answer

NODE_SETTINGS: dict[str, SettingSpec] = {
    s.name: s
    for s in (
        SettingSpec(
            "simulator_node",
            "/seat/simulator",
            "-",
            "node whose set_parameters "
            "service `apply` calls (relative names resolve in this node's namespace)",
        ),
        SettingSpec(
            "apply_timeout_s",
            5.0,
            "s",
            "how long `apply` waits for the simulator's "
            "set_parameters service to come up and to answer",
            0.1,
            600.0,
        ),
        SettingSpec(
            "progress_rate_hz",
            10.0,
            "Hz",
            "maximum rate of optimizer/progress "
            "within a stage (the first report of a stage and the final state are "
            "always published)",
            0.1,
            100.0,
        ),
        SettingSpec(
            "diagnostics_period_s", 1.0, "s", "period of the /diagnostics status", 0.1, 60.0
        ),
    )
}
_ALL_SPECS = {**OPTIMIZER_SETTINGS, **NODE_SETTINGS}


def _one_line(text) -> str:
    return " ".join(str(text).split())


def selected_si(result: dict | None) -> dict[str, float] | None:
    """K1, C1, K2, C2 [N/m, N s/m] of the result's selected design (None if there is none)."""
    sel = (result or {}).get("selected")
    if not sel or not sel.get("params"):
        return None
    params = sel["params"]
    return {
        var: float(params[key]) * SI_PER_PAPER_UNIT
        for var, key in zip(DESIGN_VARIABLES, DESIGN_KEYS)
    }


def pareto_front_message(result: dict) -> Float64MultiArray:
    """The 6 x n front: rows K1, C1, K2, C2 (SI), tr, f_hz; NaN for a missing value."""
    front = result.get("pareto_front") or []
    n = len(front)
    rows = []
    for key in DESIGN_KEYS:
        rows.append([float(p[key]) * SI_PER_PAPER_UNIT for p in front])
    for key in ("tr", "f_hz"):
        rows.append([math.nan if p.get(key) is None else float(p[key]) for p in front])
    msg = Float64MultiArray()
    msg.layout.dim = [
        MultiArrayDimension(label="quantity", size=len(FRONT_ROWS), stride=len(FRONT_ROWS) * n),
        MultiArrayDimension(label="design", size=n, stride=n),
    ]
    msg.layout.data_offset = 0
    msg.data = [v for row in rows for v in row]
    return msg


def latched_qos() -> QoSProfile:
    return QoSProfile(
        depth=1,
        history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


def _fmt(value) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:.6g}" if math.isfinite(value) else "n/a"
    return str(value)


class OptimizerNode(Node):
    def __init__(self, **kwargs) -> None:
        kwargs.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__(NODE_NAME, **kwargs)
        self._double_params, values = declare_settings(self, _ALL_SPECS)
        config, node_values = self._validate(values)

        self._lock = threading.Lock()
        self._config = config
        self._node_values = node_values
        self._staged: tuple | None = None
        # run state (under _lock)
        self._running = False
        self._cancel = threading.Event()
        self._stopped = threading.Event()  # set whenever no run is going on
        self._stopped.set()
        self._progress = {"stage": "idle", "generation": 0, "fraction": 0.0}
        self._run_started = 0.0
        self._last_progress_pub = 0.0
        self._last_stage = ""
        self._result: dict | None = None
        self._last_outcome = "none"
        self._last_error = ""
        self._last_run_s = math.nan
        self._last_applied = ""
        self._counts = {"runs": 0, "completed": 0, "cancelled": 0, "failed": 0, "busy": 0}
        self._param_clients: dict[str, object] = {}  # service -> SetParameters client

        self._optimize_group = ReentrantCallbackGroup()
        self._service_group = ReentrantCallbackGroup()
        latched = latched_qos()
        self._pub_progress = self.create_publisher(DiagnosticArray, PROGRESS_TOPIC, 10)
        self._pub_result = self.create_publisher(String, RESULT_TOPIC, latched)
        self._pub_front = self.create_publisher(Float64MultiArray, FRONT_TOPIC, latched)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_service(
            Trigger, "optimize", self._on_optimize, callback_group=self._optimize_group
        )
        self.create_service(Trigger, "cancel", self._on_cancel, callback_group=self._service_group)
        self.create_service(Trigger, "apply", self._on_apply, callback_group=self._service_group)
        self._diag_timer = self.create_timer(
            node_values["diagnostics_period_s"], self._publish_diagnostics
        )
        watch_parameters(
            self, self._double_params, self._on_set_parameters, self._on_parameters_set
        )
        c = config
        self.get_logger().info(
            f"ready: {c.surrogate} surrogate on {c.samples} samples, NSGA-II "
            f"{c.nsga_population} x {c.nsga_generations}, friction {c.friction}; apply -> "
            f"{self._set_parameters_service(node_values['simulator_node'])}"
        )

    # ------------------------------------------------------------------ parameters
    def _set_parameters_service(self, simulator_node: str) -> str:
        return self.resolve_service_name(f"{simulator_node.rstrip('/')}/set_parameters")

    def _validate(self, values: dict) -> tuple[OptimizerConfig, dict]:
        """(config, node settings) of a complete set of values; ValueError with a reason."""
        config = OptimizerConfig.from_mapping({k: values[k] for k in OPTIMIZER_SETTINGS})
        pipeline.build_problem(config)  # reads seat_params_file: a bad file fails now
        node_values = {k: values[k] for k in NODE_SETTINGS}
        for name in NODE_SETTINGS:
            check_setting(name, node_values[name], NODE_SETTINGS)
        sim = node_values["simulator_node"]
        if not sim.strip("/"):
            raise ValueError("simulator_node must not be empty")
        try:
            self._set_parameters_service(sim)
        except Exception as exc:  # rclpy raises several types for bad names
            raise ValueError(
                f"simulator_node {sim!r} is not a valid node name: {_one_line(exc)}"
            ) from None
        return config, node_values

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        self._staged, result = stage_parameters(
            {**self._config.to_dict(), **self._node_values}, parameters, self._validate
        )
        return result

    def _on_parameters_set(self, parameters: list[Parameter]) -> None:
        staged, self._staged = self._staged, None
        if staged is None:
            return
        config, node_values = staged
        old_period = self._node_values["diagnostics_period_s"]
        with self._lock:  # a run takes its snapshot under the lock
            self._config, self._node_values = config, node_values
        if node_values["diagnostics_period_s"] != old_period:
            self.destroy_timer(self._diag_timer)
            self._diag_timer = self.create_timer(
                node_values["diagnostics_period_s"], self._publish_diagnostics
            )
        names = [p.name for p in parameters if p.name in _ALL_SPECS]
        if names:
            self.get_logger().info(
                "parameters set: "
                + ", ".join(f"{p.name}={p.value}" for p in parameters if p.name in _ALL_SPECS)
                + (" (applies to the next run)" if self._running else "")
            )

    # ------------------------------------------------------------------ helpers
    def _publish(self, publisher, msg) -> None:
        """Publish unless the context is shut down (Ctrl-C during a run)."""
        if not self.context.ok():
            return
        try:
            publisher.publish(msg)
        except Exception:
            if self.context.ok():
                raise

    def _log(self, level: str, text: str) -> None:
        """Log unless the context is shut down (rclpy fixes the severity per call site)."""
        if not self.context.ok():
            return
        logger = self.get_logger()
        if level == "error":
            logger.error(text)
        elif level == "warning":
            logger.warning(text)
        else:
            logger.info(text)

    # ------------------------------------------------------------------ optimize
    def _on_optimize(self, request, response):
        with self._lock:
            if self._running:
                self._counts["busy"] += 1
                p = dict(self._progress)
                response.success = False
                response.message = (
                    f"busy: an optimization is running ({p['stage']}, "
                    f"{100 * p['fraction']:.0f} % done); call cancel to stop it"
                )
                return response
            self._running = True
            self._cancel.clear()
            self._stopped.clear()
            config = self._config
            self._counts["runs"] += 1
            run = self._counts["runs"]
            self._run_started = time.monotonic()
            self._progress = {"stage": "starting", "generation": 0, "fraction": 0.0}
            self._last_stage = ""
        self.get_logger().info(
            f"run {run}: optimizing (seed {config.seed}, {config.surrogate}, "
            f"{config.samples} samples)"
        )
        self._publish_progress("running", force=True)
        self._publish_diagnostics()
        outcome, message, result = "failed", "", None
        try:
            result = complete_result(
                pipeline.run_optimization(
                    config, progress=self._on_progress, cancel=self._cancel.is_set
                )
            )
            text = json.dumps(result, allow_nan=False)
            outcome, message = "done", text
        except OptimizationCancelled as exc:
            outcome, message = "cancelled", f"cancelled: {_one_line(exc)}"
        except ValueError as exc:  # the core's reason: a misconfiguration for this run
            message = f"misconfigured: {_one_line(exc)}"
        except Exception as exc:  # a bug or a resource problem: still an answer
            message = f"failed: {type(exc).__name__}: {_one_line(exc)}"
            self._log("error", f"run {run}: {message}")
        elapsed = time.monotonic() - self._run_started
        with self._lock:
            self._running = False
            self._last_outcome = outcome
            self._last_run_s = elapsed
            if outcome == "done":
                self._result = result
                self._last_error = ""
                self._counts["completed"] += 1
            else:
                self._last_error = message
                self._counts["cancelled" if outcome == "cancelled" else "failed"] += 1
                if outcome == "cancelled":
                    self._progress = {**self._progress, "stage": "cancelled"}
                else:
                    self._progress = {**self._progress, "stage": "failed"}
        try:
            if outcome == "done":
                self._publish(self._pub_result, String(data=message))
                self._publish(self._pub_front, pareto_front_message(result))
                self._log("info", f"run {run}: done in {elapsed:.2f} s: {self._summary(result)}")
            else:
                self._log("info" if outcome == "cancelled" else "warning", f"run {run}: {message}")
            self._publish_progress(outcome, force=True)
        finally:
            self._stopped.set()
        self._publish_diagnostics()
        response.success = outcome == "done"
        response.message = message
        return response

    def _on_progress(self, stage: str, generation: int, fraction: float) -> None:
        with self._lock:
            self._progress = {
                "stage": stage,
                "generation": int(generation),
                "fraction": float(fraction),
            }
        self._publish_progress("running")

    def _publish_progress(self, state: str, force: bool = False) -> None:
        now = time.monotonic()
        with self._lock:
            p = dict(self._progress)
            new_stage = p["stage"] != self._last_stage
            period = 1.0 / self._node_values["progress_rate_hz"]
            if not (force or new_stage or now - self._last_progress_pub >= period):
                return
            self._last_progress_pub = now
            self._last_stage = p["stage"]
            run = self._counts["runs"]
            elapsed = now - self._run_started
        message = (
            f"{state}: {p['stage']} {p['generation']}, {100 * p['fraction']:.1f} % done"
            if state == "running"
            else f"{state} after {elapsed:.2f} s"
        )
        level = DiagnosticStatus.ERROR if state == "failed" else DiagnosticStatus.OK
        self._publish(
            self._pub_progress,
            diagnostic_array(
                self,
                STATUS_NAME,
                level,
                message,
                {
                    "state": state,
                    "stage": p["stage"],
                    "generation": p["generation"],
                    "fraction": f"{p['fraction']:.6g}",
                    "run": run,
                    "elapsed_s": f"{elapsed:.3f}",
                },
            ),
        )

    # ------------------------------------------------------------------ cancel
    def _on_cancel(self, request, response):
        with self._lock:
            running = self._running
            if running:
                self._cancel.set()
        if not running:
            response.success = False
            response.message = "no optimization is running"
            return response
        t0 = time.monotonic()
        stopped = self._stopped.wait(CANCEL_WAIT_S)
        response.success = True
        if stopped:
            with self._lock:
                outcome, where = self._last_outcome, self._last_error
            if outcome == "cancelled":
                response.message = (
                    f"{where} (stopped {time.monotonic() - t0:.3f} s after the request)"
                )
            else:  # it finished (or failed) before reaching a cancellation point
                response.success = False
                response.message = f"the run ended ({outcome}) before it could be cancelled"
        else:
            response.message = (
                f"cancel requested; the run has not stopped within {CANCEL_WAIT_S:g} s"
            )
        self.get_logger().info(f"cancel: {response.message}")
        return response

    # ------------------------------------------------------------------ apply
    def _client(self, service: str):
        client = self._param_clients.get(service)
        if client is None:
            client = self.create_client(SetParameters, service, callback_group=self._service_group)
            self._param_clients[service] = client
        return client

    def _request_until(self, client, request, deadline: float):
        """Send a request, again every APPLY_RETRY_S without an answer, until the deadline.

        Setting the same parameters twice has the same effect as once, and DDS may drop a
        reply when the server has not yet matched this (new) client's reader.
        """
        while True:
            done = threading.Event()
            future = client.call_async(request)
            future.add_done_callback(lambda _f, ev=done: ev.set())
            remaining = deadline - time.monotonic()
            if done.wait(max(0.0, min(APPLY_RETRY_S, remaining))):
                return future.result()
            client.remove_pending_request(future)
            if remaining <= APPLY_RETRY_S or not self.context.ok():
                return None
            self.get_logger().warning(
                f"apply: no answer from {client.srv_name} in {APPLY_RETRY_S:g} s: asking again"
            )

    def _on_apply(self, request, response):
        try:
            return self._apply(response)
        except Exception as exc:  # never take the node down with a failed apply
            response.success = False
            response.message = f"apply failed: {type(exc).__name__}: {_one_line(exc)}"
            self.get_logger().error(response.message)
            return response

    def _apply(self, response):
        with self._lock:
            result = self._result
            node_values = dict(self._node_values)
        response.success = False
        if result is None:
            response.message = "no result yet: call optimize first"
            return response
        design = selected_si(result)
        if design is None:
            response.message = "the last result has no selected design (empty verified front)"
            return response
        service = self._set_parameters_service(node_values["simulator_node"])
        timeout = node_values["apply_timeout_s"]
        client = self._client(service)
        deadline = time.monotonic() + timeout
        while not client.service_is_ready():
            if time.monotonic() >= deadline or not self.context.ok():
                response.message = f"{service} is not available (waited {timeout:g} s)"
                return response
            time.sleep(0.02)
        req = SetParameters.Request()
        req.parameters = [
            ParameterMsg(
                name=name,
                value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value),
            )
            for name, value in design.items()
        ]
        answer = self._request_until(client, req, deadline)
        if answer is None:
            response.message = f"{service} did not answer within {timeout:g} s"
            return response
        if answer is None or len(answer.results) != len(design):
            response.message = f"{service} gave an unexpected answer"
            return response
        refused = [
            f"{name}: {r.reason or 'refused'}"
            for name, r in zip(design, answer.results)
            if not r.successful
        ]
        values = ", ".join(f"{k}={v:.6g}" for k, v in design.items())
        if refused:
            response.message = (
                f"{service} refused {len(refused)} of {len(design)} "
                f"parameters ({values}): " + "; ".join(refused)
            )
            self.get_logger().warning(f"apply: {response.message}")
            return response
        sim = result["selected"].get("simulated") or {}
        response.success = True
        target = service.removesuffix("/set_parameters")
        response.message = (
            f"applied to {target}: {values} (K in N/m, C in N s/m; simulated "
            f"TR {_fmt(sim.get('tr'))} at {_fmt(sim.get('f_hz'))} Hz)"
        )
        with self._lock:
            self._last_applied = f"{target}: {values}"
        self.get_logger().info(f"apply: {response.message}")
        self._publish_diagnostics()
        return response

    # ------------------------------------------------------------------ diagnostics
    @staticmethod
    def _summary(result: dict) -> str:
        sel = result.get("selected") or {}
        sim = sel.get("simulated") or {}
        base = result.get("baseline") or {}
        return (
            f"selected TR {_fmt(sim.get('tr'))} at {_fmt(sim.get('f_hz'))} Hz (baseline "
            f"TR {_fmt(base.get('tr'))} at {_fmt(base.get('f_hz'))} Hz), "
            f"{len(result.get('pareto_front') or [])} front designs"
        )

    def diagnostic_values(self) -> tuple[int, str, dict]:
        with self._lock:
            running, p = self._running, dict(self._progress)
            result, outcome, error = self._result, self._last_outcome, self._last_error
            counts, last_s, applied = dict(self._counts), self._last_run_s, self._last_applied
            config, node_values = self._config, dict(self._node_values)
            elapsed = time.monotonic() - self._run_started if running else last_s
        values = {
            "state": "running" if running else "idle",
            "stage": p["stage"],
            "generation": p["generation"],
            "fraction": p["fraction"],
            "runs": counts["runs"],
            "runs_completed": counts["completed"],
            "runs_cancelled": counts["cancelled"],
            "runs_failed": counts["failed"],
            "busy_refusals": counts["busy"],
            "last_outcome": outcome,
            "last_error": error or "none",
            "run_time_s" if running else "last_run_s": elapsed,
            "seed": config.seed,
            "surrogate": config.surrogate,
            "samples_setting": config.samples,
            "friction": config.friction,
            "simulator_node": node_values["simulator_node"],
            "last_applied": applied or "none",
        }
        if result is not None:
            sel = result.get("selected") or {}
            for key, v in (sel.get("params") or {}).items():
                values[f"selected_{key}"] = v
            for key in ("tr", "f_hz"):
                values[f"selected_{key}"] = (sel.get("simulated") or {}).get(key)
                values[f"selected_predicted_{key}"] = (sel.get("predicted") or {}).get(key)
                values[f"baseline_{key}"] = (result.get("baseline") or {}).get(key)
                red = (result.get("baseline") or {}).get("reduction_pct") or {}
                values[f"reduction_{key}_pct"] = (red.get("vs_baseline") or {}).get(key)
            values["front_designs"] = len(result.get("pareto_front") or [])
            values["hypervolume_verified"] = (result.get("hypervolume") or {}).get("verified")
            values["result_time_s"] = (result.get("timing_s") or {}).get("total")
        if running:
            level, message = (
                DiagnosticStatus.OK,
                (f"running: {p['stage']} {p['generation']}, {100 * p['fraction']:.0f} % done"),
            )
        elif outcome == "failed":
            level, message = DiagnosticStatus.WARN, f"idle; last run {error}"
        elif result is None:
            level, message = (
                DiagnosticStatus.OK,
                (
                    "idle (last run cancelled, no result yet)"
                    if outcome == "cancelled"
                    else "idle (no result yet)"
                ),
            )
        else:
            level, message = DiagnosticStatus.OK, "idle; last result: " + self._summary(result)
        return level, message, {k: _fmt(v) for k, v in values.items()}

    def _publish_diagnostics(self) -> None:
        if not self.context.ok():
            return
        level, message, values = self.diagnostic_values()
        self._publish(self._pub_diag, diagnostic_array(self, STATUS_NAME, level, message, values))

    def destroy_node(self):
        # a run in progress stops at its next poll; let it answer before the handles go
        self._cancel.set()
        if not self._stopped.is_set() and self._stopped.wait(SHUTDOWN_WAIT_S):
            time.sleep(0.05)  # the executor thread sends the "cancelled" response
        return super().destroy_node()


def _make_node() -> OptimizerNode:
    node = OptimizerNode()
    gc.freeze()  # keep the long-lived imports (torch, pymoo, rclpy) out of the collector
    return node


def main(args=None) -> int:
    return run_node(
        NODE_NAME,
        _make_node,
        args,
        executor_factory=lambda: MultiThreadedExecutor(num_threads=EXECUTOR_THREADS),
    )


if __name__ == "__main__":
    sys.exit(main())
