"""Root error type of the whole-body package."""

from __future__ import annotations

from collections.abc import Iterable


class WholeBodyError(ValueError):
    """Any invalid input or failure raised by :mod:`wholebody`.

    Messages name the valid options where there are some.
    """


def unknown_name(kind: str, name: str, valid: Iterable[str]) -> WholeBodyError:
    """Build the error for a name that is not in a list of valid ones.

    Args:
        kind: What the name designates ("site", "body", "estimator", ...).
        name: The name given.
        valid: The valid names.

    Returns:
        An error whose message lists the valid names.
    """
    options = ", ".join(sorted(valid))
    return WholeBodyError(f"unknown {kind} {name!r}; valid: {options}")
