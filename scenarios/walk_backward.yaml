name: walk_backward
duration: 20.0
formulation: standard
command:
  velocity: [-0.1, 0.0, 0.0]
wrenches: []
seed: 0
