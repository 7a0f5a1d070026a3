"""Largest constant push that a formulation survives while walking: ``python -m sim.sweep``.

For each direction (forward, backward, lateral) and formulation (standard, baseline), a bisection on the
force magnitude at the CoM, ramped in over 2 s from t = 1 s, while walking at 0.1 m/s in the push's
direction; an episode survives when the robot has not fallen after ``--duration`` seconds.

Usage: python -m sim.sweep [--json] [--duration 12] [--plant mujoco] [--tolerance 5]
"""

from __future__ import annotations

import argparse
import json

from .config import compose_run
from .loop import Loop
from .plant import make_plant

DIRECTIONS = {"forward": (1.0, 0.0), "backward": (-1.0, 0.0), "lateral": (0.0, 1.0)}


def survives(formulation: str, direction: str, force: float, duration: float, plant: str) -> bool:
    """True when the robot walks ``duration`` [s] at 0.1 m/s under ``force`` [N] without falling."""
    ux, uy = DIRECTIONS[direction]
    push = f"{{point:com,force:[{force * ux},{force * uy},0],torque:[0,0,0],start:1.0,ramp:2.0,end:null}}"
    run = compose_run(
        [
            f"plant={plant}",
            "viz=none",
            "scenario=walk_forward",
            f"scenario.name=sweep_{direction}",
            f"scenario.formulation={formulation}",
            f"scenario.duration={duration}",
            f"scenario.command.velocity=[{0.1 * ux},{0.1 * uy},0.0]",
            f"scenario.wrenches=[{push}]",
        ]
    )
    return not Loop(make_plant(run), run.wpg, run.scenario).run().outcome.fell


def largest_force(
    formulation: str, direction: str, duration: float, plant: str, tolerance: float, high: float = 200.0
) -> float:
    """Bisection for the largest surviving force [N] in [0, high], to ``tolerance`` [N]."""
    lo, hi = 0.0, high
    if survives(formulation, direction, hi, duration, plant):
        return hi
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if survives(formulation, direction, mid, duration, plant) else (lo, mid)
    return lo


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--duration", type=float, default=12.0, help="episode length [s]")
    parser.add_argument("--plant", default="mujoco", choices=["mujoco", "lipm"])
    parser.add_argument("--tolerance", type=float, default=5.0, help="bisection tolerance [N]")
    args = parser.parse_args()
    results = [
        {
            "direction": d,
            "formulation": f,
            "largest_force_n": largest_force(f, d, args.duration, args.plant, args.tolerance),
        }
        for d in DIRECTIONS
        for f in ("standard", "baseline")
    ]
    if args.json:
        print(json.dumps({"sweep": "largest_push", "plant": args.plant, "results": results}))
        return
    print(f"| direction | standard [N] | baseline [N] |  (walking at 0.1 m/s, {args.duration:g} s, {args.plant})")
    print("|---|---|---|")
    for d in DIRECTIONS:
        row = {r["formulation"]: r["largest_force_n"] for r in results if r["direction"] == d}
        print(f"| {d} | {row['standard']:.0f} | {row['baseline']:.0f} |")


if __name__ == "__main__":
    main()
