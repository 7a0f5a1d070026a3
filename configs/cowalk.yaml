# cowalk root config. Groups: robot, wpg, sim, viz, plant, gait (presets over wpg and plant), scenario
# (scenarios/*.yaml, plus DIR/scenario/*.yaml with --config-dir DIR). Typed defaults: sim/config.py
# (ConfigStore "cowalk_schema").
defaults:
  - cowalk_schema
  - robot: hrp4like
  - wpg: default
  - sim: default
  - viz: file
  - plant: mujoco
  - gait: fixed      # after plant: a gait preset may set plant keys (configs/gait/)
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
  help:
    app_name: cowalk
    template: |-
      cowalk: walking pattern generators for physical collaboration (Agravante et al.) on a humanoid in MuJoCo:
      a linear-MPC WPG whose ZMP model holds the external wrench, a whole-body IK, sensors, a recording.

      Usage: cowalk [scenario=NAME] [key=value ...]        one episode
             cowalk -m key=a,b [hydra/launcher=joblib|ray]  a sweep (pip install 'cowalk[sweep]' for joblib / ray)

      Groups (scenario=NAME, plant=NAME, gait=NAME, viz=NAME; your scenarios: --config-dir DIR, DIR/scenario/NAME.yaml):
      $APP_CONFIG_GROUPS

      Main settings:
        plant=mujoco|mujoco_realistic|lipm   the robot in MuJoCo (ideal / noisy sensors), or the WPG's own model
        gait=fixed|adaptive                  the paper's fixed steps, or push recovery (re-timed, re-ordered steps)
        scenario.duration=20                 [s], a whole multiple of wpg.period (0.1 s)
        scenario.command.velocity=[vx,vy,w]  [m/s, m/s, rad/s] in the robot's heading frame
        'scenario.wrenches=[{point:com,force:[0,40,0],torque:[0,0,0],start:2.0,ramp:2.0,end:null}]'
        scenario.formulation=standard|baseline|follower|leader   scenario.seed=0 (sensor noise)
        wpg.solver=daqp|proxsuite   viz=file|live|none   viz.rate=30 [Hz]   viz.plots=true|false
        cowalk --cfg job                     every setting and its default

      Outputs (outputs/DATE/TIME-pid/, or hydra.run.dir=DIR; a sweep: multirun/.../N/ and summary.csv):
        metrics.json, rows.parquet (every row, pandas.read_parquet), recording.rrd (rerun FILE), plots/*.png
      Exit status: 0 done, 3 the robot fell, 2 bad input, 1 an error (in metrics.json), 130 / 143 interrupted.

      Figures and studies: python -m sim.sweep map | fuzz (push-tolerance map, random-push fuzz), benchmarks/*.py
  callbacks:
    summary:   # summary.csv and a table after a multirun (sim/summary.py)
      _target_: sim.summary.SummaryCallback
