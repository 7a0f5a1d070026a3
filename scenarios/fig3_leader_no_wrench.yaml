# fig3_leader without the wrench variable (eq. 26 alone): the leader must balance by swaying its CoM.
name: fig3_leader_no_wrench
duration: 12.0
formulation: leader
command:
  velocity: [0.0, 0.0, 0.0]
wrenches: []
seed: 0
trajectory:
  waypoints: [[0.0, 0.0], [1.0, 0.0]]
  duration: 10.0
wrench_variable: null
weights:
  jerk: 3.0
