"""One decision of the static-car ropes in one compiled call: the env core's fast path.

:func:`decide` runs what :meth:`ropesway_gym.envs.core.RopeSwayCore.step` and ``read`` do for every rope of the
batch (a single env is a batch of one): the action mapping, the damper's delay line and filter
(:func:`ropesway_gym.devices.actuator.delay_line`, ``first_order_lag``), the boundary motion at the collocation
times (:func:`ropesway_gym.physics.disturbances.sines_grid`, ``splines_grid``), the Gauss-Legendre periods
(:func:`ropesway_gym.physics.integrator.gl_periods`), the energy, the reward, the blow-up check, the sensors with their
noise, the history, the observation and the info's numbers. It calls the same compiled pieces the numpy path calls,
so the physics is written once; :class:`CompiledDecision` holds what it reads (tables made at construction or at an
episode's reset) and :meth:`RopeSwayCore.step` uses it whenever the configuration allows (:func:`supports`),
the numpy path otherwise (moving car, rope variants, residual actions, a disturbance without a compiled form). The
observer's features (``estimate=True``) are stepped by :func:`ropesway_gym.control.kalman.decide` right after, from
the readings the decision took.

The sums are those of the numpy path in the same order (``np.sum``'s pairwise summation included); the matrix
products of the sensor readings and the info are plain loops where numpy calls BLAS, so those numbers may differ
from the numpy path's in the last bits (the fingerprint test bounds the difference).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ropesway_gym.devices.actuator import action_of, damping_of, delay_line, first_order_lag
from ropesway_gym.physics.disturbances import END_CHANNELS, sines_grid, splines_grid
from ropesway_gym.physics.integrator import gl_periods

if TYPE_CHECKING:
    from ropesway_gym.envs.core import RopeSwayCore

Array = NDArray[np.float64]

#: ``info`` numbers per rope, in :func:`decide`'s ``info`` rows.
INFO = ("t", "sway_mid", "damper_velocity", "damping", "damping_cmd", "energy", "f1")
_NOISE = {"uniform": 0, "gaussian": 1, "none": 2}


def supports(core: RopeSwayCore) -> bool:
    """Whether :func:`decide` can step ``core``'s configuration (static car, one rope model, no residual actions,
    no room sensor; the observer's features, ``estimate=True``, by :func:`ropesway_gym.control.kalman.decide`);
    :meth:`CompiledDecision.ready` adds the per-episode condition."""
    c = core.config
    return not core.moving and c.rope_variants is None and not c.residual and not c.room_sensor


@njit(cache=True)
def _block(a: Array, lo: int, n: int) -> float:
    """numpy's pairwise sum of ``a[lo:lo + n]`` for ``n <= 128``: 8 accumulators, then the rest in order."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    m = n - n % 8
    while i < m:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True)
def _pairwise(a: Array, lo: int, n: int) -> float:
    """``np.sum(a[lo:lo + n])`` bit for bit: numpy splits a sum of more than 128 terms into halves (the first a
    multiple of 8 long) and adds their sums. Written with an explicit stack: numba cannot load a cached recursive
    function."""
    if n <= 128:
        return _block(a, lo, n)
    los, ns = np.empty(64, np.intp), np.empty(64, np.intp)  # the pending halves: depth <= log2(n)
    stage, left = np.zeros(64, np.intp), np.empty(64)  # per level: 0 split it, 1 left half done
    los[0], ns[0], stage[0] = lo, n, 0
    top = 0
    v = 0.0
    while True:
        if ns[top] > 128 and stage[top] == 0:  # split: the left half first
            n2 = ns[top] // 2
            n2 -= n2 % 8
            stage[top] = 1
            los[top + 1], ns[top + 1], stage[top + 1] = los[top], n2, 0
            top += 1
            continue
        v = _block(a, los[top], ns[top])
        top -= 1
        while top >= 0 and stage[top] == 2:  # both halves of this level done
            v = left[top] + v
            top -= 1
        if top < 0:
            return v
        left[top] = v  # the left half of level top: now its right half
        stage[top] = 2
        n2 = ns[top] // 2
        n2 -= n2 % 8
        los[top + 1], ns[top + 1], stage[top + 1] = los[top] + n2, ns[top] - n2, 0
        top += 1


@njit(cache=True)
def _energy(eta: Array, eta_dot: Array, half_rho: float, lam: Array, tmp: Array) -> float:
    """:meth:`ropesway_gym.physics.plant.BatchPlant.energy` of one rope, in its order of operations."""
    N = eta.size
    for n in range(N):
        tmp[n] = eta_dot[n] * eta_dot[n]
    kinetic = _pairwise(tmp, 0, N)
    for n in range(N):
        tmp[n] = lam[n] * eta[n] * eta[n]
    return half_rho * kinetic + 0.5 * _pairwise(tmp, 0, N)


@njit(cache=True)
def decay_gain(e_before: float, e: float, floor: float, scale: float) -> float:
    """``reward="decay_rate"``'s gain: ``scale log((e_before + floor) / (e + floor))`` (the C library's log)."""
    return scale * np.log((e_before + floor) / (e + floor))


@njit(cache=True)
def decay_gains(e_before: Array, e: Array, floor: float, scale: float) -> Array:
    """:func:`decay_gain` of every rope (the numpy path's)."""
    out = np.empty(e.size)
    for i in range(e.size):
        out[i] = decay_gain(e_before[i], e[i], floor, scale)
    return out


@njit(cache=True)
def _noise(u: float, kind: int, level: float) -> float:
    """:func:`ropesway_gym.devices.sensors.scale_noise` of one standard draw."""
    if kind == 0:
        return -level + (level - (-level)) * u
    if kind == 1:
        return level * u
    return 0.0


# Slots of the integer workspace ``IW``: the configuration's numbers, then the offsets of the float workspace's
# parts (:data:`F_PARTS`), then those of its own parts (``delays``, ``pos``).
_NORMALIZED, _FRAMES, _SUBSTEPS, _NCH, _DECAY, _KIND, _STATE, _IDENTITY, _B, _N, _NS, _NQ, _HIST, _D, _NF = range(15)
#: The float workspace ``F``: the configuration's numbers ``P``, the model's tables, then the per-rope state the
#: Python objects see as views (``core.U_cmd``, ``actuator.U``, ``core.history``, ...) and the info's numbers.
F_PARTS = ("P", "lam", "own", "Phi", "to_q", "bound", "phi_mid", "phi_d", "U_cmd", "prev_action", "last_U",
           "act_U", "line", "level", "history", "info", "q", "q_dot")  # fmt: skip
(O_P, O_LAM, O_OWN, O_PHI, O_TOQ, O_BOUND, O_PMID, O_PD, O_UCMD, O_PREV, O_LASTU, O_ACTU, O_LINE, O_LEVEL,
 O_HISTORY, O_INFO, O_Q, O_QDOT) = range(15, 15 + len(F_PARTS))  # fmt: skip
O_DELAYS, O_POS = 15 + len(F_PARTS), 16 + len(F_PARTS)
_HEADER = 17 + len(F_PARTS)
#: ``P``: c_max, k = decades ln 10, expm1(k), the action bounds, the filter's alpha, dt, rho, the integrator's step,
#: the energy reference, the decay-rate scale, its floor, ctrl_cost_weight, BLOWUP_ENERGY, rho / 2, phi_1(l / 2)
#: of the state noise, max_sway.
N_P = 17


@njit(cache=True)
def _part(F: Array, IW: NDArray[np.intp], slot: int, size: int) -> Array:
    o = IW[slot]
    return F[o : o + size]


@njit(cache=True)
def observe(
    rows: NDArray[np.intp], fill: bool, z: Array, F: Array, IW: NDArray[np.intp], buf: Array,
    obs: NDArray[np.float32],
) -> None:  # fmt: skip
    """``RopeSwayCore.read`` of ropes ``rows``: sensors (``w = own(eta) Phi'`` plus noise from the buffered draws
    ``buf[i, pos[i]]``, ``pos`` advanced), their history (``fill``: all of it), the observation (the clipped
    history after the observer's ``n_f`` features (written by :func:`ropesway_gym.control.kalman.decide`), or the
    noisy state ``(q, q_dot)`` at the noise level over ``phi_1(l / 2)`` in q, then the previous action)."""
    B, N, n_s, n_q, H, n_f = IW[_B], IW[_N], IW[_NS], IW[_NQ], IW[_HIST], IW[_NF]
    kind, identity = IW[_KIND], IW[_IDENTITY] == 1
    n_own = N
    P = _part(F, IW, O_P, N_P)
    phi_mid_q, max_sway = P[15], P[16]
    own = _part(F, IW, O_OWN, 0 if identity else N * N).reshape((0 if identity else N, n_own))
    Phi = _part(F, IW, O_PHI, n_s * n_own).reshape((n_s, n_own))
    to_q = _part(F, IW, O_TOQ, N * n_q).reshape((N, n_q))
    bound = _part(F, IW, O_BOUND, 2 * n_q)
    level = _part(F, IW, O_LEVEL, B)
    prev_action = _part(F, IW, O_PREV, B)
    history = _part(F, IW, O_HISTORY, B * H * n_s).reshape((B, H, n_s))
    o = IW[O_POS]
    pos = IW[o : o + B]
    state_obs = IW[_STATE] == 1
    qo = np.empty(n_own)
    for r in range(rows.size):
        i = rows[r]
        p = pos[i]
        if buf.shape[1] > 0:
            pos[i] = p + 1
        for j in range(n_own):  # own(eta) = eta @ own (the identity for the converged plant)
            if identity:
                qo[j] = z[i, 0, j]
                continue
            acc = 0.0
            for n in range(N):
                acc += z[i, 0, n] * own[n, j]
            qo[j] = acc
        for s in range(n_s):
            acc = 0.0
            for j in range(n_own):
                acc += qo[j] * Phi[s, j]
            u = buf[i, p, s] if buf.shape[1] > 0 else 0.0
            w = acc + _noise(u, kind, level[i])
            if fill:
                for k in range(H):
                    history[i, k, s] = w
            else:
                for k in range(H - 1):
                    history[i, k, s] = history[i, k + 1, s]
                history[i, H - 1, s] = w
        if state_obs:
            for half in range(2):
                for j in range(n_q):
                    acc = 0.0
                    for n in range(N):
                        acc += z[i, half, n] * to_q[n, j]
                    c = half * n_q + j
                    u = buf[i, p, n_s + c] if buf.shape[1] > 0 else 0.0
                    x = acc + _noise(u, kind, level[i] / phi_mid_q)
                    obs[i, c] = min(max(x, -bound[c]), bound[c])
        else:
            for k in range(H):
                for s in range(n_s):
                    obs[i, n_f + k * n_s + s] = min(max(history[i, k, s], -max_sway), max_sway)
        obs[i, obs.shape[1] - 1] = prev_action[i]


@njit(cache=True)
def _boundary(
    t: Array, n: int, dt: float, sub: Array, DF: Array, rot: NDArray[np.complex128], R: NDArray[np.complex128],
    DI: NDArray[np.intp], n_ch: int,
) -> Array:  # fmt: skip
    """``DisturbanceBank.grid``: the channels at ``t + k dt + sub[s]`` (B, n len(sub), n_ch) for machine-room
    sines and spline parts (no car sines, no custom disturbances), from the packed form of
    :meth:`CompiledDecision.refresh` (``rot``, ``R`` for these times)."""
    B = t.size
    K, S, splines, n_x, n_c, T, n_p = DI[0], DI[1], DI[2] == 1, DI[3], DI[4], DI[5], DI[6]
    o = S
    a = DF[o : o + B * K].reshape((B, K))
    w = DF[o + B * K : o + 2 * B * K].reshape((B, K))
    phi = DF[o + 2 * B * K : o + 3 * B * K].reshape((B, K))
    o += 3 * B * K
    start, duration, f2_ratios = DF[o : o + B], DF[o + B : o + 2 * B], DF[o + 2 * B : o + 3 * B]
    o += 3 * B
    enveloped, two_ends = DI[7 : 7 + B], DI[7 + B : 7 + 2 * B]
    f = sines_grid(a, w, phi, t, n, dt, sub, rot, R, start, duration, enveloped)  # type: ignore[arg-type]  # 0/1
    if not splines:
        return f
    x, coef = DF[o : o + n_x], DF[o + n_x : o + n_x + 4 * n_c].reshape((n_c, 4))
    o += n_x + 4 * n_c
    h, period = DF[o : o + T], DF[o + T : o + 2 * T]
    oi = 7 + 2 * B
    xf, cf, pc = DI[oi : oi + T], DI[oi + T : oi + 2 * T], DI[oi + 2 * T : oi + 3 * T]
    oi += 3 * T
    tb, env, col = DI[oi : oi + n_p], DI[oi + n_p : oi + 2 * n_p], DI[oi + 2 * n_p : oi + 3 * n_p]
    M = f.shape[1]
    spl = np.zeros((B, M, END_CHANNELS))
    splines_grid(x, coef, xf, cf, pc, h, period, tb, env, col, t, n, dt, sub, spl)
    for i in range(B):
        for k in range(M):
            for c in range(3):
                f[i, k, c] += spl[i, k, c]
    if n_ch == 3:
        return f
    f6 = np.empty((B, M, END_CHANNELS))
    for i in range(B):
        for k in range(M):
            for c in range(3):
                f6[i, k, c] = f[i, k, c]
                f6[i, k, 3 + c] = spl[i, k, 3 + c] if two_ends[i] != 0 else f2_ratios[i] * f[i, k, c]
    return f6


@njit(cache=True)
def decide(
    actions: Array, active: NDArray[np.bool_], F: Array, IW: NDArray[np.intp], G: Array, DF: Array,
    DC: NDArray[np.complex128], DI: NDArray[np.intp], z: Array, t: Array, z_new: Array, t_new: Array,
    reward: Array, blown: NDArray[np.bool_], energy: Array, buf: Array, obs: NDArray[np.float32],
) -> None:  # fmt: skip
    """One decision of every rope: ``RopeSwayCore.step``, then ``read`` of the active ropes that did not blow up,
    then the info's numbers. ``F`` and ``IW`` are the workspaces (:data:`F_PARTS`), ``G`` the integrator's tables,
    ``DF``, ``DC``, ``DI`` the disturbances' compiled form (:meth:`CompiledDecision.refresh`), ``buf`` the noise
    buffer. Per-rope state in the workspaces is updated in place; the plant's state and time go to ``z_new``,
    ``t_new``."""
    B, N, n_q, n, n_ch = IW[_B], IW[_N], IW[_NQ], IW[_FRAMES], IW[_NCH]
    P = _part(F, IW, O_P, N_P)
    c_max, k_dec, em1k, a_low, a_high = P[0], P[1], P[2], P[3], P[4]
    alpha, dt, m, h, energy_ref = P[5], P[6], P[7], P[8], P[9]
    rate_scale, floor, ccw, blowup, half_rho = P[10], P[11], P[12], P[13], P[14]
    normalized, decay = IW[_NORMALIZED] == 1, IW[_DECAY] == 1
    lam = _part(F, IW, O_LAM, N)
    U_cmd, prev_action = _part(F, IW, O_UCMD, B), _part(F, IW, O_PREV, B)
    last_U, U_last = _part(F, IW, O_LASTU, B), _part(F, IW, O_ACTU, B)
    D = IW[_D]
    line = _part(F, IW, O_LINE, B * D).reshape((B, D))
    o = IW[O_DELAYS]
    delays = IW[o : o + B]
    for i in range(B):  # the action mapping (DampingMapping), as the numpy path
        a = min(max(actions[i], a_low), a_high)
        if normalized:
            cmd, prev = damping_of(a, c_max, k_dec, em1k), a
        else:
            cmd, prev = a, action_of(a, c_max, k_dec, em1k)
        U_cmd[i] = cmd if active[i] else 0.0
        if active[i]:
            prev_action[i] = prev
    tmp = np.empty(N)
    e_before = np.empty(B)
    if decay:
        for i in range(B):
            e_before[i] = _energy(z[i, 0], z[i, 1], half_rho, lam, tmp)
    delayed = delay_line(line, delays, U_cmd, n)  # with no delay line (D = 0): the commands themselves
    U_k = first_order_lag(U_last, delayed, alpha, 0.0, c_max)
    for i in range(B):
        U_last[i] = U_k[i, n - 1]
    K, S = DI[0], DI[1]
    sub = DF[:S].copy()  # a C array, as the f1 call's below: one compiled _boundary for both
    rot, R = DC[: B * K].reshape((B, K)), DC[B * K : B * K + B * S * K].reshape((B, S, K))
    f = _boundary(t, n, dt, sub, DF, rot, R, DI, n_ch)
    fr = f.reshape((B, n, IW[_SUBSTEPS], 2, f.shape[2]))
    nx = 3 + 4 * n_ch
    g = 0
    Ae = G[g : g + 2 * N].reshape((2, N))
    Aed = G[g + 2 * N : g + 4 * N].reshape((2, N))
    g += 4 * N
    W = G[g : g + nx * 2 * N].reshape((nx, 2 * N))
    g += nx * 2 * N
    Qe, Qed = G[g : g + 2 * N].reshape((N, 2)), G[g + 2 * N : g + 4 * N].reshape((N, 2))
    g += 4 * N
    Wq = G[g : g + 2 * (nx - 2)].reshape((nx - 2, 2))
    g += 2 * (nx - 2)
    QDinvP, beta = G[g : g + 4].reshape((2, 2)), G[g + 4 : g + 4 + N]
    out, bad = gl_periods(Ae, Aed, W, Qe, Qed, Wq, QDinvP, beta, m, h, U_k, fr, z)
    for i in range(B):
        if bad[i] >= 0:  # keep the last finite state
            z_new[i] = z[i]
            t_new[i] = t[i] + dt * (bad[i] + 1)
            last_U[i] = U_k[i, bad[i]]
        else:
            z_new[i] = out[i]
            t_new[i] = t[i] + dt * n
            last_U[i] = U_k[i, n - 1]
        e = _energy(z_new[i, 0], z_new[i, 1], half_rho, lam, tmp)
        energy[i] = e
        blown[i] = bad[i] >= 0 or e > blowup * energy_ref
        U_mean = _pairwise(U_k[i], 0, n) / n
        if blown[i]:
            reward[i] = -blowup - ccw
        elif decay:
            reward[i] = decay_gain(e_before[i], e, floor * energy_ref, rate_scale) - ccw * U_mean / c_max
        else:
            reward[i] = -e / energy_ref - ccw * U_mean / c_max
    count = 0
    for i in range(B):
        if active[i] and not blown[i]:
            count += 1
    rows = np.empty(count, np.intp)
    count = 0
    for i in range(B):
        if active[i] and not blown[i]:
            rows[count] = i
            count += 1
    observe(rows, False, z_new, F, IW, buf, obs)
    # the info's numbers: f1 at the new times (rotations of the times t + 0), mid-rope sway, damper velocity, q
    o = B * K + B * S * K
    once, now = n - n + 1, dt - dt  # not literals: the same compiled _boundary as the call above
    f1 = _boundary(t_new, once, now, np.zeros(1), DF, DC[o : o + B * K].reshape((B, K)),
                   DC[o + B * K : o + 2 * B * K].reshape((B, 1, K)), DI, n_ch)  # fmt: skip
    to_q = _part(F, IW, O_TOQ, N * n_q).reshape((N, n_q))
    phi_mid, phi_d = _part(F, IW, O_PMID, N), _part(F, IW, O_PD, N)
    info = _part(F, IW, O_INFO, B * 7).reshape((B, 7))
    q, q_dot = _part(F, IW, O_Q, B * n_q).reshape((B, n_q)), _part(F, IW, O_QDOT, B * n_q).reshape((B, n_q))
    for i in range(B):
        sm = dv = 0.0
        for k in range(N):
            sm += z_new[i, 0, k] * phi_mid[k]
            dv += z_new[i, 1, k] * phi_d[k]
        for j in range(n_q):
            a0 = a1 = 0.0
            for k in range(N):
                a0 += z_new[i, 0, k] * to_q[k, j]
                a1 += z_new[i, 1, k] * to_q[k, j]
            q[i, j], q_dot[i, j] = a0, a1
        info[i, 0], info[i, 1], info[i, 2] = t_new[i], sm, dv
        info[i, 3], info[i, 4], info[i, 5], info[i, 6] = last_U[i], U_cmd[i], energy[i], f1[i, 0, 0]


def _pack(arrays: list[Any], dtype: Any) -> tuple[Any, list[int]]:
    """``arrays`` laid end to end in one 1-D array of ``dtype``, and each one's offset in it."""
    flat = [np.ascontiguousarray(a, dtype=dtype).reshape(-1) for a in arrays]
    return np.concatenate(flat), [int(o) for o in np.cumsum([0] + [a.size for a in flat[:-1]])]


_NO_SPLINES = (
    np.zeros(0), np.zeros((0, 4)), np.zeros(0, np.intp), np.zeros(0, np.intp), np.zeros(0, np.intp), np.zeros(0),
    np.zeros(0), np.zeros(0, np.intp), np.zeros(0, np.intp), np.zeros(0, np.intp),
)  # fmt: skip
_NOW = np.zeros(1)  # the time offset of info["f1"]


class CompiledDecision:
    """What :func:`decide` reads for ``core`` (whose configuration :func:`supports`), in a few flat arrays: the
    workspaces ``F`` (floats) and ``IW`` (integers), made once, whose per-rope parts the core, its actuator and
    its noise buffer then hold as views (so the numpy path and this one share the state); the integrator's tables
    per channel count; the disturbances' packed form, remade by :meth:`refresh` after a reset. :meth:`step` is
    ``core.step`` (then its ``read``) in one call and keeps the info's numbers (:attr:`info`, :attr:`q`,
    :attr:`q_dot`) for ``core.info`` until the next reset (:attr:`fresh`)."""

    def __init__(self, core: RopeSwayCore) -> None:
        from ropesway_gym.envs.core import BLOWUP_ENERGY, DECAY_FLOOR, FEATURE_BOUND

        c = self.config = core.config
        self.core = core
        plant, act, nb = core.plant, core.actuator, core.noise
        mapping = core.mapping
        B = core.n_envs
        pm = core.plant_model
        N = pm.n_modes
        integ = plant.integrator  # type: ignore[union-attr]
        P = [mapping.c_max, mapping.k, mapping.expm1_k, core.action_low, core.action_high, act.alpha, plant.dt,
             integ.m, integ.h, core.model.energy_ref, core.rate_scale, DECAY_FLOOR, c.ctrl_cost_weight, BLOWUP_ENERGY,
             0.5 * pm.params.rho, core.state_noise.phi_mid, c.max_sway]  # fmt: skip
        assert len(P) == N_P
        identity = core._own is None  # own(eta) = eta (the converged plant)
        to_q = plant._to_q[0]  # type: ignore[union-attr]
        n_q = to_q.shape[1]
        n_s = core.sensors.n_sensors
        state_obs = c.observation == "state"
        bound = core.state_bound if state_obs else np.zeros(2 * n_q)
        values = {
            "P": np.array(P, dtype=float), "lam": plant.lam, "own": np.zeros(0) if identity else core._own,  # type: ignore[union-attr]
            "Phi": core.sensors.Phi, "to_q": to_q, "bound": bound, "phi_mid": core.phi_mid, "phi_d": core.phi_d,
            "U_cmd": core.U_cmd, "prev_action": core.prev_action, "last_U": core.last_U, "act_U": act.U,
            "line": act._line, "level": core.noise_level, "history": core.history, "info": np.zeros((B, len(INFO))),
            "q": np.zeros((B, n_q)), "q_dot": np.zeros((B, n_q)),
        }  # fmt: skip
        #: ``estimate=True``: where the newest readings sit in the observation, and the features' bound.
        self._newest = core.n_features + (c.n_history - 1) * n_s
        self._feature_bound = FEATURE_BOUND * core.feature_unit
        self.F, offsets = _pack([values[name] for name in F_PARTS], float)
        off = dict(zip(F_PARTS, offsets, strict=True))
        header = [c.action_space == "normalized", c.frame_skip, c.substeps, 3, c.reward == "decay_rate",
                  _NOISE[c.noise], state_obs, identity, B, N, n_s, n_q, c.n_history, act.max_delay,
                  core.n_features]  # fmt: skip
        self.IW = np.zeros(_HEADER + 2 * B, np.intp)
        self.IW[: len(header)] = header
        self.IW[O_P : O_P + len(F_PARTS)] = offsets
        self.IW[O_DELAYS], self.IW[O_POS] = _HEADER, _HEADER + B
        self.IW[_HEADER : _HEADER + B] = act.delays
        self.IW[_HEADER + B :] = nb._pos

        def view(name: str, shape: tuple[int, ...]) -> Array:
            o = off[name]
            return self.F[o : o + int(np.prod(shape))].reshape(shape)

        # The per-rope state, from now on held by the core, its actuator and its noise buffer as views.
        core.U_cmd, core.prev_action, core.last_U = view("U_cmd", (B,)), view("prev_action", (B,)), view("last_U", (B,))
        act.U, act._line = view("act_U", (B,)), view("line", (B, act.max_delay))
        core.noise_level, core.history = view("level", (B,)), view("history", core.history.shape)
        act.delays, nb._pos = self.IW[_HEADER : _HEADER + B], self.IW[_HEADER + B :]
        #: The info's numbers of the last compiled step: :data:`INFO` per rope, and ``q``, ``q_dot``.
        self.info, self.q, self.q_dot = view("info", (B, len(INFO))), view("q", (B, n_q)), view("q_dot", (B, n_q))
        #: Whether :attr:`info`, :attr:`q`, :attr:`q_dot` are the current state's (until a reset or a numpy step).
        self.fresh = False
        #: Whether :func:`decide` can step the current disturbances, and whether that is to be found again
        #: (after a reset): :meth:`refresh`.
        self.ready = False
        self.dirty = True
        self._G: dict[int, Array] = {}

    def _tables(self, n_ch: int) -> Array:
        """The integrator's tables for ``n_ch`` channels, packed (``decide`` unpacks them)."""
        if n_ch not in self._G:
            g = self.core.plant.integrator_for(n_ch)  # type: ignore[union-attr]
            self._G[n_ch] = _pack([g._Ae, g._Aed, g._W, g._Qe, g._Qed, g._Wq, g._QDinvP, g.beta], float)[0]
        return self._G[n_ch]

    def refresh(self) -> None:
        """Pack the disturbances (after a reset changed them); :attr:`ready` is whether :func:`decide` can step
        them (no car sines, no disturbance without a compiled form)."""
        self.fresh = self.dirty = False
        plant = self.core.plant
        bank = plant.disturbances  # type: ignore[union-attr]
        self.ready = not (bank._custom or bank._car_sines)
        if not self.ready:
            return
        B = self.core.n_envs
        rows = bank._ends[0]
        sub = plant._sub  # type: ignore[union-attr]
        w, rot, R = rows.rotations(plant.dt, sub)
        _, rot1, R1 = rows.rotations(0.0, _NOW)
        splines = bool(bank._splines)
        x, coef, xf, cf, pc, h, period, tb, env, col = bank._flat_parts() if splines else _NO_SPLINES
        two = np.zeros(B, np.intp)
        two[list(bank._two_ends)] = 1
        n_ch = bank.n_channels
        self.IW[_NCH] = n_ch
        K = rows.a.shape[1]
        self.DF = _pack([sub, rows.a, w, rows.phi, rows.start, rows.duration, bank.f2_ratios, x, coef, h, period],
                        float)[0]  # fmt: skip
        self.DC = _pack([rot, R, rot1, R1], np.complex128)[0]
        head = [K, sub.size, splines, x.size, coef.shape[0], h.size, tb.size]
        self.DI = _pack([head, rows.enveloped, two, xf, cf, pc, tb, env, col], np.intp)[0]
        self.G = self._tables(n_ch)

    def step(self, actions: Array, active: NDArray[np.bool_]) -> tuple[Array, NDArray[np.bool_], Array]:
        """``core.step(actions, active)``: the reward, the blow-up flags and the energy."""
        core = self.core
        plant, nb = core.plant, core.noise
        n = core.n_envs
        if nb.active:  # draws for the decision's readings, ahead (NoiseBuffer.sync puts the generator back)
            if n == 1:
                if nb._pos[0] >= nb.block:
                    nb.fill(0)
            else:
                for i in np.flatnonzero(active & (nb._pos >= nb.block)):
                    nb.fill(int(i))
        z = plant.z
        if not z.flags.c_contiguous:
            z = np.ascontiguousarray(z)
        z_new, t_new = np.empty_like(z), np.empty(n)
        reward, blown, energy = np.empty(n), np.empty(n, bool), np.empty(n)
        decide(
            actions, active, self.F, self.IW, self.G, self.DF, self.DC, self.DI, z, plant.t, z_new, t_new, reward,
            blown, energy, nb._buf, core.obs,
        )  # fmt: skip
        if core.features is not None:  # the observer's features, from the readings just taken
            core.features.decide(active, blown, core.obs, self._newest, self._feature_bound, core.U_cmd)
        plant.z, plant.t = z_new, t_new
        self.fresh = True
        return reward, blown, energy
