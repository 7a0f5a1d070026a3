"""Physical collaboration on MuJoCo (ISSUE 9): hands that realise a wrench reference, the partner holding the
hands or a carried table, the Fig. 2 / 3 / 5 scenarios with hands, carrying a table, and the user's mistakes."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from rerun.chunk import RrdReader
from test_cli import cowalk

from sim.config import compose_run
from sim.loop import Loop
from sim.metrics import run_metrics
from sim.partner import MujocoPartner, SpringPartnerSpec, TableSpec, add_partner, add_table
from sim.plant import make_plant
from sim.recording import Recorder
from sim.world import World
from wholebody.hands import HandAdmittance, HandGains, distribute
from wpg.trajectory import ComTrajectory


def episode(*overrides: str, recorder=None):
    run = compose_run(["plant=mujoco", "viz=none", *overrides])
    ep = Loop(make_plant(run), run.wpg, run.scenario, recorder).run()
    return run, ep, run_metrics(run, ep, "mujoco")


# --------------------------------------------------------------------------------------------------
# The hands' law.
@pytest.mark.parametrize("yaw", [0.0, 0.7])
def test_distribution_realises_the_wrench_at_the_com(yaw):
    lever = np.array([0.09, 0.23, 0.16])  # a, s, h [m]
    reference = np.array([7.0, -12.0, 0.0, 9.0, -3.0, 0.0])
    forces = distribute(reference, lever, yaw)
    c, s = math.cos(yaw), math.sin(yaw)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    arms = np.array([[lever[0], lever[1], -lever[2]], [lever[0], -lever[1], -lever[2]]]) @ rotation.T
    assert forces[:, :2].sum(axis=0) == pytest.approx(reference[:2], abs=1e-12)
    assert forces[:, 2].sum() == pytest.approx(0.0, abs=1e-12)  # f^z is the load's
    torque = np.cross(arms, forces).sum(axis=0)
    forward, left = rotation[:, 0], rotation[:, 1]  # the heading frame's x and y axes
    assert torque @ forward == pytest.approx(reference[3:6] @ forward, abs=1e-12)  # by the vertical pair
    # about the heading's y axis only through the horizontal force's depth below the CoM: -h f (heading x)
    assert torque @ left == pytest.approx(-lever[2] * (reference[:3] @ forward), abs=1e-12)


def test_admittance_yields_to_the_force_error_and_holds_without_a_reference():
    offsets = np.array([[0.09, 0.23, -0.16], [0.09, -0.23, -0.16]])
    hands = HandAdmittance(offsets, HandGains(damping=50.0, offset_limit=0.05, release_time=0.5))
    com = np.array([0.3, 0.1, 0.72])
    measured = np.array([[2.0, 0.0, -10.0], [2.0, 0.0, -14.0]])  # pushed forward by 4 N, a 24 N load
    left, right = hands.step(0.005, com, 0.0, measured, np.zeros(6))
    # 4 N more than the (zero) reference along x: each hand gives way at 2 N / 50 N s/m; vertically only the
    # difference between the hands (-4 N across them) moves them, in opposite directions
    assert left - (com + offsets[0]) == pytest.approx([0.005 * 2.0 / 50.0, 0.0, 0.005 * 2.0 / 50.0], abs=1e-15)
    assert right - (com + offsets[1]) == pytest.approx([0.005 * 2.0 / 50.0, 0.0, -0.005 * 2.0 / 50.0], abs=1e-15)
    for _ in range(2000):
        hands.step(0.005, com, 0.0, measured, np.zeros(6))
    assert np.abs(hands.offset).max() == pytest.approx(0.05)  # bounded
    for _ in range(400):  # 2 s without a reference: back to the nominal place at 1 / release_time
        hands.step(0.005, com, 0.0, measured, None)
    assert np.abs(hands.offset).max() < 0.05 * math.exp(-3.9)


def _admittance_in_numpy(hands, dt, com, yaw, measured, wrench, offset):
    """The admittance law of HandAdmittance.step written with numpy arrays (its form before it moved to Python
    floats): the offset (2, 3) updated in place, the two targets returned."""
    g = hands.gains
    if wrench is None:
        offset *= max(0.0, 1.0 - dt / g.release_time)
    else:
        error = measured - distribute(wrench, hands.lever, yaw)
        error[:, 2] -= error[:, 2].mean()
        offset += (dt / g.damping) * error
        np.clip(offset, -g.offset_limit, g.offset_limit, out=offset)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rotation = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return com + hands.offsets @ rotation.T + offset


@pytest.mark.parametrize("yaw", [0.0, 0.4])
def test_admittance_on_floats_is_the_law_in_numpy(yaw):
    """Bit for bit at a zero heading (the collaboration episodes' rows do not move); at another heading the
    rotated nominal offsets are summed in another order than numpy's matmul: equal to rounding."""
    offsets = np.array([[0.09, 0.23, -0.16], [0.09, -0.23, -0.16]])
    hands = HandAdmittance(offsets, HandGains(damping=40.0, offset_limit=0.03, release_time=0.5))
    rng = np.random.default_rng(3)
    offset, largest = np.zeros((2, 3)), 0.0
    for k in range(400):
        com = rng.normal(size=3)
        measured = 15.0 * rng.normal(size=(2, 3)) + [30.0, 0.0, 0.0]  # pushed forward: the offset reaches its bound
        wrench = None if k % 7 == 3 else 10.0 * rng.normal(size=6)
        expected = _admittance_in_numpy(hands, 0.005, com, yaw, measured, wrench, offset)
        left, right = hands.step(0.005, tuple(com.tolist()), yaw, measured.tolist(), wrench)
        if yaw == 0.0:
            assert np.array_equal([left, right], expected)
            assert np.array_equal(hands.offset, offset)
        else:
            assert np.allclose([left, right], expected, rtol=0.0, atol=1e-15)
            assert np.allclose(hands.offset, offset, rtol=0.0, atol=1e-15)
        largest = max(largest, np.abs(offset).max())
    assert largest == 0.03


# --------------------------------------------------------------------------------------------------
# The table and the partner in MuJoCo, without the controller (the servos hold the stand pose).
@pytest.mark.parametrize("kind", ["spring", "follower"])
def test_partner_period_log_gives_its_force_and_grip_at_every_step(kind):
    """MujocoPartner.logged (the rows' interaction force and grip, computed for a period at its end) is its force and
    grip read after every control step, bit for bit; the grip pulls the hands 0.2 m forward (or yields to them)."""
    path = ComTrajectory(np.array([[0.0, 0.0], [0.2, 0.05]]), 1.0, start_time=0.1)
    spec = SpringPartnerSpec(
        800.0, 60.0, path, kind=kind, admittance_damping=40.0, admittance_stiffness=30.0, lateral_stiffness=300.0
    )
    world = World(extend=lambda scene, data: add_partner(scene, data, spec))
    partner = MujocoPartner(spec, world)
    partner.start(world.data)
    m, d = world.model, world.data
    for period in range(3):
        steps = 20 + period  # a period of another length re-sizes the log
        partner.record(steps)
        forces, grips = np.zeros((steps, 3)), np.zeros((steps, 3))
        for i in range(steps):
            partner.update(d.time, 0.005, m, d)
            world.step(5)
            forces[i] = partner.force
            grips[i, :2], grips[i, 2] = partner.grip, partner.height
            partner.log(i)
        logged_forces, logged_grips = partner.logged()
        assert np.array_equal(logged_forces, forces) and np.array_equal(logged_grips, grips)
    if kind == "spring":  # the grip on its path (0.2 s into it at the end): it pulls the hands forward
        assert forces[-1, 0] > 5.0 and grips[-1, 0] > grips[0, 0]
    else:  # the follower's grip yields and moves toward its own path, slowly (30 N/m against 40 N s/m)
        assert 0.0 < forces[-1, 0] < 1.0 and grips[-1, 0] > grips[0, 0]


@pytest.mark.parametrize("kind", ["spring", "follower"])
def test_partner_path_sampled_for_the_period_moves_the_grip_as_sampled_step_by_step(kind):
    """MujocoPartner.record(steps, starts, dt) samples the grip's path for the whole period (what the plant does);
    update(..., i) then moves the grip bit for bit as update without i, which samples it at each step."""
    path = ComTrajectory(np.array([[0.0, 0.0], [0.2, 0.05]]), 1.0, start_time=0.05)
    spec = SpringPartnerSpec(
        800.0, 60.0, path, kind=kind, admittance_damping=40.0, admittance_stiffness=30.0, lateral_stiffness=300.0
    )
    runs = []
    for presampled in (False, True):
        world = World(extend=lambda scene, data: add_partner(scene, data, spec))
        partner = MujocoPartner(spec, world)
        partner.start(world.data)
        m, d = world.model, world.data
        grips = []
        for period in range(2):
            starts = 0.005 * np.arange(20 * period, 20 * period + 20)
            partner.record(len(starts), starts if presampled else None, 0.005)
            for i, t in enumerate(starts.tolist()):
                partner.update(t, 0.005, m, d, i if presampled else None)
                world.step(5)
                grips.append(np.concatenate([partner.grip, partner.grip_velocity, d.qpos]))
        runs.append(np.array(grips))
        moved = np.abs(runs[-1][-1, :2] - runs[-1][0, :2]).max()
        assert moved > 1e-5  # the grip moved (along its path; a follower yielding to the hands: 6e-5 m)
    assert np.array_equal(runs[0], runs[1])


# --------------------------------------------------------------------------------------------------
# Scenarios (headless episodes).
@pytest.fixture(scope="module")
def fig3_pair():
    return episode("scenario=fig3_leader_hands"), episode("scenario=fig3_leader_no_wrench_hands")


def test_fig2_follower_with_hands_follows_its_impedance():
    run, ep, m = episode("scenario=fig2_follower_hands")
    assert not m["fell"], m["fall_cause"]
    assert m["impedance_rms_rel"] <= 0.15
    # the equilibrium of the impedance and the partner's spring: 50 x = 200 (0.4 - x), x = 0.32 m
    assert m["com_displacement_m"][0] == pytest.approx(0.32, abs=0.02)
    # the final CoM sways about it (0.32-0.34 m under +-1 % of the partner's gains), the hold's mean does not
    # (0.321-0.327 m from 2 s after the grip stopped)
    rows = ep.rows
    hold = rows.t >= 7.0
    assert rows.com[hold, 0].mean() - rows.com[0, 0] == pytest.approx(0.32, abs=0.01)
    assert m["interaction_force_rms_n"] > 10.0 and m["wrench_tracking_rms"] is None


def test_fig3_leader_with_hands_realises_its_wrench(fig3_pair):
    (_, ep, m), (_, _, without) = fig3_pair
    assert not m["fell"] and not without["fell"]
    # the bounds (measured: 2.28 cm, 2.78 N, 38.8 % of the no-wrench run's 3.37 cm)
    assert m["trajectory_error_m"]["final"] <= 0.03
    assert m["wrench_tracking_rms"]["force"] <= 3.0
    assert m["com_lateral_sway_m"] <= 0.40 * without["com_lateral_sway_m"]
    assert m["wrench_reference_max"]["torque"] > 5.0  # the sway is taken by the wrench: it is used
    assert without["wrench_tracking_rms"] is None


def test_fig5_switch_with_hands():
    run, ep, m = episode("scenario=fig5_switch_hands")
    assert not m["fell"], m["fall_cause"]
    assert 1.5 <= m["switch_time_s"] <= 3.0
    rows = ep.rows
    leader = rows.t > m["switch_time_s"] + 1e-9  # the rows the leader's plans played
    assert np.abs(rows.wrench_reference[leader][:, :2]).max() <= 20.0 + 1e-6
    assert np.abs(rows.wrench_reference[leader][:, 3:5]).max() <= 1e-9
    # back 0.2 m from where it switched
    start = rows.com[np.argmax(leader), 0]
    assert rows.com[-1, 0] - start == pytest.approx(-0.2, abs=0.03)


@pytest.mark.parametrize(
    ("name", "perturbation"),
    [
        ("carry_follow", ()),
        ("carry_lead", ()),
        # each felled it with the former b = 100 N s/m, m = 10 kg (condim 3: at 7.3, 9.3 s; condim 4: 8.1, 9.4 s)
        ("carry_follow", ("plant.swing_height=0.055",)),
        ("carry_follow", ("plant=mujoco_realistic",)),
    ],
    ids=["carry_follow", "carry_lead", "carry_follow-swing_height", "carry_follow-realistic"],
)
def test_carrying_a_table(name, perturbation):
    run, ep, m = episode(f"scenario={name}", *perturbation)
    assert not m["fell"], m["fall_cause"]
    assert m["object_dropped"] is False
    assert m["object_tilt_max_deg"] <= 10.0
    assert m["com_displacement_m"][0] == pytest.approx(1.5, abs=0.1)


def test_recording_draws_the_partner_its_grip_the_table_and_the_forces(tmp_path):
    path = tmp_path / "recording.rrd"
    recorder = Recorder(path, "file")
    episode("scenario=carry_lead", "scenario.duration=1", recorder=recorder)
    recorder.close()
    paths = set(RrdReader(path).store().schema().entity_paths())
    assert {"/sim/partner/grip", "/sim/partner/force", "/plots/interaction_force", "/sim/robot/table"} <= paths


# --------------------------------------------------------------------------------------------------
# The user's mistakes: one line, exit 2.
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["scenario=carry_lead", "scenario.partner.kind=human"],
            "unknown partner kind 'human'; valid partner kinds: spring, follower",
        ),
        (
            ["scenario=carry_lead", "scenario.partner.stiffness=-5"],
            "scenario.partner.stiffness must be >= 0 [N/m], got -5.0",
        ),
        (
            ["scenario=carry_lead", "scenario.partner.admittance.damping=0"],
            "scenario.partner.admittance.damping must be > 0 [N s/m], got 0.0",
        ),
        (
            ["scenario=fig2_follower_hands", "scenario.partner.hands=[left_hand,left_foot]"],
            "unknown hand 'left_foot'; valid hands for scenario.partner.hands: left_hand, right_hand",
        ),
        (
            ["scenario=carry_lead", "scenario.partner.object.mass=25"],
            "scenario.partner.object.mass = 25.0 kg: the robot holds a table of at most 10 kg (and more than 0)",
        ),
        (
            ["scenario=carry_lead", "plant=lipm"],
            "scenario.partner.object (a carried table) needs hands: plant=lipm has none "
            "(valid there: partner.object.kind null; or plant=mujoco)",
        ),
        (
            ["scenario=fig3_leader"],
            "a leader with scenario.wrench_variable needs a partner to apply its wrench on plant=mujoco (valid: "
            "scenario.partner.kind spring or follower, e.g. scenario=fig3_leader_hands; or wrench_variable null)",
        ),
        (
            ["scenario=carry_lead", "scenario.partner.object.kind=sofa"],
            "unknown carried object kind 'sofa'; valid carried object kinds: table",
        ),
    ],
)
def test_partner_mistake_is_one_line_exit_2(tmp_path, args, message):
    proc = cowalk(*args, f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr == f"cowalk: error: {message}\n"
    assert "Traceback" not in proc.stdout + proc.stderr


def test_connect_constraints_hold_the_table_at_the_hands():
    table = TableSpec()
    world = World(extend=lambda spec, data: add_table(spec, data, table))
    m = world.model
    assert m.neq == 2 and all(int(t) == int(mujoco.mjtEq.mjEQ_CONNECT) for t in m.eq_type)
    for hand in ("left_hand", "right_hand"):
        assert world.site_position(f"table_{hand}") == pytest.approx(world.site_position(hand), abs=1e-9)
