"""Shipped agents in rl-baselines3-zoo's layout, and ``load_agent`` reading zoo runs with their normalisation.

rl_zoo3 runs in subprocesses: importing it patches Gymnasium's ``TimeLimit`` for the whole process, which the other
tests must not see.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import warnings
from collections import OrderedDict
from pathlib import Path

import numpy as np
import pytest
import yaml

from ropesway_gym.experiments import ship

pytest.importorskip("stable_baselines3")
from ropesway_gym.rl.agents import PROJECT_KEYS, ZooLoader, load_agent, normalizes, read_zoo_yaml, run_files

ROOT = Path(__file__).resolve().parents[1]
ENV = "RopeSway-v0"
#: The training family of the shipped paper-plant agents (``ropesway_gym.evaluation.tasks.FAMILIES["paper_random"]``).
SHIPPED_ENV = "RopeSway-PaperRandom-v0"
#: As tests/test_agents.py: the allowed closed-loop deviation, in units of the measured 1-ulp spread.
SAFETY = 10.0
#: The unit roundoff of float32.
U32 = 2.0**-24


def run(cmd: list[str], cwd: Path) -> str:
    done = subprocess.run([sys.executable, *cmd], capture_output=True, text=True, timeout=600, cwd=cwd)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
    return done.stdout


@pytest.fixture(scope="module")
def zoo_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny PPO run of zoo's own, normalised (zoo's string form of ``normalize``), in zoo's layout."""
    pytest.importorskip("rl_zoo3")
    folder = tmp_path_factory.mktemp("zoo")
    hyperparams = [
        'normalize:"dict(norm_obs=True, norm_reward=False)"',
        "n_steps:64",
        "batch_size:64",
        "n_epochs:1",
        "env_kwargs:dict(scenario='random', max_episode_steps=100)",
        "policy_kwargs:dict(net_arch=[16])",
    ]
    run(["-m", "rl_zoo3.train", "--algo", "ppo", "--env", ENV, "--gym-packages", "ropesway_gym", "-n", "256",
         "--hyperparams", *hyperparams, "-f", str(folder), "--seed", "0", "--eval-freq", "-1", "--num-threads", "1",
         "--log-interval", "-2", "--device", "cpu"], folder)  # fmt: skip
    path = folder / "ppo" / f"{ENV}_1"
    assert (path / f"{ENV}.zip").is_file() and (path / ENV / "vecnormalize.pkl").is_file()
    return path


# ----------------------------------------------------------------------------- zoo's enjoy on the shipped agents
def test_zoo_enjoy_runs_the_shipped_ppo_with_its_normalisation(tmp_path: Path) -> None:
    """``python -m rl_zoo3.enjoy --env RopeSway-PaperRandom-v0 -f agents --exp-id 1`` finds the shipped PPO of its
    training family, loads its statistics and prints, for seed 20000, the return ``evaluation.json`` records.

    The tolerance adds three bounds. The printed return has 2 decimals (0.005). Enjoy adds the float32 rewards of
    the vector env in float32: each reward rounded once and each of the n sums once, every partial sum at most the
    whole in size because every reward of ``reward="energy"`` is <= 0, so the error is at most (n + 1) u |R|
    (u = 2^-24; 0.022 here). And the closed loop on this machine may differ from the recording's: as in
    tests/test_agents.py, ``SAFETY`` times the change one float32 ulp on the observations makes."""
    pytest.importorskip("rl_zoo3")
    agent_dir = ROOT / "agents" / "ppo" / f"{SHIPPED_ENV}_1"
    recorded = json.loads((agent_dir / "evaluation.json").read_text())
    seed, expected = recorded["seeds"][0], recorded["returns"][0]
    assert seed == ship.RECORD_SEED and expected < 0
    _, _, _, n = ship.setting(agent_dir)
    assert n == 2000
    out = run(["-m", "rl_zoo3.enjoy", "--algo", "ppo", "--env", SHIPPED_ENV, "-f", str(ROOT / "agents"),
               "--gym-packages", "ropesway_gym", "--exp-id", "1", "--deterministic", "--no-render", "-n", str(n),
               "--seed", str(seed),
               "--num-threads", "1", "--device", "cpu"], tmp_path)  # fmt: skip
    assert f"Loading {agent_dir / SHIPPED_ENV}.zip" in out and "Loading running average" in out, out
    printed = [float(x) for x in re.findall(r"^Episode Reward: (-?\d+\.\d\d)$", out, re.M)]
    assert len(printed) == 1, out  # exactly one episode of n steps
    spread = ship.sensitivity(agent_dir, seed, n=3)
    closed_loop = SAFETY * max(max(map(abs, spread["returns"])), 1e-13) * spread["reward_scale"][0]
    tol = 0.005 + (n + 1) * U32 * abs(expected) + closed_loop
    assert abs(printed[0] - expected) <= tol, (printed[0], expected, tol)


# ----------------------------------------------------------------------------- load_agent on zoo's runs
ZOO_SIDE = """
import sys
import numpy as np, yaml
import ropesway_gym
from rl_zoo3 import ALGOS, create_test_env, get_saved_hyperparams
run, out, env_id = sys.argv[1:]
hyperparams, stats = get_saved_hyperparams(f"{run}/{env_id}", test_mode=True)
env_kwargs = hyperparams.pop("env_kwargs", {})
with open(f"{run}/{env_id}/args.yml") as f:  # as rl_zoo3.enjoy: the command line's env kwargs over the config's
    args = yaml.load(f, Loader=yaml.UnsafeLoader)
env_kwargs = args["env_kwargs"] if args["env_kwargs"] is not None else env_kwargs
env = create_test_env(env_id, n_envs=1, stats_path=stats, seed=7, should_render=False, hyperparams=hyperparams,
                      env_kwargs=env_kwargs)
model = ALGOS["ppo"].load(f"{run}/{env_id}.zip", device="cpu")
obs, raw, norm, action = env.reset(), [], [], []
for _ in range(30):
    a, _ = model.predict(obs, deterministic=True)
    raw.append(env.get_original_obs()[0]); norm.append(obs[0]); action.append(a[0])
    obs, *_ = env.step(a)
np.savez(out, raw=raw, norm=norm, action=action)
"""


def test_load_agent_reads_a_zoo_run_with_its_normalisation(zoo_run: Path, tmp_path: Path) -> None:
    """The agent ``load_agent`` makes of zoo's run acts, on raw observations, as the model does on the observations
    zoo's own ``VecNormalize`` (``create_test_env``, as enjoy builds it) normalises: bit for bit."""
    info = run_files(zoo_run)
    assert (info.layout, info.algo, info.env_id, info.normalize) == ("zoo", "ppo", ENV, True)
    assert info.env_kwargs == {"scenario": "random", "max_episode_steps": 100}
    run(["-c", ZOO_SIDE, str(zoo_run), str(tmp_path / "zoo.npz"), ENV], tmp_path)
    zoo = np.load(tmp_path / "zoo.npz")
    agent = load_agent(zoo_run)
    assert agent.name == "PPO" and agent.normalizer is not None and agent.normalizer.obs_rms.count > 64
    assert not np.allclose(zoo["raw"], zoo["norm"], atol=0.1)  # the statistics matter
    for raw, norm, action in zip(zoo["raw"], zoo["norm"], zoo["action"], strict=True):
        np.testing.assert_array_equal(agent.normalize(raw), norm)
        np.testing.assert_array_equal(agent.predict(raw, deterministic=True)[0], action)


def test_a_zoo_run_without_its_statistics_is_an_error(zoo_run: Path, tmp_path: Path) -> None:
    path = tmp_path / "ppo" / zoo_run.name
    shutil.copytree(zoo_run, path)
    (path / ENV / "vecnormalize.pkl").unlink()
    with pytest.raises(ValueError, match=re.escape(str(path / ENV / "vecnormalize.pkl"))):
        load_agent(path)
    with pytest.raises(ValueError, match=r"vecnormalize\.pkl"):
        load_agent(path, model_file="RopeSway-v0.zip", normalize=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_agent(path, normalize=False).normalizer is None  # asked for: silent


def test_a_bare_zip_without_statistics_warns(zoo_run: Path, tmp_path: Path) -> None:
    alone = tmp_path / "alone.zip"
    shutil.copy(zoo_run / f"{ENV}.zip", alone)
    with pytest.warns(UserWarning, match="unnormalised.*normalize=False"):
        assert load_agent(alone, algo="ppo").normalizer is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_agent(alone, algo="ppo", normalize=False).normalizer is None
        # In zoo's layout the statistics beside a model are <env id>/vecnormalize.pkl.
        assert load_agent(zoo_run / f"{ENV}.zip", algo="ppo").normalizer is not None
    with pytest.raises(ValueError, match="normalize=True"):
        load_agent(alone, algo="ppo", normalize=True)


def test_run_files_of_zoo_layouts(zoo_run: Path, tmp_path: Path) -> None:
    """``best_model.zip`` pairs with the run's one statistics file, as in zoo's enjoy; without ``args.yml`` the
    algorithm is the parent folder's name, zoo's ``ppo_lstm`` is ``recurrentppo``; a wrong ``algo`` is refused."""
    assert run_files(zoo_run, "best_model.zip").stats == zoo_run / ENV / "vecnormalize.pkl"
    path = tmp_path / "ppo_lstm" / f"{ENV}_3"
    (path / ENV).mkdir(parents=True)
    (path / ENV / "config.yml").write_text("normalize: false\nenv_kwargs: {scenario: random}\n")
    info = run_files(path)
    assert (info.algo, info.env_id, info.normalize) == ("recurrentppo", ENV, False)
    assert info.env_kwargs == {"scenario": "random"}
    assert info.model == path / f"{ENV}.zip" and info.train_config is None
    with pytest.raises(ValueError, match="algo='sac' is not allowed"):
        load_agent(zoo_run, algo="sac")


# ----------------------------------------------------------------------------- zoo's YAML, read safely
def test_zoo_yaml_reads_with_the_safe_loader(zoo_run: Path) -> None:
    """zoo's config.yml and args.yml (OrderedDicts under a python tag) read as what zoo's UnsafeLoader reads."""
    for name in ("config.yml", "args.yml"):
        text = (zoo_run / ENV / name).read_text()
        assert text.startswith("!!python/object/apply:collections.OrderedDict")
        with pytest.raises(yaml.constructor.ConstructorError):
            yaml.safe_load(text)
        ours = read_zoo_yaml(zoo_run / ENV / name)
        assert type(ours) is dict and ours == yaml.load(text, Loader=yaml.UnsafeLoader)
    assert read_zoo_yaml(zoo_run / ENV / "config.yml")["normalize"] == "dict(norm_obs=True, norm_reward=False)"


def test_zoo_loader_builds_no_object() -> None:
    text = yaml.dump({"a": OrderedDict(b=(1, 2), c=OrderedDict(d=None)), "e": np.float64}, Dumper=yaml.Dumper)
    assert yaml.load(text, Loader=ZooLoader) == {"a": {"b": (1, 2), "c": {"d": None}}, "e": "numpy.float64"}
    evil = "!!python/object/apply:os.system ['echo hacked > /dev/null']"
    assert yaml.load(evil, Loader=ZooLoader) == ["echo hacked > /dev/null"]  # plain data, nothing called


@pytest.mark.parametrize(
    ("value", "expected"),
    [(True, True), (False, False), (None, False), ({"norm_obs": False}, True), ("True", True), ("False", False),
     ("dict(norm_obs=True, norm_reward=False)", True), ("{'norm_obs': True}", True)],
    ids=repr,
)  # fmt: skip
def test_normalizes_parses_zoo_forms(value: object, expected: bool) -> None:
    assert normalizes(value) is expected


@pytest.mark.parametrize("value", ["dict(**x)", "__import__('os')", "dict(a=f())", 3], ids=repr)
def test_normalizes_refuses_what_it_cannot_parse(value: object) -> None:
    with pytest.raises(ValueError, match="normalize="):
        normalizes(value)


# ----------------------------------------------------------------------------- the shipped folders
def test_shipped_zoo_files_are_what_ship_writes(tmp_path: Path) -> None:
    """Each shipped agent's zoo config.yml and args.yml are ``ship.write_zoo_files`` of its train_config.yml."""
    for config in sorted((ROOT / "agents").glob("*/*/train_config.yml")):
        agent_dir = config.parent
        copy = tmp_path / agent_dir.parent.name / agent_dir.name
        copy.mkdir(parents=True)
        shutil.copy(config, copy / "train_config.yml")
        ship.write_zoo_files(copy)
        env_id = run_files(agent_dir).env_id
        for name in ("config.yml", "args.yml"):
            assert (copy / env_id / name).read_text() == (agent_dir / env_id / name).read_text(), agent_dir


def test_ship_refuses_a_folder_of_another_env(tmp_path: Path) -> None:
    """A paper-plant run shipped as RopeSway-Decay1m-v0 would run on the converged rope: refused."""
    dest = tmp_path / "ppo" / "RopeSway-Decay1m-v0_1"
    dest.mkdir(parents=True)
    shutil.copy(ROOT / "agents" / "ppo" / f"{SHIPPED_ENV}_1" / "train_config.yml", dest)
    with pytest.raises(ValueError, match="another env"):
        ship.write_zoo_files(dest)
    with pytest.raises(ValueError, match="<env id>_<N>"):
        ship.folder_env(tmp_path / "ppo" / "RopeSway-v0")


# ----------------------------------------------------------------------------- every agent under its own id
SHIPPED = sorted(p.parent for p in (ROOT / "agents").glob("*/*/evaluation.json"))
HYPERPARAMS = {"ppo": "ppo", "sac": "sac", "tqc": "tqc", "ppo_lstm": "recurrentppo"}


@pytest.mark.parametrize("agent_dir", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_shipped_agent_is_what_zoo_trains_on_its_id(agent_dir: Path) -> None:
    """Each shipped agent is ``_1`` of a training family's id, and was trained on exactly what
    ``rl_zoo3.train --env <id> -conf agents/hyperparams/<algo>.yml`` trains on: the id's registered kwargs and
    episode length with its entry's ``env_kwargs`` over them (zoo's rule), with that entry's hyperparameters."""
    import gymnasium as gym

    from ropesway_gym.evaluation.tasks import FAMILIES

    env_id, _, n = agent_dir.name.rpartition("_")
    assert n == "1" and env_id in {f.gym_id for f in FAMILIES.values()}, agent_dir
    recorded = run_files(agent_dir).make_kwargs()
    spec = gym.spec(env_id)
    table = read_zoo_yaml(ROOT / "agents" / "hyperparams" / f"{HYPERPARAMS[agent_dir.parent.name]}.yml")
    assert env_id in table, f"{env_id} has no entry: zoo would train it on 'default'"
    entry = dict(table[env_id])
    zoo_trains = {**spec.kwargs, **(entry.get("env_kwargs") or {}), "max_episode_steps": spec.max_episode_steps}
    assert recorded == zoo_trains
    trained = read_zoo_yaml(agent_dir / "train_config.yml")
    hp = {k: v for k, v in trained["hyperparams"].items() if k not in ("env_kwargs", *PROJECT_KEYS)}
    hp["n_timesteps"] = trained["n_timesteps"]
    assert {k: v for k, v in entry.items() if k != "env_kwargs"} == hp
    run_keys = table["ropesway_gym"][env_id]
    assert run_keys == {k: trained["hyperparams"][k] for k in PROJECT_KEYS if k in trained["hyperparams"]}
