"""Stable-Baselines3 can train on RopeSway-v0 (a smoke test: API, dtypes, vectorised and subprocess envs)."""

from __future__ import annotations

import numpy as np
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv

import ropesway_gym  # noqa: F401


def test_ppo_learns_a_few_steps_on_vectorised_env() -> None:
    env = make_vec_env("RopeSway-v0", n_envs=2, seed=0, env_kwargs={"scenario": "random"})
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(128)
    action, _ = model.predict(env.reset(), deterministic=True)
    assert action.shape == (2, 1) and np.all(np.abs(action) <= 1)


def test_sac_learns_a_few_steps() -> None:
    env = make_vec_env("RopeSway-v0", n_envs=1, seed=0)
    model = SAC("MlpPolicy", env, learning_starts=16, batch_size=16, buffer_size=1000, seed=0, device="cpu")
    model.learn(48)


def test_subprocess_vector_env() -> None:
    """Worker processes have not imported ropesway_gym: "module:EnvId" makes gymnasium import it there."""
    env = make_vec_env("ropesway_gym:RopeSway-v0", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv)
    try:
        obs = env.reset()
        obs, reward, done, info = env.step(np.zeros((2, 1), dtype=np.float32))
        assert obs.shape == (2, 25) and np.all(np.isfinite(reward))
        assert {"q", "damping", "sway_mid"} <= set(info[0])
    finally:
        env.close()
