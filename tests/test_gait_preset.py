"""The gait presets (configs/gait/): ``gait=fixed``, the default, and ``gait=adaptive``, the push-recovery one, and
the tools that run them (benchmarks/push_recovery.py, ``python -m sim.sweep``)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from sim.assets import configs_dir
from sim.config import compose_run, register_configs
from wpg.mpc import WpgConfig

ROOT = Path(__file__).resolve().parents[1]


def composed(*overrides: str) -> dict:
    """The config ``cowalk`` composes with ``overrides`` (no hydra section), as plain containers."""
    register_configs()
    with initialize_config_dir(str(configs_dir()), version_base="1.3"):
        return OmegaConf.to_container(compose("cowalk", overrides=list(overrides)), resolve=True)


def leaves(tree: dict, prefix: str = "") -> dict:
    """The dotted keys of a nested mapping and their values."""
    out = {}
    for key, value in tree.items():
        out |= leaves(value, f"{prefix}{key}.") if isinstance(value, dict) else {f"{prefix}{key}": value}
    return out


def preset(name: str) -> dict:
    """The dotted keys that configs/gait/NAME.yaml sets and their values, as the file says (loaded)."""
    return leaves(OmegaConf.to_container(OmegaConf.load(configs_dir() / "gait" / f"{name}.yaml")))


def typed(run, key: str):
    """The value of a dotted key (``wpg.*``: the typed WpgConfig; ``plant.*``: the plant's mapping) in a run."""
    group, *path = key.split(".")
    value = getattr(run, group)
    for name in path:
        value = value[name] if isinstance(value, dict) else getattr(value, name)
    return value


@pytest.mark.parametrize("plant", ["mujoco", "mujoco_realistic", "lipm"])
def test_gait_adaptive_composes_to_what_its_file_says_and_nothing_else(plant):
    """The yaml is the one source of the values: composed with it, the config differs from the plant's default in
    exactly the keys the file sets, each to the file's value (the plant's other keys, mujoco_realistic's noise,
    delays and estimator, are the plant's), and the typed run reads them. Every tool composes it (below), none
    repeats them."""
    settings = preset("adaptive")
    assert settings["wpg.gait.adapt"] is True
    adaptive, default = leaves(composed(f"plant={plant}", "gait=adaptive")), leaves(composed(f"plant={plant}"))
    assert set(default) <= set(adaptive)
    assert {k: v for k, v in adaptive.items() if k not in default or default[k] != v} == settings
    run = compose_run([f"plant={plant}", "gait=adaptive"])
    assert {key: typed(run, key) for key in settings} == settings
    assert run.wpg.viability  # (the adaptive gait sets the WPG's viability condition)


def test_the_command_line_overrides_the_preset():
    run = compose_run(["gait=adaptive", "plant.state_feedback=0.1", "wpg.feet.margin_y=0.02"])
    assert run.plant["state_feedback"] == 0.1 and run.wpg.feet.margin_y == 0.02 and run.wpg.gait.adapt


def test_gait_fixed_is_the_default_and_leaves_every_default():
    default, fixed = composed(), composed("gait=fixed")
    assert default == fixed
    run = compose_run(["gait=fixed"])
    assert run.wpg == WpgConfig()  # the paper's WPG, every field at wpg's own default
    assert run.plant == OmegaConf.to_container(OmegaConf.load(configs_dir() / "plant" / "mujoco.yaml"))


def test_plant_lipm_accepts_the_preset_and_ignores_the_feedback():
    """The ideal plant hands the WPG its exact state: the feedback has nothing to correct; the WPG is the preset's."""
    run = compose_run(["plant=lipm", "gait=adaptive"])
    assert run.plant == {"name": "lipm", "state_feedback": preset("adaptive")["plant.state_feedback"]}
    assert run.wpg == compose_run(["plant=mujoco", "gait=adaptive"]).wpg


def test_cowalk_plant_lipm_gait_adaptive_runs(tmp_path):
    import json
    import os
    import subprocess

    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    cowalk = str(Path(sys.executable).with_name("cowalk"))
    args = ["plant=lipm", "gait=adaptive", "scenario.duration=1", "viz=none", f"hydra.run.dir={tmp_path / 'run'}"]
    proc = subprocess.run([cowalk, *args], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["plant"] == "lipm" and not metrics["fell"] and "gait=adaptive" in metrics["overrides"]


@pytest.fixture
def push_recovery(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))
    import push_recovery

    return push_recovery


def test_the_ideal_plant_benchmark_runs_the_presets_wpg(push_recovery):
    """benchmarks/push_recovery.py builds its WPGs directly (no hydra run), from the composed presets."""
    from wpg.gait import GaitTiming

    assert push_recovery.wpg_config("adaptive") == compose_run(["plant=lipm", "gait=adaptive"]).wpg
    assert push_recovery.wpg_config("adaptive_bare") == WpgConfig(gait=GaitTiming(adapt=True))
    assert push_recovery.wpg_config("fixed") == WpgConfig()
    assert push_recovery.wpg_config("viable") == WpgConfig(viability=True)
    assert push_recovery.wpg_config("adaptive", ["wpg.gait.retarget_against=1"]).gait.retarget_against == 1.0
    on_mujoco = push_recovery.wpg_config("adaptive", ["plant.state_feedback=0.2"], "mujoco")
    assert on_mujoco == push_recovery.wpg_config("adaptive")  # the WPG is the same on both plants


def test_the_mujoco_benchmark_runs_the_preset_and_overrides_on_top(push_recovery):
    overrides = push_recovery.mujoco_overrides("adaptive", 40.0, "+y", 2.0, 8.0, ["plant.state_feedback=0.2"])
    run = compose_run(["viz=none", *overrides])
    assert run.plant["name"] == "mujoco" and run.plant["state_feedback"] == 0.2
    assert run.wpg == compose_run(["gait=adaptive"]).wpg
    assert run.scenario.duration == 10.0 and run.scenario.wrenches.events[0].force[1] == 40.0
    bare = compose_run(["viz=none", *push_recovery.mujoco_overrides("adaptive_bare", 40.0, "+y", 2.0, 8.0)])
    default = compose_run(["viz=none", "plant=mujoco"])
    assert bare.wpg == compose_run(["wpg.gait.adapt=true"]).wpg and bare.plant == default.plant  # adapt alone
    fixed = compose_run(["viz=none", *push_recovery.mujoco_overrides("fixed", 40.0, "+y", 2.0, 8.0)])
    assert fixed.wpg == WpgConfig() and fixed.plant == default.plant


@pytest.mark.parametrize("adapt", [False, True])
def test_the_sweeps_adapt_flag_is_the_preset(monkeypatch, adapt):
    """``python -m sim.sweep map|fuzz --adapt``: every episode composed with gait=adaptive (without: gait=fixed)."""
    import numpy as np

    from sim import sweep

    seen = []

    def fake(overrides):
        seen.append(compose_run(["viz=none", *overrides]))
        return {"fell": False, "error": None, "nan": False, "qp_relaxed": 0, "wall_s": 0.0}

    monkeypatch.setattr(sweep, "episode", fake)
    sweep.survives("mujoco", "standard", "com", 0.0, 10.0, 3.0, walk=(0.1, 2.0), adapt=adapt)
    push = sweep.draw(np.random.default_rng(0), "mujoco", 150.0, 6.0, 2.0)
    sweep.fuzz_episode((0, "mujoco", push, 6.0, 0, adapt))
    expected = compose_run(["gait=adaptive" if adapt else "gait=fixed"])
    for run in seen:
        assert run.wpg == expected.wpg and run.plant == expected.plant


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--cases", "adaptive", "--swing-speed", "-1"],
            "case adaptive with wpg.gait.swing_speed=-1: gait.swing_speed must be a finite speed > 0 [m/s] or null, "
            "got -1.0",
        ),
        (
            ["--state-feedback", "0.3"],
            "--state-feedback sets plant.state_feedback, a MuJoCo option (the ideal plant has none)",
        ),
        (
            ["--cases", "fixed", "--set", "wpg.nosuch=1"],
            "case fixed with wpg.nosuch=1: unknown key 'wpg.nosuch'; valid keys in 'wpg': period, horizon, solver, "
            "prediction, gait, feet, weights",
        ),
        (  # a repeated --set adds to the first (it had replaced it, silently dropping the first overrides)
            ["--cases", "fixed", "--set", "wpg.feet.margin_y=0.01", "--set", "wpg.nosuch=1"],
            "case fixed with wpg.feet.margin_y=0.01 wpg.nosuch=1: unknown key 'wpg.nosuch'; valid keys in 'wpg': "
            "period, horizon, solver, prediction, gait, feet, weights",
        ),
    ],
)
def test_the_benchmarks_bad_settings_are_one_line_exit_2(args, message):
    import subprocess

    script = str(ROOT / "benchmarks" / "push_recovery.py")
    proc = subprocess.run([sys.executable, script, *args], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.splitlines()[-1] == f"push_recovery.py: error: {message}"
