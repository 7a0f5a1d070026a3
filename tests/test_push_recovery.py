"""Push recovery in closed loop: the adaptive gait (``wpg.gait.adapt``) on both plants, its counts in metrics.json."""

from pathlib import Path

import numpy as np
import pytest

from sim.config import compose_run
from sim.loop import Loop
from sim.metrics import run_metrics
from sim.plant import make_plant

SCENE = Path(__file__).resolve().parents[1] / "models" / "hrp4like" / "scene.xml"


def walk(plant: str, adapt: bool, push_y: float = 0.0, onset: float = 2.0, duration: float = 6.0):
    """walk_forward at 0.1 m/s on ``plant``, a step push of ``push_y`` [N] along +y at the CoM from ``onset`` [s]
    on, held: (the episode, its metrics.json dictionary)."""
    push = f"{{point:com,force:[0,{push_y:g},0],torque:[0,0,0],start:{onset:g},ramp:0,end:null}}"
    run = compose_run(
        [
            "viz=none",
            f"plant={plant}",
            "scenario=walk_forward",
            f"scenario.duration={duration:g}",
            "scenario.command.velocity=[0.1,0.0,0.0]",
            f"scenario.wrenches=[{push}]" if push_y else "scenario.wrenches=[]",
            f"wpg.gait.adapt={str(adapt).lower()}",
        ]
    )
    plant_ = make_plant(run)
    try:
        episode = Loop(plant_, run.wpg, run.scenario).run()
    finally:
        plant_.close()
    return episode, run_metrics(run, episode, plant)


def nominal_landings(episode) -> tuple[list, list]:
    """The landing times [s] of the steps the walk made, and the fixed gait's landing times of the same steps."""
    gait = episode.wpg.config.gait
    return [s.landing_time for s in episode.wpg.landed], [gait.landing_time(s.index) for s in episode.wpg.landed]


def test_metrics_count_the_ticks_without_a_viable_plan_and_the_retimings():
    """Ideal plant, 40 N held along +y from 2.0 s (the fixed gait's worst phases fall from ~23 N): the adaptive gait
    re-times and survives, metrics.json has the WPG's counts; the fixed gait reports both keys as 0."""
    episode, metrics = walk("lipm", True, push_y=40.0)
    assert not metrics["fell"]
    assert metrics["retimings"] == episode.wpg.retimings > 0
    assert metrics["nonviable"] == episode.wpg.nonviable
    actual, nominal = nominal_landings(episode)
    assert actual != nominal  # the steps did land at other times
    episode, metrics = walk("lipm", False, push_y=40.0)
    assert metrics["retimings"] == metrics["nonviable"] == 0
    assert isinstance(metrics["retimings"], int) and isinstance(metrics["nonviable"], int)


@pytest.mark.skipif(not SCENE.is_file(), reason="models/hrp4like/scene.xml not there yet")
def test_the_adaptive_gait_keeps_the_nominal_timing_on_a_walk_without_pushes_on_mujoco():
    episode, metrics = walk("mujoco", True)
    assert not metrics["fell"]
    assert metrics["retimings"] == metrics["nonviable"] == 0
    actual, nominal = nominal_landings(episode)
    assert len(actual) == 7 and np.array_equal(actual, nominal)


@pytest.mark.skipif(not SCENE.is_file(), reason="models/hrp4like/scene.xml not there yet")
def test_on_mujoco_the_adaptive_gait_survives_a_lateral_push_that_fells_the_fixed_gait():
    """+y (towards the stance foot), 35 N from 2.0 s, held: the fixed gait falls, the adaptive one re-times its
    steps (the whole-body layer follows the re-timed swings) and walks on to 6 s."""
    fixed, fixed_metrics = walk("mujoco", False, push_y=35.0)
    assert fixed_metrics["fell"]
    adaptive, metrics = walk("mujoco", True, push_y=35.0)
    assert not metrics["fell"], metrics["fall_cause"]
    assert metrics["duration_s"] == 6.0
    assert metrics["retimings"] > 0


def test_the_walking_map_reports_thresholds_over_the_gait_phase(tmp_path, capsys):
    """``map --onsets 2 --adapt`` on the ideal plant: step pushes held from 2.0 and 2.8 s while walking; each cell's
    worst <= median <= best, the per-onset thresholds listed, the summary over the directions."""
    import csv
    import json

    from sim import sweep

    args = ["--plant", "lipm", "--directions", "2", "--duration", "3", "--tolerance", "40", "--high", "160"]
    sweep.main(["map", *args, "--onsets", "2", "--adapt", "--launcher", "serial", "--out", str(tmp_path)])
    report = json.loads(capsys.readouterr().out)
    assert report["onsets"] == [2.0, 2.8] and report["adapt"]
    with open(tmp_path / "tolerance_map.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4
    for r in rows:
        per_onset = [float(x.split(":")[1]) for x in r["per_onset_n"].split()]
        assert len(per_onset) == 2 and float(r["largest_force_n"]) == min(per_onset)
        assert float(r["largest_force_n"]) <= float(r["median_force_n"]) <= float(r["best_force_n"]) == max(per_onset)
    summary = report["summary"]["standard/com"]
    assert summary["min_n"] <= summary["median"]["min_n"] <= summary["best"]["min_n"]


def test_the_fuzz_pushes_after_the_walk_is_established_and_records_the_phase(tmp_path, capsys):
    import csv
    import json

    from sim import sweep

    args = ["--plant", "lipm", "--episodes", "4", "--duration", "5", "--seed", "3", "--after", "2", "--adapt"]
    sweep.main(["fuzz", *args, "--launcher", "serial", "--out", str(tmp_path)])
    report = json.loads(capsys.readouterr().out)
    with open(tmp_path / "fuzz.csv") as f:
        rows = list(csv.DictReader(f))
    assert report["after_s"] == 2.0 and report["adapt"] and report["crashes"] == 0
    for r in rows:
        start, phase = float(r["start_s"]), float(r["onset_phase"])
        assert 2.0 <= start <= 2.5 and 0.0 <= phase < 1.0
        assert phase == pytest.approx(((start - 0.3) % 1.6) / 1.6)
    band = [r for r in rows if 15.0 <= float(r["force_n"]) < 45.0]
    assert report["band_episodes"] == len(band)
    assert report["band_falls"] == sum(r["fell"] == "True" for r in band)


@pytest.mark.skipif(not SCENE.is_file(), reason="models/hrp4like/scene.xml not there yet")
def test_on_mujoco_a_swing_retimed_in_the_air_stays_continuous(monkeypatch):
    """45 N along +y from 2.0 s, adaptive gait: the right foot, in the air since 1.9 s, gets an earlier landing;
    from lift-off to the new landing its commanded sole's velocity changes by < 0.2 m/s per 5 ms control step
    (second difference < 1 mm), and it is down at the new landing; a swing kept on its lift-off timing jumps
    several cm onto the target there (9 cm measured)."""
    from wholebody import controller, swing

    retimed, soles = [], []
    retime, follow = swing.RetargetedSwing.retime, controller.WalkingController.follow

    def counting_retime(self, t_from, t_touch):
        if abs(t_touch - self.t_touch) > 1e-9:
            retimed.append((t_from, self.t_touch, t_touch))
        retime(self, t_from, t_touch)

    def recording_follow(self, plan, times, end):
        out = follow(self, plan, times, end)
        soles.append((times.copy(), self._period[1].copy()))
        return out

    monkeypatch.setattr(swing.RetargetedSwing, "retime", counting_retime)
    monkeypatch.setattr(controller.WalkingController, "follow", recording_follow)
    walk("mujoco", True, push_y=45.0, duration=3.0)
    assert any(t_from < t_new < t_old for t_from, t_old, t_new in retimed)  # a swing shortened in flight
    times = np.concatenate([t for t, _ in soles])
    path = np.concatenate([p for _, p in soles])
    landing = next(r for r in retimed if r[0] < r[2] < r[1])[2]
    for _, t_old, t_new in retimed:  # the same swing re-timed again: (2.0 s, 2.6 -> 2.5 s), (2.2 s, 2.5 -> 2.4 s)
        landing = t_new if abs(t_old - landing) < 1e-9 else landing
    window = (times >= 1.9) & (times <= landing + 1e-9)  # the right sole from lift-off to the new landing
    sole = path[window, 1]
    change = np.linalg.norm(np.diff(sole, 2, axis=0), axis=1)  # velocity change per step x 5 ms
    assert change.max() < 1e-3, change.max()
    assert path[window, 1][-1, 2] == pytest.approx(path[window, 1][0, 2], abs=1e-12)  # down at the new landing


@pytest.fixture
def push_recovery(monkeypatch):
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import push_recovery

    return push_recovery


def fake_episodes(monkeypatch, push_recovery, fall_after):
    """MuJoCo episodes replaced: ``fall_after(force)`` is the fall's time past the onset [s] (None: survived, "error":
    an error); returns the list of the episodes run, (force, after, overrides)."""
    runs = []

    def fake(case, force, direction, onset, after, overrides=()):
        runs.append((force, after, overrides))
        fall = fall_after(force)
        error = "qp failed" if fall == "error" else None
        return {
            "fell": fall is not None and not error,
            "fall_time_s": None if fall is None or error else onset + fall,
            "fall_cause": "trunk tilt",
            "error": error,
        }

    monkeypatch.setattr(push_recovery, "mujoco_episode", fake)
    return runs


def test_the_mujoco_benchmark_bisects_every_survival_window_on_shared_episodes(monkeypatch, push_recovery):
    """benchmarks/push_recovery.py's windows: a fake plant falls 1 s past the onset from 80 N and 5 s past it from
    50 N: the 4 s window's threshold is 75 N, the 8 s one's 45 N (bisection to 5 N in [0, 160]); each force is run
    once, to the longest window; the falls named are the smallest found within each window."""
    runs = fake_episodes(monkeypatch, push_recovery, lambda f: 1.0 if f >= 80.0 else 5.0 if f >= 50.0 else None)
    found = push_recovery.mujoco_thresholds("adaptive", "+y", 2.0, 5.0, (4.0, 8.0), ("plant.state_feedback=0.3",))
    assert found == {
        "4": {"bisection": (75.0, {"force_n": 80.0, "cause": "trunk tilt", "time_s": 3.0})},
        "8": {"bisection": (45.0, {"force_n": 50.0, "cause": "trunk tilt", "time_s": 7.0})},
    }
    forces = [f for f, _, _ in runs]
    assert sorted(forces) == [40.0, 45.0, 50.0, 60.0, 70.0, 75.0, 80.0, 160.0]
    assert {(a, o) for _, a, o in runs} == {(8.0, ("plant.state_feedback=0.3",))}


def test_the_scan_holds_every_force_up_to_the_first_fall_where_the_bisection_overshoots(monkeypatch, push_recovery):
    """Survival not monotone: the fake plant falls 1 s past the onset from 80 N, 5 s past it at 50 and 55 N only
    (60-75 N survive). ``--scan 5``: the 8 s window holds 45 N (first fall 50 N), where the bisection, on the same
    episodes, reports 75 N (160, 80 fall; 40, 60, 70, 75 survive); the 4 s window holds 75 N (both methods). Each
    force runs once."""
    runs = fake_episodes(monkeypatch, push_recovery, lambda f: 1.0 if f >= 80.0 else 5.0 if f in (50.0, 55.0) else None)
    found = push_recovery.mujoco_thresholds("adaptive", "-x", 2.8, 5.0, (4.0, 8.0), step=5.0)
    grid = [5.0 * k for k in range(1, 17)]  # 5 .. 80 N
    assert found["8"]["bisection"] == (75.0, {"force_n": 80.0, "cause": "trunk tilt", "time_s": 3.8})
    assert found["8"]["scan"] == {
        "holds_n": 45.0,
        "first_fall": {"force_n": 50.0, "cause": "trunk tilt", "time_s": 7.8},
        "forces_n": grid[:10],
    }
    assert found["4"]["bisection"] == found["8"]["bisection"]
    assert found["4"]["scan"] == {
        "holds_n": 75.0,
        "first_fall": {"force_n": 80.0, "cause": "trunk tilt", "time_s": 3.8},
        "forces_n": grid,
    }
    assert sorted(f for f, _, _ in runs) == [*grid, 160.0]
    other = push_recovery.mujoco_thresholds("adaptive", "-x", 2.0, 5.0, (4.0, 8.0), step=5.0)
    window = push_recovery.over_onsets([found["8"], other["8"]], [2.8, 2.0])
    assert window["method"] == "scan" and window["bisection"]["method"] == "bisection"
    assert window["per_onset_n"] == {"2.8": 45.0, "2.0": 45.0}
    assert (window["worst_n"], window["median_n"], window["best_n"]) == (45.0, 45.0, 45.0)
    assert window["bisection"]["per_onset_n"] == {"2.8": 75.0, "2.0": 75.0}
    assert window["first_fall"]["2.0"] == {"force_n": 50.0, "cause": "trunk tilt", "time_s": 7.0}


def test_the_scan_stops_at_an_error_in_every_window_and_reaches_the_ceiling(monkeypatch, push_recovery):
    """An episode's error (no time) fails every window: 30 N errs, the scan holds 20 N in both (step 10 N); a robot
    that never falls holds the grid's top (160 N, step 40: 40, 80, 120, 160 N); a fall at the first step holds 0."""
    fake_episodes(monkeypatch, push_recovery, lambda f: "error" if f == 30.0 else None)
    found = push_recovery.mujoco_thresholds("fixed", "+y", 2.0, 5.0, (4.0, 8.0), step=10.0)
    error = {"holds_n": 20.0, "first_fall": {"force_n": 30.0, "cause": "qp failed", "time_s": None}}
    assert found["4"]["scan"] == found["8"]["scan"] == {**error, "forces_n": [10.0, 20.0, 30.0]}
    assert found["8"]["bisection"] == (160.0, None)  # the ceiling survived: the bisection never saw 30 N
    fake_episodes(monkeypatch, push_recovery, lambda f: None)
    scan = push_recovery.mujoco_thresholds("fixed", "+y", 2.0, 5.0, (8.0,), step=40.0)["8"]["scan"]
    assert scan == {"holds_n": 160.0, "first_fall": None, "forces_n": [40.0, 80.0, 120.0, 160.0]}
    fake_episodes(monkeypatch, push_recovery, lambda f: 2.0)
    scan = push_recovery.mujoco_thresholds("fixed", "+y", 2.0, 5.0, (8.0,), step=7.5)["8"]["scan"]
    assert scan == {
        "holds_n": 0.0,
        "first_fall": {"force_n": 7.5, "cause": "trunk tilt", "time_s": 4.0},
        "forces_n": [7.5],
    }


def test_the_ideal_plant_scan_and_bisection_share_the_criteria(push_recovery):
    """Ideal plant, fixed gait, +y from 2.0 s: the scan (2.5 N) holds 25 N, 27.5 N falls (the CoM 1 m off the soles
    at 3.72 s); the bisection (to 2.5 N in [0, 250]) reports 23.4375 N, its 25.39 N fell: between the two."""
    found = push_recovery.lipm_thresholds(push_recovery.wpg_config("fixed"), "+y", 2.0, 2.5, False, step=2.5)
    scan = found["4"]["scan"]
    assert scan["holds_n"] == 25.0 and scan["forces_n"][-1] == 27.5
    assert scan["first_fall"] == {"force_n": 27.5, "cause": "CoM 1 m off the soles", "time_s": 3.72}
    assert found["4"]["bisection"] == (23.4375, {"force_n": 25.390625, "cause": "CoM 1 m off the soles", "time_s": 4.3})


@pytest.mark.parametrize(
    "args, message",
    [
        (["--plant", "mujoco", "--scan", "0"], "--scan takes a force step in (0, 160] N (the mujoco ceiling), got 0.0"),
        (["--scan", "-2.5"], "--scan takes a force step in (0, 250] N (the lipm ceiling), got -2.5"),
        (["--scan", "250.5"], "--scan takes a force step in (0, 250] N (the lipm ceiling), got 250.5"),
        (["--scan", "nan"], "--scan takes a force step in (0, 250] N (the lipm ceiling), got nan"),
        (["--windows", "8"], "--windows are MuJoCo's survival windows; the ideal plant has one, 4 s past the onset"),
        (["--plant", "mujoco", "--windows", "0"], "--windows must be durations > 0 [s], got [0.0]"),
    ],
)
def test_a_bad_scan_step_is_one_line_exit_2(args, message):
    import subprocess
    import sys

    script = str(Path(__file__).resolve().parents[1] / "benchmarks" / "push_recovery.py")
    proc = subprocess.run([sys.executable, script, *args], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.splitlines()[-1] == f"push_recovery.py: error: {message}"
