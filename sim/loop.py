"""The multi-rate loop, independent of the plant.

Every WPG period T: the plant's measurement (CoM state, wrench at the CoM) -> ``wpg.tick`` -> the plant runs
one period under the plan (at its own control / physics rates) and returns the rows it logged. The measured pose
of a sole on the ground that moved (``Measurement.moved``: the adaptive gait on MuJoCo) replaces its footprint before
the tick (``wpg.land``); the measured landings (``Measurement.feet``) replace the planned ones after it. Policies:

- QP failure (:class:`wpg.errors.QpError`): counted; the previous plan keeps playing (it covers N T ahead);
  when it runs out, or when the very first tick fails, the episode ends with ``fall_cause`` saying so.
- Fall (``plant.fall_cause()`` not None after a period): the episode ends, fell = true, at that time.
- Ctrl-C (or SIGTERM, which the CLI turns into a KeyboardInterrupt): the episode ends, interrupted = true.
- A physics instability (a non-finite or teleported CoM: MuJoCo resets a state whose accelerations blew up, after
  its "Nan, Inf or huge value in QACC" warning): the episode ends, fell = true, ``fall_cause`` says so.
- Anything else that escapes (an error of the whole-body layer, ...): the episode ends, ``outcome.error`` names it.

Collaboration (section IV-VI): a follower / leader is built from the scenario's impedance, trajectory and
wrench bounds (:class:`Roles`); a leader's trajectory starts at t = 0 from the initial CoM. With
``scenario.switch``, :class:`wpg.switch.ForceSwitch` turns the follower into a leader before the tick at which
the measured horizontal force exceeds the threshold; that leader tracks the scenario's trajectory moved to start
then, from the CoM then, with the default tracking gains. The rows get the leader's CoM reference and the plan's
wrench reference (``Rows.com_reference`` / ``wrench_reference``).

With ``scenario.damping_command`` = b (the baseline of earlier work), the velocity command of each tick is the
scenario's plus the measured horizontal force over b (c'_ref = f / b), rotated into the heading frame.

In every case the caller gets the rows (with ``keep_rows``; each period's rows also go to ``sink`` as they come,
e.g. :class:`sim.rowsfile.RowsWriter`, which keeps memory flat) and the outcome, and writes the outputs.
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass

import numpy as np

from wpg.errors import QpError
from wpg.formulations import Formulation, Impedance, make_formulation
from wpg.mpc import WalkingPatternGenerator, WpgConfig
from wpg.plan import Plan
from wpg.prediction import SpringPartnerPrediction, WrenchPredictor
from wpg.switch import ForceSwitch
from wpg.trajectory import ComTrajectory

from .config import COLLABORATION, Scenario
from .metrics import Outcome
from .plant import Plant, Rows

MAX_COM_SPEED = 10.0  # [m/s]: a CoM faster than that between two rows is a physics instability, not a walk


@dataclass
class Episode:
    """What a run leaves: the rows, the outcome, and the WPG (for its model and plan)."""

    rows: Rows
    outcome: Outcome
    wpg: WalkingPatternGenerator | None


class Roles:
    """The scenario's formulations, and the CoM reference of the leader that runs (if any).

    Args:
        scenario: the validated scenario.
        config: the WPG configuration (weights, feet).
    """

    def __init__(self, scenario: Scenario, config: WpgConfig) -> None:
        self.scenario = scenario
        self.config = config
        self.reference: ComTrajectory | None = None  # the running leader's CoM reference

    def first(self, com: np.ndarray) -> str | Formulation:
        """The formulation the episode starts with, the CoM at ``com`` (2,) [m] (a name for standard / baseline)."""
        name = self.scenario.formulation
        if name not in COLLABORATION:
            return name
        return self._build(name, 0.0, com, self.scenario.impedance)

    def leader(self, t: float, com: np.ndarray) -> Formulation:
        """The leader a switch at t [s] turns the follower into, its trajectory starting from ``com`` (2,) [m]."""
        return self._build("leader", t, com, Impedance())

    def _build(self, name: str, t: float, com: np.ndarray, impedance: Impedance) -> Formulation:
        sc = self.scenario
        trajectory = None
        if name == "leader":
            trajectory = self.reference = sc.trajectory.moved(t, np.asarray(com, dtype=float))
        return make_formulation(
            name,
            self.config.weights,
            self.config.feet,
            impedance=impedance,
            trajectory=trajectory,
            wrench_bounds=sc.wrench_bounds if name == "leader" else None,
        )

    def predictor(self) -> WrenchPredictor | None:
        """The partner-aware prediction with ``wpg.prediction=partner``; None: the configured one."""
        partner = self.scenario.partner
        if self.config.prediction != "partner":
            return None
        return SpringPartnerPrediction(partner.stiffness, partner.damping)

    def fill_references(self, rows: Rows, plan: Plan) -> None:
        """The rows' CoM reference (the running leader's) and wrench reference (the plan's, if it has one)."""
        if self.reference is not None:
            rows.com_reference[:] = self.reference.sample(rows.t)[:, :, 0]
        if plan.wrench_reference is not None:
            rows.wrench_reference[:] = plan.sample_wrench(rows.t)


class Loop:
    """Runs a scenario on a plant with a WPG.

    Args:
        plant: the plant (:class:`sim.plant.Plant`).
        wpg_config: the WPG configuration.
        scenario: the validated scenario (duration, formulation, command).
        recorder: a :class:`sim.recording.Recorder`, or None.
        sink: called with each period's rows as they come (e.g. ``RowsWriter.write``), or None.
        keep_rows: keep the rows in memory and return them in the Episode (False: ``Episode.rows`` is empty).
        progress: called with (outcome, t) after each period (e.g. :class:`sim.progress.Progress`), or None.
        atomic: returns the context manager of a section no signal interrupts (e.g. :meth:`sim.app.Signals.held`):
            the sink takes a period's rows and duration_s moves to its end inside it, so an interrupt never leaves
            the rows file a period ahead of duration_s; None: no such section.
    """

    def __init__(
        self,
        plant: Plant,
        wpg_config: WpgConfig,
        scenario: Scenario,
        recorder=None,
        *,
        sink=None,
        keep_rows: bool = True,
        progress=None,
        atomic=None,
    ) -> None:
        self.plant = plant
        self.config = wpg_config
        self.scenario = scenario
        self.recorder = recorder
        self.sink = sink
        self.keep_rows = keep_rows
        self.progress = progress
        self.atomic = atomic or contextlib.nullcontext

    def _command(self, wpg: WalkingPatternGenerator, wrench: np.ndarray) -> tuple[float, float, float]:
        """The tick's velocity command: the scenario's, plus f / b in the heading frame with damping_command."""
        command, b = self.scenario.command, self.scenario.damping_command
        if b is None:
            return command
        c, s = math.cos(wpg.heading), math.sin(wpg.heading)
        fx, fy = float(wrench[0]), float(wrench[1])
        return (command[0] + (c * fx + s * fy) / b, command[1] + (-s * fx + c * fy) / b, command[2])

    def run(self) -> Episode:
        """Run until the scenario's duration, a fall, an exhausted plan, Ctrl-C or an error."""
        outcome = Outcome()
        parts: list[Rows] = []
        wpg: WalkingPatternGenerator | None = None
        period = self.config.period
        ticks = round(self.scenario.duration / period)
        wall = time.perf_counter()
        last_com = None
        try:
            first = self.plant.start()
            if self.recorder is not None:
                self.plant.log_geometry(self.recorder)
            roles = Roles(self.scenario, self.config)
            wpg = WalkingPatternGenerator(
                self.config, roles.first(first.com_state[:, 0]), feet=first.feet or None, predictor=roles.predictor()
            )
            switch = None
            if self.scenario.switch_force is not None:
                switch = ForceSwitch(self.scenario.switch_force, roles.leader)
            for k in range(ticks):
                t = k * period
                m = self.plant.measure(t)
                if switch is not None and switch.update(wpg, t, m.com_state, m.wrench):
                    outcome.switch_time = round(switch.time, 9)
                for side, footprint in m.moved.items():  # stance soles that moved (the adaptive gait on MuJoCo)
                    wpg.land(side, footprint)
                start = time.perf_counter()
                try:
                    plan = wpg.tick(t, m.com_state, m.wrench, self._command(wpg, m.wrench))
                    outcome.wpg_tick_ms.add((time.perf_counter() - start) * 1e3)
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
                roles.fill_references(rows, plan)
                if self.keep_rows:
                    parts.append(rows)
                outcome.ik_ms.add(rows.ik_ms)
                with self.atomic():  # the rows file and duration_s move together
                    if self.sink is not None:
                        self.sink(rows)
                    outcome.duration = round(t + period, 9)
                if self.recorder is not None:
                    self.recorder.add_rows(rows)
                cause = instability(rows, last_com) or self.plant.fall_cause()
                last_com = rows.com[-1].copy() if len(rows) else last_com
                if self.progress is not None:
                    self.progress(outcome, outcome.duration)
                if cause is not None:
                    outcome.fell, outcome.fall_time, outcome.fall_cause = True, round(t + period, 9), cause
                    break
        except KeyboardInterrupt:
            outcome.interrupted = True
        except Exception as exc:  # noqa: BLE001 - recorded in metrics.json; the CLI exits non-zero
            outcome.error = f"{type(exc).__name__}: {exc}"
        finally:
            if wpg is not None:
                outcome.steps, outcome.qp_relaxed, outcome.nonviable = wpg.steps_done, wpg.relaxations, wpg.nonviable
                outcome.retimings = wpg.retimings
            if self.recorder is not None:
                try:
                    self.recorder.flush()
                except Exception as exc:  # noqa: BLE001 - the metrics and the rows file must still be written
                    outcome.error = outcome.error or f"recording: {type(exc).__name__}: {exc}"
            outcome.wall_time = time.perf_counter() - wall
        return Episode(rows=Rows.concatenate(parts), outcome=outcome, wpg=wpg)


def instability(rows: Rows, previous_com: np.ndarray | None) -> str | None:
    """Why ``rows`` cannot come from a walking robot, or None: a CoM that is not finite, or that moves faster than
    MAX_COM_SPEED between rows (``previous_com`` (3,) [m]: the last row before them, or None)."""
    com = rows.com if previous_com is None else np.vstack([previous_com, rows.com])
    if not (np.isfinite(com).all() and np.isfinite(rows.com_velocity).all()):
        return "physics instability: the CoM is not finite"
    if len(com) < 2 or len(rows) < 2:
        return None
    dt = float(rows.t[1] - rows.t[0])
    speed = float(np.max(np.linalg.norm(np.diff(com, axis=0), axis=1))) / dt
    if speed > MAX_COM_SPEED:
        return (
            f"physics instability: the CoM moved at {speed:.3g} m/s between two rows (> {MAX_COM_SPEED:g} m/s; "
            "MuJoCo resets a state whose accelerations blow up)"
        )
    return None
