# Fig. 2: a critically damped follower (eq. 22-24), k = 50 N/m, m = 1 kg, b = 2 sqrt(m k) = 14.1 N s/m, under a
# 20 N forward pull at the CoM ramped in over 2 s from 1 s and released from 6 s: the CoM goes to f / k = 0.4 m
# and back. metrics.json's impedance_rms_rel compares it with the analytic response of the impedance to the
# measured force. A spring partner can lead it instead (benchmarks/partner_prediction.py):
# 'scenario.wrenches=[]' scenario.partner.kind=spring [wpg.prediction=partner].
name: fig2_follower
duration: 12.0
formulation: follower
command:
  velocity: [0.0, 0.0, 0.0]
wrenches:
  - point: com
    force: [20.0, 0.0, 0.0]
    torque: [0.0, 0.0, 0.0]
    start: 1.0
    ramp: 2.0
    end: 6.0
seed: 0
impedance:
  stiffness: 50.0
  damping: null
  mass: 1.0
