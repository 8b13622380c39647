"""The semi-active damper: action mapping, transport delay, first-order lag, clipping.

Signal path each sampling period ``dt`` (section 4 of the paper):

    command U_cmd --> delay of ``delay_steps`` samples --> first-order filter (cut-off ``cutoff_hz``)
    --> clip to [0, c_max] --> U applied to the rope, held over the sampling period.

The filter is discretised exactly for a held input, ``U[k] = alpha U[k-1] + (1 - alpha) U_cmd[k - d]``
with ``alpha = exp(-2 pi cutoff_hz dt)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ropesway_gym._checks import is_finite, is_int

Array = NDArray[np.float64]


@dataclass(frozen=True)
class DampingMapping:
    """Invertible map between a normalised action ``a in [-1, 1]`` and a damping ``U in [0, c_max]``.

    With ``s = (a + 1) / 2`` and ``D = decades``, ``U = c_max (10^(D s) - 1) / (10^D - 1)``: ``a = -1`` is the
    damper off (U = 0), ``a = 1`` is ``c_max``, and for ``U >> c_max 10^-D`` each ``1/D`` of ``s`` is one
    decade of damping (for the defaults, ``a = -0.5, 0, 0.5`` give about 0.9, 9.9 and 99 kN s/m).
    """

    c_max: float = 1.0e6
    decades: float = 4.0

    def __post_init__(self) -> None:
        if not (is_finite(self.c_max) and self.c_max > 0):
            raise ValueError(f"c_max={self.c_max!r} is not allowed: c_max must be a finite number > 0 N s/m")
        if not (is_finite(self.decades) and self.decades > 0):
            raise ValueError(f"decades={self.decades!r} is not allowed: decades must be a finite number > 0")

    @property
    def k(self) -> float:
        """``decades ln 10``."""
        return self.decades * math.log(10.0)

    @property
    def expm1_k(self) -> float:
        """``10^decades - 1``, as ``expm1(k)`` (the C library's, as the compiled decision's)."""
        return math.expm1(self.k)

    def to_damping(self, action: ArrayLike) -> Array:
        """Normalised action(s) in [-1, 1] to damping coefficient(s) in N s/m (clipped to the range)."""
        return self._map(action, True)

    def to_action(self, damping: ArrayLike) -> Array:
        """Damping coefficient(s) in N s/m to normalised action(s) (clipped to [0, c_max] first)."""
        return self._map(damping, False)

    def _map(self, x: ArrayLike, to_damping: bool) -> Array:
        a = np.asarray(x, dtype=float)
        out = _map(np.ascontiguousarray(a).reshape(-1), to_damping, self.c_max, self.k, self.expm1_k).reshape(a.shape)
        return out if out.ndim else out[()]


@njit(cache=True)
def damping_of(a: float, c_max: float, k: float, expm1_k: float) -> float:
    """:meth:`DampingMapping.to_damping` of one action (``k``, ``expm1_k`` the mapping's)."""
    s = 0.5 * (min(max(a, -1.0), 1.0) + 1.0)
    return min(max(c_max * np.expm1(k * s) / expm1_k, 0.0), c_max)  # round-off can put a = 1 ulps above c_max


@njit(cache=True)
def action_of(U: float, c_max: float, k: float, expm1_k: float) -> float:
    """:meth:`DampingMapping.to_action` of one damping."""
    U = min(max(U, 0.0), c_max)
    return 2.0 * (np.log1p(U / c_max * expm1_k) / k) - 1.0


@njit(cache=True)
def _map(x: Array, to_damping: bool, c_max: float, k: float, expm1_k: float) -> Array:
    """:func:`damping_of` or :func:`action_of` of every element of the 1-D ``x``."""
    out = np.empty(x.size)
    for i in range(x.size):
        out[i] = damping_of(x[i], c_max, k, expm1_k) if to_damping else action_of(x[i], c_max, k, expm1_k)
    return out


class BatchActuator:
    """Delay line and first-order filter between the commanded and the applied damping, for ``n_envs`` dampers.

    The delay line is a ring of ``delay_steps`` samples per damper; all dampers step together. With
    ``max_delay`` larger, the line holds that many samples and each damper reads its own delay from it
    (:meth:`set_delay`, at most ``max_delay``; ``delay_steps`` until set): per-episode randomised delays.
    """

    def __init__(
        self,
        c_max: float,
        dt: float,
        delay_steps: int = 5,
        cutoff_hz: float | None = 10.0,
        n_envs: int = 1,
        low: float = 0.0,
        max_delay: int | None = None,
    ) -> None:
        if not is_int(delay_steps, 0):
            raise ValueError(f"delay_steps={delay_steps!r} is not allowed: delay_steps must be an integer >= 0")
        if max_delay is not None and not (is_int(max_delay, 0) and max_delay >= delay_steps):
            raise ValueError(
                f"max_delay={max_delay!r} is not allowed: max_delay must be None or an integer >= delay_steps"
            )
        if cutoff_hz is not None and not (is_finite(cutoff_hz) and cutoff_hz > 0):
            raise ValueError(
                f"cutoff_hz={cutoff_hz!r} is not allowed: cutoff_hz must be a finite number > 0 Hz or None (no filter)"
            )
        self.c_max = float(c_max)
        #: The least value passed (0 for a damper; ``-inf`` carries a force of either sign, as for the active
        #: force of ``ropesway semi-active``'s bound).
        self.low = float(low)
        self.delay_steps = int(delay_steps)
        self.cutoff_hz = cutoff_hz
        self.alpha = 0.0 if cutoff_hz is None else float(np.exp(-2.0 * np.pi * cutoff_hz * dt))
        self.n_envs = int(n_envs)
        #: Length of the delay line (samples); each damper's delay is at most this.
        self.max_delay = self.delay_steps if max_delay is None else int(max_delay)
        #: Each damper's delay, samples.
        self.delays = np.full(self.n_envs, self.delay_steps, dtype=np.intp)
        self._line = np.zeros((self.n_envs, self.max_delay))  # each damper's last commands, oldest first
        #: Damping applied over the last sample (N s/m), shape (n_envs,).
        self.U = np.zeros(self.n_envs)

    def reset(self, index: int | NDArray[np.intp] | slice = slice(None)) -> None:
        """Dampers ``index`` off, their delay lines empty (holding zeros)."""
        self._line[index] = 0.0
        self.U[index] = 0.0

    def set_delay(self, i: int, delay: int) -> None:
        """Damper ``i``'s delay from now on (samples, ``0 <= delay <= max_delay``)."""
        if not (is_int(delay, 0) and delay <= self.max_delay):
            raise ValueError(f"delay={delay!r} is not allowed: delay must be an integer in [0, {self.max_delay}]")
        self.delays[i] = int(delay)

    def step(self, U_cmd: Array) -> Array:
        """Take the commands (n_envs,) for this sample and return the damping applied over it (a new array)."""
        return self.run(U_cmd, 1)[:, 0]

    def run(self, U_cmd: Array, n: int) -> Array:
        """Take the same commands (n_envs,) for ``n`` samples and return the damping applied over each,
        (n_envs, n): ``n`` calls of :meth:`step` in one."""
        cmd = np.asarray(U_cmd, dtype=float)
        if self.max_delay:
            delayed = _delay(self._line, self.delays, cmd, n)
        else:
            delayed = np.ascontiguousarray(np.broadcast_to(cmd[:, None], (self.n_envs, n)))
        U = _lag(self.U, delayed, self.alpha, self.low, self.c_max)
        self.U[:] = U[:, -1]  # in place: the env's compiled decision holds this array
        return U


@njit(cache=True)
def delay_line(line: Array, delays: NDArray[np.intp], cmd: Array, n: int) -> Array:
    """The delayed commands (B, n) of ``n`` samples of the same commands ``cmd`` (B,), damper ``i`` reading the
    command of ``delays[i]`` samples ago from its line ``line[i]`` (the last ``D`` samples' commands, oldest
    first), which then holds the last ``D`` samples' commands (updated in place)."""
    B, D = line.shape
    out = np.empty((B, n))
    for i in range(B):
        first = D - delays[i]  # the queue (line, then n commands): sample k reads queue[first + k]
        for k in range(n):
            j = first + k
            out[i, k] = line[i, j] if j < D else cmd[i]
        for j in range(D):  # the line <- queue[n:]; queue[n + j] is read before line[n + j] is written
            line[i, j] = line[i, n + j] if n + j < D else cmd[i]
    return out


@njit(cache=True)
def first_order_lag(U0: Array, delayed: Array, alpha: float, low: float, c_max: float) -> Array:
    """``U[k] = clip(alpha U[k-1] + (1 - alpha) delayed[k], low, c_max)`` along axis 1, from ``U[-1] = U0``."""
    B, n = delayed.shape
    U = np.empty((B, n))
    for i in range(B):
        u = U0[i]
        for k in range(n):
            u = min(max(alpha * u + (1.0 - alpha) * delayed[i, k], low), c_max)
            U[i, k] = u
    return U


class Actuator:
    """One damper: :class:`BatchActuator` with a batch of one and scalar arguments."""

    def __init__(self, c_max: float, dt: float, delay_steps: int = 5, cutoff_hz: float | None = 10.0) -> None:
        self.batch = BatchActuator(c_max, dt, delay_steps, cutoff_hz, 1)
        self.c_max, self.delay_steps, self.alpha = self.batch.c_max, self.batch.delay_steps, self.batch.alpha
        self.cutoff_hz = cutoff_hz

    @property
    def U(self) -> float:
        """Damping applied over the last sample, N s/m."""
        return float(self.batch.U[0])

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Damper off, delay line empty (holding zeros). ``rng`` is unused: the actuator is deterministic."""
        self.batch.reset()

    def step(self, U_cmd: float) -> float:
        """Take the command for this sample and return the damping applied over it."""
        return float(self.batch.step(np.array([float(U_cmd)]))[0])


@njit(cache=True)
def _delay(line: Array, delays: NDArray[np.intp], cmd: Array, n: int) -> Array:
    """:func:`delay_line` for callers in Python (numba cannot call from Python a
    function that cached compiled callers also call: loaded with them, its entry point lacks its environment)."""
    return delay_line(line, delays, cmd, n)


@njit(cache=True)
def _lag(U0: Array, delayed: Array, alpha: float, low: float, c_max: float) -> Array:
    """:func:`first_order_lag` for callers in Python (numba cannot call from Python a
    function that cached compiled callers also call: loaded with them, its entry point lacks its environment)."""
    return first_order_lag(U0, delayed, alpha, low, c_max)
