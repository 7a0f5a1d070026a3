"""Headless closed-loop episodes on MuJoCo: the walks, Fig. 1a / 1b and their baselines (ISSUE 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.config import compose_run
from sim.loop import Loop
from sim.metrics import run_metrics
from sim.plant import make_plant


def episode(*overrides: str):
    run = compose_run(["plant=mujoco", "viz=none", *overrides])
    ep = Loop(make_plant(run), run.wpg, run.scenario).run()
    metrics = run_metrics(run, ep, "mujoco")
    return run, ep, metrics


def heading_frame_velocity(run, rows) -> np.ndarray:
    """Mean CoM velocity over the second half, in the frame of the commanded heading (yaw rate * t)."""
    second = rows.t >= rows.t[-1] / 2
    yaw = run.scenario.command[2] * rows.t[second]
    v = rows.com_velocity[second]
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1]], axis=1).mean(axis=0)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["walk_forward", "walk_backward", "walk_lateral", "walk_turn"])
def test_walks_track_the_command_without_falling(name):
    run, ep, m = episode(f"scenario={name}")
    assert not m["fell"], m["fall_cause"]
    assert m["duration_s"] == pytest.approx(20.0)
    command = np.array(run.scenario.command[:2])
    mean = heading_frame_velocity(run, ep.rows)
    assert np.linalg.norm(mean - command) <= 0.1 * np.linalg.norm(command), mean
    assert m["max_zmp_violation_m"] <= 0.005
    assert m["qp_failures"] == 0


def expected_lean(run) -> float:
    """Steady CoM - ZMP offset along x of eq. (6) for the scenario's push at the CoM [m]."""
    model = run.wpg.model
    event = run.scenario.wrenches.events[0]
    load = model.mass * model.gravity - event.force[2]
    return -(model.com_height * event.force[0] + event.torque[1]) / load


def test_fig1a_leans_back_against_150_n_while_walking_backwards():
    run, ep, m = episode("scenario=fig1a")
    assert not m["fell"], m["fall_cause"]
    expected = expected_lean(run)  # -0.282 m at 39 kg, c^z = 0.72 m
    assert expected == pytest.approx(-0.282, abs=1e-3)
    assert m["com_zmp_offset_m"][0] == pytest.approx(expected, rel=0.10)
    assert m["mean_com_velocity"][0] < -0.05  # it still walks backwards


def test_fig1b_leans_forward_against_minus_90_n_m_while_walking_forwards():
    run, ep, m = episode("scenario=fig1b")
    assert not m["fell"], m["fall_cause"]
    expected = expected_lean(run)  # +0.235 m: the CoM leads the ZMP
    assert expected == pytest.approx(0.235, abs=1e-3)
    assert m["com_zmp_offset_m"][0] == pytest.approx(expected, rel=0.10)
    assert m["mean_com_velocity"][0] == pytest.approx(0.1, rel=0.1)


def test_fig1b_falls_without_the_servo_sag_integral():
    """The couple on the pelvis loads the stance hip and knee; without the integral their sag shifts the
    posture from step to step (measured: a fall at ~4.5 s)."""
    _, _, m = episode("scenario=fig1b", "plant.sag_gain=0", "scenario.duration=8")
    assert m["fell"]


@pytest.mark.parametrize("name, standard_survives", [("fig1a_baseline", True), ("fig1b_baseline", False)])
def test_baselines_fall_while_the_push_ramps_in(name, standard_survives):
    run, ep, m = episode(f"scenario={name}")
    event = run.scenario.wrenches.events[0]
    assert m["fell"]
    # The push ramps from 1 s to 4 s: the baseline, which plans as if there were none, is down before
    # it reaches full strength (measured: 3.0 s and 3.1 s, i.e. at 2/3 of 150 N and of 90 N m).
    assert event.start < m["fall_time_s"] < event.start + event.ramp
    if standard_survives:
        _, _, standard = episode(f"scenario={name.removesuffix('_baseline')}", "scenario.duration=6")
        assert not standard["fell"]
    assert math.isfinite(m["fall_time_s"])


def test_walk_forward_without_privileged_data():
    """The base pose from the stance sole and the IMU (plant.estimator=kinematic), no ground truth."""
    run, ep, m = episode("scenario=walk_forward", "plant.estimator=kinematic", "scenario.duration=10")
    assert not m["fell"], m["fall_cause"]
    assert m["mean_com_velocity"][0] == pytest.approx(0.2, rel=0.1)
    # the base hangs from the loaded sole, continuously: 0.9 mm at most (9.7 mm from the plan's footprints)
    assert m["estimator_drift_m"]["max"] < 3e-3


@pytest.mark.parametrize(
    "override, message",
    [
        (
            "+plant.stabiliser=3",
            "unknown plant option 'stabiliser'; valid for plant mujoco: name, estimator, "
            "known_wrench, state_feedback, swing_height, contact_force, stabilizer, ik_weights, sag_gain, noise, "
            "sensing_delay, actuation_delay, model_error, hands",
        ),
        ("plant.stabilizer.k_zmp=9", "stabilizer.k_com = 5 must exceed k_zmp = 9 (stability condition)"),
        ("plant.estimator=magic", "unknown base estimator 'magic'; valid: ground_truth, kinematic"),
        ("plant.state_feedback=2", "plant.state_feedback must be in [0, 1], got 2"),
        ("plant.sag_gain=-1", "plant.sag_gain must be >= 0 [1/s], got -1"),
        (
            "plant.actuation_delay=0.003",
            "plant.actuation_delay = 0.003 s must be a whole multiple (>= 0) of sim.control_dt = 0.005 s",
        ),
        (
            "plant.model_error=[{body:torso_link,mass:-20}]",
            "body 'torso_link': mass 8.68 kg + -20 kg must stay > 0",
        ),
        (
            "plant.model_error=[{body:torso_link,com:[0,1]}]",
            "body 'torso_link': the CoM offset must be 3 finite numbers [m], got [0, 1]",
        ),
        (
            "plant.model_error=[{mass:1}]",
            "plant.model_error entries take body, mass [kg], com [m]; got ['mass']",
        ),
    ],
)
def test_bad_plant_options_name_the_valid_ones(override, message):
    from sim.errors import SimError

    run = compose_run(["plant=mujoco", "viz=none", override])
    with pytest.raises(SimError) as err:
        make_plant(run)
    assert str(err.value) == message


def test_sole_sensors_at_other_sites_than_the_soles_are_refused(monkeypatch):
    """The true ZMP and soles are logged at the sole sensors' sites: sensors swapped (right, left) would log each
    foot as the other, so the plant refuses them in one line."""
    from sim.errors import SimError
    from wholebody.estimation import ZmpEstimator

    run = compose_run(["plant=mujoco", "viz=none"])
    ids = make_plant(run).controller.zmp_estimator.sites
    monkeypatch.setattr(ZmpEstimator, "sites", property(lambda self: self._sites.tolist()[::-1]))
    with pytest.raises(SimError) as err:
        make_plant(run)
    assert str(err.value) == (
        f"the sole force sensors must sit at the sites ['left_sole', 'right_sole'] (ids {ids} in the simulator), "
        f"got site ids {ids[::-1]}"
    )


def test_a_row_holds_the_state_and_the_plan_at_its_time():
    """Rows of a MuJoCo period: the state after each control step, at t0 + dt .. t1, with the plan sampled at
    the same times; the last row is the simulator's state at t1."""
    run = compose_run(["plant=mujoco", "scenario=fig1a"])
    plant = make_plant(run)
    from wpg.mpc import WalkingPatternGenerator

    first = plant.start()
    wpg = WalkingPatternGenerator(run.wpg, run.scenario.formulation, feet=first.feet)
    plan = wpg.tick(0.0, first.com_state, first.wrench, run.scenario.command)
    rows = plant.run(plan, 0.0, 0.1)
    np.testing.assert_allclose(rows.t, 0.005 * np.arange(1, 21), atol=1e-12)
    states, zmps = plan.sample_many(rows.t)
    np.testing.assert_allclose(rows.com_planned, states[:, :, 0], atol=1e-15)
    np.testing.assert_allclose(rows.zmp_planned, zmps, atol=1e-15)
    com, velocity = plant.world.com_state()
    np.testing.assert_array_equal(rows.com[-1], com)
    np.testing.assert_array_equal(rows.com_velocity[-1], velocity[:2])
    np.testing.assert_allclose(rows.wrench[-1], plant.world.scheduled_wrench_at_com(0.1), atol=1e-12)


def test_a_finite_gait_stops_and_stands_on_the_robot():
    """walk_forward with gait.steps = 9 on MuJoCo: nine steps, then standing (it fell at 11.5 s when the
    velocity reference stayed on after the last landing)."""
    run, ep, m = episode("scenario=walk_forward", "scenario.duration=12", "wpg.gait.steps=9")
    assert not m["fell"], m["fall_cause"]
    assert m["steps"] == 9 and m["qp_failures"] == 0
    last = ep.rows.t >= 11.0
    assert np.abs(ep.rows.com_velocity[last]).max() < 0.02
