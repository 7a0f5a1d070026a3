"""After a multirun (``cowalk -m ...``): ``summary.csv`` in the sweep folder, one line per job with its overrides and
its metrics, and the same table printed. A hydra callback (``hydra.callbacks.summary`` in configs/cowalk.yaml), so it
runs with every launcher (basic, joblib, ray); it also reports each job as it ends (a sweep shows jobs done).

Columns: ``job`` (the job's sub-folder), ``overrides`` (space-separated), ``status`` (ok, fell, interrupted, error,
missing: no metrics.json), ``error``, then SUMMARY_METRICS (lists and dicts flattened: ``mean_com_velocity_x``,
``wpg_tick_ms_median``, ...).
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from hydra.types import RunMode

SUMMARY_METRICS = (
    "scenario",
    "formulation",
    "plant",
    "solver",
    "seed",
    "duration_s",
    "fell",
    "fall_time_s",
    "fall_cause",
    "steps",
    "mean_com_velocity",
    "max_zmp_violation_m",
    "qp_failures",
    "qp_relaxed",
    "wpg_tick_ms",
    "real_time_factor",
)
PRINTED = ("job", "status", "overrides", "fell", "fall_time_s", "steps", "max_zmp_violation_m", "real_time_factor")


def status(metrics: dict | None) -> str:
    """ok, fell, interrupted, error or missing (no metrics.json)."""
    if metrics is None:
        return "missing"
    if metrics.get("error"):
        return "error"
    if metrics.get("interrupted"):
        return "interrupted"
    return "fell" if metrics.get("fell") else "ok"


FLATTENED = {"mean_com_velocity": ("x", "y"), "wpg_tick_ms": ("median", "p99")}  # list / dict metrics: columns


def _flat(key: str, value: Any) -> dict[str, Any]:
    if key not in FLATTENED:
        return {key: value}
    parts = FLATTENED[key]
    if value is None:
        return {f"{key}_{p}": None for p in parts}
    items = value if isinstance(value, list) else [value.get(p) for p in parts]
    return {f"{key}_{p}": v for p, v in zip(parts, items, strict=True)}


def job_row(folder: Path) -> dict[str, Any]:
    """One job's line: its folder name, overrides (from metrics.json, else hydra's overrides.yaml), status, metrics."""
    path = folder / "metrics.json"
    metrics = json.loads(path.read_text()) if path.exists() else None
    overrides = (metrics or {}).get("overrides")
    if overrides is None and (folder / ".hydra" / "overrides.yaml").exists():
        import yaml

        overrides = yaml.safe_load((folder / ".hydra" / "overrides.yaml").read_text())
    row: dict[str, Any] = {
        "job": folder.name,
        "overrides": " ".join(overrides or []),
        "status": status(metrics),
        "error": (metrics or {}).get("error"),
    }
    for key in SUMMARY_METRICS:
        row.update(_flat(key, (metrics or {}).get(key)))
    return row


def summarise(sweep_dir: Path) -> list[dict[str, Any]]:
    """Write ``summary.csv`` for the jobs (numbered sub-folders) of ``sweep_dir``; returns its rows."""
    sweep_dir = Path(sweep_dir)
    jobs = sorted((p for p in sweep_dir.iterdir() if p.is_dir() and p.name.isdigit()), key=lambda p: int(p.name))
    rows = [job_row(p) for p in jobs]
    names: list[str] = []
    for row in rows:
        names += [k for k in row if k not in names]
    with open(sweep_dir / "summary.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=names)
        writer.writeheader()
        writer.writerows(rows)
    return rows


def table(rows: list[dict[str, Any]]) -> str:
    """A plain-text table of the PRINTED columns."""

    def cell(value: Any) -> str:
        return f"{value:.4g}" if isinstance(value, float) else "" if value is None else str(value)

    lines = [[cell(r.get(k)) for k in PRINTED] for r in rows]
    widths = [max(len(k), *(len(line[i]) for line in lines)) if lines else len(k) for i, k in enumerate(PRINTED)]
    out = ["  ".join(k.ljust(w) for k, w in zip(PRINTED, widths, strict=True))]
    out += ["  ".join(c.ljust(w) for c, w in zip(line, widths, strict=True)) for line in lines]
    return "\n".join(out)


class SummaryCallback(Callback):
    """Reports each job as it ends (stderr) and writes summary.csv after the multirun."""

    def on_job_end(self, config, job_return, **kwargs) -> None:
        if config.hydra.mode != RunMode.MULTIRUN:
            return
        metrics = job_return.return_value if job_return.status.name == "COMPLETED" else None
        name = "failed" if metrics is None else status(metrics)
        print(f"cowalk: job {config.hydra.job.num} done: {name}", file=sys.stderr, flush=True)

    def on_multirun_end(self, config, **kwargs) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        if not sweep_dir.is_dir():
            return
        rows = summarise(sweep_dir)
        print(table(rows), flush=True)
        print(f"cowalk: {len(rows)} jobs; summary in {sweep_dir / 'summary.csv'}", flush=True)
