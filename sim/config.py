"""Typed configuration of a cowalk run: the hydra schema (ConfigStore) and its validation into objects.

The schema (:class:`CowalkConfig`) gives every field a type and a default, so hydra refuses unknown keys
and wrong types, and a scenario file with only the contract's fields is complete. :func:`build_run`
then turns the composed config into the objects the loop uses (WpgConfig, WrenchSchedule, rates),
checking what types cannot: signs, names, rates that are whole multiples, f^z < m g.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import numpy as np
from omegaconf import MISSING, DictConfig, OmegaConf

from wpg.errors import WpgError
from wpg.formulations import FORMULATIONS, Impedance, Weights, WrenchBounds
from wpg.gait import FootGeometry, GaitTiming, is_multiple
from wpg.model import LipmModel
from wpg.mpc import WpgConfig
from wpg.prediction import make_predictor
from wpg.trajectory import ComTrajectory

from .errors import SimError, unknown_name
from .partner import HANDS, PARTNER_KINDS, SpringPartnerSpec, TableSpec, make_partner
from .wrenches import WrenchEvent, WrenchSchedule

WRENCH_FIELDS = tuple(f.name for f in dataclasses.fields(WrenchEvent))

SOLVERS = ("daqp", "proxsuite")
PREDICTIONS = ("constant", "linear", "none", "partner")
COLLABORATION = ("follower", "leader")  # formulations that need the collaboration fields
PLANTS = ("mujoco", "lipm")
# plant=lipm's keys: state_feedback is accepted and ignored (the ideal plant hands the WPG its exact state; the
# gait=adaptive preset sets it for MuJoCo). The MuJoCo plant checks its own (sim.mujoco_plant.MujocoPlant.OPTIONS).
LIPM_OPTIONS = ("name", "state_feedback")
VIZ_MODES = ("file", "live", "none")


# --------------------------------------------------------------------------------------------------
# Schema (hydra ConfigStore). Field names are the YAML keys.
def _mutable_copy(cls, name: str):
    """A mutable dataclass with the fields and defaults of the (frozen) wpg dataclass ``cls``: one source
    of truth for the defaults, a schema hydra can override."""
    specs = [(f.name, f.type, dataclasses.field(default=getattr(cls(), f.name))) for f in dataclasses.fields(cls)]
    return dataclasses.make_dataclass(name, specs)


_MODEL, _WEIGHTS, _WPG = LipmModel(), Weights(), WpgConfig()
_IMPEDANCE, _BOUNDS = Impedance(), WrenchBounds()


@dataclass
class RobotSection:
    """The robot's point-mass figures used by the WPG (models/<name>/README.md)."""

    name: str = "hrp4like"
    mass: float = _MODEL.mass  # m [kg]
    com_height: float = _MODEL.com_height  # c^z [m]
    gravity: float = _MODEL.gravity  # g^z [m/s^2]
    feet_width: float = 0.18  # lateral distance of the sole centres when standing [m]


GaitSection = _mutable_copy(GaitTiming, "GaitSection")
FeetSection = _mutable_copy(FootGeometry, "FeetSection")


@dataclass
class WeightsSection:
    """The paper's objective weights (wpg.formulations.Weights)."""

    alpha: float = _WEIGHTS.velocity  # CoM velocity / impedance / trajectory
    beta: float = _WEIGHTS.jerk  # CoM jerk
    gamma: float = _WEIGHTS.zmp  # ZMP centring
    delta: float = _WEIGHTS.wrench  # wrench (leader)
    velocity_window: int = _WEIGHTS.velocity_window
    wrench_rate: float = _WEIGHTS.wrench_rate  # the wrench's change from sample to sample (leader)


@dataclass
class WpgSection:
    period: float = _WPG.period  # T [s]
    horizon: int = _WPG.horizon  # N
    solver: str = _WPG.solver
    prediction: str = _WPG.prediction
    gait: GaitSection = field(default_factory=GaitSection)
    feet: FeetSection = field(default_factory=FeetSection)
    weights: WeightsSection = field(default_factory=WeightsSection)


@dataclass
class SimSection:
    physics_dt: float = 0.001  # [s]
    control_dt: float = 0.005  # [s]


@dataclass
class VizSection:
    mode: str = "file"  # file | live | none
    plots: bool = True
    host: str = "127.0.0.1"
    port: int = 9876
    keep_serving: bool = False
    rate: float = 30.0  # rows per simulated second sent to the recording [Hz] (the rows file keeps every row)


@dataclass
class CommandSection:
    velocity: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # vx, vy [m/s], yaw rate [rad/s]


@dataclass
class ImpedanceSection:
    """G_mbk (wpg.formulations.Impedance): the follower's objective (eq. 22-24), the leader's gains (eq. 25-26)."""

    stiffness: float = _IMPEDANCE.stiffness  # k [N/m]; 0 = damping only
    damping: Optional[float] = _IMPEDANCE.damping  # b [N s/m]; None = critically damped  # noqa: UP045
    mass: float = _IMPEDANCE.mass  # m [kg]


@dataclass
class WrenchVariableSection:
    """The leader's wrench as a QP variable (eq. 27-30) within these bounds (eq. 28, wpg.formulations.WrenchBounds)."""

    force: float = _BOUNDS.force  # |f^x|, |f^y| <= force [N]
    torque: float = _BOUNDS.torque  # |n^x|, |n^y| <= torque [N m]; 0 = no torque


@dataclass
class TrajectorySection:
    """The leader's CoM reference (wpg.trajectory.ComTrajectory), relative to the CoM where the leader starts."""

    waypoints: list[Any] = field(default_factory=lambda: [[0.0, 0.0], [1.0, 0.0]])  # (n >= 2, 2) x, y [m]
    duration: float = 10.0  # [s]


@dataclass
class SwitchSection:
    """Follower -> leader (section VI) when the measured horizontal force exceeds ``force``; null = no switch."""

    force: Optional[float] = None  # [N]  # noqa: UP045


@dataclass
class PathSection:
    """The partner's grip path, relative to the CoM at t = 0 (a ComTrajectory starting at ``start``)."""

    waypoints: list[Any] = field(default_factory=lambda: [[0.0, 0.0], [0.4, 0.0]])  # (n >= 2, 2) x, y [m]
    duration: float = 4.0  # [s]
    start: float = 1.0  # [s]


@dataclass
class AdmittanceSection:
    """A following partner's admittance (sim.partner.MujocoPartner): b_a g' = -f + k_a (path - g)."""

    damping: float = 100.0  # b_a [N s/m], > 0
    stiffness: float = 0.0  # k_a [N/m] back to its own path; 0 = none


@dataclass
class TableSection:
    """A table carried by the robot's hands and the partner's grip (sim.partner.TableSpec); kind null = none."""

    kind: Optional[str] = None  # table | null  # noqa: UP045
    mass: float = 5.0  # [kg]
    length: float = 1.2  # [m]
    width: float = 0.6  # [m]


@dataclass
class PartnerSection:
    """The simulated partner (sim/partner.py)."""

    kind: Optional[str] = None  # one of sim.partner.PARTNER_KINDS; null = no partner  # noqa: UP045
    stiffness: float = 200.0  # [N/m]
    damping: float = 40.0  # [N s/m]
    path: PathSection = field(default_factory=PathSection)
    release: Optional[float] = None  # [N]: the partner lets go once its pull exceeds it; null = never  # noqa: UP045
    lateral_stiffness: Optional[float] = None  # [N/m] along y; null = stiffness  # noqa: UP045
    lateral_damping: Optional[float] = None  # [N s/m] along y; null = damping  # noqa: UP045
    admittance: AdmittanceSection = field(default_factory=AdmittanceSection)
    hands: list[str] = field(default_factory=lambda: list(HANDS))  # the hand sites the grip holds (MuJoCo)
    object: TableSection = field(default_factory=TableSection)


@dataclass
class ScenarioWeightsSection:
    """Overrides of ``wpg.weights`` for one scenario, by wpg.formulations.Weights' names; null = keep."""

    velocity: Optional[float] = None  # alpha  # noqa: UP045
    jerk: Optional[float] = None  # beta  # noqa: UP045
    zmp: Optional[float] = None  # gamma  # noqa: UP045
    wrench: Optional[float] = None  # delta  # noqa: UP045
    velocity_window: Optional[int] = None  # noqa: UP045
    wrench_rate: Optional[float] = None  # noqa: UP045


@dataclass
class ScenarioSection:
    """A scenario file (ARCHITECTURE.md contract); optional fields after ``seed``, the collaboration fields
    ("Collaboration fields of a scenario file") last.

    ``wrench_variable``, ``switch`` and ``partner`` may be null in a file (off), but omegaconf cannot apply a
    dotted override (``scenario.switch.force=25``) to a null node, so their defaults are sections, off by a null
    key: ``switch.force`` null = no switch, ``partner.kind`` null = no partner; ``wrench_variable`` is on
    (eq. 30) by default.
    """

    name: str = MISSING  # required (a scenario file must name itself)
    duration: float = MISSING  # [s], required, a whole multiple of wpg.period
    formulation: str = "standard"
    command: CommandSection = field(default_factory=CommandSection)
    wrenches: list[Any] = field(default_factory=list)  # point/force/torque/start/ramp/end: sim.wrenches.WrenchEvent
    seed: int = 0
    description: str = ""
    impedance: ImpedanceSection = field(default_factory=ImpedanceSection)
    trajectory: TrajectorySection = field(default_factory=TrajectorySection)
    wrench_variable: Optional[WrenchVariableSection] = field(default_factory=WrenchVariableSection)  # noqa: UP045
    switch: Optional[SwitchSection] = field(default_factory=SwitchSection)  # noqa: UP045
    weights: ScenarioWeightsSection = field(default_factory=ScenarioWeightsSection)
    partner: Optional[PartnerSection] = field(default_factory=PartnerSection)  # noqa: UP045
    prediction: Optional[str] = None  # overrides wpg.prediction for this scenario; null = keep  # noqa: UP045
    damping_command: Optional[float] = None  # b [N s/m]: walk at c'_ref = command + f / b (the baseline's follower)  # noqa: UP045,E501


@dataclass
class CowalkConfig:
    robot: RobotSection = field(default_factory=RobotSection)
    wpg: WpgSection = field(default_factory=WpgSection)
    sim: SimSection = field(default_factory=SimSection)
    viz: VizSection = field(default_factory=VizSection)
    plant: dict[str, Any] = field(default_factory=lambda: {"name": "mujoco"})
    scenario: ScenarioSection = field(default_factory=ScenarioSection)


def register_configs() -> None:
    """Register the schema and the packaged scenarios (group ``scenario``) in hydra's ConfigStore.

    The scenario files live in ``scenarios/`` (not ``configs/scenario/``) so users find them at the top of
    the repository; each is stored under its file name. A user's ``--config-dir DIR`` adds
    ``DIR/scenario/NAME.yaml`` through hydra's own search path.
    """
    from hydra.core.config_store import ConfigStore

    from .assets import scenarios_dir

    cs = ConfigStore.instance()
    cs.store(name="cowalk_schema", node=CowalkConfig)
    for path in sorted(Path(scenarios_dir()).glob("*.yaml")):
        cs.store(group="scenario", name=path.stem, node=OmegaConf.load(path))
    if not OmegaConf.has_resolver("cowalk_pid"):
        OmegaConf.register_new_resolver("cowalk_pid", lambda: os.getpid())


def schema_keys(path: str) -> list[str] | None:
    """Valid keys under a dotted ``path`` of the schema ("" = root), or None if ``path`` is not a section."""
    node: Any = OmegaConf.structured(CowalkConfig)
    for part in [p for p in path.split(".") if p]:
        if not isinstance(node, DictConfig) or part not in node:
            return None
        node = node[part]
    return list(node.keys()) if isinstance(node, DictConfig) else None


# --------------------------------------------------------------------------------------------------
# Validation into objects.
@dataclass(frozen=True)
class Rates:
    """Loop rates [s]: WPG period = k control periods, control period = j physics steps."""

    physics_dt: float
    control_dt: float
    wpg_period: float

    def __post_init__(self) -> None:
        for name in ("physics_dt", "control_dt"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise SimError(f"sim.{name} must be a duration > 0 [s], got {value!r}")
        if not is_multiple(self.control_dt, self.physics_dt):
            raise SimError(
                f"sim.control_dt = {self.control_dt:g} s must be a whole multiple of "
                f"sim.physics_dt = {self.physics_dt:g} s"
            )
        if not is_multiple(self.wpg_period, self.control_dt):
            raise SimError(
                f"wpg.period = {self.wpg_period:g} s must be a whole multiple of sim.control_dt = {self.control_dt:g} s"
            )

    @property
    def physics_per_control(self) -> int:
        """Physics steps per control step."""
        return round(self.control_dt / self.physics_dt)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    Attributes:
        name: scenario name.
        duration: episode length [s], > 0.
        formulation: WPG formulation name (the first one, for a switching scenario).
        command: (vx [m/s], vy [m/s], yaw rate [rad/s]) in the heading frame.
        wrenches: the applied wrench schedule.
        seed: random seed.
        impedance: G_mbk, eq. (22)-(26): the follower's objective, the leader's tracking gains.
        trajectory: the leader's CoM reference, relative to where (origin (0, 0)) and when (t = 0) it starts.
        wrench_bounds: the leader's wrench as a QP variable within these bounds (eq. 27-30); None = eq. 26 alone.
        switch_force: follower -> leader above this horizontal force [N] (section VI); None = no switch.
        partner: the simulated partner, or None.
        damping_command: b [N s/m] of the earlier work's follower (a damping controller giving the velocity
            reference, c'_ref = f / b, added to ``command``, for the WPG blind to the wrench); None = off.
    """

    name: str
    duration: float
    formulation: str
    command: tuple[float, float, float]
    wrenches: WrenchSchedule
    seed: int = 0
    impedance: Impedance = field(default_factory=Impedance)
    trajectory: ComTrajectory | None = None
    wrench_bounds: WrenchBounds | None = None
    switch_force: float | None = None
    partner: SpringPartnerSpec | None = None
    damping_command: float | None = None

    @property
    def plans_wrench(self) -> bool:
        """The WPG plans a wrench for the hands to realise: a leader (or a follower that switches to one) with its
        wrench as a QP variable (eq. 27-30)."""
        leads = self.formulation == "leader" or self.switch_force is not None
        return leads and self.wrench_bounds is not None


@dataclass(frozen=True)
class RunConfig:
    """Everything a run needs, validated."""

    scenario: Scenario
    wpg: WpgConfig
    rates: Rates
    robot: RobotSection
    plant: dict[str, Any]
    viz: VizSection


def _choice(kind: str, value: str, valid) -> str:
    if value not in valid:
        raise unknown_name(kind, value, valid)
    return value


def build_wpg_config(wpg: Any, robot: Any) -> WpgConfig:
    """WpgConfig from the ``wpg`` and ``robot`` sections (errors from wpg are WpgError)."""
    _choice("solver", wpg.solver, SOLVERS)
    _choice("prediction", wpg.prediction, PREDICTIONS)
    if wpg.prediction != "partner":  # its gains are the scenario's partner's (checked in build_run)
        make_predictor(wpg.prediction)
    w = wpg.weights
    return WpgConfig(
        period=float(wpg.period),
        horizon=int(wpg.horizon),
        model=LipmModel(mass=float(robot.mass), com_height=float(robot.com_height), gravity=float(robot.gravity)),
        gait=GaitTiming(**OmegaConf.to_container(wpg.gait)),
        feet=FootGeometry(**OmegaConf.to_container(wpg.feet)),
        weights=Weights(
            velocity=w.alpha,
            jerk=w.beta,
            zmp=w.gamma,
            wrench=w.delta,
            velocity_window=int(w.velocity_window),
            wrench_rate=w.wrench_rate,
        ),
        solver=wpg.solver,
        prediction=wpg.prediction,
    )


def _wpg_field(name: str, build, own: str | None = None):
    """``build()``, a WpgError's message made to name the scenario field ``name``: wpg names the field ``own``
    (``name`` by default), e.g. "impedance.stiffness must be ..." -> "scenario.impedance.stiffness must be ..."."""
    try:
        return build()
    except WpgError as exc:
        text, own = str(exc), own or name
        if text.startswith((own + ".", own + ":")):
            raise SimError(f"scenario.{name}{text[len(own) :]}") from None
        raise SimError(f"scenario.{name}: {text}") from None


def _trajectory(name: str, section: Any, start_time: float = 0.0) -> ComTrajectory:
    """ComTrajectory from a section with ``waypoints`` ([x, y] pairs [m]) and ``duration`` [s], relative to
    origin (0, 0)."""
    raw = OmegaConf.to_container(section.waypoints, resolve=True)
    try:
        waypoints = np.array(raw, dtype=float)
    except (TypeError, ValueError):
        waypoints = None
    if waypoints is None or waypoints.ndim != 2 or waypoints.shape[1] != 2 or not np.isfinite(waypoints).all():
        raise SimError(f"scenario.{name}.waypoints must be a list of finite [x, y] pairs [m], got {raw}")
    return _wpg_field(
        name, lambda: ComTrajectory(waypoints, float(section.duration), start_time=start_time), own="trajectory"
    )


def build_collaboration(sc: Any) -> dict[str, Any]:
    """The collaboration fields of a scenario section as wpg / sim objects (the :class:`Scenario` fields
    ``impedance``, ``trajectory``, ``wrench_bounds``, ``switch_force``, ``partner``)."""
    imp = sc.impedance
    impedance = _wpg_field(
        "impedance",
        lambda: Impedance(
            stiffness=float(imp.stiffness),
            damping=None if imp.damping is None else float(imp.damping),
            mass=float(imp.mass),
        ),
    )
    bounds = None
    if sc.wrench_variable is not None:
        wv = sc.wrench_variable
        bounds = _wpg_field("wrench_variable", lambda: WrenchBounds(force=float(wv.force), torque=float(wv.torque)))
    switch_force = None
    if sc.switch is not None and sc.switch.force is not None:
        switch_force = float(sc.switch.force)
        if not (math.isfinite(switch_force) and switch_force > 0.0):
            raise SimError(f"scenario.switch.force must be > 0 [N], got {sc.switch.force!r}")
    partner = None
    if sc.partner is not None and sc.partner.kind is not None:
        p = sc.partner
        path = p.path
        if not (math.isfinite(float(path.start)) and float(path.start) >= 0.0):
            raise SimError(f"scenario.partner.path.start must be >= 0 [s], got {path.start!r}")
        table = None
        if p.object.kind is not None:
            if p.object.kind != "table":
                raise unknown_name("carried object kind", p.object.kind, ("table",))
            table = TableSpec(float(p.object.mass), float(p.object.length), float(p.object.width))
        partner = make_partner(
            p.kind,
            float(p.stiffness),
            float(p.damping),
            _trajectory("partner.path", path, start_time=float(path.start)),
            None if p.release is None else float(p.release),
            admittance_damping=float(p.admittance.damping),
            admittance_stiffness=float(p.admittance.stiffness),
            hands=tuple(str(h) for h in p.hands),
            table=table,
            lateral_stiffness=None if p.lateral_stiffness is None else float(p.lateral_stiffness),
            lateral_damping=None if p.lateral_damping is None else float(p.lateral_damping),
        )
    return {
        "impedance": impedance,
        "trajectory": _trajectory("trajectory", sc.trajectory),
        "wrench_bounds": bounds,
        "switch_force": switch_force,
        "partner": partner,
    }


def build_weights(base: Weights, overrides: Any) -> Weights:
    """``base`` with the scenario's ``weights`` overrides (the keys that are not null)."""
    values = {k: v for k, v in OmegaConf.to_container(overrides, resolve=True).items() if v is not None}
    return _wpg_field("weights", lambda: dataclasses.replace(base, **values))


REQUIRED = ("name", "duration")  # the scenario fields without a default
FRICTION = 1.0  # the soles' friction coefficient (models/hrp4like): no stance holds a larger horizontal force / m g
TORQUE_ARM = 1.0  # [m]: a torque beyond m g times this moves the ZMP of the wrench beyond any reach


def _wrench_schedule(items: list) -> WrenchSchedule:
    """The schedule of the scenario's ``wrenches``, an error naming the entry's key path
    (``scenario.wrenches[0].force must be ...``)."""
    events = []
    for i, item in enumerate(items):
        if not isinstance(item, dict):
            raise SimError(f"scenario.wrenches[{i}] must be a mapping of {', '.join(WRENCH_FIELDS)}, got {item!r}")
        try:
            events.append(WrenchEvent.from_dict(item))
        except SimError as exc:
            text = str(exc)
            field_name = text.split(" ", 1)[0]
            sep = "." if field_name in WRENCH_FIELDS else ": "
            raise SimError(f"scenario.wrenches[{i}]{sep}{text}") from None
    return WrenchSchedule(events)


def check_wrench_limits(schedule: WrenchSchedule, model: LipmModel) -> None:
    """Refuse wrenches beyond what the robot could ever bear: the horizontal forces of all the events together
    above FRICTION m g, or their torques above m g TORQUE_ARM (f^z < m g is checked apart)."""
    weight = model.weight
    force = sum(float(np.linalg.norm(e.force[:2])) for e in schedule.events)
    torque = sum(float(np.linalg.norm(e.torque)) for e in schedule.events)
    if force > FRICTION * weight:
        raise SimError(
            f"scenario.wrenches: horizontal force {force:g} N exceeds what friction can bear, mu m g = "
            f"{FRICTION * weight:.4g} N (mu {FRICTION:g}, mass {model.mass:g} kg)"
        )
    if torque > TORQUE_ARM * weight:
        raise SimError(
            f"scenario.wrenches: torque {torque:g} N m exceeds m g x {TORQUE_ARM:g} m = {TORQUE_ARM * weight:.4g} N m, "
            "beyond what any step could balance"
        )


def command_limits(config: WpgConfig) -> tuple[float, float, float]:
    """The largest |vx| [m/s], |vy| [m/s] and |yaw rate| [rad/s] the steps can realise: the step bounds (eq. 19)
    over the step period (single + double support); vy over two steps (the feet alternate)."""
    period = config.gait.single_support + config.gait.double_support
    feet = config.feet
    return feet.step_x_max / period, (feet.lateral_max - feet.lateral_min) / (2.0 * period), feet.step_yaw_max / period


def command_warnings(run: RunConfig) -> list[str]:
    """One line per component of the command beyond :func:`command_limits` (the robot will likely fall)."""
    limits = command_limits(run.wpg)
    names = (
        ("vx", "m/s", "wpg.feet.step_x_max"),
        ("vy", "m/s", "wpg.feet.lateral_max - lateral_min over 2"),
        ("yaw rate", "rad/s", "wpg.feet.step_yaw_max"),
    )
    return [
        f"scenario.command.velocity {name} = {value:g} {unit} is beyond what the steps reach, |{name}| <= "
        f"{limit:.3g} {unit} ({source} per step of {run.wpg.gait.single_support + run.wpg.gait.double_support:g} s)"
        for value, limit, (name, unit, source) in zip(run.scenario.command, limits, names, strict=True)
        if abs(value) > limit + 1e-9
    ]


def build_scenario(sc: Any, model: LipmModel, period: float | None = None) -> Scenario:
    """Scenario from the ``scenario`` section; refuses a missing required field, a duration that is not a whole
    multiple of the WPG ``period`` [s] (when given), f^z >= m g and wrenches beyond :func:`check_wrench_limits`."""
    missing = [k for k in REQUIRED if OmegaConf.is_missing(sc, k)]
    if missing:
        raise SimError(
            f"scenario lacks {', '.join('scenario.' + k for k in missing)}: a scenario file needs at least "
            f"{', '.join(REQUIRED)} (the other fields have defaults, sim/config.py ScenarioSection)"
        )
    duration = float(sc.duration)
    if not (math.isfinite(duration) and duration > 0.0):
        raise SimError(f"scenario.duration must be > 0 [s], got {sc.duration!r}")
    if period is not None and (duration < period - 1e-9 or not is_multiple(duration, period)):
        below, above = math.floor(duration / period) * period, math.ceil(duration / period) * period
        hint = f"e.g. {above:g}" if below < period - 1e-9 else f"e.g. {below:g} or {above:g}"
        raise SimError(
            f"scenario.duration = {duration:g} s must be a whole multiple of wpg.period = {period:g} s ({hint})"
        )
    _choice("formulation", sc.formulation, sorted(FORMULATIONS))
    velocity = list(sc.command.velocity)
    if len(velocity) != 3 or not all(math.isfinite(v) for v in velocity):
        raise SimError(f"scenario.command.velocity must be 3 finite numbers [vx, vy, yaw_rate], got {velocity}")
    items = OmegaConf.to_container(sc.wrenches, resolve=True) if sc.wrenches is not None else []
    schedule = _wrench_schedule(items)
    check_wrench_limits(schedule, model)
    fz = sum(max(e.force[2], 0.0) for e in schedule.events)
    if fz >= model.weight:
        raise SimError(
            f"scenario wrenches: upward force f^z = {fz:g} N must stay below m g = "
            f"{model.weight:.4g} N (mass {model.mass:g} kg): the feet would leave the ground"
        )
    collaboration = build_collaboration(sc)
    if collaboration["switch_force"] is not None and sc.formulation != "follower":
        raise SimError(
            f"scenario.switch turns a follower into a leader: it needs formulation follower, got {sc.formulation!r}"
        )
    damping_command = None if sc.damping_command is None else float(sc.damping_command)
    if damping_command is not None and not (math.isfinite(damping_command) and damping_command > 0.0):
        raise SimError(f"scenario.damping_command must be a damping > 0 [N s/m] or null, got {sc.damping_command!r}")
    return Scenario(
        name=str(sc.name),
        damping_command=damping_command,
        duration=duration,
        formulation=sc.formulation,
        command=(velocity[0], velocity[1], velocity[2]),
        wrenches=schedule,
        seed=int(sc.seed),
        **collaboration,
    )


def _refuse_on_mujoco(scenario: Scenario) -> None:
    """A leader whose wrench is a QP variable (eq. 27-30) plans with a wrench its hands must get from someone: on
    MuJoCo, without a partner, nobody applies it (the robot fell at 1.8 s in fig3_leader)."""
    if scenario.plans_wrench and scenario.partner is None:
        raise SimError(
            "a leader with scenario.wrench_variable needs a partner to apply its wrench on plant=mujoco "
            f"(valid: scenario.partner.kind {' or '.join(PARTNER_KINDS)}, e.g. scenario=fig3_leader_hands; "
            "or wrench_variable null)"
        )


def _refuse_on_lipm(scenario: Scenario, plant: Any) -> None:
    """The ideal plant is a point mass: it has no hands to carry an object with, and takes no option but
    LIPM_OPTIONS."""
    unknown = sorted(set(plant) - set(LIPM_OPTIONS))
    if unknown:
        raise SimError(f"unknown plant option '{unknown[0]}'; valid for plant lipm: {', '.join(LIPM_OPTIONS)}")
    if scenario.partner is not None and scenario.partner.table is not None:
        raise SimError(
            "scenario.partner.object (a carried table) needs hands: plant=lipm has none "
            "(valid there: partner.object.kind null; or plant=mujoco)"
        )


def build_run(cfg: DictConfig) -> RunConfig:
    """Validate the composed config into a :class:`RunConfig`.

    Raises:
        SimError, WpgError: a user mistake; the message is one line naming the valid choices.
    """
    extra = [k for k in cfg.keys() if k not in schema_keys("")]
    if extra:
        raise SimError(f"unknown key '{extra[0]}'; valid keys in the config: {', '.join(schema_keys(''))}")
    _choice("plant", cfg.plant.get("name", None), PLANTS)
    _choice("viz mode", cfg.viz.mode, VIZ_MODES)
    if cfg.scenario.prediction is not None:  # the scenario's own wrench prediction (e.g. partner)
        _choice("scenario.prediction", cfg.scenario.prediction, PREDICTIONS)
        cfg.wpg.prediction = cfg.scenario.prediction
    wpg = build_wpg_config(cfg.wpg, cfg.robot)
    rates = Rates(float(cfg.sim.physics_dt), float(cfg.sim.control_dt), wpg.period)
    scenario = build_scenario(cfg.scenario, wpg.model, wpg.period)
    wpg = dataclasses.replace(wpg, weights=build_weights(wpg.weights, cfg.scenario.weights))
    if wpg.prediction == "partner" and scenario.partner is None:
        raise SimError(f"wpg.prediction 'partner' needs a scenario.partner (kinds: {', '.join(PARTNER_KINDS)})")
    if cfg.plant.get("name") == "lipm":
        _refuse_on_lipm(scenario, cfg.plant)
    else:
        _refuse_on_mujoco(scenario)
    robot = RobotSection(**OmegaConf.to_container(cfg.robot))
    if not robot.feet_width > 0.0:
        raise SimError(f"robot.feet_width must be > 0 [m], got {robot.feet_width}")
    viz = VizSection(**OmegaConf.to_container(cfg.viz))
    if not (math.isfinite(viz.rate) and viz.rate > 0.0):
        raise SimError(f"viz.rate must be > 0 [Hz] (rows per simulated second in the recording), got {viz.rate!r}")
    return RunConfig(
        scenario=scenario,
        wpg=wpg,
        rates=rates,
        robot=robot,
        plant=OmegaConf.to_container(cfg.plant, resolve=True),
        viz=viz,
    )


def compose_run(overrides: list[str] = (), config_dir: str | None = None) -> RunConfig:
    """Compose and validate a run in-process (tests, benchmarks), as ``cowalk`` would with these overrides.

    Args:
        overrides: hydra overrides, e.g. ``["plant=lipm", "scenario=fig1a"]``.
        config_dir: an extra folder holding ``scenario/NAME.yaml`` (like ``--config-dir``).
    """
    from hydra import compose, initialize_config_dir

    from .assets import configs_dir

    register_configs()
    with initialize_config_dir(str(configs_dir()), version_base="1.3"):
        if config_dir is not None:
            overrides = [*overrides, f"hydra.searchpath=[file://{Path(config_dir).resolve()}]"]
        return build_run(compose("cowalk", overrides=list(overrides)))
