# Fig. 2: a critically damped follower (eq. 22-24), k = 50 N/m, m = 1 kg, b = 2 sqrt(m k) = 14.1 N s/m, led by a
# partner (a spring-damper at the CoM, sim/partner.py) whose grip moves 0.4 m forward over 4 s from 1 s.
# At rest the CoM sits where the two springs balance: k_p g / (k + k_p) = 200 * 0.4 / 250 = 0.32 m, with
# k * 0.32 = 16 N between them. metrics.json's impedance_rms_rel compares the CoM with the analytic response
# of the impedance to the measured force.
name: fig2_follower
duration: 10.0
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
  damping: 40.0
  path: {waypoints: [[0.0, 0.0], [0.4, 0.0]], duration: 4.0, start: 1.0}
