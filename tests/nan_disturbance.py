"""A broken user disturbance for the numerical blow-up tests of the single and the vector env."""

from __future__ import annotations

import numpy as np

from ropesway_gym.physics.disturbances import Disturbance


class NaNAfter(Disturbance):
    """NaN from ``t0`` on: the integrator's state turns NaN in the sample that reaches ``t0``."""

    def __init__(self, t0: float) -> None:
        self.t0 = t0

    def __call__(self, t: float) -> tuple[float, float, float]:
        return (np.nan,) * 3 if t > self.t0 else (0.0, 0.0, 0.0)
