"""``reward="decay_rate"``: the energy's log decrement per decision as a damping ratio in percent."""

from __future__ import annotations

import numpy as np
import pytest

from ropesway_gym.config import EnvConfig, plant_model
from ropesway_gym.control.policies import make_reference
from ropesway_gym.envs.core import DECAY_FLOOR, RopeSwayCore
from ropesway_gym.evaluation.episodes import rollout
from ropesway_gym.physics.converged import ConvergedRopeModel

DECAY = {"scenario": "free_vibration", "plant": "converged", "n_elements": 50, "params": {"c_p": 0.0, "l_dp": 1.0}}


def test_the_episode_sum_telescopes_to_the_log_energy_ratio() -> None:
    """With no effort cost the rewards add up to ``scale * ln((V_0 + e) / (V_T + e))``, whatever the policy."""
    config = EnvConfig(**DECAY, reward="decay_rate", ctrl_cost_weight=0.0)
    core = RopeSwayCore(config)
    ref = core.model.energy_ref
    r = rollout(make_reference("control_1_t", config), config, [3], 400, ("energy",))
    v0, vT = r.initial["energy"][0], r.traces["energy"][-1, 0]
    expected = core.rate_scale * np.log((v0 + DECAY_FLOOR * ref) / (vT + DECAY_FLOOR * ref))
    assert r.total("reward")[0] == pytest.approx(expected, rel=1e-9)
    assert expected > 1.0  # the law damps: the check is not 0 = 0


def test_a_constant_damper_earns_its_modal_damping_ratio_in_percent() -> None:
    """A free decay in the first mode with the exact optimal damper (``optimal_damper``, checked against the
    hanging-rope solution elsewhere) earns ``100 zeta_1`` per decision on average. The higher modes the test-1
    start excites decay at other rates: 5% allowed (measured 3%)."""
    config = EnvConfig(**DECAY, reward="decay_rate", ctrl_cost_weight=0.0)
    model = plant_model(config)
    assert isinstance(model, ConvergedRopeModel)
    c_opt, zeta = model.optimal_damper()
    r = rollout(make_reference("constant", config, damping=c_opt), config, [0], 3000)
    assert float(np.mean(r.traces["reward"])) == pytest.approx(100 * zeta, rel=0.05)


def test_an_undamped_rope_earns_nothing_and_the_effort_term_is_kept() -> None:
    config = EnvConfig(**DECAY, reward="decay_rate")
    r = rollout(make_reference("zero", config), config, [0], 200)
    assert np.abs(r.traces["reward"]).max() < 1e-6  # c_p = 0, no damper: energy conserved
    U = 1e5
    r = rollout(make_reference("constant", config, damping=U), config, [0], 200)
    free = rollout(make_reference("constant", config, damping=U), EnvConfig(**DECAY, reward="decay_rate",
                   ctrl_cost_weight=0.0), [0], 200)  # fmt: skip
    # After a few decisions the delay and the 10 Hz filter have settled: the applied mean is U.
    assert np.allclose((free.traces["reward"] - r.traces["reward"])[5:], 0.1 * U / config.c_max, rtol=1e-6)


def test_a_bad_reward_name_is_refused() -> None:
    with pytest.raises(ValueError, match="reward='speed' is not allowed"):
        EnvConfig(reward="speed")  # type: ignore[arg-type]
