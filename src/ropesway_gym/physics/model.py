r"""Galerkin model of the rope, eq. (ODE_model) and (ODE_model_coefficients). numpy only.

The rope's lateral displacement ``u(y, t)`` obeys PDE (1) with boundary conditions (2),
``u(0, t) = f1(t)`` at the machine room and ``u(l, t) = f2(t)`` at the car. The change of
coordinates (6),

    u(y, t) = w(y, t) + (1 - xi) f1(t) + xi f2(t),          xi = y / l,

gives ``w`` zero boundary values, and the assumed modes ``w = sum_j q_j phi_j(y)`` with
``phi_j = psi_j(xi) / sqrt(l)``, ``psi_j(xi) = sqrt(2) sin(j pi xi)`` reduce it to

    M q'' + (C + C~ U) q' + (K + K~ U) q = F(t) + F~(t) U,                         (ODE_model)

where ``U = k_dp >= 0`` is the damper coefficient (N s/m), the control.

Derivation for the static car (l' = l'' = a = 0), the case the environment simulates
------------------------------------------------------------------------------------
Insert (6) into (1), multiply by ``phi_i`` and integrate over ``[0, l]`` (the tension term by
parts, using ``w = 0`` at both ends):

* ``M = rho I``; ``C = c_p I``; ``C~_ij = phi_i(y_d) phi_j(y_d)`` with ``y_d = l - l_dp``;
* ``K_ij = l^-2 int_0^1 T(xi l) psi_i' psi_j' dxi`` with the per-rope tension (tension1), i.e.
  ``rho g l^-1 int (1 - xi) psi_i' psi_j' + (m_e / n + M_cs / (2 n)) g l^-2 int psi_i' psi_j'``.
  K is symmetric positive definite and not diagonal: the ``(1 - xi)`` term couples modes of
  opposite parity;
* ``F_i = sqrt(l) int_0^1 psi_i [ -rho ((1-xi) f1'' + xi f2'') - c_p ((1-xi) f1' + xi f2')
  - rho g (f2 - f1) / l ] dxi``: inertia of the quasi-static line, its distributed damping, and
  the tension gradient ``T_y = -rho g`` acting on its slope. This equals the paper's ``F`` with
  the ``s_i`` of (S_i);
* the damper's term ``k_dp delta(y - y_d) u_t`` of (1) with ``u_t = w_t + (1-xi) f1' + xi f2'``
  gives ``C~ U q'`` on the left and, on the right,

      F~_i = -phi_i(y_d) [ (1 - xi_d) f1' + xi_d f2' ]                (absolute velocity, PDE (1))
      F~_i = -phi_i(y_d) (1 - xi_d) (f1' - f2')                        (velocity relative to the car)

Typos in the printed equations, fixed here by the derivation above:

1. ``F~_i`` is printed with a plus sign; the damper force opposes the velocity, so the sign is
   minus. ``tests/test_pde_reference.py`` checks the sign against a direct finite-difference
   solution of PDE (1) with its non-homogeneous boundary conditions.
2. ``F~_i`` contains ``psi_i((l - l_dp) / sqrt(l))``; the argument is ``(l - l_dp) / l``.
3. The tension of one rope carries ``m_e / n_ropes`` (not ``m_e``): only then is the first natural
   frequency 0.078 Hz, the paper's 0.08 Hz resonance.

Moving car (derived here; the printed terms in ``l'``, ``l''`` are not used)
-------------------------------------------------------------------------------
PDE (1) is an axially moving string: every material point of the span moves down at ``v = l'``, and
``D/Dt = d/dt + v d/dy`` is the time derivative following it (``D^2 u/Dt^2`` is the bracket of (1), ``a = l''``).
In the material coordinate ``z = l(t) - y`` (height above the car, constant for a material point), (1) is the
static string on a domain whose top end moves:

    rho u_tt + c_p u_t - (T u_z)_z + U u_t delta(z - l_dp) = 0,      0 < z < l(t),                   (M1)
    u(0, t) = f2(t),   u(l(t), t) = f1(t),      T = (m_e / n + rho z)(g - a) + M_cs g / (2 n),

with ``u_t`` taken at fixed ``z``. The damper, ``l_dp`` above the car, sits on a fixed material point.

Energy balance. For ``E = int_0^l (rho u_t^2 + T u_z^2) / 2 dz`` (the rope in the span), with
``u_t(l) = f1' - l' u_z(l)`` from the top condition::

    dE/dt = T(l) u_z(l) f1' - T(0) u_z(0) f2'                       (power of the moving ends)
            + l' (rho u_t(l)^2 - T(l) u_z(l)^2) / 2                 (transport through the sheave)
            - c_p int u_t^2 dz - U u_t(l_dp) (u_t(l_dp) - v_ref)    (damping; v_ref = 0 or f2')
            - a' int (m_e / n + rho z) u_z^2 / 2 dz                 (the tension's change with the jerk).  (E1)

With a still top end (``f1' = 0``) the transport term is ``-l' (T - rho v^2) u_z(l)^2 / 2``: negative for a
lengthening rope (car going down, ``l' > 0``; subcritical, ``T > rho v^2``), positive for a shortening one. With
fixed ends and no damping, sway decays while the car descends and grows while it rises.

Galerkin with moving modes. ``u = ubar + sum_j q_j phi_j`` with the line ``ubar = (1 - xi) f1 + xi f2`` and
``phi_j = psi_j(xi) / sqrt(l)``, ``xi = y / l = 1 - z / l``. At fixed ``z``, ``xi_t = (1 - xi) nu``,
``nu = l' / l``, so the modes move::

    phi_j_t  = nu l^-1/2 chi_j,                            chi_j = (1 - xi) psi_j' - psi_j / 2,
    phi_j_tt = l^-1/2 [(l'' / l - 3 nu^2 / 2) chi_j + nu^2 (1 - xi) chi_j'].

Inserting ``u`` into (M1), multiplying by ``phi_i`` and integrating over the span (``dz = l dxi``; the tension
term by parts) gives (ODE_model) with::

    M = rho I,   C = rho nu (2 Q - I) + c_p I,            Q_ij = int (1 - xi) psi_i psi_j',
    K = K_T + rho (l'' / l) (Q - I / 2) + rho nu^2 (3 I / 4 - Q - R) + c_p nu (Q - I / 2),
                                                          R_ij = int (1 - xi)^2 psi_i' psi_j',
    K_T = rho (g - a) l^-1 int (1 - xi) psi_i' psi_j' + (m_e / n (g - a) + M_cs g / (2 n)) l^-2 int psi_i' psi_j',
    C~ = phi(y_d) phi(y_d)',   K~_ij = phi_i(y_d) phi_j_t(y_d) = nu l^-1 psi_i(xi_d) chi_j(xi_d),
    F_i = -int phi_i (rho ubar_tt + c_p ubar_t) dz + rho (g - a) (f1 - f2) / l int phi_i dz,
    F~_i = -phi_i(y_d) ubar_t(y_d),

where (``D = f1 - f2``, ``ubar = f2 + (1 - xi) D``, derivatives at fixed ``z``)

    ubar_t = f2' + (1 - xi) (D' - nu D),   ubar_tt = f2'' + (1 - xi) (D'' - 2 nu D' - (l'' / l - 2 nu^2) D),

and ``ubar_t(y_d) - f2'`` for the car-mounted damper. (The smooth modes allow ``int phi_i phi_j_tt``; for trial
functions with kinks, such as the moving grid's hat functions, the ``rho`` term is the derivative of the integral,
``d/dt int phi_i phi_j_t - int phi_i_t phi_j_t``, which is the same for smooth modes.)

``M``, ``C``, ``C~``, ``K~`` and the ``rho`` terms of ``K`` agree with the paper's (ODE_model_coefficients). Two
printed terms do not: its ``K`` has ``-c_p nu (int xi psi_i psi_j' + I / 2)`` where the derivation gives
``c_p nu (Q - I / 2)``, i.e. it lacks ``c_p nu int psi_i psi_j'``, the projection of the ``c_p v w_y`` of its own
``G(t)``; and its ``F~`` takes the line's velocity at fixed ``y`` (``+ xi_d nu D``) where the damper, moving with
the car, sees it at fixed ``z`` (``- (1 - xi_d) nu D``). The derived terms are checked against numerical time
derivatives of the moving modes, an independent finite-difference solution of (M1)
(:func:`ropesway_gym.physics.pde.solve_moving_pde`), the finite elements on a moving grid
(:class:`ropesway_gym.physics.moving_model.MovingElements`), the energy balance (E1) and the adiabatic invariant ``E
/ omega_1``
of slow travel (``tests/test_moving_car.py``). :mod:`ropesway_gym.physics.moving_model` integrates both plants along
car trips;
the environment still runs the static car.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ropesway_gym.params import RopeParams

Array = NDArray[np.float64]
SQRT2 = np.sqrt(2.0)


def psi(j: ArrayLike, xi: ArrayLike) -> Array:
    """Normalised mode shapes ``psi_j(xi) = sqrt(2) sin(j pi xi)`` (section 2), ``int_0^1 psi_i psi_j = delta_ij``."""
    return SQRT2 * np.sin(np.multiply.outer(np.asarray(j, dtype=float) * np.pi, np.asarray(xi, dtype=float)))


def dpsi(j: ArrayLike, xi: ArrayLike) -> Array:
    """Derivative ``psi_j'(xi) = sqrt(2) j pi cos(j pi xi)``."""
    jpi = np.asarray(j, dtype=float) * np.pi
    return (
        SQRT2
        * np.multiply.outer(jpi, np.ones_like(np.asarray(xi, dtype=float)))
        * np.cos(np.multiply.outer(jpi, np.asarray(xi, dtype=float)))
    )


@dataclass(frozen=True)
class ModeIntegrals:
    """The integrals over ``xi in [0, 1]`` that appear in (ODE_model_coefficients), each ``(N, N)`` or ``(N,)``.

    Computed by Gauss-Legendre quadrature with enough nodes to integrate the products of
    ``psi_i, psi_j`` (trigonometric of frequency up to ``2 N pi``) times a quadratic to round-off.
    """

    d_d: Array  # int psi_i' psi_j'
    om_d_d: Array  # int (1 - xi) psi_i' psi_j'
    om2_d_d: Array  # int (1 - xi)^2 psi_i' psi_j'
    om_p_d: Array  # int (1 - xi) psi_i psi_j'
    x_p_d: Array  # int xi psi_i psi_j'
    p: Array  # int psi_i
    x_p: Array  # int xi psi_i

    @staticmethod
    def compute(n_modes: int) -> ModeIntegrals:
        nodes, weights = np.polynomial.legendre.leggauss(4 * n_modes + 40)
        xi = 0.5 * (nodes + 1.0)
        w = 0.5 * weights
        j = np.arange(1, n_modes + 1)
        P = psi(j, xi)  # (N, Q)
        D = dpsi(j, xi)
        om = 1.0 - xi

        def gram(A: Array, B: Array, weight: Array) -> Array:
            return (A * (w * weight)) @ B.T

        return ModeIntegrals(
            d_d=gram(D, D, np.ones_like(xi)),
            om_d_d=gram(D, D, om),
            om2_d_d=gram(D, D, om**2),
            om_p_d=gram(P, D, om),
            x_p_d=gram(P, D, xi),
            p=P @ w,
            x_p=P @ (w * xi),
        )


@dataclass(frozen=True)
class Kinematics:
    """Rope length and its derivatives, and the car's acceleration ``a`` (section 2). Static car by default."""

    l: float
    l_dot: float = 0.0
    l_ddot: float = 0.0
    a: float = 0.0


@dataclass(frozen=True)
class BoundaryMotion:
    """Boundary displacements (2) and their time derivatives, m, m/s, m/s^2."""

    f1: float = 0.0
    f1_dot: float = 0.0
    f1_ddot: float = 0.0
    f2: float = 0.0
    f2_dot: float = 0.0
    f2_ddot: float = 0.0

    @staticmethod
    def from_f1(params: RopeParams, f1: float, f1_dot: float, f1_ddot: float) -> BoundaryMotion:
        """``f2 = f1 sin(pi (H - l) / (2 H))``, eq. (BC_relation), static car."""
        r = params.f2_ratio
        return BoundaryMotion(f1, f1_dot, f1_ddot, r * f1, r * f1_dot, r * f1_ddot)


@dataclass(frozen=True)
class GalerkinMatrices:
    """``M, C, C_tilde, K, K_tilde`` of eq. (ODE_model_coefficients), each ``(N, N)``."""

    M: Array
    C: Array
    C_tilde: Array
    K: Array
    K_tilde: Array


def galerkin_matrices(
    params: RopeParams, n_modes: int, kin: Kinematics | None = None, integrals: ModeIntegrals | None = None
) -> GalerkinMatrices:
    """Matrices of eq. (ODE_model_coefficients) for ``n_modes`` modes; the static car if ``kin`` is None.

    Tension is per rope: ``m_e`` and ``M_cs`` are divided by ``n_ropes`` (see the module docstring).
    """
    _check_n_modes(n_modes)
    kin = kin or Kinematics(params.l)
    I = integrals or ModeIntegrals.compute(n_modes)
    l, ld, ldd, a = kin.l, kin.l_dot, kin.l_ddot, kin.a
    rho, c_p, g = params.rho, params.c_p, params.g
    m_e = params.m_e / params.n_ropes
    M_cs = params.M_cs / params.n_ropes
    eye = np.eye(n_modes)
    xi_d = (l - params.l_dp) / l
    j = np.arange(1, n_modes + 1)
    p_d = psi(j, xi_d)
    dp_d = dpsi(j, xi_d)

    nu = ld / l
    Q, R = I.om_p_d, I.om2_d_d
    M = rho * eye
    C = rho * nu * (2.0 * Q - eye) + c_p * eye
    C_tilde = np.outer(p_d, p_d) / l
    K_T = rho / l * (g - a) * I.om_d_d + (m_e * (g - a) + 0.5 * M_cs * g) / l**2 * I.d_d
    K = K_T
    if ld != 0.0 or ldd != 0.0:  # the moving modes' terms (module docstring)
        K = K + rho * ldd / l * (Q - 0.5 * eye) + rho * nu**2 * (0.75 * eye - Q - R) + c_p * nu * (Q - 0.5 * eye)
    chi_d = (1.0 - xi_d) * dp_d - 0.5 * p_d  # chi_j(xi_d)
    K_tilde = nu / l * np.outer(p_d, chi_d)
    return GalerkinMatrices(M=M, C=C, C_tilde=C_tilde, K=K, K_tilde=K_tilde)


def forcing(
    params: RopeParams,
    n_modes: int,
    b: BoundaryMotion,
    kin: Kinematics | None = None,
    integrals: ModeIntegrals | None = None,
) -> tuple[Array, Array]:
    """``F(t)`` and ``F_tilde(t)`` of eq. (ODE_model_coefficients) as derived in the module docstring (for the static
    car the paper's ``F`` with the ``s_i`` of eq. (S_i); ``F_tilde`` with the derived sign and argument, the printed
    ones are typos), and, for ``damper_velocity="relative"``, the car's velocity subtracted.
    """
    _check_n_modes(n_modes)
    kin = kin or Kinematics(params.l)
    I = integrals or ModeIntegrals.compute(n_modes)
    l, a = kin.l, kin.a
    rho, c_p, g = params.rho, params.c_p, params.g
    D, slope_t, slope_tt = line_rates(b, kin)  # ubar = f2 + (1 - xi) D, its rates at fixed z
    om_p = I.p - I.x_p  # int (1 - xi) psi_i
    F = np.sqrt(l) * (
        -(rho * b.f2_ddot + c_p * b.f2_dot) * I.p
        - (rho * slope_tt + c_p * slope_t) * om_p
        + rho * (g - a) * D / l * I.p
    )
    om_d = params.l_dp / l  # 1 - xi_d
    phi_d = psi(np.arange(1, n_modes + 1), 1.0 - om_d) / np.sqrt(l)
    ubar_t = b.f2_dot + om_d * slope_t  # the line's velocity at the damper, which moves with the car
    if params.damper_velocity == "relative":
        ubar_t -= b.f2_dot
    F_tilde = -phi_d * ubar_t
    return F, F_tilde


def line_rates(b: BoundaryMotion, kin: Kinematics) -> tuple[float, float, float]:
    """The line ``ubar = f2 + (z / l) D`` of eq. (6), ``D = f1 - f2``: ``D`` and the rates of ``D / l`` at fixed ``z``
    times ``l``, ``(D' - nu D, D'' - 2 nu D' - (l'' / l - 2 nu^2) D)``, so that ``ubar_t = f2' + (z / l) slope_t``
    and ``ubar_tt = f2'' + (z / l) slope_tt`` (module docstring, moving car)."""
    nu = kin.l_dot / kin.l
    D, D_dot, D_ddot = b.f1 - b.f2, b.f1_dot - b.f2_dot, b.f1_ddot - b.f2_ddot
    return D, D_dot - nu * D, D_ddot - 2 * nu * D_dot - (kin.l_ddot / kin.l - 2 * nu**2) * D


def boundary_mixing(channels: int, f2_ratio: float) -> Array:
    """The fixed mixing ``E`` (6 x channels) of a disturbance's channels ``c`` into the boundary values
    ``b = (f1, f1', f1'', f2, f2', f2'') = E c``: ``[[I3], [f2_ratio I3]]`` for 3 channels ``(f1, f1', f1'')``
    (eq. BC_relation), ``I6`` for 6 (both ends given)."""
    if channels == 3:
        return np.vstack([np.eye(3), f2_ratio * np.eye(3)])
    if channels == 6:
        return np.eye(6)
    raise ValueError(f"channels={channels!r} is not allowed: channels must be 3 or 6")


def unit_forcing(model: Any, channels: int = 3) -> tuple[Array, Array]:
    """A model's ``forcing`` (``F``, ``F~`` in its own coordinates) per unit of each channel: two (N, channels)
    matrices, since the static car's forcing is linear in the boundary values. 3 channels ``(f1, f1', f1'')``, the
    car end following eq. (BC_relation); 6, ``(f1, f1', f1'', f2, f2', f2'')`` (:func:`boundary_mixing`)."""
    if channels == 3:
        units = [model.forcing(BoundaryMotion.from_f1(model.params, *e)) for e in np.eye(3)]
    else:
        E = boundary_mixing(channels, model.params.f2_ratio)
        units = [model.forcing(BoundaryMotion(*e)) for e in E.T]
    return np.stack([u[0] for u in units], axis=1), np.stack([u[1] for u in units], axis=1)


def _check_n_modes(n_modes: int) -> None:
    if not (isinstance(n_modes, (int, np.integer)) and not isinstance(n_modes, bool) and n_modes >= 1):
        raise ValueError(f"n_modes={n_modes!r} is not allowed: n_modes must be an integer >= 1")


class RopeModel:
    """The static-car model (ODE_model) for ``n_modes`` modes: matrices built once, plus helpers.

    The first-order form used by the integrator is ``x = (q, q_dot)``,
    ``x' = A(U) x + b(t, U)`` with ``A(U) = [[0, I], [-M^-1 K, -M^-1 (C + C~ U)]]`` and
    ``b = [0, M^-1 (F(t) + F~(t) U)]`` (``K~ = 0`` for the static car).
    """

    def __init__(self, params: RopeParams, n_modes: int = 2) -> None:
        _check_n_modes(n_modes)
        self.params = params
        self.n_modes = int(n_modes)
        self.integrals = ModeIntegrals.compute(self.n_modes)
        mats = galerkin_matrices(params, self.n_modes, integrals=self.integrals)
        self.M, self.C, self.C_tilde, self.K = mats.M, mats.C, mats.C_tilde, mats.K
        self.phi_d = self.mode_shapes(params.y_d)
        n = self.n_modes
        Minv = np.linalg.inv(self.M)
        self._A0 = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ self.K, -Minv @ self.C]])
        self._A1 = np.block([[np.zeros((n, n)), np.zeros((n, n))], [np.zeros((n, n)), -Minv @ self.C_tilde]])
        self._Minv = Minv
        # F and F~ are linear in the six boundary values (f1, f1', f1'', f2, f2', f2''): tabulate once.
        unit = np.eye(6)
        cols = [forcing(params, n, BoundaryMotion(*e), integrals=self.integrals) for e in unit]
        self._F_basis = np.stack([c[0] for c in cols], axis=1)
        self._F_tilde_basis = np.stack([c[1] for c in cols], axis=1)

    def mode_shapes(self, y: Array | float) -> Array:
        """``phi_j(y) = psi_j(y / l) / sqrt(l)`` for j = 1..N; shape ``(N,)`` or ``(len(y), N)``."""
        y = np.asarray(y, dtype=float)
        out = psi(np.arange(1, self.n_modes + 1), y / self.params.l) / np.sqrt(self.params.l)
        return out if y.ndim == 0 else out.T

    def sway(self, q: Array, y: Array | float) -> Array:
        """Deflection ``w(y) = sum_j q_j phi_j(y)`` (eq. discretization_1), m: the sway relative to the line
        joining the rope's two ends, which is what the paper's laser sensors measure (Remark 2)."""
        return self.mode_shapes(y) @ q

    def energy(self, q: Array, q_dot: Array) -> float:
        """``V = q_dot' M q_dot / 2 + q' K q / 2`` (eq. lyapunov1-t), J: the rope's mechanical energy (kinetic
        plus strain energy of the tension) of the deflection ``w``; equal to that of ``u`` when f1 = f2 = 0."""
        return float(0.5 * q_dot @ self.M @ q_dot + 0.5 * q @ self.K @ q)

    def A(self, U: float) -> Array:
        """State matrix of the first-order form for a damper coefficient ``U``."""
        return self._A0 + U * self._A1

    def damping_ratio(self, c: float, mode: int = 1) -> float:
        """Damping ratio ``-Re s / |s|`` of the eigenvalue ``s`` of :meth:`A` with a constant damper ``c`` that is
        nearest mode ``mode``'s undamped frequency (as ``ConvergedRopeModel.damping_ratio``); above 50 modes by
        shift-invert about ``i omega`` (scipy)."""
        w = 2 * np.pi * self.natural_frequencies[mode - 1]
        if self.n_modes <= 50:
            lam = np.linalg.eigvals(self.A(c))
            lam = lam[lam.imag > 0]
            pick = lam[np.argmin(np.abs(np.abs(lam) - w))]
        else:
            from scipy.sparse.linalg import eigs

            pick = eigs(self.A(c).astype(complex), k=1, sigma=1j * w, return_eigenvectors=False)[0]
        return float(-pick.real / abs(pick))

    def b(self, boundary: BoundaryMotion, U: float) -> Array:
        """Input vector ``[0, M^-1 (F + F~ U)]`` of the first-order form."""
        F, F_tilde = self.forcing(boundary)
        return np.concatenate([np.zeros(self.n_modes), self._Minv @ (F + F_tilde * U)])

    def forcing(self, boundary: BoundaryMotion) -> tuple[Array, Array]:
        """``F(t), F~(t)`` for the static car (same values as :func:`forcing`, tabulated)."""
        bv = np.array([boundary.f1, boundary.f1_dot, boundary.f1_ddot, boundary.f2, boundary.f2_dot, boundary.f2_ddot])
        return self._F_basis @ bv, self._F_tilde_basis @ bv

    # ------------------------------------------------------------------ the plant-model protocol
    # (ropesway_gym.physics.plant.PlantModel): the modal form the integrator runs, in the eigen-coordinates of K.
    @cached_property
    def _eig(self) -> tuple[Array, Array]:
        n = self.n_modes
        if not (np.allclose(self.M, self.params.rho * np.eye(n)) and np.allclose(self.C, self.params.c_p * np.eye(n))):
            raise ValueError("the modal form needs M = rho I and C = c_p I (the static car)")
        lam, V = np.linalg.eigh(self.K)
        return lam, V

    @property
    def lam(self) -> Array:
        """Modal stiffnesses, the eigenvalues of ``K`` (N,), ascending; ``eta = V' q``."""
        return self._eig[0]

    @property
    def V(self) -> Array:
        """Eigenvectors of ``K`` (N, N): ``q = V eta``."""
        return self._eig[1]

    @property
    def beta(self) -> Array:
        """The damper's row in modal coordinates, ``V' phi(y_d)`` (N,)."""
        return self.V.T @ self.phi_d

    @property
    def from_q(self) -> Array:
        """``eta = q @ from_q`` (N, N)."""
        return self.V

    @property
    def to_q(self) -> Array:
        """``q = eta @ to_q`` (N, N)."""
        return self.V.T

    def forcing_basis(self, channels: int = 3) -> tuple[Array, Array]:
        """``G0, G1`` (N, channels): the modal forcing ``V' F``, ``V' F~`` per unit of ``(f1, f1', f1'')`` (the car
        by eq. BC_relation), or of ``(f1, f1', f1'', f2, f2', f2'')`` for 6 channels (:func:`unit_forcing`)."""
        F0, F1 = unit_forcing(self, channels)
        return self.V.T @ F0, self.V.T @ F1

    def own(self, eta: Array) -> Array:
        """The coordinates :meth:`mode_shapes` acts on, ``q = eta V'``, from modal ones (..., N)."""
        return eta @ self.V.T

    @cached_property
    def natural_frequencies(self) -> Array:
        """Undamped natural frequencies (Hz), ascending: ``sqrt(eig(M^-1 K)) / (2 pi)``."""
        lam = np.linalg.eigvalsh(self.K / self.params.rho)
        return np.sqrt(lam) / (2 * np.pi)

    @cached_property
    def energy_ref(self) -> float:
        """Energy of the first mode alone at rest with 1 m of sway at mid-rope, J; the reward's unit."""
        q1 = 1.0 / self.mode_shapes(0.5 * self.params.l)[0]
        return 0.5 * self.K[0, 0] * q1**2
