"""Offline-RL datasets of the classical laws (issue 30, item 5): Minari datasets (the Farama Foundation's format,
``pip install "ropesway_gym[offline]"``) of the reference policies' episodes on the decay and wind training
families with the observer's estimates, the observation the learned agents use.

``ropesway datasets [--families decay_estimate wind_estimate] [--policies ...] [--episodes N] [--quick]`` writes
one dataset per family and policy, with the id ``ropesway/<family>/<policy>-v0`` (for example
``ropesway/decay-estimate/negative-stiffness-v0``), into Minari's local store (``MINARI_DATASETS_PATH``, else
``~/.minari/datasets``). Each records every episode's observations, actions, rewards, terminations and
truncations, the env's spec (so ``minari.load_dataset(id).recover_environment()`` makes the same env, after
``import ropesway_gym``), the episodes' seeds, and the policy. The policies (:data:`POLICIES`):

- ``negative_stiffness``, ``clipped_lqr``, ``control_1_t``: the semi-active laws of
  :mod:`ropesway_gym.control.policies` with their defaults;
- ``best_passive``: the constant damper the benchmark of record tuned on the task's validation seeds
  (``baselines/results/leaderboard.json``'s ``c_passive``; :data:`BEST_PASSIVE` where it is missing);
- ``random``: uniform random actions (a seeded generator).

Episode ``i`` of a dataset starts from seed ``first_seed + i`` (:data:`FIRST_SEED`: disjoint from training, which
starts at 0, validation at 10 000 and the benchmark's tests at 1 000 000).
"""

from __future__ import annotations

import functools
import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ropesway_gym._checks import require
from ropesway_gym._paths import RESULTS

#: Families (``ropesway_gym.evaluation.tasks.FAMILIES``) a dataset is made on, and the benchmark task whose tuned
#: passive damper is the ``best_passive`` policy there.
FAMILY_TASK = {"decay_estimate": "decay_1m", "wind_estimate": "wind_1200s"}
POLICIES = ("negative_stiffness", "clipped_lqr", "control_1_t", "best_passive", "random")
#: ``best_passive`` without a leaderboard: the benchmark's tuned damper on both tasks (N s/m, Dec 2026).
BEST_PASSIVE = 8659.6
FIRST_SEED = 500_000
LEADERBOARD = RESULTS / "leaderboard.json"


def dataset_id(family: str, policy: str) -> str:
    """``ropesway/<family>/<policy>-v0`` with dashes: Minari's ``namespace/env_name/dataset_name-vN``."""
    return f"ropesway/{family.replace('_', '-')}/{policy.replace('_', '-')}-v0"


def best_passive(family: str) -> float:
    """The benchmark's tuned passive damping of ``family``'s task, from the leaderboard if it is there."""
    try:
        return float(json.loads(LEADERBOARD.read_text())["tasks"][FAMILY_TASK[family]]["c_passive"])
    except (OSError, KeyError, ValueError):
        return BEST_PASSIVE


class _Random:
    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> Any:
        return self.rng.uniform(-1.0, 1.0, (len(obs), 1)).astype(np.float32), None


def make_policy(policy: str, env: Any, family: str, seed: int) -> Any:
    """The policy ``policy`` of :data:`POLICIES` for ``env`` (a RopeSway env)."""
    from ropesway_gym.control.policies import make_reference

    require(policy in POLICIES, "policy", policy, f"one of {list(POLICIES)}")
    if policy == "random":
        return _Random(seed)
    if policy == "best_passive":
        return make_reference("constant", env, damping=best_passive(family))
    return make_reference(policy, env)


def create(
    family: str, policy: str, episodes: int, first_seed: int = FIRST_SEED, steps: int | None = None,
    say: Callable[[str], None] | None = None,
) -> Any:  # fmt: skip
    """Roll out ``policy`` for ``episodes`` episodes of ``family`` (``steps`` decisions each; None: the family's
    length) through Minari's ``DataCollector`` and write the dataset :func:`dataset_id` (replacing one of that id).
    Returns the ``MinariDataset``."""
    import gymnasium as gym
    import minari

    import ropesway_gym  # noqa: F401  (registers the ids)
    from ropesway_gym.evaluation.tasks import FAMILIES

    say = say or functools.partial(print, flush=True)
    require(family in FAMILY_TASK, "family", family, f"one of {list(FAMILY_TASK)}")
    require(isinstance(episodes, int) and episodes >= 1, "episodes", episodes, "an integer >= 1")
    gym_id = FAMILIES[family].gym_id
    env = gym.make(gym_id) if steps is None else gym.make(gym_id, max_episode_steps=steps)
    name = dataset_id(family, policy)
    if name in minari.list_local_datasets():
        minari.delete_dataset(name)
    collector = minari.DataCollector(env)
    pol = make_policy(policy, env, family, first_seed)
    t0, returns = time.perf_counter(), []
    for i in range(episodes):
        obs, _ = collector.reset(seed=first_seed + i)
        state, start, total, done = None, np.ones(1, bool), 0.0, False
        while not done:
            action, state = pol.predict(obs[None], state=state, episode_start=start, deterministic=True)
            obs, reward, terminated, truncated, _ = collector.step(np.asarray(action, np.float32).reshape(1))
            total, start, done = total + float(reward), np.zeros(1, bool), bool(terminated or truncated)
        returns.append(total)
    dataset = collector.create_dataset(
        dataset_id=name,
        algorithm_name=policy,
        author="ropesway_gym",
        code_permalink="ropesway_gym.experiments.datasets",
        description=(f"{episodes} episodes of the {policy} reference on {gym_id} ({FAMILIES[family].description}), "
                     f"seeds {first_seed}-{first_seed + episodes - 1}; made by `ropesway datasets`."),
    )  # fmt: skip
    collector.close()
    say(f"{name}: {episodes} episodes, {dataset.total_steps:,} steps, mean return {np.mean(returns):.1f}; "
        f"{time.perf_counter() - t0:.0f} s")  # fmt: skip
    return dataset


def run(families: Sequence[str] = tuple(FAMILY_TASK), policies: Sequence[str] = POLICIES, episodes: int = 20,
        quick: bool = False, say: Callable[[str], None] | None = None) -> list[str]:  # fmt: skip
    """:func:`create` for every family and policy; ``quick``: 2 episodes of 200 decisions. Returns the ids."""
    ids = []
    for family in families:
        for policy in policies:
            create(family, policy, 2 if quick else episodes, steps=200 if quick else None, say=say)
            ids.append(dataset_id(family, policy))
    return ids


def arrays(dataset: Any) -> tuple[np.ndarray, np.ndarray]:
    """All of a dataset's (observation, action) pairs, the observation each action was taken at."""
    obs, act = [], []
    for ep in dataset.iterate_episodes():
        obs.append(np.asarray(ep.observations)[:-1])
        act.append(np.asarray(ep.actions).reshape(-1, 1))
    return np.concatenate(obs).astype(np.float32), np.concatenate(act).astype(np.float32)


def clone_from_dataset(name: str, out: Path, algo: str = "ppo", epochs: int = 30, seed: int = 0) -> Path:
    """Behaviour cloning from the dataset ``name`` alone (no DAgger: the offline setting) into ``algo``'s network
    of the dataset env's entry in ``agents/hyperparams`` (:func:`ropesway_gym.rl.imitation.fit`); writes ``out`` as a
    run folder (:func:`ropesway_gym.rl.imitation.write_run`) and returns it."""
    import minari

    from ropesway_gym.rl.imitation import env_config, fit, new_model, write_run

    dataset = minari.load_dataset(name)
    spec = dataset.spec.env_spec
    require(spec is not None, "name", name, "a dataset that records its env")
    assert spec is not None
    env_id = spec.id
    obs, actions = arrays(dataset)
    model, norm, hp = new_model(algo, env_id, env_config(env_id, {}), obs, seed)
    fit(model, np.asarray(norm.normalize_obs(obs), dtype=np.float32), np.clip(actions, -1, 1), epochs, seed=seed)
    write_run(Path(out), model, norm, algo, env_id, {}, hp, seed,
              {"dataset": name, "epochs": epochs, "states": len(obs)})  # fmt: skip
    return Path(out)
