"""Simulated human partners for the collaboration scenarios (section IV of the paper).

``spring``: a leading human, modelled as a spring-damper pulling toward a grip that moves along a path (a
:class:`wpg.trajectory.ComTrajectory` relative to the CoM at t = 0):

    f = k_p (g(t) - c) + b_p (g'(t) - c')     (horizontal, [N]; no torque)

On ``plant=lipm`` it acts at the CoM. With ``release`` set, the partner hands the lead over once the force
it applies first exceeds ``release`` [N]: after a human reaction time (RELEASE_DELAY) its pull ramps to zero
over RELEASE_RAMP, as an ideal following partner would feel nothing (the paper's Fig. 5 switch).

``follower``: a following human, an admittance that yields to the force it feels, with an optional stiffness
back to its own path (:class:`MujocoPartner`); on ``plant=lipm`` it is the ideal follower that yields exactly
the leader's wrench reference, which that plant applies already, so it adds nothing there.

On ``plant=mujoco`` (:class:`MujocoPartner`) the grip holds the robot's hands (``hands``) through the same
spring-damper, in 3-D (the grip keeps the hands' initial height), or the far end of a carried table
(``table``: a free MuJoCo body held by both robot hands through soft ``connect`` equality constraints).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wholebody.estimation import cross
from wpg.trajectory import ComTrajectory

from .errors import SimError, unknown_name

PARTNER_KINDS = ("spring", "follower")
HANDS = ("left_hand", "right_hand")  # the robot's hand sites a partner may hold
TABLE_MAX_MASS = 10.0  # [kg]: the robot carries half of it, ~49 N on its hands at most (see TableSpec)
RELEASE_DELAY = 0.2  # reaction time of a released partner [s]
RELEASE_RAMP = 0.3  # time its pull takes to fade out [s]


@dataclass(frozen=True)
class TableSpec:
    """A table carried by the robot (its near edge, both hands) and the partner (its far end's middle).

    Attributes:
        mass: [kg], > 0 and <= TABLE_MAX_MASS: each robot hand then carries a quarter of its weight, 25 N at
            most, what the arm's servos hold with the sag integral at the nominal hand pose.
        length: along the carrying direction [m], > 0 (the distance from the hands to the partner's grip).
        width: across [m], > 0 (wider than the hands' separation looks right, but any width works).
    """

    mass: float = 5.0
    length: float = 1.2
    width: float = 0.6

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mass) and 0.0 < self.mass <= TABLE_MAX_MASS):
            raise SimError(
                f"scenario.partner.object.mass = {self.mass!r} kg: the robot holds a table of at most "
                f"{TABLE_MAX_MASS:g} kg (and more than 0)"
            )
        for name in ("length", "width"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise SimError(f"scenario.partner.object.{name} must be > 0 [m], got {value!r}")


@dataclass(frozen=True)
class SpringPartnerSpec:
    """A leading partner's spring and grip path, validated.

    Attributes:
        stiffness: k_p [N/m], >= 0.
        damping: b_p [N s/m], >= 0.
        path: the grip's path, relative to the CoM at t = 0 (origin (0, 0)), starting at ``path.start_time`` [s].
        release: horizontal force [N] above which the partner lets go (on MuJoCo it then follows, as
            ``follower`` does); None = it never does.
        kind: one of PARTNER_KINDS.
        admittance_damping: b_a [N s/m] > 0 of a following partner: it moves at the force it feels / b_a.
        admittance_stiffness: k_a [N/m] >= 0 pulling a following partner back to its own path (0: none).
        hands: the robot's hand sites the grip holds (MuJoCo), a subset of HANDS.
        table: a carried table between the robot's hands and the grip, or None.
        lateral_stiffness: k_p along y [N/m] (across the robot's initial heading), >= 0; None = ``stiffness``.
        lateral_damping: b_p along y [N s/m], >= 0; None = ``damping``. A human holding the robot's hands yields
            sideways: with the stiffness of the pull there, the robot's own gait sway (+-3 cm) alone makes a
            +-6 N lateral force that a follower answers.
    """

    stiffness: float
    damping: float
    path: ComTrajectory
    release: float | None = None
    kind: str = "spring"
    admittance_damping: float = 100.0
    admittance_stiffness: float = 0.0
    hands: tuple[str, ...] = HANDS
    table: TableSpec | None = None
    lateral_stiffness: float | None = None
    lateral_damping: float | None = None

    def __post_init__(self) -> None:
        for name, unit in (
            ("stiffness", "N/m"),
            ("damping", "N s/m"),
            ("admittance_stiffness", "N/m"),
            ("lateral_stiffness", "N/m"),
            ("lateral_damping", "N s/m"),
        ):
            value = getattr(self, name)
            if value is None:
                continue
            if not (math.isfinite(value) and value >= 0.0):
                field = name.replace("admittance_", "admittance.")
                raise SimError(f"scenario.partner.{field} must be >= 0 [{unit}], got {value!r}")
        if not (math.isfinite(self.admittance_damping) and self.admittance_damping > 0.0):
            raise SimError(f"scenario.partner.admittance.damping must be > 0 [N s/m], got {self.admittance_damping!r}")
        if not self.hands:
            raise SimError(f"scenario.partner.hands must name at least one hand; valid hands: {', '.join(HANDS)}")
        for hand in self.hands:
            if hand not in HANDS:
                raise unknown_name("hand", hand, HANDS, plural="hands for scenario.partner.hands")
        if self.table is not None and len(self.hands) != 2:
            raise SimError(
                "scenario.partner.object (a table) is held by both hands: scenario.partner.hands must be both"
            )
        if self.release is not None and not (math.isfinite(self.release) and self.release > 0.0):
            raise SimError(f"scenario.partner.release must be > 0 [N] or null, got {self.release!r}")

    @property
    def gains(self) -> tuple[np.ndarray, np.ndarray]:
        """(k_p, b_p) per horizontal axis (x, y) [N/m], [N s/m]."""
        ky = self.stiffness if self.lateral_stiffness is None else self.lateral_stiffness
        by = self.damping if self.lateral_damping is None else self.lateral_damping
        return np.array([self.stiffness, ky]), np.array([self.damping, by])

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
        k, b = spec.gains
        force = k * (grip[:, 0] - com_state[:, 0]) + b * (grip[:, 1] - com_state[:, 1])
        if self.release_time is None and spec.release is not None and np.hypot(*force) > spec.release:
            self.release_time = t + RELEASE_DELAY
        if self.release_time is not None:
            force = force * min(1.0, max(0.0, 1.0 - (t - self.release_time) / RELEASE_RAMP))
        return np.array([force[0], force[1], 0.0, 0.0, 0.0, 0.0])


def make_partner(
    kind: str, stiffness: float, damping: float, path: ComTrajectory, release: float | None, **more
) -> SpringPartnerSpec:
    """The partner of a scenario's ``partner`` section.

    Args:
        kind: one of PARTNER_KINDS.
        stiffness: k_p [N/m]; damping: b_p [N s/m].
        path: the grip path relative to the CoM at t = 0.
        release: [N] or None (see :class:`SpringPartnerSpec`).
        more: the other :class:`SpringPartnerSpec` fields (admittance, hands, table).

    Raises:
        SimError: unknown kind, negative gains, an unknown hand, a table too heavy.
    """
    if kind not in PARTNER_KINDS:
        raise unknown_name("partner kind", kind, PARTNER_KINDS)
    return SpringPartnerSpec(float(stiffness), float(damping), path, release, kind=kind, **more)


class MujocoPartner:
    """The partner in MuJoCo: a grip whose spring-damper acts on handles (the robot's hand sites, or a carried
    table's far end) at every physics step (:meth:`apply`, the :class:`sim.world.World`'s interaction; the
    partner owns those bodies' ``xfrc_applied`` rows).

    The grip g (horizontal, at the handles' initial height) moves once per control step (:meth:`update`):
    along the path while it leads; as an admittance while it follows (``kind: follower``, or a ``spring`` partner
    once its force passed ``release``: after RELEASE_DELAY it follows instead of pulling),

        b_a g' = -f + k_a (r(t) - g),    f = k_p (g - P) + b_p (g' - P')      (implicit in g')

    with f the horizontal force it applies, P the handles' mean position minus their initial offsets and r its
    own path. Each of the n handles gets 1/n of k_p and b_p, horizontally toward ``g + offset`` and vertically
    toward its initial height; a table's far end is also held up by half the table's weight.

    Args:
        spec: the validated partner.
        world: the world (its model has the table when ``spec.table`` is set, see :func:`add_table`).
    """

    def __init__(self, spec: SpringPartnerSpec, world) -> None:
        import mujoco

        self.spec = spec
        self._mujoco = mujoco
        m = world.model
        names = ("table_far",) if spec.table is not None else spec.hands
        self.sites = [world.site_id(name) for name in names]
        self.bodies = [int(m.site_bodyid[s]) for s in self.sites]
        share = 1.0 / len(self.sites)
        self._gains = (share * spec.gains[0], share * spec.gains[1])  # per handle, x and y (z: x's)
        self.support = 0.0 if spec.table is None else 0.5 * spec.table.mass * float(-m.opt.gravity[2])
        self._velocity = np.zeros(6)
        self.offsets = np.zeros((len(self.sites), 3))
        self.grip = np.zeros(2)  # g [m]
        self.grip_velocity = np.zeros(2)  # g' [m/s]
        self.force = np.zeros(3)  # the force applied at the last physics step [N], world frame
        self.path = spec.path
        self.following = spec.kind == "follower"
        self.release_time: float | None = None

    def start(self, data) -> None:
        """At t = 0 (the world just reset): the grip where the handles are, its path from there."""
        positions = data.site_xpos[self.sites]
        self.grip = positions[:, :2].mean(axis=0)
        self.grip_velocity = np.zeros(2)
        self.offsets = positions - np.array([*self.grip, 0.0])
        self.path = self.spec.path.moved(self.spec.path.start_time, self.grip.copy())
        self.following = self.spec.kind == "follower"
        self.release_time = None
        self.force[:] = 0.0

    def _handles(self, m, d) -> tuple[np.ndarray, np.ndarray]:
        """Handle positions (n, 3) [m] and linear velocities (n, 3) [m/s], world frame."""
        v = self._velocity
        velocities = np.empty((len(self.sites), 3))
        for j, site in enumerate(self.sites):
            self._mujoco.mj_objectVelocity(m, d, self._mujoco.mjtObj.mjOBJ_SITE, site, v, 0)
            velocities[j] = v[3:]
        return d.site_xpos[self.sites], velocities

    def update(self, t: float, dt: float, m, d) -> None:
        """Move the grip over one control step of ``dt`` [s] from t [s] (explicit Euler when it follows)."""
        spec = self.spec
        horizontal = np.hypot(self.force[0], self.force[1])
        if self.release_time is None and spec.release is not None and horizontal > spec.release:
            self.release_time = t + RELEASE_DELAY
        if self.release_time is not None and t >= self.release_time:
            self.following = True
        if not self.following:
            state = self.path.sample(np.array([t + dt]))[0]
            self.grip, self.grip_velocity = state[:, 0].copy(), state[:, 1].copy()
            return
        positions, velocities = self._handles(m, d)
        p = (positions - self.offsets)[:, :2].mean(axis=0)
        v = velocities[:, :2].mean(axis=0)
        k, b = spec.gains
        own = self.path.sample(np.array([t]))[0][:, 0] if spec.admittance_stiffness > 0.0 else self.grip
        velocity = (-k * (self.grip - p) + b * v + spec.admittance_stiffness * (own - self.grip)) / (
            spec.admittance_damping + b
        )
        self.grip_velocity = velocity
        self.grip = self.grip + dt * velocity

    def apply(self, m, d) -> None:
        """The spring-damper's forces at the handles, into their bodies' ``xfrc_applied`` rows (the torque moved
        from the handle to the body's CoM; a wrist F/T sensor sees ``xfrc_applied``, not ``qfrc_applied``)."""
        k, b = self._gains
        positions, velocities = self._handles(m, d)
        offsets, bodies = self.offsets, self.bodies
        f = np.empty((len(bodies), 3))
        f[:, :2] = k * (self.grip + offsets[:, :2] - positions[:, :2]) + b * (self.grip_velocity - velocities[:, :2])
        f[:, 2] = k[0] * (offsets[:, 2] - positions[:, 2]) - b[0] * velocities[:, 2] + self.support
        xfrc = d.xfrc_applied
        xfrc[bodies] = 0.0
        np.add.at(xfrc, (bodies, slice(0, 3)), f)
        np.add.at(xfrc, (bodies, slice(3, 6)), cross(positions - d.xipos[bodies], f))
        self.force[:] = f.sum(axis=0)


def add_table(spec, data, table: TableSpec) -> None:
    """Add the carried table to a MuJoCo ``spec`` (``mujoco.MjSpec``) whose robot stands as in ``data``: a free
    box body (visual only: no contacts) whose near edge's handles sit at the hand sites, each held to its hand by a
    soft ``connect`` equality constraint (solref 0.02 s, damping ratio 1), and a site at the far end's middle
    (``table_far``) for the partner's grip."""
    import mujoco

    hands = np.array([data.site_xpos[mujoco.mj_name2id(data.model, mujoco.mjtObj.mjOBJ_SITE, h)] for h in HANDS])
    middle = hands.mean(axis=0)
    half = 0.5 * table.length
    body = spec.worldbody.add_body(name="table", pos=(middle + [half, 0.0, 0.0]).tolist())
    body.add_freejoint(name="table_free")
    thickness = 0.02
    body.mass = table.mass
    body.inertia = [
        table.mass / 12.0 * (table.width**2 + thickness**2),
        table.mass / 12.0 * (table.length**2 + thickness**2),
        table.mass / 12.0 * (table.length**2 + table.width**2),
    ]
    body.ipos = [0.0, 0.0, 0.0]
    body.explicitinertial = True
    body.add_geom(
        name="table_top",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[half, 0.5 * table.width, 0.5 * thickness],
        contype=0,
        conaffinity=0,
        rgba=[0.65, 0.45, 0.25, 1.0],
    )
    for hand, position in zip(HANDS, hands, strict=True):
        handle = f"table_{hand}"
        body.add_site(name=handle, pos=(position - middle - [half, 0.0, 0.0]).tolist())
        eq = spec.add_equality(
            type=mujoco.mjtEq.mjEQ_CONNECT, name1=handle, name2=hand, objtype=mujoco.mjtObj.mjOBJ_SITE
        )
        eq.solref = [0.02, 1.0]
    body.add_site(name="table_far", pos=[half, 0.0, 0.0])
