"""wpg.model and wpg.preview against first principles (eq. 1-9)."""

import numpy as np
import pytest

from wpg.model import LipmModel, discrete_matrices, reduced_wrench
from wpg.preview import Preview

MODEL = LipmModel(mass=39.0, com_height=0.72, gravity=9.81)


def newton_euler_cop(model, com, acc, wrench):
    """CoP on z = 0 from eq. (1)-(3) with dL/dt = 0: feet force and moment about the origin."""
    g = np.array([0.0, 0.0, model.gravity])
    f_ext, n_ext = wrench[:3], wrench[3:]
    force = model.mass * (acc + g) - f_ext
    moment = model.mass * np.cross(com, acc + g) - n_ext - np.cross(com, f_ext)
    return np.array([-moment[1] / force[2], moment[0] / force[2]])


def test_zmp_equals_newton_euler_cop_for_random_states_and_wrenches():
    rng = np.random.default_rng(0)
    for _ in range(200):
        com = np.array([*rng.uniform(-1, 1, 2), MODEL.com_height])
        acc = np.array([*rng.uniform(-3, 3, 2), 0.0])
        wrench = np.concatenate(
            [rng.uniform(-200, 200, 2), [rng.uniform(-300, 0.9 * MODEL.weight)], rng.uniform(-50, 50, 3)]
        )
        state = np.array([[com[0], rng.normal(), acc[0]], [com[1], rng.normal(), acc[1]]])
        np.testing.assert_allclose(MODEL.zmp(state, wrench), newton_euler_cop(MODEL, com, acc, wrench), atol=1e-9)


def test_zmp_without_wrench_is_eq7():
    state = np.array([[0.3, 0.1, 1.5], [-0.2, 0.0, -0.7]])
    expected = state[:, 0] - MODEL.com_height / MODEL.gravity * state[:, 2]
    np.testing.assert_allclose(MODEL.zmp(state), expected, atol=1e-15)
    np.testing.assert_allclose(MODEL.zmp(state, np.zeros(6)), expected, atol=1e-15)


def test_steady_state_offsets_match_parameters():
    # PARAMETERS.md: at m = 39 kg, c^z = 0.78 m, g = 9.8: 150 N -> 0.306 m, 90 N m -> 0.235 m.
    model = LipmModel(39.0, 0.78, 9.8)
    assert model.zmp_offset([150, 0, 0, 0, 0, 0])[0] == pytest.approx(0.78 * 150 / (39 * 9.8))
    assert model.zmp_offset([150, 0, 0, 0, 0, 0])[0] == pytest.approx(0.306, abs=1e-3)
    assert model.zmp_offset([0, 0, 0, 0, 90, 0])[0] == pytest.approx(0.235, abs=1e-3)
    # f^z enters through (m g - f^z): a downward push of 60 N reduces the offset.
    assert model.zmp_offset([150, 0, -60, 0, 0, 0])[0] == pytest.approx(0.78 * 150 / (39 * 9.8 + 60))


def test_D_and_G_reproduce_eq6():
    rng = np.random.default_rng(1)
    state = rng.normal(size=(2, 3))
    wrench = np.array([30.0, -20.0, -80.0, 5.0, -12.0, 3.0])
    z = MODEL.D(wrench[2]) @ state.reshape(-1) + MODEL.G(wrench[2]) @ reduced_wrench(wrench)
    np.testing.assert_allclose(z, MODEL.zmp(state, wrench), atol=1e-14)


def test_condensed_preview_equals_step_by_step_rollout_with_time_varying_fz():
    rng = np.random.default_rng(2)
    N, T = 16, 0.1
    preview = Preview(T, N)
    A, B = discrete_matrices(T)
    x0 = rng.normal(size=(2, 3))
    jerk = rng.normal(size=(N, 2))
    wrench = rng.uniform(-40, 40, size=(N, 6))
    wrench[:, 2] = np.linspace(-100, 200, N)  # f^z varies over the horizon
    heights = 0.72 + 0.03 * np.sin(np.arange(N))  # and so does c^z
    state = x0.reshape(-1)
    rollout = []
    for k in range(N):
        state = A @ state + B @ jerk[k]
        fz, cz = wrench[k, 2], heights[k]
        rollout.append(MODEL.D(fz, cz) @ state + MODEL.G(fz, cz) @ reduced_wrench(wrench[k]))
    h = MODEL.zmp_height(wrench[:, 2], heights)[:, None]
    Ox, Ou = preview.pos_x - h * preview.acc_x, preview.pos_u - h * preview.acc_u  # eq. (9)'s ZMP rows
    offset = MODEL.zmp_offset(wrench, heights)
    condensed = np.stack([Ox @ x0[a] + Ou @ jerk[:, a] + offset[:, a] for a in (0, 1)], axis=1)
    np.testing.assert_allclose(condensed, np.array(rollout), atol=1e-10)
    # and the state rows of eq. (9)
    pos = np.stack([preview.pos_x @ x0[a] + preview.pos_u @ jerk[:, a] for a in (0, 1)], axis=1)
    np.testing.assert_allclose(pos[-1], state.reshape(2, 3)[:, 0], atol=1e-10)


def test_the_wpgs_zmp_rows_follow_a_rollout_with_heights_that_change_along_the_horizon():
    """The WPG's ZMP Jacobian and state map (built from the motion's, row-scaled by the heights) against eq. (6)
    on a step-by-step rollout: ``z_k = c_k - h_k c''_k`` with h_k from a f^z predicted to change (linear
    prediction of a measured f^z that moved), at every sample."""
    from wpg.mpc import WalkingPatternGenerator, WpgConfig

    wpg = WalkingPatternGenerator(WpgConfig(model=MODEL, prediction="linear"))
    state = np.array([[0.01, 0.1, 0.3], [-0.02, 0.05, -0.2]])
    wpg.tick(0.0, state, np.array([0.0, 0.0, -20.0, 0.0, 0.0, 0.0]))
    _, data = wpg.build(0.1, state, np.array([0.0, 0.0, -17.0, 0.0, 0.0, 0.0]))
    heights = data.zmp_height
    assert np.ptp(heights) > 0.1 * heights[0]  # f^z from -17 N up by 3 N a sample: h up 13 %
    J, S = data.kinematics.zmp
    layout, N = data.layout, data.layout.horizon
    jerk = np.random.default_rng(3).normal(size=(N, 2))
    X = np.zeros(layout.size)
    X[layout.jerk_axis(0)], X[layout.jerk_axis(1)] = jerk[:, 0], jerk[:, 1]  # the steps' columns at 0
    A, B = discrete_matrices(0.1)
    x, rollout = state.reshape(-1), []
    for k in range(N):
        x = A @ x + B @ jerk[k]
        c = x.reshape(2, 3)
        rollout.append(c[:, 0] - heights[k] * c[:, 2])
    np.testing.assert_allclose((J @ X + S @ state.reshape(-1)).reshape(2, N).T, np.array(rollout), atol=1e-12)
