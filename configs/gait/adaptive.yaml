# @package _global_
# Push recovery (issue 11): the adaptive gait with the settings chosen on MuJoCo (the thresholds they give on
# both plants, and how each was chosen: README "Push recovery: cowalk gait=adaptive").
# Not the default: the feedback and the margin move every recorded episode. Any key can still be overridden,
# e.g. cowalk gait=adaptive plant.state_feedback=0.1.
wpg:
  gait:
    adapt: true            # re-time and re-order (cross-over) the next steps when no plan of the timing in
                           # force ends capturable (sets the WPG's viability condition)
    retarget_against: 2    # a late move of the swing foot's target back against the swing counts twice in the
                           # retarget law: -x at 3.2 s lands 0.3 s later instead of 0.1 s, 35 -> 55 N
    retarget_torsion: 0.02 # [m] the soles' torsional friction (models/hrp4like): the law lands no step later
                           # while the yaw moment at the CoM exceeds what the stance sole holds in yaw (0.02 m
                           # m g = 7.7 N m): a push backward at a hand from 3.2 s, 30 -> 50 N
  feet:
    margin_x: 0.01         # [m] longitudinal ZMP margin (default 0.02): the ZMP may reach 10.2 cm from the
                           # sole's centre instead of 9.2 (MuJoCo, with the soles' torsional friction and the
                           # sole feedback: -x worst 85 -> 90 N by the scan, -x 90 N from 2.0 / 2.8 / 3.2 s fell
                           # at 3.0 / 4.1 / 4.9 s; the ideal plant's +x / -x 90 / 115 -> 95 / 120 N)
    margin_y: 0.01         # [m] lateral ZMP margin inside the sole (default 0.02): the ZMP may reach 5.5 cm
                           # from the sole's centre line instead of 4.5: +y / -y worst 40 / 35 -> 45 / 45 N
                           # (with the feedback 0.3; the ideal plant's 52.7 -> 58.6 N)
plant:
  state_feedback: 0.3      # share of the measured CoM error fed into the WPG's state (MuJoCo; default 0.1):
                           # the plan re-steps from where the pushed robot is, +x worst 55 -> 70 N. The ideal
                           # plant (plant=lipm) hands the WPG its exact state and ignores it.
