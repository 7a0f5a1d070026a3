"""The loop on the ideal LIPM plant: closed-loop invariants (Fig. 1a lean), baseline excursion, and policies."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sim.config import compose_run
from sim.lipm_plant import LipmPlantAdapter
from sim.loop import Loop
from sim.metrics import distance_outside, run_metrics, support_polygon
from sim.plant import make_plant

SOLE = np.array([0.112, 0.065])


def episode(*overrides: str):
    run = compose_run(["plant=lipm", *overrides])
    ep = Loop(make_plant(run), run.wpg, run.scenario).run()
    metrics = run_metrics(run, ep, "lipm")
    return run, ep, metrics


@pytest.fixture(scope="module")
def fig1a():
    # The ideal plant has no legs: give it a long reach. With the HRP-4-like leg's (reach_x 0.30 m), a 0.28 m
    # lean leaves 2 cm of step and the walk slows to -0.083 m/s, as it must.
    return episode("scenario=fig1a", "scenario.duration=12", "wpg.feet.reach_x=0.4")


@pytest.fixture(scope="module")
def fig1a_baseline():
    return episode("scenario=fig1a_baseline", "scenario.duration=12")


def test_fig1a_lean_matches_the_model(fig1a):
    run, ep, m = fig1a
    model = run.wpg.model
    f = run.scenario.wrenches.events[0].force
    expected = -model.com_height * f[0] / (model.mass * model.gravity - f[2])  # -0.282 m: CoM behind the ZMP
    assert m["com_zmp_offset_m"][0] == pytest.approx(expected, rel=0.03)
    assert abs(m["com_zmp_offset_m"][1]) < 0.01
    assert not m["fell"]
    assert m["mean_com_velocity"][0] == pytest.approx(-0.1, rel=0.1)
    # The true ZMP never leaves the support: the sample at lift-off is on the stance sole, and the
    # security margins (2 cm) absorb the error of the constant wrench prediction while the push ramps in.
    assert m["max_zmp_violation_m"] < 1e-6


def test_fig1a_baseline_zmp_leaves_the_support(fig1a_baseline, fig1a):
    _, _, m = fig1a_baseline
    # The baseline centres the ZMP of its wrench-free model, so the true ZMP sits c^z f / (m g) = 0.282 m
    # ahead of it, i.e. 0.282 - 0.112 (sole half-length) = 0.170 m beyond the toe: the ideal plant follows
    # anyway (it cannot fall), and the excursion is what a real robot could not do.
    assert 0.15 < m["max_zmp_violation_m"] < 0.2
    assert m["max_zmp_violation_m"] > 3 * fig1a[2]["max_zmp_violation_m"]
    assert not m["fell"]


def test_baseline_wpg_sees_no_wrench(fig1a_baseline):
    _, ep, _ = fig1a_baseline
    assert np.all(ep.wpg.plan.wrench == 0.0)
    assert ep.rows.wrench[-1, 0] == pytest.approx(150.0)


def test_rows_are_continuous_in_time(fig1a):
    run, ep, _ = fig1a
    dt = np.diff(ep.rows.t)
    assert len(ep.rows) == round(12 / run.rates.control_dt)
    assert np.allclose(dt, run.rates.control_dt)


class _Interrupting(LipmPlantAdapter):
    def run(self, plan, t0, t1):
        if t0 >= 0.5:
            raise KeyboardInterrupt
        return super().run(plan, t0, t1)


class _Falling(LipmPlantAdapter):
    def fall_cause(self):
        return "test fall" if self.plant.state[0, 0] > 0.05 else None


def test_ctrl_c_ends_the_episode_cleanly():
    run = compose_run(["plant=lipm", "scenario=walk_forward"])
    ep = Loop(_Interrupting(run), run.wpg, run.scenario).run()
    assert ep.outcome.interrupted and not ep.outcome.fell
    assert ep.outcome.duration == pytest.approx(0.5) and ep.rows.t[-1] < 0.5


def test_fall_ends_the_episode():
    run = compose_run(["plant=lipm", "scenario=walk_forward"])
    ep = Loop(_Falling(run), run.wpg, run.scenario).run()
    assert ep.outcome.fell and ep.outcome.fall_cause == "test fall"
    assert 0.0 < ep.outcome.fall_time < 5.0 and ep.outcome.duration == pytest.approx(ep.outcome.fall_time)


def test_qp_failure_keeps_the_previous_plan(monkeypatch):
    from wpg.errors import QpError
    from wpg.mpc import WalkingPatternGenerator

    run = compose_run(["plant=lipm", "scenario=walk_forward", "scenario.duration=3"])
    tick = WalkingPatternGenerator.tick

    def failing(self, t, *args, **kwargs):
        if 1.0 <= t < 1.25:
            raise QpError("test")
        return tick(self, t, *args, **kwargs)

    monkeypatch.setattr(WalkingPatternGenerator, "tick", failing)
    ep = Loop(make_plant(run), run.wpg, run.scenario).run()
    assert ep.outcome.qp_failures == 3 and not ep.outcome.fell and ep.outcome.duration == pytest.approx(3.0)


def test_interrupted_run_still_writes_metrics(tmp_path, monkeypatch):
    import sim.plant
    from sim.app import run_episode

    run = compose_run(["plant=lipm", "scenario=walk_forward", "viz=none"])
    monkeypatch.setattr(sim.plant, "make_plant", lambda r: _Interrupting(r))
    run_episode(run, tmp_path)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["interrupted"] and metrics["duration_s"] == pytest.approx(0.5)


def test_support_polygon_and_distance():
    feet = np.array([[0.0, 0.09, 0.0], [0.0, -0.09, 0.0]])
    both = support_polygon(feet, np.array([True, True]), SOLE)
    left = support_polygon(feet, np.array([True, False]), SOLE)
    assert distance_outside(np.array([0.0, 0.0]), both) == 0.0
    assert distance_outside(np.array([0.0, 0.0]), left) == pytest.approx(0.09 - 0.065)
    assert distance_outside(np.array([0.2, 0.09]), left) == pytest.approx(0.2 - 0.112)
    assert distance_outside(np.array([0.0, 0.0]), support_polygon(feet, np.array([False, False]), SOLE)) == np.inf


def test_lipm_refuses_hand_wrenches():
    from sim.errors import SimError

    run = compose_run(["plant=lipm", "scenario.wrenches=[{point:left_hand,force:[0,10,0]}]"])
    with pytest.raises(SimError, match="valid wrench points for it: com"):
        make_plant(run)


def test_make_plant_builds_the_named_plant():
    for name in ("lipm", "mujoco"):
        plant = make_plant(compose_run([f"plant={name}"]))
        assert (
            plant.name == name and type(plant).__name__ == {"lipm": "LipmPlantAdapter", "mujoco": "MujocoPlant"}[name]
        )
        plant.close()
