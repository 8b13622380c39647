r"""The moving car in the environment: ``n_envs`` ropes, each on its own car trip, stepped together in one compiled
loop, on either plant.

:class:`TripModes` is :class:`ropesway_gym.physics.moving_model.MovingModes` (the Galerkin model with the moving modes
``psi_j(y / l(t)) / sqrt(l(t))`` and the derived terms of :func:`ropesway_gym.physics.model.galerkin_matrices`),
:class:`TripElements` is :class:`ropesway_gym.physics.moving_model.MovingElements` (linear elements on the grid that
follows
``l(t)``, the damper on a node), both in the form :class:`ropesway_gym.envs.core.RopeSwayCore` steps: each sample the
damper coefficient is held, and the two-stage Gauss-Legendre method of
:func:`ropesway_gym.physics.moving_model.simulate` advances
``M x'' + C x' + K x = F`` with the damper's terms and the matrices at the stage times. Those matrices are fixed
pieces (the mode integrals of :class:`ropesway_gym.physics.model.ModeIntegrals`; the grid's tridiagonal pieces) times
scalars of ``(l, l', l'', a)``, so a step assembles them without Python and solves the stage equations: a dense
``2 N`` solve for the modes, a block-tridiagonal one (2 x 2 blocks, O(N)) for the elements.

The building: the machine room moves with the disturbance's first three channels ``(f1, f1', f1'')`` (the roof),
and the car with the building's mode ``sin(pi h / (2 H))`` at its own height ``h = H - l(t)``, differentiated
through ``l(t)`` (:func:`ropesway_gym.physics.moving_model.building_ends`; ground motion is not modelled here, so the
car
scenarios draw wind and harmonic sway, not earthquakes). The car follows a
:class:`~ropesway_gym.physics.moving_model.CarTrip`.

Steps are of fixed length (``dt / substeps``) and do not land on the trip's knots, where the jerk jumps; the
tests measure what that costs against :func:`~ropesway_gym.physics.moving_model.simulate`, which does land on them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ropesway_gym.params import RopeParams
from ropesway_gym.physics.disturbances import Disturbance, DisturbanceBank
from ropesway_gym.physics.integrator import GL2_A, GL2_C
from ropesway_gym.physics.model import ModeIntegrals, dpsi, psi
from ropesway_gym.physics.moving_model import CarTrip, MovingElements

Array = NDArray[np.float64]

#: Scale of ``l'`` in the observation (m/s): high-rise elevators run at up to about 10 m/s.
SPEED_SCALE = 10.0


def damper_modes(l: ArrayLike, l_dot: ArrayLike, l_dp: float, n_modes: int) -> tuple[Array, Array]:
    """The moving modes at the damper, which rides ``l_dp`` above the car: ``phi_d`` and ``phi_d_t``
    with the Galerkin velocity there ``v_d = phi_d' q_dot + phi_d_t' q`` (shapes ``(B, n_modes)`` for ``B`` lengths).

    The deflection is ``w = sum_j q_j psi_j(xi) / sqrt(l)`` with ``xi = y / l`` and the damper at ``xi_d = 1 - l_dp /
    l``; at fixed height above the car, ``d xi_d / dt = l_dp l' / l^2 = (1 - xi_d) l' / l``, and ``d (l^-1/2) / dt =
    -l' / (2 l^1.5)``, so ``phi_d = psi(xi_d) / sqrt(l)`` and ``phi_d_t = (l' / l) chi(xi_d) / sqrt(l)`` with
    ``chi = (1 - xi_d) psi'(xi_d) - psi(xi_d) / 2``."""
    l, l_dot = np.atleast_1d(np.asarray(l, float)), np.atleast_1d(np.asarray(l_dot, float))
    xi_d = (l - l_dp) / l
    j = np.arange(1, n_modes + 1)
    P = psi(j, xi_d).T
    chi = (1 - xi_d)[:, None] * dpsi(j, xi_d).T - 0.5 * P
    sq = np.sqrt(l)[:, None]
    return P / sq, (l_dot / l)[:, None] * chi / sq


@njit(cache=True)
def _trip_at(knots: Array, states: Array, jerk: Array, t: float) -> tuple[float, float, float]:
    """``(l, l', l'')`` of a trip at ``t`` (:meth:`CarTrip.state`)."""
    if t <= knots[0]:
        return states[0, 0], 0.0, 0.0
    if t >= knots[7]:
        return states[7, 0], 0.0, 0.0
    k = 0
    while k < 6 and t >= knots[k + 1]:
        k += 1
    s = t - knots[k]
    l, v, a, j = states[k, 0], states[k, 1], states[k, 2], jerk[k]
    return l + v * s + a * s * s / 2 + j * s**3 / 6, v + a * s + j * s * s / 2, a + j * s


@njit(cache=True)
def _kinematics(knots: Array, states: Array, jerk: Array, t: Array, out: Array) -> None:
    """``out[b]`` = ``l, l', l'', l'''`` of rope ``b``'s trip at ``t[b]``."""
    for b in range(t.size):
        l, ld, ldd = _trip_at(knots[b], states[b], jerk[b], t[b])
        out[b, 0], out[b, 1], out[b, 2] = l, ld, ldd
        k = 0
        while k < 6 and t[b] >= knots[b, k + 1]:
            k += 1
        out[b, 3] = jerk[b, k] if knots[b, 0] <= t[b] < knots[b, 7] else 0.0


@njit(cache=True)
def _ends(l: float, ld: float, ldd: float, roof: Array, H: float) -> tuple[float, float, float, float, float]:
    """The car end and the line from the roof motion ``roof = (x, x', x'')``: the car moves with the building's
    mode at its height ``h = H - l`` (:func:`ropesway_gym.physics.moving_model.building_ends`); returns ``f2'``,
    ``f2''`` and
    ``D = f1 - f2`` with the slope rates of :func:`ropesway_gym.physics.model.line_rates`."""
    x, xd, xdd = roof[0], roof[1], roof[2]
    k = math.pi / (2 * H)
    hd, hdd = -ld, -ldd
    s, c = math.sin(k * (H - l)), math.cos(k * (H - l))
    f2 = s * x
    f2d = k * c * hd * x + s * xd
    f2dd = -k * k * s * hd * hd * x + k * c * hdd * x + 2 * k * c * hd * xd + s * xdd
    D, Dd, Ddd = x - f2, xd - f2d, xdd - f2dd
    nu = ld / l
    return f2d, f2dd, D, Dd - nu * D, Ddd - 2 * nu * Dd - (ldd / l - 2 * nu * nu) * D


@njit(cache=True)
def _system(
    l: float, ld: float, ldd: float, roof: Array, U: float, con: Array, Q: Array, R: Array, OD: Array, DD: Array,
    P: Array, OP: Array, M_out: Array, C_out: Array, K_out: Array, F_out: Array,
) -> None:  # fmt: skip
    """``M, C + U C~, K + U K~, F + U F~`` of the moving modes at ``(l, l', l'')`` with the roof motion ``roof``
    (:func:`ropesway_gym.physics.model.galerkin_matrices`, :func:`ropesway_gym.physics.model.forcing`,
    :func:`ropesway_gym.physics.moving_model.building_ends`), written into the ``*_out`` arrays."""
    rho, c_p, g, m_e, M_cs, l_dp, H, relative = con[0], con[1], con[2], con[3], con[4], con[5], con[6], con[7]
    n = P.size
    a = ldd  # the car's acceleration (CarTrip.kinematics)
    nu = ld / l
    f2d, f2dd, D, slope_t, slope_tt = _ends(l, ld, ldd, roof, H)
    xi_d = (l - l_dp) / l
    sq = math.sqrt(l)
    kT1 = rho / l * (g - a)
    kT2 = (m_e * (g - a) + 0.5 * M_cs * g) / (l * l)
    kQ = rho * ldd / l + c_p * nu  # times (Q - I / 2)
    kN = rho * nu * nu  # times (3/4 I - Q - R)
    ubar_t = f2d + (l_dp / l) * slope_t
    if relative > 0.5:
        ubar_t -= f2d
    fa = -(rho * f2dd + c_p * f2d) + rho * (g - a) * D / l
    fb = -(rho * slope_tt + c_p * slope_t)
    p_d = np.empty(n)  # psi_j(xi_d) and chi_j(xi_d), once per call (not in the N^2 loop)
    chi = np.empty(n)
    for j in range(n):
        jj = (j + 1) * math.pi
        p_d[j] = math.sqrt(2.0) * math.sin(jj * xi_d)
        chi[j] = (1.0 - xi_d) * math.sqrt(2.0) * jj * math.cos(jj * xi_d) - 0.5 * p_d[j]
    for i in range(n):
        F_out[i] = sq * (fa * P[i] + fb * OP[i]) - U * p_d[i] / sq * ubar_t
        for j in range(n):
            e = 1.0 if i == j else 0.0
            M_out[i, j] = rho * e
            C_out[i, j] = rho * nu * (2.0 * Q[i, j] - e) + c_p * e + U * p_d[i] * p_d[j] / l
            K_out[i, j] = (
                kT1 * OD[i, j] + kT2 * DD[i, j] + kQ * (Q[i, j] - 0.5 * e) + kN * (0.75 * e - Q[i, j] - R[i, j])
                + U * nu / l * p_d[i] * chi[j]
            )  # fmt: skip


@njit(cache=True)
def _gl_update(q: Array, v: Array, k1: Array, k2: Array, h: float, A: Array) -> None:
    """The Gauss-Legendre step's update from the stage accelerations ``k1, k2``, in place."""
    for e in range(q.size):
        ka0 = v[e] + h * (A[0, 0] * k1[e] + A[0, 1] * k2[e])
        ka1 = v[e] + h * (A[1, 0] * k1[e] + A[1, 1] * k2[e])
        q[e] += 0.5 * h * (ka0 + ka1)
        v[e] += 0.5 * h * (k1[e] + k2[e])


@njit(cache=True)
def _finite(q: Array, v: Array) -> bool:
    for e in range(q.size):
        if not (math.isfinite(q[e]) and math.isfinite(v[e])):
            return False
    return True


@njit(cache=True)
def _run(
    z: Array, t: Array, U: Array, f: Array, dt: float, substeps: int, knots: Array, states: Array, jerk: Array,
    con: Array, Q: Array, R: Array, OD: Array, DD: Array, P: Array, OP: Array, A: Array, A2: Array, c: Array,
    bad: NDArray[np.intp],
) -> None:  # fmt: skip
    """Advance every rope ``b`` over ``U.shape[1]`` samples in place (``z[b] = (q, q')``), roof channels ``f[b]`` at
    the collocation times (sample, substep, stage); ``bad[b]`` the first sample after which the state is not finite
    (-1 if none), where that rope stops."""
    B, K = U.shape
    n = P.size
    h = dt / substeps
    Ms = np.empty((2, n, n))
    Cs = np.empty((2, n, n))
    Ks = np.empty((2, n, n))
    Fs = np.empty((2, n))
    S = np.empty((2 * n, 2 * n))
    r = np.empty(2 * n)
    for b in range(B):
        bad[b] = -1
        q = z[b, 0].copy()
        v = z[b, 1].copy()
        tb = t[b]
        for k in range(K):
            for m in range(substeps):
                t0 = tb + k * dt + m * h
                for i in range(2):
                    l, ld, ldd = _trip_at(knots[b], states[b], jerk[b], t0 + c[i] * h)
                    roof = f[b, (k * substeps + m) * 2 + i]
                    _system(l, ld, ldd, roof, U[b, k], con[b], Q, R, OD, DD, P, OP, Ms[i], Cs[i], Ks[i], Fs[i])
                for i in range(2):  # stage equations in the accelerations (moving._gauss_step)
                    for e in range(n):
                        acc = Fs[i, e]
                        for g in range(n):
                            acc -= Cs[i, e, g] * v[g] + Ks[i, e, g] * (q[g] + h * c[i] * v[g])
                        r[i * n + e] = acc
                    for j in range(2):
                        for e in range(n):
                            for g in range(n):
                                S[i * n + e, j * n + g] = (
                                    (Ms[i, e, g] if i == j else 0.0) + h * A[i, j] * Cs[i, e, g]
                                    + h * h * A2[i, j] * Ks[i, e, g]
                                )  # fmt: skip
                kv = np.asarray(np.linalg.solve(S, r), dtype=np.float64)
                _gl_update(q, v, kv[:n], kv[n:], h, A)
            if not _finite(q, v):
                bad[b] = k
                break
        z[b, 0] = q
        z[b, 1] = v


@njit(cache=True)
def _element_system(
    l: float, ld: float, ldd: float, roof: Array, U: float, con: Array, pieces: Array, z_low: Array, eta: Array,
    d: int, M_out: Array, C_out: Array, K_out: Array, F_out: Array,
) -> None:  # fmt: skip
    """The moving grid's tridiagonal ``M, C, K`` (as (3, N) diagonals) and ``F`` at ``(l, l', l'')``: the sums of
    fixed pieces of :meth:`ropesway_gym.physics.moving_model.MovingElements.system` and its load."""
    rho, c_p, g, m_e, M_cs, l_dp, H, relative = con[0], con[1], con[2], con[3], con[4], con[5], con[6], con[7]
    n = F_out.size
    a = ldd
    L, ga = l - l_dp, g - a
    mu = ld / L
    T_d = (m_e + rho * l_dp) * ga + 0.5 * M_cs * g
    kA = rho * ldd / L + c_p * mu
    for r in range(3):
        for e in range(n):
            M0 = pieces[0, r, e] + L * pieces[1, r, e]
            A = L * pieces[2, r, e]
            K_T = ga * pieces[3, r, e] + pieces[4, r, e] + T_d / L * pieces[5, r, e] + rho * ga * pieces[6, r, e]
            M_out[r, e] = rho * M0
            C_out[r, e] = c_p * M0 - 2 * rho * mu * A
            K_out[r, e] = K_T - kA * A - rho * mu * mu * L * pieces[7, r, e]
    C_out[1, d] += U
    # The load F_i = int N_i [alpha + gamma z] (MovingElements._load), on the nodes at this length.
    f2d, f2dd, D, slope_t, slope_tt = _ends(l, ld, ldd, roof, H)
    alpha = -rho * f2dd - c_p * f2d + rho * ga * D / l
    gamma = -(rho * slope_tt + c_p * slope_t) / l
    n_low = z_low.size - 1  # the damper's node index among all nodes
    for i in range(1, n + 1):  # all-node index of interior node i - 1
        za = z_low[i - 1] if i - 1 <= n_low else l_dp + eta[i - 1 - n_low] * L
        zi = z_low[i] if i <= n_low else l_dp + eta[i - n_low] * L
        zb = z_low[i + 1] if i + 1 <= n_low else l_dp + eta[i + 1 - n_low] * L
        h0, h1 = zi - za, zb - zi
        F_out[i - 1] = alpha * 0.5 * (h0 + h1) + gamma * (h0 * (za + 2 * zi) + h1 * (2 * zi + zb)) / 6.0
    ubar_t = f2d + (l_dp / l) * slope_t
    if relative > 0.5:
        ubar_t -= f2d
    F_out[d] -= U * ubar_t


@njit(cache=True)
def _tri_mv(X: Array, s: int, x: Array, i: int) -> float:
    """Row ``i`` of the tridiagonal ``X[s]`` (diagonals (3, N)) times ``x`` (no array views in the loops: each
    would cost a reference count)."""
    out = X[s, 1, i] * x[i]
    if i > 0:
        out += X[s, 0, i] * x[i - 1]
    if i < x.size - 1:
        out += X[s, 2, i] * x[i + 1]
    return out


@njit(cache=True)
def _run_elements(
    z: Array, t: Array, U: Array, f: Array, dt: float, substeps: int, knots: Array, states: Array, jerk: Array,
    con: Array, pieces: Array, z_low: Array, eta: Array, d: int, A: Array, A2: Array, c: Array,
    bad: NDArray[np.intp],
) -> None:  # fmt: skip
    """:func:`_run` for the moving grid: the stage equations, interleaved by node, are block tridiagonal with 2 x 2
    blocks (``moving._gauss_step``'s banded (3, 3) system), solved by block elimination: O(N) per step."""
    B, K = U.shape
    n = z.shape[2]
    h = dt / substeps
    Ms = np.empty((2, 3, n))
    Cs = np.empty((2, 3, n))
    Ks = np.empty((2, 3, n))
    Fs = np.empty((2, n))
    blk = np.empty((3, n, 2, 2))  # sub, diagonal, super blocks per node
    rhs = np.empty((n, 2))
    Dinv = np.empty((n, 2, 2))
    for b in range(B):
        bad[b] = -1
        q = z[b, 0].copy()
        v = z[b, 1].copy()
        w = np.empty(n)
        for k in range(K):
            for m in range(substeps):
                t0 = t[b] + k * dt + m * h
                for i in range(2):
                    l, ld, ldd = _trip_at(knots[b], states[b], jerk[b], t0 + c[i] * h)
                    roof = f[b, (k * substeps + m) * 2 + i]
                    _element_system(l, ld, ldd, roof, U[b, k], con[b], pieces, z_low, eta, d, Ms[i], Cs[i], Ks[i],
                                    Fs[i])  # fmt: skip
                for i in range(2):
                    for e in range(n):
                        w[e] = q[e] + h * c[i] * v[e]
                    for e in range(n):
                        rhs[e, i] = Fs[i, e] - _tri_mv(Cs, i, v, e) - _tri_mv(Ks, i, w, e)
                        for r in range(3):
                            for j in range(2):
                                blk[r, e, i, j] = (
                                    (Ms[i, r, e] if i == j else 0.0) + h * A[i, j] * Cs[i, r, e]
                                    + h * h * A2[i, j] * Ks[i, r, e]
                                )  # fmt: skip
                # Block elimination (Thomas): D_e = B_e - S_e D_{e-1}^-1 P_{e-1}, y_e = r_e - S_e D_{e-1}^-1 y_{e-1}.
                for e in range(n):
                    D00, D01, D10, D11 = blk[1, e, 0, 0], blk[1, e, 0, 1], blk[1, e, 1, 0], blk[1, e, 1, 1]
                    if e > 0:
                        S00, S01, S10, S11 = blk[0, e, 0, 0], blk[0, e, 0, 1], blk[0, e, 1, 0], blk[0, e, 1, 1]
                        I00, I01, I10, I11 = Dinv[e - 1, 0, 0], Dinv[e - 1, 0, 1], Dinv[e - 1, 1, 0], Dinv[e - 1, 1, 1]
                        G00 = S00 * I00 + S01 * I10
                        G01 = S00 * I01 + S01 * I11
                        G10 = S10 * I00 + S11 * I10
                        G11 = S10 * I01 + S11 * I11
                        P00, P01, P10, P11 = (
                            blk[2, e - 1, 0, 0],
                            blk[2, e - 1, 0, 1],
                            blk[2, e - 1, 1, 0],
                            blk[2, e - 1, 1, 1],
                        )
                        D00 -= G00 * P00 + G01 * P10
                        D01 -= G00 * P01 + G01 * P11
                        D10 -= G10 * P00 + G11 * P10
                        D11 -= G10 * P01 + G11 * P11
                        r0, r1 = rhs[e - 1, 0], rhs[e - 1, 1]
                        rhs[e, 0] -= G00 * r0 + G01 * r1
                        rhs[e, 1] -= G10 * r0 + G11 * r1
                    det = D00 * D11 - D01 * D10
                    Dinv[e, 0, 0], Dinv[e, 0, 1] = D11 / det, -D01 / det
                    Dinv[e, 1, 0], Dinv[e, 1, 1] = -D10 / det, D00 / det
                for e in range(n - 1, -1, -1):  # back substitution, in place: rhs[e] becomes (k1_e, k2_e)
                    r0, r1 = rhs[e, 0], rhs[e, 1]
                    if e < n - 1:
                        r0 -= blk[2, e, 0, 0] * rhs[e + 1, 0] + blk[2, e, 0, 1] * rhs[e + 1, 1]
                        r1 -= blk[2, e, 1, 0] * rhs[e + 1, 0] + blk[2, e, 1, 1] * rhs[e + 1, 1]
                    rhs[e, 0] = Dinv[e, 0, 0] * r0 + Dinv[e, 0, 1] * r1
                    rhs[e, 1] = Dinv[e, 1, 0] * r0 + Dinv[e, 1, 1] * r1
                _gl_update(q, v, rhs[:, 0], rhs[:, 1], h, A)
            if not _finite(q, v):
                bad[b] = k
                break
        z[b, 0] = q
        z[b, 1] = v


class TripPlant:
    """``n_envs`` ropes with a moving car, each with its own car trip, time and disturbance: the part of
    :class:`ropesway_gym.physics.plant.BatchPlant` the env core uses. :class:`TripModes` (the paper plant) and
    :class:`TripElements` (the converged plant) implement it.

    The state ``z`` has shape ``(n_envs, 2, N)``: the plant's coordinates and their rates. :meth:`energy` is the
    Lyapunov function of those coordinates at the current length, ``V = x_dot' M x_dot / 2 + x' K_T x / 2`` with the
    tension stiffness ``K_T(l, a)`` (eq. lyapunov1-t; with the car at rest the static model's ``V``).

    Args:
        params: the rope (its ``l`` the nominal length; each trip sets its own).
        n_dof: the plant's coordinates.
        dt: sampling time (s); the damper coefficient is held over each sample.
        substeps: Gauss-Legendre steps per sample.
        n_envs: number of ropes.
    """

    varied = False

    def __init__(self, params: RopeParams, n_dof: int, dt: float, substeps: int = 1, n_envs: int = 1) -> None:
        self.params = p = params
        self.n_dof = int(n_dof)
        self.dt, self.substeps, self.n_envs = float(dt), int(substeps), int(n_envs)
        self._con = np.tile(
            [p.rho, p.c_p, p.g, p.m_e / p.n_ropes, p.M_cs / p.n_ropes, p.l_dp, p.H,
             float(p.damper_velocity == "relative")],
            (self.n_envs, 1),
        )  # fmt: skip
        self.disturbances = DisturbanceBank(self.n_envs, 0.0)
        h = self.dt / self.substeps
        self._sub = (np.arange(self.substeps)[:, None] * h + GL2_C * h).reshape(-1)
        self.t = np.zeros(self.n_envs)
        self.z = np.zeros((self.n_envs, 2, self.n_dof))
        self.variant = np.zeros(self.n_envs, np.intp)
        self.trips: list[CarTrip] = [CarTrip(p.l, p.l)] * self.n_envs
        self._knots = np.zeros((self.n_envs, 8))
        self._states = np.zeros((self.n_envs, 8, 3))
        self._jerk = np.zeros((self.n_envs, 7))
        self._kin = np.zeros((self.n_envs, 4))
        self._kin_t: Array | None = None
        for i in range(self.n_envs):
            self._set_trip(i, self.trips[i])
        self._A2 = GL2_A @ GL2_A

    def _set_trip(self, i: int, trip: CarTrip) -> None:
        self.trips[i] = trip
        self._knots[i], self._states[i], self._jerk[i] = trip.table()
        self._kin_t = None

    def reset(
        self, i: int, q: ArrayLike, q_dot: ArrayLike, disturbance: Disturbance, trip: CarTrip, t: float = 0.0
    ) -> None:
        """Rope ``i`` at time ``t`` to the deflection of the moving-mode coefficients ``(q, q')`` (the car at rest
        then), with a new disturbance (its first three channels move the machine room) and car trip."""
        p = self.params
        if max(trip.l0, trip.l1) > p.H or min(trip.l0, trip.l1) <= 2 * p.l_dp:
            raise ValueError(
                f"trip={trip!r} is not allowed: its lengths must be in (2 l_dp, H] = ({2 * p.l_dp}, {p.H}] m"
            )
        l, l_dot, _, _ = trip.state(float(t))
        q, q_dot = np.atleast_1d(np.asarray(q, float)), np.atleast_1d(np.asarray(q_dot, float))
        if l_dot != 0.0 and (q.any() or q_dot.any()):
            raise ValueError(f"t={t!r} is not allowed: a rope that starts deflected needs the car at rest then")
        self.z = self.z.copy()
        self.z[i] = self._from_modes(q, q_dot, float(l))
        self.disturbances.set(i, disturbance)
        self._set_trip(i, trip)
        self.t = self.t.copy()
        self.t[i] = float(t)

    def kinematics(self) -> Array:
        """``l, l', l'', l'''`` of every rope now, shape ``(n_envs, 4)`` (:meth:`CarTrip.state`, batched)."""
        if self._kin_t is not self.t:  # once per new time array (each run and reset makes one)
            self._kin = np.empty((self.n_envs, 4))  # a new array: views handed out stay valid
            _kinematics(self._knots, self._states, self._jerk, self.t, self._kin)
            self._kin_t = self.t
        return self._kin

    def roof(self) -> Array:
        """The machine room's ``f1`` now (n_envs,), m."""
        return self.disturbances.grid(self.t, 1, 0.0, np.zeros(1))[:, 0, 0]

    def run(self, U: Array) -> NDArray[np.intp]:
        """Advance ``K = U.shape[1]`` samples, damper ``U[:, k]`` held over sample k. Returns, per rope, the first
        sample after which its state is not finite (-1 if none): that rope stops there, with that state and the time
        at the end of that sample (as :meth:`ropesway_gym.physics.plant.BatchPlant.run`)."""
        K = U.shape[1]
        f = np.ascontiguousarray(self.disturbances.grid(self.t, K, self.dt, self._sub)[..., :3])
        z = self.z.copy()
        bad = np.empty(self.n_envs, np.intp)
        self._advance(z, np.ascontiguousarray(U, dtype=float), f, bad)
        self.z = z
        self.t = self.t + self.dt * np.where(bad < 0, K, bad + 1)
        return bad

    # ---------------------------------------------------------------- each plant's own
    def _from_modes(self, q: Array, q_dot: Array, l: float) -> Array:
        raise NotImplementedError

    def _advance(self, z: Array, U: Array, f: Array, bad: NDArray[np.intp]) -> None:
        raise NotImplementedError

    @property
    def q(self) -> Array:
        """The first ``n_modes`` moving-mode coefficients of the deflection, (n_envs, n_modes)."""
        raise NotImplementedError

    @property
    def q_dot(self) -> Array:
        raise NotImplementedError

    def sway(self, xi: ArrayLike) -> Array:
        """The Galerkin part of the sway (relative to the line between the ends, as the static sensors read it) at
        span fractions ``xi`` from the machine room, shape ``(n_envs, len(xi))``, m."""
        raise NotImplementedError

    def damper_velocity(self) -> Array:
        """The Galerkin part of the rope's velocity at the damper, which moves with the car (n_envs,), m/s."""
        raise NotImplementedError

    def energy(self) -> Array:
        """``V`` of each rope (class docstring), J."""
        raise NotImplementedError


class TripModes(TripPlant):
    """The paper plant with a moving car: :class:`~ropesway_gym.physics.moving_model.MovingModes` of ``n_modes``
    modes; ``z[i] =
    (q, q')``, the moving-mode coefficients (:class:`TripPlant` for the arguments)."""

    def __init__(self, params: RopeParams, n_modes: int, dt: float, substeps: int = 1, n_envs: int = 1) -> None:
        super().__init__(params, n_modes, dt, substeps, n_envs)
        self.n_modes = int(n_modes)
        I = ModeIntegrals.compute(self.n_modes)
        self._I = (I.om_p_d, I.om2_d_d, I.om_d_d, I.d_d, I.p, I.p - I.x_p)

    def _from_modes(self, q: Array, q_dot: Array, l: float) -> Array:
        n = self.n_modes
        return np.stack([np.broadcast_to(q, (n,)), np.broadcast_to(q_dot, (n,))])

    def _advance(self, z: Array, U: Array, f: Array, bad: NDArray[np.intp]) -> None:
        Q, R, OD, DD, P, OP = self._I
        _run(z, self.t, U, f, self.dt, self.substeps, self._knots, self._states, self._jerk, self._con, Q, R, OD, DD,
             P, OP, GL2_A, self._A2, GL2_C, bad)  # fmt: skip

    @property
    def q(self) -> Array:
        return self.z[:, 0]

    @property
    def q_dot(self) -> Array:
        return self.z[:, 1]

    def basis(self, xi: ArrayLike) -> Array:
        """The moving modes ``psi_j(xi) / sqrt(l)`` of every rope at span fractions ``xi`` (from the machine room),
        shape ``(n_envs, N, len(xi))``."""
        l = self.kinematics()[:, 0]
        return psi(np.arange(1, self.n_modes + 1), np.atleast_1d(xi))[None] / np.sqrt(l)[:, None, None]

    def sway(self, xi: ArrayLike) -> Array:
        return np.einsum("bn,bnk->bk", self.q, self.basis(xi))

    def damper_velocity(self) -> Array:
        """``phi_d' q' + phi_d_t' q`` (:func:`damper_modes`), m/s."""
        kin = self.kinematics()
        phi_d, phi_d_t = damper_modes(kin[:, 0], kin[:, 1], self.params.l_dp, self.n_modes)
        return np.sum(self.q_dot * phi_d + self.q * phi_d_t, axis=1)

    def energy(self) -> Array:
        """``V = rho |q'|^2 / 2 + q' K_T(l, a) q / 2``, J."""
        p = self.params
        kin = self.kinematics()
        l, a = kin[:, 0], kin[:, 2]
        _, _, OD, DD, _, _ = self._I
        kT1 = p.rho / l * (p.g - a)
        kT2 = (p.m_e / p.n_ropes * (p.g - a) + 0.5 * p.M_cs / p.n_ropes * p.g) / l**2
        q, qd = self.q, self.q_dot
        strain = kT1 * np.einsum("bi,ij,bj->b", q, OD, q) + kT2 * np.einsum("bi,ij,bj->b", q, DD, q)
        return 0.5 * p.rho * np.sum(qd * qd, axis=1) + 0.5 * strain


class TripElements(TripPlant):
    """The converged plant with a moving car: :class:`~ropesway_gym.physics.moving_model.MovingElements`
    (``n_elements`` linear
    elements on the grid that follows ``l(t)``, the damper on a node); ``z[i] = (a, a')``, the deflections at the
    interior nodes and their rates at the moving nodes. :attr:`q`, :attr:`q_dot` are the projections of the
    deflection and of the nodal rates on the first ``n_modes`` moving modes (trapezoidal rule on the nodes).
    :class:`TripPlant` for the other arguments."""

    def __init__(
        self, params: RopeParams, n_elements: int, n_modes: int, dt: float, substeps: int = 1, n_envs: int = 1
    ) -> None:
        self.grid = MovingElements(params, n_elements)
        super().__init__(params, self.grid.n_dof, dt, substeps, n_envs)
        self.n_modes = int(n_modes)
        self._pieces, self._z_low, self._eta = self.grid.pieces()
        self._d = self.grid.d

    def nodes(self) -> Array:
        """Every rope's node heights above the car now (n_envs, n_elements + 1), m."""
        p = self.params
        L = self.kinematics()[:, 0] - p.l_dp
        up = p.l_dp + self._eta[None, 1:] * L[:, None]
        return np.concatenate([np.broadcast_to(self._z_low, (self.n_envs, self._z_low.size)), up], axis=1)

    def _from_modes(self, q: Array, q_dot: Array, l: float) -> Array:
        xi = 1.0 - self.grid.nodes(l)[1:-1] / l
        phi = psi(np.arange(1, q.size + 1), xi) / np.sqrt(l)  # (n_q, N)
        return np.stack([q @ phi, q_dot @ phi])

    def _advance(self, z: Array, U: Array, f: Array, bad: NDArray[np.intp]) -> None:
        _run_elements(z, self.t, U, f, self.dt, self.substeps, self._knots, self._states, self._jerk, self._con,
                      self._pieces, self._z_low, self._eta, self._d, GL2_A, self._A2, GL2_C, bad)  # fmt: skip

    def _project(self, x: Array) -> Array:
        nodes = self.nodes()
        l = nodes[:, -1]
        full = np.zeros((self.n_envs, nodes.shape[1]))
        full[:, 1:-1] = x
        phi = psi(np.arange(1, self.n_modes + 1), 1.0 - nodes / l[:, None]) / np.sqrt(l)[None, :, None]  # (n_q, B, .)
        g = full[None] * phi
        return np.swapaxes(np.sum(0.5 * (g[..., 1:] + g[..., :-1]) * np.diff(nodes)[None], axis=-1), 0, 1)

    @property
    def q(self) -> Array:
        return self._project(self.z[:, 0])

    @property
    def q_dot(self) -> Array:
        return self._project(self.z[:, 1])

    def sway(self, xi: ArrayLike) -> Array:
        nodes = self.nodes()
        heights = (1.0 - np.atleast_1d(np.asarray(xi, float)))[None] * nodes[:, -1:]
        full = np.zeros_like(nodes)
        full[:, 1:-1] = self.z[:, 0]
        return np.stack([np.interp(heights[b], nodes[b], full[b]) for b in range(self.n_envs)])

    def damper_velocity(self) -> Array:
        """``a_d'``: the damper's node rides with the car, so its rate is the material velocity there (m/s)."""
        return self.z[:, 1, self._d].copy()

    def energy(self) -> Array:
        """``V = rho a'' M0 a' / 2 + a' K_T a / 2`` with the grid's ``M0`` and ``K_T`` at the current length, J."""
        p = self.params
        kin = self.kinematics()
        L, ga = kin[:, 0] - p.l_dp, p.g - kin[:, 2]
        T_d = (p.m_e / p.n_ropes + p.rho * p.l_dp) * ga + 0.5 * p.M_cs / p.n_ropes * p.g
        P = self._pieces
        M0 = P[0][None] + L[:, None, None] * P[1][None]  # (B, 3, N)
        K_T = (ga[:, None, None] * P[3][None] + P[4][None] + (T_d / L)[:, None, None] * P[5][None]
               + p.rho * ga[:, None, None] * P[6][None])  # fmt: skip

        def quad(X: Array, x: Array) -> Array:  # x' X x for tridiagonal X (B, 3, N)
            return np.sum(x * (X[:, 1] * x), axis=1) + 2 * np.sum(x[:, 1:] * X[:, 0, 1:] * x[:, :-1], axis=1)

        a, ad = self.z[:, 0], self.z[:, 1]
        return 0.5 * p.rho * quad(M0, ad) + 0.5 * quad(K_T, a)
