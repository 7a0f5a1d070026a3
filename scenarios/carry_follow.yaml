# Carrying a table together, the partner leading (plant=mujoco): a 5 kg, 1.2 m table held by both robot hands
# (soft connect constraints) and, at its far end, by a partner whose grip goes 1.5 m forward in 10 s from 1 s
# (spring-damper 200 N/m, 60 N s/m; sideways 20 N/m, 10 N s/m; it holds up half the table's weight). The robot
# is a damping follower reading the table's force from its wrist sensors, b = 150 N s/m, m = 20 kg. Why: each
# landing foot touches down still moving forward (0.37 m/s mean, 3-7 s) and its friction knocks 0.11 m/s off the
# CoM (0.17 at worst); the table lags, and its inertia and the partner's damper read +20-30 N at the wrists for
# ~0.2 s. With b = 100, m = 10 (the admittance's corner b / (2 pi m) = 1.6 Hz, above the 1.25 Hz landing rate)
# the follower asked +0.2-0.3 m/s after each landing: the next step longer and faster (at wpg.feet.step_x_max),
# landing harder, until the CoM outran the feet (condim 4, or swing_height 0.055, or plant=mujoco_realistic: fell
# at 7-9 s). 1 / |b + i w m| at the landing rate: 1/217 with 150 / 20 against 1/127 (59 %); with the table's
# 5 kg and the partner's spring the following stays overdamped, zeta = (b + b_p) / (2 sqrt((m + m_t) k_p)) = 1.48
# (1.46 before; partner damper b_p = 60 N s/m, spring k_p = 200 N/m, table m_t = 5 kg); the partner now feels 42 N
# at its path's 0.28 m/s peak (the spring 0.21 m stretched). Measured
# (condim 4, 0.8-3 Hz band over 3-7 s): the wrist force's swing 11.7 -> 5.2 N RMS, the CoM speed's 0.061 -> 0.031
# m/s, the landing foot 0.37 -> 0.24 m/s. m = 1 kg had run ahead of the partner at 0.5 m/s and fallen.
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
  damping: 150.0
  mass: 20.0
partner:
  kind: spring
  stiffness: 200.0
  damping: 60.0
  lateral_stiffness: 20.0
  lateral_damping: 10.0
  path: {waypoints: [[0.0, 0.0], [1.5, 0.0]], duration: 10.0, start: 1.0}
  object: {kind: table, mass: 5.0, length: 1.2, width: 0.6}
prediction: partner
