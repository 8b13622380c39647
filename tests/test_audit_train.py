"""The fault audit of issue 29, training: a malformed checkpoint manifest is skipped like a truncated zip, a run
without its config.yml is not resumed, one training run per run folder (a lock), and a sweep's training child dies
with its worker."""

from __future__ import annotations

import importlib
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")
from test_train import _sets, run  # the tiny PPO runs of tests/test_train.py

from ropesway_gym.rl import training as train


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished 256-step PPO run with two checkpoint sets (its log folder); tests use copies (:func:`fresh`)."""
    log_dir = tmp_path_factory.mktemp("trained")
    run(log_dir, "ppo", 256)
    return log_dir


@pytest.fixture
def fresh(trained: Path, tmp_path: Path) -> tuple[Path, Path]:
    """A copy of the trained run: (log folder, run folder)."""
    log_dir = tmp_path / "log"
    shutil.copytree(trained, log_dir)
    return log_dir, log_dir / "ppo" / "RopeSway-v0_s0"


@pytest.mark.parametrize("text", ["{}", "[]", "null", '{"num_timesteps": 256, "files": []}', '{"files": {}}'])
def test_resume_skips_a_set_whose_manifest_is_no_manifest(
    fresh: tuple[Path, Path], text: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """Bug 2: `{}` or `[]` in the newest set's manifest.json was a raw KeyError / TypeError, and the intact older
    set was never tried."""
    log_dir, run_dir = fresh
    (newest, path), (older, _) = _sets(run_dir)
    (path / "manifest.json").write_text(text)
    capsys.readouterr()
    run(log_dir, "ppo", older, "--resume")  # to the older set's own steps: nothing trains
    out = capsys.readouterr()
    assert f"skipping step_{newest:012d}" in out.err and str(path / "manifest.json") in out.err
    assert "is not a manifest" in out.err and f"from checkpoint step_{older:012d}" in out.out


@pytest.mark.parametrize("text", [None, "", "[]", "algo: ppo\n"])
def test_resume_refuses_a_run_without_its_config(fresh: tuple[Path, Path], text: str | None) -> None:
    """Bug 3: with config.yml deleted, resume went on with the yml's defaults (512 envs instead of the run's 2, ...)
    and rewrote config.yml with them; an empty config.yml was a raw TypeError."""
    log_dir, run_dir = fresh
    config = run_dir / "config.yml"
    config.unlink()
    if text is not None:
        config.write_text(text)
    message = "does not exist" if text is None else "is not a run's configuration"
    with pytest.raises(SystemExit, match=rf"--resume: {config}.* {message}"):
        run(log_dir, "ppo", 384, "--resume")
    assert (config.read_text() if config.exists() else None) == text  # left as it was
    assert _sets(run_dir)[0][0] == 256


def test_resume_refuses_another_env(fresh: tuple[Path, Path]) -> None:
    log_dir, _ = fresh
    with pytest.raises(SystemExit, match=r"--env='RopeSway-Decay1m-v0' is not allowed with --resume: .*'RopeSway-v0'"):
        run(log_dir, "ppo", 384, "--resume", "--env", "RopeSway-Decay1m-v0", "--run-name", "RopeSway-v0_s0")


def test_a_run_folder_takes_one_training_run_at_a_time(tmp_path: Path) -> None:
    """Bug 4: two train.py --run-name same started at once both trained into one folder: the guard looked only for
    checkpoints. The folder's lock refuses the second, naming the folder and the first's pid; nothing is written."""
    run_dir = tmp_path / "ppo" / "RopeSway-v0_s0"
    with train.RunLock(run_dir):
        with pytest.raises(SystemExit, match=rf"{run_dir} is in use: another training run \(pid {os.getpid()}\)"):
            run(tmp_path, "ppo", 128)
        assert sorted(p.name for p in run_dir.iterdir()) == [".lock"]
    assert (run(tmp_path, "ppo", 128) / "model.zip").is_file()  # released: the folder trains


def test_the_lock_is_held_by_another_process_until_it_ends(tmp_path: Path) -> None:
    code = (
        "import sys, time; from pathlib import Path; from ropesway_gym.rl.training import RunLock\n"
        "with RunLock(Path(sys.argv[1])): print('locked', flush=True); time.sleep(60)"
    )
    holder = subprocess.Popen([sys.executable, "-c", code, str(tmp_path)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "locked\n"
        with pytest.raises(SystemExit, match=rf"pid {holder.pid}\)"), train.RunLock(tmp_path):
            pass
    finally:
        holder.kill()  # kill -9: the kernel releases the lock
        holder.wait()
    with train.RunLock(tmp_path):
        pass


CHILD = (
    "import sys, time; from ropesway_gym.rl.training import die_with_parent\n"
    "die_with_parent(); open(sys.argv[1], 'w').close(); time.sleep(60)"
)
PARENT = (
    "import os, subprocess, sys, time\n"
    "env = {**os.environ, sys.argv[1]: str(os.getpid())}\n"
    "child = subprocess.Popen([sys.executable, '-c', sys.argv[2], sys.argv[3]], env=env)\n"
    "print(child.pid, flush=True); time.sleep(120)"
)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="a parent-death signal is Linux's")
def test_a_training_child_dies_with_its_killed_parent(tmp_path: Path) -> None:
    """Bug 5: a sweep worker killed with kill -9 left its train.py child training on as an orphan, and the retry
    started a second training of the same folder. With DIE_WITH_PARENT (sweep.py's grid sets it) the child ends."""
    ready = tmp_path / "ready"
    parent = subprocess.Popen(
        [sys.executable, "-c", PARENT, train.DIE_WITH_PARENT, CHILD, str(ready)], stdout=subprocess.PIPE, text=True
    )
    assert parent.stdout is not None
    child = int(parent.stdout.readline())
    deadline = time.time() + 60
    while not ready.exists():  # the child has asked for the signal
        assert time.time() < deadline and _alive(child), "the child did not start"
        time.sleep(0.1)
    os.kill(parent.pid, signal.SIGKILL)  # the parent alone, not its process group
    parent.wait()
    deadline = time.time() + 10
    while _alive(child) and time.time() < deadline:
        time.sleep(0.1)
    alive = _alive(child)
    if alive:
        os.kill(child, signal.SIGKILL)
    assert not alive, "the child outlived its parent"


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, reaped by init later, counts as ended)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] != "Z"
    except (FileNotFoundError, IndexError):
        return False


def test_sweep_grid_asks_its_training_children_to_die_with_it(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:

    pytest.importorskip("optuna")
    sweep = importlib.import_module("ropesway_gym.experiments.sweep")
    seen = {}

    def grid_worker(*args: object, **kwargs: object) -> dict[str, dict[str, int]]:
        seen["env"] = os.environ.get(train.DIE_WITH_PARENT)
        return {}

    monkeypatch.setattr(sweep.trials, "grid_worker", grid_worker)
    monkeypatch.delenv(train.DIE_WITH_PARENT, raising=False)
    sweep.main(["grid", "--storage", f"sqlite:///{tmp_path / 'db.sqlite'}", "--runs", str(tmp_path / "runs")])
    assert seen["env"] == str(os.getpid())


@pytest.fixture(scope="module")
def history_4(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny PPO run trained with n_history=4: observations of 4 x 3 readings + the previous action, 13 numbers."""
    log_dir = tmp_path_factory.mktemp("h4")
    return run(log_dir, "ppo", 128, "--env-kwargs", "max_episode_steps=50", "n_history=4")


def test_an_agent_is_checked_against_the_env_it_is_to_run_on(history_4: Path) -> None:
    """Bug 6: an agent trained with n_history=4 passed the up-front check of baselines/benchmark.py (retired: ``ropesway
    bench``) and crashed 40 s later with a raw numpy broadcast error (25 vs 13 numbers), losing the episodes run."""
    from ropesway_gym.config import EnvConfig
    from ropesway_gym.rl.agents import load_agent

    load_agent(history_4, config=EnvConfig(n_history=4))
    with pytest.raises(ValueError, match=r"takes observations of shape \(13,\), and the env .* gives \(25,\)"):
        load_agent(history_4, config=EnvConfig())


@pytest.mark.parametrize("script", ["building", "car_trip"])
def test_benchmarks_refuse_an_agent_that_does_not_fit_before_any_episode(
    history_4: Path, script: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``ropesway building`` and ``ropesway car-trip`` (``ropesway bench``: the next test)."""
    import importlib

    from ropesway_gym.evaluation import episodes

    def no_episodes(*args: object, **kwargs: object) -> None:
        raise AssertionError("an episode ran before the agent was refused")

    module = importlib.import_module(f"ropesway_gym.experiments.{script}")
    monkeypatch.setattr(episodes, "rollout", no_episodes)
    for name in ("rollout", "rms_episodes", "episodes", "run_all", "sway_scores", "score_task"):
        if hasattr(module, name):
            monkeypatch.setattr(module, name, no_episodes)
    with pytest.raises(ValueError, match=r"shape \(13,\).* gives \(2[57],\)"):
        module.main(["--agent", f"H4={history_4}", "--quick", "--out", str(tmp_path)])


def test_bench_runs_an_agent_with_the_history_it_was_trained_with(history_4: Path) -> None:
    """Bug 6 in ``ropesway bench`` (which retired baselines/benchmark.py): the n_history=4 agent is not refused but
    run with its own 4-reading history (``bench.INTERFACE``) on each task of its plant, its observation checked
    against the task's env when it is built; on the default 8-reading env it would not fit (25 vs 13 numbers)."""
    from ropesway_gym.experiments import bench

    for name in ("paper_test1", "paper_ood"):
        config = bench.BENCH[name].task.config
        assert config.n_history == 8
        assert bench.runs_on(history_4, config) is None
        agent, cfg = bench.build(bench.Row("H4", "agent", path=str(history_4)), config)
        assert cfg.n_history == 4 and agent.model.observation_space.shape == (13,)
        assert cfg.replace(n_history=8) == config  # only its interface differs from the task's env


@pytest.mark.parametrize("vec_env", ["dummy", "native"])
def test_params_on_a_registered_id_go_over_its_params(vec_env: str) -> None:
    """Weak spot: on RopeSway-Decay1m-v0, params={"l_dp": 2.0} replaced the registered params whole, so the task's
    c_p = 0 silently became Table 1's 0.0315."""
    from ropesway_gym.rl.agents import make_kwargs

    assert make_kwargs("RopeSway-Decay1m-v0", {"params": {"l_dp": 2.0}})["params"] == {"c_p": 0.0, "l_dp": 2.0}
    env = train.make_env("RopeSway-Decay1m-v0", {"params": {"l_dp": 2.0}}, 1, 0, vec_env)
    rope = env.get_attr("params")[0] if vec_env == "dummy" else env.venv.env.config.rope  # type: ignore[attr-defined]
    env.close()
    assert (rope.c_p, rope.l_dp) == (0.0, 2.0)


def test_gym_make_of_a_registered_id_merges_params_over_its_own() -> None:
    """Issue 29: gym.make("RopeSway-Decay1m-v0", params={...}) replaced the id's params whole (Gymnasium merges kwargs
    one level deep), so the task's c_p = 0 became Table 1's 0.0315; the ids' entry points now merge them, in the single
    and the vector env alike, and a RopeParams given whole is kept."""
    import gymnasium as gym

    from ropesway_gym.params import RopeParams

    env = gym.make("RopeSway-Decay1m-v0", params={"l_dp": 2.0})
    assert (env.unwrapped.params.c_p, env.unwrapped.params.l_dp) == (0.0, 2.0)  # type: ignore[attr-defined]
    env.close()
    venv = gym.make_vec("RopeSway-Decay1m-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        params={"l_dp": 2.0})  # fmt: skip
    assert (venv.config.rope.c_p, venv.config.rope.l_dp) == (0.0, 2.0)  # type: ignore[attr-defined]
    venv.close()
    whole = gym.make("RopeSway-Decay1m-v0", params=RopeParams(l_dp=2.0))
    assert whole.unwrapped.params.c_p == RopeParams().c_p  # type: ignore[attr-defined]
    whole.close()
    assert gym.spec("RopeSway-Decay1m-v0").kwargs["params"] == {"c_p": 0.0, "l_dp": 1.0}  # the registry untouched


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--hyperparams", "net_arch=abc"], "net_arch='abc' is not allowed: net_arch must be a list of layer sizes"),
        (["--hyperparams", "net_arch=[64,x]"], "net_arch=\\[64, 'x'\\] is not allowed"),
        (["--hyperparams", "normalize={nope: 1}"], "normalize={'nope': 1} is not allowed: .*; not \\['nope'\\]"),
        (["--env", "NoSuchEnv-v0"], "--env='NoSuchEnv-v0' is not allowed: --env must be a registered id"),
    ],
)
def test_bad_training_settings_are_named_before_anything_is_built(
    tmp_path: Path, extra: list[str], message: str
) -> None:
    """Weak spots: net_arch=abc was reported as '...: empty' after a dump of every hyperparameter; normalize={nope: 1}
    and --env NoSuchEnv-v0 ended in tracebacks."""
    with pytest.raises(SystemExit, match=f"^{message}"):
        train.main(["--algo", "ppo", "--log-dir", str(tmp_path), "--no-progress", "--timesteps", "64", *extra])
    assert not list(tmp_path.rglob("config.yml"))


def test_resume_with_a_history_that_does_not_load_names_it(fresh: tuple[Path, Path]) -> None:
    """Weak spot: an empty evaluations.npz crashed resume."""
    log_dir, run_dir = fresh
    (run_dir / "evaluations.npz").write_bytes(b"")
    with pytest.raises(SystemExit, match=rf"--resume: {run_dir / 'evaluations.npz'} does not load"):
        run(log_dir, "ppo", 384, "--resume")


def test_resume_with_env_kwargs_that_change_the_observation_blames_them(fresh: tuple[Path, Path]) -> None:
    """Weak spot: incompatible --env-kwargs on resume blamed the (intact) checkpoints."""
    log_dir, run_dir = fresh
    with pytest.raises(SystemExit, match=r"--resume: the env is not the one .* --env-kwargs must not change"):
        run(log_dir, "ppo", 384, "--resume", "--env-kwargs", "n_history=4")
    assert len(_sets(run_dir)) == 2


@pytest.mark.parametrize(
    ("file", "content", "message"),
    [
        ("vecnormalize.pkl", b"\x80\x04garbage", r"vecnormalize.pkl does not load as normalisation statistics"),
        ("model.zip", b"PK\x03\x04 not a zip", r"model.zip does not load as a ppo model"),
        ("config.yml", b"algo: [unclosed", r"config.yml does not read as YAML"),
        ("config.yml", b"", r"its config.yml has no algo"),
    ],
)
def test_load_agent_names_the_file_that_does_not_load(
    fresh: tuple[Path, Path], file: str, content: bytes, message: str
) -> None:
    """Weak spot: a corrupt vecnormalize.pkl, bad YAML or an empty config.yml gave raw errors that named no file."""
    from ropesway_gym.rl.agents import load_agent

    _, run_dir = fresh
    (run_dir / file).write_bytes(content)
    with pytest.raises(ValueError, match=rf"{run_dir}.*{message}"):
        load_agent(run_dir)


def test_resuming_a_run_as_another_algorithm_says_whose_run_it_is(fresh: tuple[Path, Path]) -> None:
    """Weak spot: a PPO run resumed as SAC was refused only indirectly (no checkpoint under sac/)."""
    log_dir, run_dir = fresh
    with pytest.raises(SystemExit, match=rf"RopeSway-v0_s0 is a run of another --algo in \['{run_dir}'\]"):
        train.main(["--algo", "sac", "--log-dir", str(log_dir), "--resume", "--no-progress"])
