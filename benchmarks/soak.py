"""Memory and recording size of long episodes: ``python benchmarks/soak.py --json [--durations 60 3600]``.

Runs ``cowalk scenario=walk_turn scenario.duration=D`` (recording on, default rate) in a subprocess for each D and
reports its peak resident memory (the child's ``ru_maxrss``), the recording's and the rows file's sizes, and the
real-time factor. Memory is flat when the peak of the longest run stays within 20 % of the shortest's.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

COWALK = str(Path(sys.executable).with_name("cowalk"))


def soak(duration: float, plant: str) -> dict:
    """One episode of ``duration`` [s] in a fresh process; its peak RSS [MB] and output sizes [MB]."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        code = (
            "import resource, subprocess, sys; "
            "p = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL); "
            "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, p.returncode)"
        )
        cmd = [COWALK, f"plant={plant}", "scenario=walk_turn", f"scenario.duration={duration}", f"hydra.run.dir={out}"]
        peak_kb, status = subprocess.run(
            [sys.executable, "-c", code, *cmd], capture_output=True, text=True, check=True
        ).stdout.split()
        metrics = json.loads((out / "metrics.json").read_text())
        size = {name: (out / name).stat().st_size / 1e6 for name in ("recording.rrd", "rows.parquet")}
    return {
        "case": f"walk_turn_{duration:g}s",
        "plant": plant,
        "default": True,
        "duration_s": duration,
        "exit_status": int(status),
        "fell": metrics["fell"],
        "peak_rss_mb": int(peak_kb) / 1024.0,
        "recording_mb": size["recording.rrd"],
        "rows_mb": size["rows.parquet"],
        "real_time_factor": metrics["real_time_factor"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--durations", type=float, nargs="+", default=[60.0, 3600.0], help="[s]")
    parser.add_argument("--plant", default="mujoco", choices=["mujoco", "lipm"])
    args = parser.parse_args()
    results = [soak(d, args.plant) for d in args.durations]
    ratio = results[-1]["peak_rss_mb"] / results[0]["peak_rss_mb"]
    report = {"benchmark": "soak", "cores": os.cpu_count(), "peak_ratio": ratio, "results": results}
    print(json.dumps(report, indent=None if args.json else 2))


if __name__ == "__main__":
    main()
