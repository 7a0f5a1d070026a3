"""The MuJoCo fuzz's 15-45 N band (issue 11): a swing re-timed to land later lifts its sole clear again.

Fuzz episode 108 (seed 0, pushes from 2 s, ``gait=adaptive``, condim 3 soles) fell because its left swing, re-timed
0.1 s before touch-down to land 0.1, then 0.2, then 0.3 s later, ran the rest of its path on a slowed clock: the
last 15 % of the path lies within 6 mm of the floor, so the sole touched down at once (4.575 s) while the plan still
had it in the air and kept the ZMP on the other sole, which the robot then rolled off. With the soles' torsional
friction and the sole feedback that episode no longer re-times; episode 18 re-times a swing near touch-down.
"""

import math

import numpy as np
import pytest

from wholebody.swing import LIFT_PEAK_RATE, RetargetedSwing, SwingTrajectory

P0 = np.array([0.10, 0.09, 0.0])
P1 = np.array([0.30, 0.11, 0.0])
HEIGHT, SPEED = 0.05, 0.8  # [m], [m/s] (the controller's swing height and SWING_SPEED)


def swing() -> RetargetedSwing:
    """Lift-off 1.0 s, touch-down 1.7 s (the fixed gait's 0.7 s single support)."""
    return RetargetedSwing(SwingTrajectory(1.0, P0, 0.1, 1.7, P1, 0.4, height=HEIGHT), settle=0.1, max_speed=SPEED)


def test_the_bump_slope_constant_is_the_bumps_largest_slope():
    tau = (1.0 - 1.0 / math.sqrt(5.0)) / 2.0  # root of d2/dtau2 64 tau^3 (1 - tau)^3 in (0, 1/2)
    assert 192.0 * tau**2 * (1.0 - tau) ** 2 * (1.0 - 2.0 * tau) == pytest.approx(LIFT_PEAK_RATE, abs=1e-4)


def test_a_swing_re_timed_later_near_touch_down_lifts_clear_and_lands_at_the_new_time():
    """Re-timed at 1.6 s (0.1 s before touch-down, the sole 5.9 mm up) to land at 1.8 s: a bump of
    min(height, max_speed * 0.2 s / LIFT_PEAK_RATE) = 4.66 cm less those 5.9 mm lifts it to 4.1 cm (not above
    4.66 cm), no faster than max_speed, and is on the target at 1.8 s with zero velocity, continuous in position
    and velocity at 1.6 s."""
    sw = swing()
    h = 1e-6
    before, v_before = sw.sample(1.6)[0], (sw.sample(1.6)[0] - sw.sample(1.6 - h)[0]) / h
    assert before[2] == pytest.approx(HEIGHT * 64.0 * (6 / 7) ** 3 * (1 / 7) ** 3, abs=1e-12)
    sw.retime(1.6, 1.8)
    np.testing.assert_allclose(sw.sample(1.6)[0], before, atol=1e-15)
    np.testing.assert_allclose((sw.sample(1.6 + h)[0] - sw.sample(1.6)[0]) / h, v_before, atol=1e-4)
    times = np.linspace(1.6, 1.8, 2001)
    z = sw.sample(times)[0][:, 2]
    clearance = min(HEIGHT, SPEED * 0.2 / LIFT_PEAK_RATE)
    assert clearance - before[2] <= z.max() <= clearance  # the bump's apex plus what is left of the path's height
    assert np.all(np.abs(np.diff(z) / np.diff(times)) <= SPEED)  # (measured: 0.70 m/s at most)
    assert np.all(z >= -1e-12)
    p_end = sw.sample(1.8)[0]
    np.testing.assert_allclose(p_end, P1, atol=1e-12)
    np.testing.assert_allclose((sw.sample(1.8)[0] - sw.sample(1.8 - h)[0]) / h, 0.0, atol=1e-4)
    np.testing.assert_allclose(sw.sample(1.9)[0], P1, atol=1e-12)  # and stays


def test_a_re_lift_re_timed_earlier_ends_at_the_new_touch_down():
    sw = swing()
    sw.retime(1.6, 1.9)
    z_mid = float(sw.sample(1.7)[0][2])
    assert z_mid > 0.02
    sw.retime(1.7, 1.8)  # landing earlier again, mid re-lift: no new bump, the one in force blends out by 1.8 s
    np.testing.assert_allclose(sw.sample(1.7)[0][2], z_mid, atol=1e-15)
    np.testing.assert_allclose(sw.sample(1.8)[0], P1, atol=1e-12)
    np.testing.assert_allclose(sw.sample(1.85)[0], P1, atol=1e-12)


def test_a_swing_re_timed_later_at_its_apex_keeps_its_height():
    """Re-timed at mid-swing, the sole already at the swing's height: no re-lift (the same heights as the clock
    alone gives)."""
    sw = swing()
    sw.retime(1.35, 1.8)
    times = np.linspace(1.35, 1.8, 200)
    plain = SwingTrajectory(1.0, P0, 0.1, 1.7, P1, 0.4, height=HEIGHT).sample(sw.clock(times)[0])[0]
    np.testing.assert_allclose(sw.sample(times)[0], plain, atol=1e-15)


def _fuzz_episode(index: int) -> tuple[dict, list[str]]:
    """The draw and the overrides of fuzz episode ``index`` of ``python -m sim.sweep fuzz --after 2 --adapt`` (seed 0,
    MuJoCo, 6 s episodes)."""
    from sim.sweep import draw, fuzz_overrides, fuzz_seed

    rng = np.random.default_rng(0)
    push = [draw(rng, "mujoco", 150.0, 6.0, 2.0) for _ in range(index + 1)][index]
    return push, fuzz_overrides(index, "mujoco", push, 6.0, fuzz_seed(0, index), adapt=True)


def _episode_18(monkeypatch, relift: bool = True):
    from sim.config import compose_run
    from sim.loop import Loop
    from sim.plant import make_plant

    push, overrides = _fuzz_episode(18)
    assert push["point"] == "left_hand" and push["kind"] == "step" and push["force_n"] == pytest.approx(26.6, abs=0.05)
    if not relift:
        monkeypatch.setattr(RetargetedSwing, "_lift", lambda self, times: np.zeros_like(times))
    run = compose_run(["viz=none", *overrides])
    plant = make_plant(run)
    try:
        return Loop(plant, run.wpg, run.scenario).run()
    finally:
        plant.close()


def test_fuzz_episode_18s_right_swing_re_timed_later_stays_up_and_lands_when_the_plan_says(monkeypatch):
    """Fuzz episode 18 (26.6 N at the left hand, -y, from 2.06 s to 2.42 s, turning): the tick at 2.5 s re-times the
    right swing, its path 5.9 mm above the floor, to land at 2.7 s instead of 2.6 s. The sole rises again (> 3 cm at
    2.6 s), touches down at the new landing and the walk goes on. Without the re-lift the sole runs the rest of its
    path on the slowed clock, never rises again (7.5 mm at 2.505 s, descending) and touches the floor before 2.6 s,
    while the plan has it in the air until 2.7 s."""
    episode = _episode_18(monkeypatch)
    assert not episode.outcome.fell, episode.outcome.fall_cause
    rows = episode.rows
    step = next(s for s in episode.wpg.landed if s.side == "right" and abs(s.liftoff_time - 1.9) < 1e-9)
    assert step.landing_time == pytest.approx(2.7)
    right = rows.contact[:, 1]
    window = (rows.t > 2.5 + 1e-9) & (rows.t < 2.7 - 1e-9)
    assert not right[window].any()  # in the air until the planned landing
    assert rows.feet_z[np.argmin(np.abs(rows.t - 2.6)), 1] > 0.03
    assert right[(rows.t > 2.7 - 1e-9) & (rows.t < 2.75)].any()
    assert rows.contact[window, 0].all()  # the plan's stance sole stays down

    monkeypatch.undo()
    without = _episode_18(monkeypatch, relift=False)
    rows = without.rows
    right = rows.contact[:, 1]
    early = (rows.t > 2.5 + 1e-9) & (rows.t < 2.6 - 1e-9)
    assert right[early].any() and rows.feet_z[early, 1].max() < 0.008  # descends from 7.5 mm; touches before 2.6 s
    step = next(s for s in without.wpg.landed if s.side == "right" and abs(s.liftoff_time - 1.9) < 1e-9)
    assert step.landing_time == pytest.approx(2.7)  # (the plan had it in the air while it touched)
