"""Push recovery: the largest step push held at the CoM that the walk survives, per direction, on either plant.

Usage: python benchmarks/push_recovery.py --json [--onsets 8] [--cases fixed adaptive] [--tolerance 2.5] [--scan 2.5]
       python benchmarks/push_recovery.py --json --plant mujoco [--onsets 4] [--tolerance 5] [--scan 5] [--jobs 2]
           [--windows 4 8] [--state-feedback 0.3] [--swing-speed 0.8] [--set wpg.gait.retarget_speed=0.4 ...]
           [--directions +y,-x] [--onset-indices 0 3]

Walking forward at 0.1 m/s (standard formulation, the default gait), a horizontal force of magnitude F [N] is
applied at the CoM from an onset on and held (the constant prediction then knows it exactly from the onset's
tick on: onsets are whole ticks, 2.0 s + k 1.6 s / onsets, k = 0 .. onsets - 1, one gait cycle). The episode
runs 4 s past the onset on :class:`wpg.lipm_plant.LipmPlant`, each tick playing the plan's first jerk; a failed
tick plays the previous plan.

Survives: over every sub-step (10 a tick) (1) a plan covers the time (no QP failure exhausts it), (2) the CoM's
ground projection stays within 1 m of a sole on the ground, and (3) the plant's true ZMP (eq. 6, the applied
wrench) lies within 1 cm of the support polygon, the convex hull of the full soles on the ground
(``sole_half_length`` x ``sole_half_width``, no margins), but in the first period after the onset: the plant's
CoM acceleration is continuous (jerk input, eq. 8), so its ZMP jumps by ``c^z F / (m g)`` when the push arrives
(eq. 6) and the plan can only bring it back into the support by the next sample. With ``--reach``, also (4)
at every tick, every sole on the ground over the period that ends there within the leg's reach of the CoM plus
1 cm (``|R^T (p - c)| <= (reach_x, reach_y)``: the sampled rows of ``LegReach``, which the default WPG drops
and a least-bad plan may violate). The threshold is found by
bisection on F in [0, 250] N to ``--tolerance`` (survival is taken as monotone in F): the largest F that survived.

``--scan STEP``: survival is not monotone in F (MuJoCo, -x from 2.8 s: 50 N survives, 55 N falls, 85 N survives),
so a bisection's figure can exceed a push that fells the robot. The scan runs F = STEP, 2 STEP, ... (<= the
ceiling) upward per onset and window until its first fall: ``holds`` is the largest grid force below it, every grid
force up to it survived (0 if STEP falls, the grid's top if none does). With it the figures (worst / median / best,
per onset) are the scan's (``method`` "scan"; the first fall per onset with cause and time, the forces run), the
bisection's, on the same episodes, under ``bisection``; without it, the bisection's (``method`` "bisection").

Cases (:data:`CASES`, hydra overrides; on the ideal plant the WpgConfig they compose to, :func:`wpg_config`):
``fixed`` is the default WPG (``gait=fixed``: the paper's QP; an infeasible tick is solved again without the leg's
reach); ``viable`` sets ``WpgConfig(viability=True)`` (terminal capture point, least-bad plan instead of dropped
bounds; ideal plant only); ``adaptive`` is the push-recovery preset ``gait=adaptive`` (configs/gait/adaptive.yaml:
``wpg.gait.adapt``, the next steps re-timed when no plan of the timing in force ends capturable, with the settings
chosen on MuJoCo, each with its reason in that file; ``plant.state_feedback`` applies on MuJoCo only);
``adaptive_bare`` is ``wpg.gait.adapt=true`` alone. Per case and direction: worst / median / best threshold over the
onsets [N], and the thresholds per onset, of the longest window on top; ``windows_s`` and ``by_window``, each
window's figures (with the fall cause and time of the smallest push found to fell the robot within it, and with
``--scan`` the forces run and the bisection's figures; the ideal plant has one window, 4 s; its older JSON files,
benchmarks/results/push_recovery_lipm_preset*.json, have that window's entries on top and no ``by_window``).
``limits`` gives the capture-point arithmetic of the issue for comparison, from the case's feet (the preset's lateral
margin widens the ZMP box).

``--plant mujoco``: the same walk and push on the MuJoCo robot (``scenario=walk_forward``, command 0.1 m/s, the push
a step wrench at the CoM from the onset on, held; cases ``fixed``, ``adaptive``, ``adaptive_bare``), 4 onsets over
the gait cycle by default, bisection in [0, 160] N to 5 N; survives a window w = no fall (``sim.plant`` fall causes:
trunk tilt, base height, ...) up to w past the onset, nor error (its time is not recorded: one anywhere in the
episode fails every window). Every episode runs to the longest window (``--windows``, default 4 and 8 s: 4 s hides
falls of a robot that stumbles on over re-timed steps, 35 N +y from 2.0 s fell 4.5 s past the onset; 8 s is five
steps with the push held), the windows' bisections (and scans) share the episodes. ``--state-feedback k`` sets
``plant.state_feedback`` (share of the measured CoM error fed into the WPG's state, default 0.1, the preset's 0.3)
for every case, on top of the case's settings, ``--swing-speed v`` the adaptive gaits' ``wpg.gait.swing_speed``,
``--set`` any hydra overrides for every case (on top too; on the ideal plant those of its WPG, ``wpg.*``);
``--directions`` and ``--onset-indices`` (k of the onsets) run a subset."""

from __future__ import annotations

import dataclasses
import functools
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from report import emit, parser

from sim.metrics import distance_outside, support_polygon
from wpg.errors import QpError, WpgError
from wpg.gait import rotation
from wpg.lipm_plant import LipmPlant
from wpg.mpc import WalkingPatternGenerator, WpgConfig

CASES = {  # hydra overrides of each case (configs/gait/); "viable" adds WpgConfig(viability=True), no hydra key
    "fixed": ("gait=fixed",),
    "viable": ("gait=fixed",),
    "adaptive": ("gait=adaptive",),  # the push-recovery preset
    "adaptive_bare": ("wpg.gait.adapt=true",),  # the adaptive gait alone, every other setting at its default
}
DIRECTIONS = {"+y": (0.0, 1.0), "-y": (0.0, -1.0), "+x": (1.0, 0.0), "-x": (-1.0, 0.0)}
SPEED, FIRST_ONSET, AFTER, CEILING = 0.1, 2.0, 4.0, 250.0
MUJOCO_CASES, MUJOCO_CEILING, MUJOCO_WINDOWS = ("fixed", "adaptive", "adaptive_bare"), 160.0, (4.0, 8.0)


def wpg_config(case: str, overrides=(), plant: str = "lipm") -> WpgConfig:
    """The WPG of ``case`` as ``cowalk plant=PLANT`` composes it from the case's overrides and then ``overrides``
    (one source of the presets' values: configs/gait/*.yaml)."""
    from sim.config import compose_run

    config = compose_run([f"plant={plant}", *CASES[case], *overrides]).wpg
    return dataclasses.replace(config, viability=True) if case == "viable" else config


def support(plan, t: float, half: np.ndarray) -> tuple[list, np.ndarray]:
    """The soles on the ground at t [s] (footprints) and their hull (:func:`sim.metrics.support_polygon`)."""
    feet = [foot for kind, foot in (plan.foot(side, t) for side in ("left", "right")) if kind == "stance"]
    poses = np.array([[*foot.position, foot.yaw] for foot in feet]).reshape(-1, 3)
    return feet, support_polygon(poses, np.ones(len(feet), dtype=bool), half)


def reachable(plan, t: float, com: np.ndarray, limit: np.ndarray) -> bool:
    """Every sole on the ground over the period that ends at t [s] (by the plan that covered it) within ``limit``
    (x, y) [m] of the CoM, in the sole's frame (the sampled rows of :class:`wpg.terms.LegReach`)."""
    for side in ("left", "right"):
        kind, foot = plan.foot(side, t - 1e-6)
        if kind == "stance" and np.any(np.abs(rotation(foot.yaw).T @ (foot.position - com)) > limit):
            return False
    return True


def lipm_fall(config: WpgConfig, force: float, direction: str, onset: float, reach: bool = False):
    """One episode of the WPG ``config`` (see the module docstring): None when it survives ((4) too with ``reach``),
    else (the criterion that failed, its time [s])."""
    wpg = WalkingPatternGenerator(config)
    half = np.array([config.feet.sole_half_length, config.feet.sole_half_width])
    limit = np.array([config.feet.reach_x, config.feet.reach_y]) + 0.01
    push = np.zeros(6)
    push[:2] = force * np.array(DIRECTIONS[direction])
    plant = LipmPlant(config.model, np.zeros((2, 3)))
    T, substeps = config.period, 10
    for i in range(round((onset + AFTER) / T)):
        t = i * T
        wrench = push if t >= onset - 1e-9 else np.zeros(6)
        if reach and wpg.plan is not None and not reachable(wpg.plan, t, plant.state[:, 0], limit):
            return "a sole out of the leg's reach", t
        try:
            wpg.tick(t, plant.state, wrench, (SPEED, 0.0, 0.0))
        except QpError:
            pass
        plan = wpg.plan
        for s in range(substeps):
            tau = t + s * T / substeps
            try:
                jerk = plan.jerk[min(int((tau - plan.t0) / T + 1e-9), len(plan.jerk) - 1)]
                feet, hull = support(plan, tau, half)
                plan.sample(tau)  # raises once the plan no longer covers tau
            except WpgError:
                return "no plan covers the time", tau
            com = plant.state[:, 0]
            if min(np.linalg.norm(foot.position - com) for foot in feet) > 1.0:
                return "CoM 1 m off the soles", tau
            if not onset <= tau < onset + T and distance_outside(plant.zmp(wrench), hull) > 0.01:
                return "ZMP off the support", tau
            plant.advance(jerk, T / substeps)
    return None


def falls(episode, onset: float):
    """``fall(force, window)``: the fall of the push ``force`` [N] within ``window`` [s] past the onset [s]
    (``{"force_n", "cause", "time_s"}``), None if it survived. ``episode(force)`` runs once per force, whatever the
    windows asked: None (it survived), or the cause and time [s] of its fall (None for an error: it fails every
    window)."""
    run = functools.cache(episode)

    def fall(force: float, window: float) -> dict | None:
        found = run(force)
        if found is None or (found[1] is not None and found[1] >= onset + window + 1e-9):
            return None
        return {"force_n": force, "cause": found[0], "time_s": found[1]}

    return fall


def mujoco_overrides(case: str, force: float, direction: str, onset: float, after: float, overrides=()) -> list[str]:
    """The hydra overrides of one MuJoCo episode (see the module docstring), run ``after`` [s] past the onset: the
    case's, then ``overrides`` on top (``plant.state_feedback=0.3``, ...)."""
    f = force * np.array(DIRECTIONS[direction])
    push = f"{{point:com,force:[{f[0]:.6g},{f[1]:.6g},0],torque:[0,0,0],start:{onset:.6g},ramp:0,end:null}}"
    return [
        "plant=mujoco",
        "scenario=walk_forward",
        f"scenario.duration={onset + after:.6g}",
        f"scenario.command.velocity=[{SPEED},0.0,0.0]",
        f"scenario.wrenches=[{push}]",
        *CASES[case],
        *overrides,
    ]


def mujoco_episode(case: str, force: float, direction: str, onset: float, after: float, overrides=()) -> dict:
    """One MuJoCo episode (:func:`mujoco_overrides`): :func:`sim.sweep.episode`'s summary."""
    from sim.sweep import episode

    return episode(mujoco_overrides(case, force, direction, onset, after, overrides))


def mujoco_fall(case: str, force: float, direction: str, onset: float, after: float, overrides=()):
    """One MuJoCo episode (:func:`mujoco_episode`): None when it survives, else (its fall cause, time [s]), or (its
    error, None)."""
    r = mujoco_episode(case, force, direction, onset, after, overrides)
    if r["error"]:
        return r["error"], None
    return (r["fall_cause"], r["fall_time_s"]) if r["fell"] else None


def bisection(fall, window: float, tolerance: float, ceiling: float) -> tuple[float, dict | None]:
    """The largest F [N] surviving ``window`` by bisection in [0, ceiling] to ``tolerance`` (survival taken as
    monotone in F), and the smallest felling push found (as :func:`scan`'s ``first_fall``; None if the ceiling
    survived)."""
    felled = fall(ceiling, window)
    if felled is None:
        return ceiling, None
    lo, hi = 0.0, ceiling
    while hi - lo > tolerance:
        mid = (lo + hi) / 2.0
        found = fall(mid, window)
        lo, hi, felled = (lo, mid, found) if found else (mid, hi, felled)
    return lo, felled


def scan(fall, window: float, step: float, ceiling: float) -> dict:
    """Forces ``step``, 2 ``step``, ... <= ``ceiling`` [N] upward until the first fall within ``window``: ``holds_n``
    the largest grid force below it (every grid force up to it survived; 0 when ``step`` fells the robot, the grid's
    top when none does), ``first_fall`` (None if none), ``forces_n`` the forces run."""
    forces = [round(step * k, 9) for k in range(1, int(ceiling / step + 1e-9) + 1)]
    for k, force in enumerate(forces):
        felled = fall(force, window)
        if felled:
            return {"holds_n": forces[k - 1] if k else 0.0, "first_fall": felled, "forces_n": forces[: k + 1]}
    return {"holds_n": forces[-1], "first_fall": None, "forces_n": forces}


def thresholds(fall, windows, tolerance: float, step: float | None, ceiling: float) -> dict[str, dict]:
    """Per window w [s] (key ``f"{w:g}"``): ``bisection`` (:func:`bisection`) and with ``step`` ``scan``
    (:func:`scan`), on the same episodes."""
    found = {}
    for w in windows:
        found[f"{w:g}"] = {"bisection": bisection(fall, w, tolerance, ceiling)}
        if step:
            found[f"{w:g}"]["scan"] = scan(fall, w, step, ceiling)
    return found


def lipm_thresholds(config: WpgConfig, direction: str, onset: float, tolerance: float, reach: bool, step=None):
    """:func:`thresholds` on the ideal plant in [0, CEILING], one window (:data:`AFTER`)."""

    def episode(force: float):
        found = lipm_fall(config, force, direction, onset, reach)
        return None if found is None else (found[0], round(found[1], 6))

    return thresholds(falls(episode, onset), (AFTER,), tolerance, step, CEILING)


def mujoco_thresholds(case: str, direction: str, onset: float, tolerance: float, windows, overrides=(), step=None):
    """:func:`thresholds` on MuJoCo in [0, MUJOCO_CEILING]; every episode runs to the longest window."""
    fall = falls(lambda force: mujoco_fall(case, force, direction, onset, max(windows), overrides), onset)
    return thresholds(fall, windows, tolerance, step, MUJOCO_CEILING)


def over_onsets(found: list[dict], onsets: list[float]) -> dict:
    """One window's figures over the onsets (``found``: :func:`thresholds`' entries of that window, in the
    onsets' order): the scan's when it ran (``method`` "scan", the bisection's under ``bisection``), else the
    bisection's."""
    keys = list(map(str, onsets))
    bisected = summary([f["bisection"][0] for f in found], onsets)
    bisected |= {"method": "bisection", "first_fall": dict(zip(keys, (f["bisection"][1] for f in found), strict=True))}
    if "scan" not in found[0]:
        return bisected
    scanned = [f["scan"] for f in found]
    return {
        **summary([s["holds_n"] for s in scanned], onsets),
        "method": "scan",
        "first_fall": dict(zip(keys, (s["first_fall"] for s in scanned), strict=True)),
        "forces_n": dict(zip(keys, (s["forces_n"] for s in scanned), strict=True)),
        "bisection": bisected,
    }


def limits(config: WpgConfig, direction: str) -> dict[str, float]:
    """Capture-point bounds [N] on a push held along ``direction``, from eq. (6) with f^z = 0: the push shifts
    the pendulum's pivot by ``c^z F / (m g)``.

    - ``stance_only``: no step at all: the ZMP held on the edge of the sole's ZMP box (half-size b after the
      margins), the CoM at rest leans by at most b: ``F = m g b / c^z`` (the phase where no step can help in time);
    - ``reach``: stepping freely, the CoM leans ``c^z F / (m g)`` from the ZMP in steady state, the ZMP at most b
      from the sole's centre and the CoM at most the leg's reach from it: ``F = m g (reach + b) / c^z``.
    """
    m, g, cz = config.model.mass, config.model.gravity, config.model.com_height
    axis = 0 if direction.endswith("x") else 1
    reach, b = (config.feet.reach_x, config.feet.reach_y)[axis], float(config.feet.zmp_half_size[axis])
    return {"stance_only": round(m * g * b / cz, 1), "reach": round(m * g * (reach + b) / cz, 1)}


def summary(values: list[float], onsets: list[float]) -> dict:
    """Worst / median / best of the thresholds [N] over the onsets, and each onset's."""
    return {
        "worst_n": min(values),
        "median_n": float(np.median(values)),
        "best_n": max(values),
        "per_onset_n": dict(zip(map(str, onsets), values, strict=True)),
    }


def main() -> None:
    args_parser = parser(__doc__)
    args_parser.add_argument("--plant", choices=("lipm", "mujoco"), default="lipm")
    args_parser.add_argument("--onsets", type=int, default=None, help="onsets over a gait cycle (8 lipm, 4 mujoco)")
    args_parser.add_argument(
        "--onset-indices", type=int, nargs="+", default=None, help="run only these onsets k (0 .. onsets - 1)"
    )
    args_parser.add_argument(
        "--directions",
        default=",".join(DIRECTIONS),
        help=f"comma-separated, of {','.join(DIRECTIONS)} (--directions=-y for a leading minus)",
    )
    args_parser.add_argument("--cases", nargs="+", default=None, choices=list(CASES))
    args_parser.add_argument("--tolerance", type=float, default=None, help="[N] (2.5 lipm, 5 mujoco)")
    args_parser.add_argument(
        "--scan", type=float, default=None, metavar="STEP", help="[N] scan STEP, 2 STEP, ... up to the first fall"
    )
    args_parser.add_argument("--reach", action="store_true", help="criterion (4): the leg's reach holds too (lipm)")
    args_parser.add_argument("--jobs", type=int, default=None, help="processes (default: every core)")
    args_parser.add_argument(
        "--swing-speed", type=float, default=None, help="wpg.gait.swing_speed [m/s] of the adaptive gaits"
    )
    args_parser.add_argument("--state-feedback", type=float, default=None, help="plant.state_feedback (mujoco)")
    args_parser.add_argument(
        "--windows",
        type=float,
        nargs="+",
        default=None,
        help=f"survival windows past the onset [s] (mujoco; default {' '.join(map(str, MUJOCO_WINDOWS))})",
    )
    args_parser.add_argument(
        "--set",
        nargs="+",
        action="extend",
        default=[],
        metavar="KEY=VALUE",
        help="hydra overrides for every case, on top of its own (repeated --set add up)",
    )
    args = args_parser.parse_args()
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from sim.app import user_message
    from sim.errors import SimError

    mujoco = args.plant == "mujoco"
    onsets_count = args.onsets or (4 if mujoco else 8)
    cases = args.cases or (list(MUJOCO_CASES) if mujoco else list(CASES))
    if mujoco and not set(cases) <= set(MUJOCO_CASES):
        args_parser.error(
            f"--plant mujoco runs the cases {list(MUJOCO_CASES)}, not {sorted(set(cases) - set(MUJOCO_CASES))}"
        )
    indices = args.onset_indices if args.onset_indices is not None else list(range(onsets_count))
    if not set(indices) <= set(range(onsets_count)):
        args_parser.error(
            f"--onset-indices must lie in 0 .. {onsets_count - 1} (--onsets {onsets_count}), got {indices}"
        )
    if args.windows is not None and not mujoco:
        args_parser.error(
            f"--windows are MuJoCo's survival windows; the ideal plant has one, {AFTER:g} s past the onset"
        )
    if args.windows is not None and not all(w > 0.0 for w in args.windows):
        args_parser.error(f"--windows must be durations > 0 [s], got {args.windows}")
    if args.state_feedback is not None and not mujoco:
        args_parser.error("--state-feedback sets plant.state_feedback, a MuJoCo option (the ideal plant has none)")
    if not all("=" in o for o in args.set):
        args_parser.error(f"--set takes hydra overrides KEY=VALUE, got {[o for o in args.set if '=' not in o]}")
    directions = list(dict.fromkeys(args.directions.split(",")))  # (in order, each once)
    if not directions or not set(directions) <= set(DIRECTIONS):
        args_parser.error(
            f"--directions takes a comma-separated list of {','.join(DIRECTIONS)}, got {args.directions!r}"
        )
    windows = tuple(sorted(set(args.windows or MUJOCO_WINDOWS))) if mujoco else (AFTER,)
    ceiling = MUJOCO_CEILING if mujoco else CEILING
    if args.scan is not None and not 0.0 < args.scan <= ceiling:
        args_parser.error(
            f"--scan takes a force step in (0, {ceiling:g}] N (the {args.plant} ceiling), got {args.scan}"
        )
    tolerance = args.tolerance or (5.0 if mujoco else 2.5)
    cycle = 2 * WpgConfig().gait.step_period
    onsets = [round(FIRST_ONSET + k * cycle / onsets_count, 6) for k in sorted(set(indices))]
    jobs = [(c, d, o) for c in cases for d in directions for o in onsets]
    shared = [
        *args.set,
        *([f"plant.state_feedback={args.state_feedback:g}"] if args.state_feedback is not None else []),
    ]
    swing = [f"wpg.gait.swing_speed={args.swing_speed:g}"] if args.swing_speed else []
    overrides = {c: (*shared, *(swing if c.startswith("adaptive") else [])) for c in cases}
    configs = {}  # the ideal plant's WPGs, the limits' feet; a bad setting ends here, in one line
    for c in cases:
        try:
            configs[c] = wpg_config(c, overrides[c], args.plant)
        except (HydraException, OmegaConfBaseException, SimError, WpgError) as exc:
            args_parser.error(f"case {c} with {' '.join(overrides[c])}: {user_message(exc)}")
    with ProcessPoolExecutor(args.jobs) as pool:
        if mujoco:
            settings = ([tolerance] * len(jobs), [windows] * len(jobs), [overrides[c] for c, _, _ in jobs])
            found = list(pool.map(mujoco_thresholds, *zip(*jobs, strict=True), *settings, [args.scan] * len(jobs)))
        else:
            settings = ([tolerance] * len(jobs), [args.reach] * len(jobs), [args.scan] * len(jobs))
            configured = zip(*((configs[c], d, o) for c, d, o in jobs), strict=True)
            found = list(pool.map(lipm_thresholds, *configured, *settings))
    results = []
    for case in cases:
        for direction in directions:
            picked = [k for k, (c, d, _) in enumerate(jobs) if c == case and d == direction]
            result = {"case": case, "plant": args.plant, "direction": direction, "default": case == "fixed"}
            by_window = {w: over_onsets([found[k][w] for k in picked], onsets) for w in found[picked[0]]}
            top = by_window[f"{windows[-1]:g}"]  # the longest (honest) window's figures on top, every window's below
            result |= {key: v for key, v in top.items() if key not in ("first_fall", "forces_n", "bisection")}
            result |= {"windows_s": list(windows), "by_window": by_window}
            result |= {
                "overrides": [*CASES[case], *overrides[case]],
                "limits_n": limits(configs[case], direction),
                "tolerance_n": tolerance,
                "scan_step_n": args.scan,
                "reach_criterion": args.reach,
            }
            results.append(result)
    emit(
        "push_recovery",
        results,
        args.json,
        lambda r: (
            f"{r['plant']} {r['case']:>8} {r['direction']} ({r['method']}): "
            + "; ".join(
                f"{w} s: worst {v['worst_n']:.1f} N, median {v['median_n']:.1f} N, best {v['best_n']:.1f} N"
                for w, v in r["by_window"].items()
            )
        ),
    )


if __name__ == "__main__":
    main()
