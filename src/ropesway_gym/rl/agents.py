"""Trained Stable-Baselines3 agents as policies, behind the same ``predict`` as the reference policies.

:func:`load_agent` reads a trained agent in any of three forms and returns an :class:`SB3Agent` that takes the
env's raw observations, so one evaluation loop serves learned and reference policies alike:

- a run directory written by ``train.py``: ``config.yml`` (the resolved configuration, with ``algo``),
  ``model.zip`` (or ``best_model.zip``) and, if the run normalised observations, ``vecnormalize.pkl``
  (``best_vecnormalize.pkl``);
- a folder in rl-baselines3-zoo's layout, ``<algo>/<env id>_<N>/`` (zoo's own runs, and the agents shipped in
  ``agents/``, see ``agents/README.md``): the model ``<env id>.zip`` (or ``best_model.zip``), and in ``<env id>/``
  zoo's ``config.yml`` (hyperparameters), ``args.yml`` (command line: ``algo``, ``env``, ``env_kwargs``, ...) and
  ``vecnormalize.pkl`` when ``config.yml`` says ``normalize``;
- a bare SB3 ``.zip`` with its ``algo``, and the statistics beside it if there are any.

A model is never loaded without its normalisation silently: a run that says it normalised and lacks the statistics
file is a ``ValueError`` naming the file, and a bare ``.zip`` with no statistics beside it warns (``normalize=False``
says it is meant). :func:`run_files` reads where a run folder keeps its files, for both layouts; zoo's YAML files
are read by :class:`ZooLoader`, a safe loader.

This module imports Stable-Baselines3 (``pip install "ropesway_gym[rl]"``); ``import ropesway_gym`` does not
import it.
"""

from __future__ import annotations

import ast
import pickle
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from numpy.typing import NDArray
from stable_baselines3 import A2C, PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecNormalize

from ropesway_gym.rl.names import ZOO_ALGO_NAMES as ZOO_ALGO_NAMES  # re-exported: tools import them from here
from ropesway_gym.rl.names import canonical_algo as canonical_algo
from ropesway_gym.rl.names import zoo_name as zoo_name

if TYPE_CHECKING:
    from ropesway_gym.config import EnvConfig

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
#: Keys of a hyperparameter entry that only ropesway_gym's ``train.py`` reads: rl-baselines3-zoo reads the keys it knows
#: (``n_timesteps``, ``n_envs``, ``normalize``, ``env_kwargs``, ``policy``, ``noise_type``, ...) and passes every other
#: one to the algorithm's constructor. In ``agents/hyperparams/*.yml`` these sit under the top-level ``ropesway_gym``
#: entry, which zoo never reads; a shipped agent's zoo ``config.yml`` leaves them out.
PROJECT_KEYS = ("vec_env", "eval_freq", "n_eval_episodes", "checkpoint_freq", "actor_hold")
#: The normalisation statistics file of a folder in zoo's layout, in ``<env id>/``.
STATS = "vecnormalize.pkl"


def algo_class(name: str) -> type[BaseAlgorithm]:
    """The algorithm ``name`` (one of :data:`ALGO_NAMES`); a ``ValueError`` naming what is allowed, or the extra to
    install for sb3-contrib's. Zoo's names (:data:`ZOO_ALGO_NAMES`, ``ppo_lstm``) are accepted too."""
    name = canonical_algo(name)
    if name in ALGOS:
        return ALGOS[name]
    if name in CONTRIB:
        raise ValueError(f'algo={name!r} needs sb3-contrib: pip install "ropesway_gym[contrib]"')
    raise ValueError(f"algo={name!r} is not allowed: algo must be one of {list(ALGO_NAMES)}")


# ----------------------------------------------------------------------------- zoo's YAML, read safely
class ZooLoader(yaml.SafeLoader):
    """PyYAML's safe loader that also reads the ``python/*`` tags of rl-baselines3-zoo's ``config.yml`` and
    ``args.yml`` as plain values: zoo writes them with ``yaml.dump`` (an ``OrderedDict`` becomes
    ``!!python/object/apply:collections.OrderedDict``, a tuple ``!!python/tuple``) and reads them with
    ``UnsafeLoader``. Here an ``OrderedDict`` is a ``dict``, a tuple a tuple, ``!!python/name:X`` and
    ``!!python/module:X`` the string ``X``, and any other ``python/*`` tag the plain content of its node: nothing is
    imported, no object is built.

    >>> yaml.load("!!python/object/apply:collections.OrderedDict\\n- - [normalize, true]\\n", Loader=ZooLoader)
    {'normalize': True}
    """


_PLAIN_SCALARS = {
    "none": yaml.SafeLoader.construct_yaml_null,
    "bool": yaml.SafeLoader.construct_yaml_bool,
    "int": yaml.SafeLoader.construct_yaml_int,
    "long": yaml.SafeLoader.construct_yaml_int,
    "float": yaml.SafeLoader.construct_yaml_float,
}


def _plain(loader: yaml.SafeLoader, node: yaml.Node) -> Any:
    """A node's content as plain data, whatever its tag."""
    if isinstance(node, yaml.MappingNode):
        return loader.construct_mapping(node, deep=True)
    if isinstance(node, yaml.SequenceNode):
        return loader.construct_sequence(node, deep=True)
    return loader.construct_scalar(node)  # type: ignore[arg-type]


def _python_tag(loader: yaml.SafeLoader, suffix: str, node: yaml.Node) -> Any:
    if suffix == "object/apply:collections.OrderedDict":
        # yaml.dump's form is a sequence of the call's arguments, [[[key, value], ...]]; the long form a mapping
        # with ``args`` (and ``dictitems``).
        content = _plain(loader, node)
        args = content.get("args", []) if isinstance(content, dict) else content
        items = {**dict(args[0] if args else []), **(content.get("dictitems", {}) if isinstance(content, dict) else {})}
        return items
    if suffix == "tuple":
        return tuple(_plain(loader, node))
    if suffix in _PLAIN_SCALARS and isinstance(node, yaml.ScalarNode):
        return _PLAIN_SCALARS[suffix](loader, node)
    kind, sep, name = suffix.partition(":")
    if sep and kind in ("name", "module"):
        return name
    return _plain(loader, node)


ZooLoader.add_multi_constructor("tag:yaml.org,2002:python/", _python_tag)


def read_zoo_yaml(path: Path) -> Any:
    """A YAML file of zoo's (or ours) read with :class:`ZooLoader`; a ``ValueError`` naming the file if it does not
    read."""
    try:
        return yaml.load(path.read_text(), Loader=ZooLoader)
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        raise ValueError(f"{path} does not read as YAML ({type(e).__name__}: {e})") from None


def normalizes(value: Any) -> bool:
    """Whether a ``normalize`` hyperparameter says the run normalised (observations, rewards or both), as zoo's
    training reads it: a bool, None (no), a mapping of ``VecNormalize`` arguments (yes), or zoo's string form
    (``"dict(norm_obs=True, norm_reward=False)"``, ``"{'norm_obs': True}"``, ``"True"``), parsed, never evaluated.

    >>> normalizes("dict(norm_obs=True, norm_reward=False)"), normalizes(False), normalizes({"norm_obs": True})
    (True, False, True)
    """
    if value is None or isinstance(value, bool):
        return bool(value)
    if isinstance(value, dict):
        return True
    if isinstance(value, str):
        try:
            tree = ast.parse(value.strip(), mode="eval").body
            if isinstance(tree, ast.Call) and isinstance(tree.func, ast.Name) and tree.func.id == "dict":
                if tree.args or any(k.arg is None for k in tree.keywords):
                    raise ValueError("dict() with positional or ** arguments")
                parsed: Any = {k.arg: ast.literal_eval(k.value) for k in tree.keywords}
            else:
                parsed = ast.literal_eval(tree)
        except (SyntaxError, ValueError) as e:
            raise ValueError(
                f"normalize={value!r} is not allowed: it does not parse as a bool or a dict ({e})"
            ) from None
        if isinstance(parsed, (bool, dict)):
            return normalizes(parsed)
    raise ValueError(f"normalize={value!r} is not allowed: normalize must be a bool, a mapping or zoo's string form")


# ----------------------------------------------------------------------------- where a run keeps its files
@dataclass(frozen=True)
class RunFiles:
    """Where a run folder keeps its files and what it was trained on, read by :func:`run_files`.

    Attributes:
        layout: ``"train"`` (a ``train.py`` run directory) or ``"zoo"`` (rl-baselines3-zoo's layout).
        algo: the algorithm's name in :data:`ALGO_NAMES` (zoo's ``ppo_lstm`` is ``recurrentppo``).
        env_id: the env it was trained on, as given to ``gymnasium.make``.
        env_kwargs: its keyword arguments, which go over the registered env's (see :meth:`make_kwargs`).
        model: the model file.
        normalize: whether the run says it normalised (:func:`normalizes` of its ``normalize``).
        stats: where the normalisation statistics of ``model`` are, whether or not the file exists.
        train_config: ``train.py``'s resolved configuration (``config.yml`` of a run, ``train_config.yml`` of a
            shipped agent), or None (zoo's own runs).
    """

    layout: str
    algo: str
    env_id: str
    env_kwargs: dict[str, Any] = field(hash=False)
    model: Path
    normalize: bool
    stats: Path
    train_config: Path | None

    def make_kwargs(self) -> dict[str, Any]:
        """The keyword arguments the env is made with: :func:`make_kwargs` of ``env_id`` and ``env_kwargs``."""
        return make_kwargs(self.env_id, self.env_kwargs)


def make_kwargs(env_id: str, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The keyword arguments the env of ``env_id`` is made with for ``env_kwargs``: the registered ones with
    ``env_kwargs`` over them, one level deep as Gymnasium merges them except for ``params``, a dict of rope fields
    that goes over the registered one (``{"l_dp": 2.0}`` on a task keeps its ``c_p``); and ``max_episode_steps``,
    the given one or else the registered one (if any).

    >>> make_kwargs("RopeSway-Decay1m-v0", {"scenario": "free_random", "max_episode_steps": 2000})["scenario"]
    'free_random'
    >>> make_kwargs("RopeSway-Decay1m-v0", {"params": {"l_dp": 2.0}})["params"]
    {'c_p': 0.0, 'l_dp': 2.0}
    """
    import gymnasium as gym

    import ropesway_gym  # noqa: F401  (registers the envs)

    spec = gym.spec(env_id.rpartition(":")[2])
    from ropesway_gym.evaluation.tasks import merged_params

    kwargs = merged_params(spec.kwargs, {**spec.kwargs, **env_kwargs})
    if "max_episode_steps" not in kwargs and spec.max_episode_steps is not None:
        kwargs["max_episode_steps"] = spec.max_episode_steps
    return kwargs


#: The entry point of ``RopeSway-v0``; the tasks' and training families' ids have their own, which merge ``params``
#: (``ropesway_gym.evaluation.tasks:make_<name>``).
ROPESWAY = "ropesway_gym.envs.rope_sway:RopeSwayEnv"
TASK_ENTRY = "ropesway_gym.evaluation.tasks:make_"


def rope_env_ids() -> list[str]:
    """Every registered RopeSway id."""
    import gymnasium as gym

    import ropesway_gym  # noqa: F401  (registers the envs)

    ours = (ROPESWAY, TASK_ENTRY)
    return [k for k, v in gym.registry.items() if v.entry_point == ours[0] or str(v.entry_point).startswith(ours[1])]


def is_rope_env(env_id: str) -> bool:
    """Whether ``env_id`` (``module:`` prefix allowed) is a registered RopeSway env."""

    import ropesway_gym  # noqa: F401  (registers the envs)

    return env_id.rpartition(":")[2] in rope_env_ids()


def _stats_of(model: Path) -> Path:
    """train.py's pairing: ``<prefix>model.zip`` with ``<prefix>vecnormalize.pkl`` (``best_model.zip`` with
    ``best_vecnormalize.pkl``), any other model with ``vecnormalize.pkl`` beside it."""
    prefix = model.name[: -len("model.zip")] if model.name.endswith("model.zip") else ""
    return model.with_name(prefix + "vecnormalize.pkl")


def _algo_name(name: Any) -> str:
    return canonical_algo(str(name))


def _zoo_env_dir(p: Path) -> Path | None:
    """The ``<env id>/`` folder of a folder in zoo's layout: named by the folder's ``<env id>_<N>``, or else the
    one subfolder holding a ``config.yml`` or ``args.yml`` (zoo's ``--exp-id -1`` layout, ``<algo>/<env id>/``)."""
    m = re.fullmatch(r"(.+)_\d+", p.name)
    if m and (p / m.group(1)).is_dir():
        return p / m.group(1)
    found = [
        d for d in sorted(p.iterdir()) if d.is_dir() and any((d / f).is_file() for f in ("config.yml", "args.yml"))
    ]
    return found[0] if len(found) == 1 else None


def run_files(path: str | Path, model_file: str | None = None) -> RunFiles:
    """Where the run folder ``path`` keeps its model (``model_file``, default ``model.zip`` in a ``train.py`` run,
    ``<env id>.zip`` in zoo's layout; ``best_model.zip`` in either) and its normalisation statistics, what it was
    trained on, and whether it normalised. A ``ValueError`` if ``path`` is neither layout. The files themselves
    are not checked.

    In zoo's layout the algorithm is ``args.yml``'s ``algo`` or else the parent folder's name, the env
    ``args.yml``'s ``env`` or else the folder's name, the env kwargs ``args.yml``'s ``env_kwargs`` or else
    ``config.yml``'s (zoo's enjoy reads them so), and the statistics, of every model, ``<env id>/vecnormalize.pkl``
    (zoo keeps one file: its enjoy pairs ``best_model.zip`` with it too)."""
    p = Path(path)
    if not p.is_dir():
        raise ValueError(f"path={str(p)!r} is not allowed: path must be a run folder")
    if (p / "config.yml").is_file():  # train.py's run directory
        config = read_zoo_yaml(p / "config.yml")
        if not isinstance(config, dict) or "algo" not in config:
            raise ValueError(f"path={str(p)!r} is not allowed: its config.yml has no algo (not a train.py run)")
        model = p / (model_file or "model.zip")
        hp = config.get("hyperparams") or {}
        return RunFiles(
            "train", _algo_name(config["algo"]), str(config["env"]), dict(config.get("env_kwargs") or {}), model,
            normalizes(hp.get("normalize")), _stats_of(model), p / "config.yml",
        )  # fmt: skip
    env_dir = _zoo_env_dir(p)
    if env_dir is None:
        raise ValueError(
            f"path={str(p)!r} is not allowed: a run folder must contain config.yml (a train.py run) or, in "
            "rl-baselines3-zoo's layout, <env id>.zip and <env id>/config.yml"
        )
    hp = read_zoo_yaml(env_dir / "config.yml") if (env_dir / "config.yml").is_file() else {}
    args = read_zoo_yaml(env_dir / "args.yml") if (env_dir / "args.yml").is_file() else {}
    in_run_folder = re.fullmatch(re.escape(env_dir.name) + r"_\d+", p.name) is not None  # else <algo>/<env id>/
    algo = _algo_name(args.get("algo") or (p.parent.name if in_run_folder else p.name))
    env_kwargs = args.get("env_kwargs")
    if env_kwargs is None:
        env_kwargs = hp.get("env_kwargs") or {}
    model = p / (model_file or f"{env_dir.name}.zip")
    own = p / "train_config.yml"
    return RunFiles(
        "zoo", algo, str(args.get("env") or env_dir.name), dict(env_kwargs), model, normalizes(hp.get("normalize")),
        env_dir / STATS, own if own.is_file() else None,
    )  # fmt: skip


# ----------------------------------------------------------------------------- the agent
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


class _StatsUnpickler(pickle.Unpickler):
    """``pickle.load`` that also reads statistics a run written by ``python -m ropesway_gym.rl.training`` pickled
    before :class:`ropesway_gym.rl.vec_env.FrozenRunningMeanStd` moved out of that module (as
    ``__main__.FrozenRunningMeanStd``)."""

    def find_class(self, module: str, name: str) -> Any:
        if name == "FrozenRunningMeanStd":
            from ropesway_gym.rl.vec_env import FrozenRunningMeanStd

            return FrozenRunningMeanStd
        return super().find_class(module, name)


def load_agent(
    path: str | Path,
    algo: str | None = None,
    model_file: str | None = None,
    device: str = "cpu",
    normalize: bool | None = None,
    config: EnvConfig | None = None,
) -> SB3Agent:
    """Load a trained agent: a run folder (``train.py``'s, or in rl-baselines3-zoo's layout; :func:`run_files`)
    or a bare SB3 ``.zip`` (then ``algo`` is required).

    Args:
        path: the run folder or the ``.zip``.
        algo: the algorithm; for a run folder only a check (a ``ValueError`` if the run says another).
        model_file: in a run folder, the model to load instead of the final one (``best_model.zip``).
        device: torch device.
        normalize: None: the normalisation the run says it used (a ``ValueError`` naming the statistics file if it
            is missing); for a bare ``.zip``, the statistics beside it (``<prefix>vecnormalize.pkl`` for
            ``<prefix>model.zip``, ``vecnormalize.pkl``, or zoo's ``<stem>/vecnormalize.pkl``), with a warning if
            there are none. True: the statistics are required. False: none are loaded (observations go to the
            model unnormalised, as asked: no warning).
        config: the env the agent is to run on: a ``ValueError`` unless the model takes that env's observations
            (e.g. an agent trained with ``n_history=4`` on the default env), before any episode runs.

    A model or statistics file that does not load is a ``ValueError`` naming it.
    """
    p = Path(path)
    if p.is_dir():
        run = run_files(p, model_file)
        if algo is not None and algo != run.algo:
            raise ValueError(f"algo={algo!r} is not allowed: the run in {p} was trained with {run.algo!r}")
        algo, zip_file = run.algo, run.model
        stats: Path | None = run.stats if (run.normalize if normalize is None else normalize) else None
        if stats is not None and not stats.is_file():
            why = "the run normalised (its config.yml says normalize)" if normalize is None else "normalize=True"
            raise ValueError(
                f"{stats} does not exist, and {why}: without these statistics the model sees observations on "
                f"another scale. Restore the file, or pass normalize=False to load the model without it"
            )
    elif p.suffix == ".zip" and p.is_file():
        if algo is None:
            raise ValueError(f"algo=None is not allowed for a bare model file ({p}): give one of {list(ALGO_NAMES)}")
        if model_file is not None:
            raise ValueError(f"model_file={model_file!r} is not allowed with a bare model file ({p}): it is the model")
        algo, zip_file = _algo_name(algo), p
        beside = [_stats_of(p), p.with_name("vecnormalize.pkl"), p.with_suffix("") / STATS]
        stats = next((s for s in beside if s.is_file()), None) if normalize is not False else None
        if stats is None and normalize is True:
            raise ValueError(f"normalize=True, and no statistics are beside {p}: looked for {[str(s) for s in beside]}")
        if stats is None and normalize is None:
            warnings.warn(
                f"{p}: no normalisation statistics beside it ({', '.join(s.name for s in beside[:2])} or "
                f"{beside[2].parent.name}/{STATS}): observations go to the model unnormalised, and a model trained on "
                "normalised observations then acts wrongly. Load its run folder, or pass normalize=False if it "
                "was trained without normalisation",
                UserWarning,
                stacklevel=2,
            )
    else:
        raise ValueError(f"path={str(p)!r} is not allowed: path must be a run folder or an existing .zip file")
    cls = algo_class(algo)
    if not zip_file.is_file():
        raise ValueError(f"model_file={zip_file.name!r} is not allowed: {zip_file} does not exist")
    try:
        model = cls.load(zip_file, device=device)
    except Exception as e:  # a truncated or foreign zip fails in many ways
        raise ValueError(f"{zip_file} does not load as a {algo} model ({type(e).__name__}: {e})") from e
    normalizer = None
    if stats is not None:
        try:
            with stats.open("rb") as f:
                normalizer = _StatsUnpickler(f).load()  # a VecNormalize without its venv: only its statistics
        except Exception as e:  # a truncated or foreign pickle, likewise
            raise ValueError(f"{stats} does not load as normalisation statistics ({type(e).__name__}: {e})") from e
        if not isinstance(normalizer, VecNormalize):
            raise ValueError(f"{stats} holds a {type(normalizer).__name__}, not a VecNormalize")
    if config is not None:
        check_observation(model, config, p)
    return SB3Agent(model, normalizer, name=algo.upper())


def check_observation(model: BaseAlgorithm, config: EnvConfig, path: Path) -> None:
    """A ``ValueError`` naming ``path`` unless ``model`` takes the observations of the env of ``config``."""
    from ropesway_gym.envs.rope_sway import RopeSwayEnv

    env = RopeSwayEnv(config=config)
    want, got = env.observation_space.shape, model.observation_space.shape
    env.close()
    if want != got:
        keys = {k: getattr(config, k) for k in ("observation", "n_history", "estimate", "sensor_y")}
        raise ValueError(
            f"path={str(path)!r} is not allowed here: its agent takes observations of shape {got}, and the env it is "
            f"to run on ({keys}) gives {want}. Run it on the env it was trained on (its env_kwargs)"
        )
