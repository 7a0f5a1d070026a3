"""CPU time of the controller's per-WPG-period work in a closed-loop MuJoCo episode: follow() and its _sole_paths.

Usage: python benchmarks/follow_period.py --json [--scenario walk_forward] [--duration 8] [--runs 3]

The episode (no recording) runs ``--runs`` times; every call of ``WalkingController.follow`` (the plan sampled for
the period: CoM, ZMP, soles with their swing trajectories) and of its ``_sole_paths`` is timed in the main thread's
CPU time. An episode is deterministic, so each call does the same work in every run: the minimum per call over the
runs is kept. ``median_us`` / ``p99_us``: of follow() per period; ``sole_paths_us``: the same of _sole_paths;
``per_step_us``: follow()'s sum over the episode per control step. Compare two versions of the code by running
this script for each, alternately.
"""

from __future__ import annotations

import time

import numpy as np
from report import emit, parser, timing

from sim.config import compose_run
from sim.loop import Loop
from sim.plant import make_plant
from wholebody.controller import WalkingController


def timed(name: str, marks: dict[str, list[float]]):
    """WalkingController's method ``name`` wrapped to append its CPU time [s] to ``marks[name]``."""
    method = getattr(WalkingController, name)

    def wrapper(self, *args):
        start = time.thread_time()
        result = method(self, *args)
        marks[name].append(time.thread_time() - start)
        return result

    return method, wrapper


def run(scenario: str, duration: float) -> tuple[dict[str, np.ndarray], float]:
    """One episode: the CPU times [s] of its follow() and _sole_paths calls, and the control period [s]."""
    cfg = compose_run([f"scenario={scenario}", f"scenario.duration={duration}", "plant=mujoco", "viz=none"])
    marks: dict[str, list[float]] = {"follow": [], "_sole_paths": []}
    originals = {name: timed(name, marks) for name in marks}
    for name, (_, wrapper) in originals.items():
        setattr(WalkingController, name, wrapper)
    plant = make_plant(cfg)
    try:
        Loop(plant, cfg.wpg, cfg.scenario, None).run()
    finally:
        plant.close()
        for name, (method, _) in originals.items():
            setattr(WalkingController, name, method)
    return {name: np.array(v) for name, v in marks.items()}, cfg.rates.control_dt


def main() -> None:
    args_parser = parser(__doc__)
    args_parser.add_argument("--scenario", nargs="+", default=["walk_forward"])
    args_parser.add_argument("--duration", type=float, default=8.0)
    args_parser.add_argument("--runs", type=int, default=3)
    args = args_parser.parse_args()
    results = []
    for scenario in args.scenario:
        episodes = [run(scenario, args.duration) for _ in range(args.runs)]
        follow = np.min([e[0]["follow"] for e in episodes], axis=0) * 1e6
        sole_paths = np.min([e[0]["_sole_paths"] for e in episodes], axis=0) * 1e6
        steps = args.duration / episodes[0][1]
        results.append(
            {
                "case": scenario,
                "solver": "daqp",
                "default": scenario == "walk_forward",
                **timing(follow),
                "sole_paths_us": timing(sole_paths),
                "per_step_us": round(float(follow.sum()) / steps, 2),
                "periods": len(follow),
                "runs": args.runs,
            }
        )
    emit(
        "follow_period",
        results,
        args.json,
        lambda r: (
            f"{r['case']}: follow {r['median_us']} us (p99 {r['p99_us']}) a period, "
            f"_sole_paths {r['sole_paths_us']['median_us']} us, {r['per_step_us']} us a control step"
        ),
    )


if __name__ == "__main__":
    main()
