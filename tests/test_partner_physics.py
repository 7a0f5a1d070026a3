"""The MuJoCo partner's physics (sim/partner.py): its spring-damper is part of the scene, integrated by MuJoCo inside
``mj_step`` (grip bodies on slide joints tied to the gripped sites), the force on each hand is k (g + o - p) +
b (g' - p'), and the wrist force/torque sensors measure it (MuJoCo's force sensors see constraint forces)."""

from __future__ import annotations

import copy
import math

import mujoco
import numpy as np
import pytest

from sim.assets import scene_path
from sim.partner import GRIP_MASS, HANDS, MujocoPartner, SpringPartnerSpec, TableSpec, add_partner
from sim.world import World
from wholebody.estimation import HandWrenchEstimator
from wholebody.model import RobotModel
from wpg.trajectory import ComTrajectory

K, B, K_Y, B_Y = 800.0, 80.0, 300.0, 30.0  # [N/m], [N s/m]: forward (and vertical), lateral (both hands)


def held_robot(path: ComTrajectory) -> tuple[World, MujocoPartner]:
    """The robot standing on its servos (stand targets), both hands held by a leading partner on ``path``."""
    spec = SpringPartnerSpec(K, B, path, lateral_stiffness=K_Y, lateral_damping=B_Y)
    world = World(extend=lambda scene, data: add_partner(scene, data, spec))
    partner = MujocoPartner(spec, world)
    world.set_joint_targets(world.keyframe_ctrl())
    partner.start(world.data)
    return world, partner


def hold(world: World, partner: MujocoPartner, seconds: float) -> HandWrenchEstimator:
    """Run the world with its partner for ``seconds`` [s] (control steps of 5 ms); the wrist sensors' estimator on
    the robot's final configuration."""
    m, d = world.model, world.data
    for _ in range(round(seconds / 0.005)):
        partner.update(d.time, 0.005, m, d)
        world.step(5)
    robot = RobotModel(scene_path("hrp4like"))
    robot.update(d.qpos[: robot.mj_model.nq])
    return HandWrenchEstimator(robot)


def site_kinematics(world: World) -> tuple[np.ndarray, np.ndarray]:
    """The hand sites' positions (2, 3) [m] and linear velocities (2, 3) [m/s], world frame."""
    m, d = world.model, world.data
    mujoco.mj_forward(m, d)
    velocity = np.zeros(6)
    out = []
    for hand in HANDS:
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, world.site_id(hand), velocity, 0)
        out.append(velocity[3:].copy())
    return np.array([d.site_xpos[world.site_id(h)] for h in HANDS]), np.array(out)


def law(partner: MujocoPartner, positions: np.ndarray, velocities: np.ndarray) -> np.ndarray:
    """k (g + o - p) + b (g' - p') per hand (2, 3) [N], each hand with half the gains (vertically the forward
    ones, toward its initial height)."""
    k = 0.5 * np.array([K, K_Y, K])
    b = 0.5 * np.array([B, B_Y, B])
    target = partner.offsets.copy()
    target[:, :2] += partner.grip
    rate = np.array([*partner.grip_velocity, 0.0])
    return k * (target - positions) + b * (rate - velocities)


def test_the_grip_springs_are_scene_elements_with_the_partners_gains():
    world, partner = held_robot(ComTrajectory(np.array([[0.0, 0.0], [0.0, 0.0]]), 1.0, start_time=9.0))
    m = world.model
    slides = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"partner_grip_{h}_{a}") for h in HANDS for a in "xyz"]
    assert all(int(m.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_SLIDE) for j in slides)
    assert m.jnt_stiffness[slides].tolist() == [400.0, 150.0, 400.0] * 2
    assert m.dof_damping[m.jnt_dofadr[slides]].tolist() == [40.0, 15.0, 40.0] * 2
    assert m.neq == 2 and all(int(t) == int(mujoco.mjtEq.mjEQ_CONNECT) for t in m.eq_type)
    grips = [world.body_id(f"partner_grip_{h}") for h in HANDS]
    assert m.body_mass[grips].tolist() == [GRIP_MASS] * 2 and m.body_gravcomp[grips].tolist() == [1.0, 1.0]


def test_a_world_with_a_partner_steps_as_plain_mj_step():
    """Nothing of the partner runs between the physics steps: World.step equals mj_step on a copy, bit for bit."""
    world, partner = held_robot(ComTrajectory(np.array([[0.0, 0.0], [0.1, -0.05]]), 1.0, start_time=0.0))
    m, d = world.model, world.data
    for _ in range(20):
        partner.update(d.time, 0.005, m, d)
        twin = copy.copy(d)
        world.step(5)
        for _ in range(5):
            mujoco.mj_step(m, twin)
        assert np.array_equal(twin.qpos, d.qpos) and np.array_equal(twin.sensordata, d.sensordata)


def test_the_force_on_the_hands_is_the_spring_damper_law_while_the_grip_moves():
    """Along a grip path 0.2 m forward, 0.1 m left in 2 s, at every control step: the force of the scene's springs
    (partner.force) is the law on the hand sites' own kinematics, i.e. the tie holds each grip on its hand."""
    world, partner = held_robot(ComTrajectory(np.array([[0.0, 0.0], [0.2, 0.1]]), 2.0, start_time=0.0))
    m, d = world.model, world.data
    worst, largest = 0.0, 0.0
    for _ in range(500):  # 2.5 s
        partner.update(d.time, 0.005, m, d)
        world.step(5)
        expected = law(partner, *site_kinematics(world)).sum(axis=0)
        worst = max(worst, float(np.abs(partner.force - expected).max()))
        largest = max(largest, float(np.abs(expected).max()))
    assert largest > 20.0  # the pull is real
    # the tie's stretch only (~2.5e5 N/m against the hand's 400 N/m: 0.16 %) and the grip body's inertia
    assert worst < 0.003 * largest


def test_the_wrist_sensors_measure_the_partners_force():
    """A grip held 3 cm forward and 2 cm to the left of the hands: once still, each wrist sensor's environment
    force (its hand's weight removed) is k (g + o - p) + b (0 - p') on that hand, per axis with its own gains."""
    world, partner = held_robot(ComTrajectory(np.array([[0.0, 0.0], [0.03, 0.02]]), 0.5, start_time=0.1))
    sensors = hold(world, partner, 2.0).sensors
    d = world.data
    measured = np.array([s.environment_wrench(world.sensor_readings)[0] for s in sensors])
    expected = law(partner, *site_kinematics(world))
    assert np.abs(expected[:, 0]).min() > 5.0 and np.abs(expected[:, 1]).min() > 1.0  # forward and lateral pulls
    assert measured == pytest.approx(expected, rel=0.02, abs=0.05)
    # the same force is the connect constraints' (world frame, 3 rows each, on the grip body: the hand's opposite)
    rows = np.flatnonzero(d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
    assert len(rows) == 6
    assert -d.efc_force[rows].reshape(2, 3) == pytest.approx(expected, rel=0.02, abs=0.05)


def test_a_carried_table_loads_the_hands_with_half_its_weight():
    """A 6 kg table held still by the partner at its far end: the partner holds half its weight, the two hands the
    other half (a hinge of two connects), and it stays level."""
    table = TableSpec(mass=6.0, length=1.2, width=0.6)
    path = ComTrajectory(np.array([[0.0, 0.0], [0.0, 0.0]]), 1.0, start_time=100.0)  # a grip that holds still
    spec = SpringPartnerSpec(1000.0, 100.0, path, table=table)
    world = World(extend=lambda scene, data: add_partner(scene, data, spec))
    partner = MujocoPartner(spec, world)
    partner.start(world.data)
    wrench = hold(world, partner, 1.5).estimate(world.sensor_readings)
    weight = table.mass * 9.81
    assert wrench.force[2] == pytest.approx(-weight / 2.0, rel=0.03)
    assert partner.force[2] == pytest.approx(weight / 2.0, rel=0.03)
    tilt = math.degrees(math.acos(world.data.xmat[world.body_id("table")][8]))
    assert tilt < 1.0
