"""Reference policies behind Stable-Baselines3's ``predict``: the paper's two Lyapunov controllers, passive
baselines, the semi-active laws on the Kalman observer of :mod:`ropesway_gym.control.observer` (clipped-optimal LQR,
bang-bang, clipped negative stiffness), and :data:`REFERENCES`, the one registry the scripts build them from.

Every policy is built from the environment's configuration, an :class:`~ropesway_gym.config.EnvConfig` (or, for
convenience, any env, vector env or wrapper whose ``.unwrapped`` has ``.config``), and works on what the agent
gets, the observation, through the same action mapping, noise, delay and filter. It reads only the
configuration: the rope (``config.rope``), the action mapping (``c_max``, ``action_decades``, ``action_space``),
the sensor positions, ``n_history``, the decision period, the observation mode and ``n_modes``. Each ``predict``
takes one observation or a batch of them (as a ``VecEnv`` gives), so
``stable_baselines3.common.evaluation.evaluate_policy(policy, env)`` works for all of them.

The Lyapunov policies are designed on ``design_modes`` modes (1, as in the paper). From the sway
observation they estimate ``q`` by least-squares inversion of ``w(y_s) = sum_j q_j phi_j(y_s)`` at the
sensors and ``q_dot`` by differentiating a quadratic fitted to the last ``fit_window`` estimates, taken
one decision period apart (the paper's Remark 2: algebraic inversion and numerical differentiation).
With ``observation="state"`` they read the noisy ``q, q_dot`` directly.

>>> from ropesway_gym.config import EnvConfig
>>> policy = make_reference("constant", EnvConfig(), damping=2e4)
>>> round(float(policy.mapping.to_damping(policy.predict(np.zeros(25))[0][0])))
20000
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ropesway_gym.config import EnvConfig
from ropesway_gym.control.laws import NS_C, NS_K_RATIO, clip_force, lqr_gain, negative_stiffness
from ropesway_gym.control.observer import DamperObserver, damper_point_model, n_features, scheduled_models
from ropesway_gym.devices.actuator import DampingMapping
from ropesway_gym.physics.model import RopeModel, psi
from ropesway_gym.physics.moving_plant import SPEED_SCALE, damper_modes

Array = NDArray[np.float64]
#: SB3's recurrent state: whatever a policy with memory keeps between calls (None for the laws here).
State = Any


def as_config(source: Any) -> EnvConfig:
    """``source`` if it is an :class:`EnvConfig`, else ``source.unwrapped.config`` (an env, a vector env or a
    wrapper of one); anything else raises ``ValueError``."""
    if isinstance(source, EnvConfig):
        return source
    config = getattr(getattr(source, "unwrapped", None), "config", None)
    if not isinstance(config, EnvConfig):
        raise ValueError(
            f"config={source!r} is not allowed: config must be an EnvConfig, or an env (RopeSwayEnv, "
            "RopeSwayVectorEnv or a wrapper of one) whose .unwrapped has .config"
        )
    return config


class ReferencePolicy:
    """Base class: SB3-style ``predict`` over the control law :meth:`damping_batch`, in N s/m.

    A law with memory overrides :meth:`control` instead: it receives SB3's ``state`` and ``episode_start`` with
    each batch and returns the next state, which ``predict`` hands back (``evaluate_policy`` and
    :func:`ropesway_gym.evaluation.episodes.rollout` pass it in again on the next step).
    """

    def __init__(self, config: Any) -> None:
        #: The environment's configuration, all a policy reads.
        self.config: EnvConfig = as_config(config)
        self.mapping = DampingMapping(self.config.c_max, self.config.action_decades)
        self.physical = self.config.action_space == "physical"

    def damping(self, obs: Array) -> Any:
        """Damping coefficient (N s/m) commanded for one observation (a float), or for each row of a batch of
        observations (an array)."""
        batch = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        U = self.damping_batch(batch)
        return float(U[0]) if np.ndim(obs) == 1 else U

    def damping_batch(self, obs: Array) -> Array:
        """The control law on a batch of observations (B, obs_dim) -> (B,), in N s/m."""
        raise NotImplementedError

    def control(self, obs: Array, state: State, episode_start: NDArray[np.bool_]) -> tuple[Array, State]:
        """The hook for a law with memory: damping (B,) in N s/m for a batch of observations (B, obs_dim), and the
        state to keep. ``episode_start`` (B,) is True where the observation is the first of an episode (forget
        what was kept for that row); ``state`` is what the previous call returned (None on the first call).

        The default is the memoryless :meth:`damping_batch`, with ``state`` passed through unchanged."""
        return self.damping_batch(obs), state

    def predict(
        self,
        observation: NDArray[Any],
        state: State = None,
        episode_start: NDArray[Any] | None = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], State]:
        """SB3's ``predict``: the action for one observation (obs_dim,) or a batch (B, obs_dim), and the state.
        ``episode_start`` None means no row starts an episode."""
        obs = np.asarray(observation, dtype=np.float64)
        batch = obs.reshape(-1, obs.shape[-1])
        starts = np.zeros(len(batch), bool) if episode_start is None else np.asarray(episode_start, bool)
        U, state = self.control(batch, state, starts.reshape(len(batch)))
        a = self.action(U).reshape(-1, 1)
        return (a if obs.ndim > 1 else a[0]), state

    def action(self, U: Array) -> NDArray[np.float32]:
        """The env's actions (float32) for the dampings ``U`` (N s/m): ``U`` itself clipped to ``[0, c_max]`` for
        the physical action space, else the normalised action."""
        a64 = np.clip(U, 0.0, self.mapping.c_max) if self.physical else self.mapping.to_action(U)
        return a64.astype(np.float32)


class ZeroPolicy(ReferencePolicy):
    """Damper off, ``U = 0``: the uncontrolled rope."""

    def damping_batch(self, obs: Array) -> Array:
        return np.zeros(len(obs))


class ConstantDampingPolicy(ReferencePolicy):
    """A passive damper, ``U = damping`` (N s/m) at all times."""

    def __init__(self, config: Any, damping: float = 1.0e4) -> None:
        super().__init__(config)
        if not (np.isfinite(damping) and 0 <= damping <= self.mapping.c_max):
            raise ValueError(
                f"damping={damping!r} is not allowed: damping must be in [0, c_max] = [0, {self.mapping.c_max}] N s/m"
            )
        self.U = float(damping)

    def damping_batch(self, obs: Array) -> Array:
        return np.full(len(obs), self.U)


class _ModalEstimator(ReferencePolicy):
    """Estimates the design modes' ``q, q_dot`` from an observation (module docstring)."""

    def __init__(
        self, config: Any, design_modes: int = 1, fit_window: int | None = None, follow_car: bool = True
    ) -> None:
        super().__init__(config)
        c = self.config
        self.design = RopeModel(c.rope, design_modes)
        self.C_tilde = self.design.C_tilde
        self.n_d = design_modes
        #: A moving car: the design model follows the length ``l(t)`` read from the observation (``follow_car``;
        #: False keeps the static model of the nominal rope, the ablation that shows what following is worth).
        self.moving = c.scenario_spec.moving and bool(follow_car)
        if c.observation == "sway":
            n_s = len(c.positions)
            if n_s < design_modes:
                raise ValueError(
                    f"design_modes={design_modes} is not allowed: it needs at least as many sensors ({n_s} here)"
                )
            self.n_s = n_s
            self.inv = np.linalg.pinv(self.design.mode_shapes(np.asarray(c.positions, dtype=float)))  # (n_d, n_s)
            # Moving car: the sensors sit at fixed fractions xi_s of the span, where the moving modes are
            # psi_j(xi_s) / sqrt(l), so the inversion is this fixed one times sqrt(l).
            xi_s = np.asarray(c.positions, dtype=float) / c.rope.l
            self.inv_xi = np.linalg.pinv(psi(np.arange(1, design_modes + 1), xi_s).T)  # (n_d, n_s)
            n = c.n_history if fit_window is None else fit_window
            if not (isinstance(n, int) and 3 <= n <= c.n_history):
                raise ValueError(
                    f"fit_window={n!r} is not allowed: fit_window must be an integer in [3, n_history = {c.n_history}]"
                )
            tau = (np.arange(n) - (n - 1)) * c.decision_period  # newest sample at tau = 0
            V = np.vander(tau, 3, increasing=True)
            self.d_weights = np.linalg.pinv(V)[1]  # slope at tau = 0 of the least-squares quadratic
            self.fit_window = n

    def estimate(self, obs: Array) -> tuple[Array, Array]:
        """``(q, q_dot)`` of the design modes from one observation (each (n_d,)) or a batch (each (B, n_d))."""
        o = np.atleast_2d(obs)
        c = self.config
        if c.observation == "state":
            n = c.n_modes
            q, q_dot = o[:, : self.n_d], o[:, n : n + self.n_d]
        else:
            h0 = n_features(c)  # the sensor history after the observer's estimates
            w = o[:, h0 : h0 + c.n_history * self.n_s].reshape(len(o), c.n_history, self.n_s)
            if self.moving:  # the history's lengths differ by at most l' times its span: taken as today's
                q_hist = (w @ self.inv_xi.T) * np.sqrt(self.length(o))[:, None, None]
            else:
                q_hist = w @ self.inv.T  # (B, n_history, n_d)
            q = q_hist[:, -1]
            q_dot = np.einsum("k,bkd->bd", self.d_weights, q_hist[:, -self.fit_window :])
        return (q[0], q_dot[0]) if np.ndim(obs) == 1 else (q, q_dot)

    def length(self, obs: Array) -> Array:
        """The rope length ``l`` (m) of each row of a moving-car observation batch (its entry ``l / H``)."""
        return obs[:, -3] * self.config.rope.H

    def power(self, q_dot: Array, q: Array | None = None, obs: Array | None = None) -> Array:
        """``s = q_dot' C~ q_dot`` for each row of ``q_dot`` (B, n_d): the damper's velocity squared, the rate at which
        ``U`` takes the energy ``V``. With a moving car (``q`` and ``obs`` given) the damper's velocity is that of
        the moving modes, ``phi_d' q_dot + phi_d_t' q``, so ``s = q_dot' (C~ q_dot + K~ q)`` with ``C~``, ``K~`` of
        :func:`ropesway_gym.physics.model.galerkin_matrices` at the observed ``l``, ``l'``."""
        if not self.moving:
            return np.einsum("bi,ij,bj->b", q_dot, self.C_tilde, q_dot)
        assert q is not None and obs is not None
        phi_d, phi_d_t = damper_modes(self.length(obs), obs[:, -2] * SPEED_SCALE, self.config.rope.l_dp, self.n_d)
        v_d = np.sum(q_dot * phi_d, axis=1)
        return v_d * (v_d + np.sum(q * phi_d_t, axis=1))


def _saturate(u_max: float, s: Array) -> Array:
    return u_max * s / np.sqrt(1.0 + s * s)


class LyapunovPolicy(_ModalEstimator):
    """Theorem 1, eq. (control_1_t): ``U = u_max s / sqrt(1 + s^2)``, ``s = q_dot' C~ q_dot``.

    ``u_max`` is a gain of the law (the paper's 1e9 N s/m, test 1), not the damper's limit ``c_max``. With a moving
    car (``scenario="car_trip"``) the design model follows the observed ``l(t)`` (:meth:`power`), or, with
    ``follow_car=False``, stays the nominal rope's.
    """

    def __init__(
        self,
        config: Any,
        u_max: float = 1.0e9,
        design_modes: int = 1,
        fit_window: int | None = None,
        follow_car: bool = True,
    ) -> None:
        super().__init__(config, design_modes, fit_window, follow_car)
        self.u_max = float(u_max)

    def damping_batch(self, obs: Array) -> Array:
        q, q_dot = self.estimate(obs)
        return _saturate(self.u_max, self.power(q_dot, q, obs))


class LyapunovReconstructionPolicy(_ModalEstimator):
    """Theorem 2, eq. (control_2_t): ``U = u_nom + v_1 + v_2`` by Lyapunov reconstruction.

    With ``s = q_dot' C~ q_dot``: ``u_nom = u_max_p s / sqrt(1 + s^2)``,
    ``v_i = v_imax T_i s / sqrt(1 + T_i^2 s^2)``, ``T_1 = |q_dot| F~_max (u_max_p + v_1max)``,
    ``T_2 = |q_dot| (F_max + v_2max F~_max)``. Defaults are the paper's test-2 gains.
    """

    def __init__(
        self,
        config: Any,
        u_max_p: float = 1.0e9,
        v1_max: float = 1.0e5,
        v2_max: float = 1.0e5,
        F_max: float = 1.0,
        F_tilde_max: float = 1.0,
        design_modes: int = 1,
        fit_window: int | None = None,
        follow_car: bool = True,
    ) -> None:
        super().__init__(config, design_modes, fit_window, follow_car)
        self.u_max_p, self.v1_max, self.v2_max = float(u_max_p), float(v1_max), float(v2_max)
        self.F_max, self.F_tilde_max = float(F_max), float(F_tilde_max)

    def damping_batch(self, obs: Array) -> Array:
        q, q_dot = self.estimate(obs)
        s = self.power(q_dot, q, obs)
        speed = np.linalg.norm(q_dot, axis=1)
        T1 = speed * self.F_tilde_max * (self.u_max_p + self.v1_max)
        T2 = speed * (self.F_max + self.v2_max * self.F_tilde_max)
        return _saturate(self.u_max_p, s) + self.v1_max * _saturate(1.0, T1 * s) + self.v2_max * _saturate(1.0, T2 * s)


class ObserverPolicy(ReferencePolicy):
    """Base of the semi-active laws on the estimated state: a :class:`ropesway_gym.control.observer.DamperObserver` per
    batch, kept as SB3's recurrent ``state``, advanced with the commands given and corrected with each new sensor
    row; the law (:meth:`law`) acts on the state predicted ``lead`` samples ahead (None: the actuator's delay, so
    the command meets the state it was computed for).

    With a moving car the observer and the law are gain-scheduled: design models at :data:`SCHEDULE_LENGTHS`
    (:func:`ropesway_gym.control.observer.scheduled_models`), each rope on the one nearest its observed length; with
    ``follow_car=False`` the nominal rope's model throughout (the ablation).

    A caller that hands no ``state`` back (``a, _ = policy.predict(obs)`` in a loop, as for an MLP agent) gets the
    observer the policy kept from its previous call, not a new one each decision: pass ``episode_start=True`` on an
    episode's first observation, or call :meth:`reset`, to start it anew. A call with no state and every row
    starting an episode starts a new observer, as the first call of a rollout does."""

    def __init__(
        self,
        config: Any,
        n_retained: int | None = None,
        process_noise: float = 1e-3,
        lead: int | None = None,
        follow_car: bool = True,
    ) -> None:
        super().__init__(config)
        c = self.config
        if c.observation != "sway":
            raise ValueError(f"observation={c.observation!r} is not allowed: this law needs observation='sway'")
        self.moving = c.scenario_spec.moving
        self.design = damper_point_model(c, n_retained)
        #: A moving car: the design models at :data:`SCHEDULE_LENGTHS`, the observer's and the law's per rope.
        self.schedule: tuple[Array, tuple[Any, ...]] | None = None
        if self.moving and follow_car:
            lengths = np.asarray(SCHEDULE_LENGTHS[SCHEDULE_LENGTHS <= c.rope.H], dtype=np.float64)
            self.schedule = (lengths, scheduled_models(c, lengths, n_retained))
        self.process_noise = float(process_noise)
        self.lead = c.delay_steps if lead is None else int(lead)
        self.n_s = len(c.positions)
        #: The observer of the last call, for a caller that passes no state back.
        self.kept: DamperObserver | None = None

    def reset(self) -> None:
        """Forget the observer kept for callers that pass no state: the next call starts a new one."""
        self.kept = None

    def control(self, obs: Array, state: State, episode_start: NDArray[np.bool_]) -> tuple[Array, State]:
        end = -3 if self.moving else -1  # a moving car's observation ends with l / H, l' / SPEED_SCALE
        readings = obs[:, end - self.n_s : end]
        if state is None and not episode_start.all():  # no state handed back: the one kept
            state = self.kept
        if state is None or not isinstance(state, DamperObserver) or state.n_envs != len(obs):
            state = DamperObserver(
                self.config, len(obs), self.design.r, self.process_noise, model=self.design, schedule=self.schedule
            )
            episode_start = np.ones(len(obs), bool)
            if self.moving:
                state.select(obs[:, -3] * self.config.rope.H)
        else:
            state.advance(state.last_cmd)
            if self.moving:  # the model of the length now, for the correction and the law
                state.select(obs[:, -3] * self.config.rope.H)
            going = np.flatnonzero(~episode_start)
            state.correct(readings, going)
        state.reset(episode_start, readings)
        ahead = state.predicted(self.lead) if self.lead > 0 else state
        U = np.clip(self.law(ahead), 0.0, self.mapping.c_max)
        state.last_cmd = self.applied(U)
        self.kept = state
        return U, state

    def applied(self, U: Array) -> Array:
        """The damping the env applies for the command ``U`` after the action's float32 rounding."""
        a = self.action(U).astype(np.float64)
        return np.clip(a, 0.0, self.mapping.c_max) if self.physical else self.mapping.to_damping(a)

    def law(self, est: Any) -> Array:
        """The command (B,) in N s/m from the estimate ``est`` (a :class:`DamperObserver`)."""
        raise NotImplementedError


#: Rope lengths the observer laws' design models are made at for a moving car (m): 24 geometric steps of 10% from
#: 40 m (the shortest trip's floor), so a rope is never more than 5% from its model's length.
SCHEDULE_LENGTHS = 40.0 * 1.1 ** np.arange(25)


class NegativeStiffnessPolicy(ObserverPolicy):
    """Clipped negative stiffness: the desired force ``F = k w_d - c v_d`` on the estimated damper point, ``k =
    k_ratio / g`` a fraction of the stiffness of the segment below the damper (eq. S1 of
    :mod:`ropesway_gym.control.observer`, about ``T(l) / l_dp``), given where it dissipates. The default ``k_ratio``
    is the
    best of ``ropesway semi-active``'s tuning on ``decay_1m`` (grid 0.7-0.99, the last three within 2%: the damping
    grows as ``k`` nears the segment's stiffness, and at 1 the point is unrestrained)."""

    def __init__(
        self,
        config: Any,
        k_ratio: float = NS_K_RATIO,
        c: float = NS_C,
        n_retained: int | None = None,
        process_noise: float = 1e-3,
        lead: int | None = None,
        follow_car: bool = True,
    ) -> None:
        super().__init__(config, n_retained, process_noise, lead, follow_car)
        self.k_ratio = float(k_ratio)
        self.k = self.k_ratio / self.design.g
        self.c = float(c)

    def law(self, est: Any) -> Array:
        return negative_stiffness(est, self.mapping.c_max, self.k_ratio, self.c)


class ClippedLQRPolicy(ObserverPolicy):
    """Clipped-optimal control (Dyke et al. 1996): the desired force ``F = -K x`` of a discrete LQR on the design
    model (S2) at the decision period (cost: the retained modes' energy plus ``effort F^2``), given by the damper
    where it dissipates; ``clip="bang_bang"``: ``U = c_max`` there, else 0. The default ``effort`` is the best of
    ``ropesway semi-active``'s tuning of the continuous clip on ``decay_1m`` (grid 1e-6-1, interior; the bang-bang
    clip's is 1, on a flat ridge: 0.0048-0.0051 over 1e-5-1)."""

    def __init__(
        self,
        config: Any,
        effort: float = 1e-2,
        clip: str = "continuous",
        n_retained: int | None = None,
        process_noise: float = 1e-3,
        lead: int | None = None,
        follow_car: bool = True,
    ) -> None:
        super().__init__(config, n_retained, process_noise, lead, follow_car)
        if clip not in ("continuous", "bang_bang"):
            raise ValueError(f"clip={clip!r} is not allowed: clip must be 'continuous' or 'bang_bang'")
        self.bang_bang = clip == "bang_bang"
        self.K = lqr_gain(self.design, self.config.decision_period, effort)
        designs = (self.design,) if self.schedule is None else self.schedule[1]
        self._gains = np.stack([lqr_gain(m, self.config.decision_period, effort) for m in designs])

    def law(self, est: Any) -> Array:
        F = -np.einsum("bi,bi->b", est.x[:, : 2 * self.design.r], self._gains[est.k])
        return clip_force(F, est.v_d, self.mapping.c_max, self.bang_bang)


#: The reference policies by name: ``zero`` (damper off), ``constant`` (a passive damper, ``damping=`` N s/m),
#: ``control_1_t`` (Theorem 1, eq. control_1_t) and ``control_2_t`` (Theorem 2, eq. control_2_t, by Lyapunov
#: reconstruction), whose defaults are the paper's gains; ``clipped_lqr`` (clipped-optimal LQR, ``clip="bang_bang"``
#: for the bang-bang clip) and ``negative_stiffness`` (clipped negative stiffness), the semi-active laws on the
#: Kalman observer of :mod:`ropesway_gym.control.observer`, whose defaults are tuned on the converged rope
#: (``ropesway semi-active``).
REFERENCES: dict[str, type[ReferencePolicy]] = {
    "zero": ZeroPolicy,
    "constant": ConstantDampingPolicy,
    "control_1_t": LyapunovPolicy,
    "control_2_t": LyapunovReconstructionPolicy,
    "clipped_lqr": ClippedLQRPolicy,
    "negative_stiffness": NegativeStiffnessPolicy,
}


#: Earlier names of the paper's two laws, still accepted by :func:`make_reference`.
ALIASES = {"lyapunov": "control_1_t", "reconstruction": "control_2_t"}


def make_reference(name: str, config: Any, **kwargs: Any) -> ReferencePolicy:
    """The reference policy ``name`` of :data:`REFERENCES` for ``config`` (an :class:`EnvConfig`, or an env whose
    ``.unwrapped`` has ``.config``), with ``kwargs`` for its constructor (e.g. ``damping=`` for ``constant``).
    An unknown name or keyword raises ``ValueError`` naming it and what is allowed; the names of :data:`ALIASES`
    are accepted too."""
    name = ALIASES.get(name, name) if isinstance(name, str) else name
    if not (isinstance(name, str) and name in REFERENCES):
        raise ValueError(f"name={name!r} is not allowed: name must be one of {sorted(REFERENCES)}")
    cls = REFERENCES[name]
    allowed = [p for p in inspect.signature(cls.__init__).parameters if p not in ("self", "config")]
    for key, value in kwargs.items():
        if key not in allowed:
            takes = f"only {', '.join(allowed)}" if allowed else "no arguments"
            raise ValueError(f"{key}={value!r} is not allowed: {name!r} ({cls.__name__}) takes {takes}")
    return cls(config, **kwargs)
