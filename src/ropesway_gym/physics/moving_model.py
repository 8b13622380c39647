r"""The moving car: car trips, the rope of time-varying length on both plants, its energy balance.

The derivation is in :mod:`ropesway_gym.physics.model` (section "Moving car"): in the material coordinate ``z = l(t)
- y``
(height above the car) PDE (1) is the static string (M1) on ``0 < z < l(t)``, whose top end moves through the
sheave, and its energy obeys the balance (E1). This module holds what that needs beyond the static plants:

* :class:`CarTrip`: an elevator's jerk-limited motion profile (7 phases of constant jerk) between two rope
  lengths, ``l(t)`` and its first three derivatives;
* :class:`MovingModes`: the paper plant, the Galerkin model with the moving modes ``psi_j(y / l(t)) / sqrt(l(t))``;
* :class:`MovingElements`: the converged plant, linear finite elements on a grid that follows the length: the
  ``l_dp`` between the car and the damper keeps its elements (they ride with the car, and the damper stays on a
  node), the span above the damper is stretched uniformly;
* :func:`simulate`: both integrated with ``scipy.integrate.solve_ivp`` for a constant damper coefficient;
* :func:`energy` and :func:`energy_rates`: the rope's energy and the terms of (E1), evaluated on either plant's
  field, so the balance checks the discretisation, not the integrator.

Both models give ``M q'' + C q' + K q = F`` at time ``t`` (:meth:`MovingModes.system`) with the damper included,
and the fields ``u``, ``u_t`` (at fixed ``z``) and ``u_z`` anywhere on the span (``fields``): the same protocol.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ropesway_gym.params import RopeParams
from ropesway_gym.physics.converged import fe_grid
from ropesway_gym.physics.model import (
    BoundaryMotion,
    Kinematics,
    ModeIntegrals,
    dpsi,
    forcing,
    galerkin_matrices,
    line_rates,
    psi,
)

Array = NDArray[np.float64]
BoundaryFn = Callable[[float], BoundaryMotion]
#: Initial deflection: ``w(z)``, ``w_z(z)`` and the material velocity ``w_t(z)`` (at fixed ``z``), vectorised in z.
Profile = Callable[[Array], Array]


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name}={value!r} is not allowed: {name} must be a finite number > 0")
    return value


@dataclass(frozen=True)
class CarTrip:
    """A car trip from rope length ``l0`` to ``l1`` (m) starting at ``t0`` (s): the standard jerk-limited profile.

    Seven phases of constant jerk (``+j, 0, -j`` up to the peak speed, a cruise, ``-j, 0, +j`` down to rest),
    limited by the speed ``v_max`` (m/s), acceleration ``a_max`` (m/s^2) and jerk ``j_max`` (m/s^3). When the trip is
    too short to reach ``v_max`` the peak speed is the one that covers the distance (found by bisection), and when
    it is too short to reach ``a_max`` the constant-acceleration phases vanish. ``l`` grows when the car goes down.
    Before ``t0`` and after the trip the car is at rest.
    """

    l0: float
    l1: float
    t0: float = 0.0
    v_max: float = 8.0
    a_max: float = 1.0
    j_max: float = 2.0
    _knots: Array = field(init=False, repr=False)
    _jerk: Array = field(init=False, repr=False)
    _states: Array = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("l0", "l1", "v_max", "a_max", "j_max"):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        if not math.isfinite(self.t0):
            raise ValueError(f"t0={self.t0!r} is not allowed: t0 must be a finite number (s)")
        j, a = self.j_max, self.a_max
        distance = abs(self.l1 - self.l0)

        def phase(vp: float) -> tuple[float, float]:  # (jerk time, constant-acceleration time) to reach vp
            if vp * j >= a * a:
                return a / j, vp / a - a / j
            return math.sqrt(vp / j), 0.0

        def phase_distance(vp: float) -> float:
            tj, ta = phase(vp)
            return vp * (2 * tj + ta) / 2  # the speed curve is point-symmetric about its middle

        vp = self.v_max
        if 2 * phase_distance(vp) > distance:
            lo, hi = 0.0, vp
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if 2 * phase_distance(mid) < distance else (lo, mid)
            vp = 0.5 * (lo + hi)
        tj, ta = phase(vp)
        tc = max(0.0, (distance - 2 * phase_distance(vp)) / vp) if vp > 0 else 0.0
        durations = np.array([tj, ta, tj, tc, tj, ta, tj])
        sign = 1.0 if self.l1 >= self.l0 else -1.0
        jerk = sign * j * np.array([1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0])
        knots = self.t0 + np.concatenate([[0.0], np.cumsum(durations)])
        states = np.zeros((8, 3))  # (l, l', l'') at each knot
        states[0] = (self.l0, 0.0, 0.0)
        for k in range(7):
            l, v, acc = states[k]
            dt, jk = durations[k], jerk[k]
            states[k + 1] = (
                l + v * dt + acc * dt**2 / 2 + jk * dt**3 / 6,
                v + acc * dt + jk * dt**2 / 2,
                acc + jk * dt,
            )
        states[-1] = (self.l1, 0.0, 0.0)  # exact at rest (round-off of the bisection)
        object.__setattr__(self, "_knots", knots)
        object.__setattr__(self, "_jerk", jerk)
        object.__setattr__(self, "_states", states)

    @property
    def knots(self) -> tuple[float, ...]:
        """Times (s) where the jerk changes: the trip's start, its phase boundaries and its end."""
        return tuple(float(k) for k in self._knots)

    def table(self) -> tuple[Array, Array, Array]:
        """The profile as arrays: the 8 knots (s), ``(l, l', l'')`` at each (8, 3) and the 7 phases' jerks."""
        return self._knots.copy(), self._states.copy(), self._jerk.copy()

    @property
    def duration(self) -> float:
        """Length of the trip (s)."""
        return float(self._knots[-1] - self._knots[0])

    @property
    def peak_speed(self) -> float:
        """Highest ``|l'|`` (m/s)."""
        return float(np.abs(self._states[:, 1]).max())

    def state(self, t: ArrayLike) -> Array:
        """``(l, l', l'', l''')`` at ``t``, shape ``(..., 4)``: exact (piecewise cubic ``l``)."""
        t = np.asarray(t, dtype=float)
        k = np.clip(np.searchsorted(self._knots, t, side="right") - 1, 0, 6)
        before, after = t < self._knots[0], t >= self._knots[-1]
        dt = np.clip(t - self._knots[k], 0.0, None)
        l, v, acc = (self._states[k, i] for i in range(3))
        jk = self._jerk[k]
        out = np.stack(
            [l + v * dt + acc * dt**2 / 2 + jk * dt**3 / 6, v + acc * dt + jk * dt**2 / 2, acc + jk * dt, jk], axis=-1
        )
        out = np.where(before[..., None], np.array([self.l0, 0.0, 0.0, 0.0]), out)
        return np.where(after[..., None], np.array([self.l1, 0.0, 0.0, 0.0]), out)

    def kinematics(self, t: float) -> Kinematics:
        """The rope's :class:`~ropesway_gym.physics.model.Kinematics` at ``t``; the car's acceleration is
        ``a = l''``."""
        l, v, acc, _ = self.state(t)
        return Kinematics(float(l), float(v), float(acc), float(acc))

    def jerk(self, t: float) -> float:
        """``l'''`` (m/s^3) at ``t``: the rate of change of the car's acceleration, which changes the tension."""
        return float(self.state(t)[3])


def line(b: BoundaryMotion, kin: Kinematics, z: ArrayLike) -> tuple[Array, Array, float]:
    """The line ``ubar = f2 + (z / l) (f1 - f2)`` of eq. (6), its velocity at fixed ``z`` and its slope ``ubar_z``."""
    z = np.asarray(z, dtype=float)
    D, slope_t, _ = line_rates(b, kin)
    s = z / kin.l
    return b.f2 + s * D, b.f2_dot + s * slope_t, D / kin.l


class MovingPlant(Protocol):
    """What :func:`simulate`, :func:`energy` and :func:`energy_rates` need of a moving-car plant."""

    params: RopeParams
    n_dof: int

    def system(self, kin: Kinematics, b: BoundaryMotion, U: float) -> tuple[Array, Array, Array, Array]: ...

    def fields(self, x: Array, kin: Kinematics, b: BoundaryMotion, z: ArrayLike) -> tuple[Array, Array, Array]: ...

    def quadrature(self, kin: Kinematics) -> tuple[Array, Array]: ...

    def initial_state(self, kin: Kinematics, b: BoundaryMotion, w: Profile, w_z: Profile, w_t: Profile) -> Array: ...


class MovingModes:
    """The paper plant with a moving car: (ODE_model) with the derived moving-mode terms of :mod:`model`.

    The state is ``x = (q, q')``; ``q`` are the coefficients of the modes ``psi_j(xi) / sqrt(l(t))``, ``xi = y / l``.
    """

    def __init__(self, params: RopeParams, n_modes: int = 2) -> None:
        self.params = params
        self.integrals = ModeIntegrals.compute(n_modes)
        self.n_dof = int(n_modes)
        self._j = np.arange(1, n_modes + 1)
        xg, wg = np.polynomial.legendre.leggauss(4 * n_modes + 60)
        self._xi_q, self._w_q = 0.5 * (xg + 1.0), 0.5 * wg

    def system(self, kin: Kinematics, b: BoundaryMotion, U: float) -> tuple[Array, Array, Array, Array]:
        """``M, C + U C~, K + U K~, F + U F~`` at the kinematics ``kin`` and boundary motion ``b``."""
        m = galerkin_matrices(self.params, self.n_dof, kin, self.integrals)
        F, F_tilde = forcing(self.params, self.n_dof, b, kin, self.integrals)
        return m.M, m.C + U * m.C_tilde, m.K + U * m.K_tilde, F + U * F_tilde

    def _basis(self, kin: Kinematics, z: Array) -> tuple[Array, Array, Array]:
        """``phi_j``, ``phi_j_t`` (at fixed z) and ``phi_j_z`` at ``z``, each ``(N, len(z))``."""
        l, nu = kin.l, kin.l_dot / kin.l
        xi = 1.0 - z / l
        P, D = psi(self._j, xi), dpsi(self._j, xi)
        return P / math.sqrt(l), nu / math.sqrt(l) * ((1.0 - xi) * D - 0.5 * P), -D / l**1.5

    def fields(self, x: Array, kin: Kinematics, b: BoundaryMotion, z: ArrayLike) -> tuple[Array, Array, Array]:
        """``u``, ``u_t`` (at fixed ``z``) and ``u_z`` at heights ``z`` above the car for the state ``x``."""
        z = np.atleast_1d(np.asarray(z, dtype=float))
        q, qd = x[: self.n_dof], x[self.n_dof :]
        phi, phi_t, phi_z = self._basis(kin, z)
        ub, ub_t, ub_z = line(b, kin, z)
        return ub + q @ phi, ub_t + qd @ phi + q @ phi_t, ub_z + q @ phi_z

    def quadrature(self, kin: Kinematics) -> tuple[Array, Array]:
        """Gauss-Legendre nodes ``z`` and weights over the span, exact for the energy of this basis."""
        return kin.l * self._xi_q, kin.l * self._w_q

    def initial_state(self, kin: Kinematics, b: BoundaryMotion, w: Profile, w_z: Profile, w_t: Profile) -> Array:
        """The projection of a deflection ``w`` with material velocity ``w_t``: ``q_j = int w phi_j dz``, ``q'`` from
        ``w_t = sum (q_j' phi_j + q_j phi_j_t)`` projected."""
        z, wq = self.quadrature(kin)
        phi, phi_t, _ = self._basis(kin, z)
        q = phi @ (wq * w(z))
        qd = phi @ (wq * (w_t(z) - q @ phi_t))
        return np.concatenate([q, qd])


class MovingElements:
    """The converged plant with a moving car: PDE (M1) by linear finite elements on a grid that follows ``l(t)``.

    The grid is :func:`ropesway_gym.physics.converged.fe_grid`'s at the length ``l_ref``, in heights above the car. The
    elements between the car and the damper keep their length (they ride with the car, and the damper stays on a
    node); the nodes above the damper keep their fraction ``eta`` of the span ``L = l - l_dp``, so they move at the
    mesh velocity ``w_m = (z - l_dp) mu``, ``mu = l' / L``. The hat functions move with the nodes,
    ``N_k_t = -w_m N_k_z`` at fixed ``z``, and the Galerkin method on (M1) with ``u = ubar + sum_k a_k N_k`` (interior
    nodes) gives

        rho M0 a'' + (c_p M0 + 2 rho B + U e_d e_d') a' + (K_T + rho (B' - G) + c_p B) a = F + U F~,

    with ``M0 = int N_i N_k``, ``B = int N_i N_k_t = -l' A0``, ``G = int N_i_t N_k_t = mu^2 L G0`` and
    ``K_T = int T N_i' N_k'``, where ``A0 = int N_i eta N_k_eta deta`` and ``G0 = int eta^2 N_i_eta N_k_eta deta``
    on the stretched span (fixed). The ``rho`` stiffness term is ``rho (B' - G)``, the derivative of ``int N_i u_t``
    less ``int N_i_t u_t``, not ``rho int N_i N_k_tt``: the moving kinks make ``N_tt`` a measure. The forcing is that of
    :func:`ropesway_gym.physics.model.forcing` with ``N_k`` in place of ``phi_k``; the damper's node has ``N_t = 0``, so
    ``K~ = 0``. ``M0`` of the stretched span scales with ``L``, its ``K_T`` is affine in ``L`` and ``1 / L``: every
    matrix at time ``t`` is a sum of fixed tridiagonal matrices times scalars of ``(l, l', l'', a)``. The state is
    ``x = (a, a')`` (nodal deflections and their rates at the moving nodes).
    """

    def __init__(self, params: RopeParams, n_elements: int = 200, l_ref: float | None = None) -> None:
        self.params = params
        l_ref = params.l if l_ref is None else float(l_ref)
        y, d = fe_grid(_with_length(params, l_ref), n_elements)
        z = (l_ref - y)[::-1]  # heights above the car, increasing: z_0 = 0 (car) ... z_n = l (sheave)
        self.n_elements = z.size - 1
        self.d_node = self.n_elements - d  # the damper's node in z order
        self.d = self.d_node - 1  # its interior index
        self.n_dof = self.n_elements - 1
        self.tridiagonal = True  # M, C, K are: simulate's steps solve banded systems
        lower, L_ref = z[: self.d_node + 1], l_ref - params.l_dp
        self._z_low = lower
        self._eta = (z[self.d_node :] - params.l_dp) / L_ref  # 0 ... 1

        # The fixed pieces of M0, A0, G0 and K_T (class docstring), assembled on all nodes, then the interior kept.
        p, n = params, self.n_elements
        h_low, d_eta = np.diff(lower), np.diff(self._eta)
        eta_a, eta_b = self._eta[:-1], self._eta[1:]
        m_e, cs = p.m_e / p.n_ropes, 0.5 * p.M_cs / p.n_ropes * p.g
        z_mid = 0.5 * (lower[:-1] + lower[1:])
        mass, stiff = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0, np.array([[1.0, -1.0], [-1.0, 1.0]])
        e_low, e_up = np.arange(self.d_node), np.arange(self.d_node, n)

        def assemble(elements: NDArray[np.intp], blocks: Array) -> Array:
            out = np.zeros((n + 1, n + 1))
            for e, blk in zip(elements, blocks, strict=True):
                out[e : e + 2, e : e + 2] += blk
            return out[1:n, 1:n]

        self._M_low = assemble(e_low, h_low[:, None, None] * mass)
        self._M_up = assemble(e_up, d_eta[:, None, None] * mass)  # times L
        ia, ib = (2 * eta_a + eta_b) / 6.0, (eta_a + 2 * eta_b) / 6.0
        self._A_up = assemble(e_up, np.stack([np.stack([-ia, ia], -1), np.stack([-ib, ib], -1)], 1))  # times L
        self._K_low_g = assemble(e_low, ((m_e + p.rho * z_mid) / h_low)[:, None, None] * stiff)  # times (g - a)
        self._K_low_cs = assemble(e_low, (cs / h_low)[:, None, None] * stiff)
        self._K_up0 = assemble(e_up, (1.0 / d_eta)[:, None, None] * stiff)  # times T(l_dp) / L
        self._K_up1 = assemble(e_up, (0.5 * (eta_a + eta_b) / d_eta)[:, None, None] * stiff)  # times rho (g - a)
        self._G_up = assemble(e_up, ((eta_b**3 - eta_a**3) / (3 * d_eta**2))[:, None, None] * stiff)  # times L

    def pieces(self) -> tuple[Array, Array, Array]:
        """The fixed tridiagonal pieces as diagonals, shape (8, 3, N) (sub, main, super; ``sub[0]``, ``super[-1]``
        unused), in the order ``M_low, M_up, A_up, K_low_g, K_low_cs, K_up0, K_up1, G_up`` (their factors in
        :meth:`system`), and the grid's fixed parts: the lower nodes' heights and the upper nodes' fractions ``eta``."""
        out = np.zeros((8, 3, self.n_dof))
        mats = (self._M_low, self._M_up, self._A_up, self._K_low_g, self._K_low_cs, self._K_up0, self._K_up1,
                self._G_up)  # fmt: skip
        for k, X in enumerate(mats):
            out[k, 0, 1:], out[k, 1], out[k, 2, :-1] = np.diagonal(X, -1), np.diagonal(X), np.diagonal(X, 1)
        return out, self._z_low.copy(), self._eta.copy()

    def nodes(self, l: float) -> Array:
        """Node heights above the car (m) at rope length ``l``."""
        L = l - self.params.l_dp
        return np.concatenate([self._z_low, self.params.l_dp + self._eta[1:] * L])

    def _matrices(self, kin: Kinematics) -> tuple[Array, Array, Array]:
        """``M0``, ``A`` and ``K_T`` on the interior nodes at ``kin``."""
        p = self.params
        L, ga = kin.l - p.l_dp, p.g - kin.a
        T_d = (p.m_e / p.n_ropes + p.rho * p.l_dp) * ga + 0.5 * p.M_cs / p.n_ropes * p.g  # tension at the damper
        K_T = ga * self._K_low_g + self._K_low_cs + T_d / L * self._K_up0 + p.rho * ga * self._K_up1
        return self._M_low + L * self._M_up, L * self._A_up, K_T

    def system(self, kin: Kinematics, b: BoundaryMotion, U: float) -> tuple[Array, Array, Array, Array]:
        """``M, C + U C~, K, F + U F~`` at the kinematics ``kin`` and boundary motion ``b`` (class docstring)."""
        p = self.params
        M0, A, K_T = self._matrices(kin)
        L = kin.l - p.l_dp
        mu = kin.l_dot / L
        C = p.c_p * M0 - 2 * p.rho * mu * A
        C[self.d, self.d] += U
        K = K_T - (p.rho * kin.l_ddot / L + p.c_p * mu) * A - p.rho * mu**2 * L * self._G_up
        F = self._load(kin, b)
        _, ub_t, _ = line(b, kin, p.l_dp)
        v_ref = b.f2_dot if p.damper_velocity == "relative" else 0.0
        F[self.d] -= U * (float(ub_t[()]) - v_ref)
        return p.rho * M0, C, K, F

    def _load(self, kin: Kinematics, b: BoundaryMotion) -> Array:
        """``F_i = int N_i [-rho ubar_tt - c_p ubar_t + rho (g - a) (f1 - f2) / l] dz`` (the integrand is linear)."""
        p = self.params
        z = self.nodes(kin.l)
        h = np.diff(z)
        l = kin.l
        D, slope_t, slope_tt = line_rates(b, kin)
        alpha = -p.rho * b.f2_ddot - p.c_p * b.f2_dot + p.rho * (p.g - kin.a) * D / l  # + gamma z
        gamma = -(p.rho * slope_tt + p.c_p * slope_t) / l
        za, zb = z[:-1], z[1:]
        int_N = 0.5 * (h[:-1] + h[1:])
        int_Nz = (h * (za + 2 * zb) / 6.0)[:-1] + (h * (2 * za + zb) / 6.0)[1:]
        return alpha * int_N + gamma * int_Nz

    def fields(self, x: Array, kin: Kinematics, b: BoundaryMotion, z: ArrayLike) -> tuple[Array, Array, Array]:
        """``u``, ``u_t`` (at fixed ``z``) and ``u_z`` at heights ``z``: ``u_t = ubar_t + sum a_k' N_k - w_m w_z``."""
        z = np.atleast_1d(np.asarray(z, dtype=float))
        p = self.params
        nodes = self.nodes(kin.l)
        a = np.concatenate([[0.0], x[: self.n_dof], [0.0]])
        ad = np.concatenate([[0.0], x[self.n_dof :], [0.0]])
        e = np.clip(np.searchsorted(nodes, z, side="right") - 1, 0, self.n_elements - 1)
        h = nodes[e + 1] - nodes[e]
        t = (z - nodes[e]) / h
        w = (1 - t) * a[e] + t * a[e + 1]
        w_z = (a[e + 1] - a[e]) / h
        w_mesh = (1 - t) * ad[e] + t * ad[e + 1]
        w_m = np.clip(z - p.l_dp, 0.0, None) * kin.l_dot / (kin.l - p.l_dp)
        ub, ub_t, ub_z = line(b, kin, z)
        return ub + w, ub_t + w_mesh - w_m * w_z, ub_z + w_z

    def quadrature(self, kin: Kinematics) -> tuple[Array, Array]:
        """Three Gauss points per element: exact for the energy of piecewise-linear fields."""
        nodes = self.nodes(kin.l)
        xg, wg = np.polynomial.legendre.leggauss(3)
        h = np.diff(nodes)
        zq = nodes[:-1, None] + h[:, None] * 0.5 * (xg + 1.0)
        return zq.ravel(), (h[:, None] * 0.5 * wg).ravel()

    def initial_state(self, kin: Kinematics, b: BoundaryMotion, w: Profile, w_z: Profile, w_t: Profile) -> Array:
        """Nodal interpolation of ``w``; nodal rates ``a_k' = w_t + w_m w_z`` at the moving nodes."""
        p = self.params
        z = self.nodes(kin.l)[1:-1]
        w_m = np.clip(z - p.l_dp, 0.0, None) * kin.l_dot / (kin.l - p.l_dp)
        return np.concatenate([w(z), w_t(z) + w_m * w_z(z)])


def _with_length(params: RopeParams, l: float) -> RopeParams:
    """``params`` at rope length ``l`` (the building at least as tall)."""
    return replace(params, l=l, H=max(params.H, l))


@dataclass(frozen=True)
class MovingSolution:
    """States ``x(t)`` of a moving-car run at ``t`` (rows), with the trip and boundary motion they ran under."""

    t: Array
    x: Array
    nfev: int


def simulate(
    plant: MovingPlant,
    trip: CarTrip,
    U: float,
    x0: Array,
    t_eval: ArrayLike,
    boundary: BoundaryFn | None = None,
    *,
    dt: float = 0.01,
    method: str = "gauss",
    rtol: float = 1e-9,
    atol: float = 1e-12,
) -> MovingSolution:
    """Integrate ``M x'' + C x' + K x = F`` of ``plant`` along ``trip`` with a constant damper ``U``.

    ``method="gauss"``: the two-stage Gauss-Legendre method (order 4, A-stable: the damper makes the finite elements
    stiff) with the matrices at the stage times, steps of at most ``dt`` that land on every output time and every
    knot of the trip (the jerk jumps there). Any other ``method`` is passed to ``scipy.integrate.solve_ivp`` with
    ``rtol``, ``atol``, one piece between each two knots: the check of the first.
    """
    if not (math.isfinite(U) and U >= 0):
        raise ValueError(f"U={U!r} is not allowed: U must be a finite number >= 0 N s/m")
    boundary = boundary or (lambda t: BoundaryMotion())
    n = plant.n_dof
    t_eval = np.asarray(t_eval, dtype=float)
    if t_eval.ndim != 1 or t_eval.size < 1 or np.any(np.diff(t_eval) <= 0):
        raise ValueError("t_eval is not allowed: t_eval must be a 1-d array of increasing times (s)")

    def first_order(t: float) -> tuple[Array, Array]:
        M, C, K, F = plant.system(trip.kinematics(t), boundary(t), U)
        Minv = np.linalg.inv(M)
        J = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
        return J, np.concatenate([np.zeros(n), Minv @ F])

    t0, t1 = float(t_eval[0]), float(t_eval[-1])
    knots = [k for k in trip.knots if t0 < k < t1]
    x, out, nfev = np.asarray(x0, dtype=float), np.empty((t_eval.size, 2 * n)), 0
    out[0] = x
    if method == "gauss":
        cuts = np.union1d(t_eval, knots)
        banded = getattr(plant, "tridiagonal", False)
        for a, b in itertools.pairwise(cuts):
            steps = max(1, math.ceil((b - a) / dt - 1e-9))
            h = (b - a) / steps
            for k in range(steps):
                x = _gauss_step(plant, trip, boundary, U, a + k * h, h, x, banded)
                nfev += 2
            i = np.searchsorted(t_eval, b)
            if i < t_eval.size and t_eval[i] == b:
                out[i] = x
        return MovingSolution(t=t_eval, x=out, nfev=nfev)

    def rhs(t: float, x: Array) -> Array:
        J, r = first_order(t)
        return J @ x + r

    cuts = np.union1d([t0, t1], knots)
    for a, b in itertools.pairwise(cuts):
        sel = (t_eval >= a) & ((t_eval <= b) if b == t1 else (t_eval < b))
        from scipy.integrate import solve_ivp

        res = solve_ivp(
            rhs, (a, b), x, method=method, t_eval=np.concatenate([t_eval[sel][t_eval[sel] < b], [b]]),
            rtol=rtol, atol=atol, **({"jac": lambda t, x: first_order(t)[0]} if method in ("Radau", "BDF") else {}),
        )  # fmt: skip
        if not res.success:
            raise RuntimeError(f"solve_ivp failed: {res.message}")
        out[sel] = res.y[:, : sel.sum()].T
        x, nfev = res.y[:, -1], nfev + res.nfev
    return MovingSolution(t=t_eval, x=out, nfev=int(nfev))


_S3 = math.sqrt(3.0)
_GL_A = np.array([[0.25, 0.25 - _S3 / 6], [0.25 + _S3 / 6, 0.25]])
_GL_C = np.array([0.5 - _S3 / 6, 0.5 + _S3 / 6])
_GL_A2 = _GL_A @ _GL_A


def _gauss_step(
    plant: MovingPlant, trip: CarTrip, boundary: BoundaryFn, U: float, t: float, h: float, x: Array, banded: bool
) -> Array:
    """One two-stage Gauss-Legendre step of ``M a'' + C a' + K a = F`` (matrices at the stage times), solved for the
    stage accelerations ``k_i``: ``sum_j (M_i d_ij + h A_ij C_i + h^2 (A^2)_ij K_i) k_j = F_i - C_i v - K_i (a +
    h c_i v)``, ``A`` the Butcher matrix. With tridiagonal ``M, C, K`` (the elements) the unknowns are interleaved by
    node and the system is banded (3, 3): O(N) per step."""
    n = plant.n_dof
    q, v = x[:n], x[n:]
    mats = [plant.system(trip.kinematics(t + c * h), boundary(t + c * h), U) for c in _GL_C]
    rhs = np.stack([F - C @ v - K @ (q + h * c * v) for (_, C, K, F), c in zip(mats, _GL_C, strict=True)])  # (2, N)
    if banded:
        ab = np.zeros((7, 2 * n))
        for i in range(2):
            for j in range(2):
                Mi, Ci, Ki, _ = mats[i]
                S = (Mi if i == j else 0.0) + h * _GL_A[i, j] * Ci + h * h * _GL_A2[i, j] * Ki
                for dk in (-1, 0, 1):
                    diag = np.diagonal(S, dk)  # S[k, k + dk]
                    rows = 2 * np.arange(max(0, -dk), n - max(0, dk)) + i
                    cols = rows - i + 2 * dk + j
                    ab[3 + rows - cols, cols] = diag
        from scipy.linalg import solve_banded

        kv = solve_banded((3, 3), ab, rhs.T.reshape(-1)).reshape(n, 2).T
    else:
        S = np.block(
            [
                [(mats[i][0] if i == j else 0.0) + h * _GL_A[i, j] * mats[i][1] + h * h * _GL_A2[i, j] * mats[i][2]
                 for j in range(2)]
                for i in range(2)
            ]
        )  # fmt: skip
        kv = np.linalg.solve(S, rhs.reshape(-1)).reshape(2, n)
    ka = v[None, :] + h * _GL_A @ kv
    return np.concatenate([q + 0.5 * h * (ka[0] + ka[1]), v + 0.5 * h * (kv[0] + kv[1])])


def tension(params: RopeParams, z: ArrayLike, a: float) -> Array:
    """Tension of one rope (N) at height ``z`` above the car, eq. (tension1) in the material coordinate."""
    z = np.asarray(z, dtype=float)
    return (params.m_e / params.n_ropes + params.rho * z) * (
        params.g - a
    ) + 0.5 * params.M_cs / params.n_ropes * params.g


def energy(plant: MovingPlant, x: Array, kin: Kinematics, b: BoundaryMotion) -> float:
    """``E = int_0^l (rho u_t^2 + T u_z^2) / 2 dz`` (J): kinetic and strain energy of the rope in the span."""
    z, w = plant.quadrature(kin)
    _, u_t, u_z = plant.fields(x, kin, b, z)
    T = tension(plant.params, z, kin.a)
    return float(np.sum(w * (plant.params.rho * u_t**2 + T * u_z**2)) / 2)


def energy_rates(
    plant: MovingPlant, x: Array, kin: Kinematics, b: BoundaryMotion, U: float, jerk: float = 0.0
) -> dict[str, float]:
    """The terms of the energy balance (E1) (W): ``ends``, ``transport``, ``damping`` and ``jerk``; their sum is
    ``dE/dt`` of the exact solution."""
    p = plant.params
    l = kin.l
    z, w = plant.quadrature(kin)
    _, u_t, u_z = plant.fields(x, kin, b, z)
    _, ut_top, uz_top = plant.fields(x, kin, b, np.array([l]))
    _, _, uz_car = plant.fields(x, kin, b, np.array([0.0]))
    _, ut_d, _ = plant.fields(x, kin, b, np.array([p.l_dp]))
    T_top, T_car = tension(p, l, kin.a), tension(p, 0.0, kin.a)
    v_ref = b.f2_dot if p.damper_velocity == "relative" else 0.0
    mass_above = p.m_e / p.n_ropes + p.rho * z
    return {
        "ends": float(T_top * uz_top[0] * b.f1_dot - T_car * uz_car[0] * b.f2_dot),
        "transport": float(kin.l_dot * (p.rho * ut_top[0] ** 2 - T_top * uz_top[0] ** 2) / 2),
        "damping": float(-p.c_p * np.sum(w * u_t**2) - U * ut_d[0] * (ut_d[0] - v_ref)),
        "jerk": float(-jerk * np.sum(w * mass_above * u_z**2) / 2),
    }


def building_ends(params: RopeParams, trip: CarTrip, roof: Callable[[float], tuple[float, float, float]]) -> BoundaryFn:
    """Both ends' motion when the building sways in the paper's mode ``sin(pi h / (2 H))`` with roof motion ``roof(t)
    -> (x, x', x'')`` (m) and the car travels: ``f1 = x`` (the machine room at the roof) and ``f2 = phi(H - l(t)) x``
    at the car's height, eq. (BC_relation) with the car's own ``l(t)``, differentiated through ``l(t)`` too."""
    k = math.pi / (2 * params.H)

    def ends(t: float) -> BoundaryMotion:
        x, xd, xdd = roof(t)
        l, ld, ldd, _ = trip.state(t)
        h, hd, hdd = params.H - l, -ld, -ldd
        s, c = math.sin(k * h), math.cos(k * h)
        f2 = s * x
        f2d = k * c * hd * x + s * xd
        f2dd = -k * k * s * hd * hd * x + k * c * hdd * x + 2 * k * c * hd * xd + s * xdd
        return BoundaryMotion(x, xd, xdd, f2, f2d, f2dd)

    return ends
