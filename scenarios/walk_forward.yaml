name: walk_forward
duration: 20.0
formulation: standard
command:
  velocity: [0.2, 0.0, 0.0]
wrenches: []
seed: 0
