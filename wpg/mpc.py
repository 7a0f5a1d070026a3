"""One WPG tick: measured state + predicted wrench + gait -> QP -> verified :class:`Plan`.

Closed-loop policy: when the QP fails or its answer does not verify, the tick is solved again without
the relaxable constraints (the leg's reach, an approximation; counted in ``relaxations``, the plan is
marked ``relaxed``). If that fails too, :meth:`WalkingPatternGenerator.tick` raises
:class:`wpg.errors.QpError`; the WPG's own state stays consistent and the previous plan (``wpg.plan``)
remains valid until its horizon ends (1.6 s by default). The loop keeps playing it, counts the failure
and ticks again at the next period.

Assembly: ``_build`` gathers the tick's :class:`wpg.terms.TickData` (affine expressions of the decision
vector, references, and the parameter vector P of the parametric form); ``_assemble`` turns it into the
QP. For a structure met before (same horizon layout, support pattern, ZMP heights and yaws), H and C
are cached and g, lower, upper are two matrix-vector products with maps precomputed from the terms'
``gradient_map`` / ``bound_maps``; otherwise, and with ``reference=True``, the terms are summed and the
constraints stacked one by one (the reference path, the same QP up to rounding).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .errors import ConfigError, ModelError, QpError, require_finite, require_positive
from .formulations import Formulation, Weights, make_formulation
from .gait import (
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
from .terms import Affine, FreeStep, Layout, ParamLayout, TickData


@dataclass(frozen=True)
class SupportPattern:
    """Which foot carries each sample, relative to the next step to land (see ``_support_pattern``)."""

    signature: tuple  # (phase kinds, steps relative to steps_done, free steps): what it is cached by
    foot: np.ndarray  # (N,) j - steps_done of the sole holding the ZMP (-2, -1 known feet, >= 0 free)
    double: tuple  # ((k, a, b), ...) samples on the double-support box of feet steps_done + a, + b
    contact_sample: np.ndarray  # (K,) sample of every sole on the ground at every sample
    contact_foot: np.ndarray  # (K,) and which foot it is (as ``foot``)

    @cached_property
    def centre_var(self) -> np.ndarray:
        """Free step holding each sample's ZMP, -1 for a known region."""
        return np.maximum(self.foot, -1)

    @cached_property
    def contact_free(self) -> np.ndarray:
        return np.maximum(self.contact_foot, -1)

    @cached_property
    def rows(self) -> np.ndarray:
        """Rows of ``foot`` then ``contact_foot`` in the (feet on the ground, free steps) arrays."""
        return np.concatenate([self.foot, self.contact_foot]) + 2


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
    """

    period: float = 0.1
    horizon: int = 16
    model: LipmModel = field(default_factory=LipmModel)
    gait: GaitTiming = field(default_factory=GaitTiming)
    feet: FootGeometry = field(default_factory=FootGeometry)
    weights: Weights = field(default_factory=Weights)
    solver: str = "daqp"
    prediction: str = "constant"

    def __post_init__(self):
        require_positive("period", self.period)
        if int(self.horizon) != self.horizon or self.horizon < 2:
            raise ConfigError(f"horizon must be an integer >= 2, got {self.horizon!r}")
        self.gait.check_period(self.period)


def standing_feet(width: float = 0.19, x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> dict[str, Footprint]:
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
            formulation = make_formulation(formulation, self.config.weights, self.config.feet)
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
        self.relaxations = 0  # ticks solved only without the relaxable constraints
        self._last_tick: float | None = None
        self._warm: tuple[np.ndarray, np.ndarray] | None = None
        self._history: np.ndarray | None = None  # (w, 2) CoM positions of the last w ticks
        self._jacobian_cache: dict[tuple, tuple] = {}
        self._pattern_cache: dict[tuple, tuple] = {}
        self._phase_cache: dict[int, tuple] = {}
        self._tick_pattern_cache: dict[tuple[int, int, int], SupportPattern] = {}
        self._layouts: dict[int, Layout] = {}
        self._step_boxes = {side: self.config.feet.step_box(side) for side in ("left", "right")}
        self._hessian_cache: dict[tuple, np.ndarray] = {}
        self._maps_cache: dict[tuple, tuple] = {}
        self._structures_seen: set[tuple] = set()  # structures met once (maps are built the second time)
        self._param_layouts: dict[tuple, ParamLayout] = {}
        self._times = self.preview.times
        self._sole_half_flat = self.config.feet.zmp_half_size.repeat(self.config.horizon)
        self._stack_cache: dict[tuple, tuple[list, np.ndarray]] = {}
        self._vref_cache: tuple = ((), None)
        steps = self.config.gait.steps  # a finite gait: the landing of its last step [s] (or its start); else None
        last_landing = self.config.gait.landing_time(steps - 1) if steps else 0.0
        self._stop_time = None if steps is None else self.start_time + last_landing
        self._wrench_cache: tuple = (b"", None)
        self._sole_half = np.tile(self.config.feet.zmp_half_size, (self.config.horizon, 1))
        self.window = max((getattr(t, "window", 1) for t in formulation.objectives), default=1)

    # ----------------------------------------------------------------------------------------------
    def _commit_landings(self, t: float) -> None:
        """Steps whose landing time has passed become known footprints (from the last plan)."""
        timing = self.config.gait
        while timing.steps is None or self.steps_done < timing.steps:
            landing = self.start_time + timing.landing_time(self.steps_done)
            if landing > t + 1e-9:
                break
            step = next((s for s in (self.plan.steps if self.plan else ()) if s.index == self.steps_done), None)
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
        try:
            solution = self.solver.solve(problem, warm)
            relaxed = False
        except QpError:
            if not any(c.relaxable for c in self.formulation.constraints):
                raise
            # Second chance without the approximate constraints (the leg's reach): a plan that may ask
            # the whole-body controller for a long step beats none.
            self.last_problem = problem
            problem = self._assemble(data, relax=True)
            solution = self.solver.solve(problem, None)
            relaxed = True
            self.relaxations += 1
        self._warm = (solution.x, solution.y) if not relaxed else None
        plan = self._plan(t, state, data, layout, free, solution)
        plan.relaxed = relaxed
        plan.build_us, plan.solve_us = build_us, solution.solve_time_us
        self.plan = plan
        self.last_problem = problem
        return plan

    def _past_positions(self, state: np.ndarray) -> np.ndarray:
        """CoM positions (w, 2) at the last w ticks, oldest first, ending with the current one."""
        if self._history is None:  # before the walk the robot stood still
            self._history = np.tile(state[:, 0], (self.window, 1))
        else:
            self._history[:-1] = self._history[1:]
            self._history[-1] = state[:, 0]
        return self._history

    # ----------------------------------------------------------------------------------------------
    def _build(self, t0: float, state: np.ndarray, wrench: np.ndarray, command: np.ndarray):
        cfg, timing, geometry = self.config, self.config.gait, self.config.feet
        N, T = cfg.horizon, cfg.period
        times = t0 + self._times

        # Free steps: not landed yet, landing strictly inside the horizon.
        free_index: dict[int, int] = {}
        j = self.steps_done
        end = float(times[-1]) - 1e-9
        while (timing.steps is None or j < timing.steps) and self.start_time + timing.landing_time(j) < end:
            free_index[j] = len(free_index)
            j += 1
        layout = self._layouts.get(len(free_index))
        if layout is None:
            layout = self._layouts[len(free_index)] = Layout(N, len(free_index), self.formulation.wrench_variable)

        # Foot yaw, fixed before the QP from the yaw-rate command (keeps the problem linear).
        def known(j: int) -> Footprint:
            return self.feet[timing.swing_side(j)]

        yaw_of = {j: known(j).yaw for j in range(self.steps_done - 2, self.steps_done)}
        heading, yaw_rate = float(self.heading), float(command[2])
        for j in free_index:
            desired = heading + yaw_rate * (self.start_time + timing.landing_time(j) - t0)
            delta = math.remainder(desired - yaw_of[j - 1], math.tau)
            yaw_of[j] = yaw_of[j - 1] + min(max(delta, -geometry.step_yaw_max), geometry.step_yaw_max)
        yaw = yaw_of.__getitem__

        steps: list[FreeStep] = []
        step_params = []  # (previous position, lower, upper) of each free step
        for j, _i in free_index.items():
            side = timing.swing_side(j)
            lo, hi = self._step_boxes[side]
            prev = j - 1
            previous_position = known(prev).position if prev not in free_index else np.zeros(2)
            steps.append(
                FreeStep(
                    index=j,
                    side=side,
                    yaw=yaw(j),
                    previous_position=previous_position,
                    previous_free=free_index.get(prev, -1),
                    previous_yaw=yaw(prev),
                    lower=lo,
                    upper=hi,
                )
            )
            step_params += (previous_position, lo, hi)  # the "steps" slice of P

        # Support region of each sample: (centre constant, free step or -1, yaw, half-size).
        pattern = self._pattern_at(t0, len(free_index))
        double = pattern.double
        contact_sample = pattern.contact_sample
        feet_ext = np.zeros((2 + len(free_index), 2))  # the feet on the ground, then free steps (0)
        feet_ext[0] = known(self.steps_done - 2).position
        feet_ext[1] = known(self.steps_done - 1).position
        yaws = np.array([yaw(j) for j in range(self.steps_done - 2, self.steps_done + len(free_index))])
        centre_var = pattern.centre_var
        positions, yaws_at = feet_ext[pattern.rows], yaws[pattern.rows]  # of the samples, then contacts
        centre, contact_position = positions[:N], positions[N:]
        region_yaw, contact_yaw = yaws_at[:N], yaws_at[N:]
        half = self._sole_half
        if double:
            half = half.copy()
            for k, a, b in double:
                box = double_support_box(known(self.steps_done + a), known(self.steps_done + b), geometry)
                centre[k], region_yaw[k], half[k] = box

        # Wrench and model over the horizon.
        predicted = self.predictor.predict(t0, wrench, times)
        model = cfg.model
        wkey = predicted.tobytes()
        if self._wrench_cache[0] != wkey:
            self._wrench_cache = (wkey, model.zmp_terms(predicted))
        h, offset = self._wrench_cache[1]
        key = (layout, h.tobytes(), centre_var.tobytes())
        J_pos, J_vel, J_acc, J_zmp, J_pva, S_pos, S_vel, S_acc, S_zmp, S_all = self._jacobians(
            key, layout, h, centre_var
        )
        # zero-jerk response of position, velocity, acceleration, ZMP (2N each, x rows then y rows)
        response = S_all @ state.reshape(-1)
        c_pos, c_vel, c_acc, c_zmp = (response[i * 2 * N : (i + 1) * 2 * N] for i in range(4))

        # The parameter vector P of the parametric form (see wpg.terms.ParamLayout).
        params_layout = self._param_layout(len(free_index), len(contact_sample))
        sl = params_layout.slices
        params = np.empty(params_layout.size)
        params[sl["state"]] = state.reshape(-1)
        zmp_shift = params[sl["zmp_shift"]]
        np.subtract(offset.T, centre.T, out=zmp_shift.reshape(2, N))
        params[sl["half_size"]] = half.T.reshape(-1) if double else self._sole_half_flat
        if step_params:
            params[sl["steps"]] = np.concatenate(step_params)
        params[sl["contact_position"]] = contact_position.reshape(-1)
        params[-1] = 1.0
        zmp = Affine(J_zmp, c_zmp + zmp_shift, S_zmp, "zmp_shift")

        # velocity reference in the world, samples 2 - w .. N (the past ones for windowed tracking); zero after
        # the last step of a finite gait has landed: with no step left, the CoM must come to rest over the feet.
        k = np.arange(2 - self.window, N + 1)
        walking = len(k) if self._stop_time is None else int(np.count_nonzero(t0 + T * k <= self._stop_time + 1e-9))
        vkey = (self.heading, *command.tolist(), walking)
        if self._vref_cache[0] != vkey:
            heading = self.heading + command[2] * T * k
            c, s = np.cos(heading), np.sin(heading)
            vref_ext = np.stack([c * command[0] - s * command[1], s * command[0] + c * command[1]], axis=1)
            vref_ext[walking:] = 0.0
            csum = np.vstack([np.zeros((1, 2)), np.cumsum(vref_ext, axis=0)])
            window_mean = ((csum[self.window :] - csum[: -self.window]) / self.window).T.reshape(-1)
            vref = vref_ext[self.window - 1 :].T.reshape(-1)
            self._vref_cache = (vkey, (vref_ext, vref, window_mean, np.concatenate([vref, window_mean])))
        vref_ext, vref, vref_window, vref_both = self._vref_cache[1]
        past = self._past_positions(state)
        params[sl["past_positions"]] = past.reshape(-1)
        params[sl["velocity_ref"].start : sl["velocity_ref_window"].stop] = vref_both

        data = TickData(
            layout=layout,
            period=T,
            com_position=Affine(J_pos, c_pos, S_pos),
            com_velocity=Affine(J_vel, c_vel, S_vel),
            com_acceleration=Affine(J_acc, c_acc, S_acc),
            zmp_from_centre=zmp,
            region_yaw=region_yaw,
            region_half_size=half,
            steps=steps,
            velocity_ref=vref,
            wrench=predicted,
            key=key,
            params=params,
            param_layout=params_layout,
            # what J, C and the parametric maps depend on (see TickData)
            structure=(key, pattern.signature, yaws.tobytes(), region_yaw.tobytes()),
        )
        data.references.update(
            state_jacobian=J_pva,
            state_response=response[: 6 * N],
            zmp_height=h,
            zmp_offset=offset,
            past_positions=past,
            velocity_ref_extended=vref_ext,
            velocity_ref_window=vref_window,
            # every sole on the ground at each sample: (sample row, foot position or free step, yaw)
            contact_sample=contact_sample,
            contact_free=pattern.contact_free,
            contact_position=contact_position,
            contact_yaw=contact_yaw,
        )
        return data, layout, free_index

    def _pattern_at(self, t0: float, free: int) -> SupportPattern:
        """The support pattern of the tick at t0 (cached by gait phase, steps landed and free steps)."""
        T, timing = self.config.period, self.config.gait
        tick = round((t0 - self.start_time) / T)
        first, period = round(timing.first_ds / T), round(timing.step_period / T)
        base = 0
        if timing.steps is None and tick >= first:
            base, tick = divmod(tick - first, period)
            tick += first
        key = (tick, base - self.steps_done, free)
        pattern = self._tick_pattern_cache.get(key)
        if pattern is None:
            pattern = self._support_pattern(*self._phases(t0), free)
            if len(self._tick_pattern_cache) > 256:
                self._tick_pattern_cache.clear()
            self._tick_pattern_cache[key] = pattern
        return pattern

    def _phases(self, t0: float) -> tuple[np.ndarray, np.ndarray]:
        """Gait phase of the interval before each sample (cached per tick index)."""
        T, timing = self.config.period, self.config.gait
        tick = round((t0 - self.start_time) / T)
        first, period = round(timing.first_ds / T), round(timing.step_period / T)
        base = 0
        if timing.steps is None and tick >= first:  # periodic walk: same pattern every step
            base, tick = divmod(tick - first, period)
            tick += first
        cached = self._phase_cache.get(tick)
        if cached is None:
            cached = timing.sample_phases(T * (tick + np.arange(1, self.config.horizon + 1)), T)
            self._phase_cache[tick] = cached
        return cached[0], cached[1] + base

    def _support_pattern(self, kinds: np.ndarray, js: np.ndarray, free: int) -> SupportPattern:
        """Which foot carries each sample, relative to the next step to land (cached by phase pattern).

        Returns:
            foot (N,): ``j - steps_done`` of the sole that holds the ZMP (-2, -1: the feet on the
            ground, >= 0: a free step); the double-support-box samples [(k, a, b)] between the
            feet ``steps_done + a`` and ``steps_done + b`` (foot[k] is then -1, overwritten); and the
            contacts (sample, foot) of every sole on the ground at each sample, as two int arrays.
        """
        rel = js - self.steps_done
        sig = (kinds.tobytes(), rel.tobytes(), free)
        cached = self._pattern_cache.get(sig)
        if cached is not None:
            return cached
        foot = np.empty(len(kinds), dtype=int)
        double = []
        contacts = []
        for k, (kind, j) in enumerate(zip(kinds.tolist(), rel.tolist(), strict=False)):
            if kind == 1:  # single support: the foot that landed before step j
                foot[k] = j - 1
                contacts.append((k, j - 1))
                continue
            if kind == 0:
                foot[k] = -1
                double.append((k, -2, -1))
                contacts += [(k, -2), (k, -1)]
                continue
            if kind == 3 and j < 0:  # final double support, both feet down
                foot[k] = -1
                double.append((k, j - 1, j))
            else:  # transitional double support, or the final one with the last step free: landing sole
                foot[k] = j
            contacts += [(k, j - 1), (k, j)]
        contact_sample, contact_foot = (np.array(c, dtype=int) for c in zip(*contacts, strict=True))
        cached = SupportPattern(sig, foot, tuple(double), contact_sample, contact_foot)
        if len(self._pattern_cache) > 256:
            self._pattern_cache.clear()
        self._pattern_cache[sig] = cached
        return cached

    def _jacobians(self, key, layout: Layout, h: np.ndarray, centre_var: np.ndarray):
        """CoM position / velocity / acceleration and ZMP-from-centre Jacobians, and O_x (cached)."""
        cached = self._jacobian_cache.get(key)
        if cached is not None:
            return cached
        N, n = layout.horizon, layout.size
        Ox, Ou = self.preview.zmp_matrices(h)
        pv = self.preview

        def per_axis(umat: np.ndarray) -> np.ndarray:
            J = np.zeros((2 * N, n))
            J[:N, layout.jerk_axis(0)] = umat
            J[N:, layout.jerk_axis(1)] = umat
            return J

        J_zmp = per_axis(Ou)
        rows = np.flatnonzero(centre_var >= 0)
        J_zmp[rows, layout.step_axis(0).start + centre_var[rows]] = -1.0
        J_zmp[N + rows, layout.step_axis(1).start + centre_var[rows]] = -1.0
        J_pos, J_vel, J_acc = per_axis(pv.pos_u), per_axis(pv.vel_u), per_axis(pv.acc_u)
        # maps from the state [x, x', x'', y, y', y''] to the zero-jerk responses, x rows then y rows
        S_pos, S_vel, S_acc, S_zmp = (np.kron(np.eye(2), m) for m in (pv.pos_x, pv.vel_x, pv.acc_x, Ox))
        S_all = np.vstack([S_pos, S_vel, S_acc, S_zmp])
        J_pva = np.vstack([J_pos, J_vel, J_acc])
        cached = (J_pos, J_vel, J_acc, J_zmp, J_pva, S_pos, S_vel, S_acc, S_zmp, S_all)
        for m in cached:
            m.setflags(write=False)
        if len(self._jacobian_cache) > 64:
            self._jacobian_cache.clear()
        self._jacobian_cache[key] = cached
        return cached

    def _param_layout(self, free_steps: int, contacts: int) -> ParamLayout:
        P = self._param_layouts.get((free_steps, contacts))
        if P is None:
            P = ParamLayout(self.config.horizon, self.window, free_steps, contacts)
            self._param_layouts[(free_steps, contacts)] = P
        return P

    def _hessian(self, data: TickData, terms) -> np.ndarray:
        H = self._hessian_cache.get(data.key)  # H depends only on data.key
        if H is None:
            H = sum(t.hessian(data) for t in terms)
            if len(self._hessian_cache) > 64:
                self._hessian_cache.clear()
            self._hessian_cache[data.key] = H
        return H

    def _assemble(self, data: TickData, relax: bool = False, reference: bool = False) -> QpProblem:
        """The tick's QP, from the parametric maps of its structure (``reference``: term by term).

        For a given ``data.structure``, ``H`` and ``C`` are fixed and ``g``, ``[lower; upper]`` are
        linear in P = ``data.params``, through maps stacked from the terms' ``gradient_map`` and the
        constraints' ``bound_maps`` (built the second time a structure is met, then cached): the tick is
        two matrix-vector products. The first tick of a structure is assembled term by term.
        """
        if reference or not data.structure:
            return self._assemble_terms(data, relax)
        cache_key = (data.structure, relax)
        maps = self._maps_cache.get(cache_key)
        if maps is None:
            # A structure met once may never come back (a turning walk changes the yaws every tick):
            # building its maps costs more than one term-by-term assembly, so wait for its second tick.
            if cache_key not in self._structures_seen:
                if len(self._structures_seen) > 1024:
                    self._structures_seen.clear()
                self._structures_seen.add(cache_key)
                return self._assemble_terms(data, relax)
            try:
                maps = self._parametric_maps(data, relax)
            except NotImplementedError:  # a term without parametric form: term by term
                return self._assemble_terms(data, relax)
            if len(self._maps_cache) > 64:
                self._maps_cache.clear()
            self._maps_cache[cache_key] = maps
        H, C, G, g_cols, B, b_cols, m = maps
        p = data.params
        bounds = B @ p[b_cols]
        return QpProblem(H, G @ p[g_cols], C, bounds[:m], bounds[m:])

    def _parametric_maps(self, data: TickData, relax: bool):
        """H, C and ``g = G @ P[g_cols]``, ``[lower; upper] = B @ P[b_cols]`` for every tick of this
        structure (the column ranges trimmed to the parameters that each part reads)."""
        terms = [t for t in self.formulation.objectives if t.weight != 0.0]
        H = self._hessian(data, terms)
        G = sum(t.gradient_map(data) for t in terms)
        blocks = [con.bound_maps(data) for con in self.formulation.constraints if not (relax and con.relaxable)]
        C = np.vstack([b[0] for b in blocks])  # (stays writable: daqp takes writable buffers, never writes)
        B = np.vstack([*(b[1] for b in blocks), *(b[2] for b in blocks)])

        def trimmed(A: np.ndarray) -> tuple[np.ndarray, slice]:
            used = np.flatnonzero(np.any(A != 0.0, axis=0))
            cols = slice(int(used[0]), int(used[-1]) + 1) if len(used) else slice(0, 0)
            A = np.ascontiguousarray(A[:, cols])
            A.setflags(write=False)
            return A, cols

        return (H, C, *trimmed(G), *trimmed(B), C.shape[0])

    def _assemble_terms(self, data: TickData, relax: bool = False) -> QpProblem:
        """The reference assembly: every term's gradient and every constraint's rows, summed / stacked."""
        terms = [t for t in self.formulation.objectives if t.weight != 0.0]
        H = self._hessian(data, terms)
        g = sum(t.gradient(data) for t in terms)
        blocks = [con.rows(data) for con in self.formulation.constraints if not (relax and con.relaxable)]
        parts = [b[0] for b in blocks]  # each constraint caches its own matrix: stack them once
        ids = tuple(map(id, parts))
        cached = self._stack_cache.get(ids)
        if cached is not None and all(a is b for a, b in zip(cached[0], parts, strict=True)):
            C = cached[1]
        else:
            C = np.vstack(parts)
            if len(self._stack_cache) > 64:
                self._stack_cache.clear()
            self._stack_cache[ids] = (parts, C)
        lower = np.concatenate([b[1] for b in blocks])
        upper = np.concatenate([b[2] for b in blocks])
        return QpProblem(H, g, C, lower, upper)

    def _plan(self, t0, state, data: TickData, layout: Layout, free_index, solution) -> Plan:
        x = solution.x
        N, M = layout.horizon, layout.free_steps
        jerk = x[: 2 * N].reshape(2, N).T
        positions = x[2 * N : 2 * (N + M)].reshape(2, M).T.copy()  # (M, 2) landing positions
        timing = self.config.gait
        steps = []
        last = dict(self.feet)
        for step in data.steps:
            target = Footprint(step.side, positions[free_index[step.index]], step.yaw)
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
        states = np.empty((N + 1, 2, 3))
        states[0] = state
        pva = data.references["state_jacobian"] @ x + data.references["state_response"]  # (6N,)
        states[1:] = pva.reshape(3, 2, N).transpose(2, 1, 0)
        return Plan(
            t0=t0,
            period=self.config.period,
            state0=state.copy(),
            jerk=jerk,
            wrench=data.wrench,
            zmp_height=refs["zmp_height"],
            zmp_offset=refs["zmp_offset"],
            feet=dict(self.feet),
            steps=tuple(steps),
            timing=timing,
            model=self.config.model,
            formulation=self.formulation.name,
            solution=solution,
            sample_states=states,
        )
