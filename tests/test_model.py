"""The Galerkin matrices (ODE_model_coefficients) against closed forms and the exact hanging-rope solution."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq
from scipy.special import j0, y0

from ropesway_gym.params import RopeParams
from ropesway_gym.physics.model import BoundaryMotion, ModeIntegrals, RopeModel, forcing, galerkin_matrices, psi

TABLE1 = RopeParams()


def test_mode_integrals_match_closed_forms() -> None:
    n = 7
    I = ModeIntegrals.compute(n)
    j = np.arange(1, n + 1)
    jpi = j * np.pi
    # int psi_i' psi_j' = (j pi)^2 delta_ij
    np.testing.assert_allclose(I.d_d, np.diag(jpi**2), atol=1e-10)
    # int (1 - xi) psi_i' psi_j' = 2 i j pi^2 int (1 - xi) cos(i pi xi) cos(j pi xi):
    # (j pi)^2 / 2 on the diagonal; i j pi^2 [(1 - (-1)^(i-j)) / ((i-j) pi)^2 + (1 - (-1)^(i+j)) / ((i+j) pi)^2] off it.
    expected = np.zeros((n, n))
    for a in j:
        for b in j:
            if a == b:
                expected[a - 1, b - 1] = (a * np.pi) ** 2 / 2
            else:
                expected[a - 1, b - 1] = (
                    a
                    * b
                    * np.pi**2
                    * (
                        (1 - (-1.0) ** (a - b)) / ((a - b) * np.pi) ** 2
                        + (1 - (-1.0) ** (a + b)) / ((a + b) * np.pi) ** 2
                    )
                )
    np.testing.assert_allclose(I.om_d_d, expected, atol=1e-10)
    # int psi_j = sqrt(2) (1 - (-1)^j) / (j pi);  int xi psi_j = sqrt(2) (-1)^(j+1) / (j pi)
    np.testing.assert_allclose(I.p, np.sqrt(2) * (1 - (-1.0) ** j) / jpi, atol=1e-12)
    np.testing.assert_allclose(I.x_p, np.sqrt(2) * (-1.0) ** (j + 1) / jpi, atol=1e-12)
    # psi vanishes at both ends, so by parts: int psi_i psi_j' is antisymmetric, and
    # int xi (psi_i psi_j' + psi_j psi_i') = -int psi_i psi_j = -delta_ij.
    p_d = I.om_p_d + I.x_p_d
    np.testing.assert_allclose(p_d, -p_d.T, atol=1e-12)
    np.testing.assert_allclose(I.x_p_d + I.x_p_d.T, -np.eye(n), atol=1e-12)


@pytest.mark.parametrize("n_modes", [1, 2, 5, 40])
def test_matrices_symmetric_and_definite(n_modes: int) -> None:
    m = galerkin_matrices(TABLE1, n_modes)
    np.testing.assert_allclose(m.M, TABLE1.rho * np.eye(n_modes))
    np.testing.assert_allclose(m.C, TABLE1.c_p * np.eye(n_modes), atol=1e-15)
    np.testing.assert_allclose(m.K, m.K.T, rtol=1e-12, atol=1e-12)
    assert np.linalg.eigvalsh(m.K).min() > 0
    np.testing.assert_allclose(m.C_tilde, m.C_tilde.T)
    assert np.linalg.matrix_rank(m.C_tilde) == 1
    ev = np.linalg.eigvalsh(m.C_tilde)
    assert ev.min() > -1e-12 * ev.max()
    np.testing.assert_array_equal(m.K_tilde, 0.0)  # static car


def test_K_couples_modes_of_opposite_parity() -> None:
    K = galerkin_matrices(TABLE1, 4).K
    assert abs(K[0, 1]) > 0.1 * K[0, 0]  # (1 - xi) tension term
    assert abs(K[0, 2]) < 1e-12 * K[0, 0]


def exact_first_frequency(p: RopeParams) -> float:
    """Hanging rope with end mass: (T u')' + rho w^2 u = 0 with T = g (m + rho s), s measured from the car.

    With z = m + rho s, g rho d/dz (z du/dz) + w^2 u = 0, solved by J0, Y0 of 2 w sqrt(z / (g rho));
    u = 0 at z = m and z = m + rho l gives J0(a) Y0(b) - J0(b) Y0(a) = 0.
    """
    m = p.m_e / p.n_ropes + 0.5 * p.M_cs / p.n_ropes
    g, rho = p.g, p.rho

    def det(f: float) -> float:
        w = 2 * np.pi * f
        a = 2 * w * np.sqrt(m / (g * rho))
        b = 2 * w * np.sqrt((m + rho * p.l) / (g * rho))
        return j0(a) * y0(b) - j0(b) * y0(a)

    return brentq(det, 0.05, 0.1)


def test_first_natural_frequency_table1() -> None:
    exact = exact_first_frequency(TABLE1)
    assert round(exact, 4) == 0.0777
    freqs = [RopeModel(TABLE1, n).natural_frequencies[0] for n in (1, 2, 4, 16, 64)]
    assert round(freqs[1], 3) == 0.078  # the paper's 2-mode plant: 0.078 Hz, its "0.08 Hz" resonance
    # Rayleigh-Ritz: Galerkin frequencies are upper bounds that decrease with the number of modes.
    assert all(f >= exact * (1 - 1e-12) for f in freqs)
    assert all(a >= b - 1e-15 for a, b in itertools.pairwise(freqs))
    assert freqs[-1] == pytest.approx(exact, rel=1e-5)


def test_all_car_mass_on_one_rope_is_not_the_paper() -> None:
    f = RopeModel(replace(TABLE1, n_ropes=1), 2).natural_frequencies[0]
    assert f == pytest.approx(0.173, abs=5e-4)


def test_uniform_string_frequencies() -> None:
    """Massless car and no gravity gradient limit: a taut string of tension T has f_j = j sqrt(T/rho) / (2 l)."""
    p = RopeParams(rho=1e-6, m_e=8.0e6, n_ropes=8, l=100.0, H=100.0, l_dp=1.0)
    T = p.m_e / p.n_ropes * p.g
    f = RopeModel(p, 3).natural_frequencies
    np.testing.assert_allclose(f, np.arange(1, 4) * np.sqrt(T / p.rho) / (2 * p.l), rtol=1e-6)


def test_sway_of_first_mode_at_mid_rope() -> None:
    m = RopeModel(TABLE1, 2)
    # q_1 = 20: 20 sqrt(2) sin(pi / 2) / sqrt(390) = 1.432 m (the paper's "about 1.5 m")
    assert m.sway(np.array([20.0, 0.0]), 195.0) == pytest.approx(20 * np.sqrt(2 / 390))
    assert m.sway(np.array([0.0, 1.0]), 195.0) == pytest.approx(0.0, abs=1e-15)


def test_forcing_static_matches_direct_projection() -> None:
    """F and F~ of the static car against a direct quadrature of the projected right-hand side."""
    p = replace(TABLE1, l_dp=3.0)
    b = BoundaryMotion(f1=0.1, f1_dot=-0.2, f1_ddot=0.03, f2=0.01, f2_dot=0.05, f2_ddot=-0.4)
    n = 5
    F, F_tilde = forcing(p, n, b)
    xi = np.linspace(0, 1, 200001)
    rhs = (
        -p.rho * ((1 - xi) * b.f1_ddot + xi * b.f2_ddot)
        - p.c_p * ((1 - xi) * b.f1_dot + xi * b.f2_dot)
        - p.rho * p.g * (b.f2 - b.f1) / p.l
    )
    P = psi(np.arange(1, n + 1), xi)
    F_direct = np.sqrt(p.l) * np.trapezoid(P * rhs, xi, axis=1)
    np.testing.assert_allclose(F, F_direct, rtol=1e-8, atol=1e-12)
    xi_d = p.xi_d
    phi_d = psi(np.arange(1, n + 1), xi_d) / np.sqrt(p.l)
    np.testing.assert_allclose(F_tilde, -phi_d * ((1 - xi_d) * b.f1_dot + xi_d * b.f2_dot))
    F_rel = forcing(replace(p, damper_velocity="relative"), n, b)[1]
    np.testing.assert_allclose(F_rel, -phi_d * (1 - xi_d) * (b.f1_dot - b.f2_dot))
    np.testing.assert_allclose(RopeModel(p, n).forcing(b)[0], F)


def test_energy_is_quadratic_form() -> None:
    m = RopeModel(TABLE1, 3)
    q, qd = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.1, -0.2])
    assert m.energy(q, qd) == pytest.approx(0.5 * qd @ m.M @ qd + 0.5 * q @ m.K @ q)
    assert m.energy(2 * q, 2 * qd) == pytest.approx(4 * m.energy(q, qd))


@settings(max_examples=30, deadline=None)
@given(
    rho=st.floats(0.1, 20),
    l=st.floats(10, 1000),
    m_e=st.floats(0, 1e5),
    frac=st.floats(0.001, 0.5),
    n=st.integers(1, 12),
)
def test_K_positive_definite_for_any_rope(rho: float, l: float, m_e: float, frac: float, n: int) -> None:
    p = RopeParams(rho=rho, l=l, m_e=m_e, H=l, l_dp=frac * l)
    m = galerkin_matrices(p, n)
    np.testing.assert_allclose(m.K, m.K.T, rtol=1e-10, atol=1e-12 * np.abs(m.K).max())
    assert np.linalg.eigvalsh(m.K).min() > 0


def test_moving_car_terms_vanish_when_static() -> None:
    from ropesway_gym.physics.model import Kinematics

    a = galerkin_matrices(TABLE1, 3)
    b = galerkin_matrices(TABLE1, 3, Kinematics(TABLE1.l, 0.0, 0.0, 0.0))
    for x, y in zip((a.M, a.C, a.C_tilde, a.K), (b.M, b.C, b.C_tilde, b.K), strict=True):
        np.testing.assert_array_equal(x, y)
    moving = galerkin_matrices(TABLE1, 3, Kinematics(TABLE1.l, 2.0, 0.5, 0.5))
    assert np.abs(moving.K_tilde).max() > 0
    assert not np.allclose(moving.C, a.C)
