"""Time one whole-body IK tick during a synthetic walking motion.

`python benchmarks/ik_tick.py --json` prints one JSON object (see ARCHITECTURE.md).
The motion: CoM swaying and moving forward at 0.1 m/s, one swing foot on a 0.7 s
minimum-jerk swing with a 0.05 m apex, both hands tracked, 200 Hz ticks. max_error is the
largest CoM tracking error [m] over the run. ``--kernels numpy`` times the direct path with
wholebody.ik.FrameErrors instead of mink's C Lie kernels (what it does without them).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from report import emit, parser, timing

from wholebody import ik as ik_module
from wholebody.ik import IKTargets, SoleTarget, WholeBodyIK
from wholebody.model import RobotModel
from wholebody.swing import SwingTrajectory

SCENE = Path(__file__).resolve().parents[1] / "models" / "hrp4like" / "scene.xml"


def run(robot: RobotModel, solver: str, ticks: int, dt: float = 0.005) -> dict:
    ik = WholeBodyIK(robot, solver=solver)
    start = ik.current_targets()
    c0 = start.com.copy()
    left0 = start.left_sole.position.copy()
    swing = SwingTrajectory(0.0, left0, 0.0, 0.7, left0 + np.array([0.2, 0.0, 0.0]), 0.0, height=0.05)
    hands = [ik.site_position("left_hand"), ik.site_position("right_hand")]
    times = np.empty(ticks)
    parts = np.empty((ticks, 3))
    err = 0.0
    targets = IKTargets(
        com=c0.copy(),
        left_sole=SoleTarget(left0.copy()),
        right_sole=start.right_sole,
        left_hand=hands[0].copy(),
        right_hand=hands[1].copy(),
    )
    for k in range(ticks):
        t = (k % 140) * dt  # 0.7 s swing, repeated
        targets.com = c0 + np.array([0.1 * t, 0.02 * np.sin(2 * np.pi * t / 0.7), 0.0])
        targets.left_sole.position, _ = swing.sample(t)
        targets.left_hand = hands[0] + np.array([0.1 * t, 0.0, 0.0])
        targets.right_hand = hands[1] + np.array([0.1 * t, 0.0, 0.0])
        t0 = time.perf_counter()
        ik.step(targets, dt)
        times[k] = time.perf_counter() - t0
        parts[k] = (ik.timing.build, ik.timing.solve, ik.timing.integrate)
        if k > 20:
            err = max(err, float(np.linalg.norm(ik.com() - targets.com)))
    times = times[50:] * 1e6
    build_us, solve_us, integrate_us = (round(float(v), 1) for v in np.median(parts[50:], axis=0) * 1e6)
    return {
        "case": "ik",
        "solver": solver,
        "default": solver == "daqp",
        **timing(times),
        "max_error": err,
        "build_us": build_us,
        "solve_us": solve_us,
        "integrate_us": integrate_us,
    }


def main() -> None:
    args_parser = parser(__doc__)
    args_parser.add_argument("--ticks", type=int, default=3000)
    args_parser.add_argument("--kernels", choices=("mink-c", "numpy"), default="mink-c", help="frame error kernels")
    args = args_parser.parse_args()
    if args.kernels == "numpy":
        ik_module._lie = None  # as without mink's C module
    robot = RobotModel(SCENE)
    results = [run(robot, s, args.ticks) for s in ("daqp", "mink:daqp", "mink:proxqp")]
    emit(
        "ik_tick",
        results,
        args.json,
        lambda r: (
            f"{r['solver']:12s} median {r['median_us']:7.1f} us  p99 {r['p99_us']:7.1f} us  "
            f"CoM error {r['max_error']:.2e} m"
        ),
    )


if __name__ == "__main__":
    main()
