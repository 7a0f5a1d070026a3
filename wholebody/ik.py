"""Whole-body differential inverse kinematics on mink.

One QP per control tick over the controller's own MuJoCo model instance (a
:class:`mink.Configuration` with its own data, never the simulator's): CoM, both sole
frames (full 6-D pose, flat sole, yaw), pelvis and torso orientation, optional hand
positions, and a posture regularisation towards the `stand` keyframe, under joint
position (and optional velocity) limits.

Default solver ``daqp``: mink builds the objective (its tasks' errors and Jacobians) and
daqp is called directly with the joint limits as simple bounds. ``mink:<solver>``
(e.g. ``mink:daqp``, ``mink:proxqp``) goes through :func:`mink.solve_ik` and qpsolvers.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import daqp
import mink
import mujoco
import numpy as np
import numpy.typing as npt

from .errors import WholeBodyError, unknown_name
from .model import RobotModel

SOLVERS = ("daqp", "mink:daqp", "mink:proxqp")
_INF = 1e30


@dataclass
class SoleTarget:
    """Flat sole pose: position of the sole site (3,) [m] and yaw [rad], world frame."""

    position: np.ndarray
    yaw: float = 0.0


@dataclass
class IKTargets:
    """What the whole-body IK tracks at one tick (world frame).

    Attributes:
        com: CoM position c (3,) [m].
        left_sole: Left sole pose (held when in stance, tracked when swinging).
        right_sole: Right sole pose.
        torso_yaw: Yaw of the pelvis and torso [rad] (roll and pitch target 0).
        left_hand: Left hand site position (3,) [m], or None for no hand task.
        right_hand: Right hand site position (3,) [m], or None.
    """

    com: np.ndarray
    left_sole: SoleTarget
    right_sole: SoleTarget
    torso_yaw: float = 0.0
    left_hand: np.ndarray | None = None
    right_hand: np.ndarray | None = None


@dataclass(frozen=True)
class IKWeights:
    """Task costs (mink units: per [m] or per [rad]); cost^2 weighs the squared error.

    Attributes:
        com: CoM cost (1,) or (3,).
        sole_position: Sole position cost.
        sole_orientation: Sole orientation cost.
        pelvis_orientation: Pelvis (root body) orientation cost, (roll, pitch, yaw) in its frame.
        torso_orientation: Torso site orientation cost, (roll, pitch, yaw) in its frame.
        hand_position: Hand position cost (when a hand target is given).
        posture: Posture cost per joint [1/rad], scalar.
        damping: Levenberg-Marquardt damping on all dofs.
    """

    com: float | tuple[float, float, float] = 100.0
    sole_position: float = 100.0
    sole_orientation: float = 50.0
    pelvis_orientation: tuple[float, float, float] = (2.0, 2.0, 5.0)
    torso_orientation: tuple[float, float, float] = (1.0, 1.0, 5.0)
    hand_position: float = 20.0
    posture: float = 0.1
    damping: float = 1e-6


@dataclass(frozen=True)
class IKFrames:
    """Names of the frames the IK uses in the model."""

    left_sole: str = "left_sole"
    right_sole: str = "right_sole"
    left_hand: str = "left_hand"
    right_hand: str = "right_hand"
    torso: str = "torso"
    keyframe: str = "stand"


def _yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    return (math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw))


@dataclass
class IKTiming:
    """Last tick's timings [s]."""

    build: float = 0.0
    solve: float = 0.0
    integrate: float = 0.0
    extra: dict[str, float] = field(default_factory=dict)


class WholeBodyIK:
    """Whole-body differential IK: one QP and one integration per control tick.

    Args:
        model: Controller-side model (its MuJoCo model is shared read-only; the IK owns
            its configuration data).
        solver: One of ``daqp`` (default), ``mink:daqp``, ``mink:proxqp``.
        weights: Task costs.
        frames: Frame names.
        limit_gain: Fraction in (0, 1] of the distance to a joint limit allowed per tick.
        velocity_limit: Joint speed bound [rad/s] (scalar, all joints), or None.

    Raises:
        WholeBodyError: On an unknown solver, frame or keyframe.
    """

    def __init__(
        self,
        model: RobotModel,
        solver: str = "daqp",
        weights: IKWeights | None = None,
        frames: IKFrames | None = None,
        limit_gain: float = 0.95,
        velocity_limit: float | None = None,
    ) -> None:
        if solver not in SOLVERS:
            raise unknown_name("IK solver", solver, SOLVERS)
        if not 0.0 < limit_gain <= 1.0:
            raise WholeBodyError(f"limit_gain must be in (0, 1], got {limit_gain}")
        self.model = model
        self.solver = solver
        self.weights = weights or IKWeights()
        self.frames = frames or IKFrames()
        m = model.mj_model
        for name in (self.frames.left_sole, self.frames.right_sole, self.frames.left_hand,
                     self.frames.right_hand, self.frames.torso):
            model.site_id(name)
        self.q_stand = model.keyframe_qpos(self.frames.keyframe)
        self.configuration = mink.Configuration(m, self.q_stand)
        w = self.weights
        f = self.frames
        self.com_task = mink.ComTask(cost=w.com)
        self.sole_tasks = {
            side: mink.FrameTask(name, "site", position_cost=w.sole_position,
                                 orientation_cost=w.sole_orientation)
            for side, name in (("left", f.left_sole), ("right", f.right_sole))
        }
        root_body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, 1)
        self.pelvis_task = mink.FrameTask(root_body, "body", position_cost=0.0,
                                          orientation_cost=np.asarray(w.pelvis_orientation))
        self.torso_task = mink.FrameTask(f.torso, "site", position_cost=0.0,
                                         orientation_cost=np.asarray(w.torso_orientation))
        self.hand_tasks = {
            side: mink.FrameTask(name, "site", position_cost=w.hand_position, orientation_cost=0.0)
            for side, name in (("left", f.left_hand), ("right", f.right_hand))
        }
        self.posture_task = mink.PostureTask(m, cost=w.posture)
        self.posture_task.set_target(self.q_stand)
        self.limits: list[mink.Limit] = [mink.ConfigurationLimit(m, gain=limit_gain)]
        # Simple bounds for the direct daqp path: 1-dof joints only, the root unbounded.
        limited = [j for j in range(m.njnt) if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE]
        one_dof = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
        if any(int(m.jnt_type[j]) not in one_dof for j in limited):
            raise WholeBodyError("the IK supports a free root plus hinge/slide joints only")
        limited = [j for j in limited if m.jnt_limited[j]]
        self._lim_qadr = m.jnt_qposadr[limited]
        self._lim_dadr = m.jnt_dofadr[limited]
        self._lim_lo = m.jnt_range[limited, 0]
        self._lim_hi = m.jnt_range[limited, 1]
        self._limit_gain = limit_gain
        self._lower = np.full(m.nv, -_INF)
        self._upper = np.full(m.nv, _INF)
        self._empty_a = np.zeros((0, m.nv))
        self.velocity_limit = velocity_limit
        if velocity_limit is not None:
            if velocity_limit <= 0.0:
                raise WholeBodyError(f"velocity_limit must be > 0 [rad/s], got {velocity_limit}")
            names = [m.joint(j).name for j in limited]
            self.limits.append(mink.VelocityLimit(m, {n: velocity_limit for n in names}))
        self._pose = np.empty(7)
        # Buffers of the direct objective: nonzero-cost rows of each task.
        tasks_all = [self.com_task, *self.sole_tasks.values(), self.pelvis_task, self.torso_task,
                     *self.hand_tasks.values()]
        self._task_rows = {id(t): np.flatnonzero(t.cost) for t in tasks_all}
        n_rows = sum(len(v) for v in self._task_rows.values())
        self._w = np.zeros((n_rows, m.nv))
        self._e = np.zeros(n_rows)
        joints = [j for j in range(m.njnt) if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE]
        self._joint_qadr = m.jnt_qposadr[joints]
        self._joint_dadr = m.jnt_dofadr[joints]
        self._posture_w2 = float(np.atleast_1d(w.posture)[0]) ** 2
        self.timing = IKTiming()
        self.last_dq = np.zeros(m.nv)

    # State ----------------------------------------------------------------------------------
    def reset(self, qpos: npt.ArrayLike | None = None) -> None:
        """Set the IK configuration (MuJoCo qpos layout); default: the stand keyframe."""
        self.configuration.update(np.array(self.q_stand if qpos is None else qpos, dtype=float))

    @property
    def qpos(self) -> np.ndarray:
        """Current IK configuration (nq,) (MuJoCo layout)."""
        return self.configuration.q

    def joint_targets(self) -> np.ndarray:
        """Joint position targets (nu,) [rad] in actuator order."""
        return self.configuration.data.qpos[self.model.actuator_qpos_adr].copy()

    def com(self) -> np.ndarray:
        """CoM of the IK configuration (3,) [m]."""
        return self.configuration.data.subtree_com[1].copy()

    def site_position(self, name: str) -> np.ndarray:
        """World position of a site of the IK configuration (3,) [m]."""
        return self.configuration.data.site_xpos[self.model.site_id(name)].copy()

    def site_rotation(self, name: str) -> np.ndarray:
        """World rotation (3, 3) of a site of the IK configuration."""
        return self.configuration.data.site_xmat[self.model.site_id(name)].reshape(3, 3).copy()

    # Targets ------------------------------------------------------------------------------
    def _set_pose(self, task: mink.FrameTask, position: np.ndarray, yaw: float) -> None:
        target = task.transform_target_to_world
        if target is None:
            p = self._pose
            p[0:4] = _yaw_quat(yaw)
            p[4:7] = position
            task.set_target(mink.SE3(wxyz_xyz=p))
            return
        # The task owns a copy of its target: update it in place (no allocation per tick).
        p = target.wxyz_xyz
        p[0:4] = _yaw_quat(yaw)
        p[4:7] = position

    def _tasks(self, targets: IKTargets) -> list[mink.Task]:
        if self.com_task.target_com is None or np.shape(targets.com) != (3,):
            self.com_task.set_target(np.asarray(targets.com, dtype=float))
        else:
            self.com_task.target_com[:] = targets.com
        self._set_pose(self.sole_tasks["left"], targets.left_sole.position, targets.left_sole.yaw)
        self._set_pose(self.sole_tasks["right"], targets.right_sole.position, targets.right_sole.yaw)
        zero = np.zeros(3)
        self._set_pose(self.pelvis_task, zero, targets.torso_yaw)
        self._set_pose(self.torso_task, zero, targets.torso_yaw)
        tasks: list[mink.Task] = [self.com_task, self.sole_tasks["left"], self.sole_tasks["right"],
                                  self.pelvis_task, self.torso_task, self.posture_task]
        for side, target in (("left", targets.left_hand), ("right", targets.right_hand)):
            if target is not None:
                self._set_pose(self.hand_tasks[side], np.asarray(target, dtype=float), 0.0)
                tasks.append(self.hand_tasks[side])
        return tasks

    # One tick -----------------------------------------------------------------------------
    def _objective(self, tasks: list[mink.Task]) -> tuple[np.ndarray, np.ndarray]:
        """QP objective (H, c) of mink's tasks, assembled into preallocated buffers.

        Same objective as :func:`mink.build_ik`, minus its overheads: rows with zero cost
        (the pelvis/torso position, the hands' orientation) are skipped and the posture
        task (identity Jacobian on the joints) is added to the diagonal directly.
        """
        cfg = self.configuration
        rows_w, rows_e = self._w, self._e
        r = 0
        mu = self.weights.damping
        for task in tasks:
            if task is self.posture_task:
                continue
            wj, we, mu_task = task.compute_qp_residual(cfg)
            sel = self._task_rows[id(task)]
            k = len(sel)
            rows_w[r:r + k] = wj[sel]
            rows_e[r:r + k] = we[sel]
            r += k
            mu += mu_task
        w_act = rows_w[:r]
        hess = w_act.T @ w_act
        grad = -(rows_e[:r] @ w_act)
        hess.flat[:: hess.shape[0] + 1] += mu
        # Posture: cost^2 ||dq_j + (q_j - q*_j)||^2 on the joint dofs.
        w2 = self._posture_w2
        d = self._joint_dadr
        hess[d, d] += w2
        grad[d] += w2 * (cfg.data.qpos[self._joint_qadr] - self.q_stand[self._joint_qadr])
        return hess, grad

    def step(self, targets: IKTargets, dt: float) -> np.ndarray:
        """One IK tick: solve for a displacement, integrate it, return the joint targets.

        Args:
            targets: What to track.
            dt: Control period [s] (> 0; scales the velocity limits).

        Returns:
            Joint position targets (nu,) [rad] in actuator order.

        Raises:
            WholeBodyError: If dt <= 0 or the QP has no solution.
        """
        if not dt > 0.0:
            raise WholeBodyError(f"dt must be > 0 [s], got {dt}")
        t0 = time.perf_counter()
        tasks = self._tasks(targets)
        cfg = self.configuration
        if self.solver == "daqp":
            hess, grad = self._objective(tasks)
            q = cfg.data.qpos
            g = self._limit_gain
            lo, hi = self._lower, self._upper
            lo[self._lim_dadr] = g * (self._lim_lo - q[self._lim_qadr])
            hi[self._lim_dadr] = g * (self._lim_hi - q[self._lim_qadr])
            if self.velocity_limit is not None:
                step = self.velocity_limit * dt
                np.maximum(lo[self._lim_dadr], -step, out=lo[self._lim_dadr])
                np.minimum(hi[self._lim_dadr], step, out=hi[self._lim_dadr])
            # Inside the limits by construction; clip for robustness against drift.
            np.minimum(lo, 0.0, out=lo)
            np.maximum(hi, 0.0, out=hi)
            t1 = time.perf_counter()
            dq, _, exitflag, _ = daqp.solve(hess, grad, self._empty_a, hi, lo)
            if exitflag < 1:
                raise WholeBodyError(f"IK QP failed (daqp exit flag {exitflag})")
        else:
            t1 = time.perf_counter()
            try:
                v = mink.solve_ik(cfg, tasks, dt, self.solver.split(":", 1)[1],
                                  damping=self.weights.damping, limits=self.limits)
            except mink.NoSolutionFound as exc:
                raise WholeBodyError(f"IK QP failed ({self.solver}): {exc}") from exc
            dq = v * dt
        t2 = time.perf_counter()
        mujoco.mj_integratePos(cfg.model, cfg.data.qpos, dq, 1.0)
        cfg.update()
        self.last_dq = dq
        t3 = time.perf_counter()
        self.timing.build, self.timing.solve, self.timing.integrate = t1 - t0, t2 - t1, t3 - t2
        return self.joint_targets()

    def solve(self, targets: IKTargets, dt: float = 0.005, iterations: int = 200, tol: float = 1e-9) -> int:
        """Iterate :meth:`step` until the displacement is below tol or iterations run out.

        Returns:
            The number of iterations done.
        """
        for k in range(iterations):
            self.step(targets, dt)
            if float(np.max(np.abs(self.last_dq))) < tol:
                return k + 1
        return iterations

    def current_targets(self) -> IKTargets:
        """Targets that hold the current configuration (CoM, soles, torso yaw from the pelvis)."""
        d = self.configuration.data
        out = []
        for name in (self.frames.left_sole, self.frames.right_sole):
            sid = self.model.site_id(name)
            r = d.site_xmat[sid].reshape(3, 3)
            out.append(SoleTarget(d.site_xpos[sid].copy(), math.atan2(r[1, 0], r[0, 0])))
        r_root = d.xmat[1].reshape(3, 3)
        return IKTargets(com=self.com(), left_sole=out[0], right_sole=out[1],
                         torso_yaw=math.atan2(r_root[1, 0], r_root[0, 0]))
