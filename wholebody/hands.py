"""Hands that realise a wrench reference at the CoM: an admittance law per hand (the leader's, eq. 27-30).

The leader's plan chooses the external wrench at the CoM it wants the partner to apply, ``[f^x, f^y, n^x, n^y]``
(:attr:`wpg.plan.Plan.wrench_reference`); the hands are position controlled (the IK's hand tasks), so the force is
controlled through their position: each hand's target is its nominal position (held in front of the torso, moving
with the CoM reference and the heading) plus an offset that yields to the difference between the force the wrist
sensor measures and the hand's share of the reference,

    o' = (f_measured - f_reference) / b_h      (per axis, |o| <= offset_limit; vertically see below)

(a hand pushed harder than wanted gives way; pushed less, it leans in). Without a reference (follower, standard,
the partner leading) the offset decays to zero at ``1 / release_time`` and the hands hold their nominal place.

Distribution of the CoM wrench over the two hands (the choice the paper leaves open), hands at ``c + (a, +-s, -h)``
in the heading frame: each hand takes half the horizontal force, which alone gives the CoM torques
``(h f^y, -h f^x)``; the rest of n^x comes from an opposite pair of vertical forces across the hand separation
(``+-dn^x / (2 s)``: left up for a positive n^x). Vertically only that difference between the hands is controlled:
the common vertical force is the load's (a carried table's weight; the leader keeps the measured f^z), so the
hands hold their common height, and n^y is realised only through ``-h f^x`` (a common vertical force at the
hands' 0.09 m forward lever would realise it at 5.5 N per hand per N m, and change f^z). n^z has no reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import WholeBodyError


@dataclass(frozen=True)
class HandGains:
    """The admittance law's settings.

    Attributes:
        damping: b_h [N s/m] of the admittance: a 1 N force error moves the hand at 1 / b_h [m/s].
        offset_limit: the largest offset from the nominal position, per axis [m].
        release_time: time constant [s] with which the offset returns to zero when there is no reference.
    """

    damping: float = 60.0
    offset_limit: float = 0.05
    release_time: float = 0.5

    def __post_init__(self) -> None:
        for name in ("damping", "offset_limit", "release_time"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise WholeBodyError(f"hand gain {name} must be > 0, got {value!r}")


def distribute(reference: np.ndarray, lever: np.ndarray, yaw: float) -> np.ndarray:
    """Forces (2, 3) [N] on the (left, right) hands that realise the CoM wrench ``reference`` (6,)
    ``[f, n]`` [N, N m] (its f^x, f^y, n^x; world frame), hands at ``c + R(yaw) (a, +-s, -h)``; vertically the
    difference between the hands only (their common vertical force is zero here, see the module).

    Args:
        reference: the wrench the partner should apply at the CoM.
        lever: (a, s, h) [m]: forward, half-separation and depth below the CoM of the hands (heading frame).
        yaw: heading [rad].
    """
    _, s, h = (float(x) for x in lever)
    fx, fy, pair = _shares([float(x) for x in reference], s, h, math.cos(yaw), math.sin(yaw))
    return np.array([[fx, fy, pair], [fx, fy, -pair]])


def _shares(reference, s: float, h: float, cy: float, sy: float) -> tuple[float, float, float]:
    """:func:`distribute` on Python floats: each hand's horizontal force (f^x / 2, f^y / 2) [N] and the left hand's
    vertical force of the pair [N] (the right's is its negative), for ``reference`` (6 floats), the lever's s and h
    [m] and the heading's cos and sin."""
    fx, fy, nx, ny = reference[0], reference[1], reference[3], reference[4]
    # the torque left after the half forces' own moment, about the heading frame's x axis
    dnx, dny = nx - h * fy, ny + h * fx
    return 0.5 * fx, 0.5 * fy, (cy * dnx + sy * dny) / (2.0 * s)


class HandAdmittance:
    """The two hands' targets, every control step (on Python floats: a dozen numpy calls on (2, 3) arrays cost
    several times the arithmetic).

    Args:
        offsets: (2, 3) nominal positions of the (left, right) hand sites relative to the CoM, heading frame [m].
        gains: the admittance's settings.
    """

    def __init__(self, offsets: np.ndarray, gains: HandGains | None = None) -> None:
        self.offsets = np.asarray(offsets, dtype=float)
        self.gains = gains or HandGains()
        left, right = self.offsets
        self.lever = np.array([0.5 * (left[0] + right[0]), 0.5 * (left[1] - right[1]), -0.5 * (left[2] + right[2])])
        if not (self.lever[0] > 0.0 and self.lever[1] > 0.0):
            raise WholeBodyError(f"the hands must be ahead of the CoM and apart, got offsets {self.offsets.tolist()}")
        self._lever = self.lever[1:].tolist()  # s, h [m]
        self._nominal = self.offsets.tolist()
        self._yaw = math.nan  # the heading of the rotated nominal offsets below (recomputed when it changes)
        self._heading = (1.0, 0.0)  # its cos and sin
        self._rotated = self._nominal
        self._offset = [0.0] * 6  # the admittance's offsets [m], world frame: left x, y, z, then right

    @property
    def offset(self) -> np.ndarray:
        """The admittance's offsets (2, 3) [m] of the (left, right) hands from their nominal places, world frame."""
        return np.reshape(self._offset, (2, 3))

    def reset(self) -> None:
        self._offset = [0.0] * 6

    def step(self, dt: float, com, yaw: float, measured, wrench) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """The (left, right) hand targets (3 floats each) [m] for one control step of ``dt`` [s].

        Args:
            com: the CoM target (3,) [m] the hands move with (an array or 3 floats).
            yaw: heading [rad].
            measured: (2, 3) forces the environment applies on the (left, right) hands [N] (wrist sensors; an array
                or nested sequences of floats).
            wrench: the CoM wrench reference (6,) [N, N m] (an array or 6 floats), or None (hands held at their
                nominal place).
        """
        g = self.gains
        if yaw != self._yaw:  # the heading's cos and sin, and the nominal offsets turned by it
            self._yaw = yaw
            self._heading = cy, sy = math.cos(yaw), math.sin(yaw)
            self._rotated = [(cy * a - sy * b, sy * a + cy * b, c) for a, b, c in self._nominal]
        cy, sy = self._heading
        if wrench is None:
            scale = max(0.0, 1.0 - dt / g.release_time)
            offset = [o * scale for o in self._offset]
        else:
            if isinstance(measured, np.ndarray):
                measured = measured.tolist()
            if isinstance(wrench, np.ndarray):
                wrench = wrench.tolist()
            (lx, ly, lz), (rx, ry, rz) = measured
            hx, hy, pair = _shares(wrench, *self._lever, cy, sy)
            lz, rz = lz - pair, rz - -pair
            mean = (lz + rz) / 2  # vertically, the difference between the hands only
            gain, hi = dt / g.damping, g.offset_limit
            lo = -hi
            o0, o1, o2, o3, o4, o5 = self._offset
            # o + gain * error, clamped to [lo, hi] (min(max(v, lo), hi), unrolled)
            v0, v1, v2 = o0 + gain * (lx - hx), o1 + gain * (ly - hy), o2 + gain * (lz - mean)
            v3, v4, v5 = o3 + gain * (rx - hx), o4 + gain * (ry - hy), o5 + gain * (rz - mean)
            offset = [
                lo if lo > v0 else hi if hi < v0 else v0,
                lo if lo > v1 else hi if hi < v1 else v1,
                lo if lo > v2 else hi if hi < v2 else v2,
                lo if lo > v3 else hi if hi < v3 else v3,
                lo if lo > v4 else hi if hi < v4 else v4,
                lo if lo > v5 else hi if hi < v5 else v5,
            ]
        self._offset = offset
        cx, cy_, cz = com
        (ax, ay, az), (bx, by, bz) = self._rotated
        return (
            (cx + ax + offset[0], cy_ + ay + offset[1], cz + az + offset[2]),
            (cx + bx + offset[3], cy_ + by + offset[4], cz + bz + offset[5]),
        )
