"""``ropesway datasets``: Minari datasets of the classical laws that load, recover their env and replay exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

minari = pytest.importorskip("minari")
pytest.importorskip("jax")
from ropesway_gym.experiments import datasets  # noqa: E402
from ropesway_gym.rl.agents import load_agent  # noqa: E402


@pytest.fixture
def store(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    return tmp_path / "minari"


def test_a_dataset_loads_recovers_its_env_and_replays(store: Path) -> None:
    """Its env, recovered from the dataset alone, reset with an episode's seed and driven by its actions, gives its
    observations and rewards bit for bit; the actions are the law's (the damper often off: a = -1)."""
    datasets.create("decay_estimate", "negative_stiffness", 2, steps=40, say=lambda s: None)
    name = datasets.dataset_id("decay_estimate", "negative_stiffness")
    assert name == "ropesway/decay-estimate/negative-stiffness-v0"
    d = minari.load_dataset(name)
    assert d.total_episodes == 2 and d.total_steps == 80 and (store / "ropesway").is_dir()
    env = d.recover_environment()
    assert env.spec is not None and env.spec.id == "RopeSway-DecayEstimate-v0" and env.spec.kwargs["estimate"]
    for i, ep in enumerate(d.iterate_episodes()):
        obs, _ = env.reset(seed=datasets.FIRST_SEED + i)
        np.testing.assert_array_equal(obs, ep.observations[0])
        for t, a in enumerate(ep.actions):
            obs, reward, *_ = env.step(a)
            np.testing.assert_array_equal(obs, ep.observations[t + 1])
            assert reward == ep.rewards[t]
    X, A = datasets.arrays(d)
    assert X.shape == (80, env.observation_space.shape[0]) and A.shape == (80, 1)
    assert np.any(A == -1.0) and np.any(A > -0.9)


def test_each_policy_makes_a_dataset_and_the_names_are_checked(store: Path) -> None:
    got = {}
    for policy in datasets.POLICIES:
        d = datasets.create("decay_estimate", policy, 1, steps=10, say=lambda s: None)
        got[policy] = datasets.arrays(d)[1]
    assert not np.array_equal(got["random"], got["negative_stiffness"])
    passive = datasets.make_policy("best_passive", minari.load_dataset(
        datasets.dataset_id("decay_estimate", "best_passive")).recover_environment(), "decay_estimate", 0)  # fmt: skip
    want = passive.action(np.array([datasets.best_passive("decay_estimate")]))
    np.testing.assert_array_equal(got["best_passive"], np.broadcast_to(want.reshape(1, 1), got["best_passive"].shape))
    with pytest.raises(ValueError, match="family"):
        datasets.create("paper", "random", 1)
    with pytest.raises(ValueError, match="policy"):
        datasets.make_policy("pid", None, "decay_estimate", 0)


def test_a_clone_trains_from_a_dataset_alone(store: Path, tmp_path: Path) -> None:
    """Behaviour cloning from the dataset (no env interaction): a run folder that loads and acts closer to the
    law's recorded actions than the untrained network's mean (about 0)."""
    d = datasets.create("decay_estimate", "negative_stiffness", 2, steps=100, say=lambda s: None)
    path = datasets.clone_from_dataset(datasets.dataset_id("decay_estimate", "negative_stiffness"), tmp_path / "bc",
                                       epochs=100)  # fmt: skip
    X, A = datasets.arrays(d)
    a = np.clip(load_agent(path).predict(X)[0], -1, 1)
    err, untrained = float(np.mean((a - A) ** 2)), float(np.mean(A**2))
    assert err < 0.5 * untrained, (err, untrained)
