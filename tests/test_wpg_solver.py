"""QP backends, the verification of their answers, the failure policy, and wpg's isolation."""

import subprocess
import sys

import numpy as np
import pytest

from wpg.errors import QpError
from wpg.lipm_plant import run_lipm
from wpg.mpc import WalkingPatternGenerator, WpgConfig
from wpg.solver import QpProblem, QpSolver


def walking_problem() -> QpProblem:
    """The QP of a tick in the middle of a pushed walk (all constraint kinds present)."""
    wpg = WalkingPatternGenerator(WpgConfig())
    push = lambda t: np.array([80.0, 0, 0, 0, 0, 0]) * min(t / 2.0, 1.0)  # noqa: E731
    run_lipm(wpg, 4.0, (0.1, 0.0, 0.0), push)
    return wpg.last_problem


def exact(problem: QpProblem, y: np.ndarray) -> np.ndarray:
    """Solution of the KKT system on the active set given by y (equality-constrained QP)."""
    active = np.flatnonzero(np.abs(y) > 1e-9)
    Ca = problem.C[active]
    b = np.where(y[active] > 0, problem.upper[active], problem.lower[active])
    n, m = problem.size[0], len(active)
    K = np.block([[problem.H, Ca.T], [Ca, np.zeros((m, m))]])
    return np.linalg.solve(K, np.concatenate([-problem.g, b]))[:n]


@pytest.mark.parametrize("backend", ["daqp", "proxsuite"])
def test_backends_agree_with_the_exact_kkt_solution(backend):
    problem = walking_problem()
    ref = QpSolver("daqp").solve(problem)
    x_exact = exact(problem, ref.y)
    sol = QpSolver(backend).solve(problem)
    # The jerks are the ill-conditioned part (beta = 1e-6): an answer verified at 1e-8 is within 1e-4 there.
    assert np.max(np.abs(sol.x - x_exact)) < 1e-4
    assert sol.primal_residual <= 1e-8


def test_a_wrong_answer_fails_verification():
    problem = walking_problem()
    sol = QpSolver("daqp").solve(problem)
    x = sol.x.copy()
    x[0] += 1.0  # one m/s^3 on the first jerk: stationarity breaks although every bound may still hold
    primal, dual, _ = problem.residuals(x, sol.y)
    assert dual > 1e-6


def test_an_infeasible_problem_raises_and_keeps_the_problem():
    H, g = np.eye(2), np.zeros(2)
    C = np.array([[1.0, 0.0], [1.0, 0.0]])
    problem = QpProblem(H, g, C, np.array([1.0, -np.inf]), np.array([np.inf, 0.0]))  # x >= 1 and x <= 0
    for backend in ("daqp", "proxsuite"):
        with pytest.raises(QpError) as err:
            QpSolver(backend).solve(problem)
        assert err.value.problem is problem
        assert str(err.value).startswith(f"WPG QP failed: {backend}")


def test_importing_wpg_loads_neither_mujoco_mink_nor_rerun():
    code = (
        "import sys, wpg.mpc, wpg.lipm_plant, wpg.solver; "
        "print(sorted(m for m in ('mujoco', 'mink', 'rerun', 'pinocchio') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def leader_problem():
    """A leader's QP (100 variables: the wrench over the horizon, +-20 N, +-20 N m), its bounds active."""
    from wpg.formulations import Weights, make_formulation
    from wpg.terms import WrenchBox
    from wpg.trajectory import ComTrajectory

    trajectory = ComTrajectory([[0.0, 0.0], [1.0, 0.0]], 4.0, start_time=0.5)
    form = make_formulation(
        "leader", Weights(jerk=10.0, wrench=1e-4), trajectory=trajectory, wrench_bounds=WrenchBox(20.0, 20.0)
    )
    wpg = WalkingPatternGenerator(WpgConfig(), form)
    run_lipm(wpg, 2.0, (0.0, 0.0, 0.0), lambda t: np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0]))
    return wpg.last_problem


def test_daqp_least_distance_path_answers_like_daqps_own_setup():
    from wpg.solver import DaqpBackend
    from wpg.threads import ONE_BLAS_THREAD

    problem = leader_problem()
    assert problem.size[0] >= DaqpBackend().factorise_from and ONE_BLAS_THREAD.available  # the path under test
    x, y, _ = DaqpBackend().solve(problem, None)
    x_own, y_own, _ = DaqpBackend(factorise_from=10**9).solve(problem, None)
    assert np.count_nonzero(y) > 10  # a problem with many active rows, the wrench box's among them
    np.testing.assert_allclose(x, x_own, rtol=0, atol=1e-9)
    np.testing.assert_allclose(y, y_own, rtol=0, atol=1e-9)
    np.testing.assert_allclose(x, exact(problem, y_own), rtol=0, atol=1e-6)
    # a random problem with finite and infinite bounds, warm-started from its own active set
    rng = np.random.default_rng(4)
    n, m = 70, 90
    A = rng.normal(size=(n, n))
    C = rng.normal(size=(m, n))
    lower, upper = -rng.uniform(0.1, 1.0, m), rng.uniform(0.1, 1.0, m)
    lower[::3], upper[1::3] = -np.inf, np.inf
    random = QpProblem(A @ A.T + np.eye(n), 10.0 * rng.normal(size=n), C, lower, upper)
    x, y, _ = DaqpBackend().solve(random, None)
    x_own, y_own, _ = DaqpBackend(factorise_from=10**9).solve(random, None)
    assert np.count_nonzero(y) > 5
    np.testing.assert_allclose(x, x_own, rtol=0, atol=1e-9)
    np.testing.assert_allclose(y, y_own, rtol=0, atol=1e-9)


@pytest.mark.parametrize("factorise_from", [64, 10**9], ids=["least_distance", "daqp_setup"])
def test_a_warm_start_from_the_answer_needs_no_iteration(factorise_from):
    """Rows active at their lower bound (y < 0) must start there: marked active at the upper one, DAQP first
    has to drop and re-add each (23 iterations on this problem, 27 from no active set)."""
    from wpg.solver import DaqpBackend

    problem = leader_problem()
    x, y, _ = DaqpBackend(factorise_from=factorise_from).solve(problem, None)
    assert np.count_nonzero(y < 0) > 3 and np.count_nonzero(y > 0) > 3
    again = DaqpBackend(factorise_from=factorise_from).solve(problem, (x, y))
    np.testing.assert_allclose(again[0], x, rtol=0, atol=1e-9)
    assert again[2] <= 1


def test_without_a_single_thread_blas_the_one_off_solve_is_daqps_own(monkeypatch):
    """Threaded, the small factorisations are slower than DAQP's own setup (wpg.threads): without threadpoolctl
    (no library found) a problem of any size takes DAQP's path."""
    import wpg.solver
    from wpg.solver import DaqpBackend
    from wpg.threads import OneBlasThread

    unavailable = OneBlasThread()
    unavailable._libraries = []
    monkeypatch.setattr(wpg.solver, "ONE_BLAS_THREAD", unavailable)

    def refused(*args):
        raise AssertionError("the least-distance path was taken")

    monkeypatch.setattr(DaqpBackend, "_least_distance", refused)
    problem = leader_problem()
    x, y, _ = DaqpBackend().solve(problem, None)
    np.testing.assert_allclose(x, exact(problem, y), rtol=0, atol=1e-6)
