"""``EnvConfig(room_sensor=True)``: the sway observation adds the machine room's displacement ``f1`` (eq. BC1), read
each decision with the sway sensors' noise, and changes nothing else."""

from __future__ import annotations

import numpy as np
import pytest

from ropesway_gym.config import EnvConfig
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv

CONFIGS = {
    "paper, disturbed_random": EnvConfig(scenario="disturbed_random"),
    "converged, building_random": EnvConfig(scenario="building_random", plant="converged", estimate=True),
}


@pytest.mark.parametrize("name", list(CONFIGS))
def test_the_room_readings_are_f1_and_the_rest_is_unchanged(name: str) -> None:
    """Without noise, the last ``n_history`` entries before the previous action are ``info["f1"]`` of the last
    ``n_history`` decisions (float32 rounding apart), and the rest of the observation is the one without the sensor
    (the same seed, the same actions: the plant never sees the sensor). The machine room must move, or the
    test would pass on zeros."""
    cfg = CONFIGS[name].replace(noise="none")
    n, h = 2, cfg.n_history
    base = RopeSwayVectorEnv(num_envs=n, max_episode_steps=300, config=cfg)
    room = RopeSwayVectorEnv(num_envs=n, max_episode_steps=300, config=cfg.replace(room_sensor=True))
    o0, _ = base.reset(seed=11)
    o1, _ = room.reset(seed=11)
    assert o1.shape == (n, o0.shape[1] + h) and room.single_observation_space.shape == (o0.shape[1] + h,)
    actions = np.random.default_rng(0).uniform(-1, 1, (250, n, 1)).astype(np.float32)
    f1 = []
    for a in actions:
        o0, *_, i0 = base.step(a)
        o1, *_, i1 = room.step(a)
        np.testing.assert_array_equal(i0["f1"], i1["f1"])
        f1.append(i1["f1"])
        np.testing.assert_array_equal(np.delete(o1, np.s_[-1 - h : -1], axis=1), o0)
        if len(f1) >= h:
            want = np.stack(f1[-h:], axis=1).astype(np.float32)
            np.testing.assert_allclose(o1[:, -1 - h : -1], want, rtol=0, atol=1e-7)
    assert np.ptp(np.asarray(f1)) > 0.01  # m: the room moved


def test_the_room_readings_carry_the_sensors_noise() -> None:
    """With the paper's uniform +-1 cm noise each reading is within 1 cm of ``f1`` and not equal to it, and the
    same seed gives the same readings."""
    cfg = EnvConfig(scenario="disturbed_random", room_sensor=True)
    envs = [RopeSwayVectorEnv(num_envs=3, max_episode_steps=100, config=cfg) for _ in range(2)]
    for e in envs:
        e.reset(seed=4)
    errors = []
    for _ in range(50):
        steps = [e.step(np.zeros((3, 1), np.float32)) for e in envs]
        np.testing.assert_array_equal(steps[0][0], steps[1][0])
        obs, info = steps[0][0], steps[0][4]
        errors.append(obs[:, -2] - info["f1"])
    err = np.abs(np.asarray(errors))
    assert err.max() <= 0.01 + 1e-6 and err.mean() > 0.002


@pytest.mark.parametrize(
    ("kwargs", "allowed"),
    [
        ({"observation": "state"}, "observation='state'"),
        ({"scenario": "car_trip"}, "moving-car"),
        ({"room_sensor": 1}, "True or False"),
    ],
)
def test_the_room_sensor_is_refused_where_it_has_no_place(kwargs: dict[str, object], allowed: str) -> None:
    with pytest.raises(ValueError, match=rf"room_sensor=.* is not allowed.*{allowed}"):
        EnvConfig(**{"room_sensor": True, **kwargs})  # type: ignore[arg-type]
