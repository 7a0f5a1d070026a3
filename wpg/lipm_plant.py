"""The ideal plant: the WPG's own model integrated exactly (for tests and ``plant=lipm``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .errors import QpError
from .gait import Footprint
from .model import LipmModel, check_state, triple_integrator
from .mpc import WalkingPatternGenerator


class LipmPlant:
    """A point mass at constant height driven by piecewise-constant CoM jerk (eq. 8, exact)."""

    def __init__(self, model: LipmModel, state):
        self.model = model
        self.state = check_state(state).copy()

    def advance(self, jerk, dt: float) -> None:
        """Integrate ``dt`` [s] under constant ``jerk`` (2,) [m/s^3]."""
        A, B = triple_integrator(dt)
        self.state = self.state @ A.T + np.asarray(jerk, dtype=float)[:, None] * B

    def zmp(self, wrench=None) -> np.ndarray:
        """True ZMP (2,) under the wrench actually applied, eq. (6)."""
        return self.model.zmp(self.state, wrench)


@dataclass
class LipmEpisode:
    """What a closed-loop run on the ideal plant leaves: one row per sub-step."""

    times: list[float] = field(default_factory=list)
    com: list[np.ndarray] = field(default_factory=list)  # (2, 3)
    zmp: list[np.ndarray] = field(default_factory=list)  # true ZMP (2,)
    planned_zmp: list[np.ndarray] = field(default_factory=list)
    wrench: list[np.ndarray] = field(default_factory=list)
    tick_times: list[float] = field(default_factory=list)
    tick_us: list[float] = field(default_factory=list)
    landings: list[tuple[int, Footprint]] = field(default_factory=list)  # (step index, footprint)
    failures: int = 0

    def arrays(self) -> dict[str, np.ndarray]:
        """The logged rows as arrays."""
        return {
            "t": np.array(self.times),
            "com": np.array(self.com),
            "zmp": np.array(self.zmp),
            "planned_zmp": np.array(self.planned_zmp),
            "wrench": np.array(self.wrench),
        }


def run_lipm(
    wpg: WalkingPatternGenerator,
    duration: float,
    command: Callable[[float], tuple[float, float, float]] | tuple[float, float, float] = (0.0, 0.0, 0.0),
    wrench_at: Callable[[float], np.ndarray] | None = None,
    state=None,
    substeps: int = 10,
) -> LipmEpisode:
    """Run the WPG closed-loop on its ideal plant for ``duration`` [s].

    Each tick plans from the plant's state and the wrench applied at that instant; the plant then
    follows the plan's first jerk over one period. The true ZMP (with the applied wrench) is logged
    ``substeps`` times per period. A failed tick keeps playing the previous plan.
    """
    period = wpg.config.period
    if state is None:
        mid = (wpg.feet["left"].position + wpg.feet["right"].position) / 2.0
        state = np.array([[mid[0], 0.0, 0.0], [mid[1], 0.0, 0.0]])
    plant = LipmPlant(wpg.config.model, state)
    wrench_at = wrench_at or (lambda t: np.zeros(6))
    cmd = command if callable(command) else (lambda t, c=tuple(command): c)
    log = LipmEpisode()
    t = wpg.start_time
    end = wpg.start_time + duration
    landed = 0
    while t < end - 1e-9:
        try:
            plan = wpg.tick(t, plant.state, wrench_at(t), cmd(t))
            log.tick_us.append(plan.build_us + plan.solve_us)
        except QpError:
            log.failures += 1
            plan = wpg.plan
        log.tick_times.append(t)
        for step in wpg.landed[landed:]:
            log.landings.append((step.index, step.target))
        landed = len(wpg.landed)
        dt = period / substeps
        for i in range(substeps):
            tau = t + i * dt
            w = wrench_at(tau)
            log.times.append(tau)
            log.com.append(plant.state.copy())
            log.zmp.append(plant.zmp(w))
            log.planned_zmp.append(plan.zmp(tau))
            log.wrench.append(np.asarray(w, dtype=float))
            plant.advance(plan.jerk[min(int((tau - plan.t0) / period + 1e-9), len(plan.jerk) - 1)], dt)
        t += period
    return log
