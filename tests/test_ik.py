"""Whole-body IK: convergence of CoM, sole and hand targets, lean envelope points."""

from pathlib import Path

import numpy as np
import pytest

from wholebody.errors import WholeBodyError
from wholebody.ik import IKWeights, WholeBodyIK

SCENE = Path(__file__).resolve().parents[1] / "models" / "hrp4like" / "scene.xml"
pytestmark = pytest.mark.skipif(not SCENE.is_file(), reason="models/hrp4like/scene.xml not there yet")

LEAN = IKWeights(pelvis_orientation=(0.0, 0.0, 5.0), torso_orientation=(0.0, 0.0, 5.0), posture=0.02, hand_position=3.0)


@pytest.fixture(scope="module")
def robot():
    from wholebody.model import RobotModel

    return RobotModel(SCENE)


def ramp_com(ik, targets, goal, ramp=150, hold=400):
    c0 = targets.com.copy()
    for k in range(ramp):
        targets.com = c0 + (goal - c0) * (k + 1) / ramp
        ik.step(targets, 0.005)
    ik.solve(targets, iterations=hold)


def test_com_shift_5cm_sideways_3cm_forward(robot):
    ik = WholeBodyIK(robot)
    t = ik.current_targets()
    t.com = t.com + np.array([0.03, 0.05, 0.0])
    q_out = ik.solve(t, iterations=100)
    assert q_out <= 100
    assert np.linalg.norm(ik.com() - t.com) < 1e-3
    for side, target in (("left_sole", t.left_sole), ("right_sole", t.right_sole)):
        assert np.linalg.norm(ik.site_position(side) - target.position) < 1e-3
        np.testing.assert_allclose(ik.site_rotation(side), np.eye(3), atol=1e-3)
    assert ik.joint_targets().shape == (robot.mj_model.nu,)


def test_sole_lifted_5cm_with_com_over_the_other_foot(robot):
    ik = WholeBodyIK(robot)
    t = ik.current_targets()
    goal = np.array([*t.right_sole.position[:2], t.com[2]])
    ramp_com(ik, t, goal, ramp=100, hold=100)
    t.left_sole.position = t.left_sole.position + np.array([0.0, 0.0, 0.05])
    ik.solve(t, iterations=200)
    assert np.linalg.norm(ik.com() - goal) < 1e-3
    assert np.linalg.norm(ik.site_position("left_sole") - t.left_sole.position) < 1e-3
    assert np.linalg.norm(ik.site_position("right_sole") - t.right_sole.position) < 1e-3
    np.testing.assert_allclose(ik.site_rotation("left_sole"), np.eye(3), atol=1e-3)


def test_hand_sent_to_a_reachable_point(robot):
    ik = WholeBodyIK(robot)
    t = ik.current_targets()
    t.right_hand = ik.site_position("right_hand") + np.array([0.15, -0.05, 0.2])
    ik.solve(t, iterations=300)
    assert np.linalg.norm(ik.site_position("right_hand") - t.right_hand) < 1e-3
    assert np.linalg.norm(ik.com() - t.com) < 1e-3


@pytest.mark.parametrize("offset, hand_x", [(-0.28, -0.7), (0.24, 0.7)])
def test_lean_at_walking_height(robot, offset, hand_x):
    """Both soles flat and fixed, CoM at 0.72 m, CoM offset from the soles' centre
    (Fig. 1: c^z f/(m g) for 150 N is 0.28 m behind, for 90 N m 0.24 m ahead); the arms
    reach in the direction of the lean."""
    ik = WholeBodyIK(robot, weights=LEAN)
    t = ik.current_targets()
    centre = 0.5 * (t.left_sole.position + t.right_sole.position)
    t.left_hand = np.array([hand_x, 0.3, 0.9])
    t.right_hand = np.array([hand_x, -0.3, 0.9])
    goal = np.array([centre[0] + offset, centre[1], 0.72])
    ramp_com(ik, t, goal, ramp=200, hold=500)
    assert np.linalg.norm(ik.com() - goal) < 1e-3
    for side, target in (("left_sole", t.left_sole), ("right_sole", t.right_sole)):
        assert np.linalg.norm(ik.site_position(side) - target.position) < 1e-3
        np.testing.assert_allclose(ik.site_rotation(side), np.eye(3), atol=1e-3)
    q = ik.qpos
    m = robot.mj_model
    lo, hi = m.jnt_range[1:, 0], m.jnt_range[1:, 1]
    assert np.all(q[7:] >= lo - 1e-6) and np.all(q[7:] <= hi + 1e-6)


def test_solvers_agree_on_one_tick(robot):
    out = {}
    for solver in ("daqp", "mink:daqp", "mink:proxqp"):
        ik = WholeBodyIK(robot, solver=solver)
        t = ik.current_targets()
        t.com = t.com + np.array([0.01, 0.02, -0.01])
        ik.step(t, 0.005)
        out[solver] = ik.last_dq
    np.testing.assert_allclose(out["daqp"], out["mink:daqp"], atol=1e-8)
    np.testing.assert_allclose(out["daqp"], out["mink:proxqp"], atol=5e-4)  # proxqp default tolerance


def test_bad_input(robot):
    with pytest.raises(WholeBodyError, match="valid: daqp, mink:daqp, mink:proxqp"):
        WholeBodyIK(robot, solver="osqp")
    ik = WholeBodyIK(robot)
    with pytest.raises(WholeBodyError, match="dt must be > 0"):
        ik.step(ik.current_targets(), 0.0)


@pytest.mark.parametrize(
    "seed, hands, velocity_limit",
    [(0, (), None), (1, ("left",), None), (2, ("right",), 2.0), (3, ("left", "right"), None)],
)
def test_direct_objective_matches_mink_from_perturbed_configurations(robot, seed, hands, velocity_limit):
    """One tick of the direct daqp path equals mink's (mink:daqp) away from the targets: every
    task error nonzero (root, joints, soles, yaws, hands), joints inside their limits."""
    rng = np.random.default_rng(seed)
    m = robot.mj_model
    q = robot.keyframe_qpos("stand").copy()
    q[:3] += rng.normal(0.0, 0.02, 3)
    q[3:7] += rng.normal(0.0, 0.05, 4)
    q[3:7] /= np.linalg.norm(q[3:7])
    lo, hi = m.jnt_range[1:, 0], m.jnt_range[1:, 1]
    q[7:] = np.clip(q[7:] + rng.normal(0.0, 0.2, m.nq - 7), lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo))
    out = {}
    for solver in ("daqp", "mink:daqp"):
        ik = WholeBodyIK(robot, solver=solver, velocity_limit=velocity_limit)
        ik.reset(q)
        t = ik.current_targets()
        t.com = t.com + np.array([0.02, -0.01, 0.01])
        t.left_sole.position = t.left_sole.position + np.array([0.01, 0.0, 0.02])
        t.left_sole.yaw, t.right_sole.yaw, t.torso_yaw = 0.1, -0.05, 0.2
        for side in hands:
            setattr(t, f"{side}_hand", ik.site_position(f"{side}_hand") + np.array([0.05, 0.0, 0.1]))
        ik.step(t, 0.005)
        out[solver] = ik.last_dq
    assert np.max(np.abs(out["daqp"])) > 1e-3
    np.testing.assert_allclose(out["daqp"], out["mink:daqp"], atol=1e-8)


def test_velocity_limit_bounds_the_joint_step(robot):
    out = {}
    for solver in ("daqp", "mink:daqp"):
        ik = WholeBodyIK(robot, solver=solver, velocity_limit=1.0)
        t = ik.current_targets()
        t.com = t.com + np.array([0.03, 0.05, 0.0])
        ik.step(t, 0.005)
        out[solver] = ik.last_dq
    assert np.max(np.abs(out["daqp"][6:])) <= 1.0 * 0.005 + 1e-12
    np.testing.assert_allclose(out["daqp"], out["mink:daqp"], atol=1e-8)


@pytest.mark.parametrize("seed", [0, 3])
def test_numpy_kernels_match_mink(robot, monkeypatch, seed):
    """Without mink's C Lie kernels the direct path computes its errors and Jacobians with FrameErrors (numpy): the
    same tick as mink's solve_ik, from perturbed configurations (every frame off its target) and from the stand."""
    from wholebody import ik as ik_module

    rng = np.random.default_rng(seed)
    m = robot.mj_model
    q = robot.keyframe_qpos("stand").copy()
    if seed:
        q[:3] += rng.normal(0.0, 0.02, 3)
        q[3:7] += rng.normal(0.0, 0.05, 4)
        q[3:7] /= np.linalg.norm(q[3:7])
        lo, hi = m.jnt_range[1:, 0], m.jnt_range[1:, 1]
        q[7:] = np.clip(q[7:] + rng.normal(0.0, 0.2, m.nq - 7), lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo))
    out = {}
    for solver, lie in (("daqp", None), ("mink:daqp", ik_module._lie)):
        monkeypatch.setattr(ik_module, "_lie", lie)
        ik = WholeBodyIK(robot, solver=solver)
        ik.reset(q)
        t = ik.current_targets()
        t.com = t.com + np.array([0.01, 0.02, -0.01])
        t.left_sole.yaw, t.torso_yaw = 0.1, -0.1
        t.right_hand = ik.site_position("right_hand") + np.array([0.05, 0.0, 0.1])
        for _ in range(3):
            ik.step(t, 0.005)
        out[solver] = ik.last_dq
    np.testing.assert_allclose(out["daqp"], out["mink:daqp"], atol=1e-8)


def _bernoulli(count):
    """B_0 .. B_count (B_1 = -1/2), exact."""
    from fractions import Fraction
    from math import comb

    b = [Fraction(1)]
    for m in range(1, count + 1):
        b.append(-sum(comb(m + 1, k) * b[k] for k in range(m)) / (m + 1))
    return b


def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _ljacinv_series(xi, terms=14):
    """SE(3)'s left Jacobian inverse sum_n B_n / n! ad^n by matrix powers (Barfoot eq. (7.90)): a reference
    independent of FrameErrors' closed form, exact to rounding for small angles."""
    from math import factorial

    ad = np.zeros((6, 6))
    ad[:3, :3] = ad[3:, 3:] = _skew(xi[3:])
    ad[:3, 3:] = _skew(xi[:3])
    out, power = np.eye(6), np.eye(6)
    for n, b in enumerate(_bernoulli(terms)[1:], start=1):
        power = power @ ad
        out += float(b) / factorial(n) * power
    return out


def test_frame_errors_match_mink_se3():
    """FrameErrors' log, minus and jlog equal mink's public SE3 (log, minus, jlog) on random poses, relative angles
    0, tiny, moderate and near pi, to 1e-12. Between theta^2 = eps and theta ~ 0.1 rad mink's Python jlog loses
    digits to cancellation (about 1e-1 at 1e-6 rad, 1e-8 at 1e-4 rad, 1e-12 at 1e-2 rad); there the reference is the
    Bernoulli series of the Jacobian, and FrameErrors is within 1e-13 of it."""
    import mink

    from wholebody.ik import FrameErrors

    rng = np.random.default_rng(7)
    angles = [None] * 8 + [0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-2, 0.3, 1.5, 3.0, np.pi - 1e-4, np.pi - 1e-7, np.pi - 1e-10]
    n = len(angles)
    frames, targets, rel = [], [], []
    for angle in angles:
        frame = mink.SE3.sample_uniform() @ mink.SE3.from_translation(rng.normal(0.0, 0.5, 3))
        if angle is None:
            t_bt = mink.SE3.sample_uniform() @ mink.SE3.from_translation(rng.normal(0.0, 0.5, 3))
        else:
            axis = rng.normal(size=3)
            t_bt = mink.SE3.from_rotation_and_translation(
                mink.SO3.exp(angle * axis / np.linalg.norm(axis)), rng.normal(0.0, 0.5, 3)
            )
        frames.append(frame)
        targets.append(frame @ t_bt)
        rel.append(t_bt)

    def errors(bs, ts, **options):
        fe = FrameErrors(len(bs), **options)
        for k, (b, t) in enumerate(zip(bs, ts, strict=True)):
            fe.rot[k], fe.pos[k] = b.rotation().as_matrix(), b.translation()
            fe.target_rot[k], fe.target_pos[k] = t.rotation().as_matrix(), t.translation()
        fe.update()
        return fe.log.copy(), fe.jlog.copy()

    eye = [mink.SE3.identity()] * n
    log_t, _ = errors(eye, targets)  # log(T_0t): frame at the origin
    _, jlog_b = errors(frames, eye)  # jlog(T_0b): target at the origin
    minus, jlog_tb = errors(frames, targets)  # t.minus(b) = log(T_bt), jlog(T_tb)
    for k, angle in enumerate(angles):
        np.testing.assert_allclose(log_t[k], targets[k].log(), rtol=0, atol=1e-12)
        np.testing.assert_allclose(jlog_b[k], frames[k].jlog(), rtol=0, atol=1e-12)
        np.testing.assert_allclose(minus[k], targets[k].minus(frames[k]), rtol=0, atol=1e-12)
        np.testing.assert_allclose(minus[k], rel[k].log(), rtol=0, atol=1e-12)
        mink_jlog = (targets[k].inverse() @ frames[k]).jlog()
        if angle is not None and 1e-8 < angle <= 1e-2:  # mink's own rounding error above 1e-12 there
            assert np.max(np.abs(jlog_tb[k] - mink_jlog)) > 1e-13
            np.testing.assert_allclose(jlog_tb[k], _ljacinv_series(minus[k]), rtol=0, atol=1e-13)
        else:
            np.testing.assert_allclose(jlog_tb[k], mink_jlog, rtol=0, atol=1e-12)
    # mink's C kernels (the FrameTask's, when built) take jlog = I below theta^2 = 1e-10: identity_below=1e-10.
    small = [k for k, a in enumerate(angles) if a is not None and a < 1e-5]
    _, jlog_c = errors([frames[k] for k in small], [targets[k] for k in small], identity_below=1e-10)
    np.testing.assert_array_equal(jlog_c, np.broadcast_to(np.eye(6), jlog_c.shape))


def test_held_joints_keep_their_configuration(robot):
    """The fingers (held by default) do not move while the CoM moves 5 cm; a held joint must exist."""
    ik = WholeBodyIK(robot)
    m = robot.mj_model
    fingers = [m.jnt_qposadr[m.joint(n).id] for n in ("left_finger", "right_finger")]
    before = ik.qpos[fingers].copy()
    t = ik.current_targets()
    t.com = t.com + np.array([0.0, 0.05, 0.0])
    ik.solve(t, iterations=50)
    assert np.linalg.norm(ik.com() - t.com) < 1e-3
    np.testing.assert_array_equal(ik.qpos[fingers], before)
    with pytest.raises(WholeBodyError, match="unknown held joint 'thumb'"):
        WholeBodyIK(robot, held_joints=("thumb",))


def test_ticks_with_bounds_becoming_active_then_inactive_match_mink(robot, monkeypatch):
    """A CoM target 2 cm away under a 1 rad/s joint speed bound: the bounds are active for the first ticks
    (30 here), then inactive as the CoM arrives; every tick of the direct path (Cholesky, or daqp while bounds
    are active) equals mink's."""
    from wholebody import ik as ik_module

    solves = []  # Cholesky solves so far
    posv = ik_module._posv
    monkeypatch.setattr(ik_module, "_posv", lambda *a, **k: (solves.append(1), posv(*a, **k))[1])
    iks = {solver: WholeBodyIK(robot, solver=solver, velocity_limit=1.0) for solver in ("daqp", "mink:daqp")}
    targets = {solver: ik.current_targets() for solver, ik in iks.items()}
    goal = targets["daqp"].com + np.array([0.02, 0.0, -0.01])
    active, cholesky = [], []  # per tick: bounds active in the answer, a Cholesky solve tried
    for _ in range(60):
        before = len(solves)
        for solver, ik in iks.items():
            targets[solver].com = goal
            ik.step(targets[solver], 0.005)
        cholesky.append(len(solves) > before)
        np.testing.assert_allclose(iks["daqp"].last_dq, iks["mink:daqp"].last_dq, atol=1e-8)
        active.append(iks["daqp"]._bounds_active)
    first_free = active.index(False)
    assert first_free > 10 and not any(active[first_free:]), active
    assert cholesky[0] and all(cholesky[first_free + 1 :]) and not any(cholesky[1:first_free])
    assert np.linalg.norm(iks["daqp"].com() - goal) < 1e-3
