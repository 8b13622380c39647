"""``ropesway curves``: a run's validations, its best and final, the noise rule, and the critic's explained variance
read from its TensorBoard log."""

from __future__ import annotations

from pathlib import Path

import pytest

from ropesway_gym.experiments import curves


def _run(path: Path, rows: list[tuple[int, float, float]], ev: list[tuple[int, float]] | None = None) -> Path:
    path.mkdir(parents=True)
    (path / "learning_curve.csv").write_text(
        "timesteps,mean_return,std_return\n" + "".join(f"{t},{m},{s}\n" for t, m, s in rows)
    )
    (path / "config.yml").write_text("algo: ppo\nhyperparams:\n  n_eval_episodes: 4\n")
    if ev:
        from torch.utils.tensorboard import SummaryWriter

        w = SummaryWriter(str(path / "tb" / "PPO_1"))
        for step, value in ev:
            w.add_scalar("train/explained_variance", value, step)
        w.close()
    return path


def test_a_run_that_falls_from_its_best_beyond_the_noise_is_said_to(tmp_path: Path) -> None:
    # 4 episodes of std 10: standard error 5, so the noise band is 10
    steady = _run(tmp_path / "steady", [(0, 100.0, 10.0), (10, 120.0, 10.0), (20, 115.0, 10.0)], [(10, 0.3), (20, 0.5)])
    falling = _run(tmp_path / "falling", [(0, 100.0, 10.0), (10, 120.0, 10.0), (20, 95.0, 10.0)])
    a, b = curves.run_summary(steady), curves.run_summary(falling)
    assert (a["best"], a["best_step"], a["final"], a["standard_error"]) == (120.0, 10, 115.0, 5.0)
    assert a["within_noise"] and a["rises"]
    assert not b["within_noise"] and not b["rises"]
    assert a["explained_variance"] == [(10, pytest.approx(0.3)), (20, pytest.approx(0.5))]
    assert b["explained_variance"] == []
    result = curves.run([steady, falling], "toy", tmp_path / "out")
    md = (tmp_path / "out" / "curves_toy.md").read_text()
    assert result["within_noise"] == 1 and "1 of 2 end within the noise of their best" in md
    assert (tmp_path / "out" / "curves_toy.png").is_file()


def test_bad_input_is_refused_by_name(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="run="):
        curves.run_summary(tmp_path)
    one = _run(tmp_path / "one", [(0, 1.0, 1.0)])
    with pytest.raises(ValueError, match="at least two validations"):
        curves.run_summary(one)
    with pytest.raises(ValueError, match="name="):
        curves.run([one], "a b", tmp_path)


def test_the_noise_is_paired_over_the_validation_episodes_when_the_run_has_them(tmp_path: Path) -> None:
    """Episodes spread by +-100 and the policy loses 10 on every one: unpaired, 10 is within 2 standard errors of
    the spread; paired over the same episodes it is far outside (the differences do not vary). A file that does not
    match the curve is not used."""
    np = pytest.importorskip("numpy")
    base = np.array([-100.0, -30.0, 30.0, 100.0])
    rows = [(0, float(base.mean()), float(base.std())), (10, float(base.mean() - 10), float(base.std()))]
    run = _run(tmp_path / "run", rows)
    unpaired = curves.run_summary(run)
    assert not unpaired["paired"] and unpaired["within_noise"]
    np.savez(run / "evaluations.npz", timesteps=np.array([0, 10]), results=np.stack([base, base - 10]),
             ep_lengths=np.ones((2, 4)))  # fmt: skip
    paired = curves.run_summary(run)
    assert paired["paired"] and paired["standard_error"] == pytest.approx(0.0, abs=1e-9)
    assert not paired["within_noise"]
    noisy = base - 10 + np.array([5.0, -5.0, 5.0, -5.0])  # the loss varies by episode: paired s.e. 2.89
    np.savez(run / "evaluations.npz", timesteps=np.array([0, 10]), results=np.stack([base, noisy]),
             ep_lengths=np.ones((2, 4)))  # fmt: skip
    assert curves.run_summary(run)["standard_error"] == pytest.approx(np.std([10 - 5, 10 + 5] * 2, ddof=1) / 2)
    np.savez(run / "evaluations.npz", timesteps=np.array([0, 20]), results=np.stack([base, base - 10]),
             ep_lengths=np.ones((2, 4)))  # fmt: skip
    assert not curves.run_summary(run)["paired"]
