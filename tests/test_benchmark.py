"""baselines/benchmark.py: statistics, the constant-damper interpolation, and a tiny suite end to end."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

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


PPO_DIR = bench.SHIPPED["PPO"]
#: A line per finished batch of episodes (benchmark.run_all).
LINE = re.compile(r"^(paper|converged) plant, .+ / \w+: RMS sway \d+\.\d{3} m, mean damping \d+\.\d kN s/m$", re.M)


def no_episodes(*args: Any, **kwargs: Any) -> Any:
    raise AssertionError("an episode ran before the arguments were checked")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--agent", "X=/nonexistent/path"], "--agent='X=/nonexistent/path' is not allowed: PATH '/nonexistent/path'"),
        (["--agent", f"={PPO_DIR}"], f"--agent='={PPO_DIR}' is not allowed: --agent must be NAME=PATH"),
        (["--agent", f"  ={PPO_DIR}"], "is not allowed: --agent must be NAME=PATH with a non-empty NAME"),
        (["--agent", "zero=agents/ppo/RopeSway-PaperRandom-v0_1"], "NAME 'zero' is the name of a built-in policy"),
        (["--agent", f"constant 1000={PPO_DIR}"], "NAME 'constant 1000' is the name of a built-in"),
        (["--agent", f"a={PPO_DIR}", "--agent", f"a={PPO_DIR}"], "NAME 'a' is given by an earlier --agent too"),
        (["--agent", "a=agents"], "--agent='a=agents' is not allowed: PATH 'agents' does not load"),
        (["--sweep-episodes", "0"], "--sweep-episodes=0 is not allowed"),
        (["--episodes", "0"], "--episodes=0 is not allowed"),
    ],
)
def test_bad_arguments_fail_before_any_episode(
    args: list[str], message: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(bench, "run_episodes", no_episodes)
    monkeypatch.chdir(ROOT)  # relative agent paths
    with pytest.raises(SystemExit, match=re.escape(message)):
        bench.main(["--jobs", "1", "--no-shipped", "--out", str(tmp_path / "out"), *args])
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_agent_named_like_a_shipped_one_fails_unless_left_out(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(bench, "run_episodes", no_episodes)
    with pytest.raises(SystemExit, match=re.escape("--agent='PPO=agents' is not allowed: NAME 'PPO' is the name")):
        bench.main(["--quick", "--jobs", "1", "--out", str(tmp_path), "--agent", "PPO=agents"])
    assert bench.check_agents([f"PPO={PPO_DIR}"], []) == {"PPO": str(PPO_DIR)}  # --no-shipped: the name is free


def test_unwritable_out_fails_before_any_episode(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(bench, "run_episodes", no_episodes)
    (tmp_path / "file").write_text("")
    with pytest.raises(SystemExit, match=re.escape(f"--out={str(tmp_path / 'file')!r} is not allowed")):
        bench.main(["--quick", "--jobs", "1", "--no-shipped", "--out", str(tmp_path / "file")])


def tiny_tasks() -> list[Any]:
    return [
        (name, spec, scen, seed, 1, 5, "paper")
        for name, spec in (("zero", ("zero", {})), ("constant 1e+06", ("constant", {"damping": 1e6})))
        for scen, seed in (("free_vibration", 1_000_000), ("resonant", 1_100_000))
    ]


@pytest.mark.parametrize("jobs", [1, 2])
def test_run_all_reports_each_task_and_keeps_the_order(
    jobs: int, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.syspath_prepend(str(ROOT / "baselines"))  # the pool's spawned workers import the script
    tasks = tiny_tasks()
    results = bench.run_all(tasks, jobs, progress=True, desc="tiny")
    assert [(name, scen) for name, scen, _ in results] == [(t[0], t[2]) for t in tasks]
    assert results[1][2] == bench.run_episodes(*tasks[1][1:])  # same numbers in a pool or not
    out, err = capsys.readouterr()
    assert len(LINE.findall(out)) == len(tasks)
    ep = results[3][2]["episodes"]
    line = f"RMS sway {ep['rms_sway'][0]:.3f} m, mean damping {ep['mean_damping'][0] / 1e3:.1f} kN s/m"
    assert f"paper plant, constant 1e+06 / resonant: {line}" in out
    assert "tiny: 100%" in err and f"{len(tasks)}/{len(tasks)}" in err  # the bar, on stderr


def test_tiny_suite_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["--quick", "--jobs", "1", "--out", str(tmp_path), "--no-shipped", "--plant", "both", "--no-progress"]
    shipped = bench.SHIPPED["PPO"]
    if bench.is_shipped(shipped):
        args += ["--agent", f"my_ppo={shipped}"]
    result = bench.main(args)
    out, err = capsys.readouterr()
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
    # One line per batch as it finishes (each plant: the sweep on the validation set and the suite, then the
    # policies on the suite), no progress bar.
    n_policies = 3 + len(data["how"]["agents"])
    assert len(LINE.findall(out)) == 2 * (len(data["how"]["sweep"]) + n_policies) * len(bench.SUITE) + 2 * len(
        data["how"]["sweep"]
    )
    rms = data["table"]["zero"]["resonant"]["rms_sway"]["mean"]
    assert f"paper plant, zero / resonant: RMS sway {rms:.3f} m, mean damping 0.0 kN s/m" in out
    assert "%|" not in err
    # The uncontrolled rope in test 1 (c_p = 0) keeps its energy: RMS sway about 1.6 / sqrt(2) m.
    assert data["table"]["zero"]["free_vibration"]["rms_sway"]["mean"] == pytest.approx(1.6 / np.sqrt(2), rel=0.1)
    conv = json.loads((tmp_path / "benchmark_converged.json").read_text())
    assert conv["how"]["plant"] == "converged" and (tmp_path / "benchmark_converged_tradeoff.png").exists()
    # The converged plant's damper is far weaker: the same large constant damps the free vibration much less.
    paper_c = data["table"]["constant 1e+06"]["free_vibration"]["rms_sway"]["mean"]
    conv_c = conv["table"]["constant 1e+06"]["free_vibration"]["rms_sway"]["mean"]
    assert conv_c > 1.02 * paper_c
