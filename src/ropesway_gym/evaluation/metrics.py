"""Metrics that separate controllers physically: the equivalent first-mode damping ratio of a free decay.

On the converged rope the best passive damper gives the first mode ``zeta_1 = 0.00175``: a decay time
``1 / (zeta omega_1)`` of about 1200 s, so the RMS sway of a 200 s episode barely tells policies apart. The rate
at which the first mode's amplitude decays does: a policy that makes the rope decay like a damped oscillator of
ratio ``zeta_eq`` has ``A(t) ~ exp(-zeta_eq omega_1 t)``. A forced rope is scored by its steady amplitude
(:func:`steady_amplitude`), which for a damped oscillator driven at resonance is ``1 / (2 zeta)`` times the static
response. numpy and scipy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import stats

from ropesway_gym._checks import is_finite, real_array, require

Array = NDArray[np.float64]


@dataclass(frozen=True)
class DecayFit:
    """``zeta_eq`` with its 95% interval ``(low, high)``, from ``n_peaks`` envelope points over ``[t_start, t_end]``."""

    zeta_eq: float
    low: float
    high: float
    n_peaks: int
    t_start: float
    t_end: float


def envelope_peaks(t: ArrayLike, x: ArrayLike) -> tuple[Array, Array]:
    """Times and values of the local maxima of ``|x|`` (one per half period of an oscillation), refined by a
    parabola through each maximum and its neighbours (sampling a period of ~130 points, the parabola's error is
    far below the decay per period)."""
    t, a = real_array("t", t), np.abs(real_array("x", x))
    require(t.ndim == 1 and t.shape == a.shape and t.size >= 3, "t", t.shape, "1-D, as long as x, >= 3 samples")
    k = np.flatnonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])) + 1
    y0, y1, y2 = a[k - 1], a[k], a[k + 1]
    den = y0 - 2 * y1 + y2
    off = np.where(den != 0, 0.5 * (y0 - y2) / np.where(den != 0, den, 1.0), 0.0)  # vertex, in samples
    dt = np.diff(t)[k - 1]
    return t[k] + off * dt, y1 - 0.25 * (y0 - y2) * off


def equivalent_damping(
    t: ArrayLike, x: ArrayLike, omega_1: float, window: tuple[float, float] | None = None
) -> DecayFit:
    """``zeta_eq = -slope / omega_1`` of the straight line through ``log`` of the envelope peaks of ``x`` (e.g. the
    first mode's coordinate ``q_1`` in ``info["q"][:, 0]``) against time, within ``window`` (s; all of it if None).

    The slope is Theil-Sen's (the median of the slopes between all pairs of peaks; robust to a few peaks moved by
    noise or a transient), and its 95% interval is the Theil-Sen interval (``scipy.stats.theilslopes``)."""
    require(is_finite(omega_1) and omega_1 > 0, "omega_1", omega_1, "a finite number > 0 rad/s")
    tp, ap = envelope_peaks(t, x)
    if window is not None:
        lo, hi = window
        require(
            is_finite(lo) and is_finite(hi) and lo < hi, "window", window, "None or (t_start, t_end), t_start < t_end"
        )
        keep = (tp >= lo) & (tp <= hi)
        tp, ap = tp[keep], ap[keep]
    keep = ap > 0
    tp, ap = tp[keep], ap[keep]
    require(tp.size >= 4, "x", f"{tp.size} envelope peaks", "an oscillation with >= 4 peaks in the window")
    slope, _, low, high = stats.theilslopes(np.log(ap), tp, alpha=0.95)
    return DecayFit(
        float(-slope / omega_1),
        float(-high / omega_1),
        float(-low / omega_1),
        int(tp.size),
        float(tp[0]),
        float(tp[-1]),
    )


@dataclass(frozen=True)
class Amplitude:
    """The envelope's mean ``amplitude`` over ``[t_start, t_end]`` with the least and largest peak (``low``,
    ``high``), and its ``drift``: the Theil-Sen slope of the peaks times the window, relative to the mean (near 0
    once steady; ``-0.1`` is still decaying by 10% over the window)."""

    amplitude: float
    low: float
    high: float
    drift: float
    n_peaks: int
    t_start: float
    t_end: float


def steady_amplitude(t: ArrayLike, x: ArrayLike, window: tuple[float, float]) -> Amplitude:
    """The amplitude of the oscillation ``x`` (e.g. ``info["sway_mid"]``) over ``window`` (s): the mean of its
    envelope peaks (:func:`envelope_peaks`) there, their range, and how much it still drifts."""
    lo, hi = window
    require(is_finite(lo) and is_finite(hi) and lo < hi, "window", window, "(t_start, t_end), t_start < t_end")
    tp, ap = envelope_peaks(t, x)
    keep = (tp >= lo) & (tp <= hi)
    tp, ap = tp[keep], ap[keep]
    require(tp.size >= 4, "x", f"{tp.size} envelope peaks", "an oscillation with >= 4 peaks in the window")
    mean = float(ap.mean())
    slope = stats.theilslopes(ap, tp).slope if mean > 0 else 0.0
    return Amplitude(
        mean, float(ap.min()), float(ap.max()), float(slope * (hi - lo) / mean) if mean > 0 else 0.0,
        int(tp.size), float(tp[0]), float(tp[-1]),
    )  # fmt: skip


def steady_rms(t: ArrayLike, x: ArrayLike, window: tuple[float, float]) -> float:
    """The RMS of ``x`` (e.g. ``info["sway_mid"]``, m) over the samples with ``t`` in ``window`` (s): the steady
    sway of a rope under sustained random forcing (the building tasks of :mod:`ropesway_gym.evaluation.tasks`)."""
    lo, hi = window
    require(is_finite(lo) and is_finite(hi) and lo < hi, "window", window, "(t_start, t_end), t_start < t_end")
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    keep = (t >= lo) & (t <= hi)
    require(int(keep.sum()) >= 2, "t", f"{int(keep.sum())} samples in the window", ">= 2 samples in the window")
    return float(np.sqrt(np.mean(x[keep] ** 2)))
