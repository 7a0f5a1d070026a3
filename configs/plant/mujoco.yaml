# The HRP-4-like robot in MuJoCo, whole-body IK at sim.control_dt (sim/mujoco_plant.py).
name: mujoco
estimator: ground_truth  # base pose: ground_truth (privileged, explicit) | kinematic (stance sole + IMU)
known_wrench: true       # pushes at the CoM reach the WPG from their schedule (no sensor sees them)
contact_force: 5.0       # [N]: a sole carrying more counts as on the ground (measured ZMP, metrics)
state_feedback: 0.1      # WPG state = plan + k (measured - plan), CoM position and velocity: lets the WPG re-step
swing_height: 0.05       # [m]
sag_gain: 5.0            # [1/s] integral action on each servo's tracking error (its sag under load); 0 = off
stabilizer:              # CoM-ZMP feedback (wholebody/stabilizer.py)
  enabled: true
  k_zmp: 2.0             # [1/s]
  k_com: 5.0             # [1/s], > k_zmp
  zmp_cutoff: 20.0       # [Hz]
  max_offset: 0.05       # [m]
noise: {}                # std of white sensor noise (sim/sensing.py SensorNoise: encoder [rad], sole_force [N], ...)
sensing_delay: 0.0       # [s], a whole multiple of sim.control_dt: readings reach the controller that late
actuation_delay: 0.0     # [s], a whole multiple of sim.control_dt: joint targets reach the servos that late
model_error: []          # [{body, mass [kg], com [m]}]: what the simulated robot has more than the model file
