"""Laser sway sensors and the paper's state-noise variant. numpy only.

Randomness comes from the generator given to ``reset(rng)`` (the env's ``np_random``). Batches of
environments draw through :class:`NoiseBuffer`, one generator per environment, exactly the same values.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ropesway_gym._checks import is_finite, is_name, real_array
from ropesway_gym.physics.converged import ConvergedRopeModel
from ropesway_gym.physics.model import RopeModel
from ropesway_gym.physics.plant import dot_rows

Array = NDArray[np.float64]
NoiseKind = Literal["uniform", "gaussian", "none"]


def standard_noise(rng: np.random.Generator, kind: NoiseKind, size: int | tuple[int, ...]) -> Array:
    """Standard draws: uniform on ``[0, 1)`` (scaled by :func:`scale_noise` exactly as ``rng.uniform`` does),
    standard normal, or zeros (no draw)."""
    if kind == "uniform":
        return rng.random(size)
    if kind == "gaussian":
        return rng.standard_normal(size)
    return np.zeros(size)


def scale_noise(u: Array, kind: NoiseKind, level: float | Array) -> Array:
    """Uniform on ``[-level, level]``, Gaussian with standard deviation ``level``, or zeros, from standard draws
    (``level`` a number, or an array broadcasting against ``u``: per-row levels)."""
    if kind == "uniform":
        return -level + (level - (-level)) * u
    if kind == "gaussian":
        return level * u
    return np.zeros_like(u)


def _check_noise(kind: str, level: float) -> None:
    if not is_name(kind, ("uniform", "gaussian", "none")):
        raise ValueError(f"noise={kind!r} is not allowed: noise must be 'uniform', 'gaussian' or 'none'")
    if not (is_finite(level) and level >= 0):
        raise ValueError(f"noise_level={level!r} is not allowed: noise_level must be a finite number >= 0 m")


class SwaySensors:
    """Laser sensors measuring the sway ``w(y_s)`` (Remark 2) at positions ``y`` (m from the machine room).

    Each reading is ``w(y_s) + n`` with ``n`` uniform on ``[-noise_level, noise_level]`` (default, the
    paper's +-1 cm) or Gaussian with standard deviation ``noise_level``. ``Phi`` holds the rows of the model's
    :meth:`mode_shapes` at the sensors, in its coordinates (``q`` for the Galerkin model, the modal ``eta`` for the
    converged one), computed once: a reading is ``O(n_sensors N)``.
    """

    def __init__(
        self,
        model: RopeModel | ConvergedRopeModel,
        y: ArrayLike,
        noise: NoiseKind = "uniform",
        noise_level: float = 0.01,
    ) -> None:
        l = model.params.l
        y = real_array("sensor_y", y)
        if y.ndim != 1 or y.size == 0 or not np.all((y > 0) & (y < l)):
            raise ValueError(
                f"sensor_y={y.tolist()!r} is not allowed: sensor_y must be a non-empty sequence of positions in"
                f" (0, l) = (0, {l}) m"
            )
        _check_noise(noise, noise_level)
        self.y = y
        self.Phi = model.mode_shapes(y)  # (n_sensors, N): w(y_s) = Phi q (or Phi eta)
        self.noise, self.noise_level = noise, float(noise_level)
        self.rng = np.random.default_rng(0)

    @property
    def n_sensors(self) -> int:
        return int(self.y.size)

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def measure(self, q: Array) -> Array:
        return self.measure_batch(q[None], standard_noise(self.rng, self.noise, (1, self.n_sensors)))[0]

    def measure_batch(self, q: Array, u: Array, level: Array | None = None) -> Array:
        """Readings (B, n_sensors) for states ``q`` (B, N), from standard draws ``u`` (B, n_sensors), at the
        sensors' noise level or at per-row ``level`` (B, 1), m."""
        return dot_rows(q, self.Phi.T) + scale_noise(u, self.noise, self.noise_level if level is None else level)


class StateNoise:
    """The paper's variant (section 4): noise added to the fed-back states ``q, q_dot`` themselves.

    The level is "equivalent to about +-1 cm of sway": ``noise_level / phi_1(l / 2)`` on each ``q_j``
    (in the units of q) and on each ``q_dot_j`` (per second).
    """

    def __init__(self, model: RopeModel, noise: NoiseKind = "uniform", noise_level: float = 0.01) -> None:
        _check_noise(noise, noise_level)
        #: ``phi_1(l / 2)``: a sway of ``w`` m is ``w / phi_mid`` in q.
        self.phi_mid = float(model.mode_shapes(0.5 * model.params.l)[0])
        self.level = float(noise_level) / self.phi_mid
        self.noise, self.n = noise, model.n_modes
        self.rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def measure(self, q: Array, q_dot: Array) -> Array:
        x = np.concatenate([q, q_dot])[None]
        return self.measure_batch(x, standard_noise(self.rng, self.noise, (1, 2 * self.n)))[0]

    def measure_batch(self, x: Array, u: Array, level: Array | None = None) -> Array:
        """Noisy states (B, 2 N) for ``x = (q, q_dot)`` (B, 2 N), from standard draws ``u`` (B, 2 N), at the
        configured level or at per-row sway-equivalent ``level`` (B, 1), m."""
        return x + scale_noise(u, self.noise, self.level if level is None else level / self.phi_mid)


class NoiseBuffer:
    """Standard noise for ``n_envs`` environments, each from its own generator: ``size`` values per decision,
    drawn ``block`` decisions at a time (one generator call per block instead of one per decision).

    Drawing ahead moves a generator past where drawing one decision at a time would leave it; :meth:`sync`
    puts it back exactly there (restores its state from before the block and redraws what was used), so what
    is drawn from it next (the next episode's scenario) is the same as without the buffer.
    """

    def __init__(self, kind: NoiseKind, size: int, n_envs: int, block: int = 1) -> None:
        self.kind, self.size, self.block = kind, int(size), max(1, int(block))
        self.active = kind != "none" and self.size > 0
        self.rngs: list[np.random.Generator | None] = [None] * n_envs
        self._saved: list[Mapping[str, Any] | None] = [None] * n_envs
        self._buf = np.zeros((n_envs, self.block if self.active else 0, self.size))
        self._pos = np.full(n_envs, self.block)

    def attach(self, i: int, rng: np.random.Generator) -> None:
        """Environment ``i`` draws from ``rng`` from now on (its previous generator is synchronised first)."""
        self.sync(i)
        self.rngs[i] = rng

    def sync(self, i: int) -> None:
        """Leave environment ``i``'s generator where one-decision-at-a-time drawing would have left it."""
        rng, pos = self.rngs[i], int(self._pos[i])
        saved = self._saved[i]
        if rng is not None and saved is not None and pos < self.block:
            rng.bit_generator.state = saved
            standard_noise(rng, self.kind, pos * self.size)
        self._saved[i] = None
        self._pos[i] = self.block

    def fill(self, i: int) -> None:
        """Draw environment ``i``'s next block (its buffer used up)."""
        rng = self.rngs[i]
        assert rng is not None, "NoiseBuffer.fill before attach"
        if self.block > 1:
            self._saved[i] = rng.bit_generator.state
        self._buf[i] = standard_noise(rng, self.kind, (self.block, self.size))
        self._pos[i] = 0

    def take(self, index: NDArray[np.intp]) -> Array:
        """The next decision's draws (len(index), size) for environments ``index``."""
        if not self.active:
            return np.zeros((len(index), self.size))
        for i in index[self._pos[index] >= self.block]:
            self.fill(int(i))
        out = self._buf[index, self._pos[index]]
        self._pos[index] += 1
        return out
