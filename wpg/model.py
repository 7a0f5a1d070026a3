"""The linear inverted pendulum with an external wrench (section II, eq. 6 and 8).

State per horizontal axis: ``[c, c', c'']`` (position [m], velocity [m/s], acceleration [m/s^2]);
the two axes stacked as an array of shape (2, 3) (x row, y row), whose row-major flattening is the
paper's ``c_hat = [c^x, c'^x, c''^x, c^y, c'^y, c''^y]``. Input: the CoM **jerk** ``u = [c'''^x,
c'''^y]`` [m/s^3] (the paper's ``u_k = c''`` is a typo: A and B are a triple integrator).

External wrench: ``w = [f^x, f^y, f^z, n^x, n^y, n^z]`` ([N], [N m]), in a world-aligned frame at
the CoM. The paper's reduced vector is ``f_k = [n^y, f^x, n^x, f^y]`` (eq. 8).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ModelError, require_finite, require_positive


def triple_integrator(dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of one axis ``[c, c', c'']`` under constant jerk over ``dt`` [s] (eq. 8).

    Returns:
        A (3, 3) and B (3,) such that ``x(t + dt) = A x(t) + B u``.
    """
    A = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    B = np.array([dt**3 / 6.0, dt * dt / 2.0, dt])
    return A, B


def reduced_wrench(wrench: np.ndarray) -> np.ndarray:
    """Map ``[f^x, f^y, f^z, n^x, n^y, n^z]`` (..., 6) to the paper's ``f_k = [n^y, f^x, n^x, f^y]``."""
    w = np.asarray(wrench, dtype=float)
    return w[..., [4, 0, 3, 1]]


@dataclass(frozen=True)
class LipmModel:
    """Point-mass model of the robot with an external wrench at the CoM.

    Attributes:
        mass: robot mass m [kg].
        com_height: nominal CoM height above the ground c^z [m] (flat ground at z = 0).
        gravity: g^z [m/s^2], orthogonal to the ground.
    """

    mass: float = 39.0
    com_height: float = 0.72
    gravity: float = 9.81

    def __post_init__(self):
        require_positive("mass", self.mass)
        require_positive("com_height", self.com_height)
        require_positive("gravity", self.gravity)

    @property
    def weight(self) -> float:
        """m g^z [N]."""
        return self.mass * self.gravity

    def support_force(self, f_z) -> np.ndarray:
        """Vertical force the feet carry, ``m g^z - f^z`` [N]; f^z >= m g^z is refused (eq. 4)."""
        f_z = np.asarray(f_z, dtype=float)
        require_finite("f^z", f_z)
        load = self.weight - f_z
        if (load <= 0.0).any():
            worst = float(np.max(f_z))
            raise ModelError(
                f"external vertical force f^z = {worst:.6g} N must stay below m g = {self.weight:.6g} N "
                f"(mass {self.mass:g} kg): the feet would leave the ground"
            )
        return load

    def zmp_height(self, f_z=0.0, com_height=None) -> np.ndarray:
        """Effective pendulum height ``m c^z / (m g^z - f^z)`` [m], the c'' coefficient of D_k (eq. 8)."""
        c_z = self.com_height if com_height is None else np.asarray(com_height, dtype=float)
        require_positive("com_height", np.min(c_z))
        return self.mass * c_z / self.support_force(f_z)

    def zmp_terms(self, wrench, com_height=None, checked: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Both wrench-dependent parts of eq. (6), the one place they are written.

        Args:
            wrench: (..., 6) ``[f^x, f^y, f^z, n^x, n^y, n^z]`` at the CoM.
            com_height: c^z [m], scalar or (...,); the model's by default.
            checked: refuse a non-finite wrench, f^z >= m g, c^z <= 0 (False: the caller knows they hold, e.g. the
                WPG evaluating its own answer's wrench, whose f^z it checked).

        Returns:
            h (...,) = ``m c^z / (m g^z - f^z)`` [m] and the offset (..., 2) =
            ``[(n^y + c^z f^x), (-n^x + c^z f^y)] / (m g^z - f^z)`` = ``G_k f_k`` of eq. (8) [m].
        """
        w = np.asarray(wrench, dtype=float)
        c_z = self.com_height if com_height is None else np.asarray(com_height, dtype=float)
        if checked:
            load = self.support_force(w[..., 2])  # validates f^z and finiteness of that column
            require_finite("wrench", w)
            require_positive("com_height", np.min(c_z))
        else:
            load = self.weight - w[..., 2]
        offset = np.empty((*w.shape[:-1], 2))
        offset[..., 0] = (w[..., 4] + c_z * w[..., 0]) / load
        offset[..., 1] = (c_z * w[..., 1] - w[..., 3]) / load
        return self.mass * c_z / load, offset

    def zmp_offset(self, wrench, com_height=None) -> np.ndarray:
        """ZMP shift (..., 2) caused by the external wrench, ``G_k f_k`` of eq. (8) [m] (see :meth:`zmp_terms`)."""
        return self.zmp_terms(wrench, com_height)[1]

    def zmp(self, state, wrench=None, com_height=None) -> np.ndarray:
        """ZMP of a CoM state under an external wrench, eq. (6) [m].

        Args:
            state: (..., 2, 3) per-axis ``[c, c', c'']``.
            wrench: (..., 6) external wrench at the CoM; None means no wrench (eq. 7).
            com_height: c^z [m]; the model's by default.

        Returns:
            (..., 2) ZMP ``[z^x, z^y]`` on the ground.
        """
        s = np.asarray(state, dtype=float)
        require_finite("state", s)
        h, offset = self.zmp_terms(np.zeros(6) if wrench is None else wrench, com_height)
        return zmp_of(s[..., 0], s[..., 2], h, offset)

    def D(self, f_z=0.0, com_height=None) -> np.ndarray:
        """Output matrix D_k (2, 6) of eq. (8) acting on ``c_hat``."""
        h = float(self.zmp_height(f_z, com_height))
        return np.array([[1.0, 0.0, -h, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0, 0.0, -h]])

    def G(self, f_z=0.0, com_height=None) -> np.ndarray:
        """Wrench matrix G_k (2, 4) of eq. (8) acting on ``f_k = [n^y, f^x, n^x, f^y]``."""
        c_z = self.com_height if com_height is None else float(com_height)
        load = float(self.support_force(f_z))
        return np.array([[1.0, c_z, 0.0, 0.0], [0.0, 0.0, -1.0, c_z]]) / load


def zmp_of(position, acceleration, zmp_height, zmp_offset) -> np.ndarray:
    """Eq. (6): ``z = c - h c'' + offset`` per horizontal axis, from the CoM position and acceleration
    (..., 2) [m, m/s^2], the pendulum height h (...,) [m] and the wrench's ZMP offset (..., 2) [m] (both
    from :meth:`LipmModel.zmp_terms`)."""
    return position - np.asarray(zmp_height)[..., None] * acceleration + zmp_offset


def discrete_matrices(period: float) -> tuple[np.ndarray, np.ndarray]:
    """A (6, 6) and B (6, 2) of eq. (8) for the stacked state ``c_hat``, sampling period T [s]."""
    require_positive("period", period)
    A3, B3 = triple_integrator(period)
    return np.kron(np.eye(2), A3), np.kron(np.eye(2), B3[:, None])


def check_state(state) -> np.ndarray:
    """Validate a per-axis CoM state and return it as a (2, 3) float array."""
    s = np.asarray(state, dtype=float)
    if s.shape != (2, 3):
        raise ModelError(f"CoM state must have shape (2, 3) = [[x, x', x''], [y, y', y'']], got {s.shape}")
    require_finite("CoM state", s)
    return s
