"""The policy-gradient noise diagnosis (``ropesway_gym.experiments.gradient_noise``) on a tiny PPO run: its numbers
are what they claim (a cosine of unit vectors, an SNR from the batches' gradients), and bad input is refused."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
from ropesway_gym.experiments import gradient_noise
from ropesway_gym.experiments.stamp import stamp
from ropesway_gym.rl import training as train


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    log = tmp_path_factory.mktemp("gn")
    hp = ["n_envs=2", "n_steps=32", "batch_size=64", "n_epochs=1", "eval_freq=64", "n_eval_episodes=1",
          "checkpoint_freq=64"]  # fmt: skip
    argv = ["--algo", "ppo", "--timesteps", "128", "--log-dir", str(log), "--no-progress", "--env-kwargs",
            "max_episode_steps=50", "--hyperparams", *hp]  # fmt: skip
    return train.main(argv)


def test_measures_consistency_and_the_critic_of_each_batch(tiny_run: Path) -> None:
    r = gradient_noise.measure(tiny_run / "model.zip", batches=3, gap=1)
    assert r["batch"] == 64 and r["gap"] == 1 and len(r["explained_variance"]) == 3
    lo, hi = r["cosine_min_max"]
    assert -1.0 <= lo <= r["cosine"] <= hi <= 1.0 and lo < hi  # three different batches: three different pairs
    assert np.isfinite(r["snr"]) and r["grad_norm"] > 0
    assert r["snr"] > -1.0 / 3  # the unbiased estimate is above -1/K: |mean g|^2 >= 0
    again = gradient_noise.measure(tiny_run / "model.zip", batches=3, gap=1)
    assert again["cosine"] == r["cosine"]  # seeded


def test_refuses_what_it_cannot_measure(tiny_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ValueError, match="batches=1 is not allowed"):
        gradient_noise.measure(tiny_run / "model.zip", batches=1)
    for argv, what in ((["--batches", "1"], "--batches=1"), (["--gap", "-1"], "--gap=-1")):
        with pytest.raises(SystemExit):
            gradient_noise.main([str(tiny_run / "model.zip"), "--name", "x", *argv])
        assert what in capsys.readouterr().err
    with pytest.raises(SystemExit):
        gradient_noise.main([str(tiny_run / "nothing.zip"), "--name", "x"])
    assert "no such file" in capsys.readouterr().err


def test_compares_the_runs_gradients_with_whole_episodes(tiny_run: Path) -> None:
    """``reference``: whole 50-decision episodes from their reset, 2 ropes a batch; cosines are of unit vectors and
    the run's batches are compared with their mean."""
    r = gradient_noise.measure(tiny_run / "model.zip", batches=2, gap=0, reference=2, reference_envs=2)
    assert (
        r["reference"]["steps"] == 50 and r["reference"]["envs"] == 2 and len(r["reference"]["explained_variance"]) == 2
    )
    lo, hi = r["cosine_reference_min_max"]
    assert -1.0 <= lo <= r["cosine_reference"] <= hi <= 1.0
    assert -1.0 <= r["cosine_mean_reference"] <= 1.0 and -1.0 <= r["cosine_within_reference"] <= 1.0
    assert r["cosine_within_reference"] < 1.0  # two different sets of episodes
    assert "Against whole episodes" in gradient_noise.markdown({"name": "t", "batches": 2, "gap": 0, "command": "c",
                                                                "stamp": stamp(), "models": [r]})  # fmt: skip
