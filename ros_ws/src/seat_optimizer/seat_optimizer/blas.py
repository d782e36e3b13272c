"""OpenBLAS on one thread for the calling thread: small matrices run faster without its pool."""

from __future__ import annotations

import ctypes

_BLAS_SETTERS: list | None = None


def blas_setters() -> list:
    """openblas_set_num_threads_local of every OpenBLAS loaded (numpy's and scipy's)."""
    global _BLAS_SETTERS
    if _BLAS_SETTERS is None:
        import scipy.linalg  # noqa: F401  (make sure scipy's OpenBLAS is loaded too)

        _BLAS_SETTERS = []
        try:
            with open("/proc/self/maps") as fh:
                paths = sorted(
                    {
                        ln.split()[-1]
                        for ln in fh
                        if "openblas" in ln.lower() and ln.split()[-1].startswith("/")
                    }
                )
        except OSError:
            paths = []
        for p in paths:
            try:
                fn = ctypes.CDLL(p).openblas_set_num_threads_local
            except (OSError, AttributeError):
                continue
            fn.restype, fn.argtypes = ctypes.c_int, [ctypes.c_int]
            _BLAS_SETTERS.append(fn)
    return _BLAS_SETTERS


class single_threaded_blas:
    """Context manager: OpenBLAS on one thread, for the calling thread only.

    The GP's matrices are 10-200 wide; OpenBLAS's worker threads make such calls many times
    slower on a 2-core machine (bench/bench_optimizer.py). Uses the thread-local
    ``openblas_set_num_threads_local`` (OpenBLAS >= 0.3.27) of every OpenBLAS in
    /proc/self/maps; a no-op where that is unavailable. Nests.
    """

    def __enter__(self):
        self._restore = [(fn, fn(1)) for fn in blas_setters()]
        return self

    def __exit__(self, *exc):
        for fn, prev in reversed(self._restore):
            fn(prev)
        return False
