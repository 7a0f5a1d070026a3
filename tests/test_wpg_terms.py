"""Cost terms: identities (zero weight == term off, unit weight -> H = J^T J) and the QP's gradient against
finite differences of the paper's objective computed from a rollout of the model, not from the terms."""

import numpy as np

from wpg.formulations import Weights, make_formulation
from wpg.gait import GaitTiming
from wpg.model import LipmModel, triple_integrator
from wpg.mpc import WalkingPatternGenerator, WpgConfig
from wpg.terms import ZmpCentring

STATE = np.array([[0.01, 0.05, 0.1], [-0.02, 0.1, -0.3]])
PUSH = np.array([40.0, 0, 0, 0, -10.0, 0])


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


def rollout(wpg, x):
    """CoM states (N, 2, 3) at the samples, by the triple integrator (eq. 8) from STATE."""
    N = wpg.config.horizon
    A, B = triple_integrator(wpg.config.period)
    jerk = x[: 2 * N].reshape(2, N)
    s, out = STATE.copy(), []
    for k in range(N):
        s = s @ A.T + jerk[:, k : k + 1] * B
        out.append(s)
    return np.array(out)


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
        s = rollout(wpg, x)
        positions = np.vstack([np.tile(STATE[:, 0], (w, 1)), s[:, :, 0]])  # history: standing at STATE
        mean_velocity = (positions[w:] - positions[:-w]) / (w * T)
        zmp = s[:, :, 0] - h * s[:, :, 2] + offset
        return 0.5 * (
            weights.velocity * np.sum(mean_velocity**2)
            + weights.jerk * np.sum(x[: 2 * N] ** 2)
            + weights.zmp * np.sum((zmp - centre) ** 2)
        )

    x = np.random.default_rng(0).normal(size=problem.size[0])
    eps = 1e-5
    numeric = np.array([(cost(x + eps * e) - cost(x - eps * e)) / (2 * eps) for e in np.eye(len(x))])
    np.testing.assert_allclose(problem.H @ x + problem.g, numeric, rtol=1e-6, atol=1e-6)
    # and the Hessian: the cost is quadratic, so its second differences are exact
    e0, e1 = np.eye(len(x))[0], np.eye(len(x))[N + 3]
    second = (cost(x + e0 + e1) - cost(x + e0) - cost(x + e1) + cost(x)) / 1.0
    np.testing.assert_allclose(problem.H[0, N + 3], second, atol=1e-8)
    assert make_formulation("standard", weights).key == wpg.formulation.key
