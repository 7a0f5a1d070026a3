# Rates [s]: the WPG period must be a whole multiple of control_dt, control_dt of physics_dt.
physics_dt: 0.001
control_dt: 0.005
