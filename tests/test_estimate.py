"""``EnvConfig(estimate=True)``: the observation starts with the Kalman observer's estimates (``ObserverFeatures``),
the same ones the observer laws act on, and changes nothing else."""

from __future__ import annotations

import numpy as np
import pytest

from ropesway_gym.config import EnvConfig
from ropesway_gym.control.observer import FEATURES, ObserverFeatures
from ropesway_gym.control.policies import make_reference
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.evaluation.episodes import rollout
from ropesway_gym.evaluation.tasks import get_task

WIND = get_task("wind_1200s").config.replace(scenario="wind_random")
CONFIGS = {"converged, wind_random": WIND, "paper, random": EnvConfig(scenario="random")}


@pytest.mark.parametrize("name", list(CONFIGS))
def test_the_features_are_the_observer_laws_own_estimates(name: str) -> None:
    """Driven by clipped negative stiffness, each observation's features equal the law's own observer, advanced with
    the same commands, corrected with the same readings and predicted over the delay (float32 rounding apart: both
    do the same float64 operations on the same readings). Wind starts with up to 12 m of sway, so the damper locks
    and releases and the velocity feature crosses ``max_sway``."""
    cfg = CONFIGS[name].replace(estimate=True)
    env = RopeSwayVectorEnv(num_envs=3, max_episode_steps=400, config=cfg)
    obs, _ = env.reset(seed=5)
    assert obs.shape == (3, len(FEATURES) + cfg.n_history * len(cfg.positions) + 1)
    pol = make_reference("negative_stiffness", cfg)
    feats = env.core.features
    assert feats is not None
    state, start, peak = None, np.ones(3, bool), 0.0
    for _ in range(399):
        a, state = pol.predict(obs, state, start)
        ahead = state.predicted(pol.lead)
        own = np.stack([ahead.w_d, ahead.v_d, ahead.s, ahead.x[:, 0], ahead.x[:, ahead.m.r]], axis=1) / feats.scale
        np.testing.assert_allclose(obs[:, : len(FEATURES)], own.astype(np.float32), rtol=1e-6, atol=1e-6)
        peak = max(peak, float(np.abs(own).max()))
        obs, *_ = env.step(a)
        start = np.zeros(3, bool)
    assert peak > 0.1


def test_the_features_change_no_trajectory_and_the_references_read_past_them() -> None:
    """With the features in front, every reference acts as without them: same seeds, same sway, same damping (the
    Lyapunov laws read the sensor history after the features, the observer laws from the end)."""
    for law in ("control_1_t", "control_2_t", "negative_stiffness", "clipped_lqr"):
        runs = [
            rollout(make_reference(law, c), c, [3, 4], 300, ("sway_mid", "damping"))
            for c in (WIND, WIND.replace(estimate=True))
        ]
        for key in ("sway_mid", "damping"):
            np.testing.assert_array_equal(runs[0].traces[key], runs[1].traces[key])


def test_the_features_estimate_what_they_are_named() -> None:
    """Without delay (so the prediction is the estimate now), after 50 s of a free decay under a constant damper,
    ``v_d`` times its scale follows the plant's damper velocity and ``a_1`` the mid-rope sway, each within 10% RMS
    (measured: 3-7% and 5%; the rest is the modes the observer leaves out). A wrong scale (``omega_1``: a factor
    2.2 on ``decay_1m``) or a swapped feature fails."""
    cfg = get_task("decay_1m").config.replace(estimate=True, delay_steps=0)
    env = RopeSwayVectorEnv(num_envs=1, max_episode_steps=2000, config=cfg)
    obs, _ = env.reset(seed=0)
    pol = make_reference("constant", cfg, damping=3e4)
    feats = env.core.features
    assert feats is not None
    v, a = [], []
    for k in range(1500):
        act, _ = pol.predict(obs)
        obs, _, _, _, info = env.step(act)
        if k >= 500:
            v.append((obs[0, 1] * feats.scale[1], info["damper_velocity"][0]))
            a.append((obs[0, 3], info["sway_mid"][0]))
    for x in (np.array(v), np.array(a)):
        assert np.sqrt(np.mean((x[:, 0] - x[:, 1]) ** 2) / np.mean(x[:, 1] ** 2)) < 0.1


def test_estimate_is_refused_where_there_is_no_observer() -> None:
    with pytest.raises(ValueError, match="estimate=True"):
        EnvConfig(estimate=True, observation="state")
    with pytest.raises(ValueError, match="estimate"):
        EnvConfig(estimate=1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"estimate=True is not allowed: .*moving car of scenario='car_trip'"):
        RopeSwayVectorEnv(num_envs=1, scenario="car_trip", estimate=True)
    with pytest.raises(ValueError, match="moving car"):  # refused by the configuration itself, before any env
        EnvConfig(scenario="car_trip", estimate=True)


class ConstantResidual:
    """A policy whose action is ``r`` always (Stable-Baselines3's ``predict``)."""

    def __init__(self, r: float) -> None:
        self.r = r

    def predict(self, obs: np.ndarray, state: object = None, episode_start: object = None, deterministic: bool = True):
        return np.full((len(obs), 1), self.r, np.float32), state


@pytest.mark.parametrize("task", ["decay_1m", "wind"])
def test_a_zero_residual_is_the_negative_stiffness_law(task: str) -> None:
    """``residual=True``: the zero action gives the clipped negative-stiffness law's trajectory exactly (the env's
    observer is the law's own, and the sum is rounded to float32 as the law's action is); a positive residual damps
    more than the law, a negative one less, and the trajectory moves."""
    cfg = WIND if task == "wind" else get_task("decay_1m").config.replace(scenario="free_random")
    cfg = cfg.replace(estimate=True)
    keys = ("sway_mid", "damping")
    law = rollout(make_reference("negative_stiffness", cfg), cfg, [3, 4], 300, keys)
    res = cfg.replace(residual=True)
    zero = rollout(ConstantResidual(0.0), res, [3, 4], 300, keys)
    for key in keys:
        np.testing.assert_array_equal(zero.traces[key], law.traces[key])
    u = np.nanmean(law.traces["damping"])
    assert u > 1e4  # the law locks and releases the damper point
    more, less = (rollout(ConstantResidual(r), res, [3, 4], 300, keys) for r in (0.25, -0.25))
    assert np.nanmean(more.traces["damping"]) > 1.2 * u and np.nanmean(less.traces["damping"]) < u / 1.2
    assert not np.allclose(more.traces["sway_mid"], law.traces["sway_mid"])


def test_residual_is_refused_without_the_estimates_or_normalised_actions() -> None:
    with pytest.raises(ValueError, match=r"residual=True.*estimate=True"):
        EnvConfig(residual=True)
    with pytest.raises(ValueError, match=r"residual=True.*normalized"):
        EnvConfig(residual=True, estimate=True, action_space="physical")
    with pytest.raises(ValueError, match="residual"):
        EnvConfig(residual=1, estimate=True)  # type: ignore[arg-type]


def test_the_compiled_observer_is_the_numpy_observer_to_rounding() -> None:
    """The env steps its observer by the compiled loops of ``ropesway_gym.control.kalman`` (its numpy path and its
    compiled decision alike, ``tests/test_decision.py``); the observer laws by ``DamperObserver``'s numpy
    (``einsum``, BLAS, LAPACK). Fed the same readings and commands for 3000 decisions (locking and releasing), their
    features agree to 6.4e-9 relative (measured on the development machine: the subtraction ``P - L C P`` of the
    Kalman update loses digits of the round-off the two summation orders leave; it does not grow with time). The
    bound, 1e-7, is 15 times that and near float32's resolution (6e-8), which is what the observation keeps; a
    wrong sign, index or gain is off by far more."""
    cfg = get_task("decay_1m").config.replace(estimate=True, estimate_scale="amplitude")
    fast, slow = ObserverFeatures(cfg, 4), ObserverFeatures(cfg, 4)
    assert fast.compiled
    slow.compiled = False
    rng = np.random.default_rng(0)
    idx = np.arange(4)
    n_s = fast.C.shape[0]
    y = rng.normal(0, 0.5, (4, n_s))
    fast.reset(idx, y)
    slow.reset(idx, y)
    worst = 0.0
    for t in range(3000):
        U = rng.uniform(0, cfg.c_max, 4) * (rng.random(4) < 0.7)
        fast.advance(U)
        slow.advance(U)
        y = np.sin(0.05 * t + np.arange(4))[:, None] * np.ones(n_s) + rng.normal(0, 0.01, (4, n_s))
        fast.correct(idx, y)
        slow.correct(idx, y)
        a, b = fast.values(idx), slow.values(idx)
        worst = max(worst, float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-3))))
    assert worst < 1e-7
    np.testing.assert_allclose(fast.observer.P, slow.observer.P, rtol=1e-6, atol=1e-9)
