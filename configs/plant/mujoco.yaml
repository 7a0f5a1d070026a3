# The HRP-4-like robot in MuJoCo, whole-body IK at sim.control_dt (sim/mujoco_plant.py).
name: mujoco
