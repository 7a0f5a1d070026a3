"""Time one WPG tick (build + solve + verification) on a closed-loop walk of the ideal plant.

Usage: python benchmarks/wpg_tick.py --json [--ticks 400] [--formulation standard]

Each solver replays the same walk (forward at 0.2 m/s after a 150 N push ramps in); every tick is
timed with perf_counter. ``max_error`` is the largest |x - x_ref| over the ticks, x_ref being an
exact solve of the KKT system on the active set of a tight reference answer.
"""

from __future__ import annotations

import time

import numpy as np
from report import emit, parser, timing

from wpg.lipm_plant import LipmPlant
from wpg.mpc import WalkingPatternGenerator, WpgConfig
from wpg.solver import QpProblem, QpSolver


def exact_solution(problem: QpProblem, y: np.ndarray) -> np.ndarray:
    """Solve the equality-constrained KKT system of the active set given by the duals y."""
    active = np.flatnonzero(np.abs(y) > 1e-9)
    Ca = problem.C[active]
    ba = np.where(y[active] > 0, problem.upper[active], problem.lower[active])
    n, m = problem.H.shape[0], len(active)
    K = np.block([[problem.H, Ca.T], [Ca, np.zeros((m, m))]])
    rhs = np.concatenate([-problem.g, ba])
    return np.linalg.lstsq(K, rhs, rcond=None)[0][:n]


def run(solver: str, ticks: int, formulation: str) -> dict:
    config = WpgConfig(solver=solver)
    wpg = WalkingPatternGenerator(config, formulation)
    plant = LipmPlant(config.model, np.zeros((2, 3)))
    reference = QpSolver("daqp")
    times, errors, build, solve, answers = [], [], [], [], []
    for i in range(ticks):
        t = i * config.period
        push = np.array([150.0, 0, 0, 0, 0, 0]) * min(max((t - 1.0) / 3.0, 0.0), 1.0)
        start = time.perf_counter()
        plan = wpg.tick(t, plant.state, push, (0.2, 0.0, 0.0))
        times.append((time.perf_counter() - start) * 1e6)
        build.append(plan.build_us)
        solve.append(plan.solve_us)
        answers.append((wpg.last_problem, plan.solution.x))
        plant.advance(plan.jerk[0], config.period)
    for problem, x in answers:  # accuracy, after the timing so that it does not disturb it
        ref = reference.solve(problem)
        errors.append(float(np.max(np.abs(x - exact_solution(problem, ref.y)))))
    warm = np.array(times[20:])  # after the caches have filled
    return {
        "case": formulation,
        "solver": solver,
        "default": solver == WpgConfig().solver,
        **timing(warm),
        "max_error": float(max(errors)),
        "build_median_us": round(float(np.median(build[20:])), 1),
        "solve_median_us": round(float(np.median(solve[20:])), 1),
        "ticks": ticks,
    }


def main() -> None:
    args_parser = parser(__doc__)
    args_parser.add_argument("--ticks", type=int, default=400)
    args_parser.add_argument("--formulation", default="standard")
    args = args_parser.parse_args()
    results = [run(solver, args.ticks, args.formulation) for solver in ("proxsuite", "daqp")]
    emit(
        "wpg_tick",
        results,
        args.json,
        lambda r: (
            f"{r['case']:>10} {r['solver']:>10}: median {r['median_us']} us, p99 {r['p99_us']} us, "
            f"max error {r['max_error']:.2e} (build {r['build_median_us']}, solve {r['solve_median_us']})"
        ),
    )


if __name__ == "__main__":
    main()
