"""metrics.json from running statistics over an episode's rows, batch by batch (memory: one batch), e.g. read
back from ``rows.parquet``: the same figures as :func:`sim.metrics.episode_metrics` and
:func:`sim.metrics.collaboration_metrics` and :func:`sim.metrics.interaction_metrics` on the whole rows (a test holds
them equal)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.linalg import expm

from .metrics import (
    LAST_SECONDS,
    OBJECT_HOLD,
    Outcome,
    cost_metrics,
    estimator_drift,
    impedance_matrix,
    model_metrics,
    outcome_metrics,
    zmp_violation,
)
from .plant import Rows
from .rowsfile import GROUP_ROWS, read_batches


class EpisodeStats:
    """Running sums, extrema and carried states of the metrics, fed the rows in time order.

    Args:
        end: time of the episode's last row [s] (second half, last LAST_SECONDS).
        sole_half: (2,) sole half-size [m] (support polygon).
        formulation: the scenario's formulation ("follower": the impedance figure).
        impedance: the follower's :class:`wpg.formulations.Impedance`.
        switch_time: follower -> leader [s], or None.
    """

    def __init__(self, end: float, sole_half, formulation: str, impedance, switch_time: float | None) -> None:
        self.end = float(end)
        self.sole_half = np.asarray(sole_half, dtype=float)
        self.rows = 0
        self.dt = 0.0  # row period [s]
        self._t_first: float | None = None
        self.first_com = self.last_com = None
        self.velocity = _Mean(2)  # second half
        self.com_last, self.zmp_last = _Mean(2), _Mean(2)  # last LAST_SECONDS
        self.violation, self.flight_rows = 0.0, 0
        self.drift_max = self.drift_final = 0.0
        self.slip = np.zeros(2)  # per sole, summed slides over its single-support phases [m]
        self._alone = np.zeros(2, dtype=bool)  # the previous row: that sole alone on the ground
        self._alone_start = np.zeros((2, 2))  # where its current single-support phase began
        self._last_feet = np.zeros((2, 2))
        # follower impedance (until the switch): the analytic response's state, carried across batches
        self.follower = formulation == "follower"
        self.impedance = impedance
        self.switch_time = np.inf if switch_time is None else float(switch_time)
        self._response = np.zeros((2, 2))  # [x, x'] (2, d)
        self._force = None  # force of the previous follower row [N]
        self._t_prev: float | None = None
        self._steps: dict[float, np.ndarray] = {}
        self.impedance_error, self.impedance_rows, self.impedance_peak = 0.0, 0, 0.0
        # leader
        self.leader_rows, self.leader_distance2, self.leader_sway2 = 0, 0.0, 0.0
        self.leader_final: float | None = None
        self.reference_max: list[float] | None = None  # [force, torque]
        # interaction (MuJoCo with a partner)
        self.measured_rows, self.force2, self.force_max = 0, 0.0, 0.0
        self.tracked_rows, self.track_force2, self.track_torque2 = 0, 0.0, 0.0
        self.tilt_max: float | None = None
        self.gap_max: float | None = None

    def update(self, rows: Rows) -> None:
        """Account for the next rows (in time order)."""
        n = len(rows)
        if n == 0:
            return
        t = rows.t
        if self._t_first is None:
            self._t_first, self.first_com = float(t[0]), rows.com[0, :2].copy()
        if self.rows == 0 and n > 1:
            self.dt = float(t[1] - t[0])
        elif self.rows == 1:
            self.dt = float(t[0] - self._t_first)
        self.rows += n
        self.last_com = rows.com[-1, :2].copy()
        self.velocity.add(rows.com_velocity[t >= self.end / 2.0])
        last = t >= self.end - LAST_SECONDS
        self.com_last.add(rows.com[last, :2])
        zmp = rows.zmp_measured[last]
        self.zmp_last.add(zmp[np.isfinite(zmp).all(axis=1)])
        violations = zmp_violation(rows, self.sole_half)
        flight = np.isnan(violations)
        self.flight_rows += int(flight.sum())
        if not flight.all():
            self.violation = max(self.violation, float(np.nanmax(violations)))
        drift = estimator_drift(rows)
        self.drift_max, self.drift_final = max(self.drift_max, drift["max"]), drift["final"]
        self._slip(rows)
        if self.follower:
            self._follower(rows)
        self._leader(rows)
        self._interaction(rows)

    def _interaction(self, rows: Rows) -> None:
        measured = np.isfinite(rows.hand_wrench[:, 0])
        if measured.any():
            force = np.linalg.norm(rows.hand_wrench[measured, :2], axis=1)
            self.measured_rows += len(force)
            self.force2 += float(np.sum(force**2))
            self.force_max = max(self.force_max, float(force.max()))
        tracked = measured & np.isfinite(rows.wrench_reference[:, 0])
        if tracked.any():
            error = rows.hand_wrench[tracked] - rows.wrench_reference[tracked]
            self.tracked_rows += int(tracked.sum())
            self.track_force2 += float(np.sum(error[:, :2] ** 2))
            self.track_torque2 += float(np.sum(error[:, 3:5] ** 2))
        held = np.isfinite(rows.object_tilt)
        if held.any():
            tilt, gap = float(rows.object_tilt[held].max()), float(rows.object_gap[held].max())
            self.tilt_max = tilt if self.tilt_max is None else max(self.tilt_max, tilt)
            self.gap_max = gap if self.gap_max is None else max(self.gap_max, gap)

    def _slip(self, rows: Rows) -> None:
        for j in range(2):
            alone = rows.contact[:, j] & ~rows.contact[:, 1 - j]
            feet = rows.feet[:, j, :2]
            previous = np.concatenate([[self._alone[j]], alone[:-1]])
            for i in np.flatnonzero(alone != previous):  # in order: phases that begin at i or end before i
                if alone[i]:
                    self._alone_start[j] = feet[i]
                else:
                    end = feet[i - 1] if i > 0 else self._last_feet[j]
                    self.slip[j] += float(np.linalg.norm(end - self._alone_start[j]))
            self._alone[j] = alone[-1]
            self._last_feet[j] = feet[-1]

    def _follower(self, rows: Rows) -> None:
        at = rows.t < self.switch_time
        if not at.any():
            return
        t, force = rows.t[at], rows.wrench[at, :2]
        com = rows.com[at, :2] - self.first_com
        augmented = impedance_matrix(self.impedance)
        x = np.zeros_like(force)
        for i in range(len(t)):
            if self._t_prev is not None:
                dt = round(float(t[i] - self._t_prev), 12)
                if dt not in self._steps:
                    self._steps[dt] = expm(augmented * dt)[:2]
                phi = self._steps[dt]
                self._response = phi[:, :2] @ self._response + phi[:, 2:] * self._force
            self._t_prev, self._force = float(t[i]), force[i]
            x[i] = self._response[0]
        self.impedance_peak = max(self.impedance_peak, float(np.max(np.linalg.norm(x, axis=1))))
        self.impedance_error += float(np.sum((com - x) ** 2))
        self.impedance_rows += len(t)

    def _leader(self, rows: Rows) -> None:
        leader = np.isfinite(rows.com_reference[:, 0])
        if leader.any():
            error = rows.com[leader, :2] - rows.com_reference[leader]
            distance = np.linalg.norm(error, axis=1)
            self.leader_rows += len(distance)
            self.leader_distance2 += float(np.sum(distance**2))
            self.leader_sway2 += float(np.sum(error[:, 1] ** 2))
            self.leader_final = float(distance[-1])
        applied = np.isfinite(rows.wrench_reference[:, 0])
        if applied.any():
            ref = np.abs(rows.wrench_reference[applied])
            batch = [float(ref[:, :2].max()), float(ref[:, 3:5].max())]
            self.reference_max = batch if self.reference_max is None else np.maximum(self.reference_max, batch).tolist()

    def metrics(self, outcome: Outcome, *, scenario: str, formulation: str, plant: str, model) -> dict:
        """The metrics.json dictionary (the keys and order of :func:`sim.metrics.run_metrics`)."""
        for j in range(2):  # a single-support phase still running at the end
            if self._alone[j]:
                self.slip[j] += float(np.linalg.norm(self._last_feet[j] - self._alone_start[j]))
                self._alone[j] = False
        n = self.rows
        out = {
            **outcome_metrics(outcome, scenario=scenario, formulation=formulation, plant=plant),
            "mean_com_velocity": self.velocity.value() if n else [0.0, 0.0],
            "com_zmp_offset_m": (np.array(self.com_last.value()) - self.zmp_last.value()).tolist() if n else [0.0, 0.0],
            "max_zmp_violation_m": float(self.violation),
            "flight_time_s": float(self.flight_rows) * self.dt,
            **cost_metrics(outcome),
            "estimator_drift_m": {"final": self.drift_final, "max": self.drift_max},
            "stance_slip_m": float(self.slip.max()),
            **model_metrics(model),
            "com_displacement_m": (self.last_com - self.first_com).tolist() if n else None,
            "impedance_rms_rel": None,
            "trajectory_error_m": None,
            "com_lateral_sway_m": None,
            "wrench_reference_max": None,
            "switch_time_s": outcome.switch_time,
        }
        if self.impedance_rows and self.impedance_peak > 0.0:
            out["impedance_rms_rel"] = float(np.sqrt(self.impedance_error / self.impedance_rows)) / self.impedance_peak
        if self.leader_rows:
            out["trajectory_error_m"] = {
                "rms": float(np.sqrt(self.leader_distance2 / self.leader_rows)),
                "final": self.leader_final,
            }
            out["com_lateral_sway_m"] = float(np.sqrt(self.leader_sway2 / self.leader_rows))
        if self.reference_max is not None:
            out["wrench_reference_max"] = {"force": self.reference_max[0], "torque": self.reference_max[1]}
        out.update(
            {
                "wrench_tracking_rms": None,
                "interaction_force_rms_n": None,
                "interaction_force_max_n": None,
                "object_tilt_max_deg": None,
                "object_dropped": None,
            }
        )
        if self.measured_rows:
            out["interaction_force_rms_n"] = float(np.sqrt(self.force2 / self.measured_rows))
            out["interaction_force_max_n"] = self.force_max
        if self.tracked_rows:
            out["wrench_tracking_rms"] = {
                "force": float(np.sqrt(self.track_force2 / self.tracked_rows)),
                "torque": float(np.sqrt(self.track_torque2 / self.tracked_rows)),
            }
        if self.tilt_max is not None:
            out["object_tilt_max_deg"] = self.tilt_max
            out["object_dropped"] = bool(self.gap_max > OBJECT_HOLD)
        return out


class _Mean:
    """Running mean of d-vectors."""

    def __init__(self, d: int) -> None:
        self.sum, self.count = np.zeros(d), 0

    def add(self, values: np.ndarray) -> None:
        self.sum += values.sum(axis=0)
        self.count += len(values)

    def value(self) -> list[float]:
        return (self.sum / self.count).tolist() if self.count else [float("nan")] * len(self.sum)


def file_metrics(run, path: Path, outcome: Outcome, plant: str, batch_rows: int = GROUP_ROWS) -> dict:
    """metrics.json of an episode of the validated run ``run`` whose rows are in ``path`` (rows.parquet)."""
    from .rowsfile import count_rows

    end = 0.0
    if count_rows(path):
        import pyarrow.parquet as pq

        with pq.ParquetFile(path) as f:
            last = f.read_row_group(f.num_row_groups - 1, columns=["t"]).column("t").to_numpy()
        end = float(last[-1])
    feet = run.wpg.feet
    stats = EpisodeStats(
        end,
        [feet.sole_half_length, feet.sole_half_width],
        run.scenario.formulation,
        run.scenario.impedance,
        outcome.switch_time,
    )
    for batch in read_batches(path, batch_rows):
        stats.update(batch)
    return stats.metrics(
        outcome, scenario=run.scenario.name, formulation=run.scenario.formulation, plant=plant, model=run.wpg.model
    )
