"""Simulated human partners for the collaboration scenarios (section IV of the paper).

``spring``: a leading human, modelled as a spring-damper at the CoM pulling toward a grip that moves along
a path (a :class:`wpg.trajectory.ComTrajectory` relative to the CoM at t = 0):

    f = k_p (g(t) - c) + b_p (g'(t) - c')     (horizontal, [N]; no torque)

It acts at the CoM on ``plant=lipm``. With ``release`` set, the partner hands the lead over once the force
it applies first exceeds ``release`` [N]: after a human reaction time (RELEASE_DELAY) its pull ramps to zero
over RELEASE_RAMP, as an ideal following partner would feel nothing (the paper's Fig. 5 switch).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wpg.trajectory import ComTrajectory

from .errors import SimError, unknown_name

PARTNER_KINDS = ("spring",)
RELEASE_DELAY = 0.2  # reaction time of a released partner [s]
RELEASE_RAMP = 0.3  # time its pull takes to fade out [s]


@dataclass(frozen=True)
class SpringPartnerSpec:
    """A leading partner's spring and grip path, validated.

    Attributes:
        stiffness: k_p [N/m], >= 0.
        damping: b_p [N s/m], >= 0.
        path: the grip's path, relative to the CoM at t = 0 (origin (0, 0)), starting at ``path.start_time`` [s].
        release: horizontal force [N] above which the partner lets go; None = it never does.
    """

    stiffness: float
    damping: float
    path: ComTrajectory
    release: float | None = None

    def __post_init__(self) -> None:
        for name, unit in (("stiffness", "N/m"), ("damping", "N s/m")):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise SimError(f"scenario.partner.{name} must be >= 0 [{unit}], got {value!r}")
        if self.release is not None and not (math.isfinite(self.release) and self.release > 0.0):
            raise SimError(f"scenario.partner.release must be > 0 [N] or null, got {self.release!r}")

    def attach(self, com: np.ndarray) -> SpringPartner:
        """The partner of an episode whose CoM starts at ``com`` (2,) [m]."""
        return SpringPartner(self, self.path.moved(self.path.start_time, np.asarray(com, dtype=float)))


class SpringPartner:
    """The spring partner during one episode (its grip path in world coordinates, its release).

    Args:
        spec: the validated partner.
        path: its grip path in the world frame.
    """

    def __init__(self, spec: SpringPartnerSpec, path: ComTrajectory) -> None:
        self.spec = spec
        self.path = path
        self.release_time: float | None = None  # when the pull starts fading out [s]

    def grip(self, t: float) -> np.ndarray:
        """(2, 3) grip ``[[x, x', x''], [y, y', y'']]`` at time t [s]."""
        return self.path.sample(np.array([t]))[0]

    def wrench(self, t: float, com_state: np.ndarray) -> np.ndarray:
        """Wrench (6,) ``[fx, fy, 0, 0, 0, 0]`` [N] at the CoM at time t [s] for the CoM state (2, 3)."""
        spec = self.spec
        grip = self.grip(t)
        force = spec.stiffness * (grip[:, 0] - com_state[:, 0]) + spec.damping * (grip[:, 1] - com_state[:, 1])
        if self.release_time is None and spec.release is not None and np.hypot(*force) > spec.release:
            self.release_time = t + RELEASE_DELAY
        if self.release_time is not None:
            force = force * min(1.0, max(0.0, 1.0 - (t - self.release_time) / RELEASE_RAMP))
        return np.array([force[0], force[1], 0.0, 0.0, 0.0, 0.0])


def make_partner(
    kind: str, stiffness: float, damping: float, path: ComTrajectory, release: float | None
) -> SpringPartnerSpec:
    """The partner of a scenario's ``partner`` section.

    Args:
        kind: one of PARTNER_KINDS.
        stiffness: k_p [N/m]; damping: b_p [N s/m].
        path: the grip path relative to the CoM at t = 0.
        release: [N] or None (see :class:`SpringPartnerSpec`).

    Raises:
        SimError: unknown kind, negative gains.
    """
    if kind not in PARTNER_KINDS:
        raise unknown_name("partner kind", kind, PARTNER_KINDS)
    return SpringPartnerSpec(float(stiffness), float(damping), path, release)
