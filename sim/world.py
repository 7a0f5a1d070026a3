"""The simulated world: a MuJoCo scene, its sensors, and scheduled external wrenches.

Wrenches at the whole-body CoM go through ``mj_applyFT`` at ``subtree_com`` of the root body, into
``qfrc_applied`` (``xfrc_applied`` alone would act at one body's own CoM). Hand wrenches act at the hand site
on the hand body; they are written into that body's ``xfrc_applied`` row with the torque moved from the site
to the body's CoM (``n + (p_site - p_com) x f``): the same generalized force as ``mj_applyFT`` at the site,
but visible to the wrist force/torque sensors (MuJoCo's force sensors see ``xfrc_applied`` and contacts, not
``qfrc_applied``). The World owns those two ``xfrc_applied`` rows. With wrenches scheduled, each step uses
``mj_step1`` / ``mj_step2`` so the application points are those of the state being integrated; without, each
step is one ``mj_step`` (the same state). A partner (:mod:`sim.partner`) is part of the scene (``extend``),
integrated by MuJoCo: its steps are plain ``mj_step`` calls too.

Timing of the readings after ``step(n)``: encoders (qpos/qvel) are the new state at ``time``; the IMU comes from
the last step's dynamics pass (state one timestep earlier), as MuJoCo computes it; the force/torque sensors are
the mean of their readings at the n steps (:attr:`World.sensor_readings`): a real F/T sensor sampled at the control
rate reports its filtered signal over the period, not one instant of the contact's 1 kHz dynamics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt

from .assets import scene_path
from .errors import SimError, unknown_name
from .wrenches import POINTS, WrenchSchedule

_FT_SENSORS = (
    "left_sole_force",
    "left_sole_torque",
    "right_sole_force",
    "right_sole_torque",
    "left_wrist_force",
    "left_wrist_torque",
    "right_wrist_force",
    "right_wrist_torque",
)
_IMU_SENSORS = ("imu_gyro", "imu_acc", "imu_quat")
_HAND_SITES = {"left_hand": "left_hand", "right_hand": "right_hand"}
_SOLE_SITES = ("left_sole", "right_sole")


def _names(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> list[str]:
    return [mujoco.mj_id2name(model, obj, i) or "" for i in range(count)]


def _fast_index(idx: np.ndarray) -> slice | np.ndarray:
    """A slice for contiguous indices (a view, no copy), else the indices."""
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx


class Sensors:
    """One reading of what a real robot measures; every field is a view into one buffer.

    Attributes:
        time: Simulation time of the reading [s].
        q: Joint positions (nu,) [rad], actuator order (encoders).
        dq: Joint velocities (nu,) [rad/s], actuator order.
        gyro: Base angular velocity (3,) [rad/s], IMU (base) frame.
        acc: Proper acceleration (3,) [m/s^2], IMU frame (+9.81 along z at rest).
        quat: Base orientation (4,) wxyz (IMU frame in world).
        left_sole_force, left_sole_torque, right_sole_force, right_sole_torque: Wrench exerted by the foot on
            the sole plate (minus the ground reaction) (3,) [N], [N m], sole site frame, about the site; the mean
            over the last :meth:`World.step` call, as every F/T field.
        left_wrist_force, left_wrist_torque, right_wrist_force, right_wrist_torque: Wrench exerted by the
            wrist on the hand (3,) [N], [N m], wrist site frame, about the site.
    """

    __slots__ = ("time", "buffer", "q", "dq", "gyro", "acc", "quat", *_FT_SENSORS)

    def __init__(self, nu: int) -> None:
        self.time = 0.0
        self.buffer = np.zeros(2 * nu + 10 + 3 * len(_FT_SENSORS))
        """All values, contiguous: q, dq, gyro, acc, quat, then the F/T sensors in field order."""
        b, k = self.buffer, 2 * nu
        self.q, self.dq = b[:nu], b[nu:k]
        self.gyro, self.acc, self.quat = b[k : k + 3], b[k + 3 : k + 6], b[k + 6 : k + 10]
        k += 10
        for name in _FT_SENSORS:
            setattr(self, name, b[k : k + 3])
            k += 3

    def copy(self) -> Sensors:
        """An independent snapshot."""
        out = Sensors(self.q.size)
        out.time = self.time
        out.buffer[:] = self.buffer
        return out


@dataclass(frozen=True)
class GroundTruth:
    """Privileged simulator state (for the ground-truth estimator and metrics, never the controller's own).

    Attributes:
        time: [s].
        base_position: Base origin (3,) [m], world.
        base_quat: Base orientation (4,) wxyz.
        base_linear_velocity: Base origin velocity (3,) [m/s], world frame.
        base_angular_velocity: Base angular velocity (3,) [rad/s], world frame.
        com: Whole-body CoM (3,) [m], world.
        com_velocity: Whole-body CoM velocity (3,) [m/s], world.
    """

    time: float
    base_position: np.ndarray
    base_quat: np.ndarray
    base_linear_velocity: np.ndarray
    base_angular_velocity: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray


class World:
    """A MuJoCo scene stepped at a fixed timestep, with scheduled wrenches applied every step.

    Args:
        robot: Robot name (a folder under models/); ignored if ``scene`` is given.
        timestep: Physics timestep [s], > 0.
        schedule: External wrenches to apply; None = none.
        scene: Explicit scene path (overrides ``robot``).
        keyframe: Keyframe to start from.
        extend: ``extend(spec, data)`` adds to the scene (``mujoco.MjSpec``) before it is compiled, ``data`` the
            plain scene at ``keyframe`` (e.g. :func:`sim.partner.add_partner`); None = the scene as it is.

    Raises:
        SimError: unknown robot or keyframe, bad timestep, or a scene lacking the expected sites/sensors.
    """

    def __init__(
        self,
        robot: str = "hrp4like",
        timestep: float = 0.001,
        schedule: WrenchSchedule | None = None,
        scene: str | Path | None = None,
        keyframe: str = "stand",
        extend=None,
    ) -> None:
        if not (isinstance(timestep, (int, float)) and math.isfinite(timestep) and timestep > 0.0):
            raise SimError(f"timestep must be a finite number > 0 [s], got {timestep!r}")
        path = Path(scene) if scene is not None else scene_path(robot)
        self.model = mujoco.MjModel.from_xml_path(str(path))
        if extend is not None:
            plain = mujoco.MjData(self.model)
            key = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
            mujoco.mj_resetDataKeyframe(self.model, plain, key)
            mujoco.mj_forward(self.model, plain)
            spec = mujoco.MjSpec.from_file(str(path))
            extend(spec, plain)
            self.model = spec.compile()
        self.model.opt.timestep = float(timestep)
        self.data = mujoco.MjData(self.model)  # (its arrays keep their memory for its life: views stay valid)
        self._rk4 = int(self.model.opt.integrator) == int(mujoco.mjtIntegrator.mjINT_RK4)
        m = self.model
        self.site_names = _names(m, mujoco.mjtObj.mjOBJ_SITE, m.nsite)
        self.body_names = _names(m, mujoco.mjtObj.mjOBJ_BODY, m.nbody)
        self.keyframe_names = _names(m, mujoco.mjtObj.mjOBJ_KEY, m.nkey)
        self.sensor_names = _names(m, mujoco.mjtObj.mjOBJ_SENSOR, m.nsensor)
        self.joint_names = _names(m, mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu)
        """Actuated joints in actuator order (actuator name == joint name)."""
        if m.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE or m.jnt_bodyid[0] != 1:
            raise SimError("the scene's first body must carry the free joint (the floating base)")
        self.root_body = 1
        self.mass = float(m.body_subtreemass[self.root_body])
        """Total robot mass [kg]."""
        jnt = m.actuator_trnid[:, 0]
        self._qadr = m.jnt_qposadr[jnt].copy()
        self._dadr = m.jnt_dofadr[jnt].copy()
        # Sensor addresses, in the Sensors buffer's order after q, dq.
        adr = []
        for name in (*_IMU_SENSORS, *_FT_SENSORS):
            sid = self._sensor_id(name)
            adr.extend(range(m.sensor_adr[sid], m.sensor_adr[sid] + m.sensor_dim[sid]))
        self._sensor_adr = np.array(adr, dtype=int)
        ft = []
        for name in _FT_SENSORS:
            sid = self._sensor_id(name)
            ft.extend(range(m.sensor_adr[sid], m.sensor_adr[sid] + m.sensor_dim[sid]))
        self._ft_adr = _fast_index(np.array(ft, dtype=int))
        self._ft_sum = np.zeros(len(ft))
        self._ft_view = self.data.sensordata[self._ft_adr] if isinstance(self._ft_adr, slice) else None
        self.sensor_readings = np.zeros(m.nsensordata)
        """Sensor vector (nsensordata,) in the model's layout after the last :meth:`step`: ``sensordata`` with the
        force/torque sensors averaged over that call's physics steps [N, N m]."""
        # Wrench application: (point index in POINTS, body id, site id or -1 for the CoM).
        self._hand_site = {p: self.site_id(s) for p, s in _HAND_SITES.items()}
        self._sole_site = [self.site_id(s) for s in _SOLE_SITES]
        ground = m.geom_bodyid == 0
        sole_bodies = {int(m.site_bodyid[s]) for s in self._sole_site}
        sole_geoms = [g for g in range(m.ngeom) if int(m.geom_bodyid[g]) in sole_bodies]
        robot = ~ground
        robot[sole_geoms] = False
        self._ground_geom = ground
        self._nonsole_geom = robot
        self._wrench = np.zeros((len(POINTS), 6))
        self._targets: list[tuple[int, int, int]] = []
        self.schedule = WrenchSchedule()
        self.set_schedule(schedule)
        self._gt_fresh = False
        self.reset(keyframe)

    # ---- names ----------------------------------------------------------------------------------------
    def site_id(self, name: str) -> int:
        """Id of a site. Raises SimError naming the valid sites."""
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, name)
        if sid < 0:
            raise unknown_name("site", name, self.site_names)
        return sid

    def body_id(self, name: str) -> int:
        """Id of a body. Raises SimError naming the valid bodies."""
        bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if bid < 0:
            raise unknown_name("body", name, self.body_names, "bodies")
        return bid

    def _sensor_id(self, name: str) -> int:
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        if sid < 0:
            raise unknown_name("sensor", name, self.sensor_names)
        return sid

    # ---- state ----------------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        """Physics timestep [s]."""
        return float(self.model.opt.timestep)

    def keyframe_ctrl(self, keyframe: str = "stand") -> np.ndarray:
        """Position targets (nu,) [rad] stored with a keyframe."""
        return self.model.key_ctrl[self._key_id(keyframe)].copy()

    def _key_id(self, keyframe: str) -> int:
        kid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
        if kid < 0:
            raise unknown_name("keyframe", keyframe, self.keyframe_names)
        return kid

    def reset(self, keyframe: str = "stand") -> None:
        """Reset to a keyframe (qpos, qvel, ctrl, time 0) and compute the derived quantities."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._key_id(keyframe))  # zeroes xfrc_applied
        self.data.time = 0.0
        mujoco.mj_forward(self.model, self.data)
        self.sensor_readings[:] = self.data.sensordata
        self._wrench[:] = 0.0
        self._scales = []
        self._gt_fresh = True

    def set_schedule(self, schedule: WrenchSchedule | None) -> None:
        """Replace the wrench schedule (None = no wrench)."""
        self.schedule = schedule if schedule is not None else WrenchSchedule()
        self._scales: list[float] = []
        self._wrench[:] = 0.0
        for sid in self._hand_site.values():
            self.data.xfrc_applied[self.model.site_bodyid[sid]] = 0.0
        targets = []
        for point in self.schedule.points:
            i = POINTS.index(point)
            if point == "com":
                targets.append((i, self.root_body, -1))
            else:
                sid = self._hand_site[point]
                targets.append((i, int(self.model.site_bodyid[sid]), sid))
        self._targets = targets

    def alter_body(self, body: str, mass: float = 0.0, com: npt.ArrayLike = (0.0, 0.0, 0.0)) -> None:
        """Make the simulated robot differ from its model file (which the controller's copy keeps): ``mass`` [kg]
        added to a body (its inertia scaled alike) and its CoM moved by ``com`` (3,) [m], body frame; then reset.

        Raises:
            SimError: an unknown body (naming the valid ones) or a mass that would not stay > 0.
        """
        bid = self.body_id(body)
        offset = np.asarray(com, dtype=float)
        if offset.shape != (3,) or not np.isfinite(offset).all():
            raise SimError(f"body {body!r}: the CoM offset must be 3 finite numbers [m], got {com!r}")
        m = self.model
        new_mass = float(m.body_mass[bid]) + float(mass)
        if not new_mass > 0.0:
            raise SimError(f"body {body!r}: mass {m.body_mass[bid]:g} kg + {mass:g} kg must stay > 0")
        m.body_inertia[bid] *= new_mass / m.body_mass[bid]
        m.body_mass[bid] = new_mass
        m.body_ipos[bid] += offset
        mujoco.mj_setConst(m, self.data)
        self.mass = float(m.body_subtreemass[self.root_body])
        self.reset()

    def set_joint_targets(self, q_targets: npt.ArrayLike) -> None:
        """Write position targets (nu,) [rad], actuator order, into ``data.ctrl``."""
        q = np.asarray(q_targets, dtype=float)
        if q.shape != (self.model.nu,):
            raise SimError(f"joint targets must have shape ({self.model.nu},), got {q.shape}")
        self.data.ctrl[:] = q

    # ---- stepping -------------------------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance n physics steps (none for n < 1), applying the scheduled wrenches at each.

        The sensors are evaluated at every step (``sensordata`` after ``step(n)`` is what it is after n plain
        ``mj_step`` calls), and the force/torque readings are averaged over the n steps into
        :attr:`sensor_readings`: with a control period of n steps, the mean over the period is what a sensor read
        at the control rate gives (a sample of the last step alone missed 10 % of Fig. 1a's 150 N push). For every
        integrator but RK4, ``mj_step`` is ``mj_step1`` + ``mj_step2``; without scheduled wrenches
        ``qfrc_applied`` stays zero, and the steps go to ``mj_step`` whole.
        """
        if n < 1:
            return
        m, d = self.model, self.data
        total, ft, sensordata = self._ft_sum, self._ft_adr, d.sensordata
        reading = self._ft_view  # the F/T part of sensordata (a view; None if not contiguous)
        total[:] = 0.0
        try:
            if not self._targets and not self._rk4:
                d.qfrc_applied[:] = 0.0
                for _ in range(n):
                    mujoco.mj_step(m, d)
                    total += sensordata[ft] if reading is None else reading
            else:
                for _ in range(n):
                    mujoco.mj_step1(m, d)
                    d.qfrc_applied[:] = 0.0
                    if self._targets:
                        self._apply_wrenches(m, d)
                    mujoco.mj_step2(m, d)
                    total += sensordata[ft] if reading is None else reading
        finally:
            self._gt_fresh = False
        readings = self.sensor_readings
        readings[:] = sensordata
        total *= 1.0 / n
        readings[ft] = total

    def _apply_wrenches(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """The scheduled wrenches of this step: at the CoM through qfrc_applied, at the hands through
        xfrc_applied (the wrist sensors see those; the torque moved to the body's CoM)."""
        scales = self.schedule.scales(d.time)
        if scales != self._scales:  # ramps: recompute; constant phases: keep
            self._scales = scales
            self.schedule.fill_wrenches(scales, self._wrench)
        for i, body, site in self._targets:
            w = self._wrench[i]
            if site < 0:
                mujoco.mj_applyFT(m, d, w[:3], w[3:], d.subtree_com[body], body, d.qfrc_applied)
            else:
                fx, fy, fz = w[0], w[1], w[2]
                p, c = d.site_xpos[site], d.xipos[body]
                rx, ry, rz = p[0] - c[0], p[1] - c[1], p[2] - c[2]
                xf = d.xfrc_applied[body]
                xf[0], xf[1], xf[2] = fx, fy, fz
                xf[3] = w[3] + ry * fz - rz * fy
                xf[4] = w[4] + rz * fx - rx * fz
                xf[5] = w[5] + rx * fy - ry * fx

    @property
    def applied_wrenches(self) -> np.ndarray:
        """Wrenches (3, 6) [N, N m] applied during the last step, rows in ``wrenches.POINTS`` order, world."""
        return self._wrench.copy()

    # ---- sensors --------------------------------------------------------------------------------------
    def read_sensors(self, out: Sensors | None = None) -> Sensors:
        """Read encoders, IMU and force/torque sensors (averaged over the last :meth:`step`); fills ``out`` in place
        if given (no allocation)."""
        if out is None:
            out = Sensors(self.model.nu)
        d, nu = self.data, self.model.nu
        # the methods (np.take adds a Python wrapper), mode "clip" (valid indices; "raise" copies through a temporary)
        d.qpos.take(self._qadr, None, out.q, "clip")
        d.qvel.take(self._dadr, None, out.dq, "clip")
        self.sensor_readings.take(self._sensor_adr, None, out.buffer[2 * nu :], "clip")
        out.time = float(d.time)
        return out

    # ---- privileged -----------------------------------------------------------------------------------
    def _refresh(self) -> None:
        if not self._gt_fresh:
            m, d = self.model, self.data
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            mujoco.mj_comVel(m, d)
            mujoco.mj_subtreeVel(m, d)
            self._gt_fresh = True

    def ground_truth(self) -> GroundTruth:
        """Privileged base pose/velocity and CoM of the current state (recomputes the kinematics if stale)."""
        self._refresh()
        d = self.data
        quat = d.qpos[3:7].copy()
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, quat)
        return GroundTruth(
            time=float(d.time),
            base_position=d.qpos[0:3].copy(),
            base_quat=quat,
            base_linear_velocity=d.qvel[0:3].copy(),
            base_angular_velocity=rot.reshape(3, 3) @ d.qvel[3:6],
            com=d.subtree_com[self.root_body].copy(),
            com_velocity=d.subtree_linvel[self.root_body].copy(),
        )

    def com_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Privileged whole-body CoM (3,) [m] and its velocity (3,) [m/s], world frame, of the current state.

        The cheap part of :meth:`ground_truth` (no copies, no dataclass): both are views into the simulator's
        data (do not write them), valid until the next :meth:`step`.
        """
        self._refresh()
        d = self.data
        return d.subtree_com[self.root_body], d.subtree_linvel[self.root_body]

    def site_position(self, name: str) -> np.ndarray:
        """Privileged world position (3,) [m] of a site in the current state."""
        sid = self.site_id(name)
        self._refresh()
        return self.data.site_xpos[sid].copy()

    def scheduled_wrench_at_com(self, t: float | None = None) -> np.ndarray:
        """Privileged "known wrench": the schedule's total at time t [s] (default: now) about the current CoM.

        Returns:
            [f, n] (6,) [N, N m], world frame, torque about the whole-body CoM.
        """
        self._refresh()
        d = self.data
        positions = {p: d.site_xpos[s] for p, s in self._hand_site.items()}
        time = d.time if t is None else t
        return self.schedule.total_at_com(time, d.subtree_com[self.root_body], positions)

    def fall_cause(self, min_base_height: float = 0.4, max_tilt: float = 1.0) -> str | None:
        """Why the robot counts as fallen, or None.

        Args:
            min_base_height: Lowest allowed base height [m].
            max_tilt: Largest allowed angle between the base z axis and the vertical [rad].

        Returns:
            None, or a one-line reason: base too low, trunk tilted, or a floor contact of a geom that is not
            a sole (contacts of the last step).
        """
        d = self.data
        height = d.qpos[2]
        if height < min_base_height:
            return f"base height {height:.3f} m < {min_base_height:.3f} m"
        qx, qy = d.qpos[4], d.qpos[5]
        cos_tilt = 1.0 - 2.0 * (qx * qx + qy * qy)
        if cos_tilt < math.cos(max_tilt):
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, cos_tilt))))
            return f"trunk tilt {tilt:.1f} deg > {math.degrees(max_tilt):.1f} deg"
        if d.ncon:
            g = d.contact.geom
            bad = (self._ground_geom[g[:, 0]] & self._nonsole_geom[g[:, 1]]) | (
                self._ground_geom[g[:, 1]] & self._nonsole_geom[g[:, 0]]
            )
            if bad.any():
                k = int(np.argmax(bad))
                geom = int(g[k, 1] if self._nonsole_geom[g[k, 1]] else g[k, 0])
                body = self.body_names[self.model.geom_bodyid[geom]]
                return f"floor contact of {body} (geom {geom}), not a sole"
        return None
