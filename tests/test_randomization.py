"""Per-episode domain randomisation of the sensor noise level and the actuator delay (``noise_level_range``,
``delay_steps_range``): each rope gets what it drew, and a range of one value is the fixed setting."""

from __future__ import annotations

import numpy as np
import pytest

from ropesway_gym.config import EnvConfig
from ropesway_gym.devices.actuator import BatchActuator
from ropesway_gym.envs.rope_sway import RopeSwayEnv
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.excitation.scenarios import Episode, Scenario
from ropesway_gym.physics.disturbances import NoDisturbance


def test_per_damper_delays_match_fixed_delays() -> None:
    """A line of 9 samples read at delays 0..4 gives, damper for damper, what a fixed-delay actuator gives, over
    runs of several lengths (the line carries over between calls)."""
    rng = np.random.default_rng(0)
    delays = [0, 1, 3, 4, 9]
    batch = BatchActuator(1e6, 0.01, 5, 10.0, len(delays), max_delay=9)
    for i, d in enumerate(delays):
        batch.set_delay(i, d)
    fixed = [BatchActuator(1e6, 0.01, d, 10.0, 1) for d in delays]
    for n in (10, 3, 1, 12, 7):
        cmd = rng.uniform(0, 1e6, len(delays))
        out = batch.run(cmd, n)
        for i, a in enumerate(fixed):
            assert np.array_equal(out[i], a.run(cmd[i : i + 1], n)[0])
    with pytest.raises(ValueError, match="delay="):
        batch.set_delay(0, 10)
    with pytest.raises(ValueError, match="max_delay="):
        BatchActuator(1e6, 0.01, 5, 10.0, 1, max_delay=4)


def _rest(model, rng):  # type: ignore[no-untyped-def]
    return Episode(np.zeros(model.n_modes), np.zeros(model.n_modes), NoDisturbance())


def test_delay_range_of_one_value_is_the_fixed_delay() -> None:
    """Without noise (no draws but the delay's), ``delay_steps_range=(3, 3)`` steps exactly as ``delay_steps=3``."""
    kw = {"scenario": "random", "noise": "none"}
    a = RopeSwayEnv(**kw, delay_steps=3)  # type: ignore[arg-type]
    b = RopeSwayEnv(**kw, delay_steps_range=(3, 3))  # type: ignore[arg-type]
    oa, _ = a.reset(seed=5)
    ob, _ = b.reset(seed=5)
    assert np.array_equal(oa, ob)
    acts = np.random.default_rng(1).uniform(-1, 1, (40, 1)).astype(np.float32)
    for u in acts:
        oa, ra, *_ = a.step(u)
        ob, rb, *_ = b.step(u)
        assert np.array_equal(oa, ob) and ra == rb


def test_each_rope_sees_its_own_noise_level() -> None:
    """Ropes at rest: the readings are the noise alone, uniform on +-level with each rope's drawn level (the
    largest of 800 draws per sensor within 1% of it)."""
    scenario = Scenario("rest", 0.0, _rest, "at rest")
    env = RopeSwayVectorEnv(4, scenario=scenario, noise_level_range=(0.002, 0.05), n_history=1)
    env.reset(seed=[1, 2, 3, 4])
    levels = env.core.noise_level.copy()
    assert np.all((levels >= 0.002) & (levels <= 0.05)) and np.unique(levels).size == 4
    peak = np.zeros(4)
    for _ in range(800):
        obs, *_ = env.step(np.full((4, 1), -1.0, np.float32))
        peak = np.maximum(peak, np.abs(obs[:, :-1]).max(axis=1))
    assert np.all(peak <= levels) and np.all(peak > 0.99 * levels)


def test_ranges_are_checked_and_round_trip() -> None:
    c = EnvConfig(noise_level_range=[0.005, 0.02], delay_steps_range=(2, 8))  # type: ignore[arg-type]
    assert c.noise_level_range == (0.005, 0.02) and c.delay_steps_range == (2, 8) and c.max_delay == 8
    assert EnvConfig.from_dict(c.to_dict()) == c
    for kwargs, name in (
        ({"noise_level_range": (0.02, 0.01)}, "noise_level_range"),
        ({"noise_level_range": 0.01}, "noise_level_range"),
        ({"delay_steps_range": (2.5, 4)}, "delay_steps_range"),
        ({"delay_steps_range": (-1, 4)}, "delay_steps_range"),
    ):
        with pytest.raises(ValueError, match=f"{name}="):
            EnvConfig(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize("plant", ["paper", "converged"])
def test_each_rope_variant_steps_as_an_env_of_that_rope(plant: str) -> None:
    """``rope_variants``: every rope of a vector env, whatever variant its episode drew, gives the trajectory of an
    env built with that rope as its ``params`` (a deterministic scenario without noise, so the draws of the variant
    index change nothing else): readings, q, sway at its own middle, energy."""
    kw = {"scenario": "free_vibration", "noise": "none", "plant": plant}
    if plant == "converged":
        kw["n_elements"] = 40
    variants = ({"l": 300.0}, {"l": 390.0, "c_p": 0.01}, {"m_e": 2500.0, "l_dp": 2.0})
    env = RopeSwayVectorEnv(6, rope_variants=variants, **kw)  # type: ignore[arg-type]
    obs, info = env.reset(seed=list(range(6)))
    drawn = env.core.plant.variant.copy()
    assert set(drawn) <= {1, 2, 3} and len(set(drawn)) >= 2
    ropes = env.config.rope_variants
    assert ropes is not None and ropes[0].l == 300.0 and ropes[1].c_p == 0.01 and ropes[2].l == 390.0
    singles = [RopeSwayEnv(params=ropes[k - 1], **kw) for k in drawn]  # type: ignore[arg-type]
    outs = [s.reset(seed=0) for s in singles]
    acts = np.random.default_rng(2).uniform(-1, 1, (30, 6, 1)).astype(np.float32)
    for a in acts:
        obs, _, _, _, info = env.step(a)
        outs = [s.step(a[i]) for i, s in enumerate(singles)]
        for i, (o, _, _, _, inf) in enumerate(outs):
            np.testing.assert_allclose(obs[i], o, rtol=1e-12, atol=1e-12)
            for key in ("q", "sway_mid", "energy", "damping"):
                np.testing.assert_allclose(info[key][i], inf[key], rtol=1e-12, atol=1e-12, err_msg=key)


def test_three_channel_ropes_keep_their_own_ratio_in_a_six_channel_batch() -> None:
    from ropesway_gym.physics.disturbances import DisturbanceBank, Harmonic, TwoEnds

    bank = DisturbanceBank(2, f2_ratio=0.1)
    bank.set_f2_ratio(0, 0.3)
    bank.set(0, Harmonic(0.2, 0.08))
    bank.set(1, TwoEnds(NoDisturbance(), Harmonic(0.01, 0.1)))
    f = bank(np.array([[1.0, 2.0], [1.0, 2.0]]))
    assert f.shape[-1] == 6
    np.testing.assert_allclose(f[0, :, 3:], 0.3 * f[0, :, :3], rtol=1e-15)


def test_rope_variants_are_checked_and_round_trip() -> None:
    c = EnvConfig(rope_variants=({"l": 300.0}, {"c_p": 0.0}))  # type: ignore[arg-type]
    assert c.rope_variants is not None and c.rope_variants[0].l == 300.0 and c.rope_variants[1].l == c.rope.l
    assert EnvConfig.from_dict(c.to_dict()) == c
    with pytest.raises(ValueError, match="rope_variants"):
        EnvConfig(rope_variants=({"length": 300.0},))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="rope_variants"):
        EnvConfig(rope_variants=())
    with pytest.raises(ValueError, match="sensor_y"):
        EnvConfig(rope_variants=({"l": 200.0},), sensor_y=(250.0,))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"rope_variants\[0\].*H=402.8 is not allowed"):
        EnvConfig(rope_variants=({"l": 500.0},))  # type: ignore[arg-type]
