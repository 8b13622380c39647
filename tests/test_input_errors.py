"""Bad input at the edges gets a clear error naming the parameter, its value and what is allowed; never NaN."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from nan_disturbance import NaNAfter

import ropesway_gym  # noqa: F401  (registers RopeSway-v0)
from ropesway_gym import RopeParams, RopeSwayEnv, RopeSwayVectorEnv
from ropesway_gym.excitation.scenarios import Episode, Scenario
from ropesway_gym.physics.disturbances import Gust, Harmonic, NoDisturbance, Sines

# ---------------------------------------------------------------- 1. scenarios sampling a bad initial state

BAD_STATES = {
    "nan_q0": ("q0", lambda n: np.full(n, np.nan), lambda n: np.zeros(n)),
    "inf_q_dot0": ("q_dot0", lambda n: np.zeros(n), lambda n: np.r_[np.inf, np.zeros(n - 1)]),
    "short_q0": ("q0", lambda n: np.zeros(n - 1), lambda n: np.zeros(n)),
    "long_q_dot0": ("q_dot0", lambda n: np.zeros(n), lambda n: np.zeros(n + 1)),
    "scalar_q0": ("q0", lambda n: 0.0, lambda n: np.zeros(n)),
    "complex_q0": ("q0", lambda n: np.zeros(n, complex), lambda n: np.zeros(n)),
}


def bad_scenario(kind: str, good_episodes: int = 0) -> Scenario:
    """A scenario whose episodes after the first ``good_episodes`` have the ``kind`` of bad initial state."""
    _, q0, q_dot0 = BAD_STATES[kind]
    drawn = []

    def sample(model, rng) -> Episode:
        n = model.n_modes
        drawn.append(1)
        if len(drawn) <= good_episodes:
            return Episode(np.zeros(n), np.zeros(n), NoDisturbance())
        return Episode(q0(n), q_dot0(n), NoDisturbance())

    return Scenario("broken", 0.0, sample, "a user scenario with a bad initial state")


@pytest.mark.parametrize("kind", list(BAD_STATES))
def test_single_env_reset_refuses_a_bad_initial_state(kind: str) -> None:
    field = BAD_STATES[kind][0]
    for env in (RopeSwayEnv(scenario=bad_scenario(kind)), gym.make("RopeSway-v0", scenario=bad_scenario(kind))):
        with pytest.raises(ValueError, match=rf"^scenario 'broken' sampled {field}=.* is not allowed: {field} must"):
            env.reset(seed=0)


@pytest.mark.parametrize("kind", list(BAD_STATES))
def test_vector_env_reset_and_autoreset_refuse_a_bad_initial_state(kind: str) -> None:
    field = BAD_STATES[kind][0]
    match = rf"^scenario 'broken' sampled {field}=.* is not allowed: {field} must"
    with pytest.raises(ValueError, match=match):
        RopeSwayVectorEnv(2, scenario=bad_scenario(kind)).reset(seed=0)
    envs = RopeSwayVectorEnv(2, max_episode_steps=1, scenario=bad_scenario(kind, good_episodes=2))
    envs.reset(seed=0)
    obs, *_, truncated, _ = envs.step(np.zeros((2, 1), np.float32))
    assert truncated.all() and np.all(np.isfinite(obs))
    with pytest.raises(ValueError, match=match):  # the autoreset draws the third episode
        envs.step(np.zeros((2, 1), np.float32))


def test_scenario_must_give_an_episode_with_a_disturbance() -> None:
    no_dist = Scenario("nodist", 0.0, lambda m, rng: Episode(np.zeros(m.n_modes), np.zeros(m.n_modes), None), "")
    with pytest.raises(ValueError, match=r"^scenario 'nodist' sampled disturbance=None is not allowed"):
        RopeSwayEnv(scenario=no_dist).reset(seed=0)
    no_episode = Scenario("tuple", 0.0, lambda m, rng: (np.zeros(2), np.zeros(2), NoDisturbance()), "")
    with pytest.raises(ValueError, match=r"^scenario 'tuple' sampled episode=.* is not allowed: episode must be"):
        RopeSwayVectorEnv(2, scenario=no_episode).reset(seed=0)


# ---------------------------------------------------------------- 2. disturbances checked when made


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: Gust(duration=0), "duration"),
        (lambda: Gust(duration=-5.0), "duration"),
        (lambda: Gust(duration=np.inf), "duration"),
        (lambda: Gust(start=np.nan), "start"),
        (lambda: Gust(amplitudes=np.array([np.nan])), "amplitudes"),
        (lambda: Gust(np.array([0.1, 0.2]), np.array([0.08, np.inf]), np.zeros(2)), "frequencies"),
        (lambda: Gust(np.array([0.1, 0.2]), np.array([0.08, 0.09]), np.array([0.0, -np.inf])), "phases"),
        (lambda: Gust(np.array([0.1, 0.2]), np.array([0.08]), np.zeros(2)), "frequencies"),  # lengths differ
        (lambda: Gust(np.array([0.1]), np.array([0.08]), np.zeros(2)), "phases"),
        (lambda: Gust(np.ones((2, 2)), np.ones((2, 2)), np.ones((2, 2))), "amplitudes"),  # not 1-D
        (lambda: Gust(np.array(["0.1"]), np.array([0.08]), np.zeros(1)), "amplitudes"),
        (lambda: Harmonic(amplitude=np.nan, frequency=0.08), "amplitude"),
        (lambda: Harmonic(amplitude=0.2, frequency=np.inf), "frequency"),
        (lambda: Harmonic(0.2, 0.08, phase=-np.inf), "phase"),
        (lambda: Harmonic("0.2", 0.08), "amplitude"),
        (lambda: Sines(np.array([0.1]), np.array([0.08]), np.zeros(1), duration=0.0, enveloped=True), "duration"),
        (lambda: Sines(np.array([np.inf]), np.array([0.08]), np.zeros(1)), "amplitudes"),
    ],
    ids=lambda x: x if isinstance(x, str) else "",
)
def test_bad_disturbances_raise_when_made(make, name: str) -> None:
    with pytest.raises(ValueError, match=rf"(?s)^{name}=.* is not allowed: {name} must"):
        make()


def test_gust_of_zero_duration_no_longer_reaches_reset() -> None:
    scenario = Scenario("g", 0.0, lambda m, rng: Episode(np.zeros(2), np.zeros(2), Gust(duration=0)), "")
    with pytest.raises(ValueError, match=r"^duration=0 is not allowed: duration must be a finite number > 0"):
        RopeSwayEnv(scenario=scenario).reset(seed=0)


def test_valid_disturbances_and_custom_nan_disturbances_still_work() -> None:
    g = Gust(np.array([0.1, 0.05]), np.array([0.07, 0.09]), np.array([0.3, 1.0]), start=np.float32(5.0), duration=40)
    assert isinstance(g.sines().start, float) and g.sines().duration == 40.0
    assert Harmonic(np.float32(0.2), 0.08)(1.0)[0] == pytest.approx(0.2 * np.sin(2 * np.pi * 0.08), rel=1e-6)
    assert NoDisturbance()(3.0) == (0.0, 0.0, 0.0)
    assert np.isnan(NaNAfter(0.0)(1.0)[0])  # a custom __call__ may still return NaN: the blow-up path's test


# ---------------------------------------------------------------- 3. actions: real numbers only

BAD_ACTIONS = {
    "complex": np.array([0.5 + 1j]),
    "complex_real_valued": np.array([0.5 + 0j]),
    "string": np.array(["0.5"]),
    "python_string": ["0.5"],
    "object": np.array([0.5], dtype=object),
    "bool": np.array([True]),
}


@pytest.mark.parametrize("kind", list(BAD_ACTIONS))
def test_single_env_refuses_non_real_actions(kind: str) -> None:
    env = RopeSwayEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"^action=.* is not allowed: action must hold real numbers"):
        env.step(BAD_ACTIONS[kind])


@pytest.mark.parametrize("kind", list(BAD_ACTIONS))
def test_vector_env_refuses_non_real_actions(kind: str) -> None:
    envs = RopeSwayVectorEnv(2)
    envs.reset(seed=0)
    actions = np.stack([np.asarray(BAD_ACTIONS[kind])] * 2)
    with pytest.raises(ValueError, match=r"(?s)^actions=.* is not allowed: actions must hold real numbers"):
        envs.step(actions)


def test_integer_actions_are_read_as_floats() -> None:
    a, b = RopeSwayEnv(), RopeSwayEnv()
    a.reset(seed=0)
    b.reset(seed=0)
    for int_action, float_action in ((np.array([0]), np.array([0.0])), ([1], [1.0]), (np.array([-1], np.int8), [-1.0])):
        np.testing.assert_array_equal(a.step(int_action)[0], b.step(np.asarray(float_action, np.float32))[0])


# ---------------------------------------------------------------- 4. RopeParams: real numbers, no bools


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"rho": True}, "rho"), ({"l": False}, "l"), ({"n_ropes": True}, "n_ropes"), ({"g": "9.81"}, "g")],
    ids=lambda x: ",".join(f"{k}={v!r}" for k, v in x.items()) if isinstance(x, dict) else "",
)
def test_params_refuse_bools_and_strings(kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=rf"^{name}=.* is not allowed: {name} must be"):
        RopeParams(**kwargs)


def test_params_take_numpy_scalars_as_plain_numbers() -> None:
    p = RopeParams(rho=np.float32(2.11), n_ropes=np.int64(8), l=np.float64(390.0), H=403, f2_over_f1=np.float32(0.5))
    assert type(p.rho) is float and p.rho == pytest.approx(2.11)
    assert type(p.n_ropes) is int and p.n_ropes == 8
    assert type(p.l) is float and type(p.H) is float and type(p.f2_over_f1) is float
    assert pickle.loads(pickle.dumps(p)) == p
    assert RopeParams(n_ropes=np.int32(8)) == RopeParams()


# ---------------------------------------------------------------- 5. env arguments


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"dt": "0.01"}, "dt"),
        ({"dt": True}, "dt"),
        ({"frame_skip": True}, "frame_skip"),
        ({"frame_skip": 10.0}, "frame_skip"),
        ({"substeps": True}, "substeps"),
        ({"substeps": "1"}, "substeps"),
        ({"n_modes": "2"}, "n_modes"),
        ({"n_history": True}, "n_history"),
        ({"plant": "converged", "n_elements": "50"}, "n_elements"),
        ({"c_max": "1e6"}, "c_max"),
        ({"c_max": True}, "c_max"),
        ({"action_decades": 0.0}, "action_decades"),
        ({"action_decades": "4"}, "action_decades"),
        ({"action_decades": np.inf}, "action_decades"),
        ({"delay_steps": True}, "delay_steps"),
        ({"delay_steps": "5"}, "delay_steps"),
        ({"cutoff_hz": "10"}, "cutoff_hz"),
        ({"cutoff_hz": True}, "cutoff_hz"),
        ({"sensor_y": 195.0}, "sensor_y"),
        ({"sensor_y": "195"}, "sensor_y"),
        ({"sensor_y": ()}, "sensor_y"),
        ({"sensor_y": ("195",)}, "sensor_y"),
        ({"sensor_y": (np.nan,)}, "sensor_y"),
        ({"noise_level": "0.01"}, "noise_level"),
        ({"noise_level": True}, "noise_level"),
        ({"noise": 5}, "noise"),
        ({"ctrl_cost_weight": "0.1"}, "ctrl_cost_weight"),
        ({"ctrl_cost_weight": True}, "ctrl_cost_weight"),
        ({"max_sway": "20"}, "max_sway"),
        ({"max_sway": True}, "max_sway"),
        ({"observation": ["sway"]}, "observation"),
        ({"action_space": ("normalized",)}, "action_space"),
        ({"scenario": ["resonant"]}, "scenario"),
    ],
    ids=lambda x: ",".join(f"{k}={v!r}" for k, v in x.items()) if isinstance(x, dict) else "",
)
def test_bad_env_arguments_raise_naming_them(kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=rf"^{name}=.* is not allowed: {name} must"):
        RopeSwayEnv(**kwargs)


def test_numpy_env_arguments_are_accepted() -> None:
    a = RopeSwayEnv(dt=np.float64(0.01), frame_skip=np.int64(10), sensor_y=np.array([97.5, 195.0, 292.5]))
    b = RopeSwayEnv()
    assert a.sensor_y == b.sensor_y and all(type(y) is float for y in a.sensor_y)
    np.testing.assert_array_equal(a.reset(seed=3)[0], b.reset(seed=3)[0])


# ---------------------------------------------------------------- 6. reset options


@pytest.mark.parametrize("options", [5, "reset_mask", [("reset_mask", None)]])
def test_reset_options_must_be_none_or_a_dict(options) -> None:
    with pytest.raises(ValueError, match=r"^options=.* is not allowed: options must be None or"):
        RopeSwayVectorEnv(2).reset(seed=0, options=options)
    with pytest.raises(ValueError, match=r"^options=.* is not allowed: options must be None or"):
        RopeSwayEnv().reset(seed=0, options=options)


def test_unknown_reset_options_are_refused_naming_the_key() -> None:
    with pytest.raises(ValueError, match=r"^options=.* is not allowed: .*\['reset_mask'\].*'reset_msk'"):
        RopeSwayVectorEnv(2).reset(seed=0, options={"reset_msk": np.array([True, False])})
    with pytest.raises(ValueError, match=r"^options=.* is not allowed: .*takes no options.*'foo'"):
        RopeSwayEnv().reset(seed=0, options={"foo": 1})


def test_empty_and_known_reset_options_are_accepted() -> None:
    RopeSwayEnv().reset(seed=0, options={})
    envs = RopeSwayVectorEnv(2)
    envs.reset(seed=0, options={})
    envs.reset(options={"reset_mask": np.array([True, False])})


# ---------------------------------------------------------------- 7. step before reset


def test_step_before_reset_raises_reset_needed() -> None:
    with pytest.raises(ResetNeeded, match=r"call reset\(\)"):
        RopeSwayEnv().step(np.zeros(1, np.float32))
    with pytest.raises(ResetNeeded, match=r"call reset\(\)"):
        RopeSwayVectorEnv(2).step(np.zeros((2, 1), np.float32))
    envs = RopeSwayVectorEnv(2)
    envs.reset(seed=0, options={"reset_mask": np.array([True, False])})  # sub-environment 1 never reset
    with pytest.raises(ResetNeeded, match=r"\[1\].*call reset\(\)"):
        envs.step(np.zeros((2, 1), np.float32))
    envs.reset(options={"reset_mask": np.array([False, True])})
    envs.step(np.zeros((2, 1), np.float32))


# ---------------------------------------------------------------- 8. step after a numerical blow-up


@pytest.mark.parametrize("raw", [True, False], ids=["raw", "gym.make"])
def test_step_after_blowup_raises_reset_needed_until_reset(raw: bool) -> None:
    env = RopeSwayEnv(scenario="free_vibration") if raw else gym.make("RopeSway-v0", scenario="free_vibration")
    env.reset(seed=0)
    env.unwrapped.plant.batch.disturbances.set(0, NaNAfter(0.035))  # as in test_env's blow-up test
    *_, terminated, _, info = env.step(np.zeros(1, np.float32))
    assert terminated and info["numerical_blowup"] and info["t"] == pytest.approx(0.04)
    for _ in range(2):
        with pytest.raises(ResetNeeded, match=r"numerical blow-up at t = 0\.04 s.*reset\(\)"):
            env.step(np.zeros(1, np.float32))
    assert env.unwrapped.plant.t == pytest.approx(0.04)  # time did not advance
    env.reset(seed=0)
    obs, _, terminated, _, info = env.step(np.zeros(1, np.float32))
    assert not terminated and np.all(np.isfinite(obs)) and info["t"] == pytest.approx(0.1)
