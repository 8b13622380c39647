"""Disturbances ``f1(t)`` at the machine room (BC1), with the derivatives the model needs. numpy only.

Each disturbance is an immutable, smooth function of time returning ``(f1, f1_dot, f1_ddot)``
in m, m/s, m/s^2; ``f2`` follows from eq. (BC_relation) in :class:`ropesway_gym.model.BoundaryMotion`.
Random disturbances are drawn by :mod:`ropesway_gym.scenarios` from the env's generator.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


class Disturbance:
    """Machine-room displacement ``f1(t)``; the base class is no disturbance."""

    def __call__(self, t: float) -> tuple[float, float, float]:
        return 0.0, 0.0, 0.0


@dataclass(frozen=True)
class NoDisturbance(Disturbance):
    """``f1 = 0``."""


@dataclass(frozen=True)
class Harmonic(Disturbance):
    """``f1 = amplitude sin(2 pi frequency t + phase)``; the paper's test 2 is 0.2 m at 0.08 Hz."""

    amplitude: float
    frequency: float
    phase: float = 0.0

    def __call__(self, t: float) -> tuple[float, float, float]:
        w = 2 * np.pi * self.frequency
        s, c = np.sin(w * t + self.phase), np.cos(w * t + self.phase)
        A = self.amplitude
        return float(A * s), float(A * w * c), float(-A * w * w * s)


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

    def __call__(self, t: float) -> tuple[float, float, float]:
        s = (t - self.start) / self.duration
        if s <= 0.0 or s >= 1.0:
            return 0.0, 0.0, 0.0
        k = np.pi / self.duration
        sn, cs = np.sin(np.pi * s), np.cos(np.pi * s)
        e = sn**4
        e1 = 4 * sn**3 * cs * k
        e2 = (12 * sn**2 * cs**2 - 4 * sn**4) * k * k
        w = 2 * np.pi * np.asarray(self.frequencies)
        arg = w * t + np.asarray(self.phases)
        a = np.asarray(self.amplitudes)
        g = float(np.sum(a * np.sin(arg)))
        g1 = float(np.sum(a * w * np.cos(arg)))
        g2 = float(np.sum(-a * w * w * np.sin(arg)))
        return e * g, e1 * g + e * g1, e2 * g + 2 * e1 * g1 + e * g2
