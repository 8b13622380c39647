"""Action mapping, delay, filter (actuator.py) and sensors (sensors.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from ropesway_gym.devices.actuator import Actuator, BatchActuator, DampingMapping
from ropesway_gym.devices.sensors import StateNoise, SwaySensors
from ropesway_gym.params import RopeParams
from ropesway_gym.physics.model import RopeModel


@settings(deadline=None)  # the first example loads the compiled mapping
@given(a=st.floats(-1.0, 1.0), c_max=st.floats(1e2, 1e8), decades=st.floats(0.5, 8.0))
@example(a=1.0, c_max=100.0, decades=7.999999999999999)  # once gave c_max + 1 ulp
def test_mapping_round_trips(a: float, c_max: float, decades: float) -> None:
    m = DampingMapping(c_max, decades)
    U = m.to_damping(a)
    assert 0.0 <= U <= c_max
    assert float(m.to_action(U)) == pytest.approx(a, abs=1e-9)


@given(U=st.floats(0.0, 1e6))
def test_mapping_inverse_round_trips(U: float) -> None:
    m = DampingMapping()
    assert float(m.to_damping(m.to_action(U))) == pytest.approx(U, rel=1e-9, abs=1e-6)


def test_mapping_endpoints_and_decades() -> None:
    m = DampingMapping(1e6, 4)
    assert float(m.to_damping(-1.0)) == 0.0
    assert float(m.to_damping(1.0)) == pytest.approx(1e6)
    # each quarter of the action range is one decade of damping
    np.testing.assert_allclose(m.to_damping([-0.5, 0.0, 0.5]), 1e6 * (10.0 ** np.array([1, 2, 3]) - 1) / 9999)
    a = np.linspace(-1, 1, 1001)
    assert np.all(np.diff(m.to_damping(a)) > 0)
    # out-of-range inputs are clipped
    assert float(m.to_damping(5.0)) == pytest.approx(1e6)
    assert float(m.to_action(-3.0)) == -1.0


def test_mapping_rejects_bad_limits() -> None:
    with pytest.raises(ValueError, match=r"c_max=-1\.0.*> 0"):
        DampingMapping(-1.0)
    with pytest.raises(ValueError, match="decades=0"):
        DampingMapping(1e6, 0)


def test_delay_then_first_order_lag() -> None:
    dt, fc = 0.01, 10.0
    act = Actuator(1e6, dt, delay_steps=5, cutoff_hz=fc)
    out = np.array([act.step(1e6) for _ in range(30)])
    np.testing.assert_array_equal(out[:5], 0.0)  # 5-sample transport delay
    k = np.arange(1, 26)
    np.testing.assert_allclose(out[5:], 1e6 * (1 - np.exp(-2 * np.pi * fc * dt * k)))  # exact ZOH step response
    act.reset()
    assert act.U == 0.0 and act.step(1e6) == 0.0


def test_actuator_without_filter_or_delay() -> None:
    act = Actuator(1e6, 0.01, delay_steps=0, cutoff_hz=None)
    assert act.step(3e5) == 3e5
    with pytest.raises(ValueError, match="delay_steps=-1"):
        Actuator(1e6, 0.01, delay_steps=-1)
    with pytest.raises(ValueError, match="cutoff_hz=0"):
        Actuator(1e6, 0.01, cutoff_hz=0)


@pytest.mark.parametrize("delay_steps", [0, 3, 5, 12])
def test_run_is_n_steps_in_one(delay_steps: int) -> None:
    """``run(U_cmd, n)`` (one decision of the env) equals ``n`` calls of ``step``, across decisions."""
    rng = np.random.default_rng(delay_steps)
    one, many = (BatchActuator(1e6, 0.01, delay_steps, 10.0, 4) for _ in range(2))
    for _ in range(6):
        U_cmd = rng.uniform(0, 1e6, 4)
        n = int(rng.integers(1, 12))
        expected = np.stack([one.step(U_cmd) for _ in range(n)], axis=1)
        np.testing.assert_array_equal(many.run(U_cmd, n), expected)
        np.testing.assert_array_equal(many.U, one.U)


def test_sensor_noise_is_seeded_and_bounded() -> None:
    model = RopeModel(RopeParams(), 2)
    s = SwaySensors(model, [97.5, 195.0], "uniform", 0.01)
    q = np.array([20.0, 3.0])
    s.reset(np.random.default_rng(3))
    a = np.array([s.measure(q) for _ in range(2000)])
    s.reset(np.random.default_rng(3))
    b = np.array([s.measure(q) for _ in range(2000)])
    np.testing.assert_array_equal(a, b)
    err = a - model.sway(q, np.array([97.5, 195.0]))
    assert np.abs(err).max() <= 0.01 and np.abs(err).max() > 0.009
    g = SwaySensors(model, [195.0], "gaussian", 0.01)
    g.reset(np.random.default_rng(0))
    e = np.array([g.measure(q)[0] for _ in range(4000)]) - model.sway(q, 195.0)
    assert np.std(e) == pytest.approx(0.01, rel=0.05)
    with pytest.raises(ValueError, match="sensor_y"):
        SwaySensors(model, [0.0, 400.0])
    with pytest.raises(ValueError, match="noise='pink'"):
        SwaySensors(model, [100.0], "pink")  # type: ignore[arg-type]


def test_state_noise_is_one_centimetre_of_sway() -> None:
    model = RopeModel(RopeParams(), 2)
    sn = StateNoise(model)
    assert sn.level * model.mode_shapes(195.0)[0] == pytest.approx(0.01)
