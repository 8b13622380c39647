r"""The moving car in the environment: ``n_envs`` ropes of the paper plant, each on its own car trip, stepped
together in one compiled loop.

This is :class:`ropesway_gym.moving.MovingModes` (the Galerkin model with the moving modes
``psi_j(y / l(t)) / sqrt(l(t))`` and the derived terms of :func:`ropesway_gym.model.galerkin_matrices`) in the
form :class:`ropesway_gym.core.RopeSwayCore` steps: each sample the damper coefficient is held, and the
two-stage Gauss-Legendre method of :func:`ropesway_gym.moving.simulate` advances
``M q'' + (C + U C~) q' + (K + U K~) q = F + U F~`` with the matrices at the stage times. Those matrices are
fixed integrals (:class:`ropesway_gym.model.ModeIntegrals`) times scalars of ``(l, l', l'', a)`` and the
mode values at the damper, so a step assembles them from ``O(N^2)`` numbers and solves the ``2 N`` stage
equations: no Python per step.

The building: the machine room moves with the disturbance's first three channels ``(f1, f1', f1'')`` (the roof),
and the car with the building's mode ``sin(pi h / (2 H))`` at its own height ``h = H - l(t)``, differentiated
through ``l(t)`` (:func:`ropesway_gym.moving.building_ends`; ground motion is not modelled here, so the car
scenarios draw wind and harmonic sway, not earthquakes). The car follows a :class:`~ropesway_gym.moving.CarTrip`.

Steps are of fixed length (``dt / substeps``) and do not land on the trip's knots, where the jerk jumps; the
tests measure what that costs against :func:`~ropesway_gym.moving.simulate`, which does land on them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ropesway_gym.disturbances import Disturbance, DisturbanceBank
from ropesway_gym.integrator import GL2_A, GL2_C
from ropesway_gym.model import ModeIntegrals, psi
from ropesway_gym.moving import CarTrip
from ropesway_gym.params import RopeParams

Array = NDArray[np.float64]

#: Scale of ``l'`` in the observation (m/s): high-rise elevators run at up to about 10 m/s.
SPEED_SCALE = 10.0


@njit(cache=True)
def _trip_at(knots: Array, states: Array, jerk: Array, t: float) -> tuple[float, float, float]:
    """``(l, l', l'')`` of a trip at ``t`` (:meth:`CarTrip.state`)."""
    if t <= knots[0]:
        return states[0, 0], 0.0, 0.0
    if t >= knots[7]:
        return states[7, 0], 0.0, 0.0
    k = 0
    while k < 6 and t >= knots[k + 1]:
        k += 1
    s = t - knots[k]
    l, v, a, j = states[k, 0], states[k, 1], states[k, 2], jerk[k]
    return l + v * s + a * s * s / 2 + j * s**3 / 6, v + a * s + j * s * s / 2, a + j * s


@njit(cache=True)
def _kinematics(knots: Array, states: Array, jerk: Array, t: Array, out: Array) -> None:
    """``out[b]`` = ``l, l', l'', l'''`` of rope ``b``'s trip at ``t[b]``."""
    for b in range(t.size):
        l, ld, ldd = _trip_at(knots[b], states[b], jerk[b], t[b])
        out[b, 0], out[b, 1], out[b, 2] = l, ld, ldd
        k = 0
        while k < 6 and t[b] >= knots[b, k + 1]:
            k += 1
        out[b, 3] = jerk[b, k] if knots[b, 0] <= t[b] < knots[b, 7] else 0.0


@njit(cache=True)
def _system(
    l: float, ld: float, ldd: float, roof: Array, U: float, con: Array, Q: Array, R: Array, OD: Array, DD: Array,
    P: Array, OP: Array, M_out: Array, C_out: Array, K_out: Array, F_out: Array,
) -> None:  # fmt: skip
    """``M, C + U C~, K + U K~, F + U F~`` of the moving modes at ``(l, l', l'')`` with the roof motion ``roof``
    (:func:`ropesway_gym.model.galerkin_matrices`, :func:`ropesway_gym.model.forcing`,
    :func:`ropesway_gym.moving.building_ends`), written into the ``*_out`` arrays."""
    rho, c_p, g, m_e, M_cs, l_dp, H, relative = con[0], con[1], con[2], con[3], con[4], con[5], con[6], con[7]
    n = P.size
    a = ldd  # the car's acceleration (CarTrip.kinematics)
    nu = ld / l
    # The car end: the building's mode at the car's height h = H - l.
    x, xd, xdd = roof[0], roof[1], roof[2]
    k = math.pi / (2 * H)
    hd, hdd = -ld, -ldd
    s, c = math.sin(k * (H - l)), math.cos(k * (H - l))
    f2 = s * x
    f2d = k * c * hd * x + s * xd
    f2dd = -k * k * s * hd * hd * x + k * c * hdd * x + 2 * k * c * hd * xd + s * xdd
    D, Dd, Ddd = x - f2, xd - f2d, xdd - f2dd  # line_rates
    slope_t = Dd - nu * D
    slope_tt = Ddd - 2 * nu * Dd - (ldd / l - 2 * nu * nu) * D
    xi_d = (l - l_dp) / l
    sq = math.sqrt(l)
    kT1 = rho / l * (g - a)
    kT2 = (m_e * (g - a) + 0.5 * M_cs * g) / (l * l)
    kQ = rho * ldd / l + c_p * nu  # times (Q - I / 2)
    kN = rho * nu * nu  # times (3/4 I - Q - R)
    ubar_t = f2d + (l_dp / l) * slope_t
    if relative > 0.5:
        ubar_t -= f2d
    fa = -(rho * f2dd + c_p * f2d) + rho * (g - a) * D / l
    fb = -(rho * slope_tt + c_p * slope_t)
    for i in range(n):
        ji = (i + 1) * math.pi
        p_i = math.sqrt(2.0) * math.sin(ji * xi_d)
        F_out[i] = sq * (fa * P[i] + fb * OP[i]) - U * p_i / sq * ubar_t
        for j in range(n):
            jj = (j + 1) * math.pi
            p_j = math.sqrt(2.0) * math.sin(jj * xi_d)
            chi_j = (1.0 - xi_d) * math.sqrt(2.0) * jj * math.cos(jj * xi_d) - 0.5 * p_j
            e = 1.0 if i == j else 0.0
            M_out[i, j] = rho * e
            C_out[i, j] = rho * nu * (2.0 * Q[i, j] - e) + c_p * e + U * p_i * p_j / l
            K_out[i, j] = (
                kT1 * OD[i, j] + kT2 * DD[i, j] + kQ * (Q[i, j] - 0.5 * e) + kN * (0.75 * e - Q[i, j] - R[i, j])
                + U * nu / l * p_i * chi_j
            )  # fmt: skip


@njit(cache=True)
def _run(
    z: Array, t: Array, U: Array, f: Array, dt: float, substeps: int, knots: Array, states: Array, jerk: Array,
    con: Array, Q: Array, R: Array, OD: Array, DD: Array, P: Array, OP: Array, A: Array, A2: Array, c: Array,
    bad: NDArray[np.intp],
) -> None:  # fmt: skip
    """Advance every rope ``b`` over ``U.shape[1]`` samples in place (``z[b] = (q, q')``), roof channels ``f[b]`` at
    the collocation times (sample, substep, stage); ``bad[b]`` the first sample after which the state is not finite
    (-1 if none), where that rope stops."""
    B, K = U.shape
    n = P.size
    h = dt / substeps
    Ms = np.empty((2, n, n))
    Cs = np.empty((2, n, n))
    Ks = np.empty((2, n, n))
    Fs = np.empty((2, n))
    S = np.empty((2 * n, 2 * n))
    r = np.empty(2 * n)
    for b in range(B):
        bad[b] = -1
        q = z[b, 0].copy()
        v = z[b, 1].copy()
        tb = t[b]
        for k in range(K):
            for m in range(substeps):
                t0 = tb + k * dt + m * h
                for i in range(2):
                    l, ld, ldd = _trip_at(knots[b], states[b], jerk[b], t0 + c[i] * h)
                    roof = f[b, (k * substeps + m) * 2 + i]
                    _system(l, ld, ldd, roof, U[b, k], con[b], Q, R, OD, DD, P, OP, Ms[i], Cs[i], Ks[i], Fs[i])
                for i in range(2):  # stage equations in the accelerations (moving._gauss_step)
                    for e in range(n):
                        acc = Fs[i, e]
                        for g in range(n):
                            acc -= Cs[i, e, g] * v[g] + Ks[i, e, g] * (q[g] + h * c[i] * v[g])
                        r[i * n + e] = acc
                    for j in range(2):
                        for e in range(n):
                            for g in range(n):
                                S[i * n + e, j * n + g] = (
                                    (Ms[i, e, g] if i == j else 0.0) + h * A[i, j] * Cs[i, e, g]
                                    + h * h * A2[i, j] * Ks[i, e, g]
                                )  # fmt: skip
                kv = np.linalg.solve(S, r)
                for e in range(n):
                    ka0 = v[e] + h * (A[0, 0] * kv[e] + A[0, 1] * kv[n + e])
                    ka1 = v[e] + h * (A[1, 0] * kv[e] + A[1, 1] * kv[n + e])
                    q[e] += 0.5 * h * (ka0 + ka1)
                    v[e] += 0.5 * h * (kv[e] + kv[n + e])
            finite = True
            for e in range(n):
                if not (math.isfinite(q[e]) and math.isfinite(v[e])):
                    finite = False
            if not finite:
                bad[b] = k
                break
        z[b, 0] = q
        z[b, 1] = v


class TripPlant:
    """``n_envs`` ropes of :class:`~ropesway_gym.moving.MovingModes` (``n_modes`` modes), each with its own car trip,
    time and disturbance: the part of :class:`ropesway_gym.plant.BatchPlant` the env core uses, for a moving car.

    The state ``z[i] = (q, q')`` holds the moving-mode coefficients (shape ``(n_envs, 2, N)``); :attr:`q`,
    :attr:`q_dot` are the same. :meth:`energy` is the Lyapunov function of the Galerkin coordinates at the current
    length, ``V = rho |q'|^2 / 2 + q' K_T q / 2`` with the tension stiffness ``K_T(l, a)`` (eq. lyapunov1-t; at rest
    the static model's ``V``).

    Args:
        params: the rope (its ``l`` the nominal length; each trip sets its own).
        n_modes: Galerkin modes.
        dt: sampling time (s); the damper coefficient is held over each sample.
        substeps: Gauss-Legendre steps per sample.
        n_envs: number of ropes.
    """

    varied = False

    def __init__(self, params: RopeParams, n_modes: int, dt: float, substeps: int = 1, n_envs: int = 1) -> None:
        self.params = params
        self.n_modes = n = int(n_modes)
        self.dt, self.substeps, self.n_envs = float(dt), int(substeps), int(n_envs)
        I = ModeIntegrals.compute(n)
        self._I = (I.om_p_d, I.om2_d_d, I.om_d_d, I.d_d, I.p, I.p - I.x_p)
        p = params
        self._con = np.tile(
            [p.rho, p.c_p, p.g, p.m_e / p.n_ropes, p.M_cs / p.n_ropes, p.l_dp, p.H,
             float(p.damper_velocity == "relative")],
            (self.n_envs, 1),
        )  # fmt: skip
        self.disturbances = DisturbanceBank(self.n_envs, 0.0)
        h = self.dt / self.substeps
        self._sub = (np.arange(self.substeps)[:, None] * h + GL2_C * h).reshape(-1)
        self.t = np.zeros(self.n_envs)
        self.z = np.zeros((self.n_envs, 2, n))
        self.variant = np.zeros(self.n_envs, np.intp)
        self.trips: list[CarTrip] = [CarTrip(p.l, p.l)] * self.n_envs
        self._knots = np.zeros((self.n_envs, 8))
        self._states = np.zeros((self.n_envs, 8, 3))
        self._jerk = np.zeros((self.n_envs, 7))
        for i in range(self.n_envs):
            self._set_trip(i, self.trips[i])
        self._A2 = GL2_A @ GL2_A
        self._kin = np.zeros((self.n_envs, 4))
        self._kin_t: Array | None = None

    def _set_trip(self, i: int, trip: CarTrip) -> None:
        self.trips[i] = trip
        self._knots[i], self._states[i], self._jerk[i] = trip.table()
        self._kin_t = None

    def reset(
        self, i: int, q: ArrayLike, q_dot: ArrayLike, disturbance: Disturbance, trip: CarTrip, t: float = 0.0
    ) -> None:
        """Rope ``i`` to the moving-mode state ``(q, q')`` at time ``t``, with a new disturbance (its first three
        channels move the machine room) and car trip."""
        if trip.l0 > self.params.H or trip.l1 > self.params.H or min(trip.l0, trip.l1) <= self.params.l_dp:
            raise ValueError(
                f"trip={trip!r} is not allowed: its lengths must be in (l_dp, H] = ({self.params.l_dp}, "
                f"{self.params.H}] m"
            )
        n = self.n_modes
        self.z = self.z.copy()
        self.z[i, 0] = np.broadcast_to(np.asarray(q, float), (n,))
        self.z[i, 1] = np.broadcast_to(np.asarray(q_dot, float), (n,))
        self.disturbances.set(i, disturbance)
        self._set_trip(i, trip)
        self.t = self.t.copy()
        self.t[i] = float(t)

    @property
    def q(self) -> Array:
        return self.z[:, 0]

    @property
    def q_dot(self) -> Array:
        return self.z[:, 1]

    def kinematics(self) -> Array:
        """``(l, l', l'', l''')`` of every rope now, shape ``(n_envs, 4)`` (:meth:`CarTrip.state`, batched)."""
        if self._kin_t is not self.t:  # once per new time array (each run and reset makes one)
            self._kin = np.empty((self.n_envs, 4))  # a new array: views handed out stay valid
            _kinematics(self._knots, self._states, self._jerk, self.t, self._kin)
            self._kin_t = self.t
        return self._kin

    def basis(self, xi: ArrayLike) -> Array:
        """The moving modes ``psi_j(xi) / sqrt(l)`` of every rope at span fractions ``xi`` (from the machine room),
        shape ``(n_envs, N, len(xi))``."""
        l = self.kinematics()[:, 0]
        return psi(np.arange(1, self.n_modes + 1), np.atleast_1d(xi))[None] / np.sqrt(l)[:, None, None]

    def sway(self, xi: ArrayLike) -> Array:
        """The Galerkin part of the sway (relative to the line between the ends, as the static sensors read it) at
        span fractions ``xi``, shape ``(n_envs, len(xi))``, m."""
        return np.einsum("bn,bnk->bk", self.q, self.basis(xi))

    def damper_velocity(self) -> Array:
        """The Galerkin part of the rope's velocity at the damper, which moves with the car:
        ``phi_d' q' + phi_d_t' q``, ``phi_d_t = (l' / l) chi(xi_d) / sqrt(l)`` (m/s)."""
        kin = self.kinematics()
        l, ld = kin[:, 0], kin[:, 1]
        xi_d = (l - self.params.l_dp) / l
        j = np.arange(1, self.n_modes + 1)[None, :]
        P = np.sqrt(2.0) * np.sin(j * np.pi * xi_d[:, None])
        chi = (1 - xi_d[:, None]) * np.sqrt(2.0) * j * np.pi * np.cos(j * np.pi * xi_d[:, None]) - 0.5 * P
        sq = np.sqrt(l)[:, None]
        return np.sum(self.q_dot * P / sq + self.q * (ld / l)[:, None] * chi / sq, axis=1)

    def energy(self) -> Array:
        """``V = rho |q'|^2 / 2 + q' K_T(l, a) q / 2`` of each rope, J."""
        p = self.params
        kin = self.kinematics()
        l, a = kin[:, 0], kin[:, 2]
        _, _, OD, DD, _, _ = self._I
        kT1 = p.rho / l * (p.g - a)
        kT2 = (p.m_e / p.n_ropes * (p.g - a) + 0.5 * p.M_cs / p.n_ropes * p.g) / l**2
        q, qd = self.q, self.q_dot
        strain = kT1 * np.einsum("bi,ij,bj->b", q, OD, q) + kT2 * np.einsum("bi,ij,bj->b", q, DD, q)
        return 0.5 * p.rho * np.sum(qd * qd, axis=1) + 0.5 * strain

    def roof(self) -> Array:
        """The machine room's ``f1`` now (n_envs,), m."""
        return self.disturbances.grid(self.t, 1, 0.0, np.zeros(1))[:, 0, 0]

    def run(self, U: Array) -> NDArray[np.intp]:
        """Advance ``K = U.shape[1]`` samples, damper ``U[:, k]`` held over sample k. Returns, per rope, the first
        sample after which its state is not finite (-1 if none): that rope stops there, with that state and the time
        at the end of that sample (as :meth:`ropesway_gym.plant.BatchPlant.run`)."""
        K = U.shape[1]
        f = np.ascontiguousarray(self.disturbances.grid(self.t, K, self.dt, self._sub)[..., :3])
        z = self.z.copy()
        bad = np.empty(self.n_envs, np.intp)
        Q, R, OD, DD, P, OP = self._I
        _run(
            z, self.t, np.ascontiguousarray(U, dtype=float), f, self.dt, self.substeps, self._knots, self._states,
            self._jerk, self._con, Q, R, OD, DD, P, OP, GL2_A, self._A2, GL2_C, bad,
        )  # fmt: skip
        self.z = z
        self.t = self.t + self.dt * np.where(bad < 0, K, bad + 1)
        return bad
