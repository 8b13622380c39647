"""The rope as a sampled-data plant: model (ODE_model) + disturbance + integrator. numpy only."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ropesway_gym.disturbances import Disturbance, NoDisturbance
from ropesway_gym.integrator import gauss_legendre_step
from ropesway_gym.model import BoundaryMotion, RopeModel

Array = NDArray[np.float64]


class RopePlant:
    """State ``x = (q, q_dot)`` of :class:`RopeModel` advanced with the damper held over each step.

    Args:
        model: the Galerkin model.
        dt: sampling time (s); the damper coefficient is held constant over each step.
        substeps: Gauss-Legendre steps per sampling period (1 is accurate to ~1e-10 for the
            paper's 2-mode rope at dt = 0.01 s; more are useful for many-mode plants).
    """

    def __init__(self, model: RopeModel, dt: float, substeps: int = 1) -> None:
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt={dt!r} is not allowed: dt must be a finite number > 0 s")
        if not (isinstance(substeps, (int, np.integer)) and substeps >= 1):
            raise ValueError(f"substeps={substeps!r} is not allowed: substeps must be an integer >= 1")
        self.model = model
        self.dt = float(dt)
        self.substeps = int(substeps)
        self.disturbance: Disturbance = NoDisturbance()
        self.t = 0.0
        self.x = np.zeros(2 * model.n_modes)

    def reset(self, q: Array, q_dot: Array, disturbance: Disturbance, t: float = 0.0) -> None:
        n = self.model.n_modes
        self.x = np.concatenate([np.broadcast_to(q, (n,)), np.broadcast_to(q_dot, (n,))]).astype(float)
        self.disturbance = disturbance
        self.t = float(t)

    @property
    def q(self) -> Array:
        return self.x[: self.model.n_modes]

    @property
    def q_dot(self) -> Array:
        return self.x[self.model.n_modes :]

    def boundary(self, t: float) -> BoundaryMotion:
        return BoundaryMotion.from_f1(self.model.params, *self.disturbance(t))

    def step(self, U: float) -> None:
        """Advance one sampling period with damper coefficient ``U`` (N s/m) held."""
        A = self.model.A(U)
        h = self.dt / self.substeps
        for i in range(self.substeps):
            t0 = self.t + i * h
            self.x = gauss_legendre_step(A, lambda t: self.model.b(self.boundary(t), U), t0, self.x, h)
        self.t += self.dt

    def rhs(self, t: float, x: Array, U: float) -> Array:
        """Continuous right-hand side ``A(U) x + b(t, U)``, for reference solvers."""
        return self.model.A(U) @ x + self.model.b(self.boundary(t), U)
