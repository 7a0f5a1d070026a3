"""Cost terms and constraints of the WPG QP, each a small object that defines its piece of the QP once.

Decision vector ``X = [jerk_x (N), jerk_y (N), step_x (M), step_y (M), f^x (N), f^y (N), n^x (N), n^y (N)]``
(eq. 11; eq. 27 adds the wrench, its torques only when they may be non-zero). Footstep variables are the
free landing positions in the world frame: the paper's ``V_p0 + V P`` directly, so the footstep box of
eq. (19) becomes rows ``R_prev^T (p_j - p_prev)``.

Every per-tick number (CoM state, velocity or trajectory references, wrench, support regions, ...) is a
block of the tick's parameter vector ``P`` (:class:`ParamLayout`), and every piece of the QP is linear in
it. So each term is defined once, as a function of the QP's structure (horizon, free steps, support
pattern, ZMP heights, yaws) and of parameters ``p`` given as columns, shape ``(len(P), k)``:

- a cost term returns ``(J, r)``: its cost is ``weight / 2 ||J X - r||^2``, ``r`` linear in ``p``;
- a constraint returns ``(C, lower, upper)``: ``lower <= C X <= upper``, the bounds linear in ``p``.

Evaluated on one tick's P (``k = 1``, :meth:`Term.evaluate`) a term gives that tick's piece of the QP;
evaluated on the identity (``k = len(P)``) it gives its maps, ``r = R P``: the WPG (:mod:`wpg.mpc`) keeps
them with ``H`` and ``C`` for a structure that comes back, and such a tick is a few matrix-vector products.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import ClassVar

import numpy as np

from .errors import ConfigError


@dataclass(frozen=True)
class Layout:
    """Sizes and slices of the decision vector.

    Attributes:
        horizon: N samples.
        free_steps: M free footsteps.
        wrench_force: the horizontal force (f^x, f^y) of each sample is a variable (eq. 27).
        wrench_torque: the torques (n^x, n^y) of each sample are variables too.
    """

    horizon: int
    free_steps: int
    wrench_force: bool = False
    wrench_torque: bool = False

    @property
    def size(self) -> int:
        return self.wrench_slice.stop

    def jerk_axis(self, axis: int) -> slice:
        return slice(axis * self.horizon, (axis + 1) * self.horizon)

    def step_axis(self, axis: int) -> slice:
        start = 2 * self.horizon + axis * self.free_steps
        return slice(start, start + self.free_steps)

    @property
    def wrench_slice(self) -> slice:
        """Every wrench variable: ``f^x, f^y`` (N each), then ``n^x, n^y`` (N each) if they are variables."""
        start = 2 * self.horizon + 2 * self.free_steps
        count = (2 if self.wrench_force else 0) + (2 if self.wrench_torque else 0)
        return slice(start, start + count * self.horizon)

    def force_axis(self, axis: int) -> slice:
        """f^x (axis 0) or f^y (axis 1) of each sample [N]."""
        start = self.wrench_slice.start + axis * self.horizon
        return slice(start, start + self.horizon)

    def torque_axis(self, axis: int) -> slice:
        """n^x (axis 0) or n^y (axis 1) of each sample [N m]."""
        start = self.wrench_slice.start + (2 + axis) * self.horizon
        return slice(start, start + self.horizon)


class ParamLayout:
    """Named blocks of the tick's parameter vector P, each a slice attribute (size 0 when unused):

    - ``velocity_ref`` (2N): the velocity reference of eq. (16) (windowed: its mean over the window);
    - ``past_positions`` (2w): CoM positions of the last w ticks, row-major (w, 2);
    - ``com_reference`` (6N): the leader's CoM reference (eq. 26): positions, velocities, accelerations;
    - ``force`` (2N): the predicted horizontal force ``f^x, f^y`` over the horizon [N] (eq. 23);
    - ``anchor`` (2): where the follower's spring holds the CoM (eq. 22) [m];
    - ``previous_wrench`` (2 or 4): the leader's wrench variables' values over the period just played,
      ``f^x, f^y`` [N] (then ``n^x, n^y`` [N m]), for :class:`WrenchRate`;
    - ``state`` (6): CoM state ``[x, x', x'', y, y', y'']`` at the tick;
    - ``zmp_shift`` (2N): the ZMP offset of the predicted wrench ``G_k f_k`` (eq. 8) minus the support
      region's centre;
    - ``half_size`` (2N): half-sizes of the support regions;
    - ``steps`` (6M): per free step, the previous foot's position when it is known (0 otherwise), then the
      lower and upper corners of the box of eq. (19), row-major (M, 3, 2);
    - ``contact_position`` (2K): per sole contact, row-major (K, 2), its position when known;
    - ``one`` (1): the constant 1.

    Vectors of 2N entries hold x rows then y rows. The cost terms read the blocks up to ``zmp_shift``, the
    bounds those from ``state`` on: each side's maps keep only the columns it reads.
    """

    BLOCKS = (
        "velocity_ref",
        "past_positions",
        "com_reference",
        "force",
        "anchor",
        "previous_wrench",
        "state",
        "zmp_shift",
        "half_size",
        "steps",
        "contact_position",
        "one",
    )

    def __init__(
        self,
        horizon: int,
        window: int,
        free_steps: int,
        contacts: int,
        reference: bool,
        force: bool,
        wrench_channels: int = 0,
    ):
        N = horizon
        self.key = (horizon, window, free_steps, contacts, reference, force, wrench_channels)
        sizes = (2 * N, 2 * window, 6 * N if reference else 0, 2 * N if force else 0, 2 if force else 0)
        sizes += (wrench_channels, 6)
        sizes += (2 * N, 2 * N, 6 * free_steps, 2 * contacts, 1)
        start = 0
        for name, n in zip(self.BLOCKS, sizes, strict=True):
            setattr(self, name, slice(start, start + n))
            start += n
        self.size = start


@dataclass(frozen=True)
class Affine:
    """An affine function of the decision vector, ``J X + S p[state] (+ p[shift])``, x rows then y rows."""

    J: np.ndarray
    S: np.ndarray  # (rows, 6) map of the CoM state
    state: slice  # the state's block of P
    shift: slice | None = None  # a block of P added as it is

    def at(self, p: np.ndarray) -> np.ndarray:
        """The constant part (rows, k) for parameters ``p`` (len(P), k)."""
        c = self.S @ p[self.state]
        return c if self.shift is None else c + p[self.shift]


@dataclass(frozen=True)
class Kinematics:
    """Jacobians (2N, n) of the horizon's CoM position, velocity, acceleration, ZMP and horizontal force,
    and their maps (2N, 6) from the CoM state (x rows then y rows); cached per cost structure. The ZMP's pair
    depends on the ZMP heights (eq. 6) too, the others do not: ``zmp`` is None in the kinematics the WPG keeps
    across ZMP heights."""

    position: tuple[np.ndarray, np.ndarray]
    velocity: tuple[np.ndarray, np.ndarray]
    acceleration: tuple[np.ndarray, np.ndarray]
    zmp: tuple[np.ndarray, np.ndarray] | None  # ZMP minus its support region's centre
    force: tuple[np.ndarray, np.ndarray]  # the part of the force that depends on X and the state

    @cached_property
    def sample_states(self) -> tuple[np.ndarray, np.ndarray]:
        """(J, S) of positions, velocities and accelerations stacked (6N rows)."""
        parts = (self.position, self.velocity, self.acceleration)
        return np.vstack([p[0] for p in parts]), np.vstack([p[1] for p in parts])


@dataclass(frozen=True)
class FreeStep:
    """A free footstep of the horizon: its box relative to the previous support foot (eq. 19)."""

    index: int  # step number since the start of the walk
    side: str
    yaw: float  # [rad], fixed before the QP
    previous_free: int  # index of the previous foot among the free steps, -1 if it is known
    previous_yaw: float


@dataclass
class TickData:
    """The structure of one tick's QP: what every term reads besides the parameters.

    Attributes:
        layout: the decision vector.
        params: the parameter vector's blocks.
        period: T [s].
        kinematics: the horizon's Jacobians and state maps.
        region_yaw: (N,) yaw of each sample's support region [rad].
        steps: the free steps.
        contact_sample, contact_free, contact_yaw: (K,) every sole on the ground at every sample: its
            sample, its free step (-1: a known foot, whose position is in P) and its yaw [rad].
        p: the parameter vector of the tick it was built for.
        zmp_height: (N,) ``m c^z / (m g - f^z)`` of each interval [m], eq. (6) (the pendulum's, for the
            capture point of :class:`TerminalCapturePoint`).

    The ZMP heights follow the measured f^z, which can change every tick: a term or constraint that reads the ZMP
    (``zmp_from_centre``) or ``zmp_height`` declares ``reads_zmp = True``, and the WPG keeps the others' pieces
    across ZMP heights, building them from data without the ZMP (``kinematics.zmp`` and ``zmp_height`` None;
    reading the ZMP there raises :class:`wpg.errors.ConfigError`).
    """

    layout: Layout
    params: ParamLayout
    period: float
    kinematics: Kinematics
    region_yaw: np.ndarray
    steps: tuple[FreeStep, ...]
    contact_sample: np.ndarray
    contact_free: np.ndarray
    contact_yaw: np.ndarray
    p: np.ndarray | None = None
    zmp_height: np.ndarray | None = None

    def _affine(self, pair: tuple[np.ndarray, np.ndarray], shift: slice | None = None) -> Affine:
        return Affine(pair[0], pair[1], self.params.state, shift)

    @property
    def com_position(self) -> Affine:
        return self._affine(self.kinematics.position)

    @property
    def com_velocity(self) -> Affine:
        return self._affine(self.kinematics.velocity)

    @property
    def com_acceleration(self) -> Affine:
        return self._affine(self.kinematics.acceleration)

    @property
    def zmp_from_centre(self) -> Affine:
        """ZMP minus the centre of its support region, world frame [m] (eq. 8-10)."""
        if self.kinematics.zmp is None:
            raise ConfigError("a term read the ZMP without declaring it: set reads_zmp = True on its class")
        return self._affine(self.kinematics.zmp, self.params.zmp_shift)

    @property
    def force(self) -> Affine:
        """The horizontal force over the horizon that the formulation assumes [N] (predicted, or a variable)."""
        return self._affine(self.kinematics.force, self.params.force if self.params.force.stop else None)


# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Term:
    """A weighted least-squares objective ``weight / 2 ||J X - r||^2``."""

    weight: float
    equation: ClassVar[str] = ""
    reads_zmp: ClassVar[bool] = False  # reads ``data.zmp_from_centre`` / ``data.zmp_height`` (see TickData)

    def residual(self, data: TickData, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        """(J, r): J depends on the tick's structure only, r (rows, k) is linear in ``p`` (len(P), k)."""
        raise NotImplementedError

    def zmp_rows(self, data: TickData) -> np.ndarray | None:
        """See :func:`zmp_rows`."""
        return None

    def evaluate(self, data: TickData, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(J, r) at one tick's parameters ``p`` (len(P),)."""
        J, r = self.residual(data, p[:, None])
        return J, r[:, 0]


def zmp_rows(data: TickData) -> np.ndarray:
    """The sample of each of the 2N ZMP rows, x rows then y rows: what a term or constraint that reads the ZMP only
    row by row (each of its rows a linear function of sample k's x and y ZMP rows, the two rows of that sample
    mixed by a rotation at most, plus what does not read the ZMP) returns from its ``zmp_rows``.

    The ZMP's Jacobian and state map are affine in each sample's height h_k = m c^z / (m g - f^z_k) [m] (eq. 6, 9:
    ``pos - h_k acc``, plus the wrench's ``h_k / m`` and ``h_k / (m c^z)`` terms), rows k and N + k in h_k; so is
    then every row of such a term: the WPG keeps its pieces at h = 0 and h = 1 and scales their difference by the
    rows' heights when the heights change (a measured f^z, every tick). None (the default): not so (e.g. a
    square root of h)."""
    return np.tile(np.arange(data.layout.horizon), 2)


@lru_cache(maxsize=8)
def _window_difference(N: int, w: int) -> np.ndarray:
    """(2N, 2N) map from the sample positions to ``(c_k - c_{k-w}) / w`` (their future part)."""
    D = np.kron(np.eye(2), np.eye(N) - np.eye(N, k=-w)) / w
    D.setflags(write=False)
    return D


@dataclass(frozen=True)
class ComVelocityTracking(Term):
    """``||C' - C'_ref||^2``, eq. (16), optionally on the velocity averaged over a window.

    With ``window = 1`` each sample's velocity tracks the reference (eq. 16 as written). With
    ``window = w > 1`` the tracked quantity is the mean velocity over the last w samples,
    ``(c_k - c_{k-w}) / (w T)``, past positions coming from the WPG's history, against the mean of
    the reference over the same samples: the sway that the LIPM needs to walk (velocities from
    -0.15 to 0.6 m/s when walking sideways at 0.1 m/s) then costs nothing, while eq. (16) prefers
    stepping in place to sideways walking.
    """

    window: int = 1
    equation = "16"

    def __post_init__(self):
        if int(self.window) != self.window or self.window < 1:
            raise ConfigError(f"velocity window must be an integer >= 1 [samples], got {self.window!r}")

    def residual(self, data, p):
        reference = p[data.params.velocity_ref]
        if self.window == 1:
            velocity = data.com_velocity
            return velocity.J, reference - velocity.at(p)
        N, w, position = data.layout.horizon, self.window, data.com_position
        D = _window_difference(N, w)
        c = D @ position.at(p)
        m = min(w, N)  # the window starts in the past for k = 1 .. min(w, N)
        past = p[data.params.past_positions].reshape(w, 2, p.shape[1])  # c at t0 - (w-1) T .. t0
        c[:m] -= past[:m, 0] / w
        c[N : N + m] -= past[:m, 1] / w
        return D @ position.J / data.period, reference - c / data.period


@dataclass(frozen=True)
class JerkRegularisation(Term):
    """``||C'''||^2``, eq. (17)."""

    equation = "17"

    def residual(self, data, p):
        N = data.layout.horizon
        return np.eye(2 * N, data.layout.size), np.zeros((2 * N, p.shape[1]))


@dataclass(frozen=True)
class ZmpCentring(Term):
    """``||Z||^2``: ZMP to the centre of its support region, eq. (18)."""

    equation = "18"
    reads_zmp = True

    def residual(self, data, p):
        zmp = data.zmp_from_centre
        return zmp.J, -zmp.at(p)

    def zmp_rows(self, data):
        return zmp_rows(data)


@dataclass(frozen=True)
class Impedance:
    """Mass-spring-damper gains of G_mbk, eq. (22): ``f = m c'' + b c' + k c`` per horizontal axis.

    Attributes:
        stiffness: k [N/m]; 0 = damping only (the paper's Fig. 5 follower).
        damping: b [N s/m]; None = critically damped, ``b = 2 sqrt(m k)``.
        mass: m [kg].
    """

    stiffness: float = 50.0
    damping: float | None = None
    mass: float = 1.0

    def __post_init__(self):
        for name in ("stiffness", "damping", "mass"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value >= 0.0):
                raise ConfigError(f"impedance.{name} must be a finite value >= 0, got {value!r}")
        if self.b == 0.0 and self.stiffness == 0.0:
            raise ConfigError(
                "impedance: damping and stiffness are both zero; the CoM would not be held to anything "
                "(give impedance.damping > 0 or impedance.stiffness > 0)"
            )

    @property
    def b(self) -> float:
        """The damping b [N s/m], resolved."""
        return 2.0 * float(np.sqrt(self.mass * self.stiffness)) if self.damping is None else float(self.damping)

    @property
    def scale(self) -> float:
        """Each impedance row is divided by b (by k without damping), as wpg03 does: the cost then has the scale
        of a velocity error, like eq. (16)'s, and alpha keeps its meaning across formulations [N s/m]."""
        return self.b if self.b > 0.0 else self.stiffness

    def rows(self, acceleration, velocity, position):
        """``(m c'' + b c' + k c) / scale`` of three like-shaped arrays."""
        return (self.mass * acceleration + self.b * velocity + self.stiffness * position) / self.scale


@dataclass(frozen=True)
class ImpedanceObjective(Term):
    """``||G_mbk C^ - S_xy F^||^2``, eq. (23): the follower's CoM behaves as a mass-spring-damper under the
    predicted horizontal force (``data.force``), its spring anchored where the follower started
    (``P.anchor``)."""

    impedance: Impedance = Impedance()
    equation = "23"

    def residual(self, data, p):
        imp, N = self.impedance, data.layout.horizon
        acc, vel, pos, force = data.com_acceleration, data.com_velocity, data.com_position, data.force
        anchor = np.repeat(p[data.params.anchor], N, axis=0)
        J = imp.rows(acc.J, vel.J, pos.J) - force.J / imp.scale
        c = imp.rows(acc.at(p), vel.at(p), pos.at(p) - anchor) - force.at(p) / imp.scale
        return J, -c


@dataclass(frozen=True)
class TrajectoryTracking(Term):
    """``||G_mbk (C^_ref - C^)||^2``, eq. (25)-(26): the leader's CoM tracks its reference (``P.com_reference``:
    positions, velocities, accelerations at the samples)."""

    impedance: Impedance = Impedance()
    equation = "26"

    def residual(self, data, p):
        imp, N = self.impedance, data.layout.horizon
        acc, vel, pos = data.com_acceleration, data.com_velocity, data.com_position
        ref = p[data.params.com_reference].reshape(3, 2 * N, p.shape[1])
        J = imp.rows(acc.J, vel.J, pos.J)
        return J, imp.rows(ref[2] - acc.at(p), ref[1] - vel.at(p), ref[0] - pos.at(p))


@dataclass(frozen=True)
class WrenchRegularisation(Term):
    """``||F^||^2``, eq. (29): the wrench the leader asks of the whole-body layer."""

    equation = "29"

    def residual(self, data, p):
        S = _selection(data.layout)
        return S, np.zeros((len(S), p.shape[1]))


@dataclass(frozen=True)
class WrenchRate(Term):
    """``||f_0 - f_prev||^2 + sum_k ||f_{k+1} - f_k||^2`` over each wrench variable (f^x, f^y [N], and n^x, n^y
    [N m] when they are variables): the change of the leader's wrench from one sample to the next, the first
    sample's from what the previous plan asked over the period just played (``P.previous_wrench``).

    An addition to the paper (not in eq. 29-30), because with eq. (29) alone and the paper's delta = 0.01 the
    leader's wrench jumps from tick to tick (toward its bounds, eq. 28, in a closed loop on MuJoCo), faster than
    hands force-controlled through a position-controlled arm (:mod:`wholebody.hands`) follow. Weighing the
    change keeps the reference one they can track: on the ideal plant (1 m in 4 s, beta 10, delta 0.01) the largest
    change between ticks drops from 19.6 to 6.0 N at weight 3. It does not make delta = 0.01 work on MuJoCo's
    Fig. 3 (there the sway then grows; see scenarios/fig3_leader_hands.yaml). The differences are per sample
    (per period T), not divided by T; weight 0 (the default) is the paper's WPG, its parameters not even in P.
    """

    equation = "29 (rate; an addition to the paper)"

    def residual(self, data, p):
        S = _selection(data.layout)
        N = data.layout.horizon
        channels = len(S) // N
        D = np.kron(np.eye(channels), np.eye(N) - np.eye(N, k=-1))  # f_k - f_{k-1}, f_{-1} the previous one
        r = np.zeros((len(S), p.shape[1]))
        r[::N] = p[data.params.previous_wrench]
        return D @ S, r


# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Constraint:
    """Rows ``lower <= C X <= upper``; a relaxable one may be dropped when the QP is infeasible."""

    equation: ClassVar[str] = ""
    relaxable: ClassVar[bool] = False
    reads_zmp: ClassVar[bool] = False  # reads ``data.zmp_from_centre`` / ``data.zmp_height`` (see TickData)

    def bounds(self, data: TickData, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover
        """(C, lower, upper): C depends on the tick's structure only, the bounds (rows, k) are linear in
        ``p`` (len(P), k)."""
        raise NotImplementedError

    def zmp_rows(self, data: TickData) -> np.ndarray | None:
        """See :func:`zmp_rows`."""
        return None

    def evaluate(self, data: TickData, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(C, lower, upper) at one tick's parameters ``p`` (len(P),)."""
        C, lower, upper = self.bounds(data, p[:, None])
        return C, lower[:, 0], upper[:, 0]


def _rotated(yaw: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Rows ``R(yaw)^T [x; y]`` of per-row x and y parts: the local x rows, then the local y rows."""
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    return np.vstack([c * x + s * y, c * y - s * x])


@dataclass(frozen=True)
class ZmpSupport(Constraint):
    """ZMP inside the rotated support rectangle of each sample, eq. (13)-(14)."""

    equation = "13-14"
    reads_zmp = True

    def bounds(self, data, p):
        N, zmp = data.layout.horizon, data.zmp_from_centre
        offset = zmp.at(p)
        offset = _rotated(data.region_yaw, offset[:N], offset[N:])
        half = p[data.params.half_size]
        return _rotated(data.region_yaw, zmp.J[:N], zmp.J[N:]), -half - offset, half - offset

    def zmp_rows(self, data):
        return zmp_rows(data)


@dataclass(frozen=True)
class StepBox(Constraint):
    """Each free step inside its box relative to the previous support foot, eq. (19)."""

    equation = "19"

    def bounds(self, data, p):
        lay, steps = data.layout, data.steps
        M = len(steps)
        C = np.zeros((2 * M, lay.size))
        box = p[data.params.steps].reshape(M, 3, 2, p.shape[1])  # previous position, lower, upper
        shift = np.zeros((M, 2, p.shape[1]))
        sx, sy = lay.step_axis(0).start, lay.step_axis(1).start
        for i, st in enumerate(steps):
            c, s = np.cos(st.previous_yaw), np.sin(st.previous_yaw)
            # local = R(prev_yaw)^T (p_i - p_prev)
            C[2 * i, [sx + i, sy + i]] = c, s
            C[2 * i + 1, [sx + i, sy + i]] = -s, c
            j = st.previous_free
            if j >= 0:
                C[2 * i, [sx + j, sy + j]] = -c, -s
                C[2 * i + 1, [sx + j, sy + j]] = s, -c
            else:
                px, py = box[i, 0]
                shift[i] = c * px + s * py, c * py - s * px
        return C, (box[:, 1] + shift).reshape(2 * M, p.shape[1]), (box[:, 2] + shift).reshape(2 * M, p.shape[1])


@dataclass(frozen=True)
class LegReach(Constraint):
    """Every sole on the ground within the leg's reach of the CoM, ``|R^T (p - c_k)| <= reach`` at each
    sample (free steps from their landing on): a linear approximation of the whole-body constraints that
    the footstep box of eq. (19) stands for. A robot leaning 0.28 m back cannot keep a sole 0.4 m ahead.

    Attributes:
        reach: (x, y) largest distance in the sole's frame [m].
    """

    reach: tuple[float, float] = (0.30, 0.25)
    equation = "19 (reach)"
    relaxable = True

    def bounds(self, data, p):
        lay, N = data.layout, data.layout.horizon
        k, free, yaw = data.contact_sample, data.contact_free, data.contact_yaw
        position = data.com_position
        Jx, Jy = -position.J[k], -position.J[N + k]  # d(p - c) / dX, x and y rows
        rows = np.flatnonzero(free >= 0)
        Jx[rows, lay.step_axis(0).start + free[rows]] += 1.0
        Jy[rows, lay.step_axis(1).start + free[rows]] += 1.0
        com = position.at(p)
        known = p[data.params.contact_position].reshape(len(k), 2, p.shape[1]) * (free < 0)[:, None, None]
        offset = _rotated(yaw, known[:, 0] - com[k], known[:, 1] - com[N + k])  # of p_known - c_k
        bound = np.repeat(np.asarray(self.reach, dtype=float), len(k))[:, None] * p[data.params.one]
        return _rotated(yaw, Jx, Jy), -bound - offset, bound - offset


@dataclass(frozen=True)
class TerminalCapturePoint(Constraint):
    """The plan ends capturable: its capture point at the last sample, shifted by the wrench, lies in that
    sample's support region (a stability / terminal condition, as IS-MPC's for its horizon).

    From eq. (6), ``c'' = (c - z + offset) / h`` with ``h = m c^z / (m g - f^z)``: with ``omega = 1 / sqrt(h)``
    [1/s] the capture point ``xi = c + c' / omega`` [m] diverges from ``z - offset`` and stays put when the ZMP
    is held there. The rows ``R^T (xi_N + offset_N - centre_N)`` within the region's half-size: a ZMP held in
    the last support region (where it is anyway, by eq. 13-14) then brings the CoM to rest over it, so a plan
    that satisfies them has a viable continuation with no further step. Written from the ZMP's own rows:
    ``xi + offset = z + h c'' + c' / omega``.
    """

    equation = "6 (terminal capture point)"
    reads_zmp = True

    def bounds(self, data, p):
        N = data.layout.horizon
        rows = [N - 1, 2 * N - 1]  # x and y of the last sample
        zmp, velocity, acceleration = data.zmp_from_centre, data.com_velocity, data.com_acceleration
        h = float(data.zmp_height[-1])
        root_h = np.sqrt(h)  # 1 / omega [s]
        J = zmp.J[rows] + h * acceleration.J[rows] + root_h * velocity.J[rows]
        c = zmp.at(p)[rows] + h * acceleration.at(p)[rows] + root_h * velocity.at(p)[rows]
        yaw = data.region_yaw[-1:]
        c = _rotated(yaw, c[:1], c[1:])
        half = p[data.params.half_size][rows]
        return _rotated(yaw, J[:1], J[1:]), -half - c, half - c


@dataclass(frozen=True)
class WrenchBox(Constraint):
    """The leader's wrench within safety bounds, eq. (28): ``|f^x|, |f^y| <= force``, ``|n^x|, |n^y| <= torque``.

    Attributes:
        force: bound on each horizontal force component [N].
        torque: bound on each horizontal torque component [N m]; 0 = no torque (the torques are then not
            variables at all, see :class:`Layout`).
    """

    force: float = 20.0
    torque: float = 20.0
    equation = "28"

    def __post_init__(self):
        for name in ("force", "torque"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ConfigError(
                    f"wrench_variable.{name} must be a finite bound >= 0 (-bound <= component <= bound), got {value!r}"
                )

    def bounds(self, data, p):
        lay = data.layout
        C = _selection(lay)
        limit = np.where(np.arange(len(C)) < 2 * lay.horizon, self.force, self.torque)[:, None] * p[data.params.one]
        return C, -limit, limit


def _selection(layout: Layout) -> np.ndarray:
    """Rows that read every wrench variable of ``layout``."""
    cols = np.arange(layout.wrench_slice.start, layout.wrench_slice.stop)
    S = np.zeros((len(cols), layout.size))
    S[np.arange(len(cols)), cols] = 1.0
    return S
