"""What the controller reads from the robot's sensors: the world's readings with noise, some control steps late.

:class:`SensorNoise` holds the standard deviations of white Gaussian noise per kind of sensor (the HRP-4-like
figures and their sources are in models/hrp4like/README.md); :class:`SensorChannel` adds that noise to every
control step's reading, drawn from a generator seeded by the scenario's seed, and hands the controller the reading
of ``delay`` control steps before. Without noise and delay it passes the world's readings through unchanged.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, fields

import mujoco
import numpy as np

from .errors import SimError
from .world import Sensors, World


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of white Gaussian noise on each reading (0 = exact), per component.

    Attributes:
        encoder: joint position [rad].
        encoder_velocity: joint velocity [rad/s].
        gyro: IMU angular velocity [rad/s].
        accelerometer: IMU proper acceleration [m/s^2].
        orientation: IMU orientation, a small rotation about each axis [rad].
        sole_force, sole_torque: ankle F/T sensors [N], [N m].
        wrist_force, wrist_torque: wrist F/T sensors [N], [N m].
    """

    encoder: float = 0.0
    encoder_velocity: float = 0.0
    gyro: float = 0.0
    accelerometer: float = 0.0
    orientation: float = 0.0
    sole_force: float = 0.0
    sole_torque: float = 0.0
    wrist_force: float = 0.0
    wrist_torque: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value >= 0.0):
                raise SimError(f"plant.noise.{f.name} must be a standard deviation >= 0, got {value!r}")

    @classmethod
    def from_options(cls, options: dict | None) -> SensorNoise:
        """From the ``plant.noise`` mapping; an unknown name is refused, naming the valid ones."""
        options = dict(options or {})
        valid = [f.name for f in fields(cls)]
        unknown = sorted(set(options) - set(valid))
        if unknown:
            raise SimError(f"unknown plant.noise entry '{unknown[0]}'; valid: {', '.join(valid)}")
        return cls(**{k: float(v) for k, v in options.items()})

    @property
    def silent(self) -> bool:
        """True when every deviation is zero."""
        return not any(getattr(self, f.name) for f in fields(self))

    def deviations(self, nu: int) -> np.ndarray:
        """Per-entry deviations of a :class:`sim.world.Sensors` buffer (q, dq, gyro, acc, quat, F/T sensors); the
        quaternion's entries are zero (its noise is a rotation, see :meth:`SensorChannel.read`)."""
        ft = [self.sole_force, self.sole_torque] * 2 + [self.wrist_force, self.wrist_torque] * 2
        return np.concatenate(
            [
                np.full(nu, self.encoder),
                np.full(nu, self.encoder_velocity),
                np.full(3, self.gyro),
                np.full(3, self.accelerometer),
                np.zeros(4),
                np.repeat(ft, 3),
            ]
        )


class SensorChannel:
    """The controller's view of a :class:`sim.world.World`'s sensors: noisy, ``delay`` control steps late.

    Args:
        world: the simulated robot.
        noise: the noise of each sensor.
        delay: sensing delay in control steps (>= 0): the reading handed out at step k was taken at step k - delay.
        seed: seed of the noise generator (the scenario's); :meth:`reset` restarts it.
    """

    def __init__(self, world: World, noise: SensorNoise, delay: int, seed: int) -> None:
        if delay < 0:
            raise SimError(f"sensing delay must be >= 0 control steps, got {delay}")
        self.world, self.noise, self.delay, self.seed = world, noise, int(delay), int(seed)
        self._sigma = noise.deviations(world.model.nu)
        self._quat = slice(2 * world.model.nu + 6, 2 * world.model.nu + 10)
        self._passthrough = noise.silent and self.delay == 0
        self._sensors = Sensors(world.model.nu)
        self._vector = world.sensor_readings.copy()
        self._queue: deque[Sensors] = deque()
        self._rng = np.random.default_rng(self.seed)
        self._last: tuple[float, Sensors] | None = None  # (world time, reading handed out)

    def reset(self) -> None:
        """Restart the noise generator and fill the delay line with the current (noisy) reading."""
        self._rng = np.random.default_rng(self.seed)
        self._queue.clear()
        self._last = None
        first = self._sample()
        self._queue.extend(first.copy() for _ in range(self.delay))

    def read(self) -> tuple[Sensors, np.ndarray]:
        """The reading the controller gets now: :class:`Sensors` and the same values as a sensor vector in the
        model's layout (what :mod:`wholebody.estimation` parses). Valid until the next call. One reading per
        control step: a second call before the world steps again hands out the same reading."""
        if self._passthrough:
            return self.world.read_sensors(self._sensors), self.world.sensor_readings
        if self._last is not None and self._last[0] == self.world.time:
            sensors = self._last[1]
        else:
            self._queue.append(self._sample())
            sensors = self._queue.popleft()
            self._last = (self.world.time, sensors)
        vector = self._vector
        vector[self.world._sensor_adr] = sensors.buffer[2 * self.world.model.nu :]
        return sensors, vector

    def _sample(self) -> Sensors:
        """This control step's reading with its noise (a new object)."""
        s = self.world.read_sensors()
        if self.noise.silent:
            return s
        s.buffer += self._sigma * self._rng.standard_normal(self._sigma.size)
        if self.noise.orientation > 0.0:  # the IMU's orientation: turned by a small random rotation
            turn = np.array([1.0, 0.0, 0.0, 0.0])
            mujoco.mju_quatIntegrate(turn, self.noise.orientation * self._rng.standard_normal(3), 1.0)
            quat = s.buffer[self._quat]
            mujoco.mju_mulQuat(quat, quat.copy(), turn)
        return s
