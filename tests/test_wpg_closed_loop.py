"""The WPG closed-loop on its ideal plant: walking, support, footsteps, and Fig. 1 leans."""

import math

import numpy as np
import pytest

from wpg.errors import WpgError
from wpg.gait import DOUBLE, INITIAL_DS, SINGLE, double_support_box, rotation
from wpg.lipm_plant import run_lipm
from wpg.mpc import WalkingPatternGenerator, WpgConfig

CONFIG = WpgConfig(solver="daqp")
MODEL = CONFIG.model
CYCLE = 2 * CONFIG.gait.step_period  # one left + one right step [s]


def ramp(force=(0, 0, 0), torque=(0, 0, 0), start=1.0, duration=2.0):
    full = np.array([*force, *torque], dtype=float)
    return lambda t: full * float(np.clip((t - start) / duration, 0.0, 1.0))


def walk(command, duration=20.0, wrench_at=None, formulation="standard"):
    wpg = WalkingPatternGenerator(CONFIG, formulation)
    log = run_lipm(wpg, duration, command, wrench_at)
    return wpg, log


def footprints(wpg, log):
    """Initial feet then every landing, by step index (step -2, -1 are the initial feet)."""
    timing = wpg.config.gait
    start = WalkingPatternGenerator(CONFIG).feet
    feet = {-2: start[timing.swing_side(0)], -1: start[timing.swing_side(-1)]}
    for j, fp in log.landings:
        feet[j] = fp
    return feet


def region(wpg, feet, t):
    """Support region of the sample ending at t, derived from the gait and the landed feet."""
    geometry = wpg.config.feet
    kind, j = wpg.config.gait.phase(t - wpg.config.period / 2)
    if kind == INITIAL_DS and wpg.config.gait.phase(t)[0] == SINGLE:
        kind, j = SINGLE, 0  # the sample at the first lift-off is on the stance foot
    if kind == INITIAL_DS:
        return double_support_box(feet[-2], feet[-1], geometry)
    foot = feet[j - 1] if kind == SINGLE else feet[j]
    assert kind in (SINGLE, DOUBLE)
    return foot.position, foot.yaw, geometry.zmp_half_size


def heading_frame_velocity(log, yaw_rate):
    a = log.arrays()
    sel = (a["t"] >= 3.2) & (a["t"] < 3.2 + 10 * CYCLE - 1e-9)  # whole gait cycles after 3 s
    v = a["com"][sel][:, :, 1]
    yaw = yaw_rate * a["t"][sel]
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1]], axis=1).mean(axis=0)


COMMANDS = {
    "forward_0.1": (0.1, 0.0, 0.0),
    "forward_0.2": (0.2, 0.0, 0.0),
    "backward_0.1": (-0.1, 0.0, 0.0),
    "backward_0.2": (-0.2, 0.0, 0.0),
    "lateral_0.1": (0.0, 0.1, 0.0),
    "turning_0.2": (0.1, 0.0, 0.2),
}


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_walks_track_the_command_with_zmp_and_steps_inside_their_bounds(name):
    command = COMMANDS[name]
    wpg, log = walk(command)
    assert log.failures == 0
    # mean velocity in the heading frame within 5% of the command
    mean = heading_frame_velocity(log, command[2])
    speed = math.hypot(command[0], command[1])
    assert np.linalg.norm(mean - np.array(command[:2])) <= 0.05 * speed, mean
    # ZMP inside the support region at every sample (tick time)
    feet = footprints(wpg, log)
    a = log.arrays()
    for t in log.tick_times[1:]:
        i = int(round((t - a["t"][0]) / (a["t"][1] - a["t"][0])))
        centre, yaw, half = region(wpg, feet, t)
        local = rotation(yaw).T @ (a["zmp"][i] - centre)
        assert np.all(np.abs(local) <= half + 1e-7), (t, local, half)
    # footsteps inside their box relative to the previous foot; feet never cross
    geometry = wpg.config.feet
    for j in range(len(log.landings)):
        prev, foot = feet[j - 1], feet[j]
        local = rotation(prev.yaw).T @ (foot.position - prev.position)
        lo, hi = geometry.step_box(foot.side)
        assert np.all(local >= lo - 1e-7) and np.all(local <= hi + 1e-7), (j, local)
        sign = 1.0 if foot.side == "left" else -1.0
        assert sign * local[1] >= geometry.lateral_min - 1e-7
        assert abs(math.remainder(foot.yaw - prev.yaw, math.tau)) <= geometry.step_yaw_max + 1e-9


def steady_offset(log, start=15.0):
    a = log.arrays()
    sel = a["t"] >= start
    return a["com"][sel][:, :, 0].mean(axis=0) - a["zmp"][sel].mean(axis=0)


@pytest.mark.parametrize(
    "command, wrench, expected",
    [
        # Fig. 1a: 150 N forward at the CoM while walking backwards: CoM behind the ZMP by c^z f/(m g).
        ((-0.1, 0.0, 0.0), dict(force=(150.0, 0, 0)), -MODEL.com_height * 150.0 / MODEL.weight),
        # the same pushed down by 60 N: the (m g - f^z) factor shows
        ((-0.1, 0.0, 0.0), dict(force=(150.0, 0, -60.0)), -MODEL.com_height * 150.0 / (MODEL.weight + 60.0)),
        # Fig. 1b: -90 N m about y while walking forwards: CoM ahead of the ZMP by n^y / (m g).
        ((0.1, 0.0, 0.0), dict(torque=(0, -90.0, 0)), 90.0 / MODEL.weight),
    ],
    ids=["fig1a", "fig1a_pushed_down", "fig1b"],
)
def test_steady_state_lean_matches_eq6(command, wrench, expected):
    _, log = walk(command, wrench_at=ramp(**wrench))
    assert log.failures == 0
    offset = steady_offset(log)
    assert offset[0] == pytest.approx(expected, rel=0.03)
    assert abs(offset[1]) < 0.01


def support_excursion(wpg, log):
    """Largest distance of the true ZMP outside its sample's support sole (margins included)."""
    feet = footprints(wpg, log)
    a = log.arrays()
    worst = 0.0
    for t in log.tick_times[1:]:
        i = int(round((t - a["t"][0]) / (a["t"][1] - a["t"][0])))
        centre, yaw, half = region(wpg, feet, t)
        local = np.abs(rotation(yaw).T @ (a["zmp"][i] - centre))
        geometry = wpg.config.feet
        half = half + np.array([geometry.margin_x, geometry.margin_y])  # the sole itself
        worst = max(worst, float(np.linalg.norm(np.maximum(local - half, 0.0))))
    return worst


def test_baseline_true_zmp_leaves_the_support_under_the_fig1a_push():
    wpg, log = walk((-0.1, 0.0, 0.0), wrench_at=ramp(force=(150.0, 0, 0)), formulation="baseline")
    excursion = support_excursion(wpg, log)
    # The baseline plans its ZMP at the sole centre; the push moves the true ZMP c^z f / (m g) = 0.28 m
    # ahead of the plan, i.e. ~0.17-0.28 m beyond the sole's edge depending on where in the sole it was.
    print(f"baseline fig1a: true ZMP up to {excursion:.3f} m outside the sole")
    assert 0.15 < excursion < 0.30
    wpg, log = walk((-0.1, 0.0, 0.0), wrench_at=ramp(force=(150.0, 0, 0)))
    assert support_excursion(wpg, log) < 0.03  # the standard WPG keeps it on the sole (ramp transients only)


def test_plan_sampling_follows_eq8_and_eq6_at_any_time():
    """A plan sampled between its samples: at the sample instants the states of eq. (8)'s step-by-step
    rollout, between them a constant jerk (x''' = u), the ZMP by eq. (6) with the interval's wrench; times
    outside the horizon (or NaN) are refused."""
    wpg, _ = walk((0.2, 0.0, 0.0), duration=3.0, wrench_at=ramp(force=(40, 0, 0), start=0.0, duration=1.0))
    plan = wpg.plan
    T = plan.period
    samples, zmps = plan.sample_many(plan.t0 + T * np.arange(len(plan.jerk) + 1))
    A = np.array([[1.0, T, T**2 / 2], [0.0, 1.0, T], [0.0, 0.0, 1.0]])  # eq. (8), rolled out here, independently
    B = np.array([T**3 / 6, T**2 / 2, T])
    rollout = [plan.sample_states[0]]
    for u in plan.jerk:
        rollout.append(rollout[-1] @ A.T + u[:, None] * B)
    np.testing.assert_allclose(samples, np.array(rollout), atol=1e-9)
    np.testing.assert_allclose(zmps[1:], plan.zmp_samples, atol=1e-12)
    k, tau = 3, 0.4 * T  # inside interval k: x(tau) = x_k + tau x'_k + tau^2/2 x''_k + tau^3/6 u_k
    s, zmp = plan.sample(plan.t0 + k * T + tau)
    x = plan.sample_states[k]
    expected = x[:, 0] + tau * x[:, 1] + tau**2 / 2 * x[:, 2] + tau**3 / 6 * plan.jerk[k]
    np.testing.assert_allclose(s[:, 0], expected, atol=1e-14)
    np.testing.assert_allclose(zmp, s[:, 0] - plan.zmp_height[k] * s[:, 2] + plan.zmp_offset[k], atol=1e-14)
    times = plan.t0 + np.linspace(0.0, len(plan.jerk) * T, 53)  # many intervals at once, each as written
    states, _ = plan.sample_many(times)
    for t, state in zip(times, states, strict=True):
        k = min(int((t - plan.t0) / T + 1e-9), len(plan.jerk) - 1)
        tau, x, u = t - plan.t0 - k * T, plan.sample_states[k], plan.jerk[k]
        np.testing.assert_allclose(state[:, 1], x[:, 1] + tau * x[:, 2] + tau**2 / 2 * u, atol=1e-14)
        np.testing.assert_allclose(state[:, 2], x[:, 2] + tau * u, atol=1e-14)
    for bad in (plan.t0 - 0.01, plan.horizon_end + 0.01, math.nan):
        with pytest.raises(WpgError, match="covers"):
            plan.sample(bad)


def test_a_finite_gait_comes_to_rest_between_its_feet():
    """gait.steps = 9 with a 0.2 m/s command: after the last landing the velocity reference is zero, and the
    CoM comes to rest between the final footprints (it drifted on to the front sole's edge before)."""
    from wpg.gait import GaitTiming

    wpg = WalkingPatternGenerator(WpgConfig(solver="daqp", gait=GaitTiming(steps=9)))
    log = run_lipm(wpg, 12.0, (0.2, 0.0, 0.0))
    assert log.failures == 0 and wpg.steps_done == 9
    com = log.com[-1]
    assert np.all(np.abs(com[:, 1]) < 1e-3) and np.all(np.abs(com[:, 2]) < 1e-3)  # at rest
    feet = np.array([wpg.feet[side].position for side in ("left", "right")])
    lo, hi = feet.min(axis=0), feet.max(axis=0)
    assert np.all(com[:, 0] > lo) and np.all(com[:, 0] < hi), (com[:, 0], feet)
