"""The ``ropesway`` command: every subcommand that has its own parser (train, sweep, ship, reproduce, study,
semi-active, decay-rates, building, car-trip) is reached through it and is the same command as its script
(``train.py``, ``sweep.py``, ``agents/ship.py``, ``baselines/reproduce_paper.py``, ``baselines/learned_study.py``,
``baselines/semi_active.py``, ...)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = {
    "train": "train.py", "sweep": "sweep.py", "ship": "agents/ship.py", "reproduce": "baselines/reproduce_paper.py",
    "study": "baselines/learned_study.py",
    "semi-active": "baselines/semi_active.py", "decay-rates": "baselines/decay_rates.py",
    "building": "baselines/building_benchmark.py", "car-trip": "baselines/car_trip_benchmark.py",
    "authority-budget": "baselines/authority_budget.py", "decay-objective": "baselines/decay_objective.py",
    "damping-convergence": "baselines/damping_convergence.py", "converged-plant": "baselines/converged_plant.py",
}  # fmt: skip


def _help(*argv: str) -> str:
    out = subprocess.run([sys.executable, *argv, "--help"], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout


@pytest.mark.parametrize("command", list(SCRIPTS))
def test_a_subcommand_is_its_script(command: str) -> None:
    via_cli = _help("-m", "ropesway_gym.cli", command)
    via_script = _help(SCRIPTS[command])
    strip = lambda text: text.split("\n\n", 1)[1]  # noqa: E731  (the usage lines name the program)
    assert "usage:" in via_cli and strip(via_cli) == strip(via_script)


def test_the_top_level_help_lists_every_subcommand() -> None:
    text = _help("-m", "ropesway_gym.cli")
    for command in ("list", "bench", "train", "sweep", "ship", "reproduce", "clone", "datasets", "docs", *SCRIPTS):
        assert command in text
