"""wpg.threads: the BLAS at one thread inside the WPG's tick only, the process's counts back after it."""

import numpy as np
import pytest

from wpg.errors import ModelError
from wpg.formulations import Weights, make_formulation
from wpg.mpc import WalkingPatternGenerator, WpgConfig
from wpg.terms import WrenchBox
from wpg.threads import ONE_BLAS_THREAD, OneBlasThread
from wpg.trajectory import ComTrajectory

pytestmark = pytest.mark.skipif(not ONE_BLAS_THREAD.available, reason="threadpoolctl finds no BLAS to hold")


def counts() -> list[int]:
    return [library.get_num_threads() for library in ONE_BLAS_THREAD._libraries]


@pytest.fixture
def two_threads():
    """Every BLAS library at 2 threads for the test (as OpenBLAS starts on two cores), as before after it."""
    saved = counts()
    for library in ONE_BLAS_THREAD._libraries:
        library.set_num_threads(2)
    yield [2] * len(saved)
    for library, count in zip(ONE_BLAS_THREAD._libraries, saved, strict=True):
        library.set_num_threads(count)


def leader() -> WalkingPatternGenerator:
    """The leader's WPG: 100 variables, its ticks inside the context (wpg.threads.BLAS_THREADS_FROM)."""
    trajectory = ComTrajectory([[0.0, 0.0], [1.0, 0.0]], 4.0, start_time=0.5)
    form = make_formulation(
        "leader", Weights(jerk=10.0, wrench=1e-4), trajectory=trajectory, wrench_bounds=WrenchBox(20.0, 20.0)
    )
    return WalkingPatternGenerator(WpgConfig(), form)


def test_a_tick_runs_on_one_blas_thread_and_gives_the_counts_back(two_threads, monkeypatch):
    wpg = leader()
    inside = []
    solve = wpg.solver.solve

    def recorded(problem, warm):
        inside.append(counts())
        return solve(problem, warm)

    monkeypatch.setattr(wpg.solver, "solve", recorded)
    state = np.zeros((2, 3))
    for k in range(3):
        wpg.tick(k * wpg.config.period, state)
        assert counts() == two_threads
    assert wpg.last_problem.size[0] >= 64 and inside == [[1] * len(two_threads)] * 3
    with pytest.raises(ModelError):  # an error inside the tick leaves no library at one thread
        wpg.tick(3 * wpg.config.period, np.full((2, 3), np.nan))
    assert counts() == two_threads


def test_the_context_is_reentrant_and_a_failed_entry_restores_every_library(two_threads):
    with ONE_BLAS_THREAD:
        with ONE_BLAS_THREAD:
            assert counts() == [1] * len(two_threads)
        assert counts() == [1] * len(two_threads)  # the inner exit keeps the outer's limit
    assert counts() == two_threads

    class Refusing:
        def get_num_threads(self):
            return 2

        def set_num_threads(self, n):
            raise RuntimeError("refused")

    failing = OneBlasThread()
    failing._libraries = [*ONE_BLAS_THREAD._libraries, Refusing()]
    with pytest.raises(RuntimeError, match="refused"):
        with failing:
            pass
    assert counts() == two_threads and failing._depth == 0
