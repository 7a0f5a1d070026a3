"""One WPG tick: measured state + predicted wrench + gait -> QP -> verified :class:`Plan`.

A tick has three parts, each its own method:

1. :meth:`WalkingPatternGenerator.tick` advances the WPG's own state (heading, landed steps, CoM history);
2. :meth:`WalkingPatternGenerator.build` is pure: it returns the tick's QP (and its :class:`TickData`) without
   changing the WPG. Every per-tick number goes into the parameter vector P (:class:`wpg.terms.ParamLayout`);
   ``H``, ``C`` and the maps ``g = G P``, ``[lower; upper] = B P`` come from the terms once per QP structure
   (horizon layout, support pattern, ZMP heights, yaws) and formulation, and are cached under both. The ZMP
   heights follow the measured f^z (eq. 6), which can change every tick: the kinematics but the ZMP's, the
   parts of ``H`` and ``g`` of the objectives and the maps of the constraints that do not read the ZMP
   (``reads_zmp``) are also kept under the structure without them, and so are the pieces at heights 0 and 1 of
   the terms that read the ZMP row by row (ZMP centring and support: their rows are affine in each sample's
   height, :func:`wpg.terms.zmp_rows`), so that new heights cost a row scaling of those and the terminal capture
   point evaluated at P;
3. the solver's verified answer becomes the :class:`Plan`.

Closed-loop policy: when the QP fails or its answer does not verify, the tick is solved again without
the relaxable constraints (the leg's reach, an approximation; counted in ``relaxations``, the plan is
marked ``relaxed``). With ``WpgConfig(viability=True)`` every plan must end capturable instead
(:class:`wpg.terms.TerminalCapturePoint`), and no bound is ever dropped. With ``GaitTiming(adapt=True)``
the next steps are first re-timed, re-ordered or crossed over (:meth:`WalkingPatternGenerator._candidates`)
until a plan ends capturable, and a plan that moves the target of the foot in the air faster than
``GaitTiming.retarget_speed`` lands that step later instead (:meth:`WalkingPatternGenerator._later`). When no
plan ends capturable, the tick says so (counted in ``nonviable``, the plan is marked ``viable = False``) and
plays the least-bad plan, the one that keeps the ZMP support and the footstep box and violates the least (an
exact penalty, :func:`wpg.solver.softened`) first the terminal condition alone (at the timing in force, then at
each candidate timing), then it and the leg's reach.
If that fails too, :meth:`WalkingPatternGenerator.tick` raises
:class:`wpg.errors.QpError`; the WPG's own state stays consistent and the previous plan (``wpg.plan``)
remains valid until its horizon ends (1.6 s by default). The loop keeps playing it, counts the failure
and ticks again at the next period.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .cache import BoundedCache
from .errors import ConfigError, ModelError, QpError, require_finite, require_positive
from .formulations import Formulation, Weights, make_formulation
from .gait import (
    FootGeometry,
    Footprint,
    GaitTiming,
    SupportPattern,
    SupportSchedule,
    Timeline,
    double_support_box,
    rotation,
    support_pattern,
)
from .model import LipmModel, check_state
from .plan import Plan, PlannedStep
from .prediction import NoWrench, WrenchPredictor, make_predictor
from .preview import Preview
from .solver import QpProblem, QpSolver, softened
from .terms import FreeStep, Kinematics, Layout, LegReach, ParamLayout, TerminalCapturePoint, TickData
from .threads import BLAS_THREADS_FROM, ONE_BLAS_THREAD

# The least-bad plan's penalty on each violation [1/m, 1/m^2 in cost units]: above any multiplier of the
# rows it softens in the walks measured (their largest is ~1e1), so a row that can hold does.
SOFT_LINEAR, SOFT_QUADRATIC = 1e3, 1e3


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
        solver: QP backend name: 'daqp' (default: ~20 us a solve here once its workspace is kept for
            the QP structure, ~40 us from scratch) or 'proxsuite' (~165 us warm-started, at the
            tolerance that makes its answers verify).
        prediction: wrench prediction ('constant', 'linear', 'none').
        viability: every plan ends capturable (:class:`wpg.terms.TerminalCapturePoint`) and a tick with no
            such plan plays the least-bad one instead of dropping bounds (see the module docstring); False
            keeps the paper's QP and the relaxation of the leg's reach. ``gait.adapt`` sets it.
    """

    period: float = 0.1
    horizon: int = 16
    model: LipmModel = field(default_factory=LipmModel)
    gait: GaitTiming = field(default_factory=GaitTiming)
    feet: FootGeometry = field(default_factory=FootGeometry)
    weights: Weights = field(default_factory=Weights)
    solver: str = QpSolver.DEFAULT
    prediction: str = "constant"
    viability: bool = False

    def __post_init__(self):
        require_positive("period", self.period)
        if int(self.horizon) != self.horizon or self.horizon < 2:
            raise ConfigError(f"horizon must be an integer >= 2, got {self.horizon!r}")
        self.gait.check_period(self.period)
        if self.gait.adapt:  # re-timing is triggered by the terminal condition: it needs it
            object.__setattr__(self, "viability", True)


def standing_feet(width: float = 0.19, x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> dict[str, Footprint]:
    """Left and right footprints side by side, ``width`` [m] apart, centred at (x, y)."""
    offset = rotation(yaw) @ np.array([0.0, width / 2.0])
    centre = np.array([x, y], dtype=float)
    return {
        "left": Footprint("left", centre + offset, yaw),
        "right": Footprint("right", centre - offset, yaw),
    }


@dataclass(frozen=True)
class _Maps:
    """What a QP structure fixes besides H: ``C``, and ``g = G @ P[g_cols]``, ``[lower; upper] = B @ P[b_cols]``."""

    G: np.ndarray
    g_cols: slice
    C: np.ndarray
    B: np.ndarray
    b_cols: slice
    rows: int


@dataclass(frozen=True)
class _WithoutZmp:
    """What a QP structure keeps without its ZMP heights, per term (None where it does not apply): of each active
    objective and each constraint reading the ZMP row by row, its pieces at heights 0 and 1 (``objectives``,
    ``constraints``: :meth:`WalkingPatternGenerator._without_zmp`); of each constraint that does not read the ZMP,
    its map (C, B, cols) with ``[lower; upper] = B P[cols]`` (``constraint_maps``)."""

    objectives: tuple
    constraints: tuple
    constraint_maps: tuple


_WRENCH_CHANNELS = np.array([0, 1, 3, 4])  # f^x, f^y, n^x, n^y of a wrench [f, n]: the leader's variables


def _vertical(wrench: np.ndarray) -> np.ndarray:
    """The wrench (N, 6) with only its f^z kept."""
    out = np.zeros_like(wrench)
    out[:, 2] = wrench[:, 2]
    out.setflags(write=False)
    return out


def _per_axis(layout: Layout, umat: np.ndarray) -> np.ndarray:
    """(2N, n) Jacobian of a per-axis jerk map ``umat`` (N, N): x rows read the x jerks, y rows the y jerks."""
    N = layout.horizon
    J = np.zeros((2 * N, layout.size))
    J[:N, layout.jerk_axis(0)] = umat
    J[N:, layout.jerk_axis(1)] = umat
    return J


def _trimmed(A: np.ndarray) -> tuple[np.ndarray, slice]:
    """``A`` restricted to the range of the parameter columns it reads, and that range."""
    used = np.flatnonzero(np.any(A != 0.0, axis=0))
    cols = slice(int(used[0]), int(used[-1]) + 1) if len(used) else slice(0, 0)
    A = np.ascontiguousarray(A[:, cols])
    A.setflags(write=False)
    return A, cols


@dataclass
class _Tick:
    """One tick's numbers: the parameter vector and what the QP's structure is made of."""

    t0: float
    layout: Layout
    params: ParamLayout
    p: np.ndarray
    steps: tuple[FreeStep, ...]
    free_index: dict[int, int]
    pattern: SupportPattern
    motion_key: tuple  # what the kinematics but the ZMP's depend on
    kinematics_key: tuple
    zmp_height: np.ndarray
    zmp_offset: np.ndarray
    wrench: np.ndarray
    region_yaw: np.ndarray
    contact_yaw: np.ndarray
    yaws: np.ndarray
    timeline: GaitTiming | Timeline
    com_reference: np.ndarray | None  # the leader's (N, 2, 3) at the samples (eq. 26), else None

    @property
    def structure(self) -> tuple:
        """What the constraint maps depend on besides the formulation."""
        return (self.kinematics_key, *self.structure_without_zmp[1:])

    @property
    def structure_without_zmp(self) -> tuple:
        """What the maps of the constraints that do not read the ZMP depend on besides the formulation."""
        return (
            self.motion_key,
            self.params.key,
            self.pattern.signature,
            self.yaws.tobytes(),
            self.region_yaw.tobytes(),
        )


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
        solver: the QP solver; from ``config.solver`` by default.
        cache_size: entries of each of the WPG's caches (0: nothing is cached, every tick is built afresh).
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
        cache_size: int = 64,
    ):
        self.config = config or WpgConfig()
        cfg = self.config
        self._configured_predictor = predictor or make_predictor(cfg.prediction)
        self.solver = solver or QpSolver(cfg.solver)
        self.preview = Preview(cfg.period, cfg.horizon)
        self.feet = dict(feet or standing_feet())
        if set(self.feet) != {"left", "right"}:
            raise ConfigError(f"feet must be given for ['left', 'right'], got {sorted(self.feet)}")
        self.heading = float(heading)
        self.start_time = float(start_time)
        self.steps_done = 0  # steps that have landed
        self.landed: list[PlannedStep] = []  # each step as planned when it landed, in order
        self.plan: Plan | None = None
        self.last_problem: QpProblem | None = None
        self.relaxations = 0  # ticks solved only without the relaxable constraints
        self.nonviable = 0  # ticks with no plan that ends capturable (viability): the least-bad one played
        self._last_tick: float | None = None
        self._warm: tuple[np.ndarray, np.ndarray] | None = None
        self._history: np.ndarray | None = None  # (w, 2) CoM positions of the last w ticks, oldest first
        self.supports = SupportSchedule(cfg.gait, cfg.period, cfg.horizon, self.start_time)
        self._step_boxes = {side: cfg.feet.step_box(side) for side in ("left", "right")}
        self._cross_boxes = {side: cfg.feet.cross_box(side) for side in ("left", "right")}
        self._sole_half = np.tile(cfg.feet.zmp_half_size, (cfg.horizon, 1))
        self._sole_half_flat = cfg.feet.zmp_half_size.repeat(cfg.horizon)
        self.timeline: GaitTiming | Timeline = cfg.gait  # the step timing in force (re-timed: a Timeline)
        self.retimings = 0  # ticks whose plan needed a new step timing (gait.adapt)
        self._motion: BoundedCache[Kinematics] = BoundedCache(cache_size)  # without the ZMP
        self._kinematics: BoundedCache[Kinematics] = BoundedCache(cache_size)
        self._zmp_base: BoundedCache[np.ndarray] = BoundedCache(cache_size)  # the ZMP's Jacobian at h = 0
        self._costs: BoundedCache[tuple] = BoundedCache(cache_size)
        self._term_costs: BoundedCache[tuple] = BoundedCache(cache_size)  # per objective not reading the ZMP
        self._kept_without_zmp: BoundedCache[_WithoutZmp] = BoundedCache(cache_size)
        self._met_without_zmp: BoundedCache[bool] = BoundedCache(16 * cache_size)  # (kept the second time)
        self._maps: BoundedCache[_Maps] = BoundedCache(cache_size)
        self._seen: BoundedCache[bool] = BoundedCache(16 * cache_size)  # structures met once (maps the second time)
        self._references: BoundedCache[np.ndarray] = BoundedCache(min(cache_size, 4))
        self._wrench_terms: BoundedCache[tuple] = BoundedCache(min(cache_size, 4))
        self._layouts: BoundedCache[Layout] = BoundedCache(cache_size)
        self._patterns: BoundedCache[SupportPattern] = BoundedCache(cache_size)  # of re-timed gaits
        self._param_layouts: BoundedCache[ParamLayout] = BoundedCache(cache_size)
        self._times = self.preview.times  # sample times after the tick [s]
        self.set_formulation(formulation)

    # ----------------------------------------------------------------------------------------------
    def set_formulation(self, formulation: str | Formulation) -> None:
        """Use ``formulation`` from the next tick on (between ticks). The WPG's state carries over: the CoM
        state comes with each tick, and the gait phase, landed footsteps, heading, CoM history and last plan
        stay; so the next plan starts from the measured state and the planned CoM does not jump."""
        if isinstance(formulation, str):
            formulation = make_formulation(formulation, self.config.weights, self.config.feet)
        if self.config.viability and not any(isinstance(c, TerminalCapturePoint) for c in formulation.constraints):
            formulation = dataclasses.replace(
                formulation, constraints=(*formulation.constraints, TerminalCapturePoint())
            )
        self.formulation = formulation
        self.predictor = self._configured_predictor if formulation.sees_wrench else NoWrench()
        self.window = formulation.window
        if self._history is not None and len(self._history) != self.window:  # keep the newest, pad with the oldest
            kept = self._history[-self.window :]
            self._history = np.vstack([np.repeat(kept[:1], self.window - len(kept), axis=0), kept])
        self._warm = None
        self._anchor: np.ndarray | None = None  # the follower's spring anchor, set at its first tick

    def _check_side(self, side: str) -> None:
        if side not in self.feet:
            raise ConfigError(f"unknown foot {side!r}; valid: ['left', 'right']")

    def land(self, side: str, footprint: Footprint) -> None:
        """Replace a known footprint by its measured pose (closed loop: a step that landed, or with the controller's
        sole feedback a sole on the ground that slid or turned, reported before the tick)."""
        self._check_side(side)
        self.feet[side] = footprint

    def _commit_landings(self, t: float) -> None:
        """Steps whose landing time has passed become known footprints (from the last plan)."""
        timing = self.timeline
        while timing.steps is None or self.steps_done < timing.steps:
            landing = self.start_time + timing.landing_time(self.steps_done)
            if landing > t + 1e-9:
                break
            step = self._planned(self.steps_done)
            if step is None:
                raise ModelError(f"step {self.steps_done} landed at {landing:.3f} s but no plan holds it")
            self._commit(step)

    def _commit(self, step: PlannedStep) -> None:
        """Step ``steps_done`` has landed on ``step.target``: a known footprint from now on."""
        self.feet[step.side] = step.target
        self.landed.append(step)
        self.steps_done += 1

    def _planned(self, j: int) -> PlannedStep | None:
        """Step j as the last plan holds it, or None."""
        return next((s for s in (self.plan.steps if self.plan else ()) if s.index == j), None)

    def _shifted_history(self, state: np.ndarray) -> np.ndarray:
        """The CoM history (w, 2) shifted by one tick, ending with the current position."""
        if self._history is None:  # before the walk the robot stood still
            return np.tile(state[:, 0], (self.window, 1))
        return np.vstack([self._history[1:], state[None, :, 0]])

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
        if self.last_problem is not None and self.last_problem.size[0] < BLAS_THREADS_FROM:
            return self._tick(t, com_state, wrench, command)
        with ONE_BLAS_THREAD:  # (its matrices are too small for BLAS threads: wpg.threads)
            return self._tick(t, com_state, wrench, command)

    def _tick(self, t: float, com_state, wrench, command) -> Plan:
        """:meth:`tick`."""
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
        if self.formulation.impedance is not None and self._anchor is None:
            self._anchor = state[:, 0].copy()
        if self._history is None:
            self._history = self._shifted_history(state)
        else:  # in place: the shift of _shifted_history
            self._history[:-1] = self._history[1:]
            self._history[-1] = state[:, 0]

        tick = self._numbers(t, state, wrench, command, self._history, self.timeline)
        problem = self._problem(tick)
        build_us = (time.perf_counter() - build_start) * 1e6
        warm = self._warm if self._warm is not None and self._warm[0].shape == (tick.layout.size,) else None
        viable, retimed_now, tried = True, False, []  # (a tick counts once in retimings)
        try:
            solution = self.solver.solve(problem, warm)
            relaxed = False
        except QpError:
            relaxed = False
            if self.config.viability:
                self.last_problem = problem
                retimed, tried = self._retimed(t, state, wrench, command) if self.config.gait.adapt else (None, [])
                if retimed is not None:
                    tick, problem, solution = retimed
                    retimed_now = True
                else:
                    tick, solution, problem = self._least_bad([(tick, problem), *tried])
                    viable = False
                    self.nonviable += 1
                self.timeline = tick.timeline
            elif not self.formulation.relaxable:
                raise
            else:
                # Second chance without the approximate constraints (the leg's reach): a plan that may ask
                # the whole-body controller for a long step beats none.
                self.last_problem = problem
                problem = self._problem(tick, relax=True)
                solution = self.solver.solve(problem, None)
                relaxed = True
                self.relaxations += 1
        if viable and not relaxed and self.config.gait.adapt and self.config.gait.retarget_speed is not None:
            failed = {candidate.timeline for candidate, _ in tried}  # (found infeasible by _retimed)
            later = self._later(t, state, wrench, command, tick, solution, failed)
            if later is not None:
                tick, problem, solution = later
                self.timeline = tick.timeline
                retimed_now = True
        self.retimings += int(retimed_now)
        self._warm = (solution.x, solution.y) if not relaxed and viable else None
        plan = self._plan(tick, state, solution)
        plan.relaxed, plan.viable = relaxed, viable
        plan.build_us, plan.solve_us = build_us, solution.solve_time_us
        self.plan = plan
        self.last_problem = problem
        return plan

    def _retimed(self, t0: float, state: np.ndarray, wrench: np.ndarray, command: np.ndarray):
        """The first candidate timing (:meth:`_candidates`, nearest the timing in force first) whose QP, the
        terminal capture point included, has a verified answer: (its tick, QP, solution), or None; and the
        (tick, QP) of the candidates that failed."""
        tried = []
        for tick, problem, solution in self._solved_candidates(t0, state, wrench, command, self._candidates(t0)):
            if solution is not None:
                return (tick, problem, solution), tried
            tried.append((tick, problem))
        return None, tried

    def _solved_candidates(self, t0: float, state: np.ndarray, wrench: np.ndarray, command: np.ndarray, timelines):
        """Per timeline, solved one at a time as asked for: (its tick, QP, verified solution or None if it failed)."""
        for timeline in timelines:
            tick = self._numbers(t0, state, wrench, command, self._history, timeline)
            problem = self._problem(tick)
            try:
                yield tick, problem, self.solver.solve(problem, None)
            except QpError:
                yield tick, problem, None

    def _retarget(self, t0: float, tick: _Tick, solution) -> float:
        """How much faster [m/s] than ``GaitTiming.retarget_speed`` the tick's answer moves the target of the step in
        the air from the last plan's, over the time left to its touch-down (<= 0: within; 0 with no step in the air);
        the part of the move back against the swing weighs ``GaitTiming.retarget_against``."""
        a, last = self.steps_done, self._planned(self.steps_done)
        in_air = last is not None and last.liftoff_time < t0 - 1e-9 and last.side == tick.timeline.swing_side(a)
        if a not in tick.free_index or not in_air:
            return 0.0
        x, layout, i = solution.x, tick.layout, tick.free_index[a]
        target = np.array([x[layout.step_axis(0).start + i], x[layout.step_axis(1).start + i]])
        left = self.start_time + tick.timeline.landing_time(a) - t0
        moved, swing = target - last.target.position, last.target.position - last.start.position
        length = float(np.linalg.norm(swing))
        against = max(0.0, -float(moved @ swing) / length) if length > 1e-9 else 0.0
        cost = float(np.linalg.norm(moved)) + (self.config.gait.retarget_against - 1.0) * against
        return cost / left - self.config.gait.retarget_speed

    def _later(
        self,
        t0: float,
        state: np.ndarray,
        wrench: np.ndarray,
        command: np.ndarray,
        tick: _Tick,
        solution,
        failed: set[Timeline],
    ):
        """``GaitTiming.retarget_speed``'s law: when the tick's answer moves the target of the step in the air too fast,
        the first later landing of that step (candidate timings, nearest first; no cross-over; the step being in the
        air, none swaps the order) whose plan ends capturable and moves it within the law, else the one that moves it
        the slowest if slower than the tick's answer: (its tick, QP, solution), else None. The timings in ``failed``
        (infeasible at this tick, :meth:`_retimed`) are not solved again. None too while the yaw moment of the
        ``wrench`` (6,) exceeds what the stance sole holds (``GaitTiming.retarget_torsion``)."""
        excess = self._retarget(t0, tick, solution)
        if excess <= 0.0:
            return None
        torsion, model = self.config.gait.retarget_torsion, self.config.model
        if torsion is not None and abs(wrench[5]) > torsion * (model.mass * model.gravity - wrench[2]):
            return None
        a, land = self.steps_done, tick.timeline.landing_time(self.steps_done)
        best = None
        timelines = (
            timeline
            for timeline in self._candidates(t0)
            if timeline.landing_time(a) > land + 1e-9 and not timeline.crossing and timeline not in failed
        )
        for later, problem, answer in self._solved_candidates(t0, state, wrench, command, timelines):
            if answer is None:
                continue
            over = self._retarget(t0, later, answer)
            if over <= 0.0:
                return later, problem, answer
            if over < excess:
                excess, best = over, (later, problem, answer)
        return best

    def _candidates(self, t0: float) -> list[Timeline]:
        """Re-timings of the next step to land (a) and of the one after it (``GaitTiming.adapt``), nearest the
        timing in force first (landing of a, then single support of a + 1, then lift-off of a).

        Step a lifts off when the timing in force says or, still on the ground, now; its single support is a
        whole number of periods in ``[min_single_support, max_single_support]`` [s] and it lands one period
        from now at the earliest (the swing foot is re-timed, not teleported); step a + 1 swings for the base's
        single support or the shortest one. The double supports stay the base's. With both feet on the ground,
        the step order may swap too: the foot that landed last steps again (after the timing changes of the
        same landing time). Last come the same candidates with step a a cross-over step
        (:meth:`wpg.gait.FootGeometry.cross_box`), when ``feet.cross_y > 0``.
        """
        gait, T, timing = self.config.gait, self.config.period, self.timeline
        a = self.steps_done
        if gait.steps is not None and a >= gait.steps:
            return []
        now = t0 - self.start_time
        lift, land = timing.liftoff_time(a), timing.landing_time(a)
        following = (
            (timing.landing_time(a + 1) - timing.liftoff_time(a + 1))
            if gait.steps is None or a + 1 < gait.steps
            else 0.0
        )
        singles = T * np.arange(round(gait.min_single_support / T), round(gait.max_single_support / T) + 1)
        swapped = getattr(timing, "swapped", False)
        crosses = (False, True) if self.config.feet.cross_y > 0.0 else (False,)
        grounded = lift > now + 1e-9
        ranked = []
        for start in (lift, now) if grounded else (lift,):
            for single in singles:
                if start + single < now + T - 1e-9:
                    continue
                for after in dict.fromkeys((gait.single_support, gait.min_single_support)):
                    for swap, cross in itertools.product((False, True) if grounded else (False,), crosses):
                        deviation = (abs(start + single - land), abs(after - following), abs(start - lift))
                        if swap or cross or max(deviation) > 1e-9:
                            change = (cross, deviation[0], swap, *deviation[1:], single)
                            timeline = Timeline(gait, a, start, (float(single), after), swapped != swap, cross)
                            ranked.append((change, timeline))
        return [timeline for _, timeline in sorted(ranked, key=lambda r: r[0])]

    def _least_bad(self, options: list[tuple[_Tick, QpProblem]]):
        """The plan when none ends capturable: a tick's QP with the terminal condition soft, at the timing in
        force (``options[0]``) and then at each candidate timing; else with the leg's reach soft too, at the
        timing in force (:func:`wpg.solver.softened`). The ZMP support and the footstep box stay hard.

        Returns:
            The tick, the verified solution (x, then the slacks) and the softened problem.

        Raises:
            QpError: no level could be solved.
        """
        error = None
        for soft, choices in (((TerminalCapturePoint,), options), ((TerminalCapturePoint, LegReach), options[:1])):
            for tick, problem in choices:
                relaxed = softened(problem, self._rows(tick, soft), SOFT_LINEAR, SOFT_QUADRATIC)
                try:
                    return tick, self.solver.solve(relaxed, None), relaxed
                except QpError as exc:
                    error = exc
        raise error

    def _rows(self, tick: _Tick, kinds: tuple[type, ...]) -> np.ndarray:
        """Rows of the tick's QP that belong to constraints of the types ``kinds``, in the QP's order."""
        data, column, rows, start = self._data(tick), tick.p[:, None], [], 0
        for c in self.formulation.constraints:
            count = c.bounds(data, column)[0].shape[0]
            if isinstance(c, kinds):
                rows.append(np.arange(start, start + count))
            start += count
        return np.concatenate(rows)

    def build(self, t: float, com_state, wrench=None, command=(0.0, 0.0, 0.0)) -> tuple[QpProblem, TickData]:
        """The QP that a tick at t [s] would solve now, and its :class:`TickData`, without changing the WPG
        (inspection and tests; :meth:`tick` also advances the heading, landings and CoM history first)."""
        state = check_state(com_state)
        wrench = np.zeros(6) if wrench is None else np.asarray(wrench, dtype=float)
        command = np.asarray(command, dtype=float)
        tick = self._numbers(t, state, wrench, command, self._shifted_history(state), self.timeline)
        return self._problem(tick), self._data(tick)

    # ----------------------------------------------------------------------------------------------
    def _free_steps(self, t0: float, timing: GaitTiming | Timeline) -> dict[int, int]:
        """Steps not landed yet that land strictly inside the horizon: {step index: free variable index}."""
        end = t0 + float(self._times[-1]) - 1e-9
        free: dict[int, int] = {}
        j = self.steps_done
        while (timing.steps is None or j < timing.steps) and self.start_time + timing.landing_time(j) < end:
            free[j] = len(free)
            j += 1
        return free

    def _known(self, j: int, timing: GaitTiming | Timeline) -> Footprint:
        """The footprint on the ground of the foot that moves in step j (for j < steps_done + 2) in ``timing``
        (a step order swapped at step a: the foot that moved in step a - 1 moves again)."""
        return self.feet[timing.swing_side(j)]

    def _foot_yaws(
        self, t0: float, free: dict[int, int], yaw_rate: float, timing: GaitTiming | Timeline
    ) -> dict[int, float]:
        """Yaw [rad] of the known feet and of each free step, fixed before the QP from the yaw-rate command
        (keeps the problem linear, eq. 10), each within ``step_yaw_max`` of the previous foot."""
        limit = self.config.feet.step_yaw_max
        yaw_of = {j: self._known(j, timing).yaw for j in range(self.steps_done - 2, self.steps_done)}
        for j in free:
            desired = self.heading + yaw_rate * (self.start_time + timing.landing_time(j) - t0)
            delta = math.remainder(desired - yaw_of[j - 1], math.tau)
            yaw_of[j] = yaw_of[j - 1] + min(max(delta, -limit), limit)
        return yaw_of

    def _velocity_reference(self, t0: float, command: np.ndarray, timing: GaitTiming | Timeline) -> np.ndarray:
        """The velocity reference block of P (2N): per sample, or its mean over the objective's window,
        in the world frame; zero after the last step of a finite gait has landed (with no step left, the
        CoM must come to rest over the feet)."""
        N, T, w = self.config.horizon, self.config.period, self.window
        k = np.arange(2 - w, N + 1)  # samples 2 - w .. N: the past ones for windowed tracking
        steps = timing.steps  # a finite gait stops at the landing of its last step (or at its start)
        if steps is None:
            walking = len(k)
        else:
            stop = self.start_time + (timing.landing_time(steps - 1) if steps else 0.0)
            walking = int(np.count_nonzero(t0 + T * k <= stop + 1e-9))

        def build():
            heading = self.heading + command[2] * T * k
            c, s = np.cos(heading), np.sin(heading)
            ref = np.stack([c * command[0] - s * command[1], s * command[0] + c * command[1]], axis=1)
            ref[walking:] = 0.0
            if w == 1:
                return ref.T.reshape(-1)
            csum = np.vstack([np.zeros((1, 2)), np.cumsum(ref, axis=0)])
            return ((csum[w:] - csum[:-w]) / w).T.reshape(-1)

        return self._references.get((self.heading, *command.tolist(), walking, w), build)

    def _numbers(
        self,
        t0: float,
        state: np.ndarray,
        wrench: np.ndarray,
        command: np.ndarray,
        history: np.ndarray,
        timing: GaitTiming | Timeline,
    ) -> _Tick:
        """The tick's parameter vector P and the pieces of its QP's structure, with the step timing ``timing``."""
        cfg = self.config
        N = cfg.horizon
        free = self._free_steps(t0, timing)
        form = self.formulation
        bounds = form.wrench_bounds
        layout_key = (len(free), bounds is not None, bounds is not None and bounds.torque > 0.0)
        layout = self._layouts.get(layout_key, lambda: Layout(N, *layout_key))
        yaw_of = self._foot_yaws(t0, free, float(command[2]), timing)

        steps, step_params = [], []  # the free steps, and their (previous position, lower, upper)
        for j in free:
            side = timing.swing_side(j)
            previous_free = free.get(j - 1, -1)
            steps.append(FreeStep(j, side, yaw_of[j], previous_free, yaw_of[j - 1]))
            previous = self._known(j - 1, timing).position if previous_free < 0 else np.zeros(2)
            crossing = getattr(timing, "crossing", False) and j == timing.anchor
            box = (self._cross_boxes if crossing else self._step_boxes)[side]
            if j == self.steps_done and cfg.gait.adapt and cfg.gait.swing_speed is not None:
                box = self._swing_box(t0, j, timing, previous, yaw_of[j - 1], box)
            step_params += (previous, *box)

        # Support region of each sample: centre, yaw, half-size; then every contact's position and yaw.
        pattern = self._pattern(t0, timing, len(free))
        feet = np.zeros((2 + len(free), 2))  # the feet on the ground, then free steps (0: variables)
        feet[0] = self._known(self.steps_done - 2, timing).position
        feet[1] = self._known(self.steps_done - 1, timing).position
        yaws = np.array([yaw_of[j] for j in range(self.steps_done - 2, self.steps_done + len(free))])
        positions, yaws_at = feet[pattern.rows], yaws[pattern.rows]  # of the samples, then the contacts
        centre, contact_position = positions[:N], positions[N:]
        region_yaw, contact_yaw = yaws_at[:N], yaws_at[N:]
        half = self._sole_half
        if pattern.double:
            half = half.copy()
            for k, a, b in pattern.double:
                box = double_support_box(
                    self._known(self.steps_done + a, timing), self._known(self.steps_done + b, timing), cfg.feet
                )
                centre[k], region_yaw[k], half[k] = box

        # The wrench over the horizon and its part of eq. (8): ZMP heights and offsets.
        predicted = self.predictor.predict(t0, wrench, t0 + self._times)
        if form.wrench_variable:  # the QP chooses the wrench; only its f^z is prescribed (eq. 27)
            predicted = self._wrench_terms.get(("prescribed", predicted.tobytes()), lambda: _vertical(predicted))
        h, offset = self._wrench_terms.get(predicted.tobytes(), lambda: cfg.model.zmp_terms(predicted))
        motion_key = (layout, pattern.centre_var.tobytes(), self._force_model())
        kinematics_key = (motion_key, h.tobytes())

        impedance = form.impedance is not None
        # wrench variables per sample, when the wrench's change is weighed (eq. 29's rate term)
        channels = (layout.wrench_slice.stop - layout.wrench_slice.start) // N if form.weighs_wrench_rate else 0
        sizes = (N, self.window, len(free), len(pattern.contact_sample), form.trajectory is not None, impedance)
        sizes += (channels,)
        params = self._param_layouts.get(sizes, lambda: ParamLayout(*sizes))
        p = np.empty(params.size)
        p[params.velocity_ref] = self._velocity_reference(t0, command, timing)
        p[params.past_positions] = history.reshape(-1)
        p[params.state] = state.reshape(-1)
        np.subtract(offset.T, centre.T, out=p[params.zmp_shift].reshape(2, N))
        p[params.half_size] = half.T.reshape(-1) if pattern.double else self._sole_half_flat
        if step_params:
            p[params.steps] = np.concatenate(step_params)
        p[params.contact_position] = contact_position.reshape(-1)
        p[params.one] = 1.0
        if impedance:
            p[params.force] = predicted[:, :2].T.reshape(-1)
            p[params.anchor] = state[:, 0] if self._anchor is None else self._anchor
        if channels:
            p[params.previous_wrench] = self._previous_wrench(wrench)[_WRENCH_CHANNELS[:channels]]
        reference = None if form.trajectory is None else form.trajectory.sample(t0 + self._times)
        if reference is not None:  # (N, 2, 3) -> positions, velocities, accelerations; x rows then y rows
            p[params.com_reference] = reference.transpose(2, 1, 0).reshape(-1)
        return _Tick(
            t0,
            layout,
            params,
            p,
            tuple(steps),
            free,
            pattern,
            motion_key,
            kinematics_key,
            h,
            offset,
            predicted,
            region_yaw,
            contact_yaw,
            yaws,
            timing,
            reference,
        )

    def _previous_wrench(self, measured: np.ndarray) -> np.ndarray:
        """The wrench (6,) the leader asked over the period just played (the last plan's first sample), for
        :class:`wpg.terms.WrenchRate`; the ``measured`` one when the last plan chose none (the first tick, or
        the first after a switch to the leader)."""
        if self.plan is None or self.plan.wrench_reference is None:
            return measured
        return self.plan.wrench_reference[0]

    def _swing_box(self, t0: float, j: int, timing, previous: np.ndarray, yaw: float, box) -> tuple:
        """Step j's box (lower, upper) (2,) [m] in the frame (yaw [rad]) of the support foot at ``previous`` (2,) [m],
        cut to what the swing foot reaches (``GaitTiming.swing_speed`` v): within v times its single support of
        the footprint it lifts off from and, once in the air, within v times the time to touch-down of the last
        plan's target. Where that leaves nothing, the cut's edge nearest the box (the foot goes where it can)."""
        v, now = self.config.gait.swing_speed, t0 - self.start_time
        lift, land = timing.liftoff_time(j), timing.landing_time(j)
        rot = rotation(yaw)
        centres = [(self._known(j, timing).position, v * (land - lift))]
        planned = self._planned(j)
        if planned is not None and lift < now - 1e-9 and planned.side == timing.swing_side(j):
            centres.append((planned.target.position, v * max(land - now, 0.0)))
        lower, upper = box
        cut_lo, cut_hi = np.full(2, -np.inf), np.full(2, np.inf)
        for centre, reach in centres:
            local = rot.T @ (centre - previous)
            cut_lo, cut_hi = np.maximum(cut_lo, local - reach), np.minimum(cut_hi, local + reach)
        cut_hi = np.maximum(cut_hi, cut_lo)  # two cuts that do not meet: the first's edge nearest the second
        lo, hi = np.maximum(lower, cut_lo), np.minimum(upper, cut_hi)
        empty = lo > hi  # the foot cannot reach the box: the reach wins (eq. 19's box is the approximation)
        lo[empty] = hi[empty] = np.where(cut_lo > upper, cut_lo, cut_hi)[empty]
        return lo, hi

    def _pattern(self, t0: float, timing: GaitTiming | Timeline, free: int) -> SupportPattern:
        """The support pattern of the tick at t0 [s] with ``free`` free steps: the schedule's for the base gait,
        else from the re-timed phases of the samples (cached by what it depends on)."""
        if timing is self.config.gait:
            return self.supports.pattern(t0, self.steps_done, free)
        times = t0 - self.start_time + self._times
        kinds, js = timing.sample_phases(times, self.config.period)
        rel = js - self.steps_done
        return self._patterns.get((kinds.tobytes(), rel.tobytes(), free), lambda: support_pattern(kinds, rel, free))

    def _motion_of(self, tick: _Tick) -> Kinematics:
        """The horizon's Jacobians and state maps (eq. 9-11) of the tick's structure but the ZMP's, which depends on
        the ZMP heights too (``zmp`` None; cached under the structure without them)."""

        def build() -> Kinematics:
            layout, pv = tick.layout, self.preview
            # maps from the state [x, x', x'', y, y', y''] to the zero-jerk responses, x rows then y rows
            S_pos, S_vel, S_acc = (np.kron(np.eye(2), m) for m in (pv.pos_x, pv.vel_x, pv.acc_x))
            J_pos, J_vel = _per_axis(layout, pv.pos_u), _per_axis(layout, pv.vel_u)
            J_force, S_force = self._force_jacobians(layout, J_pos, J_vel, S_pos, S_vel)
            k = Kinematics(
                position=(J_pos, S_pos),
                velocity=(J_vel, S_vel),
                acceleration=(_per_axis(layout, pv.acc_u), S_acc),
                zmp=None,
                force=(J_force, S_force),
            )
            for pair in (k.position, k.velocity, k.acceleration, k.force):
                for m in pair:
                    m.setflags(write=False)
            return k

        return self._motion.get(tick.motion_key, build)

    def _kinematics_of(self, tick: _Tick, keep: bool = True) -> Kinematics:
        """:meth:`_motion_of` with the ZMP's pair (eq. 6, 9) of the tick's ZMP heights (cached when ``keep``).
        The pair is affine in the heights h (``O_u = pos_u - h acc_u``, ``c^z / (m g - f^z) = h / m``): from the
        motion's Jacobians, row-scaled by h, with the same float operations as assembling O_u, O_x afresh."""

        def build() -> Kinematics:
            layout, motion = tick.layout, self._motion_of(tick)
            base = self._zmp_base.get(tick.motion_key, lambda: self._zmp_base_of(tick, motion))
            h = tick.zmp_height
            h2 = np.tile(h, 2)[:, None]
            J_zmp = base - h2 * motion.acceleration[0]  # O_u on the jerks, -1 on the support centres' steps
            S_zmp = motion.position[1] - h2 * motion.acceleration[1]  # O_x
            if tick.motion_key[2]:  # the wrench's ZMP offset (eq. 6), where the wrench depends on X or on the state
                J_force, S_force = motion.force
                cz_load = np.tile(h / self.config.model.mass, 2)[:, None]  # c^z / (m g - f^z) [m/N]
                J_zmp += cz_load * J_force
                S_zmp += cz_load * S_force
            if layout.wrench_torque:  # + n^y / (m g - f^z) on x, - n^x / (m g - f^z) on y (entries 0 until now)
                inverse_load = h / (self.config.model.mass * self.config.model.com_height)
                x_rows, y_rows = self._torque_entries(layout)
                J_zmp[x_rows] = inverse_load
                J_zmp[y_rows] = -inverse_load
            J_zmp.setflags(write=False)
            S_zmp.setflags(write=False)
            return Kinematics(motion.position, motion.velocity, motion.acceleration, (J_zmp, S_zmp), motion.force)

        if keep:
            return self._kinematics.get(tick.kinematics_key, build)
        return self._kinematics.lookup(tick.kinematics_key) or build()

    @staticmethod
    @functools.lru_cache(maxsize=8)
    def _torque_entries(layout: Layout) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """(rows, columns) of the ZMP's x rows on n^y and of its y rows on n^x, sample by sample."""
        N, k = layout.horizon, np.arange(layout.horizon)
        return (k, layout.torque_axis(1).start + k), (N + k, layout.torque_axis(0).start + k)

    @staticmethod
    def _zmp_base_of(tick: _Tick, motion: Kinematics) -> np.ndarray:
        """The ZMP's Jacobian at h = 0: the CoM position's, -1 on the step that centres each sample's support."""
        layout, N = tick.layout, tick.layout.horizon
        base = motion.position[0].copy()
        centre_var = tick.pattern.centre_var
        rows = np.flatnonzero(centre_var >= 0)
        base[rows, layout.step_axis(0).start + centre_var[rows]] = -1.0
        base[N + rows, layout.step_axis(1).start + centre_var[rows]] = -1.0
        base.setflags(write=False)
        return base

    def _force_model(self) -> tuple:
        """What the horizontal force over the horizon depends on, besides the parameters: nothing (a predicted
        constant), the QP's variables (leader, eq. 27), or the robot's motion (a spring partner's gains)."""
        if self.formulation.wrench_variable:
            return ("variable",)
        gains = getattr(self.predictor, "gains", None)
        return () if gains is None else ("partner", *gains)

    def _force_jacobians(self, layout: Layout, J_pos, J_vel, S_pos, S_vel) -> tuple[np.ndarray, np.ndarray]:
        """(J, S) of the part of the horizontal force (2N) that depends on X and on the CoM state."""
        N, n = layout.horizon, layout.size
        J, S = np.zeros((2 * N, n)), np.zeros((2 * N, 6))
        model = self._force_model()
        if model == ("variable",):
            J[np.arange(N), layout.force_axis(0).start + np.arange(N)] = 1.0
            J[N + np.arange(N), layout.force_axis(1).start + np.arange(N)] = 1.0
        elif model:  # f_k = f_0 - k (c_k - c_0) - b (c'_k - c'_0)
            k, b = model[1:]
            J, S = -k * J_pos - b * J_vel, -k * S_pos - b * S_vel
            for axis in (0, 1):
                S[axis * N : (axis + 1) * N, 3 * axis] += k
                S[axis * N : (axis + 1) * N, 3 * axis + 1] += b
        return J, S

    def _data(self, tick: _Tick, zmp: bool = True, keep: bool = True) -> TickData:
        """The tick's :class:`TickData`; without the ZMP (``zmp`` False), what the terms that do not read it see
        (``keep``: the kinematics with the ZMP are cached)."""
        return TickData(
            layout=tick.layout,
            params=tick.params,
            period=self.config.period,
            kinematics=self._kinematics_of(tick, keep) if zmp else self._motion_of(tick),
            region_yaw=tick.region_yaw,
            steps=tick.steps,
            contact_sample=tick.pattern.contact_sample,
            contact_free=tick.pattern.contact_free,
            contact_yaw=tick.contact_yaw,
            p=tick.p,
            zmp_height=tick.zmp_height if zmp else None,
        )

    def _constraints(self, relax: bool) -> tuple:
        """The formulation's constraints, without the relaxable ones when ``relax``."""
        return tuple(c for c in self.formulation.constraints if not (relax and c.relaxable))

    def _problem(self, tick: _Tick, relax: bool = False) -> QpProblem:
        """The tick's QP. ``H`` is kept per cost structure and formulation. ``g``, ``C`` and the bounds come
        from maps kept for a structure met before (a periodic walk meets each one again one step later);
        a structure met for the first time (every tick of a turning walk: the yaws change) has its terms
        evaluated at this tick's P instead, which costs less than building its maps. So is a tick whose ZMP heights
        differ from the last plan's (a measured f^z), but for the terms that do not read the ZMP: their parts of ``H``
        and ``g`` and their rows come from what is kept for the structure without the heights, and so do those of the
        terms that read the ZMP row by row, as their pieces at heights 0 and 1 (:meth:`_without_zmp`), both from the
        structure's second such tick on. Nothing is kept under the tick's own heights (the next tick brings others)."""
        form, p, column = self.formulation, tick.p, tick.p[:, None]
        moved = self.plan is not None and bool((tick.zmp_height != self.plan.zmp_height).any())
        built: dict[bool, TickData] = {}
        residuals: dict[int, np.ndarray] = {}  # of the objectives reading the ZMP, evaluated at P for H

        def data(zmp: bool = True) -> TickData:  # built at most once each, and only when something is missing
            if zmp not in built:
                built[zmp] = self._data(tick, zmp, keep=not moved)
            return built[zmp]

        if moved:
            # what is kept for the structure without the heights is built the second time it is met, by the first
            # part of the QP that needs it (on MuJoCo, of 26 structures in fig3_leader_hands 18 are met once, 8
            # twelve or thirteen times)
            kept_key = (form.key, relax, tick.structure_without_zmp)
            again = kept_key in self._met_without_zmp
            self._met_without_zmp.put(kept_key, True)
            h = tick.zmp_height  # (scales the pieces of the terms reading the ZMP row by row, wpg.terms.zmp_rows)

        looked_up: list[_WithoutZmp | None] = []

        def without_zmp() -> _WithoutZmp | None:  # looked up (or built) once, when first needed
            if not moved:
                return None
            if not looked_up:
                found = self._kept_without_zmp.lookup(kept_key)
                if found is None and again:
                    found = self._kept_without_zmp.put(kept_key, self._without_zmp(tick, relax, data(False)))
                looked_up.append(found)
            return looked_up[0]

        def term_costs() -> tuple:
            """Of each objective that does not read the ZMP (else None): W J^T, W J^T J, and its residual's map
            ``r = R P[cols]`` as (R, cols); then the sum of the W J^T J before the first objective reading the ZMP,
            and how many they are."""
            parts, identity = [], np.eye(tick.params.size)
            for term in form.active_objectives:
                if term.reads_zmp:
                    parts.append(None)
                else:  # on the identity: J (the structure's) and the residual's map at once
                    J, R = term.residual(data(False), identity)
                    WJt = term.weight * J.T
                    parts.append((WJt, WJt @ J, *_trimmed(R)))
            leading = next((i for i, part in enumerate(parts) if part is None), len(parts))
            prefix = 0
            for part in parts[:leading]:  # (summed in the objectives' order, as below)
                prefix = prefix + part[1]
            return tuple(parts), prefix, leading

        costs_key = (form.key, tick.motion_key, tick.params.key)

        def hessian() -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
            parts, H, leading = self._term_costs.get(costs_key, term_costs)
            weighted = tuple(part[0] for part in parts[:leading])
            for i, (term, part) in enumerate(zip(form.active_objectives, parts, strict=True)):
                if i < leading:
                    continue
                if part is None:
                    without = without_zmp()
                    if without is not None and without.objectives[i] is not None:
                        J0, J1, R0, R1, cols, rows = without.objectives[i]
                        hr = h[rows]
                        J = J0 + hr[:, None] * J1
                        residuals[i] = (R0 @ p[cols] + hr * (R1 @ p[cols]))[:, None]
                    else:
                        J, residuals[i] = term.residual(data(), column)
                    WJt = term.weight * J.T
                    part = (WJt, WJt @ J)
                H, weighted = H + part[1], (*weighted, part[0])
            return H, weighted

        if moved:  # (looked up all the same: the heights may come back)
            H, weighted = self._costs.lookup((form.key, tick.kinematics_key, tick.params.key)) or hessian()
        else:
            H, weighted = self._costs.get((form.key, tick.kinematics_key, tick.params.key), hessian)
        key = (form.key, relax, tick.structure)
        maps = self._maps.lookup(key)
        if maps is None and key in self._seen:
            maps = self._maps.put(key, self._parametric_maps(data(), weighted, relax))
        if maps is not None:
            bounds = maps.B @ p[maps.b_cols]
            return QpProblem(H, maps.G @ p[maps.g_cols], maps.C, bounds[: maps.rows], bounds[maps.rows :])
        if not moved:
            self._seen.put(key, True)
        # new ZMP heights (a measured f^z): the objectives that do not read the ZMP from their residuals' maps
        costs = self._term_costs.lookup(costs_key) if moved else None
        parts = costs[0] if costs is not None else (None,) * len(weighted)
        g = 0
        for i, (term, WJt, part) in enumerate(zip(form.active_objectives, weighted, parts, strict=True)):
            if part is None:
                r = residuals[i] if i in residuals else term.residual(data(), column)[1]
                g = g - WJt @ r[:, 0]
            else:
                R, cols = part[2:]
                g = g - WJt @ (R @ p[cols])
        constraints, pieces, without = self._constraints(relax), [], without_zmp()
        maps_of = without.constraint_maps if without is not None else (None,) * len(constraints)
        for j, (c, part) in enumerate(zip(constraints, maps_of, strict=True)):
            if part is None and without is not None and without.constraints[j] is not None:
                C0, C1, B0, B1, cols, rows = without.constraints[j]
                hr = h[rows]
                C = C0 + hr[:, None] * C1
                bounds = B0 @ p[cols] + np.concatenate([hr, hr]) * (B1 @ p[cols])
                pieces.append((C, bounds[: len(C)], bounds[len(C) :]))
            elif part is None:
                C, lower, upper = c.bounds(data(), column)
                pieces.append((C, lower[:, 0], upper[:, 0]))
            else:
                C, B, cols = part
                bounds = B @ p[cols]
                pieces.append((C, bounds[: len(C)], bounds[len(C) :]))
        C = np.vstack([b[0] for b in pieces])
        lower, upper = (np.concatenate([b[i] for b in pieces]) for i in (1, 2))
        return QpProblem(H, g, C, lower, upper)

    def _without_zmp(self, tick: _Tick, relax: bool, motion: TickData) -> _WithoutZmp:
        """What the tick's structure keeps without its ZMP heights (``motion``: its data without the ZMP). Of each
        active objective and each constraint reading the ZMP row by row (``zmp_rows``), on the identity:
        ``(J0, J1, R0, R1, cols, rows)``, ``J = J0 + diag(h[rows]) J1`` and ``r = (R0 + diag(h[rows]) R1) P[cols]``;
        ``(C0, C1, B0, B1, cols, rows)``, likewise for C and ``[lower; upper]``: from the terms at ZMP heights 0
        and 1. Of each constraint that does not read the ZMP, its map (:meth:`_constraint_maps_of`)."""
        form = self.formulation
        N, identity = tick.layout.horizon, np.eye(tick.params.size)
        at = []
        for value in (0.0, 1.0):
            h = np.full(N, value)
            at_h = dataclasses.replace(tick, zmp_height=h, kinematics_key=(tick.motion_key, h.tobytes()))
            at.append(self._data(at_h, keep=False))
        objectives = []
        for term in form.active_objectives:
            rows = term.zmp_rows(at[0]) if term.reads_zmp else None
            if rows is None:
                objectives.append(None)
                continue
            (J0, R0), (J1, R1) = (term.residual(d, identity) for d in at)
            R, cols = _trimmed(np.vstack([R0, R1 - R0]))
            objectives.append((J0, J1 - J0, R[: len(R0)], R[len(R0) :], cols, rows))
        constraints = []
        for c in self._constraints(relax):
            rows = c.zmp_rows(at[0]) if c.reads_zmp else None
            if rows is None:
                constraints.append(None)
                continue
            (C0, lo0, up0), (C1, lo1, up1) = (c.bounds(d, identity) for d in at)
            B0, B1 = np.vstack([lo0, up0]), np.vstack([lo1, up1])
            B, cols = _trimmed(np.vstack([B0, B1 - B0]))
            constraints.append((C0, C1 - C0, B[: len(B0)], B[len(B0) :], cols, rows))
        maps = self._constraint_maps_of(motion, self._constraints(relax))
        return _WithoutZmp(tuple(objectives), tuple(constraints), maps)

    @staticmethod
    def _constraint_maps_of(data: TickData, constraints: tuple) -> tuple:
        """Of each constraint that does not read the ZMP (else None), on data without it: (C, B, cols) with
        ``[lower; upper] = B P[cols]``."""
        identity = np.eye(data.params.size)
        parts = []
        for c in constraints:
            if c.reads_zmp:
                parts.append(None)
            else:
                C, lower, upper = c.bounds(data, identity)
                C.setflags(write=False)
                parts.append((C, *_trimmed(np.vstack([lower, upper]))))
        return tuple(parts)

    def _parametric_maps(self, data: TickData, weighted: tuple[np.ndarray, ...], relax: bool) -> _Maps:
        """The terms evaluated on the identity: ``g = G P`` and ``[lower; upper] = B P`` for every tick of this
        structure, each trimmed to the parameter columns it reads."""
        identity = np.eye(data.params.size)
        G = 0
        for term, WJt in zip(self.formulation.active_objectives, weighted, strict=True):
            G = G - WJt @ term.residual(data, identity)[1]
        pieces = [c.bounds(data, identity) for c in self._constraints(relax)]
        C = np.vstack([b[0] for b in pieces])  # (stays writable: daqp takes writable buffers, never writes)
        C.setflags(write=True)
        B = np.vstack([*(b[1] for b in pieces), *(b[2] for b in pieces)])
        return _Maps(*_trimmed(G), C, *_trimmed(B), C.shape[0])

    def _plan(self, tick: _Tick, state: np.ndarray, solution) -> Plan:
        layout, timing = tick.layout, tick.timeline
        x = solution.x[: layout.size]  # (a least-bad plan's slacks follow)
        N, M = layout.horizon, layout.free_steps
        jerk = x[: 2 * N].reshape(2, N).T
        positions = x[2 * N : 2 * (N + M)].reshape(2, M).T.copy()  # (M, 2) landing positions
        steps = []
        last = dict(self.feet)
        for step in tick.steps:
            target = Footprint(step.side, positions[tick.free_index[step.index]], step.yaw)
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
        kinematics = self._motion_of(tick)
        J, S = kinematics.sample_states
        states = np.empty((N + 1, 2, 3))
        states[0] = state
        states[1:] = (J @ x + S @ state.reshape(-1)).reshape(3, 2, N).transpose(2, 1, 0)
        wrench, zmp_offset = tick.wrench, tick.zmp_offset
        if self._force_model():  # the wrench the plan assumes depends on its answer: evaluate it
            wrench = wrench.copy()
            J_force, S_force = kinematics.force
            wrench[:, :2] += (J_force @ x + S_force @ state.reshape(-1)).reshape(2, N).T
            if layout.wrench_torque:
                wrench[:, 3], wrench[:, 4] = x[layout.torque_axis(0)], x[layout.torque_axis(1)]
            zmp_offset = self.config.model.zmp_terms(wrench, checked=False)[1]  # (f^z checked in _numbers)
        return Plan(
            t0=tick.t0,
            period=self.config.period,
            state0=state.copy(),
            jerk=jerk,
            wrench=wrench,
            zmp_height=tick.zmp_height,
            zmp_offset=zmp_offset,
            feet=dict(self.feet),
            steps=tuple(steps),
            timing=timing,
            model=self.config.model,
            formulation=self.formulation.name,
            wrench_reference=wrench if layout.wrench_force else None,
            com_reference=tick.com_reference,
            solution=solution,
            sample_states=states,
        )
