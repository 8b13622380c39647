"""Time integration of ``x' = (A0 + U A1) x + (B0 + U B1) f(t)`` over one sampling period. numpy only.

The damper coefficient ``U`` is held over each sampling period, so on each step the rope obeys a
linear ODE with constant coefficients. We integrate it with the two-stage Gauss-Legendre collocation
method (order 4). It is A-stable, so any admissible damping ``U`` in ``[0, c_max]`` is stable
whatever the step; it conserves quadratic invariants exactly, so with no damping and no forcing
the rope's energy ``V`` is conserved to round-off; and it is algebraically stable, so when the
continuous system is passive (``dV/dt <= 0``) every step is too: the discrete energy never
increases. The tests check all three, and the accuracy against ``scipy.integrate.solve_ivp``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

_S3 = np.sqrt(3.0)
#: Butcher tableau of the 2-stage Gauss-Legendre method.
GL2_A = np.array([[0.25, 0.25 - _S3 / 6.0], [0.25 + _S3 / 6.0, 0.25]])
GL2_C = np.array([0.5 - _S3 / 6.0, 0.5 + _S3 / 6.0])


class GaussLegendre2:
    """Steps of size ``h`` for ``x' = (A0 + U A1) x + (B0 + U B1) f(t)``, ``U`` constant over a step.

    The stage slopes ``k_i = A (x + h sum_j a_ij k_j) + b(t + c_i h)`` solve one linear system of size
    ``2 n``, ``(I - h a (x) A) k = (A x + b(t + c_1 h), A x + b(t + c_2 h))``, whose matrix is affine in
    ``U`` and assembled from parts computed once; the step returns ``x + h (k_1 + k_2) / 2``.
    """

    def __init__(self, A0: Array, A1: Array, B0: Array, B1: Array, h: float) -> None:
        n = A0.shape[0]
        self.A0, self.A1, self.B0, self.B1, self.h = A0, A1, B0, B1, float(h)
        self._S0 = np.eye(2 * n) - h * np.kron(GL2_A, A0)
        self._S1 = -h * np.kron(GL2_A, A1)
        self.n = n

    def step(self, U: float, f: Callable[[float], Array], t: float, x: Array) -> Array:
        """Advance ``x`` from ``t`` to ``t + h`` with ``U`` held; ``f(t)`` is the input signal."""
        h = self.h
        A = self.A0 + U * self.A1
        B = self.B0 + U * self.B1
        Ax = A @ x
        rhs = np.concatenate([Ax + B @ f(t + GL2_C[0] * h), Ax + B @ f(t + GL2_C[1] * h)])
        k = np.linalg.solve(self._S0 + U * self._S1, rhs)
        return x + 0.5 * h * (k[: self.n] + k[self.n :])
