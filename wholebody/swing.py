"""Swing-foot trajectories between lift-off and touch-down.

The horizontal position and the yaw follow a minimum-jerk (quintic) profile
s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = (t - t_lift) / (t_touch - t_lift);
the height adds a bump h * 64 tau^3 (1 - tau)^3 on top of the same profile, which peaks
at 1 for tau = 1/2. Both have zero velocity and acceleration at lift-off and touch-down.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from .errors import WholeBodyError


def _unit(x: np.ndarray) -> np.ndarray:
    """x clipped to [0, 1] (np.clip, without its Python-level dispatch)."""
    return np.minimum(np.maximum(x, 0.0), 1.0)


def _wrap(angle: float) -> float:
    """Wrap an angle [rad] to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class SwingTrajectory:
    """Swing-foot position and yaw between a lift-off and a touch-down pose.

    Args:
        t_lift: Lift-off time [s].
        p_lift: Sole position at lift-off (3,) [m], world frame.
        yaw_lift: Sole yaw at lift-off [rad].
        t_touch: Touch-down time [s], > t_lift.
        p_touch: Sole position at touch-down (3,) [m], world frame.
        yaw_touch: Sole yaw at touch-down [rad]; the shorter way round is taken.
        height: Apex height [m] above the straight line joining both heights, reached at
            mid-swing; >= 0.

    Raises:
        WholeBodyError: If t_touch <= t_lift, height < 0, or a position is not 3-D and finite.
    """

    def __init__(
        self,
        t_lift: float,
        p_lift: npt.ArrayLike,
        yaw_lift: float,
        t_touch: float,
        p_touch: npt.ArrayLike,
        yaw_touch: float,
        height: float = 0.05,
    ) -> None:
        p0 = np.asarray(p_lift, dtype=float)
        p1 = np.asarray(p_touch, dtype=float)
        for name, p in (("p_lift", p0), ("p_touch", p1)):
            if p.shape != (3,) or not np.all(np.isfinite(p)):
                raise WholeBodyError(f"{name} must be a finite 3-vector [m], got {p!r}")
        if not (math.isfinite(t_lift) and math.isfinite(t_touch)) or t_touch <= t_lift:
            raise WholeBodyError(
                f"touch-down time must be later than lift-off time, got t_lift={t_lift}, t_touch={t_touch}"
            )
        if not math.isfinite(height) or height < 0.0:
            raise WholeBodyError(f"swing height must be >= 0 [m], got {height}")
        self.t_lift = float(t_lift)
        self.t_touch = float(t_touch)
        self.p_lift = p0
        self.p_touch = p1
        self.yaw_lift = float(yaw_lift)
        self.yaw_touch = float(yaw_touch)
        self.height = float(height)
        self._dp = p1 - p0
        self._dyaw = _wrap(self.yaw_touch - self.yaw_lift)
        self._inv_duration = 1.0 / (self.t_touch - self.t_lift)

    @property
    def duration(self) -> float:
        """Swing duration [s]."""
        return self.t_touch - self.t_lift

    def _phase(self, t: npt.ArrayLike) -> np.ndarray:
        return _unit((np.asarray(t, dtype=float) - self.t_lift) * self._inv_duration)

    def sample(self, t: float | npt.ArrayLike) -> tuple[np.ndarray, float | np.ndarray]:
        """Sole position and yaw at time t (clamped to [t_lift, t_touch]).

        Args:
            t: Time [s], scalar or array of shape (n,).

        Returns:
            (position, yaw): position (3,) [m] and yaw [rad] for a scalar t;
            (n, 3) and (n,) for an array.
        """
        if isinstance(t, (float, int)):  # one time: Python floats, no 0-d arrays
            tau = min(max((float(t) - self.t_lift) * self._inv_duration, 0.0), 1.0)
            tau3 = tau * tau * tau
            s = tau3 * (10.0 + tau * (-15.0 + 6.0 * tau))
            one_minus = 1.0 - tau
            p = self.p_lift + s * self._dp
            p[2] += self.height * (64.0 * tau3 * one_minus * one_minus * one_minus)
            return p, self.yaw_lift + s * self._dyaw
        tau = self._phase(t)
        tau3 = tau * tau * tau
        s = tau3 * (10.0 + tau * (-15.0 + 6.0 * tau))
        one_minus = 1.0 - tau
        bump = 64.0 * tau3 * one_minus * one_minus * one_minus
        if tau.ndim == 0:
            p = self.p_lift + float(s) * self._dp
            p[2] += self.height * float(bump)
            return p, self.yaw_lift + float(s) * self._dyaw
        p = self.p_lift + s[:, None] * self._dp
        p[:, 2] += self.height * bump
        return p, self.yaw_lift + s * self._dyaw

    def velocity(self, t: float | npt.ArrayLike) -> tuple[np.ndarray, float | np.ndarray]:
        """Sole linear velocity [m/s] and yaw rate [rad/s] at time t (zero outside the swing).

        Args:
            t: Time [s], scalar or array of shape (n,).

        Returns:
            (velocity, yaw_rate), shaped like :meth:`sample`'s output.
        """
        t_arr = np.asarray(t, dtype=float)
        tau = self._phase(t_arr)
        inside = (t_arr > self.t_lift) & (t_arr < self.t_touch)
        ds = 30.0 * tau * tau * (1.0 - tau) ** 2 * self._inv_duration * inside
        dbump = 192.0 * tau * tau * (1.0 - tau) ** 2 * (1.0 - 2.0 * tau) * self._inv_duration * inside
        if tau.ndim == 0:
            v = float(ds) * self._dp
            v[2] += self.height * float(dbump)
            return v, float(ds) * self._dyaw
        v = ds[:, None] * self._dp
        v[:, 2] += self.height * dbump
        return v, ds * self._dyaw


class RetargetedSwing:
    """A swing whose touch-down target moves while the foot is in the air (the WPG re-plans it).

    The position stays continuous: from the moment ``t_from`` [s] of a re-target, the correction
    ``new - old target`` is blended in with a minimum-jerk profile that reaches 1 at touch-down, so the
    foot lands on the new target with zero velocity and no jump.

    Args:
        swing: the trajectory planned at lift-off.
    """

    def __init__(self, swing: SwingTrajectory):
        self.swing = swing
        self._corrections: list[tuple[float, np.ndarray, float]] = []  # (t_from, dp (3,), dyaw)
        self.p_touch = swing.p_touch.copy()
        self.yaw_touch = swing.yaw_touch

    def retarget(self, t_from: float, p_touch: npt.ArrayLike, yaw_touch: float) -> None:
        """Move the touch-down target to ``p_touch`` (3,) [m], ``yaw_touch`` [rad] from time t_from [s]."""
        p = np.asarray(p_touch, dtype=float)
        dp = p - self.p_touch
        dyaw = _wrap(yaw_touch - self.yaw_touch)
        if not (np.any(dp) or dyaw):
            return
        if t_from < self.swing.t_touch - 1e-9:
            self._corrections.append((float(t_from), dp, dyaw))
        self.p_touch, self.yaw_touch = p, float(yaw_touch)

    def sample(self, t: float | npt.ArrayLike) -> tuple[np.ndarray, float | np.ndarray]:
        """Sole position and yaw at time t [s]: (3,) [m] and [rad] for a scalar t, (n, 3) and (n,) for (n,)."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        p, yaw = self.swing.sample(times)
        t_touch = self.swing.t_touch
        for t_from, dp, dyaw in self._corrections:
            tau = _unit((times - t_from) / (t_touch - t_from))
            s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
            p = p + s[:, None] * dp
            yaw = yaw + s * dyaw
        if np.ndim(t) == 0:
            return p[0], float(yaw[0])
        return p, yaw
