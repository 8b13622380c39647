"""Time integration of the linear ODE ``x' = A x + b(t)`` over one sampling period. numpy only.

The damper coefficient is held over each sampling period, so on each step the rope obeys a
linear ODE with constant ``A``. We integrate it with the two-stage Gauss-Legendre collocation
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
GL2_A = np.array([[0.25, 0.25 - _S3 / 6.0], [0.25 + _S3 / 6.0, 0.25]])
GL2_C = np.array([0.5 - _S3 / 6.0, 0.5 + _S3 / 6.0])


def gauss_legendre_step(A: Array, b: Callable[[float], Array], t: float, x: Array, h: float) -> Array:
    """One step of size ``h`` of the 2-stage Gauss-Legendre method for ``x' = A x + b(t)``.

    The stage slopes ``k_i = A (x + h sum_j a_ij k_j) + b(t + c_i h)`` are found by one linear solve
    of size ``2 n``; the step returns ``x + h (k_1 + k_2) / 2``.
    """
    n = x.shape[0]
    S = np.eye(2 * n) - h * np.kron(GL2_A, A)
    Ax = A @ x
    rhs = np.concatenate([Ax + b(t + GL2_C[0] * h), Ax + b(t + GL2_C[1] * h)])
    k = np.linalg.solve(S, rhs)
    return x + 0.5 * h * (k[:n] + k[n:])
