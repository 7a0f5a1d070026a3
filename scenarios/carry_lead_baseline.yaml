# carry_lead with the baseline of earlier work: the standard WPG blind to the wrench (Herdt 2010) walking forward
# at 0.15 m/s (carry_lead's 1.5 m in 10 s) with the hands held in front of the torso, the partner following.
name: carry_lead_baseline
duration: 12.0
formulation: baseline
command:
  velocity: [0.15, 0.0, 0.0]
wrenches: []
seed: 0
partner:
  kind: follower
  stiffness: 1000.0
  damping: 100.0
  admittance: {damping: 10.0, stiffness: 0.0}
  object: {kind: table, mass: 5.0, length: 1.2, width: 0.6}
