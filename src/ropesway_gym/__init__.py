"""ropesway_gym: semi-active damping of elevator rope sway as a Gymnasium environment.

``import ropesway_gym`` registers ``RopeSway-v0`` (with its native vector env for ``gym.make_vec``), the tasks and
the training families (``ropesway list``). The package's layers, lowest first (``tests/test_package.py`` checks
that imports only point down them):

* ``params``: Table 1's rope (``RopeParams``);
* ``physics``: the Galerkin and finite-element models, the integrator, the batched plants, the moving car, the
  boundary motion, the plant as an LTI model, the PDE solved independently (numpy, numba, scipy);
* ``excitation``: the building, wind and ground motion, and the scenarios that draw an episode;
* ``devices``: sensors and actuator;
* ``config``: ``EnvConfig``, every argument of the env;
* ``control``: the observer and the classical laws behind Stable-Baselines3's ``predict`` (``make_reference``);
* ``envs``: the batched core, ``RopeSwayEnv`` and ``RopeSwayVectorEnv``, rendering;
* ``evaluation``: tasks, the rollout loop, metrics, intervals;
* ``rl``: trained agents (``load_agent``), training, Optuna trials (Stable-Baselines3, torch, Optuna);
* ``experiments``: the benchmark of record (``ropesway bench``);
* ``cli``: the ``ropesway`` command.

Module paths of earlier releases (``ropesway_gym.policies``, ``ropesway_gym.learned``, ``ropesway_gym.tasks``,
...) keep working: :data:`MOVED` maps each to the module that now holds its names, which they import as.
"""

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
from types import ModuleType
from typing import Any

from gymnasium.envs.registration import register

from ropesway_gym.evaluation.tasks import TASKS, register_tasks

__version__ = "0.2.0"
__all__ = ["MOVED", "TASKS", "DampingMapping", "RopeModel", "RopeParams", "RopeSwayEnv", "RopeSwayVectorEnv",
           "policies"]  # fmt: skip

#: The package's names that load when first asked for (``ropesway_gym.RopeSwayEnv``), not at ``import ropesway_gym``
#: (which registers the ids and imports neither numba nor scipy; the envs load by their entry points, as
#: Gymnasium's own): name -> its module.
LAZY = {
    "DampingMapping": "devices.actuator", "RopeModel": "physics.model", "RopeParams": "params",
    "RopeSwayEnv": "envs.rope_sway", "RopeSwayVectorEnv": "envs.rope_sway_vector",
}  # fmt: skip


def __getattr__(name: str) -> Any:
    if name in LAZY:
        return getattr(importlib.import_module("ropesway_gym." + LAZY[name]), name)
    if name == "policies":  # the module of earlier releases
        return importlib.import_module("ropesway_gym.control.policies")
    return submodule(__name__, name)


def submodule(package: str, name: str) -> ModuleType:
    """``package.name`` imported on first use (``ropesway_gym.control.policies`` without importing it first): the
    packages' ``__getattr__``; AttributeError if there is no such module."""
    if name.startswith("__") or importlib.util.find_spec(f"{package}.{name}") is None:
        raise AttributeError(f"module {package!r} has no attribute {name!r}")
    return importlib.import_module(f"{package}.{name}")


#: Old module path (under ``ropesway_gym``) -> the module that holds its names now.
MOVED = {
    "model": "physics.model", "integrator": "physics.integrator", "converged": "physics.converged",
    "plant": "physics.plant", "statespace": "physics.statespace", "disturbances": "physics.disturbances",
    "moving": "physics.moving_model", "trip": "physics.moving_plant", "reference": "physics.pde",
    "building": "excitation.building", "wind": "excitation.wind", "ground_motion": "excitation.ground_motion",
    "scenarios": "excitation.scenarios", "sensors": "devices.sensors", "actuator": "devices.actuator",
    "observer": "control.observer", "policies": "control.policies", "core": "envs.core",
    "rendering": "envs.rendering", "tasks": "evaluation.tasks", "metrics": "evaluation.metrics",
    "learned": "rl.agents", "sb3_vec": "rl.vec_env", "trials": "rl.trials", "active": "experiments.active",
}  # fmt: skip


class _Moved(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports ``ropesway_gym.<old>`` as the module :data:`MOVED` names (the same module object)."""

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> importlib.machinery.ModuleSpec | None:
        moved = name.startswith("ropesway_gym.") and name.removeprefix("ropesway_gym.") in MOVED
        return importlib.util.spec_from_loader(name, self) if moved else None

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        return importlib.import_module("ropesway_gym." + MOVED[spec.name.removeprefix("ropesway_gym.")])

    def exec_module(self, module: ModuleType) -> None:
        pass


if not any(isinstance(f, _Moved) for f in sys.meta_path):
    sys.meta_path.append(_Moved())

register(
    id="RopeSway-v0",
    entry_point="ropesway_gym.envs.rope_sway:RopeSwayEnv",
    vector_entry_point="ropesway_gym.envs.rope_sway_vector:RopeSwayVectorEnv",
    max_episode_steps=2000,
)
register_tasks()  # the tasks and training families of ropesway_gym.evaluation.tasks
