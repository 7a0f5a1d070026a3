"""Late re-targets on MuJoCo: a swing target moved 10 cm with 0.2 s left must not make the legs drag the soles.

The case (walk_forward at 0.1 m/s, adaptive gait, 35 N held along +y from 3.2 s): the plan moves the left foot's
landing 10 cm outwards 0.2 s before its touch-down at 3.4 s. Unbounded, that correction asks ~0.9 m/s of the sole;
the foot lagged, landed 5.5 cm short, the leg kept pulling it towards the target, and the right (stance) sole slid
9.2 cm, the left one 7.3 cm after its landing (measured before the bound, ``wholebody.swing.RetargetedSwing``).
"""

from pathlib import Path

import numpy as np
import pytest

from sim.config import compose_run
from sim.loop import Loop
from sim.plant import make_plant

SCENE = Path(__file__).resolve().parents[1] / "models" / "hrp4like" / "scene.xml"


def stance_slides(episode) -> list[tuple[str, float, float]]:
    """(side, landing time [s], slide [m]) of each step the walk made: the largest horizontal distance of the true
    sole, from its landing to its next lift-off (or the episode's end), from where it was at its landing."""
    rows, steps = episode.rows, sorted(episode.wpg.landed, key=lambda s: s.index)
    slides = []
    for k, step in enumerate(steps):
        after = next((s for s in steps[k + 1 :] if s.side == step.side), None)
        end = after.liftoff_time if after is not None else rows.t[-1]
        inside = (rows.t >= step.landing_time) & (rows.t <= end)
        sole = rows.feet[inside, 0 if step.side == "left" else 1, :2]
        slides.append((step.side, round(step.landing_time, 6), float(np.linalg.norm(sole - sole[0], axis=1).max())))
    return slides


@pytest.mark.skipif(not SCENE.is_file(), reason="models/hrp4like/scene.xml not there yet")
def test_a_late_retarget_does_not_drag_the_soles_over_the_floor():
    """The stances under and after the late re-target (right from 2.6 s, left from 3.4 s, up to their next lift-offs)
    slide < 5 mm (0.2 mm measured; 9.2 and 7.3 cm unbounded); the three before the push < 1 mm."""
    push = "{point:com,force:[0,35,0],torque:[0,0,0],start:3.2,ramp:0,end:null}"
    run = compose_run(
        [
            "viz=none",
            "plant=mujoco",
            "scenario=walk_forward",
            "scenario.duration=4.3",
            "scenario.command.velocity=[0.1,0.0,0.0]",
            f"scenario.wrenches=[{push}]",
            "wpg.gait.adapt=true",
        ]
    )
    plant = make_plant(run)
    try:
        episode = Loop(plant, run.wpg, run.scenario).run()
    finally:
        plant.close()
    assert not episode.outcome.fell, episode.outcome.fall_cause
    slides = stance_slides(episode)
    before = [s for side, t, s in slides if t < 2.7]
    late = [(side, t, s) for side, t, s in slides if 2.6 <= t <= 3.4]
    assert len(before) == 3 and max(before) < 1e-3, slides
    assert [(side, t) for side, t, _ in late] == [("right", 2.6), ("left", 3.4)], slides
    assert max(s for _, _, s in late) < 0.005, slides
