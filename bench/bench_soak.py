"""Soak: simulator + analyzer + record_bag at 1 kHz for a long run (issue 12).

The three installed executables run as their own processes (own DDS domain, localhost):
the simulator (random excitation, real time, --rate Hz), the analyzer on its floor and
cushion topics, and record_bag recording both. A listener in this process keeps the latest
/diagnostics of the simulator and the analyzer; /proc/<pid>/status gives each process's RSS
every --rss-period s.

At the end the simulator is stopped (~/stop), the counts settle, record_bag is interrupted
(SIGINT: it closes the bag) and the bag is read back with the mcap library (an independent
reader). Reported, per topic: samples the simulator published, the analyzer received (and
the samples its stamps show missing), the recorder received and wrote, the bag holds; per
process the RSS at start and end and its slope over the run after the first fifth (linear
fit, MB per hour). Exit 1 if any sample was lost or the recorder wrote less than it received.

    .venv/bin/python bench/bench_soak.py [--duration 1800] [--rate 1000] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = REPO / ".venv" / "bin"
sys.path.insert(0, str(REPO / "tests"))  # background_node.BackgroundNode, shared with the tests
os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import numpy as np  # noqa: E402
from background_node import BackgroundNode  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

TOPICS = {"floor": "/seat/floor/imu", "seat": "/seat/cushion/imu"}
STATUSES = {"/seat/simulator: simulator": "simulator", "/seat/analyzer: analyzer": "analyzer"}


class Listener(BackgroundNode):
    """The latest diagnostics (level, message, values) of the simulator and the analyzer."""

    def __init__(self) -> None:
        super().__init__("soak_listener")
        self.lock = threading.Lock()
        self.diag: dict[str, tuple] = {}
        self.warnings: dict[str, set] = {"simulator": set(), "analyzer": set()}
        self.collect = False  # note the non-OK statuses (from the start to the stop)
        self.t0 = time.monotonic()
        self.loss_times: list[tuple[float, int]] = []  # (run time s, missing floor samples)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 50)
        self.start()

    def _on_diag(self, msg) -> None:
        with self.lock:
            for s in msg.status:
                who = STATUSES.get(s.name)
                if who:
                    level = s.level[0] if isinstance(s.level, bytes) else int(s.level)
                    values = {kv.key: kv.value for kv in s.values}
                    self.diag[who] = (level, s.message, values)
                    missing = int(values.get("missing_samples_floor", "0") or 0)
                    seen = self.loss_times[-1][1] if self.loss_times else 0
                    if self.collect and missing > seen and len(self.loss_times) < 50:
                        self.loss_times.append((round(time.monotonic() - self.t0, 1), missing))
                    if level != 0 and self.collect:  # one entry per kind of message
                        self.warnings[who].add(re.sub(r"[0-9.]+", "N", s.message)[:200])

    def values(self, who: str) -> dict:
        with self.lock:
            return dict(self.diag.get(who, (0, "", {}))[2])

    def subscribed(self, count: int) -> bool:
        """Whether every measured topic has at least `count` subscribers in the graph."""
        return all(self.node.count_subscribers(t) >= count for t in TOPICS.values())

    def trigger(self, service: str) -> str:
        """Call a Trigger service of the simulator (start, stop); its message."""
        client = self.node.create_client(Trigger, f"/seat/simulator/{service}")
        try:
            if not client.wait_for_service(timeout_sec=10.0):
                return f"no {service} service"
            future = client.call_async(Trigger.Request())
            deadline = time.monotonic() + 10.0
            while not future.done() and time.monotonic() < deadline:
                time.sleep(0.02)
            return future.result().message if future.done() else "no answer"
        finally:
            self.node.destroy_client(client)


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def slope_mb_per_h(samples: list[tuple[float, float]]) -> float:
    """Least-squares RSS slope after the first fifth of the run (start-up allocations)."""
    t = np.array([s[0] for s in samples])
    m = np.array([s[1] for s in samples])
    keep = t >= t[0] + 0.2 * (t[-1] - t[0])
    if np.count_nonzero(keep) < 3:
        return float("nan")
    return float(np.polyfit(t[keep], m[keep], 1)[0] * 3600.0)


def settle(count, quiet_s: float = 3.0, timeout_s: float = 60.0) -> None:
    """Until count() has not changed for quiet_s (what was in flight has arrived)."""
    last, since, deadline = count(), time.monotonic(), time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        time.sleep(0.2)
        now = count()
        if now != last:
            last, since = now, time.monotonic()
        elif time.monotonic() - since >= quiet_s:
            return


def bag_counts(bag: Path) -> dict[str, int]:
    """Messages per topic in the bag's MCAP files, read with the mcap library."""
    from mcap.reader import make_reader

    counts: dict[str, int] = {}
    for f in sorted(bag.glob("*.mcap")):
        with open(f, "rb") as stream:
            for _, channel, _ in make_reader(stream).iter_messages():
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
    return counts


def start(name: str, args: list[str], logs: Path) -> subprocess.Popen:
    log = open(logs / f"{name}.log", "w")
    proc = subprocess.Popen([str(BIN / name), *args], stdout=log, stderr=subprocess.STDOUT)
    proc.log = log
    return proc


def stop(proc: subprocess.Popen, timeout_s: float = 30.0) -> int:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    proc.log.close()
    return proc.returncode


def run(args) -> dict:
    work = Path(tempfile.mkdtemp(prefix="bench_soak_"))
    bag = work / "bag"
    listener = Listener()
    procs = {
        "simulator": start(
            "simulator",
            ["--ros-args", "-p", f"rate:={args.rate}", "-p", "excitation:=random"]
            + ["-p", "autostart:=false"],  # started once the analyzer and recorder listen
            work,
        ),
        "analyzer": start("analyzer", [], work),
        "record_bag": start(
            "record_bag", [*TOPICS.values(), "-o", str(bag), "--compression", "zstd"], work
        ),
    }
    rss = {name: [] for name in procs}
    try:
        deadline = time.monotonic() + 60.0
        while not listener.subscribed(2):  # the analyzer and record_bag, on both topics
            if time.monotonic() > deadline or any(p.poll() is not None for p in procs.values()):
                raise SystemExit(f"bench_soak: the nodes did not come up (logs in {work})")
            time.sleep(0.1)
        listener.t0 = time.monotonic()
        started = listener.trigger("start")
        while listener.values("analyzer").get("received_floor", "0") == "0":
            if time.monotonic() > deadline or any(p.poll() is not None for p in procs.values()):
                raise SystemExit(f"bench_soak: the nodes did not come up (logs in {work})")
            time.sleep(0.1)
        listener.collect = True  # the statuses from the first sample on
        t0 = time.monotonic()
        print(f"bench_soak: running {args.duration:g} s at {args.rate:g} Hz (logs in {work})")
        next_sample = t0
        while time.monotonic() - t0 < args.duration:
            for name, p in procs.items():
                if p.poll() is not None:
                    raise SystemExit(f"bench_soak: {name} exited with {p.returncode}")
                rss[name].append((time.monotonic() - t0, rss_mb(p.pid)))
            next_sample += args.rss_period
            time.sleep(max(0.0, next_sample - time.monotonic()))
        listener.collect = False
        stopped = listener.trigger("stop")
        settle(lambda: listener.values("analyzer").get("received_floor"))
        settle(lambda: listener.values("simulator").get("samples_published"))
        sim, ana = listener.values("simulator"), listener.values("analyzer")
        rc_rec = stop(procs.pop("record_bag"))
        recorder_line = (work / "record_bag.log").read_text().strip().splitlines()[-1:]
        in_bag = bag_counts(bag)
    finally:
        for p in procs.values():
            stop(p)
        listener.close()
    published = int(sim.get("samples_published", -1))
    out = {
        "duration_s": args.duration,
        "rate_hz": args.rate,
        "simulator_start": started,
        "simulator_stop": stopped,
        "published": published,
        "simulator_backlog_skips": int(sim.get("backlog_skips", -1)),
        "analyzer": {
            s: {
                "received": int(ana.get(f"received_{s}", -1)),
                "missing_in_stamps": int(ana.get(f"missing_samples_{s}", -1)),
                "rejected": int(ana.get(f"rejected_nan_{s}", 0))
                + int(ana.get(f"rejected_late_{s}", 0)),
            }
            for s in TOPICS
        },
        "recorder": {"exit": rc_rec, "summary": recorder_line[0] if recorder_line else ""},
        "bag": {s: in_bag.get(t, 0) for s, t in TOPICS.items()},
        "rss_mb": {
            name: {
                "start": round(v[0][1], 1),
                "end": round(v[-1][1], 1),
                "slope_mb_per_h": round(slope_mb_per_h(v), 2),
            }
            for name, v in rss.items()
            if v
        },
        "non_ok_statuses": {k: sorted(v) for k, v in listener.warnings.items()},
        "analyzer_losses_at": listener.loss_times,  # (s after the start, floor samples missing)
        "load_average": list(os.getloadavg()),
        "work": str(work),
    }
    lost = {s: published - out["analyzer"][s]["received"] for s in TOPICS}
    out["lost_by_analyzer"] = lost
    out["lost_by_recorder"] = {s: published - out["bag"][s] for s in TOPICS}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=1800.0, help="run length [s]")
    ap.add_argument("--rate", type=float, default=1000.0, help="simulator rate [Hz]")
    ap.add_argument("--rss-period", type=float, default=5.0, help="RSS sampling period [s]")
    ap.add_argument("--json", help="also write the result here")
    args = ap.parse_args()
    if not (args.duration > 0 and args.rss_period > 0):
        print("bench_soak: error: --duration and --rss-period must be positive", file=sys.stderr)
        return 2
    out = run(args)
    text = json.dumps(out, indent=2)
    print(text)
    if args.json:
        Path(args.json).write_text(text + "\n")
    ok = all(v == 0 for v in out["lost_by_analyzer"].values()) and all(
        v == 0 for v in out["lost_by_recorder"].values()
    )
    print(f"bench_soak: {'no sample lost' if ok else 'samples LOST'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
