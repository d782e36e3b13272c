"""play_bag timing accuracy at 1 kHz.

Writes a 1 kHz sensor_msgs/Imu bag (header stamp = record time), plays it with the real
`play_bag` executable (a subprocess) while a subscriber in this process timestamps every
arrival, and prints the median and p95 of |publish - recorded| in ms, two ways:
  player   the player's own report (--timing-json): publish time - due time
  arrival  at a subscriber in this process: DDS reception time (MessageInfo
           received_timestamp) - recorded time, minus the median offset (the constant
           transport latency drops out; what is left is the timing jitter)

    .venv/bin/python bench/bench_play_bag.py [--seconds 10] [--rate-hz 1000]

DDS is kept private (own ROS_DOMAIN_ID, localhost discovery).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 80))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import numpy as np

REPO = Path(__file__).resolve().parents[1]
PLAY_BAG = REPO / ".venv" / "bin" / "play_bag"
TOPIC = "/bench/imu"


def write_bag(path: Path, seconds: float, rate_hz: float) -> int:
    from seat_common import bag as bag_io

    n = int(seconds * rate_hz)
    t0 = 1_700_000_000 * 1_000_000_000
    stamps = t0 + np.round(np.arange(n) * 1e9 / rate_hz).astype(np.int64)
    with bag_io.BagWriter(path, compression="zstd") as bag:
        bag.write_imu_series(
            TOPIC,
            stamps,
            np.sin(np.arange(n) / 50.0),
            "bench_imu",
            qos=bag_io.sensor_data_qos(1000),
        )
    return n


def measure(bag: Path, n: int, timing_json: Path, extra=()) -> dict:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Imu

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("bench_play_bag_probe", context=ctx)
    arrivals: list[tuple[int, int]] = []

    def on_imu(msg: Imu, info) -> None:  # DDS reception time: executor backlog excluded
        arrivals.append(
            (
                info["received_timestamp"],
                msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec,
            )
        )

    node.create_subscription(
        Imu, TOPIC, on_imu, QoSProfile(depth=5000, reliability=ReliabilityPolicy.BEST_EFFORT)
    )
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        done = subprocess.run(
            [
                str(PLAY_BAG),
                str(bag),
                "--wait-for-subscribers",
                "10",
                "--timing-json",
                str(timing_json),
                "--quiet",
                *extra,
            ],
            capture_output=True,
            text=True,
            timeout=120,
        )
        if done.returncode != 0:
            raise SystemExit(f"play_bag failed: {done.stderr.strip()}")
        time.sleep(0.3)
    finally:
        stop.set()
        thread.join()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    report = json.loads(timing_json.read_text())
    arr = np.array(arrivals, dtype=np.int64)
    out = {
        "sent": n,
        "received": int(arr.shape[0]),
        "player_median_ms": report["median_ms"],
        "player_p95_ms": report["p95_ms"],
        "player_max_ms": report["max_ms"],
    }
    if arr.shape[0] > 10:
        offset = arr[:, 0] - arr[:, 1]
        err = np.abs(offset - np.median(offset)) / 1e6
        out.update(
            {
                "arrival_median_ms": float(np.median(err)),
                "arrival_p95_ms": float(np.percentile(err, 95)),
                "arrival_max_ms": float(err.max()),
            }
        )
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--rate-hz", type=float, default=1000.0)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "bench_1khz"
        n = write_bag(bag, args.seconds, args.rate_hz)
        r = measure(bag, n, Path(tmp) / "timing.json")
    print(
        f"play_bag at {args.rate_hz:g} Hz, {args.seconds:g} s ({r['sent']} messages, "
        f"{r['received']} received)"
    )
    print(
        f"  player  |publish - due|          median {r['player_median_ms']:.3f} ms, "
        f"p95 {r['player_p95_ms']:.3f} ms, max {r['player_max_ms']:.3f} ms"
    )
    if "arrival_median_ms" in r:
        print(
            f"  arrival |arrival - recorded| (offset removed) median "
            f"{r['arrival_median_ms']:.3f} ms, p95 {r['arrival_p95_ms']:.3f} ms, max "
            f"{r['arrival_max_ms']:.3f} ms"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
