# Fig. 3 with hands (plant=mujoco): the leader of fig3_leader (1 m in 10 s, wrench bounds +-20 N, +-20 N m,
# beta = 3) with a following partner holding both hands (it yields at 1 m/s per 10 N, its grip 3000 N/m,
# 100 N s/m stiff); the hands realise the wrench reference (wholebody/hands.py).
# delta (the wrench weight) is 0.15 and the wrench's change is weighed (weights.wrench_rate, wpg.terms.WrenchRate,
# an addition to the paper). Measured (fig3-quality branch): with the paper's delta = 0.01 the reference jumps
# toward its bounds and the robot falls, with or without the rate term (rate 0.1-1: no fall but 61-133 % of the
# no-wrench sway); a lateral force is hardly realised against a partner that yields (the hands' admittance
# gets b_a / (b_a + b_h) = 1/7 of it), so the sway comes mostly from n^x (opposite vertical hand forces) and a
# smaller delta costs wrench tracking. A 1000 N/m grip needs +-3-5 cm of opposite vertical hand offsets for
# n^x ~ 10 N m, where the IK's right wrist roll chatters (alternating joint targets at the control rate);
# at 3000 N/m it does not. On plant=lipm the following partner is the ideal one (no force of its own).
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
  wrench: 0.15
  wrench_rate: 0.05
partner:
  kind: follower
  stiffness: 3000.0
  damping: 100.0
  admittance: {damping: 10.0, stiffness: 0.0}
