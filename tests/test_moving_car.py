"""The moving car (issue 16): trips, the derived moving-mode terms and their independent checks.

Tolerances are measured (commands in each test's docstring) and set at about 3x the error measured on this machine;
each compares two discretisations or an exact law, so they hold on any CPU (the errors are spatial discretisation
errors of order 1e-4, far above floating-point differences between machines, ~1e-12).
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import simpson

from ropesway_gym.params import RopeParams
from ropesway_gym.physics.converged import ConvergedRopeModel
from ropesway_gym.physics.model import BoundaryMotion, Kinematics, RopeModel, galerkin_matrices, psi
from ropesway_gym.physics.moving_model import CarTrip, MovingElements, MovingModes, energy, energy_rates, simulate
from ropesway_gym.physics.pde import solve_moving_pde

P = RopeParams()
P0 = replace(P, c_p=0.0)
REST = BoundaryMotion()
L0 = 390.0


def w0(z: np.ndarray) -> np.ndarray:  # the first sine of the rope at rest, 1 m at mid-span
    return np.sin(np.pi * z / L0)


def w0_z(z: np.ndarray) -> np.ndarray:
    return np.pi / L0 * np.cos(np.pi * z / L0)


def still(z: np.ndarray) -> np.ndarray:
    return 0.0 * z


# ------------------------------------------------------------------------------------------------------- trips
@pytest.mark.parametrize(("l0", "l1"), [(390.0, 100.0), (100.0, 390.0), (390.0, 388.0), (390.0, 380.0)])
def test_trip_respects_its_limits_and_arrives(l0: float, l1: float) -> None:
    trip = CarTrip(l0, l1, t0=2.0, v_max=8.0, a_max=1.0, j_max=2.0)
    t = np.linspace(0.0, trip.t0 + trip.duration + 1.0, 20001)
    l, v, a, j = trip.state(t).T
    assert np.all(np.abs(v) <= 8.0 + 1e-9) and np.all(np.abs(a) <= 1.0 + 1e-9) and np.all(np.abs(j) <= 2.0 + 1e-9)
    assert l[0] == l0 and l[-1] == pytest.approx(l1, abs=1e-9) and v[-1] == 0.0
    # l, l', l'' are continuous (l''' is piecewise constant): their steps on the fine grid are bounded by the next
    # derivative's bound times the grid step.
    dt = t[1] - t[0]
    assert np.abs(np.diff(l)).max() <= 8.0 * dt * 1.01
    assert np.abs(np.diff(v)).max() <= 1.0 * dt * 1.01
    assert np.abs(np.diff(a)).max() <= 2.0 * dt * 1.01
    assert np.all(np.sign(v[v != 0]) == np.sign(l1 - l0))  # monotone travel
    long = abs(l1 - l0) > 100
    assert (trip.peak_speed == pytest.approx(8.0)) == long


def test_trip_bad_input_names_the_parameter() -> None:
    with pytest.raises(ValueError, match="v_max"):
        CarTrip(390.0, 100.0, v_max=0.0)
    with pytest.raises(ValueError, match="l1"):
        CarTrip(390.0, float("nan"))


# --------------------------------------------------------------------------- the derived terms, independently
def test_static_car_is_the_static_plants() -> None:
    """At rest both moving models are the static plants (matrices, forcing, damper row)."""
    kin = Kinematics(P.l)
    b = BoundaryMotion(0.1, 0.2, 0.3, 0.05, 0.1, -0.2)
    M, C, K, F = MovingModes(P, 4).system(kin, b, 1e4)
    static = RopeModel(P, 4)
    F0, F1 = static.forcing(b)
    np.testing.assert_allclose(K, static.K, rtol=1e-13)
    np.testing.assert_allclose(C, static.C + 1e4 * static.C_tilde, rtol=1e-13)
    np.testing.assert_allclose(F, F0 + 1e4 * F1, rtol=1e-12, atol=1e-14)
    fe, cm = MovingElements(P, 60), ConvergedRopeModel(P, 60)
    M, C, K, F = fe.system(kin, b, 1e4)
    rev = slice(None, None, -1)
    np.testing.assert_allclose(K[rev, rev], cm.K, rtol=1e-12, atol=1e-12 * np.abs(cm.K).max())
    np.testing.assert_allclose(M[rev, rev], P.rho * cm.M0, rtol=1e-12, atol=1e-15)
    nodal_F, damper = cm._nodal_forcing(b)
    expected = nodal_F.copy()
    expected[cm.d] += 1e4 * damper
    np.testing.assert_allclose(F[rev], expected, rtol=1e-12, atol=1e-13)
    assert C[rev, rev][cm.d, cm.d] == pytest.approx(P.c_p * cm.M0[cm.d, cm.d] + 1e4)


def _moving_modes(n: int, l: float, ld: float, ldd: float, z: np.ndarray, t: float) -> np.ndarray:
    L = l + ld * t + ldd * t * t / 2
    return psi(np.arange(1, n + 1), 1.0 - z / L) / np.sqrt(L)


@pytest.mark.parametrize(("ld", "ldd"), [(5.0, 0.0), (0.0, 0.7), (-6.0, 0.4)])
def test_moving_mode_terms_against_numerical_time_derivatives(ld: float, ldd: float) -> None:
    """``C = c_p I + 2 rho int phi_i phi_j_t`` and ``K - K_T = rho int phi_i phi_j_tt + c_p int phi_i phi_j_t`` of the
    derivation, against the modes differentiated in time numerically at fixed height above the car (no formula of
    the derivation is used)."""
    n, l, h = 5, 350.0, 1e-3
    xg, wg = np.polynomial.legendre.leggauss(200)
    z, w = 0.5 * (xg + 1) * l, 0.5 * wg * l
    phi = [_moving_modes(n, l, ld, ldd, z, t) for t in (-h, 0.0, h)]
    Pw = phi[1] * w
    B = Pw @ ((phi[2] - phi[0]) / (2 * h)).T
    Btt = Pw @ ((phi[2] - 2 * phi[1] + phi[0]) / h**2).T
    m = galerkin_matrices(P, n, Kinematics(l, ld, ldd, ldd))
    K_T = galerkin_matrices(P, n, Kinematics(l, 0.0, 0.0, ldd)).K
    scale = np.abs(m.K - K_T).max()
    np.testing.assert_allclose(m.C, P.c_p * np.eye(n) + 2 * P.rho * B, atol=1e-8 * np.abs(m.C).max())
    np.testing.assert_allclose(m.K - K_T, P.rho * Btt + P.c_p * B, atol=1e-5 * scale)


def test_element_terms_against_numerical_time_derivatives() -> None:
    """The moving grid's ``C = c_p M0 + 2 rho B`` and ``K - K_T = rho (B' - G) + c_p B`` with ``B = int N_i N_k_t``,
    ``G = int N_i_t N_k_t``, the hat functions differentiated numerically at fixed height (``B'`` as the derivative
    of the integral: the moving kinks make ``N_tt`` a measure)."""
    p = replace(P, c_p=0.05)
    fe = MovingElements(p, 12)
    l, ld, ldd, h = 350.0, 5.0, 0.7, 1e-4
    z = np.linspace(0.0, l, 200001)
    w = np.full(z.size, z[1] - z[0])
    w[[0, -1]] /= 2

    def hats(t: float) -> np.ndarray:
        nodes = fe.nodes(l + ld * t + ldd * t * t / 2)
        return np.stack([np.interp(z, nodes[k - 1 : k + 2], [0.0, 1.0, 0.0]) for k in range(1, fe.n_elements)])

    def B_and_G(t: float) -> tuple[np.ndarray, np.ndarray]:
        Nt = (hats(t + h) - hats(t - h)) / (2 * h)
        return (hats(t) * w) @ Nt.T, (Nt * w) @ Nt.T

    B, G = B_and_G(0.0)
    H = 0.05  # B is smooth in t: a longer step for its derivative keeps the quadrature's noise (1e-4) out of it
    B_dot = (B_and_G(H)[0] - B_and_G(-H)[0]) / (2 * H)
    M, C, K, _ = fe.system(Kinematics(l, ld, ldd, ldd), REST, 0.0)
    M0 = M / p.rho
    _, _, K_T, _ = fe.system(Kinematics(l, 0.0, 0.0, ldd), REST, 0.0)
    np.testing.assert_allclose(C, p.c_p * M0 + 2 * p.rho * B, atol=1e-4 * np.abs(C).max())
    expected = p.rho * (B_dot - G) + p.c_p * B
    np.testing.assert_allclose(K - K_T, expected, atol=2e-3 * np.abs(expected).max())


# ------------------------------------------------------------------------------------------ independent solvers
def _trip() -> CarTrip:
    return CarTrip(390.0, 370.0, t0=0.5)


def _run(plant, trip: CarTrip, t: np.ndarray, U: float = 0.0) -> np.ndarray:
    x0 = plant.initial_state(trip.kinematics(t[0]), REST, w0, w0_z, still)
    return simulate(plant, trip, U, x0, t).x


def _at(plant, trip: CarTrip, t: np.ndarray, X: np.ndarray, where: float) -> np.ndarray:
    """``u`` at the fraction ``where`` of the span."""
    kins = [trip.kinematics(s) for s in t]
    return np.array([plant.fields(x, k, REST, [where * k.l])[0][0] for k, x in zip(kins, X, strict=True)])


def test_both_plants_match_a_finite_difference_solution_of_pde_1() -> None:
    """A 20 m trip up from a 1 m first-mode sway: mid-span ``u`` of the moving-mode Galerkin (48 modes) and of the
    moving finite elements (80) against the finite-difference solution of (M1) on 100 and 200 cells.

    Measured (this machine): FD 100 / 200 cells against the modes 9.2e-4 / 2.8e-4 m, second order in the cell size.
    """
    trip = _trip()
    t = np.linspace(0.0, trip.t0 + trip.duration + 1.0, 21)
    modes, elements = MovingModes(P, 48), MovingElements(P, 80)
    u_modes = _at(modes, trip, t, _run(modes, trip, t), 0.5)
    u_fe = _at(elements, trip, t, _run(elements, trip, t), 0.5)
    errs = []
    for n in (100, 200):
        fd = solve_moving_pde(
            P, lambda s: tuple(trip.state(s)[:3]), 0.0, lambda s: (0.0,) * 6, w0, still, t, n,
            breaks=trip.knots, rtol=1e-8, atol=1e-10,
        )  # fmt: skip
        u_fd = np.array([np.interp(0.5, fd.zeta, row) for row in fd.u])
        errs.append(np.abs(u_fd - u_modes).max())
    assert errs[1] < 1e-3 and errs[0] / errs[1] > 2.5  # converging at second order
    assert np.abs(u_fe - u_modes).max() < 4e-3  # measured 1.4e-3 with 80 elements


def test_energy_balance_closes_as_the_grids_refine() -> None:
    """``E(t1) - E(t0)`` against the time integral of the terms of (E1) (ends, transport, damping, jerk), evaluated
    on each plant's field, over a 50 m trip up. The boundary slope that (E1) needs converges at first order in
    both discretisations, and so does the closure (measured: -7.5e-3 / -4.0e-3 with 24 / 48 modes, -8.0e-3 / -4.1e-3
    with 60 / 120 elements, ``python -c`` of this test's body). Both plants agree on ``E(t1) - E(t0)`` to 1e-4."""
    p = P0
    trip = CarTrip(390.0, 340.0, t0=1.0)
    T = trip.t0 + trip.duration + 4.0
    cuts = np.union1d([0.0, T], [k for k in trip.knots if 0 < k < T])
    pieces = [np.linspace(a, b, 2 * max(2, int((b - a) / 0.1)) + 1) for a, b in itertools.pairwise(cuts) if b > a]
    t = np.unique(np.concatenate(pieces))
    out = {}
    for name, plant in [("m24", MovingModes(p, 24)), ("m48", MovingModes(p, 48)), ("e30", MovingElements(p, 30)),
                        ("e60", MovingElements(p, 60))]:  # fmt: skip
        x0 = plant.initial_state(trip.kinematics(0.0), REST, w0, w0_z, still)
        X = simulate(plant, trip, 0.0, x0, t).x
        dE = energy(plant, X[-1], trip.kinematics(T), REST) - energy(plant, X[0], trip.kinematics(0.0), REST)
        integral = 0.0
        for pc in pieces:  # the jerk is constant on each piece
            jerk = trip.jerk(0.5 * (pc[0] + pc[-1]))
            idx = np.searchsorted(t, pc)
            rates = [sum(energy_rates(plant, X[i], trip.kinematics(t[i]), REST, 0.0, jerk).values()) for i in idx]
            integral += simpson(rates, x=pc)
        out[name] = (dE, (dE - integral) / dE)
    assert out["m24"][0] > 0.1  # the sway gains energy on the way up
    for coarse, fine in (("m24", "m48"), ("e30", "e60")):
        assert abs(out[fine][1]) < 0.6 * abs(out[coarse][1])
        assert abs(out[fine][1]) < 1e-2
    assert out["e60"][0] == pytest.approx(out["m48"][0], rel=1e-3)


@pytest.mark.parametrize("l1", [300.0, 480.0])
def test_slow_travel_keeps_the_adiabatic_invariant(l1: float) -> None:
    """A slow trip (0.3 m/s, 90 m) with fixed ends and no damping: ``E`` follows the static first frequency
    ``f_1(l)``, ``E / f_1`` constant (measured spread 0.85% up, while ``E`` grows 25%); going up the sway gains
    energy, going down it loses it. And the sway's instantaneous frequency (one over the time between successive
    upward zero crossings of ``q_1``, by linear interpolation on 0.04 s samples) is the static ``f_1`` at the length
    of the period's midpoint: measured within 7.5e-5 (up) and 1.2e-4 (down) while ``f_1`` changes by +22% and -14%."""
    p = replace(P0, H=500.0)
    trip = CarTrip(390.0, l1, v_max=0.3, a_max=0.1, j_max=0.1)
    plant = MovingModes(p, 6)
    t = np.linspace(0.0, trip.duration, 8000)
    x0 = plant.initial_state(trip.kinematics(0.0), REST, w0, w0_z, still)
    X = simulate(plant, trip, 0.0, x0, t, method="DOP853").x
    static_f1 = lambda s: RopeModel(replace(p, l=trip.kinematics(s).l), 6).natural_frequencies[0]  # noqa: E731
    coarse = slice(None, None, 205)
    E = np.array([energy(plant, x, trip.kinematics(s), REST) for s, x in zip(t[coarse], X[coarse], strict=True)])
    f1 = np.array([static_f1(s) for s in t[coarse]])
    ratio = E[-1] / E[0]
    assert (ratio > 1.1) if l1 < 390 else (ratio < 0.9)
    assert ratio == pytest.approx(f1[-1] / f1[0], rel=0.02)
    assert (E / f1).max() / (E / f1).min() - 1 < 0.02
    q1 = X[:, 0]
    up = np.flatnonzero((q1[:-1] < 0) & (q1[1:] >= 0))
    crossings = t[up] - q1[up] * (t[up + 1] - t[up]) / (q1[up + 1] - q1[up])
    mid = 0.5 * (crossings[1:] + crossings[:-1])
    f_inst = 1.0 / np.diff(crossings)
    f_static = np.array([static_f1(s) for s in mid])
    assert len(mid) > 15 and abs(f_static[-1] / f_static[0] - 1) > 0.1
    assert np.max(np.abs(f_inst / f_static - 1)) < 5e-4


def test_gauss_steps_match_an_adaptive_solver() -> None:
    """``simulate``'s Gauss-Legendre steps (0.01 s) against ``solve_ivp`` (DOP853 / Radau at tight tolerances) on a
    trip with the building moving both ends and a damper; the banded solve of the elements equals the dense one.
    Measured (relative to the peak): 1.6e-10 for the modes; 7.6e-9 in the elements' deflections (Radau's own
    tolerance), so the bound of 1e-5 leaves room for any machine's rounding."""
    p = replace(P, H=402.8)
    trip = _trip()
    roof = lambda t: (0.1 * np.sin(0.6 * t), 0.06 * np.cos(0.6 * t), -0.036 * np.sin(0.6 * t))  # noqa: E731
    from ropesway_gym.physics.moving_model import building_ends

    ends = building_ends(p, trip, roof)
    t = np.linspace(0.0, 10.0, 11)
    modes = MovingModes(p, 6)
    x0 = modes.initial_state(trip.kinematics(0.0), ends(0.0), w0, w0_z, still)
    a = simulate(modes, trip, 2e3, x0, t, ends).x
    b = simulate(modes, trip, 2e3, x0, t, ends, method="DOP853", rtol=1e-11, atol=1e-13).x
    assert np.abs(a - b).max() < 1e-7 * np.abs(b).max()
    fe = MovingElements(p, 30)
    x0 = fe.initial_state(trip.kinematics(0.0), ends(0.0), w0, w0_z, still)
    a = simulate(fe, trip, 5e3, x0, t, ends).x
    fe.tridiagonal = False
    dense = simulate(fe, trip, 5e3, x0, t, ends).x
    np.testing.assert_allclose(a, dense, rtol=0, atol=1e-12 * np.abs(dense).max())
    b = simulate(fe, trip, 5e3, x0, t, ends, method="Radau", rtol=1e-10, atol=1e-13).x
    assert np.abs(a[:, : fe.n_dof] - b[:, : fe.n_dof]).max() < 1e-5 * np.abs(b[:, : fe.n_dof]).max()
