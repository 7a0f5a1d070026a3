"""Swing-foot trajectory: endpoints, zero end velocities, apex, validation."""

import math

import numpy as np
import pytest

from wholebody.errors import WholeBodyError
from wholebody.swing import SwingTrajectory

P0 = np.array([0.10, 0.09, 0.0])
P1 = np.array([0.30, 0.11, 0.02])


def make(height=0.05):
    return SwingTrajectory(1.0, P0, 0.1, 1.7, P1, 0.4, height=height)


def test_endpoints_exact_and_clamped():
    sw = make()
    for t, p_ref, yaw_ref in ((1.0, P0, 0.1), (0.2, P0, 0.1), (1.7, P1, 0.4), (9.0, P1, 0.4)):
        p, yaw = sw.sample(t)
        assert np.array_equal(p, p_ref) or np.max(np.abs(p - p_ref)) < 1e-15
        assert abs(yaw - yaw_ref) < 1e-15


def test_zero_velocity_and_acceleration_at_both_ends():
    sw = make()
    h = 1e-5
    for t in (sw.t_lift, sw.t_touch):
        inner = t + h if t == sw.t_lift else t - h
        inner2 = t + 2 * h if t == sw.t_lift else t - 2 * h
        p_t, y_t = sw.sample(t)
        p_1, y_1 = sw.sample(inner)
        p_2, y_2 = sw.sample(inner2)
        vel = np.linalg.norm(p_1 - p_t) / h
        acc = np.linalg.norm(p_2 - 2 * p_1 + p_t) / h**2
        assert vel < 1e-7, vel  # cubic onset: ~h^2
        assert acc < 1e-2, acc  # ~h
        assert abs(y_1 - y_t) / h < 1e-7
        v, w = sw.velocity(t)
        assert np.all(v == 0.0) and w == 0.0


def test_velocity_matches_finite_difference_mid_swing():
    sw = make()
    t = np.linspace(1.05, 1.65, 13)
    h = 1e-6
    p_plus, y_plus = sw.sample(t + h)
    p_minus, y_minus = sw.sample(t - h)
    v, w = sw.velocity(t)
    np.testing.assert_allclose(v, (p_plus - p_minus) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(w, (y_plus - y_minus) / (2 * h), atol=1e-7)


def test_apex_height_mid_swing():
    sw = make(height=0.05)
    t = np.linspace(1.0, 1.7, 7001)
    p, _ = sw.sample(t)
    line = P0[2] + (p[:, 0] - P0[0]) / (P1[0] - P0[0]) * (P1[2] - P0[2])
    above = p[:, 2] - line
    i = int(np.argmax(above))
    assert abs(above[i] - 0.05) < 1e-6
    assert abs(t[i] - 1.35) < 1e-3
    p_mid, _ = sw.sample(1.35)
    assert abs(p_mid[2] - (0.5 * (P0[2] + P1[2]) + 0.05)) < 1e-12


def test_vectorised_equals_scalar():
    sw = make()
    t = np.array([0.9, 1.2, 1.5, 1.8])
    p, yaw = sw.sample(t)
    for k, tk in enumerate(t):
        pk, yk = sw.sample(float(tk))
        np.testing.assert_allclose(p[k], pk, atol=1e-15)
        assert abs(yaw[k] - yk) < 1e-15


def test_yaw_takes_the_short_way():
    sw = SwingTrajectory(0.0, P0, math.pi - 0.1, 1.0, P1, -math.pi + 0.1)
    _, yaw = sw.sample(0.5)
    assert abs(yaw - math.pi) < 1e-12


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"t_touch": 1.0}, "later than lift-off"),
        ({"t_touch": 0.5}, "later than lift-off"),
        ({"height": -0.01}, "height must be >= 0"),
        ({"p_lift": [0.0, 0.0]}, "p_lift"),
    ],
)
def test_bad_input(kwargs, match):
    args = {"t_lift": 1.0, "p_lift": P0, "yaw_lift": 0.0, "t_touch": 1.7, "p_touch": P1, "yaw_touch": 0.0}
    args.update(kwargs)
    with pytest.raises(WholeBodyError, match=match):
        SwingTrajectory(**args)


def test_retargeted_swing_lands_on_the_new_target_continuously_and_samples_arrays_like_scalars():
    """Re-targeted mid-swing, the foot lands on the new target, does not jump at the re-target, and follows
    the planned swing plus the correction blended in with a minimum-jerk profile from the re-target on."""
    from wholebody.swing import RetargetedSwing

    sw = RetargetedSwing(make())
    before, _ = sw.sample(1.3)
    new = P1 + np.array([0.05, -0.02, 0.0])
    sw.retarget(1.3, new, 0.5)
    after, _ = sw.sample(1.3)
    np.testing.assert_allclose(after, before, atol=1e-15)  # no jump
    p_end, yaw_end = sw.sample(1.7)
    np.testing.assert_allclose(p_end, new, atol=1e-15)
    assert yaw_end == pytest.approx(0.5, abs=1e-15)
    times = np.linspace(0.9, 1.8, 37)  # the planned swing plus the correction blended in from 1.3 s
    positions, yaws = sw.sample(times)
    base, base_yaw = make().sample(times)
    tau = np.clip((times - 1.3) / (1.7 - 1.3), 0.0, 1.0)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    np.testing.assert_allclose(positions, base + s[:, None] * (new - P1), atol=1e-15)
    np.testing.assert_allclose(yaws, base_yaw + s * 0.1, atol=1e-15)
