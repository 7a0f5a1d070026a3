"""``plant=mujoco``: the HRP-4-like robot in MuJoCo, driven by its controller (:mod:`wholebody.controller`).

The plant is the physics, the sensors and the wrench schedules; the multi-rate loop reads as what it is: physics
every ``sim.physics_dt`` (1 ms), the controller every ``sim.control_dt`` (5 ms: sensor readings + the plan in,
joint targets out), the WPG outside, every period.

What the controller reads passes through a :class:`sim.sensing.SensorChannel` (``plant.noise``,
``plant.sensing_delay``); its joint targets reach the servos ``plant.actuation_delay`` later; ``plant.model_error``
makes the simulated robot differ from the controller's model (``plant=mujoco_realistic`` sets all of them). The
external wrench for the WPG is what the controller's wrist F/T sensors see, plus, for pushes at the CoM, the
applied schedule as a known wrench (``plant.known_wrench``), since no sensor sees a push at the CoM.

The rows are in the simulator's frame: true CoM, true sole poses, and the ZMP of the sensors' noise-free readings
placed on the true soles (``zmp_measured``); the controller's own ZMP (its readings on its estimated soles) and
its base error are logged beside them (``zmp_estimated``, ``base_error``).
"""

from __future__ import annotations

import math
from collections import deque

import mujoco
import numpy as np

from wholebody.controller import SOLES, ControllerOptions, WalkingController
from wholebody.errors import WholeBodyError
from wholebody.hands import HandGains
from wholebody.ik import IKWeights
from wholebody.model import RobotModel
from wholebody.stabilizer import StabilizerGains
from wpg.plan import Plan

from .assets import scene_path
from .errors import SimError
from .partner import MujocoPartner, add_partner
from .plant import Measurement, Plant, Rows
from .sensing import SensorChannel, SensorNoise
from .world import World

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
            simulated robot has more than the model file, see :meth:`sim.world.World.alter_body`), ``hands``
            (:class:`wholebody.hands.HandGains` fields: the hand admittance, used with a partner or a leader).

    A scenario's partner (:class:`sim.partner.MujocoPartner`) holds the hands (or a table the hands hold), its
    spring-damper part of the MuJoCo scene, its grip moved at the control rate; the controller then reads the
    wrist sensors, holds its hands in front of the torso and, as a leader, makes them realise the plan's wrench
    reference (:mod:`wholebody.hands`). The rows then have the wrist wrench at the CoM as ``wrench`` and
    ``hand_wrench`` (computed for the whole period at its end, from each row's poses and readings), the partner's
    force (``interaction``) and its grip (``extra["partner_grip"]``; both at the period's end too, from the partner's
    log of each row, :meth:`sim.partner.MujocoPartner.logged`), and the table's tilt and hold (``object_*``).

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
        "hands",
    )

    def __init__(self, run) -> None:
        options = dict(run.plant)
        unknown = sorted(set(options) - set(self.OPTIONS))
        if unknown:
            raise SimError(f"unknown plant option '{unknown[0]}'; valid for plant mujoco: {', '.join(self.OPTIONS)}")
        self.known_wrench = bool(options.get("known_wrench", True))
        gains = dict(options.get("stabilizer") or {})
        enabled = bool(gains.pop("enabled", True))
        try:
            controller_options = ControllerOptions(
                estimator=str(options.get("estimator", "ground_truth")),
                state_feedback=float(options.get("state_feedback", 0.0)),
                swing_height=float(options.get("swing_height", 0.05)),
                contact_force=float(options.get("contact_force", 5.0)),
                stabilizer=StabilizerGains(**gains) if enabled else None,
                ik_weights=IKWeights(**(options.get("ik_weights") or {})),
                sag_gain=float(options.get("sag_gain", 5.0)),
                # the adaptive gait's WPG plans from the soles a fast swing spun or slid (off for the fixed gait:
                # its episodes stay)
                sole_feedback=run.wpg.gait.adapt,
            )
        except TypeError as exc:  # an unknown gain or weight name
            raise SimError(f"plant option: {exc}") from None
        except WholeBodyError as exc:
            raise SimError(str(exc)) from None
        self.com_height = run.wpg.model.com_height
        self.dt = run.rates.control_dt
        self.substeps = run.rates.physics_per_control
        spec = run.scenario.partner
        table = None if spec is None else spec.table
        self.world = World(
            robot=run.robot.name,
            timestep=run.rates.physics_dt,
            schedule=run.scenario.wrenches,
            extend=None if spec is None else lambda s, d: add_partner(s, d, spec),
        )
        self.partner = None if spec is None else MujocoPartner(spec, self.world)
        self._table = None if table is None else self.world.body_id("table")
        # the table's handles then the hands they hold (object_gap: their distances, for the period at its end)
        self._handles = (
            None
            if table is None
            else np.array(
                [self.world.site_id(f"table_{h}") for h in ("left_hand", "right_hand")]
                + [self.world.site_id(h) for h in ("left_hand", "right_hand")]
            )
        )
        hands = None
        if spec is not None or run.scenario.formulation == "leader":
            try:
                hands = HandGains(**(options.get("hands") or {}))
            except TypeError as exc:
                raise SimError(f"plant option hands: {exc}") from None
            except WholeBodyError as exc:
                raise SimError(f"plant.hands: {exc}") from None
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
        # The robot's controller, on its own model copy; the ground-truth estimator reads the simulator (privileged).
        truth = self.world.data if controller_options.estimator == "ground_truth" else None
        try:
            self.controller = WalkingController(
                RobotModel(scene_path(run.robot.name)),
                self.dt,
                run.wpg.model.com_height,
                controller_options,
                ground_truth=truth,
                read_hands=self.hand_events or spec is not None,
                hands=hands,
            )
        except WholeBodyError as exc:
            raise SimError(str(exc)) from None
        # The true ZMP and soles are logged from the simulator's data at the controller's sole-sensor sites: the
        # same sites, in both models, as the soles' (left, right), or the rows would be another body's.
        soles = [self.world.site_id(site) for site in SOLES.values()]
        if self.controller.zmp_estimator.sites != soles:
            raise SimError(
                f"the sole force sensors must sit at the sites {list(SOLES.values())} (ids {soles} in the simulator), "
                f"got site ids {self.controller.zmp_estimator.sites}"
            )
        self._cause: str | None = None
        m = self.world.model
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

    def _control_steps(self, options: dict, name: str) -> int:
        """A delay option [s] as a whole number of control steps."""
        delay = float(options.get(name, 0.0))
        steps = round(delay / self.dt)
        if not (delay >= 0.0 and abs(steps * self.dt - delay) < 1e-9):
            raise SimError(
                f"plant.{name} = {delay:g} s must be a whole multiple (>= 0) of sim.control_dt = {self.dt:g} s"
            )
        return steps

    # ---- Plant interface ------------------------------------------------------------------------------
    def start(self) -> Measurement:
        self.world.reset("stand")
        self.sensing.reset()
        if self._actuation is not None:  # the servos hold the stand targets until the first commands arrive
            self._actuation.clear()
            self._actuation.extend(self.world.data.ctrl.copy() for _ in range(self._actuation_steps))
        self._cause = None
        if self.partner is not None:
            self.partner.start(self.world.data)
        feet = self.controller.start()
        m = self.measure(0.0)
        m.feet = feet
        return m

    def measure(self, t: float) -> Measurement:
        """The controller's measurement for the WPG (:meth:`wholebody.controller.WalkingController.measure`), plus
        the scheduled pushes at the CoM as a known wrench (``plant.known_wrench``)."""
        seen = self.controller.measure(t, self.sensing.read(), self.world.time)
        wrench = seen.wrench
        if self.known_wrench and self.com_events:
            wrench += self.world.schedule.wrenches_at(t)[0]  # the scheduled pushes at the CoM
        return Measurement(
            t=t,
            com_state=seen.com_state,
            wrench=wrench,
            feet=seen.feet,
            moved=seen.moved,
        )

    def run(self, plan: Plan, t0: float, t1: float) -> Rows:
        """Play ``plan`` over [t0, t1) [s], one control step every ``dt``, and log a row after each: the state at
        its end (row times t0 + dt .. t1), with the plan sampled at the same times.

        Per control step: the controller's joint targets (``actuation_delay`` late), ``substeps`` physics steps,
        the controller's sensing, and the log, in the simulator's frame (true CoM, true sole poses, the ZMP of the
        noise-free sensor means on the true soles). What is derived from the logged poses and readings (the soles'
        yaws, the true ZMP and contacts, the base errors) is computed once for the whole period, the same numbers.
        """
        n = max(1, round((t1 - t0) / self.dt))
        t = t0 + self.dt * np.arange(n)
        nb = len(self._logged_bodies)
        rows = Rows.zeros(t + self.dt)  # row i: the state after control step i, at t_i + dt
        rows.ik_ms = ik_ms = np.zeros(n)
        com, vel, wrench, zmp = rows.com, rows.com_velocity, rows.wrench, rows.zmp_measured
        contact = rows.contact
        translation, body_quat = np.zeros((n, nb, 3)), np.zeros((n, nb, 4))
        controller = self.controller
        states, planned_zmps = controller.follow(plan, t, t0 + n * self.dt)
        rows.com_planned[:] = states[1:, :, 0]  # the plan at the rows' times
        rows.zmp_planned[:] = planned_zmps[1:]
        bodies = self._logged_bodies
        log_wrench = self.com_events or self.hand_events
        d = self.world.data
        truth = self.world.sensor_readings  # the sensors' noise-free period means (view)
        estimated_zmp, base_error = rows.zmp_estimated, rows.base_error
        # the base errors at the end: the estimated and the true base x, y of each row (views of both configurations)
        qpos_xy, d_qpos_xy, estimated_xy, true_xy = controller.qpos[:2], d.qpos[:2], np.zeros((n, 2)), np.zeros((n, 2))
        # Views into the simulator's data (fixed for its lifetime) and bound methods, looked up once; their rows are
        # copied with take in mode "clip" (the indices are valid; mode "raise" with out= copies through a temporary).
        site_xpos, xpos, xquat = d.site_xpos, d.xpos, d.xquat
        world, read, control, sense = self.world, self.sensing.read, controller.step, controller.sense
        zmps = controller.zmp_estimator  # the true ZMP rows: at the end, from each row's sole poses and readings
        sole_rot, sole_pos, sole_beyond = np.zeros((n, 2, 9)), np.zeros((n, 2, 3)), np.zeros((n, 2, 3))
        sole_readings = np.zeros((n, 2, 6))
        partner = self.partner
        if partner is not None:
            partner.record(n, rows.t - self.dt, self.dt)  # the steps' start times (as t_next - dt below)
            hand_wrench, interaction = rows.hand_wrench, rows.interaction
            hands = controller.hand_estimator  # the hand wrench rows: at the end, from each row's poses and readings
            k = len(hands.sensors)
            hand_rot, hand_pos, hand_beyond = np.zeros((n, k, 9)), np.zeros((n, k, 3)), np.zeros((n, k, 3))
            hand_readings = np.zeros((n, k, 6))
            if self._table is not None:
                handle_xpos = np.zeros((n, 4, 3))  # the table's handles, the hands (self._handles)
        m = self.world.model
        for i, t_next in enumerate(rows.t.tolist()):
            if partner is not None:
                partner.update(t_next - self.dt, self.dt, m, d, i)
            q = control(i)
            ik_ms[i] = controller.ik_ms
            if self._actuation is not None:
                self._actuation.append(q)
                q = self._actuation.popleft()
            world.set_joint_targets(q)
            world.step(self.substeps)
            est = sense(read(), world.time)
            # log, in the simulator's frame: true CoM and soles, the ZMP of the sensors placed on the true soles
            true_com, true_vel = world.com_state()  # also refreshes the kinematics read below
            com[i] = true_com
            vel[i] = true_vel[:2]
            zmps.poses(d, sole_rot[i], sole_pos[i], sole_beyond[i])
            zmps.readings(truth, sole_readings[i])
            estimated_zmp[i] = est.zmp
            estimated_xy[i] = qpos_xy
            true_xy[i] = d_qpos_xy
            if log_wrench:
                wrench[i] = world.scheduled_wrench_at_com(t_next)
            if partner is not None:
                hands.poses(hand_rot[i], hand_pos[i], hand_beyond[i])
                hands.readings(truth, hand_readings[i])
                partner.log(i)
                if self._table is not None:
                    rows.object_tilt[i] = math.degrees(math.acos(min(1.0, d.xmat[self._table][8])))
                    site_xpos.take(self._handles, 0, handle_xpos[i], "clip")
            xpos.take(bodies, 0, translation[i], "clip")
            xquat.take(bodies, 0, body_quat[i], "clip")
        self._cause = self.world.fall_cause()
        zmp[:], contact[:] = zmps.estimate_many(sole_rot, sole_pos, sole_beyond, sole_readings)
        np.subtract(estimated_xy, true_xy, out=base_error)
        if partner is not None:
            hand_wrench[:] = hands.estimate_many(hand_rot, hand_pos, hand_beyond, hand_readings, com)
            wrench += hand_wrench
            interaction[:], grips = partner.logged()
            if self._table is not None:
                rows.object_gap[:] = np.linalg.norm(handle_xpos[:, :2] - handle_xpos[:, 2:], axis=2).max(axis=1)
        feet = rows.feet
        feet[:, :, :2] = sole_pos[:, :, :2]  # (the sole sensors' sites are the soles': their poses, copied above)
        # math.atan2 row by row (np.arctan2 may differ in the last bit): the yaw of each sole's rotation
        feet[:, :, 2] = np.reshape(
            [
                math.atan2(s, c)
                for s, c in zip(sole_rot[:, :, 3].ravel().tolist(), sole_rot[:, :, 0].ravel().tolist(), strict=True)
            ],
            (n, 2),
        )
        rows.feet_z[:] = sole_pos[:, :, 2]
        rows.extra = {
            "body_translation": translation,
            "body_quaternion": body_quat[:, :, [1, 2, 3, 0]],  # MuJoCo's wxyz -> xyzw
        }
        if partner is not None:
            rows.extra["partner_grip"] = grips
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
