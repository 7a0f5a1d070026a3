# Fig. 5 (section VI): a damping-only follower (k = 0) led by a spring partner pulling forward; when the
# measured horizontal force exceeds 25 N the robot becomes a leader and goes back 0.2 m in 10 s, its wrench
# bounded to +-20 N with no torque (the real robot's settings). The partner hands the lead over: once its pull
# exceeds 25 N it lets go (sim/partner.py, release).
name: fig5_switch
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
partner:
  kind: spring
  stiffness: 200.0
  damping: 40.0
  path: {waypoints: [[0.0, 0.0], [1.0, 0.0]], duration: 4.0, start: 1.0}
  release: 25.0
