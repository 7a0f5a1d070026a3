"""The CoM-ZMP stabiliser on the ideal pendulum: its error dynamics and its bad-gain errors."""

import math

import numpy as np
import pytest

from wholebody.errors import WholeBodyError
from wholebody.stabilizer import ComZmpStabilizer, StabilizerGains

OMEGA = math.sqrt(9.81 / 0.72)


def closed_loop(gains: StabilizerGains, bias: float, lag: float = 0.05, duration: float = 4.0, dt: float = 0.005):
    """A robot whose CoM follows the reference with a first-order ``lag`` [s] (its servos) and whose
    measured ZMP is the LIPM's, ``c - c'' / omega^2``, plus a constant ``bias`` [m] along x (an
    unmodelled wrench). The plan stands still at the origin. Returns the CoM trajectory (n, 2)."""
    stab = ComZmpStabilizer(gains)
    c, v, zmp = np.zeros(2), np.zeros(2), np.zeros(2)
    out = []
    for _ in range(int(duration / dt)):
        ref = stab.step(dt, np.zeros(2), np.zeros(2), np.zeros(2), c, zmp)
        v_new = (ref - c) / lag
        acc = (v_new - v) / dt
        c, v = c + v_new * dt, v_new
        zmp = c - acc / OMEGA**2 + np.array([bias, 0.0])
        out.append(c.copy())
    return np.array(out)


def test_a_zmp_bias_is_compensated_as_the_error_dynamics_say():
    g = StabilizerGains(k_zmp=2.0, k_com=5.0, max_offset=1.0)
    traj = closed_loop(g, bias=0.01)
    # e'' + (w^2 / k_zmp) e' + w^2 (k_com / k_zmp - 1) e = w^2 d / k_zmp: stable (real parts < -3 /s),
    # settling where k_zmp (c + d) = k_com c, i.e. c = k_zmp d / (k_com - k_zmp) = 2/3 d.
    roots = np.roots([1.0, OMEGA**2 / g.k_zmp, OMEGA**2 * (g.k_com / g.k_zmp - 1.0)])
    assert np.all(roots.real < -3.0)
    assert traj[-1, 0] == pytest.approx(2.0 / 3.0 * 0.01, rel=1e-3)
    assert np.allclose(traj[:, 1], 0.0)


def test_the_reference_stays_within_max_offset_of_the_plan():
    stab = ComZmpStabilizer(StabilizerGains(max_offset=0.05))
    for _ in range(200):  # a measured CoM stuck 0.3 m away pulls the reference, up to the bound
        ref = stab.step(0.005, np.zeros(2), np.zeros(2), np.zeros(2), np.array([0.3, 0.0]), None)
    assert np.linalg.norm(ref) == pytest.approx(0.05)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(k_zmp=5.0, k_com=2.0), "stabilizer.k_com = 2 must exceed k_zmp = 5 (stability condition)"),
        (dict(k_zmp=-1.0), "stabilizer.k_zmp must be > 0, got -1.0"),
        (dict(max_offset=0.0), "stabilizer.max_offset must be > 0, got 0.0"),
    ],
)
def test_bad_gains_are_refused(kwargs, message):
    with pytest.raises(WholeBodyError) as err:
        StabilizerGains(**kwargs)
    assert str(err.value) == message
