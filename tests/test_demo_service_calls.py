"""The demo's service calls ask again when an answer does not come (lost DDS replies)."""

import threading
import time

import pytest
import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from std_srvs.srv import Trigger

from seat_bringup import demo

pytestmark = pytest.mark.ros


class SlowFirstAnswer:
    """A /seat/simulator/reset server that answers its first request only after `delay_s`."""

    def __init__(self, delay_s):
        self.node = rclpy.create_node("simulator", namespace=demo.NS)
        self.requests = 0
        self.answered = threading.Semaphore(0)
        self.delay_s = delay_s
        self.node.create_service(
            Trigger, "~/reset", self._on_reset, callback_group=ReentrantCallbackGroup()
        )

    def _on_reset(self, request, response):
        self.requests += 1
        if self.requests == 1:
            time.sleep(self.delay_s)  # the subject: an answer that comes late
        response.success, response.message = True, f"request {self.requests}"
        self.answered.release()
        return response

    def close(self, executor, answers):
        for _ in range(answers):  # the slow first answer is still being made
            assert self.answered.acquire(timeout=20)
        assert executor.shutdown(timeout_sec=15)  # waits for the callbacks still running
        self.node.destroy_node()


@pytest.fixture
def ros():
    rclpy.init()
    yield
    rclpy.try_shutdown()


def run_server(server):
    executor = MultiThreadedExecutor(num_threads=2)
    executor.add_node(server.node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    return executor, thread


def test_a_retryable_call_asks_again_and_takes_the_first_answer(ros, tmp_path):
    server = SlowFirstAnswer(delay_s=12.0)
    executor, _thread = run_server(server)
    monitor = demo.Monitor()
    try:
        t0 = time.monotonic()
        message = demo.call(monitor, demo.Processes(tmp_path), "sim_reset", 30.0)
        elapsed = time.monotonic() - t0
        assert message == "request 2"
        assert server.requests == 2
        assert demo.RETRYABLE["sim_reset"] <= elapsed < 12.0
    finally:
        server.close(executor, server.requests)
        monitor.destroy_node()


def test_a_call_without_answer_fails_with_one_line_naming_the_service(ros, tmp_path):
    (tmp_path / "simulator.log").write_text("[INFO] started\n[ERROR] something went wrong\n")
    server = SlowFirstAnswer(delay_s=4.0)
    executor, _thread = run_server(server)
    monitor = demo.Monitor()
    try:
        with pytest.raises(demo.DemoError) as err:
            demo.call(monitor, demo.Processes(tmp_path), "sim_reset", 3.0)
        text = str(err.value)
        assert "'/seat/simulator/reset' did not answer in time (waited 3 s, 1 request)" in text
        assert "something went wrong" in text and "\n" not in text
    finally:
        server.close(executor, server.requests)
        monitor.destroy_node()
