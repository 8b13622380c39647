"""The semi-active laws on the observer's estimate (:mod:`ropesway_gym.control.observer`): the clipped
negative stiffness, the clip that turns a desired force into a damping, and the LQR gain of the clipped-optimal
law. The policies that run them behind ``predict`` are in :mod:`ropesway_gym.control.policies`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ropesway_gym._checks import is_finite, require
from ropesway_gym.physics.statespace import zoh

if TYPE_CHECKING:
    from ropesway_gym.control.observer import DamperObserver, DamperPointModel

Array = NDArray[np.float64]

#: The clipped negative-stiffness law's gains, the best of ``ropesway semi-active``'s tuning on ``decay_1m``:
#: ``k = K_RATIO / g`` (a fraction of the stiffness of the segment below the damper) and ``c`` (N s/m).
NS_K_RATIO, NS_C = 0.99, 1.0e3


def clip_force(F: Array, v: Array, c_max: float, bang_bang: bool = False) -> Array:
    """The damping that gives the desired force ``F`` on the rope at damper velocity ``v`` (``F = -U v``) where that
    dissipates (``F v < 0``), else 0; ``bang_bang``: ``c_max`` wherever it dissipates."""
    dissipates = F * v < 0
    if bang_bang:
        return np.where(dissipates, c_max, 0.0)
    return np.where(dissipates, np.minimum(-F / np.where(dissipates, v, 1.0), c_max), 0.0)


def negative_stiffness(est: DamperObserver, c_max: float, k_ratio: float = NS_K_RATIO, c: float = NS_C) -> Array:
    """Clipped negative stiffness on the estimate ``est``: the desired force ``F = (k_ratio / g) w_d - c v_d`` on
    the damper point (eq. S1), given where it dissipates (:func:`clip_force`); the command (B,) in N s/m."""
    v = est.v_d
    return clip_force(k_ratio / est.g * est.w_d - c * v, v, c_max)


def lqr_gain(m: DamperPointModel, h: float, effort: float, decay: float = 0.0) -> Array:
    """The gain ``K`` (2r,) of the discrete LQR ``F = -K x`` for (S2) sampled at ``h`` with the force held: cost per
    period the retained modes' energy ``(eta' diag(lam) eta + rho eta'^2) / 2`` plus ``effort F^2``; ``decay``
    (1/s) > 0 asks every closed-loop pole to decay at least that fast (the model's dynamics scaled by
    ``exp(decay h)``, Anderson and Moore's prescribed degree of stability)."""
    require(is_finite(effort) and effort > 0, "effort", effort, "a finite number > 0 (1/N^2 per energy unit)")
    require(is_finite(decay) and decay >= 0, "decay", decay, "a finite number >= 0 1/s")
    A, b = m.continuous()
    Ad, bd = zoh(A, b, h)
    grow = np.exp(decay * h)
    Ad, bd = grow * Ad, grow * bd.reshape(-1, 1)
    Q = 0.5 * np.diag(np.concatenate([m.lam, np.full(m.r, m.rho)]))
    R = np.array([[effort]])
    import scipy.linalg

    P = scipy.linalg.solve_discrete_are(Ad, bd, Q, R)
    return np.linalg.solve(R + bd.T @ P @ bd, bd.T @ P @ Ad).ravel()
