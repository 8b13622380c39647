"""The shipped agents in agents/ load and, deterministically on fixed seeds, reproduce their recorded evaluation."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from script_loader import load_script

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted(p.parent for p in (ROOT / "agents").glob("*/*/evaluation.json"))
ship = load_script("ship", "agents/ship.py")


def test_both_algorithms_are_shipped() -> None:
    assert {p.parent.name for p in SHIPPED} >= {"ppo", "sac"}, SHIPPED


@pytest.mark.parametrize("agent_dir", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_shipped_agent_reproduces_its_recorded_evaluation(agent_dir: Path) -> None:
    recorded = json.loads((agent_dir / "evaluation.json").read_text())
    for f in ("model.zip", "config.yml", "learning_curve.csv", "train_time.txt"):
        assert (agent_dir / f).exists(), f
    seeds = recorded["seeds"][:2]
    again = ship.evaluate(agent_dir, seeds)
    np.testing.assert_allclose(again["returns"], recorded["returns"][:2], rtol=1e-9)
    np.testing.assert_allclose(again["rms_sway"], recorded["rms_sway"][:2], rtol=1e-9)
