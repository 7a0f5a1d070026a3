"""One bounded cache for everything the WPG keeps between ticks."""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

V = TypeVar("V")


class BoundedCache(Generic[V]):
    """A least-recently-used map of at most ``capacity`` entries (0 keeps nothing).

    Keys must name everything the value depends on: the WPG keys its caches by the formulation (its
    terms and their weights), the predictor's model and the QP's structure, so that changing any of
    them between ticks can never reuse a stale matrix.
    """

    def __init__(self, capacity: int = 64):
        self.capacity = int(capacity)
        self._entries: OrderedDict[Hashable, V] = OrderedDict()
        self.hits = self.misses = 0  # lookups that found / did not find their key

    def get(self, key: Hashable, build: Callable[[], V]) -> V:
        """The value under ``key``, built by ``build()`` (and kept) when absent."""
        value = self.lookup(key)
        return self.put(key, build()) if value is None else value

    def lookup(self, key: Hashable) -> V | None:
        """The value under ``key``, or None."""
        value = self._entries.get(key)
        if value is None:
            self.misses += 1
        else:
            self.hits += 1
            self._entries.move_to_end(key)
        return value

    def put(self, key: Hashable, value: V) -> V:
        """Keep ``value`` under ``key`` (dropping the least recently used entry when full); returns it."""
        if self.capacity > 0:
            self._entries[key] = value
            self._entries.move_to_end(key)
            if len(self._entries) > self.capacity:
                self._entries.popitem(last=False)
        return value

    def __contains__(self, key: Hashable) -> bool:
        return key in self._entries

    def __len__(self) -> int:
        return len(self._entries)

    def clear(self) -> None:
        self._entries.clear()
