"""Reference policies: SB3's predict and evaluate_policy, the state estimate, the paper's control laws."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

import ropesway_gym  # noqa: F401
from ropesway_gym import RopeParams, RopeSwayEnv
from ropesway_gym.config import EnvConfig
from ropesway_gym.control.policies import (
    REFERENCES,
    ClippedLQRPolicy,
    ConstantDampingPolicy,
    LyapunovPolicy,
    LyapunovReconstructionPolicy,
    NegativeStiffnessPolicy,
    ObserverPolicy,
    ReferencePolicy,
    ZeroPolicy,
    make_reference,
)

ALL = [ZeroPolicy, ConstantDampingPolicy, LyapunovPolicy, LyapunovReconstructionPolicy]


@pytest.mark.parametrize("policy_cls", ALL)
@pytest.mark.parametrize("kwargs", [{}, {"observation": "state"}, {"action_space": "physical"}])
def test_evaluate_policy_works_for_every_reference_policy(policy_cls, kwargs) -> None:
    env = Monitor(gym.make("RopeSway-v0", max_episode_steps=20, **kwargs))
    policy = policy_cls(env)
    mean, std = evaluate_policy(policy, env, n_eval_episodes=2)
    assert np.isfinite(mean) and mean < 0


@pytest.mark.parametrize("policy_cls", ALL)
def test_predict_single_and_batched(policy_cls) -> None:
    env = gym.make("RopeSway-v0", scenario="free_vibration")
    policy = policy_cls(env)
    obs, _ = env.reset(seed=0)
    a, state = policy.predict(obs, deterministic=True)
    assert a.shape == (1,) and a.dtype == np.float32 and state is None
    assert env.action_space.contains(a)
    batch, _ = policy.predict(np.stack([obs, obs]))
    assert batch.shape == (2, 1)
    np.testing.assert_array_equal(batch[0], a)


def test_passive_policies_command_what_they_say() -> None:
    env = gym.make("RopeSway-v0")
    obs, _ = env.reset(seed=0)
    m = env.unwrapped.mapping
    assert float(m.to_damping(ZeroPolicy(env).predict(obs)[0][0])) == 0.0
    assert float(m.to_damping(ConstantDampingPolicy(env, 2e4).predict(obs)[0][0])) == pytest.approx(2e4, rel=1e-5)
    with pytest.raises(ValueError, match=r"damping=2000000\.0 is not allowed"):
        ConstantDampingPolicy(env, 2e6)


def test_modal_estimate_from_noiseless_sensors() -> None:
    """Sensors at l/4, l/2, 3l/4: the first mode's column is orthogonal to the second's, so least squares
    recovers q_1 exactly from a 2-mode plant; the quadratic fit gives q_1_dot to within its window's error."""
    env = gym.make("RopeSway-v0", scenario="free_vibration", noise="none")
    policy = LyapunovPolicy(env)
    obs, info = env.reset(seed=0)
    for _ in range(20):
        obs, *_, info = env.step(np.array([-1.0], dtype=np.float32))
    q, q_dot = policy.estimate(obs.astype(np.float64))
    assert q[0] == pytest.approx(info["q"][0], rel=1e-5)
    assert q_dot[0] == pytest.approx(info["q_dot"][0], rel=0.02, abs=0.05)


def test_lyapunov_law_is_eq_control_1_t() -> None:
    env = gym.make("RopeSway-v0", scenario="free_vibration", observation="state", noise="none")
    policy = LyapunovPolicy(env, u_max=1e9)
    obs, info = env.reset(seed=0)
    c11 = env.unwrapped.model.C_tilde[0, 0]
    s = c11 * 5.0**2
    assert policy.damping(obs.astype(np.float64)) == pytest.approx(1e9 * s / np.sqrt(1 + s * s), rel=1e-6)
    # bounded by u_max and never negative, whatever the speed
    for qd in (0.0, 1.0, 1e3, 1e6):
        o = obs.astype(np.float64).copy()
        o[2] = qd
        assert 0.0 <= policy.damping(o) <= 1e9


def test_reconstruction_law_is_eq_control_2_t() -> None:
    env = gym.make("RopeSway-v0", observation="state", noise="none")
    p = LyapunovReconstructionPolicy(env, u_max_p=1e9, v1_max=1e5, v2_max=1e5, F_max=1.0, F_tilde_max=1.0)
    c11 = env.unwrapped.model.C_tilde[0, 0]
    obs = np.zeros(5)
    for qd in (0.0, 0.3, 10.0):
        obs[2] = qd
        s = c11 * qd**2
        T1 = qd * (1e9 + 1e5)
        T2 = qd * (1.0 + 1e5)
        expected = (
            1e9 * s / np.sqrt(1 + s**2)
            + 1e5 * T1 * s / np.sqrt(1 + (T1 * s) ** 2)
            + 1e5 * T2 * s / np.sqrt(1 + (T2 * s) ** 2)
        )
        assert p.damping(obs) == pytest.approx(expected, rel=1e-9, abs=1e-9)
        assert p.damping(obs) <= 1e9 + 2e5


def run(env: gym.Env, policy, seed: int = 0) -> list[dict]:
    obs, info = env.reset(seed=seed)
    infos = [info]
    while True:
        obs, _, term, trunc, info = env.step(policy.predict(obs)[0])
        infos.append(info)
        if term or trunc:
            return infos


def test_lyapunov_policy_damps_free_vibration() -> None:
    """Theorem 1 under noise, filter and delay: less energy than no control after 200 s, damping
    bounded by the paper's order of 40 kN s/m (u_max = 1e9 with l_dp = 1 m)."""
    env = gym.make("RopeSway-v0", scenario="free_vibration")
    free = run(env, ZeroPolicy(env))
    ctrl = run(env, LyapunovPolicy(env))
    assert ctrl[-1]["energy"] < 0.6 * free[-1]["energy"]
    assert free[-1]["energy"] == pytest.approx(free[0]["energy"], rel=1e-6)  # c_p = 0, U = 0: conserved
    peak = max(i["damping"] for i in ctrl)
    assert 2e4 < peak < 8e4


def test_reconstruction_policy_reduces_resonant_sway() -> None:
    env = gym.make("RopeSway-v0", scenario="resonant")
    free = run(env, ZeroPolicy(env))
    ctrl = run(env, LyapunovReconstructionPolicy(env))
    late = slice(-500, None)
    peak_free = max(abs(i["sway_mid"]) for i in free[late])
    peak_ctrl = max(abs(i["sway_mid"]) for i in ctrl[late])
    assert peak_ctrl < 0.6 * peak_free


def test_policies_need_enough_sensors() -> None:
    env = gym.make("RopeSway-v0", sensor_y=(195.0,))
    with pytest.raises(ValueError, match="design_modes=2 is not allowed"):
        LyapunovPolicy(env, design_modes=2)
    with pytest.raises(ValueError, match="fit_window=2 is not allowed"):
        LyapunovPolicy(env, fit_window=2)
    LyapunovPolicy(gym.make("RopeSway-v0", n_modes=4, params=RopeParams()), design_modes=2)


def test_policies_need_a_configuration() -> None:
    with pytest.raises(ValueError, match=r"config=.* is not allowed: config must be an EnvConfig, or an env"):
        LyapunovPolicy(gym.make("Pendulum-v1"))
    with pytest.raises(ValueError, match=r"config=\{'scenario': 'random'\} is not allowed"):
        make_reference("zero", {"scenario": "random"})


@pytest.mark.parametrize("name", sorted(REFERENCES))
@pytest.mark.parametrize("kwargs", [{}, {"observation": "state", "sensor_y": (100.0, 200.0, 300.0)}])
def test_a_policy_from_the_config_is_the_policy_from_the_env(name: str, kwargs: dict) -> None:
    """From an EnvConfig, the single env, the vector env or a wrapper: the same actions."""
    config = EnvConfig(scenario="random", action_space="physical", c_max=5e5, **kwargs)
    if issubclass(REFERENCES[name], ObserverPolicy) and config.observation == "state":
        with pytest.raises(ValueError, match="observation='state' is not allowed"):
            make_reference(name, config)
        return
    vec = gym.make_vec("RopeSway-v0", num_envs=3, vectorization_mode="vector_entry_point", config=config)
    obs, _ = vec.reset(seed=0)
    for _ in range(10):
        obs, *_ = vec.step(np.full((3, 1), 2e4, np.float32))
    sources = [config, gym.make("RopeSway-v0", config=config), RopeSwayEnv(config), vec]
    actions = [make_reference(name, src).predict(obs)[0] for src in sources]
    for a in actions[1:]:
        np.testing.assert_array_equal(a, actions[0])
    assert make_reference(name, vec).config is vec.unwrapped.config


def test_registry_names_its_policies_and_refuses_unknown_ones() -> None:
    assert REFERENCES == {
        "zero": ZeroPolicy,
        "constant": ConstantDampingPolicy,
        "control_1_t": LyapunovPolicy,
        "control_2_t": LyapunovReconstructionPolicy,
        "clipped_lqr": ClippedLQRPolicy,
        "negative_stiffness": NegativeStiffnessPolicy,
    }
    config = EnvConfig()
    assert isinstance(make_reference("constant", config, damping=3e4), ConstantDampingPolicy)
    assert make_reference("control_2_t", config, v1_max=2e5).v1_max == 2e5
    assert isinstance(make_reference("reconstruction", config), LyapunovReconstructionPolicy)  # the earlier names
    assert isinstance(make_reference("lyapunov", config), LyapunovPolicy)
    with pytest.raises(ValueError, match=r"name='pid' is not allowed: name must be one of \['clipped_lqr', 'constant'"):
        make_reference("pid", config)
    with pytest.raises(ValueError, match=r"u_max=1\.0 is not allowed: 'zero' \(ZeroPolicy\) takes no arguments"):
        make_reference("zero", config, u_max=1.0)
    with pytest.raises(ValueError, match=r"gain=2 is not allowed: 'control_1_t' \(LyapunovPolicy\) takes only u_max"):
        make_reference("control_1_t", config, gain=2)


class Hold(ReferencePolicy):
    """A law with memory, through the documented hook: the first damping of each episode, held."""

    def control(self, obs, state, episode_start):
        held = np.where(episode_start | (state is None), 1e3 * np.abs(obs[:, -2]), state)
        return held, held


def test_a_policy_with_memory_keeps_its_state_per_episode() -> None:
    policy = Hold(EnvConfig(action_space="physical"))
    obs = np.zeros((2, 25))
    obs[:, -2] = [1.0, 2.0]
    a, state = policy.predict(obs, episode_start=np.array([True, True]))
    np.testing.assert_array_equal(a[:, 0], [1e3, 2e3])
    obs[:, -2] = [5.0, 6.0]
    a, state = policy.predict(obs, state=state, episode_start=np.array([False, True]))
    np.testing.assert_array_equal(a[:, 0], [1e3, 6e3])
    single, _ = policy.predict(obs[0], state=state[:1], episode_start=np.array([False]))
    assert single.shape == (1,) and single[0] == 1e3


@pytest.mark.parametrize("observation", ["sway", "state"])
def test_batched_predict_equals_row_by_row(observation: str) -> None:
    """A batch (as a vector env gives) is the same law applied to each row, vectorised."""
    import gymnasium as gym

    from ropesway_gym.control.policies import (
        ConstantDampingPolicy,
        LyapunovPolicy,
        LyapunovReconstructionPolicy,
        ZeroPolicy,
    )

    env = gym.make_vec("RopeSway-v0", num_envs=6, scenario="random", observation=observation)
    obs, _ = env.reset(seed=0)
    for _ in range(12):
        obs, *_ = env.step(np.full((6, 1), 0.2, np.float32))
    single = gym.make("RopeSway-v0", scenario="random", observation=observation)
    for policy in (
        ZeroPolicy(single),
        ConstantDampingPolicy(single, 3e4),
        LyapunovPolicy(single),
        LyapunovReconstructionPolicy(single),
    ):
        batch, _ = policy.predict(obs)
        rows = np.stack([policy.predict(o)[0] for o in obs])
        assert batch.shape == (6, 1)
        np.testing.assert_allclose(batch, rows, rtol=1e-6, atol=1e-7)
        assert np.allclose(policy.damping(obs), [policy.damping(o) for o in obs], rtol=1e-12)
