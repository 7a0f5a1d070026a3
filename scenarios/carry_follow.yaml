# Carrying a table together, the partner leading (plant=mujoco): a 5 kg, 1.2 m table held by both robot hands
# (soft connect constraints) and, at its far end, by a partner whose grip goes 1.5 m forward in 10 s from 1 s
# (spring-damper 200 N/m, 60 N s/m; sideways 20 N/m, 10 N s/m; it holds up half the table's weight). The robot
# is a damping-only follower (b = 100 N s/m, m = 10 kg: with m = 1 kg it answered the table's inertia and its
# partner's spring by running ahead, 0.5 m/s, and fell) reading the table's force from its wrist sensors.
# carry_follow_baseline: the same with the standard WPG blind to the wrench, walking at c'_ref = f / b.
name: carry_follow
duration: 14.0
formulation: follower
command:
  velocity: [0.0, 0.0, 0.0]
wrenches: []
seed: 0
impedance:
  stiffness: 0.0
  damping: 100.0
  mass: 10.0
partner:
  kind: spring
  stiffness: 200.0
  damping: 60.0
  lateral_stiffness: 20.0
  lateral_damping: 10.0
  path: {waypoints: [[0.0, 0.0], [1.5, 0.0]], duration: 10.0, start: 1.0}
  object: {kind: table, mass: 5.0, length: 1.2, width: 0.6}
prediction: partner
