# cowalk root config. Groups: robot, wpg, sim, viz, plant, scenario (scenarios/*.yaml, plus
# DIR/scenario/*.yaml with --config-dir DIR). Typed defaults: sim/config.py (ConfigStore "cowalk_schema").
defaults:
  - cowalk_schema
  - robot: hrp4like
  - wpg: default
  - sim: default
  - viz: file
  - plant: mujoco
  - scenario: walk_forward
  - _self_

hydra:
  run:
    # Unique per run, even for two runs started in the same second: microseconds and the pid.
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}-${cowalk_pid:}
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}-${cowalk_pid:}
    subdir: ${hydra.job.num}
  job:
    chdir: false
  callbacks:
    summary:   # summary.csv and a table after a multirun (sim/summary.py)
      _target_: sim.summary.SummaryCallback
