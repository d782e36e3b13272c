"""The suite's one way to a dask.distributed Client (no rclpy): an existing cluster by its
scheduler address (`--scheduler tcp://host:8786`), or a LocalCluster started here.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from contextlib import contextmanager

from .cli import CliError, error_line

CONNECT_TIMEOUT_S = 20.0


def connect(address: str, timeout_s: float | None = None, workers: int = 1):
    """A Client of the scheduler at ``address`` once it has ``workers`` workers; CliError
    (one line) when it cannot be reached or has none within ``timeout_s`` (default
    CONNECT_TIMEOUT_S).
    """
    from distributed import Client

    timeout_s = CONNECT_TIMEOUT_S if timeout_s is None else timeout_s
    try:
        client = Client(address, timeout=timeout_s, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise CliError(
            f"cannot connect to the Dask scheduler '{address}': {error_line(exc)}"
        ) from None
    try:
        client.wait_for_workers(workers, timeout=timeout_s)
    except TimeoutError:
        client.close()
        raise CliError(
            f"the Dask scheduler '{address}' has no workers (start them with: "
            f"dask worker {address})"
        ) from None
    return client


@contextmanager
def dask_client(
    scheduler: str | None, workers: int = 1, processes: bool = True
) -> Iterator[object]:
    """A Client on ``scheduler``, else on a LocalCluster of ``workers`` single-threaded
    worker processes (threads of this process with ``processes=False``; no dashboard,
    random ports) that is closed on exit.
    """
    if scheduler:
        client = connect(scheduler)
        try:
            yield client
        finally:
            client.close()
        return
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=processes,
        dashboard_address=":0",  # its HTTP endpoints on a free port (no bokeh dashboard)
        scheduler_port=0,
        silence_logs=logging.ERROR,
    )
    try:
        with Client(cluster, set_as_default=False) as client:
            yield client
    finally:
        cluster.close()
