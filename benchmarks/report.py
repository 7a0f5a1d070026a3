"""What every benchmark shares: its command line, the timing statistics and the JSON object of the contract
(ARCHITECTURE.md: ``{"benchmark", "cores", "results": [{"case", "solver", "default", "median_us", "p99_us",
...}]}``)."""

from __future__ import annotations

import argparse
import json
import os
from collections.abc import Callable

import numpy as np


def parser(doc: str) -> argparse.ArgumentParser:
    """An argument parser with ``--json``, described by the first line of the script's docstring."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("--json", action="store_true", help="print one JSON object")
    return p


def timing(us) -> dict[str, float]:
    """Median and 99th percentile [us] of durations given in microseconds."""
    us = np.asarray(us, dtype=float)
    return {"median_us": round(float(np.median(us)), 1), "p99_us": round(float(np.percentile(us, 99)), 1)}


def emit(benchmark: str, results: list[dict], as_json: bool, line: Callable[[dict], str]) -> None:
    """Print the contract's JSON object, or one human line per result."""
    if as_json:
        print(json.dumps({"benchmark": benchmark, "cores": os.cpu_count(), "results": results}))
    else:
        for r in results:
            print(line(r))
