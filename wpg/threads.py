"""One BLAS thread while the WPG computes: its matrices (~100 x 136) are too small for BLAS threads.

OpenBLAS threads a product of 100 x 32 x 100 or a Cholesky factorisation of order 98; on two cores shared with
the simulation (or other processes) the threads wait for each other: ``W J^T J`` took 26 us threaded, 10 us on
one thread, and the factorisation of the leader's QP (wpg.solver.DaqpBackend) 1-15 ms instead of 0.15 ms. Every
BLAS result used here is the same on one thread (OpenBLAS splits the output among threads, not the sums).
"""

from __future__ import annotations

import threading


class OneBlasThread:
    """A re-entrant context: the process's BLAS libraries at one thread inside, as they were outside.

    Found by threadpoolctl (the libraries numpy and scipy load); without it, a context that does nothing (the
    same answers, at the BLAS's own thread count). The libraries are looked up at the first use. The thread count is
    the process's: while any thread of the process is inside, every BLAS call of the process runs on one thread; the
    count in force when the first one entered comes back when the last one leaves.
    """

    def __init__(self):
        self._libraries: list | None = None
        self._depth = 0
        self._saved: list[int] = []
        self._lock = threading.Lock()

    def _find(self) -> list:
        try:
            import scipy.linalg  # noqa: F401  (loads scipy's own BLAS, so that it is found)
            from threadpoolctl import ThreadpoolController
        except ImportError:
            return []
        return ThreadpoolController().select(user_api="blas").lib_controllers

    @property
    def available(self) -> bool:
        """Whether the BLAS libraries can be held at one thread (threadpoolctl is installed and finds them)."""
        if self._libraries is None:
            self._libraries = self._find()
        return bool(self._libraries)

    def __enter__(self) -> OneBlasThread:
        with self._lock:
            if self._depth == 0 and self.available:  # (finds the libraries at the first entry)
                # (threadpoolctl's limit() does the same, and collects each library's info: 11 us against 4 us)
                self._saved = [library.get_num_threads() for library in self._libraries]
                try:
                    for library in self._libraries:
                        library.set_num_threads(1)
                except BaseException:  # (none left at one thread by a failed entry)
                    self._restore()
                    raise
            self._depth += 1
        return self

    def __exit__(self, *exc) -> None:
        with self._lock:
            self._depth -= 1
            if self._depth == 0:
                self._restore()

    def _restore(self) -> None:
        for library, count in zip(self._libraries, self._saved, strict=True):
            library.set_num_threads(count)


ONE_BLAS_THREAD = OneBlasThread()
# QPs of fewer variables (N = 16: the standard WPG's 36) stay below OpenBLAS's threading thresholds (a product of
# 262144 multiply-adds, a factorisation of order 64): their ticks skip the context (~5 us of its 4-6 ctypes calls)
BLAS_THREADS_FROM = 64
