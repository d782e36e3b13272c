"""`optimizer` node: the optimization pipeline behind the `optimize`, `cancel` and `apply`
services (std_srvs/Trigger), with progress, result, Pareto front and /diagnostics topics.

A thin ROS shell over seat_optimizer.pipeline (the core `optimize` runs): every setting of
the optimizer's table is a parameter, checked by the core. Services, topics and threads:
docs/optimizer.md and docs/interfaces.md.
"""

from __future__ import annotations

import gc
import json
import math
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

from seat_common.ros import (
    declare_settings,
    diagnostic_array,
    run_node,
    stage_parameters,
    watch_parameters,
)
from seat_common.settings import SettingSpec, check_setting, load_specs
from seat_common.topics import DEFAULT_NAMESPACE

from . import pipeline
from .cli_optimize import complete_result
from .pipeline import OPTIMIZER_SETTINGS, OptimizationCancelled, OptimizerConfig
from .result_messages import (
    fmt,
    pareto_front_message,
    result_summary,
    result_values,
    selected_si,
)
from .set_parameters import ParameterPusher
from .settings import pipeline_of

NODE_NAME = "optimizer"
STATUS_TASK = "optimizer"  # status "<node>: optimizer"
PROGRESS_TOPIC = "optimizer/progress"
RESULT_TOPIC = "optimizer/result"
FRONT_TOPIC = "optimizer/pareto_front"
CANCEL_WAIT_S = 5.0  # cancel answers once the run stopped, or after this long
SHUTDOWN_WAIT_S = 2.0  # destroy_node waits this long for a cancelled run to stop
EXECUTOR_THREADS = 4

NODE_SETTINGS: dict[str, SettingSpec] = load_specs("seat_optimizer", "optimizer_node.yaml")
_ALL_SPECS = {**OPTIMIZER_SETTINGS, **NODE_SETTINGS}


def _one_line(text) -> str:
    return " ".join(str(text).split())


def latched_qos() -> QoSProfile:
    return QoSProfile(
        depth=1,
        history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


class OptimizerNode(Node):
    def __init__(self, **kwargs) -> None:
        kwargs.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__(NODE_NAME, **kwargs)
        self._double_params, values = declare_settings(self, _ALL_SPECS)
        config, node_values, params = self._validate(values)

        self._lock = threading.Lock()
        self._config = config
        self._node_values = node_values
        self._params = params  # the optimizer settings as the parameters hold them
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

        self._optimize_group = ReentrantCallbackGroup()
        self._service_group = ReentrantCallbackGroup()
        self._pusher = ParameterPusher(self, self._service_group)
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

    def _validate(self, values: dict) -> tuple[OptimizerConfig, dict, dict]:
        """(config, node settings, optimizer parameters) of a complete set of values;
        ValueError with a reason. A parameter at its default counts as not set: the
        pipeline (`pipeline`, auto: the problem's own) gives it its value, so problem:=paper
        alone runs the paper's GA-BP pipeline.
        """
        params = {k: values[k] for k in OPTIMIZER_SETTINGS}
        config = OptimizerConfig.from_mapping(
            {k: v for k, v in params.items() if v != OPTIMIZER_SETTINGS[k].default}
        )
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
        return config, node_values, params

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        self._staged, result = stage_parameters(
            {**self._params, **self._node_values}, parameters, self._validate
        )
        return result

    def _on_parameters_set(self, parameters: list[Parameter]) -> None:
        staged, self._staged = self._staged, None
        if staged is None:
            return
        config, node_values, params = staged
        old_period = self._node_values["diagnostics_period_s"]
        with self._lock:  # a run takes its snapshot under the lock
            self._config, self._node_values, self._params = config, node_values, params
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
                self._log("info", f"run {run}: done in {elapsed:.2f} s: {result_summary(result)}")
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
                STATUS_TASK,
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
        ok, reason = self._pusher.push(service, design, node_values["apply_timeout_s"])
        if not ok:
            response.message = reason
            self.get_logger().warning(f"apply: {reason}")
            return response
        values = ", ".join(f"{k}={v:.6g}" for k, v in design.items())
        sim = result["selected"].get("simulated") or {}
        response.success = True
        target = service.removesuffix("/set_parameters")
        response.message = (
            f"applied to {target}: {values} (K in N/m, C in N s/m; simulated "
            f"TR {fmt(sim.get('tr'))} at {fmt(sim.get('f_hz'))} Hz)"
        )
        with self._lock:
            self._last_applied = f"{target}: {values}"
        self.get_logger().info(f"apply: {response.message}")
        self._publish_diagnostics()
        return response

    # ------------------------------------------------------------------ diagnostics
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
            "problem": config.problem,
            "pipeline": pipeline_of(config),  # auto resolved
            "surrogate": config.surrogate,
            "samples_setting": config.samples,
            "friction": config.friction,
            "simulator_node": node_values["simulator_node"],
            "last_applied": applied or "none",
        }
        if result is not None:
            values.update(result_values(result))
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
            level, message = DiagnosticStatus.OK, "idle; last result: " + result_summary(result)
        return level, message, {k: fmt(v) for k, v in values.items()}

    def _publish_diagnostics(self) -> None:
        if not self.context.ok():
            return
        level, message, values = self.diagnostic_values()
        self._publish(self._pub_diag, diagnostic_array(self, STATUS_TASK, level, message, values))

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
