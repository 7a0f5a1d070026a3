"""Errors of the wpg package: one root type, messages that name the valid choices."""

from __future__ import annotations


class WpgError(ValueError):
    """Root of every error raised by :mod:`wpg`."""


class ModelError(WpgError):
    """A physical parameter or input is invalid (non-positive mass, f^z >= m g, NaN, ...)."""


class ConfigError(WpgError):
    """A configuration value is invalid or unknown."""


class QpError(WpgError):
    """The QP of a WPG tick could not be solved, or its answer failed verification.

    The problem is kept for inspection. Policy for a closed loop (see :mod:`wpg.mpc`): keep playing
    the previous plan (it stays valid over its whole horizon), count the failure, and retry at the
    next tick; stop the episode only when the previous plan runs out.

    Attributes:
        problem: the :class:`wpg.solver.QpProblem` that failed.
        reason: a short reason ("infeasible", "max iterations", "residual 3e-4 > 1e-7", ...).
    """

    def __init__(self, reason: str, problem=None):
        super().__init__(f"WPG QP failed: {reason}")
        self.reason = reason
        self.problem = problem


def require_finite(name: str, value) -> None:
    """Raise ModelError if ``value`` holds a NaN or an infinity."""
    import numpy as np

    if not np.isfinite(value).all():
        raise ModelError(f"{name} must be finite, got {value!r}")


def require_positive(name: str, value: float) -> None:
    """Raise ModelError unless ``value`` is a finite number > 0."""
    require_finite(name, value)
    if not value > 0.0:
        raise ModelError(f"{name} must be > 0, got {value!r}")


def require_nonnegative_fields(section: str, obj) -> None:
    """Raise ConfigError naming ``section.field`` for the first field of dataclass ``obj`` that is not a
    finite value >= 0."""
    import math

    for name, value in vars(obj).items():
        if not (math.isfinite(value) and value >= 0.0):
            raise ConfigError(f"{section}.{name} must be a finite value >= 0, got {value!r}")
