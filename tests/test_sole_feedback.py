"""Sole feedback (issue 11): the measured pose of a stance sole that moved reaches the WPG each tick.

On MuJoCo a fast swing of the adaptive gait spins the stance sole and slides it on one corner; the WPG kept planning
its ZMP around the footprint where the sole was. The controller (``ControllerOptions.sole_feedback``, on with
``wpg.gait.adapt`` on MuJoCo) reports such a sole's measured pose to ``wpg.land`` and moves the IK's stance target to
it at a bounded speed (:mod:`wholebody.controller`).
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import sim.mujoco_plant
from sim.config import compose_run
from sim.loop import Loop
from sim.plant import make_plant
from wholebody.controller import (
    BLEND_RATE,
    BLEND_SPEED,
    SIDES,
    SOLE_MOVED,
    SOLE_TURNED,
    ControllerOptions,
)
from wpg.gait import Footprint
from wpg.mpc import WalkingPatternGenerator

SCENE = Path(__file__).resolve().parents[1] / "models" / "hrp4like" / "scene.xml"
pytestmark = pytest.mark.skipif(not SCENE.is_file(), reason="models/hrp4like/scene.xml not there yet")
ADAPTIVE = ["viz=none", "plant=mujoco", "scenario=walk_forward", "scenario.command.velocity=[0.1,0.0,0.0]"]


def moved(foot: Footprint, dx: float = 0.0, dyaw: float = 0.0) -> Footprint:
    return Footprint(foot.side, foot.position + np.array([dx, 0.0]), foot.yaw + dyaw)


class Standing:
    """The robot standing in MuJoCo at its stand pose, its controller following the first plans of a WPG that
    starts from ``feet`` (the true footprints, some moved: as if those soles had slid or turned since the WPG
    learnt of them)."""

    def __init__(self, gait: str = "adaptive") -> None:
        self.run = compose_run([*ADAPTIVE, f"gait={gait}"])
        self.plant = make_plant(self.run)
        self.controller = self.plant.controller
        self.dt = self.run.rates.control_dt
        self.restart()

    def restart(self) -> None:
        """From the stand pose again, the controller's memory (what it reported) forgotten."""
        start = self.plant.start()
        self.true, self.com = start.feet, start.com_state

    def follow(self, wpg: WalkingPatternGenerator, t: float):
        plan = wpg.tick(t, self.com, None, (0.1, 0.0, 0.0))
        times = t + self.dt * np.arange(round(self.run.wpg.period / self.dt))
        self.controller.follow(plan, times, t + self.run.wpg.period)
        return plan

    def close(self) -> None:
        self.plant.close()


@pytest.fixture
def standing():
    robot = Standing()
    yield robot
    robot.close()


def test_a_sole_moved_1_cm_or_turned_0_05_rad_is_reported_one_within_the_threshold_is_not(standing):
    """The WPG starts with the left footprint 1 cm off (then turned 0.05 rad; then 4 mm and 0.015 rad off, inside
    5 mm / 0.02 rad) and the right one true: at the next measure the left sole's measured pose, position and yaw,
    is reported (the true one), the right sole's is not; nor the left's again once the WPG knows it."""
    left = standing.true["left"]
    sid = standing.plant.world.site_id("left_sole")
    d = standing.plant.world.data
    true_yaw = math.atan2(d.site_xmat[sid][3], d.site_xmat[sid][0])
    for off in (moved(left, dx=0.01), moved(left, dyaw=0.05)):
        standing.restart()
        standing.follow(WalkingPatternGenerator(standing.run.wpg, feet={**standing.true, "left": off}), 0.0)
        feet = standing.plant.measure(0.1).moved
        assert set(feet) == {"left"}
        assert feet["left"].side == "left"
        assert np.allclose(feet["left"].position, d.site_xpos[sid][:2], atol=1e-12)
        assert feet["left"].yaw == pytest.approx(true_yaw, abs=1e-12)
        assert standing.plant.measure(0.2).moved == {}  # the same plan: the WPG knows the reported pose now
    inside = moved(left, dx=0.8 * SOLE_MOVED, dyaw=0.75 * SOLE_TURNED)
    standing.restart()
    standing.follow(WalkingPatternGenerator(standing.run.wpg, feet={**standing.true, "left": inside}), 0.0)
    assert standing.plant.measure(0.1).moved == {}


def test_a_sole_that_lifts_off_within_a_period_is_not_reported(standing):
    """Both footprints 1 cm off; at 0.2 s the first step's foot lifts off at 0.3 s, within a period: only the
    other one is reported (the next plan has the lifting sole in the air, its swing would start from the report)."""
    off = {side: moved(foot, dx=0.01) for side, foot in standing.true.items()}
    plan = standing.follow(WalkingPatternGenerator(standing.run.wpg, feet=off), 0.0)
    first = plan.steps[0]
    assert first.liftoff_time == pytest.approx(0.3)
    assert set(standing.plant.measure(0.1).moved) == {"left", "right"}
    standing.restart()
    standing.follow(WalkingPatternGenerator(standing.run.wpg, feet=off), 0.0)
    assert set(standing.plant.measure(0.2).moved) == set(SIDES) - {first.side}


def test_the_fixed_gait_reports_nothing_extra():
    """gait=fixed: no sole feedback; a footprint 2 cm and 0.1 rad off is not reported (only landings are)."""
    robot = Standing("fixed")
    try:
        assert not robot.controller.options.sole_feedback
        off = {side: moved(foot, dx=0.02, dyaw=0.1) for side, foot in robot.true.items()}
        robot.follow(WalkingPatternGenerator(robot.run.wpg, feet=off), 0.0)
        assert robot.plant.measure(0.1).moved == {}
    finally:
        robot.close()


def test_the_ik_target_of_a_reported_stance_sole_moves_to_it_at_the_blend_speed(standing):
    """The left footprint 1 cm off and turned 0.075 rad: the IK's target holds it there for the first period; the
    plan after the report has the true pose, and the target moves to it linearly, 0.2 m/s and 1 rad/s at most
    (the slower of the two sets the time: 0.075 s for the turn, the distance alone would take 0.05 s), and then
    stays; the right sole's target does not move."""
    left = standing.true["left"]
    wpg = WalkingPatternGenerator(standing.run.wpg, feet={**standing.true, "left": moved(left, 0.01, 0.075)})
    standing.follow(wpg, 0.0)
    _, soles, yaws, _ = standing.controller._period  # the period's IK sole targets (n, 2, 3) and yaws (n, 2)
    old = soles[-1, 0, :2].copy(), yaws[-1][0]
    assert np.allclose(old[0], left.position + [0.01, 0.0]) and old[1] == pytest.approx(left.yaw + 0.075)
    reported = standing.plant.measure(0.1).moved["left"]
    wpg.land("left", reported)
    standing.follow(wpg, 0.1)
    _, soles, yaws, _ = standing.controller._period
    yaws = np.array(yaws)
    distance = math.hypot(*(reported.position - old[0]))
    duration = max(distance / BLEND_SPEED, abs(reported.yaw - old[1]) / BLEND_RATE)
    assert duration == pytest.approx(0.075, rel=0.02)
    for i in range(len(soles)):
        left_share = max(0.0, 1.0 - (i + 1) * standing.dt / duration)
        assert np.allclose(soles[i, 0, :2], reported.position + left_share * (old[0] - reported.position), atol=1e-12)
        assert yaws[i, 0] == pytest.approx(reported.yaw + left_share * (old[1] - reported.yaw), abs=1e-12)
    steps = np.diff(np.vstack([old[0], soles[:, 0, :2]]), axis=0)
    assert np.linalg.norm(steps, axis=1).max() <= BLEND_SPEED * standing.dt + 1e-12
    assert np.abs(np.diff(np.append(old[1], yaws[:, 0]))).max() <= BLEND_RATE * standing.dt + 1e-12
    assert np.array_equal(soles[-1, 0, :2], reported.position)
    assert np.all(soles[:, 1, :2] == standing.true["right"].position)


# ---- closed loop on MuJoCo -------------------------------------------------------------------------------------
def episode(push: tuple[float, float] | None, duration: float, monkeypatch, feedback: bool = True):
    """walk_forward at 0.1 m/s, gait=adaptive, a step push (fx [N], start [s]) at the CoM held on, or none: (the
    episode, [(tick time, the WPG's footprints at its start)]). ``feedback`` False: the controller without sole
    feedback (the code before it)."""
    wrenches = "scenario.wrenches=[]"
    if push is not None:
        wrenches = f"scenario.wrenches=[{{point:com,force:[{push[0]:g},0,0],torque:[0,0,0],start:{push[1]},ramp:0}}]"
    run = compose_run([*ADAPTIVE, "gait=adaptive", f"scenario.duration={duration:g}", wrenches])
    if not feedback:
        monkeypatch.setattr(
            sim.mujoco_plant,
            "ControllerOptions",
            lambda **options: ControllerOptions(**{**options, "sole_feedback": False}),
        )
    known = []
    original = WalkingPatternGenerator.tick

    def tick(self, t, *args, **kwargs):
        known.append((t, dict(self.feet), self.plan))
        return original(self, t, *args, **kwargs)

    plant = make_plant(run)
    assert plant.controller.options.sole_feedback is feedback
    try:
        with monkeypatch.context() as patch:
            patch.setattr(WalkingPatternGenerator, "tick", tick)
            result = Loop(plant, run.wpg, run.scenario).run()
    finally:
        plant.close()
    return result, known


def deviations(result, known) -> np.ndarray:
    """(position [m], yaw [rad]) offsets of each sole that the controller's plan at the measure at t has on the
    ground at t and t + T, not landing since t - T: its true pose at t against the footprint the WPG knows at the
    start of the tick at t (the measure's report goes to wpg.land before it)."""
    rows, out = result.rows, []
    for t, feet, plan in known:
        i = np.flatnonzero(np.abs(rows.t - t) < 1e-9)
        if plan is None or len(i) == 0:
            continue
        for j, side in enumerate(SIDES):
            on_ground = plan.foot(side, t)[0] == plan.foot(side, t + plan.period)[0] == "stance"
            landing = any(s.side == side and t - plan.period < s.landing_time <= t + 1e-9 for s in plan.steps)
            if not on_ground or landing:
                continue
            x, y, yaw = rows.feet[i[0], j]
            foot = feet[side]
            offset = math.hypot(x - foot.position[0], y - foot.position[1])
            out.append((offset, abs(math.remainder(yaw - foot.yaw, math.tau))))
    return np.array(out)


def test_after_a_push_the_wpg_knows_every_stance_sole_within_the_threshold(monkeypatch):
    """-x 90 N from 2.0 s (the worst -x onset of the preset by the scan, which falls at 4.6 s without sole feedback):
    the swings spin and slide the stance soles, and at every tick the WPG's footprint of each sole on the ground is
    within 5 mm / 0.02 rad of its true pose at the measure; the walk survives. Without the feedback the WPG's
    footprints are 4 cm and 0.38 rad off a second before the robot falls (5.5 cm as it falls)."""
    result, known = episode((-90.0, 2.0), 10.0, monkeypatch)
    assert not result.outcome.fell, result.outcome.fall_cause
    offsets = deviations(result, known)
    assert len(offsets) > 80
    assert offsets[:, 0].max() <= SOLE_MOVED and offsets[:, 1].max() <= SOLE_TURNED
    before, known_before = episode((-90.0, 2.0), 10.0, monkeypatch, feedback=False)
    assert before.outcome.fell and before.outcome.fall_time == pytest.approx(4.6)
    offsets = deviations(before, [k for k in known_before if k[0] <= before.outcome.fall_time - 1.0])
    assert offsets[:, 0].max() > 0.035 and offsets[:, 1].max() > 0.3


def test_an_unpushed_adaptive_walk_reports_no_stance_sole_and_keeps_its_rows(monkeypatch):
    """No push: every stance sole stays within 0.3 mm and 0.004 rad of its footprint (far inside the threshold), so
    nothing more is reported and the walk is the one without sole feedback, row for row."""
    result, known = episode(None, 6.0, monkeypatch)
    offsets = deviations(result, known)
    assert not result.outcome.fell and offsets[:, 0].max() < 3e-4 and offsets[:, 1].max() < 4e-3
    without, _ = episode(None, 6.0, monkeypatch, feedback=False)
    for column in dataclasses.fields(result.rows):
        value = getattr(result.rows, column.name)
        if isinstance(value, np.ndarray) and column.name != "ik_ms":  # (the IK steps' wall times)
            assert np.array_equal(value, getattr(without.rows, column.name), equal_nan=True), column.name
