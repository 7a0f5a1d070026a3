"""The plant interface the loop drives (STYLE.md 9): the ideal LIPM or the MuJoCo robot, same loop code.

A plant is started once, then every WPG period the loop asks it for a :class:`Measurement` (what the
controller sees), gives it the current plan, and gets back the :class:`Rows` it logged while executing it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from wpg.gait import Footprint
from wpg.plan import Plan

from .errors import SimError

SIDES = ("left", "right")


@dataclass
class Measurement:
    """What the controller sees at time ``t``.

    Attributes:
        t: time [s].
        com_state: (2, 3) CoM ``[[x, x', x''], [y, y', y'']]`` [m, m/s, m/s^2], the WPG's initial state.
        wrench: (6,) external wrench at the CoM ``[fx, fy, fz, nx, ny, nz]`` [N, N m], world-aligned, as the
            WPG's prediction input (a formulation that ignores the wrench discards it).
        feet: from ``start()``, the initial footprints {"left", "right"} the WPG starts from; later, the
            footprints of the steps that landed since the last measurement, as measured, which the loop hands to
            ``wpg.land`` after the tick (they take effect from the next tick).
        moved: the measured poses (position [m], yaw [rad]) of the soles on the ground that moved from the
            footprints the WPG knows (the adaptive gait on MuJoCo: ``ControllerMeasurement.moved``), which the loop
            hands to ``wpg.land`` before the tick; the ideal plant never reports one.
    """

    t: float
    com_state: np.ndarray
    wrench: np.ndarray
    feet: dict[str, Footprint] = field(default_factory=dict)
    moved: dict[str, Footprint] = field(default_factory=dict)


@dataclass
class Rows:
    """Samples a plant logged over one period, at its logging rate (n rows, columns as arrays).

    Every column of a row is taken at the row's time (the ideal plant logs before each control step, from t0;
    the MuJoCo plant after each, up to t1), but the MuJoCo plant's force/torque readings (measured ZMP, contacts):
    their mean over the control step that ends at the row's time (MuJoCo evaluates its sensors at the start of
    each physics step).

    Attributes:
        t: (n,) time [s].
        com: (n, 3) CoM position [m] (measured / true).
        com_velocity: (n, 2) horizontal CoM velocity [m/s].
        com_planned: (n, 2) planned CoM position [m].
        zmp_measured: (n, 2) measured ZMP [m], in the simulator's frame (MuJoCo: the sole F/T sensors' noise-free
            readings over the control period, placed on the true soles; ideal plant: its true ZMP).
        zmp_planned: (n, 2) planned ZMP [m].
        wrench: (n, 6) wrench applied at the CoM [N, N m].
        feet: (n, 2, 3) sole poses (x [m], y [m], yaw [rad]), rows in SIDES order.
        feet_z: (n, 2) sole heights above the ground [m].
        contact: (n, 2) True when that sole is on the ground.
        zmp_estimated: (n, 2) the controller's own ZMP [m] (its readings on its estimated soles; ideal plant: zero).
        base_error: (n, 2) estimated minus true base position, horizontal [m] (ideal plant: zero).
        ik_ms: (k,) durations of the control (IK) steps of the period [ms]; empty for the ideal plant.
        extra: optional per-plant columns, e.g. body transforms for the recording.
        com_reference: (n, 2) the leader's CoM reference [m] (eq. 26); NaN where no leader runs.
        wrench_reference: (n, 6) the plan's wrench reference [N, N m] (eq. 27-30), the wrench the hands must
            realise; NaN where the wrench is no QP variable. Both filled by the loop, NaN by default.
        hand_wrench: (n, 6) the wrench at the CoM of the wrist F/T sensors' noise-free readings (quasi-static
            transport, :class:`wholebody.estimation.HandWrenchEstimator`) [N, N m]; NaN without a partner.
        interaction: (n, 3) the force the partner's grip applies (on the hands, or the table's far end) [N];
            NaN without a partner.
        object_tilt: (n,) the carried object's tilt from horizontal [deg]; NaN without one.
        object_gap: (n,) the largest distance between a hand and the object's handle it holds [m]; NaN without one.
    """

    t: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    com_planned: np.ndarray
    zmp_measured: np.ndarray
    zmp_planned: np.ndarray
    wrench: np.ndarray
    feet: np.ndarray
    feet_z: np.ndarray
    contact: np.ndarray
    zmp_estimated: np.ndarray
    base_error: np.ndarray
    ik_ms: np.ndarray = field(default_factory=lambda: np.zeros(0))
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    com_reference: np.ndarray | None = None
    wrench_reference: np.ndarray | None = None
    hand_wrench: np.ndarray | None = None
    interaction: np.ndarray | None = None
    object_tilt: np.ndarray | None = None
    object_gap: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.t)
        for name, shape in (
            ("com_reference", (n, 2)),
            ("wrench_reference", (n, 6)),
            ("hand_wrench", (n, 6)),
            ("interaction", (n, 3)),
            ("object_tilt", (n,)),
            ("object_gap", (n,)),
        ):
            if getattr(self, name) is None:
                setattr(self, name, np.full(shape, np.nan))

    def __len__(self) -> int:
        return len(self.t)

    @classmethod
    def concatenate(cls, parts: list[Rows]) -> Rows:
        """All parts end to end (an empty list gives zero rows)."""
        if not parts:
            return cls.empty()
        columns: dict[str, Any] = {}
        for f in fields(cls):
            if f.name == "extra":
                keys = parts[0].extra.keys()
                columns["extra"] = {k: np.concatenate([p.extra[k] for p in parts]) for k in keys}
            else:
                columns[f.name] = np.concatenate([getattr(p, f.name) for p in parts])
        return cls(**columns)

    def take(self, index: np.ndarray) -> Rows:
        """The rows at ``index`` (indices or a boolean mask), ``extra`` included; ``ik_ms`` (per control step,
        not per row) kept whole."""
        columns: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "extra":
                columns["extra"] = {k: v[index] for k, v in value.items()}
            else:
                columns[f.name] = value if f.name == "ik_ms" else value[index]
        return type(self)(**columns)

    @classmethod
    def zeros(cls, t: np.ndarray) -> Rows:
        """Rows at times ``t`` (n,) [s], every column zero, for a plant to fill in place."""
        n = len(t)
        z = np.zeros
        return cls(
            t=np.asarray(t, dtype=float),
            com=z((n, 3)),
            com_velocity=z((n, 2)),
            com_planned=z((n, 2)),
            zmp_measured=z((n, 2)),
            zmp_planned=z((n, 2)),
            wrench=z((n, 6)),
            feet=z((n, 2, 3)),
            feet_z=z((n, 2)),
            contact=z((n, 2), dtype=bool),
            zmp_estimated=z((n, 2)),
            base_error=z((n, 2)),
            ik_ms=z(0),
        )

    @classmethod
    def empty(cls) -> Rows:
        """Zero rows."""
        return cls.zeros(np.zeros(0))


class Plant:
    """Interface of a simulated (or ideal) robot driven by the loop.

    Attributes:
        name: plant name, as in metrics.json ("lipm", "mujoco").
    """

    name = "abstract"

    def start(self) -> Measurement:  # pragma: no cover - interface
        """Reset to the initial state (t = 0) and return the first measurement."""
        raise NotImplementedError

    def measure(self, t: float) -> Measurement:  # pragma: no cover - interface
        """What the controller sees at time t [s] (the plant's current time)."""
        raise NotImplementedError

    def run(self, plan: Plan, t0: float, t1: float) -> Rows:  # pragma: no cover - interface
        """Execute ``plan`` over [t0, t1) [s] and return the rows logged meanwhile."""
        raise NotImplementedError

    def fall_cause(self) -> str | None:
        """Why the robot has fallen (e.g. "base height 0.35 m < 0.45 m"), or None while it stands."""
        return None

    def log_geometry(self, recorder) -> None:
        """Log the static geometry once (``recorder.log_bodies``); per-frame poses go in Rows.extra."""

    def snapshot(self, path) -> bool:
        """Render a still image of the robot to ``path`` (PNG); False when the plant has no renderer."""
        return False

    def close(self) -> None:
        """Release resources (viewers, renderers)."""


def make_plant(run, **kwargs) -> Plant:
    """The plant named by ``run.plant["name"]``, built from the validated :class:`sim.config.RunConfig`.

    ``mujoco`` is imported lazily from :mod:`sim.mujoco_plant` (class ``MujocoPlant(run, **kwargs)``).

    Raises:
        SimError: unknown plant name, or the MuJoCo plant is not available (yet).
    """
    name = run.plant.get("name")
    if name == "lipm":
        from .lipm_plant import LipmPlantAdapter

        return LipmPlantAdapter(run, **kwargs)
    if name == "mujoco":
        try:
            from .mujoco_plant import MujocoPlant
        except ModuleNotFoundError as exc:
            if exc.name != "sim.mujoco_plant":
                raise
            raise SimError(
                "plant 'mujoco' is not available yet (sim/mujoco_plant.py is missing); valid plants now: lipm"
            ) from None
        return MujocoPlant(run, **kwargs)
    raise SimError(f"unknown plant {name!r}; valid plants: mujoco, lipm")
