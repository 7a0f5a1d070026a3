"""Tests of sim.assets, sim.wrenches and sim.world: wrenches applied where they should be, and sensed."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from sim.assets import available_robots, configs_dir, models_dir, scenarios_dir, scene_path
from sim.errors import SimError
from sim.world import World
from sim.wrenches import POINTS, WrenchEvent, WrenchSchedule

G = 9.81


# ---- assets ----------------------------------------------------------------------------------------------
def test_assets_locate_shipped_folders():
    assert (models_dir() / "hrp4like" / "hrp4like.xml").is_file()
    assert scene_path().name == "scene.xml" and scene_path().is_file()
    assert "hrp4like" in available_robots()
    assert configs_dir().name == "configs" and scenarios_dir().name == "scenarios"


def test_unknown_robot_names_the_available_ones():
    with pytest.raises(ValueError, match=r"^unknown robot 'nao'; valid robots: hrp4like$"):
        scene_path("nao")


# ---- wrench schedule -------------------------------------------------------------------------------------
def test_envelope_linear_ramp_in_and_out():
    event = WrenchEvent("com", [10.0, 0.0, -4.0], [0.0, 2.0, 0.0], start=1.0, ramp=2.0, end=5.0)
    schedule = WrenchSchedule([event])
    expected = {0.0: 0.0, 1.0: 0.0, 1.5: 0.25, 2.0: 0.5, 3.0: 1.0, 5.0: 1.0, 6.0: 0.5, 7.0: 0.0, 9.0: 0.0}
    for t, s in expected.items():
        assert schedule.wrench_at("com", t) == pytest.approx(s * np.array([10, 0, -4, 0, 2, 0]), abs=1e-12)
        assert event.scale(t) == pytest.approx(s, abs=1e-12)
    step = WrenchSchedule([WrenchEvent("left_hand", [1, 2, 3], start=0.5)])
    assert step.wrench_at("left_hand", 0.499)[:3] == pytest.approx([0, 0, 0])
    assert step.wrench_at("left_hand", 0.5)[:3] == pytest.approx([1, 2, 3])
    assert step.wrench_at("left_hand", 1e6)[:3] == pytest.approx([1, 2, 3])
    assert step.wrench_at("com", 1.0) == pytest.approx(np.zeros(6))
    short = WrenchEvent("com", [1, 0, 0], start=0.0, ramp=2.0, end=0.5)  # falls before full value
    assert short.scale(0.5) == pytest.approx(0.25) and short.scale(1.0) == pytest.approx(0.25 * 0.75)
    assert short.scale(2.5) == pytest.approx(0.0)


def test_schedule_sums_events_and_moves_them_to_the_com():
    schedule = WrenchSchedule(
        [
            WrenchEvent("com", [10, 0, 0]),
            {"point": "com", "force": [5, 0, 0], "torque": [0, 0, 1]},
            WrenchEvent("right_hand", [0, 0, -20], [0.5, 0, 0]),
        ]
    )
    assert schedule.points == ("com", "right_hand")
    w = schedule.wrenches_at(1.0)
    assert w.shape == (len(POINTS), 6)
    assert w[0] == pytest.approx([15, 0, 0, 0, 0, 1])
    com = np.array([0.1, 0.0, 0.7])
    hand = np.array([0.4, -0.3, 0.9])
    total = schedule.total_at_com(1.0, com, {"right_hand": hand})
    expected_torque = np.array([0.5, 0, 1]) + np.cross(hand - com, [0, 0, -20])
    assert total == pytest.approx(np.concatenate([[15, 0, -20], expected_torque]))
    with pytest.raises(
        SimError,
        match=r"^total_at_com needs the position of 'right_hand'; "
        r"give positions for: right_hand$",
    ):
        schedule.total_at_com(1.0, com)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"point": "head"}, "unknown wrench point 'head'; valid wrench points: com, left_hand, right_hand"),
        ({"point": "com", "start": 2.0, "end": 1.0}, "end must be >= start [s], got end=1.0 < start=2.0"),
        ({"point": "com", "ramp": -0.5}, "ramp must be >= 0 [s], got -0.5"),
        ({"point": "com", "start": -1.0}, "start must be >= 0 [s], got -1.0"),
        ({"point": "com", "start": math.nan}, "start must be a finite number [s], got nan"),
        ({"point": "com", "force": [1.0, math.inf, 0.0]}, "force must be 3 finite numbers [N], got [1.0, inf, 0.0]"),
        ({"point": "com", "torque": [1.0, 2.0]}, "torque must be 3 finite numbers [N m], got [1.0, 2.0]"),
    ],
)
def test_bad_wrench_events_are_refused(kwargs, message):
    with pytest.raises(SimError) as err:
        WrenchEvent(**kwargs)
    assert str(err.value) == message


def test_bad_schedule_entries_are_refused():
    with pytest.raises(SimError) as err:
        WrenchSchedule([{"point": "com", "forse": [1, 0, 0]}])
    assert str(err.value) == (
        "unknown wrench field 'forse'; valid wrench fields: point, force, torque, start, ramp, end"
    )
    with pytest.raises(SimError) as err:
        WrenchSchedule([{"point": "com", "start": 3.0, "ramp": 1.0, "end": 2.0}])
    assert str(err.value) == "end must be >= start [s], got end=2.0 < start=3.0"
    with pytest.raises(SimError) as err:
        WrenchSchedule().wrench_at("pelvis", 0.0)
    assert str(err.value) == "unknown wrench point 'pelvis'; valid wrench points: com, left_hand, right_hand"


# ---- world -----------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def world() -> World:
    return World()


def test_world_defaults_and_bad_input(world):
    assert world.timestep == 0.001
    assert world.mass == pytest.approx(39.0)
    assert len(world.joint_names) == 32
    with pytest.raises(SimError) as err:
        world.site_id("left_foot")
    assert str(err.value) == (
        "unknown site 'left_foot'; valid sites: imu, left_sole, right_sole, torso, "
        "left_wrist_ft, left_hand, right_wrist_ft, right_hand"
    )
    with pytest.raises(SimError) as err:
        world.body_id("pelvis")
    assert str(err.value).startswith(
        "unknown body 'pelvis'; valid bodies: world, base_link, left_hip_yaw_link, left_hip_roll_link, "
    )
    assert str(err.value).endswith(", right_hand_link, right_finger_link")
    with pytest.raises(SimError) as err:
        world.reset("crouch")
    assert str(err.value) == "unknown keyframe 'crouch'; valid keyframes: stand"
    with pytest.raises(SimError) as err:
        World(timestep=0.0)
    assert str(err.value) == "timestep must be a finite number > 0 [s], got 0.0"
    with pytest.raises(SimError) as err:
        world.set_joint_targets(np.zeros(3))
    assert str(err.value) == "joint targets must have shape (32,), got (3,)"
    assert World(timestep=0.002).timestep == 0.002


def test_sensors_at_stand(world):
    world.reset()
    world.set_schedule(None)
    world.step(200)
    s = world.read_sensors()
    assert s.q == pytest.approx(world.data.qpos[7:])
    assert s.q.shape == s.dq.shape == (32,)
    assert s.quat == pytest.approx([1, 0, 0, 0], abs=1e-5)
    assert s.acc == pytest.approx([0, 0, G], abs=2e-3)
    assert s.gyro == pytest.approx([0, 0, 0], abs=1e-3)
    # Sole sensors read the foot's force on the sole plate: minus the ground reaction, half the weight each.
    assert s.left_sole_force[2] == pytest.approx(-0.5 * (world.mass - 0.02) * G, rel=2e-3)
    assert s.right_sole_force[2] == pytest.approx(-0.5 * (world.mass - 0.02) * G, rel=2e-3)
    # Wrist sensors carry the hand (0.35 kg hand + finger): the wrist pushes it up.
    rot = world.data.site_xmat[world.site_id("left_wrist_ft")].reshape(3, 3)
    assert rot @ s.left_wrist_force == pytest.approx([0, 0, 0.35 * G], abs=5e-3)
    # In-place refresh writes the same buffer.
    same = world.read_sensors(s)
    assert same is s and same.buffer is s.buffer
    snap = s.copy()
    world.step()
    world.read_sensors(s)
    assert snap.time == pytest.approx(s.time - 0.001)


def _floating_zero_gravity(world: World, schedule: WrenchSchedule) -> None:
    world.reset()
    world.set_schedule(schedule)
    world.model.opt.gravity[:] = 0.0
    world.data.qpos[2] += 2.0  # far above the floor: no contact
    world.set_joint_targets(world.read_sensors().q)  # no internal actuator torque at the start
    mujoco.mj_forward(world.model, world.data)


@pytest.fixture
def free_world():
    w = World()
    yield w
    w.model.opt.gravity[:] = [0, 0, -G]


def test_force_at_com_accelerates_com_by_f_over_m(free_world):
    """100 N at the whole-body CoM, floating, zero gravity: c'' = F / m, no torque about the CoM."""
    w = free_world
    force = np.array([60.0, -30.0, 74.16198487])  # |F| = 100 N
    _floating_zero_gravity(w, WrenchSchedule([WrenchEvent("com", force)]))
    jac = np.zeros((3, w.model.nv))
    mujoco.mj_jacSubtreeCom(w.model, w.data, jac, w.root_body)
    w.step()
    assert w.data.ncon == 0
    acc = jac @ w.data.qacc  # zero velocity: c'' = J_com q''
    assert np.linalg.norm(force) == pytest.approx(100.0)
    assert acc == pytest.approx(force / w.mass, rel=1e-6, abs=1e-9)
    # No torque about the CoM: dL/dt = sum(I alpha + (x_b - c) x m_b a_b) = 0 (zero velocity).
    m, d = w.model, w.data
    ldot, a6 = np.zeros(3), np.zeros(6)
    for body in range(1, m.nbody):
        mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_BODY, body, a6, 0)
        rb = d.ximat[body].reshape(3, 3)
        ldot += rb @ np.diag(m.body_inertia[body]) @ rb.T @ a6[:3]
        ldot += np.cross(d.xipos[body] - d.subtree_com[w.root_body], m.body_mass[body] * a6[3:])
    assert np.linalg.norm(ldot) < 1e-9 * np.linalg.norm(force)  # measured ~2e-14 N m
    # Linear momentum after the implicit step, at the configuration the force acted on: exactly F dt.
    assert jac @ d.qvel == pytest.approx(force / w.mass * w.timestep, rel=1e-6)


def test_wrist_sensor_reads_the_hand_wrench(free_world):
    """Wrench at the left hand site read back by the left wrist F/T sensor (zero gravity, zero velocity).

    Newton-Euler on the hand subtree (hand + finger) about the sensor site s:
    wrist wrench = sum(inertial wrench of the subtree) - (f, n + (p - s) x f).
    """
    w = free_world
    f, n = np.array([5.0, -3.0, 8.0]), np.array([0.4, 0.2, -0.3])
    _floating_zero_gravity(w, WrenchSchedule([WrenchEvent("left_hand", f, n)]))
    m, d = w.model, w.data
    p = d.site_xpos[w.site_id("left_hand")].copy()
    sensor_site = w.site_id("left_wrist_ft")
    s = d.site_xpos[sensor_site].copy()
    rot = d.site_xmat[sensor_site].reshape(3, 3).copy()
    w.step()
    reading = w.read_sensors()
    hand = w.body_id("left_hand_link")
    inertial_f, inertial_n, acc = np.zeros(3), np.zeros(3), np.zeros(6)
    for body in (hand, w.body_id("left_finger_link")):
        mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_BODY, body, acc, 0)
        rb = d.ximat[body].reshape(3, 3)
        inertia = rb @ np.diag(m.body_inertia[body]) @ rb.T
        inertial_f += m.body_mass[body] * acc[3:]
        inertial_n += inertia @ acc[:3] + np.cross(d.xipos[body] - s, m.body_mass[body] * acc[3:])
    expected_f = inertial_f - f
    expected_n = inertial_n - (n + np.cross(p - s, f))
    assert np.linalg.norm(rot @ reading.left_wrist_force - expected_f) <= 1e-6 * np.linalg.norm(f)
    assert np.linalg.norm(rot @ reading.left_wrist_torque - expected_n) <= 1e-6 * np.linalg.norm(expected_n)
    assert w.applied_wrenches[POINTS.index("left_hand")] == pytest.approx(np.concatenate([f, n]))


@pytest.mark.parametrize("force", [[20.0, 0.0, 0.0], [-20.0, 0.0, 0.0], [0.0, 15.0, -30.0]])
def test_measured_zmp_of_pushed_stand_equals_eq6(force):
    """Standing, a constant force at the CoM (ramped in over 1 s), after 4 s: measured ZMP = eq. (6).

    Static: z = c^{x,y} + c^z f^{x,y} / (m g - f^z). Tolerance 0.5 mm (about 1 % of the 32-47 mm offsets):
    the neglected terms are the residual CoM acceleration (c^z c''/g, CoM velocity < 1 mm/s after 3 s),
    the angular momentum rate and the two 0.01 kg sole plates (0.05 % of the normal force); measured errors
    are below 0.04 mm.
    """
    w = World(schedule=WrenchSchedule([WrenchEvent("com", force, start=0.0, ramp=1.0)]))
    w.step(3995)
    w.step(5)  # the F/T readings: their mean over these 5 ms (the static pose)
    d = w.data
    mujoco.mj_forward(w.model, d)  # sole poses and CoM of the final state
    s = w.read_sensors()
    total_f, total_n = np.zeros(3), np.zeros(3)
    for side in ("left", "right"):
        site = w.site_id(f"{side}_sole")
        rot, pos = d.site_xmat[site].reshape(3, 3), d.site_xpos[site]
        f = -rot @ getattr(s, f"{side}_sole_force")  # ground reaction on the sole
        n = -rot @ getattr(s, f"{side}_sole_torque")
        total_f += f
        total_n += n + np.cross(pos, f)
    zmp = np.array([-total_n[1] / total_f[2], total_n[0] / total_f[2]])
    gt = w.ground_truth()
    c = gt.com
    fz = force[2]
    analytic = c[:2] + c[2] * np.asarray(force[:2]) / (w.mass * G - fz)
    assert np.linalg.norm(zmp - analytic) < 5e-4
    assert np.linalg.norm(zmp - c[:2]) > 0.02  # the offset is real (26-47 mm)
    assert w.fall_cause() is None


def test_fall_detection():
    w = World()
    assert w.fall_cause() is None
    w.data.qpos[2] = 0.3
    assert w.fall_cause() == "base height 0.300 m < 0.400 m"
    w.reset()
    angle = 1.2
    w.data.qpos[3:7] = [math.cos(angle / 2), math.sin(angle / 2), 0, 0]
    assert w.fall_cause() == "trunk tilt 68.8 deg > 57.3 deg"
    # A strong sustained push knocks it over: something else than a sole touches the floor, or it tilts.
    w.reset()
    w.set_schedule(WrenchSchedule([WrenchEvent("com", [-150.0, 0.0, 0.0], start=0.0, ramp=0.2)]))
    cause = None
    for _ in range(300):
        w.step(10)
        cause = w.fall_cause()
        if cause is not None:
            break
    assert cause is not None
    assert w.time < 3.0


def test_ground_truth_and_known_wrench():
    events = [WrenchEvent("left_hand", [0, 0, -10.0]), WrenchEvent("com", [5, 0, 0])]
    w = World(schedule=WrenchSchedule(events))
    gt = w.ground_truth()
    assert gt.com[2] == pytest.approx(0.72, abs=1e-4)
    assert gt.base_quat == pytest.approx([1, 0, 0, 0])
    assert gt.com_velocity == pytest.approx(np.zeros(3))
    hand = w.site_position("left_hand")
    known = w.scheduled_wrench_at_com()
    assert known[:3] == pytest.approx([5, 0, -10])
    assert known[3:] == pytest.approx(np.cross(hand - gt.com, [0, 0, -10.0]))
    w.step(100)
    gt2 = w.ground_truth()
    assert gt2.time == pytest.approx(0.1)
    assert np.linalg.norm(gt2.com - gt.com) > 1e-5  # the push moved it


def test_world_applies_the_ramped_wrench_each_step():
    w = World(schedule=WrenchSchedule([WrenchEvent("com", [40.0, 0, 0], start=0.1, ramp=0.2, end=0.4)]))
    applied = {}
    for k in range(700):
        w.step()
        applied[k] = w.applied_wrenches[0, 0]  # applied during the step that started at k ms
    assert applied[99] == 0.0 and applied[200] == pytest.approx(20.0) and applied[350] == pytest.approx(40.0)
    assert applied[500] == pytest.approx(20.0) and applied[600] == 0.0 and applied[699] == 0.0
    w.reset()
    assert np.all(w.applied_wrenches == 0.0) and np.all(w.data.qfrc_applied == 0.0)


def test_fall_detection_non_sole_contact():
    w = World()
    w.data.qpos[2] = 0.12  # lying on its side on the floor
    w.data.qpos[3:7] = [math.cos(math.pi / 4), math.sin(math.pi / 4), 0, 0]
    mujoco.mj_forward(w.model, w.data)
    cause = w.fall_cause(min_base_height=0.0, max_tilt=math.pi)
    assert cause is not None and cause.startswith("floor contact of ") and cause.endswith(", not a sole")
    w.reset()
    w.step(10)
    assert w.data.ncon == 8  # the soles' box corners only
    assert w.fall_cause(min_base_height=0.0, max_tilt=math.pi) is None


def test_assets_prefer_packaged_data(tmp_path, monkeypatch):
    import sim.assets as assets

    (tmp_path / "models" / "toy").mkdir(parents=True)
    (tmp_path / "models" / "toy" / "scene.xml").write_text("<mujoco/>")
    monkeypatch.setattr(assets, "_PACKAGE_DATA", tmp_path)
    assert assets.models_dir() == tmp_path / "models"
    assert assets.available_robots() == ["toy"]
    assert assets.scene_path("toy") == tmp_path / "models" / "toy" / "scene.xml"
    assert assets.configs_dir() == assets._REPO_ROOT / "configs"  # not packaged here: repository fallback
    with pytest.raises(SimError) as err:
        assets.scene_path("hrp4like")
    assert str(err.value) == "unknown robot 'hrp4like'; valid robots: toy"


@pytest.mark.parametrize("pushed", [False, True])
@pytest.mark.parametrize("n", [0, 1, 5])
def test_batched_steps_match_plain_mj_steps_sensors_included(pushed, n):
    """World.step(n): state and sensordata are those of n plain mj_step calls (with the push applied by hand at
    each), bit for bit; n = 0 steps nothing."""
    events = [WrenchEvent("com", [30.0, 0.0, 0.0], start=0.0, ramp=0.0)] if pushed else []
    world = World(schedule=WrenchSchedule(events))
    world.reset("stand")
    m, d = world.model, world.data
    ref = mujoco.MjData(m)
    ref.qpos[:], ref.qvel[:], ref.ctrl[:], ref.time = d.qpos, d.qvel, d.ctrl, d.time
    mujoco.mj_forward(m, ref)
    ref.sensordata[:] = d.sensordata
    for _ in range(3):
        world.step(n)
        for _ in range(n):
            mujoco.mj_step1(m, ref)
            ref.qfrc_applied[:] = 0.0
            if pushed:
                mujoco.mj_applyFT(m, ref, [30.0, 0, 0], np.zeros(3), ref.subtree_com[1], 1, ref.qfrc_applied)
            mujoco.mj_step2(m, ref)
    for name in ("time", "qpos", "qvel", "sensordata"):
        np.testing.assert_array_equal(getattr(d, name), getattr(ref, name), err_msg=name)
    assert not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SENSOR


def test_steps_keep_the_models_own_flags_even_when_they_fail(monkeypatch):
    """A model that disables its sensors keeps them disabled; a failing step restores the flags."""
    world = World()
    world.reset("stand")
    opt = world.model.opt
    opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_SENSOR
    world.step(5)
    assert opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SENSOR
    opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_SENSOR)

    def failing(*args):
        raise RuntimeError("mj_step failed")

    monkeypatch.setattr(mujoco, "mj_step", failing)
    with pytest.raises(RuntimeError, match="mj_step failed"):
        world.step(5)
    assert not opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SENSOR
