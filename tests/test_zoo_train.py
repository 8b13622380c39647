"""agents/hyperparams/*.yml in rl-baselines3-zoo's schema: ``rl_zoo3.train -conf`` reads them unchanged and trains
with the hyperparameters train.py resolves from them."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

pytest.importorskip("stable_baselines3")
from ropesway_gym.rl import training as train
from ropesway_gym.rl.agents import ALGOS, PROJECT_KEYS, read_zoo_yaml, zoo_name

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted((ROOT / "agents" / "hyperparams").glob("*.yml"))
#: Env steps for one update (or, off-policy, fewer than ``learning_starts``: the model is built, nothing learnt).
STEPS = {"ppo": 512 * 16, "a2c": 256 * 8, "recurrentppo": 64 * 128, "sac": 64, "td3": 64, "tqc": 64}
#: Command-line overrides (zoo's ``--hyperparams``), to keep the LSTM's one update short.
OVERRIDES = {"recurrentppo": {"n_epochs": 1}}
#: Keys SB3's constructors add to the ``policy_kwargs`` dict they are given (zoo saves it after): A2C's RMSprop
#: optimiser, the off-policy algorithms' ``use_sde``.
ADDED_BY_SB3 = {"optimizer_class", "optimizer_kwargs", "use_sde"}


def test_every_algorithm_has_a_file() -> None:
    assert {f.stem for f in FILES} == set(STEPS)


@pytest.mark.parametrize("file", FILES, ids=lambda f: f.name)
def test_file_reads_the_same_in_zoo_and_train(file: Path) -> None:
    table = yaml.safe_load(file.read_text())  # rl_zoo3's reader: YAML 1.1, so 1e6 would be a string
    assert table == train.read_yaml(file.read_text())
    for env_id, entry in table.items():
        if env_id == train.PROJECT_ENTRY:
            assert set(entry) <= {"default", *table}, "run keys for an env with no entry"
            continue
        assert {"policy", "n_timesteps"} <= set(entry), f"{file.name}: entry {env_id!r} is not complete"
        assert not set(entry) & set(PROJECT_KEYS), f"{file.name}: zoo would pass these to the constructor"


def zoo_config(run: Path) -> dict:
    """The hyperparameters zoo saved, read without UnsafeLoader (zoo dumps an OrderedDict with a python tag, and
    SB3's A2C adds ``optimizer_class: !!python/name:torch.optim.rmsprop.RMSprop`` to the ``policy_kwargs`` it is
    given, read as the class's name)."""
    return read_zoo_yaml(run / "RopeSway-v0" / "config.yml")


@pytest.mark.parametrize("algo", sorted(STEPS))
def test_zoo_trains_from_the_file_unchanged(tmp_path: Path, algo: str) -> None:
    if algo not in ALGOS:
        pytest.skip(f"{algo} needs sb3-contrib")
    pytest.importorskip("rl_zoo3")
    conf = ROOT / "agents" / "hyperparams" / f"{algo}.yml"
    zoo_algo = zoo_name(algo)
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", zoo_algo, "--env", "RopeSway-v0", "--gym-packages",
           "ropesway_gym", "-conf", str(conf), "-n", str(STEPS[algo]), "--eval-freq", "-1", "-f", str(tmp_path),
           "--seed", "0", "--num-threads", "1", "--log-interval", "-2", "--device", "cpu"]  # fmt: skip
    if algo in OVERRIDES:
        cmd += ["--hyperparams", *(f"{k}:{v}" for k, v in OVERRIDES[algo].items())]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    run = tmp_path / zoo_algo / "RopeSway-v0_1"
    assert (run / "RopeSway-v0.zip").exists()
    expected = train.load_hyperparams(algo, "RopeSway-v0", OVERRIDES.get(algo, {}))
    expected = {k: v for k, v in expected.items() if k not in PROJECT_KEYS}
    saved = zoo_config(run)
    added = set(saved["policy_kwargs"]) - set(expected["policy_kwargs"])
    assert added <= ADDED_BY_SB3
    for key in added:
        saved["policy_kwargs"].pop(key)
    assert saved == expected
