"""baselines/benchmark.py: statistics, the constant-damper interpolation, and a tiny suite end to end."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from script_loader import load_script

pytest.importorskip("matplotlib")
pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[1]
bench = load_script("benchmark", "baselines/benchmark.py")


def test_confidence_interval_is_student_t() -> None:
    x = [1.0, 2.0, 3.0, 4.0]
    s = bench.summarise(x)
    assert s["mean"] == 2.5
    assert s["ci95"] == pytest.approx(3.182446 * np.std(x, ddof=1) / 2, rel=1e-6)  # t_{0.975, 3} = 3.1824
    d = bench.paired([2.0, 3.0, 5.0], [1.0, 2.0, 4.0])
    assert d["mean"] == pytest.approx(1.0) and d["ci95"] == pytest.approx(0.0, abs=1e-12)


def test_constant_for_same_sway_interpolates_in_log_c() -> None:
    sweep = {1e3: 1.0, 1e4: 0.5, 1e5: 0.2, 1e6: 0.3}
    assert bench.constant_for_sway(sweep, 0.75) == pytest.approx(10**3.5)
    assert bench.constant_for_sway(sweep, 1.5) == 1e3
    assert bench.constant_for_sway(sweep, 0.1) is None  # below the sweep's best: no constant reaches it


def test_tiny_suite_end_to_end(tmp_path: Path) -> None:
    args = ["--quick", "--jobs", "1", "--out", str(tmp_path), "--no-shipped", "--plant", "both"]
    shipped = ROOT / "agents" / "ppo" / "RopeSway-v0"
    if (shipped / "model.zip").exists():
        args += ["--agent", f"my_ppo={shipped}"]
    result = bench.main(args)
    md = (tmp_path / "benchmark.md").read_text()
    data = json.loads((tmp_path / "benchmark.json").read_text())
    assert set(data["table"]["zero"]) == set(bench.SUITE)
    assert data["table"]["zero"]["free_vibration"]["mean_damping"]["mean"] == 0.0
    c = data["how"]["best_constant"]
    assert data["table"][f"constant {c:g}"]["resonant"]["mean_damping"]["mean"] == pytest.approx(c, rel=1e-3)
    assert "## The paper's claim" in md and "wall time" in md
    assert (tmp_path / "benchmark_traces.png").exists() and (tmp_path / "benchmark_tradeoff.png").exists()
    if "my_ppo" in data["how"]["agents"]:
        assert len(result["paper"]["verdicts"]) == 2 * len(bench.HELD_OUT)
    # The uncontrolled rope in test 1 (c_p = 0) keeps its energy: RMS sway about 1.6 / sqrt(2) m.
    assert data["table"]["zero"]["free_vibration"]["rms_sway"]["mean"] == pytest.approx(1.6 / np.sqrt(2), rel=0.1)
    conv = json.loads((tmp_path / "benchmark_converged.json").read_text())
    assert conv["how"]["plant"] == "converged" and (tmp_path / "benchmark_converged_tradeoff.png").exists()
    # The converged plant's damper is far weaker: the same large constant damps the free vibration much less.
    paper_c = data["table"]["constant 1e+06"]["free_vibration"]["rms_sway"]["mean"]
    conv_c = conv["table"]["constant 1e+06"]["free_vibration"]["rms_sway"]["mean"]
    assert conv_c > 1.02 * paper_c
