"""Behaviour cloning and DAgger of the clipped negative-stiffness law into an SB3 policy (imports torch and SB3).

The question this answers (issue 30, "representation"): can the policy network and the observation the learned
agents use express the strongest classical law at all? The expert is the law on the env's own Kalman observer
(``EnvConfig(estimate=True)``: :class:`ropesway_gym.control.observer.ObserverFeatures`), which is exactly
:class:`ropesway_gym.control.policies.NegativeStiffnessPolicy` run on the observations the env gives, so its
label for a state is known wherever the learner drives the rope (DAgger; Ross, Gordon and Bagnell 2011).

- :func:`collect` rolls out the vector env with the learner's (or the law's) actions and records the
  observations and the law's action at each of them.
- :func:`fit` regresses the policy's action mean on the labels, through the clip the env applies: where the law
  says "off" (``a = -1``, the damper's lower bound) any mean at or below -1 is right, so the loss there is one-sided
  (:func:`clipped_loss`).
- :func:`clone` runs round 0 on the law's own states, then ``rounds`` DAgger rounds on the clone's, and writes a
  ``train.py``-style run folder (``config.yml``, ``model.zip``, ``vecnormalize.pkl``) that
  :func:`ropesway_gym.rl.agents.load_agent`, ``ropesway bench --agent`` and ``train.py --init-from`` read.

Observations go to the network normalised as the agents' ``VecNormalize`` does (``normalize: true``): mean and
variance of the round-0 observations, clipped at 10 standard deviations, then fixed.
"""

from __future__ import annotations

import functools
import pickle
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from numpy.typing import NDArray
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecNormalize

from ropesway_gym._checks import require
from ropesway_gym.config import EnvConfig
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.rl.agents import SB3Agent, algo_class, make_kwargs
from ropesway_gym.rl.training import algo_kwargs, load_hyperparams
from ropesway_gym.rl.vec_env import SB3VecEnvAdapter

Array = NDArray[np.float64]


def law_action(env: RopeSwayVectorEnv) -> NDArray[np.float32]:
    """The clipped negative-stiffness law's normalised action (n_envs, 1) for the env's current state: the law on
    the env's observer predicted over the delay, mapped as a policy's action (float32), as the residual env's
    base action (``residual=True``) is computed."""
    core = env.core
    require(core.features is not None and not core.config.residual, "config", "estimate/residual",
            "estimate=True and residual=False (the law's label needs the env's observer)")  # fmt: skip
    assert core.features is not None
    U = core.features.negative_stiffness(core.config.c_max)
    return np.asarray(core.mapping.to_action(U), dtype=np.float32).reshape(-1, 1)


@dataclass
class Dataset:
    """Observations (N, obs_dim) float32 and the law's actions (N, 1) float32 at them, by round."""

    obs: list[NDArray[np.float32]] = field(default_factory=list)
    labels: list[NDArray[np.float32]] = field(default_factory=list)

    def add(self, obs: NDArray[np.float32], labels: NDArray[np.float32]) -> None:
        self.obs.append(obs)
        self.labels.append(labels)

    def arrays(self) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        return np.concatenate(self.obs), np.concatenate(self.labels)


def collect(
    config: EnvConfig,
    steps: int,
    n_envs: int,
    seed: int,
    act: Callable[[NDArray[np.float32]], NDArray[Any]] | None = None,
) -> tuple[NDArray[np.float32], NDArray[np.float32], float]:
    """``n_envs`` ropes of ``config`` for ``steps`` decisions each (episodes of ``steps`` decisions, seeded from
    ``seed``), driven by ``act`` (observations -> actions; None: the law itself). Returns the observations, the
    law's action at each, and the mean reward per decision of the rollout."""
    require(steps >= 1 and n_envs >= 1, "steps/n_envs", (steps, n_envs), "integers >= 1")
    env = RopeSwayVectorEnv(n_envs, steps, config=config)
    obs, _ = env.reset(seed=[seed + i for i in range(n_envs)])
    O = np.zeros((steps, n_envs, obs.shape[1]), np.float32)
    L = np.zeros((steps, n_envs, 1), np.float32)
    total = 0.0
    for t in range(steps):
        label = law_action(env)
        O[t], L[t] = obs, label
        a = label if act is None else np.asarray(act(obs), np.float32).reshape(n_envs, 1)
        obs, reward, terminated, truncated, _ = env.step(a)
        total += float(np.mean(reward))
        require(not terminated.any(), "rollout", "blow-up", "no numerical blow-up while collecting")
    env.close()
    return O.reshape(-1, O.shape[2]), L.reshape(-1, 1), total / steps


def clipped_loss(mean: torch.Tensor, label: torch.Tensor) -> torch.Tensor:
    """Squared error of the action mean against the label through the env's clip to [-1, 1]: one-sided where the
    label is a bound (a mean beyond the bound acts as the bound)."""
    low, high = label <= -1.0, label >= 1.0
    err = mean - label
    err = torch.where(low, torch.clamp(err, min=0.0), err)
    err = torch.where(high, torch.clamp(err, max=0.0), err)
    return (err**2).mean()


def action_mean(model: BaseAlgorithm, obs: torch.Tensor) -> torch.Tensor:
    """The policy's deterministic action before the env's clip (PPO's Gaussian mean; SAC/TQC's squashed mean)."""
    policy: Any = model.policy
    if hasattr(policy, "get_distribution"):  # on-policy: Gaussian over the action, clipped by the env
        return policy.get_distribution(obs).distribution.mean
    return policy.actor(obs, deterministic=True)  # off-policy: tanh-squashed, in [-1, 1] already


def fit(
    model: BaseAlgorithm,
    obs: NDArray[np.float32],
    labels: NDArray[np.float32],
    epochs: int,
    batch_size: int = 1024,
    lr: float = 1e-3,
    seed: int = 0,
) -> list[float]:
    """Regress the policy's action mean on ``labels`` at the (normalised) ``obs``: Adam over the actor's
    parameters, ``epochs`` passes in shuffled batches. Returns the mean loss of each epoch."""
    policy: Any = model.policy
    params = [p for n, p in policy.named_parameters() if "value" not in n and "critic" not in n and "log_std" not in n]
    opt = torch.optim.Adam(params, lr=lr)
    X, Y = torch.as_tensor(obs), torch.as_tensor(labels)
    g = torch.Generator().manual_seed(seed)
    losses = []
    policy.set_training_mode(True)
    for _ in range(epochs):
        order = torch.randperm(len(X), generator=g)
        total = 0.0
        for i in range(0, len(X), batch_size):
            idx = order[i : i + batch_size]
            loss = clipped_loss(action_mean(model, X[idx]), Y[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
        losses.append(total / len(X))
    policy.set_training_mode(False)
    return losses


def fitted_normalizer(venv: SB3VecEnvAdapter, obs: NDArray[np.float32]) -> VecNormalize:
    """A ``VecNormalize`` (observations only, SB3's default clip) whose statistics are those of ``obs``."""
    norm = VecNormalize(venv, training=False, norm_obs=True, norm_reward=False)
    rms = RunningMeanStd(shape=obs.shape[1:])
    rms.update(obs.astype(np.float64))
    norm.obs_rms = rms  # type: ignore[assignment]
    return norm


def env_config(env_id: str, env_kwargs: dict[str, Any]) -> EnvConfig:
    """The configuration of ``env_id`` with ``env_kwargs`` over its registered ones (its episode length apart)."""
    kwargs = make_kwargs(env_id, env_kwargs)
    kwargs.pop("max_episode_steps", None)
    return EnvConfig(**kwargs)


def new_model(
    algo: str, env_id: str, config: EnvConfig, obs: NDArray[np.float32], seed: int
) -> tuple[BaseAlgorithm, VecNormalize, dict[str, Any]]:
    """An untrained ``algo`` model with the hyperparameters of ``env_id``'s entry in ``agents/hyperparams`` (the
    learned agents' network), on an env of ``config``, its observations normalised with the statistics of ``obs``
    (:func:`fitted_normalizer`); and those hyperparameters."""
    hp = load_hyperparams(algo, env_id, {})
    torch.manual_seed(seed)
    norm = fitted_normalizer(SB3VecEnvAdapter(RopeSwayVectorEnv(1, 10, config=config)), obs)
    kw = {k: v for k, v in algo_kwargs(hp).items() if k != "policy"}
    return algo_class(algo)(hp.get("policy", "MlpPolicy"), norm, seed=seed, device="cpu", **kw), norm, hp


@dataclass
class CloneResult:
    """What :func:`clone` did: per round, its rollout's mean reward per decision (round 0: the law's), the
    training loss of its last epoch, and its wall time in s; and the run folder written."""

    path: Path
    rollout_reward: list[float]
    loss: list[float]
    wall: list[float]


def clone(
    out: Path,
    env_id: str = "RopeSway-DecayEstimate-v0",
    algo: str = "ppo",
    rounds: int = 3,
    steps: int = 2000,
    n_envs: int = 64,
    epochs: int = 30,
    seed: int = 0,
    env_kwargs: dict[str, Any] | None = None,
    say: Callable[[str], None] | None = None,
    after_round: Callable[[int, Path, dict[str, Any]], None] | None = None,
) -> CloneResult:
    """Clone the law into ``algo``'s policy with the hyperparameters of ``env_id``'s entry in
    ``agents/hyperparams/<algo>.yml`` (its network and observation), on ``env_id``'s training episodes: round 0 on
    the law's states, then ``rounds`` DAgger rounds on the clone's (each ``n_envs`` x ``steps`` decisions, seeds
    ``seed + 1000 r``), the dataset aggregated, ``epochs`` passes after each round. Writes ``out`` as a run folder
    after every round, then calls ``after_round(round, out, {"states", "loss", "reward"})`` (e.g. to score it)."""
    require(rounds >= 0, "rounds", rounds, "an integer >= 0")
    say = say or functools.partial(print, flush=True)
    config = env_config(env_id, env_kwargs or {})
    data = Dataset()
    result = CloneResult(Path(out), [], [], [])
    norm: VecNormalize | None = None
    model: BaseAlgorithm | None = None
    agent: SB3Agent | None = None
    hp: dict[str, Any] = {}
    for r in range(rounds + 1):
        t0 = time.perf_counter()
        act = None if agent is None else _acting(agent)
        obs, labels, reward = collect(config, steps, n_envs, seed + 1000 * r, act)
        if model is None:
            model, norm, hp = new_model(algo, env_id, config, obs, seed)
            agent = SB3Agent(model, norm, name=f"BC {algo}")
        assert norm is not None
        data.add(obs, labels)
        X, Y = data.arrays()
        assert model is not None
        losses = fit(model, np.asarray(norm.normalize_obs(X), dtype=np.float32), Y, epochs, seed=seed + r)
        result.rollout_reward.append(reward)
        result.loss.append(losses[-1])
        result.wall.append(time.perf_counter() - t0)
        who = "the law" if r == 0 else "the clone"
        say(f"round {r}: {len(obs):,} states of {who} (reward {reward:.4f} per decision), {len(X):,} in all; "
            f"loss {losses[0]:.4g} -> {losses[-1]:.4g}; {result.wall[-1]:.0f} s")  # fmt: skip
        write_run(Path(out), model, norm, algo, env_id, env_kwargs or {}, hp, seed,
                  {"rounds": r, "steps": steps, "n_envs": n_envs, "epochs": epochs})  # fmt: skip
        if after_round is not None:
            after_round(r, Path(out), {"states": len(X), "loss": losses[-1], "reward": reward})
    return result


def _acting(agent: SB3Agent) -> Callable[[NDArray[np.float32]], NDArray[Any]]:
    return lambda obs: agent.predict(obs, deterministic=True)[0]


def write_run(
    out: Path,
    model: BaseAlgorithm,
    norm: VecNormalize,
    algo: str,
    env_id: str,
    env_kwargs: dict[str, Any],
    hp: dict[str, Any],
    seed: int,
    cloning: dict[str, Any],
) -> None:
    """``out`` as a ``train.py`` run folder: ``config.yml`` (with ``cloning``, how it was made), ``model.zip``,
    ``vecnormalize.pkl``."""
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "model.zip")
    with (out / "vecnormalize.pkl").open("wb") as f:
        pickle.dump(norm, f)
    expert = cloning.get("dataset", "negative_stiffness")
    config = {"algo": algo, "env": env_id, "env_kwargs": env_kwargs, "seed": seed, "n_timesteps": 0,
              "hyperparams": hp, "cloning": {"expert": expert, **cloning}}  # fmt: skip
    (out / "config.yml").write_text(yaml.safe_dump(config, sort_keys=False))
