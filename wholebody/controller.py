"""The robot's controller at the control rate: sensor readings and a WPG plan in, joint targets out.

No simulator inside: it reads what a real robot measures (joint encoders, the IMU, the force/torque sensors,
:class:`wholebody.estimation` parses them) and the base pose of a named estimator (``ground_truth`` is an
explicit, privileged choice; ``kinematic`` hangs the base from the sole that carries more of the weight, at
the position the last estimate gave that sole when it took over, and takes the orientation from the IMU). So
the same controller drives MuJoCo (``sim.mujoco_plant``), another simulator or a robot.

Per control step (:meth:`WalkingController.step`): the plan sampled at the step (CoM, ZMP, soles with swing
trajectories), the stabiliser correcting the CoM reference from the measured CoM and ZMP, one step of the
whole-body IK on the controller's own model, and the joint targets: the IK's plus the stand pose's static sag
fed forward, plus an integral of each joint's tracking error (``sag_gain``): a position servo sags under load
by torque / kp, and a couple on the pelvis (Fig. 1b's -90 N m) loads the hips and knees of the stance leg by the
whole couple; without that integral the sag changes from step to step and the robot fell at 4.5 s. After the
plant has stepped, :meth:`WalkingController.sense` reads the sensors (configuration, measured ZMP).

Every WPG period (:meth:`WalkingController.measure`): the CoM state for the WPG (the playing plan's state,
corrected by ``state_feedback`` times the measured error), the external wrench at the CoM that the wrist F/T
sensors see (quasi-static transformation, paper IV-A) and the measured poses of the soles that just landed.

Sole feedback (``ControllerOptions.sole_feedback``, the adaptive gait): a fast swing can spin the stance sole
(0.14-0.36 rad) and slide it (2-5 cm) on one corner (measured on soles without torsional friction), where the plan
keeps it. :meth:`WalkingController.measure` then
also reports (``ControllerMeasurement.moved``) each sole the plan has on the ground whose measured pose (position and
yaw) is more than ``SOLE_MOVED`` / ``SOLE_TURNED`` from the footprint the WPG knows (the plan's, or the last one
reported for that stance), for the WPG to plan its ZMP rectangles around it at this tick (``wpg.land`` before the
tick), and a landing sole's measured yaw when it is more than ``LANDING_TURNED`` from the planned one (from the next
tick, as the landing). The IK held the sole's target at the old footprint while the real sole moved: its model of the
robot is the real one displaced by the slip (so are the CoM and the swing sole). Once a plan has the reported
footprint, the target moves from where it was to it at ``BLEND_SPEED`` / ``BLEND_RATE`` at most (faster when the
sole lifts off sooner), done by the sole's next lift-off (a jump moves the stance leg's joint targets in one control
step: a kick); a swing that lifts the sole at once starts from its last target.
"""

from __future__ import annotations

import math
import time
from bisect import bisect_left
from dataclasses import dataclass, field

import numpy as np

from wpg.gait import Footprint
from wpg.plan import Plan

from .errors import WholeBodyError
from .estimation import ComEstimator, ComState, HandWrenchEstimator, ZmpEstimate, ZmpEstimator, make_base_estimator
from .hands import HandAdmittance, HandGains
from .ik import IKTargets, IKWeights, SoleTarget, WholeBodyIK
from .model import RobotModel, fast_index
from .stabilizer import ComZmpStabilizer, StabilizerGains
from .swing import RetargetedSwing, swing_path

SIDES = ("left", "right")
SOLES = {"left": "left_sole", "right": "right_sole"}
SOLE_CLEARANCE = 0.02  # [m] a swing sole's path keeps this far from the stance sole (wholebody.swing.swing_path)
# A swing's re-target is to be complete SETTLE [s] before touch-down, at most SWING_SPEED [m/s] (wholebody.swing.
# RetargetedSwing): the sole meets the ground ~0.07 s before its landing time, and the position servos lag ~20 ms x
# the sole's speed; a 10 cm re-target 0.2 s before touch-down, blended in until touch-down, landed 5-7 cm short.
# 0.8 m/s: the nominal swing peaks at ~0.45 m/s (tracked within 3 mm); 0.6 and 1.5 m/s held less (push_recovery).
# Only a correction that would leave more than SETTLE_TOLERANCE [m] for the last SETTLE is bounded: the unpushed
# episodes re-target up to 4.45 cm that late (carry_follow at 11.3 s; fig1a 1.4 cm) and keep their rows bit for bit
# (with 5 mm: the same thresholds but +x at 2.0 s, 80 against 55 N, and the collaboration episodes' rows move).
SETTLE = 0.1
SWING_SPEED = 0.8
SETTLE_TOLERANCE = 0.045
# Sole feedback (ControllerOptions.sole_feedback, the module docstring): a sole on the ground is reported once its
# measured pose is SOLE_MOVED [m] or SOLE_TURNED [rad] from the footprint the WPG knows; a landing sole's yaw is the
# measured one beyond LANDING_TURNED [rad] (below it a settling sole's yaw is noise; once settled, from the next
# period, SOLE_TURNED applies to it as to any sole on the ground). The IK's target of a reported
# stance sole moves to it at BLEND_SPEED [m/s] and BLEND_RATE [rad/s] at most, and is there by the sole's lift-off
# (faster when that comes sooner).
SOLE_MOVED = 0.005
SOLE_TURNED = 0.02
LANDING_TURNED = 0.1
BLEND_SPEED = 0.2
BLEND_RATE = 1.0


def _turn(a: float, b: float) -> float:
    """The yaw a minus b, wrapped into [-pi, pi] [rad]."""
    return math.remainder(a - b, math.tau)


def _yaw(rotation: np.ndarray) -> float:
    return math.atan2(rotation[1, 0], rotation[0, 0])


@dataclass(frozen=True)
class ControllerOptions:
    """The controller's settings.

    Attributes:
        estimator: base estimator, ``ground_truth`` (privileged: needs the simulator's data) or ``kinematic``.
        state_feedback: share of the measured CoM error fed back into the WPG's state, in [0, 1].
        swing_height: apex of the swing foot above the ground [m].
        contact_force: a sole counts as on the ground above this normal force [N].
        stabilizer: the stabiliser's gains (None: no stabiliser).
        ik_weights: the IK's task weights.
        sag_gain: integral gain on each joint's tracking error [1/s], 0 = off.
        sag_limit: bound of that integral [rad].
        sole_feedback: report the soles on the ground that moved from their footprint (and a landing sole's
            measured yaw), and move the IK's target of such a stance sole to its report (the module docstring).
    """

    estimator: str = "ground_truth"
    state_feedback: float = 0.0
    swing_height: float = 0.05
    contact_force: float = 5.0
    stabilizer: StabilizerGains | None = StabilizerGains()
    ik_weights: IKWeights = IKWeights()
    sag_gain: float = 5.0
    sag_limit: float = 0.1
    sole_feedback: bool = False

    def __post_init__(self):
        if not self.sag_gain >= 0.0:
            raise WholeBodyError(f"plant.sag_gain must be >= 0 [1/s], got {self.sag_gain:g}")
        if not 0.0 <= self.state_feedback <= 1.0:
            raise WholeBodyError(f"plant.state_feedback must be in [0, 1], got {self.state_feedback:g}")


@dataclass
class ControllerMeasurement:
    """What the controller tells the WPG every period.

    Attributes:
        com_state: (2, 3) CoM ``[[x, x', x''], [y, y', y'']]`` for the WPG [m, m/s, m/s^2].
        wrench: (6,) external wrench at the CoM seen by the wrist F/T sensors ``[f, n]`` [N, N m] (zero when the
            controller reads no hand sensor).
        feet: measured footprints of the steps that landed since the last period (the planned yaw, or with
            ``sole_feedback`` the measured one beyond ``LANDING_TURNED``).
        moved: with ``sole_feedback``, the measured pose (position [m], yaw [rad]) of each sole on the ground
            (already a known footprint of the WPG) that moved from the footprint the WPG knows, for the WPG's tick.
    """

    com_state: np.ndarray
    wrench: np.ndarray
    feet: dict[str, Footprint]
    moved: dict[str, Footprint] = field(default_factory=dict)


class WalkingController:
    """Plan + sensor readings -> joint targets, every ``dt``.

    Args:
        robot: the controller's own model of the robot.
        dt: control period [s].
        com_height: the CoM height the IK holds [m] (the WPG's c^z).
        options: the settings.
        ground_truth: the simulator's data, for ``options.estimator == "ground_truth"`` only (privileged).
        read_hands: estimate the wrist wrench at every :meth:`measure` (the scenario has hand interaction).
        hands: the hand admittance's gains (:mod:`wholebody.hands`): the IK then holds the hands in front of the
            torso, and they realise the plan's wrench reference when it has one; None: no hand task (the arms
            follow the posture).

    Raises:
        WholeBodyError: an unknown estimator.
    """

    def __init__(
        self,
        robot: RobotModel,
        dt: float,
        com_height: float,
        options: ControllerOptions | None = None,
        ground_truth=None,
        read_hands: bool = False,
        hands: HandGains | None = None,
    ) -> None:
        self.options = options = options or ControllerOptions()
        self.robot, self.dt, self.com_height, self.read_hands = robot, dt, com_height, read_hands
        self.stabilizer = ComZmpStabilizer(options.stabilizer) if options.stabilizer is not None else None
        self.ik = WholeBodyIK(robot, weights=options.ik_weights)
        self.com_estimator = ComEstimator(robot)
        self.zmp_estimator = ZmpEstimator(robot, min_normal_force=options.contact_force)
        self.hand_estimator = HandWrenchEstimator(robot)
        self.hands: HandAdmittance | None = None
        if hands is not None:  # nominal hand places: the stand pose's, relative to its CoM
            d = robot.mj_data
            sites = [robot.site_id(f"{side}_hand") for side in SIDES]
            robot.update(robot.mj_model.key_qpos[robot.keyframe_id("stand")])
            self.hands = HandAdmittance(d.site_xpos[sites] - d.subtree_com[1], hands)
        self._hand_forces = [[0.0] * 3, [0.0] * 3]  # the environment's forces on the hands at the last sense() [N]
        if options.estimator == "ground_truth":
            self.base = make_base_estimator("ground_truth", sim_data=ground_truth)
        else:
            self.base = make_base_estimator(options.estimator, model=robot)
        self._sole_site = {side: robot.site_id(site) for side, site in SOLES.items()}
        self._sole_half = robot.mj_model.geom("left_sole").size[:2].copy()  # [m]
        self._sole_fz = {side: robot.sensor_slice(f"{side}_sole_force", 3).start + 2 for side in SOLES}
        m = robot.mj_model
        key = robot.keyframe_id("stand")
        # Static sag of the position actuators at the stand pose, fed forward (see the model README).
        self._ctrl_offset = m.key_ctrl[key] - m.key_qpos[key][robot.actuator_qpos_adr]
        self._sag = np.zeros(m.nu)
        self._joint_qpos = fast_index(robot.actuator_qpos_adr)  # encoders -> controller qpos / qvel
        self._joint_dofs = fast_index(robot.actuator_dof_adr)
        self.qpos = np.zeros(m.nq)  # the estimated configuration
        self.qvel = np.zeros(m.nv)
        self._sensors = None
        self._vector: np.ndarray | None = None
        self._swings: dict[tuple[int, str], RetargetedSwing] = {}
        # side -> (the plan's target (2,), where the swing put the sole (2,)) [m] of a swing that landed short
        self._short: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._sole_z = 0.0
        # sole_feedback: side -> the footprint the WPG knows for the sole's stance (the last one reported for it)
        self._told: dict[str, Footprint] = {}
        self._reported: dict[str, list[Footprint]] = {"left": [], "right": []}  # in the sole's stance
        self._blending: set[str] = set()  # sides whose stance target is moving to its footprint
        self._plan: Plan | None = None
        self._plan_end: tuple[float, np.ndarray] = (math.nan, np.zeros((2, 3)))  # (t [s], plan's CoM state)
        self._stance = "left"
        self._anchor: tuple[str, np.ndarray] | None = None  # (side, position [m]) of the sole the base hangs from
        self._zmp_measured: tuple[float, float] | None = None
        self._feet0: dict[str, Footprint] = {}
        self._period: tuple = ()
        self._target_com = np.array([0.0, 0.0, com_height])
        left, right = SoleTarget(np.zeros(3)), SoleTarget(np.zeros(3))
        self._targets = (IKTargets(self._target_com, left, right), left, right)  # the IK's targets (step)
        self.ik_ms = 0.0  # the last IK step's duration [ms]

    # ---- estimation -----------------------------------------------------------------------------------
    def _estimate(self, readings, now: float) -> None:
        """Configuration (qpos, qvel) from encoders + the base estimator, and its kinematics (the model's site
        poses and CoM position, which the estimators and the stabiliser read)."""
        s, self._vector = readings
        self._sensors = s
        q, dq = self.qpos, self.qvel
        q[self._joint_qpos] = s.q
        dq[self._joint_dofs] = s.dq
        if self.options.estimator == "ground_truth":
            q[:7], dq[:6] = self.base.estimate(q[7:])
        else:
            stance = self._stance_footprint(now)
            if self._anchor is None:
                self._anchor = (stance.side, np.array([*stance.position, self._sole_z]))
            else:
                side, vector = self._anchor[0], self._vector
                other = "right" if side == "left" else "left"
                if -vector[self._sole_fz[other]] > -vector[self._sole_fz[side]]:
                    # the other sole carries more of the weight now: the base hangs from it, anchored where the
                    # last estimate has it (the estimate stays continuous; a sole that unloads may slide)
                    self._anchor = (other, self.robot.mj_data.site_xpos[self._sole_site[other]].copy())
            q[:7], dq[:6] = self.base.estimate(
                q[7:],
                imu_quat=s.quat,
                stance=self._anchor[0],
                stance_position=self._anchor[1],
                stance_yaw=stance.yaw,
                t=s.time,
            )
        self.robot.update(q)

    def _com_state(self) -> ComState:
        """CoM position and velocity of the last estimate's configuration (Pinocchio)."""
        return self.com_estimator.estimate(self.qpos, self.qvel)

    def _stance_footprint(self, now: float) -> Footprint:
        if self._plan is None:
            return self._feet0[self._stance]
        for side in (self._stance, "right" if self._stance == "left" else "left"):
            kind, where = self._plan.foot(side, now)
            if kind == "stance":
                self._stance = side
                return where
        return self._plan.feet[self._stance]

    # ---- the controller's interface -------------------------------------------------------------------
    def start(self) -> dict[str, Footprint]:
        """Forget the last episode; the footprints (left, right) of the model's stand pose."""
        self._sag[:] = 0.0
        if self.hands is not None:
            self.hands.reset()
        self.ik.reset()
        self._plan = None
        self._swings.clear()
        self._short.clear()
        self._period = ()
        self._told.clear()
        for reported in self._reported.values():
            reported.clear()
        self._blending.clear()
        self._zmp_measured, self._stance, self._anchor = None, "left", None
        if self.stabilizer is not None:
            self.stabilizer.reset()
        feet = {}
        d = self.ik.configuration.data
        for side, site in SOLES.items():
            sid = self.robot.site_id(site)
            feet[side] = Footprint(side, d.site_xpos[sid][:2].copy(), _yaw(d.site_xmat[sid].reshape(3, 3)))
            self._sole_z = float(d.site_xpos[sid][2])
        self._feet0 = feet
        return feet

    def measure(self, t: float, readings, now: float) -> ControllerMeasurement:
        """What the WPG needs at its tick at t [s], from the sensor ``readings`` taken at ``now`` [s].

        The CoM state is the playing plan's state at t, its position and velocity corrected by ``state_feedback``
        (0.1) times the measured error; the acceleration is the plan's. Re-initialising fully from the
        measurement restarted the WPG from a CoM that lags its reference and drifted (positive feedback through
        the tracking lag); no correction leaves the WPG blind to errors it could step against. The fast loop is
        the stabiliser's; the acceleration is not measured (too noisy), so the WPG's state stays continuous in
        c'' and the jerk it plans stays bounded.
        """
        self._estimate(readings, now)
        com = self._com_state()
        measured = np.array([[com.position[0], com.velocity[0], 0.0], [com.position[1], com.velocity[1], 0.0]])
        if self._plan is None:
            state = measured
        else:
            end, state = self._plan_end
            state = (state if abs(t - end) < 1e-9 else self._plan.com_state(t)).copy()
            state[:, :2] += self.options.state_feedback * (measured[:, :2] - state[:, :2])
        wrench = np.zeros(6)
        if self.read_hands:
            w = self.hand_estimator.estimate(self._vector, com.position)
            wrench[:3], wrench[3:] = w.force, w.torque
        feet, moved = self._landed(t), {}
        if self.options.sole_feedback and self._plan is not None:
            moved = self._moved(t, feet)
        return ControllerMeasurement(state, wrench, feet, moved)

    def _landed(self, t: float) -> dict[str, Footprint]:
        """Measured sole positions of the steps that touched down since the last period (the kinematics of the
        estimated configuration), for the WPG to plan from where the feet really are; the yaw stays the planned
        one (the measured yaw of a sole that is still settling is noise), with ``sole_feedback`` unless the
        measured one differs by more than ``LANDING_TURNED`` (the IK's target then turns to it, :meth:`_blend`)."""
        feet = {}
        if self._plan is None:
            return feet
        d = self.robot.mj_data
        for step in self._plan.steps:
            if t - self._plan.period < step.landing_time <= t + 1e-9:
                sid = self._sole_site[step.side]
                yaw, turned = step.target.yaw, False
                if self.options.sole_feedback:
                    measured = _yaw(d.site_xmat[sid].reshape(3, 3))
                    turned = abs(_turn(measured, yaw)) > LANDING_TURNED
                    yaw = measured if turned else yaw
                feet[step.side] = footprint = Footprint(step.side, d.site_xpos[sid][:2].copy(), yaw)
                if turned:
                    self._reported[step.side] = [footprint]
        return feet

    def _moved(self, t: float, feet: dict[str, Footprint]) -> dict[str, Footprint]:
        """The measured pose of each sole the plan has on the ground at t [s], not landing (``feet``: the landings
        :meth:`_landed` reports), that is more than ``SOLE_MOVED`` / ``SOLE_TURNED`` from the footprint the WPG
        knows for it; every footprint reported becomes the one the WPG knows. Not a sole that lifts off within a
        period: the plan of the tick at t may have it in the air already, and its swing would start from the
        report (a jump of the IK's target, no time to blend)."""
        d, plan, moved = self.robot.mj_data, self._plan, {}
        for side in SIDES:
            if side in feet:
                continue
            kind, where = plan.foot(side, t)
            if kind != "stance":  # in the air: its next stance starts from the plan's footprint
                self._told.pop(side, None)
                self._reported[side].clear()
                continue
            if plan.foot(side, t + plan.period)[0] != "stance":
                continue
            known = self._told.get(side, where)
            sid = self._sole_site[side]
            position, yaw = d.site_xpos[sid][:2], _yaw(d.site_xmat[sid].reshape(3, 3))
            distance = math.hypot(position[0] - known.position[0], position[1] - known.position[1])
            if distance > SOLE_MOVED or abs(_turn(yaw, known.yaw)) > SOLE_TURNED:
                moved[side] = footprint = Footprint(side, position.copy(), yaw)
                self._reported[side].append(footprint)
        self._told.update(feet)
        self._told.update(moved)
        return moved

    def follow(self, plan: Plan, times: np.ndarray, end: float) -> tuple[np.ndarray, np.ndarray]:
        """Play ``plan`` at the control steps starting at ``times`` (n,) [s] (the period ends at ``end`` [s]).

        What depends on the plan only (CoM and ZMP references, sole targets and yaws) is sampled for the whole
        period at once. Returns the planned CoM states (n + 1, 2, 3) and ZMPs (n + 1, 2) at the times and at
        ``end``.
        """
        self._plan = plan
        n = len(times)
        states, planned_zmps = plan.sample_many(np.append(times, end))
        # where the next measure() starts from: sampled here with the rest (a lone sample costs as much as 21)
        self._plan_end = (float(end), states[n])
        soles, sole_yaws = self._sole_paths(plan, times)
        if self.options.sole_feedback and self._period:
            self._blend(plan, times, soles, sole_yaws)
        # the per-step scalars as Python floats (cheaper to compute with than numpy scalars)
        references = np.concatenate([states[:n, :, :2].reshape(n, 4), planned_zmps[:n]], axis=1).tolist()
        wrenches = None
        if self.hands is not None and plan.wrench_reference is not None:
            wrenches = plan.sample_wrench(times).tolist()  # the wrench the hands realise (the leader's, eq. 27-30)
        self._period = (references, soles, sole_yaws.tolist(), wrenches)
        return states, planned_zmps

    def _blend(self, plan: Plan, times: np.ndarray, soles: np.ndarray, yaws: np.ndarray) -> None:
        """Move the targets ``soles`` (n, 2, 3) [m] and ``yaws`` (n, 2) [rad] of :meth:`_sole_paths` of a stance
        sole whose footprint a report moved from the last period's last target, linearly at ``BLEND_SPEED`` /
        ``BLEND_RATE`` at most, there by the sole's lift-off (faster if that comes sooner; in place; over several
        periods if it takes them)."""
        _, last_soles, last_yaws, _ = self._period
        first = float(times[0])
        for j, side in enumerate(SIDES):
            kind, where = plan.foot(side, first)
            if kind != "stance":
                self._blending.discard(side)
                continue
            if any(where is footprint for footprint in self._reported[side]):  # the plan has a report
                self._blending.add(side)
            if side not in self._blending:
                continue
            dx, dy = (last_soles[-1, j, :2] - soles[0, j, :2]).tolist()
            turn = _turn(last_yaws[-1][j], float(yaws[0, j]))
            distance = math.hypot(dx, dy)
            if distance < 1e-9 and abs(turn) < 1e-9:
                self._blending.discard(side)
                continue
            start = first - self.dt  # the last target's time
            lift = next((s.liftoff_time for s in plan.steps if s.side == side and s.liftoff_time > start), math.inf)
            duration = min(max(distance / BLEND_SPEED, abs(turn) / BLEND_RATE), lift - start)
            left = np.maximum(0.0, 1.0 - (times - start) / duration)  # the share of the offset left (0 from lift)
            soles[:, j, 0] += left * dx
            soles[:, j, 1] += left * dy
            yaws[:, j] += left * turn

    def step(self, i: int) -> np.ndarray:
        """Joint targets (nu,) [rad] of the period's control step i: stabiliser (on the CoM estimate of the last
        :meth:`sense`), IK, the static sag fed forward and the sag integral."""
        references, soles, yaws, wrenches = self._period
        x, vx, y, vy, zx, zy = references[i]
        target_com = self._target_com
        target_com[0], target_com[1] = x, y
        if self.stabilizer is not None:
            measured_com = self.robot.mj_data.subtree_com[1].tolist()  # of the estimated configuration
            target_com[:2] = self.stabilizer.step(self.dt, (x, y), (vx, vy), (zx, zy), measured_com, self._zmp_measured)
        left_yaw, right_yaw = yaws[i]
        targets, left, right = self._targets  # (the same objects every step, rewritten)
        left.position, left.yaw = soles[i, 0], left_yaw
        right.position, right.yaw = soles[i, 1], right_yaw
        targets.torso_yaw = left_yaw + 0.5 * _turn(right_yaw, left_yaw)
        if self.hands is not None:
            targets.left_hand, targets.right_hand = self.hands.step(
                self.dt,
                (x, y, self.com_height),
                targets.torso_yaw,
                self._hand_forces,
                None if wrenches is None else wrenches[i],
            )
        start = time.perf_counter()
        q = self.ik.step(targets, self.dt)
        self.ik_ms = (time.perf_counter() - start) * 1e3
        options, sag = self.options, self._sag
        if options.sag_gain > 0.0:  # integral action on each servo's tracking error (its sag under load)
            error = q - self._sensors.q
            error *= options.sag_gain * self.dt
            sag += error
            np.minimum(sag, options.sag_limit, out=sag)  # a clip (np.clip adds a Python-level dispatch)
            np.maximum(sag, -options.sag_limit, out=sag)
        q += self._ctrl_offset
        q += sag
        return q

    def sense(self, readings, now: float) -> ZmpEstimate:
        """After the plant has stepped: the configuration and the measured ZMP (the controller's: its readings on
        its estimated soles) from the sensor ``readings`` taken at ``now`` [s]."""
        self._estimate(readings, now)
        est = self.zmp_estimator.estimate(self._vector)
        self._zmp_measured = est.zmp if est.valid else None
        if self.hands is not None:
            self._hand_forces = self.hand_estimator.environment_forces(self._vector).tolist()
        return est

    def _swing(self, plan: Plan, step, start: tuple[np.ndarray, float] | None = None) -> RetargetedSwing:
        """The swing trajectory of a planned step: made at its first sample in the air (around the stance sole if
        the straight path would pass over it: :func:`wholebody.swing.swing_path`) from ``start`` (sole position (3,)
        [m], yaw [rad]; default the step's lift-off footprint), then from each new plan's t0 re-timed to that plan's
        landing time and re-targeted to its landing spot (complete ``SETTLE`` before touch-down, at most
        ``SWING_SPEED``: it may land short, :meth:`_landing`)."""
        target = np.array([*step.target.position, self._sole_z])
        key = (step.index, step.side)
        swing = self._swings.get(key)
        stance = plan.foot("right" if step.side == "left" else "left", step.liftoff_time)[1]
        if swing is None:
            p0, yaw0 = start if start is not None else (np.array([*step.start.position, self._sole_z]), step.start.yaw)
            swing = RetargetedSwing(
                swing_path(
                    step.liftoff_time,
                    p0,
                    yaw0,
                    step.landing_time,
                    target,
                    step.target.yaw,
                    self.options.swing_height,
                    stance.position if isinstance(stance, Footprint) else stance.target.position,
                    stance.yaw if isinstance(stance, Footprint) else stance.target.yaw,
                    self._sole_half,
                    SOLE_CLEARANCE,
                ),
                settle=SETTLE,
                max_speed=SWING_SPEED,
                tolerance=SETTLE_TOLERANCE,
            )
            self._swings = {key: swing, **{k: v for k, v in self._swings.items() if k[0] > step.index - 2}}
        else:
            swing.retime(plan.t0, step.landing_time)
            if isinstance(stance, Footprint):  # a target moved behind the stance sole goes around it too
                around = (stance.position, stance.yaw, 2.0 * self._sole_half + SOLE_CLEARANCE)
                swing.retarget(plan.t0, target, step.target.yaw, around)
            else:
                swing.retarget(plan.t0, target, step.target.yaw)
        end = swing.p_touch[:2]
        if math.hypot(end[0] - target[0], end[1] - target[1]) > 1e-3:
            self._short[step.side] = (target[:2].copy(), end.copy())
        else:
            self._short.pop(step.side, None)
        return swing

    def _swing_start(self, step, j: int) -> tuple[np.ndarray, float] | None:
        """With ``sole_feedback``, where a swing that lifts off at the period's first control step starts: the sole's
        last IK target, when a report moved its footprint (``step.start``) and no plan had it in stance to blend to
        (a re-timing lifted the reported sole at once): else the target would jump by the report. None: the
        step's lift-off footprint."""
        if not (self.options.sole_feedback and self._period) or (step.index, step.side) in self._swings:
            return None
        _, soles, yaws, _ = self._period
        position, yaw = soles[-1, j].copy(), float(yaws[-1][j])
        if abs(position[0] - step.start.position[0]) < 1e-9 and abs(position[1] - step.start.position[1]) < 1e-9:
            return None
        return position, yaw

    def _landing(self, side: str, planned: np.ndarray) -> np.ndarray:
        """Where a sole the plan has landed at ``planned`` (2,) [m] is: short of it if its swing landed short
        (the plan learns where at the next tick, :meth:`_landed`; until then the leg must not drag it there)."""
        short = self._short.get(side)
        if short is not None and abs(short[0][0] - planned[0]) < 1e-9 and abs(short[0][1] - planned[1]) < 1e-9:
            return short[1]
        return planned

    def _sole_paths(self, plan: Plan, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sole positions (n, 2, 3) [m] and yaws (n, 2) [rad] at the increasing times (n,) [s], SIDES order: the
        footprint in stance (where its swing put it if that landed short of the plan's), the swing trajectory in
        the air (as :meth:`wpg.plan.Plan.foot`, for all times)."""
        n = len(times)
        positions, yaws = np.empty((n, 2, 3)), np.empty((n, 2))
        positions[:, :, 2] = self._sole_z
        moments, last = times.tolist(), float(times[-1])
        for j, side in enumerate(SIDES):
            positions[:, j, :2], yaws[:, j] = self._landing(side, plan.feet[side].position), plan.feet[side].yaw
            for step in plan.steps:
                if step.side != side:
                    continue
                if step.liftoff_time > last:
                    break
                # the steps of the period in the air and landed: slices, as the times increase
                lift, land = bisect_left(moments, step.liftoff_time), bisect_left(moments, step.landing_time)
                if lift < land:
                    swing = self._swing(plan, step, self._swing_start(step, j) if lift == 0 else None)
                    positions[lift:land, j], yaws[lift:land, j] = swing.sample(times[lift:land])
                if land < n:
                    positions[land:, j, :2] = self._landing(side, step.target.position)
                    yaws[land:, j] = step.target.yaw
        return positions, yaws
