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

from ropesway_gym._checks import is_finite, real_array, require

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Sines:
    """``f1(t) = e(t) sum_k a_k sin(2 pi nu_k t + phi_k)``, with ``e = sin^4(pi (t - start) / duration)`` on
    ``[start, start + duration]`` and 0 elsewhere if ``enveloped``, else ``e = 1``.

    Checked when made: ``amplitudes``, ``frequencies``, ``phases`` finite real 1-D arrays of one length (stored as
    float arrays), ``start`` finite, ``duration`` finite and > 0 (stored as floats)."""

    amplitudes: Array
    frequencies: Array
    phases: Array
    start: float = 0.0
    duration: float = 1.0
    enveloped: bool = False

    def __post_init__(self) -> None:
        a = real_array("amplitudes", self.amplitudes)
        require(a.ndim == 1, "amplitudes", self.amplitudes, "a 1-D array")
        object.__setattr__(self, "amplitudes", a)
        for name in ("frequencies", "phases"):  # as many as amplitudes
            object.__setattr__(self, name, real_array(name, getattr(self, name), a.shape))
        require(is_finite(self.start), "start", self.start, "a finite number (s)")
        require(is_finite(self.duration) and self.duration > 0, "duration", self.duration, "a finite number > 0 s")
        require(isinstance(self.enveloped, (bool, np.bool_)), "enveloped", self.enveloped, "a bool")
        object.__setattr__(self, "start", float(self.start))
        object.__setattr__(self, "duration", float(self.duration))
        object.__setattr__(self, "enveloped", bool(self.enveloped))


_NO_SINES = Sines(np.zeros(0), np.zeros(0), np.zeros(0))


def sum_of_sines(
    a: Array, nu: Array, phi: Array, start: Array, duration: Array, enveloped: NDArray[np.bool_], t: Array
) -> tuple[Array, Array, Array]:
    """Batched :class:`Sines`: ``(f1, f1', f1'')`` at times ``t`` (B, S) for B parameter sets.

    ``a, nu, phi`` are (B, K) (pad with zero amplitudes), ``start, duration, enveloped`` are (B,).
    """
    B, S = t.shape
    a_, w_, phi_, start_, duration_ = (np.repeat(x, S, axis=0) for x in (a, 2 * np.pi * nu, phi, start, duration))
    one = np.ones((B * S, 1, a.shape[1]), np.complex128)
    f = _sines(
        a_, w_, phi_, t.reshape(-1), 1, 0.0, np.zeros(1), one[:, 0], one, start_, duration_,
        np.repeat(enveloped, S, axis=0),
    ).reshape(B, S, 3)  # fmt: skip
    return f[..., 0], f[..., 1], f[..., 2]


@njit(cache=True)
def _sines(
    a: Array, w: Array, phi: Array, t0: Array, n: int, dt: float, sub: Array, rot: NDArray[np.complex128],
    R: NDArray[np.complex128], start: Array, duration: Array, enveloped: NDArray[np.bool_],
) -> Array:  # fmt: skip
    """``e(t) g(t)`` and its first two time derivatives at ``t = t0 + k dt + sub[s]`` (``k < n``), stacked last
    (B, n len(sub), 3), with ``g = sum_k a_k sin(theta_k)``, ``theta_k = w_k t + phi_k`` (``a, w, phi`` (B, K),
    ``t0`` (B,)), and the :class:`Sines` envelope ``e`` (product rule) where ``enveloped``, else ``e = 1``.

    Each sine is a phasor ``exp(i theta_k)``: one ``sin``/``cos`` at ``t0``, then the rotations
    ``rot = exp(i w dt)`` (B, K) and ``R = exp(i w sub[s])`` (B, S, K) (tabulated by the caller), so a sine costs a
    complex product per time, not a ``sin`` and a ``cos``."""
    B, K = a.shape
    S = sub.size
    out = np.zeros((B, n * S, 3))
    Z = np.empty(K, np.complex128)  # the env's sines with a nonzero amplitude: phasor at t0 + k dt,
    ix = np.empty(K, np.intp)  # their index,
    c0, c1, c2 = np.empty(K), np.empty(K), np.empty(K)  # and the factors of f1, f1', f1''
    for i in range(B):
        p = 0
        for m in range(K):
            if a[i, m] == 0.0:
                continue
            wm = w[i, m]
            theta = wm * t0[i] + phi[i, m]
            Z[p] = complex(np.cos(theta), np.sin(theta))
            ix[p] = m
            c0[p], c1[p], c2[p] = a[i, m], a[i, m] * wm, -a[i, m] * wm * wm
            p += 1
        for k in range(n):
            for j in range(S):
                g = g1 = g2 = 0.0
                for q in range(p):
                    Zj = Z[q] * R[i, j, ix[q]]
                    g += c0[q] * Zj.imag
                    g1 += c1[q] * Zj.real
                    g2 += c2[q] * Zj.imag
                out[i, k * S + j, 0], out[i, k * S + j, 1], out[i, k * S + j, 2] = g, g1, g2
            for q in range(p):
                Z[q] *= rot[i, ix[q]]
        if not enveloped[i]:
            continue
        kk = np.pi / duration[i]
        for k in range(n):
            for j in range(S):
                x = (t0[i] + k * dt + sub[j] - start[i]) / duration[i]
                r = k * S + j
                if not (0.0 < x < 1.0):  # e, e', e'' vanish outside the window
                    out[i, r, 0] = out[i, r, 1] = out[i, r, 2] = 0.0
                    continue
                sn, cs = np.sin(np.pi * x), np.cos(np.pi * x)
                sn2 = sn * sn
                e = sn2 * sn2
                e1 = 4.0 * sn2 * sn * cs * kk
                e2 = (12.0 * sn2 * cs * cs - 4.0 * e) * kk * kk
                g, g1, g2 = out[i, r, 0], out[i, r, 1], out[i, r, 2]
                out[i, r, 0], out[i, r, 1], out[i, r, 2] = e * g, e1 * g + e * g1, e2 * g + 2.0 * e1 * g1 + e * g2
    return out


class Disturbance:
    """Machine-room displacement ``f1(t)``; the base class is no disturbance.

    Subclasses either return their :class:`Sines` from :meth:`sines` (then ``__call__`` and batches use it)
    or override ``__call__`` (then batches call it once per environment and sample: slower).
    """

    def sines(self) -> Sines | None:
        """The sum-of-sines form, or None if ``__call__`` is the definition."""
        return None if type(self).__call__ is not Disturbance.__call__ else _NO_SINES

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
    """``f1 = amplitude sin(2 pi frequency t + phase)``; the paper's test 2 is 0.2 m at 0.08 Hz.

    Each of the three must be a finite number (checked when made)."""

    amplitude: float
    frequency: float
    phase: float = 0.0
    _sines: Sines = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:  # checked and converted once: sines() is called every step
        for name in ("amplitude", "frequency", "phase"):
            require(is_finite(getattr(self, name)), name, getattr(self, name), "a finite number")
        a, nu, phi = (np.array([x], float) for x in (self.amplitude, self.frequency, self.phase))
        object.__setattr__(self, "_sines", Sines(a, nu, phi))

    def sines(self) -> Sines:
        return self._sines


@dataclass(frozen=True)
class Gust(Disturbance):
    """A burst of building sway: a sum of sinusoids under a smooth ``sin^4`` envelope.

    ``f1(t) = e(t) sum_k a_k sin(2 pi nu_k t + phi_k)`` with ``e = sin^4(pi (t - start) / duration)``
    on ``[start, start + duration]`` and 0 elsewhere; ``e``, ``e'`` and ``e''`` are continuous, so
    ``f1`` and the forcing are too. Checked when made, as :class:`Sines`.
    """

    amplitudes: Array = field(default_factory=lambda: np.zeros(1))
    frequencies: Array = field(default_factory=lambda: np.zeros(1))
    phases: Array = field(default_factory=lambda: np.zeros(1))
    start: float = 0.0
    duration: float = 1.0
    _sines: Sines = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:  # checked (as Sines) once: sines() is called every step
        s = Sines(self.amplitudes, self.frequencies, self.phases, self.start, self.duration, True)
        object.__setattr__(self, "_sines", s)

    def sines(self) -> Sines:
        return self._sines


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
        #: ``exp(i w dt)``, ``exp(i w sub)`` of :meth:`grid`, by ``(dt, sub)``, for the current disturbances.
        self._rotations: dict[tuple[float, bytes], tuple[NDArray[np.complex128], NDArray[np.complex128]]] = {}

    def set(self, i: int, disturbance: Disturbance) -> None:
        """Give environment ``i`` a new disturbance."""
        self.disturbances[i] = disturbance
        s = disturbance.sines()
        self._custom.pop(i, None)
        if s is None:
            self._custom[i] = disturbance
            s = _NO_SINES
        k = s.amplitudes.size
        if k > self.a.shape[1]:
            pad = ((0, 0), (0, k - self.a.shape[1]))
            self.a, self.nu, self.phi = (np.pad(x, pad) for x in (self.a, self.nu, self.phi))
        for arr, v in ((self.a, s.amplitudes), (self.nu, s.frequencies), (self.phi, s.phases)):
            arr[i] = 0.0
            arr[i, :k] = v
        self.start[i], self.duration[i], self.enveloped[i] = s.start, s.duration, s.enveloped
        self._rotations = {}

    def grid(self, t0: Array, n: int, dt: float, sub: Array) -> Array:
        """``(f1, f1', f1'')`` at the times ``t0 + k dt + sub[s]`` for ``k < n`` (``t0`` (n_envs,), ``sub`` (S,)),
        stacked last: (n_envs, n S, 3). Same values as ``self(t)`` to round-off (one ``sin``/``cos`` per sine and
        call, then complex rotations)."""
        t0 = np.asarray(t0, dtype=float)
        sub = np.asarray(sub, dtype=float)
        w = 2 * np.pi * self.nu
        key = (float(dt), sub.tobytes())
        if key not in self._rotations:  # until the next set()
            self._rotations[key] = (np.exp(1j * w * dt), np.exp(1j * w[:, None, :] * sub[None, :, None]))
        rot, R = self._rotations[key]
        f = _sines(self.a, w, self.phi, t0, n, dt, sub, rot, R, self.start, self.duration, self.enveloped)
        if self._custom:
            self._with_custom(f, t0[:, None] + (np.arange(n)[:, None] * dt + sub).reshape(-1))
        return f

    def __call__(self, t: ArrayLike) -> Array:
        t = np.asarray(t, dtype=float)
        f = sum_of_sines(self.a, self.nu, self.phi, self.start, self.duration, self.enveloped, t)
        return self._with_custom(np.stack(f, axis=-1), t)

    def _with_custom(self, f: Array, t: Array) -> Array:
        """Fill in the environments whose disturbance has no :class:`Sines` (``f`` is (n_envs, S, 3))."""
        for i, d in self._custom.items():
            f[i] = [d(float(ti)) for ti in t[i]]
        return f
