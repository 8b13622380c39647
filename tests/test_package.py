"""Package structure: imports point one way, and the README's usage example runs."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PHYSICS = [
    "params", "model", "integrator", "plant", "disturbances", "sensors", "actuator", "scenarios", "reference",
    "statespace", "observer", "metrics", "tasks",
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


def test_readme_usage_example_runs() -> None:
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"## Usage\s+```python\n(.*?)```", readme, re.S)
    assert block is not None
    out = subprocess.run([sys.executable, "-c", block.group(1)], capture_output=True, text=True, cwd=ROOT, check=True)
    sway, damping = map(float, out.stdout.split())
    assert abs(sway) < 0.1 and damping == 0.0  # resonant scenario starts at rest; the damper waits out the delay


def test_readme_agent_loading_example_runs() -> None:
    readme = (ROOT / "README.md").read_text()
    usage = readme[readme.index("## Usage") : readme.index("## The model")]
    blocks = re.findall(r"```python\n(.*?)```", usage, re.S)
    assert len(blocks) == 2 and "load_agent" in blocks[1]
    code = blocks[0] + blocks[1] + "print(action.shape, action.dtype)\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.split("\n")[-2] == "(1,) float32"
