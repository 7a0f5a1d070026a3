# carry_follow with the baseline of earlier work: the standard WPG blind to the wrench (Herdt 2010) following the
# partner through a damping controller giving the velocity reference, c'_ref = f / b (b = 150 N s/m, carry_follow's).
name: carry_follow_baseline
duration: 14.0
formulation: baseline
command:
  velocity: [0.0, 0.0, 0.0]
wrenches: []
seed: 0
damping_command: 150.0
partner:
  kind: spring
  stiffness: 200.0
  damping: 60.0
  lateral_stiffness: 20.0
  lateral_damping: 10.0
  path: {waypoints: [[0.0, 0.0], [1.5, 0.0]], duration: 10.0, start: 1.0}
  object: {kind: table, mass: 5.0, length: 1.2, width: 0.6}
