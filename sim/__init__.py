"""cowalk's simulation layer: the MuJoCo world, the loop, the CLI, the recording."""

import os

# Headless rendering (the still image of plots/robot.png) unless the user chose a GL backend.
os.environ.setdefault("MUJOCO_GL", "egl")
