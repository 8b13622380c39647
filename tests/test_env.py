"""RopeSway-v0: API checks, seeding, invariants of what the agent sees and does, bad input."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from nan_disturbance import NaNAfter

import ropesway_gym  # noqa: F401  (registers RopeSway-v0)
from ropesway_gym import RopeParams


def make(**kwargs) -> gym.Env:
    return gym.make("RopeSway-v0", **kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"observation": "state"},
        {"action_space": "physical"},
        {"scenario": "random"},
        {"render_mode": "rgb_array"},
        {"scenario": "car_trip"},
        {"scenario": "car_trip", "plant": "converged"},
        {"scenario": "disturbed_random", "room_sensor": True},
    ],
)
def test_gymnasium_check_env_without_warnings(kwargs) -> None:
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        if kwargs.get("action_space") == "physical":  # Box(0, c_max) in N s/m is the point of this option
            warnings.filterwarnings("ignore", message=".*recommend using a symmetric and normalized space")
        check_env(make(**kwargs).unwrapped, skip_render_check="render_mode" not in kwargs)


def test_sb3_check_env_without_warnings() -> None:
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(make(scenario="random"), warn=True)


def rollout(env: gym.Env, seed: int, n: int, action_seed: int = 0) -> tuple[np.ndarray, list[dict]]:
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(action_seed)
    out, infos = [obs], [info]
    for _ in range(n):
        obs, _, term, trunc, info = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
        out.append(obs)
        infos.append(info)
    return np.array(out), infos


def test_same_seed_same_trajectory() -> None:
    a, ia = rollout(make(scenario="random"), 7, 100)
    b, ib = rollout(make(scenario="random"), 7, 100)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(np.array([i["q"] for i in ia]), np.array([i["q"] for i in ib]))
    c, _ = rollout(make(scenario="random"), 8, 100)
    assert not np.array_equal(a, c)


def test_reset_without_seed_continues_the_generator() -> None:
    env = make(scenario="random")
    env.reset(seed=1)
    q_a = env.reset()[1]["q"]
    env2 = make(scenario="random")
    env2.reset(seed=1)
    np.testing.assert_array_equal(q_a, env2.reset()[1]["q"])


def test_free_vibration_start_matches_the_paper() -> None:
    obs, info = make(scenario="free_vibration").reset(seed=0)
    np.testing.assert_allclose(info["q"], [20.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(info["q_dot"], [5.0, 0.0], atol=1e-12)
    assert info["sway_mid"] == pytest.approx(20 * np.sqrt(2 / 390))
    assert make(scenario="free_vibration").unwrapped.params.c_p == 0.0
    assert make(scenario="resonant").unwrapped.params.c_p == 0.0315
    # the sensor at mid-rope reads the sway to within the +-1 cm noise
    assert abs(obs.reshape(-1)[-3] - info["sway_mid"]) <= 0.01 + 1e-6


@settings(max_examples=20, deadline=None)
@given(
    actions=st.lists(st.floats(-3.0, 3.0), min_size=1, max_size=40),
    seed=st.integers(0, 1000),
    obs_mode=st.sampled_from(["sway", "state"]),
    scenario=st.sampled_from(["random", "resonant"]),
)
def test_damping_and_observations_stay_admissible(actions, seed, obs_mode, scenario) -> None:
    env = make(scenario=scenario, observation=obs_mode)
    obs, _ = env.reset(seed=seed)
    assert env.observation_space.contains(obs)
    c_max = env.unwrapped.mapping.c_max
    for a in actions:
        obs, r, term, trunc, info = env.step(np.array([a], dtype=np.float32))
        assert env.observation_space.contains(obs)
        assert 0.0 <= info["damping"] <= c_max
        assert 0.0 <= info["damping_cmd"] <= c_max
        assert np.isfinite(r) and not term


def test_out_of_range_actions_are_clipped_and_reported() -> None:
    env = make(frame_skip=1, delay_steps=0, cutoff_hz=None)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([7.0], dtype=np.float32))
    assert info["damping_cmd"] == pytest.approx(1e6) and info["damping"] == pytest.approx(1e6)
    _, _, _, _, info = env.step(np.array([-7.0], dtype=np.float32))
    assert info["damping_cmd"] == 0.0 and info["damping"] == 0.0
    phys = make(action_space="physical", frame_skip=1, delay_steps=0, cutoff_hz=None)
    phys.reset(seed=0)
    assert phys.step(np.array([2e6], dtype=np.float32))[4]["damping"] == pytest.approx(1e6)
    assert phys.step(np.array([-5.0], dtype=np.float32))[4]["damping"] == 0.0
    assert phys.step(np.array([3e4], dtype=np.float32))[4]["damping"] == pytest.approx(3e4)


def test_actuator_delay_seen_through_the_env() -> None:
    env = make(frame_skip=1)
    env.reset(seed=0)
    damping = [env.step(np.array([1.0], dtype=np.float32))[4]["damping"] for _ in range(7)]
    assert damping[:5] == [0.0] * 5
    assert damping[5] == pytest.approx(1e6 * (1 - np.exp(-2 * np.pi * 10 * 0.01)))


@pytest.mark.parametrize(
    ("action", "match"),
    [
        (np.array([np.nan], dtype=np.float32), "finite"),
        (np.array([np.inf], dtype=np.float32), "finite"),
        (np.array([-np.inf], dtype=np.float32), "finite"),
        (np.array([0.1, 0.2], dtype=np.float32), r"shape \(1,\)"),
        (np.float32(0.1), r"shape \(1,\)"),
        (np.zeros((1, 1), dtype=np.float32), r"shape \(1,\)"),
    ],
)
def test_bad_actions_raise(action, match) -> None:
    env = make()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=rf"action=.* is not allowed: .*{match}"):
        env.step(action)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"scenario": "storm"}, "scenario"),
        ({"frame_skip": 0}, "frame_skip"),
        ({"n_history": 0}, "n_history"),
        ({"c_max": 0.0}, "c_max"),
        ({"dt": 0.0}, "dt"),
        ({"n_modes": 0}, "n_modes"),
        ({"action_space": "discrete"}, "action_space"),
        ({"observation": "pixels"}, "observation"),
        ({"sensor_y": (400.0,)}, "sensor_y"),
        ({"noise_level": -0.01}, "noise_level"),
        ({"ctrl_cost_weight": -1.0}, "ctrl_cost_weight"),
        ({"render_mode": "ascii"}, "render_mode"),
    ],
)
@pytest.mark.filterwarnings("ignore:.*not in the possible render_modes")
def test_bad_env_arguments_raise_naming_them(kwargs, name) -> None:
    with pytest.raises(ValueError, match=rf"{name}=.* is not allowed"):
        make(**kwargs)


def test_reward_is_energy_plus_effort() -> None:
    env = make(scenario="free_vibration", ctrl_cost_weight=0.5, delay_steps=0, cutoff_hz=None)
    env.reset(seed=0)
    u = env.unwrapped
    _, r, _, _, info = env.step(np.array([0.0], dtype=np.float32))
    U = float(u.mapping.to_damping(0.0))
    assert r == pytest.approx(-info["energy"] / u.model.energy_ref - 0.5 * U / 1e6)
    # the reward's unit: first mode alone with 1 m at mid-rope, at rest, scores -1
    q1 = 1.0 / u.model.mode_shapes(195.0)[0]
    assert u.model.energy(np.array([q1, 0.0]), np.zeros(2)) / u.model.energy_ref == pytest.approx(1.0)


def test_info_contents() -> None:
    env = make()
    _, info = env.reset(seed=0)
    for _ in range(3):
        _, _, _, _, info = env.step(env.action_space.sample())
    assert set(info) >= {"q", "q_dot", "sway_mid", "damping", "energy", "f1", "t", "numerical_blowup"}
    assert info["q"].shape == (2,) and info["q_dot"].shape == (2,)
    assert info["t"] == pytest.approx(0.3)
    assert info["f1"] == pytest.approx(0.2 * np.sin(2 * np.pi * 0.08 * 0.3))
    assert isinstance(env.unwrapped.params, RopeParams)


def test_time_limit_is_2000_decisions() -> None:
    env = make()
    assert env.spec.max_episode_steps == 2000
    env.reset(seed=0)
    for k in range(2000):
        *_, term, trunc, info = env.step(np.array([-1.0], dtype=np.float32))
        assert not term
        assert trunc == (k == 1999)
    assert info["t"] == pytest.approx(200.0)


def test_numerical_blowup_ends_episode_without_nan() -> None:
    env = make(scenario="free_vibration")
    obs0, info0 = env.reset(seed=0)
    env.unwrapped.plant.batch.disturbances.set(0, NaNAfter(0.035))  # NaN input in the 4th of 10 samples
    obs, r, term, trunc, info = env.step(np.array([0.0], dtype=np.float32))
    assert term and info["numerical_blowup"]
    assert np.all(np.isfinite(obs)) and np.isfinite(r)
    np.testing.assert_array_equal(obs[:-1], obs0[:-1])  # the last finite observation
    np.testing.assert_array_equal(info["q"], info0["q"])  # the last finite state
    assert info["t"] == pytest.approx(0.04)  # stopped after the sample that went non-finite


def test_passive_energy_decay_through_the_env() -> None:
    """No disturbance, c_p = 0.0315, any actions: the true energy never increases from step to step."""
    env = make(scenario="free_vibration", params=RopeParams(c_p=0.0315))
    _, info = env.reset(seed=0)
    e = [info["energy"]]
    rng = np.random.default_rng(0)
    for _ in range(300):
        e.append(env.step(rng.choice([-1.0, 1.0], 1).astype(np.float32))[4]["energy"])
    assert np.all(np.diff(e) <= 1e-12 * e[0])
    assert e[-1] < e[0]


def test_observation_history_layout() -> None:
    env = make(noise="none", scenario="free_vibration")
    obs, info = env.reset(seed=0)
    u = env.unwrapped
    w = obs[:-1].reshape(u.n_history, 3)
    np.testing.assert_allclose(w, np.tile(u.model.sway(info["q"], np.array(u.sensor_y)), (8, 1)), rtol=1e-6)
    assert obs[-1] == -1.0
    obs, _, _, _, info = env.step(np.array([0.25], dtype=np.float32))
    w = obs[:-1].reshape(u.n_history, 3)
    np.testing.assert_allclose(w[-1], u.model.sway(info["q"], np.array(u.sensor_y)), rtol=1e-6)
    assert obs[-1] == pytest.approx(0.25)


def test_custom_scenario_object() -> None:
    from ropesway_gym.excitation.scenarios import Episode, Scenario
    from ropesway_gym.physics.disturbances import Harmonic

    tuned = Scenario(
        "tuned",
        0.0315,
        lambda model, rng: Episode(
            np.zeros(model.n_modes), np.zeros(model.n_modes), Harmonic(0.1, float(model.natural_frequencies[0]))
        ),
        "harmonic at the plant's first frequency",
    )
    env = make(scenario=tuned)
    _, info = env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([-1.0], dtype=np.float32))
    f_1 = env.unwrapped.model.natural_frequencies[0]
    assert info["f1"] == pytest.approx(0.1 * np.sin(2 * np.pi * f_1 * 0.1))
