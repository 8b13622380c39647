"""train.py: hyperparameters from YAML, run directory contents, checkpoints and --resume, learned-agent loading."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from script_loader import load_script

pytest.importorskip("stable_baselines3")
import ropesway_gym  # noqa: F401
from ropesway_gym.learned import SB3Agent, load_agent

ROOT = Path(__file__).resolve().parents[1]
train = load_script("train", "train.py")

TINY = {
    "ppo": [
        "n_envs=2",
        "n_steps=64",
        "batch_size=64",
        "n_epochs=1",
        "eval_freq=128",
        "n_eval_episodes=1",
        "checkpoint_freq=128",
    ],
    "sac": [
        "learning_starts=32",
        "batch_size=32",
        "buffer_size=2000",
        "eval_freq=100",
        "n_eval_episodes=1",
        "checkpoint_freq=100",
        "net_arch=[32,32]",
    ],
}


def run(tmp_path: Path, algo: str, steps: int, *extra: str) -> Path:
    argv = [
        "--algo",
        algo,
        "--timesteps",
        str(steps),
        "--log-dir",
        str(tmp_path),
        "--no-progress",
        "--env-kwargs",
        "max_episode_steps=50",
        "--hyperparams",
        *TINY[algo],
        *extra,
    ]
    return train.main(argv)


def test_hyperparams_default_updated_by_env_entry() -> None:
    table = yaml.safe_load((ROOT / "agents" / "hyperparams" / "ppo.yml").read_text())
    hp = train.load_hyperparams("ppo", "RopeSway-v0", {})
    assert hp["gamma"] == table["RopeSway-v0"]["gamma"] != table["default"]["gamma"]
    assert "n_epochs" not in table["RopeSway-v0"] and hp["n_epochs"] == table["default"]["n_epochs"]
    assert train.load_hyperparams("ppo", "Pendulum-v1", {}) == table["default"]
    assert train.load_hyperparams("sac", "RopeSway-v0", {"net_arch": [8]})["policy_kwargs"]["net_arch"] == [8]


def test_key_value_parsing_never_evaluates() -> None:
    assert train.parse_kv(["a=1", "b=[64, 64]", "c=random", "d=1e-3"], "x") == {
        "a": 1,
        "b": [64, 64],
        "c": "random",
        "d": "1e-3",
    }
    assert train.parse_kv(["e=__import__('os')"], "x") == {"e": "__import__('os')"}
    with pytest.raises(SystemExit, match="key=value"):
        train.parse_kv(["novalue"], "--env-kwargs")


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_train_writes_run_and_resumes(tmp_path: Path, algo: str) -> None:
    run_dir = run(tmp_path, algo, 256)
    for f in ("model.zip", "config.yml", "command.txt", "learning_curve.csv", "evaluations.npz", "best_model.zip"):
        assert (run_dir / f).exists(), f
    assert any((run_dir / "tb").rglob("events.out.tfevents*"))
    config = yaml.safe_load((run_dir / "config.yml").read_text())
    assert config["algo"] == algo and config["env_kwargs"] == {"scenario": "random", "max_episode_steps": 50}
    ckpts = sorted((run_dir / "checkpoints").glob("model_*_steps.zip"))
    assert 1 <= len(ckpts) <= 2  # older checkpoints pruned
    if algo == "sac":
        assert list((run_dir / "checkpoints").glob("model_replay_buffer_*_steps.pkl"))
    else:
        assert list((run_dir / "checkpoints").glob("model_vecnormalize_*_steps.pkl"))

    with pytest.raises(SystemExit, match="--resume"):
        run(tmp_path, algo, 256)

    # Simulate an interruption: drop the final model; resume continues from the newest checkpoint.
    (run_dir / "model.zip").unlink()
    last = train.latest_checkpoint(run_dir / "checkpoints")
    assert last is not None
    run(tmp_path, algo, 512, "--resume")
    resumed = train.ALGOS[algo].load(run_dir / "model.zip")
    assert resumed.num_timesteps >= 512
    lines = (run_dir / "train_time.txt").read_text().splitlines()
    assert len(lines) == 2 and f'"from": {last[0]}' in lines[1]
    timesteps = np.load(run_dir / "evaluations.npz")["timesteps"]
    assert np.all(np.diff(timesteps) > 0) and timesteps[-1] > last[0]  # history continued, not restarted

    agent = load_agent(run_dir)
    assert isinstance(agent, SB3Agent) and agent.model.num_timesteps == resumed.num_timesteps
    env = gym.make("RopeSway-v0", scenario="random")
    obs, _ = env.reset(seed=0)
    a1, _ = agent.predict(obs)
    a2, _ = agent.predict(obs)
    assert a1.shape == (1,) and np.array_equal(a1, a2)


def test_resume_without_checkpoint_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="no checkpoint"):
        run(tmp_path, "ppo", 64, "--resume")


def test_agent_applies_saved_normalisation(tmp_path: Path) -> None:
    run_dir = run(tmp_path, "ppo", 128)
    agent = load_agent(run_dir)
    assert agent.normalizer is not None and agent.normalizer.norm_obs
    obs = gym.make("RopeSway-v0", scenario="random").reset(seed=3)[0]
    rms = agent.normalizer.obs_rms
    expected = np.clip((obs - rms.mean) / np.sqrt(rms.var + agent.normalizer.epsilon), -10, 10)
    np.testing.assert_allclose(agent.normalize(obs), expected, rtol=1e-5, atol=1e-6)
    direct, _ = agent.model.predict(expected.astype(np.float32), deterministic=True)
    np.testing.assert_array_equal(agent.predict(obs)[0], direct)


def test_load_agent_errors_name_the_parameter(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="path="):
        load_agent(tmp_path / "missing")
    with pytest.raises(ValueError, match=r"config\.yml"):
        load_agent(tmp_path)
    (tmp_path / "m.zip").write_bytes(b"")
    with pytest.raises(ValueError, match="algo=None"):
        load_agent(tmp_path / "m.zip")
