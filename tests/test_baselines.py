"""Smoke tests of the scripts in baselines/: they run and write what the README points to."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytest.importorskip("matplotlib")


def run(*args: str) -> str:
    out = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300, check=True)
    return out.stdout


def test_reproduce_paper_quick(tmp_path: Path) -> None:
    run("baselines/reproduce_paper.py", "--quick", "--out", str(tmp_path), "--jobs", "1")
    md = (tmp_path / "reproduction.md").read_text()
    assert "## Paper vs ours" in md
    assert "T1: peak damping" in md and "T2: steady max sway, no control" in md
    assert len(list(tmp_path.glob("*.png"))) >= 8


def test_damping_convergence_small(tmp_path: Path) -> None:
    out = tmp_path / "dc.md"
    run("baselines/damping_convergence.py", "--modes", "2", "10", "--out", str(out))
    text = out.read_text()
    assert "| 2 | 0.33" in text  # the 2-mode model's best zeta_1, about 0.33 (physics notes: > 0.3)


def test_bench_env_prints_rows() -> None:
    assert "| 2 |" in run("baselines/bench_env.py", "--modes", "2", "--steps", "50")


def test_bench_vector_quick_prints_tables() -> None:
    out = run("baselines/bench_vector.py", "--quick")
    assert "CartPoleVectorEnv" in out and "Pendulum-v1" in out


def test_profile_training_prints_shares() -> None:
    out = run("baselines/profile_training.py", "--algo", "ppo", "--timesteps", "8192")
    assert out.count("%") >= 3
