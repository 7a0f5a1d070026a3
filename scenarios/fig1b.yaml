# Fig. 1b: a -90 N m torque about y at the CoM, ramped in from 1 s to 4 s, while walking forwards at 0.1 m/s.
# Steady state: the CoM leads the ZMP by -n^y / (m g) = 90 / (39 * 9.81) = 0.235 m.
name: fig1b
duration: 20.0
formulation: standard
command:
  velocity: [0.1, 0.0, 0.0]
wrenches:
  - point: com
    force: [0.0, 0.0, 0.0]
    torque: [0.0, -90.0, 0.0]
    start: 1.0
    ramp: 3.0
    end: null
seed: 0
