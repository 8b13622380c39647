"""Smoke tests of the scripts in baselines/: they run and write what the README points to."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from ropesway_gym.experiments import reproduce as repro

ROOT = Path(__file__).resolve().parents[1]
pytest.importorskip("matplotlib")
#: A line per finished run of the reproduction (reproduce_paper.run_all).
RUN_LINE = re.compile(r"^(free_vibration|resonant) / .+: max sway .+ m, final amplitude .+ m, peak damping .+", re.M)


def run_capture(*args: str) -> tuple[str, str]:
    out = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300, check=True)
    return out.stdout, out.stderr


def run(*args: str) -> str:
    return run_capture(*args)[0]


def test_reproduce_paper_quick(tmp_path: Path) -> None:
    out, err = run_capture(
        "-m", "ropesway_gym.cli", "reproduce", "--quick", "--out", str(tmp_path), "--jobs", "1", "--no-progress"
    )
    md = (tmp_path / "reproduction.md").read_text()
    assert "## Paper vs ours" in md
    assert "T1: peak damping" in md and "T2: steady max sway, no control" in md
    assert len(list(tmp_path.glob("*.png"))) >= 8
    runs = json.loads((tmp_path / "results.json").read_text())["runs"]
    assert len(RUN_LINE.findall(out)) == len(runs)  # one line per run, as it finishes
    assert "free_vibration / no control: max sway 1.6 m" in out
    assert "%|" not in err  # --no-progress: no bar
    assert "Command: `ropesway reproduce --quick --out" in md
    assert "usage:" in run("baselines/reproduce_paper.py", "--help")  # the script is the same command


@pytest.mark.parametrize("jobs", [1, 2])
def test_reproduction_reports_each_run(jobs: int, capsys: pytest.CaptureFixture[str]) -> None:
    specs = [
        repro.RunSpec("free_vibration", "control_1_t", 2.0),
        repro.RunSpec("resonant", "constant", 2.0, observation="state", damping=5e4),
    ]
    res = repro.run_all(specs, jobs, progress=True, desc="tiny")
    assert set(res) == set(specs)
    out, err = capsys.readouterr()
    assert len(RUN_LINE.findall(out)) == 2
    assert "free_vibration / controller (control_1_t): max sway 1.6 m, final amplitude" in out
    assert "resonant / passive damper, observation=state, damping=50 kN s/m: max sway" in out
    assert "tiny: 100%" in err and "2/2" in err  # the bar, on stderr


def no_runs(*args: Any, **kwargs: Any) -> Any:
    raise AssertionError("a run started before the arguments were checked")


def test_reproduction_checks_arguments_first(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(repro, "simulate", no_runs)
    with pytest.raises(SystemExit, match=re.escape("--jobs=0 is not allowed: --jobs must be >= 1")):
        repro.main(["--quick", "--jobs", "0", "--out", str(tmp_path)])
    (tmp_path / "file").write_text("")
    with pytest.raises(SystemExit, match=re.escape(f"--out={str(tmp_path / 'file')!r} is not allowed")):
        repro.main(["--quick", "--jobs", "1", "--out", str(tmp_path / "file")])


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


def test_simulate_is_the_single_env_episode_loop() -> None:
    """A reproduction run (``ropesway_gym.evaluation.episodes.rollout`` on one seed) is, bit for bit, the single-env
    loop it
    replaced: the series at the decision instants, t = 0 included."""
    import gymnasium as gym

    spec = repro.RunSpec("resonant", "control_2_t", 3.0, seed=2, observation="state", dt=0.02)
    got = repro.simulate(spec)
    config = repro.make_config(spec)
    env = gym.make("RopeSway-v0", config=config, max_episode_steps=spec.steps)
    policy = repro.make_reference("control_2_t", config)
    obs, info = env.reset(seed=2)
    series = [info]
    while True:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        series.append(info)
        if terminated or truncated:
            break
    assert len(got["t"]) == spec.steps + 1 == len(series) and not got["blowup"]
    for key, name in (("t", "t"), ("sway", "sway_mid"), ("U", "damping"), ("U_cmd", "damping_cmd")):
        assert got[key].tolist() == [i[name] for i in series], key


def test_decay_objective_runs_a_residual_agent_on_the_residual_env(tmp_path: Path) -> None:
    """``ropesway decay-objective`` (``ropesway_gym.experiments.decay_objective``) reads ``residual: true`` from an
    agent's config (so its actions mean what they meant in training) and nothing from an agent without it; it refuses
    ``--episodes 0``."""
    pytest.importorskip("rliable")  # learned_study's
    from ropesway_gym.experiments import decay_objective as obj

    (tmp_path / "res").mkdir()
    run = "algo: ppo\nenv: RopeSway-v0\n"  # train.py's config.yml, as load_agent reads it
    (tmp_path / "res" / "config.yml").write_text(run + "env_kwargs:\n  estimate: true\n  residual: true\n")
    (tmp_path / "plain").mkdir()
    (tmp_path / "plain" / "config.yml").write_text(run + "env_kwargs:\n  estimate: true\n")
    assert obj.agent_kwargs(tmp_path / "res") == {"residual": True}
    assert obj.agent_kwargs(tmp_path / "plain") == {}
    with pytest.raises(SystemExit):
        obj.main(["--episodes", "0"])
