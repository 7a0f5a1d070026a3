# Fig. 2 with hands (plant=mujoco): the critically damped follower (k = 50 N/m, m = 1 kg, b = 14.1 N s/m) led by
# a partner holding both hands, whose grip goes 0.4 m forward in 4 s from 1 s and holds (spring-damper 200 N/m,
# 60 N s/m; sideways it yields: 20 N/m, 10 N s/m). The follower reads the force from the wrist sensors; the
# wrench is predicted as the partner's spring (wpg.prediction partner): with the force held constant over the
# horizon the robot and the partner's spring oscillate and it falls. Equilibrium: 50 x = 200 (0.4 - x), x = 0.32 m.
name: fig2_follower_hands
duration: 12.0
formulation: follower
command:
  velocity: [0.0, 0.0, 0.0]
wrenches: []
seed: 0
impedance:
  stiffness: 50.0
  damping: null
  mass: 1.0
partner:
  kind: spring
  stiffness: 200.0
  damping: 60.0
  lateral_stiffness: 20.0
  lateral_damping: 10.0
  path: {waypoints: [[0.0, 0.0], [0.4, 0.0]], duration: 4.0, start: 1.0}
prediction: partner
