"""Estimation: ZMP from sole wrenches, wrench transport, and (with the model) wrist sensing."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from wholebody.errors import WholeBodyError
from wholebody.estimation import (
    transport_wrench,
    zmp_from_foot_wrenches,
)

SCENE = Path(__file__).resolve().parents[1] / "models" / "hrp4like" / "scene.xml"
needs_model = pytest.mark.skipif(not SCENE.is_file(), reason="models/hrp4like/scene.xml not there yet")


def point_wrench(force, point, free_torque_z=0.0):
    """Wrench of a force applied at a ground point, about the world origin."""
    f = np.asarray(force, float)
    return f, np.cross(point, f) + np.array([0.0, 0.0, free_torque_z])


def test_zmp_of_two_synthetic_sole_wrenches_equals_analytic_cop():
    rng = np.random.default_rng(0)
    for _ in range(20):
        pl = np.array([*rng.uniform(-0.2, 0.2, 2), 0.0])
        pr = np.array([*rng.uniform(-0.2, 0.2, 2), 0.0])
        fl = np.array([*rng.uniform(-30, 30, 2), rng.uniform(50, 300)])
        fr = np.array([*rng.uniform(-30, 30, 2), rng.uniform(50, 300)])
        wl = point_wrench(fl, pl, rng.uniform(-3, 3))
        wr = point_wrench(fr, pr, rng.uniform(-3, 3))
        est = zmp_from_foot_wrenches(*wl, *wr)
        expected = (fl[2] * pl[:2] + fr[2] * pr[:2]) / (fl[2] + fr[2])
        assert est.valid and est.left_contact and est.right_contact
        np.testing.assert_allclose(est.zmp, expected, atol=1e-12)
        np.testing.assert_allclose(est.left_cop, pl[:2], atol=1e-12)
        np.testing.assert_allclose(est.right_cop, pr[:2], atol=1e-12)
        assert est.normal_force == pytest.approx(fl[2] + fr[2])


def test_zmp_single_support_and_no_contact_flags():
    wl = point_wrench([0, 0, 380.0], np.array([0.05, 0.1, 0.0]))
    wr = (np.array([0.0, 0.0, 0.5]), np.zeros(3))
    est = zmp_from_foot_wrenches(*wl, *wr)
    assert est.valid and est.left_contact and not est.right_contact
    assert np.all(np.isnan(est.right_cop))
    np.testing.assert_allclose(est.zmp[0], (380 * 0.05) / 380.5, atol=1e-12)
    none = zmp_from_foot_wrenches(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
    assert not none.valid and np.all(np.isnan(none.zmp))


def test_cop_formula_signs():
    # A force at (0.1, -0.2, 0) about the origin: n^y = -p^x f^z, n^x = p^y f^z.
    f, n = point_wrench([0.0, 0.0, 100.0], np.array([0.1, -0.2, 0.0]))
    est = zmp_from_foot_wrenches(f, n, np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(est.left_cop, [0.1, -0.2], atol=1e-14)
    np.testing.assert_allclose(est.zmp, [0.1, -0.2], atol=1e-14)


def test_transport_equals_f_and_n_plus_r_cross_f():
    rng = np.random.default_rng(1)
    for _ in range(50):
        f, n, p, c = rng.normal(size=(4, 3))
        f2, n2 = transport_wrench(f, n, p, c)
        np.testing.assert_array_equal(f2, f)
        np.testing.assert_allclose(n2, n + np.cross(p - c, f), atol=1e-14)
        # Round trip is the identity.
        f3, n3 = transport_wrench(f2, n2, c, p)
        np.testing.assert_allclose(n3, n, atol=1e-13)


@pytest.fixture(scope="module")
def robot():
    from wholebody.model import RobotModel

    return RobotModel(SCENE)


@needs_model
def test_unknown_names_list_the_valid_ones(robot):
    with pytest.raises(WholeBodyError, match="valid: .*left_sole"):
        robot.site_id("left_foot_typo")
    with pytest.raises(WholeBodyError, match="valid: .*ground_truth.*kinematic|valid: .*kinematic"):
        from wholebody.estimation import make_base_estimator

        make_base_estimator("imu_only")


def _static_sensor_data(m, d, q, wrenches):
    """Sensors of a static pose (qacc = 0) with body wrenches in xfrc_applied.

    Contacts are off: the ground reactions are the given wrenches, not the floor's.
    """
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    d.qpos[:] = q
    d.qvel[:] = 0
    d.xfrc_applied[:] = 0
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    for body, point, f, n in wrenches:
        d.xfrc_applied[body, :3] += f
        d.xfrc_applied[body, 3:] += n + np.cross(point - d.xipos[body], f)
    d.qacc[:] = 0
    mujoco.mj_inverse(m, d)
    return d.sensordata.copy()


@needs_model
def test_wrist_sensor_and_quasi_static_transform_recover_applied_wrench_at_com(robot):
    """Wrenches at both hand sites, read back through the wrist sensors, equal the applied ones
    expressed at the CoM (static pose, gravity on: the hands' weights are compensated)."""
    from wholebody.estimation import HandWrenchEstimator

    m = mujoco.MjModel.from_xml_path(str(SCENE))  # the "simulator" side
    d = mujoco.MjData(m)
    q = robot.keyframe_qpos("stand")
    rng = np.random.default_rng(3)
    est = HandWrenchEstimator(robot)
    for _ in range(5):
        qr = q.copy()
        qr[7:] += rng.uniform(-0.2, 0.2, m.nq - 7)
        lo, hi = m.jnt_range[1:, 0], m.jnt_range[1:, 1]
        qr[7:] = np.clip(qr[7:], lo, hi)
        mujoco.mj_kinematics(m, d)
        applied = []
        for side in ("left", "right"):
            site = m.site(f"{side}_hand").id
            body = int(m.site_bodyid[site])
            d.qpos[:] = qr
            mujoco.mj_kinematics(m, d)
            applied.append((body, d.site_xpos[site].copy(), rng.normal(0, 30, 3), rng.normal(0, 5, 3)))
        sensordata = _static_sensor_data(m, d, qr, applied)
        robot.update(qr)  # controller side: encoders + (here exact) base pose
        c = robot.mj_data.subtree_com[1].copy()
        w = est.estimate(sensordata)
        f_ref = sum(a[2] for a in applied)
        n_ref = sum(a[3] + np.cross(a[1] - c, a[2]) for a in applied)
        scale = np.linalg.norm(np.concatenate([f_ref, n_ref]))
        np.testing.assert_allclose(w.force, f_ref, atol=1e-6 * scale)
        np.testing.assert_allclose(w.torque, n_ref, atol=1e-6 * scale)


@needs_model
def test_measured_zmp_of_a_static_pushed_pose_equals_analytic_cop(robot):
    """Static stand with a horizontal push at the CoM: the sole sensors give the ZMP
    c + c^z f / (m g) (gravity and push balanced by the ground, qacc = 0)."""
    from wholebody.estimation import ZmpEstimator

    m = mujoco.MjModel.from_xml_path(str(SCENE))
    d = mujoco.MjData(m)
    q = robot.keyframe_qpos("stand")
    robot.update(q)
    c = robot.mj_data.subtree_com[1].copy()
    mass = robot.mass
    g = -m.opt.gravity[2]
    push = np.array([20.0, -10.0, 0.0])
    # Ground reaction split over the two soles so that the whole robot is in equilibrium.
    soles = [m.site(f"{s}_sole").id for s in ("left", "right")]
    mujoco.mj_kinematics(m, d)
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    ps = [d.site_xpos[s].copy() for s in soles]
    zmp_ref = c[:2] + c[2] * push[:2] / (mass * g)
    # Total ground wrench about the origin: f = -(push + m g_vec), n = -(c x (push + m g_vec)).
    f_tot = -(push + mass * m.opt.gravity)
    n_tot = -np.cross(c, push + mass * m.opt.gravity)
    # Distribute: each sole gets half the force; free torques make the total match.
    wrenches = []
    for p in ps:
        f = 0.5 * f_tot
        wrenches.append([p, f, np.zeros(3)])
    n_rest = n_tot - sum(np.cross(p, f) for p, f, _ in wrenches)
    wrenches[0][2] = n_rest  # a pure couple at the left sole closes the balance
    bodies = [int(m.site_bodyid[s]) for s in soles]
    applied = [(b, p, f, n) for b, (p, f, n) in zip(bodies, wrenches, strict=True)]
    applied.append((1, c, push, np.zeros(3)))  # the push, at the CoM (root body carries it)
    sensordata = _static_sensor_data(m, d, q, applied)
    est = ZmpEstimator(robot).estimate(sensordata)
    assert est.valid and est.left_contact and est.right_contact
    np.testing.assert_allclose(est.zmp, zmp_ref, atol=1e-9)


@needs_model
def test_com_estimator_matches_mujoco_position_and_velocity(robot):
    """Pinocchio's c and J_c v (after the wxyz/xyzw and free-flyer velocity conversions)
    equal MuJoCo's subtree CoM and CoM-Jacobian velocity at random states (1e-9)."""
    from wholebody.estimation import ComEstimator

    m = mujoco.MjModel.from_xml_path(str(SCENE))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(4)
    est = ComEstimator(robot)
    jac = np.empty((3, m.nv))
    for _ in range(10):
        q = robot.keyframe_qpos("stand")
        q[:3] += rng.normal(0, 0.1, 3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] += rng.uniform(-0.3, 0.3, m.nq - 7)
        v = rng.normal(0, 0.5, m.nv)
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_jacSubtreeCom(m, d, jac, 1)
        state = est.estimate(q, v)
        np.testing.assert_allclose(state.position, d.subtree_com[1], atol=1e-9)
        np.testing.assert_allclose(state.velocity, jac @ v, atol=1e-9)


@needs_model
def test_kinematic_base_estimator_recovers_the_root_pose(robot):
    """Stance sole at its true pose + true IMU orientation -> the true root pose (1e-9)."""
    from wholebody.estimation import KinematicBase, make_base_estimator

    m = mujoco.MjModel.from_xml_path(str(SCENE))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(5)
    est = make_base_estimator("kinematic", model=robot)
    assert isinstance(est, KinematicBase)
    imu_quat = robot.sensor_slice("imu_quat", 4)
    for k in range(5):
        q = robot.keyframe_qpos("stand")
        q[:3] += rng.normal(0, 0.05, 3)
        quat = np.array([1.0, *rng.normal(0, 0.05, 3)])
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] += rng.uniform(-0.1, 0.1, m.nq - 7)
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        sole = m.site("left_sole").id
        root, _ = est.estimate(
            q[7:],
            imu_quat=d.sensordata[imu_quat],
            stance="left",
            stance_position=d.site_xpos[sole].copy(),
            stance_yaw=0.0,
            t=0.01 * k,
        )
        np.testing.assert_allclose(root[:3], q[:3], atol=1e-9)
        assert abs(abs(root[3:7] @ q[3:7]) - 1.0) < 1e-9


@needs_model
def test_zmp_estimator_per_foot_cops_equal_the_wrench_sensor_path(robot):
    """The ZMP estimator's float arithmetic (both feet at once) against the general path: each sole's
    environment wrench (WrenchSensor: sensor reading, rotation, foot weight), moved to the world origin, then
    the CoP p = (-n^y, n^x) / f^z; on states of a robot shaken by noisy joint targets (soles loaded, unloaded)."""
    from sim.world import World
    from wholebody.estimation import WrenchSensor, ZmpEstimator

    world = World()
    world.reset("stand")
    estimator = ZmpEstimator(robot)
    sensors = [WrenchSensor(robot, f"{s}_sole_force", f"{s}_sole_torque") for s in ("left", "right")]
    rng = np.random.default_rng(3)
    d = world.data
    seen = set()
    for _ in range(30):
        d.ctrl[:] = world.keyframe_ctrl() + rng.normal(0.0, 0.03, world.model.nu)
        world.step(10)
        robot.update(d.qpos)  # the controller's kinematics at the simulator's configuration
        est = estimator.estimate(d.sensordata)
        cops = []
        for sensor in sensors:
            f, n, p = sensor.environment_wrench(d.sensordata)
            f0, n0 = transport_wrench(f, n, p, np.zeros(3))
            cops.append((np.array([-n0[1], n0[0]]) / f0[2], f0, n0))
        for cop, contact, (expected, f0, _) in zip(
            (est.left_cop, est.right_cop), (est.left_contact, est.right_contact), cops, strict=True
        ):
            assert contact == (f0[2] > estimator.min_normal_force)
            np.testing.assert_allclose(cop, expected if contact else [np.nan, np.nan], atol=1e-12)
            seen.add(contact)
        f_tot, n_tot = cops[0][1] + cops[1][1], cops[0][2] + cops[1][2]
        assert est.valid == (f_tot[2] > estimator.min_normal_force)
        expected = [-n_tot[1] / f_tot[2], n_tot[0] / f_tot[2]] if est.valid else [np.nan, np.nan]
        np.testing.assert_allclose(est.zmp, expected, atol=1e-12)
        assert est.normal_force == pytest.approx(f_tot[2], abs=1e-9)
    assert seen == {True, False}  # loaded and unloaded soles both met


@needs_model
def test_zmp_estimator_many_instants_equal_one_at_a_time_bit_for_bit(robot):
    """estimate_many (the plant's true-ZMP rows, once a period) against estimate at each instant: the same ZMP bits
    and contact flags, on states of a robot shaken by noisy joint targets (single, double and no support met)."""
    from sim.world import World
    from wholebody.estimation import ZmpEstimator

    world = World()
    world.reset("stand")
    estimator = ZmpEstimator(robot)
    rng = np.random.default_rng(5)
    d = world.data
    n = 40
    rot, pos, below, readings = np.zeros((n, 2, 9)), np.zeros((n, 2, 3)), np.zeros((n, 2, 3)), np.zeros((n, 2, 6))
    expected = []
    for i in range(n):
        d.ctrl[:] = world.keyframe_ctrl() + rng.normal(0.0, 0.04, world.model.nu)
        world.step(10)
        data = d.sensordata.copy()
        if i % 7 == 3:  # a sole lifted off (its sensor unloaded), or both
            data[robot.sensor_slice("left_sole_force", 3)] = 0.0
            if i % 2:
                data[robot.sensor_slice("right_sole_force", 3)] = 0.0
        robot.update(d.qpos)
        expected.append(estimator.estimate(data))
        estimator.poses(robot.mj_data, rot[i], pos[i], below[i])
        estimator.readings(data, readings[i])
    zmp, contact = estimator.estimate_many(rot, pos, below, readings)
    assert zmp.tobytes() == np.array([e.zmp for e in expected]).tobytes()
    assert contact.tolist() == [[e.left_contact, e.right_contact] for e in expected]
    assert {tuple(c) for c in contact.tolist()} >= {(True, True), (False, True), (False, False)}


@needs_model
@pytest.mark.parametrize("scenario", ["walk_forward", "fig3_leader_hands", "carry_follow"])
def test_the_estimators_rows_are_the_simulators_in_every_scene(scenario):
    """The plant reads the simulator's sole poses and sensor vector with the controller model's site, body and
    sensor indices (``take`` in mode "clip", which does not fail on an index out of range): the scenes the simulator
    extends (a partner, a table) keep the robot's rows, under the same names, at the same places."""
    from sim.config import compose_run
    from sim.plant import make_plant

    plant = make_plant(compose_run(["viz=none", "plant=mujoco", f"scenario={scenario}"]))
    try:
        ours, theirs = plant.controller.robot.mj_model, plant.world.model
        c = plant.controller
        for sensor in (c.zmp_estimator.left, c.zmp_estimator.right, *c.hand_estimator.sensors):
            assert theirs.site(sensor.site).name == ours.site(sensor.site).name
            assert theirs.body(sensor.body).name == ours.body(sensor.body).name
            for rows in (sensor._f, sensor._n):
                (sid,) = [i for i in range(ours.nsensor) if ours.sensor_adr[i] == rows.start]
                name = ours.sensor(sid).name
                assert theirs.sensor_adr[theirs.sensor(name).id] == rows.start, name
    finally:
        plant.close()
