"""One WPG tick: measured state + predicted wrench + gait -> QP -> verified :class:`Plan`.

Closed-loop policy: :meth:`WalkingPatternGenerator.tick` raises :class:`wpg.errors.QpError` when
the QP fails or its answer does not verify; the WPG's own state stays consistent and the previous
plan (``wpg.plan``) remains valid until its horizon ends (1.6 s by default). The loop keeps playing
it, counts the failure and ticks again at the next period.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .errors import ConfigError, ModelError, require_finite, require_positive
from .formulations import Formulation, Weights, make_formulation
from .gait import (
    DOUBLE,
    FINAL_DS,
    INITIAL_DS,
    SINGLE,
    FootGeometry,
    Footprint,
    GaitTiming,
    double_support_box,
    rotation,
)
from .model import LipmModel, check_state
from .plan import Plan, PlannedStep
from .prediction import NoWrench, WrenchPredictor, make_predictor
from .preview import Preview
from .solver import QpProblem, QpSolver
from .terms import Affine, FreeStep, Layout, TickData


@dataclass(frozen=True)
class WpgConfig:
    """Everything that defines a WPG.

    Attributes:
        period: WPG sampling period T [s], eq. (8).
        horizon: preview length N [samples], eq. (9).
        model: mass, CoM height, gravity.
        gait: step timing.
        feet: sole, margins and footstep bounds.
        weights: objective weights.
        solver: QP backend name ('proxsuite', 'daqp').
        prediction: wrench prediction ('constant', 'linear', 'none').
    """

    period: float = 0.1
    horizon: int = 16
    model: LipmModel = field(default_factory=LipmModel)
    gait: GaitTiming = field(default_factory=GaitTiming)
    feet: FootGeometry = field(default_factory=FootGeometry)
    weights: Weights = field(default_factory=Weights)
    solver: str = "proxsuite"
    prediction: str = "constant"

    def __post_init__(self):
        require_positive("period", self.period)
        if int(self.horizon) != self.horizon or self.horizon < 2:
            raise ConfigError(f"horizon must be an integer >= 2, got {self.horizon!r}")
        self.gait.check_period(self.period)


def standing_feet(
    width: float = 0.19, x: float = 0.0, y: float = 0.0, yaw: float = 0.0
) -> dict[str, Footprint]:
    """Left and right footprints side by side, ``width`` [m] apart, centred at (x, y)."""
    offset = rotation(yaw) @ np.array([0.0, width / 2.0])
    centre = np.array([x, y], dtype=float)
    return {
        "left": Footprint("left", centre + offset, yaw),
        "right": Footprint("right", centre - offset, yaw),
    }


class WalkingPatternGenerator:
    """The MPC of the paper (eq. 20 and variants), ticked every ``config.period``.

    Args:
        config: the WPG configuration.
        formulation: a formulation name or instance (see :mod:`wpg.formulations`).
        feet: initial footprints {"left", "right"}; side by side at the origin by default.
        heading: initial heading [rad] of the velocity command frame.
        start_time: time of the walk's start [s] (the gait's t = 0).
        predictor: wrench predictor; from ``config.prediction`` by default ('none' for a formulation
            that does not see the wrench).
    """

    def __init__(
        self,
        config: WpgConfig | None = None,
        formulation: str | Formulation = "standard",
        feet: dict[str, Footprint] | None = None,
        heading: float = 0.0,
        start_time: float = 0.0,
        predictor: WrenchPredictor | None = None,
        solver: QpSolver | None = None,
    ):
        self.config = config or WpgConfig()
        if isinstance(formulation, str):
            formulation = make_formulation(formulation, self.config.weights)
        self.formulation = formulation
        if not formulation.sees_wrench:
            predictor = NoWrench()
        self.predictor = predictor or make_predictor(self.config.prediction)
        self.solver = solver or QpSolver(self.config.solver)
        self.preview = Preview(self.config.period, self.config.horizon)
        self.feet = dict(feet or standing_feet())
        if set(self.feet) != {"left", "right"}:
            raise ConfigError(f"feet must be given for ['left', 'right'], got {sorted(self.feet)}")
        self.heading = float(heading)
        self.start_time = float(start_time)
        self.steps_done = 0  # steps that have landed
        self.plan: Plan | None = None
        self.failures = 0
        self._last_tick: float | None = None
        self._warm: tuple[np.ndarray, np.ndarray] | None = None
        self._history: list[np.ndarray] = []
        self.window = max((getattr(t, "window", 1) for t in formulation.objectives), default=1)

    # ----------------------------------------------------------------------------------------------
    def _commit_landings(self, t: float) -> None:
        """Steps whose landing time has passed become known footprints (from the last plan)."""
        timing = self.config.gait
        while timing.steps is None or self.steps_done < timing.steps:
            landing = self.start_time + timing.landing_time(self.steps_done)
            if landing > t + 1e-9:
                break
            step = next(
                (s for s in (self.plan.steps if self.plan else ()) if s.index == self.steps_done), None
            )
            if step is None:
                raise ModelError(f"step {self.steps_done} landed at {landing:.3f} s but no plan holds it")
            self.feet[step.side] = step.target
            self.steps_done += 1

    def land(self, side: str, footprint: Footprint) -> None:
        """Replace a known footprint by its measured pose (closed loop, after touch-down)."""
        if side not in self.feet:
            raise ConfigError(f"unknown foot {side!r}; valid: ['left', 'right']")
        self.feet[side] = footprint

    def tick(self, t: float, com_state, wrench=None, command=(0.0, 0.0, 0.0)) -> Plan:
        """Plan from time t [s].

        Args:
            t: current time [s], a whole number of periods after ``start_time``.
            com_state: (2, 3) measured / estimated CoM ``[[x, x', x''], [y, y', y'']]``.
            wrench: (6,) external wrench measured at the CoM ``[f, n]`` (world-aligned) [N, N m].
            command: (vx [m/s], vy [m/s], yaw rate [rad/s]) in the heading frame.

        Returns:
            The new plan (also kept as ``self.plan``).

        Raises:
            QpError: the QP failed or its answer did not verify; ``self.plan`` is the previous one.
            ModelError: invalid input (NaN, f^z >= m g, ...).
        """
        build_start = time.perf_counter()
        state = check_state(com_state)
        wrench = np.zeros(6) if wrench is None else np.asarray(wrench, dtype=float)
        require_finite("wrench", wrench)
        command = np.asarray(command, dtype=float)
        if command.shape != (3,):
            raise ModelError(f"command must be (vx, vy, yaw_rate), got shape {command.shape}")
        require_finite("command", command)
        if self._last_tick is not None:
            self.heading += command[2] * (t - self._last_tick)
        self._last_tick = t
        self._commit_landings(t)

        data, layout, free = self._build(t, state, wrench, command)
        problem = self._assemble(data)
        build_us = (time.perf_counter() - build_start) * 1e6
        warm = self._warm if self._warm is not None and self._warm[0].shape == (layout.size,) else None
        solution = self.solver.solve(problem, warm)
        self._warm = (solution.x, solution.y)
        plan = self._plan(t, state, data, layout, free, solution)
        plan.build_us, plan.solve_us = build_us, solution.solve_time_us
        self.plan = plan
        self.last_problem = problem
        return plan

    def _past_positions(self, state: np.ndarray) -> np.ndarray:
        """CoM positions (w, 2) at the last w ticks, oldest first, ending with the current one."""
        w = self.window
        self._history.append(state[:, 0].copy())
        del self._history[:-w]
        past = np.array(self._history)
        if len(past) < w:  # before the walk: the robot stood still
            past = np.vstack([np.tile(past[0], (w - len(past), 1)), past])
        return past

    # ----------------------------------------------------------------------------------------------
    def _build(self, t0: float, state: np.ndarray, wrench: np.ndarray, command: np.ndarray):
        cfg, timing, geometry = self.config, self.config.gait, self.config.feet
        N, T = cfg.horizon, cfg.period
        times = t0 + self.preview.times
        rel = times - self.start_time

        # Free steps: not landed yet, landing strictly inside the horizon.
        free_index: dict[int, int] = {}
        j = self.steps_done
        while (timing.steps is None or j < timing.steps) and self.start_time + timing.landing_time(j) < times[
            -1
        ] - 1e-9:
            free_index[j] = len(free_index)
            j += 1
        layout = Layout(N, len(free_index), self.formulation.wrench_variable)
        n = layout.size

        # Foot yaw, fixed before the QP from the yaw-rate command (keeps the problem linear).
        yaw_of: dict[int, float] = {}

        def known(j: int) -> Footprint:
            return self.feet[timing.swing_side(j)]

        def yaw(j: int) -> float:
            if j < self.steps_done:
                return known(j).yaw
            if j not in yaw_of:
                desired = self.heading + command[2] * (self.start_time + timing.landing_time(j) - t0)
                previous = yaw(j - 1)
                delta = math.remainder(desired - previous, math.tau)
                yaw_of[j] = previous + float(np.clip(delta, -geometry.step_yaw_max, geometry.step_yaw_max))
            return yaw_of[j]

        steps: list[FreeStep] = []
        for j, i in free_index.items():
            side = timing.swing_side(j)
            lo, hi = geometry.step_box(side)
            prev = j - 1
            steps.append(
                FreeStep(
                    index=j,
                    side=side,
                    yaw=yaw(j),
                    previous_position=known(prev).position if prev not in free_index else np.zeros(2),
                    previous_free=free_index.get(prev, -1),
                    previous_yaw=yaw(prev),
                    lower=lo,
                    upper=hi,
                )
            )

        # Support region of each sample: (centre constant, free step or -1, yaw, half-size).
        centre = np.zeros((N, 2))
        centre_var = np.full(N, -1)
        region_yaw = np.zeros(N)
        half = np.tile(geometry.zmp_half_size, (N, 1))

        def on_foot(k: int, j: int) -> None:
            if j in free_index:
                centre_var[k] = free_index[j]
            else:
                centre[k] = known(j).position
            region_yaw[k] = yaw(j)

        for k in range(N):
            kind, j = timing.phase(rel[k] - T / 2.0)
            if kind == SINGLE:
                on_foot(k, j - 1)
            elif kind == DOUBLE:
                on_foot(k, j)
            elif kind == INITIAL_DS or (kind == FINAL_DS and j not in free_index and j - 1 not in free_index):
                a, b = (known(-2), known(-1)) if kind == INITIAL_DS else (known(j - 1), known(j))
                centre[k], region_yaw[k], half[k] = double_support_box(a, b, geometry)
            else:  # final double support, last step still free: its sole
                on_foot(k, j)

        # Wrench and model over the horizon.
        predicted = self.predictor.predict(t0, wrench, times)
        model = cfg.model
        h = model.zmp_height(predicted[:, 2])
        offset = model.zmp_offset(predicted)
        Ox, Ou = self.preview.zmp_matrices(h)
        pv = self.preview

        def per_axis(xmat: np.ndarray, umat: np.ndarray) -> Affine:
            J = np.zeros((2 * N, n))
            J[:N, layout.jerk_axis(0)] = umat
            J[N:, layout.jerk_axis(1)] = umat
            return Affine(J, np.concatenate([xmat @ state[0], xmat @ state[1]]))

        zmp = per_axis(Ox, Ou)
        zmp.c += offset.T.reshape(-1) - centre.T.reshape(-1)
        rows = np.flatnonzero(centre_var >= 0)
        zmp.J[rows, layout.step_axis(0).start + centre_var[rows]] = -1.0
        zmp.J[N + rows, layout.step_axis(1).start + centre_var[rows]] = -1.0

        # velocity reference in the world, samples 2 - w .. N (the past ones for windowed tracking)
        heading = self.heading + command[2] * T * np.arange(2 - self.window, N + 1)
        c, s = np.cos(heading), np.sin(heading)
        vref_ext = np.stack([c * command[0] - s * command[1], s * command[0] + c * command[1]], axis=1)
        vref = vref_ext[self.window - 1 :].T.reshape(-1)

        data = TickData(
            layout=layout,
            period=T,
            com_position=per_axis(pv.pos_x, pv.pos_u),
            com_velocity=per_axis(pv.vel_x, pv.vel_u),
            com_acceleration=per_axis(pv.acc_x, pv.acc_u),
            zmp_from_centre=zmp,
            region_yaw=region_yaw,
            region_half_size=half,
            steps=steps,
            velocity_ref=vref,
            wrench=predicted,
        )
        data.references.update(
            zmp_height=h,
            zmp_offset=offset,
            past_positions=self._past_positions(state),
            velocity_ref_extended=vref_ext,
        )
        return data, layout, free_index

    def _assemble(self, data: TickData) -> QpProblem:
        n = data.layout.size
        H = np.zeros((n, n))
        g = np.zeros(n)
        for term in self.formulation.objectives:
            term.add_to(H, g, data)
        blocks = [con.rows(data) for con in self.formulation.constraints]
        C = np.vstack([b[0] for b in blocks])
        lower = np.concatenate([b[1] for b in blocks])
        upper = np.concatenate([b[2] for b in blocks])
        return QpProblem(H, g, C, lower, upper)

    def _plan(self, t0, state, data: TickData, layout: Layout, free_index, solution) -> Plan:
        x = solution.x
        N = layout.horizon
        jerk = np.stack([x[layout.jerk_axis(0)], x[layout.jerk_axis(1)]], axis=1)
        px, py = x[layout.step_axis(0)], x[layout.step_axis(1)]
        timing = self.config.gait
        steps = []
        last = dict(self.feet)
        for step in data.steps:
            i = free_index[step.index]
            target = Footprint(step.side, np.array([px[i], py[i]]), step.yaw)
            steps.append(
                PlannedStep(
                    index=step.index,
                    side=step.side,
                    liftoff_time=self.start_time + timing.liftoff_time(step.index),
                    landing_time=self.start_time + timing.landing_time(step.index),
                    start=last[step.side],
                    target=target,
                )
            )
            last[step.side] = target
        refs = data.references
        return Plan(
            t0=t0,
            period=self.config.period,
            state0=state.copy(),
            jerk=jerk,
            wrench=data.wrench,
            zmp_height=np.asarray(refs["zmp_height"], dtype=float) * np.ones(N),
            zmp_offset=refs["zmp_offset"],
            feet=dict(self.feet),
            steps=tuple(steps),
            timing=timing,
            model=self.config.model,
            formulation=self.formulation.name,
            solution=solution,
        )
