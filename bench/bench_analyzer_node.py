"""Benchmark of the `analyzer` node: input rate it follows, CPU share, update latency.

Every party is its own process (its own DDS domain, localhost only): a publisher (this
script, --role publisher) sends two sensor_msgs/Imu topics at a per-sample rate R, batched
per 20 ms tick like the simulator (sensor-data QoS, depth 1000); the receiver is either a bare
rclpy node with two counting subscriptions (this script, --role bare, same QoS) or
.venv/bin/analyzer. Both report their received counts on /diagnostics (the analyzer's
received_floor / received_seat counters).

(a) rate: R steps up (default 500 .. 6000 Hz, --seconds each, stopping at the first loss);
    the highest R with zero lost samples (received == sent on both topics) for the bare pair
    and for the analyzer, and their ratio (target >= 0.9). On a small machine the Python
    publisher (~4 kHz x 2 topics at most) and the machine's other load set the ceiling as
    much as the receiver: near it, repeat runs differ by a step.
(b) CPU: the receiver process's user + system time / wall time while R = 1 kHz flows
    (/proc/<pid>/stat), analyzer and bare pair.
(c) latency: the analyzer at resolution 1 Hz (1000-sample Welch segments, 50 % overlap: one
    completes every 500 samples), method welch, update_rate_hz 0.1 (periodic updates rare);
    the publisher streams 1 kHz in real time (2 ms ticks) and logs when each sample left;
    for every segment, latency = receipt of the first new `transmissibility` message after
    the segment's last sample was published - that publication (target <= 50 ms). It
    includes the aligner's two-sample interpolation look-ahead (2 ms at 1 kHz).

    .venv/bin/python bench/bench_analyzer_node.py [--seconds 5] [--rates 500 1000 ...]
        [--latency-seconds 20] [--only rate|cpu|latency] [-p NAME:=VALUE (latency run)]
    (BENCH_DUMP=1 also prints every latency.)
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
ANALYZER = REPO / ".venv" / "bin" / "analyzer"
sys.path.insert(0, str(REPO / "tests"))  # background_node.BackgroundNode, shared with the tests
os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 50))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from background_node import BackgroundNode  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402
from rclpy.qos import QoSProfile, qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

CLK_TCK = os.sysconf("SC_CLK_TCK")
NS = "/bench"
FLOOR, SEAT = f"{NS}/floor/imu", f"{NS}/cushion/imu"
ANALYZER_STATUS = f"{NS}/analyzer: analyzer"  # seat_common.ros.status_name
BARE_STATUS = "bench: bare"
G = 9.80665


def sensor_qos(depth: int) -> QoSProfile:
    return QoSProfile(
        depth=depth,
        history=qos_profile_sensor_data.history,
        reliability=qos_profile_sensor_data.reliability,
        durability=qos_profile_sensor_data.durability,
    )


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


# ---------------------------------------------------------------------- roles (subprocesses)
def signals(rate: float, n: int):
    """Floor: band-limited random; seat: through a 1.5 Hz, zeta 0.3 resonance (REP 145 +g)."""
    from scipy import signal as sp

    rng = np.random.default_rng(1)
    sos = sp.butter(4, [0.5, 20.0], "bandpass", fs=rate, output="sos")
    floor = sp.sosfilt(sos, rng.standard_normal(n + 4 * int(rate)))[4 * int(rate) :]
    floor *= 2.0 / np.std(floor)
    w0, z = 2 * np.pi * 1.5, 0.3
    bb, aa = sp.bilinear([2 * z * w0, w0**2], [1, 2 * z * w0, w0**2], fs=rate)
    seat = sp.lfilter(bb, aa, floor)
    return floor + G, seat + G


def role_publisher(rate: float, seconds: float, tick: float, log_times: bool) -> int:
    rclpy.init()
    node = rclpy.create_node("bench_publisher", namespace=NS)
    pubs = [node.create_publisher(Imu, t, sensor_qos(1000)) for t in (FLOOR, SEAT)]
    deadline = time.monotonic() + 30.0
    while any(p.get_subscription_count() == 0 for p in pubs):
        if time.monotonic() > deadline:
            print(json.dumps({"error": "no subscriber"}), flush=True)
            return 1
        time.sleep(0.05)
    time.sleep(1.0)  # both directions of discovery settled
    n_total = int(round(rate * seconds))
    floor, seat = signals(rate, n_total)
    floor, seat = floor.tolist(), seat.tolist()
    msgs = [Imu(), Imu()]
    for m in msgs:
        m.orientation_covariance[0] = -1.0
    stamp0 = time.time_ns()
    period_ns = 1e9 / rate
    batches = []  # (last index sent, monotonic time after sending it)
    k = 0
    print("start", flush=True)
    t0 = time.monotonic()
    next_tick = t0
    while k < n_total:
        due = min(n_total, int((time.monotonic() - t0) * rate) + 1)
        while k < due:
            ns = stamp0 + int(k * period_ns)
            for m, pub, vals in ((msgs[0], pubs[0], floor), (msgs[1], pubs[1], seat)):
                m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 1_000_000_000)
                m.linear_acceleration.z = vals[k]
                pub.publish(m)
            k += 1
        if log_times:
            batches.append((k - 1, time.monotonic()))
        next_tick += tick
        time.sleep(max(0.0, next_tick - time.monotonic()))
    wall = time.monotonic() - t0
    print(json.dumps({"sent": k, "wall_s": wall, "t0": t0, "batches": batches}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def role_bare() -> int:
    """Two counting subscriptions, the counts on /diagnostics every 0.5 s."""
    rclpy.init()
    node = rclpy.create_node("bench_bare", namespace=NS)
    counts = {"floor": 0, "seat": 0}

    def counter(key):
        def cb(msg):
            counts[key] += 1

        return cb

    node.create_subscription(Imu, FLOOR, counter("floor"), sensor_qos(5000))
    node.create_subscription(Imu, SEAT, counter("seat"), sensor_qos(5000))
    pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10)

    def report():
        st = DiagnosticStatus(
            name=BARE_STATUS,
            level=DiagnosticStatus.OK,
            values=[KeyValue(key=f"received_{k}", value=str(v)) for k, v in counts.items()],
        )
        pub.publish(DiagnosticArray(status=[st]))

    node.create_timer(0.5, report)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


# ---------------------------------------------------------------------- orchestration
class Listener(BackgroundNode):
    """Diagnostics of both receivers and `transmissibility` receipts (own executor thread)."""

    def __init__(self) -> None:
        super().__init__("bench_listener")
        self.lock = threading.Lock()
        self.diag: dict[str, dict] = {}
        self.tr: list[tuple[float, int]] = []  # (monotonic receipt, hash of the data)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._diag, 50)
        self.node.create_subscription(Float64MultiArray, f"{NS}/transmissibility", self._tr, 50)
        self.start()

    def _diag(self, msg):
        with self.lock:
            for s in msg.status:
                if s.name in (ANALYZER_STATUS, BARE_STATUS):
                    self.diag[s.name] = {kv.key: kv.value for kv in s.values}

    def _tr(self, msg):
        t = time.monotonic()
        with self.lock:
            self.tr.append((t, hash(bytes(memoryview(msg.data)))))

    def clear(self):
        with self.lock:
            self.diag.clear()
            self.tr.clear()

    def received(self, status: str):
        with self.lock:
            d = self.diag.get(status)
        return None if d is None else (int(d["received_floor"]), int(d["received_seat"]))


def start_receiver(kind: str, *params: str) -> subprocess.Popen:
    if kind == "bare":
        cmd = [sys.executable, __file__, "--role", "bare"]
    else:
        cmd = [
            str(ANALYZER),
            "--ros-args",
            "-r",
            f"__ns:={NS}",
            *(arg for p in params for arg in ("-p", p)),
        ]
    log = tempfile.TemporaryFile(mode="w+")
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=log, text=True)
    proc.log = log
    return proc


def stop(proc: subprocess.Popen) -> str:
    """SIGINT (clean shutdown), kill if needed; returns the process's stderr."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    if proc.log.closed:
        return ""
    proc.log.seek(0)
    text = proc.log.read()
    proc.log.close()
    return text


def publish(
    rate: float,
    seconds: float,
    tick: float = 0.02,
    log_times: bool = False,
    receiver: subprocess.Popen | None = None,
) -> dict:
    proc = subprocess.Popen(
        [
            sys.executable,
            __file__,
            "--role",
            "publisher",
            "--rate",
            str(rate),
            "--seconds",
            str(seconds),
            "--tick",
            str(tick),
        ]
        + (["--log-times"] if log_times else []),
        stdout=subprocess.PIPE,
        text=True,
    )
    cpu = None
    first = proc.stdout.readline()  # "start" when the first sample goes out
    if receiver is not None and first.strip() == "start":  # receiver CPU while samples flow
        c0, w0 = cpu_seconds(receiver.pid), time.monotonic()
        time.sleep(max(0.5, seconds - 0.2))
        cpu = (cpu_seconds(receiver.pid) - c0) / (time.monotonic() - w0)
    out, _ = proc.communicate(timeout=seconds + 120)
    result = json.loads((first + out).strip().splitlines()[-1])
    if "error" in result:
        raise RuntimeError(result["error"])
    result["receiver_cpu"] = cpu
    return result


def wait_up(listener: Listener, status: str, proc: subprocess.Popen, timeout=30.0) -> None:
    deadline = time.monotonic() + timeout
    while listener.received(status) is None:
        if proc.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f"{status} did not come up: {stop(proc).strip()}")
        time.sleep(0.05)


def run_rate(
    listener: Listener, kind: str, rate: float, seconds: float, measure_cpu: bool = False
) -> dict:
    status = BARE_STATUS if kind == "bare" else ANALYZER_STATUS
    listener.clear()
    proc = start_receiver(kind)
    try:
        wait_up(listener, status, proc)
        sent = publish(rate, seconds, receiver=proc if measure_cpu else None)
        time.sleep(2.5)  # queued samples drain, a fresh diagnostics message arrives
        got = listener.received(status)
    finally:
        stop(proc)
    lost = max(sent["sent"] - got[0], sent["sent"] - got[1])
    return {
        "sent": sent["sent"],
        "received": got,
        "lost": lost,
        "rate_sent": sent["sent"] / sent["wall_s"],
        "cpu": sent["receiver_cpu"],
    }


def highest_rate(listener: Listener, kind: str, rates: list[float], seconds: float) -> float:
    best = 0.0
    for rate in rates:
        r = run_rate(listener, kind, rate, seconds)
        print(
            f"  {kind:8s} R = {rate:6.0f} Hz: sent {r['sent']} per topic "
            f"(achieved {r['rate_sent']:.0f} Hz), received {r['received']}, lost "
            f"{r['lost']}",
            flush=True,
        )
        if r["lost"] > 0:
            break
        best = rate
    return best


def latency(listener: Listener, seconds: float, extra: list[str]) -> dict:
    rate, res, overlap = 1000.0, 1.0, 0.5
    nper = int(round(rate / res))
    nstep = nper - int(overlap * nper)
    listener.clear()
    proc = start_receiver(
        "analyzer",
        f"resolution_hz:={res}",
        f"overlap:={overlap}",
        "method:=welch",
        "update_rate_hz:=0.1",
        *extra,
    )
    try:
        wait_up(listener, ANALYZER_STATUS, proc)
        sent = publish(rate, seconds, tick=0.002, log_times=True)
        time.sleep(2.5)
        got = listener.received(ANALYZER_STATUS)
        with listener.lock:
            receipts = list(listener.tr)
    finally:
        stop(proc)
    if got != (sent["sent"], sent["sent"]):
        print(
            f"  warning: the analyzer received {got} of {sent['sent']}: segment ends "
            "mapped approximately"
        )
    last_k = np.array([b[0] for b in sent["batches"]])
    times = np.array([b[1] for b in sent["batches"]])
    # receipts whose content changed: new segments (a periodic republish repeats the data)
    new, prev = [], None
    for t, h in receipts:
        if h != prev:
            new.append(t)
        prev = h
    new = np.array(new)
    lat = []
    # segment j ends at sample nper - 1 + j nstep; skip those inside the 2 s DC window
    for end in range(nper - 1, sent["sent"] - 3, nstep):
        if end < 3 * rate:
            continue
        t_end = times[np.searchsorted(last_k, end)]  # the batch carrying that sample
        later = new[new > t_end]
        if later.size:
            lat.append(later[0] - t_end)
    lat = np.array(lat) * 1e3
    if os.environ.get("BENCH_DUMP"):
        print("  latencies [ms]:", " ".join(f"{x:.0f}" for x in lat))
    return {
        "segments": lat.size,
        "mean_ms": float(np.mean(lat)),
        "median_ms": float(np.median(lat)),
        "p95_ms": float(np.percentile(lat, 95)),
        "max_ms": float(np.max(lat)),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--role", choices=("main", "publisher", "bare"), default="main", help=argparse.SUPPRESS
    )
    ap.add_argument("--rate", type=float, default=1000.0, help=argparse.SUPPRESS)
    ap.add_argument("--tick", type=float, default=0.02, help=argparse.SUPPRESS)
    ap.add_argument("--log-times", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument(
        "--seconds", type=float, default=5.0, help="publishing time per rate step (default 5)"
    )
    ap.add_argument(
        "--rates",
        type=float,
        nargs="+",
        default=[
            500.0,
            1000.0,
            1500.0,
            2000.0,
            2500.0,
            3000.0,
            3250.0,
            3500.0,
            3750.0,
            4000.0,
            4500.0,
            5000.0,
            6000.0,
        ],
        help="per-sample rates [Hz] to step through",
    )
    ap.add_argument(
        "--latency-seconds", type=float, default=20.0, help="length of the latency run (default 20)"
    )
    ap.add_argument(
        "-p",
        "--param",
        action="append",
        default=[],
        metavar="NAME:=VALUE",
        help="extra analyzer parameter for the latency run (repeatable)",
    )
    ap.add_argument("--only", choices=("rate", "cpu", "latency"), help="run one part only")
    args = ap.parse_args()
    if args.role == "publisher":
        return role_publisher(args.rate, args.seconds, args.tick, args.log_times)
    if args.role == "bare":
        return role_bare()
    if not ANALYZER.exists():
        print(f"bench: error: {ANALYZER} missing (run tools/bootstrap.sh)", file=sys.stderr)
        return 1
    listener = Listener()
    try:
        if args.only in (None, "rate"):
            print(
                f"(a) highest lossless rate, two Imu topics, {args.seconds:g} s per step, "
                f"{os.cpu_count()} CPUs",
                flush=True,
            )
            bare = highest_rate(listener, "bare", args.rates, args.seconds)
            analyzer = highest_rate(listener, "analyzer", args.rates, args.seconds)
            ratio = analyzer / bare if bare else float("nan")
            print(
                f"(a) bare rclpy pair follows {bare:g} Hz, analyzer {analyzer:g} Hz: ratio "
                f"{ratio:.2f} (target >= 0.9; steps {' '.join(f'{r:g}' for r in args.rates)})",
                flush=True,
            )
        if args.only in (None, "cpu"):
            cpu = {
                k: run_rate(listener, k, 1000.0, max(args.seconds, 5.0), measure_cpu=True)
                for k in ("analyzer", "bare")
            }
            print(
                f"(b) CPU at 1 kHz x 2 topics: analyzer {100 * cpu['analyzer']['cpu']:.1f} % "
                f"of one core (lost {cpu['analyzer']['lost']}), bare pair "
                f"{100 * cpu['bare']['cpu']:.1f} %",
                flush=True,
            )
        if args.only in (None, "latency"):
            lat = latency(listener, args.latency_seconds, args.param)
            print(
                f"(c) last sample of a Welch segment -> transmissibility update, 1 kHz, "
                f"{lat['segments']} segments: mean {lat['mean_ms']:.1f} ms, median "
                f"{lat['median_ms']:.1f} ms, p95 {lat['p95_ms']:.1f} ms, max "
                f"{lat['max_ms']:.1f} ms (target <= 50 ms)",
                flush=True,
            )
    finally:
        listener.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
