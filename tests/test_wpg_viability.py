"""Viability (terminal capture point, least-bad plan) and the adaptive step timing (issue 11)."""

import math

import numpy as np
import pytest

from wpg.errors import ConfigError, QpError, WpgError
from wpg.gait import GaitTiming, Timeline, double_support_box, other, rotation
from wpg.lipm_plant import run_lipm
from wpg.mpc import WalkingPatternGenerator, WpgConfig
from wpg.solver import QpProblem, QpSolver, softened

FIXED = WpgConfig()
VIABLE = WpgConfig(viability=True)
ADAPTIVE = WpgConfig(viability=True, gait=GaitTiming(adapt=True))
SIDES = ("left", "right")


def held(force, onset=2.0):
    """A step push [N] at the CoM from ``onset`` [s] on, held."""
    push = np.array([*force, 0.0, 0.0, 0.0, 0.0])[:6]
    return lambda t: push if t >= onset - 1e-9 else np.zeros(6)


def region(plan, geometry, t):
    """Support region (centre, yaw, half-size) of the sample whose interval holds t [s], from the plan's own
    steps: the stance sole in single support, the landing sole after a landing, the initial box before."""
    where = {side: plan.foot(side, t) for side in SIDES}
    swinging = [side for side, (kind, _) in where.items() if kind == "swing"]
    if swinging:
        foot = where[other(swinging[0])][1]
        return foot.position, foot.yaw, geometry.zmp_half_size
    landed = [s for s in plan.steps if s.landing_time <= t]
    if landed:
        foot = landed[-1].target
    elif plan.steps[0].index == 0:  # before the first lift-off
        return double_support_box(plan.feet["right"], plan.feet["left"], geometry)
    else:  # the foot that landed last, before the plan
        foot = plan.feet[other(plan.steps[0].side)]
    return foot.position, foot.yaw, geometry.zmp_half_size


def local(point, centre, yaw):
    return rotation(yaw).T @ (np.asarray(point) - centre)


def terminal_capture_point(plan):
    """xi_N + offset_N [m]: eq. (6), omega = 1 / sqrt(h) of the last interval."""
    state = plan.sample_states[-1]
    omega = 1.0 / math.sqrt(plan.zmp_height[-1])
    return state[:, 0] + state[:, 1] / omega + plan.zmp_offset[-1]


def record(config, duration, command, wrench_at):
    """Run on the ideal plant, keeping every tick's plan; a plan running out ends the run early."""
    wpg = WalkingPatternGenerator(config)
    plans = []
    original = wpg.tick

    def tick(*args, **kwargs):
        plan = original(*args, **kwargs)
        plans.append(plan)
        return plan

    wpg.tick = tick
    try:
        log = run_lipm(wpg, duration, command, wrench_at)
    except WpgError:
        log = None
    return wpg, plans, log


def fell(wpg, log):
    """The run ended early, or its CoM is more than 1 m from the feet."""
    if log is None:
        return True
    com = log.arrays()["com"][-1][:, 0]
    return min(np.linalg.norm(wpg.feet[s].position - com) for s in SIDES) > 1.0


# --------------------------------------------------------------------------------------------------
def test_softened_rows_give_the_hard_answer_when_feasible_and_the_least_violation_when_not():
    H, g = np.eye(2), np.array([-1.0, -1.0])
    C = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    solver = QpSolver("daqp")
    feasible = QpProblem(H, g, C, np.array([-1.0, -1.0, -1.0]), np.array([0.5, 2.0, 1.0]))
    hard = solver.solve(feasible)
    soft = solver.solve(softened(feasible, np.array([2]), 1e3, 1e3))
    np.testing.assert_allclose(soft.x[:2], hard.x, atol=1e-9)
    np.testing.assert_allclose(soft.x[2:], 0.0, atol=1e-9)
    # x_0 <= 0.5 hard, x_0 + x_1 >= 2 soft, x_1 <= 1 hard: the violation is 0.5 at best
    infeasible = QpProblem(H, g, C, np.array([-1.0, -1.0, 2.0]), np.array([0.5, 1.0, 10.0]))
    with pytest.raises(QpError):
        solver.solve(infeasible)
    answer = solver.solve(softened(infeasible, np.array([2]), 1e3, 1e3))
    np.testing.assert_allclose(answer.x, [0.5, 1.0, 0.5], atol=1e-7)


def test_a_timeline_that_keeps_the_base_durations_has_the_base_phases():
    base, finite = GaitTiming(), GaitTiming(steps=5)
    for gait, anchor in ((base, 0), (base, 1), (base, 4), (finite, 2), (finite, 4)):
        # the samples after the landing of step anchor - 1 (each looks half a period back)
        t = np.arange(gait.landing_time(anchor - 1) if anchor else 0.0, 12.0, 0.05) + 0.05
        for single in ((), (gait.single_support,), (gait.single_support,) * 3):
            timeline = Timeline(gait, anchor, gait.liftoff_time(anchor), single)
            for got, want in zip(timeline.sample_phases(t, 0.1), gait.sample_phases(t, 0.1), strict=True):
                np.testing.assert_array_equal(got, want)
            assert timeline.landing_time(anchor + 3) == pytest.approx(gait.landing_time(anchor + 3), abs=1e-12)


def test_a_retimed_step_lands_early_and_the_next_ones_keep_the_double_support():
    gait = GaitTiming()
    timeline = Timeline(gait, 2, gait.liftoff_time(2), (0.3, 0.4))
    times = [(timeline.liftoff_time(j), timeline.landing_time(j)) for j in (2, 3, 4)]
    np.testing.assert_allclose(times, [(1.9, 2.2), (2.3, 2.7), (2.8, 3.5)], atol=1e-12)
    kinds, steps = timeline.phases(np.array([2.15, 2.25, 2.35, 2.75, 3.45, 3.55]))
    np.testing.assert_array_equal(kinds, [1, 2, 1, 2, 1, 2])
    np.testing.assert_array_equal(steps, [2, 2, 3, 3, 4, 4])
    with pytest.raises(ValueError):
        timeline.liftoff_time(1)
    swapped = Timeline(gait, 2, gait.liftoff_time(2), (0.7,), swapped=True)
    assert [swapped.swing_side(j) for j in (1, 2, 3)] == ["right", "left", "right"]
    assert [gait.swing_side(j) for j in (1, 2, 3)] == ["left", "right", "left"]


def test_the_adaptive_gait_turns_viability_on_and_needs_a_nominal_single_support_within_its_limits():
    assert WpgConfig(gait=GaitTiming(adapt=True)) == ADAPTIVE and not FIXED.viability
    with pytest.raises(ConfigError, match="max_single_support"):
        GaitTiming(adapt=True, single_support=1.2)
    with pytest.raises(ConfigError, match="min_single_support"):
        WpgConfig(viability=True, gait=GaitTiming(adapt=True, min_single_support=0.25))


# --------------------------------------------------------------------------------------------------
PUSHES = {  # (force [N], onset [s]): a walk the default WPG relaxes, and pushes that the viable plans survive
    "pushed_forward": ((150.0, 0.0), 1.0),
    "lateral_20": ((0.0, 20.0), 2.0),
    "lateral_-20": ((0.0, -20.0), 2.6),
    "lateral_30": ((0.0, 30.0), 2.0),
}


@pytest.mark.parametrize("config", [VIABLE, ADAPTIVE], ids=["viable", "adaptive"])
@pytest.mark.parametrize("name", sorted(PUSHES))
def test_every_viable_plan_ends_capturable_and_none_drops_a_bound(config, name):
    force, onset = PUSHES[name]
    wpg, plans, _ = record(config, onset + 4.0, (0.1, 0.0, 0.0), held(force, onset))
    geometry = config.feet
    assert wpg.relaxations == 0 and not any(p.relaxed for p in plans)
    assert sum(not p.viable for p in plans) == wpg.nonviable
    for plan in plans:
        end = plan.horizon_end - plan.period / 2.0
        if plan.viable:  # the stability condition: xi_N + offset_N in the last sample's region
            centre, yaw, half = region(plan, geometry, end)
            assert np.all(np.abs(local(terminal_capture_point(plan), centre, yaw)) <= half + 1e-7), plan.t0
        samples = plan.t0 + plan.period * (np.arange(len(plan.jerk)) + 0.5)
        for t, zmp in zip(samples, plan.zmp_samples, strict=True):  # the ZMP support holds on every plan
            centre, yaw, half = region(plan, geometry, t)
            assert np.all(np.abs(local(zmp, centre, yaw)) <= half + 1e-7), (plan.t0, t)


def test_the_default_relaxes_the_pushed_walk_where_the_viable_wpg_reports_it():
    force, onset = PUSHES["lateral_30"]
    fixed, _, _ = record(FIXED, onset + 4.0, (0.1, 0.0, 0.0), held(force, onset))
    viable, plans, _ = record(VIABLE, onset + 4.0, (0.1, 0.0, 0.0), held(force, onset))
    assert fixed.relaxations > 0
    assert viable.relaxations == 0 and viable.nonviable > 0


COMMANDS = {"forward_0.1": (0.1, 0.0, 0.0), "lateral_0.1": (0.0, 0.1, 0.0), "turning_0.2": (0.1, 0.0, 0.2)}


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_the_adaptive_gait_keeps_the_nominal_timing_without_pushes(name):
    viable, plans_v, log_v = record(VIABLE, 12.0, COMMANDS[name], None)
    adaptive, plans_a, log_a = record(ADAPTIVE, 12.0, COMMANDS[name], None)
    assert adaptive.retimings == 0 and adaptive.nonviable == 0 and adaptive.timeline is ADAPTIVE.gait
    gait = ADAPTIVE.gait
    for plan in plans_a:
        for step in plan.steps:
            assert step.liftoff_time == gait.liftoff_time(step.index)
            assert step.landing_time == gait.landing_time(step.index)
    a, v = log_a.arrays(), log_v.arrays()
    np.testing.assert_array_equal(a["com"], v["com"])
    assert [(j, f.position.tolist()) for j, f in log_a.landings] == [
        (j, f.position.tolist()) for j, f in log_v.landings
    ]


def test_the_viable_wpg_moves_the_landings_of_an_unpushed_walk_by_less_than_a_centimetre():
    fixed, _, log_f = record(FIXED, 12.0, (0.1, 0.0, 0.0), None)
    viable, _, log_v = record(VIABLE, 12.0, (0.1, 0.0, 0.0), None)
    assert viable.nonviable == 0
    landed = [(np.array([f.position for _, f in log.landings])) for log in (log_f, log_v)]
    assert np.abs(landed[0] - landed[1]).max() < 0.01
    assert np.abs(log_f.arrays()["com"][:, :, 0] - log_v.arrays()["com"][:, :, 0]).max() < 0.05


def test_the_adaptive_gait_retimes_the_steps_and_survives_a_push_the_fixed_gait_does_not():
    force, onset = PUSHES["lateral_30"]
    results = {}
    for label, config in (("fixed", FIXED), ("viable", VIABLE), ("adaptive", ADAPTIVE)):
        wpg, plans, log = record(config, onset + 4.0, (0.1, 0.0, 0.0), held(force, onset))
        results[label] = (wpg, plans, log)
    assert fell(*results["fixed"][::2]) and fell(*results["viable"][::2])
    wpg, plans, log = results["adaptive"]
    assert not fell(wpg, log) and wpg.retimings > 0
    gait = ADAPTIVE.gait
    retimed = False
    for plan in plans:  # every planned step within the swing's limits, double supports kept, times on the grid
        for step, following in zip(plan.steps, plan.steps[1:], strict=False):
            assert following.liftoff_time - step.landing_time == pytest.approx(gait.double_support, abs=1e-9)
        for step in plan.steps:
            single = step.landing_time - step.liftoff_time
            assert gait.min_single_support - 1e-9 <= single <= gait.max_single_support + 1e-9
            assert abs(step.landing_time / 0.1 - round(step.landing_time / 0.1)) < 1e-6
            retimed |= abs(step.landing_time - gait.landing_time(step.index)) > 1e-6
    assert retimed
    # the landings happen when the plan of the tick before said
    for j, foot in log.landings:
        planned = [s for p in plans for s in p.steps if s.index == j]
        assert np.allclose(planned[-1].target.position, foot.position)


@pytest.mark.parametrize("force, onset", [((0.0, 50.0), 3.4), ((0.0, -50.0), 2.6), ((0.0, 50.0), 2.0)])
def test_the_adaptive_gait_survives_a_50_n_lateral_push_with_steps_inside_their_boxes(force, onset):
    """Twice the fixed gait's worst lateral push: a cross-over step (behind the stance foot, clear of its sole)
    or a re-timed, re-ordered one; every landing inside its footstep box or its cross-over box (eq. 19)."""
    fixed, _, log_fixed = record(FIXED, onset + 4.0, (0.1, 0.0, 0.0), held(force, onset))
    wpg, plans, log = record(ADAPTIVE, onset + 4.0, (0.1, 0.0, 0.0), held(force, onset))
    assert fell(fixed, log_fixed) and not fell(wpg, log)
    assert wpg.relaxations == 0 and wpg.retimings > 0
    geometry = ADAPTIVE.feet
    feet = dict(WalkingPatternGenerator(ADAPTIVE).feet)
    crossed = 0
    for _, foot in log.landings:
        previous = feet[other(foot.side)]
        dx, dy = local(foot.position, previous.position, previous.yaw)
        lateral = dy if foot.side == "left" else -dy  # outward of the previous foot > 0
        normal = abs(dx) <= geometry.step_x_max + 1e-9 and geometry.lateral_min - 1e-9 <= lateral
        cross = (
            -geometry.cross_x_max - 1e-9 <= dx <= -2 * geometry.sole_half_length - geometry.cross_clearance + 1e-9
            and -geometry.cross_y - 1e-9 <= lateral
        )
        assert lateral <= geometry.lateral_max + 1e-9 and (normal or cross), (foot, previous)
        crossed += not normal
        feet[foot.side] = foot
    assert crossed == 1  # one cross-over step, then side steps inside the footstep box


def test_a_swing_speed_bounds_the_next_step_from_its_lift_off_and_its_target_once_in_the_air():
    """gait.swing_speed = 0.5 m/s, 40 N held along +y: on every plan, the next step to land lies within v times its
    single support of the footprint it lifts off from, and once that foot is in the air, its target moves from one
    plan to the next by at most v times the time left to touch-down (per axis of the support foot's frame)."""
    v = 0.5
    config = WpgConfig(viability=True, gait=GaitTiming(adapt=True, swing_speed=v))
    wpg, plans, log = record(config, 6.0, (0.1, 0.0, 0.0), held((0.0, 40.0)))
    assert wpg.retimings > 0
    checked_lift = checked_air = 0
    for previous, plan in zip(plans, plans[1:], strict=False):
        step = plan.next_step(plan.t0)
        if step is None:
            continue
        yaw = plan.feet[other(step.side)].yaw  # the support foot's (the other foot is down: it is the next step)
        travel = local(step.target.position, step.start.position, yaw)
        assert np.all(np.abs(travel) <= v * (step.landing_time - step.liftoff_time) + 1e-6), (plan.t0, travel)
        checked_lift += 1
        before = next((s for s in previous.steps if s.index == step.index and s.side == step.side), None)
        if before is not None and step.liftoff_time < plan.t0 - 1e-9:
            moved = local(step.target.position, before.target.position, yaw)
            assert np.all(np.abs(moved) <= v * (step.landing_time - plan.t0) + 1e-6), (plan.t0, moved)
            checked_air += 1
    assert checked_lift > 40 and checked_air > 20


def test_a_swing_speed_must_be_a_positive_speed():
    with pytest.raises(ConfigError) as err:
        GaitTiming(adapt=True, swing_speed=0.0)
    assert str(err.value) == "gait.swing_speed must be a finite speed > 0 [m/s] or null, got 0.0"


def retarget_speeds(plans):
    """Per plan after the first: (t0 [s], the speed [m/s] at which it moved the target of the step in the air from
    the plan before, over the time left to touch-down, whether it lands that step later than the plan before)."""
    out = []
    for previous, plan in zip(plans, plans[1:], strict=False):
        step = plan.steps[0] if plan.steps else None
        before = None if step is None else next((s for s in previous.steps if s.index == step.index), None)
        if before is not None and before.side == step.side and step.liftoff_time < plan.t0 - 1e-9:
            moved = np.linalg.norm(step.target.position - before.target.position)
            out.append((plan.t0, moved / (step.landing_time - plan.t0), step.landing_time > before.landing_time + 1e-9))
    return out


def test_a_retarget_speed_lands_a_step_later_instead_of_moving_its_target_late():
    """45 N held along +x from 3.2 s, 0.2 s before step 3 lands: the adaptive gait alone moves that target at
    0.69 m/s over the time left without gait.retarget_speed; with 0.45 m/s the step lands later (a re-timing) at a
    target moved within that speed (the one tick that lands a step later), and the walk goes on."""
    law = WpgConfig(viability=True, gait=GaitTiming(adapt=True, retarget_speed=0.45))
    lawless = WpgConfig(viability=True, gait=GaitTiming(adapt=True, retarget_speed=None))
    free, free_plans, _ = record(lawless, 6.0, (0.1, 0.0, 0.0), held((45.0, 0.0), 3.2))
    wpg, plans, log = record(law, 6.0, (0.1, 0.0, 0.0), held((45.0, 0.0), 3.2))
    assert not fell(wpg, log) and free.retimings == 0 and wpg.retimings == 1 and wpg.nonviable == 0
    at_onset = next((speed, later) for t, speed, later in retarget_speeds(free_plans) if abs(t - 3.2) < 1e-9)
    assert at_onset[0] == pytest.approx(0.692, abs=1e-3) and not at_onset[1]
    speeds = retarget_speeds(plans)
    assert [(round(t, 9), later) for t, speed, later in speeds if later] == [(3.2, True)]
    assert all(speed <= 0.45 + 1e-9 for t, speed, later in speeds if later)
    step = next(s for s in wpg.landed if s.index == 3)
    assert step.landing_time > law.gait.landing_time(3) + 0.05


@pytest.mark.parametrize("yaw_moment, lands_later", [(7.6, True), (7.7, False), (-7.7, False)])
def test_the_retarget_law_lands_no_step_later_while_the_stance_sole_cannot_hold_the_yaw_moment(yaw_moment, lands_later):
    """The 45 N push of the test above with a yaw moment at the CoM [N m] (the ideal plant has no yaw: the plans
    are the same but the law's): with gait.retarget_torsion 0.02 m the stance sole holds 0.02 m g = 7.65 N m; below
    it the law lands step 3 later as without the bound, beyond it (either way round) the step lands on time."""
    gait = GaitTiming(adapt=True, retarget_speed=0.45, retarget_torsion=0.02)
    wpg, plans, log = record(
        WpgConfig(viability=True, gait=gait), 6.0, (0.1, 0.0, 0.0), held((45.0, 0, 0, 0, 0, yaw_moment), 3.2)
    )
    assert not fell(wpg, log) and wpg.nonviable == 0
    assert wpg.retimings == int(lands_later)
    step = next(s for s in wpg.landed if s.index == 3)
    assert (step.landing_time > gait.landing_time(3) + 0.05) == lands_later
    if not lands_later:
        assert step.landing_time == gait.landing_time(3)
    with pytest.raises(ConfigError) as err:
        GaitTiming(adapt=True, retarget_torsion=-0.01)
    assert str(err.value) == "gait.retarget_torsion must be a finite length >= 0 [m] or null, got -0.01"


def test_a_retarget_speed_keeps_the_nominal_timing_without_pushes():
    law = WpgConfig(viability=True, gait=GaitTiming(adapt=True, retarget_speed=0.2))
    wpg, plans, _ = record(law, 8.0, (0.1, 0.0, 0.0), None)
    assert wpg.retimings == wpg.nonviable == 0
    assert all(s.landing_time == law.gait.landing_time(s.index) for p in plans for s in p.steps)
    with pytest.raises(ConfigError) as err:
        GaitTiming(adapt=True, retarget_speed=-1.0)
    assert str(err.value) == "gait.retarget_speed must be a finite speed > 0 [m/s] or null, got -1.0"


def test_a_target_moved_back_against_the_swing_weighs_retarget_against():
    """40 N held along -x from 3.2 s, 0.2 s before step 3 (swinging forward) lands: the law (0.4 m/s) lands it 0.1 s
    later at a target moved 0.36 m/s (0.35 back against the swing); with that part weighed twice
    (gait.retarget_against 2) it lands 0.3 s later at a target moved less far back, the slowest move so weighed."""
    plans_of = {}
    for weight in (1.0, 2.0):
        config = WpgConfig(viability=True, gait=GaitTiming(adapt=True, retarget_against=weight))
        wpg, plans, log = record(config, 6.0, (0.1, 0.0, 0.0), held((-40.0, 0.0), 3.2))
        assert not fell(wpg, log) and wpg.retimings == 1 and wpg.nonviable == 0
        step = next(s for s in wpg.landed if s.index == 3)
        assert step.landing_time == pytest.approx(config.gait.landing_time(3) + (0.1 if weight == 1.0 else 0.3))
        plans_of[weight] = plans
    backs = {}
    for weight, plans in plans_of.items():
        previous, plan = next((p, q) for p, q in zip(plans, plans[1:], strict=False) if abs(q.t0 - 3.2) < 1e-9)
        before, after = previous.steps[0], plan.steps[0]
        moved, swing = after.target.position - before.target.position, before.target.position - before.start.position
        against = max(0.0, -moved @ swing / np.linalg.norm(swing))
        backs[weight] = (np.linalg.norm(moved), against, after.landing_time - 3.2)
    # weight 1: a move back against the swing at 0.36 m/s, within the law; weight 2: 0.3 s later, less far back,
    # at 0.42 m/s so weighed (no later landing is within 0.4: the slowest), where weight 1's move weighs 0.71 m/s
    length, against, left = backs[1.0]
    assert length / left <= 0.4 and against / left == pytest.approx(0.353, abs=5e-3)
    assert (length + against) / left == pytest.approx(0.711, abs=5e-3)
    assert (backs[2.0][0] + backs[2.0][1]) / backs[2.0][2] == pytest.approx(0.417, abs=5e-3)
    assert backs[2.0][1] < 0.8 * against
    with pytest.raises(ConfigError) as err:
        GaitTiming(adapt=True, retarget_against=0.5)
    assert str(err.value) == "gait.retarget_against must be a finite weight >= 1, got 0.5"
