"""Durations summarised in fixed memory: a log-binned histogram whose median and p99 stay within a stated relative
resolution of the exact ones (``np.percentile``), however many durations an episode adds (an hour on MuJoCo adds
720 000 IK steps)."""

from __future__ import annotations

import math

import numpy as np

GROWTH = 1.01  # ratio of consecutive bin edges
LOW, HIGH = 1e-3, 1e5  # [ms] the binned range (1 us .. 100 s); values outside fall into the end bins
RESOLUTION = math.sqrt(GROWTH) - 1.0  # relative error bound of a quantile of values inside [LOW, HIGH): ~0.499 %


class Durations:
    """A streaming histogram of durations [ms]: bins [LOW GROWTH^k, LOW GROWTH^(k+1)), each value counted in its
    bin and represented by the bin's geometric centre, which is within RESOLUTION (relative) of it.

    :meth:`quantile` interpolates between the two order statistics that bracket the rank, as ``np.percentile``
    does (linear method), with each order statistic replaced by its bin's centre; since the interpolation is a
    convex combination, its error is also within RESOLUTION of the exact quantile (for values in [LOW, HIGH)). The
    minimum and the maximum are kept exactly (the ranks 0 and n - 1), and the result is clamped to them. Memory:
    ~1900 counters, whatever the count; the sum (:attr:`total`) is exact.
    """

    BINS = math.ceil(math.log(HIGH / LOW) / math.log(GROWTH))

    def __init__(self) -> None:
        self.counts = np.zeros(self.BINS, dtype=np.int64)
        self.count = 0
        self.total = 0.0  # the durations' exact sum [ms]
        self.min, self.max = math.inf, -math.inf

    def add(self, values_ms) -> None:
        """Count one duration or an array of them [ms]."""
        v = np.asarray(values_ms, dtype=float).ravel()
        if v.size == 0:
            return
        if not (v >= 0.0).all():
            raise ValueError(f"durations must be finite and >= 0 ms; got {v[~(v >= 0.0)][0]}")
        with np.errstate(divide="ignore"):  # a zero duration: the first bin
            k = np.floor(np.log(v / LOW) / math.log(GROWTH))
        np.add.at(self.counts, np.clip(k, 0, self.BINS - 1).astype(np.int64), 1)
        self.count += v.size
        self.total += float(v.sum())
        self.min, self.max = min(self.min, float(v.min())), max(self.max, float(v.max()))

    def _order_statistic(self, cumulative: np.ndarray, rank: int) -> float:
        """The value of 0-based ``rank`` in sorted order: exact for the minimum and the maximum, else the centre of
        the bin that holds it."""
        if rank == 0:
            return self.min
        if rank == self.count - 1:
            return self.max
        b = int(np.searchsorted(cumulative, rank, side="right"))
        return LOW * GROWTH ** (b + 0.5)

    def quantile(self, p: float) -> float:
        """The p-quantile (p in [0, 1]) [ms], within RESOLUTION of ``np.percentile(values, 100 p)``."""
        if self.count == 0:
            raise ValueError("no durations")
        h = (self.count - 1) * float(p)
        i = math.floor(h)
        j = min(i + 1, self.count - 1)
        cumulative = np.cumsum(self.counts)
        lo, hi = self._order_statistic(cumulative, i), self._order_statistic(cumulative, j)
        return min(self.max, max(self.min, lo + (h - i) * (hi - lo)))

    def summary(self) -> dict[str, float] | None:
        """{"median", "p99"} [ms], None when nothing was added."""
        if self.count == 0:
            return None
        return {"median": self.quantile(0.5), "p99": self.quantile(0.99)}
