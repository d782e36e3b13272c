"""A node spun in a background thread: the test probes, the record/play graph, the optimizer
probe and the analyzer bench listener (bench/ imports it from here).
"""

import threading

import rclpy
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor


class BackgroundNode:
    """A node in a context of its own, spun in a thread: add subscriptions/clients to
    `node`, then start(); close() stops the thread and shuts the context down.

    spin_period_s: the executor's wait timeout (how soon a stop is noticed);
    threads: 1 = SingleThreadedExecutor, more = MultiThreadedExecutor (callbacks that wait on
    service answers need one); daemon: the thread does not keep the interpreter alive.
    """

    def __init__(
        self, name: str, *, spin_period_s: float = 0.05, threads: int = 1, daemon: bool = False
    ) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = (
            SingleThreadedExecutor(context=self.context)
            if threads == 1
            else MultiThreadedExecutor(num_threads=threads, context=self.context)
        )
        self.executor.add_node(self.node)
        self._spin_period_s = spin_period_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=daemon)

    def start(self) -> None:
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=self._spin_period_s)

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
