"""The `simulator` node on a real ROS graph: the installed executable as a subprocess and a
probe node in this process (DDS isolated per run by conftest.py). No mocks.
"""

import math
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from node_processes import GraphProbe, start_node, stop_node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from seat_common.topics import STANDARD_GRAVITY
from seat_sim import rig
from seat_sim.params import SeatParams

pytestmark = pytest.mark.ros

SIMULATOR = str(Path(__file__).resolve().parents[1] / ".venv" / "bin" / "simulator")
RATE = 500.0
PERIOD_NS = 2_000_000
BACKLOG_S = 1.0  # a simulator further behind the clock skips ahead (simulator_node)
FREQ = 2.0
DIAG_KEYS = {
    "samples_published",
    "sim_time_s",
    "friction",
    "excitation",
    "frequency_hz",
    "floor_rms_mps2",
    "cushion_rms_mps2",
    "max_suspension_travel_m",
    "drift_s",
    "nan_guards",
}


def start_simulator(*ros_args):
    return start_node(SIMULATOR, *ros_args)


def stop_process(proc):
    """SIGINT, then kill if needed; returns the node's output."""
    return stop_node(proc)[1]


class Probe(GraphProbe):
    """Subscribes to one simulator's topics (all, or `only` these) and calls its services.
    Arrival times are DDS reception times (system clock ns): a busy probe does not skew them.
    """

    def __init__(self, ns="/seat", only=None):
        super().__init__(
            "probe",
            ns,
            {"floor": {}, "cushion": {}, "joints": [], "freq": [], "diag": [], "clock": []},
        )
        qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.BEST_EFFORT)
        subscriptions = {
            "floor": (Imu, f"{ns}/floor/imu", lambda m, i: self._imu("floor", m, i), qos),
            "cushion": (Imu, f"{ns}/cushion/imu", lambda m, i: self._imu("cushion", m, i), qos),
            "joints": (JointState, f"{ns}/joint_states", lambda m: self._add("joints", m), qos),
            "freq": (
                Float64,
                f"{ns}/excitation/frequency",
                lambda m: self._add("freq", m.data),
                qos,
            ),
            "diag": (DiagnosticArray, "/diagnostics", lambda m: self._add("diag", m), 10),
            "clock": (
                Clock,
                "/clock",
                lambda m, i: self._add("clock", (i["received_timestamp"] / 1e9, m.clock)),
                10,
            ),
        }
        for key, args in subscriptions.items():
            if only is None or key in only:
                self.node.create_subscription(*args)
        self.start()

    def _imu(self, key, msg, info):
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        with self.lock:
            self.data[key][stamp] = (
                msg.linear_acceleration.z,
                msg.header.frame_id,
                msg.orientation_covariance[0],
                info["received_timestamp"],
            )

    def trigger(self, name):
        return self.call(Trigger, f"{self.ns}/simulator/{name}", Trigger.Request())

    def set_double(self, name, value, node="simulator"):
        return super().set_double(name, value, node)


@pytest.fixture(scope="module")
def sim():
    proc = start_simulator(
        "-p", "excitation:=sine", "-p", f"frequency:={FREQ}", "-p", f"rate:={RATE}"
    )
    probe = Probe()
    try:
        if not probe.wait_for(lambda d: len(d["floor"]) > 10, timeout=30.0):
            pytest.fail(f"simulator published nothing: {stop_process(proc)}")
        first = min(probe.snapshot()["floor"])
        probe.wait_until(  # the start transient of the sine dwell decays (slowest tau 0.2 s)
            lambda d: max(d["floor"]) >= first + 1_000_000_000, 30.0, "1 s of samples"
        )
        yield proc, probe
    finally:
        probe.close()
        output = stop_process(proc)
    assert proc.returncode == 0, output


def statuses(data):
    """The simulator's diagnostics statuses, as (level, message, values)."""
    return [
        (s.level, s.message, {kv.key: kv.value for kv in s.values})
        for m in data["diag"]
        for s in m.status
        if s.name == f"{s.hardware_id}: simulator"
    ]


def assert_finite(data):
    for key in ("floor", "cushion"):
        assert all(math.isfinite(v[0]) for v in data[key].values())
    for js in data["joints"]:
        assert np.all(np.isfinite(js.position)) and np.all(np.isfinite(js.effort))
        assert np.all(np.isfinite(js.velocity))
    assert all(math.isfinite(f) for f in data["freq"])


def rms_ratio(data, n=1000):
    """cushion / floor r.m.s. (gravity removed) over the last n common samples."""
    common = sorted(set(data["floor"]) & set(data["cushion"]))[-n:]
    assert len(common) >= 0.95 * n
    floor = np.array([data["floor"][s][0] for s in common]) - STANDARD_GRAVITY
    cushion = np.array([data["cushion"][s][0] for s in common]) - STANDARD_GRAVITY
    return float(np.sqrt(np.mean(cushion**2) / np.mean(floor**2)))


def test_samples_are_stamped_one_period_apart_and_paced_by_the_clock(sim):
    proc, probe = sim
    skips_before = int(
        probe.wait_until(statuses, 15.0, "a simulator status")[-1][2]["backlog_skips"]
    )
    probe.clear()
    probe.wait_until(  # 6 s of samples
        lambda d: min(len(d["floor"]), len(d["cushion"])) >= 6 * RATE, 40.0, "3000 samples"
    )
    data = probe.snapshot()
    for key, frame in (("floor", "floor_imu_link"), ("cushion", "cushion_imu_link")):
        stamps = np.array(sorted(data[key]))
        steps = np.diff(stamps)
        assert np.all(steps % PERIOD_NS == 0)  # exactly k / rate apart
        assert np.mean(steps == PERIOD_NS) > 0.99  # (best effort: a rare loss is a gap)
        # the stamps advance with the clock (also over a skip-ahead of an overloaded node):
        # the latency's lower envelope stays put; delays (a starved probe's burst) only
        # raise it, so the minimum over each third of the window is what is compared. A
        # node may run up to BACKLOG_S behind before it skips ahead: that much drift is
        # allowed; a pace off by 20 % drifts 1.2 s over the 6 s window and fails.
        received = np.array([data[key][t][3] for t in stamps])
        latency = (received - stamps) / 1e9
        thirds = np.array_split(latency, 3)
        span_s = (stamps[-1] - stamps[0]) / 1e9
        assert latency.min() > -0.05  # never stamped ahead of the clock
        drift_s = abs(thirds[-1].min() - thirds[0].min())
        assert drift_s < 0.03 * span_s + 0.05 + BACKLOG_S, (drift_s, span_s)
        # every sample due is published, unless the node reports skipping ahead
        missing = int(np.sum(steps // PERIOD_NS - 1))
        if missing > 0.01 * len(stamps):
            probe.wait_until(
                lambda d: any(int(v["backlog_skips"]) > skips_before for _, _, v in statuses(d)),
                5.0,
                f"a backlog skip reported for the {missing} samples missing",
            )
        # never stamped in the future; mostly received within a few ticks of the stamp
        lateness = received - stamps
        assert np.all(lateness >= 0) and np.median(lateness) / 1e9 < 0.2
        values = list(data[key].values())
        assert {v[1] for v in values} == {frame}
        assert {v[2] for v in values} == {-1.0}
    assert data["joints"] and list(data["joints"][0].name) == ["suspension", "cushion"]
    assert data["freq"] and set(data["freq"]) == {FREQ}
    assert_finite(data)
    assert proc.poll() is None


def test_k1_out_of_range_is_refused_and_publishing_goes_on(sim):
    proc, probe = sim
    result = probe.set_double("K1", -3.0)
    assert not result.successful
    assert "K1" in result.reason
    result = probe.set_double("suspension_height", 0.5)  # >= l1 + l2: SeatParams refuses it
    assert not result.successful and "l1+l2" in result.reason
    probe.clear()
    assert probe.wait_for(lambda d: len(d["floor"]) > 100, timeout=15.0)
    assert proc.poll() is None


def test_k1_change_changes_the_cushion_response(sim):
    _proc, probe = sim
    seat = SeatParams()
    stiff = seat.replace(K1=120000.0)
    # the settled 5 mm dwell of the friction model (what the node runs), r.m.s. ratio
    before_exact, after_exact = (
        float(rig.sine_dwell_transmissibility(p, [FREQ], 0.005)[0]) for p in (seat, stiff)
    )
    assert abs(after_exact - before_exact) > 0.1 * before_exact

    def enough(since_ns):
        return lambda d: len({s for s in d["floor"] if s >= since_ns} & set(d["cushion"])) >= 1000

    probe.clear()
    probe.wait_until(enough(0), 30.0, "1000 samples")
    before = rms_ratio(probe.snapshot())
    assert before == pytest.approx(before_exact, rel=0.03)
    try:
        result = probe.set_double("K1", stiff.K1)
        assert result.successful, result.reason
        changed_ns = time.time_ns()
        probe.clear()
        # 1000 samples from 1 s after the change: its transient has decayed (tau <= 0.2 s)
        probe.wait_until(enough(changed_ns + 1_000_000_000), 30.0, "1000 samples after 1 s")
        after = rms_ratio(probe.snapshot())
        assert after == pytest.approx(after_exact, rel=0.03)
    finally:
        assert probe.set_double("K1", seat.K1).successful
    assert_finite(probe.snapshot())


def test_stop_start_and_reset_services(sim):
    _proc, probe = sim
    stop = probe.trigger("stop")
    assert stop.success
    stopped_ns = time.time_ns()  # samples published before the stop may still arrive
    probe.clear()
    time.sleep(0.5)  # the subject: nothing is published while stopped
    assert all(s <= stopped_ns for s in probe.snapshot()["floor"])
    assert probe.trigger("stop").success  # idempotent
    start = probe.trigger("start")
    assert start.success
    assert probe.wait_for(lambda d: len(d["floor"]) > 50, timeout=15.0)

    reset_sent = time.time_ns()
    reset = probe.trigger("reset")
    assert reset.success

    def restarted(data):  # > 100 samples from a restart from rest (both sensors exactly +g)
        rest = [
            s
            for s in data["floor"]
            if s >= reset_sent
            and data["floor"][s][0] == STANDARD_GRAVITY
            and data["cushion"].get(s, (None,))[0] == STANDARD_GRAVITY
        ]
        later = sorted(s for s in data["floor"] if rest and s >= max(rest))
        return later if len(later) > 100 else None

    later = probe.wait_until(restarted, 30.0, "100 samples after a restart from rest")
    assert np.all(np.diff(later) % PERIOD_NS == 0)
    assert_finite(probe.snapshot())


def test_diagnostics(sim):
    _proc, probe = sim

    def full_window(data):  # a status of a run >= 1 s long: its r.m.s. covers a whole second
        return next((s for s in statuses(data) if float(s[2]["sim_time_s"]) >= 1.0), None)

    probe.clear()
    level, message, values = probe.wait_until(full_window, 30.0, "a status after 1 s of run")
    assert set(values) >= DIAG_KEYS
    assert values["excitation"] == "sine" and values["friction"] == SeatParams().friction
    assert values["nan_guards"] == "0"
    assert float(values["frequency_hz"]) == FREQ
    # the last second (500 samples) is two whole periods of the 2 Hz floor sine: exactly
    # amplitude / sqrt(2), to the 5 decimals of the status
    assert float(values["floor_rms_mps2"]) == pytest.approx(
        (2 * math.pi * FREQ) ** 2 * 0.005 / math.sqrt(2), abs=1e-5
    )
    # OK while in step with the clock; WARN, saying so, when behind by over 2 ticks + 50 ms
    # or within 10 s of a skip ahead (an overloaded machine), with the samples not simulated
    behind_s = -float(values["drift_s"])
    if level == DiagnosticStatus.WARN and "skipped ahead" in message:
        assert int(values["backlog_skips"]) > 0 and int(values["samples_skipped"]) > 0
        assert f"{values['samples_skipped']} samples not simulated" in message
    elif level == DiagnosticStatus.WARN:
        assert "behind real time" in message and behind_s > 0.09, (message, values)
    else:
        assert level == DiagnosticStatus.OK and behind_s <= 0.09, (message, values)
    assert int(values["samples_published"]) > 0


def test_faster_than_real_time_publishes_clock(sim):
    """A second simulator, remapped to /fast, running 5x: sim time on /clock."""
    _, _probe = sim
    fast = start_simulator(
        "-r",
        "__ns:=/fast",
        "-p",
        "realtime:=false",
        "-p",
        "speed_factor:=5.0",
        "-p",
        "excitation:=sine",
        "-p",
        f"rate:={RATE}",
    )
    fast_probe = Probe("/fast", only=("floor", "clock"))
    try:
        assert fast_probe.wait_for(lambda d: len(d["floor"]) > 10, timeout=30.0)
        fast_probe.clear()

        def ten_sim_seconds(d):  # about 2 s of the clock
            sim = [c.sec * 1_000_000_000 + c.nanosec for _, c in d["clock"]]
            enough = sim and sim[-1] - sim[0] >= 10_000_000_000 and len(d["floor"]) > 1000
            return d if enough else None

        data = fast_probe.wait_until(ten_sim_seconds, 30.0, "10 s of simulated time on /clock")
        stamps = np.array(sorted(data["floor"]))
        assert len(stamps) > 1000 and np.all(np.diff(stamps) % PERIOD_NS == 0)
        # /clock: simulated time advances 5 s per second of the clock (receipt times). A
        # receipt is late by the probe's delay, never early: the lower envelope of
        # (receipt - sim time / 5) over the first and the last half must stay put
        # (a fit through bursts of a starved probe read 5.5 on a loaded machine)
        wall = np.array([w for w, _ in data["clock"]])  # [s]
        sim_ns = np.array([c.sec * 1_000_000_000 + c.nanosec for _, c in data["clock"]])
        assert len(wall) >= 8 and np.all(np.diff(sim_ns) > 0)  # a loaded probe misses some
        lag = wall - sim_ns / 1e9 / 5.0
        first, last = np.array_split(lag, 2)
        span_s = wall[-1] - wall[0]
        # 10 % off the speed drifts 0.2 s over the 2 s window; the node may lag BACKLOG_S
        assert abs(last.min() - first.min()) < 0.1 * span_s + BACKLOG_S / 5.0, span_s
        assert sim_ns[-1] - stamps[-1] > -500_000_000  # the samples are stamped in sim time
    finally:
        fast_probe.close()
        output = stop_process(fast)
    assert fast.returncode == 0, output


def test_self_clocked_sim_time_goes_on_where_it_stopped():
    """realtime false (the node is the clock): a stop longer than the sim time's lead over
    the wall clock, then reset and start, continues the stamps one period after the last
    one. It used to jump to the wall clock (a hole in the data a stage of the demo measured
    as part of its run).
    """
    fast = start_simulator(
        "-r",
        "__ns:=/cont",
        "-p",
        "realtime:=false",
        "-p",
        "speed_factor:=1.0",
        "-p",
        "excitation:=sine",
        "-p",
        f"rate:={RATE}",
    )
    probe = Probe("/cont", only=("floor",))
    try:
        assert probe.wait_for(lambda d: len(d["floor"]) > 50, timeout=30.0)
        assert probe.trigger("stop").success
        # the last sample stamped before the stop arrives; then 1.5 s of wall time pass
        stopped = probe.wait_until(
            lambda d: (
                max(d["floor"])
                if time.time_ns() - max(v[3] for v in d["floor"].values()) > 1.5e9
                else None
            ),
            30.0,
            "1.5 s without samples after the stop",
        )
        assert probe.trigger("reset").success and probe.trigger("start").success
        later = probe.wait_until(
            lambda d: sorted(t for t in d["floor"] if t > stopped) or None,
            30.0,
            "samples after the restart",
        )
        assert later[0] == stopped + PERIOD_NS  # no jump over the stop
    finally:
        probe.close()
        output = stop_process(fast)
    assert fast.returncode == 0, output


@pytest.mark.parametrize(
    "arg,words", [("K1:=-3.0", "K1"), ("excitation:=bogus", "excitation"), ("rate:=0", "rate")]
)
def test_bad_startup_parameter_exits_with_one_line(arg, words):
    proc = subprocess.run(
        [SIMULATOR, "--ros-args", "-p", arg], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 1
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("simulator: error: ") and words in lines[0]
