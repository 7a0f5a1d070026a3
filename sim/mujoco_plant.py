"""``plant=mujoco``: the HRP-4-like robot in MuJoCo, driven through the whole-body IK.

Rates: physics every ``sim.physics_dt`` (1 ms), control every ``sim.control_dt`` (5 ms): the plan is sampled
(CoM, soles with swing trajectories), the stabiliser corrects the CoM reference, the whole-body IK integrates one
step on the controller's own model, and the joint targets go to the position actuators, plus an integral of each
joint's tracking error (``sag_gain``): a position servo sags under load by torque / kp, and a couple on the
pelvis (Fig. 1b's -90 N m) loads the hips and knees of the stance leg by the whole couple; without that
integral the sag changes from step to step and the robot fell at 4.5 s. The WPG ticks outside, every period.

What the controller sees (never the simulator's state): joint encoders, the IMU, the force/torque sensors,
and the base pose of a named estimator (``plant.estimator``: ``ground_truth`` is an explicit, privileged
choice; ``kinematic`` hangs the base from the sole that carries more of the weight (the sole F/T sensors), at
the position the last estimate gave that sole when it took over, and takes the orientation from the IMU). From
them:

- CoM position and velocity (Pinocchio, :class:`wholebody.estimation.ComEstimator`): the stabiliser's
  feedback at every control step, and a 10 % correction of the WPG's state (see :meth:`MujocoPlant.measure`);
- the external wrench at the CoM for the WPG: the wrist F/T sensors (quasi-static transformation, paper
  IV-A) for hand wrenches, plus, for pushes at the CoM, the applied schedule as a known wrench
  (``plant.known_wrench``), since no sensor sees a push at the CoM;
- the measured ZMP, from the sole F/T sensors: the stabiliser's feedback.

What it reads passes through a :class:`sim.sensing.SensorChannel` (``plant.noise``, ``plant.sensing_delay``); its
joint targets reach the servos ``plant.actuation_delay`` later; ``plant.model_error`` makes the simulated robot
differ from the controller's model (``plant=mujoco_realistic`` sets all of them).

The rows are in the simulator's frame: true CoM, true sole poses, and the ZMP of the sensors' noise-free readings
placed on the true soles (``zmp_measured``); the controller's own ZMP (its readings on its estimated soles) and
its base error are logged beside them (``zmp_estimated``, ``base_error``).
"""

from __future__ import annotations

import math
import time
from collections import deque

import mujoco
import numpy as np

from wholebody.errors import WholeBodyError
from wholebody.estimation import (
    ComEstimator,
    ComState,
    HandWrenchEstimator,
    ZmpEstimator,
    make_base_estimator,
)
from wholebody.ik import IKTargets, IKWeights, SoleTarget, WholeBodyIK
from wholebody.model import RobotModel, fast_index
from wholebody.stabilizer import ComZmpStabilizer, StabilizerGains
from wholebody.swing import RetargetedSwing, SwingTrajectory
from wpg.gait import Footprint
from wpg.plan import Plan

from .assets import scene_path
from .errors import SimError
from .plant import SIDES, Measurement, Plant, Rows
from .sensing import SensorChannel, SensorNoise
from .world import World

SOLES = {"left": "left_sole", "right": "right_sole"}


def _yaw(rotation: np.ndarray) -> float:
    return math.atan2(rotation[1, 0], rotation[0, 0])


_SHAPES = {  # MuJoCo geom type -> the recording's (kind, size) from geom_size
    int(mujoco.mjtGeom.mjGEOM_SPHERE): lambda s: ("sphere", (s[0],)),
    int(mujoco.mjtGeom.mjGEOM_BOX): lambda s: ("box", tuple(s[:3])),
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): lambda s: ("capsule", (2.0 * s[1], s[0])),
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): lambda s: ("cylinder", (2.0 * s[1], s[0])),
}


class MujocoPlant(Plant):
    """The MuJoCo robot behind the :class:`sim.plant.Plant` interface.

    Args:
        run: the validated :class:`sim.config.RunConfig`. Options read from ``run.plant`` (configs/plant/
            mujoco.yaml): ``estimator`` (``ground_truth`` | ``kinematic``), ``known_wrench`` (bool),
            ``state_feedback`` (in [0, 1]), ``swing_height`` [m], ``contact_force`` [N] (a sole counts as on
            the ground above it), ``stabilizer`` (gains, ``enabled``), ``ik_weights`` (IKWeights fields),
            ``sag_gain`` [1/s] (integral action on each joint's tracking error, 0 = off), ``noise``
            (:class:`sim.sensing.SensorNoise` fields), ``sensing_delay`` and ``actuation_delay`` [s] (whole
            multiples of the control period), ``model_error`` (a list of {body, mass [kg], com [m]}: what the
            simulated robot has more than the model file, see :meth:`sim.world.World.alter_body`).

    Raises:
        SimError: an unknown option or a bad value; the message names the valid ones.
    """

    name = "mujoco"
    OPTIONS = (
        "name",
        "estimator",
        "known_wrench",
        "state_feedback",
        "swing_height",
        "contact_force",
        "stabilizer",
        "ik_weights",
        "sag_gain",
        "noise",
        "sensing_delay",
        "actuation_delay",
        "model_error",
    )

    def __init__(self, run) -> None:
        options = dict(run.plant)
        unknown = sorted(set(options) - set(self.OPTIONS))
        if unknown:
            raise SimError(f"unknown plant option '{unknown[0]}'; valid for plant mujoco: {', '.join(self.OPTIONS)}")
        self.estimator_name = str(options.get("estimator", "ground_truth"))
        self.known_wrench = bool(options.get("known_wrench", True))
        self.swing_height = float(options.get("swing_height", 0.05))
        self.contact_force = float(options.get("contact_force", 5.0))
        self.state_feedback = float(options.get("state_feedback", 0.0))
        self.sag_gain = float(options.get("sag_gain", 5.0))
        if not self.sag_gain >= 0.0:
            raise SimError(f"plant.sag_gain must be >= 0 [1/s], got {self.sag_gain:g}")
        self.sag_limit = 0.1  # [rad]
        if not 0.0 <= self.state_feedback <= 1.0:
            raise SimError(f"plant.state_feedback must be in [0, 1], got {self.state_feedback:g}")
        gains = dict(options.get("stabilizer") or {})
        enabled = bool(gains.pop("enabled", True))
        try:
            self.stabilizer = ComZmpStabilizer(StabilizerGains(**gains)) if enabled else None
            ik_weights = IKWeights(**(options.get("ik_weights") or {}))
        except TypeError as exc:  # an unknown gain or weight name
            raise SimError(f"plant option: {exc}") from None
        except WholeBodyError as exc:
            raise SimError(str(exc)) from None
        self.com_height = run.wpg.model.com_height
        self.dt = run.rates.control_dt
        self.substeps = run.rates.physics_per_control
        self.world = World(robot=run.robot.name, timestep=run.rates.physics_dt, schedule=run.scenario.wrenches)
        for error in options.get("model_error") or []:
            error = dict(error)
            unknown = sorted(set(error) - {"body", "mass", "com"})
            if unknown or "body" not in error:
                raise SimError(f"plant.model_error entries take body, mass [kg], com [m]; got {sorted(error)}")
            self.world.alter_body(str(error["body"]), float(error.get("mass", 0.0)), error.get("com", (0, 0, 0)))
        noise = SensorNoise.from_options(options.get("noise"))
        sensing = self._control_steps(options, "sensing_delay")
        self._actuation_steps = self._control_steps(options, "actuation_delay")
        self._actuation: deque[np.ndarray] | None = deque() if self._actuation_steps else None  # targets in flight
        self.sensing = SensorChannel(self.world, noise, sensing, run.scenario.seed)
        self._vector = self.world.sensor_readings
        self.hand_events = any(e.point != "com" for e in run.scenario.wrenches.events)
        self.com_events = any(e.point == "com" for e in run.scenario.wrenches.events)
        # The controller's own model copy, its IK and estimators.
        self.robot = RobotModel(scene_path(run.robot.name))
        self.ik = WholeBodyIK(self.robot, weights=ik_weights)
        self.com_estimator = ComEstimator(self.robot)
        self.zmp_estimator = ZmpEstimator(self.robot, min_normal_force=self.contact_force)
        self.hand_estimator = HandWrenchEstimator(self.robot)
        self._sole_site = {side: self.robot.site_id(site) for side, site in SOLES.items()}
        self._sole_fz = {side: self.robot.sensor_slice(f"{side}_sole_force", 3).start + 2 for side in SOLES}
        try:
            if self.estimator_name == "ground_truth":
                self.base = make_base_estimator("ground_truth", sim_data=self.world.data)
            else:
                self.base = make_base_estimator(self.estimator_name, model=self.robot)
        except WholeBodyError as exc:
            raise SimError(str(exc)) from None
        m = self.world.model
        key = self.world._key_id("stand")
        # Static sag of the position actuators at the stand pose, fed forward (see the model README).
        self._ctrl_offset = m.key_ctrl[key] - m.key_qpos[key][self.robot.actuator_qpos_adr]
        self._sag = np.zeros(m.nu)
        self._joint_qpos = fast_index(self.robot.actuator_qpos_adr)  # encoders -> controller qpos / qvel
        self._joint_dofs = fast_index(self.robot.actuator_dof_adr)
        self._qpos = np.zeros(m.nq)
        self._qvel = np.zeros(m.nv)
        self._sensors = None
        self._swings: dict[int, RetargetedSwing] = {}
        self._sole_z = 0.0
        self._plan: Plan | None = None
        self._plan_end: tuple[float, np.ndarray] = (math.nan, np.zeros((2, 3)))  # (t [s], plan's CoM state)
        self._cause: str | None = None
        self._stance = "left"
        self._anchor: tuple[str, np.ndarray] | None = None  # (side, position [m]) of the sole the base hangs from
        self._zmp_measured: tuple[float, float] | None = None
        # The robot's visual geoms, for the recording (their bodies' poses logged at the control rate).
        self._geoms = [
            g
            for g in range(m.ngeom)
            if m.geom_bodyid[g] != 0
            and m.geom_contype[g] == 0
            and m.geom_conaffinity[g] == 0
            and int(m.geom_type[g]) in _SHAPES
        ]
        self._logged_bodies = np.unique(m.geom_bodyid[self._geoms])  # the bodies that carry them
        self._logged_sites = np.array([self.world.site_id(SOLES[side]) for side in SIDES])  # simulator's soles

    def _control_steps(self, options: dict, name: str) -> int:
        """A delay option [s] as a whole number of control steps."""
        delay = float(options.get(name, 0.0))
        steps = round(delay / self.dt)
        if not (delay >= 0.0 and abs(steps * self.dt - delay) < 1e-9):
            raise SimError(
                f"plant.{name} = {delay:g} s must be a whole multiple (>= 0) of sim.control_dt = {self.dt:g} s"
            )
        return steps

    # ---- estimation -----------------------------------------------------------------------------------
    def _estimate(self) -> None:
        """Controller-side configuration (qpos, qvel) from encoders + the base estimator, and its kinematics
        (the controller model's site poses and CoM position, which the estimators and the stabiliser read)."""
        s, self._vector = self.sensing.read()
        self._sensors = s
        q, dq = self._qpos, self._qvel
        q[self._joint_qpos] = s.q
        dq[self._joint_dofs] = s.dq
        if self.estimator_name == "ground_truth":
            q[:7], dq[:6] = self.base.estimate(q[7:])
        else:
            stance = self._stance_footprint()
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
        """CoM position and velocity of the last :meth:`_estimate`'s configuration (Pinocchio)."""
        return self.com_estimator.estimate(self._qpos, self._qvel)

    def _stance_footprint(self) -> Footprint:
        if self._plan is None:
            return self._feet0[self._stance]
        t = self.world.time
        for side in (self._stance, "right" if self._stance == "left" else "left"):
            kind, where = self._plan.foot(side, t)
            if kind == "stance":
                self._stance = side
                return where
        return self._plan.feet[self._stance]

    def _sensor_vector(self) -> np.ndarray:
        """The controller's sensor readings in the model's sensor layout (what the estimators parse)."""
        return self._vector

    # ---- Plant interface ------------------------------------------------------------------------------
    def start(self) -> Measurement:
        self.world.reset("stand")
        self.sensing.reset()
        if self._actuation is not None:  # the servos hold the stand targets until the first commands arrive
            self._actuation.clear()
            self._actuation.extend(self.world.data.ctrl.copy() for _ in range(self._actuation_steps))
        self._sag[:] = 0.0
        self.ik.reset()
        self._plan = None
        self._cause = None
        self._swings.clear()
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
        m = self.measure(0.0)
        m.feet = feet
        return m

    def measure(self, t: float) -> Measurement:
        """CoM state for the WPG: the playing plan's state at t, its position and velocity corrected by
        ``state_feedback`` (0.1) times the measured error; the acceleration is the plan's.

        Re-initialising fully from the measurement restarted the WPG from a CoM that lags its reference and
        drifted (positive feedback through the tracking lag); no correction leaves the WPG blind to errors it
        could step against. The fast loop is the stabiliser's; the acceleration is not measured (too noisy),
        so the WPG's state stays continuous in c'' and the jerk it plans stays bounded.
        """
        self._estimate()
        com = self._com_state()
        measured = np.array([[com.position[0], com.velocity[0], 0.0], [com.position[1], com.velocity[1], 0.0]])
        if self._plan is None:
            state = measured
        else:
            end, state = self._plan_end
            state = (state if abs(t - end) < 1e-9 else self._plan.com_state(t)).copy()
            state[:, :2] += self.state_feedback * (measured[:, :2] - state[:, :2])
        wrench = np.zeros(6)
        if self.hand_events:
            w = self.hand_estimator.estimate(self._sensor_vector(), com.position)
            wrench[:3], wrench[3:] = w.force, w.torque
        if self.known_wrench and self.com_events:
            wrench += self.world.schedule.wrenches_at(t)[0]  # the scheduled pushes at the CoM
        return Measurement(t=t, com_state=state, wrench=wrench, feet=self._landed(t))

    def _landed(self, t: float) -> dict[str, Footprint]:
        """Measured sole positions of the steps that touched down since the last period (controller's
        kinematics at the estimated configuration), for the WPG to plan from where the feet really are; the
        yaw stays the planned one (the measured yaw of a sole that is still settling is noise)."""
        feet = {}
        if self._plan is None:
            return feet
        d = self.robot.mj_data
        for step in self._plan.steps:
            if t - self._plan.period < step.landing_time <= t + 1e-9:
                sid = self._sole_site[step.side]
                feet[step.side] = Footprint(step.side, d.site_xpos[sid][:2].copy(), step.target.yaw)
        return feet

    def _swing(self, plan: Plan, step) -> RetargetedSwing:
        """The swing trajectory of a planned step: made at its first sample in the air, then re-targeted
        from each new plan's t0 to that plan's landing spot."""
        target = np.array([*step.target.position, self._sole_z])
        swing = self._swings.get(step.index)
        if swing is None:
            swing = RetargetedSwing(
                SwingTrajectory(
                    step.liftoff_time,
                    np.array([*step.start.position, self._sole_z]),
                    step.start.yaw,
                    step.landing_time,
                    target,
                    step.target.yaw,
                    height=self.swing_height,
                )
            )
            self._swings = {step.index: swing, **{k: v for k, v in self._swings.items() if k > step.index - 2}}
        else:
            swing.retarget(plan.t0, target, step.target.yaw)
        return swing

    def _sole_paths(self, plan: Plan, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sole positions (n, 2, 3) [m] and yaws (n, 2) [rad] at the increasing times (n,) [s], SIDES order: the
        footprint in stance, the swing trajectory in the air (as :meth:`wpg.plan.Plan.foot`, for all times)."""
        n = len(times)
        positions, yaws = np.empty((n, 2, 3)), np.empty((n, 2))
        positions[:, :, 2] = self._sole_z
        for j, side in enumerate(SIDES):
            positions[:, j, :2], yaws[:, j] = plan.feet[side].position, plan.feet[side].yaw
            for step in plan.steps:
                if step.side != side:
                    continue
                if step.liftoff_time > times[-1]:
                    break
                landed = times >= step.landing_time
                positions[landed, j, :2], yaws[landed, j] = step.target.position, step.target.yaw
                air = (times >= step.liftoff_time) & ~landed
                if air.any():
                    positions[air, j], yaws[air, j] = self._swing(plan, step).sample(times[air])
        return positions, yaws

    def run(self, plan: Plan, t0: float, t1: float) -> Rows:
        """Play ``plan`` over [t0, t1) [s], one control step every ``dt``, and log a row after each: the state at
        its end (row times t0 + dt .. t1), with the plan sampled at the same times.

        What depends on the plan only (CoM and ZMP references, sole targets and yaws) is sampled for the whole
        period at once. Per control step: stabiliser (on the CoM estimate of the previous step's configuration),
        IK, joint targets (``actuation_delay`` late), ``substeps`` physics steps, then the estimation (configuration,
        the controller's ZMP) and the log, in the simulator's frame (true CoM, true sole poses, the ZMP of the
        noise-free sensor means on the true soles). What is derived from the sole poses (their yaws) is computed
        once for the whole period.
        """
        self._plan = plan
        n = max(1, round((t1 - t0) / self.dt))
        t = t0 + self.dt * np.arange(n)
        nb = len(self._logged_bodies)
        rows = Rows.zeros(t + self.dt)  # row i: the state after control step i, at t_i + dt
        rows.ik_ms = ik_ms = np.zeros(n)
        com, vel, wrench, zmp = rows.com, rows.com_velocity, rows.wrench, rows.zmp_measured
        contact = rows.contact
        sole_xpos, sole_xmat = np.zeros((n, 2, 3)), np.zeros((n, 2, 9))
        translation, body_quat = np.zeros((n, nb, 3)), np.zeros((n, nb, 4))
        states, planned_zmps = plan.sample_many(np.append(t, t0 + n * self.dt))
        # where the next measure() starts from: sampled here with the rest (a lone sample costs as much as 21)
        self._plan_end = (float(t0 + n * self.dt), states[n])
        rows.com_planned[:] = states[1:, :, 0]  # the plan at the rows' times
        rows.zmp_planned[:] = planned_zmps[1:]
        soles, sole_yaws = self._sole_paths(plan, t)
        yaws = sole_yaws.tolist()
        target_com = np.array([0.0, 0.0, self.com_height])
        sole_sites, bodies = self._logged_sites, self._logged_bodies
        log_wrench = self.com_events or self.hand_events
        d = self.world.data
        truth = self.world.sensor_readings  # the sensors' noise-free period means (view)
        estimated_zmp, base_error = rows.zmp_estimated, rows.base_error
        measured_com = self.robot.mj_data.subtree_com[1]  # of the estimated configuration (view)
        sag = self._sag
        # Views into the simulator's data (fixed for its lifetime) and bound methods, looked up once.
        site_xpos, site_xmat, xpos, xquat = d.site_xpos, d.site_xmat, d.xpos, d.xquat
        ik_step, world, clock, dt = self.ik.step, self.world, time.perf_counter, self.dt
        stabilize = self.stabilizer.step if self.stabilizer is not None else None
        estimate_zmp = self.zmp_estimator.estimate
        # The per-step scalars as Python floats (cheaper to compute with than numpy scalars).
        references = np.concatenate([states[:n, :, :2].reshape(n, 4), planned_zmps[:n]], axis=1).tolist()
        for i, t_next in enumerate(rows.t.tolist()):
            x, vx, y, vy, zx, zy = references[i]
            target_com[0], target_com[1] = x, y
            if stabilize is not None:
                target_com[:2] = stabilize(dt, (x, y), (vx, vy), (zx, zy), measured_com.tolist(), self._zmp_measured)
            left_yaw, right_yaw = yaws[i]
            targets = IKTargets(
                target_com,
                SoleTarget(soles[i, 0], left_yaw),
                SoleTarget(soles[i, 1], right_yaw),
                torso_yaw=left_yaw + 0.5 * math.remainder(right_yaw - left_yaw, math.tau),
            )
            start = clock()
            q = ik_step(targets, dt)
            ik_ms[i] = (clock() - start) * 1e3
            if self.sag_gain > 0.0:  # integral action on each servo's tracking error (its sag under load)
                error = q - self._sensors.q
                error *= self.sag_gain * dt
                sag += error
                np.minimum(sag, self.sag_limit, out=sag)  # a clip (np.clip adds a Python-level dispatch)
                np.maximum(sag, -self.sag_limit, out=sag)
            q += self._ctrl_offset
            q += sag
            if self._actuation is not None:
                self._actuation.append(q)
                q = self._actuation.popleft()
            world.set_joint_targets(q)
            world.step(self.substeps)
            self._estimate()
            est = estimate_zmp(self._vector)  # the controller's: its readings on its estimated soles
            self._zmp_measured = est.zmp if est.valid else None
            # log, in the simulator's frame: true CoM and soles, the ZMP of the sensors placed on the true soles
            true_com, true_vel = world.com_state()  # also refreshes the kinematics read below
            com[i] = true_com
            vel[i] = true_vel[:2]
            true = estimate_zmp(truth, d)
            zmp[i] = true.zmp
            estimated_zmp[i] = est.zmp
            base_error[i] = self._qpos[0] - d.qpos[0], self._qpos[1] - d.qpos[1]
            if log_wrench:
                wrench[i] = world.scheduled_wrench_at_com(t_next)
            site_xpos.take(sole_sites, axis=0, out=sole_xpos[i])
            site_xmat.take(sole_sites, axis=0, out=sole_xmat[i])
            contact[i] = true.left_contact, true.right_contact
            xpos.take(bodies, axis=0, out=translation[i])
            xquat.take(bodies, axis=0, out=body_quat[i])
        self._cause = self.world.fall_cause()
        feet = rows.feet
        feet[:, :, :2] = sole_xpos[:, :, :2]
        # math.atan2 row by row (np.arctan2 may differ in the last bit): the yaw of each sole's rotation
        feet[:, :, 2] = np.reshape(
            [
                math.atan2(s, c)
                for s, c in zip(sole_xmat[:, :, 3].ravel().tolist(), sole_xmat[:, :, 0].ravel().tolist(), strict=True)
            ],
            (n, 2),
        )
        rows.feet_z[:] = sole_xpos[:, :, 2]
        rows.extra = {
            "body_translation": translation,
            "body_quaternion": body_quat[:, :, [1, 2, 3, 0]],  # MuJoCo's wxyz -> xyzw
        }
        return rows

    def fall_cause(self) -> str | None:
        return self._cause

    def log_geometry(self, recorder) -> None:
        """The robot's visual geoms, once, on their bodies; the bodies' poses follow in every period's rows."""
        from .recording import Shape

        m = self.world.model
        names = {b: self.world.body_names[b] or f"body{b}" for b in self._logged_bodies.tolist()}
        bodies: dict[str, list[Shape]] = {names[b]: [] for b in self._logged_bodies.tolist()}
        for g in self._geoms:
            w, x, y, z = m.geom_quat[g].tolist()
            bodies[names[int(m.geom_bodyid[g])]].append(
                Shape(
                    mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}",
                    *_SHAPES[int(m.geom_type[g])](m.geom_size[g]),
                    colour=tuple(int(255 * c) for c in m.geom_rgba[g][:3]),
                    position=tuple(m.geom_pos[g].tolist()),
                    quaternion=(x, y, z, w),
                )
            )
        recorder.log_bodies(bodies)

    def snapshot(self, path) -> bool:
        try:
            renderer = mujoco.Renderer(self.world.model, height=480, width=640)
        except Exception:  # no OpenGL context on this machine
            return False
        camera = mujoco.MjvCamera()
        camera.lookat[:] = self.world.data.subtree_com[1]
        camera.distance, camera.azimuth, camera.elevation = 2.5, 90.0, -10.0
        renderer.update_scene(self.world.data, camera)
        import matplotlib.image

        path.parent.mkdir(parents=True, exist_ok=True)
        matplotlib.image.imsave(path, renderer.render())
        renderer.close()
        return True
