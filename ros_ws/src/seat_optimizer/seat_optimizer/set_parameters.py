"""Setting double parameters of another node through its `set_parameters` service
(rcl_interfaces/srv/SetParameters), as the optimizer's `apply` pushes a design.
"""

from __future__ import annotations

import threading
import time

from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node

RETRY_S = 2.0  # a request is sent again after this long without an answer


class ParameterPusher:
    """One SetParameters client per service, created on first use in `callback_group` (a
    reentrant group: the answer is completed by another executor thread).
    """

    def __init__(self, node: Node, callback_group) -> None:
        self._node = node
        self._group = callback_group
        self._clients: dict[str, object] = {}

    def _client(self, service: str):
        client = self._clients.get(service)
        if client is None:
            client = self._node.create_client(SetParameters, service, callback_group=self._group)
            self._clients[service] = client
        return client

    def _request_until(self, client, request, deadline: float):
        """Send a request, again every RETRY_S without an answer, until the deadline.

        Setting the same parameters twice has the same effect as once, and DDS may drop a
        reply when the server has not yet matched this (new) client's reader.
        """
        while True:
            done = threading.Event()
            future = client.call_async(request)
            future.add_done_callback(lambda _f, ev=done: ev.set())
            remaining = deadline - time.monotonic()
            if done.wait(max(0.0, min(RETRY_S, remaining))):
                return future.result()
            client.remove_pending_request(future)
            if remaining <= RETRY_S or not self._node.context.ok():
                return None
            self._node.get_logger().warning(
                f"apply: no answer from {client.srv_name} in {RETRY_S:g} s: asking again"
            )

    def push(self, service: str, values: dict[str, float], timeout_s: float) -> tuple[bool, str]:
        """Set `values` (name -> double) in one request: (True, "") if the node accepted
        every one, else (False, the reason: not available, no answer, its refusals).
        """
        client = self._client(service)
        deadline = time.monotonic() + timeout_s
        while not client.service_is_ready():
            if time.monotonic() >= deadline or not self._node.context.ok():
                return False, f"{service} is not available (waited {timeout_s:g} s)"
            time.sleep(0.02)
        req = SetParameters.Request()
        req.parameters = [
            ParameterMsg(
                name=name,
                value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value),
            )
            for name, value in values.items()
        ]
        answer = self._request_until(client, req, deadline)
        if answer is None:
            return False, f"{service} did not answer within {timeout_s:g} s"
        if len(answer.results) != len(values):
            return False, f"{service} gave an unexpected answer"
        refused = [
            f"{name}: {r.reason or 'refused'}"
            for name, r in zip(values, answer.results)
            if not r.successful
        ]
        if refused:
            text = ", ".join(f"{k}={v:.6g}" for k, v in values.items())
            return False, (
                f"{service} refused {len(refused)} of {len(values)} "
                f"parameters ({text}): " + "; ".join(refused)
            )
        return True, ""
