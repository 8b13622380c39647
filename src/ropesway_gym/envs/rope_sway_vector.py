"""``RopeSway-v0`` as a native Gymnasium vector environment: many ropes stepped together in arrays."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from ropesway_gym._checks import is_int, real_array
from ropesway_gym._checks import require as _require
from ropesway_gym.actuator import BatchActuator
from ropesway_gym.envs.rope_sway import BLOWUP_ENERGY, RopeSwayEnv, _check_options
from ropesway_gym.plant import BatchPlant
from ropesway_gym.sensors import NoiseBuffer

Array = NDArray[np.float64]
Index = NDArray[np.intp]

#: Upper bound on the noise values buffered per environment (see :class:`ropesway_gym.sensors.NoiseBuffer`).
NOISE_BUFFER_VALUES = 1024
_NOW = np.zeros(1)  # time offset of info["f1"]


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

    def __init__(self, num_envs: int = 1, max_episode_steps: int = 2000, **kwargs: Any) -> None:
        _require(is_int(num_envs, 1), "num_envs", num_envs, "an integer >= 1")
        _require(is_int(max_episode_steps, 1), "max_episode_steps", max_episode_steps, "an integer >= 1")
        _require(kwargs.get("render_mode") is None, "render_mode", kwargs.get("render_mode"), "None (no rendering)")
        #: One RopeSwayEnv, for the validated arguments, the model, the spaces and the sensors.
        self.single = e = RopeSwayEnv(**kwargs)
        self.num_envs = n = int(num_envs)
        self.max_episode_steps = int(max_episode_steps)
        self.model, self.mapping, self.sensors, self.state_noise = e.model, e.mapping, e.sensors, e.state_noise
        self.frame_skip, self.n_history = e.frame_skip, e.n_history
        self.single_action_space = e.action_space
        self.single_observation_space = e.observation_space
        self.action_space = batch_space(e.action_space, n)
        self.observation_space = batch_space(e.observation_space, n)
        self.plant = BatchPlant(e.plant_model, e.plant.dt, e.plant.substeps, n)
        a = e.actuator
        self.actuator = BatchActuator(a.c_max, e.plant.dt, a.delay_steps, a.cutoff_hz, n)
        size = e._noise.size
        self._noise = NoiseBuffer(e._noise.kind, size, n, NOISE_BUFFER_VALUES // max(size, 1))
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._phi_mid = e._phi_mid  # rows in the sensed coordinates (RopeSwayEnv._sensed)
        self._phi_d = e._phi_d
        self._paper = e.plant_kind == "paper"
        self._history = np.zeros((n, self.n_history, self.sensors.n_sensors))
        self._obs = np.zeros((n, *np.shape(e.observation_space.sample())), np.float32)
        self._prev_action = np.full(n, -1.0)
        self._U_cmd = np.zeros(n)
        self._last_U = np.zeros(n)
        self._steps = np.zeros(n, np.int64)
        self._all = np.arange(n)
        self.prev_done = np.zeros(n, bool)
        self._never_reset = np.ones(n, bool)  # step needs every sub-environment reset once

    # ------------------------------------------------------------------ Gymnasium API
    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        n = self.num_envs
        _check_options(options, ("reset_mask",))
        mask = np.ones(n, bool) if options is None or "reset_mask" not in options else options["reset_mask"]
        mask = np.asarray(mask)
        _require(mask.shape == (n,) and mask.dtype == bool, "reset_mask", mask, f"a boolean array of shape ({n},)")
        seeds: list[int | None]
        if seed is None or isinstance(seed, (list, tuple)):
            seeds = list(seed) if seed is not None else [None] * n
            _require(len(seeds) == n, "seed", seed, f"None, an int or a list of {n} seeds")
        else:
            super().reset(seed=seed)
            seeds = [int(seed) + i for i in range(n)]
        idx = np.flatnonzero(mask)
        for i in idx:
            self._reset_env(int(i), seeds[i])
        self._read(idx, fill=True)
        self.prev_done[idx] = False
        self._never_reset[idx] = False
        return self._obs.copy(), self._info(np.zeros(n, bool))

    def step(
        self, actions: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], Array, NDArray[np.bool_], NDArray[np.bool_], dict[str, Any]]:
        n, e = self.num_envs, self.single
        if self._never_reset.any():
            never = np.flatnonzero(self._never_reset).tolist()
            raise ResetNeeded(f"step() was called before reset() of sub-environments {never}: call reset() first")
        a = real_array("actions", actions, (n, 1))
        a = np.clip(a, e._action_low, e._action_high)[:, 0]
        done = self.prev_done
        active = ~done
        if e.action_mode == "normalized":
            U_cmd, prev_action = self.mapping.to_damping(a), a
        else:
            U_cmd, prev_action = a, self.mapping.to_action(a)
        self._U_cmd = np.where(active, U_cmd, 0.0)
        self._prev_action = np.where(active, prev_action, self._prev_action)

        plant, z_before = self.plant, self.plant.z
        U_k = self.actuator.run(self._U_cmd, self.frame_skip)
        bad = plant.run(U_k)  # a blown-up sub-environment stops after the period where it became non-finite
        blown = bad >= 0
        U_sum = U_k.sum(axis=1)
        self._last_U = U_k[self._all, bad]  # the last period's, or that one's
        if blown.any():  # keep the last finite state, as the single env does
            plant.z = np.where(blown[:, None, None], z_before, plant.z)
        energy = plant.energy()
        blown |= energy > BLOWUP_ENERGY * self.model.energy_ref
        reward = np.where(
            blown,
            -BLOWUP_ENERGY - e.ctrl_cost_weight,
            -energy / self.model.energy_ref - e.ctrl_cost_weight * (U_sum / self.frame_skip) / self.mapping.c_max,
        )
        self._read(np.flatnonzero(active & ~blown))
        self._steps += active
        terminated = blown & active
        truncated = (self._steps >= self.max_episode_steps) & active

        idx = np.flatnonzero(done)  # next-step autoreset
        for i in idx:
            self._reset_env(int(i), None)
        self._read(idx, fill=True)
        reward[idx] = 0.0
        self.prev_done = terminated | truncated
        info = self._info(terminated, energy if idx.size == 0 else None)  # energy after the resets
        return self._obs.copy(), reward, terminated, truncated, info

    # ------------------------------------------------------------------ helpers
    def _reset_env(self, i: int, seed: int | None) -> None:
        """Sub-environment ``i`` as ``RopeSwayEnv.reset``: scenario from its generator, then the noise."""
        self._noise.sync(i)
        rng = self._rngs[i]
        if seed is not None or rng is None:
            rng, _ = seeding.np_random(seed)
            self._rngs[i] = rng
        episode = self.single.scenario.draw(self.model, rng)
        self.plant.reset(i, episode.q0, episode.q_dot0, episode.disturbance)
        self.actuator.reset(i)
        self._noise.attach(i, rng)
        self._prev_action[i] = -1.0
        self._U_cmd[i] = self._last_U[i] = 0.0
        self._steps[i] = 0

    def _read(self, idx: Index, fill: bool = False) -> None:
        """Read the sensors of sub-environments ``idx`` into their histories and form their observations."""
        if idx.size == 0:
            return
        u = self._noise.take(idx)
        sel = slice(None) if idx.size == self.num_envs else idx  # views, not copies, in the common case
        n_s = self.sensors.n_sensors
        z = self.plant.z[sel]
        q = z[:, 0] @ self.plant.to_q
        w = self.sensors.measure_batch(q if self._paper else z[:, 0], u[:, :n_s])
        h = self._history
        if fill:
            h[sel] = w[:, None, :]
        else:
            h[sel, :-1] = h[sel, 1:]  # numpy handles the overlap of the views
            h[sel, -1] = w
        e = self.single
        if e.observation_mode == "sway":
            body = np.clip(h[sel].reshape(idx.size, -1), -e.max_sway, e.max_sway)
        else:
            x = self.state_noise.measure_batch(np.concatenate([q, z[:, 1] @ self.plant.to_q], axis=1), u[:, n_s:])
            body = np.clip(x, -e._state_bound, e._state_bound)
        self._obs[sel, :-1] = body
        self._obs[sel, -1] = self._prev_action[sel]

    def _info(self, blowup: NDArray[np.bool_], energy: Array | None = None) -> dict[str, Any]:
        plant = self.plant
        q, q_dot = plant.q, plant.q_dot
        info: dict[str, Any] = {
            "t": plant.t.copy(),
            "q": q,
            "q_dot": q_dot,
            "sway_mid": q @ self._phi_mid if self._paper else plant.z[:, 0] @ self._phi_mid,
            "damper_velocity": q_dot @ self._phi_d if self._paper else plant.z[:, 1] @ self._phi_d,
            "damping": self._last_U.copy(),
            "damping_cmd": self._U_cmd.copy(),
            "energy": plant.energy() if energy is None else energy,
            "f1": plant.disturbances.grid(plant.t, 1, 0.0, _NOW)[:, 0, 0],
            "numerical_blowup": blowup,
        }
        mask = np.ones(self.num_envs, bool)
        return info | {f"_{k}": mask for k in list(info)}
