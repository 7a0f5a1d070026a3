"""Support polygon, ZMP violation and the metrics.json of an episode (ARCHITECTURE.md contract)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .plant import Rows
from .timing import Durations

LAST_SECONDS = 5.0  # window of com_zmp_offset_m [s]


def sole_corners(pose: np.ndarray, half: np.ndarray) -> np.ndarray:
    """(4, 2) corners of a sole rectangle of half-size ``half`` [m] at pose (x, y, yaw), counter-clockwise."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * half
    return local @ np.array([[c, s], [-s, c]]) + pose[:2]


def convex_hull(points: np.ndarray) -> np.ndarray:
    """(k, 2) convex hull of (n, 2) points, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(map(tuple, np.round(points, 12)))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    upper: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def support_polygon(feet: np.ndarray, contact: np.ndarray, half: np.ndarray) -> np.ndarray:
    """(k, 2) support polygon: the hull of the soles on the ground (unshrunk); empty when none is."""
    corners = [sole_corners(pose, half) for pose, on in zip(feet, contact, strict=True) if on]
    if len(corners) == 1:
        return corners[0]  # a rectangle, counter-clockwise: its own hull
    return convex_hull(np.vstack(corners)) if corners else np.zeros((0, 2))


def distance_outside(point: np.ndarray, polygon: np.ndarray) -> float:
    """Distance [m] from ``point`` to a counter-clockwise convex ``polygon``; 0 inside; inf if empty."""
    if len(polygon) == 0:
        return float("inf")
    a, b = polygon, np.roll(polygon, -1, axis=0)
    edge = b - a
    rel = point - a
    outside = edge[:, 0] * rel[:, 1] - edge[:, 1] * rel[:, 0] < 0.0
    if not outside.any():
        return 0.0
    s = np.clip(np.einsum("ij,ij->i", rel, edge) / np.einsum("ij,ij->i", edge, edge), 0.0, 1.0)
    return float(np.min(np.linalg.norm(rel - s[:, None] * edge, axis=1)))


def zmp_violation(rows: Rows, half: np.ndarray) -> np.ndarray:
    """(n,) distance [m] of the measured ZMP outside the support polygon of each row; NaN where no sole carries
    weight (no ZMP: a hop of a few ms at a bouncy touchdown)."""
    return np.array(
        [
            distance_outside(z, support_polygon(f, c, half)) if c.any() else np.nan
            for z, f, c in zip(rows.zmp_measured, rows.feet, rows.contact, strict=True)
        ]
    )


def stance_slip(rows: Rows) -> float:
    """Largest, over the two soles, of the sum of a sole's horizontal slides [m] over its single-support phases
    (first to last row with that sole alone on the ground, carrying the whole weight).

    Lift-off and touchdown, where a sole carrying part of the weight may slide at the friction limit, are left
    out: this measures the creep of a loaded sole, which a base estimator anchored on it integrates as drift.
    """
    worst = 0.0
    for j in range(2):
        alone = rows.contact[:, j] & ~rows.contact[:, 1 - j]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], alone.astype(np.int8), [0]])))
        first, last = edges[0::2], edges[1::2] - 1
        slide = np.linalg.norm(rows.feet[last, j, :2] - rows.feet[first, j, :2], axis=1)
        worst = max(worst, float(slide.sum()))
    return worst


def estimator_drift(rows: Rows) -> dict[str, float]:
    """Final and largest horizontal distance [m] of the estimated base from the true base."""
    error = np.linalg.norm(rows.base_error, axis=1) if len(rows) else np.zeros(1)
    return {"final": float(error[-1]), "max": float(error.max())}


def row_period(t: np.ndarray) -> float:
    """The rows' spacing [s] (0 for fewer than two rows)."""
    return float(t[1] - t[0]) if len(t) > 1 else 0.0


@dataclass
class Outcome:
    """How an episode ended and what it cost (filled by the loop)."""

    duration: float = 0.0  # simulated [s]
    fell: bool = False
    fall_time: float | None = None
    fall_cause: str | None = None
    interrupted: bool = False
    steps: int = 0
    qp_failures: int = 0
    qp_relaxed: int = 0  # ticks solved only without the relaxable constraints (the leg's reach)
    nonviable: int = 0  # ticks with no viable plan (WpgConfig.viability): the least-bad one played
    retimings: int = 0  # ticks that re-timed (or re-ordered, crossed over) the steps (gait.adapt)
    wpg_tick_ms: Durations = field(default_factory=Durations)  # the WPG ticks' durations
    wall_time: float = 0.0  # [s]
    ik_ms: Durations = field(default_factory=Durations)  # the IK steps' durations
    error: str | None = None  # what escaped the loop ("ExceptionType: message"), None when nothing did
    switch_time: float | None = None  # follower -> leader (section VI) [s]


def outcome_metrics(outcome: Outcome, *, scenario: str, formulation: str, plant: str) -> dict:
    """The first keys of metrics.json: what ran and how the episode ended (shared by the in-memory and the
    streamed metrics)."""
    return {
        "scenario": scenario,
        "formulation": formulation,
        "plant": plant,
        "duration_s": float(outcome.duration),
        "fell": bool(outcome.fell),
        "fall_time_s": None if outcome.fall_time is None else float(outcome.fall_time),
        "fall_cause": outcome.fall_cause,
        "interrupted": bool(outcome.interrupted),
        "error": outcome.error,
        "steps": int(outcome.steps),
    }


def viability_metrics(outcome: Outcome) -> dict:
    """``nonviable``: ticks with no plan that ends capturable (``WpgConfig.viability``; the least-bad one played);
    ``retimings``: ticks whose plan took a step timing other than the one in force (``wpg.gait.adapt``: re-timed,
    re-ordered or crossed-over steps). Both 0 with the default (fixed) gait."""
    return {
        "nonviable": int(outcome.nonviable),
        "retimings": int(outcome.retimings),
    }


def cost_metrics(outcome: Outcome) -> dict:
    """What the episode cost (tick durations, real-time factor, QP failures and relaxations) and
    :func:`viability_metrics`: keys of metrics.json shared by the in-memory and the streamed metrics."""
    return {
        "wpg_tick_ms": outcome.wpg_tick_ms.summary() or {"median": 0.0, "p99": 0.0},
        "ik_tick_ms": outcome.ik_ms.summary(),
        "real_time_factor": float(outcome.duration / outcome.wall_time) if outcome.wall_time > 0 else None,
        "qp_failures": int(outcome.qp_failures),
        "qp_relaxed": int(outcome.qp_relaxed),
        **viability_metrics(outcome),
    }


def model_metrics(model) -> dict:
    """The LIPM's mass, CoM height and gravity (keys of metrics.json shared by the in-memory and the streamed
    metrics)."""
    return {"mass_kg": float(model.mass), "com_height_m": float(model.com_height), "gravity": float(model.gravity)}


def impedance_matrix(impedance) -> np.ndarray:
    """(3, 3) the augmented system [[A, B], [0, 0]] of m x'' + b x' + k x = f (state [x, x', f]), whose matrix
    exponential over an interval steps the response to a force held over it (:func:`impedance_response`)."""
    m, b, k = impedance.mass, impedance.b, impedance.stiffness
    return np.array([[0.0, 1.0, 0.0], [-k / m, -b / m, 1.0 / m], [0.0, 0.0, 0.0]])


def episode_metrics(
    rows: Rows, outcome: Outcome, *, scenario: str, formulation: str, plant: str, model, sole_half: np.ndarray
) -> dict:
    """The metrics.json dictionary (contract keys, plain JSON types).

    A row where no sole carries weight (a hop of a few ms at a bouncy touchdown, a fall) has no measured ZMP: it
    adds nothing to ``max_zmp_violation_m`` and its row period to ``flight_time_s`` [s].
    """
    t = rows.t
    n = len(t)
    end = float(t[-1]) if n else 0.0
    second_half = t >= end / 2.0 if n else np.zeros(0, dtype=bool)
    last = t >= end - LAST_SECONDS if n else np.zeros(0, dtype=bool)
    if n:
        velocity = rows.com_velocity[second_half].mean(axis=0).tolist()
        offset = (rows.com[last, :2].mean(axis=0) - np.nanmean(rows.zmp_measured[last], axis=0)).tolist()
        violations = zmp_violation(rows, sole_half)
        flight = np.isnan(violations)
        violation = 0.0 if flight.all() else float(np.nanmax(violations))
        flight_time = float(flight.sum()) * row_period(t)
    else:
        velocity, offset, violation, flight_time = [0.0, 0.0], [0.0, 0.0], 0.0, 0.0
    return {
        **outcome_metrics(outcome, scenario=scenario, formulation=formulation, plant=plant),
        "mean_com_velocity": [float(v) for v in velocity],
        "com_zmp_offset_m": [float(v) for v in offset],
        "max_zmp_violation_m": violation,
        "flight_time_s": flight_time,
        **cost_metrics(outcome),
        "estimator_drift_m": estimator_drift(rows),
        "stance_slip_m": stance_slip(rows),
        **model_metrics(model),
    }


def impedance_response(t: np.ndarray, force: np.ndarray, impedance) -> tuple[np.ndarray, np.ndarray]:
    """The analytic response of m x'' + b x' + k x = f (eq. 22) to a force series, from rest at x = 0.

    Exact for a force held constant between samples (zero-order hold): the state [x, x'] steps by the matrix
    exponential of the augmented system [[A, B], [0, 0]] over each interval.

    Args:
        t: (n,) sample times [s], increasing.
        force: (n, d) force [N] at the samples, held until the next one.
        impedance: :class:`wpg.formulations.Impedance` (mass m [kg], damping b [N s/m], stiffness k [N/m]).

    Returns:
        Displacement (n, d) [m] and velocity (n, d) [m/s] at the samples.
    """
    from scipy.linalg import expm

    augmented = impedance_matrix(impedance)
    force = np.asarray(force, dtype=float)
    state = np.zeros((2, force.shape[1]))
    x, v = np.zeros_like(force), np.zeros_like(force)
    steps: dict[float, np.ndarray] = {}  # expm per interval length (the rows are evenly spaced)
    for i in range(1, len(t)):
        dt = round(float(t[i] - t[i - 1]), 12)
        if dt not in steps:
            steps[dt] = expm(augmented * dt)[:2]
        phi = steps[dt]
        state = phi[:, :2] @ state + phi[:, 2:] * force[i - 1]
        x[i], v[i] = state
    return x, v


def collaboration_metrics(rows: Rows, outcome: Outcome, scenario) -> dict:
    """The collaboration fields of metrics.json (ARCHITECTURE.md), None where they do not apply.

    - ``com_displacement_m``: final minus initial CoM [x, y] [m].
    - ``impedance_rms_rel`` (follower, until a switch): RMS over the rows of |CoM displacement - the analytic
      response to the measured force (:func:`impedance_response`)|, divided by the response's peak |.|.
    - ``trajectory_error_m`` (leader): {rms, final} of |CoM - reference| (horizontal) [m] over the leader's rows.
    - ``com_lateral_sway_m`` (leader): RMS of the CoM's y (lateral to the initial heading, x) minus the
      reference's [m].
    - ``wrench_reference_max``: {force, torque}, the largest |f^x|, |f^y| [N] and |n^x|, |n^y| [N m] of the wrench
      reference the rows applied.
    - ``switch_time_s``: follower -> leader [s].
    """
    n = len(rows)
    out: dict = {
        "com_displacement_m": (rows.com[-1, :2] - rows.com[0, :2]).tolist() if n else None,
        "impedance_rms_rel": None,
        "trajectory_error_m": None,
        "com_lateral_sway_m": None,
        "wrench_reference_max": None,
        "switch_time_s": outcome.switch_time,
    }
    if n and scenario.formulation == "follower":
        follower = rows.t < (np.inf if outcome.switch_time is None else outcome.switch_time)
        response, _ = impedance_response(rows.t[follower], rows.wrench[follower, :2], scenario.impedance)
        peak = float(np.max(np.linalg.norm(response, axis=1)))
        if peak > 0.0:
            error = rows.com[follower, :2] - rows.com[0, :2] - response
            out["impedance_rms_rel"] = float(np.sqrt(np.mean(np.sum(error**2, axis=1)))) / peak
    leader = np.isfinite(rows.com_reference[:, 0])
    if leader.any():
        error = rows.com[leader, :2] - rows.com_reference[leader]
        distance = np.linalg.norm(error, axis=1)
        out["trajectory_error_m"] = {"rms": float(np.sqrt(np.mean(distance**2))), "final": float(distance[-1])}
        out["com_lateral_sway_m"] = float(np.sqrt(np.mean(error[:, 1] ** 2)))
    applied = np.isfinite(rows.wrench_reference[:, 0])
    if applied.any():
        ref = np.abs(rows.wrench_reference[applied])
        out["wrench_reference_max"] = {"force": float(ref[:, :2].max()), "torque": float(ref[:, 3:5].max())}
    return out


OBJECT_HOLD = 0.05  # a hand farther than this from its handle has let the object go [m]


def interaction_metrics(rows: Rows) -> dict:
    """The physical interaction fields of metrics.json (MuJoCo with a partner), None where they do not apply.

    - ``wrench_tracking_rms``: {force [N], torque [N m]} over the rows with a wrench reference (the leader's):
      RMS of |(f^x, f^y) measured - reference| and of |(n^x, n^y) measured - reference|, the measurement the wrist
      sensors' noise-free readings transported to the CoM (``Rows.hand_wrench``).
    - ``interaction_force_rms_n``, ``interaction_force_max_n``: RMS and largest |(f^x, f^y)| the wrists measure [N].
    - ``object_tilt_max_deg``: the carried object's largest tilt from horizontal [deg].
    - ``object_dropped``: a hand let go of its handle (it drifted > OBJECT_HOLD from it) at some row.
    """
    out: dict = {
        "wrench_tracking_rms": None,
        "interaction_force_rms_n": None,
        "interaction_force_max_n": None,
        "object_tilt_max_deg": None,
        "object_dropped": None,
    }
    measured = np.isfinite(rows.hand_wrench[:, 0])
    if measured.any():
        force = np.linalg.norm(rows.hand_wrench[measured, :2], axis=1)
        out["interaction_force_rms_n"] = float(np.sqrt(np.mean(force**2)))
        out["interaction_force_max_n"] = float(force.max())
    tracked = measured & np.isfinite(rows.wrench_reference[:, 0])
    if tracked.any():
        error = rows.hand_wrench[tracked] - rows.wrench_reference[tracked]
        out["wrench_tracking_rms"] = {
            "force": float(np.sqrt(np.mean(np.sum(error[:, :2] ** 2, axis=1)))),
            "torque": float(np.sqrt(np.mean(np.sum(error[:, 3:5] ** 2, axis=1)))),
        }
    held = np.isfinite(rows.object_tilt)
    if held.any():
        out["object_tilt_max_deg"] = float(rows.object_tilt[held].max())
        out["object_dropped"] = bool(rows.object_gap[held].max() > OBJECT_HOLD)
    return out


def write_metrics(path: Path, metrics: dict) -> None:
    """Write metrics.json (indented, stable key order)."""
    Path(path).write_text(json.dumps(metrics, indent=2) + "\n")


def run_metrics(run, episode, plant: str) -> dict:
    """The metrics.json dictionary of an episode of the validated run ``run`` on ``plant``."""
    feet = run.wpg.feet
    metrics = episode_metrics(
        episode.rows,
        episode.outcome,
        scenario=run.scenario.name,
        formulation=run.scenario.formulation,
        plant=plant,
        model=run.wpg.model,
        sole_half=np.array([feet.sole_half_length, feet.sole_half_width]),
    )
    return {
        **metrics,
        **collaboration_metrics(episode.rows, episode.outcome, run.scenario),
        **interaction_metrics(episode.rows),
    }
