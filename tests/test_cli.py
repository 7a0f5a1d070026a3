"""The `cowalk` console script as a user runs it (subprocesses): outputs, the metrics contract, one-line errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

COWALK = str(Path(sys.executable).with_name("cowalk"))
CONTRACT = {  # metrics.json key: allowed types
    "scenario": str,
    "formulation": str,
    "plant": str,
    "duration_s": float,
    "fell": bool,
    "fall_time_s": (float, type(None)),
    "fall_cause": (str, type(None)),
    "interrupted": bool,
    "steps": int,
    "mean_com_velocity": list,
    "com_zmp_offset_m": list,
    "max_zmp_violation_m": float,
    "wpg_tick_ms": dict,
    "ik_tick_ms": (dict, type(None)),
    "real_time_factor": float,
    "qp_failures": int,
    "qp_relaxed": int,
    "mass_kg": float,
    "com_height_m": float,
    "gravity": float,
}
SCENARIOS = (
    "carry_follow, carry_follow_baseline, carry_lead, carry_lead_baseline, fig1a, fig1a_baseline, fig1b, "
    "fig1b_baseline, fig2_follower, fig2_follower_hands, fig3_leader, fig3_leader_hands, fig3_leader_no_wrench, "
    "fig3_leader_no_wrench_hands, fig5_switch, fig5_switch_hands, walk_backward, walk_forward, walk_lateral, walk_turn"
)


def cowalk(*args: str, cwd: Path, timeout: float = 60) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    return subprocess.run([COWALK, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def walk_run(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("walk")
    out = tmp / "run"
    proc = cowalk("plant=lipm", "scenario=walk_forward", "scenario.duration=6", f"hydra.run.dir={out}", cwd=tmp)
    assert proc.returncode == 0, proc.stderr
    return out


def test_walk_writes_contract_metrics(walk_run):
    metrics = json.loads((walk_run / "metrics.json").read_text())
    for key, types in CONTRACT.items():
        assert key in metrics, key
        assert isinstance(metrics[key], types), (key, metrics[key])
    assert metrics["scenario"] == "walk_forward" and metrics["plant"] == "lipm"
    assert metrics["formulation"] == "standard"
    assert metrics["duration_s"] == pytest.approx(6.0)
    assert not metrics["fell"] and metrics["fall_time_s"] is None and not metrics["interrupted"]
    assert (metrics["mass_kg"], metrics["com_height_m"], metrics["gravity"]) == (39.0, 0.72, 9.81)
    assert len(metrics["mean_com_velocity"]) == 2 and len(metrics["com_zmp_offset_m"]) == 2
    assert set(metrics["wpg_tick_ms"]) == {"median", "p99"}
    assert 0.0 < metrics["wpg_tick_ms"]["median"] <= metrics["wpg_tick_ms"]["p99"]
    # 6 s at 0.2 m/s: 0.3 s of initial double support then a step every 0.8 s -> 7 landed steps.
    assert metrics["steps"] == 7
    assert metrics["mean_com_velocity"][0] == pytest.approx(0.2, rel=0.1)
    assert metrics["real_time_factor"] > 1.0


def test_walk_writes_recording_and_plots(walk_run):
    assert (walk_run / "recording.rrd").stat().st_size > 10_000
    assert {p.name for p in (walk_run / "plots").glob("*.png")} == {"com_zmp.png", "wrench.png"}


@pytest.mark.parametrize(
    "args, message",
    [
        (["scenario=nope"], f"unknown scenario 'nope'; valid scenarios: {SCENARIOS}"),
        (
            ["scenario=/tmp/my_push.yaml"],
            f"unknown scenario '/tmp/my_push.yaml'; valid scenarios: {SCENARIOS}; a file of your own: "
            "--config-dir DIR with DIR/scenario/NAME.yaml, then scenario=NAME",
        ),
        (["plant=foo"], "unknown plant 'foo'; valid plants: lipm, mujoco, mujoco_realistic"),
        (["gait=nonsense"], "unknown gait 'nonsense'; valid gaits: adaptive, fixed"),
        (["+plant.foo=1"], "unknown plant option 'foo'; valid for plant lipm: name, state_feedback"),
        (["nosuchkey=1"], "unknown key 'nosuchkey'; valid keys in the config: robot, wpg, sim, viz, plant, scenario"),
        (
            ["scenario.nosuch=1"],
            "unknown key 'scenario.nosuch'; valid keys in 'scenario': name, duration, "
            "formulation, command, wrenches, seed, description, impedance, trajectory, wrench_variable, switch, "
            "weights, partner, prediction, damping_command",
        ),
        (["scenario.duration=-1"], "scenario.duration must be > 0 [s], got -1.0"),
        (["scenario.duration=abc"], "scenario.duration: Value 'abc' of type 'str' could not be converted to Float"),
        (
            ["scenario.formulation=leaderx"],
            "unknown formulation 'leaderx'; valid formulations: baseline, follower, leader, standard",
        ),
        (["wpg.solver=osqp"], "unknown solver 'osqp'; valid solvers: daqp, proxsuite"),
        (["sim.control_dt=0.003"], "wpg.period = 0.1 s must be a whole multiple of sim.control_dt = 0.003 s"),
        (
            ["sim.physics_dt=0.002", "sim.control_dt=0.005"],
            "sim.control_dt = 0.005 s must be a whole multiple of sim.physics_dt = 0.002 s",
        ),
        (
            ["scenario.wrenches=[{point:foot}]"],
            "scenario.wrenches[0]: unknown wrench point 'foot'; valid wrench points: com, left_hand, right_hand",
        ),
        (["scenario.wrenches=[{point:com,ramp:-1}]"], "scenario.wrenches[0].ramp must be >= 0 [s], got -1.0"),
        (
            ["scenario.wrenches=[{point:com,force:[0,0]}]"],
            "scenario.wrenches[0].force must be 3 finite numbers [N], got [0, 0]",
        ),
        (
            ["scenario.wrenches=[{point:com,torque:[1e6,0,0]}]"],
            "scenario.wrenches: torque 1e+06 N m exceeds m g x 1 m = 382.6 N m, beyond what any step could balance",
        ),
        (
            ["scenario.wrenches=[{point:com,force:[300,300,0]}]"],
            "scenario.wrenches: horizontal force 424.264 N exceeds what friction can bear, mu m g = 382.6 N "
            "(mu 1, mass 39 kg)",
        ),
        (
            ["scenario.duration=0.05"],
            "scenario.duration = 0.05 s must be a whole multiple of wpg.period = 0.1 s (e.g. 0.1)",
        ),
        (
            ["scenario.duration=1.25"],
            "scenario.duration = 1.25 s must be a whole multiple of wpg.period = 0.1 s (e.g. 1.2 or 1.3)",
        ),
        (["walk_forward"], "'walk_forward' is not an override (key=value); did you mean scenario=walk_forward?"),
        (
            ["walkforward"],
            f"'walkforward' is not an override (key=value), e.g. scenario=NAME; valid scenarios: {SCENARIOS}",
        ),
        (["viz.rate=0"], "viz.rate must be > 0 [Hz] (rows per simulated second in the recording), got 0.0"),
        (
            ["scenario.wrenches=[{point:com,force:[0,0,400]}]"],
            "scenario wrenches: upward force f^z = 400 N must stay below m g = 382.6 N (mass 39 kg): "
            "the feet would leave the ground",
        ),
    ],
)
def test_user_mistake_is_one_line_exit_2(tmp_path, args, message):
    proc = cowalk("plant=lipm", *args, f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr == f"cowalk: error: {message}\n"
    assert "Traceback" not in proc.stdout + proc.stderr
    assert not (tmp_path / "run").exists()  # a refused run leaves no folder


@pytest.mark.parametrize(
    "text, message",
    [
        (
            "name: bad\nduration: [1, 2\nformulation: standard\n",
            "bad.yaml:3:12: YAML syntax error: expected ',' or ']'",
        ),
        ("", "scenario lacks scenario.name, scenario.duration: a scenario file needs at least name, duration"),
        ("name: short\n", "scenario lacks scenario.duration"),
    ],
    ids=["yaml", "empty", "no-duration"],
)
def test_a_broken_scenario_file_is_one_line_exit_2(tmp_path, text, message):
    (tmp_path / "mine" / "scenario").mkdir(parents=True)
    (tmp_path / "mine" / "scenario" / "bad.yaml").write_text(text)
    proc = cowalk("--config-dir", str(tmp_path / "mine"), "plant=lipm", "scenario=bad", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.startswith("cowalk: error: ") and proc.stderr.count("\n") == 1, proc.stderr
    assert message in proc.stderr
    assert not (tmp_path / "outputs").exists()


def test_a_command_beyond_the_steps_is_warned_about(tmp_path):
    proc = cowalk("plant=lipm", "scenario.duration=0.5", "scenario.command.velocity=[5,0,0]", "viz=none", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == (
        "cowalk: warning: scenario.command.velocity vx = 5 m/s is beyond what the steps reach, |vx| <= 0.25 m/s "
        "(wpg.feet.step_x_max per step of 0.8 s); expect a fall\n"
    )


def test_two_runs_started_together_get_their_own_folders(tmp_path):
    args = [COWALK, "plant=lipm", "viz=none", "viz.plots=false", "scenario.duration=0.3"]
    procs = [subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for _ in range(2)]
    for p in procs:
        assert p.wait(timeout=60) == 0, p.stderr.read()
    runs = sorted(m.parent for m in (tmp_path / "outputs").glob("*/*/metrics.json"))
    assert len(runs) == 2 and runs[0] != runs[1]


def test_user_scenario_from_config_dir(tmp_path):
    (tmp_path / "mine" / "scenario").mkdir(parents=True)
    (tmp_path / "mine" / "scenario" / "push_sideways.yaml").write_text(
        "name: push_sideways\nduration: 1.0\nformulation: standard\ncommand:\n  velocity: [0.0, 0.0, 0.0]\n"
        "wrenches:\n  - point: com\n    force: [0.0, 20.0, 0.0]\n    torque: [0.0, 0.0, 0.0]\n"
        "    start: 0.2\n    ramp: 0.5\n    end: null\nseed: 0\n"
    )
    out = tmp_path / "run"
    proc = cowalk(
        "--config-dir",
        str(tmp_path / "mine"),
        "plant=lipm",
        "scenario=push_sideways",
        "viz=none",
        f"hydra.run.dir={out}",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scenario"] == "push_sideways" and metrics["duration_s"] == pytest.approx(1.0)


def test_sweep(tmp_path):
    proc = cowalk(
        "-m",
        "plant=lipm",
        "scenario=walk_forward,walk_backward",
        "scenario.duration=0.3",
        "viz=none",
        "viz.plots=false",
        f"hydra.sweep.dir={tmp_path / 'sweep'}",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    names = {json.loads((tmp_path / "sweep" / str(i) / "metrics.json").read_text())["scenario"] for i in (0, 1)}
    assert names == {"walk_forward", "walk_backward"}


def sweep_rows(tmp_path: Path, *launcher: str) -> list[dict]:
    import csv

    proc = cowalk(
        "-m",
        "plant=lipm",
        "scenario.duration=-1,0.3",
        "wpg.solver=daqp,proxsuite",
        "viz=none",
        "viz.plots=false",
        *launcher,
        f"hydra.sweep.dir={tmp_path / 'sweep'}",
        cwd=tmp_path,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "summary in" in proc.stdout and proc.stderr.count("done:") == 4
    with open(tmp_path / "sweep" / "summary.csv") as f:
        return list(csv.DictReader(f))


def check_sweep(rows: list[dict]) -> None:
    """One bad point (duration -1) is recorded as an error; the good jobs finish with their metrics."""
    assert [r["status"] for r in rows] == ["error", "error", "ok", "ok"]
    assert rows[0]["error"] == "scenario.duration must be > 0 [s], got -1.0"
    assert [r["solver"] for r in rows] == ["daqp", "proxsuite"] * 2
    assert rows[2]["overrides"] == "plant=lipm scenario.duration=0.3 wpg.solver=daqp viz=none viz.plots=False"
    assert float(rows[3]["duration_s"]) == pytest.approx(0.3)


def test_a_bad_point_of_a_sweep_is_recorded_and_the_others_finish(tmp_path):
    check_sweep(sweep_rows(tmp_path))


def test_a_sweep_on_joblib(tmp_path):
    pytest.importorskip("hydra_plugins.hydra_joblib_launcher")
    check_sweep(sweep_rows(tmp_path, "hydra/launcher=joblib", "hydra.launcher.n_jobs=2"))


@pytest.mark.slow
def test_a_sweep_on_a_local_ray(tmp_path):
    pytest.importorskip("hydra_plugins.hydra_ray_launcher")
    check_sweep(sweep_rows(tmp_path, "hydra/launcher=ray", "+hydra.launcher.ray.init.num_cpus=2"))


def test_help_is_cowalks_own(tmp_path):
    proc = cowalk("--help", cwd=tmp_path)
    assert proc.returncode == 0
    assert proc.stdout.startswith("cowalk: walking pattern generators") and "powered by Hydra" not in proc.stdout
    for part in (
        "scenario: carry_follow",
        "fig1a, fig1a_baseline",
        "metrics.json, rows.parquet",
        "hydra/launcher=joblib|ray",
        "gait: adaptive, fixed",
        "gait=fixed|adaptive",
        "python -m sim.sweep map | fuzz",
        "Exit status",
    ):
        assert part in proc.stdout, part
