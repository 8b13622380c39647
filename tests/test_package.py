"""Package structure: imports point one way (the README's examples: tests/test_readme.py)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PHYSICS = [
    "params", "physics.model", "physics.integrator", "physics.plant", "physics.disturbances", "devices.sensors",
    "devices.actuator", "excitation.scenarios", "physics.pde", "physics.statespace", "control.observer",
    "evaluation.metrics", "evaluation.tasks",
]  # fmt: skip


@pytest.mark.parametrize("module", PHYSICS)
def test_physics_modules_import_no_gymnasium_or_torch(module: str) -> None:
    code = (
        "import sys, importlib; importlib.import_module('ropesway_gym.' + sys.argv[1]); "
        "bad = [m for m in ('gymnasium', 'torch', 'stable_baselines3', 'pygame') if m in sys.modules]; "
        "print(','.join(bad))"
    )
    # ropesway_gym/__init__ registers the env (imports gymnasium), so load the module file on its own path.
    out = subprocess.run(
        [sys.executable, "-c", _standalone(code), module], capture_output=True, text=True, check=True, cwd=ROOT
    )
    assert out.stdout.strip() == "", f"ropesway_gym.{module} pulls in {out.stdout.strip()}"


def _standalone(code: str) -> str:
    """Import ``ropesway_gym.<module>`` without running the package's ``__init__`` (a namespace stub)."""
    src = ROOT / "src" / "ropesway_gym"
    return (
        "import sys, types; pkg = types.ModuleType('ropesway_gym'); "
        f"pkg.__path__ = [{str(src)!r}]; sys.modules['ropesway_gym'] = pkg; " + code
    )


# ----------------------------------------------------------------------------- the layers
#: The package's layers, lowest first: a module imports only from its own layer or lower ones (its imports inside
#: functions too). The package faces (``__init__.py``) are exempt; so is ``ropesway_gym`` itself, which
#: registers the ids (``rl.agents`` imports it for that).
LAYERS = (
    ("_checks", "_paths", "params"),
    ("physics",),
    ("excitation",),
    ("devices",),
    ("config",),
    ("control",),
    ("envs",),
    ("evaluation",),
    ("rl",),
    ("experiments",),
    ("cli",),
)


def _layer(dotted: str) -> int | None:
    parts = dotted.split(".")
    if parts[0] != "ropesway_gym" or len(parts) == 1:
        return None
    for i, names in enumerate(LAYERS):
        if parts[1] in names:
            return i
    raise AssertionError(f"{dotted} is in no layer of LAYERS")


def _violations(src: Path) -> list[str]:
    """Every import, in the modules under ``src`` (a ``ropesway_gym`` folder), of a higher layer than its own."""
    import ast

    bad = []
    for path in sorted(src.rglob("*.py")):
        if path.name == "__init__.py":
            continue
        module = ".".join(path.relative_to(src.parent).with_suffix("").parts)
        own = _layer(module)
        assert own is not None
        for node in ast.walk(ast.parse(path.read_text())):
            names: list[str] = []
            if isinstance(node, ast.ImportFrom) and node.module == "ropesway_gym":
                names = [f"ropesway_gym.{a.name}" for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            for n in names:
                layer = _layer(n)
                if layer is not None and layer > own:
                    bad.append(f"{module} (layer {own}) imports {n} (layer {layer})")
    return bad


def test_imports_point_down_the_layers() -> None:
    bad = _violations(ROOT / "src" / "ropesway_gym")
    assert not bad, "\n".join(bad)


def test_the_layers_check_catches_an_import_up(tmp_path: Path) -> None:
    (tmp_path / "ropesway_gym" / "physics").mkdir(parents=True)
    (tmp_path / "ropesway_gym" / "physics" / "model.py").write_text(
        "def f():\n    from ropesway_gym.control.policies import make_reference\n"
    )
    assert _violations(tmp_path / "ropesway_gym") == [
        "ropesway_gym.physics.model (layer 1) imports ropesway_gym.control.policies (layer 5)"
    ]


def test_module_paths_of_earlier_releases_still_import() -> None:
    """``from ropesway_gym.policies import make_reference`` and the other paths users call keep working: each old
    path is the very module that now holds its names."""
    import importlib

    import ropesway_gym

    for old, new in ropesway_gym.MOVED.items():
        assert importlib.import_module(f"ropesway_gym.{old}") is importlib.import_module(f"ropesway_gym.{new}"), old
    from ropesway_gym.learned import load_agent  # noqa: F401
    from ropesway_gym.policies import make_reference  # noqa: F401
    from ropesway_gym.tasks import TASKS  # noqa: F401

    from ropesway_gym.evaluation import rollout, score_task  # noqa: F401  (the old module's names)


HEAVY = ("numba", "scipy", "torch", "stable_baselines3", "ropesway_gym.config", "ropesway_gym.envs")


def test_import_registers_the_ids_and_loads_nothing_heavy() -> None:
    """``import ropesway_gym`` registers every id and imports neither numba, scipy, torch, SB3 nor the env modules
    (Gymnasium's convention: the env loads by its entry point); the env and the package's names load when used."""
    code = (
        "import sys, gymnasium as gym, ropesway_gym\n"
        f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))\n"
        "print(sum(k.startswith('RopeSway-') for k in gym.registry))\n"
        "env = gym.make('RopeSway-Decay1m-v0'); env.reset(seed=0)\n"
        "print(ropesway_gym.RopeSwayEnv.__name__, ropesway_gym.policies.__name__, 'numba' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split("\n")
    from ropesway_gym.evaluation.tasks import FAMILIES, TASKS

    assert out[0] == "[]"
    assert int(out[1]) == 1 + len(TASKS) + len(FAMILIES)
    assert out[2] == "RopeSwayEnv ropesway_gym.control.policies True"


def test_task_lengths_read_without_the_config_are_the_configs() -> None:
    """``Task.steps`` reads the decision period from ``env_kwargs`` and the env's defaults (so that registration
    builds no config); it is what the config gives, and the defaults it assumes are ``EnvConfig``'s."""
    from ropesway_gym.config import EnvConfig
    from ropesway_gym.evaluation.tasks import DEFAULT_DT, DEFAULT_FRAME_SKIP, TASKS

    assert (EnvConfig().dt, EnvConfig().frame_skip) == (DEFAULT_DT, DEFAULT_FRAME_SKIP)
    for task in [*TASKS.values(), TASKS["decay_1m"].with_seconds(300.0)]:
        assert task.steps == round(task.seconds / task.config.decision_period), task.name
    odd = TASKS["decay_1m"]
    odd = type(odd)(odd.name, odd.description, {**odd.env_kwargs, "frame_skip": 4, "dt": 0.02}, 60.0, odd.metric,
                    (5.0, 55.0))  # fmt: skip
    assert odd.steps == round(60.0 / odd.config.decision_period) == 750
