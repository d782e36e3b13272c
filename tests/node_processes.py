"""Node executables as subprocesses for the ROS tests (shared by the node test files)."""

import signal
import subprocess
import tempfile
import threading
import time

from background_node import BackgroundNode
from waiting import holds_within, wait_until


def start_node(executable, *ros_args):
    """Start `executable --ros-args ...`; its output goes to a temporary file."""
    log = tempfile.TemporaryFile(mode="w+")
    proc = subprocess.Popen(
        [str(executable), "--ros-args", *ros_args], stdout=log, stderr=log, text=True
    )
    proc.log = log
    return proc


def stop_node(proc, timeout=10):
    """SIGINT (a clean rclpy shutdown), then kill if needed; (exit code, output). Again on
    a stopped node (a failing test's message, then the fixture): the same answer.
    """
    if getattr(proc, "output", None) is not None:
        return proc.returncode, proc.output
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    proc.log.seek(0)
    proc.output = proc.log.read()
    proc.log.close()
    return proc.returncode, proc.output


def call_service(node, srv_type, name, request, timeout=30.0, resend_after=3.0):
    """Call a service from a node spun in another thread; the answer, or AssertionError.

    The request is sent again every `resend_after` s without an answer (DDS may drop a reply
    while the server has not yet matched a new client's reader); only for services where a
    repeated request has the same effect (reset, start, stop, set_parameters).
    """
    client = node.create_client(srv_type, name)
    try:
        assert client.wait_for_service(timeout_sec=timeout), f"no service {name}"
        deadline = time.monotonic() + timeout
        while True:
            future = client.call_async(request)
            wait = min(deadline, time.monotonic() + resend_after) - time.monotonic()
            if holds_within(future.done, wait, poll_s=0.01):
                return future.result()
            client.remove_pending_request(future)
            assert time.monotonic() < deadline, f"{name} did not answer in {timeout:g} s"
    finally:
        node.destroy_client(client)


class GraphProbe(BackgroundNode):
    """A node of its own context, spun in a thread, for the node tests: subclasses add
    subscriptions that record into `data` (under `lock`), then call `start()`.
    """

    def __init__(self, name: str, ns: str, data: dict):
        super().__init__(name)
        self.ns = ns
        self.lock = threading.Lock()
        self.data = data

    def _add(self, key, value):
        with self.lock:
            self.data[key].append(value)

    def clear(self):
        with self.lock:
            for value in self.data.values():
                value.clear()

    def snapshot(self) -> dict:
        with self.lock:
            return {k: (dict(v) if isinstance(v, dict) else list(v)) for k, v in self.data.items()}

    def wait_for(self, predicate, timeout=20.0) -> bool:
        """True as soon as predicate(snapshot) holds, False after `timeout` s."""
        return bool(holds_within(lambda: predicate(self.snapshot()), timeout))

    def wait_until(self, predicate, timeout, what):
        """predicate(snapshot)'s first truthy value; AssertionError naming `what` if none
        comes within `timeout` s.
        """
        return wait_until(lambda: predicate(self.snapshot()), timeout, what)

    def call(self, srv_type, name, request, timeout=30.0):
        return call_service(self.node, srv_type, name, request, timeout)

    def set_double(self, name, value, node):
        """Set one double parameter of `node` (in this probe's namespace); its result."""
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
        from rcl_interfaces.srv import SetParameters

        req = SetParameters.Request(
            parameters=[
                Parameter(
                    name=name,
                    value=ParameterValue(
                        type=ParameterType.PARAMETER_DOUBLE, double_value=float(value)
                    ),
                )
            ]
        )
        return self.call(SetParameters, f"{self.ns}/{node}/set_parameters", req).results[0]
