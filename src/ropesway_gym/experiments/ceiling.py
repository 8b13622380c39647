r"""The semi-active ceiling: receding-horizon optimal damping ``U(t) in [0, c_max]`` with the true state.

An oracle reference, not a controller one could build: each decision (0.1 s) it reads the plant's TRUE state (no
sensors, no noise), and the env it acts on has no actuator filter and no delay (:func:`oracle_config`), so the
damping it asks for is the damping the rope gets over the next decision. What is left between it and any causal
semi-active law is the constraint ``F = -U v_d, 0 <= U <= c_max`` (the damper can only resist) and, under wind,
not knowing the future disturbance.

The model it optimises on
-------------------------
The design model (S1)-(S3) of :mod:`ropesway_gym.control.observer` (:class:`DamperPointModel`, ``r = n_retained``
retained modes of the converged plant, 3 by default, and the static correction ``g`` of the other ``199 - r``): with
``x = (eta_r, eta_r', w_d)``,

    rho eta_r'' + c_p eta_r' + diag(lam_r) eta_r = beta_r F,   F = (w_d - beta_r' eta_r) / g,     (S1), (S2)
    g U w_d' = beta_r' eta_r - w_d,                                                               (S3)

(S3) multiplied through by ``U``: bilinear in ``U`` and the state, and at ``U = 0`` the algebraic ``w_d = s``
instead of a time constant ``g U`` going to zero. Its energy::

    E = rho |eta_r'|^2 / 2 + eta_r' diag(lam_r) eta_r / 2 + (w_d - beta_r' eta_r)^2 / (2 g)             (E)

(the retained modes' and the spring ``1 / g`` of the segment the damper locks) has ``E' = -c_p |eta_r'|^2 - U
w_d'^2 <= 0`` along (S1)-(S3): the quantity a damper can only take away, and what the objectives weigh.

The state map (:func:`design_state`). The converged plant integrates the modal coordinates ``z = (eta, eta')`` of all
its ``N`` modes (``core.plant.z``; the env's ``info["q"]`` is ``z[0] @ to_q``, ``info["damper_velocity"]`` is
``beta' eta'``, :mod:`ropesway_gym.physics.statespace`), in the same order and signs as
:func:`~ropesway_gym.physics.statespace.modal_form` of the env's plant model, which the design model is made from.
So ``eta_r, eta_r'`` are the first ``r`` entries of ``z`` and the damper point's displacement is the full sum
``w_d = beta' eta`` (all ``N`` modes: the physical displacement, whose derivative is ``info["damper_velocity"]``;
``tests/test_ceiling.py`` integrates that and compares). (S1) holds for it only when the left-out modes are
quasi-static; their free vibration (the test-1 start puts 0.1% of its energy there) is what the model leaves out.

The optimal control problem
---------------------------
Over a horizon ``H`` of ``n = H / 0.1 s`` decisions, ``U`` piecewise constant per decision, from the state read now:

* ``decay_1m`` (free decay): minimise ``E(H) + (1 / H) int_0^H E dt``, the energy left at the horizon's end plus its
  mean over the horizon (the mean keeps the first decisions, those applied, from being traded for the end point),
  where ``E`` is the measure the objective weighs: the first mode's energy by default (below, "The measure");
* ``wind_1200s`` (sustained wind): minimise ``(1 / H) int_0^H E dt`` with the machine room's motion over the
  horizon taken as ZERO by default (the oracle is not told the future wind, nor has it a forecast). That row is
  therefore the ceiling of CAUSAL semi-active control with a perfect state, not a strict upper bound on what a
  damper could do on that episode: an oracle that knows the wind does better (below, "The wind-aware oracle"),
  and a law could, in principle, be luckier.

Both are divided by ``E(0)``: the problem is homogeneous in ``x`` for a given ``U`` (the optimal ``U`` does not
depend on the sway's scale), so the solver always sees ``E(0) = 1``; the states are scaled to unit energy per
component and ``U`` by ``c_max``.

Why CasADi and IPOPT, and why direct collocation: the problem is a nonlinear program with a bilinear equality
structure (``U`` times ``w_d'``) and box bounds on ``U``: an interior-point NLP solver (IPOPT) takes the bounds
as they are and uses the exact, sparse Hessian that CasADi's algorithmic differentiation gives, in a few
milliseconds per iteration for a few thousand variables. Direct collocation (Radau IIA, degree 2, order 3, on each
0.1-s decision) rather than multiple shooting because (S3) is stiff where the damper is weak (time constant ``g U``:
0.2 ms at ``U = 1 N s/m``) and singular at ``U = 0``: collocation keeps it in its implicit form ``g U w_d' = s -
w_d`` at the collocation points (an L-stable scheme, no division by ``U``, no integrator inside the NLP), and each
constraint touches one interval, which keeps the KKT matrix banded. Radau IIA's numerical damping of the
oscillation is ``O((omega h)^4)``: below 1e-5 per step for the third retained mode. The problem is not convex
(bilinear): IPOPT finds a local optimum; warm-started from the previous decision's solution shifted by one decision
(states and multipliers, rescaled to the new ``E(0) = 1``), it follows one branch of solutions.

The noise-free ``decay_1m`` has no randomness (its start is test 1's, the seed draws only noise): one episode is
its value. ``wind_1200s`` runs the benchmark's first test seeds (3 episodes by default, 1200 s each).

Measured with the measure ``E`` (Dec 2026, ``python -m ropesway_gym.experiments.ceiling --episodes 1 --measure total
--out baselines/results``, horizon 10 s, ``r = 3``). The horizon's effect, on the benchmark's quick ``decay_1m`` (60 s,
``zeta_eq`` over 5-55 s): 5 s 0.00449 (9 s wall), 10 s 0.00459 (17 s), 20 s 0.00436 (112 s, on a loaded machine); the
clipped negative-stiffness law on the same noise-free env 0.00414, the best passive damper 0.00162. A longer horizon
does not help: what limits this oracle is its model and objective (below), not its foresight, so 10 s is the default.

The retained modes' effect (``n_retained``, ``--modes``), on the same quick run with the 10-s horizon
(``run_episode(BENCH["decay_1m"].run_task(True), 1_000_000, 10.0, "decay", n_retained=r)``, Dec 2026, 2 cores
shared with two training runs, ``OPENBLAS_NUM_THREADS=1``): ``r = 3`` 0.00459 (mean ``U`` 949 kN s/m, 7.4 IPOPT
iterations a solve, 0 of 600 solves unconverged, 16 s wall); ``r = 6`` 0.00437 (906 kN s/m, 12.9 iterations, 5
unconverged, 72 s); ``r = 10`` 0.00448 (829 kN s/m, 44 iterations, 86 unconverged, 687 s). More modes do NOT help
(``r = 16`` was not tried: 10 did not improve and is already 40 times dearer), so ``r = 3`` stays the default. Two
alternatives: ``r = 6`` with Radau degree 3 (to rule out the numerical damping of degree 2 on the 0.5-s coarse
intervals, about 0.015 /s of mode 3's energy and 0.2 /s of mode 6's, against a target decay rate ``2 zeta omega_1``
of 0.005 /s) did not finish its 60 s within 400 s of wall time (abandoned as unaffordable); ``r = 6`` with a 5-s
horizon (no coarse interval beyond 5 s) 0.00420 (23 s), below ``r = 3``'s 0.00449 at 5 s.

The measure: what the objective weighs (``measure``, ``--measure``; :data:`DEFAULT_MEASURE`). Until Dec 2026 it
was the design model's whole energy (E), the spring ``(w_d - s)^2 / (2 g)`` of the segment below the damper
included. With that measure the oracle (``r = 3``) reached ``zeta_eq`` = 0.00487 on the full ``decay_1m`` (50-550 s;
mean ``U`` 874 kN s/m, 158 s wall): 2.8 times the best passive damper's 0.00175 but BELOW the clipped
negative-stiffness law's 0.00693, so it was no ceiling. The plan is optimal for the design model, in which releasing
a locked damper (``U -> 0``) dissipates the segment's spring energy at once; on the plant that energy goes into the
left-out modes near the damper, and the first mode, which ``zeta_eq`` scores, keeps its own. More retained modes do
not cure it (above: ``g``, the flexibility of the segment between the car and the damper, is nearly all in the modes
far above the tenth, each of the first twenty adding only 1.6e-6 of its 2.3e-4 m/N). Weighing the first mode's
energy alone, ``rho eta_1'^2 / 2 + lam_1 eta_1^2 / 2`` (``measure="first"``), removes the credit for the release
and asks for what the task scores: the same oracle then reaches 0.00724 on the full ``decay_1m`` (mean ``U`` 856
kN s/m, 1125 s wall on a loaded machine), 1.045 times the law's 0.00693 and 4.1 times the best passive damper. On
the quick run: 0.00471 (first mode) against 0.00448 (E) and 0.00447 (the retained modes' energy without the spring).
The decay's default is therefore ``"first"``. On ``wind_1200s``'s first test episode the first mode's measure sways
2.738 m, the whole energy 2.681 m (the law 3.235 m on that episode): the wind keeps ``"total"`` by default. That
was one episode: over ten, with the exact forecast, the first mode's measure sways 7% less than the whole energy
(below, "The wind-aware oracle"); with the zero forecast only the first episode has been run with it.

On the wind the zero-forecast oracle is no ceiling (Dec 2026, ``--tasks wind_1200s --episodes 10``, 4,935 s of
wall time): on the ten test episodes it sways 3.601 m, the law 3.660 m, better on five episodes and worse on five,
and two learned runs sway less than it. With a zero forecast each plan is the best free decay from the state read,
not the best response to the buffeting to come; the first episode alone (2.60 against the law's 3.24 m) overstated
its margin twelvefold (20% against 1.6%). The wind-aware oracle (below) does better, by 2%.

The wind-aware oracle (``forecast="exact"``, ``--forecast exact``)
-------------------------------------------------------------------
Told the episode's own machine-room motion ``f = (f1, f1', f1'')`` over the horizon (read from the plant's
disturbance, which is a known function of time once the episode is drawn), the oracle optimises against the wind to
come. The design model then carries (M)'s forcing ``G0 f`` (:mod:`ropesway_gym.physics.statespace`): the left-out
modes, quasi-static, deflect by ``eta_j = (beta_j F + G0_j f) / lam_j``, so that with ``s = beta_r' eta_r + p' f``,
``p = sum_{j > r} beta_j G0_j / lam_j``,

    rho eta_r'' + c_p eta_r' + diag(lam_r) eta_r = beta_r F + G0_r f,   F = (w_d - s) / g,           (S1f), (S2f)
    g U (w_d' + ubar_d' f) = s - w_d,                                                               (S3f)

where ``ubar_d' f`` is the velocity of the line joining the rope's ends at the damper (the damper resists the
stroke velocity ``w_d' + ubar_d' f``; :func:`forcing_terms`). The forecast enters each solve as a parameter at
every collocation point; the problem is homogeneous in the state and ``f`` together, so both are divided by one
scale (:meth:`CeilingOCP.scaled`). ``tests/test_ceiling.py`` checks that the forced model predicts the plant's first
mode 10 s ahead at a constant damping to 1% (0.1% measured) where the zero forecast misses it by 8.6%.

Measured (Dec 2026, ``--tasks wind_1200s --episodes 10 --forecast exact``, 4,933 s of wall time on a shared
machine): 3.530 m steady RMS on the ten test episodes, against the zero forecast's 3.601 m and the law's 3.660 m;
better than the zero forecast on nine episodes, than the law on six (worse on four: 4.93 against 3.87 m on the
ninth, where the law leads most). No learned run sways less (the best, 3.552 m, is 0.99 of its reduction). So
knowing the wind to come is worth 2% to a 10-s plan, and a longer plan does not add to it: with a 30-s horizon
(``run_episode(task, seed, 30.0, forecast="exact")``, about 5 times the wall time) the first episode sways 2.700 m
(10 s: 2.614 m) and the ninth 4.962 m (10 s, zero forecast: 4.970 m). The objective's measure matters more.
Weighing the first mode's energy (``measure="first"``, ``--forecast exact --measure first``, Dec 2026, 10 episodes,
about 250 s of wall time each with a training run beside it) the wind-aware oracle sways **3.275 m**: 42.8% below the
best passive damper's 5.721 m, against the whole energy's 3.530 m (38.3%) and the law's 3.660 m (36.0%); better
than the whole energy on eight episodes and than the law on seven. The law still leads on three (the seventh 3.52
against 3.62 m, the ninth 3.87 against 4.20 m, the tenth 1.039 against 1.047 m), so it is no proven bound either;
it is the wind's ceiling of record, the strongest reference measured there (mean ``U`` 928 kN s/m, 13 of 120,000
solves unconverged). The whole energy credits the release of the locked segment's spring, which on the plant goes
into the local modes near the damper (as on the decay, "The measure"); the sway the task scores is the first
mode's. What held the oracle back on the wind was its objective, not its information or its horizon.

What perfect information is worth to the law (:func:`impairments`, ``--impairments``): the clipped
negative-stiffness law is NOT better on the oracle's device. On ``decay_1m`` it scores 0.00693 with the nominal
noise, filter and delay, 0.00667 without noise, 0.00631 without noise and delay, 0.00682 without noise and filter and
0.00640 on the oracle's device (no noise, filter or delay). Its gains were tuned with the delay and the filter
there; that a smoothed command (the 10 Hz filter, the noise's dither) releases the damper more gently than one held
over each 0.1-s decision is a likely reason, not measured here. On ``wind_1200s``'s first test episode the five
rows are within 1% (3.21-3.25 m). So the oracle's margin over the law is not the value of a perfect state: the law
does not gain from one; the margin is what optimising the damping over the horizon adds.

The paper plant (``paper_disturbed``, :class:`ModalOCP`)
--------------------------------------------------------
The paper's Galerkin model has two modes, and nothing is left out for a static correction: the design model is the
plant's own modal form (M), ``rho eta'' + c_p eta' + diag(lam) eta + U beta (beta' eta') = (G0 + U G1) f`` with ``x =
(eta, eta')`` read from the plant (:func:`modal_state`), so the oracle's model is exact and only the collocation
separates its prediction from the plant (``tests/test_ceiling.py``: 0.07% of the state 10 s ahead with the exact
forecast, 37% off with a zero one). ``U G1 f`` is the machine room's motion that the damper itself passes into the
rope, which a semi-active law can refuse by letting go. The control is ``u = U / c_max`` (the damper's rate ``c_max
beta' beta / rho`` is 0.8 /s there, not stiff). The task is the benchmark's ``paper_disturbed``: the 20 held-out
episodes of random initial sway and a harmonic or gusty machine-room motion of the training range, scored by the RMS
mid-rope sway over the whole 200 s, the paper plant's target of issue 30 (20% below the best reference). Its best
passive damper is ``c_max`` itself (1,000 kN s/m, 0.274 m), so a semi-active gain there is all in when to let go.

The horizon matters here as it did not on the converged rope: a 10-s plan is shorter than the first mode's 12.8-s
period, and under sustained harmonic forcing it is myopic. On the second test episode (harmonic, 0.075 Hz, exact
forecast): 10 s 0.281 m, 20 s 0.245 m, 30 s 0.226 m, 60 s (1-s coarse intervals) 0.228 m; weighing the first mode's
energy instead of (M)'s at 10 s, 0.281 m (the mid-rope sway is nearly all the first mode's: the second has its node
there). Hence :data:`HORIZON`'s 30 s for this task. With 10 s (Dec 2026, ``--horizon 10 --forecast exact``,
~30 s of wall time an episode) the oracle swayed 0.192 m on the 20 episodes, 30% below the best passive damper, but
RecurrentPPO's shipped agent swayed less on four of them (0.237 against 0.281 m on that second one), SAC on two.
Measured (Dec 2026, ``--tasks paper_disturbed --forecast exact``, 30-s horizon, 20 episodes, 1,319 s of wall time
beside two training runs): **0.1746 m, 36% below the best passive damper**, below every row of the leaderboard on
every one of the 20 episodes (mean ``U`` 530 kN s/m, 11.5 IPOPT iterations a solve, none unconverged). As fractions
of its reduction (``ceiling.md``): negative stiffness 0.24, the shipped PPO / SAC / TQC / RecurrentPPO 0.17 / 0.25 /
-0.37 / 0.34; the paper plant's target (20% below the best reference) is 0.55 of it. Told a zero forecast (10 s),
the oracle sways 0.2716 m, 1% below the best passive damper, above it on five episodes and above the law (0.2499
m) on fourteen: knowing nothing of the motion to come, each plan is the best free decay from the state, which holds
the damper near ``c_max`` (919 kN s/m) and lets the machine room drive the rope through it. On the paper plant the
semi-active room is in knowing the disturbance, and the learned agents observe only the sway sensors. By the kind
of motion (``ceiling.md``, :func:`by_kind`): on the 9 harmonic episodes, steady and so predictable from their own
past, the ceiling is 33% below the best passive damper and the shipped RecurrentPPO 19% (SAC 15%, the law 13%); on
the 11 gusts (a ``sin^4`` burst of 45-72 s) the ceiling is 41% below it and every causal row within 2% of it or
worse: there the room is in knowing when a gust comes. A perfect state is worth little to the law there as well
(``--impairments``): 0.2499 m nominal, 0.2368 m without noise, 0.2398 m on the oracle's device.

Still not a proven upper bound: IPOPT finds a local optimum of a non-convex problem, on a model that leaves out the
plant's local modes; a law could in principle do better. It is the best causal semi-active reference measured here.
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ropesway_gym._checks import is_finite, is_int, require, writable_dir
from ropesway_gym._paths import RESULTS
from ropesway_gym.config import EnvConfig, plant_model
from ropesway_gym.control.observer import DamperPointModel, damper_point_model
from ropesway_gym.envs.core import RopeSwayCore
from ropesway_gym.evaluation.metrics import equivalent_damping, steady_rms
from ropesway_gym.evaluation.tasks import Task
from ropesway_gym.physics.statespace import ModalForm, modal_form

Array = NDArray[np.float64]

#: The tasks with an objective here, and their objective: ``"decay"`` (terminal plus mean energy) or ``"sway"``
#: (mean energy). ``paper_disturbed``: the paper plant's held-out disturbed episodes (module docstring, "The paper
#: plant"), on its whole modal form (:class:`ModalOCP`).
OBJECTIVES = {"decay_1m": "decay", "wind_1200s": "sway", "paper_disturbed": "sway"}
#: Episodes per task by default: the noise-free free decay is deterministic, one is its value; the paper plant's
#: 200-s episodes take ~65 s each at their 30-s horizon, all 20 of the benchmark's.
DEFAULT_EPISODES = {"decay_1m": 1, "wind_1200s": 3, "paper_disturbed": 20}
#: The horizon (s) by default, and per task where it differs (:func:`task_horizon`): on the paper plant a 10-s plan,
#: shorter than its first mode's 12.8-s period, is myopic under sustained forcing (module docstring, "The paper
#: plant").
DEFAULT_HORIZON = 10.0
HORIZON = {"paper_disturbed": 30.0}
#: Retained modes of the design model (the observer's default).
N_RETAINED = 3
#: Radau IIA collocation degree per decision interval.
DEGREE = 2
#: The factor on the objective (:class:`CeilingOCP`).
OBJECTIVE_SCALE = 100.0
#: The horizon's first seconds are one interval per decision; the rest is in intervals of ``COARSE_S`` s with one
#: damping each (move blocking: the tail is only a forecast, and the solve's cost grows with its intervals).
FINE_S, COARSE_S = 1.0, 0.5
#: What the objective weighs (:class:`CeilingOCP`): ``"total"``, the design model's energy (E), or ``"first"``, the
#: first mode's alone (``rho eta_1'^2 / 2 + lam_1 eta_1^2 / 2``, what ``zeta_eq`` scores).
MEASURES = ("total", "first")
#: The measure per task by default (module docstring, "The measure").
DEFAULT_MEASURE = {"decay_1m": "first", "wind_1200s": "total", "paper_disturbed": "total"}
MEASURE_LABEL = {"total": "energy (E)", "first": "first mode's energy"}
#: What the oracle is told of the machine room's motion over its horizon: ``"zero"`` (nothing: at rest, a causal
#: oracle) or ``"exact"`` (the episode's own future motion: the wind-aware oracle).
FORECASTS = ("zero", "exact")
#: IPOPT's options for every solve (an OCP's ``options`` add to them).
IPOPT = {
    "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 200,
    "ipopt.tol": 1e-8, "ipopt.acceptable_tol": 1e-5, "ipopt.acceptable_iter": 5, "ipopt.mu_strategy": "adaptive",
}  # fmt: skip
#: Progress lines every this many seconds of simulated time.
PROGRESS_S = 60.0
#: The finished episodes of ``--out`` (:func:`run_ceiling`'s ``store``): a cut-off run resumes from them.
EPISODES_FILE = "ceiling_episodes.json"


# ---------------------------------------------------------------------------------------------- the env and its state
def oracle_config(config: EnvConfig) -> EnvConfig:
    """``config`` without sensor noise, actuator delay or filter, with the physical action space (N s/m): the env
    the oracle acts on."""
    return config.replace(noise="none", delay_steps=0, cutoff_hz=None, action_space="physical")


def check_n_retained(n_retained: Any, n_modes: int) -> int:
    """``n_retained`` as an int if it is an integer in ``[1, n_modes - 1]`` (at least one mode is left out, for the
    static correction), else a ValueError naming it."""
    ok = is_int(n_retained, 1) and int(n_retained) < n_modes
    require(ok, "n_retained", n_retained, f"an integer in [1, {n_modes - 1}] (retained modes of the {n_modes})")
    return int(n_retained)


def design_state(core: RopeSwayCore, modal: ModalForm, n_retained: int = N_RETAINED) -> Array:
    """The design model's state ``(eta_r, eta_r', w_d)`` (2r + 1,) of rope 0 of ``core`` read from its plant's true
    modal state: the first ``r = n_retained`` modal coordinates and velocities, and the damper point's displacement
    ``w_d = beta' eta`` over all the plant's modes (module docstring). ``modal`` is :func:`modal_form` of
    ``core.plant_model``."""
    require(not core.moving, "scenario", core.config.scenario_spec.name, "a scenario with the car at rest")
    require(core.plant_model.n_modes == modal.n_modes, "modal", modal, "the modal form of core.plant_model")
    r = check_n_retained(n_retained, modal.n_modes)
    z = core.plant.z[0]
    return np.concatenate([z[0, :r], z[1, :r], [float(modal.beta @ z[0])]])


def energy(m: DamperPointModel, x: Array) -> Array:
    """(E) of the module docstring for states ``x`` (..., 2r + 1), J."""
    r = m.r
    eta, v, w = x[..., :r], x[..., r : 2 * r], x[..., -1]
    spring = (w - eta @ m.beta) ** 2 / (2 * m.g)
    return 0.5 * m.rho * np.sum(v * v, axis=-1) + 0.5 * np.sum(m.lam * eta * eta, axis=-1) + spring


def simulate(m: DamperPointModel, x0: Array, U: Array, h: float) -> Array:
    """The design model's states (len(U) + 1, 2r + 1) from ``x0`` with ``U[k]`` (N s/m, > 0) held over decision
    ``k`` of ``h`` s, exactly (``expm`` of :meth:`DamperPointModel.joint`)."""
    import scipy.linalg

    E = scipy.linalg.expm(m.joint(np.maximum(np.asarray(U, float), 1e-9)) * h)
    out = [np.asarray(x0, float)]
    for Ek in E:
        out.append(Ek @ out[-1])
    return np.array(out)


# ---------------------------------------------------------------------------------------------- the OCP
def radau(degree: int) -> tuple[Array, Array, Array, Array]:
    """Radau IIA collocation of ``degree`` points on [0, 1]: the points ``tau`` (0 first, degree + 1,), the
    derivative matrix ``C`` (``C[i, j]``: the derivative at point ``j`` of the Lagrange polynomial of point ``i``),
    the end-point weights ``D`` and the quadrature weights ``B``."""
    import casadi as ca

    d = int(degree)
    tau = np.append(0.0, ca.collocation_points(d, "radau"))
    C, D, B = np.zeros((d + 1, d + 1)), np.zeros(d + 1), np.zeros(d + 1)
    for j in range(d + 1):
        p = np.poly1d([1.0])
        for k in range(d + 1):
            if k != j:
                p *= np.poly1d([1.0, -tau[k]]) / (tau[j] - tau[k])
        D[j], B[j] = p(1.0), np.polyint(p)(1.0)
        dp = np.polyder(p)
        C[j] = [dp(t) for t in tau]
    return tau, C, D, B


def interval_lengths(c_max: float, h: float, n: int, coarse: tuple[int, float], objective: str, degree: int) -> Array:
    """The horizon's intervals (s) of an OCP (:class:`CeilingOCP`, :class:`ModalOCP`): ``n`` decisions of ``h`` s,
    then ``coarse[0]`` of ``coarse[1]`` s; a ValueError naming any of the OCP's arguments that is out of range."""
    require(is_finite(c_max) and c_max > 0, "c_max", c_max, "a finite number > 0 N s/m")
    require(is_finite(h) and h > 0, "h", h, "a finite number > 0 s")
    require(is_int(n, 1), "n", n, "an integer >= 1 (decisions in the horizon)")
    ok = is_int(coarse[0], 0) and (coarse[0] == 0 or (is_finite(coarse[1]) and coarse[1] > 0))
    require(ok, "coarse", coarse, "(intervals >= 0, their length > 0 s)")
    require(objective in ("decay", "sway"), "objective", objective, "'decay' or 'sway'")
    require(is_int(degree, 1) and degree <= 9, "degree", degree, "an integer in [1, 9]")
    return np.array([float(h)] * int(n) + [float(coarse[1])] * int(coarse[0]))


def check_forecast(forecast: Array | None, forced: bool, n_forecast: int) -> None:
    """A ValueError naming ``forecast`` unless it is finite ``(n_forecast, 3)`` for a ``forced`` problem (one made
    with the exact forecast), or None for one without forcing."""
    if forced:
        ok = forecast is not None and np.shape(forecast) == (n_forecast, 3)
        ok = ok and bool(np.all(np.isfinite(np.asarray(forecast, float))))
        require(ok, "forecast", forecast, f"finite (n_forecast = {n_forecast}, 3) of f at forecast_times")
    else:
        require(forecast is None, "forecast", forecast, "None for a problem made without forcing (a zero forecast)")


def fixed_damping(fixed_U: float | Array, n: int, c_max: float) -> Array:
    """``fixed_U`` (N s/m, a number or (n,)) over the horizon's ``n`` intervals, checked to be in ``[0, c_max]``."""
    U_fix = np.broadcast_to(np.asarray(fixed_U, float), (n,))
    require(bool(np.all((U_fix >= 0) & (U_fix <= c_max))), "fixed_U", fixed_U, f"in [0, c_max = {c_max:g}] N s/m")
    return U_fix


def collocation_times(t0: float, lengths: Array, tau: Array) -> Array:
    """The times (s) of a horizon of intervals ``lengths`` from ``t0``: each interval's start and collocation points
    ``tau``, then the horizon's end."""
    starts = t0 + np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    pts = starts[:, None] + tau[None, :] * lengths[:, None]
    return np.append(pts.ravel(), t0 + float(np.sum(lengths)))


@dataclass(frozen=True)
class Plan:
    """One solve: the damping ``U`` (n,) N s/m per decision of the horizon, the predicted normalised cost, the
    predicted design-model states (n + 1, 2r + 1, in units of the normalised start: times ``scale`` they are
    physical), IPOPT's status and iterations, and the solve's ``scale`` (``sigma`` of :meth:`CeilingOCP.scaled`)."""

    U: Array
    cost: float
    states: Array
    status: str
    iterations: int
    scale: float = 1.0

    @property
    def ok(self) -> bool:
        return self.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")


class CeilingOCP:
    """The optimal control problem of the module docstring on the design model ``m``, ``n`` decisions of ``h`` s,
    Radau IIA collocation of degree ``degree``, built once as a CasADi ``nlpsol`` with IPOPT.

    Args:
        m: the design model (S1)-(S3).
        c_max: the damping's upper bound, N s/m (the lower is 0).
        h: the decision period, s.
        n: decisions in the horizon.
        objective: ``"decay"`` (``E(H) + mean E``) or ``"sway"`` (``mean E``), each over ``E(0)``.
        degree: collocation points per decision.
        n_retained: the retained modes the problem is for, if given: must be ``m.r`` (the model's).
        forcing: None (the machine room taken at rest over the horizon, a zero forecast), or the forecast's
            coupling ``(G0_r, p, ubar_d)`` of :func:`forcing_terms`: the problem then takes the machine-room motion
            ``f = (f1, f1', f1'')`` at :meth:`forecast_times` as a parameter of each solve (module docstring,
            "The wind-aware oracle").
    """

    def __init__(
        self,
        m: DamperPointModel,
        c_max: float,
        h: float,
        n: int,
        objective: str = "decay",
        coarse: tuple[int, float] = (0, 0.0),
        degree: int = DEGREE,
        options: dict[str, Any] | None = None,
        n_retained: int | None = None,
        measure: str = "total",
        forcing: tuple[Array, Array, Array] | None = None,
    ) -> None:
        require(measure in MEASURES, "measure", measure, f"one of {MEASURES}")
        ok_f = forcing is None or (len(forcing) == 3 and np.shape(forcing[0]) == (m.r, 3)
                                   and np.shape(forcing[1]) == np.shape(forcing[2]) == (3,))  # fmt: skip
        require(ok_f, "forcing", forcing, f"None or (G0_r ({m.r}, 3), p (3,), ubar_d (3,))")
        ok_r = n_retained is None or (is_int(n_retained, 1) and int(n_retained) == m.r)
        require(ok_r, "n_retained", n_retained, f"None or the design model's retained modes, m.r = {m.r}")
        lengths = interval_lengths(c_max, h, n, coarse, objective, degree)
        import casadi as ca

        self.m, self.c_max, self.h, self.n_fine, self.objective = m, float(c_max), float(h), int(n), objective
        #: Each interval's length (s): ``n`` decisions, then ``coarse[0]`` of ``coarse[1]`` s (move blocking).
        self.lengths = lengths
        self.n = self.lengths.size
        self.horizon = float(self.lengths.sum())
        #: The largest control, ``theta(c_max)`` (:meth:`theta`).
        self.theta_max = float(self.theta(self.c_max))
        r, d = m.r, int(degree)
        nx = self.nx = 2 * r + 1
        # Scales: x = S * x_scaled; each retained mode's potential and kinetic energy is x_scaled^2, and w_d is
        # in units of the damper point's deflection at unit first-mode energy.
        self.S = S = np.concatenate(
            [np.sqrt(2 / m.lam), np.full(r, np.sqrt(2 / m.rho)), [abs(m.beta[0]) * np.sqrt(2 / m.lam[0])]]
        )
        tau, C, D, B = radau(d)
        self.tau = tau

        lam, beta, rho, c_p, g = (ca.DM(m.lam), ca.DM(m.beta), m.rho, m.c_p, m.g)
        #: The forecast's coupling (None: a zero forecast) and its parameter: ``f`` at each interval's start and
        #: collocation points, then at the horizon's end, divided by the solve's scale (:meth:`scaled`).
        self.forcing = None if forcing is None else tuple(np.asarray(a, float) for a in forcing)
        self.n_forecast = self.n * (d + 1) + 1
        P = ca.SX.sym("f", self.n_forecast, 3) if forcing is not None else None

        def forced(idx: int) -> tuple[Any, Any, Any]:
            """At forecast point ``idx``: ``G0_r f``, ``p' f`` and ``ubar_d' f`` (zeros for a zero forecast)."""
            if P is None:
                return 0, 0, 0
            G0r, pv, ub = (ca.DM(a) for a in self.forcing)  # type: ignore[union-attr]
            f = P[idx, :].T
            return ca.mtimes(G0r, f), ca.dot(pv, f), ca.dot(ub, f)

        def phys(xs: Any) -> tuple[Any, Any, Any]:
            x = xs * ca.DM(S)
            return x[:r], x[r : 2 * r], x[-1]

        def E(xs: Any) -> Any:
            eta, v, w = phys(xs)
            return 0.5 * rho * ca.sumsqr(v) + 0.5 * ca.dot(lam * eta, eta) + (w - ca.dot(beta, eta)) ** 2 / (2 * g)

        def E_weighed(xs: Any, idx: int) -> Any:
            if measure == "total" and P is None:
                return E(xs)
            eta, v, w = phys(xs)
            if measure == "total":  # the left-out modes' energy is g F^2 / 2, F = (w_d - s - p' f) / g   (S1)
                F = (w - ca.dot(beta, eta) - forced(idx)[1]) / g
                return 0.5 * rho * ca.sumsqr(v) + 0.5 * ca.dot(lam * eta, eta) + 0.5 * g * F**2
            return 0.5 * rho * v[0] ** 2 + 0.5 * lam[0] * eta[0] ** 2

        w_vars, lbw, ubw, g_eqs = [], [], [], []
        self.ix: list[NDArray[np.intp]] = []  # each node's indices in the variables
        self.iu: list[int] = []
        running = 0
        pos = 0

        def add(v: Any, lo: Any, hi: Any) -> NDArray[np.intp]:
            nonlocal pos
            w_vars.append(v)
            lbw.extend(np.broadcast_to(lo, (v.numel(),)).tolist())
            ubw.extend(np.broadcast_to(hi, (v.numel(),)).tolist())
            idx = np.arange(pos, pos + v.numel())
            pos += v.numel()
            return idx

        Xk = ca.SX.sym("X0", nx)
        self.ix.append(add(Xk, -np.inf, np.inf))
        self.ic: list[list[NDArray[np.intp]]] = []
        for k in range(self.n):
            uk = ca.SX.sym(f"theta{k}")
            self.iu.append(int(add(uk, 0.0, self.theta_max)[0]))
            Xc = []
            ic = []
            for j in range(d):
                Xkj = ca.SX.sym(f"X{k}_{j}", nx)
                ic.append(add(Xkj, -np.inf, np.inf))
                Xc.append(Xkj)
            self.ic.append(ic)
            pts = [Xk, *Xc]
            for j in range(1, d + 1):
                hk = float(self.lengths[k])
                xp = sum(C[i, j] * pts[i] for i in range(d + 1))  # hk x' at point j, scaled
                eta, v, w = phys(pts[j])
                deta, dv, dw = phys(xp)
                Gf, pf, uf = forced(k * (d + 1) + j)
                s = ca.dot(beta, eta) + pf  # w_d with the damper free: the retained modes' and the static forced
                F = (w - s) / g
                g_eqs.append((deta - hk * v) / S[:r])  # (S2), first order
                g_eqs.append((rho * dv - hk * (-c_p * v - lam * eta + beta * F + Gf)) / (rho * S[r : 2 * r]))
                # (S3) times U / (U + h / g): g U (w_d' + ubar_d' f) = s - w_d
                g_eqs.append((uk * (dw + hk * uf) * (self.h / hk) - (1 - uk) * (s - w)) / S[-1])
                running += hk * B[j] * E_weighed(pts[j], k * (d + 1) + j)
            running += hk * B[0] * E_weighed(Xk, k * (d + 1))
            X_end = sum(D[i] * pts[i] for i in range(d + 1))
            Xk = ca.SX.sym(f"X{k + 1}", nx)
            self.ix.append(add(Xk, -np.inf, np.inf))
            g_eqs.append(Xk - X_end)
        mean_E = running / self.horizon
        J = mean_E + (E_weighed(Xk, self.n_forecast - 1) if objective == "decay" else 0)
        #: The objective as the solver sees it: minus its value at no dissipation (E = E(0) = 1 throughout), times
        #: ``OBJECTIVE_SCALE``: the energy a 10-s horizon takes away is a few per cent of ``E(0)``, a difference
        #: of nearly equal numbers that the solver's tolerances would not resolve otherwise.
        self.offset = 2.0 if objective == "decay" else 1.0
        J = OBJECTIVE_SCALE * (J - self.offset)
        self.lbw, self.ubw = np.array(lbw), np.array(ubw)
        G = ca.vertcat(*g_eqs)
        self.n_g = int(G.numel())
        opts = {**IPOPT, **(options or {})}
        warm = {
            **opts, "ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-6,
            "ipopt.warm_start_mult_bound_push": 1e-6, "ipopt.warm_start_slack_bound_push": 1e-6, "ipopt.mu_init": 1e-5,
        }  # fmt: skip
        nlp = {"x": ca.vertcat(*w_vars), "f": J, "g": G} | ({} if P is None else {"p": ca.vec(P)})
        self._cold = ca.nlpsol("ceiling_cold", "ipopt", nlp, opts)
        self._warm = ca.nlpsol("ceiling_warm", "ipopt", nlp, warm)
        self._prev: dict[str, Array] | None = None
        self._sigma = 1.0  # the previous solve's scale (:meth:`scaled`)
        self._E = ca.Function("E", [Xk], [E(Xk)])

    # -------------------------------------------------------------- solving
    def theta(self, U: Any) -> Array:
        """The solver's control ``theta = g U / (g U + h)`` of the damping ``U`` (N s/m): 0 free, 1 locked."""
        gU = self.m.g * np.asarray(U, float)
        return np.asarray(gU / (gU + self.h))

    def damping(self, theta: Any) -> Array:
        """The damping ``U = h theta / (g (1 - theta))`` (N s/m) of the control ``theta``, within ``[0, c_max]``."""
        th = np.clip(np.asarray(theta, float), 0.0, self.theta_max)
        return np.asarray(np.clip(self.h * th / (self.m.g * (1.0 - th)), 0.0, self.c_max))

    def forecast_times(self, t0: float) -> Array:
        """The times (s) at which a solve from time ``t0`` takes the forecast (:attr:`n_forecast`,): each
        interval's start and collocation points, then the horizon's end."""
        return collocation_times(t0, self.lengths, self.tau)

    def scaled(self, x: Array, forecast: Array | None = None) -> tuple[Array, float]:
        """``x`` (physical) in the solver's units divided by ``sigma``, and ``sigma^2`` (J): ``sigma^2 = E(x)``,
        with a ``forecast`` (:meth:`forecast_times`' points, 3) plus the largest static energy ``sum_i (G0_r f)_i^2
        / (2 lam_i)`` of the retained modes over it (the rope may start at rest); the forecast is divided by the
        same ``sigma``, the problem being homogeneous in the state and ``f`` together."""
        e = float(energy(self.m, np.asarray(x, float)))
        if forecast is not None and self.forcing is not None:
            static = np.asarray(forecast, float) @ self.forcing[0].T  # (points, r)
            e += float(np.max(np.sum(static**2 / (2 * self.m.lam), axis=1)))
        return np.asarray(x, float) / self.S / np.sqrt(max(e, 1e-300)), e

    def reset(self) -> None:
        """Forget the previous solution (the next solve starts cold)."""
        self._prev = None

    def solve(self, x: Array, fixed_U: float | Array | None = None, forecast: Array | None = None) -> Plan:
        """The plan from the physical design-model state ``x`` (2r + 1,): warm-started from the previous solve's
        plan shifted by one decision, else cold from the damper locked. ``fixed_U`` (N s/m, a number or (n,)):
        the damping held at that instead (the objective of a feasible point; not kept for warm starts).
        ``forecast``: the machine-room motion ``f`` (:attr:`n_forecast`, 3) at :meth:`forecast_times`, for (and
        only for) a problem made with ``forcing``."""
        check_forecast(forecast, self.forcing is not None, self.n_forecast)
        x0, e = self.scaled(x, forecast)
        sigma = float(np.sqrt(max(e, 1e-300)))
        lbw, ubw = self.lbw.copy(), self.ubw.copy()
        lbw[self.ix[0]] = ubw[self.ix[0]] = x0
        if fixed_U is not None:
            U_fix = fixed_damping(fixed_U, self.n, self.c_max)
            u = self.theta(U_fix)
            lbw[self.iu] = ubw[self.iu] = u
        args: dict[str, Any] = {"lbx": lbw, "ubx": ubw, "lbg": 0.0, "ubg": 0.0}
        if forecast is not None:
            args["p"] = (np.asarray(forecast, float) / sigma).ravel(order="F")  # ca.vec is column-major
        if self._prev is not None and fixed_U is None:
            args |= self._shifted(x0, None if self.forcing is None else self._sigma / sigma)
            solver = self._warm
        else:
            args["x0"] = self._guess(x0, None if fixed_U is None else u)
            solver = self._cold
        sol = solver(**args)
        stats = solver.stats()
        w = np.asarray(sol["x"]).ravel()
        if fixed_U is None:
            self._prev = {"x": w, "lam_g": np.asarray(sol["lam_g"]).ravel(), "lam_x": np.asarray(sol["lam_x"]).ravel()}
            self._sigma = sigma
        U = self.damping(w[self.iu])
        states = np.array([w[i] for i in self.ix]) * self.S
        return Plan(
            U,
            float(sol["f"]) / OBJECTIVE_SCALE + self.offset,
            states,
            str(stats["return_status"]),
            int(stats.get("iter_count", -1)),
            sigma,
        )

    def _guess(self, x0: Array, u: Array | None) -> Array:  # (the free design model, also for a forced one)
        """A cold start: the design model simulated from ``x0`` with the controls ``u`` (None: the best passive
        damper, ``omega_1 g U = 1``), the collocation points on the chords."""
        if u is None:
            u = np.full(self.n, float(self.theta(1.0 / (np.sqrt(self.m.lam[0] / self.m.rho) * self.m.g))))
        xs = [x0 * self.S]
        for k in range(self.n):
            xs.append(simulate(self.m, xs[-1], self.damping(u[k : k + 1]), float(self.lengths[k]))[-1])
        xs_s = np.array(xs) / self.S
        w = np.zeros(self.lbw.size)
        for k in range(self.n):
            w[self.ix[k]] = xs_s[k]
            w[self.iu[k]] = u[k]
            for j, ic in enumerate(self.ic[k]):
                w[ic] = xs_s[k] + self.tau[j + 1] * (xs_s[k + 1] - xs_s[k])
        w[self.ix[-1]] = xs_s[-1]
        return w

    def _shifted(self, x0: Array, alpha: float | None = None) -> dict[str, Array]:
        """The previous solution one decision on, rescaled to unit start energy (or by ``alpha``, the previous
        scale over this one, for a forced problem): the fine intervals shifted by one, the last of them from the
        first coarse one (or the end state, without coarse intervals), the coarse ones kept (0.1 s off in time,
        within their length)."""
        assert self._prev is not None
        w, lam_g, lam_x = (self._prev[k] for k in ("x", "lam_g", "lam_x"))
        nx = self.nx
        per_w = self.ix[2][0] - self.ix[1][0]  # variables per interval: u_k, X_k1 .. X_kd, X_{k+1}
        per_g = self.n_g // self.n
        ws, ls, lxs = w.copy(), lam_g.copy(), lam_x.copy()
        # the variables are X0 | interval 0 | interval 1 | ...: interval k starts at nx + k per_w
        nf = self.n_fine
        end_w, end_g = nx + (nf - 1) * per_w, (nf - 1) * per_g
        ws[:end_w] = w[per_w : end_w + per_w]
        lxs[:end_w] = lam_x[per_w : end_w + per_w]
        ls[:end_g] = lam_g[per_g : end_g + per_g]
        node = w[end_w + per_w - nx : end_w + per_w]  # the old end of the fine part
        k_next = nf if self.n > nf else nf - 1
        ws[end_w : end_w + per_w] = np.concatenate([[w[self.iu[k_next]]], np.tile(node, len(self.ic[0])), node])
        if alpha is None:
            alpha = 1.0 / np.sqrt(max(float(self._E(ws[:nx])), 1e-300))
        scale = np.full(ws.size, alpha)
        scale[self.iu] = 1.0
        ws *= scale
        ws[self.ix[0]] = x0
        return {"x0": ws, "lam_g0": ls * alpha, "lam_x0": lxs * alpha**2}


def make_ocp(
    config: EnvConfig,
    model: DamperPointModel | None,
    objective: str,
    horizon_s: float,
    n_retained: int | None = None,
    degree: int = DEGREE,
    coarse_s: float = COARSE_S,
    measure: str = "total",
    forecast: str = "zero",
) -> CeilingOCP:
    """The OCP of a horizon of ``horizon_s`` s on ``config``'s decisions: the first :data:`FINE_S` s one interval per
    decision, the rest in intervals of ``coarse_s`` s (rounded to whole intervals). ``model``: the design model, or
    None for :func:`~ropesway_gym.control.observer.damper_point_model` of ``config`` with ``n_retained`` modes (None:
    :data:`N_RETAINED`); given both, ``n_retained`` must be the model's. ``forecast``: ``"zero"`` (the machine
    room at rest over the horizon) or ``"exact"`` (its motion a parameter of each solve, :func:`forcing_terms`)."""
    require(is_finite(horizon_s) and horizon_s > 0, "horizon_s", horizon_s, "a finite number > 0 s")
    require(is_finite(coarse_s) and coarse_s > 0, "coarse_s", coarse_s, "a finite number > 0 s")
    require(forecast in FORECASTS, "forecast", forecast, f"one of {FORECASTS}")
    modal = modal_form(plant_model(config)) if model is None or forecast == "exact" else None
    if model is None:
        assert modal is not None
        r = check_n_retained(N_RETAINED if n_retained is None else n_retained, modal.n_modes)
        model = damper_point_model(config, r, modal)
    forcing = None if modal is None or forecast == "zero" else forcing_terms(modal, model.r)
    h = config.decision_period
    n_fine, n_coarse = horizon_grid(h, horizon_s, coarse_s)
    return CeilingOCP(
        model,
        config.c_max,
        h,
        n_fine,
        objective,
        coarse=(n_coarse, coarse_s),
        degree=degree,
        n_retained=n_retained,
        measure=measure,
        forcing=forcing,
    )


def horizon_grid(h: float, horizon_s: float, coarse_s: float) -> tuple[int, int]:
    """A horizon of ``horizon_s`` s in intervals: the first :data:`FINE_S` s one per decision of ``h`` s, the rest
    of ``coarse_s`` s each (rounded to whole intervals): ``(n_fine, n_coarse)``."""
    n_fine = max(1, min(round(FINE_S / h), round(horizon_s / h)))
    return n_fine, max(0, round((horizon_s - n_fine * h) / coarse_s))


def forcing_terms(modal: ModalForm, n_retained: int) -> tuple[Array, Array, Array]:
    """The machine room's motion ``f = (f1, f1', f1'')`` in the design model (module docstring, "The wind-aware
    oracle"): ``G0_r`` (r, 3), the retained modes' forcing (the first ``r`` rows of (M)'s ``G0``); ``p`` (3,), the
    left-out modes' static deflection at the damper, ``sum_{j > r} beta_j G0_j / lam_j``; ``ubar_d`` (3,), the
    velocity of the line joining the rope's ends at the damper, ``ubar_t(y_d) = ubar_d' f``
    (:attr:`~ropesway_gym.physics.statespace.ModalForm.ubar_d`)."""
    r = check_n_retained(n_retained, modal.n_modes)
    p = modal.beta[r:] @ (modal.G0[r:] / modal.lam[r:, None])
    return modal.G0[:r].copy(), np.asarray(p, float), np.asarray(modal.ubar_d, float)


# ---------------------------------------------------------------------------------------------- the paper plant
class ModalOCP:
    """The OCP of the module docstring on a plant's own modal form (M) (:mod:`ropesway_gym.physics.statespace`),
    all its ``N`` modes kept: the design model of the paper's 2-mode plant, where no mode is left out for a static
    correction (module docstring, "The paper plant"). With ``x = (eta, eta')``,

        rho eta'' + c_p eta' + diag(lam) eta + U beta (beta' eta') = (G0 + U G1) f,                         (M)

    bilinear in ``U`` and ``(x, f)``; the control is ``u = U / c_max`` in ``[0, 1]`` (on the paper plant the damper's
    rate ``c_max beta' beta / rho`` is 0.8 /s: not stiff). The same collocation, horizon, objectives, measures,
    scaling and forecasts as :class:`CeilingOCP`, whose interface it has (``solve``, ``forecast_times``, ``S``,
    ``n_fine``, ``forcing``: ``(G0, G1)`` for the exact forecast, None for the zero one).
    """

    def __init__(
        self,
        modal: ModalForm,
        c_max: float,
        h: float,
        n: int,
        objective: str = "sway",
        coarse: tuple[int, float] = (0, 0.0),
        degree: int = DEGREE,
        measure: str = "total",
        forecast: str = "zero",
        options: dict[str, Any] | None = None,
    ) -> None:
        require(measure in MEASURES, "measure", measure, f"one of {MEASURES}")
        require(forecast in FORECASTS, "forecast", forecast, f"one of {FORECASTS}")
        lengths = interval_lengths(c_max, h, n, coarse, objective, degree)
        import casadi as ca

        self.modal, self.c_max, self.h, self.n_fine, self.objective = modal, float(c_max), float(h), int(n), objective
        self.lengths = lengths
        self.n = self.lengths.size
        self.horizon = float(self.lengths.sum())
        N, d = modal.n_modes, int(degree)
        self.nx = nx = 2 * N
        lam, beta, rho, c_p = np.asarray(modal.lam, float), np.asarray(modal.beta, float), modal.rho, modal.c_p
        #: Scales: ``x = S * x_scaled``, each mode's potential and kinetic energy ``x_scaled^2``.
        self.S = S = np.concatenate([np.sqrt(2 / lam), np.full(N, np.sqrt(2 / rho))])
        self.forcing = None if forecast == "zero" else (np.asarray(modal.G0, float), np.asarray(modal.G1, float))
        self.tau, C, D, B = radau(d)
        self.n_forecast = self.n * (d + 1) + 1
        P = ca.SX.sym("f", self.n_forecast, 3)
        G0, G1, L, b, Sd = ca.DM(modal.G0), ca.DM(modal.G1), ca.DM(lam), ca.DM(beta), ca.DM(S)

        def E_weighed(xs: Any) -> Any:
            x = xs * Sd
            eta, v = x[:N], x[N:]
            if measure == "first":
                return 0.5 * rho * v[0] ** 2 + 0.5 * lam[0] * eta[0] ** 2
            return 0.5 * rho * ca.sumsqr(v) + 0.5 * ca.dot(L * eta, eta)

        w_vars, lbw, ubw, g_eqs = [], [], [], []
        self.ix: list[NDArray[np.intp]] = []  # the nodes' indices in the variables
        self.ic: list[NDArray[np.intp]] = []  # the collocation points'
        self.iu: list[int] = []
        pos = 0

        def add(v: Any, lo: float, hi: float) -> NDArray[np.intp]:
            nonlocal pos
            w_vars.append(v)
            lbw.extend([lo] * v.numel())
            ubw.extend([hi] * v.numel())
            pos += v.numel()
            return np.arange(pos - v.numel(), pos)

        Xk = ca.SX.sym("X0", nx)
        self.ix.append(add(Xk, -np.inf, np.inf))
        running = 0
        for k in range(self.n):
            uk = ca.SX.sym(f"u{k}")
            self.iu.append(int(add(uk, 0.0, 1.0)[0]))
            pts = [Xk]
            for j in range(d):
                pts.append(ca.SX.sym(f"X{k}_{j}", nx))
                self.ic.append(add(pts[-1], -np.inf, np.inf))
            hk, U = float(self.lengths[k]), self.c_max * uk
            for j in range(1, d + 1):
                dx = sum(C[i, j] * pts[i] for i in range(d + 1)) * Sd  # hk x' at point j
                x = pts[j] * Sd
                eta, v = x[:N], x[N:]
                f = P[k * (d + 1) + j, :].T
                force = -c_p * v - L * eta - U * b * ca.dot(b, v) + ca.mtimes(G0 + U * G1, f)  # (M)
                g_eqs.append((dx[:N] - hk * v) / S[:N])
                g_eqs.append((rho * dx[N:] - hk * force) / (rho * S[N:]))
                running += hk * B[j] * E_weighed(pts[j])
            running += hk * B[0] * E_weighed(Xk)
            X_end = sum(D[i] * pts[i] for i in range(d + 1))
            Xk = ca.SX.sym(f"X{k + 1}", nx)
            self.ix.append(add(Xk, -np.inf, np.inf))
            g_eqs.append(Xk - X_end)
        J = running / self.horizon + (E_weighed(Xk) if objective == "decay" else 0)
        self.lbw, self.ubw = np.array(lbw), np.array(ubw)
        opts = {**IPOPT, **(options or {})}
        nlp = {"x": ca.vertcat(*w_vars), "f": OBJECTIVE_SCALE * J, "g": ca.vertcat(*g_eqs), "p": ca.vec(P)}
        self._solver = ca.nlpsol("ceiling_modal", "ipopt", nlp, opts)
        self._prev: tuple[Array, float] | None = None

    def forecast_times(self, t0: float) -> Array:
        """As :meth:`CeilingOCP.forecast_times`."""
        return collocation_times(t0, self.lengths, self.tau)

    def reset(self) -> None:
        """Forget the previous solution (the next solve starts cold)."""
        self._prev = None

    def scaled(self, x: Array, forecast: Array | None) -> tuple[Array, float]:
        """``x`` in the solver's units over ``sigma``, and ``sigma^2`` (J): (M)'s energy of ``x`` plus, with a
        forecast, the largest static energy ``sum_i (G0 f)_i^2 / (2 lam_i)`` over it (as :meth:`CeilingOCP.scaled`)."""
        N, x = self.modal.n_modes, np.asarray(x, float)
        e = 0.5 * self.modal.rho * float(x[N:] @ x[N:]) + 0.5 * float(np.sum(self.modal.lam * x[:N] ** 2))
        if forecast is not None and self.forcing is not None:
            static = np.asarray(forecast, float) @ self.forcing[0].T
            e += float(np.max(np.sum(static**2 / (2 * self.modal.lam), axis=1)))
        return x / self.S / np.sqrt(max(e, 1e-300)), e

    def solve(self, x: Array, fixed_U: float | Array | None = None, forecast: Array | None = None) -> Plan:
        """The plan from the modal state ``x = (eta, eta')`` (2N,), as :meth:`CeilingOCP.solve`: warm-started from
        the previous plan shifted by one decision (its primal point), else cold from the damper at ``c_max``."""
        check_forecast(forecast, self.forcing is not None, self.n_forecast)
        require(np.shape(x) == (self.nx,), "x", np.shape(x), f"the modal state (eta, eta'): ({self.nx},)")
        x0, e = self.scaled(x, forecast)
        sigma = float(np.sqrt(max(e, 1e-300)))
        lbw, ubw = self.lbw.copy(), self.ubw.copy()
        lbw[self.ix[0]] = ubw[self.ix[0]] = x0
        if fixed_U is not None:
            U_fix = fixed_damping(fixed_U, self.n, self.c_max)
            lbw[self.iu] = ubw[self.iu] = U_fix / self.c_max
        f = np.zeros((self.n_forecast, 3)) if forecast is None else np.asarray(forecast, float) / sigma
        if self._prev is not None and fixed_U is None:
            w0 = self._shifted(x0, sigma)
        else:
            w0 = np.zeros(self.lbw.size)  # a cold start: the state held, the damper at c_max (the best passive)
            for idx in self.ix + self.ic:
                w0[idx] = x0
            w0[self.iu] = 1.0 if fixed_U is None else lbw[self.iu]
        sol = self._solver(x0=w0, lbx=lbw, ubx=ubw, lbg=0.0, ubg=0.0, p=f.ravel(order="F"))
        stats = self._solver.stats()
        w = np.asarray(sol["x"]).ravel()
        if fixed_U is None:
            self._prev = (w, sigma)
        return Plan(
            self.c_max * np.clip(w[self.iu], 0.0, 1.0),
            float(sol["f"]) / OBJECTIVE_SCALE,
            np.array([w[i] for i in self.ix]) * self.S,
            str(stats["return_status"]),
            int(stats.get("iter_count", -1)),
            sigma,
        )

    def _shifted(self, x0: Array, sigma: float) -> Array:
        """The previous primal point one decision on, in this solve's scale: the fine intervals shifted by one, the
        last of them repeating the old end of the fine part, the coarse ones kept."""
        assert self._prev is not None
        w, old_sigma = self._prev
        ws = w * (old_sigma / sigma)
        ws[self.iu] = w[self.iu]
        per = self.ix[2][0] - self.ix[1][0]  # variables per interval: u_k, the collocation points, X_{k+1}
        nx, nf = self.nx, self.n_fine
        end = nx + (nf - 1) * per
        ws[:end] = ws[per : end + per]
        if nf > 1:
            ws[end : end + per] = ws[end - per : end]
        ws[self.ix[0]] = x0
        return ws


def make_modal_ocp(
    config: EnvConfig,
    modal: ModalForm,
    objective: str,
    horizon_s: float,
    degree: int = DEGREE,
    coarse_s: float = COARSE_S,
    measure: str = "total",
    forecast: str = "zero",
) -> ModalOCP:
    """:class:`ModalOCP` on ``modal`` (the plant's modal form) over ``horizon_s`` s, on the grid of :func:`make_ocp`."""
    require(is_finite(horizon_s) and horizon_s > 0, "horizon_s", horizon_s, "a finite number > 0 s")
    require(is_finite(coarse_s) and coarse_s > 0, "coarse_s", coarse_s, "a finite number > 0 s")
    n_fine, n_coarse = horizon_grid(config.decision_period, horizon_s, coarse_s)
    return ModalOCP(modal, config.c_max, config.decision_period, n_fine, objective, (n_coarse, coarse_s), degree,
                    measure, forecast)  # fmt: skip


def whole_plant(config: EnvConfig) -> bool:
    """Whether the ceiling's design model of ``config`` is its plant's whole modal form (:class:`ModalOCP`): the
    paper's Galerkin model, whose few modes are all kept; else the damper-point model of :class:`CeilingOCP`."""
    return config.plant == "paper"


def retained(config: EnvConfig, n_retained: int | None) -> int:
    """The design model's modes on ``config``'s plant: all of the paper plant's (``n_retained`` None or that
    number), else ``n_retained`` (None: :data:`N_RETAINED`) checked by :func:`check_n_retained`."""
    n_modes = plant_model(config).n_modes
    if whole_plant(config):
        ok = n_retained is None or (is_int(n_retained, 1) and int(n_retained) == n_modes)
        require(ok, "n_retained", n_retained, f"None or {n_modes} (the paper plant's modes, all kept)")
        return int(n_modes)
    return check_n_retained(N_RETAINED if n_retained is None else n_retained, n_modes)


def modal_state(core: RopeSwayCore) -> Array:
    """Rope 0's modal state ``(eta, eta')`` (2N,) of ``core``'s plant: the state of :class:`ModalOCP`."""
    require(not core.moving, "scenario", core.config.scenario_spec.name, "a scenario with the car at rest")
    z = core.plant.z[0]
    return np.concatenate([z[0], z[1]])


# ---------------------------------------------------------------------------------------------- episodes
@dataclass(frozen=True)
class Episode:
    """One oracle episode: per decision (after it) ``t`` (s), ``q1`` (``info["q"][:, 0]``), ``sway_mid`` (m),
    ``damping`` (applied, N s/m) and the solver's ``iterations`` and ``ok``; its ``wall`` time (s)."""

    seed: int
    t: Array
    q1: Array
    sway_mid: Array
    damping: Array
    iterations: NDArray[np.int64]
    ok: NDArray[np.bool_]
    wall: float


def run_episode(
    task: Task,
    seed: int,
    horizon_s: float | None = None,
    objective: str | None = None,
    say: Callable[[str], Any] = print,
    n_retained: int | None = None,
    degree: int = DEGREE,
    coarse_s: float = COARSE_S,
    measure: str | None = None,
    forecast: str = "zero",
) -> Episode:
    """One episode of ``task`` (its length) on :func:`oracle_config` of its config, seeded ``seed``: each decision
    the true state (:func:`design_state`), the OCP's plan over ``horizon_s`` warm-started from the last, its first
    damping applied (``horizon_s`` None: :func:`task_horizon`). ``objective``: None for the task's (:data:`OBJECTIVES`,
    ``"decay"`` for a free decay);
    ``n_retained``: the design model's retained modes (None: :func:`retained`'s; the paper plant keeps all its
    modes, :class:`ModalOCP`); ``degree``, ``coarse_s``: the OCP's collocation degree and
    coarse interval (:func:`make_ocp`); ``measure``: what the objective weighs (:data:`MEASURES`; None: the task's,
    :data:`DEFAULT_MEASURE`, else ``"total"``); ``forecast``: what the oracle is told of the machine room's motion
    over its horizon (:data:`FORECASTS`; ``"exact"``: the episode's own, read from the plant's disturbance)."""
    from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv

    cfg = oracle_config(task.config)
    horizon_s = task_horizon(task.name) if horizon_s is None else horizon_s
    obj = objective or OBJECTIVES.get(task.name, "decay" if task.metric == "zeta_eq" else "sway")
    t0 = time.perf_counter()
    env = RopeSwayVectorEnv(1, task.steps, config=cfg)
    env.reset(seed=int(seed))
    core = env.core
    modal = modal_form(core.plant_model)
    r = retained(cfg, n_retained)
    what = DEFAULT_MEASURE.get(task.name, "total") if measure is None else measure
    ocp: CeilingOCP | ModalOCP
    if whole_plant(cfg):
        ocp = make_modal_ocp(cfg, modal, obj, horizon_s, degree, coarse_s, what, forecast)

        def state() -> Array:
            return modal_state(core)

    else:
        model = damper_point_model(cfg, r, modal)
        ocp = make_ocp(cfg, model, obj, horizon_s, r, degree, coarse_s, what, forecast)

        def state() -> Array:
            return design_state(core, modal, r)

    n = task.steps
    rec = {k: np.full(n, np.nan) for k in ("t", "q1", "sway_mid", "damping")}
    its, ok = np.zeros(n, np.int64), np.zeros(n, bool)
    next_say = PROGRESS_S
    for k in range(n):
        plan = ocp.solve(state(), forecast=_forecast(ocp, core))
        its[k], ok[k] = plan.iterations, plan.ok
        _, _, terminated, _, info = env.step(np.array([[plan.U[0]]], np.float32))
        for key, v in (("t", info["t"][0]), ("q1", info["q"][0, 0]), ("sway_mid", info["sway_mid"][0])):
            rec[key][k] = v
        rec["damping"][k] = info["damping"][0]
        if terminated[0]:
            say(f"  {task.name} seed {seed}: numerical blow-up at t = {rec['t'][k]:.1f} s")
            break
        if rec["t"][k] >= next_say - 1e-9:
            next_say += PROGRESS_S
            j = slice(max(0, k - round(PROGRESS_S / cfg.decision_period)), k + 1)
            peak = np.nanmax(np.abs(rec["sway_mid"][j]))
            say(f"  {task.name} seed {seed}: t = {rec['t'][k]:.0f} s, |sway_mid| max {peak:.3f} m, "
                f"mean U {np.nanmean(rec['damping'][j]) / 1e3:.1f} kN s/m, {its[j].mean():.1f} iterations/solve, "
                f"{(~ok[j]).sum()} not converged, {time.perf_counter() - t0:.0f} s wall")  # fmt: skip
    env.close()
    return Episode(int(seed), rec["t"], rec["q1"], rec["sway_mid"], rec["damping"], its, ok, time.perf_counter() - t0)


def _forecast(ocp: CeilingOCP | ModalOCP, core: RopeSwayCore) -> Array | None:
    """The machine room's motion ``f`` (ocp.n_forecast, 3) at the OCP's forecast times from rope 0's time now, as
    its plant will see it (None for a problem without forcing)."""
    if ocp.forcing is None:
        return None
    f = core.plant.disturbances(ocp.forecast_times(float(core.plant.t[0]))[None, :])[0]
    require(f.shape[1] == 3, "disturbance", core.plant.disturbances.disturbances[0], "one moving the machine room only")
    return np.asarray(f, float)


def score(task: Task, ep: Episode) -> float:
    """The task's metric of an episode as :func:`ropesway_gym.evaluation.episodes.score_task` computes it:
    ``zeta_eq`` of ``q1`` over the window (at the plant's first natural frequency), or the steady RMS of
    ``sway_mid`` there."""
    cfg = task.config
    t = cfg.decision_period * np.arange(1, task.steps + 1)
    if task.metric == "zeta_eq":
        w1 = 2 * np.pi * float(plant_model(cfg).natural_frequencies[0])
        return float(equivalent_damping(t, ep.q1, w1, task.window).zeta_eq)
    require(task.metric == "steady_rms", "task", task.name, "a task scored by zeta_eq or steady_rms")
    return float(steady_rms(t, ep.sway_mid, task.window))


def ceiling_seeds(task_name: str, episodes: int | None) -> list[int]:
    """The ceiling's episodes on ``task_name``: the benchmark's first ``episodes`` test seeds (None:
    :data:`DEFAULT_EPISODES`), at most as many as it has."""
    from ropesway_gym.experiments.bench import BENCH

    first, available = BENCH[task_name].test
    n_ep = DEFAULT_EPISODES[task_name] if episodes is None else int(episodes)
    return list(range(first, first + min(n_ep, available)))


def task_horizon(task_name: str) -> float:
    """The ceiling's horizon (s) on ``task_name`` by default: :data:`HORIZON`'s, else :data:`DEFAULT_HORIZON`."""
    return HORIZON.get(task_name, DEFAULT_HORIZON)


def run_ceiling(
    task_name: str,
    episodes: int | None = None,
    horizon_s: float | None = None,
    quick: bool = False,
    say: Callable[[str], Any] = print,
    n_retained: int | None = None,
    measure: str | None = None,
    store: Path | None = None,
    forecast: str = "zero",
) -> dict[str, Any]:
    """The ceiling on a task of :data:`OBJECTIVES`: ``episodes`` (None: :data:`DEFAULT_EPISODES`) episodes on the
    benchmark's first test seeds (:data:`ropesway_gym.experiments.bench.BENCH`), ``quick``: its shortened task
    (60 s), over a horizon of ``horizon_s`` s (None: :func:`task_horizon`), with ``n_retained`` retained modes in
    the design model (None: :func:`retained`'s), the objective weighing ``measure`` (None:
    :data:`DEFAULT_MEASURE`) and the machine room's motion over the horizon told as ``forecast``
    (:data:`FORECASTS`). Returns the task, metric, window, seeds, horizon, retained modes, measure, per episode
    the metric (``values``), the mean damping (N s/m), the solver's mean iterations and unconverged solves, and the
    wall times (s).

    ``store``: a JSON file of finished episodes (:func:`episode_key`). Each episode is written there as it ends and
    an episode already there is read instead of run, so that a run cut off resumes at the episode it was in."""
    from ropesway_gym.experiments.bench import BENCH

    require(task_name in OBJECTIVES, "task_name", task_name, f"one of {sorted(OBJECTIVES)}")
    require(episodes is None or is_int(episodes, 1), "episodes", episodes, "None or an integer >= 1")
    horizon_s = task_horizon(task_name) if horizon_s is None else horizon_s
    b = BENCH[task_name]
    task = b.run_task(quick)
    r = retained(oracle_config(task.config), n_retained)
    what = DEFAULT_MEASURE[task_name] if measure is None else measure
    require(what in MEASURES, "measure", measure, f"None or one of {MEASURES}")
    require(forecast in FORECASTS, "forecast", forecast, f"one of {FORECASTS}")
    seeds = ceiling_seeds(task_name, episodes)
    say(f"{task_name}: {len(seeds)} episode(s) of {task.seconds:g} s, horizon {horizon_s:g} s, {r} retained modes, "
        f"measure {what}, forecast {forecast}, seeds {seeds}")  # fmt: skip
    t0 = time.perf_counter()
    done = json.loads(store.read_text()) if store is not None and store.is_file() else {}
    eps = []
    for s in seeds:
        key = episode_key(task_name, quick, horizon_s, r, what, s, forecast)
        if key in done:
            eps.append(done[key])
            say(f"{task_name} seed {s}: {task.metric} = {done[key]['value']:.5g}, read from {store}")
            continue
        ep = run_episode(task, s, horizon_s, OBJECTIVES[task_name], say, r, measure=what, forecast=forecast)
        eps.append({"value": score(task, ep), "mean_damping": float(np.nanmean(ep.damping)),
                    "iterations": float(ep.iterations.mean()), "not_converged": int((~ep.ok).sum()),
                    "wall_s": ep.wall})  # fmt: skip
        say(f"{task_name} seed {s}: {task.metric} = {eps[-1]['value']:.5g}, mean U "
            f"{eps[-1]['mean_damping'] / 1e3:.1f} kN s/m, {ep.wall:.0f} s wall")  # fmt: skip
        if store is not None:
            done[key] = eps[-1]
            tmp = store.with_name(store.name + ".tmp")
            tmp.write_text(json.dumps(done, indent=1) + "\n")
            tmp.replace(store)
    values = [e["value"] for e in eps]
    return {
        "task": task_name, "metric": task.metric, "window": list(task.window), "seconds": task.seconds,
        "quick": bool(quick), "horizon_s": float(horizon_s), "n_retained": r, "objective": OBJECTIVES[task_name],
        "measure": what, "forecast": forecast, "seeds": seeds,
        "values": values, "mean": float(np.mean(values)),
        "mean_damping": [e["mean_damping"] for e in eps],
        "iterations": [e["iterations"] for e in eps],
        "not_converged": [e["not_converged"] for e in eps],
        "wall_s": [e["wall_s"] for e in eps], "wall_total_s": time.perf_counter() - t0,
    }  # fmt: skip


def episode_key(
    task_name: str, quick: bool, horizon_s: float, n_retained: int, measure: str, seed: int, forecast: str = "zero"
) -> str:
    """The name of one ceiling episode in :func:`run_ceiling`'s ``store``: everything its value depends on (the
    zero forecast's episodes keep the names they had before there was a choice)."""
    setting = f"quick={bool(quick)} horizon={float(horizon_s):g} r={int(n_retained)} measure={measure}"
    setting += "" if forecast == "zero" else f" forecast={forecast}"
    return f"{task_name} {setting} seed={int(seed)}"


#: The device's impairments removed one at a time (:func:`impairments`): a name and the config changes.
IMPAIRMENTS: dict[str, dict[str, Any]] = {
    "nominal (noise, 10 Hz filter, 5-sample delay)": {},
    "no noise": {"noise": "none"},
    "no noise, no delay": {"noise": "none", "delay_steps": 0},
    "no noise, no filter": {"noise": "none", "cutoff_hz": None},
    "oracle env (no noise, filter or delay)": {"noise": "none", "delay_steps": 0, "cutoff_hz": None},
}


def impairments(
    task_name: str,
    policy: str = "negative_stiffness",
    episodes: int | None = None,
    quick: bool = False,
    say: Callable[[str], Any] = print,
) -> dict[str, Any]:
    """What perfect information is worth to a classical law: the reference ``policy`` (its defaults, tuned on the
    nominal ``decay_1m``) on ``task_name`` with the device's impairments removed one at a time
    (:data:`IMPAIRMENTS`), on the ceiling's seeds (:func:`run_ceiling`). The last row is the env the oracle acts on
    (:func:`oracle_config`, in the env's own action space). Returns per impairment the metric per episode, its mean
    and the mean damping (N s/m)."""
    from ropesway_gym.control.policies import make_reference
    from ropesway_gym.evaluation.episodes import score_task
    from ropesway_gym.experiments.bench import BENCH

    require(task_name in OBJECTIVES, "task_name", task_name, f"one of {sorted(OBJECTIVES)}")
    require(episodes is None or is_int(episodes, 1), "episodes", episodes, "None or an integer >= 1")
    b = BENCH[task_name]
    task = b.run_task(quick)
    seeds = ceiling_seeds(task_name, episodes)
    rows: dict[str, Any] = {}
    for name, change in IMPAIRMENTS.items():
        cfg = task.config.replace(**change)
        t0 = time.perf_counter()
        sc = score_task(task, make_reference(policy, cfg), seeds, config=cfg)
        rows[name] = {"values": [float(v) for v in sc.values], "mean": float(np.mean(sc.values)),
                      "mean_damping": float(np.mean(sc.mean_damping))}  # fmt: skip
        say(f"{task_name}, {policy}, {name}: {task.metric} {rows[name]['mean']:.5g}, mean U "
            f"{rows[name]['mean_damping'] / 1e3:.0f} kN s/m, {time.perf_counter() - t0:.0f} s")  # fmt: skip
    return {"task": task_name, "policy": policy, "metric": task.metric, "quick": bool(quick), "seeds": seeds,
            "rows": rows}  # fmt: skip


# ---------------------------------------------------------------------------------------------- the report
def markdown(
    results: Sequence[dict[str, Any]], impaired: Sequence[dict[str, Any]] = (), against: Sequence[str] = ()
) -> str:
    """``ceiling.md``: a table of the results of :func:`run_ceiling`, with what the numbers are, and one of
    :func:`impairments` per task in ``impaired``."""
    lines = [
        "# The semi-active ceiling (an oracle reference)",
        "",
        "Receding-horizon optimal damping `U(t) in [0, c_max]` (CasADi + IPOPT, direct collocation on the design "
        "model (S1)-(S3) of `control/observer.py`: `r` retained modes and the damper point with the static "
        "correction), "
        "re-solved every 0.1-s decision from the plant's TRUE state, applied to the full converged plant without "
        "sensor noise, actuator filter or delay (`ropesway_gym.experiments.ceiling`); on the paper plant "
        "(`paper_disturbed`) the design model is the plant's own 2-mode modal form (M), nothing left out "
        "(`ModalOCP`, r = 2). `forecast`: what the oracle "
        "is told of the machine room's motion over its horizon: `zero` (nothing: the ceiling of causal semi-active "
        "control with a perfect state, not a strict upper bound under wind) or `exact` (the episode's own future "
        "motion: the wind-aware oracle, a bound on what any damper law could do on that episode, up to IPOPT's local "
        "optimum and the design model). The noise-free `decay_1m` is deterministic: one episode is its value.",
        "",
        "| task | metric | objective weighs | forecast | horizon (s) | retained modes r | episodes | value per episode "
        "| mean | mean U (kN s/m) | wall (s) | IPOPT iterations/solve | unconverged solves |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        vals = ", ".join(f"{v:.5g}" for v in r["values"])
        lines.append(
            f"| {r['task']}{' (quick)' if r['quick'] else ''} | {r['metric']} over {r['window'][0]:g}-"
            f"{r['window'][1]:g} s | {MEASURE_LABEL[r.get('measure', 'total')]} | {r.get('forecast', 'zero')} |"
            f" {r['horizon_s']:g} |"
            f" {r.get('n_retained', N_RETAINED)} |"
            f" {len(r['seeds'])} (seeds {r['seeds'][0]}-{r['seeds'][-1]})"
            f" | {vals} | {r['mean']:.5g} | {np.mean(r['mean_damping']) / 1e3:.1f} | {r['wall_total_s']:.0f} | "
            f"{np.mean(r['iterations']):.1f} | {sum(r['not_converged'])} |"
        )
    runs = "; ".join(
        f"`python -m ropesway_gym.experiments.ceiling --tasks {r['task']} --episodes {len(r['seeds'])}"
        + ("" if int(r.get("n_retained", N_RETAINED)) == default_modes(r["task"]) else f" --modes {r['n_retained']}")
        + ("" if float(r["horizon_s"]) == task_horizon(r["task"]) else f" --horizon {r['horizon_s']:g}")
        + ("" if r.get("forecast", "zero") == "zero" else f" --forecast {r['forecast']}")
        + (
            ""
            if r.get("measure", DEFAULT_MEASURE.get(r["task"])) == DEFAULT_MEASURE.get(r["task"])
            else f" --measure {r['measure']}"
        )
        + f"{' --quick' if r['quick'] else ''} --out baselines/results`"
        for r in results
    )
    lines += ["", f"Reproduce: {runs} (needs `casadi`; a cut-off run resumes from `{EPISODES_FILE}`)."]
    for imp in impaired:
        lines += [
            "",
            f"## {imp['task']}{' (quick)' if imp['quick'] else ''}: what perfect information is worth to "
            f"`{imp['policy']}`",
            "",
            "The law with its defaults (tuned on the nominal `decay_1m`), the device's impairments removed one at a "
            f"time, on the seeds above ({imp['seeds'][0]}-{imp['seeds'][-1]}). The last row is the env the oracle "
            "acts on.",
            "",
            f"| device | {imp['metric']} per episode | mean | mean U (kN s/m) |",
            "|---|---|---|---|",
        ]
        for name, row in imp["rows"].items():
            vals = ", ".join(f"{v:.5g}" for v in row["values"])
            lines.append(f"| {name} | {vals} | {row['mean']:.5g} | {row['mean_damping'] / 1e3:.0f} |")
    if impaired:
        runs = "; ".join(
            f"`python -m ropesway_gym.experiments.ceiling --tasks {imp['task']} --episodes {len(imp['seeds'])}"
            f"{' --quick' if imp['quick'] else ''} --impairments-only --out baselines/results`"
            for imp in impaired
        )
        lines += ["", f"Reproduce: {runs}."]
    if against:
        lines += [*against, "", "Made from the committed results by `python -m ropesway_gym.experiments.ceiling "
                  "--report-only --out baselines/results`."]  # fmt: skip
    return "\n".join(lines) + "\n"


def default_modes(task_name: str) -> int:
    """The design model's modes on ``task_name`` by default (:func:`retained`)."""
    from ropesway_gym.experiments.bench import BENCH

    return retained(oracle_config(BENCH[task_name].task.config), None)


#: The learned study's set-ups whose runs are set against the ceiling: the recipes of each task (issue 30).
RECIPES = {"decay_1m": ("decay_clone_long", "decay_clone_search", "decay_clone_final", "decay_estimate_final"),
           "wind_1200s": ("wind_clone_long", "wind_clone_final"),
           "paper_disturbed": ("paper", "paper_room", "paper_decay_rate")}  # fmt: skip
#: The name a ceiling task's episodes have in the learned study's records, where it differs (the study's ``paper``
#: set-ups test on the ``disturbed_random`` scenario at the benchmark's seeds and configuration,
#: ``tests/test_ceiling.py``).
RECORD_TASK = {"paper_disturbed": "disturbed_random"}


def fractions(results: Sequence[dict[str, Any]], board: dict[str, Any], records: Path | None = None) -> list[str]:
    """Every row of the leaderboard (``board``: ``leaderboard.json``'s dict) on the ceiling's tasks, and the runs of
    the learned study's recipe for it (``records``: ``learned_study_runs/``, if given), as a fraction of the ceiling
    (Markdown lines). On the seeds the ceiling ran: a row's values on those of its test seeds (the noise-free decay's
    oracle is the same on every seed, so there its one episode stands for all ten). ``of the ceiling``: the row's
    ``zeta_eq`` over the ceiling's (a decay), or the share of the best passive damper's sway the row takes away over
    the share the ceiling takes away (a sway: 1 = the ceiling's reduction, 0 = the passive damper's sway); for a
    decay also ``of the room above passive``, ``(x - passive) / (ceiling - passive)``."""
    lines: list[str] = []
    for res in results:
        task = board.get("tasks", {}).get(res["task"])
        if task is not None and not res.get("quick"):
            lines += _fractions(res, task, records)
    return lines


def _fractions(res: dict[str, Any], task: dict[str, Any], records: Path | None) -> list[str]:
    name, decay = res["task"], res["metric"] == "zeta_eq"
    test = list(task["test_seeds"])
    on = list(range(len(test))) if decay else [test.index(s) for s in res["seeds"] if s in test]
    if not on:
        return []

    def pick(values: Sequence[float]) -> float:
        return float(np.mean([values[i] for i in on]))

    passive = next(r for r in task["rows"].values() if r["group"] == "best passive")
    x_p, x_c = pick(passive["values"]), float(res["mean"])
    kept = {label: r for label, r in task["rows"].items() if r["group"] != "zero" and len(r["values"]) == len(test)}
    rows = [(label, pick(r["values"]), r["mean_damping"], r.get("note", "")) for label, r in kept.items()]
    per_seed = {label: [r["values"][i] for i in on] for label, r in kept.items()}
    folders = [] if records is None else [records / r for r in RECIPES.get(name, ()) if (records / r).is_dir()]
    recipes = [f.name for f in folders]
    for folder in folders:
        recipe = folder.name
        for f in sorted(folder.glob("*/s*.json")):
            rec = json.loads(f.read_text())["tests"].get(RECORD_TASK.get(name, name))
            if rec:
                label = f"{recipe} {f.parent.name} {f.stem} (learned study)"
                rows.append((label, pick(rec["value"]), pick(rec["damping"]), ""))
                per_seed[label] = [rec["value"][i] for i in on]
    seeds = ", ".join(str(test[i]) for i in on)
    where = "all test seeds" if decay else f"seed{'s' if len(on) > 1 else ''} {seeds}"
    head = (
        f"The ceiling: {res['metric']} {x_c:.5g} (episode{'s' if len(res['seeds']) > 1 else ''} "
        f"{', '.join(map(str, res['seeds']))}); the rows of `leaderboard.json` on {where}"
        + (", and the learned study's recipe runs (`learned_study_runs/`)" if recipes else "")
        + ". "
        + (
            "`of the ceiling`: zeta_eq over the ceiling's; `of the room above passive`: (row - passive) / (ceiling "
            "- passive)."
            if decay
            else "`of the ceiling`: the row's reduction of the best passive damper's sway over the ceiling's "
            f"({100 * (1 - x_c / x_p):.0f}%)."
        )
    )
    extra = " of the room above passive |" if decay else ""
    measure = res.get("measure", DEFAULT_MEASURE.get(name, "total"))  # a result of before the measures: the default
    said = ([] if res.get("forecast", "zero") == "zero" else [f"told the {res['forecast']} forecast"]) + (
        [] if measure == DEFAULT_MEASURE.get(name) else [f"weighing the {MEASURE_LABEL[measure]}"]
    )
    told = f" (the ceiling {', '.join(said)})" if said else ""
    lines = ["", f"## {name}: every row as a fraction of the ceiling{told}", "", head, "",
             f"| row | {res['metric']} | of the ceiling |{extra} mean U (kN s/m) |",
             "|---|---|---|" + ("---|" if decay else "") + "---|"]  # fmt: skip
    for label, x, damping, note in rows:
        frac = x / x_c if decay else (x_p - x) / (x_p - x_c)
        room = f" {(x - x_p) / (x_c - x_p):.3f} |" if decay else ""
        shown = f"{damping / 1e3:.0f}" if np.isfinite(damping) else "-"
        where_from = f" ({note})" if note and "/" in note else ""
        lines.append(f"| {label}{where_from} | {x:.5g} | {frac:.3f} |{room} {shown} |")
    if not decay and len(res.get("values", [])) == len(on):
        kinds = disturbance_kinds(name, tuple(test[i] for i in on))
        lines += by_kind(kinds, {"the ceiling": list(res["values"]), **per_seed}, [passive["values"][i] for i in on])
    return lines


@functools.lru_cache(maxsize=64)
def disturbance_kinds(task_name: str, seeds: tuple[int, ...]) -> tuple[str, ...]:
    """The kind of machine-room motion (its class: ``Harmonic``, ``Gust``, ``Wind``, ...) each of ``seeds`` draws on
    benchmark task ``task_name``'s env (``"none"`` for a rope the scenario leaves undisturbed)."""
    from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
    from ropesway_gym.experiments.bench import BENCH

    task = BENCH[task_name].task
    env = RopeSwayVectorEnv(len(seeds), task.steps, config=oracle_config(task.config))
    env.reset(seed=[int(s) for s in seeds])
    out = tuple(type(d).__name__ if d is not None else "none" for d in env.core.plant.disturbances.disturbances)
    env.close()
    return out


def by_kind(kinds: Sequence[str], rows: dict[str, list[float]], passive: list[float]) -> list[str]:
    """A table of each row's mean over the episodes of each kind of disturbance (``kinds``, one per episode, as the
    rows' values), and how far below the best passive damper's (``passive``) it is there; none for one kind."""
    names = sorted(set(kinds))
    if len(names) < 2:
        return []
    k = np.asarray(kinds)
    p = {n: float(np.mean(np.asarray(passive)[k == n])) for n in names}
    lines = ["", "By the kind of machine-room motion each episode draws (mean, and how far below the best passive "
             "damper's on those episodes):", "",
             "| row | " + " | ".join(f"{n} ({int((k == n).sum())} episodes)" for n in names) + " |",
             "|---|" + "---|" * len(names)]  # fmt: skip
    for label, vals in rows.items():
        v = np.asarray(vals, float)
        cells = [f"{np.mean(v[k == n]):.4g} ({100 * (1 - np.mean(v[k == n]) / p[n]):.0f}%)" for n in names]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines


def merged(old: Sequence[dict[str, Any]], new: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """``old`` results with those of the same task, forecast and measure in ``new`` replaced by ``new``'s, in
    :data:`OBJECTIVES`', :data:`FORECASTS`' then :data:`MEASURES`' order (an impairments result, which has neither,
    counts as ``"zero"`` and ``"total"``)."""

    def key(r: dict[str, Any]) -> tuple[str, str, str]:
        return r["task"], r.get("forecast", "zero"), r.get("measure", "total")

    by_key = {key(r): r for r in old} | {key(r): r for r in new}
    return [by_key[k] for k in ((t, f, m) for t in OBJECTIVES for f in FORECASTS for m in MEASURES) if k in by_key]


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m ropesway_gym.experiments.ceiling [--tasks ...] [--horizon S] [--episodes N] [--modes R] [--quick]
    [--out DIR]``: run the ceiling, print progress, write ``ceiling.json`` and ``ceiling.md`` to ``DIR``, and each
    episode as it ends to ``DIR``'s :data:`EPISODES_FILE`, from which the same command resumes."""
    ap = argparse.ArgumentParser(prog="ropesway_gym.experiments.ceiling", description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", nargs="+", default=list(OBJECTIVES), choices=list(OBJECTIVES))
    ap.add_argument("--horizon", type=float, default=None,
                    help=f"the OCP's horizon, s (default {DEFAULT_HORIZON:g}; "
                         + ", ".join(f"{k} {v:g}" for k, v in HORIZON.items()) + ")")  # fmt: skip
    ap.add_argument("--episodes", type=int, default=None, help="episodes per task (default: 1 decay, 3 wind)")
    ap.add_argument(
        "--modes",
        type=int,
        default=None,
        help=f"retained modes of the design model (default {N_RETAINED}; the paper plant keeps all its modes)",
    )
    ap.add_argument(
        "--measure",
        choices=MEASURES,
        default=None,
        help="what the objective weighs (default: the task's, "
        + ", ".join(f"{k} {v}" for k, v in DEFAULT_MEASURE.items())
        + ")",
    )
    ap.add_argument("--forecast", choices=FORECASTS, default="zero",
                    help="what the oracle is told of the machine room's motion over its horizon: zero (nothing, "
                         "the default) or exact (the episode's own: the wind-aware oracle)")  # fmt: skip
    ap.add_argument("--quick", action="store_true", help="the benchmark's 60-s tasks (a smoke run)")
    ap.add_argument("--out", type=Path, default=None, help="folder for ceiling.json and ceiling.md")
    ap.add_argument(
        "--impairments",
        action="store_true",
        help="also run negative stiffness with the device's impairments removed one at a time",
    )
    ap.add_argument("--impairments-only", action="store_true",
                    help="run only those; keep the oracle's results of --out's ceiling.json")  # fmt: skip
    # (a task's result replaces its old one in --out's ceiling.json, the other tasks' are kept)
    ap.add_argument("--report-only", action="store_true", help="run nothing: write ceiling.md from --out's json")
    ap.add_argument(
        "--leaderboard",
        type=Path,
        default=RESULTS / "leaderboard.json",
        help="the leaderboard whose rows are set against the ceiling (default: the committed one)",
    )
    ap.add_argument(
        "--records",
        type=Path,
        default=RESULTS / "learned_study_runs",
        help="the learned study's records, for its recipes' runs (default: the committed ones)",
    )
    args = ap.parse_args(argv)
    if args.out is not None:
        writable_dir("--out", args.out)

    def say(msg: str) -> None:
        print(msg, flush=True)

    from ropesway_gym.experiments.stamp import stamp

    kept: dict[str, Any] = {"results": [], "impairments": []}
    if args.out is not None and (args.out / "ceiling.json").is_file():
        kept = json.loads((args.out / "ceiling.json").read_text())
    require(not args.impairments_only or args.out is not None, "--impairments-only", True, "an --out folder")
    require(not args.report_only or args.out is not None, "--report-only", True, "an --out folder with a ceiling.json")
    results = [] if args.impairments_only or args.report_only else [
        run_ceiling(t, args.episodes, args.horizon, args.quick, say, args.modes, args.measure,
                    None if args.out is None else args.out / EPISODES_FILE, args.forecast)
        for t in args.tasks
    ]  # fmt: skip
    impaired = []
    if args.impairments or args.impairments_only:
        impaired = [impairments(t, "negative_stiffness", args.episodes, args.quick, say) for t in args.tasks]
    # a task's result replaces its old one in --out's ceiling.json; the other tasks' are kept
    results, impaired = merged(kept.get("results", []), results), merged(kept.get("impairments", []), impaired)
    board = json.loads(args.leaderboard.read_text()) if args.leaderboard.is_file() else {}
    against = fractions(results, board, args.records if args.records.is_dir() else None)
    md = markdown(results, impaired, against)
    print(md, flush=True)
    if args.out is not None:
        data = {"stamp": stamp(), "results": results, "impairments": impaired}
        (args.out / "ceiling.json").write_text(json.dumps(data, indent=1) + "\n")
        (args.out / "ceiling.md").write_text(md)
        say(f"wrote {args.out / 'ceiling.json'} and {args.out / 'ceiling.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
