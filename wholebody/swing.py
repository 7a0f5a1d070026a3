"""Swing-foot trajectories between lift-off and touch-down.

The horizontal position and the yaw follow a minimum-jerk (quintic) profile
s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = (t - t_lift) / (t_touch - t_lift);
the height adds a bump h * 64 tau^3 (1 - tau)^3 on top of the same profile, which peaks
at 1 for tau = 1/2. Both have zero velocity and acceleration at lift-off and touch-down.

A swing whose straight path would sweep its sole over the stance sole (a cross-over step, landing behind the
stance foot and past its centre line, or the step after it) takes :class:`AroundSwing`'s path instead: one axis
of the stance foot's frame first, the other only once clear of it. A swing re-timed in the air
(:meth:`RetargetedSwing.retime`) keeps its path and runs along it on a warped clock that lands at the new time;
landing later, its sole also lifts clear of the floor again.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from .errors import WholeBodyError

LIFT_PEAK_RATE = 3.4346  # the largest slope of 64 tau^3 (1 - tau)^3 over tau in [0, 1] (at tau = (1 - 1/sqrt(5)) / 2)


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

    def spans(self) -> list[np.ndarray]:
        """Horizontal vectors v_k (2,) [m] such that every sampled position is p_lift + sum c_k v_k, c_k in [0, 1]."""
        return [self._dp[:2]]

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


def _min_jerk(tau):
    """s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 of tau already in [0, 1]."""
    return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau))


_MIN_JERK_PEAK = 1.875  # max of s'(tau) = 30 tau^2 (1 - tau)^2, at tau = 1/2: a blend of d over T peaks at 1.875 d / T


def _min_jerk_inverse(s: float) -> float:
    """The tau in [0, 1] with s(tau) = s (s clipped to [0, 1]; s is increasing: bisection)."""
    s = min(max(s, 0.0), 1.0)
    lo, hi = 0.0, 1.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _min_jerk(mid) < s else (lo, mid)
    return 0.5 * (lo + hi)


def _stance_axes(yaw: float) -> np.ndarray:
    """(2, 2) rows: the x and y axes in the world of a frame turned by yaw [rad] (the stance sole's)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, s], [-s, c]])


class AroundSwing(SwingTrajectory):
    """A swing that goes around the stance sole instead of over it, one axis of the stance sole's frame after the other.

    In the stance sole's frame (origin ``stance_position`` (2,) [m], axes turned by ``stance_yaw`` [rad]) the sole
    moves along the axis ``first`` over the phase ``[0, lead]`` and along the other one over ``[start, 1]``, each
    with the minimum-jerk profile. ``first`` is the axis along which the target lies the farthest outside the
    distance ``clear`` (2,) [m] of the stance sole's centre (where the soles are apart: a sole size plus a
    clearance); ``start`` the phase at which the sole gets that far along it (``lead`` if the target is nearer).
    Until then the other coordinate keeps its lift-off value: a cross-over step goes back first, then sideways
    behind the stance sole; the step after it, sideways first while still ahead. The height and the yaw are
    :class:`SwingTrajectory`'s.

    Args:
        *args: as :class:`SwingTrajectory`.
        stance_position, stance_yaw: the stance sole's centre (2,) [m] and yaw [rad].
        clear: (2,) centre distances along x and y at which the soles are apart [m].
        lead: phase at which the motion along the first axis ends, in (0, 1).
        height: as :class:`SwingTrajectory`.
    """

    def __init__(self, *args, stance_position, stance_yaw: float, clear, lead: float = 0.6, height=0.05):
        super().__init__(*args, height=height)
        if not 0.0 < lead < 1.0:
            raise WholeBodyError(f"lead must be in (0, 1), got {lead}")
        axes = _stance_axes(stance_yaw)
        start = axes @ (self.p_lift[:2] - np.asarray(stance_position, dtype=float))
        travel = axes @ self._dp[:2]  # in the stance frame
        goal = start + travel
        clear = np.asarray(clear, dtype=float)
        first = int(np.argmax(np.abs(goal) - clear))
        self._axes = axes[[first, 1 - first]]
        self._travel = travel[[first, 1 - first]]
        self.lead, self.first = float(lead), first
        if abs(goal[first]) < clear[first] or abs(travel[first]) < 1e-12:
            fraction = 1.0
        else:
            fraction = (math.copysign(clear[first], goal[first]) - start[first]) / travel[first]
        self.start = self.lead * _min_jerk_inverse(fraction)

    def spans(self) -> list[np.ndarray]:
        return [self._travel[0] * self._axes[0], self._travel[1] * self._axes[1]]

    def _profiles(self, t):
        """Phase tau (n,), the minimum-jerk progress s, s_1, s_2 (n,) of the phase and of both axes, and their rates
        [1/s] at the times (n,)."""
        tau = self._phase(t)
        u_first = _unit(tau / self.lead)
        u_second = _unit((tau - self.start) / (1.0 - self.start))
        inside = (t > self.t_lift) & (t < self.t_touch)
        rates = []
        for u, scale in ((tau, 1.0), (u_first, 1.0 / self.lead), (u_second, 1.0 / (1.0 - self.start))):
            rates.append(30.0 * u * u * (1.0 - u) ** 2 * scale * self._inv_duration * inside)
        return tau, (_min_jerk(tau), _min_jerk(u_first), _min_jerk(u_second)), rates

    def sample(self, t):
        times = np.atleast_1d(np.asarray(t, dtype=float))
        tau, (s, s_1, s_2), _ = self._profiles(times)
        tau3, one_minus = tau * tau * tau, 1.0 - tau
        p = np.empty((len(times), 3))
        p[:, :2] = self.p_lift[:2] + np.outer(s_1 * self._travel[0], self._axes[0])
        p[:, :2] += np.outer(s_2 * self._travel[1], self._axes[1])
        p[:, 2] = self.p_lift[2] + s * self._dp[2] + self.height * (64.0 * tau3 * one_minus * one_minus * one_minus)
        yaw = self.yaw_lift + s * self._dyaw
        if np.ndim(t) == 0:
            return p[0], float(yaw[0])
        return p, yaw

    def velocity(self, t):
        times = np.atleast_1d(np.asarray(t, dtype=float))
        tau, _, (ds, ds_1, ds_2) = self._profiles(times)
        inside = (times > self.t_lift) & (times < self.t_touch)
        dbump = 192.0 * tau * tau * (1.0 - tau) ** 2 * (1.0 - 2.0 * tau) * self._inv_duration * inside
        v = np.empty((len(times), 3))
        v[:, :2] = np.outer(ds_1 * self._travel[0], self._axes[0]) + np.outer(ds_2 * self._travel[1], self._axes[1])
        v[:, 2] = ds * self._dp[2] + self.height * dbump
        if np.ndim(t) == 0:
            return v[0], float(ds[0] * self._dyaw)
        return v, ds * self._dyaw


def swing_path(
    t_lift: float,
    p_lift,
    yaw_lift: float,
    t_touch: float,
    p_touch,
    yaw_touch: float,
    height: float,
    stance_position,
    stance_yaw: float,
    sole_half_size,
    clearance: float = 0.02,
) -> SwingTrajectory:
    """The swing between two poses next to a stance sole: the straight :class:`SwingTrajectory` unless its sole
    would pass within ``clearance`` [m] of the stance sole (both soles (2,) ``sole_half_size`` [m], their yaws taken
    as the stance sole's), then the :class:`AroundSwing`."""
    half = np.asarray(sole_half_size, dtype=float)
    axes = _stance_axes(stance_yaw)
    base = np.asarray(stance_position, dtype=float)
    a = axes @ (np.asarray(p_lift, dtype=float)[:2] - base)
    b = axes @ (np.asarray(p_touch, dtype=float)[:2] - base)
    clear = 2.0 * half + clearance
    line = a + np.linspace(0.0, 1.0, 51)[:, None] * (b - a)
    args = (t_lift, p_lift, yaw_lift, t_touch, p_touch, yaw_touch)
    if not np.any(np.all(np.abs(line) < clear, axis=1)):
        return SwingTrajectory(*args, height=height)
    return AroundSwing(*args, stance_position=base, stance_yaw=stance_yaw, clear=clear, height=height)


class RetargetedSwing:
    """A swing whose touch-down target and time move while the foot is in the air (the WPG re-plans it).

    The position stays continuous: from the moment ``t_from`` [s] of a re-target, the correction
    ``new - old target`` is blended in with a minimum-jerk profile that reaches 1 at touch-down, so the
    foot lands on the new target with zero velocity and no jump.

    A re-timing (:meth:`retime`) keeps the path and changes the pace along it: the swing runs on a clock w(t)
    (the time of the trajectory planned at lift-off), w(t) = t until the first re-timing, then from each
    re-timing at t_a a cubic with w and w' continuous at t_a that reaches the planned touch-down at the new
    touch-down t_b with slope r_1 = beta (w(t_b) - w(t_a)) / (t_b - t_a), beta = min(1, 3 - alpha) (>= 0),
    alpha = w'(t_a) / that secant slope: monotone while alpha <= 3 (Fritsch-Carlson); beyond, w is held at
    touch-down once it gets there. Position and velocity stay continuous (the acceleration jumps by
    p'(w) w''); the foot lands at t_b with zero velocity, on the path's end.

    A re-target whose correction, blended in over the time left, would still be moving the sole by more than
    ``tolerance`` ``settle`` before touch-down is one the foot cannot make: the servos lag, the sole comes down short
    with the correction still running, and the leg then drags the loaded sole over the floor towards the target
    (measured on MuJoCo: a 10 cm re-target 0.2 s before touch-down landed 5-7 cm short and slid the stance sole
    8-9 cm). Such a correction is blended in to be complete ``settle`` before touch-down (the sole comes down onto
    the spot it is over), clipped to what that blend reaches at ``max_speed``; the swing then lands at ``p_touch``
    (where its path ends), short of the plan's target. Other corrections are blended in as above, and so is one
    that goes around the stance sole (a cross-over: clipped, it would land within the stance sole's clearance).

    Args:
        swing: the trajectory planned at lift-off.
        settle: how long before touch-down a correction is to be complete [s], >= 0; 0: no bound.
        max_speed: the sole speed such a correction may ask for [m/s], > 0.
        tolerance: the part of a correction left for the last ``settle`` that is let through [m], >= 0.
    """

    def __init__(self, swing: SwingTrajectory, settle: float = 0.0, max_speed: float = 1.5, tolerance: float = 0.005):
        if not (math.isfinite(settle) and settle >= 0.0):
            raise WholeBodyError(f"settle must be >= 0 [s], got {settle}")
        if not (math.isfinite(max_speed) and max_speed > 0.0):
            raise WholeBodyError(f"max_speed must be > 0 [m/s], got {max_speed}")
        if not (math.isfinite(tolerance) and tolerance >= 0.0):
            raise WholeBodyError(f"tolerance must be >= 0 [m], got {tolerance}")
        self.swing = swing
        self.settle, self.max_speed, self.tolerance = float(settle), float(max_speed), float(tolerance)
        # (t_from, end of the blend (both on the clock) [s], dp (3,), dyaw, split by axis or None)
        self._corrections: list[tuple] = []
        self._blends: tuple[list, list, list] = ([], [], [])  # the corrections' t_from, dp (3,) and dyaw, as lists
        self._warps: list[tuple[float, float, float, float, float]] = []  # (t_a, c0, c1, c2, c3) of w(t)
        self._lifts: list[tuple[float, float, float]] = []  # (t_from, t_touch [s], h [m]) of the re-lift (retime)
        # horizontal vectors (2,) [m]: every position of the path is p_lift + sum c_k v_k, c_k in [0, 1] (_apart)
        self._spans = [v.tolist() for v in swing.spans()]
        self.t_touch = swing.t_touch  # the touch-down time in force [s]
        self.p_touch = swing.p_touch.copy()
        self.yaw_touch = swing.yaw_touch

    def clock(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """The swing's clock w(t) (n,) [s] and its rate w'(t) (n,) at the times t (n,) [s]."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        w, rate = times.copy(), np.ones_like(times)
        for t_a, c0, c1, c2, c3 in self._warps:  # each from its t_a on (later re-timings start later)
            later = times >= t_a
            u = times[later] - t_a
            w[later] = c0 + u * (c1 + u * (c2 + u * c3))
            rate[later] = c1 + u * (2.0 * c2 + u * 3.0 * c3)
        if self._warps:
            held = (w >= self.swing.t_touch) | (times >= self.t_touch)
            w[held], rate[held] = self.swing.t_touch, 0.0
        return w, rate

    def retime(self, t_from: float, t_touch: float) -> None:
        """Land at ``t_touch`` [s] instead, from time ``t_from`` [s] on (t_from < t_touch; the lift-off stays).

        Landing later, a sole still in the air rises again to the clearance min(height, max_speed (t_touch - t_from)
        / LIFT_PEAK_RATE) [m] above its target, less the height it has at t_from (:meth:`_lift`): on the slowed
        clock alone the last part of the path, within 6 mm of the floor, would take the extra time, and the sole
        touched down while the plan still had it in the air (MuJoCo fuzz, issue 11; tests/test_fuzz_band.py)."""
        if abs(t_touch - self.t_touch) <= 1e-9:
            return
        if not t_from < t_touch:
            raise WholeBodyError(f"a swing re-timed at {t_from:.3f} s cannot land at {t_touch:.3f} s")
        (w_a,), (r0,) = self.clock(t_from)
        end = self.swing.t_touch
        duration = t_touch - t_from
        secant = (end - w_a) / duration
        if secant <= 0.0:  # on the clock the foot has landed already: it stays there
            r1 = 0.0
        else:
            r1 = secant * max(0.0, min(1.0, 3.0 - r0 / secant))
        c2 = (3.0 * secant - 2.0 * r0 - r1) / duration
        c3 = (r0 + r1 - 2.0 * secant) / (duration * duration)
        lift = 0.0
        if t_touch > self.t_touch and secant > 0.0:  # landing later, still in the air: it lifts clear again
            clearance = min(self.swing.height, self.max_speed * duration / LIFT_PEAK_RATE)
            lift = max(0.0, clearance - (float(self.sample(t_from)[0][2]) - float(self.p_touch[2])))
        if lift > 0.0 or self._lifts:
            self._lifts.append((float(t_from), float(t_touch), lift))
        self._warps.append((float(t_from), float(w_a), float(r0), c2, c3))
        self.t_touch = float(t_touch)

    def _lift(self, times: np.ndarray) -> np.ndarray:
        """The re-lift (n,) [m] added to the path's height at the times (n,) [s]: each re-timing at t_from blends
        the one in force out and a bump h 64 tau^3 (1 - tau)^3 in over [t_from, t_touch], tau = (t - t_from) /
        (t_touch - t_from), so that it is zero, with zero velocity and acceleration, at the touch-down in force."""
        lift = np.zeros_like(times)
        for t_from, t_touch, h in self._lifts:
            tau = _unit((times - t_from) / (t_touch - t_from))
            lift = lift * (1.0 - _min_jerk(tau)) + h * 64.0 * (tau * (1.0 - tau)) ** 3
        return lift

    def retarget(self, t_from: float, p_touch: npt.ArrayLike, yaw_touch: float, stance=None) -> None:
        """Move the touch-down target to ``p_touch`` (3,) [m], ``yaw_touch`` [rad] from time t_from [s] (a
        correction the foot cannot make before it comes down is bounded, see the class, unless it goes around the
        stance sole: a cross-over keeps the schedule below).

        ``stance``: (centre (2,) [m], yaw [rad], clear (2,) [m]) of the stance sole (``clear`` as
        :class:`AroundSwing`'s). When the correction blended in on every axis at once would bring the sole within
        ``clear`` of it on both axes, it is blended in one axis of the stance frame first (over the first 60 % of
        the time left), the other from when the sole is clear along the first (as :class:`AroundSwing`), or as far
        along it as the target if that is nearer (measured: 5 N more on the worst lateral phases than waiting for
        the first axis to end)."""
        p = np.asarray(p_touch, dtype=float)
        dp = p - self.p_touch
        dyaw = _wrap(yaw_touch - self.yaw_touch)
        if not (dp.any() or dyaw):
            return
        on_clock = float(self.clock(t_from)[0][0]) if self._warps else t_from
        if on_clock >= self.swing.t_touch - 1e-9:  # on the clock the foot has landed: it stays where it is
            return
        entry = (on_clock, self.swing.t_touch, dp, dyaw, None)
        around = None if stance is None else self._around(entry, p, *stance)
        if around is None or around[4] is None:  # not around the stance sole (a cross-over keeps its schedule)
            bounded = self._bounded(entry, t_from)
            if bounded is None:
                return
            if bounded is not entry:
                entry = bounded
                p = self.p_touch + entry[2]
                around = None if stance is None else self._around(entry, p, *stance)
        entry = entry if around is None else around
        self._corrections.append(entry)
        for column, value in zip(self._blends, (entry[0], entry[2].tolist(), entry[3]), strict=True):
            column.append(value)
        split = entry[4]
        self._spans += [entry[2][:2].tolist()] if split is None else [split[0][:2].tolist(), split[1][:2].tolist()]
        self.p_touch, self.yaw_touch = p, float(yaw_touch)

    def _bounded(self, entry, t_from: float):
        """The correction ``entry`` (as :meth:`_around`'s) complete ``settle`` before touch-down and at most
        ``max_speed`` if blended in until touch-down it would leave more than ``tolerance`` for that time (the entry
        itself otherwise; None if nothing is left to blend in)."""
        on_clock, end, dp, dyaw, _ = entry
        left = max(self.t_touch - t_from, 1e-9)  # [s] of real time
        norm = math.hypot(dp[0], dp[1])
        if not (self.settle > 0.0 and norm * (1.0 - _min_jerk(max(0.0, 1.0 - self.settle / left))) > self.tolerance):
            return entry
        window = left - self.settle  # [s] of real time for the correction
        dp = dp.copy()
        if window * (end - on_clock) > 1e-9 * left:
            dp[:2] *= min(1.0, self.max_speed * window / (_MIN_JERK_PEAK * norm))
            end = on_clock + window / left * (end - on_clock)
        elif dyaw:  # the sole is coming down: it stays over its spot, only the yaw is blended in
            dp[:2] = 0.0
        else:
            return None
        return (on_clock, end, dp, dyaw, None)

    def _around(self, entry, target, centre, yaw, clear, lead: float = 0.6):
        """The correction ``entry`` (t_from and the blend's end on the clock, dp, dyaw, None), split by axis of the
        stance frame if blended in at once it would sweep the sole over the stance sole: its last item is then
        (first (3,), second (3,), end of the first [s], start of the second [s])."""
        t_from, t_end, dp, dyaw, _ = entry
        axes = _stance_axes(yaw)
        centre, clear = np.asarray(centre, dtype=float), np.asarray(clear, dtype=float)
        if self._apart(dp, centre, axes, clear):
            return entry
        grid = np.linspace(t_from, t_end, 41)
        base = self._sample_on_clock(grid)[0]

        def local(path):
            return (path[:, :2] - centre) @ axes.T

        tau = (grid - t_from) / (t_end - t_from)
        if not np.any(np.all(np.abs(local(base + _min_jerk(tau)[:, None] * dp)) < clear, axis=1)):
            return entry
        goal = axes @ (target[:2] - centre)
        first = int(np.argmax(np.abs(goal) - clear))
        along = np.zeros(3)
        along[:2] = axes[first] * (axes[first] @ dp[:2])
        end = t_from + lead * (t_end - t_from)
        progress = _min_jerk(_unit((grid - t_from) / (end - t_from)))
        moved = local(base + progress[:, None] * along)[:, first]
        # sideways from where the sole is clear, or as far along as its landing spot if that is nearer (the spot
        # itself is apart from the stance sole: the sweep keeps the landing's distance, less 2 mm)
        outside = np.abs(moved) >= min(clear[first], abs(goal[first]) - 0.002)
        later = np.flatnonzero(outside & (np.sign(moved) == np.sign(goal[first])))
        start = float(grid[later[0]]) if len(later) and outside[later[0] :].all() else end
        return (t_from, t_end, dp, dyaw, (along, dp - along, end, min(start, end)))

    def _apart(self, dp: np.ndarray, centre: np.ndarray, axes: np.ndarray, clear: np.ndarray) -> bool:
        """Whether the path with the correction ``dp`` (3,) [m] blended in stays, at every time and whatever the
        blends, beyond ``clear`` (2,) [m] (+ 1 nm) of ``centre`` (2,) [m] along one of the ``axes`` (2, 2) rows: its
        positions are p_lift + sum c_k v_k over :attr:`_spans` and dp, c_k in [0, 1], so their coordinate along an
        axis lies within the sums of the negative and of the positive projections. A conservative test: False
        says nothing (:meth:`_around` then samples the path)."""
        spans = [*self._spans, dp[:2].tolist()]
        lift = (self.swing.p_lift[:2] - centre).tolist()
        for (ax, ay), c in zip(axes.tolist(), clear.tolist(), strict=True):
            lo = hi = ax * lift[0] + ay * lift[1]
            for vx, vy in spans:
                x = ax * vx + ay * vy
                if x < 0.0:
                    lo += x
                else:
                    hi += x
            if lo > c + 1e-9 or hi < -c - 1e-9:
                return True
        return False

    def _sample_on_clock(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions (n, 3) and yaws (n,) at the swing clock's times (n,) [s]."""
        p, yaw = self.swing.sample(times)
        if not self._corrections:
            return p, yaw
        t_touch = self.swing.t_touch
        froms, dps, dyaws = (np.array(column) for column in self._blends)
        # every correction's blend until touch-down at once (n, k): element by element the same operations
        s = _min_jerk(_unit((times[:, None] - froms) / (t_touch - froms)))
        moves, turns = s[:, :, None] * dps, s * dyaws
        for k, (t_from, t_end, dp, _, split) in enumerate(self._corrections):  # added in order, as made
            if split is not None:
                first, second, end, start = split
                p += _min_jerk(_unit((times - t_from) / (end - t_from)))[:, None] * first
                p += _min_jerk(_unit((times - start) / (t_end - start)))[:, None] * second
            elif t_end == t_touch:
                p += moves[:, k]
            else:
                p += _min_jerk(_unit((times - t_from) / (t_end - t_from)))[:, None] * dp
            yaw += turns[:, k]
        return p, yaw

    def sample(self, t: float | npt.ArrayLike) -> tuple[np.ndarray, float | np.ndarray]:
        """Sole position and yaw at time t [s]: (3,) [m] and [rad] for a scalar t, (n, 3) and (n,) for (n,)."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        clock = self.clock(times)[0] if self._warps else times
        p, yaw = self._sample_on_clock(clock)
        if self._lifts:
            p[:, 2] += self._lift(times)
        if np.ndim(t) == 0:
            return p[0], float(yaw[0])
        return p, yaw
