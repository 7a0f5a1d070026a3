"""Root error type of the sim package."""

from __future__ import annotations

from collections.abc import Iterable


class SimError(ValueError):
    """Bad input to the simulation side (unknown name, bad value); the message names the valid options."""


def unknown_name(kind: str, name: object, valid: Iterable[str], plural: str | None = None) -> SimError:
    """Error for an unknown name: ``unknown <kind> 'name'; valid <plural>: a, b, c`` (plural: kind + "s")."""
    return SimError(f"unknown {kind} {name!r}; valid {plural or kind + 's'}: {', '.join(valid)}")
