"""The active bound: an unclipped force at the damper point, with the env's sensors, noise, filter and delay.

A semi-active damper can only resist the damper point's velocity (``F = -U v_d``, ``U >= 0``); an actuator there
could push either way. :func:`active_lqg` runs LQG with a prescribed decay rate on the converged plant in
``statespace.plant_statespace`` form (exact to round-off against the env's plant, ``tests/test_statespace.py``):
what any damper at that point, semi-active or not, could at best do under the same sensing. Used by
``ropesway bench`` (the row "active bound" of ``decay_1m``) and ``ropesway semi-active``
(:mod:`ropesway_gym.experiments.semi_active`).
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import numpy as np

from ropesway_gym.config import EnvConfig, plant_model
from ropesway_gym.control.laws import lqr_gain
from ropesway_gym.control.observer import _process_covariance, damper_point_model, noise_variance
from ropesway_gym.devices.actuator import BatchActuator
from ropesway_gym.evaluation.metrics import envelope_peaks, equivalent_damping
from ropesway_gym.evaluation.tasks import Task
from ropesway_gym.physics.converged import ConvergedRopeModel
from ropesway_gym.physics.statespace import modal_form, plant_statespace, zoh


def converged_model(config: EnvConfig) -> ConvergedRopeModel:
    """The plant the env of ``config`` integrates, which must be the converged rope."""
    model = plant_model(config)
    if not isinstance(model, ConvergedRopeModel):
        raise ValueError(f"plant={config.plant!r} is not allowed: the active bound is defined on plant='converged'")
    return model


def active_lqg(task: Task, effort: float, decay: float, seeds: Sequence[int], n_retained: int = 3) -> dict[str, Any]:
    """An active force at the damper point: LQR ``F = -K x_hat`` (``laws.lqr_gain``) on the Kalman estimate of
    the design model's modes (force known, predicted over the delay), the force through the same delay and 10 Hz
    filter (not clipped), on the full converged plant sampled exactly; sensor noise as the env's. Returns
    ``zeta_eq`` per seed, fitted from 5 s until the envelope falls below 2% of its start (or the task's window end;
    a decay with fewer than 4 envelope peaks above 2% by the least-squares log decrement of those peaks)."""
    cfg = task.config
    model = converged_model(cfg)
    modal = modal_form(model)
    plant = plant_statespace(model, 0.0, sensor_y=cfg.positions, dt=cfg.dt, q_outputs=True, modal=modal)
    rows = plant.output_index([f"sway_{i}" for i in range(len(cfg.positions))] + ["q_1"])
    C = plant.C[rows]
    AT, b_u = plant.A.T, plant.B[:, plant.input_index("u_d")[0]]
    m = damper_point_model(cfg, n_retained, modal)
    A_r, b_r = m.continuous()
    Ad, bd = zoh(A_r, b_r, cfg.dt)
    K = lqr_gain(m, cfg.decision_period, effort, decay)
    Qd = _process_covariance(m, cfg.decision_period, 1e-3)[:-1, :-1]
    Cr = np.hstack([m.sensors, np.zeros_like(m.sensors)])
    R = noise_variance(cfg) * np.eye(len(cfg.positions))
    d, fs, B = cfg.delay_steps, cfg.frame_skip, len(seeds)
    actuator = BatchActuator(np.inf, cfg.dt, d, cfg.cutoff_hz, B, low=-np.inf)  # the env's delay and filter, no clip
    ep = cfg.scenario_spec.draw(model.coords, np.random.default_rng(0))
    x = np.tile(modal.state_from_q(ep.q0, ep.q_dot0), (B, 1))
    rngs = [np.random.default_rng(s) for s in seeds]
    level = cfg.noise_level

    def noisy(x: np.ndarray) -> np.ndarray:
        y = x @ C[:-1].T
        if cfg.noise == "uniform":
            y += np.stack([r.uniform(-level, level, y.shape[1]) for r in rngs])
        elif cfg.noise == "gaussian":
            y += np.stack([r.normal(0.0, level, y.shape[1]) for r in rngs])
        return y

    xh = np.zeros((B, 2 * m.r))
    P = 30.0**2 * np.eye(2 * m.r)
    q1 = np.empty((task.steps, B))
    for k in range(task.steps):
        y = noisy(x)
        S = Cr @ P @ Cr.T + R
        L = np.linalg.solve(S, Cr @ P).T
        xh = xh + (y - xh @ Cr.T) @ L.T
        P = (np.eye(2 * m.r) - L @ Cr) @ P
        # predict over the delay with the forces already in the line (a copy of the actuator), then command
        xp = xh
        for Fp in copy.deepcopy(actuator).run(np.zeros(B), d).T if d else ():
            xp = xp @ Ad.T + Fp[:, None] * bd
        for F in actuator.run(-xp @ K, fs).T:  # the force applied over each sample
            x = x @ AT + F[:, None] * b_u
            xh = xh @ Ad.T + F[:, None] * bd
        P = _advance(P, Ad, fs) + Qd
        q1[k] = x @ C[-1]
    t = cfg.decision_period * np.arange(1, task.steps + 1)
    w1 = 2 * np.pi * float(model.natural_frequencies[0])
    out = []
    for i in range(B):
        tp, ap = envelope_peaks(t, q1[:, i])
        keep = tp > 5.0
        tp, ap = tp[keep], ap[keep]
        below = np.flatnonzero(ap < 0.02 * ap[0])
        n_above = int(below[0]) if below.size else tp.size
        if n_above >= 4:
            end = float(tp[n_above - 1]) if below.size else task.window[1]
            out.append(equivalent_damping(t, q1[:, i], w1, (5.0, min(end, task.window[1]))).zeta_eq)
        else:  # a decay too fast for 4 peaks above 2%: the least-squares log decrement of those there are
            n = max(n_above, 2)
            out.append(float(-np.polyfit(tp[:n], np.log(ap[:n]), 1)[0] / w1))
    return {"per_seed": out, "mean": float(np.mean(out))}


def _advance(P: np.ndarray, Ad: np.ndarray, n: int) -> np.ndarray:
    A = np.linalg.matrix_power(Ad, n)
    return A @ P @ A.T
