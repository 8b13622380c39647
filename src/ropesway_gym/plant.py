"""The rope as a sampled-data plant: model (ODE_model) + disturbance + integrator. numpy only."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ropesway_gym.disturbances import Disturbance, NoDisturbance
from ropesway_gym.integrator import GaussLegendre2
from ropesway_gym.model import BoundaryMotion, RopeModel

Array = NDArray[np.float64]


class RopePlant:
    """State ``x = (q, q_dot)`` of :class:`RopeModel` advanced with the damper held over each step.

    In first-order form ``x' = A(U) x + b(t, U)`` (see :class:`RopeModel`); for the static car the
    forcing is linear in ``f(t) = (f1, f1', f1'')`` (``f2`` follows from eq. (BC_relation)), so
    ``b = (B0 + U B1) f(t)`` with ``B0, B1`` tabulated once from :meth:`RopeModel.b`.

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
        units = [BoundaryMotion.from_f1(model.params, *e) for e in np.eye(3)]
        B0 = np.stack([model.b(u, 0.0) for u in units], axis=1)
        B1 = np.stack([model.b(u, 1.0) for u in units], axis=1) - B0
        self.integrator = GaussLegendre2(model.A(0.0), model.A(1.0) - model.A(0.0), B0, B1, self.dt / self.substeps)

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

    def _f(self, t: float) -> Array:
        return np.array(self.disturbance(t))

    def step(self, U: float) -> None:
        """Advance one sampling period with damper coefficient ``U`` (N s/m) held."""
        h = self.integrator.h
        for i in range(self.substeps):
            self.x = self.integrator.step(U, self._f, self.t + i * h, self.x)
        self.t += self.dt

    def rhs(self, t: float, x: Array, U: float) -> Array:
        """Continuous right-hand side ``A(U) x + b(t, U)`` straight from the model, for reference solvers."""
        return self.model.A(U) @ x + self.model.b(self.boundary(t), U)
