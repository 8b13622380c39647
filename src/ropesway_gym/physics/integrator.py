"""Time integration of the rope over one sampling period, at a cost linear in the number of modes.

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

The step is linear in the state, the damper's velocity, the input signal and the Woodbury unknowns, so
the stage solve folds into per-mode coefficient tables built once (numpy), which one compiled loop
(:func:`_run`, numba) applies: :meth:`ModalGaussLegendre.run` advances B environments over many steps in
one call, ~20 N + 150 flops per environment and step, instead of ~25 numpy calls per step.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit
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

        self._fold()

    def _fold(self) -> None:
        """Tables of :func:`_run`: ``y = D^-1 r`` written out as linear in its inputs (module docstring)."""
        h, m, c, lam, beta = self.h, self.m, self.c, self.lam, self.beta
        D = [self._Dinv[:, :, k] for k in range(4)]  # columns of D^-1, each (N, 4)
        # r = (eta_dot, acc + g1, eta_dot, acc + g2), acc = -(lam eta + c eta_dot) / m - beta (U beta' eta_dot / m)
        Y_e = -(lam / m)[:, None] * (D[1] + D[3])
        Y_ed = D[0] + D[2] - (c / m) * (D[1] + D[3])
        Y_v = -beta[:, None] * (D[1] + D[3])
        n, n_f = lam.size, self.G0.shape[1]

        def rows(Y: Array) -> Array:  # h/2 (y0 + y2, y1 + y3): the increments of (eta, eta_dot)
            return 0.5 * h * np.stack([Y[..., 0] + Y[..., 2], Y[..., 1] + Y[..., 3]], axis=-2)

        self._Ae = rows(Y_e) + np.array([[1.0], [0.0]])  # (2, N)
        self._Aed = rows(Y_ed) + np.array([[0.0], [1.0]])
        # Inputs X = (U beta' eta_dot / m, f(t1), f(t2), U f(t1), U f(t2), s w): out += X @ W
        W = np.zeros((1 + 4 * n_f + 2, 2, n))
        W[0] = rows(Y_v)
        for j, (G, Dk) in enumerate(((self.G0, D[1]), (self.G0, D[3]), (self.G1, D[1]), (self.G1, D[3]))):
            W[1 + j * n_f : 1 + (j + 1) * n_f] = np.moveaxis(rows(Dk)[:, :, None] * G[None], 2, 0)
        W[-2:] = -rows(self._DinvP.transpose(0, 2, 1)).transpose(2, 1, 0)  # (n, o, k) -> (k, o, n)
        self._W = W.reshape(W.shape[0], 2 * n)
        # Woodbury right-hand side Q' y = (beta' y[:, 1], beta' y[:, 3]) from the same inputs.
        self._Qe = beta[:, None] * Y_e[:, 1::2]
        self._Qed = beta[:, None] * Y_ed[:, 1::2]
        Wq = np.zeros((1 + 4 * n_f, 2))
        Wq[0] = beta @ Y_v[:, 1::2]
        for j, (G, Dk) in enumerate(((self.G0, D[1]), (self.G0, D[3]), (self.G1, D[1]), (self.G1, D[3]))):
            Wq[1 + j * n_f : 1 + (j + 1) * n_f] = G.T @ (beta[:, None] * Dk[:, 1::2])
        self._Wq = Wq

    def run(self, U: Array, f: Array, z: Array) -> tuple[Array, NDArray[np.intp]]:
        """Advance B states ``z`` (B, 2, N) over K periods of ``S`` steps ``h`` each, damper ``U[:, k]`` (B, K) held
        over period k; ``f`` (B, K, S, 2, n_f) is the input signal at the two collocation times of every step.

        Returns the new states and, per environment, the first period after which its state is not finite
        (-1 if none); such an environment is not advanced further (its returned state is that non-finite one).
        """
        return _run(
            self._Ae, self._Aed, self._W, self._Qe, self._Qed, self._Wq, self._QDinvP, self.beta, self.m, self.h,
            np.ascontiguousarray(U, dtype=float), np.ascontiguousarray(f, dtype=float),
            np.ascontiguousarray(z, dtype=float),
        )  # fmt: skip

    def step_batch(self, U: Array, f: Array, z: Array) -> Array:
        """Advance B states ``z`` (B, 2, N) by ``h`` with dampers ``U`` (B,) held; ``f`` (B, 2, n_f) is the input
        signal at the two collocation times ``t + c_s h``."""
        return self.run(np.asarray(U, dtype=float)[:, None], np.asarray(f)[:, None, None], z)[0]

    def step(self, U: float, f: Callable[[float], Array], t: float, z: Array) -> Array:
        """Advance ``z = (eta, eta_dot)`` from ``t`` to ``t + h`` with ``U`` held; ``f(t)`` is the input signal."""
        F = np.stack([np.asarray(f(t + c * self.h), dtype=float) for c in GL2_C])
        return self.step_batch(np.array([float(U)]), F[None], np.asarray(z, dtype=float)[None])[0]


@njit(cache=True)
def gl_periods(
    Ae: Array, Aed: Array, W: Array, Qe: Array, Qed: Array, Wq: Array, QDinvP: Array, beta: Array, m: float,
    h: float, U: Array, f: Array, z: Array,
) -> tuple[Array, NDArray[np.intp]]:  # fmt: skip
    """The folded Gauss-Legendre step (:meth:`ModalGaussLegendre._fold`) for every environment, period and step of
    :meth:`ModalGaussLegendre.run`: inputs ``X = (U beta' eta_dot / m, f(t1), f(t2), U f(t1), U f(t2), w)``,
    Woodbury ``w = s (I + s Q' D^-1 P)^-1 Q' y`` with ``s = U h / m``, then
    ``(eta, eta_dot) <- Ae eta + Aed eta_dot + X W``."""
    B, K, S, _, n_f = f.shape
    N = z.shape[2]
    nx = W.shape[0]
    out = z.copy()
    bad = np.full(B, -1, np.intp)
    X = np.empty(nx)
    QeT, QedT = np.ascontiguousarray(Qe.T), np.ascontiguousarray(Qed.T)  # (2, N): inner loops run along modes
    e1 = np.empty(N)
    e2 = np.empty(N)
    rows = np.empty(nx, np.intp)  # the inputs that are not zero, in order
    a0, b0, c0, d0 = QDinvP[0, 0], QDinvP[0, 1], QDinvP[1, 0], QDinvP[1, 1]
    for i in range(B):
        eta = out[i, 0]
        eta_dot = out[i, 1]
        for k in range(K):
            u = U[i, k]
            s = u * h / m
            a, b, c, d = 1.0 + s * a0, s * b0, s * c0, 1.0 + s * d0
            det = a * d - b * c
            for j in range(S):
                v = 0.0
                q0, q1 = 0.0, 0.0
                for n in range(N):
                    v += eta_dot[n] * beta[n]
                    q0 += eta[n] * QeT[0, n] + eta_dot[n] * QedT[0, n]
                    q1 += eta[n] * QeT[1, n] + eta_dot[n] * QedT[1, n]
                X[0] = u * v / m
                for r in range(2):
                    for g in range(n_f):
                        X[1 + r * n_f + g] = f[i, k, j, r, g]
                        X[1 + (2 + r) * n_f + g] = u * f[i, k, j, r, g]
                # The inputs that are exactly zero (an input at rest, the damper off) add nothing: skipped, here
                # and below (a skipped +-0 can only change the sign of a zero sum, never a value).
                na = 0
                for r in range(nx - 2):
                    if X[r] != 0.0:
                        rows[na] = r
                        na += 1
                        q0 += X[r] * Wq[r, 0]
                        q1 += X[r] * Wq[r, 1]
                X[nx - 2] = s * (d * q0 - b * q1) / det
                X[nx - 1] = s * (a * q1 - c * q0) / det
                for r in range(nx - 2, nx):
                    if X[r] != 0.0:
                        rows[na] = r
                        na += 1
                # (eta, eta_dot) <- Ae eta + Aed eta_dot + X W, mode by mode (each reads only its own state); the
                # same sums in the same order either way: in registers for few modes, along W's rows for many.
                if N <= 8:
                    for n in range(N):
                        y1 = eta[n] * Ae[0, n] + eta_dot[n] * Aed[0, n]
                        y2 = eta[n] * Ae[1, n] + eta_dot[n] * Aed[1, n]
                        for p in range(na):
                            r = rows[p]
                            y1 += X[r] * W[r, n]
                            y2 += X[r] * W[r, N + n]
                        eta[n] = y1
                        eta_dot[n] = y2
                else:
                    for n in range(N):
                        e1[n] = eta[n] * Ae[0, n] + eta_dot[n] * Aed[0, n]
                        e2[n] = eta[n] * Ae[1, n] + eta_dot[n] * Aed[1, n]
                    for p in range(na):
                        r = rows[p]
                        x = X[r]
                        for n in range(N):
                            e1[n] += x * W[r, n]
                            e2[n] += x * W[r, N + n]
                    for n in range(N):
                        eta[n] = e1[n]
                        eta_dot[n] = e2[n]
            finite = True
            for n in range(N):
                if not (np.isfinite(eta[n]) and np.isfinite(eta_dot[n])):
                    finite = False
            if not finite:
                bad[i] = k
                break
    return out, bad


@njit(cache=True)
def _run(
    Ae: Array, Aed: Array, W: Array, Qe: Array, Qed: Array, Wq: Array, QDinvP: Array, beta: Array, m: float,
    h: float, U: Array, f: Array, z: Array,
) -> tuple[Array, NDArray[np.intp]]:  # fmt: skip
    """:func:`gl_periods` for callers in Python (numba cannot call from Python a function that cached compiled
    callers also call: loaded with them, its entry point lacks its environment; the compiled decision calls
    :func:`gl_periods` itself)."""
    return gl_periods(Ae, Aed, W, Qe, Qed, Wq, QDinvP, beta, m, h, U, f, z)
