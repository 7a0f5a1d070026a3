"""The multi-rate loop, independent of the plant.

Every WPG period T: the plant's measurement (CoM state, wrench at the CoM) -> ``wpg.tick`` -> the plant runs
one period under the plan (at its own control / physics rates) and returns the rows it logged. Policies:

- QP failure (:class:`wpg.errors.QpError`): counted; the previous plan keeps playing (it covers N T ahead);
  when it runs out, or when the very first tick fails, the episode ends with ``fall_cause`` saying so.
- Fall (``plant.fall_cause()`` not None after a period): the episode ends, fell = true, at that time.
- Ctrl-C: the episode ends, interrupted = true.

In every case the caller gets the rows and the outcome, and writes the outputs.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from wpg.errors import QpError
from wpg.mpc import WalkingPatternGenerator, WpgConfig

from .config import Scenario
from .metrics import Outcome
from .plant import Plant, Rows


@dataclass
class Episode:
    """What a run leaves: the rows, the outcome, and the WPG (for its model and plan)."""

    rows: Rows
    outcome: Outcome
    wpg: WalkingPatternGenerator | None


class Loop:
    """Runs a scenario on a plant with a WPG.

    Args:
        plant: the plant (:class:`sim.plant.Plant`).
        wpg_config: the WPG configuration.
        scenario: the validated scenario (duration, formulation, command).
        recorder: a :class:`sim.recording.Recorder`, or None.
    """

    def __init__(self, plant: Plant, wpg_config: WpgConfig, scenario: Scenario, recorder=None) -> None:
        self.plant = plant
        self.config = wpg_config
        self.scenario = scenario
        self.recorder = recorder

    def run(self) -> Episode:
        """Run until the scenario's duration, a fall, an exhausted plan or Ctrl-C."""
        outcome = Outcome()
        parts: list[Rows] = []
        wpg: WalkingPatternGenerator | None = None
        period = self.config.period
        ticks = round(self.scenario.duration / period)
        wall = time.perf_counter()
        try:
            first = self.plant.start()
            if self.recorder is not None:
                self.plant.log_geometry(self.recorder)
            wpg = WalkingPatternGenerator(self.config, self.scenario.formulation, feet=first.feet or None)
            for k in range(ticks):
                t = k * period
                m = self.plant.measure(t)
                start = time.perf_counter()
                try:
                    plan = wpg.tick(t, m.com_state, m.wrench, self.scenario.command)
                    outcome.wpg_tick_ms.append((time.perf_counter() - start) * 1e3)
                except QpError:
                    outcome.qp_failures += 1
                    plan = wpg.plan
                    if plan is None or t + period > plan.t0 + len(plan.jerk) * period + 1e-9:
                        outcome.fell, outcome.fall_time = True, t
                        outcome.fall_cause = "WPG: QP failures exhausted the previous plan"
                        break
                for side, footprint in m.feet.items():
                    wpg.land(side, footprint)
                if self.recorder is not None:
                    self.recorder.add_plan(t, plan)
                rows = self.plant.run(plan, t, t + period)
                parts.append(rows)
                if self.recorder is not None:
                    self.recorder.add_rows(rows)
                outcome.duration = round(t + period, 9)
                cause = self.plant.fall_cause()
                if cause is not None:
                    outcome.fell, outcome.fall_time, outcome.fall_cause = True, t + period, cause
                    break
        except KeyboardInterrupt:
            outcome.interrupted = True
        finally:
            outcome.steps = wpg.steps_done if wpg is not None else 0
            outcome.qp_relaxed = wpg.relaxations if wpg is not None else 0
            if self.recorder is not None:
                self.recorder.flush()
            outcome.wall_time = time.perf_counter() - wall
        return Episode(rows=Rows.concatenate(parts), outcome=outcome, wpg=wpg)
