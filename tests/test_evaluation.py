"""evaluation.rollout: the same episodes as a single-env loop, nothing of an autoreset episode in the traces, the
policy's state and episode_start passed as SB3 passes them, and its arguments checked."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from ropesway_gym import RopeSwayEnv
from ropesway_gym.config import EnvConfig
from ropesway_gym.control.policies import ReferencePolicy, make_reference
from ropesway_gym.evaluation.episodes import config_and_steps, rollout
from ropesway_gym.excitation.scenarios import Episode, Scenario
from ropesway_gym.physics.disturbances import NoDisturbance


def single_env_loop(policy: Any, config: EnvConfig, seed: int, steps: int) -> dict[str, list[float]]:
    env = RopeSwayEnv(config)
    obs, info = env.reset(seed=seed)
    out: dict[str, list[float]] = {"reward": [], "sway_mid": [], "damping": [], "t0": [info["t"]]}
    for _ in range(steps):
        action, _ = policy.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        out["reward"].append(reward)
        out["sway_mid"].append(info["sway_mid"])
        out["damping"].append(info["damping"])
        if terminated or truncated:
            break
    return out


@pytest.mark.parametrize(("name", "observation"), [("control_1_t", "sway"), ("control_2_t", "state")])
def test_rollout_is_the_single_env_loop(name: str, observation: str) -> None:
    """One seed: bit for bit what a single env reset with that seed gives (the same core with one rope). Seeds
    [3, 7] stepped together: the same to round-off (a batch's matrix products may add in another order)."""
    config = EnvConfig(scenario="random", observation=observation)
    policy = make_reference(name, config)
    keys = ("sway_mid", "damping", "t")
    ref = [single_env_loop(policy, config, seed, 60) for seed in (3, 7)]
    one = rollout(policy, config, [7], 60, keys)
    for key in ("reward", "sway_mid", "damping"):
        np.testing.assert_array_equal(one.traces[key][:, 0], ref[1][key], err_msg=key)
    total = 0.0
    for x in ref[1]["reward"]:
        total += x
    assert one.total("reward")[0] == total  # summed in order, as an episode loop sums
    both = rollout(policy, config, [3, 7], 60, keys)
    assert both.alive.all() and both.lengths.tolist() == [60, 60] and not both.terminated.any()
    for i in range(2):
        for key in ("reward", "sway_mid", "damping"):
            np.testing.assert_allclose(both.traces[key][:, i], ref[i][key], rtol=1e-12, atol=1e-12, err_msg=key)
        assert both.initial["t"][i] == ref[i]["t0"][0] == 0.0
    assert both.total("sway_mid", power=2).shape == (2,)


def sometimes_blows_up(model: Any, rng: np.random.Generator) -> Episode:
    """A first-mode deflection of 1e5 (far above the blow-up energy) with probability 1/2, else 1."""
    q0 = np.zeros(model.n_modes)
    q0[0] = 1e5 if rng.random() < 0.5 else 1.0
    return Episode(q0, np.zeros(model.n_modes), NoDisturbance())


BLOWS_UP = Scenario("sometimes_blows_up", 0.0, sometimes_blows_up, "test: a blow-up at the first step half the time")


def seeds_by_blowup() -> tuple[int, int]:
    """A seed whose episode blows up at once and whose next one (the autoreset's draw) does not, and a seed whose
    episode does not blow up (noise="none": the scenario's draw is all the generator gives)."""
    draws = {s: np.random.default_rng(s).random(2) < 0.5 for s in range(50)}
    return next(s for s, b in draws.items() if b[0] and not b[1]), next(s for s, b in draws.items() if not b[0])


class Recorder(ReferencePolicy):
    """Damper off; remembers every ``episode_start`` it is given and counts calls in its state."""

    def __init__(self, config: EnvConfig) -> None:
        super().__init__(config)
        self.starts: list[list[bool]] = []
        self.states: list[Any] = []

    def control(self, obs: Any, state: Any, episode_start: Any) -> tuple[Any, Any]:
        self.starts.append(episode_start.tolist())
        self.states.append(state)
        return np.zeros(len(obs)), (0 if state is None else state + 1)


def test_an_ended_episode_leaves_nothing_of_the_next_one() -> None:
    """The blown-up episode is one decision long: its traces are NaN after it although the autoreset env runs on
    (the seeds' draws: a normal episode next); its policy sees episode_start at that next episode's first
    observation, two steps later (next-step autoreset); the state comes back at every call."""
    blown, fine = seeds_by_blowup()
    config = EnvConfig(scenario=BLOWS_UP, noise="none")
    policy = Recorder(config)
    r = rollout(policy, config, [blown, fine], 10, ("sway_mid", "numerical_blowup"))
    assert r.lengths.tolist() == [1, 10] and r.terminated.tolist() == [True, False]
    assert r.alive[:, 0].tolist() == [True] + [False] * 9 and r.alive[:, 1].all()
    assert bool(r.traces["numerical_blowup"][0, 0]) and not r.traces["numerical_blowup"][1:, 0].any()
    assert np.isnan(r.traces["sway_mid"][1:, 0]).all() and np.isnan(r.traces["reward"][1:, 0]).all()
    assert np.isfinite(r.traces["sway_mid"][:, 1]).all() and np.isfinite(r.total("reward")).all()
    assert r.total("reward")[0] == r.traces["reward"][0, 0]  # the blow-up's reward, nothing after it
    assert policy.starts[:3] == [[True, True], [False, False], [True, False]]
    assert policy.states == [None, *range(9)]


def test_state_passes_through_the_reference_policies() -> None:
    config = EnvConfig()
    policy = make_reference("control_1_t", config)
    obs = np.zeros((2, 25))
    a, state = policy.predict(obs)
    b, state2 = policy.predict(obs, state=("kept",), episode_start=np.array([True, False]))
    np.testing.assert_array_equal(a, b)
    assert state is None and state2 == ("kept",)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"config": {"scenario": "random"}}, "config="),
        ({"seeds": []}, "seeds="),
        ({"seeds": [-1]}, "seeds="),
        ({"seeds": [0.5]}, "seeds="),
        ({"steps": 0}, "steps="),
        ({"keys": ("no_such_key",)}, "keys=.*is not allowed: keys must be info keys of RopeSwayVectorEnv"),
    ],
)
def test_bad_arguments_are_refused(kwargs: dict[str, Any], message: str) -> None:
    config = EnvConfig()
    args: dict[str, Any] = {"policy": make_reference("zero", config), "config": config, "seeds": [0], "steps": 3}
    with pytest.raises(ValueError, match=message):
        rollout(**(args | kwargs))


def test_config_and_steps_split_a_runs_env_kwargs() -> None:
    assert config_and_steps({"scenario": "random", "max_episode_steps": 50}) == (EnvConfig(scenario="random"), 50)
    assert config_and_steps({}) == (EnvConfig(), None)
    r = rollout(make_reference("zero", EnvConfig()), EnvConfig(), [0])
    assert r.alive.shape == (2000, 1)  # the vector env's default episode
