"""The compiled decision (``ropesway_gym.envs.decision``) against the env core's numpy path, side by side.

Both step the same ropes from the same seeds with the same actions; every observation, reward, flag and info value
must be equal bit for bit (they share the compiled pieces and add in the same order), over every static-car
scenario, both plants, both observations, both rewards, both action spaces, every noise kind, domain randomisation,
the observer's features (``estimate=True``, both scales), blow-ups and the vector env's autoreset. A single
differing bit fails.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from ropesway_gym.config import EnvConfig
from ropesway_gym.envs.rope_sway import RopeSwayEnv
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.excitation.scenarios import SCENARIOS, Episode, Scenario
from ropesway_gym.physics.disturbances import Harmonic, NoDisturbance

STATIC = sorted(s for s, spec in SCENARIOS.items() if not spec.moving)
STEPS = 25


def _pair(make: Any) -> tuple[Any, Any]:
    """The same env twice, the second on the numpy path."""
    fast, slow = make(), make()
    assert fast.unwrapped.core.compiled is not None, "the compiled decision supports this configuration"
    slow.unwrapped.core.compiled = None
    return fast, slow


def _same(a: Any, b: Any, what: str) -> None:
    if isinstance(a, dict):
        assert list(a) == list(b), what
        for k in a:
            _same(a[k], b[k], f"{what}[{k!r}]")
    elif isinstance(a, tuple):
        assert len(a) == len(b), what
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{what}[{k}]")
    else:
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b), err_msg=what)
        assert np.asarray(a).dtype == np.asarray(b).dtype, what


def _run_single(config: EnvConfig, actions: np.ndarray, seed: int = 3) -> None:
    fast, slow = _pair(lambda: RopeSwayEnv(config))
    _same(fast.reset(seed=seed), slow.reset(seed=seed), "reset")
    for k, a in enumerate(actions):
        got, want = fast.step(a), slow.step(a)
        _same(got, want, f"step {k}")
        if got[2]:
            _same(fast.reset(), slow.reset(), f"reset after step {k}")


def _actions(config: EnvConfig, n: int, shape: tuple[int, ...] = (1,)) -> np.ndarray:
    rng = np.random.default_rng(5)
    hi = 1.0 if config.action_space == "normalized" else config.c_max
    lo = -1.0 if config.action_space == "normalized" else 0.0
    # beyond the bounds too: both paths clip
    return rng.uniform(lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo), (n, *shape)).astype(np.float32)


@pytest.mark.parametrize("plant", ["paper", "converged"])
@pytest.mark.parametrize("scenario", STATIC)
def test_every_scenario_bit_for_bit(scenario: str, plant: str) -> None:
    kw: dict[str, Any] = {"n_elements": 40} if plant == "converged" else {}
    config = EnvConfig(scenario=scenario, plant=plant, **kw)
    _run_single(config, _actions(config, STEPS))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"observation": "state"},
        {"observation": "state", "noise": "gaussian"},
        {"reward": "decay_rate", "ctrl_cost_weight": 0.3},
        {"action_space": "physical"},
        {"noise": "none", "delay_steps": 0, "cutoff_hz": None},
        {"noise": "gaussian", "n_history": 4, "frame_skip": 3, "substeps": 2},
        {"noise_level_range": (0.0, 0.05), "delay_steps_range": (0, 8)},
        {"sensor_y": (97.5, 292.5), "n_modes": 5, "scenario": "wind_random"},
        {"plant": "converged", "n_elements": 30, "observation": "state", "reward": "decay_rate"},
        {"estimate": True},
        {"estimate": True, "estimate_scale": "amplitude", "noise": "gaussian", "delay_steps": 0},
        {
            "plant": "converged",
            "n_elements": 30,
            "estimate": True,
            "reward": "decay_rate",
            "delay_steps_range": (0, 8),
            "noise_level_range": (0.0, 0.05),
        },
    ],
    ids=lambda kw: ",".join(f"{k}={v}" for k, v in kw.items()),
)
def test_every_option_bit_for_bit(kwargs: dict[str, Any]) -> None:
    config = EnvConfig(**{"scenario": "disturbed_random", **kwargs})
    _run_single(config, _actions(config, STEPS))


def _blows_up(model: Any, rng: np.random.Generator) -> Episode:
    """Half the episodes start far above the blow-up energy; a quarter are forced at 1e300 m (a non-finite state
    in the first sample)."""
    q0 = np.zeros(model.n_modes)
    x = rng.random()
    q0[0] = 1e5 if x < 0.5 else 1.0
    return Episode(q0, np.zeros(model.n_modes), Harmonic(1e300, 0.08) if x > 0.75 else NoDisturbance())


def test_blowups_bit_for_bit_single_and_vector() -> None:
    """Both kinds of blow-up (energy above the bound; a non-finite state, kept at its last finite value) end the
    episode the same way on both paths, and the vector env's autoreset carries on the same."""
    scenario = Scenario("blows_up", 0.0, _blows_up, "test: blow-ups")
    config = EnvConfig(scenario=scenario)
    _run_single(config, _actions(config, 30), seed=0)
    fast, slow = _pair(lambda: RopeSwayVectorEnv(4, config=config, max_episode_steps=7))
    _same(fast.reset(seed=1), slow.reset(seed=1), "reset")
    terminated = 0
    for k, a in enumerate(_actions(config, 30, (4, 1))):
        got, want = fast.step(a), slow.step(a)
        _same(got, want, f"step {k}")
        terminated += int(np.sum(got[2]))
    assert terminated > 0  # the test saw blow-ups


@pytest.mark.parametrize("scenario", ["random", "wind_random", "building_random", "estimate"])
def test_vector_env_bit_for_bit_with_autoreset(scenario: str) -> None:
    """``estimate``: the observer's features (``estimate=True``) on ``wind_random``."""
    estimate = scenario == "estimate"
    config = EnvConfig(scenario="wind_random" if estimate else scenario, estimate=estimate)
    fast, slow = _pair(lambda: RopeSwayVectorEnv(3, config=config, max_episode_steps=9))
    _same(fast.reset(seed=[4, 5, 6]), slow.reset(seed=[4, 5, 6]), "reset")
    for k, a in enumerate(_actions(config, STEPS, (3, 1))):
        _same(fast.step(a), slow.step(a), f"step {k}")


def test_a_disturbance_without_compiled_form_takes_the_numpy_path() -> None:
    """A user disturbance with its own ``__call__`` has no compiled form: the core steps it on the numpy path (the
    compiled decision says it is not ready), then returns to the compiled one at the next episode that allows it."""

    class Custom(NoDisturbance):
        def __call__(self, t: float) -> tuple[float, float, float]:
            return (0.01 * np.sin(0.5 * t), 0.005 * np.cos(0.5 * t), -0.0025 * np.sin(0.5 * t))

    def draw(model: Any, rng: np.random.Generator) -> Episode:
        q0 = np.zeros(model.n_modes)
        q0[0] = rng.random()
        return Episode(q0, np.zeros(model.n_modes), Custom() if q0[0] < 0.5 else NoDisturbance())

    env = RopeSwayEnv(scenario=Scenario("custom", 0.0, draw, "test"))
    ready = []
    for seed in range(6):
        env.reset(seed=seed)
        env.step(np.zeros(1, np.float32))
        ready.append(env.core.compiled.ready)
        assert env.core.compiled.fresh == ready[-1]
    assert True in ready and False in ready
