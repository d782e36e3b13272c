"""True-model evaluations through a `concurrent.futures.Executor`: in the calling process,
a process pool, or anything with the same `submit` whose futures have `done`, `result` and
`cancel` (a Dask ``distributed.Client``, or its ``get_executor()``). Results are placed by
design index, so every executor gives the same numbers; `cancel` is polled between
submissions and while waiting.
"""

from __future__ import annotations

import concurrent.futures
import concurrent.futures.process
import multiprocessing
import time
import warnings
from collections.abc import Callable

import numpy as np

from .blas import blas_setters
from .cancel import Cancel, OptimizationCancelled, check_cancel
from .problems import Problem

POLL_S = 0.05  # how often a wait for results polls `cancel`
DUCK_POLL_S = 0.005  # how often futures other than concurrent.futures ones are asked


def _wait_any(futures: list, timeout: float) -> list:
    """The finished futures, waiting up to `timeout` for the first one."""
    if all(isinstance(f, concurrent.futures.Future) for f in futures):
        done, _ = concurrent.futures.wait(
            futures, timeout=timeout, return_when=concurrent.futures.FIRST_COMPLETED
        )
        return list(done)
    deadline = time.monotonic() + timeout
    while True:
        done = [f for f in futures if f.done()]
        if done or time.monotonic() >= deadline:
            return done
        time.sleep(DUCK_POLL_S)


class InProcessExecutor(concurrent.futures.Executor):
    """Runs each call in the calling thread when it is submitted (a done Future)."""

    def submit(self, fn, /, *args, **kwargs) -> concurrent.futures.Future:
        future: concurrent.futures.Future = concurrent.futures.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:
            future.set_exception(exc)
        return future


def _init_worker(initializer: Callable[[], None] | None) -> None:
    """Pool worker start: OpenBLAS on one thread (two workers with two spinning BLAS threads
    each would fight over two cores), then the problem's own initializer.
    """
    for fn in blas_setters():
        fn(1)
    if initializer is not None:
        initializer()


def process_pool(
    workers: int, initializer: Callable[[], None] | None = None
) -> concurrent.futures.ProcessPoolExecutor:
    """A pool of `workers` processes (spawn context: safe beside torch and ROS threads)."""
    return concurrent.futures.ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_init_worker,
        initargs=(initializer,),
    )


def evaluate_designs(
    executor,
    fn: Callable,
    X: np.ndarray,
    out: np.ndarray,
    cancel: Cancel | None = None,
    stage: str = "evaluation",
    progress: Callable[[int, int], None] | None = None,
) -> int:
    """out[i] = fn(X[i]) for every design through `executor`; returns how many finished.

    `cancel` is polled before each submission and every POLL_S while waiting; it raises
    OptimizationCancelled(stage, designs done) and cancels what has not started.
    `progress(done, n)` after each finished design.
    """
    futures: dict = {}  # future -> design index
    done = 0

    def collect(finished) -> None:
        nonlocal done
        for fut in finished:
            out[futures.pop(fut)] = fut.result()
            done += 1
            if progress is not None:
                progress(done, len(X))

    try:
        for i, x in enumerate(X):
            check_cancel(cancel, stage, done)
            futures[executor.submit(fn, x)] = i
            collect([f for f in list(futures) if f.done()])
        while futures:
            collect(_wait_any(list(futures), POLL_S))
            if futures:
                check_cancel(cancel, stage, done)
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise
    return done


class TrueModelEvaluator:
    """Evaluates designs on a problem's true model and counts the simulations.

    The executor: the one given (an Executor or anything with its `submit`; not shut down
    here), else a process pool of `workers`
    started on first use when the problem's designs are costly (``problem.parallel``;
    ``parallel`` overrides: True a pool whenever workers > 1, False in-process). The spawn
    start method re-imports the caller's main module in each worker: scripts need the
    ``if __name__ == "__main__":`` guard; without it the pool breaks and the evaluator falls
    back to in-process evaluation with a RuntimeWarning (``pool_error`` says why).
    Use as a context manager (or call close()).
    """

    def __init__(
        self,
        problem: Problem,
        workers: int = 2,
        parallel: bool | None = None,
        executor: concurrent.futures.Executor | None = None,
    ):
        self.problem = problem
        self.workers = max(1, int(workers))
        self.parallel = parallel
        self.executor = executor
        self.count = 0
        self.pool_error: str | None = None
        self._pool: concurrent.futures.ProcessPoolExecutor | None = None

    @property
    def uses_pool(self) -> bool:
        if self.executor is not None:
            return False
        wanted = self.problem.parallel if self.parallel is None else self.parallel
        return wanted and self.workers > 1

    def describe(self) -> str:
        """What ran the evaluations (the result's true_simulations.parallel)."""
        if self.executor is not None:
            return f"executor {type(self.executor).__name__}"
        if self.uses_pool and not self.pool_error:
            return f"process pool of {self.workers}"
        return self.pool_error or "serial"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        if self._pool is not None:
            try:
                self._pool.shutdown(wait=True, cancel_futures=True)
            finally:
                self._pool = None

    def _executor(self) -> concurrent.futures.Executor:
        if self.executor is not None:
            return self.executor
        if not self.uses_pool or self.pool_error is not None:
            return InProcessExecutor()
        if self._pool is None:
            self._pool = process_pool(self.workers, self.problem.worker_initializer)
        return self._pool

    def trend(self, X, cancel: Cancel | None = None) -> np.ndarray:
        """The problem's physical trend per design, (n, len(problem.trend)), through the
        same executor (not counted as simulations).
        """
        X = np.atleast_2d(np.asarray(X, float))
        out = np.empty((len(X), len(self.problem.trend)))
        if len(X):
            self._map(self.problem.trend_of_design, X, out, cancel, "trend", None, False)
        return out

    def __call__(
        self,
        X,
        cancel: Cancel | None = None,
        stage: str = "evaluation",
        progress: Callable[[int, int], None] | None = None,
    ) -> np.ndarray:
        """Outputs per design, shape (n, n_outputs)."""
        X = np.atleast_2d(np.asarray(X, float))
        out = np.empty((len(X), len(self.problem.outputs)))
        if len(X):
            self._map(self.problem.evaluate, X, out, cancel, stage, progress, True)
        return out

    def _map(self, fn, X, out, cancel, stage, progress, counts: bool) -> None:
        """out[i] = fn(X[i]) through the executor (the pool falling back to in-process
        when it breaks); with `counts` the finished designs are counted as simulations.
        """
        executor = self._executor()
        done = 0

        def counted(i, n):
            nonlocal done
            done = i
            if progress is not None:
                progress(i, n)

        try:
            done = evaluate_designs(executor, fn, X, out, cancel, stage, counted)
        except concurrent.futures.process.BrokenProcessPool as exc:
            if executor is not self._pool:
                raise
            # typically a script without an `if __name__ == "__main__":` guard (the spawn
            # start method re-imports the main module); the designs are recomputed here
            self.pool_error = f"process pool failed ({exc}); evaluating serially"
            warnings.warn(self.pool_error, RuntimeWarning, stacklevel=2)
            self.close()
            done = evaluate_designs(InProcessExecutor(), fn, X, out, cancel, stage, progress)
        except OptimizationCancelled:
            self.count += done if counts else 0
            raise
        self.count += done if counts else 0
