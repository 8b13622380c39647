"""Episodes of a policy on the native vector env, recorded step by step: the one rollout every script uses.

:func:`rollout` runs one episode per seed, all stepped together in a
:class:`~ropesway_gym.envs.rope_sway_vector.RopeSwayVectorEnv` (sub-env ``i`` reset with ``seeds[i]``, so episode
``i`` is the one ``RopeSwayEnv`` gives after ``reset(seed=seeds[i])``), with deterministic actions. It records
chosen ``info`` entries and the reward at every decision, and which decisions belong to each episode: an episode
ends at its termination (a numerical blow-up) or truncation, and what the vector env's autoreset starts after it
never reaches the traces. The policy is anything with Stable-Baselines3's ``predict``: its ``state`` goes back
in at the next step and ``episode_start`` is True on the first one
(:class:`ropesway_gym.control.policies.ReferencePolicy`
documents the hook for a policy with memory). No Stable-Baselines3 here.

>>> from ropesway_gym.config import EnvConfig
>>> from ropesway_gym.control.policies import make_reference
>>> config = EnvConfig(scenario="free_vibration")
>>> r = rollout(make_reference("zero", config), config, seeds=[0, 1], steps=5, keys=("sway_mid",))
>>> r.traces["sway_mid"].shape, bool(r.alive.all()), r.lengths.tolist()
((5, 2), True, [5, 5])
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ropesway_gym._checks import is_int, require
from ropesway_gym.config import EnvConfig, plant_model
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.evaluation.metrics import equivalent_damping, steady_amplitude, steady_rms
from ropesway_gym.evaluation.tasks import Task

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Rollout:
    """What :func:`rollout` recorded; arrays are per decision (first axis, ``steps`` long) and per episode.

    Attributes:
        seeds: the episodes' seeds, one per episode (second axis).
        traces: ``"reward"`` and each chosen info key, as ``(steps, n_episodes, ...)`` arrays: the value after
            each decision, NaN (False for flags) where the decision is not part of the episode.
        initial: each chosen info key at the reset, ``(n_episodes, ...)``.
        alive: ``(steps, n_episodes)``, True for the decisions of each episode (the last one included).
        terminated: ``(n_episodes,)``, True for an episode that ended in a termination (a numerical blow-up).
    """

    seeds: tuple[int, ...]
    traces: dict[str, NDArray[Any]]
    initial: dict[str, NDArray[Any]]
    alive: NDArray[np.bool_]
    terminated: NDArray[np.bool_]

    @property
    def lengths(self) -> NDArray[np.int64]:
        """Decisions in each episode."""
        return self.alive.sum(axis=0)

    def rms(self, key: str = "sway_mid") -> NDArray[np.float64]:
        """Per episode, the root mean square of ``traces[key]`` over its decisions (the RMS sway, m, by default)."""
        return np.sqrt(self.total(key, power=2) / self.lengths)

    def total(self, key: str, power: int = 1, dtype: Any = np.float64) -> NDArray[Any]:
        """Sum of ``traces[key] ** power`` over each episode's decisions, added in order (one after the other,
        in ``dtype``) as an episode loop adds them: the return for ``key="reward"``."""
        v = self.traces[key] ** power if power != 1 else self.traces[key]
        x = np.where(self.alive.reshape(self.alive.shape + (1,) * (v.ndim - 2)), v, 0).astype(dtype)
        return np.add.accumulate(x, axis=0, dtype=dtype)[-1] if len(x) else np.zeros(x.shape[1:], dtype)


def config_and_steps(env_kwargs: dict[str, Any]) -> tuple[EnvConfig, int | None]:
    """A run's env keyword arguments (``EnvConfig``'s fields, and ``max_episode_steps`` of the vector env) as the
    configuration and the episode length (None if not given) that :func:`rollout` takes."""
    kwargs = dict(env_kwargs)
    steps = kwargs.pop("max_episode_steps", None)
    return EnvConfig(**kwargs), steps


def rollout(
    policy: Any, config: EnvConfig, seeds: Sequence[int], steps: int | None = None, keys: Sequence[str] = ()
) -> Rollout:
    """One deterministic episode of ``policy`` per seed on ``config``, ``steps`` decisions long (None: the vector
    env's default episode, 2000), all stepped together; records the reward and the info entries ``keys``
    (those of ``RopeSwayVectorEnv``: ``sway_mid``, ``damping``, ``q``, ...) after every decision."""
    require(isinstance(config, EnvConfig), "config", config, "an EnvConfig")
    require(
        len(seeds) > 0 and all(is_int(s, 0) for s in seeds), "seeds", seeds, "a non-empty sequence of integers >= 0"
    )
    require(steps is None or is_int(steps, 1), "steps", steps, "None or an integer >= 1")
    n = len(seeds)
    env = RopeSwayVectorEnv(n, config=config) if steps is None else RopeSwayVectorEnv(n, steps, config=config)
    T = env.max_episode_steps
    obs, info = env.reset(seed=[int(s) for s in seeds])
    unknown = [k for k in keys if k not in info or k.startswith("_")]
    require(not unknown, "keys", keys, f"info keys of RopeSwayVectorEnv, {sorted(k for k in info if k[0] != '_')}")
    initial = {k: np.array(info[k]) for k in keys}
    traces = {
        k: np.zeros((T, *np.shape(v)), bool if np.asarray(v).dtype == bool else np.float64)
        for k, v in [("reward", np.zeros(n)), *initial.items()]
    }
    alive = np.zeros((T, n), bool)
    running = np.ones(n, bool)
    ended = np.zeros(n, bool)  # the envs whose episode ended at the last step: autoreset by the next one
    episode_start = np.ones(n, bool)
    terminated_any = np.zeros(n, bool)
    state = None
    for t in range(T):
        action, state = policy.predict(obs, state=state, episode_start=episode_start, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        episode_start, ended = ended, terminated | truncated  # an autoreset env now shows a first observation
        alive[t] = running
        traces["reward"][t] = reward
        for k in keys:
            traces[k][t] = info[k]
        terminated_any |= terminated & running
        running &= ~ended
        if not running.any():
            break
    env.close()
    for v in traces.values():  # nothing of an autoreset episode, nor of steps never taken
        v[~alive] = False if v.dtype == bool else np.nan
    return Rollout(tuple(int(s) for s in seeds), traces, initial, alive, terminated_any)


@dataclass(frozen=True)
class TaskScores:
    """A policy's episodes of a task, scored by the task's metric (:func:`score_task`).

    Attributes:
        values: per episode, ``zeta_eq`` (free decay), the steady amplitude in m (harmonic forcing) or the steady RMS
            sway in m (random forcing).
        extra: per episode, the 95% interval ``[low, high]`` of ``zeta_eq``, ``[drift]`` of the amplitude, or ``[]``.
        mean_damping: per episode, the mean applied damping coefficient, N s/m.
        terminated: per episode, True if it ended in a numerical blow-up.
    """

    values: NDArray[np.float64]
    extra: list[list[float]]
    mean_damping: NDArray[np.float64]
    terminated: NDArray[np.bool_]


def score_task(task: Task, policy: Any, seeds: Sequence[int], config: EnvConfig | None = None) -> TaskScores:
    """One deterministic episode of ``policy`` per seed on ``task`` (or on ``config``, the task's with changes,
    for as many decisions as the task), each scored by the task's metric: a free decay by ``zeta_eq`` of
    ``info["q"][:, 0]`` over the task's window (:func:`ropesway_gym.evaluation.metrics.equivalent_damping`, at the
    plant's
    first natural frequency), a harmonically forced task by the mid-rope sway's amplitude over the window
    (:func:`ropesway_gym.evaluation.metrics.steady_amplitude`), a randomly forced one by its RMS there
    (:func:`ropesway_gym.evaluation.metrics.steady_rms`)."""
    cfg = task.config if config is None else config
    run = rollout(policy, cfg, list(seeds), task.steps, keys=("q", "sway_mid", "damping"))
    t = cfg.decision_period * np.arange(1, task.steps + 1)
    w1 = 2 * np.pi * float(plant_model(cfg).natural_frequencies[0])
    values, extra = [], []
    for i in range(len(seeds)):
        if task.metric == "zeta_eq":
            f = equivalent_damping(t, run.traces["q"][:, i, 0], w1, task.window)
            values.append(f.zeta_eq)
            extra.append([f.low, f.high])
        elif task.metric == "steady_rms":
            values.append(steady_rms(t, run.traces["sway_mid"][:, i], task.window))
            extra.append([])
        else:
            a = steady_amplitude(t, run.traces["sway_mid"][:, i], task.window)
            values.append(a.amplitude)
            extra.append([a.drift])
    damping = np.nanmean(run.traces["damping"], axis=0)
    return TaskScores(np.array(values, float), extra, damping, run.terminated.copy())


def sway_scores(
    policy: Any, config: EnvConfig, seeds: Sequence[int], steps: int | None = None
) -> dict[str, NDArray[np.float64]]:
    """One deterministic episode of ``policy`` per seed on ``config`` (:func:`rollout`), scored over its whole
    length: per episode ``"rms"``, the RMS mid-rope sway (m, :meth:`Rollout.rms`), ``"peak"``, its largest magnitude
    (m), ``"damping"``, the mean damping applied (N s/m), and ``"blowups"``, 1 for an episode that ended in a
    numerical blow-up (else 0)."""
    run = rollout(policy, config, list(seeds), steps, keys=("sway_mid", "damping"))
    return {
        "rms": run.rms("sway_mid"),
        "peak": np.nanmax(np.abs(run.traces["sway_mid"]), axis=0),
        "damping": np.nanmean(run.traces["damping"], axis=0),
        "blowups": run.terminated.astype(float),
    }
