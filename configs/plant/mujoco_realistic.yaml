# The robot as a real one would be: no privileged state, noisy and late sensors, late servos, a model slightly off.
# Figures and their sources: models/hrp4like/README.md ("A realistic robot"). Noise drawn from scenario.seed.
defaults:
  - mujoco
  - _self_

estimator: kinematic       # base pose from the stance sole, the encoders and the IMU
sensing_delay: 0.005       # [s] one control period between a reading and the controller using it
actuation_delay: 0.005     # [s] one control period between a joint target and the servo applying it
noise:                     # standard deviations of white Gaussian noise per component
  encoder: 2.0e-5          # [rad]
  encoder_velocity: 0.02   # [rad/s]
  gyro: 0.005              # [rad/s]
  accelerometer: 0.05      # [m/s^2]
  orientation: 0.002       # [rad], about each axis
  sole_force: 1.0          # [N]
  sole_torque: 0.05        # [N m]
  wrist_force: 0.3         # [N]
  wrist_torque: 0.02       # [N m]
model_error:               # what the simulated robot has more than the controller's model (and the WPG's 39 kg)
  - {body: torso_link, mass: 0.8, com: [0.01, 0.0, 0.0]}   # [kg], [m]: a heavier torso, its CoM 1 cm forward
  - {body: base_link, mass: 0.3, com: [0.0, 0.005, 0.0]}   # [kg], [m]: cables and battery in the pelvis
