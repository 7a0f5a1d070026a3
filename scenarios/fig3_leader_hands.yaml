# Fig. 3 with hands (plant=mujoco): the leader of fig3_leader (1 m in 10 s, wrench bounds +-20 N, +-20 N m,
# beta = 3) with a following partner holding both hands (it yields at 1 m/s per 10 N, its grip 3000 N/m,
# 100 N s/m stiff); the hands realise the wrench reference (wholebody/hands.py). On plant=lipm the following
# partner is the ideal one (no force of its own).
# Measured on MuJoCo (sway against fig3_leader_no_wrench_hands, the same partner):
# - delta (the wrench weight) 0.15 and the wrench's change weighed 0.05 (weights.wrench_rate, wpg.terms.WrenchRate,
#   an addition to the paper): final error 2.28 cm, sway 38.8 %, wrench tracking 2.78 N. Without the rate term
#   3.01 N at 37.0 %; a smaller delta lowers the sway and raises the tracking error (0.1, rate 0.05: 34 %, 3.3 N).
# - The paper's delta = 0.01: no fall at this grip but 8.3 N of tracking error (sway 30 %); with a rate weight of
#   0.3-3 the sway grows to 60-97 %. With a 1000 N/m grip it falls (the reference at its bounds).
# - Why: a lateral force is hardly realised against a partner that yields (the hands' admittance gets
#   b_a / (b_a + b_h) = 1/7 of it), so the sway is taken mostly by n^x (opposite vertical hand forces against the
#   grip), and the tracking error is the f^y left unrealised. With a 1000 N/m grip, n^x ~ 10 N m needs +-3-5 cm of
#   opposite vertical hand offsets, where the IK's right wrist roll chatters (joint targets alternating at the
#   control rate, +-40 N at the wrists); at 3000 N/m it does not.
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
