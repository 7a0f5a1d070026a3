# Carrying a table together, the robot leading (plant=mujoco): the table of carry_follow, the robot a leader
# (eq. 30) going 1.5 m forward in 10 s, its wrench a QP variable (+-20 N, no torque: the table's own weight
# already loads n^y), the partner at the far end following (it yields at 1 m/s per 10 N, grip 1000 N/m,
# 100 N s/m). carry_lead_baseline: the standard WPG blind to the wrench, walking at the trajectory's speed.
name: carry_lead
duration: 12.0
formulation: leader
command:
  velocity: [0.0, 0.0, 0.0]
wrenches: []
seed: 0
trajectory:
  waypoints: [[0.0, 0.0], [1.5, 0.0]]
  duration: 10.0
wrench_variable:
  force: 20.0
  torque: 0.0
weights:
  jerk: 3.0
  wrench: 1.0
partner:
  kind: follower
  stiffness: 1000.0
  damping: 100.0
  admittance: {damping: 10.0, stiffness: 0.0}
  object: {kind: table, mass: 5.0, length: 1.2, width: 0.6}
