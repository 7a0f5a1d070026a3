"""State estimation from what a real robot measures.

- Measured ZMP from the two sole force/torque sensors.
- External wrench at the CoM from the wrist force/torque sensors, with the paper's
  quasi-static transformation (section IV-A).
- CoM position and velocity from the controller's own model, given joint encoders and a
  floating-base estimate from a *named* base estimator (``ground_truth`` is privileged).

MuJoCo's force/torque sensors report the wrench that the parent body exerts on the
sensor site's body (the child side), about the site, in the site frame. Quasi-statically
the wrench the environment exerts on what lies beyond the sensor is then
w_env = -w_sensor - w_gravity(beyond the sensor).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .errors import WholeBodyError, unknown_name
from .model import RobotModel

# Pure functions ------------------------------------------------------------------------------


_NEXT = np.array([1, 2, 0])  # component i + 1 (mod 3)
_PREV = np.array([2, 0, 1])  # component i + 2 (mod 3)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products of (3,) or row-wise of (k, 3) arrays: ``np.cross(a, b)``, the same operations, several
    times cheaper for small arrays."""
    return a[..., _NEXT] * b[..., _PREV] - a[..., _PREV] * b[..., _NEXT]


def transport_wrench(
    force: npt.ArrayLike, torque: npt.ArrayLike, p_from: npt.ArrayLike, p_to: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Move the reference point of a wrench (same world-aligned frame).

    Args:
        force: Force f (3,) [N].
        torque: Torque n (3,) [N m] about p_from.
        p_from: Current reference point (3,) [m].
        p_to: New reference point (3,) [m].

    Returns:
        (f, n + (p_from - p_to) x f): the same wrench about p_to.
    """
    f = np.asarray(force, dtype=float)
    r = np.asarray(p_from, dtype=float) - np.asarray(p_to, dtype=float)
    return f.copy(), np.asarray(torque, dtype=float) + cross(r, f)


class ZmpEstimate(NamedTuple):
    """Measured ZMP and per-foot CoPs on the ground plane z = 0 (a named tuple of floats: made at every control
    step).

    Attributes:
        zmp: Combined ZMP (x, y) [m]; NaN when `valid` is False.
        valid: True when the total normal force exceeds the contact threshold.
        left_cop: Left-foot CoP (x, y) [m]; NaN without left contact.
        right_cop: Right-foot CoP (x, y) [m]; NaN without right contact.
        left_contact: Left normal force above the threshold.
        right_contact: Right normal force above the threshold.
        normal_force: Total normal force f^z [N].
    """

    zmp: tuple[float, float]
    valid: bool
    left_cop: tuple[float, float]
    right_cop: tuple[float, float]
    left_contact: bool
    right_contact: bool
    normal_force: float


_NAN2 = (math.nan, math.nan)


def zmp_from_foot_wrenches(
    left_force,
    left_torque_origin,
    right_force,
    right_torque_origin,
    min_normal_force: float = 5.0,
) -> ZmpEstimate:
    """Combined ZMP of two ground-reaction wrenches (world frame, about the world origin): p = (-n^y, n^x) / f^z.

    Args:
        left_force: Ground reaction force on the left foot (3,) [N] (an array or a sequence of floats).
        left_torque_origin: Its torque about the world origin (3,) [N m].
        right_force: Same for the right foot (3,) [N].
        right_torque_origin: (3,) [N m].
        min_normal_force: Contact threshold on f^z [N].

    Returns:
        The estimate; NaN fields and False flags where there is no contact.
    """
    lx, ly = float(left_torque_origin[0]), float(left_torque_origin[1])
    rx, ry = float(right_torque_origin[0]), float(right_torque_origin[1])
    fz_left, fz_right = float(left_force[2]), float(right_force[2])
    fz = fz_left + fz_right
    lc, rc, valid = fz_left > min_normal_force, fz_right > min_normal_force, fz > min_normal_force
    return ZmpEstimate(
        zmp=(-(ly + ry) / fz, (lx + rx) / fz) if valid else _NAN2,
        valid=valid,
        left_cop=(-ly / fz_left, lx / fz_left) if lc else _NAN2,
        right_cop=(-ry / fz_right, rx / fz_right) if rc else _NAN2,
        left_contact=lc,
        right_contact=rc,
        normal_force=fz,
    )


# Sensors on the controller's model ---------------------------------------------------------


class WrenchSensor:
    """A force/torque sensor pair at a site, read on the controller's model.

    Converts a reading into the wrench that the environment exerts on the subtree beyond
    the sensor (quasi-static: the subtree's weight from the controller's model is removed,
    its accelerations are neglected).

    Args:
        model: Controller-side model.
        force_sensor: Name of the 3-D force sensor.
        torque_sensor: Name of the 3-D torque sensor at the same site.
        compensate_weight: Remove the weight of the subtree beyond the sensor.

    Raises:
        WholeBodyError: On unknown names or sensors at different sites.
    """

    def __init__(
        self, model: RobotModel, force_sensor: str, torque_sensor: str, compensate_weight: bool = True
    ) -> None:
        m = model.mj_model
        self.model = model
        self._f = model.sensor_slice(force_sensor, 3)
        self._n = model.sensor_slice(torque_sensor, 3)
        ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, s) for s in (force_sensor, torque_sensor)]
        sites = [int(m.sensor_objid[i]) for i in ids]
        if any(m.sensor_objtype[i] != mujoco.mjtObj.mjOBJ_SITE for i in ids) or sites[0] != sites[1]:
            raise WholeBodyError(f"sensors {force_sensor!r} and {torque_sensor!r} must share one site")
        self.site = sites[0]
        self.body = int(m.site_bodyid[self.site])
        self.compensate_weight = compensate_weight

    def environment_wrench(self, sensordata: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World-aligned wrench the environment applies beyond the sensor.

        Call :meth:`RobotModel.update` with the estimated configuration first.

        Args:
            sensordata: The robot's sensor vector (MuJoCo `sensordata` layout).

        Returns:
            (force (3,) [N], torque (3,) [N m] about the site, site position (3,) [m]).
        """
        d = self.model.mj_data
        rot = d.site_xmat[self.site].reshape(3, 3)
        p = d.site_xpos[self.site].copy()
        f = -(rot @ sensordata[self._f])
        n = -(rot @ sensordata[self._n])
        if self.compensate_weight:
            mass = self.model.mj_model.body_subtreemass[self.body]
            weight = mass * self.model.gravity
            f -= weight
            n -= cross(d.subtree_com[self.body] - p, weight)
        return f, n, p


def _sensor_rows(sensors) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sites (k,), bodies (k,) and readings' indices (k, 6) (force, torque) in the sensor vector of k sensors, to
    read them all at once with ``take``."""
    sites = np.array([w.site for w in sensors])
    bodies = np.array([w.body for w in sensors])
    readings = np.array([[*range(w._f.start, w._f.stop), *range(w._n.start, w._n.stop)] for w in sensors])
    return sites, bodies, readings


class ZmpEstimator:
    """Measured ZMP from the sole force/torque sensors.

    Args:
        model: Controller-side model (updated with the estimated configuration before use).
        left: (force sensor, torque sensor) names at the left sole.
        right: Same at the right sole.
        compensate_foot_weight: Remove the weight of what lies below each sensor.
        min_normal_force: Contact threshold on f^z [N].
    """

    def __init__(
        self,
        model: RobotModel,
        left: tuple[str, str] = ("left_sole_force", "left_sole_torque"),
        right: tuple[str, str] = ("right_sole_force", "right_sole_torque"),
        compensate_foot_weight: bool = True,
        min_normal_force: float = 5.0,
    ) -> None:
        self.left = WrenchSensor(model, *left, compensate_weight=compensate_foot_weight)
        self.right = WrenchSensor(model, *right, compensate_weight=compensate_foot_weight)
        self.min_normal_force = min_normal_force
        # Both feet at once: the computation of WrenchSensor.environment_wrench, on Python floats.
        pair = (self.left, self.right)
        self._model = model
        self._sites, self._bodies, self._readings = _sensor_rows(pair)
        mass = model.mj_model.body_subtreemass[self._bodies] * compensate_foot_weight
        self._weight = (mass[:, None] * model.gravity).tolist()  # (2, 3) [N]
        self._weight_rows = [np.array([self._weight[0][j], self._weight[1][j]]) for j in range(3)]  # per axis (2,)

    def estimate(self, sensordata: np.ndarray, poses: mujoco.MjData | None = None) -> ZmpEstimate:
        """ZMP on z = 0 from the current sensor vector, the sensors placed where ``poses`` has them.

        ``poses``: the data of the same model whose sites and subtree CoMs to use (kinematics up to date), e.g. the
        simulator's for the true soles; default: the controller model's (its estimated configuration).

        Per foot, with the sensor rotation R, position p and the weight W of what lies below it at c:
        f = -R f_s - W, n = -R n_s - (c - p) x W about p, then n + p x f about the world origin; on Python floats
        (a few dozen operations: a numpy call each would cost more than the arithmetic).
        """
        d = self._model.mj_data if poses is None else poses
        wrenches = []
        for (r0, r1, r2, r3, r4, r5, r6, r7, r8), (sfx, sfy, sfz, snx, sny, snz), (px, py, pz), c, (wx, wy, wz) in zip(
            d.site_xmat.take(self._sites, 0).tolist(),
            sensordata.take(self._readings).tolist(),
            d.site_xpos.take(self._sites, 0).tolist(),
            d.subtree_com.take(self._bodies, 0).tolist(),
            self._weight,
            strict=True,
        ):
            rx, ry, rz = c[0] - px, c[1] - py, c[2] - pz
            fx = -(r0 * sfx + r1 * sfy + r2 * sfz) - wx
            fy = -(r3 * sfx + r4 * sfy + r5 * sfz) - wy
            fz = -(r6 * sfx + r7 * sfy + r8 * sfz) - wz
            nx = -(r0 * snx + r1 * sny + r2 * snz) - (ry * wz - rz * wy) + (py * fz - pz * fy)
            ny = -(r3 * snx + r4 * sny + r5 * snz) - (rz * wx - rx * wz) + (pz * fx - px * fz)
            wrenches += [(fx, fy, fz), (nx, ny, 0.0)]  # n^z does not enter the ZMP
        return zmp_from_foot_wrenches(*wrenches, self.min_normal_force)

    @property
    def sites(self) -> list[int]:
        """Ids of the (left, right) sensors' sites in the controller's model."""
        return self._sites.tolist()

    def poses(self, poses: mujoco.MjData, rotations: np.ndarray, positions: np.ndarray, beyond: np.ndarray) -> None:
        """Copy the (left, right) sensors' poses in ``poses`` (as :meth:`estimate` reads them) into (2, 9) site
        rotations, (2, 3) site positions [m] and (2, 3) CoMs of what lies below each sensor [m], for
        :meth:`estimate_many`."""
        poses.site_xmat.take(self._sites, 0, rotations, "clip")
        poses.site_xpos.take(self._sites, 0, positions, "clip")
        poses.subtree_com.take(self._bodies, 0, beyond, "clip")

    def readings(self, sensordata: np.ndarray, out: np.ndarray) -> None:
        """Copy the (left, right) sensors' readings (2, 6) [N, N m] (force, torque) out of a sensor vector."""
        sensordata.take(self._readings, None, out, "clip")

    def estimate_many(
        self, rotations: np.ndarray, positions: np.ndarray, beyond: np.ndarray, readings: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`estimate` of n instants at once from their :meth:`poses` (n, 2, ...) and :meth:`readings` (n, 2, 6):
        the ZMPs (n, 2) [m] (NaN without contact) and the contact flags (n, 2) (left, right). The same operations in
        the same order on arrays (elementwise: the same bits as the Python floats of :meth:`estimate`)."""
        r = [rotations[..., j] for j in range(9)]
        s = [readings[..., j] for j in range(6)]
        p, c, w = [positions[..., j] for j in range(3)], [beyond[..., j] for j in range(3)], self._weight_rows
        rel = [c[j] - p[j] for j in range(3)]
        f = [-(r[3 * j] * s[0] + r[3 * j + 1] * s[1] + r[3 * j + 2] * s[2]) - w[j] for j in range(3)]
        nx = -(r[0] * s[3] + r[1] * s[4] + r[2] * s[5]) - (rel[1] * w[2] - rel[2] * w[1]) + (p[1] * f[2] - p[2] * f[1])
        ny = -(r[3] * s[3] + r[4] * s[4] + r[5] * s[5]) - (rel[2] * w[0] - rel[0] * w[2]) + (p[2] * f[0] - p[0] * f[2])
        fz = f[2][:, 0] + f[2][:, 1]
        contact = f[2] > self.min_normal_force
        valid = fz > self.min_normal_force
        zmp = np.full((len(fz), 2), math.nan)  # divided where valid only (no warning, no errstate: it costs 5 us)
        np.divide(-(ny[:, 0] + ny[:, 1]), fz, out=zmp[:, 0], where=valid)
        np.divide(nx[:, 0] + nx[:, 1], fz, out=zmp[:, 1], where=valid)
        return zmp, contact


@dataclass(frozen=True)
class ComWrench:
    """External wrench at the CoM in a world-aligned frame (paper, eq. 6 and IV-A).

    Attributes:
        force: f (3,) [N].
        torque: n (3,) [N m] about the CoM.
        com: The CoM point c (3,) [m] it is expressed at.
    """

    force: np.ndarray
    torque: np.ndarray
    com: np.ndarray


class HandWrenchEstimator:
    """External wrench at the CoM from the wrist force/torque sensors (quasi-static).

    For each hand, the environment's wrench on the hand (sensor reading, sign flipped,
    hand weight removed) is transported from the sensor site to the CoM:
    [f, n + (p_sensor - c) x f], and the hands are summed.

    Args:
        model: Controller-side model.
        sensors: (force, torque) sensor names per hand.
        compensate_hand_weight: Remove the weight of each hand (mass and CoM of the
            subtree beyond the sensor, from the controller's model).
    """

    def __init__(
        self,
        model: RobotModel,
        sensors: tuple[tuple[str, str], ...] = (
            ("left_wrist_force", "left_wrist_torque"),
            ("right_wrist_force", "right_wrist_torque"),
        ),
        compensate_hand_weight: bool = True,
    ) -> None:
        self.model = model
        self.sensors = [WrenchSensor(model, f, n, compensate_hand_weight) for f, n in sensors]
        # All sensors at once: WrenchSensor.environment_wrench's operations on (k, 3) rows (the same bits).
        m = model.mj_model
        self._sites, self._bodies, self._readings = _sensor_rows(self.sensors)
        self._weight = m.body_subtreemass[self._bodies][:, None] * model.gravity if compensate_hand_weight else None
        k = len(self.sensors)  # buffers of environment_forces (the controller's, every control step)
        self._rot = np.zeros((k, 9))
        self._rot33 = self._rot.reshape(k, 3, 3)
        self._read = np.zeros((k, 6))
        self._read_force = self._read[:, :3, None]
        self._force = np.zeros((k, 3, 1))
        self._force_rows = self._force.reshape(k, 3)
        # -(R s) - W as (-W) - R s: the same bits (IEEE addition commutes, negation is exact), one call less
        self._negative_weight = np.zeros((k, 3)) if self._weight is None else -self._weight

    def poses(self, rotations: np.ndarray, positions: np.ndarray, beyond: np.ndarray) -> None:
        """Copy the sensors' poses in the model's current configuration into (k, 9) site rotations, (k, 3) site
        positions [m] and (k, 3) CoMs of what lies beyond each sensor [m] (for :meth:`estimate_many`)."""
        d = self.model.mj_data
        d.site_xmat.take(self._sites, 0, rotations, "clip")
        d.site_xpos.take(self._sites, 0, positions, "clip")
        d.subtree_com.take(self._bodies, 0, beyond, "clip")

    def readings(self, sensordata: np.ndarray, out: np.ndarray) -> None:
        """Copy the sensors' readings (k, 6) [N, N m] (force, torque) out of a sensor vector."""
        sensordata.take(self._readings, None, out, "clip")

    def _environment(self, rotations, positions, beyond, readings) -> tuple[np.ndarray, np.ndarray]:
        """WrenchSensor.environment_wrench on rows (..., k): forces and torques about the sites (..., k, 3)."""
        rot = rotations.reshape(*rotations.shape[:-1], 3, 3)
        f = -(rot @ readings[..., :3, None])[..., 0]
        n = -(rot @ readings[..., 3:, None])[..., 0]
        if self._weight is not None:
            f -= self._weight
            n -= cross(beyond - positions, self._weight)
        return f, n

    def environment_wrenches(self, sensordata: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`WrenchSensor.environment_wrench` of every sensor: forces (k, 3) [N], torques (k, 3) [N m] about
        the sites, site positions (k, 3) [m], world-aligned (call :meth:`RobotModel.update` first)."""
        d = self.model.mj_data
        p = d.site_xpos.take(self._sites, axis=0)
        beyond = d.subtree_com.take(self._bodies, axis=0)
        f, n = self._environment(d.site_xmat.take(self._sites, axis=0), p, beyond, sensordata.take(self._readings))
        return f, n, p

    def environment_forces(self, sensordata: np.ndarray) -> np.ndarray:
        """The forces (k, 3) [N] of :meth:`environment_wrenches` alone, the same numbers (the same operations on
        the same layout), into a buffer overwritten at the next call; no torques (the hands' admittance reads the
        forces only, every control step)."""
        self.model.mj_data.site_xmat.take(self._sites, 0, self._rot, "clip")
        sensordata.take(self._readings, None, self._read, "clip")
        np.matmul(self._rot33, self._read_force, self._force)
        return np.subtract(self._negative_weight, self._force_rows, self._force_rows)

    def estimate(self, sensordata: np.ndarray, com: np.ndarray | None = None) -> ComWrench:
        """Sum of the hands' external wrenches about the CoM.

        Args:
            sensordata: The robot's sensor vector.
            com: CoM point (3,) [m]; default: the controller model's CoM after its last update.

        Returns:
            The wrench at the CoM.
        """
        c = self.model.mj_data.subtree_com[1].copy() if com is None else np.asarray(com, dtype=float)
        f, n, p = self.environment_wrenches(sensordata)
        n += cross(p - c, f)  # transported to the CoM (transport_wrench, every row)
        return ComWrench(force=f.sum(axis=0), torque=n.sum(axis=0), com=c)

    def estimate_many(
        self, rotations: np.ndarray, positions: np.ndarray, beyond: np.ndarray, readings: np.ndarray, com: np.ndarray
    ) -> np.ndarray:
        """:meth:`estimate` of n instants at once, from their :meth:`poses` (n, k, ...), :meth:`readings` (n, k, 6)
        and CoM points (n, 3) [m]: the wrenches (n, 6) [N, N m] at the CoM, the same numbers."""
        f, n = self._environment(rotations, positions, beyond, readings)
        n += cross(positions - com[:, None, :], f)
        return np.concatenate([f.sum(axis=1), n.sum(axis=1)], axis=1)


# Base estimators -------------------------------------------------------------------------------


class GroundTruthBase:
    """Base pose and velocity read from the simulator's state: PRIVILEGED information.

    An explicit, named choice (``ground_truth``): no real robot has this.

    Args:
        sim_data: The simulator's MjData; only its root free joint (qpos[0:7], qvel[0:6]) is read.
    """

    name = "ground_truth"

    def __init__(self, sim_data: mujoco.MjData) -> None:
        self._data = sim_data

    def estimate(self, joint_qpos: np.ndarray, **_: object) -> tuple[np.ndarray, np.ndarray]:
        """Root qpos (7,) [m, quat wxyz] and qvel (6,) (MuJoCo conventions)."""
        return self._data.qpos[0:7].copy(), self._data.qvel[0:6].copy()


class KinematicBase:
    """Base pose from the stance sole and the IMU orientation (no privileged data).

    The stance sole is assumed flat at its planned pose (position, yaw); the root
    orientation comes from the IMU orientation sensor; the root position follows from
    the leg kinematics of the controller's model. The root velocity is a low-pass
    filtered finite difference.

    Args:
        model: Controller-side model (its data is used as scratch).
        imu_site: Site of the IMU orientation sensor.
        sole_sites: Site names per side, {"left": ..., "right": ...}.
        velocity_filter: First-order filter coefficient in (0, 1] on the finite difference
            (1 = no filtering).
    """

    name = "kinematic"

    def __init__(
        self,
        model: RobotModel,
        imu_site: str = "imu",
        sole_sites: dict[str, str] | None = None,
        velocity_filter: float = 0.3,
    ) -> None:
        if not 0.0 < velocity_filter <= 1.0:
            raise WholeBodyError(f"velocity_filter must be in (0, 1], got {velocity_filter}")
        self.model = model
        self.imu_site = model.site_id(imu_site)
        sole_sites = sole_sites or {"left": "left_sole", "right": "right_sole"}
        self.sole_sites = {k: model.site_id(v) for k, v in sole_sites.items()}
        self.velocity_filter = velocity_filter
        self._prev: tuple[float, np.ndarray] | None = None
        self._vel = np.zeros(6)

    def estimate(
        self,
        joint_qpos: np.ndarray,
        *,
        imu_quat: np.ndarray,
        stance: str,
        stance_position: np.ndarray,
        stance_yaw: float,
        t: float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Root qpos (7,) and qvel (6,) in MuJoCo conventions.

        Args:
            joint_qpos: Joint positions (nq - 7,) [rad] in qpos order.
            imu_quat: World orientation of the IMU site, quaternion wxyz.
            stance: "left" or "right".
            stance_position: Planned stance-sole position (3,) [m].
            stance_yaw: Planned stance-sole yaw [rad].
            t: Time [s] (for the velocity).
        """
        if stance not in self.sole_sites:
            raise unknown_name("stance side", stance, self.sole_sites)
        m = self.model
        q = np.zeros(m.mj_model.nq)
        q[3] = 1.0
        q[7:] = joint_qpos
        m.update(q)  # root at the identity: site poses relative to the root
        d = m.mj_data
        r_imu_root = d.site_xmat[self.imu_site].reshape(3, 3)
        r_world_imu = np.empty(9)
        mujoco.mju_quat2Mat(r_world_imu, np.asarray(imu_quat, dtype=float))
        r_root = r_world_imu.reshape(3, 3) @ r_imu_root.T
        # Orientation from the IMU; position from the stance sole's planned position.
        sole = self.sole_sites[stance]
        p_sole_root = d.site_xpos[sole].copy()
        p_root = np.asarray(stance_position, dtype=float) - r_root @ p_sole_root
        del stance_yaw  # orientation comes from the IMU; yaw kept for interface symmetry
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, r_root.ravel())
        qpos = np.concatenate([p_root, quat])
        if self._prev is not None and t > self._prev[0]:
            t0, q0 = self._prev
            raw = np.empty(6)
            raw[0:3] = (p_root - q0[0:3]) / (t - t0)
            dq = np.empty(3)
            mujoco.mju_subQuat(dq, quat, q0[3:7])
            raw[3:6] = dq / (t - t0)
            self._vel += self.velocity_filter * (raw - self._vel)
        self._prev = (t, qpos.copy())
        return qpos, self._vel.copy()


BASE_ESTIMATORS = {"ground_truth": GroundTruthBase, "kinematic": KinematicBase}


def make_base_estimator(name: str, **kwargs: object) -> GroundTruthBase | KinematicBase:
    """Build a base estimator by name (``ground_truth`` or ``kinematic``)."""
    if name not in BASE_ESTIMATORS:
        raise unknown_name("base estimator", name, BASE_ESTIMATORS)
    return BASE_ESTIMATORS[name](**kwargs)  # type: ignore[arg-type]


# CoM state --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ComState:
    """CoM position c (3,) [m] and velocity c' (3,) [m/s] in the world frame."""

    position: np.ndarray
    velocity: np.ndarray


class ComEstimator:
    """CoM state from the controller's Pinocchio model: c(q) and c' = J_c(q) v.

    Args:
        model: Controller-side model.
    """

    def __init__(self, model: RobotModel) -> None:
        self.model = model
        self._q = np.zeros(model.pin_model.nq)
        self._v = np.zeros(model.pin_model.nv)

    def estimate(self, qpos: np.ndarray, qvel: np.ndarray) -> ComState:
        """CoM state from a full MuJoCo-layout qpos (nq,) and qvel (nv,).

        The root part comes from a base estimator, the joints from the encoders.
        """
        pm, pd = self.model.pin_model, self.model.pin_data
        q = RobotModel.pin_q(qpos, out=self._q)
        v = RobotModel.pin_v(qpos, qvel, out=self._v)
        c = pin.centerOfMass(pm, pd, q, v, False)
        return ComState(position=c, velocity=pd.vcom[0].copy())
