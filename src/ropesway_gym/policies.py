"""Reference policies behind Stable-Baselines3's ``predict``: the paper's two Lyapunov controllers and
passive baselines.

Every policy is built from an env (``RopeSwayEnv`` or a wrapper of it) and works on what the agent
gets, the observation, through the same action mapping, noise, delay and filter. Each ``predict``
takes one observation or a batch of them (as a ``VecEnv`` gives), so
``stable_baselines3.common.evaluation.evaluate_policy(policy, env)`` works for all of them.

The Lyapunov policies are designed on ``design_modes`` modes (1, as in the paper). From the sway
observation they estimate ``q`` by least-squares inversion of ``w(y_s) = sum_j q_j phi_j(y_s)`` at the
sensors and ``q_dot`` by differentiating a quadratic fitted to the last ``fit_window`` estimates, taken
one decision period apart (the paper's Remark 2: algebraic inversion and numerical differentiation).
With ``observation="state"`` they read the noisy ``q, q_dot`` directly.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from ropesway_gym.envs.rope_sway import RopeSwayEnv
from ropesway_gym.model import RopeModel

Array = NDArray[np.float64]


class ReferencePolicy:
    """Base class: SB3-style ``predict`` over the control law :meth:`damping`, in N s/m."""

    def __init__(self, env: gym.Env) -> None:
        if not isinstance(env.unwrapped, RopeSwayEnv):
            raise ValueError(f"env={env!r} is not allowed: env must be a RopeSwayEnv or a wrapper of one")
        self.env: RopeSwayEnv = env.unwrapped
        self.mapping = self.env.mapping
        self.physical = self.env.action_mode == "physical"

    def damping(self, obs: Array) -> Any:
        """Damping coefficient (N s/m) commanded for one observation (a float), or for each row of a batch of
        observations (an array)."""
        batch = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        U = self.damping_batch(batch)
        return float(U[0]) if np.ndim(obs) == 1 else U

    def damping_batch(self, obs: Array) -> Array:
        """The control law on a batch of observations (B, obs_dim) -> (B,), in N s/m."""
        raise NotImplementedError

    def predict(
        self,
        observation: NDArray[Any],
        state: tuple[NDArray[Any], ...] | None = None,
        episode_start: NDArray[Any] | None = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], tuple[NDArray[Any], ...] | None]:
        obs = np.asarray(observation, dtype=np.float64)
        batch = obs.reshape(-1, obs.shape[-1])
        U = self.damping_batch(batch)
        a64 = np.clip(U, 0.0, self.mapping.c_max) if self.physical else self.mapping.to_action(U)
        a = a64.astype(np.float32).reshape(-1, 1)
        return (a if obs.ndim > 1 else a[0]), state


class ZeroPolicy(ReferencePolicy):
    """Damper off, ``U = 0``: the uncontrolled rope."""

    def damping_batch(self, obs: Array) -> Array:
        return np.zeros(len(obs))


class ConstantDampingPolicy(ReferencePolicy):
    """A passive damper, ``U = damping`` (N s/m) at all times."""

    def __init__(self, env: gym.Env, damping: float = 1.0e4) -> None:
        super().__init__(env)
        if not (np.isfinite(damping) and 0 <= damping <= self.mapping.c_max):
            raise ValueError(
                f"damping={damping!r} is not allowed: damping must be in [0, c_max] = [0, {self.mapping.c_max}] N s/m"
            )
        self.U = float(damping)

    def damping_batch(self, obs: Array) -> Array:
        return np.full(len(obs), self.U)


class _ModalEstimator(ReferencePolicy):
    """Estimates the design modes' ``q, q_dot`` from an observation (module docstring)."""

    def __init__(self, env: gym.Env, design_modes: int = 1, fit_window: int | None = None) -> None:
        super().__init__(env)
        e = self.env
        self.design = RopeModel(e.params, design_modes)
        self.C_tilde = self.design.C_tilde
        self.n_d = design_modes
        if e.observation_mode == "sway":
            n_s = e.sensors.n_sensors
            if n_s < design_modes:
                raise ValueError(
                    f"design_modes={design_modes} is not allowed: it needs at least as many sensors ({n_s} here)"
                )
            self.n_s = n_s
            self.inv = np.linalg.pinv(self.design.mode_shapes(np.asarray(e.sensor_y, dtype=float)))  # (n_d, n_s)
            n = e.n_history if fit_window is None else fit_window
            if not (isinstance(n, int) and 3 <= n <= e.n_history):
                raise ValueError(
                    f"fit_window={n!r} is not allowed: fit_window must be an integer in [3, n_history = {e.n_history}]"
                )
            tau = (np.arange(n) - (n - 1)) * e.decision_period  # newest sample at tau = 0
            V = np.vander(tau, 3, increasing=True)
            self.d_weights = np.linalg.pinv(V)[1]  # slope at tau = 0 of the least-squares quadratic
            self.fit_window = n

    def estimate(self, obs: Array) -> tuple[Array, Array]:
        """``(q, q_dot)`` of the design modes from one observation (each (n_d,)) or a batch (each (B, n_d))."""
        o = np.atleast_2d(obs)
        if self.env.observation_mode == "state":
            n = self.env.model.n_modes
            q, q_dot = o[:, : self.n_d], o[:, n : n + self.n_d]
        else:
            w = o[:, :-1].reshape(len(o), self.env.n_history, self.n_s)
            q_hist = w @ self.inv.T  # (B, n_history, n_d)
            q = q_hist[:, -1]
            q_dot = np.einsum("k,bkd->bd", self.d_weights, q_hist[:, -self.fit_window :])
        return (q[0], q_dot[0]) if np.ndim(obs) == 1 else (q, q_dot)

    def power(self, q_dot: Array) -> Array:
        """``s = q_dot' C~ q_dot`` for each row of ``q_dot`` (B, n_d)."""
        return np.einsum("bi,ij,bj->b", q_dot, self.C_tilde, q_dot)


def _saturate(u_max: float, s: Array) -> Array:
    return u_max * s / np.sqrt(1.0 + s * s)


class LyapunovPolicy(_ModalEstimator):
    """Theorem 1, eq. (control_1_t): ``U = u_max s / sqrt(1 + s^2)``, ``s = q_dot' C~ q_dot``.

    ``u_max`` is a gain of the law (the paper's 1e9 N s/m), not the damper's limit ``c_max``.
    """

    def __init__(
        self, env: gym.Env, u_max: float = 1.0e9, design_modes: int = 1, fit_window: int | None = None
    ) -> None:
        super().__init__(env, design_modes, fit_window)
        self.u_max = float(u_max)

    def damping_batch(self, obs: Array) -> Array:
        _, q_dot = self.estimate(obs)
        return _saturate(self.u_max, self.power(q_dot))


class LyapunovReconstructionPolicy(_ModalEstimator):
    """Theorem 2, eq. (control_2_t): ``U = u_nom + v_1 + v_2`` by Lyapunov reconstruction.

    With ``s = q_dot' C~ q_dot``: ``u_nom = u_max_p s / sqrt(1 + s^2)``,
    ``v_i = v_imax T_i s / sqrt(1 + T_i^2 s^2)``, ``T_1 = |q_dot| F~_max (u_max_p + v_1max)``,
    ``T_2 = |q_dot| (F_max + v_2max F~_max)``. Defaults are the paper's test-2 gains.
    """

    def __init__(
        self,
        env: gym.Env,
        u_max_p: float = 1.0e9,
        v1_max: float = 1.0e5,
        v2_max: float = 1.0e5,
        F_max: float = 1.0,
        F_tilde_max: float = 1.0,
        design_modes: int = 1,
        fit_window: int | None = None,
    ) -> None:
        super().__init__(env, design_modes, fit_window)
        self.u_max_p, self.v1_max, self.v2_max = float(u_max_p), float(v1_max), float(v2_max)
        self.F_max, self.F_tilde_max = float(F_max), float(F_tilde_max)

    def damping_batch(self, obs: Array) -> Array:
        _, q_dot = self.estimate(obs)
        s = self.power(q_dot)
        speed = np.linalg.norm(q_dot, axis=1)
        T1 = speed * self.F_tilde_max * (self.u_max_p + self.v1_max)
        T2 = speed * (self.F_max + self.v2_max * self.F_tilde_max)
        return _saturate(self.u_max_p, s) + self.v1_max * _saturate(1.0, T1 * s) + self.v2_max * _saturate(1.0, T2 * s)
