"""Boundary motion: the machine room's ``f1(t)`` (BC1) and the car floor's ``f2(t)`` (BC2), with the derivatives the
model needs, in m, m/s, m/s^2.

A disturbance is an immutable function of time given by its ``channels``: 3, ``c = (f1, f1', f1'')`` with the car
end following eq. (BC_relation), ``f2 = f2_ratio f1`` (all the paper's disturbances); or 6, both ends moving
independently, ``c = (f1, f1', f1'', f2, f2', f2'')`` (e.g. a building model, or a recorded signal of both ends).
The boundary values are ``b = E c`` with the fixed mixing ``E`` (6 x channels) of
:func:`ropesway_gym.physics.model.boundary_mixing`: ``[[I3], [f2_ratio I3]]`` or ``I6``. ``d(t)`` returns ``c``,
``d.boundary(t, f2_ratio)`` returns ``b``. Random disturbances are drawn by :mod:`ropesway_gym.excitation.scenarios`.

Each end is made of parts the batch evaluates in compiled loops, all environments at once
(:class:`DisturbanceBank`): sums of sines under an optional envelope (:class:`Sines`; :class:`Harmonic`,
:class:`Gust`) and cubic splines through uniformly sampled records (:class:`Spline`; :class:`Tabulated`).
:class:`TwoEnds` moves the two ends by two such disturbances. A subclass may instead define ``__call__``
(evaluated per environment and sample in Python: slower).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ropesway_gym._checks import is_finite, real_array, require

Array = NDArray[np.float64]

#: Channels of a disturbance moving the machine room only, ``(f1, f1', f1'')``, ``f2`` by eq. (BC_relation).
F1_CHANNELS = 3
#: Channels of a disturbance moving both ends, ``(f1, f1', f1'', f2, f2', f2'')``.
END_CHANNELS = 6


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
def sines_grid(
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


@dataclass(frozen=True, eq=False)
class Spline:
    """A piecewise cubic on the knots ``x`` (M + 1,), uniformly spaced: on ``[x_m, x_m+1]`` the value is
    ``sum_k coef[m, k] (t - x_m)^(3 - k)`` (scipy's ``PPoly`` layout, transposed: ``coef`` is (M, 4), highest power
    first); 0 outside ``[x_0, x_M]``, or, if ``periodic``, repeated with period ``x_M - x_0``. :class:`Tabulated`
    makes them; checked there."""

    x: Array
    coef: Array
    periodic: bool = False

    def at(self, t: float) -> tuple[float, float, float]:
        """Value and first two derivatives at ``t`` (the compiled loop of the batches, for one time)."""
        out = np.zeros((1, 1, 3))
        _splines(
            self.x, self.coef, np.zeros(1, np.intp), np.zeros(1, np.intp), np.array([self.coef.shape[0]]),
            np.array([(self.x[-1] - self.x[0]) / self.coef.shape[0]]), np.array([self.period]), np.zeros(1, np.intp),
            np.zeros(1, np.intp), np.zeros(1, np.intp), np.array([float(t)]), 1, 0.0, np.zeros(1), out,
        )  # fmt: skip
        return float(out[0, 0, 0]), float(out[0, 0, 1]), float(out[0, 0, 2])

    @property
    def period(self) -> float:
        """``x_M - x_0`` if :attr:`periodic`, else 0."""
        return float(self.x[-1] - self.x[0]) if self.periodic else 0.0


@njit(cache=True)
def splines_grid(
    x: Array, coef: Array, x_first: NDArray[np.intp], c_first: NDArray[np.intp], pieces: NDArray[np.intp],
    h: Array, period: Array, table: NDArray[np.intp], env: NDArray[np.intp], col: NDArray[np.intp], t0: Array,
    n: int, dt: float, sub: Array, out: Array,
) -> None:  # fmt: skip
    """Add spline parts into ``out`` (B, n len(sub), n_c): part ``p`` is table ``table[p]`` (knots
    ``x[x_first:x_first + pieces + 1]``, coefficients ``coef[c_first:c_first + pieces]``, spacing ``h``), added to
    environment ``env[p]``'s columns ``col[p] .. col[p] + 2`` (value, first, second derivative) at the times
    ``t0[env] + k dt + sub[s]``, ``k < n``. Zero outside the table's knots, unless its ``period`` is > 0: then
    the table repeats."""
    S = sub.size
    for p in range(env.size):
        tb, i, c = table[p], env[p], col[p]
        xo, co, M, hh, T = x_first[tb], c_first[tb], pieces[tb], h[tb], period[tb]
        xa, xb = x[xo], x[xo + M]
        for k in range(n):
            for j in range(S):
                t = t0[i] + k * dt + sub[j]
                if T > 0.0:  # a periodic table: back into its first period
                    t = xa + (t - xa) % T
                if not (xa <= t <= xb):  # outside the table: zero
                    continue
                m = int((t - xa) / hh)
                m = min(max(m, 0), M - 1)
                while m > 0 and t < x[xo + m]:  # the uniform guess, corrected against the knots themselves
                    m -= 1
                while m < M - 1 and t >= x[xo + m + 1]:
                    m += 1
                s = t - x[xo + m]
                a3, a2, a1, a0 = coef[co + m, 0], coef[co + m, 1], coef[co + m, 2], coef[co + m, 3]
                r = k * S + j
                out[i, r, c] += ((a3 * s + a2) * s + a1) * s + a0
                out[i, r, c + 1] += (3.0 * a3 * s + 2.0 * a2) * s + a1
                out[i, r, c + 2] += 6.0 * a3 * s + 2.0 * a2


#: A disturbance's compiled form: ``(end, part)`` pairs, end 0 the machine room and 1 the car, summed per end.
Parts = tuple[tuple[int, "Sines | Spline"], ...]


class Disturbance:
    """Boundary motion; the base class is no disturbance.

    :attr:`channels` is 3 (``d(t) = (f1, f1', f1'')``, the car by eq. (BC_relation)) or 6 (``d(t)`` both ends).
    Subclasses either give their compiled form: :meth:`sines` (the machine room's :class:`Sines`) or, more
    generally, :meth:`parts`; then ``__call__`` and batches use it. Or they override ``__call__`` (then batches
    call it once per environment and sample: slower)."""

    @property
    def channels(self) -> int:
        """3: machine room only, ``f2 = f2_ratio f1``; 6: both ends."""
        return F1_CHANNELS

    def sines(self) -> Sines | None:
        """The machine room's sum-of-sines form, or None if that is not the definition."""
        return None if type(self).__call__ is not Disturbance.__call__ else _NO_SINES

    def parts(self) -> Parts | None:
        """The compiled form, ``(end, part)`` pairs (at most one :class:`Sines` per end), or None if ``__call__``
        is the definition. By default the :meth:`sines` at the machine room."""
        s = self.sines()
        return None if s is None else ((0, s),)

    def __call__(self, t: float) -> tuple[float, ...]:
        """The channels at ``t``: ``(f1, f1', f1'')``, or ``(f1, f1', f1'', f2, f2', f2'')`` if 6."""
        out = [0.0] * self.channels
        for end, part in self.parts() or ():
            v = _sines_at(part, float(t)) if isinstance(part, Sines) else part.at(float(t))
            for k in range(3):
                out[3 * end + k] += v[k]
        return tuple(out)

    def boundary(self, t: float, f2_ratio: float) -> Array:
        """The six boundary values ``b = E c`` at ``t`` (:func:`ropesway_gym.physics.model.boundary_mixing`), written
        out:
        ``(c, f2_ratio c)`` for 3 channels, ``c`` for 6."""
        c = np.asarray(self(t), dtype=float)
        return np.concatenate([c, f2_ratio * c]) if c.size == F1_CHANNELS else c


def _sines_at(s: Sines, t: float) -> tuple[float, float, float]:
    if s.amplitudes.size == 0:
        return 0.0, 0.0, 0.0
    one = np.ones(1)
    f = sum_of_sines(
        s.amplitudes[None], s.frequencies[None], s.phases[None], s.start * one, s.duration * one,
        np.array([s.enveloped]), np.array([[t]]),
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


def _spline(name: str, t: Array, f: ArrayLike, periodic: bool = False) -> Spline:
    from scipy.interpolate import CubicSpline

    v = real_array(name, f)
    require(v.shape == t.shape, name, f, f"a 1-D array as long as t ({t.size} samples), got shape {v.shape}")
    if periodic:
        scale = max(float(np.max(np.abs(v))), 1e-300)
        ok = abs(v[-1] - v[0]) <= 1e-12 * scale
        rule = f"periodic: its last sample equal to its first (to 1e-12 of its peak), got {v[0]!r}, {v[-1]!r}"
        require(ok, name, f, rule)
        v = v.copy()
        v[-1] = v[0]
    cs = CubicSpline(t, v, bc_type="periodic" if periodic else "not-a-knot")  # no derivative data needed
    return Spline(t, np.ascontiguousarray(cs.c.T), periodic)


@dataclass(frozen=True, eq=False)
class Tabulated(Disturbance):
    """A recorded boundary motion: samples ``f1`` (and ``f2``) at the uniform times ``t``, interpolated by cubic
    splines (scipy's ``CubicSpline``, not-a-knot ends, coefficients computed once here) for the values and the first
    and second derivatives. Outside ``[t[0], t[-1]]`` the motion is zero (held at rest: record from and back to
    rest for a continuous forcing), unless ``periodic``: then the record repeats with period ``t[-1] - t[0]``
    (its last samples must equal its first; the splines are periodic, so values and derivatives are continuous
    across the seam), e.g. one period of a stationary process synthesised by FFT
    (:mod:`ropesway_gym.excitation.building`).

    Without ``f2`` the car follows eq. (BC_relation) (3 channels); with it both ends are as recorded (6).
    Checked when made: ``t`` finite, at least 4 samples, increasing and uniform (spacing equal to 1e-9 of it);
    ``f1``, ``f2`` finite real 1-D arrays as long as ``t``."""

    t: Array
    f1: Array
    f2: Array | None = None
    periodic: bool = False
    _parts: Parts = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        t = real_array("t", self.t)
        require(t.ndim == 1 and t.size >= 4, "t", self.t, "a 1-D array of at least 4 sample times (s)")
        dt = np.diff(t)
        h = (t[-1] - t[0]) / (t.size - 1)
        uniform = bool(h > 0 and np.all(dt > 0) and np.max(np.abs(dt - h)) <= 1e-9 * h)
        require(uniform, "t", self.t, "increasing and uniformly spaced (to 1e-9 of the spacing)")
        object.__setattr__(self, "t", t)
        require(isinstance(self.periodic, (bool, np.bool_)), "periodic", self.periodic, "a bool")
        periodic = bool(self.periodic)
        object.__setattr__(self, "periodic", periodic)
        parts: list[tuple[int, Sines | Spline]] = [(0, _spline("f1", t, self.f1, periodic))]
        object.__setattr__(self, "f1", real_array("f1", self.f1))
        if self.f2 is not None:
            parts.append((1, _spline("f2", t, self.f2, periodic)))
            object.__setattr__(self, "f2", real_array("f2", self.f2))
        object.__setattr__(self, "_parts", tuple(parts))

    @property
    def channels(self) -> int:
        return F1_CHANNELS if self.f2 is None else END_CHANNELS

    def sines(self) -> Sines | None:
        return None

    def parts(self) -> Parts:
        return self._parts


@dataclass(frozen=True, eq=False)
class TwoEnds(Disturbance):
    """Both ends moved independently (6 channels): ``machine_room`` gives ``f1`` and ``car`` gives ``f2``, each a
    machine-room-only disturbance (3 channels; its own eq. (BC_relation) is not used). E.g.
    ``TwoEnds(NoDisturbance(), Harmonic(0.01, 0.08))`` moves the car floor only."""

    machine_room: Disturbance
    car: Disturbance

    def __post_init__(self) -> None:
        for name in ("machine_room", "car"):
            d = getattr(self, name)
            ok = isinstance(d, Disturbance) and d.channels == F1_CHANNELS
            require(ok, name, d, "a Disturbance of the machine room alone (3 channels)")

    @property
    def channels(self) -> int:
        return END_CHANNELS

    def sines(self) -> Sines | None:
        return None

    def parts(self) -> Parts | None:
        a, b = self.machine_room.parts(), self.car.parts()
        if a is None or b is None:
            return None
        return tuple((0, p) for _, p in a) + tuple((1, p) for _, p in b)

    def __call__(self, t: float) -> tuple[float, ...]:
        return (*self.machine_room(t), *self.car(t))


class _SinesRows:
    """One end's :class:`Sines` of ``n_envs`` environments as padded arrays, evaluated together."""

    def __init__(self, n_envs: int) -> None:
        self.a = np.zeros((n_envs, 1))
        self.nu = np.zeros((n_envs, 1))
        self.phi = np.zeros((n_envs, 1))
        self.start = np.zeros(n_envs)
        self.duration = np.ones(n_envs)
        self.enveloped = np.zeros(n_envs, bool)
        #: ``exp(i w dt)``, ``exp(i w sub)`` of :meth:`grid`, by ``(dt, sub)``, for the current disturbances.
        self._rotations: dict[tuple[float, bytes], tuple[Array, NDArray[np.complex128], NDArray[np.complex128]]] = {}

    def set(self, i: int, s: Sines) -> None:
        k = s.amplitudes.size
        if k > self.a.shape[1]:
            pad = ((0, 0), (0, k - self.a.shape[1]))
            self.a, self.nu, self.phi = (np.pad(x, pad) for x in (self.a, self.nu, self.phi))
        for arr, v in ((self.a, s.amplitudes), (self.nu, s.frequencies), (self.phi, s.phases)):
            arr[i] = 0.0
            arr[i, :k] = v
        self.start[i], self.duration[i], self.enveloped[i] = s.start, s.duration, s.enveloped
        self._rotations = {}

    def rotations(self, dt: float, sub: Array) -> tuple[Array, NDArray[np.complex128], NDArray[np.complex128]]:
        """``w = 2 pi nu`` and the rotations ``exp(i w dt)``, ``exp(i w sub)`` of :func:`_sines` (cached until the
        next :meth:`set`)."""
        key = (float(dt), sub.tobytes())
        if key not in self._rotations:
            w = 2 * np.pi * self.nu
            self._rotations[key] = (w, np.exp(1j * w * dt), np.exp(1j * w[:, None, :] * sub[None, :, None]))
        return self._rotations[key]

    def grid(self, t0: Array, n: int, dt: float, sub: Array) -> Array:
        w, rot, R = self.rotations(dt, sub)
        return _sines(self.a, w, self.phi, t0, n, dt, sub, rot, R, self.start, self.duration, self.enveloped)

    def __call__(self, t: Array) -> Array:
        f = sum_of_sines(self.a, self.nu, self.phi, self.start, self.duration, self.enveloped, t)
        return np.stack(f, axis=-1)


def _grown(a: Array, used: int, need: int) -> Array:
    """``a`` with room for ``need`` rows, its first ``used`` kept: doubled when full (amortized copies)."""
    if need <= a.shape[0]:
        return a
    out = np.zeros((max(2 * a.shape[0], need), *a.shape[1:]))
    out[:used] = a[:used]
    return out


class _SplinePool:
    """The batch's spline tables in growing flat arrays (what :func:`_splines` reads), each stored once however many
    environments use it, counted by reference; freed tables are dropped by compaction once they outweigh the live
    ones, so a reset copies only its own table (not all of them)."""

    def __init__(self) -> None:
        self._clear()

    def _clear(self) -> None:
        self.x, self.c = np.zeros(64), np.zeros((64, 4))
        self.x_used = self.c_used = self.live = 0  # fill of x and c, pieces of the live tables
        self.index: dict[int, int] = {}  # id(spline) -> table (the pool keeps the spline, so its id stays unique)
        self.tables: list[Spline | None] = []
        self.refs: list[int] = []
        self.x_first: list[int] = []
        self.c_first: list[int] = []
        self.pieces: list[int] = []  # 0 for a freed table
        self.h: list[float] = []
        self.period: list[float] = []

    def add(self, sp: Spline) -> None:
        tb = self.index.get(id(sp))
        if tb is not None:
            self.refs[tb] += 1
            return
        m = sp.coef.shape[0]
        self.c = _grown(self.c, self.c_used, self.c_used + m)
        self.x = _grown(self.x, self.x_used, self.x_used + m + 1)
        self.x[self.x_used : self.x_used + m + 1] = sp.x
        self.c[self.c_used : self.c_used + m] = sp.coef
        self.index[id(sp)] = len(self.tables)
        self.tables.append(sp)
        self.refs.append(1)
        self.x_first.append(self.x_used)
        self.c_first.append(self.c_used)
        self.pieces.append(m)
        self.h.append((sp.x[-1] - sp.x[0]) / m)
        self.period.append(sp.period)
        self.x_used += m + 1
        self.c_used += m
        self.live += m

    def release(self, sp: Spline) -> None:
        tb = self.index[id(sp)]
        self.refs[tb] -= 1
        if self.refs[tb] == 0:
            del self.index[id(sp)]
            self.tables[tb] = None
            self.pieces[tb] = 0
            self.live -= sp.coef.shape[0]
            if self.c_used > 2 * self.live + 4096:  # mostly freed tables: start over with the live ones
                live = [(t, r) for t, r in zip(self.tables, self.refs, strict=True) if t is not None]
                self._clear()
                for t, r in live:
                    self.add(t)
                    self.refs[-1] = r

    def arrays(self) -> tuple[Array, Array, NDArray[np.intp], NDArray[np.intp], NDArray[np.intp], Array, Array]:
        """``x, coef, x_first, c_first, pieces, h, period`` of :func:`_splines` (freed tables: zero pieces)."""
        ints = [np.array(a, np.intp) for a in (self.x_first, self.c_first, self.pieces)]
        return self.x, self.c, ints[0], ints[1], ints[2], np.array(self.h), np.array(self.period)


class DisturbanceBank:
    """The disturbances of ``n_envs`` environments, evaluated together.

    Each end's :class:`Sines` are padded arrays (one compiled loop, :func:`_sines`), the :class:`Spline` parts
    tables in flat arrays (one compiled loop, :func:`_splines`; a table shared by several environments is stored
    once, a reset copies only its own).
    ``bank(t)`` with ``t`` of shape (n_envs, S) returns the channels stacked last, (n_envs, S, n_channels):
    :attr:`n_channels` is 3, ``(f1, f1', f1'')``, while every environment's car follows eq. (BC_relation), and 6,
    ``(f1, f1', f1'', f2, f2', f2'')``, as soon as one moves both ends (the others' ``f2 = f2_ratio f1``).

    Args:
        n_envs: number of environments.
        f2_ratio: eq. (BC_relation)'s ``f2 / f1`` (:attr:`ropesway_gym.params.RopeParams.f2_ratio`), used only
            for 3-channel environments in a 6-channel batch.
    """

    def __init__(self, n_envs: int, f2_ratio: float = 0.0) -> None:
        self.n_envs = int(n_envs)
        self.f2_ratio = float(f2_ratio)
        #: Each environment's eq. (BC_relation) ratio (its own rope's; :meth:`set_f2_ratio`).
        self.f2_ratios = np.full(self.n_envs, self.f2_ratio)
        self.disturbances: list[Disturbance] = [NoDisturbance()] * self.n_envs
        self._ends = [_SinesRows(self.n_envs), _SinesRows(self.n_envs)]  # machine room, car
        self._car_sines: set[int] = set()  # environments with sines at the car
        self._two_ends: set[int] = set()  # environments moving both ends (6 channels)
        self._custom: dict[int, Disturbance] = {}  # environments whose disturbance has no parts
        self._splines: dict[int, list[tuple[int, Spline]]] = {}  # environments' spline parts, (end, spline)
        self._pool = _SplinePool()
        self._flat: tuple[Any, ...] | None = None  # the spline parts as _splines' arrays, until the next set()

    @property
    def n_channels(self) -> int:
        """3 if every environment's car follows eq. (BC_relation), else 6."""
        return END_CHANNELS if self._two_ends else F1_CHANNELS

    def set_f2_ratio(self, i: int, ratio: float) -> None:
        """Environment ``i``'s eq. (BC_relation) ratio ``f2 / f1`` (of its own rope), for its 3-channel disturbances
        in a 6-channel batch."""
        self.f2_ratios[i] = float(ratio)

    def set(self, i: int, disturbance: Disturbance) -> None:
        """Give environment ``i`` a new disturbance."""
        channels = disturbance.channels
        if channels not in (F1_CHANNELS, END_CHANNELS):
            raise ValueError(
                f"disturbance={disturbance!r} is not allowed: disturbance must have 3 or 6 channels, got {channels!r}"
            )
        parts = disturbance.parts()
        self.disturbances[i] = disturbance
        self._custom.pop(i, None)
        for _, sp in self._splines.pop(i, ()):
            self._pool.release(sp)
        self._two_ends.discard(i)
        if channels == END_CHANNELS:
            self._two_ends.add(i)
        sines: list[Sines] = [_NO_SINES, _NO_SINES]
        if parts is None:
            self._custom[i] = disturbance
            parts = ()
        for end, part in parts:
            if isinstance(part, Sines):
                if sines[end] is not _NO_SINES:
                    raise ValueError(
                        f"disturbance={disturbance!r} is not allowed: disturbance must have at most one Sines per end"
                    )
                sines[end] = part
            else:
                self._splines.setdefault(i, []).append((end, part))
                self._pool.add(part)
        if i in self._car_sines or sines[1] is not _NO_SINES:
            self._ends[1].set(i, sines[1])
        self._car_sines.discard(i)
        if sines[1] is not _NO_SINES:
            self._car_sines.add(i)
        self._ends[0].set(i, sines[0])
        self._flat = None

    def grid(self, t0: Array, n: int, dt: float, sub: Array) -> Array:
        """The channels at the times ``t0 + k dt + sub[s]`` for ``k < n`` (``t0`` (n_envs,), ``sub`` (S,)), stacked
        last: (n_envs, n S, n_channels). Same values as ``self(t)`` to round-off (one ``sin``/``cos`` per sine and
        call, then complex rotations; the splines' cubics at each time)."""
        t0 = np.asarray(t0, dtype=float)
        sub = np.asarray(sub, dtype=float)
        f = self._ends[0].grid(t0, n, dt, sub)
        if not (self._two_ends or self._splines or self._custom):  # the sums of sines of the machine room only
            return f
        t = t0[:, None] + (np.arange(n)[:, None] * dt + sub).reshape(-1)
        splines = None
        if self._splines:
            splines = np.zeros((*f.shape[:2], END_CHANNELS))
            x, c, xf, cf, pc, h, T, tb, env, col = self._flat_parts()
            _splines(x, c, xf, cf, pc, h, T, tb, env, col, t0, n, dt, sub, splines)
        return self._complete(f, t, lambda: self._ends[1].grid(t0, n, dt, sub), splines)

    def __call__(self, t: ArrayLike) -> Array:
        t = np.asarray(t, dtype=float)
        f = self._ends[0](t)
        splines = None
        if self._splines:
            splines = np.zeros((*f.shape[:2], END_CHANNELS))
            x, c, xf, cf, pc, h, T, tb, env, col = self._flat_parts()
            zero = np.zeros(1)
            for j in range(t.shape[1]):  # every environment's j-th time
                tj = np.ascontiguousarray(t[:, j])
                _splines(x, c, xf, cf, pc, h, T, tb, env, col, tj, 1, 0.0, zero, splines[:, j : j + 1])
        return self._complete(f, t, lambda: self._ends[1](t), splines)

    def _complete(self, f: Array, t: Array, car: Callable[[], Array], splines: Array | None) -> Array:
        """From the machine room's sines ``f`` (n_envs, S, 3): add the splines (n_envs, S, 6; None if none), the
        car's channels if 6 (``car()``: its sines), and the custom disturbances at the times ``t`` (n_envs, S)."""
        if splines is not None:
            f += splines[..., :3]
        if self._two_ends:
            f6 = np.empty((*f.shape[:2], END_CHANNELS))
            f6[..., :3] = f
            f6[..., 3:] = self.f2_ratios[:, None, None] * f  # eq. (BC_relation) for the 3-channel environments
            two = np.fromiter(sorted(self._two_ends), np.intp, len(self._two_ends))
            f6[two, :, 3:] = 0.0 if splines is None else splines[two, :, 3:]
            if self._car_sines:
                f6[two, :, 3:] += car()[two]
            f = f6
        for i, d in self._custom.items():
            v = np.array([d(float(ti)) for ti in t[i]], dtype=float).reshape(t.shape[1], d.channels)
            f[i] = v if d.channels == f.shape[2] else np.concatenate([v, self.f2_ratios[i] * v], axis=1)
        return f

    def _flat_parts(self) -> tuple[Any, ...]:
        """The spline parts as :func:`_splines`' arrays (before the times), rebuilt after a :meth:`set`: the pool's
        tables, then per part its table, environment and first column."""
        if self._flat is None:
            index = self._pool.index
            parts = [(index[id(sp)], i, 3 * end) for i, ps in sorted(self._splines.items()) for end, sp in ps]
            table, env, col = (np.array(a, np.intp) for a in zip(*parts, strict=True))
            self._flat = (*self._pool.arrays(), table, env, col)
        return self._flat


@njit(cache=True)
def _sines(
    a: Array, w: Array, phi: Array, t0: Array, n: int, dt: float, sub: Array, rot: NDArray[np.complex128],
    R: NDArray[np.complex128], start: Array, duration: Array, enveloped: NDArray[np.bool_],
) -> Array:  # fmt: skip
    """:func:`sines_grid` for callers in Python (numba cannot call from Python a
    function that cached compiled callers also call: loaded with them, its entry point lacks its environment)."""
    return sines_grid(a, w, phi, t0, n, dt, sub, rot, R, start, duration, enveloped)


@njit(cache=True)
def _splines(
    x: Array, coef: Array, x_first: NDArray[np.intp], c_first: NDArray[np.intp], pieces: NDArray[np.intp],
    h: Array, period: Array, table: NDArray[np.intp], env: NDArray[np.intp], col: NDArray[np.intp], t0: Array,
    n: int, dt: float, sub: Array, out: Array,
) -> None:  # fmt: skip
    """:func:`splines_grid` for callers in Python (numba cannot call from Python a
    function that cached compiled callers also call: loaded with them, its entry point lacks its environment)."""
    splines_grid(x, coef, x_first, c_first, pieces, h, period, table, env, col, t0, n, dt, sub, out)
