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


class Term:
    """A weighted least-squares objective ``weight / 2 ||J X - r||^2``."""

    equation = ""

    def __init__(self, weight: float):
        self.weight = float(weight)

    def residual(self, data: TickData) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - interface
        raise NotImplementedError

    def add_to(self, H: np.ndarray, g: np.ndarray, data: TickData) -> None:
        """Accumulate ``weight J^T J`` into H and ``-weight J^T r`` into g."""
        if self.weight == 0.0:
            return
        J, r = self.residual(data)
        WJt = self.weight * J.T
        H += WJt @ J
        g -= WJt @ r


class ComVelocityTracking(Term):
    """``||C' - C'_ref||^2``, eq. (16), optionally on the velocity averaged over a window.

    With ``window = 1`` each sample's velocity tracks the reference (eq. 16 as written). With
    ``window = w > 1`` the tracked quantity is the mean velocity over the last w samples,
    ``(c_k - c_{k-w}) / (w T)``, past positions coming from the WPG's history: the sway that the
    LIPM needs to walk (velocities from -0.15 to 0.6 m/s when walking sideways at 0.1 m/s) then
    costs nothing, while eq. (16) prefers stepping in place to sideways walking.
    """

    equation = "16"

    def __init__(self, weight: float, window: int = 1):
        super().__init__(weight)
        if int(window) != window or window < 1:
            from .errors import ConfigError

            raise ConfigError(f"velocity window must be an integer >= 1 [samples], got {window!r}")
        self.window = int(window)

    def residual(self, data):
        if self.window == 1:
            return data.com_velocity.J, data.velocity_ref - data.com_velocity.c
        N, w = data.layout.horizon, self.window
        past = data.references["past_positions"]  # (w, 2): c at t0 - (w-1) T .. t0
        pos = data.com_position
        J = pos.J.copy()
        c = pos.c.copy()
        for k in range(1, N + 1):
            back = k - w  # sample index of the window start (<= 0: the past)
            for axis in (0, 1):
                row = axis * N + k - 1
                if back >= 1:
                    J[row] -= pos.J[axis * N + back - 1]
                    c[row] -= pos.c[axis * N + back - 1]
                else:
                    c[row] -= past[w - 1 + back, axis]
        # the reference averaged over the same window (it rotates when turning)
        ref = data.references["velocity_ref_extended"]  # (N + w - 1, 2), samples 2 - w .. N
        kernel = np.ones(w) / w
        mean_ref = np.concatenate([np.convolve(ref[:, a], kernel, mode="valid") for a in (0, 1)])
        scale = 1.0 / (w * data.period)
        return J * scale, mean_ref - c * scale


class JerkRegularisation(Term):
    """``||C'''||^2``, eq. (17)."""

    equation = "17"

    def residual(self, data):
        n = data.layout.size
        rows = 2 * data.layout.horizon
        return np.eye(rows, n), np.zeros(rows)


class ZmpCentring(Term):
    """``||Z||^2``: ZMP to the centre of its support region, eq. (18)."""

    equation = "18"

    def residual(self, data):
        return data.zmp_from_centre.J, -data.zmp_from_centre.c


class Constraint:
    """Rows ``lower <= C X <= upper``."""

    equation = ""

    def rows(self, data: TickData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover
        raise NotImplementedError


class ZmpSupport(Constraint):
    """ZMP inside the rotated support rectangle of each sample, eq. (13)-(14)."""

    equation = "13-14"

    def rows(self, data):
        N = data.layout.horizon
        c, s = np.cos(data.region_yaw)[:, None], np.sin(data.region_yaw)[:, None]
        Jx, Jy = data.zmp_from_centre.J[:N], data.zmp_from_centre.J[N:]
        ex, ey = data.zmp_from_centre.c[:N], data.zmp_from_centre.c[N:]
        C = np.vstack([c * Jx + s * Jy, c * Jy - s * Jx])
        offset = np.concatenate([c[:, 0] * ex + s[:, 0] * ey, c[:, 0] * ey - s[:, 0] * ex])
        half = np.concatenate([data.region_half_size[:, 0], data.region_half_size[:, 1]])
        return C, -half - offset, half - offset


class StepBox(Constraint):
    """Each free step inside its box relative to the previous support foot, eq. (19)."""

    equation = "19"

    def rows(self, data):
        lay = data.layout
        n = lay.size
        C = np.zeros((2 * len(data.steps), n))
        lower = np.zeros(2 * len(data.steps))
        upper = np.zeros(2 * len(data.steps))
        sx, sy = lay.step_axis(0).start, lay.step_axis(1).start
        for i, step in enumerate(data.steps):
            c, s = np.cos(step.previous_yaw), np.sin(step.previous_yaw)
            rx, ry = 2 * i, 2 * i + 1
            # local = R(prev_yaw)^T (p - p_prev)
            C[rx, sx + i], C[rx, sy + i] = c, s
            C[ry, sx + i], C[ry, sy + i] = -s, c
            if step.previous_free >= 0:
                C[rx, sx + step.previous_free], C[rx, sy + step.previous_free] = -c, -s
                C[ry, sx + step.previous_free], C[ry, sy + step.previous_free] = s, -c
                shift = np.zeros(2)
            else:
                px, py = step.previous_position
                shift = np.array([c * px + s * py, -s * px + c * py])
            lower[rx : ry + 1] = step.lower + shift
            upper[rx : ry + 1] = step.upper + shift
        return C, lower, upper
