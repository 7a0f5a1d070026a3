# Walking pattern generator. Every field and its default comes from wpg's own dataclasses
# (wpg.mpc.WpgConfig, wpg.gait.GaitTiming / FootGeometry, wpg.formulations.Weights) through the typed
# schema of sim/config.py; `cowalk --cfg job` prints them all. Override any of them here or on the
# command line, e.g. wpg.solver=proxsuite wpg.weights.gamma=5 wpg.gait.single_support=0.8
# wpg.feet.reach_x=0.3.
{}
