"""Behaviour cloning of clipped negative stiffness (``ropesway_gym.rl.imitation``) and the amplitude-scaled
observer features (``EnvConfig(estimate_scale="amplitude")``) it is compared on (issue 30, representation and
scale)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from ropesway_gym.config import EnvConfig
from ropesway_gym.control.observer import AMPLITUDE_FLOOR, FEATURES, ObserverFeatures
from ropesway_gym.control.policies import make_reference
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.evaluation.tasks import get_task

pytest.importorskip("stable_baselines3")
from ropesway_gym.rl import imitation
from ropesway_gym.rl.agents import load_agent, make_kwargs

ENV_ID = "RopeSway-DecayEstimate-v0"


def _config(env_id: str = ENV_ID, **changes: object) -> EnvConfig:
    kw = make_kwargs(env_id, {})
    kw.pop("max_episode_steps")
    return EnvConfig(**kw).replace(**changes)


@pytest.mark.parametrize("env_id", [ENV_ID, "RopeSway-WindEstimate-v0"])
def test_the_label_is_the_negative_stiffness_policys_action(env_id: str) -> None:
    """At every state of a rollout driven by other actions (a clone's states in DAgger), the label equals the action
    :class:`NegativeStiffnessPolicy` gives on the same observations, to the float32 rounding of the features both
    observers read (the label's observer is the env's, the policy's its own); on the decay family's episodes and on
    the wind family's (wind sway, two ropes, the noise and the delay drawn per episode)."""
    cfg = _config(env_id)
    env = RopeSwayVectorEnv(4, 300, config=cfg)
    obs, _ = env.reset(seed=3)
    pol = make_reference("negative_stiffness", cfg)
    state, start = None, np.ones(4, bool)
    rng = np.random.default_rng(0)
    differ = 0
    for _ in range(299):
        label = imitation.law_action(env)
        a, state = pol.predict(obs, state, start)
        np.testing.assert_allclose(label, a, atol=1e-5)
        driven = rng.uniform(-1, 1, (4, 1)).astype(np.float32)  # not the law: its states are not the law's
        differ += int(np.any(np.abs(driven - a) > 0.1))
        state.last_cmd = pol.applied(pol.mapping.to_damping(driven.ravel().astype(np.float64)))
        obs, *_ = env.step(driven)
        start = np.zeros(4, bool)
    assert differ > 200


def test_the_label_needs_the_envs_observer() -> None:
    env = RopeSwayVectorEnv(1, 10, config=_config(estimate=False))
    with pytest.raises(ValueError, match="estimate"):
        imitation.law_action(env)


def test_the_loss_is_one_sided_at_the_bounds() -> None:
    """A mean beyond a bound the label sits on acts as the bound: no loss, no gradient; inside, squared error."""
    mean = torch.tensor([-3.0, -0.5, 2.0, 0.5, 0.0], requires_grad=True)
    label = torch.tensor([-1.0, -1.0, 1.0, 1.0, 0.25])
    loss = imitation.clipped_loss(mean, label)
    loss.backward()
    assert float(loss.detach()) == pytest.approx((0.5**2 + 0.5**2 + 0.25**2) / 5)
    assert mean.grad is not None
    assert mean.grad[0] == 0 and mean.grad[2] == 0
    assert mean.grad[1] > 0 and mean.grad[3] < 0 and mean.grad[4] < 0


def test_a_clone_learns_the_law_and_loads_as_an_agent(tmp_path) -> None:
    """A small clone (round 0 and one DAgger round) lowers its loss, is written as a run folder that ``load_agent``
    reads, acts there as it did in memory, and the same seed gives the same clone."""
    said: list[str] = []
    runs = []
    for name in ("a", "b"):
        r = imitation.clone(tmp_path / name, ENV_ID, "ppo", rounds=1, steps=100, n_envs=4, epochs=100, seed=1,
                            say=said.append)  # fmt: skip
        runs.append(r)
    first = runs[0]
    assert len(said) == 4 and "states of the law" in said[0] and "states of the clone" in said[1]
    obs, labels, _ = imitation.collect(_config(), 50, 2, seed=77)
    a = load_agent(tmp_path / "a").predict(obs)[0]
    b = load_agent(tmp_path / "b").predict(obs)[0]
    np.testing.assert_array_equal(a, b)
    assert runs[1].loss == first.loss
    # on states of other episodes the clone is far closer to the law than the untrained network's mean (about 0)
    err = float(imitation.clipped_loss(torch.as_tensor(a), torch.as_tensor(labels)))
    untrained = float(imitation.clipped_loss(torch.zeros(labels.shape), torch.as_tensor(labels)))
    assert err < 0.5 * untrained, (err, untrained)  # measured: 0.31
    assert first.loss[1] < 0.5 * untrained


def test_the_amplitude_scale_is_homogeneous_of_degree_zero() -> None:
    """The observer is linear in its readings for given commands: readings ten times larger give the same
    amplitude-scaled features (to rounding) and a logarithm one larger; the metre-scaled ones scale by ten."""
    cfg = _config(estimate_scale="amplitude")
    n_s = len(cfg.positions)
    rng = np.random.default_rng(2)
    feats = [
        ObserverFeatures(cfg, 3),
        ObserverFeatures(cfg, 3),
        ObserverFeatures(cfg.replace(estimate_scale="metres"), 3),
    ]
    idx = np.arange(3)
    readings = rng.normal(0.0, 0.3, (20, 3, n_s))
    for k, f in enumerate(feats):
        f.reset(idx, readings[0] * (10.0 if k == 1 else 1.0))
    for t in range(1, 20):
        for k, f in enumerate(feats):
            f.advance(np.full(3, 5e3))
            f.correct(idx, readings[t] * (10.0 if k == 1 else 1.0))
    small, large, metres = (f.values(idx) for f in feats)
    assert small.shape == (3, len(FEATURES) + 1) and metres.shape == (3, len(FEATURES))
    A = np.hypot(metres[:, 3], metres[:, 4])
    assert (A > AMPLITUDE_FLOOR).all()
    np.testing.assert_allclose(small[:, :-1], metres / A[:, None], rtol=1e-12)
    np.testing.assert_allclose(large[:, :-1], small[:, :-1], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(large[:, -1], small[:, -1] + 1.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(small[:, -1], np.log10(A / cfg.max_sway), rtol=1e-12)


def test_the_amplitude_scale_in_the_env() -> None:
    """The env's observation holds the scaled features and the log amplitude within their bound; at rest the floor
    keeps them finite."""
    task = get_task("decay_1m")
    cfg = task.config.replace(estimate=True, estimate_scale="amplitude")
    env = RopeSwayVectorEnv(2, 50, config=cfg)
    obs, _ = env.reset(seed=0)
    n_f = len(FEATURES) + 1
    assert obs.shape[1] == n_f + cfg.n_history * len(cfg.positions) + 1
    assert np.all(np.abs(obs[:, : n_f - 1]) <= 5.0) and np.isfinite(obs).all()
    assert env.single_observation_space.contains(obs[0])
    quiet = ObserverFeatures(cfg, 1)  # a rope at rest: the floor keeps the features finite
    quiet.reset(np.arange(1), np.zeros((1, len(cfg.positions))))
    f = quiet.values(np.arange(1))
    assert np.all(f[0, :-1] == 0) and f[0, -1] == pytest.approx(np.log10(AMPLITUDE_FLOOR / cfg.max_sway), abs=1e-12)


def test_estimate_scale_is_checked() -> None:
    with pytest.raises(ValueError, match="estimate_scale"):
        EnvConfig(estimate_scale="amplitude")
    with pytest.raises(ValueError, match="estimate_scale='cm'"):
        EnvConfig(estimate=True, estimate_scale="cm")


def test_the_wind_clone_is_scored_on_the_wind_task(tmp_path) -> None:
    """``ropesway clone --family wind --quick``: the clone of the wind family's id, in ``runs/wind``, scored per round
    on ``wind_1200s`` by the steady RMS sway against the law and the best passive damper (the law's fraction 1, the
    passive damper's 0), written as ``clone_wind.{json,md}``; the decay family's names are not touched."""
    import json

    from ropesway_gym.experiments import clone as experiment

    said: list[str] = []
    result = experiment.run(tmp_path / "out", ["raw"], quick=True, runs=tmp_path / "runs", say=said.append,
                            family="wind")  # fmt: skip
    assert (tmp_path / "runs" / "wind" / "model.zip").is_file()
    assert load_agent(tmp_path / "runs" / "wind").model.observation_space.shape == (
        RopeSwayVectorEnv(1, 10, config=_config("RopeSway-WindEstimate-v0")).single_observation_space.shape
    )
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["clone_wind.json", "clone_wind.md"]
    assert result["settings"]["env"] == "RopeSway-WindEstimate-v0" and result["task"] == "wind_1200s"
    law, passive = result["law"], result["passive"]
    assert passive["damping"] == pytest.approx(experiment.passive_damping("wind_1200s"))
    assert law["fraction"] == pytest.approx(1.0)
    rows = result["variants"]["raw"]["rounds"]
    assert [r["round"] for r in rows] == [0, 1]
    for r in rows:
        p, n = passive["steady_rms"], law["steady_rms"]
        assert r["fraction"] == pytest.approx((p - r["steady_rms"]) / (p - n))
        assert r["below_passive"] == pytest.approx(1 - r["steady_rms"] / p)
    assert json.loads((tmp_path / "out" / "clone_wind.json").read_text())["family"] == "wind"
    text = (tmp_path / "out" / "clone_wind.md").read_text()
    assert "on `wind_1200s`" in text and "`ropesway clone --family wind --quick`" in text
    assert "| raw | 1 |" in text and "below best passive" in text
    assert "best passive" in said[1] and "raw round 1" in said[-2]
    assert experiment.FAMILIES["decay"].folder("amplitude") == "amplitude"
    assert experiment.FAMILIES["wind"].folder("amplitude") == "wind_amplitude"
    with pytest.raises(ValueError, match="family"):
        experiment.run(tmp_path / "x", family="car")
