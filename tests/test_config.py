"""EnvConfig: the env's arguments validated once, picklable, YAML-friendly; both envs built from it."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
import yaml

import ropesway_gym  # noqa: F401
from ropesway_gym.config import EnvConfig
from ropesway_gym.envs.rope_sway import RopeSwayEnv
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.params import RopeParams


def test_defaults_are_the_envs() -> None:
    c = EnvConfig()
    assert c.scenario == "resonant" and c.plant == "paper" and c.n_modes == 2 and c.dt == 0.01
    assert c.rope.c_p == 0.0315 and EnvConfig(scenario="free_vibration").rope.c_p == 0.0
    assert c.positions == (97.5, 195.0, 292.5) and c.decision_period == pytest.approx(0.1)


def test_round_trips_through_yaml_and_pickle() -> None:
    c = EnvConfig(
        scenario="random", params=RopeParams(l=300.0, H=310.0), plant="converged", n_elements=40, sensor_y=[100, 200]
    )
    assert c.sensor_y == (100.0, 200.0) and type(c.sensor_y[0]) is float
    text = yaml.safe_dump(c.to_dict())  # plain scalars only: safe_dump refuses anything else
    assert EnvConfig.from_dict(yaml.safe_load(text)) == c
    assert pickle.loads(pickle.dumps(c)) == c
    assert hash(EnvConfig(c_max=np.float32(1e5))) == hash(EnvConfig(c_max=1e5))


def test_numpy_scalars_become_python_numbers() -> None:
    c = EnvConfig(dt=np.float64(0.02), frame_skip=np.int64(5))
    assert type(c.dt) is float and type(c.frame_skip) is int


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("dt", "0.01"),
        ("dt", 0.0),
        ("frame_skip", True),
        ("n_modes", 0),
        ("c_max", float("nan")),
        ("sensor_y", 195.0),
        ("sensor_y", (0.0,)),
        ("sensor_y", ()),
        ("noise", "pink"),
        ("observation", "pixels"),
        ("cutoff_hz", -1.0),
        ("n_elements", 40),  # only with plant="converged"
        ("scenario", "nowhere"),
        ("params", "Table 1"),  # a dict of RopeParams fields is allowed (test_semi_active.py)
    ],
)
def test_bad_values_name_the_field(key: str, value: object) -> None:
    with pytest.raises(ValueError, match=key):
        EnvConfig(**{key: value})  # type: ignore[arg-type]


def test_from_dict_refuses_unknown_keys() -> None:
    with pytest.raises(ValueError, match="unknown"):
        EnvConfig.from_dict({"scenario": "random", "max_episode_steps": 10})


def test_envs_take_a_config_or_its_fields() -> None:
    c = EnvConfig(scenario="random", n_history=4)
    a, b = RopeSwayEnv(config=c), RopeSwayEnv(scenario="random", n_history=4)
    assert a.config == b.config == c
    assert RopeSwayEnv(config=c, n_history=2).config.n_history == 2  # keyword arguments replace fields
    oa, ob = a.reset(seed=3)[0], b.reset(seed=3)[0]
    np.testing.assert_array_equal(oa, ob)
    v = RopeSwayVectorEnv(2, config=c)
    assert v.config == c and v.single_observation_space == a.observation_space
    np.testing.assert_array_equal(v.reset(seed=3)[0][0], oa)
    m = gym.make("RopeSway-v0", config=c)
    assert m.unwrapped.config == c  # type: ignore[attr-defined]


def test_config_is_not_an_env_argument_twice() -> None:
    with pytest.raises(ValueError, match="config"):
        RopeSwayEnv(config={"scenario": "random"})  # type: ignore[arg-type]
