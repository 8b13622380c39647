r"""A Kalman observer of the rope for the semi-active laws: a reduced modal model with the damper's static
correction, and the actuator's known delay and lag. numpy/scipy.

The design model
----------------
The first ``r`` modes of the plant's modal form (:func:`ropesway_gym.physics.statespace.modal_form`, eq. (M)), plus the
static correction of the modes left out, where the damper acts. A point force ``F`` at ``y_d`` deflects the
modes ``j > r`` quasi-statically by ``F beta_j / lam_j``, so the damper point sits at

    w_d = beta_r' eta_r + g F,        g = sum_{j > r} beta_j^2 / lam_j            (m/N),           (S1)

the flexibility of the left-out modes at the damper (about ``l_dp / T(l)`` near the car: 2.30e-4 m/N on the
converged rope, against 2.33e-4 for the string of length ``l_dp``). The retained modes feel the force through
``beta_r``,

    rho eta_r'' + c_p eta_r' + diag(lam_r) eta_r = beta_r F,                                       (S2)

and the damper gives ``F = -U w_d'`` (the car at rest). Eliminating ``F`` from (S1) makes ``w_d`` a first-order
lag of the modes' deflection ``s = beta_r' eta_r`` with time constant ``tau = g U``:

    tau w_d' + w_d = s.                                                                              (S3)

A weak damper (``tau`` small) moves with the rope, a strong one locks the point and the segment between it and
the car acts as a spring ``1 / g``; the optimal passive damper is near ``omega_1 g c = 1`` (``omega_1 g c_opt =
0.99`` on the converged rope). Without (S1) a reduced modal model overstates the damper
(:mod:`ropesway_gym.physics.converged`), and a law that needs the damper's displacement or velocity cannot be written.

For a known damping (S2)-(S3) are linear in ``x = (eta_r, eta_r', w_d)``. Each sample ``dt`` the observer
advances ``x`` by ``expm(A(U) dt)`` for the damping ``U`` the actuator applies over that sample (the commands it
was given, through a copy of the env's delay line and filter, :class:`BatchActuator`). At each decision it advances
each rope's covariance by the period's transition, adds the process noise (white modal accelerations of density
``process_noise``, m^(3/2)/s^2 per sqrt(s)), and corrects the state with the new sensor readings (the newest row of
the sway observation; noise variance ``level^2 / 3`` for uniform noise): a Kalman filter that starts knowing
nothing of the velocities (a covariance ``initial_std^2`` on each modal state).

The disturbance (the machine-room motion) is not measured: for the observer it is process noise.
"""

from __future__ import annotations

import copy
import weakref
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

import ropesway_gym.control.kalman as kalman
from ropesway_gym._checks import is_finite, is_int, require
from ropesway_gym.config import EnvConfig, plant_model
from ropesway_gym.devices.actuator import BatchActuator
from ropesway_gym.physics.statespace import ModalForm, modal_form

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class DamperPointModel:
    """The design model (S1)-(S3) of the module docstring: ``r`` modes and the damper point.

    Attributes:
        lam, beta: the retained modes' stiffnesses (r,) and damper row (r,); ``rho``, ``c_p`` as in the plant.
        g: flexibility of the left-out modes at the damper (S1), m/N.
        sensors: rows (n_s, r) of the retained modes at the sensors, ``w(y_s) = sensors @ eta_r``.
    """

    lam: Array
    beta: Array
    rho: float
    c_p: float
    g: float
    sensors: Array

    @property
    def r(self) -> int:
        return int(self.lam.size)

    def joint(self, U: Array) -> Array:
        """``A(U)`` (B, 2r + 1, 2r + 1) of the state ``(eta_r, eta_r', w_d)`` for dampings ``U`` (B,) > 0:
        (S2) with ``F = (w_d - beta_r' eta_r) / g`` and (S3)."""
        r, b, g, rho = self.r, self.beta, self.g, self.rho
        n = 2 * r + 1
        A0 = np.zeros((n, n))
        A0[:r, r : 2 * r] = np.eye(r)
        A0[r : 2 * r, :r] = -(np.diag(self.lam) + np.outer(b, b) / g) / rho
        A0[r : 2 * r, r : 2 * r] = -self.c_p * np.eye(r) / rho
        A0[r : 2 * r, -1] = b / (g * rho)
        A = np.broadcast_to(A0, (np.size(U), n, n)).copy()
        inv_tau = 1.0 / (g * np.asarray(U, dtype=float).reshape(-1))
        A[:, -1, :r] = inv_tau[:, None] * b
        A[:, -1, -1] = -inv_tau
        return A

    def continuous(self) -> tuple[Array, Array]:
        """``A`` (2r, 2r), ``b`` (2r,) of (S2) with the force ``F`` as input, state ``x = (eta_r, eta_r')``."""
        r = self.r
        A = np.block([[np.zeros((r, r)), np.eye(r)], [-np.diag(self.lam) / self.rho, -self.c_p * np.eye(r) / self.rho]])
        return A, np.concatenate([np.zeros(r), self.beta / self.rho])


def damper_point_model(
    config: EnvConfig, n_retained: int | None = None, modal: ModalForm | None = None
) -> DamperPointModel:
    """The design model of the env of ``config``: its plant's first ``n_retained`` modes (None: 3, or all but one
    of a smaller plant) and (S1)'s ``g`` of the others (at least one is left out)."""
    modal = modal_form(plant_model(config)) if modal is None else modal
    N = modal.n_modes
    require(N >= 2, "n_modes", N, "at least 2 plant modes: one retained, one for the static correction")
    n_retained = min(3, N - 1) if n_retained is None else n_retained
    require(is_int(n_retained, 1) and n_retained < N, "n_retained", n_retained, f"None or an integer in [1, {N - 1}]")
    r = int(n_retained)
    rows = modal.mode_shapes(np.asarray(config.positions, dtype=float)).reshape(len(config.positions), N)
    return DamperPointModel(
        lam=modal.lam[:r].copy(), beta=modal.beta[:r].copy(), rho=modal.rho, c_p=modal.c_p,
        g=float(np.sum(modal.beta[r:] ** 2 / modal.lam[r:])), sensors=rows[:, :r].copy(),
    )  # fmt: skip


def scheduled_models(config: EnvConfig, lengths: Array, n_retained: int | None = None) -> tuple[DamperPointModel, ...]:
    """The design models of a moving car: :func:`damper_point_model` of the static rope at each of ``lengths`` (m),
    its sensors at the same fractions of the span as the env's. The modes' signs are fixed so that ``beta_j
    (-1)^(j-1) > 0`` (the damper near the car), so that modal coordinates at neighbouring lengths describe nearly
    the same shapes (both plants normalise their modes as ``psi_j(y / l) / sqrt(l)``, the moving modes)."""
    xi = np.asarray(config.positions, dtype=float) / config.rope.l
    out = []
    for l in np.asarray(lengths, dtype=float):
        c = config.replace(params=replace(config.rope, l=float(l)), sensor_y=tuple(float(v) for v in xi * l))
        m = damper_point_model(c, n_retained)
        sign = np.where(m.beta * (-1.0) ** np.arange(m.r) < 0, -1.0, 1.0)
        out.append(replace(m, beta=m.beta * sign, sensors=m.sensors * sign))
    return tuple(out)


def noise_variance(config: EnvConfig) -> float:
    """Variance of one sensor reading's noise (m^2): ``level^2 / 3`` uniform, ``level^2`` Gaussian; a floor of
    (0.1 mm)^2 for ``noise="none"`` (the observer still weighs its model against the readings)."""
    level = config.noise_level
    var = {"uniform": level**2 / 3.0, "gaussian": level**2, "none": 0.0}[config.noise]
    return max(var, 1e-8)


class DamperObserver:
    """Kalman estimates of the retained modes and the damper point for a batch of ropes (module docstring), from
    their sway observations and the commands given.

    The state is ``x = (eta_r, eta_r', w_d)`` (2r + 1,), linear for a known damping: ``x' = A(U) x`` with (S1)-(S3)
    (:meth:`DamperPointModel.joint`). Each sample it is advanced by ``expm(A(U) dt)`` for the damping the actuator
    applies then (to the nearest of ``GRID_PER_DECADE`` points a decade); each decision its covariance is advanced
    likewise and corrected with the new readings.

    Args:
        config: the env's configuration (sway observation required).
        n_envs: ropes in the batch.
        n_retained: modes of the design model.
        process_noise: standard deviation density of the modal accelerations the filter assumes.
        initial_std: standard deviation of each modal state at the start (m^(3/2) and m^(3/2)/s).
        model: the design model, if already made.
        schedule: a moving car: ``(lengths, models)``, the design models at those rope lengths
            (:func:`scheduled_models`); each rope uses the one nearest its length, set by :meth:`select` (a
            frozen-time, gain-scheduled observer: the state is kept across a switch, the moving-mode terms are left
            out).
    """

    def __init__(
        self,
        config: EnvConfig,
        n_envs: int,
        n_retained: int | None = None,
        process_noise: float = 1e-3,
        initial_std: float = 30.0,
        model: DamperPointModel | None = None,
        schedule: tuple[Array, tuple[DamperPointModel, ...]] | None = None,
    ) -> None:
        require(config.observation == "sway", "observation", config.observation, "'sway' for the observer")
        for name, value in (("process_noise", process_noise), ("initial_std", initial_std)):
            require(is_finite(value) and value > 0, name, value, "a finite number > 0")
        self.config = c = config
        if schedule is None:
            self.m = m = damper_point_model(c, n_retained) if model is None else model
            self.lengths = np.array([c.rope.l])
            self.models: tuple[DamperPointModel, ...] = (m,)
        else:
            self.lengths, self.models = np.asarray(schedule[0], dtype=float), tuple(schedule[1])
            self.m = m = self.models[0]
        self.n_envs = B = int(n_envs)
        n = 2 * m.r + 1
        #: Each rope's design model (an index into :attr:`models`).
        self.k = np.zeros(B, np.intp)
        ms = self.models
        self._Qd = np.stack([_process_covariance(mk, c.decision_period, process_noise) for mk in ms])
        self._C = np.stack([np.hstack([mk.sensors, np.zeros((mk.sensors.shape[0], mk.r + 1))]) for mk in ms])
        self.R = noise_variance(c) * np.eye(self._C.shape[1])
        self._P0 = np.stack(
            [
                np.diag(np.concatenate([np.full(2 * mk.r, initial_std**2), [(initial_std * mk.beta[0]) ** 2]]))
                for mk in ms
            ]
        )
        self._beta = np.stack([mk.beta for mk in ms])
        self._g = np.array([mk.g for mk in ms])
        self.actuator = BatchActuator(c.c_max, c.dt, c.delay_steps, c.cutoff_hz, B)
        self.x = np.zeros((B, n))
        self.P = np.broadcast_to(self._P0[0], (B, n, n)).copy()
        self.U = np.zeros(B)  # damping over the last sample
        self.last_cmd = np.zeros(B)  # the commands of the decision under way
        self._tables = np.stack([transition_table(mk, c.dt, c.c_max) for mk in ms])  # expm(A(U) dt) on the grid of U

    def select(self, l: Array) -> None:
        """Each rope's design model: the one made at the length nearest ``l`` (B,) m (in ratio)."""
        if len(self.models) > 1:
            self.k = np.argmin(np.abs(np.log(np.asarray(l, dtype=float)[:, None] / self.lengths[None, :])), axis=1)

    @property
    def g(self) -> Array:
        """Each rope's model's flexibility at the damper (S1), m/N (B,)."""
        return self._g[self.k]

    # ------------------------------------------------------------------ the estimates
    @property
    def s(self) -> Array:
        """The retained modes' deflection at the damper, ``beta_r' eta_r`` (m)."""
        return np.einsum("bi,bi->b", self.x[:, : self.m.r], self._beta[self.k])

    @property
    def w_d(self) -> Array:
        """The damper point's displacement (m)."""
        return self.x[:, -1]

    @property
    def v_d(self) -> Array:
        """The damper point's velocity (m/s): ``(s - w_d) / (g U)`` by (S3)."""
        return (self.s - self.w_d) / (self.g * np.maximum(self.U, U_FLOOR))

    # ------------------------------------------------------------------ updates
    def reset(self, rows: NDArray[np.bool_], readings: Array) -> None:
        """Start ropes ``rows`` (B,) afresh: at rest with covariance ``P0``, corrected by their first readings
        (B, n_s); the damper off and its delay line empty."""
        if not rows.any():
            return
        idx = np.flatnonzero(rows)
        for a in (self.x, self.U, self.last_cmd):
            a[idx] = 0
        self.P[idx] = self._P0[self.k[idx]]
        self.actuator.reset(idx)
        self.correct(readings, idx)
        self.x[idx, -1] = self.s[idx]  # the damper off: the point moves with the rope

    def advance(self, U_cmd: Array) -> None:
        """One decision period with the commands ``U_cmd`` (B,) (N s/m) given at its start: the actuator and the
        state sample by sample, then the covariance with the period's process noise."""
        self.last_cmd = np.asarray(U_cmd, dtype=float).copy()
        U = self.actuator.run(self.last_cmd, self.config.frame_skip)
        Phi = None
        for j in range(U.shape[1]):
            E = self._sample(U[:, j])
            Phi = E if Phi is None else E @ Phi
        if Phi is not None:
            self.P = Phi @ self.P @ np.swapaxes(Phi, 1, 2) + self._Qd[self.k]
            self.P = 0.5 * (self.P + np.swapaxes(self.P, 1, 2))

    def _sample(self, U: Array) -> Array:
        k = np.rint(np.log10(np.maximum(U, U_FLOOR) / U_FLOOR) * GRID_PER_DECADE).astype(np.int64)
        self.U = U_FLOOR * 10.0 ** (k / GRID_PER_DECADE)  # the damping the model assumes
        E = self._tables[self.k, np.minimum(k, self._tables.shape[1] - 1)]  # expm(A(U) dt), (B, n, n)
        self.x = np.einsum("bij,bj->bi", E, self.x)
        return E

    def correct(self, readings: Array, idx: NDArray[np.intp] | None = None) -> None:
        """The Kalman correction of ropes ``idx`` (all if None) with their newest sensor readings (B, n_s)."""
        idx = np.arange(self.n_envs) if idx is None else idx
        P, C = self.P[idx], self._C[self.k[idx]]  # (b, n, n), (b, n_s, n)
        S = C @ P @ np.swapaxes(C, 1, 2) + self.R  # (b, n_s, n_s)
        L = np.swapaxes(np.linalg.solve(S, C @ P), 1, 2)  # P C' S^-1, (b, n, n_s)
        innov = readings[idx] - np.einsum("bsn,bn->bs", C, self.x[idx])
        x = self.x.copy()
        x[idx] += np.einsum("bij,bj->bi", L, innov)
        self.x = x
        P = P - L @ C @ P
        self.P = self.P.copy()
        self.P[idx] = 0.5 * (P + np.swapaxes(P, 1, 2))

    def predicted(self, samples: int) -> DamperObserver:
        """A copy advanced ``samples`` samples with the commands already in the delay line (then the decision's
        command), for a law to act on the state its command will meet; its covariance is not advanced."""
        ahead = copy.copy(self)
        ahead.actuator = copy.deepcopy(self.actuator)
        for _ in range(samples):
            ahead._sample(ahead.actuator.step(self.last_cmd))
        return ahead


#: The least damping the observer models (N s/m): below it the damper point follows the rope within
#: ``g U_FLOOR`` (0.2 ms on the converged rope), and (S3) stays finite.
U_FLOOR = 1.0
#: The observer takes the applied damping to the nearest point of a logarithmic grid from ``U_FLOOR``, this many
#: per decade (0.58% apart: a model error far below the rest), so each sample's ``expm`` is looked up in a table
#: made once (:func:`transition_table`); an ``expm`` per sample made an episode 50 times slower. Measured on
#: decay_1m, seeds 0-2: zeta_eq of the clipped LQR and negative stiffness change by 3e-4 of their value.
GRID_PER_DECADE = 400


_TABLES: weakref.WeakKeyDictionary[DamperPointModel, dict[tuple[float, float], Array]] = weakref.WeakKeyDictionary()


def transition_table(m: DamperPointModel, dt: float, c_max: float) -> Array:
    """``expm(A(U) dt)`` (K, 2r + 1, 2r + 1) for ``U = U_FLOOR 10^(k / GRID_PER_DECADE)``, k = 0 .. K - 1 up to
    ``c_max``: one batched ``expm``, made once per model and period and kept while the model lives."""
    tables = _TABLES.setdefault(m, {})
    key = (float(dt), float(c_max))
    if key not in tables:
        K = int(np.ceil(np.log10(max(c_max, U_FLOOR) / U_FLOOR) * GRID_PER_DECADE)) + 1
        U = U_FLOOR * 10.0 ** (np.arange(K) / GRID_PER_DECADE)
        import scipy.linalg

        tables[key] = scipy.linalg.expm(m.joint(U) * dt)
    return tables[key]


def _process_covariance(m: DamperPointModel, h: float, q: float) -> Array:
    """Covariance over one decision period ``h`` of white modal accelerations of density ``q^2`` (Van Loan, on the
    damper-free modal model), padded with zero for ``w_d`` (driven by the modes through (S3))."""
    A, _ = m.continuous()
    r, n = m.r, 2 * m.r
    G = np.zeros((n, n))
    G[r:, r:] = q**2 * np.eye(r)
    import scipy.linalg

    E = scipy.linalg.expm(np.block([[-A, G], [np.zeros((n, n)), A.T]]) * h)
    Q = np.zeros((n + 1, n + 1))
    Q[:n, :n] = E[n:, n:].T @ E[:n, n:]
    return 0.5 * (Q + Q.T)


# ---------------------------------------------------------------------------------------------- as an observation
#: What :class:`ObserverFeatures` gives, in this order (``EnvConfig(estimate=True)`` puts them first in the
#: observation).
FEATURES = ("w_d", "v_d", "s", "a_1", "a_1_dot")
#: ``estimate_scale="amplitude"``: the first mode's amplitude (m of mid-rope sway) below which the features are
#: divided by this instead, about the sensors' noise (0.01 m) a tenth.
AMPLITUDE_FLOOR = 1.0e-3


def n_features(config: EnvConfig) -> int:
    """How many observer features start the observation of ``config``: :data:`FEATURES`, and ``log10(A /
    max_sway)`` with ``estimate_scale="amplitude"``; 0 without ``estimate``."""
    return (len(FEATURES) + (config.estimate_scale == "amplitude")) if config.estimate else 0


class ObserverFeatures:
    """The observer laws' estimates as observation features (``EnvConfig(estimate=True)``): a
    :class:`DamperObserver` of the env's ropes, corrected with the readings the observation holds and advanced with
    the commands the env applies, exactly as :class:`ropesway_gym.control.policies.ObserverPolicy` runs it, and
    predicted
    over the actuator's delay (the state a command given now meets).

    The features, :data:`FEATURES`, are in metres of first-mode sway at mid-rope so that they share the sensors'
    scale: the damper point's displacement ``w_d``, velocity ``v_d / omega_1`` and the retained modes' deflection
    there ``s`` (S1)-(S3), each over ``d_1 = |beta_1 / phi_1(l/2)|`` (the damper point's deflection per metre of
    first-mode sway at mid-rope); and the first mode's sway at mid-rope ``a_1 = phi_1(l/2) eta_1`` and its velocity
    over ``omega_1``. With the nominal rope's model, noise level and delay (as the observer laws), whatever an
    episode draws.
    """

    def __init__(self, config: EnvConfig, n_envs: int) -> None:
        c = config
        require(not c.scenario_spec.moving, "scenario", c.scenario_spec.name, "a scenario without a moving car")
        modal = modal_form(plant_model(c))
        self.model = m = damper_point_model(c, None, modal)
        self.observer = DamperObserver(c, n_envs, model=m)
        self.lead = c.delay_steps
        self.n_envs = int(n_envs)
        phi_mid = float(np.ravel(modal.mode_shapes(np.array([0.5 * c.rope.l])))[0])
        w_1 = float(np.sqrt(m.lam[0] / m.rho))
        d_1 = abs(float(m.beta[0]) / phi_mid)
        #: Each feature's divisor of the observer's quantity.
        self.scale = np.array([d_1, d_1 * w_1, d_1, 1.0 / phi_mid, w_1 / phi_mid])
        self.amplitude = c.estimate_scale == "amplitude"
        self.max_sway = float(c.max_sway)
        #: Whether the observer is stepped by the compiled loops of :mod:`ropesway_gym.control.kalman` (also inside
        #: the env's compiled decision); with ``residual=True`` by :class:`DamperObserver`'s numpy methods, so that
        #: the zero residual is the negative-stiffness law's own trajectory bit for bit.
        self.compiled = not c.residual
        self.frame_skip = int(c.frame_skip)
        o = self.observer
        #: What the compiled loops read: the model's tables, its matrices and :data:`kalman.CONSTANTS`.
        self.tables = np.ascontiguousarray(o._tables[0])
        self.Qd, self.C = np.ascontiguousarray(o._Qd[0]), np.ascontiguousarray(o._C[0])
        self.R, self.beta = np.ascontiguousarray(o.R), np.ascontiguousarray(o._beta[0])
        act = o.actuator
        self.constants = np.array([act.alpha, act.c_max, U_FLOOR, GRID_PER_DECADE, float(o._g[0]), self.max_sway,
                                   AMPLITUDE_FLOOR, float(self.amplitude), float(self.lead)])  # fmt: skip

    def reset(self, idx: NDArray[np.intp], readings: Array) -> None:
        """Start ropes ``idx`` afresh with their first readings (len(idx), n_s)."""
        o = self.observer
        if not self.compiled:
            rows = np.zeros(self.n_envs, bool)
            rows[idx] = True
            full = np.zeros((self.n_envs, readings.shape[1]))
            full[idx] = readings
            o.reset(rows, full)
            return
        idx = np.asarray(idx, dtype=np.intp)
        for a in (o.x, o.U, o.last_cmd):  # as DamperObserver.reset, in place
            a[idx] = 0
        o.P[idx] = o._P0[0]
        o.actuator.reset(idx)
        self.correct(idx, readings)
        o.x[idx, -1] = o.s[idx]  # the damper off: the point moves with the rope

    def advance(self, U_cmd: Array) -> None:
        """One decision with the commands ``U_cmd`` (n_envs,) N s/m the env applies."""
        o = self.observer
        if not self.compiled:
            o.advance(U_cmd)
            return
        act = o.actuator
        cmd = np.ascontiguousarray(U_cmd, dtype=float)
        kalman.advance(o.x, o.P, o.U, o.last_cmd, act.U, act._line, act.delays, cmd, self.frame_skip,
                       self.tables, self.Qd, self.constants)  # fmt: skip

    def correct(self, idx: NDArray[np.intp], readings: Array) -> None:
        """Correct ropes ``idx`` with their new readings (len(idx), n_s)."""
        o = self.observer
        if not self.compiled:
            full = np.zeros((self.n_envs, readings.shape[1]))
            full[idx] = readings
            o.correct(full, idx)
            return
        y = np.ascontiguousarray(readings, dtype=float)
        kalman.correct(np.asarray(idx, dtype=np.intp), y, o.x, o.P, self.C, self.R)

    def decide(self, active: NDArray[np.bool_], blown: NDArray[np.bool_], obs: NDArray[np.float32], col: int,
               bound: float, U_cmd: Array) -> None:  # fmt: skip
        """The env's compiled decision's observer part (:func:`ropesway_gym.control.kalman.decide`): advance every
        rope with ``U_cmd``, correct the ropes read (active, not blown up) with the readings at ``obs[:, col:]``
        and put their features, clipped to ``+-bound``, in front of their observation."""
        o, act = self.observer, self.observer.actuator
        kalman.decide(active, blown, obs, col, self.C.shape[0], bound, o.x, o.P, o.U, o.last_cmd, act.U, act._line,
                      act.delays, U_cmd, self.frame_skip, self.tables, self.Qd, self.C, self.R, self.beta,
                      self.scale, self.constants)  # fmt: skip

    def negative_stiffness(self, c_max: float) -> Array:
        """The clipped negative-stiffness law's command (n_envs,) on the estimates predicted over the delay, as
        :class:`ropesway_gym.control.policies.NegativeStiffnessPolicy` gives it with its defaults
        (``residual=True``)."""
        from ropesway_gym.control.laws import negative_stiffness

        return negative_stiffness(self.observer.predicted(self.lead) if self.lead > 0 else self.observer, c_max)

    def values(self, idx: NDArray[np.intp]) -> Array:
        """The features (len(idx), :func:`n_features`) of ropes ``idx``, predicted ``delay_steps`` samples ahead:
        in metres, or with ``estimate_scale="amplitude"`` over the first mode's amplitude, then its ``log10(A /
        max_sway)``."""
        if self.compiled:
            o, act = self.observer, self.observer.actuator
            idx = np.asarray(idx, dtype=np.intp)
            out = np.empty((idx.size, len(FEATURES) + self.amplitude))
            kalman.values(idx, o.x, o.U, o.last_cmd, act.U, act._line, act.delays, self.tables, self.beta,
                          self.scale, self.constants, out)  # fmt: skip
            return out
        est = self.observer.predicted(self.lead) if self.lead > 0 else self.observer
        r = est.m.r
        raw = np.stack([est.w_d, est.v_d, est.s, est.x[:, 0], est.x[:, r]], axis=1)[idx]
        f = raw / self.scale
        if not self.amplitude:
            return f
        A = np.maximum(np.hypot(f[:, 3], f[:, 4]), AMPLITUDE_FLOOR)
        return np.concatenate([f / A[:, None], np.log10(A / self.max_sway)[:, None]], axis=1)


#: Names this module held before the laws moved to :mod:`ropesway_gym.control.laws`; they still import from here.
_IN_LAWS = ("NS_K_RATIO", "NS_C", "clip_force", "negative_stiffness", "lqr_gain")


def __getattr__(name: str) -> object:
    if name in _IN_LAWS:
        from ropesway_gym.control import laws

        return getattr(laws, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
