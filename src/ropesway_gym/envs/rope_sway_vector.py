"""``RopeSway-v0`` as a native Gymnasium vector environment: many ropes stepped together in arrays."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from ropesway_gym._checks import is_int, real_array, require
from ropesway_gym.config import EnvConfig
from ropesway_gym.envs.core import NOISE_BUFFER_VALUES, RopeSwayCore, spaces
from ropesway_gym.envs.rope_sway import check_options

Array = NDArray[np.float64]

#: Upper bound on the noise values buffered per environment (see :class:`ropesway_gym.devices.sensors.NoiseBuffer`).


class RopeSwayVectorEnv(VectorEnv[NDArray[np.float32], NDArray[np.float32], NDArray[Any]]):
    """``num_envs`` independent copies of :class:`RopeSwayEnv` in arrays, from the same physics code.

    ``gym.make_vec("RopeSway-v0", num_envs=n)`` returns it. It takes every keyword argument of
    :class:`RopeSwayEnv` (except ``render_mode``) plus ``max_episode_steps`` (2000; truncation). Each
    sub-environment ``i`` has its own generator (``reset(seed=s)`` seeds it with ``s + i``, like
    ``SyncVectorEnv``) and draws from it exactly what ``RopeSwayEnv`` seeded with ``s + i`` draws, so given
    the same actions the two give the same transitions (to round-off). The integrator, actuator, sensors and
    disturbances are the batched classes the single env uses with a batch of one; ``plant="converged"`` works the same
    way (its ``info["q"]``, ``info["q_dot"]`` are the paper's coordinates of shape ``(num_envs, n_modes)``, the modal
    state is ``plant.z``).

    Autoreset is Gymnasium's next-step mode: the step after a sub-environment terminates or truncates
    resets it (its action is ignored, its reward is 0). ``reset(options={"reset_mask": mask})`` resets only
    the masked sub-environments now (``reset_mask`` is the only option); ``step`` raises
    ``gymnasium.error.ResetNeeded`` until each sub-environment has been reset once. ``info`` holds arrays
    (``q``, ``q_dot`` of shape ``(num_envs, N)``; ``sway_mid``, ``damper_velocity``, ``damping``, ``damping_cmd``,
    ``energy``, ``f1``, ``t``, ``numerical_blowup`` of shape ``(num_envs,)``), each with its ``_key`` mask.

    >>> import gymnasium as gym
    >>> import ropesway_gym
    >>> envs = gym.make_vec("RopeSway-v0", num_envs=4, vectorization_mode="vector_entry_point")
    >>> obs, info = envs.reset(seed=0)
    >>> obs.shape, envs.action_space.shape
    ((4, 25), (4, 1))
    >>> obs, reward, terminated, truncated, info = envs.step(np.zeros((4, 1), dtype=np.float32))
    >>> reward.shape, info["sway_mid"].shape
    ((4,), (4,))
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self, num_envs: int = 1, max_episode_steps: int = 2000, config: EnvConfig | None = None, **kwargs: Any
    ) -> None:
        require(is_int(num_envs, 1), "num_envs", num_envs, "an integer >= 1")
        require(is_int(max_episode_steps, 1), "max_episode_steps", max_episode_steps, "an integer >= 1")
        require(
            kwargs.get("render_mode") is None, "render_mode", kwargs.pop("render_mode", None), "None (no rendering)"
        )
        require(config is None or isinstance(config, EnvConfig), "config", config, "an EnvConfig or None")
        #: The validated configuration (``config`` with ``kwargs`` applied).
        self.config = (config or EnvConfig()).replace(**kwargs)
        self.num_envs = n = int(num_envs)
        self.max_episode_steps = int(max_episode_steps)
        #: The batched core: physics, reward, observation and info of all sub-environments.
        self.core = core = RopeSwayCore(self.config, n, NOISE_BUFFER_VALUES)
        self.model, self.mapping, self.sensors, self.plant = core.model, core.mapping, core.sensors, core.plant
        self.frame_skip, self.n_history = self.config.frame_skip, self.config.n_history
        self.single_action_space, self.single_observation_space = spaces(core)
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._unreset = True  # until every sub-environment has been reset once
        self._steps = np.zeros(n, np.int64)
        self.prev_done = np.zeros(n, bool)

    # ------------------------------------------------------------------ Gymnasium API
    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        n = self.num_envs
        check_options(options, ("reset_mask",))
        mask = np.ones(n, bool) if options is None or "reset_mask" not in options else options["reset_mask"]
        mask = np.asarray(mask)
        require(mask.shape == (n,) and mask.dtype == bool, "reset_mask", mask, f"a boolean array of shape ({n},)")
        seeds: list[int | None]
        if seed is None or isinstance(seed, (list, tuple)):
            seeds = list(seed) if seed is not None else [None] * n
            require(len(seeds) == n, "seed", seed, f"None, an int or a list of {n} seeds")
        else:
            super().reset(seed=seed)
            seeds = [int(seed) + i for i in range(n)]
        idx = np.flatnonzero(mask)
        for i in idx:
            self._reset_env(int(i), seeds[i])
        self.core.read(idx, fill=True)
        self.prev_done[idx] = False
        self._unreset = any(rng is None for rng in self._rngs)
        return self.core.obs.copy(), self._info(np.zeros(n, bool))

    def step(
        self, actions: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], Array, NDArray[np.bool_], NDArray[np.bool_], dict[str, Any]]:
        n = self.num_envs
        a = real_array("actions", actions, (n, 1))[:, 0]
        if self._unreset:
            never = [i for i, rng in enumerate(self._rngs) if rng is None]
            raise ResetNeeded(f"step() was called before reset() of sub-environments {never}: call reset() first")
        done = self.prev_done
        active = ~done
        reward, blown, energy = self.core.step(a, active)
        self._steps += active
        terminated = blown & active
        truncated = (self._steps >= self.max_episode_steps) & active

        idx = np.flatnonzero(done)  # next-step autoreset
        for i in idx:
            self._reset_env(int(i), None)
        self.core.read(idx, fill=True)
        reward[idx] = 0.0
        self.prev_done = terminated | truncated
        info = self._info(terminated, energy if idx.size == 0 else None)  # energy after the resets
        return self.core.obs.copy(), reward, terminated, truncated, info

    # ------------------------------------------------------------------ helpers
    def _reset_env(self, i: int, seed: int | None) -> None:
        """Sub-environment ``i`` as ``RopeSwayEnv.reset``: a new generator if seeded, then the core's episode."""
        rng = self._rngs[i]
        if seed is not None or rng is None:
            rng, _ = seeding.np_random(seed)
            self._rngs[i] = rng
        self.core.reset_env(i, rng)
        self._steps[i] = 0

    def _info(self, blowup: NDArray[np.bool_], energy: Array | None = None) -> dict[str, Any]:
        info = self.core.info(blowup, energy)
        mask = np.ones(self.num_envs, bool)
        return info | {f"_{k}": mask for k in list(info)}
