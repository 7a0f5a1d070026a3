"""Physics step timing of the hrp4like scene while standing at 1 kHz.

Cases:
- ``physics`` (default): ``World.step()`` with a wrench schedule active (a ramped force at the CoM and one at
  the left hand), i.e. mj_step1 + wrench application + mj_step2, as the loop runs it.
- ``raw_mj_step``: bare ``mujoco.mj_step`` on the same scene, for comparison.

Usage: ``python benchmarks/physics.py --json`` prints one JSON object; without ``--json`` a short table.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
from report import emit, parser, timing

from sim.world import World
from sim.wrenches import WrenchEvent, WrenchSchedule


def _stats(ns: np.ndarray) -> dict[str, float]:
    return {**timing(ns / 1e3), "steps": int(ns.size)}


def time_world(steps: int, warmup: int) -> dict[str, float]:
    """Per-step time of World.step() with wrenches applied."""
    schedule = WrenchSchedule(
        [
            WrenchEvent("com", [10.0, 0.0, 0.0], start=0.0, ramp=1.0),
            WrenchEvent("left_hand", [0.0, 0.0, -5.0], start=0.0, ramp=1.0),
        ]
    )
    world = World(schedule=schedule)
    world.step(warmup)
    out = np.empty(steps, dtype=np.int64)
    clock = time.perf_counter_ns
    for i in range(steps):
        t0 = clock()
        world.step()
        out[i] = clock() - t0
    if world.fall_cause() is not None:
        raise RuntimeError(f"the robot fell during the benchmark: {world.fall_cause()}")
    return _stats(out)


def time_raw(steps: int, warmup: int) -> dict[str, float]:
    """Per-step time of bare mujoco.mj_step."""
    world = World()
    model, data = world.model, world.data
    for _ in range(warmup):
        mujoco.mj_step(model, data)
    out = np.empty(steps, dtype=np.int64)
    clock = time.perf_counter_ns
    step = mujoco.mj_step
    for i in range(steps):
        t0 = clock()
        step(model, data)
        out[i] = clock() - t0
    return _stats(out)


def main() -> None:
    """Run both cases and print the results."""
    args_parser = parser(__doc__)
    args_parser.add_argument("--steps", type=int, default=5000, help="timed steps per case")
    args_parser.add_argument("--warmup", type=int, default=500, help="untimed steps first")
    args = args_parser.parse_args()
    results = [
        {"case": "physics", "solver": "mujoco", "default": True, **time_world(args.steps, args.warmup)},
        {"case": "raw_mj_step", "solver": "mujoco", "default": False, **time_raw(args.steps, args.warmup)},
    ]
    emit(
        "physics",
        results,
        args.json,
        lambda r: f"{r['case']:12s} median {r['median_us']:7.1f} us  p99 {r['p99_us']:7.1f} us  ({r['steps']} steps)",
    )


if __name__ == "__main__":
    main()
