"""Real-time factor of a whole closed-loop episode on MuJoCo, recording on.

Usage: python benchmarks/episode.py --json [--scenario walk_forward] [--duration 20]

Physics at 1 kHz, whole-body IK at 200 Hz, WPG at 10 Hz, rerun recording written to a temporary
folder (the default ``viz=file``). ``real_time_factor`` = simulated time / wall time of the loop;
``median_us`` / ``p99_us`` are those of one WPG period of the loop (tick + 20 control steps + physics).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
from report import emit, parser, timing

from sim.config import compose_run
from sim.loop import Loop
from sim.plant import make_plant
from sim.recording import Recorder


class TimedPlant:
    """Wraps a plant to time each period it runs."""

    def __init__(self, plant):
        self.plant, self.periods = plant, []

    def __getattr__(self, name):
        return getattr(self.plant, name)

    def run(self, plan, t0, t1):
        start = time.perf_counter()
        rows = self.plant.run(plan, t0, t1)
        self.periods.append((time.perf_counter() - start) * 1e6)
        return rows


def run(scenario: str, duration: float, record: bool) -> dict:
    cfg = compose_run([f"scenario={scenario}", f"scenario.duration={duration}", "plant=mujoco"])
    plant = TimedPlant(make_plant(cfg))
    with tempfile.TemporaryDirectory() as tmp:
        recorder = None
        if record:
            feet = cfg.wpg.feet
            recorder = Recorder(
                Path(tmp) / "recording.rrd",
                "file",
                sole_half=[feet.sole_half_length, feet.sole_half_width],
                com_height=cfg.wpg.model.com_height,
            )
        episode = Loop(plant, cfg.wpg, cfg.scenario, recorder).run()
        if recorder is not None:
            recorder.close()
    out = episode.outcome
    periods = np.array(plant.periods)
    return {
        "case": scenario + ("" if record else "_no_recording"),
        "solver": cfg.wpg.solver,
        "default": record,
        "real_time_factor": round(out.duration / out.wall_time, 2),
        **timing(periods),
        "fell": out.fell,
        "duration_s": out.duration,
    }


def main() -> None:
    args_parser = parser(__doc__)
    args_parser.add_argument("--scenario", default="walk_forward")
    args_parser.add_argument("--duration", type=float, default=20.0)
    args = args_parser.parse_args()
    results = [run(args.scenario, args.duration, record) for record in (True, False)]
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
