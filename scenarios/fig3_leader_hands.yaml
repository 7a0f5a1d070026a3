# Fig. 3 with hands (plant=mujoco): the leader of fig3_leader (1 m in 10 s, wrench bounds +-20 N, +-20 N m,
# beta = 3) with a following partner holding both hands (it yields at 1 m/s per 10 N, its grip 1000 N/m,
# 100 N s/m stiff); the hands realise the wrench reference (wholebody/hands.py). delta (the wrench weight) is
# raised to 1: with delta = 0.01 the reference jumps from bound to bound between ticks, faster than the hands
# can follow, and the robot falls. On plant=lipm the following partner is the ideal one (no force of its own).
name: fig3_leader_hands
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
  wrench: 1.0
partner:
  kind: follower
  stiffness: 1000.0
  damping: 100.0
  admittance: {damping: 10.0, stiffness: 0.0}
