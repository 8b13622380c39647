"""The shipped agents in agents/ (rl-baselines3-zoo's layout, agents/README.md) load and, deterministically on
fixed seeds, reproduce their recorded evaluation.

The recorded numbers were measured on one machine. Another CPU computes the same closed loop with other
floating-point orders (torch's float32 kernels, numba compiled for the host CPU), and a 2000-step closed loop
through a network amplifies last-bit differences. So the tolerance is not a fixed number: the test measures, on
the machine it runs on, how far the return and the RMS sway move when every observation is perturbed by one
float32 ulp (``ship.sensitivity``; 3 random perturbation draws per seed; the return's change relative to the sum of
the rewards' magnitudes, as a return can be near zero), and allows ``SAFETY`` times that. Measured
on the development machine (AMD EPYC): relative spread up to 1.0e-6 (SAC, seed 20000), 2.9e-8 (PPO), 1.2e-9 (PPO
on the converged plant), 2.1e-5 (the PPO of ``RopeSway-DecayLong-v0``: 6000 decisions through the observer and a
policy that switches the damper as the clipped law does; measured against its return, before Dec 2026), 3.8e-6 (the
PPO of ``RopeSway-WindEstimate-v0``, seed 20000, whose return of -27.8 is 1/76 of its rewards' magnitudes: 2.9e-4
against the return); a 2-core Intel Xeon differed from the recorded returns by
3.0e-7 (SAC) and 6.6e-9 (PPO), within one such spread. A perturbation this small moves nothing a policy change would
not move by far more (five seeds of one recipe differ by 1e-2 in return), and ``MAX_RTOL`` (a spread of at most
1e-4) keeps the test from ever becoming vacuous.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ropesway_gym.experiments import ship

pytest.importorskip("stable_baselines3")
from ropesway_gym.rl.agents import run_files, zoo_name

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted(p.parent for p in (ROOT / "agents").glob("*/*/evaluation.json"))
#: Allowed deviation, in units of the largest measured 1-ulp spread.
SAFETY = 10.0
#: Our files beside zoo's in an agent folder.
OUR_FILES = ("train_config.yml", "command.txt", "evaluation.json", "learning_curve.csv", "learning_curve.png",
             "train_time.txt")  # fmt: skip
#: A closed loop whose 1-ulp spread exceeds this cannot be checked against a recording: the test fails instead.
MAX_RTOL = 1e-3


def test_both_algorithms_are_shipped() -> None:
    assert {p.parent.name for p in SHIPPED} >= {"ppo", "sac"}, SHIPPED


@pytest.mark.parametrize("agent_dir", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_shipped_agent_reproduces_its_recorded_evaluation(agent_dir: Path) -> None:
    recorded = json.loads((agent_dir / "evaluation.json").read_text())
    run = run_files(agent_dir)
    assert run.layout == "zoo" and run.model.name == f"{run.env_id}.zip" and zoo_name(run.algo) == agent_dir.parent.name
    assert agent_dir.name.rpartition("_")[0] == run.env_id
    env_dir = agent_dir / run.env_id
    for f in (run.model, env_dir / "config.yml", env_dir / "args.yml", *[agent_dir / f for f in OUR_FILES]):
        assert f.is_file(), f
    assert run.stats.is_file() == run.normalize  # statistics exactly when the run normalised
    seeds = recorded["seeds"][:1]  # one seed: each agent's closed loop, 4 episodes with the sensitivity's
    again = ship.evaluate(agent_dir, seeds)
    for k, seed in enumerate(seeds):
        spread = ship.sensitivity(agent_dir, seed, n=3)
        # the return's spread is relative to the rewards' magnitudes (a return can be near zero), the sway's to it
        scale = {"returns": spread["reward_scale"][0], "rms_sway": abs(recorded["rms_sway"][k])}
        for key in ("returns", "rms_sway"):
            rtol = SAFETY * max(max(map(abs, spread[key])), 1e-13)
            assert rtol < MAX_RTOL, f"{key} of seed {seed}: 1-ulp spread {rtol / SAFETY:.2g} is too large to check"
            np.testing.assert_allclose(again[key][k], recorded[key][k], rtol=0, atol=rtol * scale[key],
                                       err_msg=f"{key}, seed {seed}")  # fmt: skip


def test_sensitivity_measures_a_perturbation(tmp_path: Path) -> None:
    """The tolerance's measurement is not zero by construction: perturbed episodes move, the unperturbed
    copy in the batch does not."""
    agent_dir = ROOT / "agents" / "ppo" / "RopeSway-PaperRandom-v0_1"
    spread = ship.sensitivity(agent_dir, 20_000, n=2, steps=300)
    assert all(0 < abs(d) < MAX_RTOL for d in spread["returns"])


def test_evaluate_is_the_single_env_episode_loop() -> None:
    """``ship.evaluate`` (one rollout per seed in the native vector env) gives, bit for bit, what the single-env
    episode loop that recorded the evaluations gives (here 300 decisions of the SAC agent)."""
    import gymnasium as gym

    from ropesway_gym.rl.agents import load_agent

    agent_dir = ROOT / "agents" / "sac" / "RopeSway-PaperRandom-v0_1"
    got = ship.evaluate(agent_dir, [20_000], steps=300)
    agent = load_agent(agent_dir)
    env = gym.make("RopeSway-v0", scenario="random", max_episode_steps=300)
    obs, _ = env.reset(seed=20_000)
    total, sq, n, done = 0.0, 0.0, 0, False
    while not done:
        obs, r, terminated, truncated, info = env.step(agent.predict(obs, deterministic=True)[0])
        total, sq, n, done = total + float(r), sq + info["sway_mid"] ** 2, n + 1, terminated or truncated
    assert got["returns"] == [total] and got["rms_sway"] == [float(np.sqrt(sq / n))]
    assert got["env_kwargs"] == {"scenario": "random", "max_episode_steps": 300}
