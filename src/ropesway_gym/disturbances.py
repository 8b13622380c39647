"""Disturbances ``f1(t)`` at the machine room (BC1), with the derivatives the model needs.

Each disturbance is an immutable, smooth function of time returning ``(f1, f1_dot, f1_ddot)``
in m, m/s, m/s^2; ``f2`` follows from eq. (BC_relation) in :class:`ropesway_gym.model.BoundaryMotion`.
Random disturbances are drawn by :mod:`ropesway_gym.scenarios` from the env's generator.

All the built-in ones are a sum of sines under an optional envelope (:class:`Sines`), which is how they
are evaluated, one at a time (``d(t)``) or many environments at once (:class:`DisturbanceBank`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Sines:
    """``f1(t) = e(t) sum_k a_k sin(2 pi nu_k t + phi_k)``, with ``e = sin^4(pi (t - start) / duration)`` on
    ``[start, start + duration]`` and 0 elsewhere if ``enveloped``, else ``e = 1``."""

    amplitudes: Array
    frequencies: Array
    phases: Array
    start: float = 0.0
    duration: float = 1.0
    enveloped: bool = False


def sum_of_sines(
    a: Array, nu: Array, phi: Array, start: Array, duration: Array, enveloped: NDArray[np.bool_], t: Array
) -> tuple[Array, Array, Array]:
    """Batched :class:`Sines`: ``(f1, f1', f1'')`` at times ``t`` (B, S) for B parameter sets.

    ``a, nu, phi`` are (B, K) (pad with zero amplitudes), ``start, duration, enveloped`` are (B,).
    """
    w = 2 * np.pi * nu
    f = _sines(a, w, phi, np.zeros(len(t)), np.exp(1j * w[:, None, :] * t[:, :, None]), t, start, duration, enveloped)
    return f[..., 0], f[..., 1], f[..., 2]


@njit(cache=True)
def _sines(
    a: Array, w: Array, phi: Array, t0: Array, rot: NDArray[np.complex128], t: Array, start: Array,
    duration: Array, enveloped: NDArray[np.bool_],
) -> Array:  # fmt: skip
    """``e(t) g(t)`` and its first two time derivatives, stacked last (B, S, 3), with ``g = sum_k a_k sin(theta_k)``
    summed from the phasors ``exp(i theta_k) = exp(i (w_k t0 + phi_k)) rot_k`` (``a, w, phi`` (B, K), ``t0`` (B,),
    ``rot`` (B, S, K); ``theta_k' = w_k``) and the :class:`Sines` envelope ``e`` (product rule) where
    ``enveloped``, else ``e = 1``."""
    B, S, K = rot.shape
    out = np.zeros((B, S, 3))
    Z0 = np.empty(K, np.complex128)
    for i in range(B):
        for k in range(K):
            if a[i, k] != 0.0:
                theta = w[i, k] * t0[i] + phi[i, k]
                Z0[k] = complex(np.cos(theta), np.sin(theta))
        for j in range(S):
            g = g1 = g2 = 0.0
            for k in range(K):
                if a[i, k] == 0.0:
                    continue
                Z = Z0[k] * rot[i, j, k]
                aw = a[i, k] * w[i, k]
                g += a[i, k] * Z.imag
                g1 += aw * Z.real
                g2 -= aw * w[i, k] * Z.imag
            if enveloped[i]:
                x = (t[i, j] - start[i]) / duration[i]
                if not (0.0 < x < 1.0):  # e, e', e'' vanish outside the window
                    continue
                kk = np.pi / duration[i]
                sn, cs = np.sin(np.pi * x), np.cos(np.pi * x)
                sn2 = sn * sn
                e = sn2 * sn2
                e1 = 4.0 * sn2 * sn * cs * kk
                e2 = (12.0 * sn2 * cs * cs - 4.0 * e) * kk * kk
                g, g1, g2 = e * g, e1 * g + e * g1, e2 * g + 2.0 * e1 * g1 + e * g2
            out[i, j, 0], out[i, j, 1], out[i, j, 2] = g, g1, g2
    return out


class Disturbance:
    """Machine-room displacement ``f1(t)``; the base class is no disturbance.

    Subclasses either return their :class:`Sines` from :meth:`sines` (then ``__call__`` and batches use it)
    or override ``__call__`` (then batches call it once per environment and sample: slower).
    """

    def sines(self) -> Sines | None:
        """The sum-of-sines form, or None if ``__call__`` is the definition."""
        return None if type(self).__call__ is not Disturbance.__call__ else Sines(np.zeros(0), np.zeros(0), np.zeros(0))

    def __call__(self, t: float) -> tuple[float, float, float]:
        s = self.sines()
        if s is None or s.amplitudes.size == 0:
            return 0.0, 0.0, 0.0
        one = np.ones(1)
        f = sum_of_sines(
            s.amplitudes[None], s.frequencies[None], s.phases[None], s.start * one, s.duration * one,
            np.array([s.enveloped]), np.array([[float(t)]]),
        )  # fmt: skip
        return float(f[0][0, 0]), float(f[1][0, 0]), float(f[2][0, 0])


@dataclass(frozen=True)
class NoDisturbance(Disturbance):
    """``f1 = 0``."""


@dataclass(frozen=True)
class Harmonic(Disturbance):
    """``f1 = amplitude sin(2 pi frequency t + phase)``; the paper's test 2 is 0.2 m at 0.08 Hz."""

    amplitude: float
    frequency: float
    phase: float = 0.0

    def sines(self) -> Sines:
        return Sines(
            np.array([self.amplitude], float), np.array([self.frequency], float), np.array([self.phase], float)
        )


@dataclass(frozen=True)
class Gust(Disturbance):
    """A burst of building sway: a sum of sinusoids under a smooth ``sin^4`` envelope.

    ``f1(t) = e(t) sum_k a_k sin(2 pi nu_k t + phi_k)`` with ``e = sin^4(pi (t - start) / duration)``
    on ``[start, start + duration]`` and 0 elsewhere; ``e``, ``e'`` and ``e''`` are continuous, so
    ``f1`` and the forcing are too.
    """

    amplitudes: Array = field(default_factory=lambda: np.zeros(1))
    frequencies: Array = field(default_factory=lambda: np.zeros(1))
    phases: Array = field(default_factory=lambda: np.zeros(1))
    start: float = 0.0
    duration: float = 1.0

    def sines(self) -> Sines:
        a, nu, phi = (np.atleast_1d(np.asarray(x, float)) for x in (self.amplitudes, self.frequencies, self.phases))
        return Sines(a, nu, phi, float(self.start), float(self.duration), True)


class DisturbanceBank:
    """The disturbances of ``n_envs`` environments as padded :class:`Sines` arrays, evaluated together.

    ``bank(t)`` with ``t`` of shape (n_envs, S) returns ``(f1, f1', f1'')`` stacked last, (n_envs, S, 3).
    """

    def __init__(self, n_envs: int) -> None:
        self.n_envs = int(n_envs)
        self.disturbances: list[Disturbance] = [NoDisturbance()] * self.n_envs
        self.a = np.zeros((self.n_envs, 1))
        self.nu = np.zeros((self.n_envs, 1))
        self.phi = np.zeros((self.n_envs, 1))
        self.start = np.zeros(self.n_envs)
        self.duration = np.ones(self.n_envs)
        self.enveloped = np.zeros(self.n_envs, bool)
        self._custom: dict[int, Disturbance] = {}  # environments whose disturbance is not a Sines
        self._rotation: dict[bytes, NDArray[np.complex128]] = {}  # exp(i w offsets) by offsets, see at()

    def set(self, i: int, disturbance: Disturbance) -> None:
        """Give environment ``i`` a new disturbance."""
        self.disturbances[i] = disturbance
        s = disturbance.sines()
        self._custom.pop(i, None)
        if s is None:
            self._custom[i] = disturbance
            s = Sines(np.zeros(0), np.zeros(0), np.zeros(0))
        k = s.amplitudes.size
        if k > self.a.shape[1]:
            pad = ((0, 0), (0, k - self.a.shape[1]))
            self.a, self.nu, self.phi = (np.pad(x, pad) for x in (self.a, self.nu, self.phi))
        for arr, v in ((self.a, s.amplitudes), (self.nu, s.frequencies), (self.phi, s.phases)):
            arr[i] = 0.0
            arr[i, :k] = v
        self.start[i], self.duration[i], self.enveloped[i] = s.start, s.duration, s.enveloped
        self._rotation = {}

    def at(self, t0: Array, offsets: Array) -> Array:
        """``(f1, f1', f1'')`` at the times ``t0[:, None] + offsets`` (``t0`` (n_envs,), ``offsets`` (S,)),
        stacked last: (n_envs, S, 3). Same values as ``self(t)`` to round-off, but each sine costs a complex
        product, not a ``sin`` and a ``cos``: ``exp(i (w (t0 + o) + phi)) = exp(i (w t0 + phi)) exp(i w o)``,
        with the second factor cached for each ``offsets`` while the disturbances stay the same."""
        w = 2 * np.pi * self.nu
        key = offsets.tobytes()
        if key not in self._rotation:
            self._rotation[key] = np.exp(1j * w[:, None, :] * offsets[None, :, None])
        t = t0[:, None] + offsets
        f = _sines(
            self.a, w, self.phi, t0, self._rotation[key], t, self.start, self.duration, self.enveloped
        )  # fmt: skip
        return self._with_custom(f, t)

    def __call__(self, t: ArrayLike) -> Array:
        t = np.asarray(t, dtype=float)
        f = sum_of_sines(self.a, self.nu, self.phi, self.start, self.duration, self.enveloped, t)
        return self._with_custom(np.stack(f, axis=-1), t)

    def _with_custom(self, f: Array, t: Array) -> Array:
        """Fill in the environments whose disturbance has no :class:`Sines` (``f`` is (n_envs, S, 3))."""
        for i, d in self._custom.items():
            f[i] = [d(float(ti)) for ti in t[i]]
        return f
