"""CoM-ZMP stabiliser: the feedback a position-controlled robot needs to realise the WPG's ZMP.

The WPG plans on its point-mass model; the multi-body robot, its actuators and contacts realise the
planned CoM only approximately, and the ZMP, which depends on the CoM acceleration, even less. Following
Choi et al. (2007, "Posture/walking control for humanoid robot based on kinematic resolution of CoM
Jacobian with embedded motion"), the CoM reference handed to the IK is integrated from

    c_ref' = c_d' - k_zmp (z_d - z_m) + k_com (c_d - c_m),

with d = desired (the plan) and m = measured. With the LIPM c'' = omega^2 (c - z) and the CoM following its
reference, the errors obey e'' + (omega^2 / k_zmp) e' + omega^2 (k_com / k_zmp - 1) e = 0: stable for
k_com > k_zmp > 0 (defaults: k_zmp = 2 /s, k_com = 5 /s, damping ratio ~0.7 at omega = 3.7 /s).

Discrete-time caveat (measured in tests/test_stabilizer.py's model): at 5 ms with the 20 Hz ZMP filter, a CoM
that follows its reference faster than ~20 ms closes an algebraic loop through the measured ZMP
(which reacts to the acceleration the feedback itself commands) and the loop settles wrong or diverges; the
position servos' lag (~50 ms) keeps it stable on the robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import WholeBodyError


@dataclass(frozen=True)
class StabilizerGains:
    """Gains of the CoM-ZMP stabiliser.

    Attributes:
        k_zmp: ZMP error gain [1/s], > 0.
        k_com: CoM error gain [1/s], > k_zmp.
        zmp_cutoff: cut-off of the first-order filter on the measured ZMP [Hz].
        max_offset: largest distance of the CoM reference from the plan's CoM [m].
    """

    k_zmp: float = 2.0
    k_com: float = 5.0
    zmp_cutoff: float = 20.0
    max_offset: float = 0.05

    def __post_init__(self):
        for name in ("k_zmp", "k_com", "zmp_cutoff", "max_offset"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise WholeBodyError(f"stabilizer.{name} must be > 0, got {value!r}")
        if not self.k_com > self.k_zmp:
            raise WholeBodyError(
                f"stabilizer.k_com = {self.k_com:g} must exceed k_zmp = {self.k_zmp:g} (stability condition)"
            )


class ComZmpStabilizer:
    """Integrates the CoM reference (x, y) of the IK from the plan and the measured CoM and ZMP."""

    def __init__(self, gains: StabilizerGains | None = None):
        self.gains = gains or StabilizerGains()
        self._reference: list[float] | None = None  # [x, y] [m]
        self._zmp: list[float] | None = None  # filtered measured ZMP [x, y] [m]

    def reset(self) -> None:
        """Forget the reference and the filter (new episode)."""
        self._reference = None
        self._zmp = None

    def step(self, dt: float, com_d, vel_d, zmp_d, com_m, zmp_m) -> np.ndarray:
        """One control step of ``dt`` [s]; returns the CoM reference (2,) [m] for the IK.

        Args:
            com_d, vel_d, zmp_d: the plan's CoM [m], CoM velocity [m/s] and ZMP [m] (2,).
            com_m: measured CoM (2,) [m].
            zmp_m: measured ZMP (2,) [m], or None / NaN when no contact gives one (feedback on the CoM only).

        Two axes of scalar arithmetic: on Python floats (a numpy call per operation would cost more than the
        arithmetic).
        """
        g = self.gains
        (cx, cy), (vx, vy), (zx, zy) = (float(com_d[0]), float(com_d[1])), vel_d, zmp_d
        if self._reference is None:
            self._reference = [cx, cy]
        if zmp_m is not None and math.isfinite(zmp_m[0]) and math.isfinite(zmp_m[1]):
            if self._zmp is None:
                self._zmp = [float(zmp_m[0]), float(zmp_m[1])]
            else:
                a = 1.0 - math.exp(-2.0 * math.pi * g.zmp_cutoff * dt)
                self._zmp = [self._zmp[0] + a * (zmp_m[0] - self._zmp[0]), self._zmp[1] + a * (zmp_m[1] - self._zmp[1])]
        vx += g.k_com * (cx - com_m[0])
        vy += g.k_com * (cy - com_m[1])
        if self._zmp is not None:
            vx -= g.k_zmp * (zx - self._zmp[0])
            vy -= g.k_zmp * (zy - self._zmp[1])
        rx, ry = self._reference[0] + vx * dt, self._reference[1] + vy * dt
        norm = math.hypot(rx - cx, ry - cy)  # distance of the new reference from the plan's CoM
        if norm > g.max_offset:
            scale = g.max_offset / norm
            rx, ry = cx + (rx - cx) * scale, cy + (ry - cy) * scale
        self._reference = [rx, ry]
        return np.array(self._reference)
