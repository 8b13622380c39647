"""train.py: hyperparameters from YAML, run directory contents, checkpoints and --resume, learned-agent loading."""

from __future__ import annotations

import json
import pickle
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")
import ropesway_gym  # noqa: F401
from ropesway_gym.rl import training as train
from ropesway_gym.rl.agents import SB3Agent, load_agent

ROOT = Path(__file__).resolve().parents[1]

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
TINY["td3"] = TINY["tqc"] = TINY["sac"]
TINY["a2c"] = ["n_envs=2", "n_steps=16", "eval_freq=128", "n_eval_episodes=1", "checkpoint_freq=128"]
TINY["recurrentppo"] = [*TINY["ppo"], "lstm_hidden_size=16"]
OFF_POLICY = ("sac", "td3", "tqc")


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


def test_hyperparams_are_the_env_entry_and_its_run_keys() -> None:
    table = yaml.safe_load((ROOT / "agents" / "hyperparams" / "ppo.yml").read_text())  # as rl_zoo3 reads it
    hp = train.load_hyperparams("ppo", "RopeSway-v0", {})
    assert hp == {**table["RopeSway-v0"], **table["ropesway_gym"]["RopeSway-v0"]}
    assert hp["gamma"] == table["RopeSway-v0"]["gamma"] != table["default"]["gamma"]
    assert hp["n_epochs"] == table["default"]["n_epochs"]  # merged into the entry by YAML's merge key
    assert train.load_hyperparams("ppo", "Pendulum-v1", {}) == {**table["default"], **table["ropesway_gym"]["default"]}
    assert train.load_hyperparams("sac", "RopeSway-v0", {"net_arch": [8]})["policy_kwargs"]["net_arch"] == [8]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("default: {policy: MlpPolicy, n_timesteps: 10, eval_freq: 5}\n", "belong in the 'ropesway_gym' entry"),
        ("default: {policy: MlpPolicy, n_timesteps: 10}\nropesway_gym: {default: {gamma: 0.9}}\n", "not run keys"),
        ("RopeSway-v0: {policy: MlpPolicy, n_timesteps: 10}\n", "no entry for env='Pendulum-v1' and no 'default'"),
    ],
)
def test_misplaced_hyperparameter_keys_are_refused(tmp_path: Path, text: str, message: str) -> None:
    (tmp_path / "ppo.yml").write_text(text)
    with pytest.raises(SystemExit, match=message):
        train.load_hyperparams("ppo", "Pendulum-v1", {}, directory=tmp_path)


def test_key_value_parsing_never_evaluates() -> None:
    assert train.parse_kv(["a=1", "b=[64, 64]", "c=random", "d=1e-3", "e=true"], "x") == {
        "a": 1,
        "b": [64, 64],
        "c": "random",
        "d": 1e-3,
        "e": True,
    }
    assert train.parse_kv(["e=__import__('os')"], "x") == {"e": "__import__('os')"}
    with pytest.raises(SystemExit, match="key=value"):
        train.parse_kv(["novalue"], "--env-kwargs")


def test_python_tags_are_refused() -> None:
    with pytest.raises(SystemExit, match="not a YAML value"):
        train.parse_kv(["e=!!python/object/apply:os.system ['true']"], "--hyperparams")


@pytest.mark.parametrize(
    ("text", "value"),
    [("1e6", 1e6), ("1e-2", 1e-2), ("3E+4", 3e4), ("-2.5e3", -2.5e3), ("1.0e-06", 1e-6), ("[1e3, 64]", [1e3, 64])],
)
def test_numbers_on_the_command_line_are_numbers(text: str, value: object) -> None:
    """YAML 1.1 reads 1e6 as a string; the command line and the yml files read it as a float."""
    got = train.parse_kv([f"k={text}"], "--env-kwargs")["k"]
    assert got == value and type(got) is type(value)


def _no_training(monkeypatch: pytest.MonkeyPatch) -> None:
    def fail(*args: object, **kwargs: object) -> None:
        raise AssertionError("training started before the configuration was refused")

    for algo in train.ALGOS.values():
        monkeypatch.setattr(algo, "learn", fail)


@pytest.mark.parametrize(
    ("algo", "extra", "key"),
    [
        ("ppo", ["--hyperparams", "ent_coef=abc"], "ent_coef"),
        ("ppo", ["--hyperparams", "ent_coef=-0.1"], "ent_coef"),
        ("ppo", ["--hyperparams", "gamma=1.5"], "gamma"),
        ("ppo", ["--hyperparams", "n_epochs=2.5"], "n_epochs"),
        ("ppo", ["--hyperparams", "learning_rate=lin_x"], "learning_rate"),
        ("ppo", ["--hyperparams", "learning_rate=.nan"], "learning_rate"),
        ("ppo", ["--hyperparams", "no_such_key=1"], "no_such_key"),
        ("ppo", ["--hyperparams", "n_envs=0"], "n_envs"),
        ("sac", ["--hyperparams", "ent_coef=often"], "ent_coef"),
        ("sac", ["--hyperparams", "tau=0"], "tau"),
        ("ppo", ["--env-kwargs", "c_max=abc"], "c_max"),
        ("ppo", ["--env-kwargs", "no_such_arg=1"], "no_such_arg"),
    ],
)
def test_bad_values_are_refused_before_training(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, algo: str, extra: list[str], key: str
) -> None:
    _no_training(monkeypatch)
    with pytest.raises(SystemExit, match=key):
        train.main(["--algo", algo, "--log-dir", str(tmp_path), "--no-progress", "--timesteps", "64", *extra])
    assert not list(tmp_path.rglob("config.yml"))  # nothing written


def test_numbers_reach_env_and_algorithm(tmp_path: Path) -> None:
    run_dir = run(tmp_path, "ppo", 128, "ent_coef=1e-2", "--env-kwargs", "c_max=1e5")
    config = yaml.safe_load((run_dir / "config.yml").read_text())
    assert config["hyperparams"]["ent_coef"] == 0.01 and config["env_kwargs"]["c_max"] == 1e5
    assert train.ALGOS["ppo"].load(run_dir / "model.zip").ent_coef == 0.01


def _sets(run_dir: Path) -> list[tuple[int, Path]]:
    return train.checkpoint_sets(run_dir / "checkpoints")


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3", "a2c", "tqc", "recurrentppo"])
def test_train_writes_run_and_resumes(tmp_path: Path, algo: str, capsys: pytest.CaptureFixture[str]) -> None:
    run_dir = run(tmp_path, algo, 256)
    for f in ("model.zip", "config.yml", "command.txt", "learning_curve.csv", "evaluations.npz", "best_model.zip"):
        assert (run_dir / f).exists(), f
    assert any((run_dir / "tb").rglob("events.out.tfevents*"))
    assert "validation at" in capsys.readouterr().out  # one line per validation
    config = yaml.safe_load((run_dir / "config.yml").read_text())
    assert config["algo"] == algo and config["env_kwargs"] == {"scenario": "random", "max_episode_steps": 50}
    sets = _sets(run_dir)
    assert len(sets) == 2 and sets[0][0] == 256  # older sets pruned; the newest is the final one
    files = {p.name for p in sets[0][1].iterdir()}
    assert {"model.zip", "manifest.json"} <= files
    assert ("replay_buffer.pkl" in files) == (algo in OFF_POLICY)
    assert ("vecnormalize.pkl" in files) == (algo not in OFF_POLICY)  # the yml's normalize

    with pytest.raises(SystemExit, match="--resume"):
        run(tmp_path, algo, 256)

    # Simulate an interruption: the final set gone, the newest one left is a periodic checkpoint.
    shutil.rmtree(sets[0][1])
    (run_dir / "model.zip").unlink()
    last = _sets(run_dir)[0][0]
    run(tmp_path, algo, 512, "--resume")
    assert f"from checkpoint step_{last:012d}" in capsys.readouterr().out
    resumed = train.algo_class(algo).load(run_dir / "model.zip")
    assert resumed.num_timesteps >= 512
    lines = (run_dir / "train_time.txt").read_text().splitlines()
    assert len(lines) == 2 and f'"from": {last}' in lines[1]
    timesteps = np.load(run_dir / "evaluations.npz")["timesteps"]
    assert np.all(np.diff(timesteps) > 0) and timesteps[-1] > last  # history continued, not restarted

    agent = load_agent(run_dir)
    assert isinstance(agent, SB3Agent) and agent.model.num_timesteps == resumed.num_timesteps
    env = gym.make("RopeSway-v0", scenario="random")
    obs, _ = env.reset(seed=0)
    a1, _ = agent.predict(obs)
    a2, _ = agent.predict(obs)
    assert a1.shape == (1,) and np.array_equal(a1, a2)


def test_on_validation_is_told_each_validation_and_can_stop_training(tmp_path: Path) -> None:
    told: list[tuple[int, float]] = []

    def prune_at_second(step: int, mean: float) -> bool:  # as sweep.py's pruner would
        told.append((step, mean))
        return len(told) < 2

    run_dir = train.main(["--algo", "ppo", "--timesteps", "1024", "--log-dir", str(tmp_path), "--no-progress",
                          "--env-kwargs", "max_episode_steps=50", "--hyperparams", *TINY["ppo"]],
                         on_validation=prune_at_second)  # fmt: skip
    history = np.load(run_dir / "evaluations.npz")
    assert [s for s, _ in told] == list(history["timesteps"]) == [128, 256]
    assert [m for _, m in told] == pytest.approx(np.mean(history["results"], axis=1).tolist())
    assert json.loads((run_dir / "train_time.txt").read_text())["to"] == 256  # stopped, and saved as finished


def test_resume_skips_a_truncated_checkpoint(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Today's fault: a truncated newest zip failed with 'No data found in the saved file', naming no file."""
    run_dir = run(tmp_path, "ppo", 256)
    (newest, path), (older, _) = _sets(run_dir)
    data = (path / "model.zip").read_bytes()
    (path / "model.zip").write_bytes(data[: len(data) // 2])
    capsys.readouterr()
    run(tmp_path, "ppo", 384, "--resume")
    out = capsys.readouterr()
    assert f"skipping step_{newest:012d}" in out.err and "model.zip" in out.err
    assert f"from checkpoint step_{older:012d}" in out.out


def test_resume_skips_a_truncated_checkpoint_even_at_its_recorded_size(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A set whose files are complete in size but do not load (corrupted) is skipped too."""
    run_dir = run(tmp_path, "ppo", 256)
    (newest, path), (older, _) = _sets(run_dir)
    size = (path / "model.zip").stat().st_size
    (path / "model.zip").write_bytes(b"\0" * size)
    capsys.readouterr()
    run(tmp_path, "ppo", 384, "--resume")
    out = capsys.readouterr()
    assert f"skipping step_{newest:012d}" in out.err and f"from checkpoint step_{older:012d}" in out.out


def test_resume_never_uses_an_incomplete_set(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Today's fault: with the newest normalisation file missing, resume went on with fresh statistics."""
    run_dir = run(tmp_path, "ppo", 256)
    (newest, path), (older, older_path) = _sets(run_dir)
    (path / "vecnormalize.pkl").unlink()
    (run_dir / "checkpoints" / ".partial_step_999").mkdir()  # what a kill during a save leaves
    with (older_path / "vecnormalize.pkl").open("rb") as f:
        count = pickle.load(f).obs_rms.count
    capsys.readouterr()
    # Resume to the older set's own step count: nothing trains, the loaded statistics are the set's.
    run(tmp_path, "ppo", older, "--resume")
    out = capsys.readouterr()
    assert f"skipping step_{newest:012d}" in out.err and "vecnormalize.pkl" in out.err
    assert f"from checkpoint step_{older:012d}" in out.out and "finished" in out.out
    assert not (run_dir / "checkpoints" / ".partial_step_999").exists()
    args = train.parse_args(["--algo", "ppo", "--log-dir", str(tmp_path), "--resume"])
    hp, env_kwargs, _ = train.resolve(args, run_dir)
    _, venv, done = train.resume_model(args, hp, env_kwargs, run_dir / "checkpoints", run_dir)
    assert done == older and venv.obs_rms.count == count  # type: ignore[attr-defined]


def test_resume_of_a_finished_run_changes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Today's fault: --resume on a finished run restarted from the last checkpoint and overwrote model.zip."""
    run_dir = run(tmp_path, "sac", 200)
    before = (run_dir / "model.zip").read_bytes()
    capsys.readouterr()
    run(tmp_path, "sac", 200, "--resume")
    assert "finished (200 steps of 200)" in capsys.readouterr().out
    assert (run_dir / "model.zip").read_bytes() == before
    assert len((run_dir / "train_time.txt").read_text().splitlines()) == 1
    run(tmp_path, "sac", 300, "--resume")  # extending it starts from its final set
    assert f"from checkpoint step_{200:012d}" in capsys.readouterr().out
    assert train.ALGOS["sac"].load(run_dir / "model.zip").num_timesteps == 300


def test_resume_without_checkpoint_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="no checkpoint"):
        run(tmp_path, "ppo", 64, "--resume")


def test_resume_with_only_broken_sets_is_an_error(tmp_path: Path) -> None:
    run_dir = run(tmp_path, "ppo", 256)
    for _, path in _sets(run_dir):
        (path / "manifest.json").unlink()
    with pytest.raises(SystemExit, match="complete and loads"):
        run(tmp_path, "ppo", 384, "--resume")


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


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_validation_gives_the_returns_evaluate_policy_gave(algo: str) -> None:
    """The validation by ``ropesway_gym.evaluation.episodes.rollout`` gives exactly what SB3's EvalCallback gave
    before: the
    float32 returns of ``evaluate_policy`` on the native vector env behind the SB3 adapter and ``VecMonitor``,
    reseeded, normalised with the training env's statistics; every time the same episodes."""
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import sync_envs_normalization

    kwargs = {"scenario": "random", "max_episode_steps": 80}
    normalize = algo == "ppo"
    hp = {"n_steps": 64, "batch_size": 64, "n_epochs": 1} if normalize else {"learning_starts": 32, "batch_size": 32}
    env = train.wrap_normalize(train.make_env("RopeSway-v0", kwargs, 2, 0, "native"), normalize, 0.99, None, True)
    model = train.ALGOS[algo]("MlpPolicy", env, seed=0, device="cpu", policy_kwargs={"net_arch": [32, 32]}, **hp)
    seed = train.VALIDATION_SEED
    old_env = train.wrap_normalize(
        train.make_env("RopeSway-v0", kwargs, 3, seed, "native"), normalize, 0.99, None, False
    )
    validate = train.rope_validation(kwargs, 3, seed)
    for _ in range(2):
        model.learn(128, reset_num_timesteps=False)
        old_env.seed(seed)
        sync_envs_normalization(model.get_env(), old_env)
        expected = evaluate_policy(model, old_env, 3, deterministic=True, return_episode_rewards=True)
        returns, lengths = validate(model)
        assert returns == expected[0] and lengths == expected[1] == [80] * 3
        assert type(returns[0]) is type(expected[0][0]) is np.float32


def test_another_env_is_validated_by_evaluate_policy(tmp_path: Path) -> None:
    """An env other than RopeSway-v0 trains and validates as before (SB3's evaluate_policy on its eval env)."""
    argv = ["--algo", "ppo", "--env", "Pendulum-v1", "--timesteps", "128", "--log-dir", str(tmp_path), "--no-progress"]
    hp = ["n_envs=2", "n_steps=64", "batch_size=64", "n_epochs=1", "eval_freq=128", "n_eval_episodes=2"]
    run_dir = train.main([*argv, "--hyperparams", *hp, "checkpoint_freq=128"])
    data = np.load(run_dir / "evaluations.npz")
    assert list(data["timesteps"]) == [128] and data["ep_lengths"].tolist() == [[200, 200]]
    assert (run_dir / "best_model.zip").exists() and (run_dir / "best_vecnormalize.pkl").exists()


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_the_same_seed_trains_the_same_run(tmp_path: Path, algo: str) -> None:
    """Same seed, same machine, same run: the networks' parameters and the validation returns of two trainings are
    bit-identical (torch on one thread, as train.py sets it; the study's ``--retrain`` relies on it)."""
    import torch

    dirs = [run(tmp_path / name, algo, 256, "--seed", "3") for name in ("a", "b")]
    params = [train.algo_class(algo).load(d / "model.zip").policy.state_dict() for d in dirs]
    assert params[0].keys() == params[1].keys()
    for key in params[0]:
        assert torch.equal(params[0][key], params[1][key]), key
    ev = [np.load(d / "evaluations.npz")["results"] for d in dirs]
    np.testing.assert_array_equal(ev[0], ev[1])
    other = run(tmp_path / "c", algo, 256, "--seed", "4")
    p4 = train.algo_class(algo).load(other / "model.zip").policy.state_dict()
    assert any(not torch.equal(params[0][k], p4[k]) for k in p4)  # the seed is what makes them equal


def test_zoo_algorithm_names_are_accepted_as_ours() -> None:
    """One name per algorithm (``recurrentppo``); zoo's ``ppo_lstm`` is read as it on every ``--algo``."""
    from ropesway_gym.experiments import study

    assert train.algo_class("ppo_lstm") is train.algo_class("recurrentppo")
    assert train.parse_args(["--algo", "ppo_lstm"]).algo == "recurrentppo"
    assert study.parse_args(["--algos", "ppo", "ppo_lstm"]).algos == ["ppo", "recurrentppo"]
    with pytest.raises(SystemExit):
        train.parse_args(["--algo", "lstm"])


def test_runs_of_other_seeds_and_sessions_train_on_other_episodes() -> None:
    """SB3 seeds a model's env ``i`` with ``seed + i`` (and again at every ``load``), so runs ``s`` and ``s + 1``
    shared all but one env's episodes and a resumed run replayed its first session's. ``seed_training_envs`` gives
    each run and session its own streams (:func:`training_seed`), away from the validation and held-out seeds, and
    they are the ones the envs' first reset uses."""
    from stable_baselines3 import PPO

    from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv

    n = 512
    starts = [train.training_seed(s, d) for s in range(5) for d in (0, 10**6)]
    ranges = [set(range(a, a + n)) for a in starts]
    assert all(a.isdisjoint(b) for i, a in enumerate(ranges) for b in ranges[i + 1 :])
    assert min(min(r) for r in ranges) > 10**7  # above every validation, held-out and dataset seed
    assert train.training_seed(3, 100) == train.training_seed(3, 100)  # a function of (seed, done) only
    env = train.make_env("RopeSway-v0", {"max_episode_steps": 50}, 2, 0, "native")
    model = PPO("MlpPolicy", env, seed=3, n_steps=8, batch_size=16, device="cpu")
    seeds = train.seed_training_envs(model, 3)
    assert seeds == [train.training_seed(3), train.training_seed(3) + 1]
    model._setup_learn(16)  # what learn() does first: reset the envs
    expected, _ = RopeSwayVectorEnv(2, 50).reset(seed=seeds)
    np.testing.assert_array_equal(model._last_obs, expected)
    old, _ = RopeSwayVectorEnv(2, 50).reset(seed=[3, 4])  # SB3's seed + i: other episodes
    assert not np.array_equal(model._last_obs, old)


def test_train_seeds_each_session(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """``train.py`` seeds the training envs of a fresh run at (seed, 0) and of a resumed one at (seed, steps done)."""
    calls: list[tuple[int, int]] = []
    real = train.seed_training_envs

    def spy(model: object, seed: int, done: int = 0) -> list[int]:
        calls.append((seed, done))
        return real(model, seed, done)

    monkeypatch.setattr(train, "seed_training_envs", spy)
    run_dir = run(tmp_path, "ppo", 256, "--seed", "7")
    assert calls == [(7, 0)]
    run(tmp_path, "ppo", 512, "--seed", "7", "--resume")
    done = train.algo_class("ppo").load(run_dir / "model.zip").num_timesteps
    assert calls[1][0] == 7 and 256 <= calls[1][1] < done
