# Fig. 1a: a 150 N forward pull at the CoM, ramped in from 1 s to 4 s, while walking backwards at 0.1 m/s.
# Steady state: the CoM stays behind the ZMP by c^z f / (m g - f^z) = 0.72 * 150 / (39 * 9.81) = 0.282 m.
name: fig1a
duration: 20.0
formulation: standard
command:
  velocity: [-0.1, 0.0, 0.0]
wrenches:
  - point: com
    force: [150.0, 0.0, 0.0]
    torque: [0.0, 0.0, 0.0]
    start: 1.0
    ramp: 3.0
    end: null
seed: 0
