"""The rope as a sampled-data plant: model (ODE_model) + disturbance + integrator. numpy only."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ropesway_gym.disturbances import Disturbance, NoDisturbance
from ropesway_gym.integrator import ModalGaussLegendre
from ropesway_gym.model import BoundaryMotion, RopeModel

Array = NDArray[np.float64]


class RopePlant:
    """State ``x = (q, q_dot)`` of :class:`RopeModel` advanced with the damper held over each step.

    The integrator (:class:`ModalGaussLegendre`) works in the eigen-coordinates ``eta = V' q`` of ``K``,
    where the rope is N independent oscillators coupled by the rank-one damper, so a step costs O(N);
    ``x`` is converted on access. For the static car the forcing is linear in ``f(t) = (f1, f1', f1'')``
    (``f2`` follows from eq. (BC_relation)), so ``F + F~ U = (F0 + U F1) f(t)`` with ``F0, F1`` tabulated
    once from :meth:`RopeModel.forcing`.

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
        p = model.params
        n = model.n_modes
        if not (np.allclose(model.M, p.rho * np.eye(n)) and np.allclose(model.C, p.c_p * np.eye(n))):
            raise ValueError("RopePlant needs M = rho I and C = c_p I (the static car)")
        self.model = model
        self.dt = float(dt)
        self.substeps = int(substeps)
        self.disturbance: Disturbance = NoDisturbance()
        self.t = 0.0
        lam, self.V = np.linalg.eigh(model.K)
        units = [model.forcing(BoundaryMotion.from_f1(p, *e)) for e in np.eye(3)]
        F0 = np.stack([u[0] for u in units], axis=1)
        F1 = np.stack([u[1] for u in units], axis=1)
        self.integrator = ModalGaussLegendre(
            lam, p.rho, p.c_p, self.V.T @ model.phi_d, self.V.T @ F0, self.V.T @ F1, self.dt / self.substeps
        )
        #: Modal state ``(eta, eta_dot)``, shape ``(2, N)``; each step replaces the array (never mutates it).
        self.z = np.zeros((2, n))

    @property
    def x(self) -> Array:
        """The Galerkin state ``(q, q_dot)``, shape ``(2 N,)``."""
        return (self.z @ self.V.T).reshape(-1)

    @x.setter
    def x(self, value: Array) -> None:
        self.z = np.asarray(value, dtype=float).reshape(2, self.model.n_modes) @ self.V

    def reset(self, q: Array, q_dot: Array, disturbance: Disturbance, t: float = 0.0) -> None:
        n = self.model.n_modes
        self.x = np.concatenate([np.broadcast_to(q, (n,)), np.broadcast_to(q_dot, (n,))]).astype(float)
        self.disturbance = disturbance
        self.t = float(t)

    @property
    def q(self) -> Array:
        return self.V @ self.z[0]

    @property
    def q_dot(self) -> Array:
        return self.V @ self.z[1]

    def boundary(self, t: float) -> BoundaryMotion:
        return BoundaryMotion.from_f1(self.model.params, *self.disturbance(t))

    def _f(self, t: float) -> Array:
        return np.array(self.disturbance(t))

    def step(self, U: float) -> None:
        """Advance one sampling period with damper coefficient ``U`` (N s/m) held."""
        h = self.integrator.h
        for i in range(self.substeps):
            self.z = self.integrator.step(U, self._f, self.t + i * h, self.z)
        self.t += self.dt

    def rhs(self, t: float, x: Array, U: float) -> Array:
        """Continuous right-hand side ``A(U) x + b(t, U)`` straight from the model, for reference solvers."""
        return self.model.A(U) @ x + self.model.b(self.boundary(t), U)
