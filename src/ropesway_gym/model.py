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

Moving car
----------
``galerkin_matrices`` and ``forcing`` also take the paper's general kinematics ``(l, l_dot,
l_ddot, a)``. The terms proportional to ``l_dot`` and ``l_ddot`` are transcribed from
(ODE_model_coefficients) as printed; unlike the static case they are **not** re-derived or
validated here, and the environment does not use them (the paper's tests, and ours, keep the
car static).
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

    M = rho * eye
    C = rho * ld / l * (2.0 * I.om_p_d - eye) + c_p * eye
    C_tilde = np.outer(p_d, p_d) / l
    K = (
        0.25 * rho * ld**2 / l**2 * eye
        - rho * ld**2 / l**2 * I.om2_d_d
        + rho / l * (g - a) * I.om_d_d
        + m_e / l**2 * (g - a) * I.d_d
        + rho * (ld**2 / l**2 - ldd / l) * (0.5 * eye - I.om_p_d)
        - c_p * ld / l * (I.x_p_d + 0.5 * eye)
        + 0.5 * M_cs * g / l**2 * I.d_d
    )
    # K~_ij as printed (only the moving car has it): l^-2 l' (-psi_j' psi_i xi_d - psi_i psi_j / 2 + psi_j' psi_i).
    K_tilde = ld / l**2 * (-np.outer(p_d, dp_d) * xi_d - 0.5 * np.outer(p_d, p_d) + np.outer(p_d, dp_d))
    return GalerkinMatrices(M=M, C=C, C_tilde=C_tilde, K=K, K_tilde=K_tilde)


def forcing(
    params: RopeParams,
    n_modes: int,
    b: BoundaryMotion,
    kin: Kinematics | None = None,
    integrals: ModeIntegrals | None = None,
) -> tuple[Array, Array]:
    """``F(t)`` and ``F_tilde(t)`` of eq. (ODE_model_coefficients), with the ``s_i`` of eq. (S_i).

    ``F_tilde`` carries the sign and argument derived in the module docstring (the printed ones
    are typos) and, for ``damper_velocity="relative"``, the car's velocity subtracted.
    """
    _check_n_modes(n_modes)
    kin = kin or Kinematics(params.l)
    I = integrals or ModeIntegrals.compute(n_modes)
    l, ld, ldd, a = kin.l, kin.l_dot, kin.l_ddot, kin.a
    rho, c_p, g = params.rho, params.c_p, params.g
    v = ld
    # (S_i)
    s1 = (
        (l * ldd - 2 * ld**2) / l**3 * b.f1
        + 2 * ld / l**2 * b.f1_dot
        + (l**3 * b.f2_ddot - b.f2 * l**2 * ldd + 2 * l * ld**2 * b.f2 - 2 * l**2 * ld * b.f2_dot) / l**4
        - b.f1_ddot / l
    )
    s2 = ld / l**2 * b.f1 - b.f1_dot / l + b.f2_dot / l - b.f2 * ld / l**2
    s3 = (b.f2 - b.f1) / l
    G = rho * a + rho * (g - a) + c_p * v  # rho a - dT/dy + c_p v, with dT/dy = -rho (g - a)
    s4 = -2 * v * rho * s2 - G * s3 - c_p * b.f1_dot
    F = -l * np.sqrt(l) * (rho * s1 + c_p * s2) * I.x_p + np.sqrt(l) * (s4 - rho * b.f1_ddot) * I.p

    y_d = l - params.l_dp
    xi_d = y_d / l
    phi_d = psi(np.arange(1, n_modes + 1), xi_d) / np.sqrt(l)
    # Velocity of the quasi-static line (1 - xi) f1 + xi f2 at the damper (xi = y / l(t) moves with l).
    ubar_t = (1 - xi_d) * b.f1_dot + xi_d * b.f2_dot + y_d * ld / l**2 * (b.f1 - b.f2)
    if params.damper_velocity == "relative":
        ubar_t -= b.f2_dot
    F_tilde = -phi_d * ubar_t
    return F, F_tilde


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

    def b(self, boundary: BoundaryMotion, U: float) -> Array:
        """Input vector ``[0, M^-1 (F + F~ U)]`` of the first-order form."""
        F, F_tilde = self.forcing(boundary)
        return np.concatenate([np.zeros(self.n_modes), self._Minv @ (F + F_tilde * U)])

    def forcing(self, boundary: BoundaryMotion) -> tuple[Array, Array]:
        """``F(t), F~(t)`` for the static car (same values as :func:`forcing`, tabulated)."""
        bv = np.array([boundary.f1, boundary.f1_dot, boundary.f1_ddot, boundary.f2, boundary.f2_dot, boundary.f2_ddot])
        return self._F_basis @ bv, self._F_tilde_basis @ bv

    # ------------------------------------------------------------------ the plant-model protocol
    # (ropesway_gym.plant.PlantModel): the modal form the integrator runs, in the eigen-coordinates of K.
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
