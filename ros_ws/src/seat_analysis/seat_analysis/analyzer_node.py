"""`analyzer` node: streaming transmissibility and ISO 2631-1 metrics of a seat.

Thin ROS shell over analysis.SeatAnalysis (the pipeline analyze_bag runs): subscription
callbacks only push (header stamp, acceleration) samples, timers fold them in and publish
the results; every metric of the metric registry reaches /diagnostics. Topics, parameters,
timing and the idle flush: docs/interfaces.md and docs/analysis.md (The analyzer node).
Single-threaded executor: callbacks never overlap, so the analysis needs no lock.
"""

from __future__ import annotations

import copy
import gc
import math
import sys
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSPolicyKind, QoSProfile, qos_profile_sensor_data
from rclpy.qos_overriding_options import QoSOverridingOptions
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension, String
from std_srvs.srv import Trigger

from seat_common.jsonable import json_text
from seat_common.ros import (
    declare_settings,
    diagnostic_array,
    run_node,
    stage_parameters,
    watch_parameters,
)
from seat_common.ros.samples import ACCEL_TYPES, NO_PUBLISHER_EVENTS, axis_decoder, xyz_decoder
from seat_common.topics import (
    CONDITION_TOPIC,
    DEFAULT_NAMESPACE,
    EXPOSURE_A8_TOPIC,
    EXPOSURE_TIME_TO_ACTION_TOPIC,
    EXPOSURE_TIME_TO_LIMIT_TOPIC,
    EXPOSURE_VDV_TOPIC,
    PEAK_TOPIC,
    RESONANCE_TOPIC,
    SEAT_VALUE_TOPIC,
    TRANSMISSIBILITY_TOPIC,
)

from .analysis import AnalysisResult, SeatAnalysis, analysis_settings, check_settings
from .condition import assess
from .condition.baseline import Baseline, load_baseline
from .condition.record import not_ready
from .diagnostics import condition_status, exposure_status, fmt, result_values
from .ingest import STREAMS
from .node_settings import NODE_SETTINGS, check_node_settings
from .status import rejections

NODE_NAME = "analyzer"
STATUS_TASK = "analyzer"  # status "<node>: analyzer"
ROWS = ("frequency_hz", "magnitude", "phase_rad", "coherence")

_RESUBSCRIBE_RESET = {"floor_topic", "seat_topic", "message_type", "axis", "exposure_axes"}
MIXED_WARN_S = 10.0  # WARN this long after samples of several publishers were mixed
_LEVELS = {
    "OK": DiagnosticStatus.OK,
    "WARN": DiagnosticStatus.WARN,
    "ERROR": DiagnosticStatus.ERROR,
}
# result metric -> its exposure topic (std_msgs/Float64)
_EXPOSURE_TOPICS = {
    "a8": EXPOSURE_A8_TOPIC,
    "vdv_day": EXPOSURE_VDV_TOPIC,
    "time_to_action_h": EXPOSURE_TIME_TO_ACTION_TOPIC,
    "time_to_limit_h": EXPOSURE_TIME_TO_LIMIT_TOPIC,
}


def transmissibility_message(res: AnalysisResult) -> Float64MultiArray | None:
    """The 4 x K `transmissibility` array of a result (None before the first spectrum)."""
    if res.spectrum is None:
        return None
    arrays = res.spectrum_arrays()
    k = len(arrays["frequency_hz"])
    msg = Float64MultiArray()
    msg.layout.dim = [
        MultiArrayDimension(label="quantity", size=len(ROWS), stride=len(ROWS) * k),
        MultiArrayDimension(label="bin", size=k, stride=k),
    ]
    msg.layout.data_offset = 0
    msg.data = np.concatenate([np.asarray(arrays[row], dtype=float) for row in ROWS]).tolist()
    return msg


class AnalyzerNode(Node):
    def __init__(self, **kwargs) -> None:
        kwargs.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__(NODE_NAME, **kwargs)
        self._analysis_specs = analysis_settings()
        specs = {**self._analysis_specs, **NODE_SETTINGS}
        self._double_params, values = declare_settings(self, specs)
        settings, node_values = self._validate(values)
        self._values_now = {**settings, **node_values}
        self._staged: dict | None = None

        self._baseline: Baseline | None = self._load_baseline(node_values["baseline"])
        self._analysis = self._new_analysis(settings)
        self._condition: dict | None = None  # the last assessment (condition JSON)
        self._condition_job: Future | None = None
        self._condition_wait = ""  # why the record cannot be assessed yet
        self._condition_pool = ThreadPoolExecutor(1, thread_name_prefix="condition")
        self._subs: dict = {}
        self._excitation_sub = None
        self._result: AnalysisResult | None = None
        self._dirty = True  # a new result() is due
        self._error = ""  # a processing failure (bad configuration for the detected rate)
        self._published_segments = 0
        self._updates = 0
        self._last_update_ms = math.nan
        self._last_process_ms = math.nan
        self._idle_flushes = 0
        self._idle_tick: float | None = None  # steady time of the idle timer's last tick
        self._idle_seen: tuple = ()  # received counts at the last change
        self._idle_since = 0.0  # steady time of the last change of the received counts
        self._flushed = True  # nothing to flush before the first input
        self._sequence_steps = dict.fromkeys(STREAMS, 0)  # steps back of sequence numbers
        self._steps_seen = dict.fromkeys(STREAMS, 0)
        self._mixed_at = dict.fromkeys(STREAMS, -math.inf)
        self._restart_input_clock()

        self._pub_tr = self._publisher(Float64MultiArray, TRANSMISSIBILITY_TOPIC, 10)
        self._pub_peak = self._publisher(Float64, PEAK_TOPIC, 10)
        self._pub_resonance = self._publisher(Float64, RESONANCE_TOPIC, 10)
        self._pub_seat = self._publisher(Float64, SEAT_VALUE_TOPIC, 10)
        self._pub_diag = self._publisher(DiagnosticArray, "/diagnostics", 10)
        self._pub_exposure = {
            name: self._publisher(Float64, topic, 10) for name, topic in _EXPOSURE_TOPICS.items()
        }
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._pub_condition = self._publisher(String, CONDITION_TOPIC, latched)
        self.create_service(Trigger, "~/reset", self._on_reset)

        self._subscribe_inputs()
        self._subscribe_excitation()
        self._timer_handles: dict = {}
        self._make_timers(set(NODE_SETTINGS))
        watch_parameters(
            self, self._double_params, self._on_set_parameters, self._on_parameters_set
        )
        v = self._values_now
        self.get_logger().info(
            f"analysing {v['message_type']} {v['axis']} on {self._topic('floor')} (floor) and "
            f"{self._topic('seat')} (seat), resolution {v['resolution_hz']:g} Hz, "
            f"{v['method']} method"
        )

    # ------------------------------------------------------------------ parameters
    def _validate(self, values: dict) -> tuple[dict, dict]:
        """(analysis settings, node settings) of a complete set of values; ValueError."""
        settings = check_settings({k: values[k] for k in self._analysis_specs})
        node_values = {k: values[k] for k in NODE_SETTINGS}
        check_node_settings(node_values)
        if settings["exposure_axes"] == "xyz" and node_values["axis"] != "z":
            raise ValueError("exposure_axes xyz takes the analysed axis as z: set axis z with it")
        self._load_baseline(node_values["baseline"])
        for name in ("floor_topic", "seat_topic", "excitation_topic"):
            if node_values[name]:
                try:
                    self.resolve_topic_name(node_values[name])
                except Exception as exc:  # rclpy raises several types for bad names
                    raise ValueError(
                        f"{name} {node_values[name]!r} is not a valid topic "
                        f"name: {' '.join(str(exc).split())}"
                    ) from None
        return settings, node_values

    @staticmethod
    def _load_baseline(path: str) -> Baseline | None:
        """The baseline of the `baseline` parameter (None when empty); ValueError."""
        return load_baseline(path) if path else None

    def _new_analysis(self, settings: dict) -> SeatAnalysis:
        window = self._values_now["condition_window_s"] if self._baseline is not None else 0.0
        return SeatAnalysis(settings, record_s=window)

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        self._staged, result = stage_parameters(self._values_now, parameters, self._validate_change)
        return result

    def _validate_change(self, values: dict) -> dict:
        """The new values (settings and node settings) if valid for the running input."""
        settings, node_values = self._validate(values)
        fs = self._analysis.sample_rate_hz
        keeps_rate = not any(
            values[k] != self._values_now[k] for k in (*_RESUBSCRIBE_RESET, "rate_hz")
        )
        if fs is not None and keeps_rate and settings["band_high_hz"] >= fs / 2:
            raise ValueError(
                f"band_high_hz ({settings['band_high_hz']:g} Hz) must be below "
                f"the Nyquist frequency of the {fs:g} Hz input"
            )
        return {**settings, **node_values}

    def _on_parameters_set(self, parameters: list[Parameter]) -> None:
        new, self._staged = self._staged, None
        if new is None:
            return
        old = self._values_now
        changed = {k for k in new if new[k] != old[k]}
        if not changed:
            return
        self._values_now = new
        analysis_changed = {k: new[k] for k in changed if k in self._analysis_specs}
        note = ""
        if changed & {"baseline", "condition_window_s"}:
            self._baseline = self._load_baseline(new["baseline"])
            self._analysis.keep_record(new["condition_window_s"] if self._baseline else 0.0)
            self._condition = None
        if changed & _RESUBSCRIBE_RESET:
            self._analysis = self._new_analysis({k: new[k] for k in self._analysis_specs})
            self._subscribe_inputs()
            self._after_reset()
            note = " (re-subscribed, analysis restarted)"
        else:
            if analysis_changed:
                self._analysis.configure(analysis_changed)
                self._error = ""
                self._dirty = True
            if "qos_depth" in changed:
                self._subscribe_inputs()
        if "excitation_topic" in changed:
            self._subscribe_excitation()
        self._make_timers(changed)
        self.get_logger().info(
            "parameters set: "
            + ", ".join(f"{p.name}={p.value}" for p in parameters if p.name in changed)
            + note
        )

    # ------------------------------------------------------------------ subscriptions
    def _topic(self, stream: str) -> str:
        name = self._values_now["floor_topic" if stream == "floor" else "seat_topic"]
        return self.resolve_topic_name(name)

    def _publisher(self, msg_type, topic: str, qos):
        """A result publisher without the default event handlers (NO_PUBLISHER_EVENTS)."""
        return self.create_publisher(msg_type, topic, qos, event_callbacks=NO_PUBLISHER_EVENTS)

    def _input_qos(self) -> QoSProfile:
        return QoSProfile(
            depth=self._values_now["qos_depth"],
            history=qos_profile_sensor_data.history,
            reliability=qos_profile_sensor_data.reliability,
            durability=qos_profile_sensor_data.durability,
        )

    def _subscribe_inputs(self) -> None:
        """Raw subscriptions (samples decoded from the CDR, samples.py), best effort unless
        qos_overrides.<topic>.subscription.reliability says reliable (read-only, from the
        command line): depth stays `qos_depth`.
        """
        for sub in self._subs.values():
            self.destroy_subscription(sub)
        v = self._values_now
        msg_type = ACCEL_TYPES[v["message_type"]][0]
        overrides = QoSOverridingOptions(policy_kinds=(QoSPolicyKind.RELIABILITY,))

        def subscribe(topic: str, callback: Callable):
            return self.create_subscription(
                msg_type,
                topic,
                callback,
                self._input_qos(),
                qos_overriding_options=overrides,
                raw=True,
            )

        horizontal = self._analysis.wants_horizontal  # exposure_axes xyz: the seat's x, y too
        decode = axis_decoder(v["message_type"], v["axis"])
        self._subs = {
            stream: subscribe(self._topic(stream), self._input_callback(stream, decode))
            for stream in STREAMS
            if not (stream == "seat" and horizontal)
        }
        if horizontal:
            self._subs["seat"] = subscribe(
                self._topic("seat"), self._seat_xyz_callback(xyz_decoder(v["message_type"]))
            )

    def _input_callback(self, stream: str, decode: Callable) -> Callable:
        """push the sample; count the steps back of the writer's sequence number (each
        publisher numbers its own messages: steps back mean several publishers' mixed).
        """
        push = self._analysis.push_sample  # the analysis is replaced only with the callbacks
        last = [-1]
        steps = self._sequence_steps

        def on_sample(raw: bytes, info) -> None:
            push(stream, *decode(raw))
            seq = info.get("publication_sequence_number")
            if seq is not None:
                if seq <= last[0]:
                    steps[stream] += 1
                last[0] = seq

        return on_sample

    def _mixed_publishers(self) -> list[str]:
        """A warning per stream whose samples came from several publishers lately: the
        sequence numbers stepped back more than once within a diagnostics period.
        """
        now = time.monotonic()
        out = []
        for s in STREAMS:
            n = self._sequence_steps[s]
            if n - self._steps_seen[s] >= 2:
                self._mixed_at[s] = now
            self._steps_seen[s] = n
            if now - self._mixed_at[s] <= MIXED_WARN_S:
                topic = self._topic(s)
                count = len(self.get_publishers_info_by_topic(topic))
                out.append(
                    f"samples of several publishers mixed on {topic} ({count} publishing, "
                    f"sequence numbers stepped back {n} times)"
                )
        return out

    def _seat_xyz_callback(self, decode: Callable) -> Callable:
        push = self._analysis.push_sample

        def on_sample(raw: bytes) -> None:
            t, (x, y, z) = decode(raw)
            push("seat", t, z)
            push("seat_x", t, x)
            push("seat_y", t, y)

        return on_sample

    def _subscribe_excitation(self) -> None:
        if self._excitation_sub is not None:
            self.destroy_subscription(self._excitation_sub)
            self._excitation_sub = None
        topic = self._values_now["excitation_topic"]
        if topic:
            self._excitation_sub = self.create_subscription(
                Float64, topic, self._on_excitation, qos_profile_sensor_data
            )

    def _on_excitation(self, msg: Float64) -> None:
        self._analysis.note_excitation_frequency(msg.data)

    # ------------------------------------------------------------------ timers
    def _make_timers(self, changed: set) -> None:
        v = self._values_now
        for key, name, period, callback in (
            ("process", "process_rate_hz", 1.0 / v["process_rate_hz"], self._on_process),
            ("update", "update_rate_hz", 1.0 / v["update_rate_hz"], self._on_update),
            (
                "diagnostics",
                "diagnostics_period_s",
                v["diagnostics_period_s"],
                self._on_diagnostics,
            ),
        ):
            if name in changed or key not in self._timer_handles:
                if key in self._timer_handles:
                    self.destroy_timer(self._timer_handles[key])
                self._timer_handles[key] = self.create_timer(period, callback)
        if "condition_period_s" in changed or "condition" not in self._timer_handles:
            if self._timer_handles.get("condition") is not None:
                self.destroy_timer(self._timer_handles["condition"])
            self._timer_handles["condition"] = self.create_timer(
                v["condition_period_s"],
                self._on_condition,
                clock=Clock(clock_type=ClockType.STEADY_TIME),
            )
        if "idle_flush_s" in changed or "idle" not in self._timer_handles:
            if self._timer_handles.get("idle") is not None:
                self.destroy_timer(self._timer_handles["idle"])
            self._timer_handles["idle"] = (
                None
                if v["idle_flush_s"] <= 0.0
                else self.create_timer(
                    self._idle_period_s(),
                    self._on_idle,
                    clock=Clock(clock_type=ClockType.STEADY_TIME),
                )
            )
            self._idle_tick = None

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _restart_input_clock(self) -> None:
        """Stale detection counts from the next clock reading (start-up, reset,
        re-subscription): with use_sim_time the clock reads 0 until /clock arrives.
        """
        self._last_input: dict[str, float | None] = dict.fromkeys(STREAMS)
        self._seen = dict.fromkeys(STREAMS, 0)
        self._last_accepted: dict[str, float | None] = dict.fromkeys(STREAMS)
        self._accepted_seen = dict.fromkeys(STREAMS, 0)

    def _note_input(self) -> None:
        """The node-clock time of the newest change of each stream's received count."""
        now = self._now_s()
        if now <= 0.0:  # simulated time not started yet
            return
        counters = self._analysis.counters
        received = counters["received"]
        for s in STREAMS:
            last = self._last_input[s]
            if received[s] != self._seen[s] or last is None or now < last:  # or time reset
                self._seen[s] = received[s]
                self._last_input[s] = now
            accepted = received[s] - rejections(counters, s)[0]
            last = self._last_accepted[s]
            if accepted != self._accepted_seen[s] or last is None or now < last:
                self._accepted_seen[s] = accepted
                self._last_accepted[s] = now

    def _after_reset(self) -> None:
        self._result = None
        self._idle_flushes = 0
        self._dirty = True
        self._error = ""
        self._published_segments = 0
        self._restart_input_clock()

    def _process(self) -> None:
        t0 = time.perf_counter()
        self._fold_in(final=False)
        self._last_process_ms = (time.perf_counter() - t0) * 1e3
        self._note_input()

    def _fold_in(self, analysis: SeatAnalysis | None = None, final: bool = False) -> int:
        """SeatAnalysis.process; a failure is logged once and kept for the diagnostics."""
        try:
            n = (self._analysis if analysis is None else analysis).process(final=final)
        except Exception as exc:  # a configuration the input's rate cannot support
            message = " ".join(str(exc).split()) or type(exc).__name__
            if message != self._error:
                self.get_logger().error(f"analysis stopped: {message}")
            self._error = message
            return 0
        if n:
            self._dirty = True
            self._error = ""
        return n

    def _use_flushed_result(self) -> bool:
        """The current result of the record as it stands, held-back samples included: a
        flushed copy's (the analysis itself keeps waiting for the next samples).
        """
        ghost = copy.deepcopy(self._analysis)
        if not self._fold_in(ghost, final=True):
            return False
        self._result = self._result_of(ghost)
        self._dirty = False
        self._idle_flushes += 1
        return True

    def _idle_period_s(self) -> float:
        return min(0.25, max(0.01, self._values_now["idle_flush_s"] / 4))

    def _on_idle(self) -> None:
        """Steady-clock tick: publish the flushed result once the input has been silent for
        idle_flush_s (not on a tick that is late: after a stall input may still be queued).
        """
        now = time.monotonic()
        previous, self._idle_tick = self._idle_tick, now
        received = tuple(self._analysis.counters["received"].values())
        if received != self._idle_seen:
            self._idle_seen, self._idle_since, self._flushed = received, now, False
            return
        limit = self._values_now["idle_flush_s"]
        late = max(limit / 2, 2 * self._idle_period_s())
        if self._flushed or previous is None or now - previous > late:
            return
        if now - self._idle_since >= limit:
            self._flushed = True
            self._process()
            if self._use_flushed_result():
                self._publish_results()
                self._on_diagnostics()  # its timer may be stopped with a replay's /clock

    def _on_process(self) -> None:
        self._process()
        if self._analysis.segments_done != self._published_segments:
            self._publish_results()

    def _on_update(self) -> None:
        self._process()
        self._publish_results()

    # ------------------------------------------------------------------ results
    def _current_result(self) -> AnalysisResult:
        if self._dirty or self._result is None:
            self._result = self._result_of(self._analysis)
            self._dirty = False
        return self._result

    def _result_of(self, analysis: SeatAnalysis) -> AnalysisResult:
        """analysis.result(), timed; an empty result (and the error kept) if it fails."""
        t0 = time.perf_counter()
        try:
            result = analysis.result()
        except Exception as exc:  # a core bug: report it, keep running
            self._error = f"result failed: {' '.join(str(exc).split())}"
            self.get_logger().error(self._error, throttle_duration_sec=10.0)
            result = AnalysisResult()
        self._last_update_ms = (time.perf_counter() - t0) * 1e3
        return result

    def _publish_results(self) -> None:
        self._published_segments = self._analysis.segments_done
        res = self._current_result()
        msg = transmissibility_message(res)
        if msg is not None:
            self._pub_tr.publish(msg)
            self._updates += 1
        for pub, value in (
            (self._pub_peak, res.peak_transmissibility),
            (self._pub_resonance, res.resonance_frequency_hz),
            (self._pub_seat, res.seat_value),
        ):
            if math.isfinite(value):
                pub.publish(Float64(data=float(value)))
        for name, pub in self._pub_exposure.items():
            value = getattr(res, name)
            if isinstance(value, float) and math.isfinite(value):
                pub.publish(Float64(data=value))

    # ------------------------------------------------------------------ services
    def _on_reset(self, request, response):
        self._analysis.reset()
        self._after_reset()
        self._condition = None
        response.success = True
        response.message = "averages, data and counters cleared"
        self.get_logger().info("reset: averages, data and counters cleared")
        return response

    # ------------------------------------------------------------------ diagnostics
    def _level(self, res: AnalysisResult, ages: dict) -> tuple[int, str]:
        timeout = self._values_now["stale_timeout_s"]
        counters = self._analysis.counters
        received = counters["received"]
        now = self._now_s()
        for s in STREAMS:  # samples arrive, but none is usable
            t = self._last_accepted[s]
            rejected_for = 0.0 if t is None else now - t
            if ages[s] < timeout and rejected_for >= timeout:
                _, why = rejections(counters, s)
                return DiagnosticStatus.ERROR, (
                    f"every sample on {self._topic(s)} ({s} stream) rejected for "
                    f"{rejected_for:.1f} s ({why})"
                )
        stale = [s for s in STREAMS if ages[s] >= timeout]
        if stale:
            silent = [s for s in stale if received[s] == 0]
            if silent and len(stale) < len(STREAMS):
                return DiagnosticStatus.ERROR, (
                    f"no samples on {self._topic(silent[0])} "
                    f"({silent[0]} stream) for {ages[silent[0]]:.1f}"
                    " s while the other stream flows"
                )
            names = " and ".join(self._topic(s) for s in stale)
            what = "no input" if all(received[s] == 0 for s in stale) else "input stopped"
            return DiagnosticStatus.STALE, (
                f"{what}: nothing new on {names} for {min(ages[s] for s in stale):.1f} s"
            )
        if self._error:
            return DiagnosticStatus.ERROR, self._error
        waiting = [self._topic(s) for s in STREAMS if received[s] == 0]
        if waiting:
            return DiagnosticStatus.OK, "waiting for the first samples on " + " and ".join(waiting)
        level, message, _ = self._analysis.assess(res, self._mixed_publishers())
        return _LEVELS[level], message

    def diagnostic_values(self, res: AnalysisResult, ages: dict) -> dict:
        """Every metric, report entry and aligner counter (the /diagnostics KeyValues)."""
        v = self._values_now
        values = result_values(res, self._analysis.counters)  # counters now, not cached
        values.update(
            {
                "floor_topic": self._topic("floor"),
                "seat_topic": self._topic("seat"),
                "message_type": v["message_type"],
                "axis": v["axis"],
                "excitation_topic": (
                    self.resolve_topic_name(v["excitation_topic"])
                    if v["excitation_topic"]
                    else "off"
                ),
                "resolution_hz": v["resolution_hz"],
                "input_age_floor_s": ages["floor"],
                "input_age_seat_s": ages["seat"],
                "updates_published": self._updates,
                "idle_flushes": self._idle_flushes,
                "result_time_ms": self._last_update_ms,
                "process_time_ms": self._last_process_ms,
                "error": self._error or "none",
                "sequence_steps_back_floor": self._sequence_steps["floor"],
                "sequence_steps_back_seat": self._sequence_steps["seat"],
            }
        )
        return {k: fmt(x) for k, x in values.items()}

    def _on_diagnostics(self) -> None:
        if not self._values_now["publish_diagnostics"]:
            return
        self._process()
        self._collect_condition()
        res = self._current_result()
        now = self._now_s()
        ages = {s: 0.0 if t is None else max(0.0, now - t) for s, t in self._last_input.items()}
        level, message = self._level(res, ages)
        msg = diagnostic_array(self, STATUS_TASK, level, message, self.diagnostic_values(res, ages))
        main = msg.status[0]
        self._add_status(msg, f"{main.name} exposure", *exposure_status(res))
        if self._baseline is not None:
            status = condition_status(
                self._condition, self._condition_wait, self._values_now["condition_period_s"]
            )
            self._add_status(msg, f"{main.name} condition", *status)
        self._pub_diag.publish(msg)

    @staticmethod
    def _add_status(msg: DiagnosticArray, name: str, level: str, message: str, values) -> None:
        """Another DiagnosticStatus beside the node's main one (same hardware_id)."""
        status = DiagnosticStatus(
            name=name, hardware_id=msg.status[0].hardware_id, level=_LEVELS[level], message=message
        )
        status.values = [KeyValue(key=str(k), value=fmt(v)) for k, v in values.items()]
        msg.status.append(status)

    # ------------------------------------------------------------------ condition
    def _on_condition(self) -> None:
        """Steady-clock tick: assess the kept record against the baseline in the worker
        thread (identification runs model simulations; the executor keeps spinning).
        """
        self._collect_condition()
        if self._baseline is None or self._condition_job is not None:
            return
        record = self._analysis.record()
        settings = dict(self._analysis.settings)
        self._condition_wait = "no aligned data" if record is None else not_ready(record, settings)
        if self._condition_wait:
            return
        self._condition_job = self._condition_pool.submit(
            assess.safe_condition, self._current_result(), record, self._baseline, settings
        )

    def _collect_condition(self) -> None:
        job = self._condition_job
        if job is None or not job.done():
            return
        self._condition_job = None
        self._condition = job.result()
        self._pub_condition.publish(String(data=json_text(self._condition)))
        if self._condition["status"] != "OK":
            self.get_logger().warn("condition: " + "; ".join(self._condition["findings"]))

    def destroy_node(self) -> None:
        self._condition_pool.shutdown(wait=False, cancel_futures=True)
        super().destroy_node()


def _make_node() -> AnalyzerNode:
    node = AnalyzerNode()
    # Everything alive now (rclpy, numpy, scipy: ~1e5 objects) lives until exit: keep it out
    # of the cyclic collector, whose full pass over it stalls the executor for ~0.1 s.
    gc.freeze()
    return node


def main(args=None) -> int:
    return run_node(NODE_NAME, _make_node, args)


if __name__ == "__main__":
    sys.exit(main())
