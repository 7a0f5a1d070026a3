"""metrics.json records what produced it (version, solver, seed, overrides); scenario.seed seeds the sensor noise, and
an episode is the same run to run."""

from __future__ import annotations

import importlib.metadata
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from sim.config import compose_run
from sim.loop import Loop
from sim.plant import make_plant

COWALK = str(Path(sys.executable).with_name("cowalk"))


def cowalk(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    return subprocess.run([COWALK, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=120)


def test_metrics_record_the_version_the_solver_the_seed_and_every_override(tmp_path):
    out = tmp_path / "run"
    args = ["plant=lipm", "wpg.solver=proxsuite", "scenario.duration=0.5", "scenario.seed=7", "viz=none"]
    proc = cowalk(*args, f"hydra.run.dir={out}", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["cowalk_version"] == importlib.metadata.version("cowalk")
    assert metrics["solver"] == "proxsuite" and metrics["seed"] == 7
    assert metrics["overrides"] == args  # hydra's own (hydra.run.dir) are not the run's


def noisy_rows(seed: int):
    run = compose_run(["plant=mujoco_realistic", "scenario.duration=0.5", f"scenario.seed={seed}"])
    return Loop(make_plant(run), run.wpg, run.scenario).run().rows


def test_the_seed_draws_the_sensor_noise_and_the_same_seed_gives_the_same_episode():
    first, again, other = noisy_rows(3), noisy_rows(3), noisy_rows(4)
    np.testing.assert_array_equal(first.com, again.com)
    np.testing.assert_array_equal(first.zmp_estimated, again.zmp_estimated)
    assert np.abs(first.zmp_estimated - other.zmp_estimated).max() > 1e-4
