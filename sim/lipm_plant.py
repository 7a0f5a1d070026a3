"""``plant=lipm``: the ideal plant (:class:`wpg.lipm_plant.LipmPlant`) behind the :class:`Plant` interface.

The CoM follows the plan's jerk exactly; the feet are where the plan puts them (a swinging foot moves
on a straight line with a sine lift); the measured ZMP is the true ZMP of eq. (6) under the wrench actually
applied. The applied wrench is the scheduled one, plus the partner's pull (:mod:`sim.partner`) at the CoM, plus
a leader's wrench reference (``plan.sample_wrench(t)`` when ``plan.wrench_reference`` is not None, eq. 27-30)
as if the hands realised it perfectly. The WPG is given that applied wrench as its measurement (a "known
wrench"); the baseline formulation discards it, but the plant's ZMP still has it. The ideal plant cannot fall:
a ZMP outside the support is reported as ``max_zmp_violation_m``; only a diverging CoM (far from both feet) ends
the episode.
"""

from __future__ import annotations

import math

import numpy as np

from wpg.lipm_plant import LipmPlant
from wpg.mpc import standing_feet
from wpg.plan import Plan

from .errors import SimError
from .partner import SpringPartner
from .plant import SIDES, Measurement, Plant, Rows

SWING_HEIGHT = 0.05  # [m], drawing only
DIVERGENCE = 1.0  # CoM farther than this from both soles' centre = diverged [m]


def _yaw_quaternion(yaw: np.ndarray) -> np.ndarray:
    """(..., 4) xyzw quaternions of rotations ``yaw`` [rad] about z."""
    yaw = np.asarray(yaw, dtype=float)
    q = np.zeros((*yaw.shape, 4))
    q[..., 2] = np.sin(yaw / 2.0)
    q[..., 3] = np.cos(yaw / 2.0)
    return q


class LipmPlantAdapter(Plant):
    """The ideal LIPM plant, logged at ``run.rates.control_dt``.

    Args:
        run: the validated :class:`sim.config.RunConfig`.
    """

    name = "lipm"
    BODIES = ("com", "left_foot", "right_foot")

    def __init__(self, run) -> None:
        self.model = run.wpg.model
        self.schedule = run.scenario.wrenches
        if any(e.point != "com" for e in self.schedule.events):
            raise SimError("plant 'lipm' applies wrenches at the CoM only; valid wrench points for it: com")
        self.dt = run.rates.control_dt
        self.period = run.wpg.period
        self.feet_width = run.robot.feet_width
        self.sole = np.array([run.wpg.feet.sole_half_length, run.wpg.feet.sole_half_width])
        self.partner_spec = run.scenario.partner
        self.partner: SpringPartner | None = None
        self.plan: Plan | None = None  # the plan being executed (its wrench reference is applied)
        self.plant: LipmPlant | None = None
        self._cause: str | None = None

    def start(self) -> Measurement:
        feet = standing_feet(width=self.feet_width)
        mid = (feet["left"].position + feet["right"].position) / 2.0
        self.plant = LipmPlant(self.model, np.array([[mid[0], 0.0, 0.0], [mid[1], 0.0, 0.0]]))
        spec = self.partner_spec  # a following partner is the ideal one here: it yields the wrench reference
        self.partner = None if spec is None or spec.kind != "spring" else spec.attach(mid)
        self.plan = None
        self._cause = None
        m = self.measure(0.0)
        m.feet = feet
        return m

    def _wrench(self, t: float) -> np.ndarray:
        """The wrench applied at the CoM at time t [s]: schedule + partner + the plan's wrench reference."""
        wrench = self.schedule.total_at_com(t, self._com3())
        if self.partner is not None:
            wrench += self.partner.wrench(t, self.plant.state)
        if self.plan is not None and self.plan.wrench_reference is not None:
            wrench += self.plan.sample_wrench(np.array([t]))[0]
        return wrench

    def _com3(self) -> np.ndarray:
        return np.array([self.plant.state[0, 0], self.plant.state[1, 0], self.model.com_height])

    def measure(self, t: float) -> Measurement:
        return Measurement(t=t, com_state=self.plant.state.copy(), wrench=self._wrench(t))

    def _feet_at(self, plan: Plan, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sole poses (2, 3), heights (2,) and contacts (2,) at time t [s] as the plan has them."""
        pose, z, contact = np.zeros((2, 3)), np.zeros(2), np.ones(2, dtype=bool)
        for i, side in enumerate(SIDES):
            kind, where = plan.foot(side, t)
            if kind == "stance":
                pose[i] = (*where.position, where.yaw)
                continue
            s = (t - where.liftoff_time) / (where.landing_time - where.liftoff_time)
            a, b = where.start, where.target
            pose[i, :2] = (1.0 - s) * a.position + s * b.position
            pose[i, 2] = a.yaw + s * math.remainder(b.yaw - a.yaw, math.tau)
            z[i] = SWING_HEIGHT * math.sin(math.pi * s)
            contact[i] = False
        return pose, z, contact

    def run(self, plan: Plan, t0: float, t1: float) -> Rows:
        n = max(1, round((t1 - t0) / self.dt))
        t = t0 + self.dt * np.arange(n)
        self.plan = plan
        rows = Rows.zeros(t)
        com, vel, wrench, zmp = rows.com, rows.com_velocity, rows.wrench, rows.zmp_measured
        feet, feet_z, contact = rows.feet, rows.feet_z, rows.contact
        states, zmps = plan.sample_many(t)
        rows.com_planned[:], rows.zmp_planned[:] = states[:, :, 0], zmps
        for i, tau in enumerate(t):
            state = self.plant.state
            com[i] = self._com3()
            vel[i] = state[:, 1]
            wrench[i] = self._wrench(tau)
            zmp[i] = self.plant.zmp(wrench[i])
            feet[i], feet_z[i], contact[i] = self._feet_at(plan, tau)
            k = min(int((tau - plan.t0) / plan.period + 1e-9), len(plan.jerk) - 1)
            self.plant.advance(plan.jerk[k], self.dt)
        self._check(feet[-1])
        translation = np.zeros((n, len(self.BODIES), 3))
        translation[:, 0] = com
        translation[:, 1:, :2] = feet[:, :, :2]
        translation[:, 1:, 2] = feet_z + 0.01
        quaternion = _yaw_quaternion(np.concatenate([np.zeros((n, 1)), feet[:, :, 2]], axis=1))
        rows.extra = {"body_translation": translation, "body_quaternion": quaternion}
        return rows

    def _check(self, feet: np.ndarray) -> None:
        state = self.plant.state
        if not np.all(np.isfinite(state)):
            self._cause = "CoM state is not finite"
            return
        distance = float(np.linalg.norm(state[:, 0] - feet[:, :2].mean(axis=0)))
        if distance > DIVERGENCE:
            self._cause = f"CoM diverged: {distance:.2f} m from the feet's centre (> {DIVERGENCE:g} m)"

    def fall_cause(self) -> str | None:
        return self._cause

    def log_geometry(self, recorder) -> None:
        """A sphere for the point mass, the soles as boxes."""
        from .recording import Shape

        half = (*self.sole, 0.01)
        com, left, right = self.BODIES
        recorder.log_bodies(
            {
                com: [Shape(com, "sphere", (0.06,), (230, 120, 40))],
                left: [Shape(left, "box", half, (60, 120, 220))],
                right: [Shape(right, "box", half, (220, 60, 60))],
            }
        )
