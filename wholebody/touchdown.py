"""Early touch-down: a swing sole that carries the robot before its planned landing (the adaptive gait).

A push can tip the robot onto its swing foot well before the plan lands it (MuJoCo, -x 60 N from 3.2 s: the
left sole, in the air until 3.7 s by the plan, took 637 N at 3.31 s and the whole weight from 3.33 s, while the
plan still had the right foot as the stance and kept moving the left one). :class:`TouchDownDetector` tells such
a contact from the two loads a swing sole sees in a walk without pushes: at lift-off it still carries 150-190 N
for ~0.05 s while it unloads (it is armed only once it has carried less than the contact force, i.e. left the
ground), and it meets the ground ~0.04-0.07 s before its landing time with 140-240 N (no trigger within
``guard`` of the planned landing; the plan lands that step itself at its next tick).
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import WholeBodyError

# A touch-down: the sole carries at least TOUCH_LOAD of the robot's weight for TOUCH_STEPS control steps in a row.
# 0.3 (~115 N on the 39 kg robot) lies below the early contact measured (the whole weight within 20 ms) and above
# the swing's brushes of the ground; 3 steps (15 ms at 5 ms) ignore a single-step impact spike.
TOUCH_LOAD = 0.3
TOUCH_STEPS = 3


@dataclass
class _Swing:
    """A sole's step in the air: its index, its loaded control steps in a row once armed (None before), fired."""

    index: int
    loaded: int | None = None
    fired: bool = False


class TouchDownDetector:
    """Per step in the air: fires once when its sole, after it has left the ground, carries at least ``load`` [N]
    for ``steps`` control steps in a row while its planned landing is more than the guard away. A sole has one
    step in the air at a time (its steps come in order): each side keeps only its latest.

    Args:
        load: the normal force of a touch-down [N].
        steps: control steps in a row at ``load`` or more.
    """

    def __init__(self, load: float, steps: int = TOUCH_STEPS) -> None:
        if not (load > 0.0 and steps >= 1):
            raise WholeBodyError(f"need load > 0 [N] and steps >= 1, got load {load:g}, steps {steps}")
        self.load, self.steps = float(load), int(steps)
        self._swings: dict[str, _Swing] = {}  # per side

    def reset(self) -> None:
        """Forget every step (a new episode)."""
        self._swings.clear()

    def update(self, step: tuple[int, str], force: float, off_ground: bool, early: bool) -> bool:
        """One control step of the step ``(index, side)`` in the air: its sole's normal force ``force`` [N], whether
        the sole is off the ground now (``off_ground``: arms the step) and whether its planned landing is more than
        the guard away (``early``). True once: at its touch-down."""
        index, side = step
        swing = self._swings.get(side)
        if swing is None or swing.index != index:  # the side's next step
            swing = self._swings[side] = _Swing(index)
        if swing.fired:
            return False
        if swing.loaded is None:  # not armed: the sole has not left the ground yet in this swing
            if off_ground:
                swing.loaded = 0
            return False
        swing.loaded = swing.loaded + 1 if force >= self.load else 0
        swing.fired = swing.loaded >= self.steps and early
        return swing.fired
