"""Swing-foot trajectory: endpoints, zero end velocities, apex, validation."""

import math
from pathlib import Path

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


# --- re-timed swings ---------------------------------------------------------------------------------------
def _velocity(swing, t, h=1e-6, side=0):
    """One-sided finite-difference velocity (3,) [m/s] at t: from the left (side -1) or the right (+1)."""
    if side < 0:
        return (swing.sample(t)[0] - swing.sample(t - h)[0]) / h
    return (swing.sample(t + h)[0] - swing.sample(t)[0]) / h


@pytest.mark.parametrize("new_touch", [1.45, 1.9, 2.4])  # shortened, lengthened, lengthened past 3x (alpha > 3)
def test_a_swing_retimed_mid_flight_stays_continuous_and_lands_at_the_new_time(new_touch):
    """Re-timed at 1.3 s (planned touch-down 1.7 s): no jump in position or velocity at 1.3 s, on the target with
    zero velocity at the new touch-down and, unless held there after landing early on the clock (alpha > 3), not
    before; the path is the planned one horizontally, not below it vertically (the sole never below the ground
    line of both ends)."""
    from wholebody.swing import RetargetedSwing

    sw = RetargetedSwing(make())
    before_p, before_v = sw.sample(1.3)[0], _velocity(sw, 1.3, side=-1)
    sw.retime(1.3, new_touch)
    assert sw.t_touch == new_touch
    np.testing.assert_allclose(sw.sample(1.3)[0], before_p, atol=1e-15)
    np.testing.assert_allclose(_velocity(sw, 1.3, side=+1), before_v, atol=1e-4)
    p_end, yaw_end = sw.sample(new_touch)
    np.testing.assert_allclose(p_end, P1, atol=1e-12)
    assert yaw_end == pytest.approx(0.4, abs=1e-12)
    np.testing.assert_allclose(_velocity(sw, new_touch, side=-1), 0.0, atol=1e-5)
    times = np.linspace(1.3, new_touch, 400)
    positions, _ = sw.sample(times)
    w, rate = sw.clock(times)
    assert np.all(np.diff(w) >= -1e-12) and np.all(rate >= -1e-12)  # the foot never goes back along its path
    planned, _ = make().sample(w)
    np.testing.assert_allclose(positions[:, :2], planned[:, :2], atol=1e-15)  # the same path, at another pace
    lift = positions[:, 2] - planned[:, 2]  # landing later, the sole lifts clear again (test_fuzz_band.py)
    assert np.all(lift >= -1e-15) and (new_touch > 1.7 or np.all(lift == 0.0))
    if new_touch - 1.3 <= 3.0 * (1.7 - 1.3):
        assert sw.clock(new_touch - 1e-3)[0][0] < 1.7 - 1e-6  # not there before the new time on the path's clock
    speeds = np.linalg.norm(np.diff(positions, axis=0), axis=1) / np.diff(times)
    assert np.all(np.abs(np.diff(speeds)) < 0.05)  # no velocity jump anywhere (0.05 m/s over a 1-3 ms step)


def test_a_retimed_swing_retargeted_again_lands_on_the_new_target_at_the_new_time():
    from wholebody.swing import RetargetedSwing

    sw = RetargetedSwing(make())
    sw.retarget(1.2, P1 + np.array([0.02, 0.0, 0.0]), 0.4)
    sw.retime(1.3, 1.5)
    p = sw.sample(1.4)[0]
    new = P1 + np.array([0.04, -0.03, 0.0])
    sw.retarget(1.4, new, 0.45)
    np.testing.assert_allclose(sw.sample(1.4)[0], p, atol=1e-15)
    p_end, yaw_end = sw.sample(1.5)
    np.testing.assert_allclose(p_end, new, atol=1e-12)
    assert yaw_end == pytest.approx(0.45, abs=1e-12)
    np.testing.assert_allclose(sw.sample(1.6)[0], new, atol=1e-12)  # and stays
    sw.retime(1.45, 1.7)  # and once more, lengthened
    np.testing.assert_allclose(sw.sample(1.7)[0], new, atol=1e-12)


def test_retiming_to_the_same_time_changes_nothing_and_a_landing_in_the_past_is_refused():
    from wholebody.swing import RetargetedSwing

    sw = RetargetedSwing(make())
    sw.retime(1.3, 1.7)
    times = np.linspace(0.9, 1.8, 19)
    np.testing.assert_array_equal(sw.sample(times)[0], make().sample(times)[0])
    with pytest.raises(WholeBodyError, match="a swing re-timed at 1.500 s cannot land at 1.400 s"):
        sw.retime(1.5, 1.4)


# --- cross-over swings -------------------------------------------------------------------------------------
HALF = np.array([0.112, 0.065])
LEFT = np.array([0.0, 0.095])  # the stance sole (left), yaw 0
RIGHT_START = np.array([0.05, -0.095, 0.0])
CROSS = np.array([-0.245, 0.095 + 0.05, 0.0])  # behind the left sole, 5 cm past its centre line


def _cross(yaw=0.0):
    from wholebody.swing import swing_path

    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    stance = R[:2, :2] @ LEFT
    return swing_path(0.0, R @ RIGHT_START, yaw, 0.7, R @ CROSS, yaw, 0.05, stance, yaw, HALF), R, stance


@pytest.mark.parametrize("yaw", [0.0, 0.7])
def test_a_cross_over_swing_passes_behind_the_stance_sole(yaw):
    """The straight path would sweep the right sole over the left one; the path taken keeps the soles (as
    rectangles in the stance frame) at least the 2 cm clearance apart on one axis all along, and lands."""
    from wholebody.swing import AroundSwing, SwingTrajectory

    sw, R, stance = _cross(yaw)
    assert isinstance(sw, AroundSwing)
    times = np.linspace(0.0, 0.7, 1401)
    p, _ = sw.sample(times)
    rel = (p[:, :2] - stance) @ R[:2, :2]  # in the stance frame
    gap = np.abs(rel) - 2.0 * HALF
    assert np.all(np.max(gap, axis=1) >= 0.02 - 1e-9), np.min(np.max(gap, axis=1))
    np.testing.assert_allclose(p[-1], R @ CROSS, atol=1e-12)
    np.testing.assert_allclose(p[0], R @ RIGHT_START, atol=1e-12)
    straight = SwingTrajectory(0.0, R @ RIGHT_START, yaw, 0.7, R @ CROSS, yaw).sample(times)[0]
    rel_straight = (straight[:, :2] - stance) @ R[:2, :2]
    assert np.any(np.all(np.abs(rel_straight) < 2.0 * HALF, axis=1))  # it would have overlapped
    v, _ = sw.velocity(times[1:-1])
    fd = (sw.sample(times[1:-1] + 1e-6)[0] - sw.sample(times[1:-1] - 1e-6)[0]) / 2e-6
    np.testing.assert_allclose(v, fd, atol=1e-6)
    np.testing.assert_allclose(sw.velocity(np.array([0.0, 0.7]))[0], 0.0, atol=1e-15)


def test_the_step_after_a_cross_over_goes_sideways_first_while_still_ahead():
    """The left foot, 24 cm ahead of the crossed right sole and 6 cm right of its centre, steps to 18 cm ahead and
    30 cm left of it: sideways first (x held), then back; the soles never get closer than at lift-off."""
    from wholebody.swing import AroundSwing, swing_path

    right = np.array([-0.06, 0.15])
    start, goal = np.array([0.18, 0.09, 0.0]), np.array([0.12, 0.45, 0.0])
    sw = swing_path(0.0, start, 0.0, 0.5, goal, 0.0, 0.05, right, 0.0, HALF)
    assert isinstance(sw, AroundSwing) and sw.first == 1
    p, _ = sw.sample(np.linspace(0.0, 0.5, 1001))
    gap = np.max(np.abs(p[:, :2] - right) - 2.0 * HALF, axis=1)
    assert np.all(gap >= gap[0] - 1e-9), np.min(gap)  # 1.6 cm at lift-off, never less
    beside = np.abs(p[:, 1] - right[1]) < 2.0 * HALF[1] + 0.02
    assert beside.any() and np.all(p[beside, 0] == start[0])  # x held until clear sideways
    np.testing.assert_allclose(p[-1], goal, atol=1e-12)


def test_an_ordinary_step_keeps_the_straight_swing():
    from wholebody.swing import SwingTrajectory, swing_path

    sw = swing_path(0.0, RIGHT_START, 0.0, 0.7, RIGHT_START + [0.2, -0.02, 0.0], 0.1, 0.05, LEFT, 0.0, HALF)
    assert type(sw) is SwingTrajectory


def test_the_robot_swings_a_cross_over_step_within_its_joint_limits_without_the_legs_touching():
    """The whole-body IK (the controller's, 5 ms steps) follows the cross-over swing with the CoM over the
    left sole: the joints stay inside their ranges, the right sole tracks its path within 1 cm, lands within
    2 mm, and the legs' collision geometries (thigh, shank, sole) stay apart all along (MuJoCo distance)."""
    import mujoco

    from wholebody.ik import IKTargets, SoleTarget, WholeBodyIK
    from wholebody.model import RobotModel

    scene = Path(__file__).resolve().parents[1] / "models" / "hrp4like" / "scene.xml"
    robot = RobotModel(scene)
    ik = WholeBodyIK(robot)
    t0 = ik.current_targets()
    left, right = t0.left_sole.position.copy(), t0.right_sole.position.copy()
    com = np.array([left[0], left[1], t0.com[2]])
    for k in range(200):  # the CoM onto the left sole
        ik.step(IKTargets(t0.com + (com - t0.com) * min(1.0, (k + 1) / 150), t0.left_sole, t0.right_sole), 0.005)
    from wholebody.swing import AroundSwing, swing_path

    target = np.array([left[0] - 0.245, left[1] + 0.05, right[2]])
    sw = swing_path(0.0, right, 0.0, 0.7, target, 0.0, 0.05, left[:2], 0.0, HALF)
    assert isinstance(sw, AroundSwing)
    m, d = robot.mj_model, ik.configuration.data
    leg_bodies = [f"{side}_{b}" for side in ("left", "right") for b in ("thigh_link", "shank_link", "sole_link")]
    legs = {
        side: [
            g for g in range(m.ngeom) if m.geom_contype[g] and m.body(m.geom_bodyid[g]).name in leg_bodies[k : k + 3]
        ]
        for k, side in ((0, "left"), (3, "right"))
    }
    assert len(legs["left"]) == len(legs["right"]) == 3
    lo, hi = m.jnt_range[1:, 0], m.jnt_range[1:, 1]
    closest, worst = np.inf, 0.0
    for k in range(141 + 60):
        p, _ = sw.sample(k * 0.005)
        ik.step(IKTargets(com, SoleTarget(left), SoleTarget(p)), 0.005)
        q = ik.qpos[7:]
        assert np.all(q >= lo - 1e-6) and np.all(q <= hi + 1e-6)
        mujoco.mj_kinematics(m, d)
        if k > 10:  # the IK lags its target by a few steps
            worst = max(worst, float(np.linalg.norm(ik.site_position("right_sole") - p)))
        for a in legs["left"]:
            for b in legs["right"]:
                closest = min(closest, mujoco.mj_geomDistance(m, d, a, b, 0.5, None))
    assert worst < 0.01, worst
    assert np.linalg.norm(ik.site_position("right_sole") - target) < 0.002
    assert closest > 0.01, closest  # 2.1 cm measured; the straight swing overlaps them by 0.8 mm


def test_a_swing_retargeted_behind_the_stance_sole_goes_around_it():
    """The right foot swings ahead (0.7 s); 0.1 s after lift-off its target becomes a cross-over spot behind the left
    sole. Blended in at once the correction sweeps the sole over the stance sole; with the stance sole given it
    goes back first and sideways once clear; no jump at the re-target, on the new target at touch-down."""
    from wholebody.swing import RetargetedSwing, SwingTrajectory

    def swung(stance):
        sw = RetargetedSwing(SwingTrajectory(0.0, RIGHT_START, 0.0, 0.7, RIGHT_START + [0.2, 0.0, 0.0], 0.0))
        before = sw.sample(0.1)[0]
        sw.retarget(0.1, CROSS, 0.0, stance)
        np.testing.assert_allclose(sw.sample(0.1)[0], before, atol=1e-15)
        np.testing.assert_allclose(sw.sample(0.7)[0], CROSS, atol=1e-12)
        p, _ = sw.sample(np.linspace(0.1, 0.7, 1201))
        return np.max(np.abs(p[:, :2] - LEFT) - 2.0 * HALF, axis=1)  # > 0: apart along some axis

    assert swung(None).min() < 0.0  # the soles would overlap
    gap = swung((LEFT, 0.0, 2.0 * HALF + 0.02))
    assert gap.min() >= min(gap[0], 0.02) - 1e-9, gap.min()


def test_a_swing_retargeted_to_a_spot_nearer_than_the_clearance_goes_sideways_once_that_far_back():
    """The cross-over spot 23.4 cm behind the left sole's centre (soles 1 cm apart, inside the 2 cm clearance): the
    sole moves sideways once 23.2 cm back, before the back motion ends (60 % of the time left, at 0.46 s), and keeps
    the soles >= 8 mm apart all the way (the landing's 1 cm less 2 mm)."""
    from wholebody.swing import RetargetedSwing, SwingTrajectory

    near = np.array([-0.234, 0.095 + 0.05, 0.0])
    sw = RetargetedSwing(SwingTrajectory(0.0, RIGHT_START, 0.0, 0.7, RIGHT_START + [0.2, 0.0, 0.0], 0.0))
    sw.retarget(0.1, near, 0.0, (LEFT, 0.0, 2.0 * HALF + 0.02))
    np.testing.assert_allclose(sw.sample(0.7)[0], near, atol=1e-12)
    p, _ = sw.sample(np.linspace(0.1, 0.7, 1201))
    gap = np.max(np.abs(p[:, :2] - LEFT) - 2.0 * HALF, axis=1)
    assert gap.min() >= 0.008 - 1e-9, gap.min()
    assert sw.sample(0.46)[0][1] > RIGHT_START[1] + 0.01  # sideways already


# --- re-targets done before touch-down, bounded by the sole's speed --------------------------------------------
def test_a_late_retarget_is_complete_before_touch_down_and_bounded_by_the_sole_speed():
    """10 cm 0.2 s before touch-down, settle 0.1 s (half of it would be left for the last 0.1 s): blended in over
    0.1 s, clipped to 0.6 m/s * 0.1 s / 1.875 = 3.2 cm along the requested direction, peaking at 0.6 m/s, complete
    0.1 s before touch-down; the swing lands there (``p_touch``). With 1.5 m/s, 4 cm is not clipped: on target."""
    from wholebody.swing import RetargetedSwing

    sw = RetargetedSwing(make(), settle=0.1, max_speed=0.6)
    before = sw.sample(1.5)[0]
    direction = np.array([-0.8, 0.6, 0.0])
    sw.retarget(1.5, P1 + 0.1 * direction, 0.4)
    np.testing.assert_allclose(sw.sample(1.5)[0], before, atol=1e-15)  # no jump
    dp = 0.6 * 0.1 / 1.875 * direction
    np.testing.assert_allclose(sw.p_touch, P1 + dp, atol=1e-15)
    times = np.linspace(1.5, 1.7, 2001)
    correction = sw.sample(times)[0] - make().sample(times)[0]
    done = times >= 1.6 - 1e-12
    np.testing.assert_allclose(correction[done], np.tile(dp, (done.sum(), 1)), atol=1e-15)
    speed = np.linalg.norm(np.diff(correction, axis=0), axis=1) / np.diff(times)
    assert speed.max() == pytest.approx(0.6, rel=1e-3)
    np.testing.assert_allclose(sw.sample(1.7)[0], P1 + dp, atol=1e-15)
    fast = RetargetedSwing(make(), settle=0.1, max_speed=1.5)
    fast.retarget(1.5, P1 + 0.04 * direction, 0.4)
    late = np.array([1.6, 1.65, 1.7])
    correction = fast.sample(late)[0] - make().sample(late)[0]
    np.testing.assert_allclose(correction, np.tile(0.04 * direction, (3, 1)), atol=1e-15)


def test_a_retarget_the_foot_can_make_is_blended_in_as_without_the_bound():
    """2 cm with 0.4 s left leaves 2 cm x (1 - s(0.75)) = 2.1 mm for the last 0.1 s, within the 5 mm tolerance: the
    bounded swing samples bit for bit as the unbounded one and lands on the target."""
    from wholebody.swing import RetargetedSwing

    bounded, free = RetargetedSwing(make(), settle=0.1, max_speed=0.6), RetargetedSwing(make())
    for sw in (bounded, free):
        sw.retarget(1.3, P1 + np.array([0.02, 0.0, 0.0]), 0.45)
        sw.retime(1.4, 1.6)
    times = np.linspace(0.9, 1.8, 91)
    np.testing.assert_array_equal(bounded.sample(times)[0], free.sample(times)[0])
    np.testing.assert_array_equal(bounded.p_touch, P1 + np.array([0.02, 0.0, 0.0]))


def test_a_retarget_within_the_settling_time_moves_the_sole_no_more():
    """5 cm with 0.05 s left (less than settle): nothing is left to blend in, the swing and its target stay."""
    from wholebody.swing import RetargetedSwing

    sw = RetargetedSwing(make(), settle=0.1)
    times = np.linspace(1.0, 1.8, 81)
    planned = sw.sample(times)[0]
    sw.retarget(1.65, P1 + np.array([0.05, 0.0, 0.0]), 0.4)
    np.testing.assert_array_equal(sw.sample(times)[0], planned)
    np.testing.assert_array_equal(sw.p_touch, P1)


def test_a_retarget_within_the_settling_time_turns_the_sole_in_place():
    """The same with a new yaw: the sole comes down over its spot (positions bit for bit, target unmoved), the yaw
    is blended in until touch-down and lands on the new one."""
    from wholebody.swing import RetargetedSwing

    sw = RetargetedSwing(make(), settle=0.1)
    times = np.linspace(1.0, 1.8, 81)
    planned, planned_yaw = sw.sample(times)
    sw.retarget(1.65, P1 + np.array([0.05, 0.0, 0.0]), 0.6)
    positions, yaws = sw.sample(times)
    np.testing.assert_array_equal(positions, planned)
    np.testing.assert_array_equal(sw.p_touch, P1)
    assert sw.yaw_touch == 0.6 and yaws[-1] == pytest.approx(0.6, abs=1e-12)
    assert np.any(yaws[(times > 1.65) & (times < 1.7)] != planned_yaw[(times > 1.65) & (times < 1.7)])


@pytest.mark.parametrize("moved, lands", [(0.03, True), (0.0301, False)])
def test_the_bound_lets_through_a_correction_of_the_tolerance_even_within_the_settling_time(moved, lands):
    """Its edge: 0.05 s before touch-down (within settle = 0.1 s) the whole correction is left for the last settle;
    one of exactly ``tolerance`` (3 cm here) is blended in until touch-down as unbounded (on target, at ~1.1 m/s),
    one just over it is not made at all."""
    from wholebody.swing import RetargetedSwing

    sw = RetargetedSwing(make(), settle=0.1, max_speed=0.6, tolerance=0.03)
    target = P1 + np.array([moved, 0.0, 0.0])
    sw.retarget(1.65, target, 0.4)
    np.testing.assert_array_equal(sw.p_touch, target if lands else P1)
    np.testing.assert_allclose(sw.sample(1.7)[0], target if lands else P1, atol=1e-15)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"settle": -0.1}, r"settle must be >= 0 \[s\]"),
        ({"max_speed": 0.0}, r"max_speed must be > 0 \[m/s\]"),
        ({"tolerance": float("nan")}, r"tolerance must be >= 0 \[m\]"),
    ],
)
def test_bad_sole_speed_bounds(kwargs, match):
    from wholebody.swing import RetargetedSwing

    with pytest.raises(WholeBodyError, match=match):
        RetargetedSwing(make(), **kwargs)


def random_retargets(seed: int, apart=None):
    """A swing next to the left sole (straight or around it, by swing_path) re-targeted 1-6 times near and far
    from it, 30 % of them re-timed too; ``apart`` replaces ``RetargetedSwing._apart`` if given (called with it)."""
    from wholebody.swing import RetargetedSwing, swing_path

    r = np.random.default_rng(seed)
    yaw = r.uniform(-0.5, 0.5)
    stance = LEFT + r.normal(0.0, 0.02, 2)
    start = np.array([*(stance + r.uniform([-0.3, -0.3], [0.3, -0.15])), 0.0])
    goal = np.array([*(stance + r.uniform([-0.3, -0.25], [0.3, 0.1])), 0.0])
    sw = RetargetedSwing(
        swing_path(0.0, start, 0.0, 0.7, goal, yaw, 0.05, stance, yaw, HALF), settle=0.1, max_speed=0.8
    )
    if apart is not None:
        exact = sw._apart
        sw._apart = lambda *args: apart(exact, *args)
    for t in np.sort(r.uniform(0.05, 0.6, r.integers(1, 7))):
        if r.random() < 0.3:
            sw.retime(t, sw.t_touch + r.uniform(-0.05, 0.1))
        target = np.array([*(goal[:2] + r.normal(0.0, 0.05, 2)), r.normal(0.0, 0.002)])
        sw.retarget(t, target, yaw + r.normal(0.0, 0.05), (stance, yaw, 2.0 * HALF + 0.02))
    return sw


def test_the_bound_that_skips_sampling_a_retarget_changes_no_bit():
    """``RetargetedSwing._apart`` (the path's coordinates bounded by its spans, so that a correction far from the
    stance sole is not sampled on a grid) decides nothing itself: 200 random swings land, sample and keep their
    corrections bit for bit as with the bound off, and it is conclusive for some re-targets and not for others."""
    outcomes = []

    def record(exact, *args):
        outcomes.append(exact(*args))
        return outcomes[-1]

    times = np.linspace(0.0, 0.9, 181)
    for seed in np.random.default_rng(7).integers(0, 2**31, 200):
        fast, slow = random_retargets(seed, record), random_retargets(seed, lambda *args: False)
        for a, b in zip(fast.sample(times), slow.sample(times), strict=True):
            assert np.array_equal(a, b), seed
        assert np.array_equal(fast.p_touch, slow.p_touch) and fast.t_touch == slow.t_touch, seed
        assert repr(fast._corrections) == repr(slow._corrections), seed
    assert 0 < sum(outcomes) < len(outcomes), (sum(outcomes), len(outcomes))


def test_the_corrections_sampled_at_once_are_those_added_one_by_one():
    """``RetargetedSwing`` blends its corrections in all at once: the same bits as adding each one's blend in turn
    (the path planned at lift-off, then each correction in the order made: at once, along each stance axis, or
    bounded to end before touch-down), over 200 random swings of which some split, bound or re-time."""
    from wholebody.swing import _min_jerk, _unit

    def one_by_one(sw, times):
        p, yaw = sw.swing.sample(times)
        t_touch = sw.swing.t_touch
        for t_from, t_end, dp, dyaw, split in sw._corrections:
            s = _min_jerk(_unit((times - t_from) / (t_touch - t_from)))
            if split is not None:
                first, second, end, start = split
                p = p + _min_jerk(_unit((times - t_from) / (end - t_from)))[:, None] * first
                p = p + _min_jerk(_unit((times - start) / (t_end - start)))[:, None] * second
            else:
                p = p + _min_jerk(_unit((times - t_from) / (t_end - t_from)))[:, None] * dp
            yaw = yaw + s * dyaw
        return p, yaw

    kinds = set()
    for seed in np.random.default_rng(11).integers(0, 2**31, 200):
        sw = random_retargets(seed)
        times = sw.clock(np.linspace(0.0, 0.9, 181))[0]
        for a, b in zip(sw._sample_on_clock(times), one_by_one(sw, times), strict=True):
            assert np.array_equal(a, b), seed
        kinds |= {
            "split" if c[4] is not None else "full" if c[1] == sw.swing.t_touch else "bounded" for c in sw._corrections
        }
        kinds |= {"retimed"} if sw._warps else set()
    assert kinds == {"split", "full", "bounded", "retimed"}, kinds
