"""The audit of issue 29, observer laws: called as ``a, _ = policy.predict(obs)`` (the usual loop for an MLP agent,
no state handed back) they keep their observer, as when the state is handed back."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ropesway_gym  # noqa: F401  (registers the envs)
from ropesway_gym.control.policies import make_reference


def _actions(name: str, hand_back: bool, episodes: int = 2, steps: int = 40) -> list[np.ndarray]:
    env = gym.make("RopeSway-v0", scenario="random")
    policy = make_reference(name, env)
    out = []
    for k in range(episodes):
        obs, _ = env.reset(seed=k)
        state, start = None, True
        for _ in range(steps):
            if hand_back:
                a, state = policy.predict(obs, state=state, episode_start=np.array([start]))
            else:  # the loop an MLP agent is run with; a new episode said with episode_start
                a, _ = policy.predict(obs, episode_start=np.array([start])) if start else policy.predict(obs)
            start = False
            out.append(a)
            obs, *_ = env.step(a)
    return out


@pytest.mark.parametrize("name", ["negative_stiffness", "clipped_lqr"])
def test_an_observer_law_keeps_its_observer_when_no_state_is_handed_back(name: str) -> None:
    """Weak spot: without the state the law restarted its observer every decision, silently (on sustained wind it
    then ended 34% above the best passive damper instead of 39% below it)."""
    assert np.array_equal(_actions(name, hand_back=False), _actions(name, hand_back=True))


def test_reset_starts_the_kept_observer_anew() -> None:
    env = gym.make("RopeSway-v0", scenario="random")
    policy = make_reference("negative_stiffness", env)
    obs, _ = env.reset(seed=0)
    first, _ = policy.predict(obs)
    for _ in range(20):
        a, _ = policy.predict(obs)
        obs, *_ = env.step(a)
    obs, _ = env.reset(seed=0)
    policy.reset()
    again, _ = policy.predict(obs)
    assert np.array_equal(first, again)
