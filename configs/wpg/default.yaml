# Walking pattern generator (wpg.mpc.WpgConfig); wpg03's defaults (shared/design/PARAMETERS.md).
period: 0.1          # T [s]
horizon: 16          # N [samples]
solver: daqp         # daqp | proxsuite (wpg.mpc.WpgConfig default)
prediction: constant # constant | linear | none
gait:
  first_ds: 0.3        # [s]
  single_support: 0.7  # [s]
  double_support: 0.1  # [s]
  first_swing: right   # left | right
  steps: null          # null = walk on
feet:
  sole_half_length: 0.112  # [m]
  sole_half_width: 0.065   # [m]
  margin_x: 0.02           # [m]
  margin_y: 0.02           # [m]
  step_x_max: 0.2          # [m]
  lateral_min: 0.17        # [m]
  lateral_max: 0.40        # [m] (sideways at 0.1 m/s needs 0.17 + 0.16)
  step_yaw_max: 0.4        # [rad]
weights:
  alpha: 1.0           # CoM velocity tracking
  beta: 1.0e-6         # CoM jerk
  gamma: 1.0           # ZMP centring (wpg03: 50; with the windowed velocity term, 50 widens the first steps to 0.4 m)
  delta: 0.01          # wrench magnitude (leader)
  velocity_window: 16  # samples averaged by the velocity term
