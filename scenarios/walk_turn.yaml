name: walk_turn
duration: 20.0
formulation: standard
command:
  velocity: [0.1, 0.0, 0.2]
wrenches: []
seed: 0
