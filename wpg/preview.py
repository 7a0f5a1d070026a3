"""Condensed prediction over the preview horizon (eq. 9).

For one axis with state ``x0 = [c, c', c'']`` and jerks ``U = [u_0 .. u_{N-1}]``, the states at the
samples ``k = 1..N`` are ``X_k = A^k x0 + sum_{i<k} A^(k-1-i) B u_i``. Stacking positions, velocities
and accelerations gives ``pos = pos_x @ x0 + pos_u @ U`` (and likewise vel, acc): the rows of the
paper's U_x, U_u. The ZMP rows follow from D_k: ``O_x = pos_x - h_k acc_x``, ``O_u = pos_u - h_k acc_u``
with ``h_k = m c^z_k / (m g - f^z_k)``; the wrench term ``O_f F`` is the per-sample offset G_k f_k.
The same matrices serve both axes (x and y are decoupled in the dynamics).
"""

from __future__ import annotations

import numpy as np

from .errors import ModelError, require_positive
from .model import triple_integrator


class Preview:
    """Prediction matrices for a horizon of ``horizon`` samples of ``period`` [s] (eq. 9).

    Attributes:
        pos_x, vel_x, acc_x: (N, 3) state-to-sample maps.
        pos_u, vel_u, acc_u: (N, N) jerk-to-sample maps (lower triangular).
    """

    def __init__(self, period: float = 0.1, horizon: int = 16):
        require_positive("period", period)
        if int(horizon) != horizon or horizon < 1:
            raise ModelError(f"horizon must be a positive integer, got {horizon!r}")
        self.period = float(period)
        self.horizon = int(horizon)
        A, B = triple_integrator(self.period)
        n = self.horizon
        state = np.zeros((n, 3, 3))  # A^k, k = 1..N
        inputs = np.zeros((n, 3, n))  # effect of u_i on X_k
        Ak = np.eye(3)
        for k in range(n):
            Ak = A @ Ak
            state[k] = Ak
        AkB = [B]
        for _ in range(n - 1):
            AkB.append(A @ AkB[-1])
        for k in range(n):
            for i in range(k + 1):
                inputs[k, :, i] = AkB[k - i]
        self.pos_x, self.vel_x, self.acc_x = (np.ascontiguousarray(state[:, r, :]) for r in range(3))
        self.pos_u, self.vel_u, self.acc_u = (np.ascontiguousarray(inputs[:, r, :]) for r in range(3))
        for m in (self.pos_x, self.vel_x, self.acc_x, self.pos_u, self.vel_u, self.acc_u):
            m.setflags(write=False)

    @property
    def times(self) -> np.ndarray:
        """Sample times after the tick, ``T, 2T, .., N T`` [s]."""
        return self.period * np.arange(1, self.horizon + 1)
