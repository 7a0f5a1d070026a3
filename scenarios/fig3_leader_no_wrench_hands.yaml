# fig3_leader_hands without the wrench variable (eq. 26 alone): the leader balances by swaying its CoM; the
# following partner holds its hands all the same.
name: fig3_leader_no_wrench_hands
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
  wrench: 1.0
partner:
  kind: follower
  stiffness: 3000.0
  damping: 100.0
  admittance: {damping: 10.0, stiffness: 0.0}
