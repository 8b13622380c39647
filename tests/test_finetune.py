"""``ropesway train --init-from RUN``: a run started from another run's policy (a clone of the negative-stiffness
law), its observation statistics frozen, validated at step 0, with the actor held for ``actor_hold`` steps."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
import torch

pytest.importorskip("stable_baselines3")
from ropesway_gym.evaluation.episodes import config_and_steps, rollout
from ropesway_gym.rl import imitation
from ropesway_gym.rl import training as train
from ropesway_gym.rl.agents import load_agent, make_kwargs

ENV = "RopeSway-DecayEstimate-v0"
TINY = ["n_envs=2", "n_steps=64", "batch_size=64", "n_epochs=2", "eval_freq=128", "n_eval_episodes=1",
        "checkpoint_freq=128"]  # fmt: skip


@pytest.fixture(scope="module")
def clone(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("clone") / "bc"
    imitation.clone(out, ENV, "ppo", rounds=0, steps=60, n_envs=2, epochs=5, seed=0, say=lambda s: None)
    return out


def _train(tmp_path: Path, clone: Path, steps: int, *hp: str, name: str = "ft") -> Path:
    argv = ["--algo", "ppo", "--env", ENV, "--timesteps", str(steps), "--log-dir", str(tmp_path), "--run-name", name,
            "--no-progress", "--init-from", str(clone), "--env-kwargs", "max_episode_steps=50",
            "--hyperparams", *TINY, *hp]  # fmt: skip
    return train.main(argv)


def _actor(policy: torch.nn.Module) -> dict[str, torch.Tensor]:
    return {k: v for k, v in policy.state_dict().items() if "policy_net" in k or "action_net" in k}


def test_a_held_actor_stays_the_clone_while_the_critic_learns(tmp_path: Path, clone: Path) -> None:
    """With the actor held for the whole run, the final actor is the clone's, bit for bit, and its exploration is the
    new run's ``log_std_init``; the critic moved; the observation statistics are the clone's, unmoved; the first
    validation is at step 0 and is the clone's own return on the validation episodes."""
    run = _train(tmp_path, clone, 256, "actor_hold=100000", "log_std_init=-2.5")
    start, end = load_agent(clone), load_agent(run)
    for k, v in _actor(start.model.policy).items():
        assert torch.equal(v, _actor(end.model.policy)[k]), k
    assert torch.allclose(end.model.policy.log_std, torch.tensor(-2.5))
    values = [k for k in start.model.policy.state_dict() if "value" in k]
    assert values and any(not torch.equal(start.model.policy.state_dict()[k], end.model.policy.state_dict()[k])
                          for k in values)  # fmt: skip
    assert start.normalizer is not None and end.normalizer is not None
    np.testing.assert_array_equal(end.normalizer.obs_rms.mean, start.normalizer.obs_rms.mean)
    np.testing.assert_array_equal(end.normalizer.obs_rms.var, start.normalizer.obs_rms.var)
    history = np.load(run / "evaluations.npz")
    assert history["timesteps"][0] == 0
    config, steps = config_and_steps(make_kwargs(ENV, {"max_episode_steps": 50}))
    own = rollout(start, config, [train.VALIDATION_SEED], steps).total("reward", dtype=np.float32)
    assert history["results"][0] == pytest.approx(own)


def test_a_released_actor_learns(tmp_path: Path, clone: Path) -> None:
    """Without the hold the actor moves from the first update (the check above can fail)."""
    run = _train(tmp_path, clone, 256, name="free")
    start, end = load_agent(clone), load_agent(run)
    assert any(not torch.equal(v, _actor(end.model.policy)[k]) for k, v in _actor(start.model.policy).items())
    with (run / "vecnormalize.pkl").open("rb") as f:
        assert isinstance(pickle.load(f).obs_rms, train.FrozenRunningMeanStd)


def test_init_from_refuses_what_does_not_fit(tmp_path: Path, clone: Path) -> None:
    with pytest.raises(SystemExit, match=r"--init-from.*observations of shape"):
        train.main(["--algo", "ppo", "--timesteps", "128", "--log-dir", str(tmp_path), "--no-progress",
                    "--init-from", str(clone), "--hyperparams", *TINY])  # fmt: skip
    with pytest.raises(SystemExit, match=r"--init-from.*SAC"):
        train.main(["--algo", "sac", "--env", ENV, "--timesteps", "128", "--log-dir", str(tmp_path), "--no-progress",
                    "--init-from", str(clone)])  # fmt: skip
    with pytest.raises(SystemExit, match="--init-from is not allowed with --resume"):
        train.main(["--algo", "ppo", "--env", ENV, "--resume", "--init-from", str(clone)])
    with pytest.raises(SystemExit, match="actor_hold"):
        _train(tmp_path, clone, 128, "actor_hold=-1", name="bad")
    with pytest.raises(SystemExit, match=r"--init-from.*network"):
        _train(tmp_path, clone, 128, "net_arch=[8]", name="small")


def test_the_clone_setups_start_from_their_clone_and_train_ppo_only(tmp_path: Path) -> None:
    """The study's ``decay_clone*`` runs start from ``INIT_FROM``'s clone (a resumed run from its checkpoint), on
    their variant's observation; the other algorithms have no run there."""
    from ropesway_gym.experiments import study, study_runs

    for setup, clone_dir in study.INIT_FROM.items():
        argv = study.train_argv(setup, "ppo", 0, 1000, tmp_path / setup, "s0", {})
        assert argv[argv.index("--init-from") + 1] == str(study.ROOT / clone_dir)
        assert study.has_budget(setup, "ppo") and not study.has_budget(setup, "sac")
        (tmp_path / setup / "ppo" / "s0" / "checkpoints" / "step_000000000500").mkdir(parents=True)
        resumed = study.train_argv(setup, "ppo", 0, 1000, tmp_path / setup, "s0", {})
        assert "--resume" in resumed and "--init-from" not in resumed
    assert study.train_env_kwargs("decay_clone_amplitude")["estimate_scale"] == "amplitude"
    # the wind clone's set-up: wind_estimate's training and test episodes, whole training episodes per update
    assert study.train_env_kwargs("wind_clone_long") == study.train_env_kwargs("wind_estimate")
    assert study.TASK_SETUPS["wind_clone_long"] == study.TASK_SETUPS["wind_estimate"]
    assert study.TASK_TESTS["wind_clone_long"] == study.TASK_TESTS["wind_estimate"]
    hp = study.BUDGETS["wind_clone_long"]["ppo"][1]
    assert hp["n_steps"] == study.train_env_kwargs("wind_clone_long")["max_episode_steps"] and hp["gae_lambda"] == 1
    assert "wind_clone_long" in study.NOT_SHIPPED and "wind_clone_long" not in study.DECAY_SETUPS
    # the wind search's recipe: the same episodes, tests and clone, shipped to wind_estimate's folder
    final = "wind_clone_final"
    assert study.train_env_kwargs(final) == study.train_env_kwargs("wind_estimate")
    assert study.TASK_SETUPS[final] == study.TASK_SETUPS["wind_estimate"]
    assert study.TASK_TESTS[final] == study.TASK_TESTS["wind_estimate"]
    assert study.INIT_FROM[final] == study.INIT_FROM["wind_clone_long"]
    assert final not in study.NOT_SHIPPED and study_runs.SHIP_AS[final] == study_runs.SHIP_AS["wind_estimate"]
    assert "--init-from" not in study.train_argv("decay_estimate", "ppo", 0, 1000, tmp_path / "other", "s0", {})


def test_the_finetune_report_scores_each_run(tmp_path: Path, clone: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """``ropesway clone --finetune``: each run's settings, validation history and score, a run cut short scored by
    its newest checkpoint; the table says so. (The scoring itself, ``score``, is the benchmark's ``score_task``:
    here a stand-in that records which model it was given.)"""
    from ropesway_gym.experiments import clone as experiment

    given: list[tuple[object, object]] = []

    def score(path: Path | None, quick: bool = False, model_file: str | None = None) -> dict[str, object]:
        given.append((path, model_file))
        z = 0.007 if path is None else 0.0035
        return {"zeta_eq": z, "low": z, "high": z, "values": [z, z], "mean_damping": 1e5}

    monkeypatch.setattr(experiment, "score", score)
    done = _train(tmp_path, clone, 256, "gae_lambda=1.0", name="done")
    cut = _train(tmp_path, clone, 256, name="cut")
    (cut / "model.zip").unlink()
    result = experiment.finetune_report([done, cut], tmp_path / "out", quick=True, say=lambda s: None)
    a, b = result["runs"]
    assert a["model"] == "model.zip" and b["model"].startswith("checkpoints/step_")
    assert a["settings"]["gae_lambda"] == 1.0 and a["init_from"] == str(clone)
    assert a["validation"]["steps"][0] == 0 and a["fraction"] == pytest.approx(0.5)
    assert given == [(None, None), (done, None), (done, "best_model.zip"), (cut, b["model"]), (cut, "best_model.zip")]
    assert a["best"]["fraction"] == pytest.approx(0.5)
    text = (tmp_path / "out" / "finetune.md").read_text()
    assert "| done | clone | 2 x 64 | 0.995 | 1.0 |" in text and "| 0.50 |" in text
    (tmp_path / "empty").mkdir()
    with pytest.raises(Exception, match=r"config\.yml|no model\.zip"):
        experiment.finetune_report([tmp_path / "empty"], tmp_path / "out2", quick=True, say=lambda s: None)


def test_the_linear_schedule_never_goes_negative() -> None:
    """SB3's remaining fraction is negative in the last update of a run whose rollouts overshoot its budget: the
    learning rate there is 0, not an ascent (a fine-tuned PPO lost half its validation return to that update)."""
    lr = train.linear_schedule(3e-4)
    assert lr(1.0) == pytest.approx(3e-4) and lr(0.5) == pytest.approx(1.5e-4)
    assert lr(-0.056) == 0.0 and lr(0.0) == 0.0


def test_statistics_pickled_under_main_still_load(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A run trained by ``python -m ropesway_gym.rl.training`` (the study's command) before the frozen statistics'
    class moved out of that module pickled it as ``__main__.FrozenRunningMeanStd``: ``load_agent``'s unpickler
    still reads it (a plain ``pickle.load`` in another program does not)."""
    import sys

    from ropesway_gym.rl import agents
    from ropesway_gym.rl.vec_env import FrozenRunningMeanStd

    main = sys.modules["__main__"]
    monkeypatch.setattr(FrozenRunningMeanStd, "__module__", "__main__")
    monkeypatch.setattr(main, "FrozenRunningMeanStd", FrozenRunningMeanStd, raising=False)
    rms = FrozenRunningMeanStd(shape=(3,))
    rms.mean[:] = 2.0
    blob = pickle.dumps(rms)
    monkeypatch.undo()
    assert b"__main__" in blob
    with pytest.raises(AttributeError):
        pickle.loads(blob)
    import io

    back = agents._StatsUnpickler(io.BytesIO(blob)).load()
    assert isinstance(back, FrozenRunningMeanStd) and back.mean.tolist() == [2.0, 2.0, 2.0]
