"""Time integration of the rope over one sampling period, at a cost linear in the number of modes. numpy only.

With the damper coefficient ``U`` held over each sampling period, the static-car rope (ODE_model) in the
eigen-coordinates ``eta = V' q`` of ``K = V diag(lambda) V'`` (``M = rho I``, ``C = c_p I``) reads

    rho eta'' + c_p eta' + diag(lambda) eta + U beta (beta' eta') = (G0 + U G1) f(t),

with ``beta = V' phi(y_d)``: N independent oscillators coupled only through the rank-one damper. We
integrate it with the two-stage Gauss-Legendre collocation method (order 4). It is A-stable, so any
admissible damping ``U`` in ``[0, c_max]`` is stable whatever the step; it conserves quadratic
invariants exactly, so with no damping and no forcing the rope's energy ``V`` is conserved to
round-off; and it is algebraically stable, so when the continuous system is passive (``dV/dt <= 0``)
every step is too: the discrete energy never increases. The tests check all three, and the accuracy
against ``scipy.integrate.solve_ivp``.

Each step solves the stage equations ``(I - h a (x) A) k = r`` of size ``4 N``. Without the damper the
matrix is block diagonal (one 4 x 4 block per oscillator, inverted once); the damper adds a rank-2
term (rank one in the state, times two stages), handled by the Woodbury identity with a 2 x 2 solve.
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


class ModalGaussLegendre:
    """Gauss-Legendre steps ``h`` for ``m eta'' + c eta' + diag(lam) eta + U beta beta' eta' = (G0 + U G1) f(t)``.

    Args:
        lam: modal stiffnesses ``lambda_i`` (N,), N/m per unit of eta.
        m, c: mass and damping per unit length shared by all modes (``rho``, ``c_p``).
        beta: the damper's rank-one vector (N,).
        G0, G1: forcing matrices (N, n_f) without and per unit of damper coefficient.
        h: step (s).

    The state is ``z = (eta, eta_dot)``, shape (2, N).
    """

    def __init__(self, lam: Array, m: float, c: float, beta: Array, G0: Array, G1: Array, h: float) -> None:
        self.lam, self.m, self.c, self.h = np.asarray(lam, float), float(m), float(c), float(h)
        self.beta = np.asarray(beta, float)
        self.G0, self.G1 = G0 / m, G1 / m
        n = self.lam.size
        # Per-oscillator first-order matrices A_i = [[0, 1], [-lam_i / m, -c / m]] and the 4 x 4 stage blocks
        # D_i = I - h (a (x) A_i), unknowns ordered (stage 1: eta, eta_dot; stage 2: eta, eta_dot).
        A = np.zeros((n, 2, 2))
        A[:, 0, 1] = 1.0
        A[:, 1, 0] = -self.lam / m
        A[:, 1, 1] = -c / m
        D = np.eye(4) - h * np.einsum("jk,nab->njakb", GL2_A, A).reshape(n, 4, 4)
        self._Dinv = np.linalg.inv(D)
        # Damper term of the stage matrix: -h a (x) A1 with A1 = -(1/m) e_v beta beta' e_v' is
        # (U h / m) P Q' with P = a (x) (e_v beta) (4N x 2) and Q' = I_2 (x) (e_v beta)' (2 x 4N).
        P = np.zeros((n, 4, 2))
        P[:, 1, :] = GL2_A[0][None, :] * self.beta[:, None]
        P[:, 3, :] = GL2_A[1][None, :] * self.beta[:, None]
        self._DinvP = np.einsum("nij,njk->nik", self._Dinv, P)  # (N, 4, 2)
        self._QDinvP = np.einsum("n,nsk->sk", self.beta, self._DinvP[:, 1::2, :])  # Q' D^-1 P, (2, 2)

    def _qt(self, y: Array) -> Array:
        """``Q' y``: the damper's velocity ``beta' eta_dot`` at each of the two stages (leading axis 2)."""
        return self.beta @ y[:, 1::2]

    def step(self, U: float, f: Callable[[float], Array], t: float, z: Array) -> Array:
        """Advance ``z = (eta, eta_dot)`` from ``t`` to ``t + h`` with ``U`` held; ``f(t)`` is the input signal."""
        h, m = self.h, self.m
        eta, eta_dot = z
        acc = -(self.lam * eta + self.c * eta_dot) / m  # A z, velocity rows
        if U != 0.0:
            acc -= U / m * (self.beta @ eta_dot) * self.beta
        G = self.G0 + U * self.G1
        r = np.empty((eta.size, 4))
        r[:, 0] = r[:, 2] = eta_dot
        r[:, 1] = acc + G @ f(t + GL2_C[0] * h)
        r[:, 3] = acc + G @ f(t + GL2_C[1] * h)
        y = np.einsum("nij,nj->ni", self._Dinv, r)
        if U != 0.0:  # Woodbury: (D + s P Q')^-1 r = y - s D^-1 P (I + s Q' D^-1 P)^-1 Q' y
            s = U * h / m
            (a, b), (c, d) = np.eye(2) + s * self._QDinvP
            q1, q2 = self._qt(y)
            det = a * d - b * c
            w = np.array([d * q1 - b * q2, a * q2 - c * q1]) / det
            y -= s * (self._DinvP @ w)
        out = np.empty_like(z)
        out[0] = eta + 0.5 * h * (y[:, 0] + y[:, 2])
        out[1] = eta_dot + 0.5 * h * (y[:, 1] + y[:, 3])
        return out
