"""The converged plant (converged.py, plant="converged") against exact solutions of PDE (1), in time, via the env.

References, all independent of converged.py's grid and modes:

* uniform taut string: Krenk's exact complex frequency, ``cot(k a) + cot(k (L - a)) = -i c / sqrt(T rho)``
  (``reference.taut_string_frequency``);
* the paper's rope, tension ``T(y)`` of eq. (tension1): the exact Bessel-function solution
  (``reference.hanging_rope_eigenvalue``), and the finite-difference solution of PDE (1) in ``u`` with its
  boundary conditions (``reference.solve_deflection``) for the forced response.

Measured (200 elements; baselines/converged_plant.py prints the full tables): damping ratio within 3e-5 and
frequency within 2e-5 of Krenk's for c = 1e2..1e6 and a/L = 1/390, 0.01, 0.05; within 3e-5 of the Bessel solution
for the paper's rope; forced response within 3e-5 m of FD(390 cells) (0.62 m peak); free-decay rate of the
mid-rope sway within 3e-5 of the modal one; discrete-time damping ratio within 1e-8 of the continuous one.
The tolerances are the issue's 2% (damping, frequency) and a few times the measured errors elsewhere.
"""

from __future__ import annotations

from functools import cache

import gymnasium as gym
import numpy as np
import pytest

import ropesway_gym  # noqa: F401
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.params import RopeParams
from ropesway_gym.physics.converged import DEFAULT_ELEMENTS, ConvergedRopeModel, fe_grid
from ropesway_gym.physics.disturbances import Gust, NoDisturbance
from ropesway_gym.physics.pde import (
    damped_exponentials,
    hanging_rope_eigenvalue,
    solve_deflection,
    taut_string_frequency,
)
from ropesway_gym.physics.plant import BatchPlant, RopePlant

T_STRING, RHO, L = 4292.0, 2.11, 390.0
C_VALUES = (1e2, 1e3, 1e4, 1e5, 1e6)


def uniform_string(a: float) -> RopeParams:
    """A uniform taut string in RopeParams: g -> 0 with m_e g = T removes the rope's own weight."""
    g = 1e-8
    return RopeParams(rho=RHO, l=L, m_e=T_STRING / g, n_ropes=1, H=L, c_p=0.0, l_dp=a, g=g)


@cache
def model(params: RopeParams, n_elements: int = DEFAULT_ELEMENTS) -> ConvergedRopeModel:
    return ConvergedRopeModel(params, n_elements)


@pytest.mark.parametrize("a_over_l", [1 / 390, 0.01, 0.05])
def test_uniform_string_matches_krenk(a_over_l: float) -> None:
    a = a_over_l * L
    m = model(uniform_string(a))
    for c in C_VALUES:
        s = m.eigenvalue(c)
        omega = taut_string_frequency(c, T_STRING, RHO, L, a)
        zeta, zeta_exact = -s.real / abs(s), omega.imag / abs(omega)
        assert zeta == pytest.approx(zeta_exact, rel=0.02), f"a/L={a_over_l:.4g} c={c:g}"
        assert abs(s) == pytest.approx(abs(omega), rel=0.02), f"a/L={a_over_l:.4g} c={c:g}"
        assert zeta == pytest.approx(zeta_exact, rel=2e-4)  # measured <= 3e-5


def test_paper_rope_matches_the_exact_hanging_rope() -> None:
    """Tension varying along the rope: damping ratio of modes 1 and 2 against the Bessel-function solution."""
    p = RopeParams(c_p=0.0)
    m = model(p)
    for mode in (1, 2):
        s_exact = hanging_rope_eigenvalue(p, 0.0, 1j * np.sqrt(m.lam[mode - 1] / p.rho))
        assert abs(s_exact) / (2 * np.pi) == pytest.approx(m.natural_frequencies[mode - 1], rel=1e-4)
        for c in np.geomspace(1e-2, 1e6, 33):  # continuation of the exact root in c
            s_exact = hanging_rope_eigenvalue(p, float(c), s_exact)
            if c >= 1e2:
                s = m.eigenvalue(float(c), mode)
                assert -s.real / abs(s) == pytest.approx(-s_exact.real / abs(s_exact), rel=0.02), (mode, c)
                assert abs(s) == pytest.approx(abs(s_exact), rel=1e-3)
    # The first undamped frequency is the hanging rope's 0.07771 Hz (physics notes, section 1).
    assert m.natural_frequencies[0] == pytest.approx(0.07771, abs=1e-5)


def test_optimal_damper_is_krenks_asymptote_for_the_uniform_string() -> None:
    """c_opt = sqrt(T rho) L / (pi a), zeta_max = a / (2 L) (asymptotic in a / L; 1/390 here)."""
    c, z = model(uniform_string(1.0)).optimal_damper()
    assert c == pytest.approx(np.sqrt(T_STRING * RHO) * L / np.pi, rel=0.02)
    assert z == pytest.approx(1.0 / (2 * L), rel=0.02)


def test_forced_response_matches_the_pde_with_the_damper_1_m_from_the_car() -> None:
    """A gust at the first frequency, damper 1 m above the car at 10 kN s/m: the FE plant (F, F~, boundary motion,
    integrator) against the direct FD solution of PDE (1) in ``u``. Measured 2.6e-5 m (absolute damper, H = 780 m so
    that F~ U is large) and 2.4e-5 m (relative damper) against FD(780); FD(390) itself is ~1e-5 m off FD(780)."""
    gust = Gust(
        amplitudes=np.array([0.2]), frequencies=np.array([0.078]), phases=np.array([0.0]), start=0.0, duration=80
    )
    y = np.array([97.5, 195.0, 292.5])
    t = np.arange(401) * 0.1
    for p in (RopeParams(H=780.0), RopeParams(damper_velocity="relative")):
        m = model(p)
        plant = RopePlant(m, 0.1)
        plant.reset(np.zeros(2), np.zeros(2), gust)
        w = [m.sway(plant.z[0], y)]
        for _ in t[1:]:
            plant.step(1e4)
            w.append(m.sway(plant.z[0], y))
        ref = solve_deflection(p, 1e4, gust, t, 390, y, rtol=1e-8, atol=1e-10)
        assert np.max(np.abs(ref)) > 0.4
        assert np.max(np.abs(np.array(w) - ref)) < 1e-4, p.damper_velocity


def _one_sample_map(m: ConvergedRopeModel, c: float, dt: float = 0.01) -> np.ndarray:
    n = m.n_modes
    plant = BatchPlant(m, dt, 1, 2 * n)
    plant.z = np.eye(2 * n).reshape(2 * n, 2, n)
    plant.step(np.full(2 * n, c), np.zeros((2 * n, 1, 2, 3)))
    return plant.z.reshape(2 * n, 2 * n).T


@pytest.mark.parametrize("c", [1e2, 1e4, 1e6])
def test_sampled_plant_has_the_continuous_damping_ratio(c: float) -> None:
    """Eigenvalues of the 0.01 s map (one Gauss-Legendre step, damper held) against the continuous model: the step
    resolves every mode (omega_max dt = 1.3) and the stiff damper leaves the first mode's damping ratio intact, and
    no eigenvalue leaves the unit disc (A-stable)."""
    m = model(RopeParams(c_p=0.0))
    mu = np.linalg.eigvals(_one_sample_map(m, c))
    assert np.max(np.abs(mu)) <= 1.0 + 1e-12
    s = np.log(mu.astype(complex)) / 0.01
    s1 = m.eigenvalue(c)
    sd = s[np.argmin(np.abs(s - s1))]
    assert -sd.real / abs(sd) == pytest.approx(-s1.real / abs(s1), rel=1e-4)  # measured < 1e-8
    assert m.natural_frequencies[-1] * 2 * np.pi * 0.01 < 1.5


def test_free_decay_rate_matches_the_modal_damping_ratio() -> None:
    """The paper's free-vibration start (q = 20, q_dot = 5 in sine mode 1, c_p = 0) with the best constant damper
    on the converged plant, through the env (delay, filter, noise off): the decay rate of the mid-rope sway over
    600 s, measured model-free (matrix pencil), is the modal one (-Re s of mode 1). Measured: 3e-5 relative.
    (The sine start is 16% hanging-rope mode 2, whose beat biases a naive peak fit by ~20%.)"""
    env = gym.make(
        "RopeSway-v0",
        plant="converged",
        scenario="free_vibration",
        noise="none",
        action_space="physical",
        max_episode_steps=6000,
    )
    m = env.unwrapped.plant_model  # type: ignore[attr-defined]
    c, zeta = m.optimal_damper()
    assert 0.0015 < zeta < 0.002  # 0.00175 at 8.8 kN s/m; the 2-mode plant promises 0.33
    _, info = env.reset(seed=0)
    w = [info["sway_mid"]]
    for _ in range(6000):
        _, _, terminated, truncated, info = env.step(np.array([c], np.float32))
        w.append(info["sway_mid"])
    assert info["damping"] == pytest.approx(c, rel=1e-6)
    s = damped_exponentials(np.array(w)[::10], 1.0, 6)
    s1 = m.eigenvalue(c)
    measured = s[np.argmin(np.abs(s.imag - s1.imag))]
    assert measured.real == pytest.approx(s1.real, rel=0.01)
    assert -measured.real / abs(measured) == pytest.approx(zeta, rel=0.01)


def test_passive_rope_energy_never_increases() -> None:
    """Random bang-bang damping up to c_max, no forcing: the algebraically stable step never adds energy."""
    m = model(RopeParams(c_p=0.0315))
    plant = RopePlant(m, 0.01)
    plant.reset(np.array([20.0, 3.0]), np.array([5.0, -1.0]), NoDisturbance())
    rng = np.random.default_rng(0)
    e = [plant.energy()]
    for U in rng.choice([0.0, 1e6], 2000) * rng.random(2000):
        plant.step(float(U))
        e.append(plant.energy())
    assert np.all(np.diff(e) <= 1e-12 * e[0])


def test_env_api_and_same_episodes_as_the_paper_plant() -> None:
    """plant="converged": same spaces, same scenario draws (same seed, same initial deflection and disturbance),
    q / q_dot in the paper's coordinates; check_env passes."""
    from gymnasium.utils.env_checker import check_env

    paper = gym.make("RopeSway-v0", scenario="random")
    conv = gym.make("RopeSway-v0", scenario="random", plant="converged")
    check_env(conv.unwrapped, skip_render_check=True)
    assert conv.observation_space == paper.observation_space and conv.action_space == paper.action_space
    o_p, i_p = paper.reset(seed=5)
    o_c, i_c = conv.reset(seed=5)
    np.testing.assert_allclose(i_c["q"], i_p["q"], rtol=1e-3, atol=1e-6)  # interpolated, then projected
    np.testing.assert_allclose(o_c, o_p, atol=2e-3)  # same noise draws; sine shape read on the FE rope
    assert i_c["f1"] == i_p["f1"]
    assert paper.unwrapped.config.plant == "paper" and paper.unwrapped.plant_model is paper.unwrapped.model  # type: ignore[attr-defined]
    state = gym.make("RopeSway-v0", plant="converged", observation="state")
    assert state.observation_space.shape == (5,)


def test_vector_env_matches_single_envs() -> None:
    kw = {"plant": "converged", "scenario": "random", "n_elements": 50}
    vec = RopeSwayVectorEnv(3, max_episode_steps=30, **kw)
    singles = [gym.make("RopeSway-v0", max_episode_steps=30, **kw) for _ in range(3)]
    obs, _ = vec.reset(seed=2)
    for i, env in enumerate(singles):
        np.testing.assert_allclose(obs[i], env.reset(seed=2 + i)[0], rtol=1e-12, atol=1e-12)
    rng = np.random.default_rng(0)
    for _ in range(29):
        a = rng.uniform(-1, 1, (3, 1)).astype(np.float32)
        obs, reward, _, _, info = vec.step(a)
        for i, env in enumerate(singles):
            o, r, _, _, inf = env.step(a[i])
            np.testing.assert_allclose(obs[i], o, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose([reward[i], info["sway_mid"][i]], [r, inf["sway_mid"]], rtol=1e-11)
            np.testing.assert_allclose(info["q"][i], inf["q"], rtol=1e-11, atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"plant": "galerkin"}, "plant"),
        ({"n_elements": 100}, "n_elements"),
        ({"plant": "converged", "n_elements": 1}, "n_elements"),
    ],
)
def test_bad_arguments_raise_naming_them(kwargs: dict[str, object], name: str) -> None:
    with pytest.raises(ValueError, match=f"{name}=.* is not allowed"):
        gym.make("RopeSway-v0", **kwargs)


def test_grid_has_a_node_at_the_damper() -> None:
    for l_dp in (0.3, 1.0, 3.9, 19.5):
        p = RopeParams(l_dp=l_dp)
        y, d = fe_grid(p, DEFAULT_ELEMENTS)
        assert y[d] == pytest.approx(p.y_d) and y[0] == 0.0 and y[-1] == pytest.approx(p.l)
        assert np.all(np.diff(y) > 0) and np.diff(y).max() < 1.1 * p.l / DEFAULT_ELEMENTS
