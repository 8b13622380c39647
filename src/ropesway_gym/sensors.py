"""Laser sway sensors and the paper's state-noise variant. numpy only.

Randomness comes from the generator given to ``reset(rng)`` (the env's ``np_random``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ropesway_gym.model import RopeModel

Array = NDArray[np.float64]
NoiseKind = Literal["uniform", "gaussian", "none"]


def _noise(rng: np.random.Generator, kind: NoiseKind, level: float, size: int) -> Array:
    """Uniform on ``[-level, level]``, Gaussian with standard deviation ``level``, or zeros."""
    if kind == "uniform":
        return rng.uniform(-level, level, size)
    if kind == "gaussian":
        return rng.normal(0.0, level, size)
    return np.zeros(size)


def _check_noise(kind: str, level: float) -> None:
    if kind not in ("uniform", "gaussian", "none"):
        raise ValueError(f"noise={kind!r} is not allowed: noise must be 'uniform', 'gaussian' or 'none'")
    if not (np.isfinite(level) and level >= 0):
        raise ValueError(f"noise_level={level!r} is not allowed: noise_level must be a finite number >= 0 m")


class SwaySensors:
    """Laser sensors measuring the sway ``w(y_s)`` (Remark 2) at positions ``y`` (m from the machine room).

    Each reading is ``w(y_s) + n`` with ``n`` uniform on ``[-noise_level, noise_level]`` (default, the
    paper's +-1 cm) or Gaussian with standard deviation ``noise_level``.
    """

    def __init__(self, model: RopeModel, y: ArrayLike, noise: NoiseKind = "uniform", noise_level: float = 0.01) -> None:
        y = np.atleast_1d(np.asarray(y, dtype=float))
        l = model.params.l
        if y.ndim != 1 or y.size == 0 or not np.all((y > 0) & (y < l)):
            raise ValueError(
                f"sensor_y={y.tolist()!r} is not allowed: sensor positions must lie in (0, l) = (0, {l}) m"
            )
        _check_noise(noise, noise_level)
        self.y = y
        self.Phi = model.mode_shapes(y)  # (n_sensors, N): w(y_s) = Phi q
        self.noise, self.noise_level = noise, float(noise_level)
        self.rng = np.random.default_rng(0)

    @property
    def n_sensors(self) -> int:
        return int(self.y.size)

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def measure(self, q: Array) -> Array:
        return self.Phi @ q + _noise(self.rng, self.noise, self.noise_level, self.n_sensors)


class StateNoise:
    """The paper's variant (section 4): noise added to the fed-back states ``q, q_dot`` themselves.

    The level is "equivalent to about +-1 cm of sway": ``noise_level / phi_1(l / 2)`` on each ``q_j``
    (in the units of q) and on each ``q_dot_j`` (per second).
    """

    def __init__(self, model: RopeModel, noise: NoiseKind = "uniform", noise_level: float = 0.01) -> None:
        _check_noise(noise, noise_level)
        self.level = float(noise_level) / float(model.mode_shapes(0.5 * model.params.l)[0])
        self.noise, self.n = noise, model.n_modes
        self.rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def measure(self, q: Array, q_dot: Array) -> Array:
        x = np.concatenate([q, q_dot])
        return x + _noise(self.rng, self.noise, self.level, 2 * self.n)
