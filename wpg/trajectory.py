"""The leader's CoM reference (section IV-B): a B-spline through waypoints, rest to rest."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import make_interp_spline

from .errors import ConfigError

DEGREE = 5  # quintic: position, velocity and acceleration continuous, and zero at both ends


class ComTrajectory:
    """A horizontal CoM path through ``waypoints``, reached at evenly spaced times over ``duration``.

    The spline is quintic with zero velocity and acceleration at both ends, so that positions, velocities
    and accelerations (what G_mbk weighs in eq. 26) are consistent and the leader starts and stops at rest.
    Before ``start_time`` it holds the first waypoint, after ``start_time + duration`` the last.

    Args:
        waypoints: (n >= 2, 2) x, y [m], relative to ``origin``.
        duration: time from the first waypoint to the last [s], > 0.
        start_time: when the path starts [s].
        origin: (2,) world position [m] of the waypoints' (0, 0).
    """

    def __init__(self, waypoints, duration: float, start_time: float = 0.0, origin=(0.0, 0.0)):
        try:
            points = np.asarray(waypoints, dtype=float)
        except (TypeError, ValueError):  # ragged or not numbers
            points = np.zeros((0, 0))
        if points.ndim != 2 or points.shape[1] != 2 or not np.isfinite(points).all():
            shown = " ".join(repr(np.asarray(waypoints, dtype=object).tolist()).split())  # on one line
            raise ConfigError(f"trajectory.waypoints must be a list of finite [x, y] pairs [m], got {shown}")
        if len(points) < 2:
            raise ConfigError(f"trajectory.waypoints needs at least 2 points for a spline, got {len(points)}")
        duration = float(duration)
        if not (np.isfinite(duration) and duration > 0.0):
            raise ConfigError(f"trajectory.duration must be a finite duration > 0 [s], got {duration!r}")
        self.waypoints, self.duration = points, duration
        self.start_time, self.origin = float(start_time), np.asarray(origin, dtype=float).reshape(2)
        rest = [(1, np.zeros(2)), (2, np.zeros(2))]  # zero velocity and acceleration at both ends
        times = np.linspace(0.0, duration, len(points))
        self._spline = make_interp_spline(times, points, k=DEGREE, bc_type=(rest, rest))
        self._derivatives = (self._spline, self._spline.derivative(1), self._spline.derivative(2))

    def moved(self, start_time: float, origin) -> ComTrajectory:
        """The same path starting at ``start_time`` [s] from ``origin`` (2,) [m]."""
        return ComTrajectory(self.waypoints, self.duration, start_time, origin)

    def sample(self, times) -> np.ndarray:
        """CoM reference (n, 2, 3) ``[[x, x', x''], [y, y', y'']]`` at the times (n,) [s]."""
        t = np.clip(np.asarray(times, dtype=float).reshape(-1) - self.start_time, 0.0, self.duration)
        out = np.empty((len(t), 2, 3))
        for i, d in enumerate(self._derivatives):
            out[:, :, i] = d(t)
        out[:, :, 0] += self.origin
        return out
