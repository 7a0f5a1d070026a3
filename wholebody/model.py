"""The controller's own copy of the robot model (MuJoCo and Pinocchio).

Loaded from the MJCF file, separate from the simulator's model and data: the controller
computes its kinematics here from encoders and a base estimate, never from the simulator.
"""

from __future__ import annotations

from pathlib import Path
from xml.etree import ElementTree

import mujoco
import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .errors import WholeBodyError, unknown_name


def fast_index(idx: np.ndarray) -> slice | np.ndarray:
    """A slice for contiguous indices (cheaper to index with than the array), else the indices."""
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx


def _names(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> list[str]:
    return [mujoco.mj_id2name(model, obj, i) or "" for i in range(count)]


def _build_pin_model(path: Path) -> pin.Model:
    """Pinocchio model from the MJCF; a scene's included robot file if the scene itself fails.

    Pinocchio's MJCF parser does not follow `<include>`: try the included files then.
    """
    try:
        return pin.buildModelFromMJCF(str(path))
    except (RuntimeError, ValueError) as first:
        for inc in ElementTree.parse(path).getroot().iter("include"):
            candidate = path.parent / inc.get("file", "")
            try:
                return pin.buildModelFromMJCF(str(candidate))
            except (RuntimeError, ValueError):
                continue
        raise WholeBodyError(f"Pinocchio could not load {path}: {first}") from first


class RobotModel:
    """Controller-side robot model: a MuJoCo model instance plus a Pinocchio model.

    Both are built from the same MJCF. The floating root must be the first body with a
    free joint (MuJoCo qpos layout [p (3), quat wxyz (4), joints]). Joint targets are
    returned in actuator order; actuators drive joints one to one.

    Args:
        mjcf_path: Path to the scene (or robot) MJCF file [str or Path].

    Raises:
        WholeBodyError: If the file does not load or the first joint is not a free joint.
    """

    def __init__(self, mjcf_path: str | Path) -> None:
        path = Path(mjcf_path)
        if not path.is_file():
            raise WholeBodyError(f"MJCF file not found: {path}")
        self.path = path
        self.mj_model = mujoco.MjModel.from_xml_path(str(path))
        self.mj_data = mujoco.MjData(self.mj_model)
        m = self.mj_model
        if m.njnt == 0 or m.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE or m.jnt_bodyid[0] != 1:
            raise WholeBodyError("the first body of the model must carry a free joint (floating root)")
        self.site_names = _names(m, mujoco.mjtObj.mjOBJ_SITE, m.nsite)
        self.body_names = _names(m, mujoco.mjtObj.mjOBJ_BODY, m.nbody)
        self.sensor_names = _names(m, mujoco.mjtObj.mjOBJ_SENSOR, m.nsensor)
        self.key_names = _names(m, mujoco.mjtObj.mjOBJ_KEY, m.nkey)
        self.joint_names = _names(m, mujoco.mjtObj.mjOBJ_JOINT, m.njnt)
        trn = m.actuator_trntype
        if np.any(trn != mujoco.mjtTrn.mjTRN_JOINT):
            raise WholeBodyError("every actuator must drive a joint (trntype joint)")
        act_joints = m.actuator_trnid[:, 0]
        self.actuator_names = _names(m, mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu)
        self.actuator_qpos_adr = m.jnt_qposadr[act_joints].copy()
        self.actuator_dof_adr = m.jnt_dofadr[act_joints].copy()
        self.mass = float(m.body_subtreemass[1])
        self.gravity = m.opt.gravity.copy()

        pin_model = _build_pin_model(path)
        if pin_model.nq != m.nq or pin_model.nv != m.nv:
            raise WholeBodyError(
                f"Pinocchio model (nq={pin_model.nq}, nv={pin_model.nv}) does not match MuJoCo's (nq={m.nq}, nv={m.nv})"
            )
        self.pin_model = pin_model
        self.pin_data = pin_model.createData()

    # Names -> ids ------------------------------------------------------------------------
    def site_id(self, name: str) -> int:
        """Id of a site, or an error listing the valid site names."""
        i = mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_SITE, name)
        if i < 0:
            raise unknown_name("site", name, self.site_names)
        return i

    def body_id(self, name: str) -> int:
        """Id of a body, or an error listing the valid body names."""
        i = mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_BODY, name)
        if i < 0:
            raise unknown_name("body", name, self.body_names)
        return i

    def sensor_slice(self, name: str, dim: int) -> slice:
        """Slice of a sensor in `sensordata`, checking its dimension."""
        i = mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        if i < 0:
            raise unknown_name("sensor", name, self.sensor_names)
        if self.mj_model.sensor_dim[i] != dim:
            got = int(self.mj_model.sensor_dim[i])
            raise WholeBodyError(f"sensor {name!r} has dimension {got}, expected {dim}")
        adr = int(self.mj_model.sensor_adr[i])
        return slice(adr, adr + dim)

    def keyframe_id(self, name: str) -> int:
        """Index of a keyframe, or an error listing the keyframes."""
        i = mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_KEY, name)
        if i < 0:
            raise unknown_name("keyframe", name, self.key_names)
        return i

    def keyframe_qpos(self, name: str) -> np.ndarray:
        """qpos of a keyframe (MuJoCo layout), or an error listing the keyframes."""
        return self.mj_model.key_qpos[self.keyframe_id(name)].copy()

    # Kinematics of the controller's own data ------------------------------------------------
    def update(self, qpos: npt.ArrayLike) -> None:
        """Forward kinematics of the controller's MuJoCo data at qpos (MuJoCo layout)."""
        self.mj_data.qpos[:] = qpos
        mujoco.mj_kinematics(self.mj_model, self.mj_data)
        mujoco.mj_comPos(self.mj_model, self.mj_data)

    def site_pose(self, site: int) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) [m] and rotation (3, 3) of a site after :meth:`update`."""
        d = self.mj_data
        return d.site_xpos[site].copy(), d.site_xmat[site].reshape(3, 3).copy()

    def subtree_inertial(self, body: int) -> tuple[float, np.ndarray]:
        """Mass [kg] and world CoM (3,) [m] of a body's subtree after :meth:`update`."""
        return float(self.mj_model.body_subtreemass[body]), self.mj_data.subtree_com[body].copy()

    # MuJoCo <-> Pinocchio conventions ------------------------------------------------------
    @staticmethod
    def pin_q(qpos: npt.ArrayLike, out: np.ndarray | None = None) -> np.ndarray:
        """Pinocchio configuration from MuJoCo's qpos (root quaternion wxyz -> xyzw), into ``out`` if given."""
        qpos = np.asarray(qpos, dtype=float)
        w = float(qpos[3])  # read before writing: out may be qpos itself
        q = np.empty_like(qpos) if out is None else out
        q[:] = qpos
        q[3:6] = q[4:7]
        q[6] = w
        return q

    @staticmethod
    def pin_v(qpos: npt.ArrayLike, qvel: npt.ArrayLike, out: np.ndarray | None = None) -> np.ndarray:
        """Pinocchio velocity from MuJoCo's qvel, into ``out`` if given.

        MuJoCo's free joint velocity is [linear velocity of the root origin in the world
        frame, angular velocity in the root frame]; Pinocchio's free flyer uses both in the
        root frame.
        """
        qpos = np.asarray(qpos, dtype=float)
        v = np.empty(len(qvel)) if out is None else out
        v[:] = qvel
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, qpos[3:7])
        np.matmul(v[0:3], rot.reshape(3, 3), out=v[0:3])  # R^T v
        return v
