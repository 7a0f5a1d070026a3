"""The paper's figures in one command: ``cowalk-figures`` (or ``python -m sim.figures``).

Runs Fig. 1a, 1b (the standard WPG under a 150 N pull and a -90 N m couple), Fig. 2 (the follower), Fig. 3 (the
leader, with and without the wrench as a QP variable) and Fig. 5 (the follower-to-leader switch), each as a
``cowalk`` episode in its own process (``--jobs`` at a time; on MuJoCo the collaboration figures' partner holds
the robot's hands: the ``*_hands`` scenarios), and writes into one folder: each episode's run
folder (metrics.json, plots/, recording.rrd), ``figures.md`` and ``figures.csv``: each figure's numbers next to
what the paper or eq. (6) expects.

Usage: cowalk-figures [--out figures] [--plant mujoco] [--jobs 2] [--only fig1a fig3_leader ...] [-- OVERRIDES]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from omegaconf import OmegaConf

from wpg.model import LipmModel

from .assets import scenarios_dir

FIGURES = ("fig1a", "fig1b", "fig2_follower", "fig3_leader", "fig3_leader_no_wrench", "fig5_switch")


@dataclass(frozen=True)
class Check:
    """One number of a figure against what is expected of it."""

    figure: str
    quantity: str
    measured: float | bool | None
    expected: str
    ok: bool | None  # None: nothing to compare against


def lean_expected(scenario: str, metrics: dict) -> float:
    """Eq. (6)'s steady CoM - ZMP offset along x [m] under the scenario's final wrench at the CoM: the model's
    ZMP offset, negated."""
    spec = OmegaConf.to_container(OmegaConf.load(Path(scenarios_dir()) / f"{scenario}.yaml"))
    wrench = [0.0] * 6
    for event in spec.get("wrenches") or []:
        wrench = [a + b for a, b in zip(wrench, [*event["force"], *event["torque"]], strict=True)]
    model = LipmModel(metrics["mass_kg"], metrics["com_height_m"], metrics["gravity"])
    return -float(model.zmp_offset(wrench)[0])


def _get(*path):
    """A reader of ``metrics[path[0]][path[1]]...``, None where a level is missing or null."""

    def read(metrics: dict):
        for key in path:
            metrics = metrics.get(key) if isinstance(metrics, dict) else None
        return metrics

    return read


# figure -> (quantity, reader of its metrics, what is expected, bound on the value or None)
TARGETS = {
    "fig2_follower": (("impedance_rms_rel", _get("impedance_rms_rel"), "<= 0.15", 0.15),),
    "fig3_leader": (
        ("trajectory error, final [m]", _get("trajectory_error_m", "final"), "<= 0.03 (1 m in 10 s)", 0.03),
        ("wrench reference, largest force [N]", _get("wrench_reference_max", "force"), "<= 20 (eq. 28)", 20.0 + 1e-6),
    ),
    "fig5_switch": (
        ("switch time [s]", _get("switch_time_s"), "reported (force > 25 N)", None),
        ("trajectory error, final [m]", _get("trajectory_error_m", "final"), "<= 0.03 (back 0.2 m in 10 s)", 0.03),
        ("wrench reference, largest torque [N m]", _get("wrench_reference_max", "torque"), "0 (bound to 0)", 1e-6),
    ),
}


def checks(results: dict[str, dict]) -> list[Check]:
    """Each figure's numbers against the paper, eq. (6) or the targets of the collaboration scenarios."""
    out = []
    for name, m in results.items():
        if m.get("error"):  # metrics.json has "error": null when nothing escaped the loop
            out.append(Check(name, "episode", None, "runs", False))
            continue
        if name in ("fig1a", "fig1b"):
            expected, lean = lean_expected(name, m), m["com_zmp_offset_m"][0]
            ok = abs(lean - expected) <= 0.05 * abs(expected)
            out.append(Check(name, "CoM - ZMP, x [m]", lean, f"{expected:+.3f} (eq. 6), within 5 %", ok))
        for quantity, read, expected, bound in TARGETS.get(name, ()):
            value = read(m)
            if bound is None:  # to be reported
                ok = value is not None
            else:
                ok = None if value is None else bool(value <= bound)
            out.append(Check(name, quantity, value, expected, ok))
        if name == "fig3_leader" and _get("com_lateral_sway_m")(results.get("fig3_leader_no_wrench", {})):
            ratio = m["com_lateral_sway_m"] / results["fig3_leader_no_wrench"]["com_lateral_sway_m"]
            out.append(
                Check(
                    name, "lateral sway / without the wrench", ratio, "<= 0.4 (Fig. 3: sway almost gone)", ratio <= 0.4
                )
            )
        out.append(Check(name, "fell", m["fell"], "false", not m["fell"]))
    return out


def scenario_for(name: str, plant: str) -> str:
    """The scenario of a figure on ``plant``: on MuJoCo the collaboration figures hold the partner by the hands
    (``NAME_hands``), on the ideal plant the partner acts at the CoM."""
    hands = f"{name}_hands"
    return hands if plant != "lipm" and (Path(scenarios_dir()) / f"{hands}.yaml").exists() else name


def run_figure(name: str, out: Path, plant: str, overrides: list[str]) -> dict:
    """One figure's episode through the ``cowalk`` CLI; its metrics, or {"error": the CLI's last line}."""
    folder = out / name
    scenario = scenario_for(name, plant)
    command = [sys.executable, "-m", "sim.app", f"scenario={scenario}", f"plant={plant}", f"hydra.run.dir={folder}"]
    done = subprocess.run(
        [*command, *overrides], capture_output=True, text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"}
    )
    metrics = folder / "metrics.json"
    if metrics.exists():
        return json.loads(metrics.read_text())
    lines = (done.stderr or done.stdout).strip().splitlines()
    return {"error": lines[-1] if lines else f"exit {done.returncode}"}


def write_table(out: Path, results: dict[str, dict], rows: list[Check]) -> str:
    """figures.md and figures.csv; returns the markdown table."""
    mark = {True: "yes", False: "NO", None: "-"}
    lines = ["| figure | quantity | measured | expected | ok |", "|---|---|---|---|---|"]
    for c in rows:
        value = (
            "-"
            if c.measured is None
            else str(c.measured).lower()
            if isinstance(c.measured, bool)
            else f"{c.measured:.4g}"
        )
        lines.append(f"| {c.figure} | {c.quantity} | {value} | {c.expected} | {mark[c.ok]} |")
    for name, m in results.items():
        if m.get("error"):  # metrics.json has "error": null when nothing escaped the loop
            lines.append(f"| {name} | error | - | {m['error']} | NO |")
    table = "\n".join(lines) + "\n"
    (out / "figures.md").write_text("# The paper's figures, reproduced\n\n" + table)
    with (out / "figures.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["figure", "quantity", "measured", "expected", "ok"])
        writer.writerows([c.figure, c.quantity, c.measured, c.expected, c.ok] for c in rows)
    return table


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="cowalk-figures", description=__doc__.split("\n\n")[1])
    parser.add_argument("--out", type=Path, default=Path("figures"), help="output folder (default: ./figures)")
    parser.add_argument("--plant", default="mujoco", choices=("mujoco", "mujoco_realistic", "lipm"))
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="episodes at a time")
    parser.add_argument("--only", nargs="+", choices=FIGURES, default=list(FIGURES))
    parser.add_argument("overrides", nargs="*", help="hydra overrides for every episode, after --")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs must be >= 1, got {args.jobs}")
    args.out.mkdir(parents=True, exist_ok=True)
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:  # each episode is its own process
        futures = {name: pool.submit(run_figure, name, args.out, args.plant, args.overrides) for name in args.only}
        results = {name: f.result() for name, f in futures.items()}
    rows = checks(results)
    print(write_table(args.out, results, rows), end="")
    print(f"cowalk-figures: run folders, figures.md and figures.csv in {args.out}", file=sys.stderr)
    return 0 if all(c.ok is not False for c in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
