"""The fleet's engine: one task per bag (per_bag.analyze_one) on a dask.distributed Client
(seat_common.dask_cluster: an embedded LocalCluster or an existing cluster). Rows come back
in bag order whatever finishes first, so the table is the same on every engine.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from seat_common.cli import error_line

from .per_bag import analyze_one


def worker_count(client) -> int:
    return len(client.scheduler_info().get("workers", {}))


def _failed_row(exc: BaseException) -> dict:
    what = f"{type(exc).__name__}: {error_line(exc)}" if error_line(exc) else type(exc).__name__
    return {
        "error": f"the task failed on the cluster: {what}",
        "status": "ERROR",
        "start_ns": None,
        "size_bytes": None,
        "custom_data": None,
    }


def run(
    client,
    bags: Sequence[Path],
    settings: dict,
    topics: dict,
    on_done: Callable[[int, int], None] | None = None,
) -> list[dict]:
    """The per-bag rows (per_bag.analyze_one) of ``bags`` in their order; a task that fails
    on the cluster (a worker lost, a module missing there) is that bag's error row.
    ``on_done(done, total)`` after each bag.
    """
    from distributed import as_completed

    paths = [str(Path(b).resolve()) for b in bags]  # workers may run elsewhere
    futures = client.map(analyze_one, paths, settings=settings, topics=topics, pure=False)
    index = {f.key: i for i, f in enumerate(futures)}
    rows: dict[int, dict] = {}  # every future completes once: all indices are filled
    for done, future in enumerate(as_completed(futures, loop=client.loop), 1):
        try:
            rows[index[future.key]] = future.result()
        except Exception as exc:
            rows[index[future.key]] = _failed_row(exc)
        if on_done is not None:
            on_done(done, len(futures))
    return [rows[i] for i in range(len(futures))]


class Progress:
    """A progress bar over bags on stderr: redrawn in place on a terminal, a line per tenth
    elsewhere (logs).
    """

    def __init__(self, prog: str, enabled: bool = True, stream=None) -> None:
        self.prog, self.enabled = prog, enabled
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.monotonic()
        self._last_tenth = -1

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        elapsed = time.monotonic() - self.t0
        text = f"{self.prog}: {done}/{total} bags, {elapsed:.1f} s"
        if self.tty:
            width = 30
            filled = width * done // max(total, 1)
            bar = "#" * filled + "-" * (width - filled)
            end = "\n" if done == total else ""
            print(
                f"\r{self.prog}: [{bar}] {done}/{total} bags, {elapsed:.1f} s",
                end=end,
                file=self.stream,
                flush=True,
            )
            return
        tenth = 10 * done // max(total, 1)
        if tenth != self._last_tenth:
            self._last_tenth = tenth
            print(text, file=self.stream, flush=True)
