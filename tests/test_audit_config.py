"""The bad-input audit of issue 29, env arguments: each refused value names the parameter, its value and what is
allowed; the largest allowed value runs."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest

import ropesway_gym  # noqa: F401  (registers the envs)
from ropesway_gym.config import MAXIMA, EnvConfig


def test_action_decades_that_overflow_the_mapping_are_refused() -> None:
    """Bug 1: action_decades=400 was accepted; 10^400 overflows, actions near +1 gave NaN damping and every
    episode blew up at its first step (-1e6)."""
    with pytest.raises(ValueError, match=r"action_decades=400 is not allowed: action_decades must be .*<= 100"):
        gym.make("RopeSway-v0", action_decades=400)


def test_the_largest_action_decades_map_actions_to_finite_damping() -> None:
    env = gym.make("RopeSway-v0", action_decades=MAXIMA["action_decades"], c_max=MAXIMA["c_max"])
    env.reset(seed=0)
    for a in (-1.0, 0.999, 1.0):
        _, reward, terminated, _, info = env.step(np.array([a], np.float32))
        assert np.isfinite(reward) and not terminated and np.isfinite(info["damping_cmd"]).all()
    assert info["damping_cmd"] == pytest.approx(MAXIMA["c_max"])


UPPER = {  # argument -> (just above its maximum, the other arguments it needs)
    "c_max": (1e25, {}),
    "ctrl_cost_weight": (1e308, {}),
    "dt": (1e6, {}),
    "action_decades": (101.0, {}),
    "n_history": (10**9, {}),
    "delay_steps": (10**9, {}),
    "frame_skip": (10**9, {}),
    "substeps": (10**9, {}),
    "n_modes": (10**9, {}),
    "n_elements": (10**9, {"plant": "converged"}),
}


@pytest.mark.parametrize("name", sorted(UPPER))
def test_sizes_and_scales_have_an_upper_bound(name: str) -> None:
    """Weak spot: c_max 1e25 blew a passive damper up, ctrl_cost_weight 1e308 gave -inf rewards, huge sizes ended in
    a raw MemoryError, dt=1e6 ran silently. Now each is refused by name with its maximum; the maximum is allowed."""
    value, other = UPPER[name]
    with pytest.raises(ValueError, match=rf"^{re.escape(f'{name}={value!r}')} is not allowed: {name} must be .*<= "):
        EnvConfig(**other, **{name: value})
    assert getattr(EnvConfig(**other, **{name: MAXIMA[name]}), name) == MAXIMA[name]


def test_delay_range_has_the_delays_bound() -> None:
    top = int(MAXIMA["delay_steps"])
    with pytest.raises(ValueError, match=rf"delay_steps_range=\(0, {top + 1}\) is not allowed: .*<= {top}"):
        EnvConfig(delay_steps_range=(0, top + 1))


def test_an_unknown_keyword_lists_the_known_ones() -> None:
    """Weak spot: an unknown keyword was a TypeError that listed no allowed keys."""
    with pytest.raises(TypeError, match=r"n_histroy=4 is not allowed: .*'n_history'"):
        gym.make("RopeSway-v0", n_histroy=4)


def test_plant_paper_on_a_converged_task_says_what_to_pass() -> None:
    """Weak spot: RopeSway-Decay1m-v0 with plant='paper' blamed n_elements=200, which the user never passed."""
    with pytest.raises(ValueError, match=r"n_elements=200 is not allowed: .*\(plant='paper' given: pass n_elements=No"):
        gym.make("RopeSway-Decay1m-v0", plant="paper")
    assert gym.make("RopeSway-Decay1m-v0", plant="paper", n_elements=None).unwrapped.config.plant == "paper"
