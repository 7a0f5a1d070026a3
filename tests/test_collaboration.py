"""Collaboration on the ideal plant (sections IV-VI): the follower's impedance, the leader's trajectory and
wrench, the force switch, the spring partner, their metrics, the recording, and the user's mistakes."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from rerun.chunk import RrdReader
from test_cli import cowalk

from sim.config import ScenarioWeightsSection, compose_run
from sim.loop import Loop
from sim.metrics import impedance_response, run_metrics
from sim.partner import RELEASE_DELAY, RELEASE_RAMP, SpringPartnerSpec
from sim.plant import make_plant
from sim.recording import Recorder
from wpg.formulations import Impedance, Weights
from wpg.trajectory import ComTrajectory


def episode(*overrides: str, recorder=None):
    run = compose_run(["plant=lipm", *overrides])
    ep = Loop(make_plant(run), run.wpg, run.scenario, recorder).run()
    return run, ep, run_metrics(run, ep, "lipm")


# --------------------------------------------------------------------------------------------------
# The analytic response the follower is measured against.
def test_impedance_response_is_the_exact_solution():
    # m x'' + b x' + k x = f from rest under a step f: x = f/k (1 - (1 + w t) e^(-w t)) when critically damped.
    imp = Impedance(stiffness=50.0, mass=2.0)  # w = sqrt(k / m) = 5 rad/s, b = 2 sqrt(m k) = 20 N s/m
    t = np.arange(0.0, 3.0, 0.005)
    x, v = impedance_response(t, np.full((len(t), 1), 10.0), imp)
    w = 5.0
    assert np.max(np.abs(x[:, 0] - 0.2 * (1.0 - (1.0 + w * t) * np.exp(-w * t)))) < 1e-12
    assert np.max(np.abs(v[:, 0] - 0.2 * w * w * t * np.exp(-w * t))) < 1e-12
    # Damping only (k = 0): x' -> f / b, x grows without bound.
    x, v = impedance_response(t, np.full((len(t), 1), 10.0), Impedance(stiffness=0.0, damping=20.0))
    assert v[-1, 0] == pytest.approx(0.5, rel=1e-9) and x[-1, 0] == pytest.approx(0.5 * t[-1] - 0.5 / 20.0, rel=1e-6)


def test_scenario_weights_are_wpgs():
    assert [f.name for f in dataclasses.fields(ScenarioWeightsSection)] == [f.name for f in dataclasses.fields(Weights)]


# --------------------------------------------------------------------------------------------------
# The spring partner.
def test_spring_partner_pulls_toward_its_grip_then_lets_go():
    path = ComTrajectory([[0.0, 0.0], [0.4, 0.0]], 4.0, start_time=1.0)
    spec = SpringPartnerSpec(stiffness=200.0, damping=40.0, path=path, release=25.0)
    partner = spec.attach(np.array([0.1, -0.2]))  # the grip path starts at the CoM
    still = np.array([[0.1, 0.0, 0.0], [-0.2, 0.0, 0.0]])
    assert np.array_equal(partner.wrench(0.5, still), np.zeros(6))
    grip = partner.grip(3.0)
    assert grip[0, 0] == pytest.approx(0.1 + 0.2) and grip[1, 0] == pytest.approx(-0.2)  # half way, by symmetry
    moving = np.array([[0.25, 0.05, 0.0], [-0.21, 0.02, 0.0]])
    expected = 200.0 * (grip[:, 0] - moving[:, 0]) + 40.0 * (grip[:, 1] - moving[:, 1])
    assert partner.wrench(3.0, moving)[:2] == pytest.approx(expected, rel=1e-12)
    assert partner.release_time is None  # |f| = 12.6 N < 25 N
    far = np.array([[0.1, 0.0, 0.0], [-0.2, 0.0, 0.0]])  # 0.2 m behind the grip: 40 N + damping
    f0 = partner.wrench(3.0, far)
    assert np.hypot(*f0[:2]) > 25.0 and partner.release_time == pytest.approx(3.0 + RELEASE_DELAY)
    half_way = 3.0 + RELEASE_DELAY + RELEASE_RAMP / 2.0  # the pull has faded to a half
    g = partner.grip(half_way)
    assert partner.wrench(half_way, far)[:2] == pytest.approx(0.5 * (200.0 * (g[:, 0] - far[:, 0]) + 40.0 * g[:, 1]))
    assert np.array_equal(partner.wrench(3.0 + RELEASE_DELAY + RELEASE_RAMP + 1e-6, far), np.zeros(6))


def test_partner_aware_prediction_lowers_the_interaction_force():
    # fig2's follower led by the default spring partner: with the force predicted constant, the WPG keeps
    # answering the partner's lateral pull against its own sway, which the pull then opposes: the sway grows.
    force = {}
    for prediction in ("constant", "partner"):
        _, ep, m = episode(
            "scenario=fig2_follower",
            "scenario.wrenches=[]",
            "scenario.partner.kind=spring",
            "scenario.duration=8",
            f"wpg.prediction={prediction}",
        )
        assert not m["fell"] and m["com_displacement_m"][0] == pytest.approx(0.32, abs=0.01)  # 200 * 0.4 / 250
        force[prediction] = np.linalg.norm(ep.rows.wrench[:, :2], axis=1)
    assert force["partner"].max() < 0.6 * force["constant"].max()
    assert np.sqrt(np.mean(force["partner"] ** 2)) < 0.7 * np.sqrt(np.mean(force["constant"] ** 2))


# --------------------------------------------------------------------------------------------------
# Follower (eq. 22-24).
@pytest.fixture(scope="module")
def constant_push():
    return episode(
        "scenario=fig2_follower",
        "scenario.partner.kind=null",
        "scenario.duration=6",
        "scenario.wrenches=[{point:com,force:[10.0,0.0,0.0],start:0.5}]",
    )


def test_follower_settles_at_f_over_k(constant_push):
    run, ep, m = constant_push
    assert run.scenario.impedance.stiffness == 50.0
    rows = ep.rows
    last = rows.t >= rows.t[-1] - 2.0  # over the last 2 s (the feet keep stepping in place: y sways)
    assert np.max(np.abs(rows.com[last, 0] - rows.com[0, 0] - 10.0 / 50.0)) < 0.003
    assert m["com_displacement_m"][0] == pytest.approx(0.2, abs=0.003)
    assert m["trajectory_error_m"] is None and m["wrench_reference_max"] is None and m["switch_time_s"] is None


@pytest.fixture(scope="module")
def fig2(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fig2")
    proc = cowalk("plant=lipm", "scenario=fig2_follower", "viz=none", f"hydra.run.dir={tmp / 'run'}", cwd=tmp)
    assert proc.returncode == 0, proc.stderr
    return tmp / "run"


COLLABORATION_CONTRACT = {  # metrics.json key: allowed types (null where it does not apply)
    "com_displacement_m": list,
    "impedance_rms_rel": (float, type(None)),
    "trajectory_error_m": (dict, type(None)),
    "com_lateral_sway_m": (float, type(None)),
    "wrench_reference_max": (dict, type(None)),
    "switch_time_s": (float, type(None)),
}


def test_fig2_follower_tracks_its_impedance(fig2):
    m = json.loads((fig2 / "metrics.json").read_text())
    for key, types in COLLABORATION_CONTRACT.items():
        assert isinstance(m[key], types), (key, m[key])
    assert m["formulation"] == "follower" and not m["fell"]
    assert m["impedance_rms_rel"] <= 0.10
    assert abs(m["com_displacement_m"][0]) < 0.003  # pulled to f / k = 0.4 m, then released: back where it was
    assert {p.name for p in (fig2 / "plots").glob("*.png")} == {"com_zmp.png", "wrench.png", "collaboration.png"}


# --------------------------------------------------------------------------------------------------
# Leader (eq. 25-30).
@pytest.fixture(scope="module")
def fig3(tmp_path_factory):
    path = tmp_path_factory.mktemp("fig3") / "recording.rrd"
    recorder = Recorder(path, "file")
    out = episode("scenario=fig3_leader", recorder=recorder)
    recorder.close()
    return (*out, path)


@pytest.fixture(scope="module")
def fig3_no_wrench():
    return episode("scenario=fig3_leader_no_wrench")


def test_leader_tracks_its_trajectory(fig3, fig3_no_wrench):
    for _, ep, m, *_ in (fig3, fig3_no_wrench):
        assert not m["fell"] and m["qp_failures"] == 0
        rows = ep.rows
        assert rows.com_reference[-1] == pytest.approx(rows.com[0, :2] + [1.0, 0.0], abs=1e-9)
        assert abs(rows.com[-1, 0] - rows.com_reference[-1, 0]) <= 0.02  # 1 m forward in 10 s, then at rest
        assert m["impedance_rms_rel"] is None
    # With the wrench variable the lateral sway is small too, so the whole horizontal error ends within 2 cm.
    assert fig3[2]["trajectory_error_m"]["final"] <= 0.02


def test_wrench_variable_takes_the_sway(fig3, fig3_no_wrench):
    with_wrench, without = fig3[2]["com_lateral_sway_m"], fig3_no_wrench[2]["com_lateral_sway_m"]
    assert with_wrench <= 0.3 * without
    assert fig3_no_wrench[2]["wrench_reference_max"] is None


def test_wrench_reference_within_its_bounds(fig3):
    run, ep, m, _ = fig3
    bounds = run.scenario.wrench_bounds
    assert (bounds.force, bounds.torque) == (20.0, 20.0)
    assert 1.0 < m["wrench_reference_max"]["force"] <= bounds.force + 1e-6
    assert m["wrench_reference_max"]["torque"] <= bounds.torque + 1e-6
    # The ideal plant realises the reference: it is part of the applied wrench.
    rows = ep.rows
    assert np.isfinite(rows.wrench_reference).all()
    assert np.allclose(rows.wrench, rows.wrench_reference)


def test_recording_has_the_references(fig3):
    run, ep, _, path = fig3
    paths = set(RrdReader(path).store().schema().entity_paths())
    assert {
        "/wpg/com_reference",
        "/wpg/wrench_reference",
        "/plots/com_reference_x",
        "/plots/wrench_reference_fx",
    } <= paths
    counts: dict[str, int] = {}
    for chunk in RrdReader(path).stream():
        counts[chunk.entity_path] = counts.get(chunk.entity_path, 0) + 1
    assert counts["/wpg/com_reference"] <= 4 and counts["/wpg/wrench_reference"] <= 4  # batched


# --------------------------------------------------------------------------------------------------
# The switch (section VI).
@pytest.fixture(scope="module")
def fig5():
    return episode("scenario=fig5_switch")


def test_switch_follows_the_force(fig5):
    run, ep, m = fig5
    rows = ep.rows
    crossing = rows.t[np.argmax(np.linalg.norm(rows.wrench[:, :2], axis=1) > 25.0)]
    assert m["switch_time_s"] is not None
    assert crossing <= m["switch_time_s"] <= crossing + run.wpg.period + 1e-9
    # The planned CoM is continuous across it: no jump larger than a control step's motion elsewhere.
    i = int(np.searchsorted(rows.t, m["switch_time_s"]))
    steps = np.linalg.norm(np.diff(rows.com_planned, axis=0), axis=1)
    assert steps[i - 1] <= 1.5 * max(steps[i - 3 : i - 1].max(), 1e-6)
    # Then it goes back 0.2 m in 10 s.
    assert rows.com[-1, 0] - rows.com[i, 0] == pytest.approx(-0.2, abs=0.02)
    assert abs(rows.com[-1, 0] - rows.com_reference[-1, 0]) <= 0.02  # the feet keep stepping: y sways
    assert m["wrench_reference_max"]["torque"] <= 1e-6 and m["wrench_reference_max"]["force"] <= 20.0 + 1e-6
    assert not m["fell"]


# --------------------------------------------------------------------------------------------------
# The user's mistakes: one line, exit 2.
@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["scenario=fig2_follower", "scenario.impedance.stiffness=-1"],
            "scenario.impedance.stiffness must be a finite value >= 0, got -1.0",
        ),
        (
            ["scenario=fig5_switch", "scenario.impedance.damping=0", "scenario.impedance.mass=0"],
            "scenario.impedance: damping and stiffness are both zero; the CoM would not be held to anything "
            "(give impedance.damping > 0 or impedance.stiffness > 0)",
        ),
        (
            ["scenario=fig3_leader", "scenario.trajectory.waypoints=[[0,0],[1]]"],
            "scenario.trajectory.waypoints must be a list of finite [x, y] pairs [m], got [[0, 0], [1]]",
        ),
        (
            ["scenario=fig3_leader", "scenario.trajectory.waypoints=[[0,0]]"],
            "scenario.trajectory.waypoints needs at least 2 points for a spline, got 1",
        ),
        (
            ["scenario=fig3_leader", "scenario.trajectory.duration=0"],
            "scenario.trajectory.duration must be a finite duration > 0 [s], got 0.0",
        ),
        (
            ["scenario=fig3_leader", "scenario.wrench_variable.force=-5"],
            "scenario.wrench_variable.force must be a finite bound >= 0 (-bound <= component <= bound), got -5.0",
        ),
        (
            ["scenario=fig3_leader", "scenario.wrenches=[{point:com,force:[0,0,400]}]"],
            "scenario wrenches: upward force f^z = 400 N must stay below m g = 382.6 N (mass 39 kg): "
            "the feet would leave the ground",
        ),
        (
            ["scenario=fig2_follower", "scenario.partner.kind=human"],
            "unknown partner kind 'human'; valid partner kinds: spring, follower",
        ),
        (
            ["scenario=fig5_switch", "scenario.partner.damping=-1"],
            "scenario.partner.damping must be >= 0 [N s/m], got -1.0",
        ),
        (
            ["scenario.weights.beta=1"],
            "unknown key 'scenario.weights.beta'; valid keys in 'scenario.weights': velocity, jerk, zmp, wrench, "
            "velocity_window, wrench_rate",
        ),
        (["wpg.prediction=partner"], "wpg.prediction 'partner' needs a scenario.partner (kinds: spring, follower)"),
        (
            ["scenario=fig3_leader_no_wrench", "scenario.wrench_variable.force=5"],
            "an override reaches into a section the scenario sets to null (wrench_variable, switch, partner), which "
            "omegaconf cannot update; use a scenario where that section is set",
        ),
    ],
)
def test_collaboration_mistake_is_one_line_exit_2(tmp_path, args, message):
    plant = [] if "plant=mujoco" in args else ["plant=lipm"]
    proc = cowalk(*plant, *args, f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr == f"cowalk: error: {message}\n"
    assert "Traceback" not in proc.stdout + proc.stderr
