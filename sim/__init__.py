"""cowalk's simulation layer: the MuJoCo world, the loop, the CLI, the recording."""

import logging
import os

# Headless rendering (the still image of plots/robot.png) unless the user chose a GL backend.
os.environ.setdefault("MUJOCO_GL", "egl")
# mujoco imports PyOpenGL for it, which logs "No OpenGL_accelerate module loaded" at INFO: not news.
logging.getLogger("OpenGL").setLevel(logging.WARNING)
