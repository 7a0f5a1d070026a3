"""The WPG's formulations on its ideal plant: the standard one (eq. 20) and the collaboration half (section IV,
VI): follower, leader, wrench as a variable, partner-aware prediction and the follower-to-leader switch.
Gradients against the paper's objectives written from a rollout of the model (not from the terms), identities
(zero weight == term off, unit weight -> J^T J), closed-loop numbers against analytic results."""

import dataclasses

import numpy as np
import pytest
from scipy.linalg import expm

from wpg.errors import ConfigError, ModelError
from wpg.formulations import Weights, make_formulation
from wpg.gait import GaitTiming
from wpg.lipm_plant import LipmPlant, run_lipm
from wpg.model import LipmModel, triple_integrator
from wpg.mpc import WalkingPatternGenerator, WpgConfig
from wpg.prediction import SpringPartnerPrediction
from wpg.switch import ForceSwitch
from wpg.terms import Impedance, WrenchBox, WrenchRate, ZmpCentring
from wpg.trajectory import ComTrajectory

STATE = np.array([[0.01, 0.05, 0.1], [-0.02, 0.1, -0.3]])
PUSH = np.array([12.0, -5.0, 0.0, 0.0, 0.0, 0.0])
MODEL = LipmModel()
N, T = 16, 0.1


def rollout(x):
    """CoM states (N, 2, 3) at the samples, by the triple integrator (eq. 8) from STATE."""
    A, B = triple_integrator(T)
    jerk = x[: 2 * N].reshape(2, N)
    s, out = STATE.copy(), []
    for k in range(N):
        s = s @ A.T + jerk[:, k : k + 1] * B
        out.append(s)
    return np.array(out)


def numeric_gradient(cost, x, eps=1e-5):
    return np.array([(cost(x + eps * e) - cost(x - eps * e)) / (2 * eps) for e in np.eye(len(x))])


def build(weights: Weights, **config):
    wpg = WalkingPatternGenerator(WpgConfig(weights=weights, **config))
    problem, data = wpg.build(0.5, STATE, PUSH, np.array([0.1, 0.0, 0.0]))
    return wpg, problem, data


def test_zero_weight_is_the_term_off_and_unit_weight_gives_jt_j():
    _, off, _ = build(Weights(zmp=0.0))
    _, on, data = build(Weights(zmp=1.0))
    J, r = ZmpCentring(1.0).evaluate(data, data.p)
    np.testing.assert_allclose(on.H - off.H, J.T @ J, atol=1e-12)
    np.testing.assert_allclose(on.g - off.g, -J.T @ r, atol=1e-12)


def test_the_qp_gradient_is_that_of_eq_20_on_a_rollout():
    """Standing (no step): every ZMP region is centred between the feet, so eq. (20) can be written from the
    model alone: windowed velocity tracking (reference 0 once the finite gait is over), jerk, ZMP centring
    with the ZMP of eq. (6)."""
    weights = Weights(velocity=1.0, jerk=1e-3, zmp=2.0, velocity_window=4)
    wpg, problem, _ = build(weights, gait=GaitTiming(steps=0))
    model, N, T, w = LipmModel(), wpg.config.horizon, wpg.config.period, 4
    load = model.mass * model.gravity - PUSH[2]
    offset = np.array([PUSH[4] + model.com_height * PUSH[0], -PUSH[3] + model.com_height * PUSH[1]]) / load
    h = model.mass * model.com_height / load
    centre = (wpg.feet["left"].position + wpg.feet["right"].position) / 2.0

    def cost(x):
        s = rollout(x)
        positions = np.vstack([np.tile(STATE[:, 0], (w, 1)), s[:, :, 0]])  # history: standing at STATE
        mean_velocity = (positions[w:] - positions[:-w]) / (w * T)
        zmp = s[:, :, 0] - h * s[:, :, 2] + offset
        return 0.5 * (
            weights.velocity * np.sum(mean_velocity**2)
            + weights.jerk * np.sum(x[: 2 * N] ** 2)
            + weights.zmp * np.sum((zmp - centre) ** 2)
        )

    x = np.random.default_rng(0).normal(size=problem.size[0])
    np.testing.assert_allclose(problem.H @ x + problem.g, numeric_gradient(cost, x), rtol=1e-6, atol=1e-7)
    # and the Hessian: the cost is quadratic, so its second differences are exact
    e0, e1 = np.eye(len(x))[0], np.eye(len(x))[N + 3]
    second = (cost(x + e0 + e1) - cost(x + e0) - cost(x + e1) + cost(x)) / 1.0
    np.testing.assert_allclose(problem.H[0, N + 3], second, atol=1e-8)
    assert make_formulation("standard", weights).key == wpg.formulation.key


def standing(formulation, weights, predictor=None):
    """A WPG that stands (no step: every ZMP region is centred between the feet) and its QP at t = 0.5 s."""
    config = WpgConfig(weights=weights, gait=GaitTiming(steps=0))
    wpg = WalkingPatternGenerator(config, formulation, predictor=predictor)
    problem, data = wpg.build(0.5, STATE, PUSH)
    centre = (wpg.feet["left"].position + wpg.feet["right"].position) / 2.0
    return wpg, problem, data, centre


def zmp_cost(s, wrench, centre, weights):
    """gamma/2 ||Z||^2 with the ZMP of eq. (6) for per-sample wrenches (N, 6)."""
    h, offset = MODEL.zmp_terms(wrench)
    z = s[:, :, 0] - h[:, None] * s[:, :, 2] + offset
    return 0.5 * weights.zmp * np.sum((z - centre) ** 2)


@pytest.mark.parametrize("partner", [None, (200.0, 40.0)])
def test_the_follower_qp_is_eq_24_on_a_rollout(partner):
    weights = Weights(velocity=2.0, jerk=1e-3, zmp=0.5)
    imp = Impedance(stiffness=50.0, damping=9.0, mass=2.0)
    predictor = None if partner is None else SpringPartnerPrediction(*partner)
    wpg, problem, _, centre = standing(make_formulation("follower", weights, impedance=imp), weights, predictor)
    anchor = STATE[:, 0]  # the follower's spring holds the CoM where it started

    def cost(x):
        s = rollout(x)
        force = np.tile(PUSH[:2], (N, 1))
        if partner is not None:  # the partner's spring stretches as the robot moves: f_0 - k dc - b dc'
            k, b = partner
            force = force - k * (s[:, :, 0] - STATE[:, 0]) - b * (s[:, :, 1] - STATE[:, 1])
        wrench = np.zeros((N, 6))
        wrench[:, :2] = force
        rows = (imp.mass * s[:, :, 2] + imp.b * s[:, :, 1] + imp.stiffness * (s[:, :, 0] - anchor) - force) / imp.b
        return (
            0.5 * weights.velocity * np.sum(rows**2)
            + 0.5 * weights.jerk * np.sum(x[: 2 * N] ** 2)
            + zmp_cost(s, wrench, centre, weights)
        )

    x = np.random.default_rng(1).normal(size=problem.size[0])
    np.testing.assert_allclose(problem.H @ x + problem.g, numeric_gradient(cost, x), rtol=1e-6, atol=1e-7)
    e0, e1 = np.eye(len(x))[2], np.eye(len(x))[N + 5]
    np.testing.assert_allclose(
        problem.H[2, N + 5], cost(x + e0 + e1) - cost(x + e0) - cost(x + e1) + cost(x), atol=1e-7
    )


def test_the_leader_qp_with_the_wrench_as_variable_is_eq_30_on_a_rollout():
    weights = Weights(velocity=1.5, jerk=1e-2, zmp=0.7, wrench=0.05)
    imp = Impedance(stiffness=30.0)
    trajectory = ComTrajectory([[0.0, 0.0], [0.3, 0.1], [1.0, 0.0]], 4.0, start_time=0.2, origin=(0.01, -0.02))
    form = make_formulation(
        "leader", weights, impedance=imp, trajectory=trajectory, wrench_bounds=WrenchBox(force=20.0, torque=15.0)
    )
    wpg, problem, _, centre = standing(form, weights)
    assert problem.size[0] == 2 * N + 4 * N  # jerks and the wrench (f^x, f^y, n^x, n^y) of each sample
    reference = trajectory.sample(0.5 + T * np.arange(1, N + 1))

    def cost(x):
        s = rollout(x)
        fx, fy, nx, ny = x[2 * N :].reshape(4, N)
        wrench = np.stack([fx, fy, np.zeros(N), nx, ny, np.zeros(N)], axis=1)  # the measured f^x, f^y ignored
        e = reference - s
        rows = (imp.mass * e[:, :, 2] + imp.b * e[:, :, 1] + imp.stiffness * e[:, :, 0]) / imp.b
        return (
            0.5 * weights.velocity * np.sum(rows**2)
            + 0.5 * weights.jerk * np.sum(x[: 2 * N] ** 2)
            + zmp_cost(s, wrench, centre, weights)
            + 0.5 * weights.wrench * np.sum(x[2 * N :] ** 2)
        )

    x = np.random.default_rng(2).normal(size=problem.size[0])
    np.testing.assert_allclose(problem.H @ x + problem.g, numeric_gradient(cost, x), rtol=1e-6, atol=1e-7)
    # eq. (28): each wrench variable has its two-sided bound, torques at 15 N m
    rows = np.flatnonzero(np.abs(problem.C[:, 2 * N :]).sum(axis=1) > 0)
    wrench_rows = [r for r in rows if np.count_nonzero(problem.C[r]) == 1]
    assert len(wrench_rows) == 4 * N
    assert sorted(set(problem.upper[wrench_rows])) == [15.0, 20.0]


def test_zero_weight_is_the_wrench_term_off_and_the_critically_damped_shorthand_equals_explicit_gains():
    trajectory = ComTrajectory([[0.0, 0.0], [1.0, 0.0]], 10.0)
    qp = {}
    for delta in (0.0, 0.01):
        weights = Weights(wrench=delta)
        form = make_formulation("leader", weights, trajectory=trajectory, wrench_bounds=WrenchBox())
        qp[delta] = standing(form, weights)[1]
    extra = qp[0.01].H - qp[0.0].H
    np.testing.assert_allclose(extra[2 * N :, 2 * N :], 0.01 * np.eye(4 * N), atol=1e-12)
    np.testing.assert_allclose(extra[: 2 * N], 0.0, atol=1e-12)
    short = standing(make_formulation("follower", impedance=Impedance(50.0)), Weights())[1]
    explicit = standing(make_formulation("follower", impedance=Impedance(50.0, 2 * np.sqrt(50.0), 1.0)), Weights())[1]
    np.testing.assert_array_equal(short.H, explicit.H)
    np.testing.assert_array_equal(short.g, explicit.g)


def rate_leader(weights, torque=15.0):
    trajectory = ComTrajectory([[0.0, 0.0], [1.0, 0.0]], 4.0, start_time=0.2, origin=(0.01, -0.02))
    return make_formulation("leader", weights, trajectory=trajectory, wrench_bounds=WrenchBox(20.0, torque))


@pytest.mark.parametrize("torque", [15.0, 0.0])
def test_the_wrench_rate_residual_is_the_change_from_the_previous_wrench_sample_to_sample(torque):
    weights = Weights(wrench=0.01, wrench_rate=0.3)
    _, problem, data, _ = standing(rate_leader(weights, torque), weights)
    channels = 4 if torque else 2
    assert data.params.previous_wrench.stop - data.params.previous_wrench.start == channels
    # a fresh WPG has no plan: the previous wrench is the measured one (PUSH: f^x 12, f^y -5, no torque)
    previous = np.array([12.0, -5.0, 0.0, 0.0])[:channels]
    np.testing.assert_array_equal(data.p[data.params.previous_wrench], previous)
    J, r = WrenchRate(0.3).evaluate(data, data.p)
    x = np.random.default_rng(3).normal(size=problem.size[0])
    wrench = x[2 * N :].reshape(channels, N)
    by_hand = np.diff(np.hstack([previous[:, None], wrench]), axis=1)  # f_0 - f_prev, f_1 - f_0, ...
    np.testing.assert_allclose(J @ x - r, by_hand.reshape(-1), atol=1e-12)


def test_the_leader_qp_with_the_wrench_rate_is_eq_30_plus_the_rate_on_a_rollout():
    weights = Weights(velocity=1.5, jerk=1e-2, zmp=0.7, wrench=0.01, wrench_rate=0.4)
    form = rate_leader(weights)
    _, problem, _, centre = standing(form, weights)
    _, without, _, _ = standing(rate_leader(dataclasses.replace(weights, wrench_rate=0.0)), weights)
    reference = form.trajectory.sample(0.5 + T * np.arange(1, N + 1))
    imp = Impedance()

    def cost(x):
        s = rollout(x)
        f = x[2 * N :].reshape(4, N)
        wrench = np.stack([f[0], f[1], np.zeros(N), f[2], f[3], np.zeros(N)], axis=1)
        e = reference - s
        rows = (imp.mass * e[:, :, 2] + imp.b * e[:, :, 1] + imp.stiffness * e[:, :, 0]) / imp.b
        change = np.diff(np.hstack([np.array([[12.0], [-5.0], [0.0], [0.0]]), f]), axis=1)
        return (
            0.5 * weights.velocity * np.sum(rows**2)
            + 0.5 * weights.jerk * np.sum(x[: 2 * N] ** 2)
            + zmp_cost(s, wrench, centre, weights)
            + 0.5 * weights.wrench * np.sum(f**2)
            + 0.5 * weights.wrench_rate * np.sum(change**2)
        )

    x = np.random.default_rng(4).normal(size=problem.size[0])
    np.testing.assert_allclose(problem.H @ x + problem.g, numeric_gradient(cost, x), rtol=1e-6, atol=1e-7)
    # the rate's Hessian block: 0.4 D^T D per channel (D: first differences), nothing outside the wrench
    D = np.eye(N) - np.eye(N, k=-1)
    extra = problem.H - without.H
    np.testing.assert_allclose(extra[2 * N :, 2 * N :], 0.4 * np.kron(np.eye(4), D.T @ D), atol=1e-12)
    np.testing.assert_allclose(extra[: 2 * N], 0.0, atol=1e-12)


def largest_wrench_jump(weights, check=False):
    """The largest change [N, N m] of the applied wrench reference from one tick to the next over 4 s of walking
    (ideal plant: the plan's state and wrench realised exactly)."""
    wpg = WalkingPatternGenerator(WpgConfig(weights=weights), rate_leader(weights))
    state, jumps = np.zeros((2, 3)), [0.0]
    for i in range(40):
        previous = wpg.plan
        plan = wpg.tick(i * T, state, None if previous is None else previous.sample_wrench(i * T)[0])
        assert plan.solution.primal_residual <= 1e-6 and plan.solution.dual_residual <= 1e-6  # verified
        if check:  # the next tick's P holds what this plan asks over the period it plays
            _, data = wpg.build((i + 1) * T, plan.com_state((i + 1) * T), plan.wrench[0])
            np.testing.assert_array_equal(data.p[data.params.previous_wrench], plan.wrench_reference[0, [0, 1, 3, 4]])
        if previous is not None:
            jumps.append(np.abs(plan.wrench_reference[0] - previous.wrench_reference[0]).max())
        state = plan.com_state((i + 1) * T)
    assert wpg.relaxations == 0
    return max(jumps)


def test_with_the_wrench_rate_the_leader_is_solved_verified_and_its_wrench_changes_less():
    weights = Weights(jerk=10.0, wrench=0.01)
    free = largest_wrench_jump(weights)
    rated = largest_wrench_jump(dataclasses.replace(weights, wrench_rate=3.0), check=True)
    assert free > 1.0 and rated < 0.5 * free
    # off (weight 0) the term is gone: no previous-wrench block in P
    off = dataclasses.replace(weights, wrench_rate=0.0)
    on = dataclasses.replace(weights, wrench_rate=1.0)
    assert not rate_leader(off).weighs_wrench_rate and rate_leader(on).weighs_wrench_rate
    _, _, data, _ = standing(rate_leader(off), off)
    assert data.params.previous_wrench.stop == data.params.previous_wrench.start


def mass_spring_damper(times, force, imp):
    """Exact response x(t) of m x'' + b x' + k x = f from rest, f held between the times (zero-order hold)."""
    A = np.array([[0.0, 1.0, 0.0], [-imp.stiffness / imp.mass, -imp.b / imp.mass, 1.0 / imp.mass], [0, 0, 0]])
    x, out = np.zeros(3), [0.0]
    for i in range(1, len(times)):
        x[2] = force[i - 1]
        x = expm(A * (times[i] - times[i - 1])) @ x
        out.append(x[0])
    return np.array(out)


def test_the_follower_settles_at_f_over_k_along_the_mass_spring_damper_response():
    imp = Impedance(50.0)
    wpg = WalkingPatternGenerator(WpgConfig(), make_formulation("follower", impedance=imp))
    log = run_lipm(wpg, 12.0, wrench_at=lambda t: np.array([10.0 * min(max(t - 1.0, 0.0), 1.0), 0, 0, 0, 0, 0]))
    assert log.failures == 0 and wpg.relaxations == 0
    com, times = np.array(log.com), np.array(log.times)
    x = com[:, 0, 0] - com[0, 0, 0]
    assert x[-1] == pytest.approx(10.0 / 50.0, abs=1e-3)  # wpg03 settles at 0.200 m
    response = mass_spring_damper(times, np.array(log.wrench)[:, 0], imp)
    assert np.sqrt(np.mean((x - response) ** 2)) <= 0.10 * np.abs(response).max()


def leader_episode(wrench_bounds, weights):
    trajectory = ComTrajectory([[0.0, 0.0], [1.0, 0.0]], 10.0, start_time=1.0)
    form = make_formulation("leader", weights, trajectory=trajectory, wrench_bounds=wrench_bounds)
    wpg = WalkingPatternGenerator(WpgConfig(), form)
    # on the ideal plant the wrench reference is realised exactly
    log = run_lipm(wpg, 13.0, wrench_at=lambda t: np.zeros(6) if wpg.plan is None else wpg.plan.sample_wrench(t)[0])
    assert log.failures == 0 and wpg.relaxations == 0
    times, com = np.array(log.times), np.array(log.com)
    error = com[:, :, 0] - trajectory.sample(times)[:, :, 0]
    sway = np.sqrt(np.mean(error[times > 1.0, 1] ** 2))
    return np.hypot(*error[-1]), sway, np.array(log.wrench)


def test_the_leader_tracks_1_m_in_10_s_and_balances_with_the_wrench_instead_of_swaying():
    weights = Weights(jerk=10.0, wrench=1e-4)  # beta raised (section V)
    final, sway, _ = leader_episode(None, weights)
    final_w, sway_w, wrench = leader_episode(WrenchBox(20.0, 20.0), weights)
    assert final <= 0.02 and final_w <= 0.02
    assert sway_w <= 0.3 * sway  # the lateral sway drops by >= 70 %
    assert np.abs(wrench[:, [0, 1, 3, 4]]).max() <= 20.0 + 1e-6  # eq. (28)
    assert np.abs(wrench[:, [1, 3]]).max() > 1.0  # ... and the wrench is used


def test_the_follower_turns_leader_within_a_period_of_the_threshold_and_goes_back_0_2_m():
    config = WpgConfig()
    back = ComTrajectory([[0.0, 0.0], [-0.2, 0.0]], 10.0)
    bounds = WrenchBox(force=20.0, torque=0.0)  # Fig. 5: torques 0

    def leader(t, position):
        return make_formulation("leader", trajectory=back.moved(t, position), wrench_bounds=bounds)

    damping_only = make_formulation("follower", impedance=Impedance(stiffness=0.0, damping=60.0))
    wpg = WalkingPatternGenerator(config, damping_only)
    switch = ForceSwitch(25.0, leader)
    pull = lambda t: np.array([min(10.0 * t, 40.0), 0, 0, 0, 0, 0])  # noqa: E731 - crosses 25 N at 2.5 s
    plant, positions, continuity = LipmPlant(config.model, np.zeros((2, 3))), [], []
    for i in range(160):
        t = i * config.period
        # the partner pulls while the robot follows; then the leader's own wrench acts, realised exactly
        measured = pull(t) if switch.time is None else wpg.plan.sample_wrench(t)[0]
        previous = wpg.plan
        if switch.update(wpg, t, plant.state, measured):
            assert wpg.formulation.name == "leader" and wpg.formulation.wrench_bounds.torque == 0.0
            start = plant.state[:, 0].copy()
        plan = wpg.tick(t, plant.state, measured, (0, 0, 0))
        if previous is not None:
            continuity.append(np.abs(plan.sample(t)[0] - previous.sample(t)[0]).max())
        for _ in range(10):
            positions.append(plant.state[0, 0])
            plant.advance(plan.jerk[0], config.period / 10)
    assert 2.5 < switch.time <= 2.5 + config.period + 1e-9
    assert max(continuity) < 1e-9  # the planned CoM is continuous, across the switch too
    assert plant.state[0, 0] - start[0] == pytest.approx(-0.2, abs=0.02)
    assert max(positions) > 0.1  # it had followed the pull first


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Impedance(stiffness=-1.0), "impedance.stiffness must be a finite value >= 0, got -1.0"),
        (
            lambda: Impedance(stiffness=0.0, damping=0.0),
            "impedance: damping and stiffness are both zero; the CoM would not be held to anything "
            "(give impedance.damping > 0 or impedance.stiffness > 0)",
        ),
        (lambda: ComTrajectory([[0.0, 0.0]], 10.0), "trajectory.waypoints needs at least 2 points for a spline, got 1"),
        (
            lambda: ComTrajectory(np.array([[0.0, 0.0], [1.0, np.nan]]), 10.0),
            "trajectory.waypoints must be a list of finite [x, y] pairs [m], got [[0.0, 0.0], [1.0, nan]]",
        ),
        (
            lambda: ComTrajectory([[0.0, 0.0], [1.0]], 10.0),
            "trajectory.waypoints must be a list of finite [x, y] pairs [m], got [[0.0, 0.0], [1.0]]",
        ),
        (
            lambda: ComTrajectory([[0.0, 0.0], [1.0, 0.0]], 0.0),
            "trajectory.duration must be a finite duration > 0 [s], got 0.0",
        ),
        (
            lambda: WrenchBox(force=-5.0),
            "wrench_variable.force must be a finite bound >= 0 (-bound <= component <= bound), got -5.0",
        ),
        (
            lambda: make_formulation("leader"),
            "formulation 'leader' needs a trajectory (waypoints and duration) for its CoM reference",
        ),
    ],
)
def test_bad_collaboration_input_is_one_clear_error(make, message):
    with pytest.raises(ConfigError) as err:
        make()
    assert str(err.value) == message


def test_a_prescribed_vertical_force_at_or_above_m_g_is_refused_by_the_leader():
    form = make_formulation(
        "leader", trajectory=ComTrajectory([[0.0, 0.0], [1.0, 0.0]], 10.0), wrench_bounds=WrenchBox()
    )
    wpg = WalkingPatternGenerator(WpgConfig(), form)
    with pytest.raises(ModelError, match="must stay below m g"):
        wpg.tick(0.0, np.zeros((2, 3)), [0.0, 0.0, MODEL.weight, 0.0, 0.0, 0.0])
