"""Time one WPG tick (build + solve + verification) on a closed-loop walk of the ideal plant.

Usage: python benchmarks/wpg_tick.py --json [--ticks 400] [--case standard follower leader]

Cases, each replayed by every solver; every tick is timed with perf_counter:
- ``standard``: forward at 0.2 m/s after a 150 N push ramps in;
- ``standard_adaptive``: the same walk with ``WpgConfig(viability=True, gait=GaitTiming(adapt=True))`` (the
  terminal capture point in every QP, candidate step timings solved when a plan cannot end capturable);
  ``ratio_to_standard`` is the issue's speed criterion (<= 2.5);
- ``follower``: critically damped, k = 50 N/m, a 10 N push ramping in over 1 s (the paper's Fig. 2);
- ``leader``: 1 m forward in 10 s with the wrench as a QP variable, +-20 N, +-20 N m (Fig. 3; ~100 variables),
  its wrench reference realised by the plant;
- ``leader_measured_fz``: the same leader with a vertical force f^z measured at the hands that changes every
  tick (around -10 N, +-2 N and noise, as the wrist sensors of ``fig3_leader_hands`` on MuJoCo): new ZMP
  heights (eq. 6) every tick.
``max_error`` is the largest |x - x_ref| over the ticks, x_ref being an exact solve of the KKT system on the
active set of a tight reference answer. ``ratio_to_standard`` compares medians of the same run and solver.
"""

from __future__ import annotations

import time

import numpy as np
from report import emit, parser, timing

from wpg.formulations import Weights, make_formulation
from wpg.gait import GaitTiming
from wpg.lipm_plant import LipmPlant
from wpg.mpc import WalkingPatternGenerator, WpgConfig
from wpg.solver import QpProblem, QpSolver
from wpg.terms import Impedance, WrenchBox
from wpg.trajectory import ComTrajectory

CASES = ("standard", "standard_adaptive", "follower", "leader", "leader_measured_fz")


def setup(case: str, config: WpgConfig):
    """The WPG of a case, its applied wrench (t, plan) -> (6,) and its velocity command."""
    if case in ("standard", "standard_adaptive"):
        push = np.array([150.0, 0, 0, 0, 0, 0])
        return WalkingPatternGenerator(config), lambda t, plan: push * min(max((t - 1.0) / 3.0, 0.0), 1.0), (0.2, 0, 0)
    if case == "follower":
        form = make_formulation("follower", config.weights, impedance=Impedance(50.0))
        push = np.array([10.0, 0, 0, 0, 0, 0])
        return WalkingPatternGenerator(config, form), lambda t, plan: push * min(max(t - 1.0, 0.0), 1.0), (0, 0, 0)
    weights = Weights(jerk=10.0, wrench=1e-4)
    trajectory = ComTrajectory([[0.0, 0.0], [1.0, 0.0]], 10.0, start_time=1.0)
    form = make_formulation("leader", weights, trajectory=trajectory, wrench_bounds=WrenchBox(20.0, 20.0))
    realised = lambda t, plan: np.zeros(6) if plan is None else plan.sample_wrench(t)[0]  # noqa: E731
    if case == "leader_measured_fz":
        noise = np.random.default_rng(0)

        def measured(t, plan):
            wrench = realised(t, plan).copy()
            wrench[2] = -10.0 + 2.0 * np.sin(3.0 * t) + noise.normal(0.0, 0.5)  # [N]
            return wrench

        return WalkingPatternGenerator(config, form), measured, (0, 0, 0)
    return WalkingPatternGenerator(config, form), realised, (0, 0, 0)


def exact_solution(problem: QpProblem, y: np.ndarray) -> np.ndarray:
    """Solve the equality-constrained KKT system of the active set given by the duals y."""
    active = np.flatnonzero(np.abs(y) > 1e-9)
    Ca = problem.C[active]
    ba = np.where(y[active] > 0, problem.upper[active], problem.lower[active])
    n, m = problem.H.shape[0], len(active)
    K = np.block([[problem.H, Ca.T], [Ca, np.zeros((m, m))]])
    rhs = np.concatenate([-problem.g, ba])
    return np.linalg.lstsq(K, rhs, rcond=None)[0][:n]


def run(solver: str, ticks: int, case: str) -> dict:
    adaptive = dict(viability=True, gait=GaitTiming(adapt=True)) if case == "standard_adaptive" else {}
    config = WpgConfig(solver=solver, **adaptive)
    wpg, wrench_at, command = setup(case, config)
    plant = LipmPlant(config.model, np.zeros((2, 3)))
    reference = QpSolver("daqp")
    times, errors, build, solve, answers = [], [], [], [], []
    for i in range(ticks):
        t = i * config.period
        push = wrench_at(t, wpg.plan)
        start = time.perf_counter()
        plan = wpg.tick(t, plant.state, push, command)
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
        "case": case,
        "solver": solver,
        "default": solver == WpgConfig().solver,
        **timing(warm),
        "max_error": float(max(errors)),
        "build_median_us": round(float(np.median(build[20:])), 1),
        "solve_median_us": round(float(np.median(solve[20:])), 1),
        "ticks": ticks,
        "variables": int(wpg.last_problem.size[0]),
        "relaxations": wpg.relaxations,
        "nonviable": wpg.nonviable,
        "retimings": wpg.retimings,
    }


def main() -> None:
    args_parser = parser(__doc__)
    args_parser.add_argument("--ticks", type=int, default=400)
    args_parser.add_argument("--case", nargs="+", default=list(CASES), choices=CASES)
    args = args_parser.parse_args()
    results = [run(solver, args.ticks, case) for case in args.case for solver in ("proxsuite", "daqp")]
    standard = {r["solver"]: r["median_us"] for r in results if r["case"] == "standard"}
    for r in results:
        if r["solver"] in standard:
            r["ratio_to_standard"] = round(r["median_us"] / standard[r["solver"]], 2)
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
