"""QP backends behind one interface, and the check of every answer.

Problem form: ``min 1/2 x^T H x + g^T x  s.t.  lower <= C x <= upper``. Lagrangian convention:
``H x + g + C^T y = 0`` with ``y_i >= 0`` where the upper bound is active and ``y_i <= 0`` where the
lower one is. The Herdt weights make H ill-conditioned (eigenvalues from beta = 1e-6 to ~1e2): a
solver that stops at loose tolerances returns a first jerk that is wrong by m/s^3 while reporting
success, so every answer is verified (primal feasibility, stationarity, complementarity) against
tight tolerances, and a failure raises :class:`wpg.errors.QpError` keeping the problem.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError, QpError
from .threads import ONE_BLAS_THREAD


@dataclass
class QpProblem:
    """A dense QP (see the module docstring for the convention)."""

    H: np.ndarray
    g: np.ndarray
    C: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @property
    def size(self) -> tuple[int, int]:
        """(variables, constraint rows)."""
        return self.H.shape[0], self.C.shape[0]

    def residuals(self, x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
        """Primal violation, stationarity and complementarity residuals (infinity norms)."""
        Cx = self.C @ x
        slack_up = self.upper - Cx  # >= 0 when feasible (inf for a free side)
        slack_lo = Cx - self.lower
        primal = max(0.0, -float(min(slack_up.min(initial=0.0), slack_lo.min(initial=0.0))))
        stationarity = self.H @ x
        stationarity += self.g
        stationarity += y @ self.C  # C^T y
        dual = float(np.abs(stationarity).max(initial=0.0))
        # a multiplier may only push on an active bound: y > 0 needs slack_up = 0, y < 0 slack_lo = 0
        with np.errstate(invalid="ignore"):  # 0 inf, handled below
            comp = float(np.abs(y * np.where(y > 0.0, slack_up, slack_lo)).max(initial=0.0))
        if not np.isfinite(comp):  # y = 0 against an infinite slack (0 inf), or a non-finite y
            up, lo = y > 0.0, y < 0.0
            comp = max(
                float(np.abs(y[up] * slack_up[up]).max(initial=0.0)),
                float(np.abs(y[lo] * slack_lo[lo]).max(initial=0.0)),
            )
        return primal, dual, comp if np.isfinite(comp) else np.inf


def softened(problem: QpProblem, rows: np.ndarray, linear: float, quadratic: float) -> QpProblem:
    """``problem`` with its ``rows`` made soft: a slack ``s_i >= 0`` per row,
    ``lower_i - s_i <= C_i x <= upper_i + s_i``, costing ``linear s_i + quadratic s_i^2 / 2`` (an exact
    penalty: s = 0 when the rows can hold and ``linear`` exceeds their multipliers). The other rows stay
    hard; the answer is x, then s."""
    n, m = problem.size
    rows = np.asarray(rows, dtype=int)
    k = len(rows)
    H = np.zeros((n + k, n + k))
    H[:n, :n] = problem.H
    H[n:, n:] = quadratic * np.eye(k)
    g = np.concatenate([problem.g, np.full(k, linear)])
    hard = np.setdiff1d(np.arange(m), rows)
    Cr = problem.C[rows]
    eye, zeros = np.eye(k), np.zeros((len(hard), k))
    C = np.block([[problem.C[hard], zeros], [Cr, eye], [Cr, -eye], [np.zeros((k, n)), eye]])
    inf = np.full(k, np.inf)
    lower = np.concatenate([problem.lower[hard], problem.lower[rows], -inf, np.zeros(k)])
    upper = np.concatenate([problem.upper[hard], inf, problem.upper[rows], inf])
    return QpProblem(H, g, C, lower, upper)


@dataclass
class QpSolution:
    """A verified answer."""

    x: np.ndarray
    y: np.ndarray
    iterations: int
    solver: str
    primal_residual: float
    dual_residual: float
    solve_time_us: float


class QpBackend:
    """Interface: ``solve(problem, warm_start) -> (x, y, iterations)``; raise QpError on failure."""

    name = "abstract"

    def solve(self, problem: QpProblem, warm_start: tuple[np.ndarray, np.ndarray] | None):  # pragma: no cover
        raise NotImplementedError


class ProxsuiteBackend(QpBackend):
    """proxsuite's dense proxQP, one solver object per problem size, warm-started from the last answer."""

    name = "proxsuite"

    def __init__(self, eps_abs: float = 1e-10, max_iter: int = 2000):
        from proxsuite import proxqp

        self._proxqp = proxqp
        self.eps_abs = eps_abs
        self.max_iter = max_iter
        self._solvers: dict[tuple[int, int], object] = {}

    def _solver(self, n: int, m: int):
        """The solver object of this size, and whether it still needs init()."""
        qp = self._solvers.get((n, m))
        if qp is not None:
            return qp, False
        qp = self._proxqp.dense.QP(n, 0, m)
        qp.settings.eps_abs = self.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = self.max_iter
        # Set before init(): changing it between init() and the first solve() crashed (PARAMETERS.md).
        qp.settings.initial_guess = self._proxqp.InitialGuess.WARM_START
        self._solvers[(n, m)] = qp
        return qp, True

    def solve(self, problem, warm_start):
        n, m = problem.size
        qp, fresh = self._solver(n, m)
        if fresh:
            qp.init(problem.H, problem.g, None, None, problem.C, problem.lower, problem.upper)
        else:
            qp.update(problem.H, problem.g, None, None, problem.C, problem.lower, problem.upper)
        if warm_start is not None and warm_start[0].shape == (n,) and warm_start[1].shape == (m,):
            qp.solve(warm_start[0], None, warm_start[1])
        else:
            qp.solve(np.zeros(n), None, np.zeros(m))
        status = qp.results.info.status
        if status != self._proxqp.QPSolverOutput.PROXQP_SOLVED:
            raise QpError(f"proxsuite: {str(status).split('.')[-1]}", problem)
        return qp.results.x.copy(), qp.results.z.copy(), int(qp.results.info.iter)


class DaqpBackend(QpBackend):
    """DAQP's dual active-set solver, warm-started from the last active set.

    DAQP factorises H and transforms C at its setup. From the second problem that shares the same
    (H, C) pair of objects on (the WPG caches H and C per QP structure: the same arrays tick after
    tick), a workspace (``daqp.Model``) is kept for the pair and only g and the bounds are updated:
    the same computation as a fresh ``daqp.solve``, without the factorisation. H and C must
    therefore not be modified in place.

    DAQP's own setup is unblocked C, O(n^2 m): 0.48 ms of a 0.53 ms one-off solve of the leader's QP
    (~100 variables, ~136 rows; its H and C change every tick with a measured f^z). A one-off problem of
    ``factorise_from`` variables or more is therefore handed to DAQP already as the least-distance problem
    DAQP reduces every QP to, factorised by LAPACK: ``H = R^T R``, ``u = R x + R^{-T} g``,
    ``min 1/2 |u|^2  s.t.  lower + M v <= M u <= upper + M v`` with ``M = C R^{-1}``, ``v = R^{-T} g``
    (``H = None`` tells DAQP the Hessian is the identity); x = R^{-1} (u - v), and the multipliers are
    those of C's rows unchanged (``H x + g + C^T y = R^T (u + M^T y)``). Below that size DAQP's setup is
    the faster (the standard WPG's 34 x 70: 39 us against 72 us), and so it is when the BLAS cannot be held at one
    thread (:mod:`wpg.threads`, without threadpoolctl).
    """

    name = "daqp"

    def __init__(self, primal_tol: float = 1e-10, max_models: int = 32, factorise_from: int = 64):
        import daqp
        from scipy.linalg import blas, lapack

        self._daqp, self._blas, self._lapack = daqp, blas, lapack
        self.primal_tol = primal_tol
        self.max_models = max_models
        self.factorise_from = factorise_from
        self._models: dict[tuple[int, int], tuple] = {}  # (id H, id C) -> (H, C, model or None, last data)

    def solve(self, problem, warm_start):
        lower = np.where(np.isfinite(problem.lower), problem.lower, -1e30)
        upper = np.where(np.isfinite(problem.upper), problem.upper, 1e30)
        m = problem.size[1]
        if warm_start is not None and warm_start[1].shape == (m,):
            # start from the previous active set, each row at the bound it held (y < 0: the lower one)
            sense = _DAQP_SENSE[np.sign(warm_start[1]).astype(np.intp) + 1]
        else:
            sense = np.zeros(m, dtype=np.int32)
        key = (id(problem.H), id(problem.C))
        entry = self._models.get(key)
        model = None
        if entry is None or entry[0] is not problem.H or entry[1] is not problem.C:
            pass  # first problem of this pair: a one-off solve (keeping the pair, to know it next time)
        elif entry[2] is not None:
            model = entry[2]
            model.update(f=problem.g, bupper=upper, blower=lower, sense=sense)
        else:  # second problem of this pair: set a workspace up
            model = self._daqp.Model()
            model.settings = {"primal_tol": self.primal_tol, "eps_prox": 0.0}
            if model.setup(problem.H, problem.g, problem.C, upper, lower, sense)[0] < 0:
                model = None
        self._models[key] = (problem.H, problem.C, model, (problem.g, upper, lower, sense))
        if len(self._models) > self.max_models:
            self._models.pop(next(iter(self._models)))
        if model is not None:
            x, _, flag, info = model.solve()
        else:  # one-off: the least-distance path for large problems (threaded: slower, wpg.threads), else DAQP's
            large = problem.size[0] >= self.factorise_from and ONE_BLAS_THREAD.available
            answer = self._least_distance(problem, upper, lower, sense) if large else None
            x, flag, info = answer or self._once(problem, upper, lower, sense)
        if flag != 1:
            self._models.pop(key, None)  # set up afresh next time
            raise QpError(f"daqp: exit flag {flag} ({'infeasible' if flag == -1 else 'not solved'})", problem)
        return np.asarray(x), np.asarray(info["lam"]), int(info["iterations"])

    def _once(self, problem, upper, lower, sense):
        """DAQP's own one-off solve: (x, flag, info)."""
        x, _, flag, info = self._daqp.solve(
            problem.H, problem.g, problem.C, upper, lower, sense, primal_tol=self.primal_tol, eps_prox=0.0
        )
        return x, flag, info

    def _least_distance(self, problem, upper, lower, sense):
        """A one-off solve through the least-distance problem (see the class docstring): (x, flag, info), or None
        when H is not positive definite (DAQP's own setup then says how it fails)."""
        with ONE_BLAS_THREAD:  # (threaded, this factorisation took 1-15 ms instead of 0.15 ms: wpg.threads)
            R, failed = self._lapack.dpotrf(problem.H, lower=0, clean=1)
            if failed:
                return None
            M = self._blas.dtrsm(1.0, R, problem.C.T, trans_a=1).T  # C R^{-1}, C-ordered: (R^{-T} C^T)^T
            v = self._lapack.dtrtrs(R, problem.g, trans=1)[0]
            shift = M @ v
            u, _, flag, info = self._daqp.solve(  # (H and f None: the identity Hessian, no linear term)
                None, None, M, upper + shift, lower + shift, sense, primal_tol=self.primal_tol, eps_prox=0.0
            )
            u -= v
            return self._lapack.dtrtrs(R, u)[0], flag, info


# DAQP's sense of a row whose multiplier is < 0, 0, > 0: ACTIVE (1) | LOWER (2), inactive, ACTIVE
_DAQP_SENSE = np.array([3, 0, 1], dtype=np.int32)

BACKENDS = {cls.name: cls for cls in (ProxsuiteBackend, DaqpBackend)}


class QpSolver:
    """A backend plus the verification of its answers.

    Args:
        backend: a backend name ('daqp', the default, or 'proxsuite') or instance.
        primal_tol: largest accepted constraint violation [m for ZMP rows].
        dual_tol: largest accepted stationarity residual, relative to ``max(1, |g|_inf)``.
    """

    DEFAULT = "daqp"

    def __init__(self, backend: str | QpBackend = DEFAULT, primal_tol: float = 1e-8, dual_tol: float = 1e-8):
        if isinstance(backend, str):
            if backend not in BACKENDS:
                raise ConfigError(f"unknown QP solver {backend!r}; valid: {sorted(BACKENDS)}")
            backend = BACKENDS[backend]()
        self.backend = backend
        self.primal_tol = primal_tol
        self.dual_tol = dual_tol

    @property
    def name(self) -> str:
        return self.backend.name

    def solve(self, problem: QpProblem, warm_start=None) -> QpSolution:
        """Solve and verify; raises QpError (with the problem) if the answer is not trusted."""
        start = time.perf_counter()
        x, y, iterations = self.backend.solve(problem, warm_start)
        elapsed = (time.perf_counter() - start) * 1e6
        primal, dual, comp = problem.residuals(x, y)
        scale = max(1.0, float(np.abs(problem.g).max(initial=0.0)))
        if not np.isfinite(x).all():
            raise QpError(f"{self.name}: non-finite answer", problem)
        if primal > self.primal_tol:
            raise QpError(f"{self.name}: constraint violation {primal:.3g} > {self.primal_tol:.3g}", problem)
        if dual > self.dual_tol * scale or comp > self.dual_tol * scale:
            raise QpError(
                f"{self.name}: KKT residuals (stationarity {dual:.3g}, complementarity {comp:.3g}) "
                f"> {self.dual_tol * scale:.3g}",
                problem,
            )
        return QpSolution(x, y, iterations, self.name, primal, dual, elapsed)
