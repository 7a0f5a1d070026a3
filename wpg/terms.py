"""Cost terms and constraints of the WPG QP, each a small object returning a QP fragment.

Decision vector ``X = [jerk_x (N), jerk_y (N), step_x (M), step_y (M), wrench (4N, leader only)]``
(eq. 11, 27). Footstep variables are the free landing positions in the world frame: the paper's
``V_p0 + V P`` directly, so the footstep box of eq. (19) becomes rows ``R_prev^T (p_j - p_prev)``.

A cost term returns ``(J, r)`` with cost ``weight / 2 * ||J X - r||^2``; a constraint returns
``(C, lower, upper)`` with ``lower <= C X <= upper``. Both read a :class:`TickData`, the tick's
affine expressions of X built once by :mod:`wpg.mpc`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import ConfigError


@dataclass(frozen=True)
class Layout:
    """Sizes and slices of the decision vector."""

    horizon: int
    free_steps: int
    wrench: bool = False

    @property
    def size(self) -> int:
        return 2 * self.horizon + 2 * self.free_steps + (4 * self.horizon if self.wrench else 0)

    @property
    def jerk(self) -> slice:
        return slice(0, 2 * self.horizon)

    def jerk_axis(self, axis: int) -> slice:
        return slice(axis * self.horizon, (axis + 1) * self.horizon)

    def step_axis(self, axis: int) -> slice:
        start = 2 * self.horizon + axis * self.free_steps
        return slice(start, start + self.free_steps)

    @property
    def wrench_slice(self) -> slice:
        """Wrench variables ``[n^y_k, f^x_k, n^x_k, f^y_k]`` per sample, stacked sample by sample."""
        start = 2 * self.horizon + 2 * self.free_steps
        return slice(start, start + (4 * self.horizon if self.wrench else 0))


@dataclass
class Affine:
    """An affine function of X, ``J @ X + c``, stacked x rows then y rows."""

    J: np.ndarray
    c: np.ndarray


@dataclass
class FreeStep:
    """A free footstep of the horizon: its box relative to the previous support foot (eq. 19)."""

    index: int  # step number since the start of the walk
    side: str
    yaw: float  # [rad], fixed before the QP
    previous_position: np.ndarray  # (2,) [m], used when previous_free < 0
    previous_free: int  # index of the previous foot among the free steps, -1 if it is known
    previous_yaw: float
    lower: np.ndarray  # (2,) [m] in the previous foot's frame
    upper: np.ndarray


@dataclass
class TickData:
    """Everything the terms of one tick read: affine expressions of X and references."""

    layout: Layout
    period: float  # [s]
    com_position: Affine  # (2N,) [m]
    com_velocity: Affine  # (2N,) [m/s]
    com_acceleration: Affine  # (2N,) [m/s^2]
    zmp_from_centre: Affine  # (2N,) ZMP minus the centre of its support region, world frame [m]
    region_yaw: np.ndarray  # (N,) [rad]
    region_half_size: np.ndarray  # (N, 2) [m]
    steps: list[FreeStep]
    velocity_ref: np.ndarray  # (2N,) [m/s]
    wrench: np.ndarray  # (N, 6) predicted wrench (the leader's initial guess)
    references: dict = field(default_factory=dict)  # formulation-specific references
    key: tuple = ()  # identifies the J matrices: terms may cache what depends only on them


class Term:
    """A weighted least-squares objective ``weight / 2 ||J X - r||^2``.

    ``jacobian`` depends only on ``data.key`` (cached with ``weight J^T J``); ``target`` is per tick.
    """

    equation = ""

    def __init__(self, weight: float):
        self.weight = float(weight)
        self._cache: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}

    def jacobian(self, data: TickData) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def target(self, data: TickData) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def residual(self, data: TickData) -> tuple[np.ndarray, np.ndarray]:
        """(J, r) of the cost ``||J X - r||^2``."""
        return self.jacobian(data), self.target(data)

    def _weighted(self, data: TickData) -> tuple[np.ndarray, np.ndarray]:
        """(weight J^T J, weight J^T), cached under ``data.key``."""
        cached = self._cache.get(data.key) if data.key else None
        if cached is None:
            J = self.jacobian(data)
            WJt = self.weight * J.T
            cached = (WJt @ J, WJt)
            if data.key:
                if len(self._cache) > 64:
                    self._cache.clear()
                self._cache[data.key] = cached
        return cached

    def hessian(self, data: TickData) -> np.ndarray:
        """``weight J^T J``."""
        return self._weighted(data)[0]

    def gradient(self, data: TickData) -> np.ndarray:
        """``-weight J^T r``."""
        return -(self._weighted(data)[1] @ self.target(data))


class ComVelocityTracking(Term):
    """``||C' - C'_ref||^2``, eq. (16), optionally on the velocity averaged over a window.

    With ``window = 1`` each sample's velocity tracks the reference (eq. 16 as written). With
    ``window = w > 1`` the tracked quantity is the mean velocity over the last w samples,
    ``(c_k - c_{k-w}) / (w T)``, past positions coming from the WPG's history, against the mean of
    the reference over the same samples: the sway that the LIPM needs to walk (velocities from
    -0.15 to 0.6 m/s when walking sideways at 0.1 m/s) then costs nothing, while eq. (16) prefers
    stepping in place to sideways walking.
    """

    equation = "16"

    def __init__(self, weight: float, window: int = 1):
        super().__init__(weight)
        if int(window) != window or window < 1:
            raise ConfigError(f"velocity window must be an integer >= 1 [samples], got {window!r}")
        self.window = int(window)
        self._difference: dict[int, np.ndarray] = {}

    def _window(self, N: int) -> np.ndarray:
        """(2N, 2N) map from sample positions to ``(c_k - c_{k-w}) / w`` (future part only)."""
        D = self._difference.get(N)
        if D is None:
            one = np.eye(N) - np.eye(N, k=-self.window)
            D = np.kron(np.eye(2), one) / self.window
            self._difference[N] = D
        return D

    def jacobian(self, data):
        if self.window == 1:
            return data.com_velocity.J
        return self._window(data.layout.horizon) @ data.com_position.J / data.period

    def target(self, data):
        if self.window == 1:
            return data.velocity_ref - data.com_velocity.c
        N, w = data.layout.horizon, self.window
        c = self._window(N) @ data.com_position.c
        past = data.references["past_positions"]  # (w, 2): c at t0 - (w-1) T .. t0
        m = min(w, N)  # the window starts in the past for k = 1 .. min(w, N)
        c[:m] -= past[:m, 0] / w
        c[N : N + m] -= past[:m, 1] / w
        return data.references["velocity_ref_window"] - c / data.period


class JerkRegularisation(Term):
    """``||C'''||^2``, eq. (17)."""

    equation = "17"

    def jacobian(self, data):
        return np.eye(2 * data.layout.horizon, data.layout.size)

    def target(self, data):
        return np.zeros(2 * data.layout.horizon)


class ZmpCentring(Term):
    """``||Z||^2``: ZMP to the centre of its support region, eq. (18)."""

    equation = "18"

    def jacobian(self, data):
        return data.zmp_from_centre.J

    def target(self, data):
        return -data.zmp_from_centre.c


class Constraint:
    """Rows ``lower <= C X <= upper``; a relaxable one may be dropped when the QP is infeasible."""

    equation = ""
    relaxable = False

    def rows(self, data: TickData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover
        raise NotImplementedError


class ZmpSupport(Constraint):
    """ZMP inside the rotated support rectangle of each sample, eq. (13)-(14)."""

    equation = "13-14"

    def __init__(self):
        self._cache: dict[tuple, np.ndarray] = {}

    def rows(self, data):
        N = data.layout.horizon
        c, s = np.cos(data.region_yaw)[:, None], np.sin(data.region_yaw)[:, None]
        key = (data.key, data.region_yaw.tobytes())
        C = self._cache.get(key)
        if C is None:
            Jx, Jy = data.zmp_from_centre.J[:N], data.zmp_from_centre.J[N:]
            C = np.vstack([c * Jx + s * Jy, c * Jy - s * Jx])
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = C
        ex, ey = data.zmp_from_centre.c[:N], data.zmp_from_centre.c[N:]
        offset = np.concatenate([c[:, 0] * ex + s[:, 0] * ey, c[:, 0] * ey - s[:, 0] * ex])
        half = np.concatenate([data.region_half_size[:, 0], data.region_half_size[:, 1]])
        return C, -half - offset, half - offset


class StepBox(Constraint):
    """Each free step inside its box relative to the previous support foot, eq. (19)."""

    equation = "19"

    def __init__(self):
        self._cache: dict[tuple, np.ndarray] = {}

    def rows(self, data):
        lay = data.layout
        steps = data.steps
        if not steps:
            return np.zeros((0, lay.size)), np.zeros(0), np.zeros(0)
        prev_yaw = np.array([st.previous_yaw for st in steps])
        prev_free = tuple(st.previous_free for st in steps)
        c, s = np.cos(prev_yaw), np.sin(prev_yaw)
        key = (lay, prev_free, prev_yaw.tobytes())
        C = self._cache.get(key)
        if C is None:
            C = np.zeros((2 * len(steps), lay.size))
            sx, sy = lay.step_axis(0).start, lay.step_axis(1).start
            for i, p in enumerate(prev_free):
                # local = R(prev_yaw)^T (p_i - p_prev)
                C[2 * i, [sx + i, sy + i]] = c[i], s[i]
                C[2 * i + 1, [sx + i, sy + i]] = -s[i], c[i]
                if p >= 0:
                    C[2 * i, [sx + p, sy + p]] = -c[i], -s[i]
                    C[2 * i + 1, [sx + p, sy + p]] = s[i], -c[i]
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = C
        shift = np.zeros((len(steps), 2))
        for i, st in enumerate(steps):
            if st.previous_free < 0:
                px, py = st.previous_position
                shift[i] = c[i] * px + s[i] * py, -s[i] * px + c[i] * py
        lower = (np.array([st.lower for st in steps]) + shift).reshape(-1)
        upper = (np.array([st.upper for st in steps]) + shift).reshape(-1)
        return C, lower, upper


class LegReach(Constraint):
    """Every sole on the ground within the leg's reach of the CoM, ``|R^T (p - c_k)| <= reach`` at each
    sample (free steps from their landing on): a linear approximation of the whole-body constraints that
    the footstep box of eq. (19) stands for. A robot leaning 0.28 m back cannot keep a sole 0.4 m ahead.
    """

    equation = "19 (reach)"
    relaxable = True

    def __init__(self, reach: tuple[float, float]):
        self.reach = np.asarray(reach, dtype=float)
        self._cache: dict[tuple, np.ndarray] = {}

    def rows(self, data):
        lay = data.layout
        N = lay.horizon
        refs = data.references
        k, free, yaw = refs["contact_sample"], refs["contact_free"], refs["contact_yaw"]
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        pos = data.com_position
        key = (data.key, k.tobytes(), free.tobytes(), yaw.tobytes())
        C = self._cache.get(key)
        if C is None:
            Jx, Jy = -pos.J[k], -pos.J[N + k]  # d(p - c) / dX, x and y rows
            rows = np.flatnonzero(free >= 0)
            Jx[rows, lay.step_axis(0).start + free[rows]] += 1.0
            Jy[rows, lay.step_axis(1).start + free[rows]] += 1.0
            C = np.vstack([c * Jx + s * Jy, c * Jy - s * Jx])
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = C
        known = np.where((free >= 0)[:, None], 0.0, refs["contact_position"])
        dx, dy = known[:, 0] - pos.c[k], known[:, 1] - pos.c[N + k]
        offset = np.concatenate([c[:, 0] * dx + s[:, 0] * dy, c[:, 0] * dy - s[:, 0] * dx])
        bound = np.repeat(self.reach, len(k))
        return C, -bound - offset, bound - offset
