"""The wrist sensors' wrench at the CoM computed for all sensors at once (HandWrenchEstimator.estimate) and for a
whole control period at once (estimate_many, the plant's rows): the same numbers, bit for bit, as the per-sensor
law (WrenchSensor.environment_wrench, then transport_wrench), on random configurations and readings."""

from __future__ import annotations

import numpy as np

from sim.assets import scene_path
from wholebody.estimation import HandWrenchEstimator, transport_wrench
from wholebody.model import RobotModel


def test_all_sensors_and_all_rows_at_once_give_the_per_sensor_numbers():
    robot = RobotModel(scene_path("hrp4like"))
    estimator = HandWrenchEstimator(robot)
    rng = np.random.default_rng(7)
    n, k = 200, len(estimator.sensors)
    rotations, positions, beyond = np.zeros((n, k, 9)), np.zeros((n, k, 3)), np.zeros((n, k, 3))
    readings, coms, expected = np.zeros((n, k, 6)), rng.normal(size=(n, 3)), np.zeros((n, 6))
    for i in range(n):
        q = robot.mj_model.qpos0 + 0.3 * rng.normal(size=robot.mj_model.nq)
        q[3:7] /= np.linalg.norm(q[3:7])
        robot.update(q)
        sensordata = 20.0 * rng.normal(size=robot.mj_model.nsensordata)
        force, torque = np.zeros(3), np.zeros(3)
        for j, sensor in enumerate(estimator.sensors):
            f, t, p = sensor.environment_wrench(sensordata)
            assert np.array_equal(estimator.environment_wrenches(sensordata)[0][j], f)
            assert np.array_equal(estimator.environment_forces(sensordata)[j], f)
            f, t = transport_wrench(f, t, p, coms[i])
            force += f
            torque += t
        expected[i] = *force, *torque
        w = estimator.estimate(sensordata, coms[i])
        assert np.array_equal(w.force, force) and np.array_equal(w.torque, torque)
        estimator.poses(rotations[i], positions[i], beyond[i])
        estimator.readings(sensordata, readings[i])
    assert np.array_equal(estimator.estimate_many(rotations, positions, beyond, readings, coms), expected)
