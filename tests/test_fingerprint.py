"""The env's trajectories are those recorded before the experiment layer moved into the package (main b62c5fa).

``tests/data/fingerprint.json`` holds, for every scenario of that commit and both plants, 40 decisions of the single
env and of a 3-rope vector env under seeded open-loop actions (``tests/fingerprint.py``). On the machine that
recorded them they are reproduced bit for bit; elsewhere floating-point order differs (numba compiles for the host
CPU). The rope is linear in its state for given dampings, so a round-off difference is carried forward, not grown:
measured here, perturbing the initial sway by 1e-12 (relative, or 2e-11 m from rest) moves the mid-rope sway of the
40 decisions by at most 2e-11 of its largest value (``random``, ``wind_resonant``, ``resonant``, both plants). The
tolerance, 1e-9 of each trace's largest value, is far above round-off carried so (1e-16 a step) and far below what a
changed trajectory (another draw, a changed coefficient) moves, 1e-3 or more.

Since the compiled decision (``ropesway_gym.envs.decision``) the env computes the action mapping and the decay
reward with the C library's ``expm1``/``log1p``/``log`` (numpy has its own, which differ in the last bit for ~10% of
arguments) and the sensor readings and the info's products as ordered sums (numpy's BLAS orders them its own way),
in both its paths alike (``tests/test_decision.py``: bit for bit). Measured against the record on the recording
machine: at most 5.6e-14 of a trace's largest value (``car_trip/converged``, the vector env's reward), the size of
round-off carried forward.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from fingerprint import fingerprint

GOLDEN = json.loads((Path(__file__).parent / "data" / "fingerprint.json").read_text())
RTOL = 1e-9


@pytest.mark.parametrize("key", sorted(GOLDEN))
def test_trajectories_unchanged(key: str) -> None:
    scenario, plant = key.split("/")
    got = fingerprint(scenario, plant)
    for env in ("single", "vector"):
        for name, want in GOLDEN[key][env].items():
            w, g = np.asarray(want, dtype=float), np.asarray(got[env][name], dtype=float)
            assert g.shape == w.shape, (key, env, name)
            scale = max(float(np.max(np.abs(w))), 1e-300)
            err = float(np.max(np.abs(g - w))) / scale
            assert err <= RTOL, f"{key} {env} {name}: relative deviation {err:.3g} > {RTOL}"
