"""Early touch-down (issue 11): a swing sole that carries the robot before its planned landing ends the step.

The WPG (:meth:`wpg.mpc.WalkingPatternGenerator.touch_down`), the controller's detector
(:class:`wholebody.touchdown.TouchDownDetector`) and the closed loop on MuJoCo (the -x push from 3.2 s, whose robot
tipped back onto its swing foot 0.4 s before the planned landing and fell at 4.4 s).
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import sim.mujoco_plant
from sim.config import compose_run
from sim.loop import Loop
from sim.metrics import run_metrics
from sim.plant import make_plant
from wholebody.controller import ControllerOptions, WalkingController
from wholebody.errors import WholeBodyError
from wholebody.touchdown import TouchDownDetector
from wpg.errors import ConfigError, ModelError
from wpg.gait import Footprint, GaitTiming, Timeline, rotation
from wpg.mpc import WalkingPatternGenerator, WpgConfig

SCENE = Path(__file__).resolve().parents[1] / "models" / "hrp4like" / "scene.xml"
ADAPTIVE = WpgConfig(gait=GaitTiming(adapt=True))
COMMAND = (0.1, 0.0, 0.0)


def walk(config: WpgConfig, until: float) -> tuple[WalkingPatternGenerator, np.ndarray]:
    """Tick the WPG open loop (each tick from its own plan's state) up to ``until`` [s] (excluded): the WPG and its
    plan's CoM state at ``until``."""
    wpg, state = WalkingPatternGenerator(config), np.zeros((2, 3))
    T = config.period
    for k in range(round(until / T)):
        state = wpg.tick(k * T, state, None, COMMAND).com_state((k + 1) * T)
    return wpg, state


def inside(point: np.ndarray, foot: Footprint, half: np.ndarray) -> bool:
    return bool(np.all(np.abs(rotation(foot.yaw).T @ (point - foot.position)) <= half + 1e-7))


# ---- the WPG --------------------------------------------------------------------------------------------------
def test_a_touch_down_lands_the_step_in_the_air_now_and_the_plan_stands_on_the_measured_sole():
    """Step 1 (left) lifts off at 1.1 s and would land at 1.8 s; it touches down at 1.5 s, 4 cm short of its target
    and 1 cm inside: it lands at 1.5 s there, the next steps keep the base timing from then (double support to
    1.6 s, step 2 in the air 1.6-2.3 s), and the ZMP of the samples up to step 2's landing lies on that sole."""
    wpg, _ = walk(ADAPTIVE, 1.5)
    planned = next(s for s in wpg.plan.steps if s.index == 1)
    state = wpg.plan.com_state(1.8)  # the CoM got to the landing's state early (a push tipped it onto the foot)
    assert planned.side == "left" and (planned.liftoff_time, planned.landing_time) == pytest.approx((1.1, 1.8))
    measured = Footprint("left", planned.target.position + np.array([-0.04, -0.01]), planned.target.yaw)
    wpg.touch_down("left", measured, 1.5)
    assert wpg.steps_done == 2 and wpg.touch_downs == 1 and wpg.feet["left"] is measured
    assert isinstance(wpg.timeline, Timeline)
    assert wpg.timeline.landing_time(1) == pytest.approx(1.5)
    assert wpg.timeline.liftoff_time(2) == pytest.approx(1.6)
    assert wpg.timeline.landing_time(2) == pytest.approx(2.3)
    assert wpg.timeline.landing_time(3) == pytest.approx(3.1)
    landed = wpg.landed[-1]
    assert (landed.index, landed.side, landed.landing_time, landed.target) == (1, "left", 1.5, measured)
    plan = wpg.tick(1.5, state, None, COMMAND)
    assert plan.feet["left"] is measured and wpg.retimings == 0
    first = plan.steps[0]
    assert (first.index, first.side) == (2, "right")
    assert (first.liftoff_time, first.landing_time) == pytest.approx((1.6, 2.3))
    assert plan.foot("left", 2.0) == ("stance", measured) and len(plan.steps) == 1  # (step 3 lands at the end, 3.1 s)
    half = ADAPTIVE.feet.zmp_half_size
    zmps = plan.zmp_samples
    on_left = [k for k in range(len(zmps)) if 1.5 + 0.1 * (k + 1) <= 2.3 + 1e-9]  # (1.5, 2.3]
    assert len(on_left) == 8 and all(inside(zmps[k], measured, half) for k in on_left)
    assert not inside(zmps[0], plan.feet["right"], half)  # not the old stance sole's (0.17 m away)


def test_the_touch_down_is_refused_with_the_fixed_gait_a_wrong_side_or_no_step_in_the_air():
    fixed, _ = walk(WpgConfig(), 1.5)
    foot = Footprint("left", np.zeros(2))
    with pytest.raises(ConfigError) as error:
        fixed.touch_down("left", foot, 1.5)
    assert str(error.value) == (
        "touch_down needs the adaptive gait (wpg.gait.adapt=true): the fixed gait lands every step at its planned time"
    )
    wpg, _ = walk(ADAPTIVE, 1.5)
    timeline, steps = wpg.timeline, wpg.steps_done
    with pytest.raises(ConfigError) as error:
        wpg.touch_down("middle", foot, 1.5)
    assert str(error.value) == "unknown foot 'middle'; valid: ['left', 'right']"
    with pytest.raises(ConfigError) as error:
        wpg.touch_down("right", foot, 1.5)
    assert str(error.value) == "touch_down of the right foot got a footprint of the left foot"
    with pytest.raises(ModelError) as error:
        wpg.touch_down("right", Footprint("right", np.zeros(2)), 1.5)  # the left foot is in the air
    assert str(error.value) == "no right step in the air at 1.500 s to touch down"
    with pytest.raises(ModelError) as error:
        wpg.touch_down("left", foot, 1.8)  # the planned landing: the plan lands it itself
    assert str(error.value) == "no left step in the air at 1.800 s to touch down"
    grounded, _ = walk(ADAPTIVE, 1.1)  # step 1 lifts off at 1.1 s
    with pytest.raises(ModelError) as error:
        grounded.touch_down("left", foot, 1.1)
    assert str(error.value) == "no left step in the air at 1.100 s to touch down"
    assert wpg.timeline is timeline and wpg.steps_done == steps and wpg.touch_downs == 0  # nothing changed


# ---- the detector ---------------------------------------------------------------------------------------------
def feed(detector: TouchDownDetector, step: tuple[int, str], forces: list[float], early: bool = True) -> list[bool]:
    """The detector's answers to a sole's normal forces [N], one a control step (off the ground below 5 N, the
    controller's contact force)."""
    return [detector.update(step, f, f < 5.0, early) for f in forces]


def test_the_detector_fires_once_on_a_sole_that_takes_the_weight_after_leaving_the_ground():
    """Force profiles [N] measured on MuJoCo (a 5 ms control step): a sole still unloading after lift-off, one-step
    impact spikes and the nominal contact within the guard do not fire; a sole that took the weight 0.4 s early
    fires at its third loaded step, once."""
    detector = TouchDownDetector(load=115.0)
    lift_off = [190.9, 178.7, 172.3, 158.5, 154.0, 121.3, 94.5, 59.3, 19.3, 6.1]  # not armed: still on the ground
    assert not any(feed(detector, (6, "right"), lift_off))
    assert not any(feed(detector, (6, "right"), [0.1, 0.2, 311.3, -0.5, 0.3, 310.4, 0.7, 954.2, 0.3]))
    nominal = [142.8, 203.0, 138.6, 112.6, 98.0]  # 0.04 s before the landing: within the guard
    assert not any(feed(detector, (6, "right"), nominal, early=False))
    early = [-0.1, 637.1, 617.8, 693.1, 542.2, 508.2, 0.1, 443.4, 404.7, 344.6]
    assert feed(detector, (7, "left"), early) == [False, False, False, True, *[False] * 6]
    detector.reset()
    assert not any(feed(detector, (7, "left"), [637.1] * 5))  # not armed after a reset
    with pytest.raises(WholeBodyError) as error:
        TouchDownDetector(load=0.0)
    assert str(error.value) == "need load > 0 [N] and steps >= 1, got load 0, steps 3"


# ---- MuJoCo ---------------------------------------------------------------------------------------------------
def mujoco_walk(push_x: float, duration: float, touch_down: bool = True, monkeypatch=None):
    """walk_forward at 0.1 m/s, the push-recovery preset (gait=adaptive), a step push of ``push_x`` [N]
    along x at the CoM from 3.2 s, held: (the episode, its metrics.json). ``touch_down`` False: the controller
    without the detector (the code before it)."""
    push = f"{{point:com,force:[{push_x:g},0,0],torque:[0,0,0],start:3.2,ramp:0,end:null}}"
    run = compose_run(
        [
            "viz=none",
            "plant=mujoco",
            "scenario=walk_forward",
            f"scenario.duration={duration:g}",
            "scenario.command.velocity=[0.1,0.0,0.0]",
            f"scenario.wrenches=[{push}]" if push_x else "scenario.wrenches=[]",
            "gait=adaptive",
        ]
    )
    if not touch_down:
        monkeypatch.setattr(
            sim.mujoco_plant,
            "ControllerOptions",
            lambda **options: ControllerOptions(**{**options, "touch_down": False}),
        )
    plant = make_plant(run)
    assert plant.controller.options.touch_down is touch_down
    try:
        episode = Loop(plant, run.wpg, run.scenario).run()
    finally:
        plant.close()
    return episode, run_metrics(run, episode, "mujoco")


@pytest.mark.skipif(not SCENE.is_file(), reason="models/hrp4like/scene.xml not there yet")
def test_an_unpushed_adaptive_walk_has_no_touch_down_and_the_same_rows_as_without_the_detector(monkeypatch):
    """Every swing sole meets the ground ~0.04-0.07 s before its planned landing with up to ~240 N: within the
    guard, so the walk is the one the controller without the detector makes, row for row."""
    episode, metrics = mujoco_walk(0.0, 6.0)
    assert not metrics["fell"] and metrics["touch_downs"] == 0 and episode.wpg.touch_downs == 0
    assert metrics["retimings"] == 0 and metrics["steps"] == 7
    without, _ = mujoco_walk(0.0, 6.0, touch_down=False, monkeypatch=monkeypatch)
    for column in dataclasses.fields(episode.rows):
        value = getattr(episode.rows, column.name)
        if isinstance(value, np.ndarray) and column.name != "ik_ms":  # (the IK steps' wall times)
            assert np.array_equal(value, getattr(without.rows, column.name), equal_nan=True), column.name
    assert [s.landing_time for s in episode.wpg.landed] == [s.landing_time for s in without.wpg.landed]


@pytest.mark.skipif(not SCENE.is_file(), reason="models/hrp4like/scene.xml not there yet")
def test_a_sole_that_touches_down_early_lands_its_step_where_it_touched_down(monkeypatch):
    """80 N along +x from 3.2 s, held: the detector fires once (a swing sole carries the robot more than a period
    before its planned landing; on the soles without torsional friction and without the sole feedback, -75 N fired
    it twice). Each time the sole is where it was measured then, and the IK holds it there: its
    target from the next control step on is the footprint reported, up to the tick's first control step, where the
    WPG has landed that step on it (so a planned target reported, or a held one other than the measured, fails).
    (This tests what the detector does, not a survival it buys: with the swing's re-lift, wholebody.swing, no
    survival measured depends on it.)"""
    calls, fired, targets, sensed = [], [], [], [0.0]
    original = WalkingPatternGenerator.touch_down

    def recorded(self, side, footprint, t):
        calls.append((side, footprint.position.copy(), t))
        return original(self, side, footprint, t)

    detect, step, sense = (getattr(WalkingController, name) for name in ("_detect_touch_down", "step", "sense"))

    def detected(self, now):  # the control steps at whose end the detector fired: (time [s], side)
        before = set(self._touched)
        detect(self, now)
        fired.extend((now, side) for side in set(self._touched) - before)

    def stepped(self, i):  # each control step's IK sole targets (SIDES order), from its start time [s]
        q = step(self, i)
        targets.append((sensed[0], self._targets[1].position[:2].copy(), self._targets[2].position[:2].copy()))
        return q

    def sensing(self, readings, now):
        sensed[0] = now
        return sense(self, readings, now)

    monkeypatch.setattr(WalkingPatternGenerator, "touch_down", recorded)
    monkeypatch.setattr(WalkingController, "_detect_touch_down", detected)
    monkeypatch.setattr(WalkingController, "step", stepped)
    monkeypatch.setattr(WalkingController, "sense", sensing)
    episode, metrics = mujoco_walk(80.0, 11.2)
    assert not metrics["fell"], metrics["fall_cause"]
    assert metrics["duration_s"] == pytest.approx(11.2)
    assert metrics["touch_downs"] == episode.wpg.touch_downs == len(calls) == len(fired) == 1
    rows, period = episode.rows, episode.wpg.config.period
    for (side, position, t), (now, fired_side) in zip(calls, fired, strict=True):
        assert fired_side == side and t - period < now <= t + 1e-9  # reported at the next tick
        step = next(s for s in episode.wpg.landed if s.side == side and abs(s.landing_time - t) < 1e-9)
        assert np.array_equal(step.target.position, position)
        j = 0 if side == "left" else 1
        at = np.flatnonzero(np.abs(rows.t - now) < 1e-9)  # the true sole at the touch-down
        assert len(at) == 1 and np.linalg.norm(rows.feet[at[0], j, :2] - position) < 1e-3
        held = [soles[j] for start, *soles in targets if now - 1e-9 < start < t + 1e-9]
        assert len(held) == round((t - now) / 0.005) + 1  # each control step (5 ms) from the touch-down's to the tick's
        for sole in held:
            assert np.array_equal(sole, position)
