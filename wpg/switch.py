"""Section VI: a follower that becomes a leader when a condition holds."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .errors import ConfigError
from .formulations import Formulation


class ForceSwitch:
    """Follower -> leader once the measured horizontal interaction force exceeds ``force`` (the paper: 25 N).

    Call :meth:`update` before each tick with the wrench measured at the CoM: at the first tick where
    ``|(f^x, f^y)| > force`` the WPG gets the leader's formulation (built by ``leader(t, com_position)``, whose
    trajectory starts then from where the CoM is), within one WPG period of the crossing. The WPG keeps its
    state across the switch (:meth:`wpg.mpc.WalkingPatternGenerator.set_formulation`).

    Args:
        force: threshold [N], > 0.
        leader: (t [s], CoM position (2,) [m]) -> the leader formulation.
    """

    def __init__(self, force: float, leader: Callable[[float, np.ndarray], Formulation]):
        if not (np.isfinite(force) and force > 0.0):
            raise ConfigError(f"switch.force must be a finite threshold > 0 [N], got {force!r}")
        self.force = float(force)
        self.leader = leader
        self.time: float | None = None  # when it switched [s]

    def update(self, wpg, t: float, com_state, wrench) -> bool:
        """Switch ``wpg`` at time t [s] if the condition holds (once); True at the switch."""
        if self.time is not None or float(np.hypot(wrench[0], wrench[1])) <= self.force:
            return False
        wpg.set_formulation(self.leader(t, np.asarray(com_state, dtype=float)[:, 0].copy()))
        self.time = float(t)
        return True
