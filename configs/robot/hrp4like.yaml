# The point-mass figures the WPG uses, from models/hrp4like (README: 39.0 kg, CoM 0.720 m at `stand`).
name: hrp4like
mass: 39.0          # m [kg]
com_height: 0.72    # c^z [m]
gravity: 9.81       # g^z [m/s^2], MuJoCo's default
feet_width: 0.18    # lateral distance of the sole centres at `stand` [m]
