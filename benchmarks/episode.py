"""Real-time factor of a whole closed-loop episode on MuJoCo, recording on.

Usage: python benchmarks/episode.py --json [--scenario walk_forward fig3_leader_hands] [--duration 20] [--repeats 3]

Physics at 1 kHz, whole-body IK at 200 Hz, WPG at 10 Hz, rerun recording written to a temporary
folder (the default ``viz=file``), and the same episode without recording. ``real_time_factor`` = simulated
time / wall time of the loop, the median over ``--repeats`` episodes (run alternately with and without the
recording, after a first recorded episode that warms the process up (first allocations, rerun's threads: its
figure is ``first_episode_real_time_factor``, what a ``cowalk`` run sees); each episode's figure in
``real_time_factor_runs``: the machine's speed varies from run to run);
``median_us`` / ``p99_us`` are those of the plant's part of one WPG period (20 control steps with their physics),
over all the episodes; ``mj_step_us``, the median bare ``mj_step`` time measured before each episode, tells how
fast the machine was meanwhile (~26 us on a quiet one here), and ``physics_share`` = real-time factor x bare
``mj_step`` time per simulated ms, the loop's speed relative to bare physics (less sensitive to the host's load).
``time_shares``: where the loop's wall time went (medians over the episodes): ``physics`` (bare ``mj_step`` time
of its steps, = ``physics_share``), ``plant_other`` (the rest of the plant's periods: controller, IK, sensing,
logging), ``wpg`` (the WPG ticks) and ``rest`` (the loop's own work and the recording).
With several scenarios, each case's ``ratio_to_first`` compares its real-time factor with the first scenario's
(the collaboration case ``fig3_leader_hands``, the leader with its partner holding the hands, against
``walk_forward``).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
from report import emit, parser, timing

from sim.config import compose_run
from sim.loop import Loop
from sim.plant import make_plant
from sim.recording import Recorder


class TimedPlant:
    """Wraps a plant to keep the ``clock``'s readings [s] at the start and end of each period it runs (wall time by
    default; benchmarks/episode_cpu.py passes the main thread's CPU time)."""

    def __init__(self, plant, clock=time.perf_counter):
        self.plant, self.clock, self.marks = plant, clock, []

    def __getattr__(self, name):
        return getattr(self.plant, name)

    @property
    def periods(self) -> list[float]:
        """Each period's duration [us]."""
        return [(end - start) * 1e6 for start, end in self.marks]

    def run(self, plan, t0, t1):
        start = self.clock()
        rows = self.plant.run(plan, t0, t1)
        self.marks.append((start, self.clock()))
        return rows


def bare_step_times(plant, n: int, clock=time.perf_counter) -> np.ndarray:
    """The ``clock``'s durations [s] of n bare ``mj_step`` calls on a copy of the plant's scene."""
    data = mujoco.MjData(plant.world.model)
    data.qpos[:], data.ctrl[:] = plant.world.data.qpos, plant.world.data.ctrl
    times = np.empty(n)
    for i in range(n):
        start = clock()
        mujoco.mj_step(plant.world.model, data)
        times[i] = clock() - start
    return times


def mj_step_us(plant) -> float:
    """Median [us] of 500 bare ``mj_step`` calls on a copy of the plant's scene: the machine's speed right now."""
    return float(np.median(bare_step_times(plant, 500))) * 1e6


def run(scenario: str, duration: float, record: bool) -> tuple:
    """One episode: its real-time factor, the plant's period timings [us], whether it fell, its duration [s], the
    bare ``mj_step`` time [us] measured just before it, and its WPG ticks' total time / wall time."""
    cfg = compose_run([f"scenario={scenario}", f"scenario.duration={duration}", "plant=mujoco"])
    plant = TimedPlant(make_plant(cfg))
    plant.start()
    step_us = mj_step_us(plant)
    with tempfile.TemporaryDirectory() as tmp:
        recorder = None
        if record:
            feet = cfg.wpg.feet
            recorder = Recorder(
                Path(tmp) / "recording.rrd",
                "file",
                sole_half=[feet.sole_half_length, feet.sole_half_width],
                com_height=cfg.wpg.model.com_height,
                rate=cfg.viz.rate,  # what a user's run records (viz.rate)
            )
        episode = Loop(plant, cfg.wpg, cfg.scenario, recorder).run()
        if recorder is not None:
            recorder.close()
    out = episode.outcome
    wpg = 1e-3 * out.wpg_tick_ms.total / out.wall_time
    return out.duration / out.wall_time, plant.periods, out.fell, out.duration, step_us, wpg


def summary(scenario: str, solver: str, record: bool, episodes: list[tuple], default: bool) -> dict:
    """The contract's result object of the episodes of one case (``default``: what a user gets)."""
    factors = [e[0] for e in episodes]
    return {
        "case": scenario + ("" if record else "_no_recording"),
        "solver": solver,
        "default": default,
        "real_time_factor": round(float(np.median(factors)), 2),
        "real_time_factor_runs": [round(f, 2) for f in factors],
        **timing(np.concatenate([e[1] for e in episodes])),
        "fell": any(e[2] for e in episodes),
        "duration_s": episodes[0][3],
        "mj_step_us": round(float(np.median([e[4] for e in episodes])), 1),
        "physics_share": round(float(np.median([e[0] * e[4] * 1e-3 for e in episodes])), 3),
        "time_shares": shares(episodes),
    }


def shares(episodes: list[tuple]) -> dict:
    """Median fractions of the loop's wall time: bare physics, the plant's other work, the WPG, the rest."""
    physics = [e[0] * e[4] * 1e-3 for e in episodes]  # rtf x mj_step [us] / 1 ms: the physics' part of the wall
    plant = [1e-6 * float(np.sum(e[1])) * e[0] / e[3] for e in episodes]  # the periods' time / wall time
    wpg = [e[5] for e in episodes]
    out = {
        "physics": np.median(physics),
        "plant_other": np.median(np.subtract(plant, physics)),
        "wpg": np.median(wpg),
        "rest": np.median(1.0 - np.add(plant, wpg)),
    }
    return {k: round(float(v), 3) for k, v in out.items()}


def episode_parser(doc: str, duration: float, count: str, times: int):
    """The episode benchmarks' command line: ``--scenario`` (the first is the reference), ``--duration`` [s] and
    ``--<count>``, the episodes per case."""
    args_parser = parser(doc)
    args_parser.add_argument("--scenario", nargs="+", default=["walk_forward", "fig3_leader_hands"])
    args_parser.add_argument("--duration", type=float, default=duration)
    args_parser.add_argument(f"--{count}", type=int, default=times)
    return args_parser


def add_ratio_to_first(results: list[dict]) -> None:
    """Each case's ``ratio_to_first``: its real-time factor over the first case's."""
    for r in results:
        r["ratio_to_first"] = round(r["real_time_factor"] / results[0]["real_time_factor"], 3)


def main() -> None:
    args = episode_parser(__doc__, 20.0, "repeats", 3).parse_args()
    first = run(args.scenario[0], args.duration, True)  # the process's first episode, as the CLI runs it
    episodes = {(name, record): [] for name in args.scenario for record in (True, False)}
    for _ in range(args.repeats):  # the cases alternate, so that the host's load drifts over all of them alike
        for name, record in episodes:
            episodes[name, record].append(run(name, args.duration, record))
    solver = compose_run([f"scenario={args.scenario[0]}"]).wpg.solver
    results = [
        summary(name, solver, record, runs, default=record and name == args.scenario[0])
        for (name, record), runs in episodes.items()
    ]
    results[0]["first_episode_real_time_factor"] = round(first[0], 2)
    add_ratio_to_first(results)
    emit(
        "episode",
        results,
        args.json,
        lambda r: (
            f"{r['case']}: {r['real_time_factor']}x real time, period median {r['median_us']} us, "
            f"p99 {r['p99_us']} us{' (fell)' if r['fell'] else ''}"
        ),
    )


if __name__ == "__main__":
    main()
