"""Step timing, footprints and the support of each preview sample (eq. 10-13, 19).

Timeline from the start of the walk (t = 0): an initial double support ``first_ds``, then steps
``j = 0, 1, ..``: single support ``[s_j, s_j + single_support)`` with ``s_j = first_ds + j P``
(``P = single_support + double_support``), during which the swing foot of step j travels, then a
transitional double support until ``s_j + P``. Step j lands at ``L_j = s_j + single_support``. After
``steps`` steps (if set), the robot stays in a final double support (where the WPG's velocity reference is
zero: the CoM comes to rest between the feet, see ``WalkingPatternGenerator._build``).

A preview sample ``k`` (time ``t_k``) takes the support of the interval ``(t_{k-1}, t_k]``: the last
single-support sample of a step still lies on the old foot, the transitional double-support sample
already lies on the landing foot, so the ZMP crosses between the feet while both are on the ground.
The sample at the first lift-off is the exception: it lies on the stance foot already.

ZMP regions (all rotated rectangles, 2 two-sided rows each in the QP):
- single support: the support sole shrunk by the security margins;
- transitional double support: the landing sole (linear in its free position);
- initial / final double support with both feet known: the largest rectangle centred between the
  feet, in their mean-yaw frame, that lies inside their convex hull (see :func:`double_support_box`);
  in the final double support while the last step is still free: the landing sole.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .cache import BoundedCache
from .errors import ConfigError, require_nonnegative_fields

SIDES = ("left", "right")

INITIAL_DS, SINGLE, DOUBLE, FINAL_DS = "initial_ds", "single", "double", "final_ds"


def other(side: str) -> str:
    """The other foot."""
    return "right" if side == "left" else "left"


def rotation(yaw: float) -> np.ndarray:
    """2-D rotation matrix of ``yaw`` [rad]."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def is_multiple(value: float, period: float) -> bool:
    """True when ``value`` is a whole multiple of ``period`` (to 1e-9 relative)."""
    q = value / period
    return abs(q - round(q)) < 1e-9 * max(1.0, abs(q))


@dataclass(frozen=True)
class GaitTiming:
    """Step timing [s]; every duration must be a whole multiple of the WPG period.

    Attributes:
        first_ds: initial double support [s].
        single_support: single support of each step [s].
        double_support: transitional double support between steps [s].
        first_swing: the foot that swings first, "left" or "right".
        steps: number of steps before the final double support; None walks on.
        adapt: re-time the current and next steps when the plan of the current timing cannot end
            capturable (see :class:`Timeline`; sets ``WpgConfig.viability``); False keeps this fixed
            timing (the paper's).
        min_single_support, max_single_support: the single supports a re-timed step may take [s]: the
            fastest swing the leg's servos carry, and the longest stance held.
        swing_speed: with ``adapt``, the largest mean speed of a swing foot [m/s] (the leg's servos), per axis of
            the support foot's frame: the next step to land stays within ``swing_speed`` times its single support
            of the footprint it lifts off from, and once in the air its target moves by at most ``swing_speed``
            times the time left to touch-down from the last plan's; None: no bound (the ideal plant).
        retarget_speed: with ``adapt``, the largest speed [m/s] at which the plan may move the target of a foot in
            the air: a plan that moves it further from the last plan's than ``retarget_speed`` times the time left
            to touch-down lands that step later instead, at the first later landing whose plan ends capturable and
            moves it less than that, else at the one that moves it the slowest
            (:meth:`wpg.mpc.WalkingPatternGenerator._later`). None: no such law. 0.4 m/s lands MuJoCo's swing feet
            within 1 cm where a target moved 14 cm with 0.2 s left landed 6-9 cm short; it leaves the ideal plant's
            thresholds as they were.
        retarget_against: with ``retarget_speed``, the weight (>= 1) of the part of a target's move that goes back
            against the swing (along minus the step's direction, from the footprint it lifted off from to the last
            plan's target): the law measures the move as its length plus ``retarget_against - 1`` times that part.
            1: the length alone. MuJoCo, -x push from 3.2 s (step 3 swings forward, 0.2 s before it lands): with
            2 (or 1.5) that step lands 0.3 s later instead of 0.1 s, at a target moved 8 instead of 11 cm back;
            worst -x 35 -> 55 N with ``plant.state_feedback`` 0.3 and ``feet.margin_y`` 0.01, 35 -> 40 N with the
            defaults, 55 -> 50 N with 0.3 alone (the other onsets and directions unchanged; the ideal plant's
            thresholds too).
        retarget_torsion: with ``retarget_speed``, the soles' torsional friction [m] (MuJoCo's ``friction[1]``):
            the law lands no step later while the yaw moment at the CoM exceeds ``retarget_torsion`` (m g - f^z),
            what the stance sole holds in yaw (a longer single support then spins it, and the WPG's model has no
            yaw). MuJoCo, a 30 N push backward at the right hand from 3.2 s (yaw moment 8.4 N m, the sole holds
            7.7): the step in the air landing 0.3 s later, the stance sole slid 17 cm and turned 0.13 rad, and the
            robot fell; the fixed gait bears 50 N there. None: no bound.
    """

    first_ds: float = 0.3
    single_support: float = 0.7
    double_support: float = 0.1
    first_swing: str = "right"
    steps: int | None = None
    adapt: bool = False
    min_single_support: float = 0.3
    max_single_support: float = 1.0
    swing_speed: float | None = None
    retarget_speed: float | None = 0.4
    retarget_against: float = 1.0
    retarget_torsion: float | None = None

    def __post_init__(self):
        if self.first_swing not in SIDES:
            raise ConfigError(f"first_swing must be one of {list(SIDES)}, got {self.first_swing!r}")
        for name in ("first_ds", "single_support", "double_support", "min_single_support", "max_single_support"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f"gait.{name} must be a finite duration > 0 [s], got {value!r}")
        if self.adapt and not self.min_single_support <= self.single_support <= self.max_single_support:
            raise ConfigError(
                f"gait.single_support = {self.single_support:g} s must lie in [min_single_support, "
                f"max_single_support] = [{self.min_single_support:g}, {self.max_single_support:g}] s"
            )
        for name in ("swing_speed", "retarget_speed"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f"gait.{name} must be a finite speed > 0 [m/s] or null, got {value!r}")
        if self.retarget_torsion is not None and not (
            math.isfinite(self.retarget_torsion) and self.retarget_torsion >= 0.0
        ):
            raise ConfigError(
                f"gait.retarget_torsion must be a finite length >= 0 [m] or null, got {self.retarget_torsion!r}"
            )
        if not (math.isfinite(self.retarget_against) and self.retarget_against >= 1.0):
            raise ConfigError(f"gait.retarget_against must be a finite weight >= 1, got {self.retarget_against!r}")
        if self.steps is not None and (int(self.steps) != self.steps or self.steps < 0):
            raise ConfigError(f"gait.steps must be a non-negative integer or null, got {self.steps!r}")

    def check_period(self, period: float) -> None:
        """Refuse durations that are not whole multiples of the WPG period ``period`` [s]."""
        for name in ("first_ds", "single_support", "double_support", "min_single_support", "max_single_support"):
            value = getattr(self, name)
            if not is_multiple(value, period):
                raise ConfigError(f"gait.{name} = {value:g} s must be a whole multiple of the WPG period {period:g} s")

    @property
    def step_period(self) -> float:
        """Duration of one step, single plus double support [s]."""
        return self.single_support + self.double_support

    def liftoff_time(self, j: int) -> float:
        """Start of the single support of step j [s]."""
        return self.first_ds + j * self.step_period

    def landing_time(self, j: int) -> float:
        """Touch-down of step j [s]."""
        return self.liftoff_time(j) + self.single_support

    def swing_side(self, j: int) -> str:
        """The foot that moves in step j."""
        return self.first_swing if j % 2 == 0 else other(self.first_swing)

    def phase(self, t: float) -> tuple[str, int]:
        """Phase at time t [s] (intervals closed on the left) and its step index.

        Returns:
            (kind, j): INITIAL_DS with j = -1; SINGLE with the swinging step j; DOUBLE with the step
            j that just landed; FINAL_DS with the last step index (-1 if no step).
        """
        if t < self.first_ds - 1e-9:
            return INITIAL_DS, -1
        j = int(math.floor((t - self.first_ds) / self.step_period + 1e-9))
        if self.steps is not None and j >= self.steps:
            return FINAL_DS, self.steps - 1
        in_step = t - self.liftoff_time(j)
        return (SINGLE, j) if in_step < self.single_support - 1e-9 else (DOUBLE, j)

    def phases(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised :meth:`phase`: kind codes (index in PHASES) and step indices for times t [s]."""
        t = np.asarray(t, dtype=float)
        j = np.floor((t - self.first_ds) / self.step_period + 1e-9).astype(int)
        in_step = t - (self.first_ds + j * self.step_period)
        kind = np.where(in_step < self.single_support - 1e-9, 1, 2)
        if self.steps is not None:
            final = j >= self.steps
            kind = np.where(final, 3, kind)
            j = np.where(final, self.steps - 1, j)
        initial = t < self.first_ds - 1e-9
        return np.where(initial, 0, kind), np.where(initial, -1, j)

    def sample_phases(self, t: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
        """Support of the samples at times t [s]: the phase of the interval ``(t - period, t]``, except
        that the sample at the first lift-off already lies on the stance foot (the initial double support
        ends with the ZMP on it, not between the feet while a foot leaves the ground)."""
        return _sample_phases(self.phases, t, period)


def _sample_phases(phases, t: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`GaitTiming.sample_phases` of a timing whose vectorised phases are ``phases``."""
    kinds, js = phases(np.asarray(t) - period / 2.0)
    at_t = phases(t)
    lift = (kinds == 0) & (at_t[0] == 1)
    return np.where(lift, 1, kinds), np.where(lift, at_t[1], js)


@dataclass(frozen=True)
class Timeline:
    """A gait re-timed from step ``anchor`` on (``GaitTiming.adapt``): step ``anchor`` lifts off at ``liftoff``
    [s, gait time] and the single supports of steps ``anchor, anchor + 1, ..`` are ``single`` [s], the base's
    after them; every double support stays the base's. Defined from the landing of step ``anchor - 1`` on
    (earlier steps have landed); the base's step count, and its order unless ``swapped``: then every step
    moves the other foot, so the foot that moved in step ``anchor - 1`` moves again in step ``anchor``.

    Step j >= anchor: ``liftoff_j = liftoff + sum_{i < j} (single_i + double_support)``,
    ``landing_j = liftoff_j + single_j``.
    """

    base: GaitTiming
    anchor: int
    liftoff: float
    single: tuple[float, ...]
    swapped: bool = False
    crossing: bool = False  # step anchor is a cross-over step (FootGeometry.cross_box)

    @property
    def steps(self) -> int | None:
        return self.base.steps

    def swing_side(self, j: int) -> str:
        """The foot that moves in step j."""
        side = self.base.swing_side(j)
        return other(side) if self.swapped else side

    def _single(self, j: int) -> float:
        i = j - self.anchor
        return self.single[i] if i < len(self.single) else self.base.single_support

    def liftoff_time(self, j: int) -> float:
        """Start of the single support of step j >= anchor [s]."""
        if j < self.anchor:
            raise ValueError(f"step {j} landed before the re-timing of step {self.anchor}")
        ds = self.base.double_support
        return self.liftoff + sum(self._single(i) + ds for i in range(self.anchor, j))

    def landing_time(self, j: int) -> float:
        """Touch-down of step j >= anchor [s]."""
        return self.liftoff_time(j) + self._single(j)

    def phases(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Kind codes (index in PHASES) and step indices at times t [s] after the landing of step anchor - 1
        (as :meth:`GaitTiming.phases`)."""
        t = np.asarray(t, dtype=float)
        explicit = self.anchor + len(self.single)  # the base's period from this step's lift-off on
        steps = range(self.anchor, explicit + 1)
        lifts = np.array([self.liftoff_time(j) for j in steps])
        singles = np.array([self._single(j) for j in steps])
        i = np.searchsorted(lifts, t + 1e-9, side="right") - 1  # -1: before step anchor lifts off
        periodic = i == len(lifts) - 1
        beyond = np.floor((t - lifts[-1]) / self.base.step_period + 1e-9).astype(int)
        k = np.maximum(i, 0)
        j = np.where(periodic, explicit + beyond, self.anchor + i)
        start = np.where(periodic, lifts[-1] + beyond * self.base.step_period, lifts[k])
        kind = np.where(t - start < singles[k] - 1e-9, 1, 2)
        kind = np.where(i < 0, 0 if self.anchor == 0 else 2, kind)  # the double support after step anchor - 1
        if self.steps is not None:
            final = j >= self.steps
            kind = np.where(final, 3, kind)
            j = np.where(final, self.steps - 1, j)
        return kind, j

    def sample_phases(self, t: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
        """As :meth:`GaitTiming.sample_phases`."""
        return _sample_phases(self.phases, t, period)


PHASES = (INITIAL_DS, SINGLE, DOUBLE, FINAL_DS)


@dataclass(frozen=True)
class FootGeometry:
    """Sole, ZMP security margins and footstep bounds (eq. 13, 19).

    Attributes:
        sole_half_length: half-length of the sole along its x axis [m].
        sole_half_width: half-width of the sole [m].
        margin_x, margin_y: ZMP security margins inside the sole [m].
        step_x_max: largest |dx| of a step relative to the previous support foot, in its frame [m].
        lateral_min, lateral_max: lateral distance between consecutive feet, in the previous
            support foot's frame [m]; lateral_min > 0 keeps the feet from crossing.
        step_yaw_max: largest yaw change between consecutive feet [rad].
        reach_x, reach_y: largest distance of a landing foot from the CoM at touch-down, in the foot's
            frame [m]: the leg's reach, the part of the whole-body constraints that eq. (19) approximates
            (a robot leaning 0.28 m back cannot put a foot 0.55 m ahead of its CoM).
        cross_y: how far a cross-over step (``GaitTiming.adapt`` only) may land past the previous support
            foot's centre line, laterally [m]; 0: no cross-over. It lands behind that foot, clear of its sole
            by ``cross_clearance`` [m] and at most ``cross_x_max`` behind [m] (see :meth:`cross_box`).
    """

    sole_half_length: float = 0.112
    sole_half_width: float = 0.065
    margin_x: float = 0.02
    margin_y: float = 0.02
    step_x_max: float = 0.2
    lateral_min: float = 0.17
    lateral_max: float = 0.40
    step_yaw_max: float = 0.4
    reach_x: float = 0.30
    reach_y: float = 0.25
    cross_y: float = 0.05
    cross_clearance: float = 0.01
    cross_x_max: float = 0.30

    def __post_init__(self):
        require_nonnegative_fields("feet", self)
        if self.margin_x >= self.sole_half_length or self.margin_y >= self.sole_half_width:
            raise ConfigError("feet margins must be smaller than the sole half-size")
        if not 0.0 < self.lateral_min < self.lateral_max:
            raise ConfigError(
                f"feet.lateral_min must be in (0, lateral_max = {self.lateral_max:g}), got {self.lateral_min:g}"
            )

    @property
    def zmp_half_size(self) -> np.ndarray:
        """Half-size of the ZMP rectangle on one sole, after margins [m]."""
        return np.array([self.sole_half_length - self.margin_x, self.sole_half_width - self.margin_y])

    def step_box(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of a ``side`` foot relative to the previous (other) foot, in its frame (eq. 19)."""
        sign = 1.0 if side == "left" else -1.0
        lat = sorted((sign * self.lateral_min, sign * self.lateral_max))
        return np.array([-self.step_x_max, lat[0]]), np.array([self.step_x_max, lat[1]])

    def cross_box(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of a cross-over step of the ``side`` foot relative to the previous foot, in its frame: behind
        it by a sole length plus the clearance (the soles cannot overlap), up to ``cross_y`` past its centre."""
        x = (-self.cross_x_max, -2.0 * self.sole_half_length - self.cross_clearance)
        sign = 1.0 if side == "left" else -1.0
        lat = sorted((sign * self.lateral_min, -sign * self.cross_y))
        return np.array([x[0], lat[0]]), np.array([x[1], lat[1]])


@dataclass(frozen=True)
class Footprint:
    """A foot on the ground: side, sole centre [m] (x, y) and yaw [rad]."""

    side: str
    position: np.ndarray
    yaw: float = 0.0


def double_support_box(a: Footprint, b: Footprint, geometry: FootGeometry) -> tuple[np.ndarray, float, np.ndarray]:
    """Rectangle centred between two feet that lies inside the hull of their ZMP rectangles.

    In the mean-yaw frame, with ``d`` the offset between the sole centres and ``h`` the sole ZMP
    half-size shrunk by ``max(h) |yaw difference| / 2`` (which keeps each rotated sole's rectangle
    conservative), the rectangle of half-size ``(h_x - |d_x|/2, h_y + |d_y|/2)`` has its four corners
    in one of the two shrunk soles, hence lies in their hull.

    When the feet are too far apart along x for such a rectangle (``|d_x| > 1.5 h_x``), the ZMP is
    held on ``b``'s rectangle instead.

    Returns:
        centre (2,) [m], yaw [rad], half-size (2,) [m].
    """
    dyaw = math.remainder(b.yaw - a.yaw, math.tau)
    yaw = a.yaw + dyaw / 2.0
    h = geometry.zmp_half_size
    h = h - np.max(h) * abs(dyaw) / 2.0
    d = rotation(yaw).T @ (b.position - a.position)
    if abs(d[0]) > 1.5 * h[0]:
        return b.position, b.yaw, geometry.zmp_half_size
    half = np.array([h[0] - abs(d[0]) / 2.0, h[1] + abs(d[1]) / 2.0])
    return (a.position + b.position) / 2.0, yaw, half


@dataclass(frozen=True)
class SupportPattern:
    """Which foot carries each preview sample, relative to the next step to land.

    Attributes:
        signature: (phase kinds, steps relative to the steps landed, free steps): what it depends on.
        foot: (N,) ``j - steps_done`` of the sole holding each sample's ZMP (-2, -1: the feet on the
            ground; >= 0: a free step).
        double: ((k, a, b), ...) samples whose ZMP region is the double-support box of the known feet
            ``steps_done + a`` and ``steps_done + b`` (``foot[k]`` is then -1).
        contact_sample, contact_foot: (K,) every sole on the ground at every sample, and which foot it is
            (numbered as ``foot``).
    """

    signature: tuple
    foot: np.ndarray
    double: tuple
    contact_sample: np.ndarray
    contact_foot: np.ndarray

    @cached_property
    def centre_var(self) -> np.ndarray:
        """Free step holding each sample's ZMP, -1 for a known region."""
        return np.maximum(self.foot, -1)

    @cached_property
    def contact_free(self) -> np.ndarray:
        """Free step of each contact, -1 for a known foot."""
        return np.maximum(self.contact_foot, -1)

    @cached_property
    def rows(self) -> np.ndarray:
        """Rows of ``foot`` then ``contact_foot`` in the (feet on the ground, free steps) arrays."""
        return np.concatenate([self.foot, self.contact_foot]) + 2


def support_pattern(kinds: np.ndarray, rel: np.ndarray, free: int) -> SupportPattern:
    """The support of each sample from its phase kind (index in PHASES) and step index relative to the
    steps landed (see :meth:`GaitTiming.sample_phases`), with ``free`` free steps in the horizon."""
    foot = np.empty(len(kinds), dtype=int)
    double = []
    contacts = []
    for k, (kind, j) in enumerate(zip(kinds.tolist(), rel.tolist(), strict=True)):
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
    return SupportPattern((kinds.tobytes(), rel.tobytes(), free), foot, tuple(double), contact_sample, contact_foot)


class SupportSchedule:
    """The support pattern of every tick of a walk, cached: a periodic walk meets the same pattern every step.

    Args:
        timing: the gait timing.
        period: WPG period T [s].
        horizon: N samples.
        start_time: the gait's t = 0 [s].
    """

    def __init__(self, timing: GaitTiming, period: float, horizon: int, start_time: float = 0.0):
        self.timing, self.period, self.horizon, self.start_time = timing, period, horizon, start_time
        self._first = round(timing.first_ds / period)
        self._step = round(timing.step_period / period)
        self._phases: BoundedCache = BoundedCache(256)
        self._patterns: BoundedCache = BoundedCache(256)

    def _tick(self, t0: float) -> tuple[int, int]:
        """(tick within the pattern's period, steps the gait has done before it)."""
        tick = round((t0 - self.start_time) / self.period)
        if self.timing.steps is None and tick >= self._first:  # periodic walk: same pattern every step
            base, tick = divmod(tick - self._first, self._step)
            return tick + self._first, base
        return tick, 0

    def pattern(self, t0: float, steps_done: int, free: int) -> SupportPattern:
        """The support pattern of the tick at t0 [s], with ``steps_done`` steps landed and ``free`` free steps."""
        tick, base = self._tick(t0)

        def phases():
            times = self.period * (tick + np.arange(1, self.horizon + 1))
            return self.timing.sample_phases(times, self.period)

        def build():
            kinds, js = self._phases.get(tick, phases)
            return support_pattern(kinds, js + base - steps_done, free)

        return self._patterns.get((tick, base - steps_done, free), build)
