"""Short versions of the push studies (python -m sim.sweep map | fuzz): their outputs, and a fuzz that is the same
whichever launcher spreads its episodes."""

from __future__ import annotations

import csv
import json

import pytest

from sim import sweep


def run(capsys, *argv: str) -> dict:
    sweep.main(list(argv))
    return json.loads(capsys.readouterr().out)


def test_the_tolerance_map_writes_a_csv_and_a_polar_plot(tmp_path, capsys):
    args = ["--plant", "lipm", "--directions", "2", "--duration", "3", "--tolerance", "60", "--high", "240"]
    report = run(capsys, "map", *args, "--launcher", "serial", "--out", str(tmp_path))
    assert report["cells"] == 4 and (tmp_path / "tolerance_map.png").stat().st_size > 10_000
    with open(tmp_path / "tolerance_map.csv") as f:
        rows = list(csv.DictReader(f))
    assert [(r["formulation"], float(r["direction_deg"])) for r in rows] == [
        ("standard", 0.0),
        ("standard", 180.0),
        ("baseline", 0.0),
        ("baseline", 180.0),
    ]
    standard = [float(r["largest_force_n"]) for r in rows[:2]]
    assert all(0.0 < f < 240.0 for f in standard)  # the bisection found a limit inside the range, both ways
    assert report["summary"]["standard/com"]["min_n"] == min(standard)


def fuzz_rows(tmp_path, capsys, launcher: str) -> tuple[dict, list[dict]]:
    out = tmp_path / launcher
    args = ["--plant", "lipm", "--episodes", "6", "--duration", "3", "--seed", "5", "--out", str(out)]
    report = run(capsys, "fuzz", *args, "--launcher", launcher, "--jobs", "2")
    with open(out / "fuzz.csv") as f:
        return report, [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]


def test_the_fuzz_reports_no_crash_no_nan_and_is_the_same_on_every_launcher(tmp_path, capsys):
    report, serial = fuzz_rows(tmp_path, capsys, "serial")
    assert report["episodes"] == 6 and report["crashes"] == 0 and report["nan"] == 0
    assert sum(b["episodes"] for b in report["fall_rate_by_force"]) == 6
    assert {r["kind"] for r in serial} <= {"step", "ramp"}
    _, parallel = fuzz_rows(tmp_path, capsys, "joblib")
    assert parallel == serial  # seeded draws, deterministic episodes, whichever process ran them


def test_fuzz_draws_stay_inside_the_refused_limits():
    import numpy as np

    rng = np.random.default_rng(0)
    for _ in range(200):
        d = sweep.draw(rng, "mujoco", 150.0, 6.0)
        assert d["point"] in sweep.POINTS and 0.0 <= d["force_n"] <= 150.0 and d["torque_nm"] <= 15.0
        assert d["start_s"] <= 3.0 and (d["end_s"] is None or d["end_s"] > d["start_s"])


@pytest.mark.parametrize("launcher", ["nope"])
def test_an_unknown_launcher_is_refused(tmp_path, launcher):
    with pytest.raises(SystemExit):
        sweep.main(["fuzz", "--launcher", launcher, "--out", str(tmp_path)])
