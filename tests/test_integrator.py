"""Time integration: accuracy against solve_ivp, stability, energy conservation and passivity."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from nan_disturbance import NaNAfter
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from ropesway_gym.devices.actuator import Actuator
from ropesway_gym.params import RopeParams
from ropesway_gym.physics.disturbances import DisturbanceBank, Gust, Harmonic, NoDisturbance
from ropesway_gym.physics.integrator import ModalGaussLegendre
from ropesway_gym.physics.model import RopeModel
from ropesway_gym.physics.plant import RopePlant

C_MAX = 1.0e6
DT = 0.01


def bang_bang_damping(rng: np.random.Generator, n_samples: int, hold: int = 10) -> np.ndarray:
    """Applied damping for random commands in {0, c_max} or uniform in [0, c_max], held over ``hold``
    samples (one agent decision), passed through the paper's 5-sample delay and 10 Hz filter."""
    commands = np.where(
        rng.random(n_samples // hold) < 0.5,
        rng.choice([0.0, C_MAX], n_samples // hold),
        rng.uniform(0, C_MAX, n_samples // hold),
    ).repeat(hold)
    act = Actuator(C_MAX, DT)
    return np.array([act.step(c) for c in commands])


def test_gauss_legendre_is_fourth_order_with_the_rank_one_damper() -> None:
    """Three oscillators coupled by a rank-one damper (the Woodbury path), against the matrix exponential."""
    lam, m, c = np.array([1.0, 4.0, 9.0]), 2.0, 0.1
    beta, U = np.array([0.3, -0.5, 0.8]), 1.7
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-np.diag(lam) / m, -(c * np.eye(3) + U * np.outer(beta, beta)) / m]])
    z0 = np.array([[1.0, -0.5, 0.2], [0.0, 0.3, -1.0]])
    exact = (expm(A * 2.0) @ z0.reshape(-1)).reshape(2, 3)
    zero = np.zeros((3, 1))
    errs = []
    for n in (20, 40, 80):
        gl = ModalGaussLegendre(lam, m, c, beta, zero, zero, 2.0 / n)
        z = z0.copy()
        for k in range(n):
            z = gl.step(U, lambda t: np.zeros(1), 2.0 * k / n, z)
        errs.append(np.abs(z - exact).max())
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 3.8), orders
    assert errs[-1] < 1e-7


@pytest.mark.parametrize("disturbance", [Harmonic(0.2, 0.08), NoDisturbance()], ids=["resonant", "free"])
def test_200s_episode_matches_solve_ivp(disturbance) -> None:
    """200 s with random admissible damping (bang-bang between 0 and c_max included): our state agrees
    with solve_ivp (DOP853, rtol 1e-10) restarted at every sample, to 1e-6 relative."""
    model = RopeModel(RopeParams(), 2)
    plant = RopePlant(model, DT)
    plant.reset(np.array([20.0, 0.0]), np.array([5.0, 0.0]), disturbance)
    U = bang_bang_damping(np.random.default_rng(1), 20000)
    x = plant.x.copy()
    scale = 0.0
    worst = 0.0
    for k, u in enumerate(U):
        t0 = k * DT
        sol = solve_ivp(plant.rhs, (t0, t0 + DT), x, method="DOP853", rtol=1e-10, atol=1e-12, args=(u,))
        x = sol.y[:, -1]
        plant.step(u)
        scale = max(scale, np.linalg.norm(x))
        if k % 100 == 99:
            worst = max(worst, np.linalg.norm(plant.x - x) / scale)
    assert plant.t == pytest.approx(200.0)
    assert worst < 1e-6, worst


@pytest.mark.parametrize("n_modes", [2, 20, 100])
def test_stable_at_maximum_damping_for_many_modes(n_modes: int) -> None:
    """A-stability: c_max with 100 modes (the damper's rate U phi_d^2 / rho reaches ~2e3 1/s, far beyond 1/dt)."""
    model = RopeModel(RopeParams(c_p=0.0), n_modes)
    plant = RopePlant(model, DT)
    rng = np.random.default_rng(0)
    plant.reset(rng.normal(size=n_modes), rng.normal(size=n_modes), NoDisturbance())
    e = [model.energy(plant.q, plant.q_dot)]
    for _ in range(500):
        plant.step(C_MAX)
        e.append(model.energy(plant.q, plant.q_dot))
    assert np.all(np.isfinite(plant.x))
    assert np.all(np.diff(e) <= 1e-12 * e[0])


def test_energy_conserved_without_damping() -> None:
    """c_p = 0, U = 0, no disturbance: Gauss-Legendre conserves the quadratic energy V to round-off."""
    model = RopeModel(RopeParams(c_p=0.0), 4)
    plant = RopePlant(model, DT)
    plant.reset(np.array([20.0, -3.0, 1.0, 0.5]), np.array([5.0, 1.0, 0.0, -2.0]), NoDisturbance())
    e0 = model.energy(plant.q, plant.q_dot)
    e = []
    for _ in range(20000):
        plant.step(0.0)
        e.append(model.energy(plant.q, plant.q_dot))
    assert np.max(np.abs(np.array(e) - e0)) < 1e-11 * e0


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    c_p=st.sampled_from([0.0, 0.0315, 1.0]),
    n_modes=st.integers(1, 8),
    l_dp=st.floats(0.2, 20.0),
    damper=st.sampled_from(["absolute", "relative"]),
)
def test_passivity_for_any_admissible_damping(seed: int, c_p: float, n_modes: int, l_dp: float, damper: str) -> None:
    """No disturbance and c_p >= 0: for any damping sequence in [0, c_max] the energy never increases."""
    rng = np.random.default_rng(seed)
    model = RopeModel(RopeParams(c_p=c_p, l_dp=l_dp, damper_velocity=damper), n_modes)
    plant = RopePlant(model, DT)
    plant.reset(rng.normal(0, 20, n_modes), rng.normal(0, 5, n_modes), NoDisturbance())
    U = bang_bang_damping(rng, 2000, hold=int(rng.integers(1, 20)))
    e_prev = model.energy(plant.q, plant.q_dot)
    e0 = e_prev
    for u in U:
        plant.step(u)
        e = model.energy(plant.q, plant.q_dot)
        assert e <= e_prev + 1e-12 * e0
        e_prev = e


def test_gust_forcing_is_smooth_and_accurate() -> None:
    g = Gust(np.array([0.1, 0.05]), np.array([0.07, 0.09]), np.array([0.3, 1.0]), start=5.0, duration=40.0)
    # derivatives against finite differences
    for t in (5.0, 6.0, 25.0, 44.9, 45.0, 60.0):
        h = 1e-4
        f, f1, f2 = g(t)
        assert f1 == pytest.approx((g(t + h)[0] - g(t - h)[0]) / (2 * h), abs=1e-7)
        assert f2 == pytest.approx((g(t + h)[1] - g(t - h)[1]) / (2 * h), abs=1e-6)
    model = RopeModel(replace(RopeParams(), l_dp=1.0), 2)
    plant = RopePlant(model, DT)
    plant.reset(np.zeros(2), np.zeros(2), g)
    for _ in range(6000):
        plant.step(1e4)
    sol = solve_ivp(plant.rhs, (0, 60.0), np.zeros(4), method="DOP853", rtol=1e-11, atol=1e-12, args=(1e4,))
    np.testing.assert_allclose(plant.x, sol.y[:, -1], rtol=1e-7, atol=1e-9 * np.abs(sol.y).max())


def test_plant_rejects_bad_arguments() -> None:
    model = RopeModel(RopeParams(), 2)
    with pytest.raises(ValueError, match=r"dt=-0\.01"):
        RopePlant(model, -0.01)
    with pytest.raises(ValueError, match="substeps=0"):
        RopePlant(model, 0.01, 0)


def direct(d: object, t: float) -> tuple[float, float, float]:
    """``(f1, f1', f1'')`` of a built-in disturbance written out with sin/cos and the product rule."""
    if isinstance(d, NoDisturbance | NaNAfter):
        return d(t)
    if isinstance(d, Harmonic):
        a, w, phi, env = np.array([d.amplitude]), np.array([2 * np.pi * d.frequency]), np.array([d.phase]), None
    else:
        assert isinstance(d, Gust)
        a, w, phi, env = d.amplitudes, 2 * np.pi * d.frequencies, d.phases, (d.start, d.duration)
    th = w * t + phi
    g = (np.sum(a * np.sin(th)), np.sum(a * w * np.cos(th)), -np.sum(a * w * w * np.sin(th)))
    if env is None:
        return g
    x = (t - env[0]) / env[1]
    if not 0 < x < 1:
        return 0.0, 0.0, 0.0
    k, sn, cs = np.pi / env[1], np.sin(np.pi * x), np.cos(np.pi * x)
    e = (sn**4, 4 * sn**3 * cs * k, (12 * sn**2 * cs**2 - 4 * sn**4) * k**2)
    return e[0] * g[0], e[1] * g[0] + e[0] * g[1], e[2] * g[0] + 2 * e[1] * g[1] + e[0] * g[2]


def test_disturbance_bank_grid_equals_pointwise_evaluation() -> None:
    """The batched phasor rotations (``DisturbanceBank.grid``) against each disturbance's own ``d(t)`` (one
    ``sin``/``cos`` per sine and time), across envelope edges, padding and a custom ``__call__``."""
    rng = np.random.default_rng(3)
    dists = [
        NoDisturbance(),
        Harmonic(0.2, 0.08, 0.4),
        Gust(rng.uniform(0, 0.2, 12), rng.uniform(0.05, 0.1, 12), rng.uniform(0, 6, 12), start=3.0, duration=40.0),
        Gust(np.array([0.1, 0.05]), np.array([0.07, 0.09]), np.array([0.3, 1.0]), start=0.05, duration=0.5),
        NaNAfter(1e9),  # custom __call__ (zero here)
    ]
    bank = DisturbanceBank(len(dists))
    for i, d in enumerate(dists):
        bank.set(i, d)
    sub = np.array([0.0021, 0.0079])
    for t0 in (np.zeros(5), np.array([0.0, 10.0, 2.95, 0.31, 7.0]), np.full(5, 190.0)):
        f = bank.grid(t0, 10, 0.01, sub)
        t = t0[:, None] + (np.arange(10)[:, None] * 0.01 + sub).reshape(-1)
        expected = np.array([[direct(d, float(tj)) for tj in ti] for d, ti in zip(dists, t, strict=True)])
        np.testing.assert_allclose(f, expected, rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(bank(t), expected, rtol=1e-11, atol=1e-13)
