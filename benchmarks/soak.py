"""Memory and recording size of long episodes: ``python benchmarks/soak.py --json [--durations 60 3600]``.

Runs ``cowalk scenario=walk_turn scenario.duration=D`` (recording on at the default rate, plots on) in a fresh
process for each D and reports its peak resident memory (the child's ``ru_maxrss``, from ``os.wait4``), its
resident memory sampled at a quarter, half and three quarters of its wall time (the loop's slope: the outputs
are written in the last seconds), the recording's and the rows file's sizes, and the real-time factor. Memory is
flat when the peak of the longest run stays within 20 % of the shortest's (``flat``). ``--viz none`` and
``--no-plots`` switch the recording and the plots off, to tell the parts apart.

``--recorder MINUTES``: the recorder alone (:class:`sim.recording.Recorder`, 29 bodies, 30 rows per simulated
second) fed synthetic rows for MINUTES simulated minutes, in a fresh process with the .rrd footer and one without
(``FileSink(write_footer=False)``): the RSS it adds after 2 minutes and at the end, which tells rerun's per-chunk
footer manifest from the rest.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

COWALK = str(Path(sys.executable).with_name("cowalk"))
FLAT = 1.2  # the longest run's peak over the shortest's


def _rss_mb(pid: int) -> float | None:
    """The resident memory of a running process [MB], None once it has exited."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def soak(duration: float, plant: str, viz: str, plots: bool) -> dict:
    """One episode of ``duration`` [s] in a fresh process; its peak RSS [MB], RSS samples and output sizes [MB]."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        cmd = [
            COWALK,
            f"plant={plant}",
            "scenario=walk_turn",
            f"scenario.duration={duration}",
            f"viz={viz}",
            f"viz.plots={str(plots).lower()}",
            f"hydra.run.dir={out}",
        ]
        start = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL)
        samples: list[tuple[float, float]] = []  # (wall [s], RSS [MB])
        while True:
            pid, wait_status, usage = os.wait4(proc.pid, os.WNOHANG)  # reaps it once it has exited
            if pid:
                break
            rss = _rss_mb(proc.pid)
            if rss is not None:
                samples.append((time.perf_counter() - start, rss))
            time.sleep(0.25)
        proc.returncode = status = os.waitstatus_to_exitcode(wait_status)
        wall = time.perf_counter() - start
        metrics = json.loads((out / "metrics.json").read_text())
        size = {
            name: (out / name).stat().st_size / 1e6
            for name in ("recording.rrd", "rows.parquet")
            if (out / name).exists()
        }

    def at(fraction: float) -> float | None:
        later = [rss for t, rss in samples if t >= fraction * wall]
        return round(later[0], 1) if later else None

    return {
        "case": f"walk_turn_{duration:g}s",
        "plant": plant,
        "viz": viz,
        "plots": plots,
        "default": viz == "file" and plots,
        "duration_s": duration,
        "exit_status": int(status),
        "fell": metrics["fell"],
        "rss_mb_at_quarters": [at(0.25), at(0.5), at(0.75)],
        "peak_rss_mb": round(usage.ru_maxrss / 1024.0, 1),
        "recording_mb": size.get("recording.rrd"),
        "rows_mb": size.get("rows.parquet"),
        "real_time_factor": metrics["real_time_factor"],
    }


def recorder_growth(minutes: float, footer: bool) -> dict:
    """RSS [MB] the recorder adds, fed ``minutes`` of synthetic MuJoCo-like rows (this process)."""
    import types

    import numpy as np
    import rerun as rr

    from sim.plant import Rows
    from sim.recording import CHUNK_SECONDS, Recorder

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "r.rrd"
        recorder = Recorder(path, "file", rate=30.0)
        if not footer:
            recorder.rec.set_sinks(rr.FileSink(str(path), write_footer=False))
        recorder.bodies = tuple(f"body{i}" for i in range(29))
        rng = np.random.default_rng(0)
        step = types.SimpleNamespace(target=types.SimpleNamespace(position=np.zeros(2), yaw=0.0))
        plan = types.SimpleNamespace(steps=[step] * 4)
        base = _rss_mb(os.getpid())
        by_minute = []
        for k in range(round(minutes * 600)):  # periods of 0.1 s, 20 rows each
            rows = Rows.zeros(k * 0.1 + 0.005 * np.arange(1, 21))
            rows.com[:] = rng.random((20, 3))
            rows.feet[:] = rng.random((20, 2, 3))
            rows.contact[:] = rng.random((20, 2)) > 0.3
            rows.extra = {
                "body_translation": rng.random((20, 29, 3)),
                "body_quaternion": np.tile([0.0, 0.0, 0.0, 1.0], (20, 29, 1)),
            }
            recorder.add_plan(k * 0.1, plan)
            recorder.add_rows(rows)
            if k % 600 == 599:
                by_minute.append(_rss_mb(os.getpid()) - base)
        recorder.close()
        size = path.stat().st_size / 1e6
    return {
        "case": f"recorder_{minutes:g}min",
        "footer": footer,
        "chunk_seconds": CHUNK_SECONDS,
        "added_rss_mb_after_2_min": round(by_minute[min(1, len(by_minute) - 1)], 1),
        "added_rss_mb_at_end": round(by_minute[-1], 1),
        "recording_mb": round(size, 1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--durations", type=float, nargs="+", default=[60.0, 3600.0], help="[s]")
    parser.add_argument("--plant", default="mujoco", choices=["mujoco", "lipm"])
    parser.add_argument("--viz", default="file", choices=["file", "none"])
    parser.add_argument("--no-plots", dest="plots", action="store_false")
    parser.add_argument("--recorder", type=float, metavar="MINUTES", help="the recorder alone, with and without footer")
    parser.add_argument("--footer", type=int, choices=[0, 1], help=argparse.SUPPRESS)  # one --recorder child
    args = parser.parse_args()
    if args.recorder and args.footer is not None:
        print(json.dumps(recorder_growth(args.recorder, bool(args.footer))))
        return
    if args.recorder:
        child = [sys.executable, __file__, "--recorder", str(args.recorder), "--footer"]
        results = [
            json.loads(subprocess.run([*child, f], capture_output=True, text=True, check=True).stdout) for f in "10"
        ]
        print(json.dumps({"benchmark": "soak_recorder", "cores": os.cpu_count(), "results": results}))
        return
    results = [soak(d, args.plant, args.viz, args.plots) for d in args.durations]
    ratio = results[-1]["peak_rss_mb"] / results[0]["peak_rss_mb"]
    report = {
        "benchmark": "soak",
        "cores": os.cpu_count(),
        "peak_ratio": round(ratio, 3),
        "flat": ratio <= FLAT,
        "results": results,
    }
    print(json.dumps(report, indent=None if args.json else 2))


if __name__ == "__main__":
    main()
