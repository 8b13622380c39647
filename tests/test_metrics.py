"""metrics.equivalent_damping: the decay rate of a free decay as a damping ratio, against closed forms and the
converged plant's exact modal damping."""

from __future__ import annotations

import numpy as np
import pytest

from ropesway_gym.config import EnvConfig
from ropesway_gym.control.policies import make_reference
from ropesway_gym.evaluation.episodes import rollout
from ropesway_gym.evaluation.metrics import envelope_peaks, equivalent_damping
from ropesway_gym.physics.converged import ConvergedRopeModel

W1 = 2 * np.pi * 0.0777


@pytest.mark.parametrize("zeta", [0.0, 0.00175, 0.004, 0.05])
def test_damped_oscillator_gives_its_ratio(zeta: float) -> None:
    """x = exp(-zeta w t) cos(w_d t + phi): its peaks lie exactly on exp(-zeta w t), so the fit is exact up to the
    peak refinement (a parabola through samples 0.1 s apart: error ~ (w dt)^2 / 8 per peak, the same factor on
    every peak, so it cancels from the slope)."""
    t = np.arange(0.0, 600.0, 0.1)
    wd = W1 * np.sqrt(1 - zeta**2)
    x = 1.4 * np.exp(-zeta * W1 * t) * np.cos(wd * t + 0.3)
    fit = equivalent_damping(t, x, W1)
    assert fit.zeta_eq == pytest.approx(zeta, abs=2e-6 + 1e-3 * zeta)
    assert fit.low <= fit.zeta_eq <= fit.high and fit.n_peaks == pytest.approx(2 * 600 * wd / (2 * np.pi), abs=2)


def test_noise_is_inside_the_interval() -> None:
    """With 1% multiplicative noise on the peaks' heights, the 95% Theil-Sen interval holds the true value."""
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 600.0, 0.1)
    hits = 0
    for _ in range(40):
        x = np.exp(-0.002 * W1 * t) * np.cos(W1 * t + rng.uniform(0, 6)) * (1 + 0.01 * rng.standard_normal(t.size))
        fit = equivalent_damping(t, x, W1)
        hits += fit.low <= 0.002 <= fit.high
    assert hits >= 34  # 95% nominal; >= 34 of 40 holds with probability > 0.99 for a 95% interval


def test_window_and_bad_input() -> None:
    t = np.arange(0.0, 300.0, 0.1)
    x = np.exp(-0.01 * W1 * t) * np.sin(W1 * t)
    fit = equivalent_damping(t, x, W1, window=(50.0, 250.0))
    assert 50.0 <= fit.t_start < fit.t_end <= 250.0 and fit.zeta_eq == pytest.approx(0.01, rel=1e-3)
    with pytest.raises(ValueError, match="omega_1"):
        equivalent_damping(t, x, 0.0)
    with pytest.raises(ValueError, match="window"):
        equivalent_damping(t, x, W1, window=(5.0, 1.0))
    with pytest.raises(ValueError, match="peaks"):
        equivalent_damping(t[:50], x[:50], W1)
    tp, ap = envelope_peaks(t, x)
    assert np.all(np.diff(tp) > 0) and np.all(ap > 0)


def test_converged_plant_with_the_best_passive_damper_decays_at_the_exact_rate() -> None:
    """The paper's test 1 on the converged plant (c_p = 0), the env's sensors, noise, filter and delay, a constant
    damper at the optimum: the first mode's q decays at the modal damping ratio of that damper (exact to 3e-5 for
    200 elements, README); 600 s, fitted over 50-550 s (the higher modes have died out by 50 s)."""
    config = EnvConfig(scenario="free_vibration", plant="converged", n_elements=100)
    model = ConvergedRopeModel(config.rope, 100)
    c_opt, zeta = model.optimal_damper()
    run = rollout(make_reference("constant", config, damping=c_opt), config, [0], steps=6000, keys=("q",))
    t = config.decision_period * np.arange(1, 6001)
    fit = equivalent_damping(t, run.traces["q"][:, 0, 0], 2 * np.pi * model.natural_frequencies[0], (50.0, 550.0))
    assert fit.zeta_eq == pytest.approx(zeta, rel=0.02)
    assert fit.low < fit.high and fit.high - fit.low < 0.1 * zeta  # tight: the metric separates 1.1x from 1x


def test_decay_rates_study(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """``ropesway decay-rates`` on a short decay (300 s, 100 elements; a 240 s window holds ~37 peaks, so the fit is
    within a few percent, measured 4%): the passive optimum near its exact ratio, control_1_t above it, zero ~ 0."""
    from ropesway_gym.experiments import decay_rates

    args = ["--seeds", "0", "--seconds", "300", "--window", "50", "290", "--elements", "100", "--out", str(tmp_path)]
    found = decay_rates.main([*args, "--no-progress"])
    passive = next(v for k, v in found.items() if k.startswith("best passive"))[0]
    assert passive == pytest.approx(0.00175, rel=0.1) and abs(found["zero"][0]) < 2e-4
    assert found["control_1_t (paper)"][0] > 1.3 * passive
    assert (tmp_path / "decay_rates.md").exists()
    with pytest.raises(SystemExit, match="--window"):
        decay_rates.main(["--window", "500", "700", "--out", str(tmp_path)])
