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

from wpg.trajectory import ComTrajectory

from .errors import SimError, unknown_name

PARTNER_KINDS = ("spring", "follower")
HANDS = ("left_hand", "right_hand")  # the robot's hand sites a partner may hold
TABLE_MAX_MASS = 10.0  # [kg]: the robot carries half of it, ~49 N on its hands at most (see TableSpec)
RELEASE_DELAY = 0.2  # reaction time of a released partner [s]
RELEASE_RAMP = 0.3  # time its pull takes to fade out [s]
GRIP_MASS = 0.03  # [kg] of each MuJoCo grip body (a tenth of a hand): its inertia is what a hand feels beyond the law
GRIP_SOLREF = (0.002, 1.0)  # the grip's tie to its site: time constant [s] (MuJoCo keeps it >= 2 steps), damping ratio
GRIP_SOLIMP = (0.99, 0.99, 0.001, 0.5, 2.0)  # impedance 0.99 at any violation: a stiff tie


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
    """The partner in MuJoCo: a grip whose spring-damper holds handles (the robot's hand sites, or a carried table's
    far end), integrated by MuJoCo inside ``mj_step`` (:func:`add_partner` builds it; nothing runs in Python between
    the physics steps).

    The grip g (horizontal, at the handles' initial height) moves once per control step (:meth:`update`):
    along the path while it leads; as an admittance while it follows (``kind: follower``, or a ``spring`` partner
    once its force passed ``release``: after RELEASE_DELAY it follows instead of pulling),

        b_a g' = -f + k_a (r(t) - g),    f = k_p (g - P) + b_p (g' - P')      (implicit in g')

    with f the horizontal force it applies, P the handles' mean position minus their initial offsets and r its
    own path. Each of the n handles gets 1/n of k_p and b_p, horizontally toward ``g + offset`` and vertically
    toward its initial height; a table's far end is also held up by half the table's weight.

    In MuJoCo each handle is a light grip body on three slide joints (x, y, z, world axes) tied to its site by a
    stiff ``connect`` equality constraint (the wrist F/T sensors see constraint forces, as they see contacts):
    the joints' stiffness and damping are the handle's share of k_p and b_p, their spring rest position is
    ``g + offset``, and a constant force on the grip body adds b_p g' (and the table's support), so that the force
    on each site is ``k (g + offset - p) + b (g' - p')`` as above (minus the grip body's own inertia, GRIP_MASS x
    its acceleration). :meth:`update` writes the rest positions and that force once per control step.

    Args:
        spec: the validated partner.
        world: the world, its scene extended by :func:`add_partner` with this ``spec``.

    Raises:
        SimError: the world's scene lacks the partner's grip bodies.
    """

    def __init__(self, spec: SpringPartnerSpec, world) -> None:
        self.spec = spec
        m = world.model
        names = gripped_sites(spec)
        self.sites = [world.site_id(name) for name in names]
        grips = [world.body_id(_grip_name(name)) for name in names]
        first, n = grips[0], len(grips)
        if grips != list(range(first, first + n)):
            raise SimError(f"the partner's grip bodies must follow each other in the scene, got ids {grips}")
        self.bodies = slice(first, first + n)  # the grip bodies (their xfrc_applied rows are the partner's)
        q0, v0 = int(m.jnt_qposadr[m.body_jntadr[first]]), int(m.jnt_dofadr[m.body_jntadr[first]])
        self._q, self._v = slice(q0, q0 + 3 * n), slice(v0, v0 + 3 * n)  # x, y, z slide joints per grip, in order
        self._base = m.body_pos[self.bodies].copy()  # the handles' positions at zero joint displacement [m]
        self._stiffness = m.jnt_stiffness[m.body_jntadr[first] + np.arange(3 * n)].reshape(n, 3).copy()  # [N/m]
        self._damping = m.dof_damping[self._v].reshape(n, 3).copy()  # [N s/m]
        self._data = world.data
        self._spring = m.qpos_spring[self._q].reshape(n, 3)  # (view) the joints' rest positions (:meth:`update`)
        self._rest = np.zeros((n, 3))  # the rest positions' offsets from the grip (offsets - base, :meth:`start`)
        self._push = world.data.xfrc_applied[self.bodies]  # (view) the constant force on each grip body [N]
        self._damping_xy = self._damping[:, :2].copy()
        self._hold_gains = list(zip(self._rest.tolist(), self._damping_xy.tolist(), strict=True))  # (_hold)
        self._qpos, self._qvel = world.data.qpos[self._q], world.data.qvel[self._v]  # (views) the grips' joints
        self._state = np.zeros(5)  # g (x, y, 0) [m], g' (x, y) [m/s]: :attr:`grip`, :attr:`grip_velocity` are views
        self._log_q, self._log_v, self._log_state = np.zeros((0, 3 * n)), np.zeros((0, 3 * n)), np.zeros((0, 5))
        self._mean_offset = [0.0, 0.0]
        self._gains = tuple(g.tolist() for g in spec.gains)  # ((k_x, k_y), (b_x, b_y))
        self.height = 0.0
        self.support = 0.0 if spec.table is None else 0.5 * spec.table.mass * float(-m.opt.gravity[2])
        self.offsets = np.zeros((len(self.sites), 3))
        self.grip = self._state[:2]  # g [m] (view)
        self.grip_velocity = self._state[3:]  # g' [m/s] (view)
        self.path = spec.path
        self.following = spec.kind == "follower"
        self.release_time: float | None = None
        self._path_end = self._path_start = None  # the path over a period (:meth:`record`), sampled when needed
        self._starts, self._dt = np.zeros(0), 0.0  # the period's step start times [s] and step [s] (:meth:`record`)

    def start(self, data) -> None:
        """At t = 0 (the world just reset): the grip where the handles are, its path from there."""
        positions = data.site_xpos[self.sites]
        self.grip[:] = positions[:, :2].mean(axis=0)
        self.grip_velocity[:] = 0.0
        self.offsets = positions - np.array([*self.grip, 0.0])
        self.path = self.spec.path.moved(self.spec.path.start_time, self.grip.copy())
        self.following = self.spec.kind == "follower"
        self.release_time = None
        np.subtract(self.offsets, self._base, out=self._rest)
        self._hold_gains = list(zip(self._rest.tolist(), self._damping_xy.tolist(), strict=True))  # (_hold)
        self._mean_offset = (-self._rest[:, :2].sum(axis=0)).tolist()  # sum of (base - offset): P = mean(base + q - o)
        self.height = float(self.offsets[:, 2].mean())  # the grip's height [m]
        self._push[:] = 0.0
        self._push[:, 2] = self.support
        self._hold()

    def _hold(self) -> None:
        """The grip into MuJoCo: the joints' rest positions at ``g + offset`` and the b_p g' force (the support is
        written at :meth:`start`); on Python floats (two numpy calls on (n, 3) rows cost twice the item writes)."""
        gx, gy, gz, vx, vy = self._state.tolist()
        spring, push = self._spring, self._push
        for k, ((rx, ry, rz), (bx, by)) in enumerate(self._hold_gains):
            spring[k, 0], spring[k, 1], spring[k, 2] = rx + gx, ry + gy, rz + gz
            push[k, 0], push[k, 1] = bx * vx, by * vy

    @property
    def force(self) -> np.ndarray:
        """The force (3,) [N] the grip applies in the current state, summed over the handles, world frame."""
        d = self._data
        n = len(self.sites)
        f = self._stiffness * (self._spring - d.qpos[self._q].reshape(n, 3))
        f -= self._damping * d.qvel[self._v].reshape(n, 3)
        f += self._push[:, :3]
        return f.sum(axis=0)

    def update(self, t: float, dt: float, m, d, i: int | None = None) -> None:
        """Move the grip over one control step of ``dt`` [s] from t [s] (explicit Euler when it follows); ``i``:
        step i of the period :meth:`record` sampled the path for (its ``starts[i]`` is t), None: sample it here."""
        spec = self.spec
        if self.release_time is None and spec.release is not None:
            force = self.force
            if np.hypot(force[0], force[1]) > spec.release:
                self.release_time = t + RELEASE_DELAY
        if self.release_time is not None and t >= self.release_time:
            self.following = True
        if not self.following:
            if i is None:
                state = self.path.sample(np.array([t + dt]))[0]
            else:
                if self._path_end is None:  # the period's path, at its first leading step
                    self._path_end = self.path.sample(self._starts + self._dt)
                state = self._path_end[i]
            self.grip[:], self.grip_velocity[:] = state[:, 0], state[:, 1]
            self._hold()
            return
        n = len(self.sites)  # on Python floats (a dozen numpy calls on 2-vectors cost more than the arithmetic)
        q, v = self._qpos.tolist(), self._qvel.tolist()
        (kx, ky), (bx, by) = self._gains
        gx, gy = self.grip.tolist()
        px, py = (sum(q[0::3]) + self._mean_offset[0]) / n, (sum(q[1::3]) + self._mean_offset[1]) / n
        vx, vy = sum(v[0::3]) / n, sum(v[1::3]) / n
        stiffness, damping = spec.admittance_stiffness, spec.admittance_damping
        if stiffness > 0.0:
            if i is None:
                ox, oy = self.path.sample(np.array([t]))[0, :, 0].tolist()
            else:
                if self._path_start is None:  # the period's path, at its first following step
                    self._path_start = self.path.sample(self._starts)
                ox, oy = self._path_start[i, :, 0].tolist()
        else:
            ox, oy = gx, gy
        velocity = (
            (-kx * (gx - px) + bx * vx + stiffness * (ox - gx)) / (damping + bx),
            (-ky * (gy - py) + by * vy + stiffness * (oy - gy)) / (damping + by),
        )
        state = self._state
        state[0], state[1], state[3], state[4] = gx + dt * velocity[0], gy + dt * velocity[1], *velocity
        self._hold()

    def record(self, steps: int, starts: np.ndarray | None = None, dt: float = 0.0) -> None:
        """Start logging a control period of ``steps`` steps (:meth:`log` after each, :meth:`logged` at its end);
        with ``starts`` (steps,) [s], the steps' start times, and their length ``dt`` [s], the path is sampled for the
        whole period at once, for :meth:`update` with ``i`` (at ``starts + dt`` at the first step that leads, at
        ``starts`` at the first that follows with the admittance's stiffness; a partner that only follows without
        it never samples its path)."""
        if starts is not None:
            self._starts, self._dt = np.asarray(starts, dtype=float), dt
            self._path_end = self._path_start = None
        if len(self._log_q) != steps:
            self._log_q, self._log_v = np.zeros((steps, self._log_q.shape[1])), np.zeros((steps, self._log_v.shape[1]))
            self._log_state = np.zeros((steps, 5))

    def log(self, i: int) -> None:
        """Keep the state after control step i of the period: the grips' joints and the grip."""
        self._log_q[i] = self._qpos
        self._log_v[i] = self._qvel
        self._log_state[i] = self._state

    def logged(self) -> tuple[np.ndarray, np.ndarray]:
        """The logged steps' forces (steps, 3) [N] (:attr:`force` at each, the same numbers) and grips (steps, 3)
        ``[g^x, g^y, height]`` [m]."""
        steps, n = len(self._log_q), len(self.sites)
        state = self._log_state[:, None, :]
        f = self._stiffness * (self._rest + state[:, :, :3] - self._log_q.reshape(steps, n, 3))
        f -= self._damping * self._log_v.reshape(steps, n, 3)
        push = np.empty((steps, n, 3))
        np.multiply(self._damping_xy, state[:, :, 3:], out=push[:, :, :2])
        push[:, :, 2] = self.support
        f += push
        grips = self._log_state[:, :3].copy()
        grips[:, 2] = self.height
        return f.sum(axis=1), grips


def gripped_sites(spec: SpringPartnerSpec) -> tuple[str, ...]:
    """The sites the partner's grip holds: the far end of a carried table, else the robot's hands."""
    return ("table_far",) if spec.table is not None else spec.hands


def _grip_name(site: str) -> str:
    return f"partner_grip_{site}"


def add_partner(scene, data, spec: SpringPartnerSpec) -> None:
    """Add a partner to a MuJoCo ``scene`` (``mujoco.MjSpec``) whose robot stands as in ``data``: the carried table
    (:func:`add_table`) if there is one, and for each gripped site (:func:`gripped_sites`) a grip body of GRIP_MASS
    (gravity compensated, no geoms) on three world-axis slide joints, at the site, whose stiffness and damping are
    the site's share of the partner's gains (z: x's), tied to the site by a ``connect`` constraint (GRIP_SOLREF,
    GRIP_SOLIMP: ~2.5e5 N/m, stiff against the partner's hundreds of N/m)."""
    import mujoco

    positions = {h: data.site_xpos[mujoco.mj_name2id(data.model, mujoco.mjtObj.mjOBJ_SITE, h)].copy() for h in HANDS}
    if spec.table is not None:
        positions["table_far"] = add_table(scene, data, spec.table)
    names = gripped_sites(spec)
    share = 1.0 / len(names)
    k, b = spec.gains
    stiffness, damping = share * np.array([k[0], k[1], k[0]]), share * np.array([b[0], b[1], b[0]])
    for site in names:
        name = _grip_name(site)
        body = scene.worldbody.add_body(name=name, pos=positions[site].tolist())
        body.mass = GRIP_MASS
        body.inertia = [GRIP_MASS * 1e-4] * 3
        body.explicitinertial = True
        body.gravcomp = 1.0
        for axis, direction, ki, bi in zip("xyz", np.eye(3), stiffness, damping, strict=True):
            joint = body.add_joint(name=f"{name}_{axis}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=direction.tolist())
            joint.stiffness = [float(ki), 0.0, 0.0]
            joint.damping = [float(bi), 0.0, 0.0]
        body.add_site(name=name)
        eq = scene.add_equality(
            type=mujoco.mjtEq.mjEQ_CONNECT, name1=name, name2=site, objtype=mujoco.mjtObj.mjOBJ_SITE
        )
        eq.solref = list(GRIP_SOLREF)
        eq.solimp = list(GRIP_SOLIMP)


def add_table(spec, data, table: TableSpec) -> np.ndarray:
    """Add the carried table to a MuJoCo ``spec`` (``mujoco.MjSpec``) whose robot stands as in ``data``: a free
    box body (visual only: no contacts) whose near edge's handles sit at the hand sites, each held to its hand by a
    soft ``connect`` equality constraint (solref 0.02 s, damping ratio 1), and a site at the far end's middle
    (``table_far``) for the partner's grip.

    Returns:
        (3,) the world position of ``table_far`` [m].
    """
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
    return middle + [table.length, 0.0, 0.0]
