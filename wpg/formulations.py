"""WPG formulations: lists of cost terms and constraints plus the variables they own.

- ``standard`` (eq. 20): velocity tracking, jerk, ZMP centring; ZMP support, footstep box and the
  leg's reach from the CoM; its model contains the predicted external wrench.
- ``baseline``: the same QP with a model that ignores the wrench (Herdt et al. 2010), the wrench
  being an unknown disturbance; the reference for comparisons.
- ``follower`` (eq. 24): the impedance objective (eq. 23) replaces velocity tracking.
- ``leader`` (eq. 26, 30): CoM trajectory tracking; with ``wrench_bounds`` the wrench over the horizon is a
  variable of the QP (eq. 27), bounded (eq. 28) and weighed (eq. 29), and its change weighed
  (``Weights.wrench_rate``, :class:`wpg.terms.WrenchRate`, an addition): the reference the hands must realise.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

from .errors import ConfigError, require_nonnegative_fields
from .gait import FootGeometry
from .terms import (
    ComVelocityTracking,
    Constraint,
    Impedance,
    ImpedanceObjective,
    JerkRegularisation,
    LegReach,
    StepBox,
    Term,
    TrajectoryTracking,
    WrenchBox,
    WrenchRate,
    WrenchRegularisation,
    ZmpCentring,
    ZmpSupport,
)
from .trajectory import ComTrajectory

WrenchBounds = WrenchBox  # the name of the contract (eq. 28)


@dataclass(frozen=True)
class Weights:
    """Objective weights: the paper's alpha, beta, gamma, delta (eq. 20, 24, 30).

    wpg03, the paper's own code, uses 1 : 1e-6 : 50 (velocity : jerk : ZMP) and delta = 0.01. Here gamma is 1:
    with the windowed velocity term (``velocity_window``), gamma = 50 widened the first steps to 0.4 m.

    Attributes:
        velocity: alpha, CoM velocity / impedance / trajectory tracking.
        jerk: beta, CoM jerk.
        zmp: gamma, ZMP centring.
        wrench: delta, wrench magnitude (leader).
        wrench_rate: the wrench's change from sample to sample (leader, :class:`wpg.terms.WrenchRate`, an
            addition to the paper); 0 = the paper's eq. (30).
        velocity_window: samples over which the tracked CoM velocity is averaged (1 = eq. 16 as
            written; the default, two steps, averages out the lateral sway).
    """

    velocity: float = 1.0
    jerk: float = 1e-6
    zmp: float = 1.0
    wrench: float = 0.01
    velocity_window: int = 16
    wrench_rate: float = 0.0

    def __post_init__(self):
        require_nonnegative_fields("weights", self)
        if self.jerk <= 0.0:
            raise ConfigError("weights.jerk must be > 0: it keeps the QP strictly convex")


_KEYS: dict[tuple, int] = {}  # formulation contents -> a small integer, so that cache keys hash fast


@dataclass(frozen=True)
class Formulation:
    """A WPG variant.

    Attributes:
        name: its name.
        objectives: cost terms.
        constraints: constraints.
        sees_wrench: False when the model ignores the external wrench (baseline).
        wrench_bounds: the wrench's bounds when it is a QP variable (leader, eq. 27-28), else None.
        trajectory: the CoM reference of a leader (eq. 26), else None.
    """

    name: str
    objectives: tuple[Term, ...]
    constraints: tuple[Constraint, ...]
    sees_wrench: bool = True
    wrench_bounds: WrenchBox | None = None
    trajectory: ComTrajectory | None = field(default=None, compare=False)  # read per tick, not by the maps

    @property
    def wrench_variable(self) -> bool:
        """True when the wrench is a decision variable (eq. 27)."""
        return self.wrench_bounds is not None

    @property
    def impedance(self) -> Impedance | None:
        """The follower's impedance (eq. 22), None for the other formulations."""
        return next((t.impedance for t in self.objectives if isinstance(t, ImpedanceObjective)), None)

    @cached_property
    def key(self) -> int:
        """Equal for formulations with the same terms, weights and constraints (what the WPG's caches need)."""
        contents = (self.name, self.objectives, self.constraints, self.sees_wrench, self.wrench_bounds)
        return _KEYS.setdefault(contents, len(_KEYS))

    @cached_property
    def active_objectives(self) -> tuple[Term, ...]:
        """The objectives of non-zero weight (a zero weight is the term removed)."""
        return tuple(t for t in self.objectives if t.weight != 0.0)

    @cached_property
    def weighs_wrench_rate(self) -> bool:
        """True when an active objective reads the previous wrench (:class:`wpg.terms.WrenchRate`)."""
        return any(isinstance(t, WrenchRate) for t in self.active_objectives)

    @property
    def window(self) -> int:
        """Past CoM positions the objectives read [ticks]."""
        return max((getattr(t, "window", 1) for t in self.objectives), default=1)

    @property
    def relaxable(self) -> bool:
        return any(c.relaxable for c in self.constraints)


def _constraints(feet: FootGeometry) -> tuple[Constraint, ...]:
    return (ZmpSupport(), StepBox(), LegReach((feet.reach_x, feet.reach_y)))


def _standard(weights: Weights, feet: FootGeometry, name: str, sees_wrench: bool) -> Formulation:
    return Formulation(
        name=name,
        objectives=(
            ComVelocityTracking(weights.velocity, weights.velocity_window),
            JerkRegularisation(weights.jerk),
            ZmpCentring(weights.zmp),
        ),
        constraints=_constraints(feet),
        sees_wrench=sees_wrench,
    )


def follower(weights: Weights, feet: FootGeometry, impedance: Impedance | None = None) -> Formulation:
    """Eq. (24): impedance (eq. 23), jerk and ZMP centring under the standard constraints."""
    return Formulation(
        name="follower",
        objectives=(
            ImpedanceObjective(weights.velocity, impedance or Impedance()),
            JerkRegularisation(weights.jerk),
            ZmpCentring(weights.zmp),
        ),
        constraints=_constraints(feet),
    )


def leader(
    weights: Weights,
    feet: FootGeometry,
    trajectory: ComTrajectory,
    impedance: Impedance | None = None,
    wrench_bounds: WrenchBox | None = None,
) -> Formulation:
    """Eq. (26) under the standard constraints; with ``wrench_bounds``, eq. (30): the wrench a QP variable, plus
    the weighed change of that wrench (:class:`wpg.terms.WrenchRate`, ``weights.wrench_rate``; 0 = eq. 30)."""
    if not isinstance(trajectory, ComTrajectory):
        raise ConfigError("formulation 'leader' needs a trajectory (waypoints and duration) for its CoM reference")
    objectives = (
        TrajectoryTracking(weights.velocity, impedance or Impedance()),
        JerkRegularisation(weights.jerk),
        ZmpCentring(weights.zmp),
    )
    constraints = _constraints(feet)
    if wrench_bounds is not None:
        objectives += (WrenchRegularisation(weights.wrench), WrenchRate(weights.wrench_rate))
        constraints += (wrench_bounds,)
    return Formulation("leader", objectives, constraints, wrench_bounds=wrench_bounds, trajectory=trajectory)


FORMULATIONS = ("standard", "baseline", "follower", "leader")


def make_formulation(
    name: str,
    weights: Weights | None = None,
    feet: FootGeometry | None = None,
    *,
    impedance: Impedance | None = None,
    trajectory: ComTrajectory | None = None,
    wrench_bounds: WrenchBox | None = None,
) -> Formulation:
    """Build a formulation by name (one of FORMULATIONS).

    Args:
        name: 'standard', 'baseline', 'follower' or 'leader'.
        weights: objective weights.
        feet: footstep geometry.
        impedance: the follower's impedance, or the leader's tracking gains (G_mbk); ``Impedance()`` by default.
        trajectory: the leader's CoM reference (required for 'leader').
        wrench_bounds: the leader's wrench bounds; given, the wrench is a QP variable (eq. 27-30).
    """
    weights, feet = weights or Weights(), feet or FootGeometry()
    if name in ("standard", "baseline"):
        return _standard(weights, feet, name, sees_wrench=name == "standard")
    if name == "follower":
        return follower(weights, feet, impedance)
    if name == "leader":
        return leader(weights, feet, trajectory, impedance, wrench_bounds)
    raise ConfigError(f"unknown formulation {name!r}; valid: {list(FORMULATIONS)}")
