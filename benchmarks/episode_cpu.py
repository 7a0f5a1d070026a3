"""Speed of closed-loop MuJoCo episodes on a loaded host: main-thread CPU time, the least disturbed of repeated runs.

Usage: python benchmarks/episode_cpu.py --json [--scenario walk_forward fig3_leader_hands] [--duration 12] [--runs 4]

On a shared machine the wall time of benchmarks/episode.py follows the other processes (a load of 6 on 2 cores
halves its real-time factors). An episode is deterministic (its rows are the same bits run to run), so each WPG
period does the same work in every run: this script runs each case ``--runs`` times (no recording, the cases
alternating), times every plant period and every gap between periods (the WPG tick and the loop) in the main
thread's CPU time, keeps each one's minimum over the runs and sums them. ``real_time_factor`` = simulated time /
that sum; ``physics_share`` = the 10th percentile of 1000 bare ``mj_step`` CPU times [us] x steps / that sum (what
benchmarks/episode.py calls physics_share, on CPU time); ``per_step_us``: per 5 ms control step, the plant's
periods, of which bare physics and the rest (controller, IK, sensing, logging: ``plant_other``), and the WPG with
the loop. ``median_us`` / ``p99_us``: the plant periods' minima. ``ratio_to_first``: against the first scenario.
Compare two versions of the code by running this script for each, one after the other (or alternately).
"""

from __future__ import annotations

import time

import numpy as np
from episode import TimedPlant, add_ratio_to_first, bare_step_times, episode_parser
from report import emit, timing

from sim.config import compose_run
from sim.loop import Loop
from sim.plant import make_plant


def bare_step_us(plant) -> float:
    """10th percentile [us] of 1000 bare ``mj_step`` CPU times on a copy of the plant's scene."""
    return float(np.percentile(bare_step_times(plant, 1000, time.thread_time_ns), 10)) * 1e-3


def run(scenario: str, duration: float) -> tuple[np.ndarray, np.ndarray, float, bool, float, float]:
    """One episode: the CPU times [s] of its plant periods and of the gaps between them, the bare step [us], whether
    it fell, the control period [s] and the physics step [s]."""
    cfg = compose_run([f"scenario={scenario}", f"scenario.duration={duration}", "plant=mujoco"])
    plant = TimedPlant(make_plant(cfg), time.thread_time)  # main-thread CPU time [s]
    plant.start()
    step_us = bare_step_us(plant)
    outcome = Loop(plant, cfg.wpg, cfg.scenario, None).run().outcome
    marks = np.array(plant.marks)
    periods, gaps = marks[:, 1] - marks[:, 0], marks[1:, 0] - marks[:-1, 1]
    return periods, gaps, step_us, outcome.fell, cfg.rates.control_dt, cfg.rates.physics_dt


def summary(scenario: str, solver: str, episodes: list[tuple], duration: float, default: bool) -> dict:
    """The contract's result object of one case."""
    periods = np.min([e[0] for e in episodes], axis=0)
    gaps = np.min([e[1] for e in episodes], axis=0)
    step_us = min(e[2] for e in episodes)
    total = float(periods.sum() + gaps.sum())
    physics = step_us * 1e-6 * duration / episodes[0][5]  # bare physics of the episode's steps [s]
    steps = duration / episodes[0][4]
    return {
        "case": scenario,
        "solver": solver,
        "default": default,
        **timing(periods * 1e6),
        "real_time_factor": round(duration / total, 2),
        "physics_share": round(physics / total, 3),
        "mj_step_us": round(step_us, 1),
        "per_step_us": {
            "plant": round(float(periods.sum()) / steps * 1e6, 1),
            "physics": round(physics / steps * 1e6, 1),
            "plant_other": round((float(periods.sum()) - physics) / steps * 1e6, 1),
            "wpg_and_loop": round(float(gaps.sum()) / steps * 1e6, 1),
        },
        "fell": any(e[3] for e in episodes),
        "runs": len(episodes),
    }


def main() -> None:
    args = episode_parser(__doc__, 12.0, "runs", 4).parse_args()
    run(args.scenario[0], args.duration)  # warm-up (first allocations), not counted
    episodes = {name: [] for name in args.scenario}
    for _ in range(args.runs):
        for name in episodes:
            episodes[name].append(run(name, args.duration))
    solver = compose_run([f"scenario={args.scenario[0]}"]).wpg.solver
    results = [
        summary(name, solver, runs, args.duration, default=name == args.scenario[0]) for name, runs in episodes.items()
    ]
    add_ratio_to_first(results)
    emit(
        "episode_cpu",
        results,
        args.json,
        lambda r: (
            f"{r['case']}: {r['real_time_factor']}x real time (CPU, least disturbed of {r['runs']} runs), "
            f"physics share {r['physics_share']}, ratio to first {r['ratio_to_first']}"
        ),
    )


if __name__ == "__main__":
    main()
