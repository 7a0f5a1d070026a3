"""The result of one WPG tick, sampled at any time inside its horizon."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import WpgError
from .gait import Footprint, GaitTiming, Timeline
from .model import LipmModel, triple_integrator, zmp_of
from .solver import QpSolution


@dataclass(frozen=True)
class PlannedStep:
    """A step of the plan: the ``side`` foot leaves ``start`` at ``liftoff_time`` [s] and lands on
    ``target`` at ``landing_time`` [s]."""

    index: int
    side: str
    liftoff_time: float
    landing_time: float
    start: Footprint
    target: Footprint


@dataclass
class Plan:
    """CoM jerks, footsteps and the wrench of one tick.

    Attributes:
        t0: tick time [s]; the plan covers ``[t0, t0 + N T]``.
        period: sampling period T [s].
        state0: (2, 3) CoM state at t0.
        jerk: (N, 2) CoM jerk of each interval [m/s^3]; ``jerk[0]`` is the control to apply now.
        wrench: (N, 6) external wrench the plan assumes on each interval (predicted, or chosen by
            the leader) [N, N m].
        wrench_reference: ``wrench`` when the leader chose it (eq. 27), else None.
        com_reference: (N, 2, 3) the leader's CoM reference at the samples, else None.
        zmp_height: (N,) ``m c^z / (m g - f^z)`` of each interval [m].
        zmp_offset: (N, 2) ZMP shift from the wrench of each interval [m].
        feet: the footprints on the ground at t0 (a swinging foot: where it lifted off).
        steps: the step in the air at t0 (if any), then the free steps of the horizon.
        timing: the step timing the plan was made with (a :class:`wpg.gait.Timeline` once re-timed).
    """

    t0: float
    period: float
    state0: np.ndarray
    jerk: np.ndarray
    wrench: np.ndarray
    zmp_height: np.ndarray
    zmp_offset: np.ndarray
    feet: dict[str, Footprint]
    steps: tuple[PlannedStep, ...]
    timing: GaitTiming | Timeline
    model: LipmModel
    formulation: str = ""
    solution: QpSolution | None = None
    build_us: float = 0.0
    solve_us: float = 0.0
    relaxed: bool = False  # solved without the relaxable constraints
    viable: bool = True  # False: no plan ended capturable, this one violates the least (WpgConfig.viability)
    sample_states: np.ndarray | None = None  # (N + 1, 2, 3) at t0 .. t0 + N T; rolled out if None
    wrench_reference: np.ndarray | None = None  # (N, 6) when the wrench is a QP variable (leader): = wrench
    com_reference: np.ndarray | None = None  # (N, 2, 3) the leader's CoM reference at t0 + T .. t0 + N T

    def __post_init__(self):
        if self.sample_states is None:
            A, B = triple_integrator(self.period)
            states = np.empty((len(self.jerk) + 1, 2, 3))
            states[0] = self.state0
            for k, u in enumerate(self.jerk):
                states[k + 1] = states[k] @ A.T + u[:, None] * B
            self.sample_states = states
        self._states = self.sample_states

    @property
    def horizon_end(self) -> float:
        """End of the horizon [s]."""
        return self.t0 + len(self.jerk) * self.period

    def _intervals(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Interval index k (n,) of each time (n,) [s] and the time tau (n,) [s] elapsed in it."""
        first, last = float(np.minimum.reduce(times)), float(np.maximum.reduce(times))  # NaN if one is
        if not (first >= self.t0 - 1e-9 and last <= self.horizon_end + 1e-9):
            bad = first if not first >= self.t0 - 1e-9 else last
            raise WpgError(
                f"plan of t0 = {self.t0:.3f} s covers [{self.t0:.3f}, {self.horizon_end:.3f}] s, not t = {bad:.3f} s"
            )
        k = ((times - self.t0) / self.period + 1e-9).astype(int)  # floor, as the quotient is > -1
        np.minimum(k, len(self.jerk) - 1, out=k)
        return k, times - self.t0 - k * self.period

    def sample_many(self, times) -> tuple[np.ndarray, np.ndarray]:
        """CoM states (n, 2, 3) ``[[x, x', x''], [y, y', y'']]`` and planned ZMPs (n, 2) [m] at the times (n,) [s].

        Constant jerk on each interval (eq. 8); the ZMP by eq. 6 with the interval's wrench; at a sample instant
        the ZMP belongs to the interval that ends there.
        """
        times = np.asarray(times, dtype=float).reshape(-1)
        k, tau = self._intervals(times)
        s0, jerk = self._states[k], self.jerk[k]  # (n, 2, 3), (n, 2)
        tau = tau[:, None]
        half_tau2 = tau * tau / 2.0
        sixth_tau3 = half_tau2 * tau / 3.0
        states = np.empty_like(s0)
        states[:, :, 0] = s0[:, :, 0] + tau * s0[:, :, 1] + half_tau2 * s0[:, :, 2] + sixth_tau3 * jerk
        states[:, :, 1] = s0[:, :, 1] + tau * s0[:, :, 2] + half_tau2 * jerk
        states[:, :, 2] = s0[:, :, 2] + tau * jerk
        zk = np.where((tau[:, 0] <= 1e-12) & (k > 0), k - 1, k)
        return states, zmp_of(states[:, :, 0], states[:, :, 2], self.zmp_height[zk], self.zmp_offset[zk])

    def sample_wrench(self, times) -> np.ndarray:
        """The wrench (n, 6) the plan assumes at the times (n,) [s] (its interval's, as for the ZMP); for a leader
        with the wrench as variable, the reference the whole-body layer must realise [N, N m]."""
        times = np.asarray(times, dtype=float).reshape(-1)
        k, tau = self._intervals(times)
        return self.wrench[np.where((tau <= 1e-12) & (k > 0), k - 1, k)]

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """CoM state (2, 3) and planned ZMP (2,) at time t [s] (:meth:`sample_many` at one time)."""
        states, zmp = self.sample_many(t)
        return states[0], zmp[0]

    def com_state(self, t: float) -> np.ndarray:
        """(2, 3) CoM ``[[x, x', x''], [y, y', y'']]`` at time t [s]."""
        return self.sample(t)[0]

    def zmp(self, t: float) -> np.ndarray:
        """Planned ZMP (2,) at time t [s] (eq. 6 with the interval's wrench)."""
        return self.sample(t)[1]

    @property
    def zmp_samples(self) -> np.ndarray:
        """(N, 2) planned ZMP at the samples t0 + T .. t0 + N T."""
        s = self._states[1:]
        return zmp_of(s[:, :, 0], s[:, :, 2], self.zmp_height, self.zmp_offset)

    def foot(self, side: str, t: float) -> tuple[str, Footprint | PlannedStep]:
        """Where the ``side`` foot is at time t [s]: ("stance", Footprint) or ("swing", PlannedStep)."""
        current = self.feet[side]
        for step in self.steps:
            if step.side != side:
                continue
            if t < step.liftoff_time:
                break
            if t < step.landing_time:
                return "swing", step
            current = step.target
        return "stance", current

    def next_step(self, t: float) -> PlannedStep | None:
        """The first step that lands after t [s], if the horizon holds one."""
        return next((s for s in self.steps if s.landing_time > t), None)
