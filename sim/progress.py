"""Progress of a long episode on stderr (simulated time, real-time factor), only on an interactive terminal."""

from __future__ import annotations

import os
import sys
import time

START_AFTER = 3.0  # wall time before the first line [s]
EVERY = 1.0  # wall time between lines [s]


def interactive(stream=sys.stderr) -> bool:
    """True on a terminal outside CI (``CI`` unset)."""
    return bool(getattr(stream, "isatty", lambda: False)()) and not os.environ.get("CI")


class Progress:
    """Called by the loop after each WPG period; rewrites one line on ``stream`` once START_AFTER seconds passed.

    Args:
        duration: the episode's simulated length [s].
        stream: where to write (stderr).
    """

    def __init__(self, duration: float, stream=sys.stderr) -> None:
        self.duration = float(duration)
        self.stream = stream
        self.start = time.perf_counter()
        self._next = self.start + START_AFTER
        self.shown = False

    def __call__(self, outcome, t: float) -> None:
        now = time.perf_counter()
        if now < self._next:
            return
        self._next = now + EVERY
        rtf = t / (now - self.start) if now > self.start else 0.0
        self.stream.write(f"\rcowalk: {t:.1f} / {self.duration:g} s simulated, real time x{rtf:.2f}   ")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        """End the progress line (if one was shown)."""
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
