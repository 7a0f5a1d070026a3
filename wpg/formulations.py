"""WPG formulations: lists of cost terms and constraints plus the variables they own.

- ``standard`` (eq. 20): velocity tracking, jerk, ZMP centring; ZMP support, footstep box and the
  leg's reach from the CoM; its model contains the predicted external wrench.
- ``baseline``: the same QP with a model that ignores the wrench (Herdt et al. 2010), the wrench
  being an unknown disturbance; the reference for comparisons.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from .errors import ConfigError, require_nonnegative_fields
from .gait import FootGeometry
from .terms import (
    ComVelocityTracking,
    Constraint,
    JerkRegularisation,
    LegReach,
    StepBox,
    Term,
    ZmpCentring,
    ZmpSupport,
)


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
        velocity_window: samples over which the tracked CoM velocity is averaged (1 = eq. 16 as
            written; the default, two steps, averages out the lateral sway).
    """

    velocity: float = 1.0
    jerk: float = 1e-6
    zmp: float = 1.0
    wrench: float = 0.01
    velocity_window: int = 16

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
    """

    name: str
    objectives: tuple[Term, ...]
    constraints: tuple[Constraint, ...]
    sees_wrench: bool = True

    @cached_property
    def key(self) -> int:
        """Equal for formulations with the same terms, weights and constraints (what the WPG's caches need)."""
        return _KEYS.setdefault((self.name, self.objectives, self.constraints, self.sees_wrench), len(_KEYS))

    @cached_property
    def active_objectives(self) -> tuple[Term, ...]:
        """The objectives of non-zero weight (a zero weight is the term removed)."""
        return tuple(t for t in self.objectives if t.weight != 0.0)

    @property
    def window(self) -> int:
        """Past CoM positions the objectives read [ticks]."""
        return max((getattr(t, "window", 1) for t in self.objectives), default=1)

    @property
    def relaxable(self) -> bool:
        return any(c.relaxable for c in self.constraints)


def _standard(weights: Weights, feet: FootGeometry, name: str, sees_wrench: bool) -> Formulation:
    return Formulation(
        name=name,
        objectives=(
            ComVelocityTracking(weights.velocity, weights.velocity_window),
            JerkRegularisation(weights.jerk),
            ZmpCentring(weights.zmp),
        ),
        constraints=(ZmpSupport(), StepBox(), LegReach((feet.reach_x, feet.reach_y))),
        sees_wrench=sees_wrench,
    )


FORMULATIONS = {
    "standard": lambda w, f: _standard(w, f, "standard", sees_wrench=True),
    "baseline": lambda w, f: _standard(w, f, "baseline", sees_wrench=False),
}


def make_formulation(name: str, weights: Weights | None = None, feet: FootGeometry | None = None) -> Formulation:
    """Build a formulation by name; the valid names are the keys of FORMULATIONS."""
    if name not in FORMULATIONS:
        raise ConfigError(f"unknown formulation {name!r}; valid: {sorted(FORMULATIONS)}")
    return FORMULATIONS[name](weights or Weights(), feet or FootGeometry())
