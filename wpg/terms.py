"""Cost terms and constraints of the WPG QP, each a small object returning a QP fragment.

Decision vector ``X = [jerk_x (N), jerk_y (N), step_x (M), step_y (M), wrench (4N, leader only)]``
(eq. 11, 27). Footstep variables are the free landing positions in the world frame: the paper's
``V_p0 + V P`` directly, so the footstep box of eq. (19) becomes rows ``R_prev^T (p_j - p_prev)``.

A cost term returns ``(J, r)`` with cost ``weight / 2 * ||J X - r||^2``; a constraint returns
``(C, lower, upper)`` with ``lower <= C X <= upper``. Both read a :class:`TickData`, the tick's
affine expressions of X built once by :mod:`wpg.mpc`.

Parametric form. For a given structure of the tick (``TickData.structure``: horizon, free steps,
support pattern, ZMP heights, yaws) J and C are fixed, and every per-tick vector (r, lower, upper) is
linear in the tick's parameter vector ``P`` (CoM state, wrench offset minus region centre, region
half-sizes, past CoM positions, velocity references, step boxes, contact positions, 1; see
:class:`ParamLayout`). Each term also gives that linear map (``target_map``, ``bound_maps``), so the
WPG can precompute ``g = G P``, ``lower = L P``, ``upper = U P`` once per structure and make a tick a
handful of matrix-vector products. The plain ``target`` / ``rows`` stay the reference definition.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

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


@dataclass(frozen=True)
class ParamLayout:
    """Slices of the tick's parameter vector P (see the module docstring), in this order:

    - ``velocity_ref``, ``velocity_ref_window`` (2N each): references of eq. (16) and its window;
    - ``past_positions`` (2w): CoM positions of the last w ticks, row-major (w, 2);
    - ``state`` (6): CoM state ``[x, x', x'', y, y', y'']`` at the tick;
    - ``zmp_shift`` (2N): wrench offset ``G_k f_k`` (eq. 8) minus the support region's centre;
    - ``half_size`` (2N): half-sizes of the support regions (x rows then y rows);
    - ``steps`` (6M): per free step, the previous foot's position when it is known (0 otherwise),
      then the lower and upper corners of the box of eq. (19), row-major (M, 3, 2);
    - ``contact_position`` (2K): per sole contact, row-major (K, 2), its position when known;
    - ``one`` (1): the constant 1.

    The order keeps what the cost terms read (up to ``zmp_shift``) and what the bounds read (from
    ``state``) in two contiguous ranges.
    """

    horizon: int
    window: int
    free_steps: int
    contacts: int

    NAMES = (
        "velocity_ref",
        "velocity_ref_window",
        "past_positions",
        "state",
        "zmp_shift",
        "half_size",
        "steps",
        "contact_position",
        "one",
    )

    @cached_property
    def slices(self) -> dict[str, slice]:
        N, w, M, K = self.horizon, self.window, self.free_steps, self.contacts
        sizes = (2 * N, 2 * N, 2 * w, 6, 2 * N, 2 * N, 6 * M, 2 * K, 1)
        out, start = {}, 0
        for name, n in zip(self.NAMES, sizes, strict=True):
            out[name] = slice(start, start + n)
            start += n
        return out

    @property
    def size(self) -> int:
        return self.slices["one"].stop

    def select(self, name: str, rows: np.ndarray | None = None) -> np.ndarray:
        """Matrix (len, P) that reads the ``name`` slice of P (optionally only its entries ``rows``)."""
        sl = self.slices[name]
        idx = np.arange(sl.start, sl.stop) if rows is None else sl.start + np.asarray(rows, dtype=int)
        E = np.zeros((len(idx), self.size))
        E[np.arange(len(idx)), idx] = 1.0
        return E

    def embed(self, name: str, block: np.ndarray) -> np.ndarray:
        """Matrix (rows, P) acting as ``block`` on the ``name`` slice of P."""
        E = np.zeros((block.shape[0], self.size))
        E[:, self.slices[name]] = block
        return E


@dataclass
class Affine:
    """An affine function of X, ``J @ X + c``, stacked x rows then y rows.

    Parametric form (optional): ``c = state_map @ P[state] + P[shift]`` (shift: a slice name of
    :class:`ParamLayout`, or None).
    """

    J: np.ndarray
    c: np.ndarray
    state_map: np.ndarray | None = None  # (len(c), 6)
    shift: str | None = None

    def c_map(self, params: ParamLayout) -> np.ndarray:
        """(len(c), P) matrix with ``c == c_map @ P``."""
        M = params.embed("state", self.state_map)
        if self.shift is not None:
            M[:, params.slices[self.shift]] += np.eye(len(self.c))
        return M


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
    # Parametric form: the parameter vector P and its layout, and the structure: a key of everything
    # the J, C and the maps of target_map / bound_maps may depend on (``key``, the support pattern,
    # the yaws of the feet and of the support regions). The WPG caches the maps under it: a term whose
    # maps read anything else must not give them (raise NotImplementedError: the WPG then assembles
    # term by term).
    params: np.ndarray | None = None
    param_layout: ParamLayout | None = None
    structure: tuple = ()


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

    def target_map(self, data: TickData) -> np.ndarray:
        """R (len(r), P) with ``target(data) == R @ data.params``; depends only on ``data.structure``."""
        raise NotImplementedError(f"{type(self).__name__} has no parametric form")

    def gradient_map(self, data: TickData) -> np.ndarray:
        """G (n, P) with ``gradient(data) == G @ data.params``: ``-weight J^T R``."""
        return -(self._weighted(data)[1] @ self.target_map(data))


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

    def target_map(self, data):
        P = data.param_layout
        if self.window == 1:
            return P.select("velocity_ref") - data.com_velocity.c_map(P)
        N, w = data.layout.horizon, self.window
        c = self._window(N) @ data.com_position.c_map(P)
        m = min(w, N)
        past = P.slices["past_positions"].start  # row-major (w, 2)
        c[np.arange(m), past + 2 * np.arange(m)] -= 1.0 / w
        c[N + np.arange(m), past + 2 * np.arange(m) + 1] -= 1.0 / w
        return P.select("velocity_ref_window") - c / data.period


class JerkRegularisation(Term):
    """``||C'''||^2``, eq. (17)."""

    equation = "17"

    def jacobian(self, data):
        return np.eye(2 * data.layout.horizon, data.layout.size)

    def target(self, data):
        return np.zeros(2 * data.layout.horizon)

    def target_map(self, data):
        return np.zeros((2 * data.layout.horizon, data.param_layout.size))


class ZmpCentring(Term):
    """``||Z||^2``: ZMP to the centre of its support region, eq. (18)."""

    equation = "18"

    def jacobian(self, data):
        return data.zmp_from_centre.J

    def target(self, data):
        return -data.zmp_from_centre.c

    def target_map(self, data):
        return -data.zmp_from_centre.c_map(data.param_layout)


class Constraint:
    """Rows ``lower <= C X <= upper``; a relaxable one may be dropped when the QP is infeasible."""

    equation = ""
    relaxable = False

    def rows(self, data: TickData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover
        raise NotImplementedError

    def bound_maps(self, data: TickData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(C, L, U) with ``rows(data) == (C, L @ data.params, U @ data.params)``; depends only on
        ``data.structure``."""
        raise NotImplementedError(f"{type(self).__name__} has no parametric form")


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

    def bound_maps(self, data):
        P = data.param_layout
        C = self.rows(data)[0]
        c, s = np.diag(np.cos(data.region_yaw)), np.diag(np.sin(data.region_yaw))
        offset = np.block([[c, s], [-s, c]]) @ data.zmp_from_centre.c_map(P)
        half = P.select("half_size")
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

    def bound_maps(self, data):
        P = data.param_layout
        C = self.rows(data)[0]
        M = len(data.steps)
        start = P.slices["steps"].start  # row-major (M, 3, 2): previous position, lower, upper
        row = np.arange(2 * M)
        column = start + 6 * (row // 2) + row % 2  # the x or y of step i's previous position
        shift = np.zeros((2 * M, P.size))
        for i, st in enumerate(data.steps):
            if st.previous_free < 0:
                c, s = np.cos(st.previous_yaw), np.sin(st.previous_yaw)
                shift[2 * i, column[2 * i] : column[2 * i] + 2] = c, s
                shift[2 * i + 1, column[2 * i] : column[2 * i] + 2] = -s, c
        lower, upper = np.zeros((2 * M, P.size)), np.zeros((2 * M, P.size))
        lower[row, column + 2] = 1.0
        upper[row, column + 4] = 1.0
        return C, lower + shift, upper + shift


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

    def bound_maps(self, data):
        P = data.param_layout
        N = data.layout.horizon
        refs = data.references
        k, free, yaw = refs["contact_sample"], refs["contact_free"], refs["contact_yaw"]
        C = self.rows(data)[0]
        pos = data.com_position.c_map(P)
        known = np.flatnonzero(free < 0)
        # d = p_known - c_k per axis, as maps of P (x rows, then y rows)
        dx, dy = -pos[k], -pos[N + k]
        cpos = P.slices["contact_position"].start  # row-major (K, 2)
        dx[known, cpos + 2 * known] += 1.0
        dy[known, cpos + 2 * known + 1] += 1.0
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        offset = np.vstack([c * dx + s * dy, c * dy - s * dx])
        bound = np.zeros((2 * len(k), P.size))
        bound[:, P.slices["one"]] = np.repeat(self.reach, len(k))[:, None]
        return C, -bound - offset, bound - offset
