"""Whole-body differential inverse kinematics on mink.

One QP per control tick over the controller's own MuJoCo model instance (a
:class:`mink.Configuration` with its own data, never the simulator's): CoM, both sole
frames (full 6-D pose, flat sole, yaw), pelvis and torso orientation, optional hand
positions, and a posture regularisation towards the `stand` keyframe, under joint
position (and optional velocity) limits.

Default solver ``daqp``: the objective of mink's tasks is rebuilt here from MuJoCo's C
Jacobians with preallocated buffers (same errors and Jacobians as mink's ComTask and
FrameTask, see :meth:`WholeBodyIK._objective`), with the joint limits as simple bounds: the
unconstrained minimiser (a Cholesky solve) when it satisfies them, daqp called directly
otherwise. ``mink:<solver>`` (e.g. ``mink:daqp``, ``mink:proxqp``) goes through
:func:`mink.solve_ik` and qpsolvers: the reference. The residual rows are sized from the
frame list: 6 per frame task (:data:`_FRAME_ROWS`), 3 for the CoM (:data:`_COM_ROWS`).

The frame errors log(T_bt) and Jacobians jlog(T_tb) come from mink's C Lie kernels
(``mink.lie._lie_ops_c``, four calls a frame, the kernels mink's own FrameTask calls when they
are built): the one private mink name used here, kept because no public route keeps the speed.
Per IK step of benchmarks/ik_tick.py (6 frames; median of 3000 ticks, 2 loaded cores): with the
C kernels 56 us (9 us of it in the kernels); with :class:`FrameErrors`, the same quantities in
numpy from public formulas for all frames at once, 80 us (a chain of ~20 dependent array
operations, 0.3-2 us each, against 24 C calls of ~0.4 us); through mink's public
``FrameTask.compute_error`` / ``compute_jacobian`` the frame part takes 46 us instead of 17 us
(per-frame allocations, the frame pose fetched twice); through mink's public ``SE3`` (pure
Python, mink's own fallback) 568 us. Without the C module, or if it lacks one of the four
kernels, the IK uses :class:`FrameErrors`: the same ticks as ``mink:daqp`` to 1e-8 (tests), and
walk_forward's 3 s rows within 4e-11 of the C kernels'.
"""

from __future__ import annotations

import functools
import math
import struct
import time
from dataclasses import dataclass, field
from fractions import Fraction

import daqp
import mink
import mujoco
import numpy as np
import numpy.typing as npt
from scipy.linalg.lapack import dposv as _posv

from .errors import WholeBodyError, unknown_name
from .model import RobotModel, fast_index

_KERNELS = ("xmat_xpos_to_wxyz_xyz", "se3_rminus", "se3_inverse_multiply", "se3_jlog")
try:  # mink's C kernels, which its own FrameTask uses when they are built (private: see the module docstring)
    from mink.lie import _lie_ops_c as _lie

    if not all(hasattr(_lie, name) for name in _KERNELS):  # pragma: no cover
        _lie = None
except ImportError:  # pragma: no cover
    _lie = None  # FrameErrors: the same errors and Jacobians from public formulas in numpy

SOLVERS = ("daqp", "mink:daqp", "mink:proxqp")
_EPS = float(np.finfo(float).eps)  # mink's SE3: jlog = I below theta^2 = eps
_JLOG_IDENTITY_BELOW = 1e-10  # theta^2 [rad^2] below which mink's C kernels take jlog = I
_least = np.minimum.reduce  # ndarray.min() goes through a Python wrapper
_INF = 1e30
_FRAMES = ("pelvis", "torso", "left_sole", "right_sole", "left_hand", "right_hand")  # direct path order
_PELVIS, _TORSO, _LEFT_SOLE, _RIGHT_SOLE, _LEFT_HAND, _RIGHT_HAND = range(len(_FRAMES))
_pack_yaws = struct.Struct("3d").pack  # three yaws [rad] as bytes: equal bytes, equal bits
_FRAME_ROWS = 6  # residual rows of a frame task: its body twist error (v [m], omega [rad])
_COM_ROWS = 3  # residual rows of the CoM task


def _bernoulli_over_factorial(count: int) -> list[Fraction]:
    """B_2n / (2n)! for n = 1..count (B_2 = 1/6, B_4 = -1/30, ...), exact."""
    b = [Fraction(1)]
    for m in range(1, 2 * count + 1):
        b.append(-sum(math.comb(m + 1, k) * b[k] for k in range(m)) / (m + 1))
    return [b[2 * n] / math.factorial(2 * n) for n in range(1, count + 1)]


@functools.cache
def _jlog_series(degree: int) -> np.ndarray:
    """Taylor coefficients (degree + 1, 2) in t2 = theta^2 of beta(t2) and c4(t2), exact to float rounding.

    SE(3)'s left Jacobian inverse at xi = [v, omega] is the series sum_n B_n / n! ad^n = I - ad / 2 + g(ad), g even
    (Barfoot, State Estimation for Robotics; Sola et al., A micro Lie theory). ad = [[W, V], [0, W]] (W =
    skew(omega), V = skew(v)) has the minimal polynomial x (x^2 + t2)^2, so ad^2n = alpha_n t2^(n-1) ad^2 +
    gamma_n t2^(n-2) ad^4, and with W^4 = -t2 W^2, W^3 V + W^2 V W + W V W^2 + V W^3 = -t2 (WV + VW) - 2 d W^2
    (d = omega . v):

        g(ad) = beta [[W^2, WV + VW], [0, W^2]] - 2 c4 d [[0, W^2], [0, 0]],

    beta = sum_n B_2n / (2n)! (-t2)^(n-1) = (1 - (theta / 2) cot(theta / 2)) / theta^2 (SO(3)'s coefficient, and
    that of V(omega)^-1 in the log). Both series converge for theta < 2 pi; on [0, pi] their terms fall by 4 a
    degree, without the cancellation of the closed forms at small angles.
    """
    coef = _bernoulli_over_factorial(degree + 2)
    beta, c4 = [Fraction(0)] * (degree + 1), [Fraction(0)] * (degree + 1)
    alpha, gamma = Fraction(1), Fraction(0)
    for n, b in enumerate(coef, start=1):
        if n - 1 <= degree:
            beta[n - 1] += b * (-1) ** (n - 1)
        if 2 <= n <= degree + 2:
            c4[n - 2] += b * gamma
        alpha, gamma = -gamma, alpha - 2 * gamma
    series = np.array([[float(x), float(y)] for x, y in zip(beta, c4, strict=True)])
    series.setflags(write=False)  # cached
    return series


def _skew_map() -> np.ndarray:
    """S (3, 3, 3) with skew(w) = sum_k w_k S[k] (skew(w) a = w x a)."""
    s = np.zeros((3, 3, 3))
    for k, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        s[k, j, i], s[k, i, j] = 1.0, -1.0
    return s


class FrameErrors:
    """Body twist errors of frames towards their targets and mink's Jacobians of them, batched in numpy.

    For n frames b with targets t (world poses T_0b, T_0t) one :meth:`update` computes, over all frames at once,
    what mink's FrameTask computes per frame: the error e = log(T_bt) (mink's ``target.minus(frame)``,
    ``tangent = [v [m], omega [rad]]``) and jlog(T_tb) = rjacinv(log T_tb) = ljacinv(e) (mink's
    ``(target.inverse() @ frame).jlog()``), the Jacobian of e is -jlog(T_tb) [R^T 0; 0 R^T] J.

    SO(3) log from the rotation matrix R = R_0b^T R_0t: theta = atan2(|vee(R - R^T)|, tr R - 1) (accurate at all
    angles), omega = theta vee(R - R^T) / |vee(R - R^T)| (0 at theta = 0); near pi (cos theta < -0.995) that
    axis loses digits and the frame goes through MuJoCo's mju_mat2Quat and the quaternion log instead, as mink.
    v = V(omega)^-1 p_bt and jlog from the power series of :func:`_jlog_series` (no small-angle branch: mink's
    closed forms lose digits to cancellation between theta^2 = eps and theta ~ 0.1 rad, these do not). As mink
    does, jlog is the identity when theta^2 < ``identity_below`` (mink's SE3: float64 eps; its C kernels: 1e-10).

    Cost: ~20 dependent numpy operations, ~23 us for 6 frames (mink's C kernels: 4 calls of ~0.4 us a frame).

    Args:
        n: Number of frames.
        identity_below: jlog is the identity below this theta^2 [rad^2].

    Attributes (buffers, written by the caller before :meth:`update`, read after it):
        rot: Frame rotations R_0b (n, 3, 3).
        pos: Frame positions p_0b (n, 3) [m].
        target_rot: Target rotations R_0t (n, 3, 3).
        target_pos: Target positions p_0t (n, 3) [m].
        log: e = log(T_bt) (n, 6), [v, omega].
        jlog: jlog(T_tb) (n, 6, 6).
    """

    DEGREE = 28  # terms of the series on [0, pi^2]: the last is 4^-28 of the first
    NEAR_PI = -1.99  # 2 cos(theta) below which (theta > 3.04 rad) omega comes from the quaternion

    def __init__(self, n: int, identity_below: float = _EPS) -> None:
        self.n = n
        self.rot, self.target_rot = np.tile(np.eye(3), (n, 1, 1)), np.tile(np.eye(3), (n, 1, 1))
        self.pos, self.target_pos = np.zeros((n, 3)), np.zeros((n, 3))
        self._rot_t = self.rot.transpose(0, 2, 1)
        self._identity_below, self._identity, self._eye6 = identity_below, np.zeros((n, 1), bool), np.eye(6)
        # R_bt, augmented by a 1 so that one product gives [vee(R - R^T), tr R - 1] = 2 [sin(theta) u, cos(theta)]
        self._rel = np.zeros((n, 10))
        self._rel[:, 9] = 1.0
        self._rel33 = self._rel[:, :9].reshape(n, 3, 3)
        vee = np.zeros((10, 4))
        for col, (a, b) in enumerate(((7, 5), (2, 6), (3, 1))):
            vee[a, col], vee[b, col] = 1.0, -1.0
        vee[[0, 4, 8], 3], vee[9, 3] = 1.0, -1.0
        self._vee = vee
        self._sc = np.zeros((n, 4))
        s = self._sc[:, :3]
        self._s, self._cos2, self._s_row, self._s_col = s, self._sc[:, 3], s[:, None, :], s[:, :, None]
        self._ns2 = np.zeros((n, 1, 1))
        self._ns, self._theta, self._ratio = self._ns2.reshape(n), np.zeros(n), np.zeros(n)
        self._ratio_col, self._tiny = self._ratio[:, None], np.full(n, 1e-300)
        self._t2 = np.zeros((n, 1))
        self._theta_col = self._theta[:, None]
        self._powers = np.arange(self.DEGREE + 1.0)
        self._vander = np.zeros((n, self.DEGREE + 1))
        # All coefficients of a frame from one product with the powers of t2:
        # [1 - t2 beta, -1/2, beta (x d), -2 c4 (x d), beta, 1] (the d products after it, see update).
        series = _jlog_series(self.DEGREE)  # (cached: 6 ms)
        poly = np.zeros((self.DEGREE + 1, 6))
        poly[0, 0], poly[1:, 0] = 1.0, -series[:-1, 0]
        poly[0, 1] = -0.5
        poly[:, 2], poly[:, 3], poly[:, 4] = series[:, 0], -2.0 * series[:, 1], series[:, 0]
        poly[0, 5] = 1.0
        self._poly = poly
        self._coef = np.zeros((n, 6))
        self._coef_v, self._coef_j, self._coef_d = self._coef[:, None, :3], self._coef[:, None, 3:], self._coef[:, 2:4]
        # One feature row per frame: [outer(e, e) (36), 1, v (3), omega (3), p (3), outer(omega, p) (9)]; the
        # jlog features are its first 43 columns, the features of v its last 15 (omega, p, outer(omega, p)).
        self._x = np.zeros((n, 55))
        x = self._x
        x[:, 36] = 1.0
        self._x_jlog, self._x_v = x[:, :43], x[:, 40:]
        self._ee, self._e_col, self._e_row = x[:, :36].reshape(n, 6, 6), x[:, 37:43, None], x[:, None, 37:43]
        self.log = x[:, 37:43]
        self._v_row, self._omega = x[:, None, 37:40], x[:, 40:43]
        self._omega_col, self._p_col, self._p_row = x[:, 40:43, None], x[:, 43:46, None], x[:, None, 43:46]
        self._omega_p = x[:, 46:].reshape(n, 3, 3)
        self._map_v, self._map_jlog = self._v_map(), self._jlog_map()
        self._v_terms = np.zeros((n, 10))
        self._v_terms33, self._d = self._v_terms[:, :9].reshape(n, 3, 3), self._v_terms[:, 9:]
        self._jlog_terms = np.zeros((n, 3 * 36))
        self._jlog_terms3 = self._jlog_terms.reshape(n, 3, 36)
        self._jlog_flat = np.zeros((n, 1, 36))
        self.jlog = self._jlog_flat.reshape(n, 6, 6)
        self._dp = np.zeros((n, 3))
        self._dp_col = self._dp[:, :, None]

    @staticmethod
    def _v_map() -> np.ndarray:
        """M (15, 10): [omega, p, outer(omega, p)] M = [p, omega x p, omega, d = omega . p]."""
        m = np.zeros((15, 4, 3))
        m[3:6, 0] = np.eye(3)
        for k, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):  # (omega x p)_k = omega_i p_j - omega_j p_i
            m[6 + 3 * i + j, 1, k], m[6 + 3 * j + i, 1, k] = 1.0, -1.0
        m[0:3, 2] = np.eye(3)
        m[[6, 10, 14], 3, 0] = 1.0
        return m.reshape(15, 12)[:, :10]

    @staticmethod
    def _jlog_map() -> np.ndarray:
        """M (43, 108): [outer(e, e), 1, e] M = the three terms of jlog, [[0, W^2], [0, 0]],
        [[W^2, WV + VW], [0, W^2]] and I - ad / 2, with W^2 = omega omega^T - t2 I, WV + VW = v omega^T +
        omega v^T - 2 d I (V = skew(v), W = skew(omega), ad = [[W, V], [0, W]])."""
        m = np.zeros((43, 3, 6, 6))
        ee = m[:36].reshape(6, 6, 3, 6, 6)
        for i in range(3):
            for j in range(3):
                for block in (0, 3):
                    ee[3 + i, 3 + j, 1, block + i, block + j] += 1.0  # omega omega^T
                    ee[3 + j, 3 + j, 1, block + i, block + i] -= 1.0  # -t2 I
                ee[3 + i, 3 + j, 0, i, 3 + j] += 1.0
                ee[3 + j, 3 + j, 0, i, 3 + i] -= 1.0
                ee[i, 3 + j, 1, i, 3 + j] += 1.0  # v omega^T
                ee[3 + i, j, 1, i, 3 + j] += 1.0  # omega v^T
                ee[j, 3 + j, 1, i, 3 + i] -= 2.0  # -2 d I
        m[36, 2] = np.eye(6)
        skew = _skew_map()
        for k in range(3):
            m[37 + k, 2, 0:3, 3:6] = -0.5 * skew[k]
            m[40 + k, 2, 0:3, 0:3] = m[40 + k, 2, 3:6, 3:6] = -0.5 * skew[k]
        return m.reshape(43, 108)

    def update(self) -> None:
        """Compute :attr:`log` and :attr:`jlog` from the poses."""
        np.matmul(self._rot_t, self.target_rot, self._rel33)  # R_bt = R_0b^T R_0t
        np.matmul(self._rel, self._vee, self._sc)
        np.matmul(self._s_row, self._s_col, self._ns2)
        ns = np.sqrt(self._ns, self._ns)
        theta = np.arctan2(ns, self._cos2, self._theta)
        ratio = np.maximum(ns, self._tiny, out=self._ratio)
        np.divide(theta, ratio, ratio)
        np.multiply(self._s, self._ratio_col, self._omega)
        if _least(self._cos2) < self.NEAR_PI:
            self._near_pi()
        np.multiply(self._theta_col, self._theta_col, self._t2)
        np.power(self._t2, self._powers, self._vander)
        np.matmul(self._vander, self._poly, self._coef)
        np.subtract(self.target_pos, self.pos, self._dp)
        np.matmul(self._rot_t, self._dp_col, self._p_col)  # p_bt = R_0b^T (p_0t - p_0b)
        np.matmul(self._omega_col, self._p_row, self._omega_p)
        np.matmul(self._x_v, self._map_v, self._v_terms)
        np.multiply(self._coef_d, self._d, self._coef_d)
        # v = V(omega)^-1 p = (1 - t2 beta) p - (omega x p) / 2 + beta d omega (SO(3)'s ljacinv, d = omega . p)
        np.matmul(self._coef_v, self._v_terms33, self._v_row)
        np.matmul(self._e_col, self._e_row, self._ee)
        np.matmul(self._x_jlog, self._map_jlog, self._jlog_terms)
        np.matmul(self._coef_j, self._jlog_terms3, self._jlog_flat)
        identity = np.less(self._t2, self._identity_below, self._identity)
        if identity.any():
            np.copyto(self.jlog, self._eye6, where=identity[:, :, None])

    def _near_pi(self) -> None:
        """omega of the frames near pi from their quaternion (mju_mat2Quat, Shepperd's method), as mink."""
        quat = np.zeros(4)
        for k in np.flatnonzero(self._cos2 < self.NEAR_PI):
            mujoco.mju_mat2Quat(quat, self._rel[k, :9])
            if quat[0] < 0.0:
                quat *= -1.0
            norm = math.hypot(*quat[1:])
            self._omega[k] = 2.0 * math.atan2(norm, quat[0]) / norm * quat[1:]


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
        left_hand: Left hand site position (3,) [m] (an array or 3 floats), or None for no hand task.
        right_hand: Right hand site position (3,) [m], or None.
    """

    com: np.ndarray
    left_sole: SoleTarget
    right_sole: SoleTarget
    torso_yaw: float = 0.0
    left_hand: npt.ArrayLike | None = None
    right_hand: npt.ArrayLike | None = None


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


def _set_yaw(quat: np.ndarray, yaw: float) -> None:
    """Write the quaternion (w, x, y, z) of a rotation by yaw [rad] about z (x, y stay 0)."""
    quat[0] = math.cos(0.5 * yaw)
    quat[3] = math.sin(0.5 * yaw)


def _set_yaw_matrix(rot: np.ndarray, yaw: float) -> None:
    """Write the rotation matrix (3, 3) of a rotation by yaw [rad] about z (the other entries stay)."""
    c, s = math.cos(yaw), math.sin(yaw)
    rot[0, 0] = rot[1, 1] = c
    rot[1, 0] = s
    rot[0, 1] = -s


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
        held_joints: Joints the IK does not move (no task needs them; default the fingers, whose stand
            posture lies on their joint limit): they keep their configuration, and the other joints solve the
            problem without them (mink's DofFreezingTask as a constraint on the mink path).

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
        held_joints: tuple[str, ...] = ("left_finger", "right_finger"),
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
        for name in (
            self.frames.left_sole,
            self.frames.right_sole,
            self.frames.left_hand,
            self.frames.right_hand,
            self.frames.torso,
        ):
            model.site_id(name)
        self.q_stand = model.keyframe_qpos(self.frames.keyframe)
        self.configuration = mink.Configuration(m, self.q_stand)
        w = self.weights
        f = self.frames
        self.com_task = mink.ComTask(cost=w.com)
        self.sole_tasks = {
            side: mink.FrameTask(name, "site", position_cost=w.sole_position, orientation_cost=w.sole_orientation)
            for side, name in (("left", f.left_sole), ("right", f.right_sole))
        }
        root_body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, 1)
        self.pelvis_task = mink.FrameTask(
            root_body, "body", position_cost=0.0, orientation_cost=np.asarray(w.pelvis_orientation)
        )
        self.torso_task = mink.FrameTask(
            f.torso, "site", position_cost=0.0, orientation_cost=np.asarray(w.torso_orientation)
        )
        self.hand_tasks = {
            side: mink.FrameTask(name, "site", position_cost=w.hand_position, orientation_cost=0.0)
            for side, name in (("left", f.left_hand), ("right", f.right_hand))
        }
        self.posture_task = mink.PostureTask(m, cost=w.posture)
        self.posture_task.set_target(self.q_stand)
        self.limits: list[mink.Limit] = [mink.ConfigurationLimit(m, gain=limit_gain)]
        # Simple bounds for the direct daqp path: 1-dof joints only, the root (joint 0, RobotModel) unbounded.
        limited = list(range(1, m.njnt))
        one_dof = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
        if any(int(m.jnt_type[j]) not in one_dof for j in limited):
            raise WholeBodyError("the IK supports a free root plus hinge/slide joints only")
        limited = [j for j in limited if m.jnt_limited[j]]
        self._lim_qadr = fast_index(m.jnt_qposadr[limited])
        self._lim_dadr = fast_index(m.jnt_dofadr[limited])
        self._lim_lo = m.jnt_range[limited, 0]
        self._lim_hi = m.jnt_range[limited, 1]
        self._limit_gain = limit_gain
        self._lower = np.full(m.nv, -_INF)
        self._bounds_active = False  # at the last tick's answer (daqp's)
        self._upper = np.full(m.nv, _INF)
        self._lim_range = np.stack([self._lim_lo, self._lim_hi])  # (2, limited) [rad or m]
        self._lim_step = np.zeros_like(self._lim_range)  # g (limit - q), written each tick
        self._lim_step_lo, self._lim_step_hi = self._lim_step
        d = self._lim_dadr
        self._lim_views = (self._lower[d], self._upper[d]) if isinstance(d, slice) else None
        self._empty_a = np.zeros((0, m.nv))
        self.velocity_limit = velocity_limit
        joint_names = [m.joint(j).name for j in range(m.njnt)]
        one_dof_names = joint_names[1:]  # the hinges and slides after the root
        for name in held_joints:
            if name not in one_dof_names:
                raise unknown_name("held joint", name, one_dof_names)
        self._held = np.array([m.jnt_dofadr[m.joint(n).id] for n in held_joints], dtype=int)
        self._constraints = [mink.DofFreezingTask(m, dof_indices=self._held.tolist())] if len(self._held) else []
        if velocity_limit is not None:
            if velocity_limit <= 0.0:
                raise WholeBodyError(f"velocity_limit must be > 0 [rad/s], got {velocity_limit}")
            names = [m.joint(j).name for j in limited]
            self.limits.append(mink.VelocityLimit(m, {n: velocity_limit for n in names}))
        # Direct path. Target poses (wxyz_xyz) of the frames of _FRAMES, shared with mink's
        # tasks (their targets are views of it: both paths read the same targets).
        self._frame_tasks = [
            self.pelvis_task,
            self.torso_task,
            self.sole_tasks["left"],
            self.sole_tasks["right"],
            self.hand_tasks["left"],
            self.hand_tasks["right"],
        ]
        n_frames = len(self._frame_tasks)
        self._target = np.zeros((n_frames, 7))
        self._target[:, 0] = 1.0
        for k, task in enumerate(self._frame_tasks):
            task.transform_target_to_world = mink.SE3(wxyz_xyz=self._target[k])
        self._target_quat = [self._target[k, :4] for k in range(n_frames)]
        self._target_pos = [self._target[k, 4:] for k in range(n_frames)]
        self._target_xyz = self._target[:, 4:]
        self._target_yaws = b""  # the (torso, left sole, right sole) yaws [rad] in the quaternions (_pack_yaws)
        self.com_task.set_target(np.zeros(3))
        d = self.configuration.data
        self._data, self._qpos, self._subtree_com = d, d.qpos, d.subtree_com[1]
        root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, root_body)
        site_ids = [model.site_id(t.frame_name) for t in self._frame_tasks[1:]]
        nv = m.nv
        self._jac = np.zeros((n_frames, 6, nv))  # world-aligned [linear; angular] Jacobians at the frames
        self._frame_args = [  # per frame: Jacobian function, id, its outputs, xmat, xpos, target
            (mujoco.mj_jacBody, root, self._jac[0, :3], self._jac[0, 3:], d.xmat[root], d.xpos[root], self._target[0]),
            *(
                (
                    mujoco.mj_jacSite,
                    i,
                    self._jac[k, :3],
                    self._jac[k, 3:],
                    d.site_xmat[i],
                    d.site_xpos[i],
                    self._target[k],
                )
                for k, i in enumerate(site_ids, start=1)
            ),
        ]
        self._root_xmat, self._site_xmat, self._site_ids = d.xmat[root], d.site_xmat, np.array(site_ids)
        self._frame_errors = FrameErrors(n_frames, identity_below=_JLOG_IDENTITY_BELOW)
        self._root_xpos, self._site_xpos = d.xpos[root], d.site_xpos
        rot = self._frame_errors.rot  # frame rotations R_0b
        self._rot9, self._rot_t = rot.reshape(n_frames, 9), rot.transpose(0, 2, 1)[:, None]
        self._jac_body = np.zeros((n_frames, 2, 3, nv))  # [R^T 0; 0 R^T] J
        self._jac_split = self._jac.reshape(n_frames, 2, 3, nv)
        self._jac_body6 = self._jac_body.reshape(n_frames, 6, nv)
        self._jlog = np.zeros((n_frames, 6, 6))
        # Unweighted residual rows: 6 per frame (jlog J_body, error log(T_bt)), then the CoM
        # (J_com, c* - c); the rows with a cost are gathered in mink's task order (CoM,
        # soles, pelvis, torso, hands) and weighted (-cost for frames, cost for the CoM).
        frame_rows = _FRAME_ROWS * n_frames
        n_rows = frame_rows + _COM_ROWS
        self._w, self._e = np.zeros((n_rows, nv)), np.zeros(n_rows)
        self._w_frames = self._w[:frame_rows].reshape(n_frames, _FRAME_ROWS, nv)
        self._err = self._e[:frame_rows].reshape(n_frames, _FRAME_ROWS)
        self._w_com, self._e_com = self._w[frame_rows:], self._e[frame_rows:]
        frame_cost = np.array([t.cost for t in self._frame_tasks])  # (n_frames, _FRAME_ROWS)
        com_cost = np.broadcast_to(self.com_task.cost, (_COM_ROWS,))
        w_act, e_act = np.zeros((n_rows, nv)), np.zeros(n_rows)
        self._rows = {}  # hand frames in use -> the rows (k,) to gather, their weights (k, 1), negated (k,), buffers
        hand_sets = ((), (_LEFT_HAND,), (_RIGHT_HAND,), (_LEFT_HAND, _RIGHT_HAND))
        for hands in hand_sets:
            order = (_LEFT_SOLE, _RIGHT_SOLE, _PELVIS, _TORSO, *hands)  # mink's task order
            sel = [np.arange(frame_rows, n_rows), *(_FRAME_ROWS * k + np.flatnonzero(frame_cost[k]) for k in order)]
            rows = np.concatenate(sel)
            weight = np.concatenate([com_cost, -frame_cost.ravel()[rows[_COM_ROWS:]]])
            self._rows[hands] = rows, weight[:, None].copy(), -weight, w_act[: len(rows)], e_act[: len(rows)]
        self._active = (_PELVIS, _TORSO, _LEFT_SOLE, _RIGHT_SOLE)  # frames with a task this tick (in _FRAMES)
        self._active_sets = {  # (left hand task, right hand task) -> the frames with a task
            (left, right): (*self._active, *(k for k, used in ((_LEFT_HAND, left), (_RIGHT_HAND, right)) if used))
            for left in (False, True)
            for right in (False, True)
        }
        self._hess, self._grad = np.zeros((nv, nv)), np.zeros(nv)
        self._hess_diag = np.lib.stride_tricks.as_strided(self._hess, (nv,), ((nv + 1) * self._hess.itemsize,))
        # The joints after the free root (hinges and slides): qpos[7:], dofs 6: (views, fixed for the data's life).
        self._posture_w2 = w2 = float(np.atleast_1d(w.posture)[0]) ** 2
        self._q_stand_joints = self.q_stand[7:].copy()
        self._qpos_joints, self._grad_joints, self._posture_step = self._qpos[7:], self._grad[6:], np.zeros(nv - 6)
        self._diag_add = np.full(nv, self.weights.damping)  # damping on every dof, posture cost^2 on the joints
        self._diag_add[6:] += w2
        self.timing = IKTiming()
        self.last_dq = np.zeros(m.nv)

    # State ----------------------------------------------------------------------------------
    def reset(self, qpos: npt.ArrayLike | None = None) -> None:
        """Set the IK configuration (MuJoCo qpos layout); default: the stand keyframe."""
        self.configuration.update(np.array(self.q_stand if qpos is None else qpos, dtype=float))
        self._bounds_active = False

    @property
    def qpos(self) -> np.ndarray:
        """Current IK configuration (nq,) (MuJoCo layout)."""
        return self.configuration.q

    def joint_targets(self) -> np.ndarray:
        """Joint position targets (nu,) [rad] in actuator order."""
        return self._qpos.take(self.model.actuator_qpos_adr)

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
    def _tasks(self, targets: IKTargets) -> None:
        """Write the targets into the target buffers (shared by mink's tasks and the direct path)."""
        if getattr(targets.com, "shape", None) != (3,):
            self.com_task.set_target(np.asarray(targets.com, dtype=float))  # mink's shape error
        self.com_task.target_com[:] = targets.com
        quat, pos = self._target_quat, self._target_pos
        # the quaternions rewritten only when a yaw changed (mostly constant), compared bit for bit (-0.0 != 0.0)
        yaws = _pack_yaws(targets.torso_yaw, targets.left_sole.yaw, targets.right_sole.yaw)
        if yaws != self._target_yaws:
            self._target_yaws = yaws
            _set_yaw(quat[_PELVIS], targets.torso_yaw)  # pelvis and torso: their positions are unused
            _set_yaw(quat[_TORSO], targets.torso_yaw)
            _set_yaw(quat[_LEFT_SOLE], targets.left_sole.yaw)
            _set_yaw(quat[_RIGHT_SOLE], targets.right_sole.yaw)
        pos[_LEFT_SOLE][:] = targets.left_sole.position
        if _lie is None:  # the numpy kernels read rotation matrices
            rot = self._frame_errors.target_rot
            _set_yaw_matrix(rot[_PELVIS], targets.torso_yaw)
            _set_yaw_matrix(rot[_TORSO], targets.torso_yaw)
            _set_yaw_matrix(rot[_LEFT_SOLE], targets.left_sole.yaw)
            _set_yaw_matrix(rot[_RIGHT_SOLE], targets.right_sole.yaw)
        pos[_RIGHT_SOLE][:] = targets.right_sole.position
        left, right = targets.left_hand, targets.right_hand  # identity orientations (zero cost)
        if left is not None:
            pos[_LEFT_HAND][:] = left
        if right is not None:
            pos[_RIGHT_HAND][:] = right
        self._active = self._active_sets[left is not None, right is not None]

    def _mink_tasks(self) -> list[mink.Task]:
        """mink's tasks of this tick (after :meth:`_tasks`), in the order of the direct path's rows."""
        f = self._frame_tasks
        hands = (f[k] for k in self._active[4:])
        return [self.com_task, f[_LEFT_SOLE], f[_RIGHT_SOLE], f[_PELVIS], f[_TORSO], self.posture_task, *hands]

    # One tick -----------------------------------------------------------------------------
    def _objective(self) -> tuple[np.ndarray, np.ndarray]:
        """QP objective (H, c) of this tick's tasks from MuJoCo's Jacobians (preallocated buffers).

        The same objective as :func:`mink.build_ik` with these tasks: per frame the body
        twist error e = log(T_bt) and Jacobian -jlog(T_tb) [R^T 0; 0 R^T] J (J MuJoCo's
        world-aligned Jacobian at the frame, R its rotation), cost-weighted rows
        cost (J dq + e); the CoM rows cost (J_com dq + c - c*); the posture task
        (identity Jacobian on the joints) and the damping on the diagonal. Kinematics are
        those of the last :meth:`reset` or :meth:`step` (``mink.Configuration.update``).
        The row order is mink's: the same (H, c) as the mink-built objective this replaces, to
        rounding, but for the held dofs: their Jacobian columns and their c are zero (H diagonal
        there), which gives the solution of mink's DofFreezingTask constraint.

        Returns:
            H (nv, nv) and c (nv,), views of buffers overwritten at the next call.
        """
        m, d = self.model.mj_model, self._data
        err, jlog, args, lie = self._err, self._jlog, self._frame_args, _lie
        if lie is not None:  # mink's C kernels, as mink.FrameTask: error log(T_bt), jlog(T_tb), T_tb = T_0t^-1 T_0b
            for k in self._active:
                jac_fn, fid, jp, jr, xmat, xpos, target = args[k]
                jac_fn(m, d, jp, jr, fid)
                frame = lie.xmat_xpos_to_wxyz_xyz(xmat, xpos)
                err[k] = lie.se3_rminus(target, frame)
                jlog[k] = lie.se3_jlog(lie.se3_inverse_multiply(target, frame))
        else:  # the same from FrameErrors, all frames at once
            for k in self._active:
                jac_fn, fid, jp, jr = args[k][:4]
                jac_fn(m, d, jp, jr, fid)
            frames = self._frame_errors
            frames.pos[0] = self._root_xpos
            self._site_xpos.take(self._site_ids, 0, frames.pos[1:], "clip")
            np.copyto(frames.target_pos, self._target_xyz)
        self._rot9[0] = self._root_xmat  # (FrameErrors.rot)
        self._site_xmat.take(self._site_ids, 0, self._rot9[1:], "clip")
        if lie is None:
            frames.update()
            np.copyto(err, frames.log)
            jlog = frames.jlog
        # Body-frame Jacobians [R^T 0; 0 R^T] J, then jlog times them: mink's operations, in mink's row order; for
        # the frames up to the last active one (_FRAMES order: the hands last), each frame's product on its own.
        f = self._active[-1] + 1
        np.matmul(self._rot_t[:f], self._jac_split[:f], self._jac_body[:f])
        np.matmul(jlog[:f], self._jac_body6[:f], self._w_frames[:f])
        mujoco.mj_jacSubtreeCom(m, d, self._w_com, 1)
        np.subtract(self.com_task.target_com, self._subtree_com, self._e_com)
        rows, weight, weight_negated, w_act, e_act = self._rows[self._active[4:]]
        # The weighted rows of this tick's tasks: gathered, then one product each (a row-selection matrix of one
        # weight a row gave the same numbers through a matrix product).
        self._w.take(rows, 0, w_act, "clip")
        w_act *= weight
        w_act[:, self._held] = 0.0  # no task moves the held dofs
        self._e.take(rows, None, e_act, "clip")
        e_act *= weight_negated  # negated weights: the gradient comes out with its sign
        hess, grad = self._hess, self._grad
        np.matmul(w_act.T, w_act, hess)
        np.matmul(e_act, w_act, grad)  # -(weighted errors) W
        self._hess_diag += self._diag_add  # damping, and the posture's cost^2 on the joints
        # Posture: cost^2 ||dq_j + (q_j - q*_j)||^2 on the joint dofs.
        posture = np.subtract(self._qpos_joints, self._q_stand_joints, out=self._posture_step)
        posture *= self._posture_w2
        self._grad_joints += posture
        if len(self._held):  # held dofs decoupled: diagonal rows and columns, zero gradient -> dq = 0 there
            grad[self._held] = 0.0
        return hess, grad

    def step(self, targets: IKTargets, dt: float) -> np.ndarray:
        """One IK tick: solve for a displacement, integrate it, return the joint targets.

        Args:
            targets: What to track.
            dt: Control period [s] (> 0; scales the velocity limits).

        Returns:
            Joint position targets (nu,) [rad] in actuator order: a new array, the caller's to modify.

        Raises:
            WholeBodyError: If dt <= 0 or the QP has no solution.
        """
        if not dt > 0.0:
            raise WholeBodyError(f"dt must be > 0 [s], got {dt}")
        t0 = time.perf_counter()
        self._tasks(targets)
        cfg = self.configuration
        if self.solver == "daqp":
            hess, grad = self._objective()
            lo, hi = self._lower, self._upper
            # g (limit - q) for both limits in one buffer (lo_j, hi_j: its rows)
            lim = np.subtract(self._lim_range, self._qpos[self._lim_qadr], out=self._lim_step)
            lim *= self._limit_gain
            lo_j, hi_j = self._lim_step_lo, self._lim_step_hi
            if self.velocity_limit is not None:
                step = self.velocity_limit * dt
                np.maximum(lo_j, -step, out=lo_j)
                np.minimum(hi_j, step, out=hi_j)
            # Inside the limits by construction; clip for robustness against drift.
            if self._lim_views is not None:  # the limited dofs contiguous: straight into the bounds
                np.minimum(lo_j, 0.0, out=self._lim_views[0])
                np.maximum(hi_j, 0.0, out=self._lim_views[1])
            else:
                lo[self._lim_dadr] = np.minimum(lo_j, 0.0)
                hi[self._lim_dadr] = np.maximum(hi_j, 0.0)
            t1 = time.perf_counter()
            # While no bound is active, the unconstrained minimiser (a Cholesky solve) is the answer; daqp
            # otherwise, and at the next tick again, as long as its answer has active bounds (they tend to stay).
            dq = None
            if not self._bounds_active:
                _, dq, info = _posv(hess, grad, lower=False, overwrite_a=False, overwrite_b=False)
                np.negative(dq, dq)
                if info != 0 or _least(dq - lo) < 0.0 or _least(hi - dq) < 0.0:
                    dq = None
            if dq is None:
                dq, _, exitflag, details = daqp.solve(hess, grad, self._empty_a, hi, lo)
                if exitflag < 1:
                    raise WholeBodyError(f"IK QP failed (daqp exit flag {exitflag})")
                self._bounds_active = bool(np.any(details["lam"]))
        else:
            t1 = time.perf_counter()
            try:
                v = mink.solve_ik(
                    cfg,
                    self._mink_tasks(),
                    dt,
                    self.solver.split(":", 1)[1],
                    damping=self.weights.damping,
                    limits=self.limits,
                    constraints=self._constraints,
                )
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
        return IKTargets(
            com=self.com(), left_sole=out[0], right_sole=out[1], torso_yaw=math.atan2(r_root[1, 0], r_root[0, 0])
        )
