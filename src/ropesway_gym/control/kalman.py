"""The env's observer features (``EnvConfig(estimate=True)``) in compiled form: one decision of the Kalman observer of
:class:`ropesway_gym.control.observer.DamperObserver` for every rope, as loops.

:class:`ropesway_gym.control.observer.ObserverFeatures` steps its observer with these functions, on the numpy path of
the env core and inside its compiled decision (:mod:`ropesway_gym.envs.decision`) alike, so the two paths give the
same features bit for bit. The observer laws' own :class:`DamperObserver` (numpy: ``einsum``, BLAS products and
LAPACK's ``solve``) does the same operations in other orders; the features agree with its estimates to rounding
(``tests/test_estimate.py``). Each step is the one of :class:`DamperObserver` named in its docstring:

- :func:`advance`: :meth:`DamperObserver.advance`, the commands of one decision through the observer's own delay
  line and filter, the state sample by sample by the tabulated ``expm(A(U) dt)`` of (S2)-(S3), and the covariance by
  the period's transition ``Phi P Phi' + Q``;
- :func:`correct`: :meth:`DamperObserver.correct`, the Kalman correction with the newest readings (the gain by
  Gaussian elimination with partial pivoting of ``S = C P C' + R``);
- :func:`values`: :meth:`ObserverFeatures.values`, the state predicted over the delay (the commands in the delay
  line, then the decision's) and the features of :data:`ropesway_gym.control.observer.FEATURES`;
- :func:`decide`: the three in a row for the compiled decision (advance every rope; correct and read the ropes that
  were read).

The underscored functions are the bodies; the public ones their entry points from Python (numba cannot call from
Python a function that cached compiled callers also call).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ropesway_gym.devices.actuator import delay_line, first_order_lag

Array = NDArray[np.float64]

#: ``K``: the scalars :func:`advance` and :func:`values` read, in this order (:meth:`ObserverFeatures.constants`).
CONSTANTS = ("alpha", "c_max", "u_floor", "per_decade", "g", "max_sway", "amplitude_floor", "amplitude", "lead")


@njit(cache=True)
def _modelled(U: float, u_floor: float, per_decade: float, n_table: int) -> tuple[int, float]:
    """``DamperObserver._sample``'s grid point of the damping ``U``: the table row and the damping it models."""
    k = int(np.rint(np.log10(max(U, u_floor) / u_floor) * per_decade))
    return min(k, n_table - 1), u_floor * 10.0 ** (k / per_decade)


@njit(cache=True)
def _transition(E: Array, x: Array, out: Array) -> None:
    """``out = E x``."""
    m = x.size
    for a in range(m):
        acc = 0.0
        for b in range(m):
            acc += E[a, b] * x[b]
        out[a] = acc


@njit(cache=True)
def _product(A: Array, B: Array, out: Array) -> None:
    """``out = A B`` (square), each element summed over the inner index in order; the loops run along ``out``'s
    rows, so that the compiler can step several elements at once."""
    m = A.shape[0]
    for a in range(m):
        for b in range(m):
            out[a, b] = 0.0
        for c in range(m):
            e = A[a, c]
            for b in range(m):
                out[a, b] += e * B[c, b]


@njit(cache=True)
def _symmetrise(P: Array) -> None:
    """``P <- (P + P') / 2`` of a square matrix, in place."""
    m = P.shape[0]
    for a in range(m):
        for b in range(a + 1, m):
            s = 0.5 * (P[a, b] + P[b, a])
            P[a, b] = s
            P[b, a] = s


@njit(cache=True)
def _advance(
    x: Array, P: Array, U: Array, last_cmd: Array, act_U: Array, line: Array, delays: NDArray[np.intp],
    U_cmd: Array, n: int, tables: Array, Qd: Array, K: Array,
) -> None:  # fmt: skip
    """One decision of every rope with the commands ``U_cmd`` (B,) (:meth:`DamperObserver.advance`), in place."""
    B, m = x.shape
    alpha, c_max, u_floor, per_decade = K[0], K[1], K[2], K[3]
    n_table = tables.shape[0]
    for i in range(B):
        last_cmd[i] = U_cmd[i]
    delayed = delay_line(line, delays, U_cmd, n)  # with no delay line (D = 0): the commands themselves
    U_k = first_order_lag(act_U, delayed, alpha, 0.0, c_max)
    Phi, T, xn = np.empty((m, m)), np.empty((m, m)), np.empty(m)
    for i in range(B):
        act_U[i] = U_k[i, n - 1]
        for j in range(n):
            row, U[i] = _modelled(U_k[i, j], u_floor, per_decade, n_table)
            E = tables[row]
            _transition(E, x[i], xn)
            x[i, :] = xn
            if j == 0:
                Phi[:, :] = E
                continue
            _product(E, Phi, T)  # Phi <- E Phi
            Phi[:, :] = T
        Pi = P[i]
        _product(Phi, Pi, T)  # T = Phi P
        for a in range(m):  # P = T Phi' + Q, symmetrised below
            for b in range(m):
                acc = 0.0
                for c in range(m):
                    acc += T[a, c] * Phi[b, c]
                Pi[a, b] = acc + Qd[a, b]
        _symmetrise(Pi)


@njit(cache=True)
def _correct(rows: NDArray[np.intp], y: Array, x: Array, P: Array, C: Array, R: Array) -> None:
    """The Kalman correction of ropes ``rows`` with their readings ``y`` (len(rows), n_s)
    (:meth:`DamperObserver.correct`), in place."""
    n_s, m = C.shape
    CP, S, X = np.empty((n_s, m)), np.empty((n_s, n_s)), np.empty((n_s, m))
    innov = np.empty(n_s)
    for r in range(rows.size):
        i = rows[r]
        Pi = P[i]
        for s in range(n_s):  # C P
            for b in range(m):
                acc = 0.0
                for c in range(m):
                    acc += C[s, c] * Pi[c, b]
                CP[s, b] = acc
        for s in range(n_s):  # S = C P C' + R
            for u in range(n_s):
                acc = 0.0
                for c in range(m):
                    acc += CP[s, c] * C[u, c]
                S[s, u] = acc + R[s, u]
        X[:, :] = CP  # X = S^-1 C P, by Gaussian elimination with partial pivoting
        for col in range(n_s):
            p = col
            for s in range(col + 1, n_s):
                if abs(S[s, col]) > abs(S[p, col]):
                    p = s
            if p != col:
                for u in range(n_s):
                    S[col, u], S[p, u] = S[p, u], S[col, u]
                for b in range(m):
                    X[col, b], X[p, b] = X[p, b], X[col, b]
            for s in range(col + 1, n_s):
                f = S[s, col] / S[col, col]
                for u in range(col, n_s):
                    S[s, u] -= f * S[col, u]
                for b in range(m):
                    X[s, b] -= f * X[col, b]
        for col in range(n_s - 1, -1, -1):
            for b in range(m):
                acc = X[col, b]
                for u in range(col + 1, n_s):
                    acc -= S[col, u] * X[u, b]
                X[col, b] = acc / S[col, col]
        for s in range(n_s):  # the innovation y - C x
            acc = 0.0
            for c in range(m):
                acc += C[s, c] * x[i, c]
            innov[s] = y[r, s] - acc
        for a in range(m):  # x += L innov, L = X'
            acc = 0.0
            for s in range(n_s):
                acc += X[s, a] * innov[s]
            x[i, a] += acc
        for a in range(m):  # P -= L C P, symmetrised
            for b in range(m):
                acc = 0.0
                for s in range(n_s):
                    acc += X[s, a] * CP[s, b]
                Pi[a, b] -= acc
        _symmetrise(Pi)


@njit(cache=True)
def _values(
    rows: NDArray[np.intp], x: Array, U: Array, last_cmd: Array, act_U: Array, line: Array,
    delays: NDArray[np.intp], tables: Array, beta: Array, scale: Array, K: Array, out: Array,
) -> None:  # fmt: skip
    """The features of ropes ``rows`` into ``out`` (len(rows), n_f) (:meth:`ObserverFeatures.values`): each rope's
    state advanced ``lead`` samples with the commands in its delay line, then the decision's, on copies."""
    m = x.shape[1]
    r_ret = beta.size
    alpha, c_max, u_floor, per_decade, g = K[0], K[1], K[2], K[3], K[4]
    max_sway, floor, amplitude, lead = K[5], K[6], K[7] == 1.0, int(K[8])
    n_table, D = tables.shape[0], line.shape[1]
    xa, xn, la = np.empty(m), np.empty(m), np.empty(D)
    f = np.empty(5)
    for r in range(rows.size):
        i = rows[r]
        xa[:] = x[i]
        Ua, ua = U[i], act_U[i]
        la[:] = line[i]
        cmd = last_cmd[i]
        for _ in range(lead):  # BatchActuator.step of the copy, then DamperObserver._sample
            first = D - delays[i]
            d = la[first] if first < D else cmd
            for j in range(D):
                la[j] = la[1 + j] if 1 + j < D else cmd
            ua = min(max(alpha * ua + (1.0 - alpha) * d, 0.0), c_max)
            row, Ua = _modelled(ua, u_floor, per_decade, n_table)
            _transition(tables[row], xa, xn)
            xa[:] = xn
        s = 0.0
        for j in range(r_ret):
            s += xa[j] * beta[j]
        w_d = xa[m - 1]
        f[0], f[1], f[2] = w_d, (s - w_d) / (g * max(Ua, u_floor)), s
        f[3], f[4] = xa[0], xa[r_ret]
        for j in range(5):
            f[j] = f[j] / scale[j]
        if not amplitude:
            for j in range(5):
                out[r, j] = f[j]
            continue
        A = max(np.hypot(f[3], f[4]), floor)
        for j in range(5):
            out[r, j] = f[j] / A
        out[r, 5] = np.log10(A / max_sway)


@njit(cache=True)
def advance(
    x: Array, P: Array, U: Array, last_cmd: Array, act_U: Array, line: Array, delays: NDArray[np.intp],
    U_cmd: Array, n: int, tables: Array, Qd: Array, K: Array,
) -> None:  # fmt: skip
    """:func:`_advance` from Python."""
    _advance(x, P, U, last_cmd, act_U, line, delays, U_cmd, n, tables, Qd, K)


@njit(cache=True)
def correct(rows: NDArray[np.intp], y: Array, x: Array, P: Array, C: Array, R: Array) -> None:
    """:func:`_correct` from Python."""
    _correct(rows, y, x, P, C, R)


@njit(cache=True)
def values(
    rows: NDArray[np.intp], x: Array, U: Array, last_cmd: Array, act_U: Array, line: Array,
    delays: NDArray[np.intp], tables: Array, beta: Array, scale: Array, K: Array, out: Array,
) -> None:  # fmt: skip
    """:func:`_values` from Python."""
    _values(rows, x, U, last_cmd, act_U, line, delays, tables, beta, scale, K, out)


@njit(cache=True)
def decide(
    active: NDArray[np.bool_], blown: NDArray[np.bool_], obs: NDArray[np.float32], col: int, n_s: int, bound: float,
    x: Array, P: Array, U: Array, last_cmd: Array, act_U: Array, line: Array, delays: NDArray[np.intp],
    U_cmd: Array, n: int, tables: Array, Qd: Array, C: Array, R: Array, beta: Array, scale: Array, K: Array,
) -> None:  # fmt: skip
    """The observer's part of one compiled decision (``RopeSwayCore.step``, then ``read``): every rope advanced
    with its command; the ropes read (active, not blown up) corrected with their newest readings, the float32
    ``obs[i, col:col + n_s]``, and their features, clipped to ``+-bound``, into ``obs[i, :n_f]``."""
    _advance(x, P, U, last_cmd, act_U, line, delays, U_cmd, n, tables, Qd, K)
    count = 0
    for i in range(active.size):
        if active[i] and not blown[i]:
            count += 1
    rows = np.empty(count, np.intp)
    count = 0
    for i in range(active.size):
        if active[i] and not blown[i]:
            rows[count] = i
            count += 1
    y = np.empty((count, n_s))
    for r in range(count):
        for s in range(n_s):
            y[r, s] = np.float64(obs[rows[r], col + s])
    _correct(rows, y, x, P, C, R)
    n_f = 6 if K[7] == 1.0 else 5
    out = np.empty((count, n_f))
    _values(rows, x, U, last_cmd, act_U, line, delays, tables, beta, scale, K, out)
    for r in range(count):
        for j in range(n_f):
            obs[rows[r], j] = min(max(out[r, j], -bound), bound)
