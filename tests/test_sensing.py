"""Issue 12: F/T readings averaged over the control period, soles that hold, the sensor channel (noise, delay),
the metrics' frame, and the realistic preset."""

from __future__ import annotations

import numpy as np
import pytest

from sim.config import compose_run
from sim.errors import SimError
from sim.loop import Loop
from sim.metrics import run_metrics, stance_slip
from sim.plant import Rows, make_plant
from sim.sensing import SensorChannel, SensorNoise
from sim.world import World
from sim.wrenches import WrenchEvent, WrenchSchedule

G = 9.81


# ---- the world's F/T readings ----------------------------------------------------------------------------
@pytest.mark.parametrize("pushed", [False, True])
def test_ft_readings_are_the_mean_over_the_steps_of_a_call(pushed):
    """sensor_readings after step(5): the F/T sensors' mean over the five steps, the IMU of the last one."""
    events = [WrenchEvent("left_hand", [5.0, 0.0, -10.0], start=0.0, ramp=0.0)] if pushed else []
    world = World(schedule=WrenchSchedule(events))
    world.step(37)  # off the keyframe: the readings change from step to step
    ref = World(schedule=WrenchSchedule(events))  # the same, stepped one step at a time
    ref.step(37)
    readings = []
    for _ in range(5):
        ref.step(1)
        readings.append(ref.data.sensordata.copy())
    world.step(5)
    ft = world._ft_adr
    np.testing.assert_allclose(world.sensor_readings[ft], np.mean(readings, axis=0)[ft], rtol=0, atol=1e-9)
    rest = np.ones(world.model.nsensordata, dtype=bool)
    rest[ft] = False
    np.testing.assert_array_equal(world.sensor_readings[rest], readings[-1][rest])
    assert np.ptp([r[ft] for r in readings], axis=0).max() > 1e-3  # the readings did change within the call
    s = world.read_sensors()
    np.testing.assert_array_equal(s.left_sole_force, world.sensor_readings[ft][:3])


def _pushed_stand(solref=None, solimp=None) -> World:
    """Standing under 130 N forward at the CoM and the couple that keeps the ZMP still (n^y = -c^z f):
    |f_t| / f_z = 0.34, Fig. 1a's stance load, but inside the soles."""
    force = 130.0
    w = World(schedule=WrenchSchedule([WrenchEvent("com", [force, 0, 0], [0, -0.72 * force, 0], start=0.0, ramp=0.5)]))
    soles = w.model.geom_priority == 1
    if solref is not None:
        w.model.geom_solref[soles], w.model.geom_solimp[soles] = solref, solimp
    return w


def test_a_loaded_sole_does_not_creep_inside_its_friction_cone():
    """Measured: 0.22 mm in 2 s with the model's sole contact; 2.9 mm (1.4 mm/s) with the former
    solref 0.005 / solimp 0.95 (and 2-3 mm/s in Fig. 1a's stance phases)."""
    slides = []
    for params in [(None, None), ((0.005, 1.0), (0.95, 0.99, 0.001, 0.5, 2.0))]:
        w = _pushed_stand(*params)
        w.step(1000)
        start = w.site_position("left_sole")[:2]
        w.step(2000)
        assert w.fall_cause() is None
        slides.append(np.linalg.norm(w.site_position("left_sole")[:2] - start))
    assert slides[0] < 0.5e-3
    assert slides[1] > 2e-3  # the test can fail: the former contact does creep


def test_averaged_sole_readings_carry_the_push_and_the_weight():
    """Over 2 s of control-rate readings (5 ms means) the soles carry exactly -f and the weight above the plates."""
    w = _pushed_stand()
    w.step(1000)
    total = []
    for _ in range(400):
        w.step(5)
        s = w.read_sensors()
        total.append(-(s.left_sole_force + s.right_sole_force))  # soles flat: site frame = world frame
    plates = 2 * 0.01
    np.testing.assert_allclose(np.mean(total, axis=0), [-130.0, 0.0, (w.mass - plates) * G], rtol=0, atol=0.1)


# ---- the sensor channel ----------------------------------------------------------------------------------
def _channel(noise: SensorNoise, delay: int, seed: int = 0) -> tuple[World, SensorChannel]:
    world = World()
    channel = SensorChannel(world, noise, delay, seed)
    channel.reset()
    return world, channel


def test_delayed_readings_are_those_of_delay_steps_before():
    world, channel = _channel(SensorNoise(), delay=2)
    truth = []
    for k in range(6):
        world.step(5)
        truth.append((world.read_sensors().copy(), world.sensor_readings.copy()))
        for _ in range(2):  # a second read before the next step: the same reading, the delay line unmoved
            sensors, vector = channel.read()
            if k >= 2:
                np.testing.assert_array_equal(sensors.buffer, truth[k - 2][0].buffer)
                np.testing.assert_array_equal(vector, truth[k - 2][1])
                assert sensors.time == pytest.approx(world.time - 0.010)


def test_noise_has_its_deviation_and_the_seed_fixes_it():
    noise = SensorNoise(encoder=1e-3, sole_force=2.0, orientation=0.01)
    draws = []
    for seed in (3, 3, 4):
        world, channel = _channel(noise, delay=0, seed=seed)
        q, f, tilt = [], [], []
        for _ in range(400):
            world.step(1)
            sensors, vector = channel.read()
            q.append(sensors.q - world.read_sensors().q)
            f.append(vector[world._ft_adr][:3] - world.sensor_readings[world._ft_adr][:3])
            tilt.append(2.0 * np.linalg.norm(sensors.quat[1:]))  # the IMU is upright here: angle from identity
        draws.append(np.array(q))
        assert np.std(q) == pytest.approx(1e-3, rel=0.1)
        assert np.std(f) == pytest.approx(2.0, rel=0.1)
        assert np.sqrt(np.mean(np.square(tilt))) == pytest.approx(0.01 * np.sqrt(3), rel=0.15)
    np.testing.assert_array_equal(draws[0], draws[1])
    assert not np.array_equal(draws[0], draws[2])


@pytest.mark.parametrize(
    "options, message",
    [
        ({"sole_force": -1}, "plant.noise.sole_force must be a standard deviation >= 0, got -1.0"),
        (
            {"gyroscope": 1},
            "unknown plant.noise entry 'gyroscope'; valid: encoder, encoder_velocity, gyro, accelerometer, "
            "orientation, sole_force, sole_torque, wrist_force, wrist_torque",
        ),
    ],
)
def test_bad_noise_names_the_valid_entries(options, message):
    with pytest.raises(SimError) as err:
        SensorNoise.from_options(options)
    assert str(err.value) == message


# ---- the metrics' frame ----------------------------------------------------------------------------------
def test_stance_slip_sums_the_single_support_slides_only():
    t = np.arange(12) * 0.005
    rows = Rows.zeros(t)
    rows.contact[:] = True
    rows.contact[0:4, 1] = False  # left alone: slides 1 mm
    rows.contact[6:10, 0] = False  # right alone: slides 2 mm, then back 0.5 mm
    rows.feet[1:, 0, 0] = 1e-3
    rows.feet[7:, 1, 1] = 2e-3
    rows.feet[9:, 1, 1] = 1.5e-3
    rows.feet[10:, 0, 0] = 5e-3  # in double support: not counted
    assert stance_slip(rows) == pytest.approx(1.5e-3)


def episode(*overrides: str, offset=None):
    run = compose_run(["plant=mujoco", "viz=none", *overrides])
    plant = make_plant(run)
    if offset is not None:  # an estimator that places the base `offset` [m] off, horizontally
        truth = plant.controller.base

        class OffsetBase:
            def estimate(self, joint_qpos, **kwargs):
                qpos, qvel = truth.estimate(joint_qpos, **kwargs)
                qpos[:2] += offset
                return qpos, qvel

        plant.controller.base = OffsetBase()
    ep = Loop(plant, run.wpg, run.scenario).run()
    return run, ep, run_metrics(run, ep, "mujoco")


def expected_lean(run) -> float:
    """Steady CoM - ZMP offset along x of eq. (6) [m]."""
    model, event = run.wpg.model, run.scenario.wrenches.events[0]
    return -(model.com_height * event.force[0] + event.torque[1]) / (model.mass * model.gravity - event.force[2])


def test_an_offset_estimator_leaves_the_metrics_unchanged():
    """The metrics are in the simulator's frame: a base estimate 3 cm / -2 cm off moves the controller's own ZMP
    by that much, not com_zmp_offset_m (with the ZMP in the estimator's frame it moved by the offset)."""
    offset = np.array([0.03, -0.02])
    _, ep0, m0 = episode("scenario=fig1a", "scenario.duration=6")
    _, ep1, m1 = episode("scenario=fig1a", "scenario.duration=6", offset=offset)
    assert not m0["fell"] and not m1["fell"]
    np.testing.assert_allclose(m1["com_zmp_offset_m"], m0["com_zmp_offset_m"], atol=3e-3)
    shift = np.nanmean(ep1.rows.zmp_estimated - ep1.rows.zmp_measured, axis=0)
    np.testing.assert_allclose(shift, offset, atol=1e-3)
    np.testing.assert_allclose(np.nanmean(ep0.rows.zmp_estimated - ep0.rows.zmp_measured, axis=0), 0.0, atol=1e-3)
    assert m1["estimator_drift_m"]["final"] == pytest.approx(np.linalg.norm(offset), abs=1e-9)
    assert m0["estimator_drift_m"] == {"final": 0.0, "max": 0.0}
    assert m1["max_zmp_violation_m"] < 1e-3


@pytest.mark.parametrize("name", ["fig1a", "fig1b"])
def test_the_lean_without_privileged_state_is_the_ground_truths(name):
    """10 s (the push is at full value from 4 s): with the kinematic estimator the lean is that of the
    ground-truth run within 5 mm and eq. (6)'s within 5 %; the ZMP stays on the soles, which do not creep."""
    run, _, truth = episode(f"scenario={name}", "scenario.duration=10")
    _, _, kinematic = episode(f"scenario={name}", "scenario.duration=10", "plant.estimator=kinematic")
    for m in (truth, kinematic):
        assert not m["fell"], m["fall_cause"]
        assert m["com_zmp_offset_m"][0] == pytest.approx(expected_lean(run), rel=0.05)
        assert m["max_zmp_violation_m"] < 1e-3
        assert m["stance_slip_m"] < 3e-3
    assert kinematic["com_zmp_offset_m"][0] == pytest.approx(truth["com_zmp_offset_m"][0], abs=5e-3)
    assert 0.0 < kinematic["estimator_drift_m"]["max"] < 0.03  # 1.2 / 2.1 cm (2.2 / 3.6 cm anchored on the plan)


# ---- the realistic preset --------------------------------------------------------------------------------
_TIMING = ("wpg_tick_ms", "ik_tick_ms", "real_time_factor")


def test_the_realistic_preset_is_one_episode_per_seed():
    runs = [
        episode("plant=mujoco_realistic", "scenario=walk_forward", "scenario.duration=3", f"scenario.seed={s}")
        for s in (5, 5, 6)
    ]
    same, again, other = ({k: v for k, v in m.items() if k not in _TIMING} for _, _, m in runs)
    assert not same["fell"]
    assert same == again
    np.testing.assert_array_equal(runs[0][1].rows.com, runs[1][1].rows.com)
    assert same["com_zmp_offset_m"] != other["com_zmp_offset_m"]


@pytest.mark.parametrize("name", ["fig1a", "fig1b"])
def test_the_realistic_robot_leans_as_eq6_says(name):
    """Noise, 5 ms sensing and actuation delays, a robot 1.1 kg heavier than its model: 10 s, no fall, the lean
    within 10 % of eq. (6) (measured over 20 s: README)."""
    run, _, m = episode("plant=mujoco_realistic", f"scenario={name}", "scenario.duration=10")
    assert not m["fell"], m["fall_cause"]
    assert m["com_zmp_offset_m"][0] == pytest.approx(expected_lean(run), rel=0.10)
    assert run.plant["estimator"] == "kinematic"


def test_the_realistic_robot_is_heavier_than_its_model():
    run = compose_run(["plant=mujoco_realistic", "viz=none"])
    plant = make_plant(run)
    assert plant.world.mass == pytest.approx(39.0 + 0.8 + 0.3)
    assert plant.controller.robot.mass == pytest.approx(39.0)
    assert run.wpg.model.mass == pytest.approx(39.0)
