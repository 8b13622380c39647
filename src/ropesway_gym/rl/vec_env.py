"""Stable-Baselines3 on the native vector env: :class:`SB3VecEnvAdapter` (imports stable_baselines3).

SB3 does not take a Gymnasium ``VectorEnv``; this adapter gives :class:`RopeSwayVectorEnv` SB3's ``VecEnv``
semantics: a finished sub-environment is reset inside ``step`` (its final observation in
``infos[i]["terminal_observation"]``, ``infos[i]["TimeLimit.truncated"]`` for a time-limit end), seeds set by
``seed()`` apply at the next ``reset()``. ``info_keys`` chooses which of the env's info entries are copied into
the per-env info dicts (all by default); ``info_keys=()`` passes only SB3's own keys, which is what training needs
and saves one dict entry per key and env on every step.

>>> from stable_baselines3 import PPO
>>> from ropesway_gym import RopeSwayVectorEnv
>>> env = SB3VecEnvAdapter(RopeSwayVectorEnv(num_envs=8, scenario="random"))
>>> model = PPO("MlpPolicy", env, n_steps=16, batch_size=64, n_epochs=1, device="cpu").learn(128)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvObs, VecEnvStepReturn

from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv


class SB3VecEnvAdapter(VecEnv):
    """SB3 ``VecEnv`` over a :class:`RopeSwayVectorEnv` (all sub-environments step in one call)."""

    def __init__(self, env: RopeSwayVectorEnv, info_keys: Sequence[str] | None = None) -> None:
        self.env = env
        self.info_keys = None if info_keys is None else tuple(info_keys)
        self._actions: np.ndarray | None = None
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)

    def reset(self) -> VecEnvObs:
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        obs, info = self.env.reset(seed=seeds)
        self.reset_infos = self._split(info)
        self._reset_seeds()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.num_envs, -1)

    def step_wait(self) -> VecEnvStepReturn:
        assert self._actions is not None, "step_async first"
        obs, reward, terminated, truncated, info = self.env.step(self._actions)
        dones = terminated | truncated
        infos = self._split(info)
        if dones.any():  # SB3 resets at once: final observation into the infos, reset observation out
            for i in np.flatnonzero(dones):
                infos[i]["terminal_observation"] = obs[i].copy()
                infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            obs, reset_info = self.env.reset(options={"reset_mask": dones})
            for i in np.flatnonzero(dones):
                self.reset_infos[i] = self._split(reset_info)[i]
        return obs, reward.astype(np.float32), dones, infos

    def _split(self, info: dict[str, Any]) -> list[dict[str, Any]]:
        keys = [k for k in info if not k.startswith("_")] if self.info_keys is None else self.info_keys
        return [{k: info[k][i] for k in keys} for i in range(self.num_envs)]

    def close(self) -> None:
        self.env.close()

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Sub-environment ``i`` gets ``seed + i`` at the next ``reset()``."""
        return super().seed(seed)

    # The sub-environments share one object: attributes are those of the vector env.
    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self.env, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.env, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        return [getattr(self.env, method_name)(*method_args, **kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


class FrozenRunningMeanStd(RunningMeanStd):
    """Observation statistics that training does not move: a policy started from another run's (``train.py
    --init-from``) keeps seeing its inputs on the scale it was fitted on. Here, not in the training module, so that
    its pickles name a module that is never ``__main__`` (``python -m ropesway_gym.rl.training`` runs it as that)."""

    def update(self, arr: np.ndarray) -> None:
        pass
