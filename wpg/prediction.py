"""Prediction of the external wrench over the preview horizon (section IV-A).

Every predictor maps the wrench measured at the tick (at the CoM, world-aligned,
``[f^x, f^y, f^z, n^x, n^y, n^z]`` [N, N m]) to its values at the sample times. The paper holds it
constant; the reference implementation also extrapolates linearly. The paper's stated future work, a
prediction that knows the partner, is :class:`SpringPartnerPrediction`: its force depends on the robot's
own predicted motion, linearly, so the QP stays a QP.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .errors import ConfigError, ModelError, require_finite


def _measured(wrench) -> np.ndarray:
    w = np.asarray(wrench, dtype=float).reshape(-1)
    if w.shape != (6,):
        raise ModelError(f"measured wrench must have 6 components [fx, fy, fz, nx, ny, nz], got shape {w.shape}")
    require_finite("measured wrench", w)
    return w


class WrenchPredictor:
    """Interface: ``predict(t0, wrench, times) -> (N, 6)`` for absolute sample times ``times`` [s]."""

    name = "abstract"

    def predict(self, t0: float, wrench, times: np.ndarray) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def reset(self) -> None:
        """Forget any history (new episode)."""


class NoWrench(WrenchPredictor):
    """The wrench is ignored (Herdt 2010: the baseline treats it as an unknown disturbance)."""

    name = "none"

    def predict(self, t0, wrench, times):
        return np.zeros((len(times), 6))


class ConstantWrench(WrenchPredictor):
    """The measured wrench is held over the horizon (the paper)."""

    name = "constant"

    def __init__(self):
        self._last: np.ndarray | None = None
        self._key = b""

    def predict(self, t0, wrench, times):
        w = np.asarray(wrench, dtype=float)
        last = self._last
        if last is not None and len(last) == len(times) and w.shape == (6,) and w.tobytes() == self._key:
            return last  # the same (valid) wrench as the last call
        w = _measured(wrench)
        last = np.tile(w, (len(times), 1))
        last.setflags(write=False)
        self._last, self._key = last, w.tobytes()
        return last


class LinearWrench(WrenchPredictor):
    """Current value plus its slope since the previous tick times the look-ahead."""

    name = "linear"

    def __init__(self):
        self._last: tuple[float, np.ndarray] | None = None

    def reset(self):
        self._last = None

    def predict(self, t0, wrench, times):
        w = _measured(wrench)
        slope = np.zeros(6)
        if self._last is not None and t0 > self._last[0]:
            slope = (w - self._last[1]) / (t0 - self._last[0])
        self._last = (t0, w)
        return w + (np.asarray(times, dtype=float) - t0)[:, None] * slope


class KnownWrench(WrenchPredictor):
    """A wrench known in advance (a scheduled push), sampled at the sample times.

    Args:
        wrench_at: t [s] -> (6,) wrench at the CoM.
    """

    name = "known"

    def __init__(self, wrench_at: Callable[[float], np.ndarray]):
        self._wrench_at = wrench_at

    def predict(self, t0, wrench, times):
        return np.array([self._wrench_at(float(t)) for t in times], dtype=float)


class SpringPartnerPrediction(ConstantWrench):
    """A partner that holds the robot through a spring-damper, its grip predicted to stay where it is.

    With the partner's stiffness k and damping b, the horizontal force at sample k is
    ``f_k = f_0 - k (c_k - c_0) - b (c'_k - c'_0)``: the measured force, changed by the robot's own predicted
    motion (it stretches the spring as it moves). ``predict`` gives the constant part ``f_0`` (with the
    measured f^z and torques held); the WPG adds the part linear in its variables from ``gains``.

    Args:
        stiffness: the partner's k [N/m].
        damping: the partner's b [N s/m].
    """

    name = "partner"

    def __init__(self, stiffness: float, damping: float):
        super().__init__()
        for label, value in (("stiffness", stiffness), ("damping", damping)):
            if not (np.isfinite(value) and value >= 0.0):
                raise ConfigError(f"partner {label} must be a finite value >= 0, got {value!r}")
        self.gains = (float(stiffness), float(damping))


PREDICTORS = {cls.name: cls for cls in (NoWrench, ConstantWrench, LinearWrench, SpringPartnerPrediction)}


def make_predictor(name: str, **params) -> WrenchPredictor:
    """Build a predictor by name: 'none', 'constant', 'linear' or 'partner' (with ``stiffness`` and ``damping``
    of the partner); 'known' needs a schedule."""
    if name not in PREDICTORS:
        raise ConfigError(f"unknown wrench prediction {name!r}; valid: {sorted(PREDICTORS)}")
    if name == "partner" and set(params) != {"stiffness", "damping"}:
        raise ConfigError("wrench prediction 'partner' needs the partner's stiffness and damping")
    return PREDICTORS[name](**params)
