"""Tests of the HRP-4-like MJCF model: it compiles, steps cleanly, and has HRP-4's numbers."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sim.assets import robot_path, scene_path

G = 9.81


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(scene_path("hrp4like")))


def _stand(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    return data


def test_scene_steps_one_second_without_warning(model):
    data = _stand(model)
    for _ in range(int(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert model.opt.timestep == pytest.approx(0.001)
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert np.all(np.isfinite(data.qpos))


def test_floating_root_is_first_body(model):
    assert model.body(1).name == "base_link"
    assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE and model.joint(0).name == "root"
    assert model.jnt_bodyid[0] == 1


def test_total_mass(model):
    assert model.body_subtreemass[1] == pytest.approx(39.0, abs=1.0)


def test_height_zero_pose(model):
    """Top of the head sphere minus the sole bottom, zero pose (standing straight)."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    head = model.geom("head").id
    top = data.geom_xpos[head][2] + model.geom_size[head][0]
    sole = data.site_xpos[model.site("left_sole").id][2]
    assert top - sole == pytest.approx(1.51, abs=0.03)


def test_kinematic_chain_matches_readme(model):
    pos = {model.body(i).name: model.body_pos[i] for i in range(model.nbody)}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        assert pos[f"{side}_hip_yaw_link"][1] == pytest.approx(sign * 0.0875, abs=1e-12)
        assert pos[f"{side}_shank_link"] == pytest.approx([0, 0, -0.358], abs=1e-12)  # thigh
        assert pos[f"{side}_ankle_pitch_link"] == pytest.approx([0, 0, -0.341], abs=1e-12)  # shank
        assert pos[f"{side}_sole_link"] == pytest.approx([0, 0, -0.093], abs=1e-12)  # ankle to sole
        assert pos[f"{side}_forearm_link"] == pytest.approx([0, 0, -0.283], abs=1e-12)  # upper arm
        assert pos[f"{side}_wrist_yaw_link"] == pytest.approx([0, 0, -0.234], abs=1e-12)  # forearm
        sole = model.geom(f"{side}_sole").id
        assert model.geom_size[sole] == pytest.approx([0.112, 0.065, 0.01])
    # Same numbers from world positions at the zero pose.
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    x = {model.body(i).name: data.xpos[i] for i in range(model.nbody)}
    assert x["left_thigh_link"][2] - x["left_shank_link"][2] == pytest.approx(0.358)
    assert x["left_shank_link"][2] - x["left_foot"][2] == pytest.approx(0.341)
    assert x["left_foot"][2] - data.site_xpos[model.site("left_sole").id][2] == pytest.approx(0.093)
    assert x["left_hip_yaw_link"][1] - x["right_hip_yaw_link"][1] == pytest.approx(0.175)


HRP4_RANGES_DEG = {
    "hip_yaw": (-45, 45),
    "hip_roll": (-25, 25),
    "hip_pitch": (-77, 24),
    "knee": (0.7, 124.7),
    "ankle_pitch": (-56.7, 15.3),
    "ankle_roll": (-34, 34),
}


def test_joint_layout_ranges_and_actuators(model):
    names = [model.joint(i).name for i in range(1, model.njnt)]
    assert len(names) == 32
    assert names[:6] == [
        "left_hip_yaw",
        "left_hip_roll",
        "left_hip_pitch",
        "left_knee",
        "left_ankle_pitch",
        "left_ankle_roll",
    ]
    assert names[12:16] == ["chest_pitch", "chest_yaw", "neck_yaw", "neck_pitch"]
    assert [model.actuator(i).name for i in range(model.nu)] == names
    for i in range(model.nu):
        assert model.actuator_trnid[i, 0] == i + 1
        assert model.actuator_ctrlrange[i] == pytest.approx(model.jnt_range[i + 1])
        assert model.actuator_forcerange[i][1] > 0
    for side in ("left", "right"):
        for joint, (lo, hi) in HRP4_RANGES_DEG.items():
            rng = np.degrees(model.jnt_range[model.joint(f"{side}_{joint}").id])
            assert rng == pytest.approx([lo, hi], abs=1e-3)
    assert np.degrees(model.jnt_range[model.joint("chest_pitch").id]) == pytest.approx([-12, 30], abs=1e-3)
    assert np.degrees(model.jnt_range[model.joint("chest_yaw").id]) == pytest.approx([-35, 35], abs=1e-3)
    leg_kp = model.actuator_gainprm[model.actuator("left_knee").id, 0]
    # stiff enough to track a walk: at kp = 800 the swing foot rose 2 cm of its planned 5 (README)
    assert leg_kp == 4000.0
    assert model.dof_armature[model.joint("left_knee").dofadr[0]] == pytest.approx(0.1)


def test_ankle_pitch_sign_leaning_back_is_positive(model):
    """Positive ankle pitch = toes down relative to the shank: the knee goes behind a flat foot."""
    data = mujoco.MjData(model)
    data.qpos[model.joint("left_ankle_pitch").qposadr[0]] = 0.2
    mujoco.mj_forward(model, data)
    foot_x = data.xmat[model.body("left_foot").id].reshape(3, 3)[:, 0]
    assert foot_x[2] < -0.19  # toe axis points down by sin(0.2)
    # Flat foot (world-fixed) with positive ankle pitch: shank axis tilts backwards relative to the foot.
    shank_z_in_foot = data.xmat[model.body("left_foot").id].reshape(3, 3).T @ np.array([0, 0, 1.0])
    assert shank_z_in_foot[0] < -0.19
    assert math.degrees(model.jnt_range[model.joint("left_ankle_pitch").id][1]) == pytest.approx(15.3)


def test_stand_keyframe(model):
    data = _stand(model)
    com = data.subtree_com[1]
    ls, rs = data.site_xpos[model.site("left_sole").id], data.site_xpos[model.site("right_sole").id]
    assert com[2] == pytest.approx(0.72, abs=0.005)
    assert com[0] == pytest.approx(0.5 * (ls[0] + rs[0]), abs=1e-3)
    assert com[1] == pytest.approx(0.5 * (ls[1] + rs[1]), abs=1e-3)
    assert 0.175 <= ls[1] - rs[1] <= 0.19
    for site in ("left_sole", "right_sole"):
        rot = data.site_xmat[model.site(site).id].reshape(3, 3)
        assert rot == pytest.approx(np.eye(3), abs=1e-5)  # flat, parallel, x forward
        assert abs(data.site_xpos[model.site(site).id][2]) < 1e-4
    q = data.qpos[7:]
    assert np.all(q >= model.jnt_range[1:, 0]) and np.all(q <= model.jnt_range[1:, 1])
    assert math.degrees(q[model.joint("left_knee").id - 1]) > 30  # bent knees
    ctrl = model.key("stand").ctrl
    assert np.max(np.abs(ctrl - q)) < 0.05  # targets = joint positions + static sag


def test_standing_ten_seconds_holds(model):
    data = _stand(model)
    com0 = data.subtree_com[1].copy()
    sites = [model.site("left_sole").id, model.site("right_sole").id]
    soles0 = data.site_xpos[sites].copy()
    for _ in range(10_000):
        mujoco.mj_step(model, data)
    drift = np.linalg.norm(data.subtree_com[1] - com0)
    slip = np.linalg.norm((data.site_xpos[sites] - soles0)[:, :2], axis=1)
    assert drift < 5e-3  # measured ~1e-6 m
    assert np.all(slip < 1e-3)  # measured ~4e-5 m
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    total_fz = data.sensor("left_sole_force").data[2] + data.sensor("right_sole_force").data[2]
    assert -total_fz == pytest.approx((model.body_subtreemass[1] - 0.02) * G, rel=1e-4)


def _mj_to_pin_q(qpos: np.ndarray) -> np.ndarray:
    q = qpos.copy()
    q[3:7] = qpos[[4, 5, 6, 3]]  # wxyz -> xyzw
    return q


def test_pinocchio_matches_mujoco(model):
    """Mass, CoM and CoM Jacobian of pin.buildModelFromMJCF equal MuJoCo's at random configurations.

    The MJCF's freejoint becomes Pinocchio's free flyer (nq 39, nv 38, same joint order). Free-joint
    velocity: MuJoCo = (linear velocity of the base origin in the world frame, angular velocity in the
    base frame); Pinocchio = (both in the base frame). So J_pin[:, :3] = J_mj[:, :3] R and
    J_pin[:, 3:6] = J_mj[:, 3:6].
    """
    pm = pin.buildModelFromMJCF(str(robot_path("hrp4like")))
    pd = pm.createData()
    assert (pm.nq, pm.nv) == (model.nq, model.nv)
    assert [pm.names[i] for i in range(2, pm.njoints)] == [model.joint(i).name for i in range(1, model.njnt)]
    assert pin.computeTotalMass(pm) == pytest.approx(model.body_subtreemass[1], abs=1e-9)
    rng = np.random.default_rng(0)
    data = mujoco.MjData(model)
    jac = np.zeros((3, model.nv))
    for _ in range(5):
        data.qpos[:3] = rng.uniform(-1, 1, 3)
        quat = rng.normal(size=4)
        data.qpos[3:7] = quat / np.linalg.norm(quat)
        data.qpos[7:] = rng.uniform(model.jnt_range[1:, 0], model.jnt_range[1:, 1])
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSubtreeCom(model, data, jac, 1)
        q = _mj_to_pin_q(data.qpos)
        com = pin.centerOfMass(pm, pd, q)
        jpin = pin.jacobianCenterOfMass(pm, pd, q)
        rot = data.xmat[1].reshape(3, 3)
        assert np.abs(com - data.subtree_com[1]).max() < 1e-9
        assert np.abs(jpin[:, 6:] - jac[:, 6:]).max() < 1e-9
        assert np.abs(jpin[:, :3] - jac[:, :3] @ rot).max() < 1e-9
        assert np.abs(jpin[:, 3:6] - jac[:, 3:6]).max() < 1e-9
