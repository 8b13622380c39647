"""Train a Stable-Baselines3 agent on RopeSway-v0 (or any registered env).

    ropesway train --algo sac [--env RopeSway-v0] [--task decay_1m] [--timesteps N] [--seed S]
                   [--env-kwargs k=v ...] [--hyperparams k=v ...] [--log-dir runs] [--resume]

(``python train.py ...`` at the repository's top is the same command.) ``--env`` may be any registered id, e.g. a
training family's (``RopeSway-DecayEstimate-v0``, ``ropesway list``), whose own entry in the yml then applies.

``--task`` trains on a named task of ``ropesway_gym.evaluation.tasks`` (the converged rope where the damper matters):
its
env kwargs and episode length go over the yml's ``env_kwargs``, and ``--env-kwargs`` over those.

Hyperparameters come from ``agents/hyperparams/<algo>.yml``, in rl-baselines3-zoo's schema (``rl_zoo3.train -conf``
reads the same files): the entry keyed by the env id, or ``default`` for an env with no entry (never merged at run
time, as in zoo), plus the keys only this script reads (:data:`ropesway_gym.rl.agents.PROJECT_KEYS`) from the file's
``ropesway_gym`` entry, keyed the same way. Read with a safe loader; ``policy_kwargs`` is a mapping, not a string
to evaluate. ``--env-kwargs`` and ``--hyperparams`` values are parsed as YAML scalars or flow collections
(``n_steps=256``, ``net_arch=[64,64]``), never evaluated.

A run directory ``<log-dir>/<algo>/<env>_s<seed>/`` receives ``config.yml`` (the resolved configuration),
``command.txt``, TensorBoard logs (``tb/``), checkpoint sets (``checkpoints/step_<N>/``: model, normalisation
statistics and, for off-policy algorithms, the replay buffer, with a ``manifest.json``), the evaluation history
(``evaluations.npz``, ``learning_curve.csv``, on a fixed-seed validation set, one printed line per validation),
``best_model.zip`` + ``best_vecnormalize.pkl`` (best validation score) and, at the end, ``model.zip`` +
``vecnormalize.pkl`` and ``train_time.txt``.

Every file is written under a temporary name and renamed into place, and a checkpoint set is a directory renamed
into place when all of its files are written, so a kill at any moment leaves only complete sets. ``--resume``
continues from the newest complete set that loads (it says which, and why it skipped any newer one); a finished
run resumes from its final set, so ``--resume`` with a larger ``--timesteps`` extends it and without one does
nothing. An interrupted run loses at most one checkpoint interval (none on Ctrl-C, which saves a set first).
A set whose manifest is not one (``{}``, ``[]``) is skipped like a truncated zip. ``--resume`` reads the run's own
``config.yml`` and refuses, naming it, when it is missing or not whole.

Training episodes: env ``i`` of a session that starts after ``done`` steps is seeded :func:`training_seed` ``(seed,
done) + i`` (:func:`seed_training_envs`), not SB3's ``seed + i``, with which runs of neighbouring ``--seed`` drew
nearly the same episodes and a resumed run those its first session began with (until Dec 2026: the five
``wind_clone_final`` runs' training returns, one per rollout, correlate at 0.90 between seeds, moving together with
the episodes drawn). The validation set is fixed (seeds 10,000+) and the same for every run.

One process trains into a run directory at a time: it holds the folder's lock (``.lock``, :class:`RunLock`) while it
runs, and a second one is refused with the holder's pid.
"""

from __future__ import annotations

import argparse
import csv
import inspect
import json
import math
import os
import re
import shlex
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # numpy's small products: no BLAS threads
import gymnasium as gym
import numpy as np
import torch
import yaml
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import (
    DummyVecEnv,
    SubprocVecEnv,
    VecEnv,
    VecMonitor,
    VecNormalize,
    sync_envs_normalization,
)

import ropesway_gym
from ropesway_gym._paths import REPO
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.evaluation.episodes import config_and_steps, rollout
from ropesway_gym.evaluation.tasks import TASKS, get_task
from ropesway_gym.rl.agents import (
    ALGO_NAMES,
    ALGOS,
    PROJECT_KEYS,
    SB3Agent,
    algo_class,
    canonical_algo,
    is_rope_env,
    make_kwargs,
)
from ropesway_gym.rl.vec_env import FrozenRunningMeanStd, SB3VecEnvAdapter

#: The repository (this file is ``src/ropesway_gym/rl/training.py`` in it): its ``agents/hyperparams``.
ROOT = REPO
HYPERPARAMS = ROOT / "agents" / "hyperparams"
#: The entry of a hyperparameter file that holds the keys only this script reads (zoo never reads it).
PROJECT_ENTRY = "ropesway_gym"
#: Validation episodes start from this seed; the benchmark's held-out episodes use seeds >= 1_000_000.
VALIDATION_SEED = 10_000
#: Training episodes' seeds lie in ``[TRAIN_SEED_BASE, TRAIN_SEED_BASE + 2^30 + n_envs)`` (:func:`training_seed`).
TRAIN_SEED_BASE = 2**31
#: Keys of a hyperparameter entry that configure the run rather than the algorithm's constructor.
RUN_KEYS = (
    "n_timesteps",
    "n_envs",
    "normalize",
    "env_kwargs",
    "vec_env",
    "eval_freq",
    "n_eval_episodes",
    "checkpoint_freq",
    "actor_hold",
    "policy",
    "noise_type",
    "noise_std",
)


class _Loader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that also reads ``1e6``, ``1e-2``, ``3E+4`` as floats: YAML 1.1 (PyYAML) wants a dot
    in the mantissa and a sign in the exponent, and reads those as strings."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:\d[\d_]*)?\.?\d*[eE][-+]?\d+$"), list("-+0123456789.")
)


def read_yaml(text: str) -> Any:
    """YAML with :class:`_Loader` (safe: no tags that construct objects)."""
    return yaml.load(text, Loader=_Loader)


def parse_kv(items: list[str], name: str) -> dict[str, Any]:
    """``key=value`` pairs; values are YAML scalars or flow collections (``1e6`` a float), never evaluated."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not re.fullmatch(r"[A-Za-z_]\w*", key):
            raise SystemExit(f"{name}={item!r} is not allowed: {name} entries must look like key=value")
        try:
            out[key] = read_yaml(value)
        except yaml.YAMLError as e:
            raise SystemExit(f"{name} {key}={value!r} is not allowed: not a YAML value ({e})") from None
    return out


def _refuse(key: str, value: Any, allowed: str) -> SystemExit:
    return SystemExit(f"{key}={value!r} is not allowed: {key} must be {allowed}")


def _number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _integer(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


#: Ranges of common algorithm parameters: key -> (test, what is allowed).
RANGES: dict[str, tuple[Any, str]] = {
    "gamma": (lambda x: 0 < x <= 1, "in (0, 1]"),
    "gae_lambda": (lambda x: 0 <= x <= 1, "in [0, 1]"),
    "tau": (lambda x: 0 < x <= 1, "in (0, 1]"),
    "learning_rate": (lambda x: x > 0, "> 0 (or lin_<value>)"),
    "clip_range": (lambda x: x > 0, "> 0 (or lin_<value>)"),
    "ent_coef": (lambda x: x >= 0, ">= 0"),
    "vf_coef": (lambda x: x >= 0, ">= 0"),
    "max_grad_norm": (lambda x: x > 0, "> 0"),
    "n_steps": (lambda x: x >= 1, "an integer >= 1"),
    "batch_size": (lambda x: x >= 1, "an integer >= 1"),
    "n_epochs": (lambda x: x >= 1, "an integer >= 1"),
    "buffer_size": (lambda x: x >= 1, "an integer >= 1"),
    "learning_starts": (lambda x: x >= 0, "an integer >= 0"),
    "gradient_steps": (lambda x: x >= 1 or x == -1, "an integer >= 1, or -1"),
}
#: Overrides that belong in ``policy_kwargs`` (the policy's, not the algorithm's).
POLICY_KEYS = ("net_arch", "log_std_init", "lstm_hidden_size", "n_quantiles")
#: Parameters that take zoo's ``lin_<value>`` schedule.
SCHEDULES = ("learning_rate", "clip_range", "clip_range_vf")


def check_run_keys(hp: dict[str, Any]) -> None:
    """The run keys of a hyperparameter entry (see ``RUN_KEYS``), before anything is built."""
    for key in ("n_timesteps", "n_envs", "eval_freq", "n_eval_episodes", "checkpoint_freq"):
        if key in hp and not (_integer(hp[key]) and hp[key] >= 1):
            raise _refuse(key, hp[key], "an integer >= 1")
    if "actor_hold" in hp and not (_integer(hp["actor_hold"]) and hp["actor_hold"] >= 0):
        raise _refuse("actor_hold", hp["actor_hold"], "an integer >= 0 (env steps with the actor held)")
    if "normalize" in hp and not isinstance(hp["normalize"], (bool, dict)):
        raise _refuse("normalize", hp["normalize"], "true, false or a mapping of VecNormalize arguments")
    if isinstance(hp.get("normalize"), dict):
        known = [p for p in inspect.signature(VecNormalize.__init__).parameters if p not in ("self", "venv")]
        unknown = sorted(set(hp["normalize"]) - set(known))
        if unknown:
            raise _refuse("normalize", hp["normalize"], f"a mapping of VecNormalize's arguments {known}; not {unknown}")
    if not isinstance(hp.get("env_kwargs") or {}, dict):
        raise _refuse("env_kwargs", hp["env_kwargs"], "a mapping")
    if hp.get("noise_type") not in (None, "normal"):
        raise _refuse("noise_type", hp["noise_type"], "'normal' (or no noise_type)")
    std = hp.get("noise_std", 0.1)
    if not (_number(std) and math.isfinite(std) and std > 0):
        raise _refuse("noise_std", std, "a finite number > 0")


def check_algo_kwargs(algo: type[BaseAlgorithm], kw: dict[str, Any]) -> None:
    """Refuse, naming the key, every constructor argument the algorithm does not have or cannot take: the type
    of its default (a number where the default is a number), finite numbers, and the ``RANGES``."""
    params = inspect.signature(algo.__init__).parameters
    for key, value in kw.items():
        if key not in params or key in ("self", "policy", "env"):
            raise SystemExit(f"{key}={value!r} is not allowed: {algo.__name__} has no parameter {key!r}")
        default = params[key].default
        if callable(value) and key in SCHEDULES:
            continue
        if isinstance(value, float) and not math.isfinite(value):
            raise _refuse(key, value, "a finite number")
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise _refuse(key, value, "true or false")
        elif _integer(default) and key != "train_freq":
            if not _integer(value):
                raise _refuse(key, value, "an integer")
        elif isinstance(default, float) and not _number(value):
            raise _refuse(key, value, "a finite number" + (" or lin_<value>" if key in SCHEDULES else ""))
        elif isinstance(default, str) and not (_number(value) or isinstance(value, str)):
            raise _refuse(key, value, f"a number or a string like {default!r}")
        if key == "ent_coef" and isinstance(value, str) and not value.startswith("auto"):
            raise _refuse(key, value, "a number >= 0, 'auto' or 'auto_<initial value>'")
        if key in RANGES and _number(value) and not RANGES[key][0](value):
            raise _refuse(key, value, RANGES[key][1])


def load_hyperparams(
    algo: str, env_id: str, overrides: dict[str, Any], directory: Path = HYPERPARAMS
) -> dict[str, Any]:
    """The entry of ``env_id`` in ``<directory>/<algo>.yml`` (zoo's rule: ``default`` when the env has none), with
    the run keys of the ``ropesway_gym`` entry under the same key (or its ``default``), then ``overrides``."""
    file = directory / f"{algo}.yml"
    table = read_yaml(file.read_text())
    key = env_id if env_id in table else "default"
    if key not in table:
        raise SystemExit(f"{file} has no entry for env={env_id!r} and no 'default' entry")
    hp = dict(table[key])
    misplaced = sorted(set(hp) & set(PROJECT_KEYS))
    if misplaced:
        raise SystemExit(f"{file}: {misplaced} in entry {key!r} would reach the algorithm under rl_zoo3: "
                         f"they belong in the 'ropesway_gym' entry")  # fmt: skip
    run = table.get(PROJECT_ENTRY) or {}
    run_keys = dict(run.get(key) or run.get("default") or {})
    unknown = sorted(set(run_keys) - set(PROJECT_KEYS))
    if unknown:
        raise SystemExit(f"{file}: {unknown} in '{PROJECT_ENTRY}' are not run keys: it holds only {list(PROJECT_KEYS)}")
    return with_overrides({**hp, **run_keys}, overrides)


def with_overrides(hp: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """``hp`` updated by ``overrides``; the ``POLICY_KEYS`` (``net_arch=...``, ``log_std_init=...``, ...) go into
    ``policy_kwargs``."""
    hp = dict(hp)
    for key, value in overrides.items():
        if key in POLICY_KEYS:
            hp["policy_kwargs"] = {**(hp.get("policy_kwargs") or {}), key: value}
        else:
            hp[key] = value
    return hp


def algo_kwargs(hp: dict[str, Any]) -> dict[str, Any]:
    kw = {k: v for k, v in hp.items() if k not in RUN_KEYS}
    pk = dict(kw.pop("policy_kwargs", None) or {})
    if "activation_fn" in pk:
        name = str(pk["activation_fn"])
        allowed = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU}
        if name not in allowed:
            raise SystemExit(f"activation_fn={name!r} is not allowed: activation_fn must be one of {sorted(allowed)}")
        pk["activation_fn"] = allowed[name]
    check_policy_kwargs(pk)
    if pk:
        kw["policy_kwargs"] = pk
    for key in SCHEDULES:  # zoo's "lin_<value>": linear decay from value to 0
        if isinstance(kw.get(key), str) and kw[key].startswith("lin_"):
            try:
                initial = float(kw[key][4:])
            except ValueError:
                raise _refuse(key, kw[key], "a number or lin_<number>") from None
            if not (math.isfinite(initial) and initial > 0):
                raise _refuse(key, kw[key], "lin_<number > 0>")
            kw[key] = linear_schedule(initial)
    return kw


def _sizes(x: Any) -> bool:
    return isinstance(x, list) and all(_integer(n) and n >= 1 for n in x)


def check_policy_kwargs(pk: dict[str, Any]) -> None:
    """The ``policy_kwargs`` SB3 would otherwise refuse deep in torch: ``net_arch`` a list of layer sizes (or
    ``{pi: [...], vf: [...]}``, ``{pi: [...], qf: [...]}``), ``lstm_hidden_size`` and ``n_quantiles`` integers >= 1,
    ``log_std_init`` a finite number."""
    if "net_arch" in pk:
        arch = pk["net_arch"]
        ok = _sizes(arch) or (isinstance(arch, dict) and bool(arch) and all(_sizes(v) for v in arch.values()))
        if not ok:
            raise _refuse("net_arch", arch, "a list of layer sizes, e.g. [64, 64], or {pi: [64, 64], vf: [64, 64]}")
    for key in ("lstm_hidden_size", "n_quantiles"):
        if key in pk and not (_integer(pk[key]) and pk[key] >= 1):
            raise _refuse(key, pk[key], "an integer >= 1")
    if "log_std_init" in pk and not _number(pk["log_std_init"]):
        raise _refuse("log_std_init", pk["log_std_init"], "a finite number")


def action_noise(hp: dict[str, Any], env: VecEnv) -> dict[str, Any]:
    """zoo's ``noise_type: normal`` and ``noise_std: s``: Gaussian exploration noise of standard deviation ``s`` on
    each action (TD3, and SAC or TQC if asked), as ``{"action_noise": ...}``; nothing without a ``noise_type``."""
    if hp.get("noise_type") is None:  # checked by check_run_keys
        return {}
    std = hp.get("noise_std", 0.1)
    n = int(np.prod(env.action_space.shape or (1,)))
    return {"action_noise": NormalActionNoise(np.zeros(n), float(std) * np.ones(n))}


def linear_schedule(initial: float) -> Any:
    """zoo's ``lin_<initial>``: ``initial`` times the fraction of the run left, and never below 0. SB3's fraction goes
    negative in a run's last update when its rollouts overshoot ``--timesteps`` (2,000,000 steps in rollouts of
    32 x 6000 end at 2,112,000): without the floor that update has a negative learning rate, an ascent of the loss,
    and it took a fine-tuned PPO's validation return from 2575 (its best model, the last validation) to 1236 (its
    final model), measured on ``RopeSway-DecayEstimate-v0`` with 600-s episodes (issue 30)."""

    def schedule(progress_remaining: float) -> float:
        return max(progress_remaining, 0.0) * initial

    return schedule


def training_seed(seed: int, done: int = 0) -> int:
    """The first training env's seed for a session of a run of ``--seed seed`` that starts after ``done`` steps (env
    ``i`` gets it plus ``i``): ``numpy.random.SeedSequence((seed, done))`` drawn into ``[2^31, 2^31 + 2^30)``. Runs
    of other seeds and a run's other sessions so draw other episodes, and none is a validation (10,000+) or held-out
    (1,000,000+) seed. SB3's own seeding gives env ``i`` the seed ``seed + i``: runs ``s`` and ``s + 1`` then share
    all but one of their envs' episode streams, and a resumed run replays the episodes its first session began
    with (its ``load`` seeds the envs again as the run's start)."""
    state = np.random.SeedSequence([int(seed), int(done)]).generate_state(1)[0]
    return TRAIN_SEED_BASE + int(state) % 2**30


def seed_training_envs(model: BaseAlgorithm, seed: int, done: int = 0) -> list[int]:
    """Seed ``model``'s training envs for a session (:func:`training_seed`), after the model is made or loaded
    (SB3's ``set_random_seed`` has set them to ``seed + i``); the seeds take effect at the envs' next reset, the
    first of ``learn``. Returns them."""
    env = model.get_env()
    assert env is not None
    return [int(s) for s in env.seed(training_seed(seed, done)) if s is not None]


def make_env(env_id: str, env_kwargs: dict[str, Any], n_envs: int, seed: int, vec_env: str) -> VecEnv:
    """``n_envs`` copies of the env; env ``i`` is seeded ``seed + i`` at its first reset. ``vec_env``: ``dummy``
    (one process), ``subproc`` (one process per env) or ``native`` (RopeSway's own batched vector env)."""
    if vec_env not in ("dummy", "subproc", "native"):
        raise SystemExit(f"vec_env={vec_env!r} is not allowed: vec_env must be 'dummy', 'subproc' or 'native'")
    if vec_env == "native":
        if not is_rope_env(env_id):
            raise SystemExit(f"vec_env='native' is not allowed for env={env_id!r}: it is the RopeSway envs' own")
        # SB3 reads no env info entry: info_keys=() builds empty per-env dicts (plus SB3's terminal keys). The
        # registered kwargs of the id with the run's over them, as gymnasium.make gives them.
        kwargs = make_kwargs(env_id, env_kwargs)
        venv = VecMonitor(SB3VecEnvAdapter(RopeSwayVectorEnv(num_envs=n_envs, **kwargs), info_keys=()))
        venv.seed(seed)
        return venv
    if is_rope_env(env_id) and "params" in env_kwargs:  # a task's rope fields under the run's (gym.make replaces them)
        env_kwargs = {**env_kwargs, "params": make_kwargs(env_id, env_kwargs)["params"]}
    cls: type[DummyVecEnv] | type[SubprocVecEnv] = DummyVecEnv if vec_env == "dummy" else SubprocVecEnv
    env_id_full = env_id if ":" in env_id or vec_env == "dummy" else f"ropesway_gym:{env_id}"
    return make_vec_env(env_id_full, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs, vec_env_cls=cls)


def wrap_normalize(env: VecEnv, normalize: Any, gamma: float, stats: Path | None, training: bool) -> VecEnv:
    if not normalize:
        return env
    if stats is not None:
        vn = VecNormalize.load(str(stats), env)
        vn.training = training
        if not training:
            vn.norm_reward = False
        return vn
    opts = {"norm_obs": True, "norm_reward": True} if normalize is True else dict(normalize)
    if not training:
        opts["norm_reward"] = False
    vn = VecNormalize(env, gamma=gamma, training=training, **opts)
    return vn


#: A validation: the model -> each episode's return and length.
Validate = Callable[[BaseAlgorithm], tuple[list[Any], list[Any]]]


def rope_validation(env_kwargs: dict[str, Any], n_episodes: int, seed: int) -> Validate:
    """Validation on a RopeSway env (``env_kwargs``: all of them, as :func:`ropesway_gym.rl.agents.make_kwargs` gives
    them): ``n_episodes`` episodes from seeds ``seed + i``, stepped together in the native
    vector env by :func:`ropesway_gym.evaluation.episodes.rollout`, deterministic, the observations normalised with the
    training env's statistics of the moment. Returns are summed in float32, as SB3's ``VecMonitor`` sums them for
    ``evaluate_policy``, which gave these numbers before (``tests/test_train.py`` checks they are the same)."""
    config, steps = config_and_steps(env_kwargs)
    seeds = [seed + i for i in range(n_episodes)]

    def validate(model: BaseAlgorithm) -> tuple[list[Any], list[Any]]:
        r = rollout(SB3Agent(model, model.get_vec_normalize_env()), config, seeds, steps)
        return list(r.total("reward", dtype=np.float32)), list(r.lengths.astype(np.int32))

    return validate


def sb3_validation(eval_env: VecEnv, n_episodes: int, seed: int) -> Validate:
    """Validation on another env: SB3's ``evaluate_policy`` on ``eval_env`` reseeded with ``seed``, its
    normalisation statistics those of the training env."""

    def validate(model: BaseAlgorithm) -> tuple[list[Any], list[Any]]:
        training_env = model.get_env()
        assert training_env is not None
        eval_env.seed(seed)
        sync_envs_normalization(training_env, eval_env)
        rewards, lengths = evaluate_policy(model, eval_env, n_episodes, deterministic=True, return_episode_rewards=True)
        return list(rewards), list(lengths)  # type: ignore[arg-type]

    return validate


#: Told each validation (env steps, mean return); training stops when it returns False (e.g. an Optuna pruner).
OnValidation = Callable[[int, float], bool]


class ValidationCallback(BaseCallback):
    """A validation every ``eval_freq`` calls on a fixed-seed set (``validate``: the same episodes every time).
    Tells ``on_validation`` (training stops if it returns False). Prints one line per validation, keeps the
    evaluation history (``evaluations.npz``, ``learning_curve.csv``; on resume it continues the history up to
    ``resume_step`` instead of starting it anew), and saves the best model with the normalisation statistics of
    that moment (``best_model.zip``, ``best_vecnormalize.pkl``). Files are written into ``.partial/`` and then
    renamed into the run directory."""

    def __init__(
        self,
        validate: Validate,
        run_dir: Path,
        eval_freq: int,
        resume_step: int | None,
        on_validation: OnValidation | None = None,
        at_start: bool = False,
    ) -> None:
        super().__init__()
        self.at_start = at_start
        self.validate, self.run_dir, self.eval_freq, self.partial = validate, run_dir, eval_freq, run_dir / ".partial"
        self.on_validation = on_validation
        self.evaluations_timesteps: list[int] = []
        self.evaluations_results: list[list[Any]] = []
        self.evaluations_length: list[list[Any]] = []
        self.best_mean_reward, self.last_mean_reward = -np.inf, -np.inf
        history = run_dir / "evaluations.npz"
        if resume_step is not None and history.exists():  # keep the evaluations up to the checkpoint
            try:
                with np.load(history) as f:
                    data = {k: f[k] for k in ("timesteps", "results", "ep_lengths")}
            except (OSError, EOFError, ValueError, KeyError) as e:
                raise SystemExit(f"--resume: {history} does not load ({type(e).__name__}: {e}): move it away to "
                                 "resume with the validation history started anew") from None  # fmt: skip
            keep = data["timesteps"] <= resume_step
            self.evaluations_timesteps = list(data["timesteps"][keep])
            self.evaluations_results = [list(r) for r in data["results"][keep]]
            self.evaluations_length = [list(r) for r in data["ep_lengths"][keep]]
            if keep.any():
                self.best_mean_reward = float(np.max(np.mean(data["results"][keep], axis=1)))

    def _on_training_start(self) -> None:
        if self.at_start and not self.evaluations_timesteps:  # the starting policy, as step 0
            self._validate()

    def _on_step(self) -> bool:
        if self.n_calls % self.eval_freq:
            return True
        return self._validate()

    def _validate(self) -> bool:
        t0 = time.perf_counter()
        returns, lengths = self.validate(self.model)
        wall = time.perf_counter() - t0
        self.evaluations_timesteps.append(self.num_timesteps)
        self.evaluations_results.append(returns)
        self.evaluations_length.append(lengths)
        self.partial.mkdir(parents=True, exist_ok=True)
        np.savez(
            self.partial / "evaluations.npz",
            timesteps=self.evaluations_timesteps,
            results=self.evaluations_results,
            ep_lengths=self.evaluations_length,
        )
        self.last_mean_reward = mean = float(np.mean(returns))
        for key, value in (("mean_reward", mean), ("mean_ep_length", float(np.mean(lengths))), ("wall_time_s", wall)):
            self.logger.record(f"eval/{key}", value)
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        self.logger.dump(self.num_timesteps)
        new = mean > self.best_mean_reward
        if new:
            self.best_mean_reward = mean
            vn = self.model.get_vec_normalize_env()
            if vn is not None:
                vn.save(str(self.partial / "best_vecnormalize.pkl"))
                os.replace(self.partial / "best_vecnormalize.pkl", self.run_dir / "best_vecnormalize.pkl")
            self.model.save(self.partial / "best_model.zip")
            os.replace(self.partial / "best_model.zip", self.run_dir / "best_model.zip")
        os.replace(self.partial / "evaluations.npz", self.run_dir / "evaluations.npz")
        self._write_curve()
        print(
            f"validation at {self.num_timesteps} steps: return {np.mean(returns):.1f} +- {np.std(returns):.1f} over"
            f" {len(returns)} episodes (best {self.best_mean_reward:.1f}{', new best' if new else ''}; {wall:.1f} s)",
            flush=True,
        )
        if self.on_validation is not None and not self.on_validation(self.num_timesteps, mean):
            print(f"stopped at {self.num_timesteps} steps by on_validation", flush=True)
            return False
        return True

    def _write_curve(self) -> None:
        tmp = self.partial / "learning_curve.csv"
        with tmp.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["timesteps", "mean_return", "std_return"])
            for t, r in zip(self.evaluations_timesteps, self.evaluations_results, strict=True):
                w.writerow([int(t), f"{np.mean(r):.6g}", f"{np.std(r):.6g}"])
        os.replace(tmp, self.run_dir / "learning_curve.csv")


# ---------------------------------------------------------------------- checkpoint sets
CHECKPOINT = re.compile(r"step_(\d+)")


class CheckpointError(Exception):
    """A checkpoint set that is incomplete or does not load."""


def save_checkpoint(model: BaseAlgorithm, ckpt_dir: Path) -> Path:
    """Write the model, its normalisation statistics and (off-policy) its replay buffer as one set
    ``ckpt_dir/step_<N>/``: into a temporary directory first, with ``manifest.json`` last, then renamed."""
    n = int(model.num_timesteps)
    tmp = ckpt_dir / f".partial_step_{n}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    model.save(tmp / "model.zip")
    vn = model.get_vec_normalize_env()
    if vn is not None:
        vn.save(str(tmp / "vecnormalize.pkl"))
    if isinstance(model, OffPolicyAlgorithm):
        model.save_replay_buffer(tmp / "replay_buffer.pkl")
    files = {p.name: p.stat().st_size for p in sorted(tmp.iterdir())}
    (tmp / "manifest.json").write_text(json.dumps({"num_timesteps": n, "files": files}))
    dest = ckpt_dir / f"step_{n:012d}"
    if dest.exists():  # the final set at a step where a periodic one was already saved
        shutil.rmtree(dest)
    os.replace(tmp, dest)
    return dest


def checkpoint_sets(ckpt_dir: Path) -> list[tuple[int, Path]]:
    """Checkpoint sets, newest first (complete or not: :func:`check_checkpoint` tells)."""
    if not ckpt_dir.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in ckpt_dir.iterdir() if p.is_dir() and (m := CHECKPOINT.fullmatch(p.name))]
    return sorted(found, reverse=True)


def check_checkpoint(path: Path, needs: tuple[str, ...]) -> int:
    """The number of steps of a complete set: its manifest, every file it lists at its recorded size, and the
    files this run needs (``needs``); else :class:`CheckpointError` naming what is wrong."""
    try:
        manifest = json.loads((path / "manifest.json").read_text())
    except (OSError, ValueError) as e:
        raise CheckpointError(f"{path / 'manifest.json'}: {e}") from None
    files = manifest.get("files") if isinstance(manifest, dict) else None
    ok = isinstance(files, dict) and all(isinstance(k, str) and _integer(v) for k, v in files.items())
    if not (ok and _integer(manifest.get("num_timesteps"))):
        raise CheckpointError(
            f"{path / 'manifest.json'}: {manifest!r} is not a manifest: it must be a mapping with num_timesteps (an "
            "integer) and files (file name -> size in bytes)"
        )
    for name in needs:
        if name not in manifest["files"]:
            raise CheckpointError(f"{path} has no {name}, which this run needs")
    for name, size in manifest["files"].items():
        f = path / name
        if not f.exists() or f.stat().st_size != size:
            raise CheckpointError(f"{f}: missing or not of its recorded size ({size} bytes)")
    return int(manifest["num_timesteps"])


class CheckpointSets(BaseCallback):
    """Save a checkpoint set every ``save_freq`` calls and keep the newest ``keep`` (a replay buffer is large)."""

    def __init__(self, save_freq: int, ckpt_dir: Path, keep: int = 2) -> None:
        super().__init__()
        self.save_freq, self.dir, self.keep = save_freq, ckpt_dir, keep

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq == 0:
            save_checkpoint(self.model, self.dir)
            prune_checkpoints(self.dir, self.keep)
        return True


def prune_checkpoints(ckpt_dir: Path, keep: int = 2) -> None:
    for _, old in checkpoint_sets(ckpt_dir)[keep:]:
        shutil.rmtree(old)


def load_checkpoint(
    algo: type[BaseAlgorithm], path: Path, env: VecEnv, hp: dict[str, Any], run_dir: Path
) -> tuple[BaseAlgorithm, VecEnv]:
    """The model of a set, on ``env`` wrapped with the set's normalisation statistics; :class:`CheckpointError`
    if any of its files does not load."""
    try:
        venv = wrap_normalize(env, True, 0.0, path / "vecnormalize.pkl", True) if hp.get("normalize") else env
        model = algo.load(path / "model.zip", env=venv, device="cpu", tensorboard_log=str(run_dir / "tb"))
        if isinstance(model, OffPolicyAlgorithm):
            model.load_replay_buffer(path / "replay_buffer.pkl")
    except (ValueError, AssertionError) as e:  # SB3's and VecNormalize's checks of the env's spaces among them
        if "spaces do not match" in str(e) or "spaces must have the same shape" in str(e):  # not the run's env
            raise SystemExit(f"--resume: the env is not the one {run_dir} was trained on ({e}): --env-kwargs must "
                             "not change what the agent sees or does") from None  # fmt: skip
        raise CheckpointError(f"{path}: {type(e).__name__}: {e}") from e
    except Exception as e:  # a truncated zip or pickle fails in many ways: any of them disqualifies the set
        raise CheckpointError(f"{path}: {type(e).__name__}: {e}") from e
    return model, venv


def needed_files(algo: type[BaseAlgorithm], hp: dict[str, Any]) -> tuple[str, ...]:
    return (
        "model.zip",
        *(("vecnormalize.pkl",) if hp.get("normalize") else ()),
        *(("replay_buffer.pkl",) if issubclass(algo, OffPolicyAlgorithm) else ()),
    )


def save_final(model: BaseAlgorithm, run_dir: Path) -> None:
    """``model.zip`` and ``vecnormalize.pkl`` in the run directory, each renamed into place."""
    partial = run_dir / ".partial"
    partial.mkdir(exist_ok=True)
    vn = model.get_vec_normalize_env()
    if vn is not None:
        vn.save(str(partial / "vecnormalize.pkl"))
        os.replace(partial / "vecnormalize.pkl", run_dir / "vecnormalize.pkl")
    model.save(partial / "model.zip")
    os.replace(partial / "model.zip", run_dir / "model.zip")


# ---------------------------------------------------------------------- one process per run folder
class RunLock:
    """An exclusive lock on a run folder (``<run_dir>/.lock``, ``fcntl.flock``) for as long as the ``with`` block
    runs, or the process lives: a second training run into the same folder (two ``train.py --run-name same``, or a
    sweep's retry while the first attempt still trains) is refused, naming the folder and the holder's pid. The
    lock file stays; the kernel drops the lock when its holder ends, however it ends (``kill -9`` too)."""

    def __init__(self, run_dir: Path) -> None:
        self.file = run_dir / ".lock"
        self.fd: int | None = None

    def __enter__(self) -> RunLock:
        import fcntl

        self.file.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.file, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.read(fd, 64).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise SystemExit(
                f"{self.file.parent} is in use: another training run (pid {holder}) holds {self.file}. Wait for it to "
                "end, or train under another --run-name"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self.fd = fd
        return self

    def __exit__(self, *exc: object) -> None:
        if self.fd is not None:
            os.close(self.fd)  # releases the lock
            self.fd = None


#: Set to a process id, this run ends when that process (its parent) does: ``sweep.py`` sets it for the training
#: runs its workers start, so a worker killed with ``kill -9`` leaves no orphan training on (Linux: a parent-death
#: signal; elsewhere nothing).
DIE_WITH_PARENT = "ROPESWAY_DIE_WITH_PARENT"


def die_with_parent() -> None:
    """If :data:`DIE_WITH_PARENT` names another process, have the kernel send SIGTERM when this one's parent ends
    (``prctl(PR_SET_PDEATHSIG)``); if the parent is already not that process (it ended), end now."""
    parent = os.environ.get(DIE_WITH_PARENT)
    if not parent or parent == str(os.getpid()) or not sys.platform.startswith("linux"):
        return  # not asked, asked by this very process (training in it), or not Linux
    import ctypes
    import signal

    PR_SET_PDEATHSIG = 1
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    if str(os.getppid()) != parent:  # it ended before the signal was asked for
        raise SystemExit(f"{DIE_WITH_PARENT}={parent}: that process has ended (parent is now {os.getppid()})")


# ---------------------------------------------------------------------- entry point
# ---------------------------------------------------------------------- starting from another run's policy
def init_from(model: BaseAlgorithm, env: VecEnv, path: Path) -> None:
    """Start ``model`` from the policy of the run folder ``path`` (``--init-from``): every parameter of its policy
    but the exploration's ``log_std`` (the new run's ``log_std_init`` applies), and its observation statistics,
    frozen (:class:`FrozenRunningMeanStd`). ``SystemExit`` naming the run if its algorithm, network or observation
    differ, or if one normalises observations and the other not."""
    from ropesway_gym.rl.agents import load_agent

    try:
        source = load_agent(path)
    except ValueError as e:
        raise SystemExit(f"--init-from={str(path)!r}: {e}") from None
    if type(source.model) is not type(model):
        raise SystemExit(f"--init-from={str(path)!r} is not allowed: it is a {type(source.model).__name__} run, this "
                         f"a {type(model).__name__} one")  # fmt: skip
    if source.model.observation_space.shape != model.observation_space.shape:
        got, want = source.model.observation_space.shape, model.observation_space.shape
        raise SystemExit(f"--init-from={str(path)!r} is not allowed: it takes observations of shape {got}, this env "
                         f"gives {want}")  # fmt: skip
    state = {k: v for k, v in source.model.policy.state_dict().items() if k != "log_std"}
    try:
        missing, unexpected = model.policy.load_state_dict(state, strict=False)
    except RuntimeError as e:  # layer sizes differ
        raise SystemExit(f"--init-from={str(path)!r} is not allowed: its network is not this run's ({e})") from None
    if unexpected or [k for k in missing if k != "log_std"]:
        raise SystemExit(f"--init-from={str(path)!r} is not allowed: its network is not this run's (missing "
                         f"{missing}, unexpected {unexpected})")  # fmt: skip
    vn = model.get_vec_normalize_env()
    theirs = source.normalizer is not None and source.normalizer.norm_obs
    if theirs != (vn is not None and vn.norm_obs):
        does = "normalises" if theirs else "does not normalise"
        raise SystemExit(f"--init-from={str(path)!r} is not allowed: it {does} observations, and this run's "
                         "normalize says otherwise")  # fmt: skip
    if vn is not None and source.normalizer is not None:
        theirs_rms: Any = source.normalizer.obs_rms
        frozen = FrozenRunningMeanStd(shape=theirs_rms.mean.shape)
        frozen.mean, frozen.var, frozen.count = theirs_rms.mean.copy(), theirs_rms.var.copy(), theirs_rms.count
        vn.obs_rms = frozen  # type: ignore[assignment]
        vn.clip_obs = source.normalizer.clip_obs
    print(f"--init-from: the policy of {path} (log_std from this run's log_std_init)", flush=True)


class HoldActor(BaseCallback):
    """The actor held (no gradient) for the first ``steps`` env steps while the critic learns its values
    (``actor_hold``): a policy started from another run's is not moved by the advantages of an untrained critic."""

    def __init__(self, steps: int) -> None:
        super().__init__()
        self.steps, self.held = int(steps), False

    def _actor(self) -> list[torch.nn.Parameter]:
        policy: Any = self.model.policy
        if hasattr(policy, "action_net"):  # PPO, RecurrentPPO
            parts = [policy.action_net, getattr(policy.mlp_extractor, "policy_net", None),
                     getattr(policy, "lstm_actor", None)]  # fmt: skip
            params = [p for m in parts if m is not None for p in m.parameters()]
            log_std = getattr(policy, "log_std", None)
            return params + ([log_std] if isinstance(log_std, torch.nn.Parameter) else [])
        return list(policy.actor.parameters())  # SAC, TQC

    def _set(self, held: bool) -> None:
        for p in self._actor():
            p.requires_grad_(not held)
        self.held = held

    def _on_training_start(self) -> None:
        if self.model.num_timesteps < self.steps:
            self._set(True)
            print(f"actor held until {self.steps} steps", flush=True)

    def _on_step(self) -> bool:
        if self.held and self.num_timesteps >= self.steps:
            self._set(False)
            print(f"actor released at {self.num_timesteps} steps", flush=True)
        return True


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="ropesway train", description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--algo", required=True, choices=ALGO_NAMES, type=canonical_algo)
    ap.add_argument("--env", default="RopeSway-v0")
    ap.add_argument("--timesteps", type=int, default=None, help="total env steps (default: n_timesteps of the yml)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--task", default=None,
                    help="a task of ropesway_gym.evaluation.tasks (its env kwargs and episode length)")  # fmt: skip
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V")
    ap.add_argument("--hyperparams", nargs="*", default=[], metavar="K=V", help="override entries of the yml")
    ap.add_argument("--log-dir", type=Path, default=Path("runs"), help="where run folders go (default: runs)")
    ap.add_argument("--run-name", default=None, help="default: <task or env>_s<seed>")
    ap.add_argument("--resume", action="store_true", help="continue from the newest complete checkpoint set")
    ap.add_argument("--init-from", type=Path, default=None, metavar="RUN",
                    help="start from the policy of this run (e.g. ropesway clone's); validates at step 0")  # fmt: skip
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--verbose", type=int, default=0)
    args = ap.parse_args(argv)
    if args.timesteps is not None and args.timesteps < 1:
        raise SystemExit(f"--timesteps={args.timesteps} is not allowed: --timesteps must be >= 1")
    try:
        algo_class(args.algo)
    except ValueError as e:
        raise SystemExit(f"--algo: {e}") from None
    if args.env.rpartition(":")[2] not in gym.registry and ":" not in args.env:
        ropes = sorted(k for k in gym.registry if is_rope_env(k))
        raise SystemExit(f"--env={args.env!r} is not allowed: --env must be a registered id, e.g. one of {ropes}")
    if args.task is not None and args.task not in TASKS:
        raise SystemExit(f"--task={args.task!r} is not allowed: --task must be one of {sorted(TASKS)}")
    if args.threads < 1:
        raise SystemExit(f"--threads={args.threads} is not allowed: --threads must be >= 1")
    if args.init_from is not None and args.resume:
        raise SystemExit("--init-from is not allowed with --resume: a resumed run continues from its own checkpoint")
    return args


def resolve(args: argparse.Namespace, run_dir: Path) -> tuple[dict[str, Any], dict[str, Any], int]:
    """Hyperparameters, env kwargs and total steps: the yml's (or, on resume, the run's own config.yml), then the
    command line's overrides; every value checked before anything is built."""
    overrides = parse_kv(args.hyperparams, "--hyperparams")
    env_overrides = parse_kv(args.env_kwargs, "--env-kwargs")
    if args.resume:  # the run's own configuration, then any overrides
        saved = saved_config(args, run_dir)
        hp = with_overrides(saved["hyperparams"], overrides)
        env_kwargs = {**saved["env_kwargs"], **env_overrides}
        total = int(args.timesteps if args.timesteps is not None else saved["n_timesteps"])
    else:
        hp = load_hyperparams(args.algo, args.env, overrides)
        task = {} if args.task is None else get_task(args.task).make_kwargs()
        env_kwargs = {**(hp.get("env_kwargs") or {}), **task, **env_overrides}
        total = int(args.timesteps if args.timesteps is not None else hp["n_timesteps"])
    check_run_keys(hp)
    check_algo_kwargs(ALGOS[args.algo], algo_kwargs(hp))
    return hp, env_kwargs, total


def saved_config(args: argparse.Namespace, run_dir: Path) -> dict[str, Any]:
    """The run's ``config.yml``, for ``--resume``: ``SystemExit`` naming the file if it is missing, unreadable or
    not a whole configuration (the yml's defaults would resume another run), or if it is another algorithm's or
    env's run."""
    file = run_dir / "config.yml"
    if not file.is_file():
        raise SystemExit(f"--resume: {file} does not exist: without the run's configuration it cannot be resumed as "
                         "it was trained (restore the file, or train anew under another --run-name)")  # fmt: skip
    try:
        saved = read_yaml(file.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        raise SystemExit(f"--resume: {file} does not read ({type(e).__name__}: {e})") from None
    parts = {"hyperparams": dict, "env_kwargs": dict, "n_timesteps": int, "algo": str, "env": str}
    bad = [k for k, t in parts.items() if not isinstance(saved, dict) or not isinstance(saved.get(k), t)]
    if bad:
        raise SystemExit(f"--resume: {file} is not a run's configuration: it lacks {bad}")
    for key, given in (("algo", args.algo), ("env", args.env)):
        if saved[key] != given:
            raise SystemExit(f"--{key}={given!r} is not allowed with --resume: {file} is a run of {key}={saved[key]!r}")
    return saved


def build_env(args: argparse.Namespace, env_kwargs: dict[str, Any], n_envs: int, seed: int, vec_env: str) -> VecEnv:
    """``make_env``, with the env's own refusal of a keyword argument reported as the command line's."""
    try:
        return make_env(args.env, env_kwargs, n_envs, seed, vec_env)
    except (ValueError, TypeError) as e:
        raise SystemExit(f"--env-kwargs {env_kwargs}: {e}") from None


def resume_model(
    args: argparse.Namespace, hp: dict[str, Any], env_kwargs: dict[str, Any], ckpt_dir: Path, run_dir: Path
) -> tuple[BaseAlgorithm, VecEnv, int]:
    """The newest checkpoint set that is complete and loads, with its training env; says which, and why it
    skipped any newer one."""
    algo, n_envs, vec_env = ALGOS[args.algo], int(hp.get("n_envs", 1)), str(hp.get("vec_env", "dummy"))
    sets = checkpoint_sets(ckpt_dir)
    if not sets:
        raise SystemExit(f"--resume: no checkpoint set (step_<N>/) in {ckpt_dir}")
    skipped = []
    for _, path in sets:
        try:
            done = check_checkpoint(path, needed_files(algo, hp))
            # (the envs' seeds for this session are set after the load: seed_training_envs)
            env = build_env(args, env_kwargs, n_envs, training_seed(args.seed, done), vec_env)
            try:
                model, venv = load_checkpoint(algo, path, env, hp, run_dir)
            except CheckpointError:
                env.close()
                raise
        except CheckpointError as e:
            print(f"--resume: skipping {path.name}: {e}", file=sys.stderr, flush=True)
            skipped.append(str(e))
            continue
        print(f"resuming {run_dir} from checkpoint {path.name} ({done} steps)", flush=True)
        return model, venv, done
    raise SystemExit(f"--resume: no checkpoint set in {ckpt_dir} is complete and loads:\n  " + "\n  ".join(skipped))


def main(argv: list[str] | None = None, on_validation: OnValidation | None = None) -> Path:
    """Train (or resume) one run as the command line ``argv`` says; returns its run directory. ``on_validation``
    is told every validation's (env steps, mean return) and stops training by returning False (a pruned Optuna
    trial, in ``sweep.py``): the run then ends as a finished one would, at the steps it reached."""
    args = parse_args(argv)
    die_with_parent()
    run_dir = args.log_dir / args.algo / (args.run_name or f"{args.task or args.env}_s{args.seed}")
    ckpt_dir = run_dir / "checkpoints"
    if args.resume and not checkpoint_sets(ckpt_dir):
        others = sorted(str(p.parent) for p in args.log_dir.glob(f"*/{run_dir.name}/checkpoints") if checkpoint_sets(p))
        hint = f"; {run_dir.name} is a run of another --algo in {others}" if others else ""
        raise SystemExit(f"--resume: no checkpoint set (step_<N>/) in {ckpt_dir}{hint}")
    hp, env_kwargs, total = resolve(args, run_dir)
    with RunLock(run_dir):  # from here on this process alone writes into run_dir
        if not args.resume and checkpoint_sets(ckpt_dir):
            raise SystemExit(f"{run_dir} already holds a run: pass --resume to continue it, or another --run-name")
        return _train(args, argv, run_dir, hp, env_kwargs, total, on_validation)


def _train(
    args: argparse.Namespace,
    argv: list[str] | None,
    run_dir: Path,
    hp: dict[str, Any],
    env_kwargs: dict[str, Any],
    total: int,
    on_validation: OnValidation | None,
) -> Path:
    """:func:`main`'s training, with the run folder locked."""
    ckpt_dir = run_dir / "checkpoints"
    n_envs, vec_env, gamma = int(hp.get("n_envs", 1)), str(hp.get("vec_env", "dummy")), float(hp.get("gamma", 0.99))
    torch.set_num_threads(args.threads)
    Algo = ALGOS[args.algo]
    done = 0
    if args.resume:
        for stale in ckpt_dir.glob(".partial_step_*"):  # what a kill during a save left
            shutil.rmtree(stale)
        model, env, done = resume_model(args, hp, env_kwargs, ckpt_dir, run_dir)
        seed_training_envs(model, args.seed, done)  # new episodes, not the first session's again
        if done >= total:
            env.close()
            print(f"{run_dir} is finished ({done} steps of {total}): nothing to do; --timesteps N > {done} extends it")
            return run_dir
    else:
        env = wrap_normalize(
            build_env(args, env_kwargs, n_envs, training_seed(args.seed), vec_env),
            hp.get("normalize"),
            gamma,
            None,
            True,
        )
        kw = algo_kwargs(hp)
        try:
            model = Algo(
                hp.get("policy", "MlpPolicy"),
                env,
                seed=args.seed,
                device="cpu",
                verbose=args.verbose,
                tensorboard_log=str(run_dir / "tb"),
                **action_noise(hp, env),
                **kw,
            )
        except (ValueError, TypeError, AssertionError) as e:
            raise SystemExit(f"{Algo.__name__} refused the hyperparameters {kw}: {e}") from None
        if args.init_from is not None:
            init_from(model, env, args.init_from)
        seed_training_envs(model, args.seed)  # SB3 seeded them seed + i: the next seed's runs would share them
    # Validation set: one episode per seed VALIDATION_SEED + i; on RopeSway-v0 stepped together in its native vector
    # env, on another env by SB3's evaluate_policy (its eval env wrapped as the training env: SB3 syncs VecNormalize
    # wrapper by wrapper).
    n_eval = int(hp.get("n_eval_episodes", 10))
    eval_env = None
    if is_rope_env(args.env):
        validate = rope_validation(make_kwargs(args.env, env_kwargs), n_eval, VALIDATION_SEED)
    else:
        eval_env = wrap_normalize(
            build_env(args, env_kwargs, n_eval, VALIDATION_SEED, "dummy"), hp.get("normalize"), gamma, None, False
        )
        validate = sb3_validation(eval_env, n_eval, VALIDATION_SEED)

    run_dir.mkdir(parents=True, exist_ok=True)
    write_config(args, argv, run_dir, hp, env_kwargs, total)
    eval_freq = max(1, int(hp.get("eval_freq", 20_000)) // n_envs)
    ckpt_freq = max(1, int(hp.get("checkpoint_freq", 20_000)) // n_envs)
    start = args.init_from is not None  # a policy worth validating before it trains
    callbacks: list[BaseCallback] = [
        CheckpointSets(ckpt_freq, ckpt_dir),
        ValidationCallback(validate, run_dir, eval_freq, done if args.resume else None, on_validation, start),
    ]
    if int(hp.get("actor_hold", 0)) > 0:
        callbacks.insert(0, HoldActor(int(hp["actor_hold"])))
    t0 = time.perf_counter()
    try:
        model.learn(
            total - model.num_timesteps,
            callback=callbacks,
            progress_bar=not args.no_progress,
            reset_num_timesteps=not args.resume,
            tb_log_name="run",
        )
    except KeyboardInterrupt:
        path = save_checkpoint(model, ckpt_dir)
        print(f"interrupted: saved {path}; continue with --resume", file=sys.stderr)
        raise
    wall = time.perf_counter() - t0
    save_checkpoint(model, ckpt_dir)  # the final set: --resume on a finished run starts here
    prune_checkpoints(ckpt_dir)
    save_final(model, run_dir)
    with (run_dir / "train_time.txt").open("a") as f:
        f.write(json.dumps({"from": done, "to": int(model.num_timesteps), "wall_s": round(wall, 1)}) + "\n")
    env.close()
    if eval_env is not None:
        eval_env.close()
    print(f"{args.algo} on {args.env}: {model.num_timesteps} steps, {wall:.0f} s this session -> {run_dir}")
    return run_dir


def write_config(
    args: argparse.Namespace,
    argv: list[str] | None,
    run_dir: Path,
    hp: dict[str, Any],
    env_kwargs: dict[str, Any],
    total: int,
) -> None:
    config = {
        "algo": args.algo,
        "env": args.env,
        **({"init_from": str(args.init_from)} if getattr(args, "init_from", None) is not None else {}),
        "env_kwargs": env_kwargs,
        "seed": args.seed,
        "n_timesteps": total,
        "hyperparams": hp,
        "versions": {
            "python": sys.version.split()[0],
            "ropesway_gym": ropesway_gym.__version__,
            "stable_baselines3": __import__("stable_baselines3").__version__,
            "torch": str(torch.__version__),
            "gymnasium": gym.__version__,
        },
    }
    (run_dir / ".partial").mkdir(exist_ok=True)
    (run_dir / ".partial" / "config.yml").write_text(yaml.safe_dump(config, sort_keys=False))
    os.replace(run_dir / ".partial" / "config.yml", run_dir / "config.yml")
    with (run_dir / "command.txt").open("a") as f:
        f.write(
            shlex.join(
                [
                    Path(sys.executable).name,
                    *sys.argv[:1],
                    *(["train"] if sys.argv[1:2] == ["train"] else []),
                    *(argv if argv is not None else sys.argv[1:]),
                ]
            )
            + "\n"
        )


if __name__ == "__main__":
    main()
