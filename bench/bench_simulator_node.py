"""Benchmark of the `simulator` node: real-time pacing (drift), CPU share, top speed.

Runs .venv/bin/simulator as a subprocess (its own DDS domain, localhost only) and counts
what a subscriber receives on /seat/floor/imu and /seat/cushion/imu:

- drift: samples received vs (elapsed time since the first sample's stamp) * rate, in %,
  and how far the last stamp lags the clock;
- lost: gaps in the stamp sequence (best-effort transport), per topic;
- CPU: the node process's user + system time over the measured span (/proc/<pid>/stat),
  as a share of one core;
- with --max-speed: realtime false with a huge speed_factor, i.e. the most samples per
  second the node can publish (each sample = 2 Imu + 1 JointState message).

    .venv/bin/python bench/bench_simulator_node.py [--seconds 60] [--rate 1000] [--max-speed]
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SIMULATOR = REPO / ".venv" / "bin" / "simulator"
os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402

CLK_TCK = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK  # utime + stime


class Probe:
    def __init__(self, context) -> None:
        self.node = rclpy.create_node("bench_probe", context=context)
        qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.lock = threading.Lock()
        self.stamps = {"floor": [], "cushion": []}  # (stamp ns, receipt ns)
        self.published: list[tuple[float, int]] = []  # (monotonic s, samples_published)
        for key in self.stamps:
            self.node.create_subscription(Imu, f"/seat/{key}/imu", self._cb(key), qos)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._diag, 10)

    def _diag(self, msg):
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            if status.name == "/seat/simulator: simulator" and "samples_published" in values:
                with self.lock:
                    self.published.append((time.monotonic(), int(values["samples_published"])))

    def _cb(self, key):
        def cb(msg):
            ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            with self.lock:
                self.stamps[key].append((ns, time.time_ns()))

        return cb

    def snapshot(self):
        with self.lock:
            return {k: list(v) for k, v in self.stamps.items()}

    def clear(self):
        with self.lock:
            for v in self.stamps.values():
                v.clear()
            self.published.clear()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="measured span (default 60)")
    ap.add_argument("--rate", type=float, default=1000.0, help="node rate [Hz] (default 1000)")
    ap.add_argument("--warmup", type=float, default=3.0, help="discarded start [s]")
    ap.add_argument(
        "--max-speed",
        action="store_true",
        help="also measure the top publishing speed (realtime false)",
    )
    args = ap.parse_args()
    if not SIMULATOR.exists():
        print(f"bench: error: {SIMULATOR} missing (run tools/bootstrap.sh)", file=sys.stderr)
        return 1

    context = rclpy.Context()
    rclpy.init(context=context)
    probe = Probe(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(probe.node)
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    spinner = threading.Thread(target=spin)
    spinner.start()
    try:
        rt = measure(probe, args.rate, args.seconds, args.warmup, realtime=True)
        print(
            f"simulator at {args.rate:g} Hz for {rt['span_s']:.1f} s: received "
            f"{rt['count']} samples/topic (lost {rt['lost']}), elapsed*rate "
            f"{rt['expected']:.0f}: {rt['count_pct']:+.3f} % (the last batch is up to one "
            f"tick away); stamp->receipt latency mean {rt['lag_mean_ms']:.2f} ms, max "
            f"{rt['lag_max_ms']:.1f} ms, trend {rt['drift_ppm']:+.1f} ppm (drift); "
            f"CPU {rt['cpu_pct']:.1f} % of one core"
        )
        if args.max_speed:
            top = measure(probe, 2000.0, min(args.seconds, 10.0), args.warmup, realtime=False)
            print(
                f"simulator top speed (realtime false, 2000 Hz): {top['rate_sps']:.0f} "
                f"samples/s published = {3 * top['rate_sps']:.0f} messages/s, CPU "
                f"{top['cpu_pct']:.1f} % of one core (one Python subscriber received "
                f"{top['received_sps']:.0f} samples/s)"
            )
    finally:
        stop.set()
        spinner.join()
        executor.shutdown()
        probe.node.destroy_node()
        rclpy.try_shutdown(context=context)
    return 0


def measure(probe: Probe, rate: float, seconds: float, warmup: float, realtime: bool) -> dict:
    cmd = [str(SIMULATOR), "--ros-args", "-p", "excitation:=sine", "-p", f"rate:={rate}"]
    if not realtime:
        cmd += ["-p", "realtime:=false", "-p", "speed_factor:=1000.0"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60.0
        while not probe.snapshot()["floor"]:
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"simulator did not publish: {proc.stderr.read().strip()}")
            time.sleep(0.05)
        time.sleep(warmup)
        probe.clear()
        while not probe.snapshot()["floor"]:
            time.sleep(0.001)
        cpu0, wall0 = cpu_seconds(proc.pid), time.monotonic()
        time.sleep(seconds)
        cpu1, wall1 = cpu_seconds(proc.pid), time.monotonic()
        now_ns = time.time_ns()
        got = probe.snapshot()
        with probe.lock:
            published = list(probe.published)
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    rec = np.array(got["floor"], dtype=np.int64)
    floor, receipt = rec[:, 0], rec[:, 1]
    period = 1e9 / rate
    lost = {
        k: int(np.sum(np.rint(np.diff(np.array(v)[:, 0]) / period) - 1)) for k, v in got.items()
    }
    out = {
        "count": len(floor),
        "lost": lost,
        "cpu_pct": 100.0 * (cpu1 - cpu0) / (wall1 - wall0),
    }
    if realtime:
        span_s = (now_ns - floor[0]) / 1e9
        out["span_s"] = span_s
        out["expected"] = span_s * rate
        out["count_pct"] = 100.0 * (len(floor) + lost["floor"] - out["expected"]) / out["expected"]
        # drift: the trend of the stamp -> receipt latency (a line through every sample; the
        # batching sawtooth of one tick averages out)
        lag_ms = (receipt - floor) / 1e6
        slope, _ = np.polyfit((receipt - receipt[0]) / 1e9, lag_ms, 1)
        out["lag_mean_ms"], out["lag_max_ms"] = float(np.mean(lag_ms)), float(np.max(lag_ms))
        out["drift_ppm"] = slope * 1e3  # ms per s -> ppm
        out["lag_ms"] = (now_ns - floor[-1]) / 1e6
    else:  # the node's own count (diagnostics), not what one Python subscriber keeps up with
        (t0, n0), (t1, n1) = published[0], published[-1]
        out["rate_sps"] = (n1 - n0) / (t1 - t0)
        out["received_sps"] = len(floor) / (wall1 - wall0)
    return out


if __name__ == "__main__":
    sys.exit(main())
