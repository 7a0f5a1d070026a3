"""Cost terms: identities (unit weight -> H = J^T J, zero weight == term off) and finite differences."""

import numpy as np

from wpg.formulations import Weights
from wpg.mpc import WalkingPatternGenerator, WpgConfig
from wpg.terms import ZmpCentring

STATE = np.array([[0.01, 0.05, 0.1], [-0.02, 0.1, -0.3]])


def tick_data(weights: Weights):
    wpg = WalkingPatternGenerator(WpgConfig(weights=weights))
    data, _, _ = wpg._build(0.5, STATE, np.array([40.0, 0, 0, 0, -10.0, 0]), np.array([0.1, 0.0, 0.0]))
    return wpg, data


def test_unit_weight_gives_jt_j():
    _, data = tick_data(Weights())
    term = ZmpCentring(1.0)
    J, r = term.residual(data)
    np.testing.assert_allclose(term.hessian(data), J.T @ J, atol=1e-14)
    np.testing.assert_allclose(term.gradient(data), -J.T @ r, atol=1e-14)


def test_zero_weight_is_the_term_off():
    wpg, data = tick_data(Weights(zmp=0.0))
    H0 = wpg._assemble(data).H
    wpg1, data1 = tick_data(Weights(zmp=1.0))
    H1 = wpg1._assemble(data1).H
    J, _ = ZmpCentring(1.0).residual(data1)
    np.testing.assert_allclose(H1 - H0, J.T @ J, atol=1e-12)


def test_gradient_matches_finite_differences_of_the_cost():
    wpg, data = tick_data(Weights())
    problem = wpg._assemble(data)
    rng = np.random.default_rng(0)
    x = rng.normal(size=problem.size[0])

    def cost(v):  # 1/2 sum_i w_i ||J_i v - r_i||^2, from the terms themselves
        return sum(
            0.5 * t.weight * np.sum((t.jacobian(data) @ v - t.target(data)) ** 2) for t in wpg.formulation.objectives
        )

    grad = problem.H @ x + problem.g
    eps = 1e-6
    numeric = np.array([(cost(x + eps * e) - cost(x - eps * e)) / (2 * eps) for e in np.eye(len(x))])
    np.testing.assert_allclose(grad, numeric, rtol=1e-6, atol=1e-7)
