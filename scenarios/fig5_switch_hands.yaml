# Fig. 5 with hands (plant=mujoco): the damping-only follower (b = 100 N s/m) led by a partner holding both
# hands (200 N/m, 40 N s/m; sideways 20 N/m, 10 N s/m) whose grip goes 1 m forward in 4 s from 1 s; when the
# force the wrist sensors measure exceeds 25 N the robot leads, back 0.2 m in 10 s, forces within +-20 N and no
# torque, and the partner, whose pull passed 25 N too, follows (0.2 s later; it yields at 1 m/s per 10 N).
name: fig5_switch_hands
duration: 16.0
formulation: follower
command:
  velocity: [0.0, 0.0, 0.0]
wrenches: []
seed: 0
impedance:
  stiffness: 0.0
  damping: 100.0
  mass: 1.0
switch:
  force: 25.0
trajectory:
  waypoints: [[0.0, 0.0], [-0.2, 0.0]]
  duration: 10.0
wrench_variable:
  force: 20.0
  torque: 0.0
weights:
  wrench: 1.0
partner:
  kind: spring
  stiffness: 200.0
  damping: 40.0
  lateral_stiffness: 20.0
  lateral_damping: 10.0
  path: {waypoints: [[0.0, 0.0], [1.0, 0.0]], duration: 4.0, start: 1.0}
  release: 25.0
  admittance: {damping: 10.0, stiffness: 0.0}
