"""Push studies spread over local cores (joblib) or Ray: ``python -m sim.sweep map`` and ``python -m sim.sweep fuzz``.

``map``: the push-tolerance map. For every direction (``--directions``, 16 by default, 0 = +x, counter-clockwise),
application point (``--points``: com, left_hand, right_hand; the ideal plant has only the CoM) and formulation
(standard, baseline), a bisection on the magnitude of a sustained horizontal push, ramped in over 1 s from t = 1 s,
standing (no command), for the largest one survived ``--duration`` seconds. One task per cell (its bisection is
sequential); the cells spread over the launcher. Writes ``tolerance_map.csv`` and ``tolerance_map.png`` (polar) into
``--out``. With ``--onsets K`` the map is measured walking instead (forward at ``--speed``, 0.1 m/s), the push a step
held from K onsets over one gait cycle once the walk is established (2.0 s + k 1.6 s / K), the episode running
``--duration`` past the onset; each cell then reports its worst / median / best threshold over the gait phase.
``--adapt`` runs the push-recovery preset ``gait=adaptive`` (configs/gait/adaptive.yaml: the adaptive gait and its
settings) in every episode of either sweep.

``fuzz``: N random-push episodes drawn from ``--seed``: point, direction, magnitude (0 - ``--max-force``), a step or a
ramped push, held or released, a torque one time in three, a walking command. Reports crashes (an error escaped the
loop), NaN (a row not finite), falls (and those below the map's tolerance, with ``--map``), falls after a tick that
relaxed the leg-reach rows (``qp_relaxed``), the fall rate by push magnitude and the slowest episode. Writes
``fuzz.csv``; the summary is one JSON object on stdout. ``--after S`` starts every push at S [s] or later (the walk
established: 2 s), and each episode records the gait phase of its onset (``onset_phase``, in [0, 1) of the 1.6 s
cycle from the first lift-off); the summary gives the fall rate of 15-45 N pushes.

Launchers: ``--launcher joblib`` (default; ``--jobs`` processes), ``ray`` (a local Ray, or ``--address`` of a cluster;
``pip install 'cowalk[sweep]'``), ``serial``.

Usage: python -m sim.sweep map [--plant mujoco] [--launcher joblib] [--jobs 2] [--out DIR]
       python -m sim.sweep fuzz --episodes 200 [--plant mujoco] [--seed 0] [--map DIR/tolerance_map.csv]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

POINTS = ("com", "left_hand", "right_hand")
FORMULATIONS = ("standard", "baseline")
LAUNCHERS = ("joblib", "ray", "serial")
MAGNITUDE_BINS = (0.0, 25.0, 50.0, 75.0, 100.0, 150.0, 200.0)  # [N] edges of the fall-rate table
FIRST_ONSET, GAIT_CYCLE, FIRST_LIFT = 2.0, 1.6, 0.3  # [s]: the walk established; two steps of the default gait
BAND = (15.0, 45.0)  # [N] the pushes whose fall rate the fuzz summary gives


# --- one episode -----------------------------------------------------------------------------------------------
def episode(overrides: Sequence[str]) -> dict:
    """One headless episode (no recording, no rows kept) composed from hydra ``overrides``: whether it fell, when
    and why, whether any row was not finite (``nan``: the state, the feet, the wrench, the plan; not the measured
    ZMP), the ticks relaxed, the error that escaped the loop, the wall time [s]."""
    from .config import compose_run
    from .loop import Loop
    from .plant import make_plant

    finite = [True]

    def check(rows) -> None:  # not the measured ZMP: NaN by design where the soles carry (almost) no weight
        columns = (rows.com, rows.com_velocity, rows.zmp_planned, rows.wrench, rows.feet, rows.feet_z)
        finite[0] = finite[0] and all(np.isfinite(c).all() for c in columns)

    start = time.perf_counter()
    run = compose_run(["viz=none", *overrides])
    plant = make_plant(run)
    outcome = Loop(plant, run.wpg, run.scenario, sink=check, keep_rows=False).run().outcome
    plant.close()
    return {
        "fell": outcome.fell,
        "fall_time_s": outcome.fall_time,
        "fall_cause": outcome.fall_cause,
        "nan": not finite[0],
        "error": outcome.error,
        "qp_relaxed": outcome.qp_relaxed,
        "qp_failures": outcome.qp_failures,
        "wall_s": time.perf_counter() - start,
    }


def gait(adapt: bool) -> str:
    """The gait preset (configs/gait/): the push-recovery one (``adaptive``) or the paper's (``fixed``)."""
    return "adaptive" if adapt else "fixed"


def _wrench(point: str, force, torque, start: float, ramp: float, end: float | None) -> str:
    f = ",".join(f"{v:.6g}" for v in force)
    n = ",".join(f"{v:.6g}" for v in torque)
    end_text = "null" if end is None else f"{end:.6g}"
    return f"{{point:{point},force:[{f}],torque:[{n}],start:{start:.6g},ramp:{ramp:.6g},end:{end_text}}}"


# --- launchers -------------------------------------------------------------------------------------------------
def launch(function: Callable, tasks: Sequence, launcher: str, jobs: int, address: str | None = None) -> list:
    """``[function(task) for task in tasks]``, spread over ``launcher``: joblib processes, Ray, or in this process.
    Prints the number of tasks done on stderr as they end (joblib's and Ray's own progress)."""
    if launcher == "serial":
        out = []
        for i, task in enumerate(tasks):
            out.append(function(task))
            print(f"\rcowalk: {i + 1} / {len(tasks)} done", end="", file=sys.stderr, flush=True)
        print(file=sys.stderr)
        return out
    if launcher == "joblib":
        from joblib import Parallel, delayed

        return Parallel(n_jobs=jobs, verbose=5)(delayed(function)(task) for task in tasks)
    if launcher == "ray":
        try:
            import ray
        except ModuleNotFoundError:
            sys.exit("cowalk: error: the Ray launcher needs ray: pip install 'cowalk[sweep]'")
        ray.init(address=address, num_cpus=None if address else jobs, ignore_reinit_error=True, log_to_driver=False)
        remote = ray.remote(function)
        pending = {remote.remote(task): i for i, task in enumerate(tasks)}
        out: list = [None] * len(tasks)
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            out[pending.pop(done[0])] = ray.get(done[0])
            print(f"\rcowalk: {len(tasks) - len(pending)} / {len(tasks)} done", end="", file=sys.stderr, flush=True)
        print(file=sys.stderr)
        return out
    raise SystemExit(f"cowalk: error: unknown launcher {launcher!r}; valid launchers: {', '.join(LAUNCHERS)}")


# --- the push-tolerance map ------------------------------------------------------------------------------------
def survives(
    plant: str, formulation: str, point: str, angle: float, force: float, duration: float, walk=None, adapt=False
) -> bool:
    """True when the robot stands ``duration`` [s] under a sustained horizontal push of ``force`` [N] at ``point``
    along ``angle`` [rad], ramped in over 1 s from t = 1 s; with ``walk`` = (speed [m/s], onset [s]), walking forward
    instead, the push a step held from the onset on, for ``duration`` past it. ``adapt``: ``gait=adaptive``."""
    direction = (force * math.cos(angle), force * math.sin(angle), 0.0)
    speed, onset = walk if walk is not None else (0.0, None)
    push = (
        _wrench(point, direction, (0, 0, 0), 1.0, 1.0, None)
        if walk is None
        else _wrench(point, direction, (0, 0, 0), onset, 0.0, None)
    )
    result = episode(
        [
            f"plant={plant}",
            "scenario=walk_forward",
            f"scenario.name=map_{point}",
            f"scenario.formulation={formulation}",
            f"scenario.duration={duration + (onset or 0.0):g}",
            f"scenario.command.velocity=[{speed:g},0.0,0.0]",
            f"scenario.wrenches=[{push}]",
            f"gait={gait(adapt)}",
        ]
    )
    return not (result["fell"] or result["error"])


def _bisect(high: float, resolution: float, alive) -> tuple[float, int]:
    """The largest force in [0, high] [N] for which ``alive(force)`` holds (monotone assumed), to ``resolution``
    [N], and the episodes it took."""
    lo, hi, episodes = 0.0, float(high), 1
    if alive(hi):
        return hi, episodes
    while hi - lo > resolution:
        mid = 0.5 * (lo + hi)
        episodes += 1
        lo, hi = (mid, hi) if alive(mid) else (lo, mid)
    return lo, episodes


def tolerance(cell: tuple) -> dict:
    """One cell of the map: (plant, formulation, point, angle [rad], duration [s], tolerance [N], high [N], onsets
    [s] (empty: standing), speed [m/s], adapt) -> the largest surviving force [N] by bisection in [0, high] (the
    worst over the onsets, with their median and best), and the episodes it took."""
    plant, formulation, point, angle, duration, resolution, high, onsets, speed, adapt = cell
    found, episodes = [], 0
    for onset in onsets or (None,):
        walk = None if onset is None else (speed, onset)
        force, count = _bisect(
            high, resolution, lambda f, w=walk: survives(plant, formulation, point, angle, f, duration, w, adapt)
        )
        found.append(force)
        episodes += count
    row = {
        "plant": plant,
        "formulation": formulation,
        "point": point,
        "direction_deg": round(math.degrees(angle), 6),
        "largest_force_n": min(found),
        "episodes": episodes,
    }
    if onsets:
        row |= {
            "median_force_n": float(np.median(found)),
            "best_force_n": max(found),
            "per_onset_n": " ".join(f"{o:g}:{f:g}" for o, f in zip(onsets, found, strict=True)),
        }
    return row


def tolerance_map(args) -> dict:
    points = [p for p in args.points.split(",") if p]
    if args.plant == "lipm" and points != ["com"]:
        points = ["com"]  # the ideal plant has no hands
    angles = [2.0 * math.pi * k / args.directions for k in range(args.directions)]
    onsets = tuple(round(FIRST_ONSET + k * GAIT_CYCLE / args.onsets, 6) for k in range(args.onsets))
    cells = [
        (args.plant, f, p, a, args.duration, args.tolerance, args.high, onsets, args.speed, args.adapt)
        for f in FORMULATIONS
        for p in points
        for a in angles
    ]
    start = time.perf_counter()
    results = launch(tolerance, cells, args.launcher, args.jobs, args.address)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    _write_csv(out / "tolerance_map.csv", results)
    how = f"walking {args.speed:g} m/s, worst of {args.onsets} onsets" if onsets else f"standing {args.duration:g} s"
    plot_map(results, out / "tolerance_map.png", f"push tolerance, {args.plant}, {how}{', adaptive' * args.adapt}")
    summary = {
        f"{f}/{p}": {
            "min_n": min(r["largest_force_n"] for r in results if (r["formulation"], r["point"]) == (f, p)),
            "max_n": max(r["largest_force_n"] for r in results if (r["formulation"], r["point"]) == (f, p)),
        }
        for f in FORMULATIONS
        for p in points
    }
    if onsets:  # over the directions: the worst phase's, the median phase's and the best phase's range
        for f in FORMULATIONS:
            for p in points:
                cell = [r for r in results if (r["formulation"], r["point"]) == (f, p)]
                for key in ("median_force_n", "best_force_n"):
                    values = [r[key] for r in cell]
                    summary[f"{f}/{p}"][key.replace("_force_n", "")] = {"min_n": min(values), "max_n": max(values)}
    return {
        "sweep": "tolerance_map",
        "plant": args.plant,
        "onsets": list(onsets),
        "adapt": args.adapt,
        "gait": gait(args.adapt),
        "launcher": args.launcher,
        "cells": len(cells),
        "episodes": sum(r["episodes"] for r in results),
        "wall_s": time.perf_counter() - start,
        "summary": summary,
        "csv": str(out / "tolerance_map.csv"),
    }


def plot_map(results: list[dict], path: Path, title: str) -> None:
    """A polar plot per application point: the largest force survived [N] against the push direction."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points = list(dict.fromkeys(r["point"] for r in results))
    fig, axes = plt.subplots(1, len(points), subplot_kw={"projection": "polar"}, figsize=(4.5 * len(points), 4.6))
    for ax, point in zip(np.atleast_1d(axes), points, strict=True):
        for formulation, style in zip(FORMULATIONS, ("-o", "--s"), strict=True):
            rs = sorted(
                (r for r in results if (r["point"], r["formulation"]) == (point, formulation)),
                key=lambda r: r["direction_deg"],
            )
            if not rs:
                continue
            theta = np.radians([r["direction_deg"] for r in rs] + [rs[0]["direction_deg"]])
            force = [r["largest_force_n"] for r in rs] + [rs[0]["largest_force_n"]]
            ax.plot(theta, force, style, ms=3, label=formulation)
        ax.set_title(f"{point} [N]", fontsize=10)
        ax.legend(loc="lower left", fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- the fuzz --------------------------------------------------------------------------------------------------
def draw(rng: np.random.Generator, plant: str, max_force: float, duration: float, after: float = 0.5) -> dict:
    """One random episode: push point, direction [rad], magnitude [N], step or ramped, held or released, a torque
    [N m] one time in three, a walking command [m/s, m/s, rad/s] within what the steps reach; the push starts in
    [after, max(after, duration / 2)] [s]."""
    point = "com" if plant == "lipm" else POINTS[int(rng.integers(len(POINTS)))]
    angle = float(rng.uniform(0.0, 2.0 * math.pi))
    magnitude = float(rng.uniform(0.0, max_force))
    step = bool(rng.random() < 0.5)
    ramp = 0.0 if step else float(rng.uniform(0.2, 2.0))
    start = float(rng.uniform(after, max(after, duration / 2.0)))
    end = None if rng.random() < 0.5 else start + ramp + float(rng.uniform(0.2, 2.0))
    torque = np.zeros(3)
    if rng.random() < 1.0 / 3.0:
        torque = rng.normal(size=3)
        torque *= float(rng.uniform(0.0, 15.0)) / np.linalg.norm(torque)
    command = (float(rng.uniform(-0.1, 0.2)), float(rng.uniform(-0.08, 0.08)), float(rng.uniform(-0.3, 0.3)))
    return {
        "point": point,
        "direction_deg": math.degrees(angle),
        "force_n": magnitude,
        "kind": "step" if step else "ramp",
        "start_s": start,
        "onset_phase": ((start - FIRST_LIFT) % GAIT_CYCLE) / GAIT_CYCLE,
        "ramp_s": ramp,
        "end_s": end,
        "torque_nm": float(np.linalg.norm(torque)),
        "torque": torque.tolist(),
        "command": command,
    }


def fuzz_seed(seed: int, index: int) -> int:
    """The scenario seed of fuzz episode ``index`` drawn from ``seed`` (each episode its own)."""
    return seed * 100_003 + index


def fuzz_overrides(index: int, plant: str, push: dict, duration: float, seed: int, adapt: bool) -> list[str]:
    """The hydra overrides of fuzz episode ``index``: walk_forward on ``plant`` for ``duration`` [s] with the
    draw's walking command and push (:func:`draw`), ``gait=adaptive`` when ``adapt``."""
    a = math.radians(push["direction_deg"])
    force = (push["force_n"] * math.cos(a), push["force_n"] * math.sin(a), 0.0)
    wrench = _wrench(push["point"], force, push["torque"], push["start_s"], push["ramp_s"], push["end_s"])
    vx, vy, w = push["command"]
    return [
        f"plant={plant}",
        "scenario=walk_forward",
        f"scenario.name=fuzz_{index}",
        f"scenario.duration={duration:g}",
        f"scenario.seed={seed}",
        f"scenario.command.velocity=[{vx:.6g},{vy:.6g},{w:.6g}]",
        f"scenario.wrenches=[{wrench}]",
        f"gait={gait(adapt)}",
    ]


def fuzz_episode(task: tuple) -> dict:
    """One fuzz episode: (index, plant, draw, duration [s], seed[, adapt]) -> the draw and the episode's result."""
    index, plant, push, duration, seed, *rest = task
    try:
        result = episode(fuzz_overrides(index, plant, push, duration, seed, bool(rest and rest[0])))
    except Exception as exc:  # noqa: BLE001 - a crash of the episode's set-up is what the fuzz reports
        result = {"fell": False, "nan": False, "error": f"{type(exc).__name__}: {exc}", "qp_relaxed": 0, "wall_s": 0.0}
    return {"episode": index, **{k: v for k, v in push.items() if k != "torque"}, **result}


def map_tolerance(table: list[dict], point: str, direction_deg: float) -> float | None:
    """The standard formulation's tolerance [N] at the map's direction nearest ``direction_deg`` for ``point``."""
    rows = [r for r in table if r["formulation"] == "standard" and r["point"] == point]
    if not rows:
        return None

    def gap(r: dict) -> float:
        return abs(math.remainder(float(r["direction_deg"]) - direction_deg, 360.0))

    return float(min(rows, key=gap)["largest_force_n"])


def fuzz(args) -> dict:
    rng = np.random.default_rng(args.seed)
    draws = [draw(rng, args.plant, args.max_force, args.duration, args.after) for _ in range(args.episodes)]
    tasks = [(i, args.plant, d, args.duration, fuzz_seed(args.seed, i), args.adapt) for i, d in enumerate(draws)]
    start = time.perf_counter()
    results = launch(fuzz_episode, tasks, args.launcher, args.jobs, args.address)
    table = []
    if args.map:
        with open(args.map) as f:
            table = list(csv.DictReader(f))
    for r in results:
        limit = map_tolerance(table, r["point"], r["direction_deg"]) if table else None
        r["map_tolerance_n"] = limit
        r["fell_below_map"] = bool(r["fell"] and limit is not None and r["force_n"] < limit)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    _write_csv(out / "fuzz.csv", [{**r, "command": " ".join(f"{v:.3g}" for v in r["command"])} for r in results])
    falls = [r for r in results if r["fell"]]
    slowest = max(results, key=lambda r: r["wall_s"])
    by_magnitude = []
    for lo, hi in zip(MAGNITUDE_BINS[:-1], MAGNITUDE_BINS[1:], strict=True):
        inside = [r for r in results if lo <= r["force_n"] < hi]
        if inside:
            fell = [r for r in inside if r["fell"]]
            by_magnitude.append(
                {
                    "force_n": f"{lo:g}-{hi:g}",
                    "episodes": len(inside),
                    "falls": len(fell),
                    "fall_rate": len(fell) / len(inside),
                    "step_falls": sum(r["kind"] == "step" for r in fell),
                }
            )
    return {
        "sweep": "fuzz",
        "plant": args.plant,
        "launcher": args.launcher,
        "seed": args.seed,
        "episodes": len(results),
        "crashes": sum(bool(r["error"]) for r in results),
        "nan": sum(bool(r["nan"]) for r in results),
        "falls": len(falls),
        "falls_below_map": sum(r["fell_below_map"] for r in results) if table else None,
        "falls_after_qp_relaxed": sum(r["qp_relaxed"] > 0 for r in falls),
        "episodes_with_qp_relaxed": sum(r["qp_relaxed"] > 0 for r in results),
        "fall_rate_by_force": by_magnitude,
        "band_n": list(BAND),
        "band_episodes": len(band := [r for r in results if BAND[0] <= r["force_n"] < BAND[1]]),
        "band_falls": sum(r["fell"] for r in band),
        "adapt": args.adapt,
        "gait": gait(args.adapt),
        "after_s": args.after,
        "slowest": {"episode": slowest["episode"], "wall_s": slowest["wall_s"]},
        "wall_s": time.perf_counter() - start,
        "csv": str(out / "fuzz.csv"),
    }


def _write_csv(path: Path, rows: list[dict]) -> None:
    names: list[str] = []
    for row in rows:
        names += [k for k in row if k not in names]
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=names)
        writer.writeheader()
        writer.writerows(rows)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m sim.sweep", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name in ("map", "fuzz"):
        p = sub.add_parser(name)
        p.add_argument("--plant", default="mujoco", choices=["mujoco", "mujoco_realistic", "lipm"])
        p.add_argument("--launcher", default="joblib", choices=LAUNCHERS)
        p.add_argument("--jobs", type=int, default=2, help="processes (joblib) or CPUs of a local Ray")
        p.add_argument("--address", default=None, help="a Ray cluster's address (ray launcher)")
        p.add_argument("--out", default=f"{name}_out", help="folder of the CSV (and plot)")
        p.add_argument("--adapt", action="store_true", help="the push-recovery preset gait=adaptive (configs/gait/)")
    m = sub.choices["map"]
    m.add_argument("--directions", type=int, default=16)
    m.add_argument("--points", default=",".join(POINTS))
    m.add_argument("--duration", type=float, default=6.0, help="episode length [s]")
    m.add_argument("--tolerance", type=float, default=10.0, help="bisection resolution [N]")
    m.add_argument("--high", type=float, default=300.0, help="largest force tried [N]")
    m.add_argument("--onsets", type=int, default=0, help="walking, K step-push onsets over a gait cycle (0: standing)")
    m.add_argument("--speed", type=float, default=0.1, help="walking speed with --onsets [m/s]")
    f = sub.choices["fuzz"]
    f.add_argument("--episodes", type=int, default=200)
    f.add_argument("--seed", type=int, default=0)
    f.add_argument("--duration", type=float, default=6.0, help="episode length [s]")
    f.add_argument("--max-force", type=float, default=150.0, help="[N]")
    f.add_argument("--map", default=None, help="tolerance_map.csv to compare the falls against")
    f.add_argument("--after", type=float, default=0.5, help="earliest push start [s] (2: the walk established)")
    args = parser.parse_args(argv)
    report = tolerance_map(args) if args.command == "map" else fuzz(args)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
