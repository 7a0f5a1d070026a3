"""Scheduled external wrenches (pure numpy): what the simulation applies, and what a predictor may know.

Envelope of one event, linear: zero before ``start``, rising linearly to full value at ``start + ramp``,
full until ``end``, then falling linearly to zero at ``end + ramp`` (the same ramp, so a release is as gentle
as the onset; ``ramp = 0`` gives steps). If ``end < start + ramp`` the fall starts from the value reached at
``end``: s(t) = rise(min(t, end)) * fall(t), continuous. ``end = None``: the wrench stays until the end.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields

import numpy as np
import numpy.typing as npt

from .errors import SimError, unknown_name

POINTS: tuple[str, ...] = ("com", "left_hand", "right_hand")
"""Application points, in the row order of :meth:`WrenchSchedule.wrenches_at`."""


def _vector3(name: str, value: npt.ArrayLike, unit: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise SimError(f"{name} must be 3 finite numbers [{unit}], got {value!r}") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise SimError(f"{name} must be 3 finite numbers [{unit}], got {value!r}")
    return arr


def _scalar(name: str, value: object) -> float:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise SimError(f"{name} must be a finite number [s], got {value!r}") from None
    if not math.isfinite(x):
        raise SimError(f"{name} must be a finite number [s], got {value!r}")
    return x


@dataclass(frozen=True, eq=False)
class WrenchEvent:
    """One external wrench applied at a point of the robot.

    Attributes:
        point: Application point: "com" (the whole-body CoM), "left_hand" or "right_hand" (hand sites).
        force: Force (3,) [N], world frame.
        torque: Torque (3,) [N m], world frame, about the application point.
        start: Time the ramp-in begins [s], >= 0.
        ramp: Duration of the linear ramp from zero to full value (and back after ``end``) [s], >= 0.
        end: Time the ramp-out begins [s], >= start; None = until the end of the run.
    """

    point: str
    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    torque: np.ndarray = field(default_factory=lambda: np.zeros(3))
    start: float = 0.0
    ramp: float = 0.0
    end: float | None = None

    def __post_init__(self) -> None:
        if self.point not in POINTS:
            raise unknown_name("wrench point", self.point, POINTS)
        set_ = object.__setattr__
        set_(self, "force", _vector3("force", self.force, "N"))
        set_(self, "torque", _vector3("torque", self.torque, "N m"))
        self.force.setflags(write=False)
        self.torque.setflags(write=False)
        set_(self, "start", _scalar("start", self.start))
        set_(self, "ramp", _scalar("ramp", self.ramp))
        if self.start < 0.0:
            raise SimError(f"start must be >= 0 [s], got {self.start}")
        if self.ramp < 0.0:
            raise SimError(f"ramp must be >= 0 [s], got {self.ramp}")
        if self.end is not None:
            set_(self, "end", _scalar("end", self.end))
            if self.end < self.start:
                raise SimError(f"end must be >= start [s], got end={self.end} < start={self.start}")

    @classmethod
    def from_dict(cls, item: Mapping[str, object]) -> WrenchEvent:
        """Build from a mapping (a scenario file's entry); unknown keys are refused, naming the valid ones."""
        valid = [f.name for f in fields(cls)]
        for key in item:
            if key not in valid:
                raise unknown_name("wrench field", key, valid)
        if "point" not in item:
            raise SimError(f"wrench event needs a 'point'; valid points: {', '.join(POINTS)}")
        return cls(**item)  # type: ignore[arg-type]

    @property
    def wrench(self) -> np.ndarray:
        """Full-value wrench (6,) [fx, fy, fz, nx, ny, nz] [N, N m]."""
        return np.concatenate([self.force, self.torque])

    def scale(self, t: float) -> float:
        """Envelope in [0, 1] at time t [s]."""
        return _scale(t, self.start, self.ramp, math.inf if self.end is None else self.end)


def _scale(t: float, start: float, ramp: float, end: float) -> float:
    """Envelope in [0, 1] of one event at time t [s] (see the module docstring)."""
    held = t if t < end else end
    if ramp > 0.0:
        rise = (held - start) / ramp
        rise = 0.0 if rise < 0.0 else (1.0 if rise > 1.0 else rise)
        if t <= end:
            return rise
        fall = 1.0 - (t - end) / ramp
        return rise * (0.0 if fall < 0.0 else fall)
    return 1.0 if (held >= start and t < end) else 0.0


class WrenchSchedule:
    """A list of wrench events, evaluated at any time.

    Args:
        events: WrenchEvent objects (or mappings with their fields, e.g. from a scenario file).
    """

    def __init__(self, events: Iterable[WrenchEvent | Mapping[str, object]] = ()) -> None:
        self.events: tuple[WrenchEvent, ...] = tuple(
            e if isinstance(e, WrenchEvent) else WrenchEvent.from_dict(e) for e in events
        )
        n = len(self.events)
        self._start = np.array([e.start for e in self.events], dtype=float)
        self._ramp = np.array([e.ramp for e in self.events], dtype=float)
        self._end = np.array([math.inf if e.end is None else e.end for e in self.events], dtype=float)
        self._wrench = np.array([e.wrench for e in self.events], dtype=float).reshape(n, 6)
        # (3, n) selection: row i sums the events acting at POINTS[i].
        self._select = np.zeros((len(POINTS), n))
        for j, e in enumerate(self.events):
            self._select[POINTS.index(e.point), j] = 1.0
        self.points: tuple[str, ...] = tuple(p for p in POINTS if any(e.point == p for e in self.events))
        """Points that have at least one event, in POINTS order."""
        self._timing = [(e.start, e.ramp, math.inf if e.end is None else e.end) for e in self.events]

    def __len__(self) -> int:
        return len(self.events)

    def __repr__(self) -> str:
        return f"WrenchSchedule({list(self.events)!r})"

    def scales(self, t: float) -> list[float]:
        """Envelope in [0, 1] of each event at time t [s] (pure Python: cheap for a few events)."""
        return [_scale(t, a, b, c) for a, b, c in self._timing]

    def fill_wrenches(self, scales: Sequence[float], out: np.ndarray) -> np.ndarray:
        """Write the per-point wrenches (3, 6) for the given event scales into ``out``; returns ``out``."""
        if self.events:
            np.matmul(self._select, np.asarray(scales)[:, None] * self._wrench, out=out)
        else:
            out[:] = 0.0
        return out

    def wrenches_at(self, t: float) -> np.ndarray:
        """Wrench per point at time t [s]: (3, 6), rows in POINTS order, [f (N), n (N m)], world frame."""
        return self.fill_wrenches(self.scales(t), np.empty((len(POINTS), 6)))

    def wrench_at(self, point: str, t: float) -> np.ndarray:
        """Wrench (6,) [fx, fy, fz, nx, ny, nz] [N, N m] applied at ``point`` at time t [s], world frame."""
        if point not in POINTS:
            raise unknown_name("wrench point", point, POINTS)
        return self.wrenches_at(t)[POINTS.index(point)]

    def total_at_com(
        self, t: float, com: npt.ArrayLike, positions: Mapping[str, npt.ArrayLike] | None = None
    ) -> np.ndarray:
        """Total scheduled wrench at time t [s] expressed at the CoM: [f, sum(n + (p - c) x f)], world frame.

        This is the "known wrench" of eq. (1)-(2) (f_ext, n_ext about the CoM).

        Args:
            t: Time [s].
            com: Whole-body CoM c (3,) [m].
            positions: World positions (3,) [m] of the hand points that carry events ("left_hand",
                "right_hand"); not needed for "com".

        Raises:
            SimError: a hand point with an event has no position; the message names the needed points.
        """
        c = np.asarray(com, dtype=float)
        w = self.wrenches_at(t)
        total = w.sum(axis=0)
        positions = positions or {}
        for i, point in enumerate(POINTS[1:], start=1):
            if point not in self.points:
                continue
            if point not in positions:
                needed = [p for p in self.points if p != "com"]
                raise SimError(f"total_at_com needs the position of {point!r}; give positions for: {', '.join(needed)}")
            r = np.asarray(positions[point], dtype=float) - c
            total[3:] += np.cross(r, w[i, :3])
        return total
