"""Trained Stable-Baselines3 agents as policies, behind the same ``predict`` as the reference policies.

A run directory written by ``train.py`` (or a shipped agent in ``agents/<algo>/<env id>/``) holds
``model.zip``, ``vecnormalize.pkl`` (the observation statistics, if the run normalised observations) and
``config.yml`` (the resolved configuration). :func:`load_agent` returns an :class:`SB3Agent` that takes the
env's raw observations, so one evaluation loop serves learned and reference policies alike.

This module imports Stable-Baselines3 (``pip install "ropesway_gym[rl]"``); ``import ropesway_gym`` does not
import it.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray
from stable_baselines3 import A2C, PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecNormalize

#: The algorithms by name: SB3's A2C, PPO, SAC and TD3, and sb3-contrib's TQC and RecurrentPPO when it is installed
#: (``pip install "ropesway_gym[contrib]"``; :func:`algo_class` says so when it is not).
ALGOS: dict[str, type[BaseAlgorithm]] = {"a2c": A2C, "ppo": PPO, "sac": SAC, "td3": TD3}
#: The names of sb3-contrib's algorithms, known whether it is installed or not.
CONTRIB = ("recurrentppo", "tqc")
try:
    from sb3_contrib import TQC, RecurrentPPO

    ALGOS.update({"recurrentppo": RecurrentPPO, "tqc": TQC})
except ImportError:  # the optional extra is not installed
    pass
#: Every algorithm name the tools accept.
ALGO_NAMES = tuple(sorted({*ALGOS, *CONTRIB}))


def algo_class(name: str) -> type[BaseAlgorithm]:
    """The algorithm ``name`` (one of :data:`ALGO_NAMES`); a ``ValueError`` naming what is allowed, or the extra to
    install for sb3-contrib's."""
    if name in ALGOS:
        return ALGOS[name]
    if name in CONTRIB:
        raise ValueError(f'algo={name!r} needs sb3-contrib: pip install "ropesway_gym[contrib]"')
    raise ValueError(f"algo={name!r} is not allowed: algo must be one of {list(ALGO_NAMES)}")


class SB3Agent:
    """An SB3 model with the observation normalisation it was trained with.

    Args:
        model: the trained algorithm.
        normalizer: the run's ``VecNormalize`` (only its observation statistics are used), or None.
        name: label for tables.
    """

    def __init__(self, model: BaseAlgorithm, normalizer: VecNormalize | None = None, name: str = "agent") -> None:
        self.model = model
        self.normalizer = normalizer
        self.name = name

    def normalize(self, observation: NDArray[Any]) -> NDArray[np.float32]:
        obs = np.asarray(observation, dtype=np.float32)
        if self.normalizer is None or not self.normalizer.norm_obs:
            return obs
        return np.asarray(self.normalizer.normalize_obs(obs), dtype=np.float32)

    def predict(
        self,
        observation: NDArray[Any],
        state: tuple[NDArray[Any], ...] | None = None,
        episode_start: NDArray[Any] | None = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[Any], tuple[NDArray[Any], ...] | None]:
        return self.model.predict(self.normalize(observation), state, episode_start, deterministic)


def load_agent(
    path: str | Path, algo: str | None = None, model_file: str = "model.zip", device: str = "cpu"
) -> SB3Agent:
    """Load a run directory (``config.yml``, ``model_file``, optional ``vecnormalize.pkl``), or a bare SB3
    ``.zip`` (then ``algo`` is required; a ``vecnormalize.pkl`` beside it is used if present)."""
    p = Path(path)
    if p.is_dir():
        config_file = p / "config.yml"
        if not config_file.exists():
            raise ValueError(f"path={str(p)!r} is not allowed: a run directory must contain config.yml")
        algo = str(yaml.safe_load(config_file.read_text())["algo"])
        zip_file = p / model_file
        norm_file = p / model_file.replace("model.zip", "vecnormalize.pkl")
    elif p.suffix == ".zip" and p.exists():
        if algo is None:
            raise ValueError(f"algo=None is not allowed for a bare model file ({p}): give one of {list(ALGO_NAMES)}")
        zip_file, norm_file = p, p.with_name("vecnormalize.pkl")
    else:
        raise ValueError(f"path={str(p)!r} is not allowed: path must be a run directory or an existing .zip file")
    cls = algo_class(algo)
    if not zip_file.exists():
        raise ValueError(f"model_file={model_file!r} is not allowed: {zip_file} does not exist")
    model = cls.load(zip_file, device=device)
    normalizer = None
    if norm_file.exists():
        with norm_file.open("rb") as f:
            normalizer = pickle.load(f)  # a VecNormalize without its venv: only its statistics are used
    return SB3Agent(model, normalizer, name=algo.upper())
