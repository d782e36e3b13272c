"""The `analyzer` node on a real ROS graph (DDS isolated per run by conftest.py). No mocks.

The installed executables run as subprocesses: the seat_sim `simulator` (random excitation,
faster than real time, publishing /clock) feeds an `analyzer` with use_sim_time, so a minute
of simulated data takes a few seconds; a second analyzer reads geometry_msgs/AccelStamped on
custom topics (x axis) from a publisher in this process, in real time. A probe node in this
process subscribes to the outputs and calls the services.

Rate note: the analyzer's intake costs most of its CPU at 1 kHz x 2 topics
(bench/bench_analyzer_node.py), so at 100 Hz x 10 any other load on a 2-core machine made it
drop samples; 100 Hz x 2 (200 samples/s per topic) leaves it room.
"""

import math
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from background_node import BackgroundNode
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped
from node_processes import GraphProbe, call_service, start_node, stop_node
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64, Float64MultiArray
from std_srvs.srv import Trigger
from waiting import wait_quiet, wait_until

from seat_analysis.weighting import weighting_factor
from seat_sim import model
from seat_sim.params import SeatParams

pytestmark = pytest.mark.ros

BIN = Path(__file__).resolve().parents[1] / ".venv" / "bin"
ANALYZER, SIMULATOR = str(BIN / "analyzer"), str(BIN / "simulator")
STATUS = "analyzer"  # the status is "<node>: analyzer"
RATE, SPEED = 100.0, 2.0
METRIC_KEYS = {
    "resonance_frequency_hz",
    "peak_transmissibility",
    "damping_ratio",
    "seat_value",
    "coherence_at_peak",
    "low_coherence_bins",
    "method",
    "excitation",
    "segments",
    "duration_s",
    "sample_rate_hz",
    *(f"{s}_{k}" for s in ("floor", "seat") for k in ("aw", "vdv", "mtvv", "crest_factor")),
    *(f"{q}_at_{f}_hz" for q in ("tr", "coherence", "low_coherence") for f in range(1, 11)),
    "samples",
    "received_floor",
    "received_seat",
    "gaps",
    "rejected_samples",
    "rejected_nan_floor",
    "rejected_out_of_order_seat",
    "rejected_duplicate_floor",
    "rejected_future_seat",
    "rejected_late_floor",
    "interpolated_samples",
    "detected_rate_hz",
    "stream_gaps_floor",
    "aligned_segments",
}


def start(executable, *ros_args):
    return start_node(executable, *ros_args)


def stop_process(proc):
    """SIGINT, then kill if needed; returns the node's output."""
    return stop_node(proc)[1]


class Probe(GraphProbe):
    """Subscribes to one analyzer's outputs (namespace ns) and calls services."""

    def __init__(self, ns):
        super().__init__(
            f"probe_{ns.strip('/')}",
            ns,
            {"tr": [], "peak": [], "resonance": [], "seat_value": [], "diag": [], "clock": []},
        )
        sub = self.node.create_subscription
        sub(Float64MultiArray, f"{ns}/transmissibility", lambda m: self._add("tr", m), 50)
        sub(Float64, f"{ns}/transmissibility/peak", lambda m: self._add("peak", m.data), 50)
        sub(
            Float64,
            f"{ns}/transmissibility/resonance_frequency",
            lambda m: self._add("resonance", m.data),
            50,
        )
        sub(Float64, f"{ns}/seat_value", lambda m: self._add("seat_value", m.data), 50)
        sub(DiagnosticArray, "/diagnostics", self._diag, 50)
        sub(Clock, "/clock", lambda m: self._add("clock", m.clock), 10)
        self.start()

    def _diag(self, msg):
        for s in msg.status:
            if s.name == f"{self.ns}/analyzer: {STATUS}" and s.hardware_id == f"{self.ns}/analyzer":
                self._add("diag", (s.level, s.message, {kv.key: kv.value for kv in s.values}))

    def last_diag(self):
        with self.lock:
            return self.data["diag"][-1] if self.data["diag"] else None

    def wait_diag(self, predicate, timeout=60.0):
        """The first new diagnostics status (level, message, values) satisfying predicate."""
        found = []

        def check(d):
            found[:] = [x for x in d["diag"] if predicate(*x)][-1:]
            return bool(found)

        assert self.wait_for(check, timeout), f"no such diagnostics; last: {self.last_diag()}"
        return found[0]

    def set_double(self, name, value, node="analyzer"):
        return super().set_double(name, value, node)

    def set_params(self, node="analyzer", **values):
        """SetParameters (one request, applied in order); the results."""

        def value(v):
            if isinstance(v, str):
                return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=v)
            return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(v))

        req = SetParameters.Request(
            parameters=[ParameterMsg(name=k, value=value(v)) for k, v in values.items()]
        )
        return self.call(SetParameters, f"{self.ns}/{node}/set_parameters", req).results

    def trigger(self, node, name):
        return self.call(Trigger, f"{self.ns}/{node}/{name}", Trigger.Request())

    def wait_results_of(self, values, timeout=10.0):
        """The snapshot once the last peak, resonance and SEAT received are those of the
        diagnostics `values` (same update; published before it, on other topics).
        """
        keys = {
            "peak": "peak_transmissibility",
            "resonance": "resonance_frequency_hz",
            "seat_value": "seat_value",
        }

        def same(d):
            return all(d[k] and f"{d[k][-1]:.6g}" == values[v] for k, v in keys.items())

        return self.wait_until(
            lambda d: d if same(d) else None, timeout, f"the results of the status {values}"
        )


def layout(msg):
    return [(d.label, d.size, d.stride) for d in msg.layout.dim]


def rows(msg):
    k = msg.layout.dim[1].size
    return np.asarray(msg.data, dtype=float).reshape(4, k)


def num(values, key):
    return float(values[key])


@pytest.fixture(scope="module")
def rig():
    analyzer = start(ANALYZER, "-p", "use_sim_time:=true", "-p", "stale_timeout_s:=1.0")
    probe = Probe("/seat")
    sim = start(
        SIMULATOR,
        "-p",
        f"rate:={RATE}",
        "-p",
        "excitation:=random",
        "-p",
        "friction:=equivalent",  # linear: compared with the exact response
        "-p",
        "realtime:=false",
        "-p",
        f"speed_factor:={SPEED}",
    )
    try:
        if not probe.wait_for(lambda d: d["diag"], timeout=30.0):
            pytest.fail(f"no analyzer diagnostics: {stop_process(analyzer)} {stop_process(sim)}")
        yield probe, analyzer, sim
    finally:
        probe.close()
        sim_out = stop_process(sim)
        out = stop_process(analyzer)
    assert analyzer.returncode == 0, out
    assert sim.returncode == 0, sim_out


def test_transmissibility_layout_and_resonance_match_the_model(rig):
    probe, analyzer, _ = rig
    _, _, values = probe.wait_diag(
        lambda lv, m, v: num(v, "duration_s") >= 60.0 and int(v["segments"]) >= 5, timeout=120.0
    )
    data = probe.wait_results_of(values)
    msg = data["tr"][-1]
    k = msg.layout.dim[1].size
    assert layout(msg) == [("quantity", 4, 4 * k), ("bin", k, k)]
    assert msg.layout.data_offset == 0 and len(msg.data) == 4 * k
    f, mag, phase, coh = rows(msg)
    assert k == round(30.0 / 0.05)  # bins (0, spectrum_max_hz] at resolution 0.05 Hz
    assert f[0] == pytest.approx(0.05) and f[-1] == pytest.approx(30.0)
    assert np.all(np.diff(f) > 0)
    band = (f > 1.0) & (f < 3.0)
    assert np.all(coh[band] > 0.95) and np.all(np.abs(phase) <= math.pi)
    f_exact, tr_exact = model.resonance(SeatParams(friction="equivalent"))
    # the exact peak is flat (within 1 % from 1.2 to 1.9 Hz) and 5 segments of random input
    # leave a few % of scatter per bin: the raw arg-max only lands in that plateau
    assert f[band][np.argmax(mag[band])] == pytest.approx(f_exact, abs=0.4)
    # the published (sub-bin) resonance and peak: a few % after a minute of random input
    assert data["resonance"][-1] == pytest.approx(f_exact, rel=0.03)
    assert data["peak"][-1] == pytest.approx(tr_exact, rel=0.03)
    assert num(values, "resonance_frequency_hz") == pytest.approx(f_exact, rel=0.03)
    for key in ("peak", "resonance", "seat_value"):  # never NaN on the Float64 topics
        assert data[key] and all(math.isfinite(x) for x in data[key])
    assert 0.0 < data["seat_value"][-1] < 2.0
    assert analyzer.poll() is None


def test_diagnostics_carry_every_metric_and_report_ok(rig):
    probe, _, _ = rig
    level, message, values = probe.wait_diag(lambda lv, m, v: int(v["segments"]) >= 3)
    assert set(values) >= METRIC_KEYS, METRIC_KEYS - set(values)
    lost = int(values["missing_samples_floor"]) + int(values["missing_samples_seat"])
    if lost:  # best effort on a busy machine: the loss is the one warning, with its count
        assert level == DiagnosticStatus.WARN and "samples missing in the stamps" in message
        assert all("samples missing" in w for w in message.split("; ")), message
    else:
        assert level == DiagnosticStatus.OK, message
        assert message.startswith("TR ")
    assert values["method"] == "welch" and values["excitation"] == "random"
    assert num(values, "detected_rate_hz") == RATE and num(values, "sample_rate_hz") == RATE
    assert int(values["received_floor"]) > 0 and int(values["received_seat"]) > 0
    assert values["rejected_samples"] == "0"
    assert int(values["gaps"]) < 10  # best effort on a busy machine: a rare lost batch
    assert num(values, "coherence_at_peak") > 0.95
    assert 0.1 < num(values, "damping_ratio") < 1.0
    assert (
        values["floor_topic"] == "/seat/floor/imu" and values["seat_topic"] == "/seat/cushion/imu"
    )
    assert num(values, "floor_aw") > 0 and num(values, "seat_aw") > 0


def test_out_of_range_resolution_is_refused_and_publishing_goes_on(rig):
    probe, analyzer, _ = rig
    result = probe.set_double("resolution_hz", 5.0)
    assert not result.successful
    assert "resolution_hz" in result.reason and "2" in result.reason
    result = probe.set_double("band_low_hz", 25.0)  # in range, but above band_high_hz
    assert not result.successful and "band_high_hz" in result.reason
    result = probe.set_double("idle_flush_s", -0.5)
    assert not result.successful and "idle_flush_s" in result.reason
    probe.clear()
    assert probe.wait_for(lambda d: len(d["tr"]) >= 2, timeout=15.0)
    assert rows(probe.snapshot()["tr"][-1]).shape == (4, 600)  # unchanged
    assert analyzer.poll() is None


def test_peak_transmissibility_limit_gives_warn(rig):
    probe, _, _ = rig
    assert probe.set_double("peak_tr_limit", 1.2).successful
    try:
        _level, message, _ = probe.wait_diag(
            lambda lv, m, v: lv == DiagnosticStatus.WARN, timeout=15.0
        )
        assert "exceeds the limit 1.2" in message
    finally:
        assert probe.set_double("peak_tr_limit", 0.0).successful
    probe.clear()  # the limit's warning goes (a loss of samples may still warn)
    probe.wait_diag(lambda lv, m, v: "exceeds the limit" not in m, timeout=15.0)


def test_resolution_change_restarts_the_averaging(rig):
    probe, _, _ = rig
    before = int(probe.wait_diag(lambda lv, m, v: int(v["segments"]) >= 5)[2]["segments"])
    result = probe.set_double("resolution_hz", 0.1)
    assert result.successful, result.reason
    probe.clear()
    probe.wait_diag(lambda lv, m, v: int(v["segments"]) < before, timeout=15.0)
    assert probe.wait_for(
        lambda d: d["tr"] and d["tr"][-1].layout.dim[1].size == 300, timeout=45.0
    )  # the first 10 s segment at the new resolution
    f = rows(probe.snapshot()["tr"][-1])[0]
    assert f[1] - f[0] == pytest.approx(0.1)
    _, _, values = probe.wait_diag(lambda lv, m, v: int(v["segments"]) >= 1)
    assert values["resolution_hz"] == "0.1"


def test_reset_service_clears_averages_and_counters(rig):
    probe, _, _ = rig
    _, _, values = probe.wait_diag(lambda lv, m, v: int(v["received_floor"]) > 4000)
    before = int(values["received_floor"])
    response = probe.trigger("analyzer", "reset")
    assert response.success, response.message
    probe.clear()
    _, _, after = probe.wait_diag(lambda lv, m, v: True, timeout=15.0)
    assert int(after["received_floor"]) < before
    assert int(after["segments"]) <= 1  # the new first segment needs 2 s (DC) + 10 s of data


def test_stale_when_the_simulator_stops(rig):
    """Stopping the simulator also stops its /clock: the analyzer's (simulated) time pauses,
    nothing is STALE. Time moving on without input (this probe's /clock) gives STALE.
    """
    probe, analyzer, _ = rig
    assert probe.trigger("simulator", "stop").success
    wait_quiet(lambda: len(probe.snapshot()["clock"]), 0.3, 10.0, "/clock to stop")
    clocks = probe.snapshot()["clock"]
    last = clocks[-1].sec + clocks[-1].nanosec * 1e-9
    probe.clear()
    time.sleep(1.0)  # the subject: no /clock for a second
    assert not probe.snapshot()["clock"]  # the simulated clock stopped
    pub = probe.node.create_publisher(Clock, "/clock", 10)
    try:
        t = last
        deadline = time.monotonic() + 30.0
        stale = None
        while time.monotonic() < deadline and stale is None:
            t += 0.05
            sec = int(t)
            pub.publish(Clock(clock=Time(sec=sec, nanosec=int((t - sec) * 1e9))))
            stale = next(
                (d for d in probe.snapshot()["diag"] if d[0] == DiagnosticStatus.STALE), None
            )
            time.sleep(0.02)  # this clock's pace: 0.05 s of time per 0.02 s
    finally:
        probe.node.destroy_publisher(pub)
    assert stale is not None, probe.last_diag()
    _level, message, values = stale
    assert "/seat/floor/imu" in message and "/seat/cushion/imu" in message
    assert float(values["input_age_floor_s"]) >= 1.0
    assert analyzer.poll() is None


def _close(probe, pubs, analyzer) -> str:
    """Destroy the probe's publishers (None: none), close it, stop the analyzer: its output."""
    for pub in pubs:
        if pub is not None:
            probe.node.destroy_publisher(pub)
    probe.close()
    return stop_process(analyzer)


def _wait_for_subscribers(probe, pubs, analyzer, timeout=30.0):
    """Every publisher matched to the analyzer's subscriptions, both ways (else fail with
    the analyzer's output). The publishers' side: their subscription counts. The analyzer's:
    a service round trip with a client created after the publishers; discovery announces
    a participant's endpoints in order, so the analyzer has matched the publishers (a best
    effort reader drops samples of a writer it has not matched yet).
    """
    if not probe.wait_for(lambda d: all(p.get_subscription_count() for p in pubs), timeout):
        raise AssertionError(f"the analyzer did not subscribe: {stop_process(analyzer)}")
    request = GetParameters.Request(names=["axis"])
    assert probe.call(GetParameters, f"{probe.ns}/analyzer/get_parameters", request).values


def test_accel_stamped_on_custom_topics_x_axis():
    """A second analyzer in /rig, in real time, fed by a publisher in this process: the seat
    topic remapped at launch; message type, axis and floor topic changed at run time
    (re-subscription).
    """
    fs, seconds = 200.0, 5.0
    analyzer = start(
        ANALYZER,
        "-r",
        "__ns:=/rig",
        "-r",
        "cushion/imu:=/rig/seat_pan/accel",
        "-p",
        "resolution_hz:=0.5",
        "-p",
        "stale_timeout_s:=1.0",
        "-p",
        "excitation_topic:=''",
    )
    probe = Probe("/rig")
    pubs = [
        probe.node.create_publisher(
            AccelStamped, t, QoSProfile(depth=1000, reliability=qos_profile_sensor_data.reliability)
        )
        for t in ("/rig/platform/accel", "/rig/seat_pan/accel")
    ]
    try:
        results = probe.set_params(
            message_type="accel_stamped", axis="x", floor_topic="/rig/platform/accel"
        )
        assert all(r.successful for r in results), [r.reason for r in results]
        _wait_for_subscribers(probe, pubs, analyzer)
        # seat = 1.5 x floor (exact for any window and averaging) on x; z carries
        # unrelated noise (REP 145 +g), which an analysis of the wrong axis would show
        rng = np.random.default_rng(3)
        n = int(fs * seconds)
        floor = rng.standard_normal(n)
        seat = 1.5 * floor
        noise = rng.standard_normal((2, n)) + 9.80665
        msgs = [AccelStamped(), AccelStamped()]

        def fill(i):
            for j, (m, x) in enumerate(zip(msgs, (floor, seat), strict=True)):
                m.accel.linear.x = float(x[i])
                m.accel.linear.z = float(noise[j, i])

        _publish_in_real_time(pubs, msgs, fill, n, 0, time.time_ns(), fs)
        _, _, values = probe.wait_diag(lambda lv, m, v: int(v["received_floor"]) == n, timeout=15.0)
        assert int(values["received_seat"]) == n and values["rejected_samples"] == "0"
        assert values["message_type"] == "accel_stamped" and values["axis"] == "x"
        assert values["floor_topic"] == "/rig/platform/accel"
        assert values["seat_topic"] == "/rig/seat_pan/accel"
        assert int(values["segments"]) >= 3
        f, mag, phase, coh = rows(probe.snapshot()["tr"][-1])
        band = (f >= 0.5) & (f <= 20.0)
        np.testing.assert_allclose(mag[band], 1.5, rtol=1e-6)
        np.testing.assert_allclose(phase[band], 0.0, atol=1e-6)
        assert np.all(coh[band] > 0.999)
        # input stops: STALE within the timeout (real time)
        _level, message, _ = probe.wait_diag(
            lambda lv, m, v: lv == DiagnosticStatus.STALE, timeout=12.0
        )
        assert "/rig/platform/accel" in message
        assert analyzer.poll() is None
    finally:
        out = _close(probe, pubs, analyzer)
    assert analyzer.returncode == 0, out


def test_exposure_axes_xyz_takes_the_seat_x_and_y_of_live_imu_samples():
    """exposure_axes xyz: the seat's x and y come from the same raw Imu samples as z. The
    seat y carries the larger weighted vibration (Wd, k = 1.4), so A(8) is y's.
    """
    fs, n = 200.0, 1200
    analyzer = start(
        ANALYZER,
        "-r",
        "__ns:=/xyz",
        "-p",
        "exposure_axes:=xyz",
        "-p",
        "resolution_hz:=0.5",
        "-p",
        "idle_flush_s:=1.0",
        "-p",
        "excitation_topic:=''",
    )
    probe = Probe("/xyz")
    exposure = []
    name = f"/xyz/analyzer: {STATUS} exposure"
    probe.node.create_subscription(
        DiagnosticArray,
        "/diagnostics",
        lambda m: exposure.extend(
            {kv.key: kv.value for kv in s.values} for s in m.status if s.name == name
        ),
        50,
    )
    qos = QoSProfile(depth=1000, reliability=qos_profile_sensor_data.reliability)
    pubs = [probe.node.create_publisher(Imu, f"/xyz/{t}/imu", qos) for t in ("floor", "cushion")]
    try:
        _wait_for_subscribers(probe, pubs, analyzer)
        t = np.arange(n) / fs
        floor = np.random.default_rng(4).standard_normal(n)
        z = 0.4 * math.sqrt(2) / float(weighting_factor("Wk", 4.0)) * np.sin(8 * np.pi * t)
        y = 0.5 * math.sqrt(2) / float(weighting_factor("Wd", 1.0)) * np.sin(2 * np.pi * t)
        msgs = [Imu(), Imu()]

        def fill(i):
            msgs[0].linear_acceleration.z = float(floor[i])
            msgs[1].linear_acceleration.z = 9.80665 + float(z[i])
            msgs[1].linear_acceleration.y = float(y[i])

        _publish_in_real_time(pubs, msgs, fill, n, 0, time.time_ns(), fs)
        probe.wait_diag(lambda lv, m, v: int(v["received_seat"]) == n, timeout=15.0)
        wait_until(
            lambda: any(v.get("a8_axis") == "y" for v in exposure[-3:]),
            20.0,
            lambda: f"A(8) of the seat's y; last exposure status: {exposure[-1:]}",
        )
        assert float(exposure[-1]["a8"]) == pytest.approx(1.4 * 0.5, rel=0.05)
    finally:
        out = _close(probe, pubs, analyzer)
    assert analyzer.returncode == 0, out


def _publish_in_real_time(pubs, msgs, fill, n, first, stamp0_ns, fs, clock_pub=None):
    """Samples first..n-1 of both streams, stamped stamp0 + i / fs, in real time at fs (the
    samples due sent every 20 ms): fill(i) sets sample i's values in msgs; with clock_pub,
    /clock follows the stamps (and stops with them).
    """
    start_wall = time.monotonic()
    k = first
    while k < n:
        due = min(n, first + int((time.monotonic() - start_wall) * fs) + 1)
        for i in range(k, due):
            sec, nanosec = divmod(stamp0_ns + round(i * 1e9 / fs), 1_000_000_000)
            for m in msgs:
                m.header.stamp.sec, m.header.stamp.nanosec = sec, nanosec
            fill(i)
            for m, pub in zip(msgs, pubs, strict=True):
                pub.publish(m)
        if clock_pub is not None and due > k:
            clock = Clock()
            clock.clock.sec, clock.clock.nanosec = sec, nanosec
            clock_pub.publish(clock)
        k = due
        time.sleep(0.02)


def _imu_z(msgs, floor, seat):
    """fill(i) of _publish_in_real_time: floor and seat as the two Imu messages' z."""

    def fill(i):
        msgs[0].linear_acceleration.z = float(floor[i])
        msgs[1].linear_acceleration.z = float(seat[i])

    return fill


@pytest.mark.parametrize("sim_time", [False, True], ids=["wall_clock", "sim_time"])
def test_idle_input_publishes_the_offline_result_and_resumed_input_continues(sim_time):
    """A live stream has no end, so the aligner holds back its newest samples. Once the input
    has been silent for idle_flush_s the analyzer publishes the result of the whole record,
    equal to the offline pipeline's (analysis.analyze_records, what analyze_bag runs); input
    that resumes continues the same aligned segment, and the next idle result again equals
    the offline result of everything. With use_sim_time the /clock stops with the input
    (play_bag --clock at the end of a bag), and the idle result still comes (steady time).
    """
    from scipy import signal

    from seat_analysis.analysis import analyze_records

    fs = 200.0
    ns = "/idle_sim" if sim_time else "/idle"
    analyzer = start(
        ANALYZER,
        "-r",
        f"__ns:={ns}",
        "-p",
        "resolution_hz:=1.0",
        "-p",
        "excitation_topic:=''",
        "-p",
        "idle_flush_s:=0.5",
        "-p",
        "update_rate_hz:=5.0",
        "-p",
        f"use_sim_time:={str(sim_time).lower()}",
    )
    probe = Probe(ns)
    pubs = [
        probe.node.create_publisher(
            Imu,
            f"{ns}/{t}",
            QoSProfile(depth=2000, reliability=qos_profile_sensor_data.reliability),
        )
        for t in ("floor/imu", "cushion/imu")
    ]
    clock_pub = probe.node.create_publisher(Clock, "/clock", 10) if sim_time else None
    try:
        _wait_for_subscribers(probe, pubs, analyzer)
        # a seat that resonates near 2 Hz (a peak filter plus a low-pass), over +g: SEAT
        # depends on every sample, the last ones too (3.5e-4 for the 2 held back)
        rng = np.random.default_rng(11)
        n1, n = int(4.3 * fs), int(6.7 * fs)
        floor = rng.standard_normal(n)
        b, a = signal.iirfilter(2, 2.0, btype="lowpass", ftype="butter", fs=fs)
        seat = signal.lfilter(*signal.iirpeak(2.0, 2.5, fs=fs), floor) + signal.lfilter(b, a, floor)
        floor, seat = floor + 9.80665, seat + 9.80665
        stamp0_ns = time.time_ns()
        stamps = np.array(
            [
                (stamp0_ns + round(i * 1e9 / fs)) // 1_000_000_000
                + ((stamp0_ns + round(i * 1e9 / fs)) % 1_000_000_000) * 1e-9
                for i in range(n)
            ]
        )
        msgs = [Imu(), Imu()]
        for part, (first, last) in enumerate(((0, n1), (n1, n)), start=1):
            fill = _imu_z(msgs, floor, seat)
            _publish_in_real_time(pubs, msgs, fill, last, first, stamp0_ns, fs, clock_pub)
            offline = analyze_records(
                stamps[:last], floor[:last], stamps[:last], seat[:last], {"resolution_hz": 1.0}
            )
            _, _, values = probe.wait_diag(
                lambda lv, m, v, part=part: v["idle_flushes"] == str(part), timeout=30.0
            )
            assert int(values["received_floor"]) == last, values
            assert int(values["received_seat"]) == last, values
            assert values["aligned_segments"] == "1" and values["gaps"] == "0", values
            expected = {
                "seat_value": offline.seat_value,
                "peak": offline.peak_transmissibility,
                "resonance": offline.resonance_frequency_hz,
            }

            def is_offline(d, expected=expected):  # the idle result: published before its
                return all(  # status, on other topics; the update before it differs by 1e-7
                    d[k] and math.isclose(d[k][-1], x, rel_tol=1e-9) for k, x in expected.items()
                )

            probe.wait_until(
                is_offline,
                30.0,
                lambda expected=expected: (
                    f"the offline result {expected}, live "
                    f"{ {k: probe.snapshot()[k][-1:] for k in expected} }"
                ),
            )
            assert float(values["duration_s"]) == pytest.approx(last / fs, abs=1.5 / fs)
        assert analyzer.poll() is None
    finally:
        out = _close(probe, [*pubs, clock_pub], analyzer)
    assert analyzer.returncode == 0, out


def test_bad_startup_parameter_exits_with_one_line():
    proc = subprocess.run(
        [ANALYZER, "--ros-args", "-p", "resolution_hz:=7.0"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 1
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("analyzer: error: ")
    assert "resolution_hz" in lines[0]


def test_input_subscriptions_take_the_reliability_override():
    """Best effort by default; `qos_overrides.<topic>.subscription.reliability:=reliable`
    makes the input subscriptions reliable (the demo's lossless set-up), also after a
    live `qos_depth` change re-subscribes them.
    """
    ns = f"/qos{time.monotonic_ns() % 100000}"
    floor, seat = f"{ns}/floor/imu", f"{ns}/seat/imu"
    proc = start_node(
        ANALYZER,
        "-r", f"__ns:={ns}",
        "-p", "seat_topic:=seat/imu",
        "-p", f"qos_overrides.{floor}.subscription.reliability:=reliable",
    )  # fmt: skip
    bg = BackgroundNode(f"qos_probe_{ns.strip('/')}")
    bg.start()
    try:

        def reliability(topic):
            infos = bg.node.get_subscriptions_info_by_topic(topic)
            return infos[0].qos_profile.reliability if len(infos) == 1 else None

        def both_seen():
            return reliability(floor) is not None and reliability(seat) is not None

        wait_until(both_seen, 60.0, "the analyzer's two input subscriptions")
        assert reliability(floor) == ReliabilityPolicy.RELIABLE
        assert reliability(seat) == ReliabilityPolicy.BEST_EFFORT
        request = SetParameters.Request(
            parameters=[
                ParameterMsg(
                    name="qos_depth",
                    value=ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=4000),
                )
            ]
        )
        answer = call_service(bg.node, SetParameters, f"{ns}/analyzer/set_parameters", request)
        assert answer.results[0].successful, answer.results[0].reason
        wait_until(both_seen, 30.0, "the re-made input subscriptions")
        assert reliability(floor) == ReliabilityPolicy.RELIABLE
    finally:
        bg.close()
        rc, out = stop_node(proc)
    assert rc == 0, out
