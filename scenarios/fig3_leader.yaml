# Fig. 3: a leader (eq. 30) tracking a B-spline 1 m forward in 10 s, the wrench a QP variable bounded to
# +-20 N and +-20 N m (eq. 28). beta (the jerk weight) is raised so the robot balances with the wrench instead of
# swaying its CoM: compare com_lateral_sway_m with fig3_leader_no_wrench.
name: fig3_leader
duration: 12.0
formulation: leader
command:
  velocity: [0.0, 0.0, 0.0]
wrenches: []
seed: 0
trajectory:
  waypoints: [[0.0, 0.0], [1.0, 0.0]]
  duration: 10.0
wrench_variable:
  force: 20.0
  torque: 20.0
weights:
  jerk: 3.0
