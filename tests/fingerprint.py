"""Trajectory fingerprints of the single and the vector env over every scenario and both plants.

``python tests/fingerprint.py OUT.json`` writes them; ``tests/test_fingerprint.py`` compares the package's against
``tests/data/fingerprint.json``, recorded before the experiment layer moved into the package (main b62c5fa). The
actions are an open-loop seeded sequence, so the rope, linear in its state for given dampings, carries round-off
forward without amplifying it: what differs between machines is floating-point order, at ~1e-13 relative.
"""

from __future__ import annotations

import json
import sys
from typing import Any

import numpy as np

STEPS = 40


def _actions(n: int, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(-1.0, 1.0, (STEPS, n, 1)).astype(np.float32)


def fingerprint(scenario: str, plant: str) -> dict[str, Any]:
    from ropesway_gym.envs.rope_sway import RopeSwayEnv
    from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv

    kw: dict[str, Any] = {"scenario": scenario, "plant": plant}
    if plant == "converged":
        kw["n_elements"] = 40
    out: dict[str, Any] = {}
    env = RopeSwayEnv(**kw)
    obs, _ = env.reset(seed=7)
    acts = _actions(1, np.random.default_rng(1))
    rewards, sway, obs_sum = [], [], [float(np.sum(obs, dtype=np.float64))]
    for a in acts:
        obs, r, term, trunc, info = env.step(a[0])
        rewards.append(float(r))
        sway.append(float(info["sway_mid"]))
        obs_sum.append(float(np.sum(obs, dtype=np.float64)))
        if term:
            break
    out["single"] = {"reward": rewards, "sway_mid": sway, "obs_sum": obs_sum}
    venv = RopeSwayVectorEnv(3, config=env.unwrapped.config)
    env.close()
    obs, _ = venv.reset(seed=[11, 12, 13])
    acts = _actions(3, np.random.default_rng(2))
    rewards, sway, obs_sum = [], [], [np.sum(obs, axis=1, dtype=np.float64).tolist()]
    for a in acts:
        obs, r, term, trunc, info = venv.step(a)
        rewards.append(np.asarray(r, dtype=float).tolist())
        sway.append(np.asarray(info["sway_mid"], dtype=float).tolist())
        obs_sum.append(np.sum(obs, axis=1, dtype=np.float64).tolist())
    venv.close()
    out["vector"] = {"reward": rewards, "sway_mid": sway, "obs_sum": obs_sum}
    return out


def all_fingerprints() -> dict[str, Any]:
    from ropesway_gym.excitation.scenarios import SCENARIOS

    return {f"{s}/{p}": fingerprint(s, p) for s in SCENARIOS for p in ("paper", "converged")}


if __name__ == "__main__":
    json.dump(all_fingerprints(), open(sys.argv[1], "w"), indent=0)
