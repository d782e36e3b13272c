"""The suite across two machines: simulator and analyzer in two Linux network namespaces
joined by a veth pair, talking DDS over it. No mocks.

Namespace A ("the seat ECU") runs the `simulator` (random excitation, faster than real time,
publishing /clock) and a listener for the analyzer's results; namespace B ("the monitoring
computer") runs the `analyzer` with use_sim_time. Each namespace has only `lo` and its veth
end, addressed in the test subnet 10.213.0.0/24 that exists only inside them (no default
route; nothing can leave the pair). So:

- Imu samples and /clock go A -> B (the analyzer's timers run on /clock: no /clock in B,
  no results), and /seat/transmissibility/peak goes B -> A;
- discovery is the stock Jazzy behaviour with ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET: SPDP
  multicast (239.255.0.1) on the veth, no static peers, no XML profile;
- FASTDDS_BUILTIN_TRANSPORTS=UDPv4: two namespaces on one host still share /dev/shm, which
  two computers never do; UDP only makes the pair behave like two machines (and leaves no
  Fast DDS shared-memory segments behind);
- the veth byte counters show the streams on the wire, and with the link down nothing
  arrives while both nodes keep running; with it up again the results come back.

Needs root (CAP_SYS_ADMIN, CAP_NET_ADMIN) and iproute2; skipped with the reason where
namespaces cannot be made. A dedicated ROS_DOMAIN_ID; conftest.py's LOCALHOST setting is
replaced by SUBNET for the processes inside the namespaces only.
"""

import contextlib
import json
import math
import os
import secrets
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest
from waiting import holds_within, wait_quiet

from seat_sim import model
from seat_sim.params import SeatParams

pytestmark = pytest.mark.slow

BIN = Path(__file__).resolve().parents[1] / ".venv" / "bin"
SIMULATOR, ANALYZER, PYTHON = (str(BIN / name) for name in ("simulator", "analyzer", "python"))
RATE, SPEED = 100.0, 5.0  # 2 x 500 Imu messages/s: room beside other load
QUEUE = 2500  # 5 s of each stream held for resending (below)
# The measured streams reliable, as the demo makes them: the subject is discovery and the
# results across the link; a loaded machine drops best-effort UDP samples, each drop breaks
# a Welch segment (a best-effort run under load saw the peak stop updating).


def reliable(end: str, *policies: tuple[str, object]) -> list[str]:
    """`-p qos_overrides.<topic>.<end>.<policy>:=<value>` for both measured streams."""
    return [
        arg
        for topic in ("/seat/floor/imu", "/seat/cushion/imu")
        for policy, value in (("reliability", "reliable"), *policies)
        for arg in ("-p", f"qos_overrides.{topic}.{end}.{policy}:={value}")
    ]


PREFIX = "10.213.0"  # link-local to the veth pair: no route in or out of the namespaces
VETH_A, VETH_B = "seatvib_a", "seatvib_b"  # names inside the namespaces only
DOMAIN_ID = str(120 + os.getpid() % 100)  # not conftest.py's 1..100
FIRST_RESULT_TIMEOUT = 60.0

LISTENER = r"""
import sys
import time
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import ExternalShutdownException
from std_msgs.msg import Float64

rclpy.init()
node = rclpy.create_node("seatvib_remote_listener")
said = {}


def report(name):
    return lambda msg: print(name, repr(msg.data), flush=True)


def on_diagnostics(msg):  # each new status of a node, to the log (a failure's report)
    for s in msg.status:
        keep = ("samples", "gaps", "missing_samples_floor", "segments")
        values = {kv.key: kv.value for kv in s.values if kv.key in keep}
        level = s.level[0] if isinstance(s.level, bytes) else int(s.level)
        text = f"{level} {s.message} {values}"
        if said.get(s.name, ("",))[0] != s.message:
            print(f"{time.monotonic():.1f} {s.name}: {text}", file=sys.stderr, flush=True)
        said[s.name] = (s.message,)


for name in ("peak", "resonance_frequency"):
    node.create_subscription(Float64, "/seat/transmissibility/" + name, report(name), 10)
node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
try:
    rclpy.spin(node)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
"""


def ip(*args, check=True):
    result = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=20)
    if check and result.returncode != 0:
        raise RuntimeError(f"ip {' '.join(args)}: {result.stderr.strip()}")
    return result


def dds_env():
    """The environment of the nodes inside the namespaces: multicast discovery on the
    subnet, this test's domain, UDP only (see the module docstring).
    """
    env = dict(os.environ)
    for key in (
        "ROS_STATIC_PEERS",
        "ROS_LOCALHOST_ONLY",
        "ROS_DISCOVERY_SERVER",
        "FASTRTPS_DEFAULT_PROFILES_FILE",
        "FASTDDS_DEFAULT_PROFILES_FILE",
        "RMW_FASTRTPS_USE_QOS_FROM_XML",
    ):
        env.pop(key, None)
    env.update(
        ROS_DOMAIN_ID=DOMAIN_ID,
        ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET",
        RMW_IMPLEMENTATION="rmw_fastrtps_cpp",
        FASTDDS_BUILTIN_TRANSPORTS="UDPv4",
        PYTHONUNBUFFERED="1",
    )
    return env


class Remote:
    """A process inside a namespace (`ip netns exec` execs it: same pid). With lines=True
    its stdout lines "<name> <float>" are collected with their arrival time.
    """

    def __init__(self, name, ns, argv, lines=False):
        self.name = name
        self.log = tempfile.TemporaryFile(mode="w+")
        self.lock = threading.Lock()
        self.values = []  # (arrival monotonic time, name, value)
        self.proc = subprocess.Popen(
            ["ip", "netns", "exec", ns, *argv],
            env=dds_env(),
            text=True,
            stdout=subprocess.PIPE if lines else self.log,
            stderr=self.log,
        )
        self._reader = None
        if lines:
            self._reader = threading.Thread(target=self._read, daemon=True)
            self._reader.start()

    def _read(self):
        for line in self.proc.stdout:
            now = time.monotonic()
            name, _, value = line.strip().partition(" ")
            try:
                entry = (now, name, float(value))
            except ValueError:
                continue
            with self.lock:
                self.values.append(entry)

    def series(self, name):
        with self.lock:
            return [(t, v) for t, n, v in self.values if n == name]

    def wait_for(self, predicate, timeout):
        """True once predicate(self) holds; False after `timeout` s or the process's end."""
        done = holds_within(lambda: predicate(self) or self.proc.poll() is not None, timeout)
        return bool(done) and predicate(self)

    def stop(self):
        """SIGINT (a clean rclpy shutdown), then SIGKILL; returns the process's log."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if self._reader is not None:
            self._reader.join(timeout=5)
        self.log.seek(0)
        text = self.log.read()
        self.log.close()
        return text


class Link:
    """Two namespaces a, b joined by a veth pair (VETH_A in a, VETH_B in b)."""

    def __init__(self, a, b):
        self.a, self.b = a, b
        self.remotes = []
        self.logs = {}

    def start(self, ns, name, argv, lines=False):
        remote = Remote(name, ns, argv, lines)
        self.remotes.append(remote)
        return remote

    def stop_all(self):
        for remote in reversed(self.remotes):
            if remote.name not in self.logs:
                self.logs[remote.name] = remote.stop()

    def report(self):
        self.stop_all()
        return "\n".join(f"--- {name} ---\n{text[-3000:]}" for name, text in self.logs.items())

    def counters(self, ns, dev):
        """(rx bytes, tx bytes) of a veth end."""
        stats = json.loads(ip("-n", ns, "-s", "-j", "link", "show", "dev", dev).stdout)[0]
        stats = stats.get("stats64") or stats["stats"]
        return stats["rx"]["bytes"], stats["tx"]["bytes"]

    def set_up(self, ns, dev, up):
        ip("-n", ns, "link", "set", "dev", dev, "up" if up else "down")
        if up:  # a link going down drops its routes; the prefix route comes back by itself
            ip("-n", ns, "route", "replace", "224.0.0.0/4", "dev", dev)


@pytest.fixture
def link():
    if not sys.platform.startswith("linux"):
        pytest.skip("network namespaces are Linux only")
    if shutil.which("ip") is None:
        pytest.skip(
            "iproute2 is not installed (no `ip` on PATH): cannot make network "
            "namespaces; apt-get install iproute2"
        )
    tag = f"{os.getpid()}_{secrets.token_hex(2)}"
    a, b = f"seatvib_a_{tag}", f"seatvib_b_{tag}"
    made = []
    net = Link(a, b)
    try:
        for ns in (a, b):
            result = ip("netns", "add", ns, check=False)
            if result.returncode != 0:
                pytest.skip(
                    f"cannot make network namespaces here (`ip netns add {ns}` "
                    f"failed: {result.stderr.strip()}); needs root with "
                    "CAP_SYS_ADMIN"
                )
            made.append(ns)
        result = ip(
            "link",
            "add",
            VETH_A,
            "netns",
            a,
            "type",
            "veth",
            "peer",
            "name",
            VETH_B,
            "netns",
            b,
            check=False,
        )
        if result.returncode != 0:
            pytest.skip(f"cannot make a veth pair here: {result.stderr.strip()}")
        for ns, dev, host in ((a, VETH_A, 1), (b, VETH_B, 2)):
            ip("-n", ns, "link", "set", "dev", "lo", "up")
            ip("-n", ns, "addr", "add", f"{PREFIX}.{host}/24", "dev", dev)
            net.set_up(ns, dev, True)  # and the multicast route for SPDP discovery
        yield net
    finally:
        net.stop_all()
        for ns in made:  # anything still inside (started by this test only), then the ns
            for pid in ip("netns", "pids", ns, check=False).stdout.split():
                with contextlib.suppress(ProcessLookupError):
                    os.kill(int(pid), signal.SIGKILL)
            ip("netns", "del", ns, check=False)  # removes the veth pair with it


def distinct(series):
    """The values of a latched-and-republished series, each run of repeats once."""
    out = []
    for _, v in series:
        if not out or v != out[-1]:
            out.append(v)
    return out


def test_analysis_crosses_a_veth_link_between_two_namespaces(link):
    f_exact, tr_exact = model.resonance(SeatParams(friction="equivalent"))
    a0, b0 = link.counters(link.a, VETH_A), link.counters(link.b, VETH_B)
    t0 = time.monotonic()
    sim = link.start(
        link.a,
        "simulator",
        [
            SIMULATOR,
            "--ros-args",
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
            *reliable("publisher", ("depth", QUEUE)),
        ],
    )
    analyzer = link.start(
        link.b,
        "analyzer",
        [ANALYZER, "--ros-args", "-p", "use_sim_time:=true", "-p", "resolution_hz:=0.2"]
        + ["-p", f"qos_depth:={QUEUE}"]
        + reliable("subscription"),
    )
    listener = link.start(link.a, "listener", [PYTHON, "-c", LISTENER], lines=True)

    def finite_peak(r):
        return any(math.isfinite(v) for _, v in r.series("peak"))

    assert listener.wait_for(finite_peak, FIRST_RESULT_TIMEOUT), (
        f"no peak transmissibility reached namespace A in {FIRST_RESULT_TIMEOUT} s\n{link.report()}"
    )
    first = next(t for t, v in listener.series("peak") if math.isfinite(v)) - t0

    # ~8 analysis updates (Welch segments of 5 s, half overlapped: ~20 s of seat data, 4 s
    # of the clock at 5x; a loaded machine slows the simulator down to its own pace)
    assert listener.wait_for(lambda r: len(distinct(r.series("peak"))) >= 8, 90.0), (
        f"the peak stopped updating: {distinct(listener.series('peak'))}\n{link.report()}"
    )
    peak = listener.series("peak")[-1][1]
    resonance = listener.series("resonance_frequency")[-1][1]
    assert peak == pytest.approx(tr_exact, rel=0.10)
    # the broad peak's frequency scatters by +-0.25 Hz after ~20 s at 0.2 Hz resolution
    # (its accuracy is test_analyzer_node.py's job): here, it is the seat's resonance
    assert resonance == pytest.approx(f_exact, rel=0.30)

    # the streams were on the wire: Imu and /clock A -> B, results and discovery B -> A
    a1, b1 = link.counters(link.a, VETH_A), link.counters(link.b, VETH_B)
    elapsed = time.monotonic() - t0
    a_rx, a_tx = a1[0] - a0[0], a1[1] - a0[1]
    b_rx, b_tx = b1[0] - b0[0], b1[1] - b0[1]
    assert a_tx > 1_000_000, (a_tx, b_rx)
    assert b_rx == pytest.approx(a_tx, rel=0.05)  # one wire: what A sent, B received
    assert a_rx > 10_000 and a_rx == pytest.approx(b_tx, rel=0.05), (a_rx, b_tx)

    # link down: both nodes keep running, nothing arrives; link up: the results come back
    link.set_up(link.a, VETH_A, False)
    wait_quiet(lambda: len(listener.series("peak")), 0.5, 10.0, "results on their way to stop")
    n_before = len(listener.series("peak"))
    down0 = link.counters(link.a, VETH_A)
    time.sleep(3.0)  # the subject: nothing crosses a link that is down
    silent = listener.series("peak")[n_before:]
    down1 = link.counters(link.a, VETH_A)
    assert sim.proc.poll() is None and analyzer.proc.poll() is None, link.report()
    assert not silent, f"{len(silent)} results arrived with the link down"
    assert down1 == down0
    link.set_up(link.a, VETH_A, True)
    n_up = len(listener.series("peak"))
    t_up = time.monotonic()
    assert listener.wait_for(lambda r: len(r.series("peak")) > n_up, 20.0), (
        f"no results after the link came back\n{link.report()}"
    )
    back = time.monotonic() - t_up

    print(
        f"\nacross the veth: first peak {first:.2f} s after start, peak {peak:.4f} "
        f"(exact {tr_exact:.4f}), resonance {resonance:.3f} Hz (exact {f_exact:.3f}); "
        f"A->B {a_tx / 1e6:.2f} MB, B->A {a_rx / 1e3:.1f} kB in {elapsed:.1f} s; "
        f"link down 3 s: 0 results, 0 bytes; back {back:.2f} s after link up"
    )

    link.stop_all()
    logs = link.logs
    assert sim.proc.returncode == 0, logs["simulator"]
    assert analyzer.proc.returncode == 0, logs["analyzer"]
