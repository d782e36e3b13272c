"""`simulator` node: the seat model driven by an excitation, published as sensor data.

More: docs/modules.md (`seat_sim.simulator_node`).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import (
    SetParametersResult,
)
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from rclpy.qos_overriding_options import QoSOverridingOptions
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from seat_common import topics
from seat_common.ros import (
    declare_settings,
    diagnostic_array,
    run_node,
    stage_parameters,
    watch_parameters,
)
from seat_common.settings import check_setting
from seat_common.topics import STANDARD_GRAVITY

from . import model, simulation
from .params import PARAM_SPECS, SeatParams, params_from_mapping

NODE_NAME = "simulator"
STATUS_TASK = "simulator"  # status "<node>: simulator"
HISTORY_DEPTH = simulation.HISTORY_DEPTH
_NS = 1_000_000_000
SKIP_WARN_S = 10.0  # diagnostics WARN for this long after a backlog skip


@dataclass
class _Plan:
    """A validated configuration, built before it is accepted and applied after."""

    values: dict
    seat: SeatParams
    simulator: object | None = None  # a new simulator (rate or friction family change)
    source: simulation.ExcitationSource | None = None  # a new excitation
    restart: bool = False  # rate change: restart the run from rest


class SimulatorNode(Node):
    def __init__(self, **kwargs) -> None:
        kwargs.setdefault("namespace", topics.DEFAULT_NAMESPACE)
        super().__init__(NODE_NAME, **kwargs)
        self._run_specs = simulation.run_settings()
        self._excitation_settings = set(simulation.excitation_settings())
        specs = {**PARAM_SPECS, **self._run_specs}
        self._double_params, values = declare_settings(self, specs)
        plan = self._plan(values, initial=True)

        self._seat = plan.seat
        self._simulator = plan.simulator
        self._source = plan.source
        self._values_now = plan.values
        self._rate = plan.values["rate"]

        def qos():  # one profile each: rclpy writes a topic's overrides into the one passed
            return QoSProfile(
                depth=HISTORY_DEPTH,
                history=qos_profile_sensor_data.history,
                reliability=qos_profile_sensor_data.reliability,
                durability=qos_profile_sensor_data.durability,
            )

        # qos_overrides.<topic>.publisher.{history,depth,reliability} (read-only parameters)
        overrides = QoSOverridingOptions.with_default_policies()
        self._pub_floor, self._pub_cushion, self._pub_joints, self._pub_freq = (
            self.create_publisher(msg_type, topic, qos(), qos_overriding_options=overrides)
            for msg_type, topic in (
                (Imu, topics.FLOOR_TOPIC),
                (Imu, topics.CUSHION_TOPIC),
                (JointState, topics.JOINTS_TOPIC),
                (Float64, topics.FREQUENCY_TOPIC),
            )
        )
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._pub_clock = None
        self._msgs = self._make_messages()

        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_service(Trigger, "~/start", self._on_start)
        self.create_service(Trigger, "~/stop", self._on_stop)

        # run state
        self._published = 0  # samples published since launch
        self._k = 0  # sample index within the current run (since start-up, reset or restart)
        self._running = bool(plan.values["autostart"])
        self._halted = ""  # reason, when non-finite output stopped the run
        self._nan_guards = 0
        self._backlog_drops = 0
        self._skipped_samples = 0  # samples never simulated over backlog skips
        self._last_skip_ns: int | None = None  # node clock time of the latest skip
        self._frequency = math.nan
        self._rms = simulation.RollingRms(int(round(self._rate)))
        self._travel = 0.0
        # Faster than real time the pacing runs on the steady clock, and with use_sim_time
        # so do the timers: the node is its own /clock and must not wait for it.
        self._steady = RosClock(clock_type=ClockType.STEADY_TIME)
        self._timer_clock = self._steady if self.get_parameter("use_sim_time").value else None
        self._stamp_origin = (0, 0)  # (stamp [ns] of sample index, that index)
        self._next_stamp_ns = 0  # stamp after the last published sample
        self._anchor(rebase_stamps=True)
        self._staged: _Plan | None = None

        self._timer = self._steady_timer(plan.values["tick_period"], self._on_tick)
        self._steady_timer(1.0, self._publish_diagnostics)
        watch_parameters(
            self, self._double_params, self._on_set_parameters, self._on_parameters_set
        )
        self._update_clock_publisher()
        self.get_logger().info(
            f"{self._source.kind} excitation at {self._rate:g} Hz, friction "
            f"{self._seat.friction}, {'real time' if self._realtime else 'faster than real time'}"
            f"{'' if self._running else ' (stopped: call start)'}"
        )

    # ------------------------------------------------------------------ parameters
    def _plan(self, values: dict, initial: bool = False) -> _Plan:
        """Validate a complete set of parameter values; build what has to change."""
        for name in self._run_specs:
            check_setting(name, values[name], self._run_specs)
        simulation.check_tick(values["rate"], values["tick_period"])
        seat = params_from_mapping({k: values[k] for k in PARAM_SPECS})
        plan = _Plan(values=values, seat=seat)
        old = None if initial else self._values_now
        changed = set(values) if old is None else {k for k in values if values[k] != old[k]}
        if changed & {"rate", *self._excitation_settings}:
            plan.source = simulation.build_source(values, values["rate"])
        family_changed = old is not None and (
            (seat.friction in model.LINEAR_MODES) != (old["friction"] in model.LINEAR_MODES)
        )
        if initial or "rate" in changed or family_changed:
            plan.simulator = model.make_simulator(seat, values["rate"])
        plan.restart = not initial and "rate" in changed
        return plan

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        self._staged, result = stage_parameters(self._values_now, parameters, self._plan)
        return result

    def _on_parameters_set(self, parameters: list[Parameter]) -> None:
        plan, self._staged = self._staged, None
        if plan is None:
            return
        old = self._values_now
        self._values_now = plan.values
        self._seat = plan.seat
        if plan.simulator is not None:
            self._simulator = plan.simulator
        else:
            self._simulator.set_params(plan.seat)
        if plan.source is not None:
            self._source = plan.source
        if plan.restart:
            self._rate = plan.values["rate"]
            self._rms = simulation.RollingRms(int(round(self._rate)))
            self._restart_run()
        elif old["realtime"] != plan.values["realtime"] or (
            not self._realtime and old["speed_factor"] != plan.values["speed_factor"]
        ):
            self._anchor(rebase_stamps=False)
        if old["tick_period"] != plan.values["tick_period"]:
            self.destroy_timer(self._timer)
            self._timer = self._steady_timer(plan.values["tick_period"], self._on_tick)
        self._update_clock_publisher()
        self.get_logger().info(
            "parameters set: " + ", ".join(f"{p.name}={p.value}" for p in parameters)
        )

    @property
    def _realtime(self) -> bool:
        return self._values_now["realtime"]

    def _update_clock_publisher(self) -> None:
        if not self._realtime and self._pub_clock is None:
            self._pub_clock = self.create_publisher(Clock, "/clock", 10)

    # ------------------------------------------------------------------ pacing
    def _steady_timer(self, period: float, callback):
        return self.create_timer(period, callback, clock=self._timer_clock)

    def _now_ns(self) -> int:
        """The pacing clock: the node clock in real time (ROS time, /clock with
        use_sim_time), the steady clock when the node runs faster and is the clock.
        """
        clock = self.get_clock() if self._realtime else self._steady
        return clock.now().nanoseconds

    def _sim_now_ns(self) -> int:
        """Sim time: the stamp of the next sample of the run."""
        t0, k0 = self._stamp_origin
        return t0 + int(round((self._k - k0) * _NS / self._rate))

    def _pace(self) -> float:
        """Samples per second of clock time."""
        return self._rate * (1.0 if self._realtime else self._values_now["speed_factor"])

    def _anchor(self, rebase_stamps: bool) -> None:
        """Count samples due from now on; in real time also restart the stamps at now."""
        self._wall_origin = (self._now_ns(), self._k)
        if rebase_stamps or self._realtime:
            # faster than real time the stamps are the sim time of /clock: it goes on where
            # it stopped (a reset after a long stop must not jump it to the wall clock)
            now = self.get_clock().now().nanoseconds
            start = now if self._realtime or not self._next_stamp_ns else self._next_stamp_ns
            self._stamp_origin = (start, self._k)

    def _restart_run(self) -> None:
        self._simulator.reset()
        self._source.reset()
        self._k = 0
        self._rms.clear()
        self._travel = 0.0
        self._frequency = math.nan
        self._anchor(rebase_stamps=True)

    def _samples_due(self, now: int) -> int:
        t0, k0 = self._wall_origin
        return k0 + int((now - t0) * self._pace() // _NS) - self._k

    # ------------------------------------------------------------------ publishing
    def _make_messages(self):
        imus = []
        for _ in range(2):
            m = Imu()
            m.orientation_covariance[0] = -1.0  # no orientation estimate (sensor_msgs/Imu)
            m.angular_velocity_covariance[0] = -1.0  # no gyro: angular velocity not given
            m.orientation.w = 1.0
            imus.append(m)
        js = JointState(name=list(topics.JOINT_NAMES))
        return imus[0], imus[1], js

    def _on_tick(self) -> None:
        if not self._running:
            return
        now = self._now_ns()
        n = self._samples_due(now)
        if n <= 0:
            return
        if n > HISTORY_DEPTH:
            if not self._realtime:  # asked for more than the machine does: run at its pace
                self._wall_origin = (now, self._k + HISTORY_DEPTH)
            elif n > self._rate:  # over 1 s behind the clock: skip ahead instead of bursting
                self._backlog_drops += 1
                self._skipped_samples += n
                self._last_skip_ns = now
                self.get_logger().warning(
                    f"{n / self._rate:.2f} s behind real time: skipping ahead, {n} samples "
                    f"not simulated ({self._skipped_samples} so far)",
                    throttle_duration_sec=5.0,
                )
                self._anchor(rebase_stamps=True)
                return
            n = HISTORY_DEPTH  # catch up over the next ticks
        floor, freq = self._source.generate(n)
        result = self._simulator.step(floor)
        if not simulation.all_finite(result):
            self._halt("the model produced non-finite values")
            return
        stamps = simulation.sample_stamps_ns(
            self._stamp_origin[0], self._k - self._stamp_origin[1], n, self._rate
        )
        self._publish_batch(stamps, result)
        self._next_stamp_ns = int(stamps[-1]) + int(round(_NS / self._rate))
        if math.isfinite(freq[-1]):
            self._frequency = float(freq[-1])
            self._pub_freq.publish(Float64(data=self._frequency))
        else:
            self._frequency = math.nan
        if self._pub_clock is not None and not self._realtime:
            self._pub_clock.publish(Clock(clock=self._stamp_msg(int(stamps[-1]))))
        self._rms.update(result.floor_acceleration, result.cushion_acceleration)
        self._travel = max(self._travel, float(np.max(np.abs(result.suspension_deflection))))
        self._k += n
        self._published += n

    @staticmethod
    def _stamp_msg(ns: int) -> Time:
        sec, nsec = divmod(ns, _NS)
        return Time(sec=sec, nanosec=nsec)

    def _publish_batch(self, stamps: np.ndarray, r: model.SimulationResult) -> None:
        floor_msg, cushion_msg, js = self._msgs
        floor_msg.header.frame_id = self._values_now["floor_frame_id"]
        cushion_msg.header.frame_id = self._values_now["cushion_frame_id"]
        secs, nsecs = np.divmod(stamps, _NS)
        columns = zip(
            secs.tolist(),
            nsecs.tolist(),
            (r.floor_acceleration + STANDARD_GRAVITY).tolist(),
            (r.cushion_acceleration + STANDARD_GRAVITY).tolist(),
            np.column_stack([r.suspension_deflection, r.cushion_deflection]).tolist(),
            np.column_stack([r.suspension_velocity, r.cushion_velocity]).tolist(),
            np.column_stack([r.suspension_force, r.cushion_force]).tolist(),
            strict=True,
        )
        pub_floor, pub_cushion, pub_joints = self._pub_floor, self._pub_cushion, self._pub_joints
        for sec, nsec, fz, cz, pos, vel, eff in columns:
            for msg in (floor_msg, cushion_msg, js):
                msg.header.stamp.sec = sec
                msg.header.stamp.nanosec = nsec
            floor_msg.linear_acceleration.z = fz
            cushion_msg.linear_acceleration.z = cz
            js.position, js.velocity, js.effort = pos, vel, eff
            pub_floor.publish(floor_msg)
            pub_cushion.publish(cushion_msg)
            pub_joints.publish(js)

    def _halt(self, reason: str) -> None:
        self._nan_guards += 1
        self._running = False
        self._halted = reason
        self.get_logger().error(
            f"{reason} at sample {self._k} (K1={self._seat.K1:g}, friction "
            f"{self._seat.friction}): stopped; change the parameters and call reset"
        )
        self._publish_diagnostics()

    # ------------------------------------------------------------------ services
    def _on_reset(self, request, response):
        self._halted = ""
        self._restart_run()
        response.success = True
        response.message = f"{self._source.kind} excitation and seat restarted from rest" + (
            "" if self._running else " (stopped: call start)"
        )
        return response

    def _on_start(self, request, response):
        if self._halted:
            response.success = False
            response.message = f"halted: {self._halted}; call reset first"
        elif self._running:
            response.success, response.message = True, "already running"
        else:
            self._running = True
            self._anchor(rebase_stamps=False)
            response.success, response.message = True, f"running at {self._rate:g} Hz"
        return response

    def _on_stop(self, request, response):
        was_running, self._running = self._running, False
        response.success = True
        response.message = (
            f"stopped at {self._k / self._rate:.3f} s of the run"
            if was_running
            else "already stopped"
        )
        return response

    # ------------------------------------------------------------------ diagnostics
    def _recent_skip(self) -> bool:
        """A backlog skip within the last SKIP_WARN_S of the node clock."""
        last = self._last_skip_ns
        return last is not None and 0 <= self._now_ns() - last <= SKIP_WARN_S * _NS

    def _publish_diagnostics(self) -> None:
        floor_rms, cushion_rms = self._rms.rms()
        t0, k0 = self._wall_origin
        elapsed = (self._now_ns() - t0) / _NS
        behind_s = ((k0 + elapsed * self._pace()) - self._k) / self._rate if self._running else 0.0
        if self._halted:
            level, message = DiagnosticStatus.ERROR, f"halted: {self._halted}"
        elif not self._running:
            level, message = DiagnosticStatus.OK, "stopped"
        elif self._realtime and self.get_clock().now().nanoseconds == 0:
            level, message = (
                DiagnosticStatus.WARN,
                (
                    "waiting for /clock: use_sim_time with realtime true follows another node's "
                    "clock (set realtime false to run self-clocked)"
                ),
            )
        elif self._realtime and behind_s > 2 * self._values_now["tick_period"] + 0.05:
            level, message = DiagnosticStatus.WARN, f"{behind_s:.3f} s behind real time"
        elif self._recent_skip():
            level, message = (
                DiagnosticStatus.WARN,
                (
                    f"skipped ahead of a backlog {self._backlog_drops} time(s): "
                    f"{self._skipped_samples} samples not simulated (machine overloaded)"
                ),
            )
        elif self._source.finished:
            level, message = DiagnosticStatus.OK, "excitation finished: floor at rest"
        else:
            level, message = DiagnosticStatus.OK, "running"
        values = {
            "samples_published": self._published,
            "sim_time_s": f"{self._k / self._rate:.3f}",
            "rate_hz": f"{self._rate:g}",
            "friction": self._seat.friction,
            "excitation": self._source.kind,
            "frequency_hz": f"{self._frequency:.4f}" if math.isfinite(self._frequency) else "n/a",
            "floor_rms_mps2": f"{floor_rms:.5f}",
            "cushion_rms_mps2": f"{cushion_rms:.5f}",
            "max_suspension_travel_m": f"{self._travel:.6f}",
            "drift_s": f"{-behind_s:.4f}",
            "realtime": str(self._realtime).lower(),
            "speed_factor": f"{self._values_now['speed_factor']:g}",
            "nan_guards": self._nan_guards,
            "backlog_skips": self._backlog_drops,
            "samples_skipped": self._skipped_samples,
            "state": "halted" if self._halted else ("running" if self._running else "stopped"),
        }
        # faster than real time the node is the clock: its diagnostics carry the sim time
        stamp = None if self._realtime else self._stamp_msg(self._sim_now_ns())
        self._pub_diag.publish(diagnostic_array(self, STATUS_TASK, level, message, values, stamp))


def main(args=None) -> int:
    return run_node(NODE_NAME, SimulatorNode, args)


if __name__ == "__main__":
    sys.exit(main())
