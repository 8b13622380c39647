"""The native vector env (envs/rope_sway_vector.py) and its SB3 adapter (sb3_vec.py): step for step the same
transitions as independent single envs, autoreset, seeding, invalid actions."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from nan_disturbance import NaNAfter

import ropesway_gym  # noqa: F401
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.excitation.scenarios import SCENARIOS, Episode, Scenario
from ropesway_gym.physics.disturbances import Disturbance

KEYS = ("sway_mid", "damper_velocity", "damping", "energy", "damping_cmd", "f1", "t")


def _close(a: Any, b: Any, what: str, scale: float = 0.0) -> None:
    """Equal to 1e-12 relative to ``b`` or to ``scale`` (the size of the terms summed into ``b``, for sums that
    cancel, like the damper velocity of a 199-mode rope near its fixed end)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    scale = max(float(np.abs(b).max(initial=0.0)), scale, 1e-300)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * scale, err_msg=what)


def run_side_by_side(n: int, steps: int, max_episode_steps: int, seed: int = 0, **kwargs: Any) -> int:
    """Step a vector env and n single envs seeded seed + i with the same random actions; compare everything.
    Returns the number of autoresets seen."""
    vec = RopeSwayVectorEnv(n, max_episode_steps=max_episode_steps, **kwargs)
    singles = [gym.make("RopeSway-v0", max_episode_steps=max_episode_steps, **kwargs) for _ in range(n)]
    obs, info = vec.reset(seed=seed)
    for i, env in enumerate(singles):
        o, inf = env.reset(seed=seed + i)
        _close(obs[i], o, f"reset obs {i}")
        for k in KEYS:
            _close(info[k][i], inf[k], f"reset {k} {i}")
    rng = np.random.default_rng(seed)
    space = vec.single_action_space
    done = [False] * n
    resets = 0
    for step in range(steps):
        actions = rng.uniform(space.low, space.high, (n, 1)).astype(np.float32)
        obs, reward, term, trunc, info = vec.step(actions)
        for i, env in enumerate(singles):
            if done[i]:
                o, inf = env.reset()
                r, te, tr = 0.0, False, False
                resets += 1
            else:
                o, r, te, tr, inf = env.step(actions[i])
            where = f"step {step} env {i}"
            _close(obs[i], o, f"obs, {where}")
            _close(reward[i], r, f"reward, {where}")
            assert (term[i], trunc[i]) == (te, tr), where
            for k in (*KEYS, "q", "q_dot"):
                rope = env.unwrapped
                terms = float(np.abs(np.ravel(rope.plant.z)[rope.plant.z.size // 2 :] * rope.core.phi_d).sum())
                # the damper velocity sums 199 modal velocities that nearly cancel near the rope's end: 1e-10 of
                # the sum of |terms| (measured 1.4e-12), not of the result
                _close(info[k][i], inf[k], f"{k}, {where}", 100 * terms if k == "damper_velocity" else 0.0)
            done[i] = te or tr
    return resets


@pytest.mark.parametrize(
    ("scenario", "observation", "plant"),
    [
        (s, o, p)
        for s in sorted(SCENARIOS)
        for o in ("sway", "state")
        for p in ("paper", "converged")
        if not SCENARIOS[s].moving or o == "sway"  # what a moving car supports
    ],
)
def test_same_transitions_as_single_envs(scenario: str, observation: str, plant: str) -> None:
    resets = run_side_by_side(
        3, 16, max_episode_steps=6, seed=7, scenario=scenario, observation=observation, plant=plant
    )
    assert resets == 6  # two autoreset boundaries per env


def test_same_transitions_many_modes_and_options() -> None:
    run_side_by_side(2, 8, 5, seed=3, scenario="random", n_modes=50, substeps=2)
    run_side_by_side(
        2, 8, 5, seed=4, scenario="random", noise="gaussian", action_space="physical", delay_steps=0, cutoff_hz=None
    )


def test_custom_disturbance_without_sines() -> None:
    class Ramp(Disturbance):
        def __call__(self, t: float) -> tuple[float, float, float]:
            return 1e-3 * t, 1e-3, 0.0

    ramp = Scenario("ramp", 0.0315, lambda m, rng: Episode(np.zeros(m.n_modes), np.zeros(m.n_modes), Ramp()), "")
    run_side_by_side(2, 4, 10, scenario=ramp)


def test_make_vec_returns_the_native_env() -> None:
    for mode in ("vector_entry_point", None):
        envs = gym.make_vec("RopeSway-v0", num_envs=3, vectorization_mode=mode, scenario="random")
        assert isinstance(envs.unwrapped, RopeSwayVectorEnv)
        assert envs.unwrapped.max_episode_steps == 2000
        assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
        obs, _ = envs.reset(seed=0)
        assert obs.shape == (3, 25) and envs.observation_space.contains(obs)


def test_next_step_autoreset() -> None:
    envs = RopeSwayVectorEnv(2, max_episode_steps=3, scenario="random")
    obs0, _ = envs.reset(seed=1)
    for _ in range(3):
        obs, reward, term, trunc, info = envs.step(np.zeros((2, 1), np.float32))
    assert trunc.all() and not term.any()
    obs, reward, term, trunc, info = envs.step(np.ones((2, 1), np.float32))  # ignored: the envs reset
    assert np.all(reward == 0.0) and not (term.any() or trunc.any())
    assert np.all(info["t"] == 0.0) and np.all(obs[:, -1] == -1.0)
    assert not np.array_equal(obs, obs0)  # the generator went on: a new episode


def test_seeding_reproduces_and_differs() -> None:
    envs = RopeSwayVectorEnv(3, scenario="random")
    a = [envs.reset(seed=5)[0]] + [envs.step(np.zeros((3, 1), np.float32))[0] for _ in range(3)]
    b = [envs.reset(seed=5)[0]] + [envs.step(np.zeros((3, 1), np.float32))[0] for _ in range(3)]
    np.testing.assert_array_equal(np.array(a), np.array(b))
    assert not np.array_equal(a[0][0], a[0][1])  # env i is seeded 5 + i
    c = envs.reset(seed=[5, 6, 7])[0]
    np.testing.assert_array_equal(c, a[0])
    assert not np.array_equal(envs.reset()[0], a[0])


@pytest.mark.parametrize(
    "actions",
    [np.full((2, 1), np.nan), np.array([[0.0], [np.inf]]), np.zeros(2), np.zeros((2, 2)), np.zeros((3, 1))],
    ids=["nan", "inf", "flat", "wide", "long"],
)
def test_invalid_actions_raise(actions: np.ndarray) -> None:
    envs = RopeSwayVectorEnv(2)
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"(?s)actions=.* is not allowed: actions must"):
        envs.step(actions.astype(np.float32))


def test_bad_arguments_name_the_parameter() -> None:
    with pytest.raises(ValueError, match="num_envs=0"):
        RopeSwayVectorEnv(0)
    with pytest.raises(ValueError, match="n_history=0"):
        RopeSwayVectorEnv(2, n_history=0)


def test_numerical_blowup_terminates_one_env_without_nan() -> None:
    envs = RopeSwayVectorEnv(3, scenario="free_vibration")
    ref = RopeSwayVectorEnv(3, scenario="free_vibration")
    obs0, _ = envs.reset(seed=0)
    ref.reset(seed=0)
    envs.plant.disturbances.set(1, NaNAfter(0.035))  # NaN input in the 4th of 10 samples of env 1
    a = np.zeros((3, 1), np.float32)
    obs, reward, term, trunc, info = envs.step(a)
    o_ref, r_ref, *_ = ref.step(a)
    assert list(term) == [False, True, False] and list(info["numerical_blowup"]) == [False, True, False]
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(reward)) and np.all(np.isfinite(info["q"]))
    np.testing.assert_array_equal(obs[1], obs0[1])  # the last finite observation
    assert info["t"][1] == pytest.approx(0.04) and info["t"][0] == pytest.approx(0.1)
    np.testing.assert_array_equal(obs[[0, 2]], o_ref[[0, 2]])
    np.testing.assert_array_equal(reward[[0, 2]], r_ref[[0, 2]])


def test_sb3_adapter_semantics_and_ppo() -> None:
    from stable_baselines3 import PPO

    from ropesway_gym.rl.vec_env import SB3VecEnvAdapter

    env = SB3VecEnvAdapter(RopeSwayVectorEnv(4, max_episode_steps=3, scenario="random"))
    env.seed(11)
    obs = env.reset()
    np.testing.assert_array_equal(obs, RopeSwayVectorEnv(4, scenario="random").reset(seed=11)[0])
    for _ in range(3):
        obs, reward, dones, infos = env.step(np.zeros((4, 1), np.float32))
    assert dones.all() and reward.dtype == np.float32
    assert all(i["TimeLimit.truncated"] and i["terminal_observation"].shape == (25,) for i in infos)
    assert not np.array_equal(obs, infos[0]["terminal_observation"][None].repeat(4, 0))
    assert np.all(obs[:, -1] == -1.0)  # reset observations: damper off
    obs, reward, dones, infos = env.step(np.zeros((4, 1), np.float32))
    assert not dones.any() and np.all(reward != 0.0)  # stepped, not an autoreset step

    env = SB3VecEnvAdapter(RopeSwayVectorEnv(8, max_episode_steps=50, scenario="random"))
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=64, n_epochs=2, seed=0, device="cpu")
    model.learn(512)
    action, _ = model.predict(env.reset(), deterministic=True)
    assert action.shape == (8, 1) and np.all(np.abs(action) <= 1)
