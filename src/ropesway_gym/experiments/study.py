"""The learned-agents study: several training seeds per algorithm on each set-up, scored against the classical
references with the aggregate statistics of Agarwal et al. (2021, "Deep RL at the edge of the statistical
precipice"; the ``rliable`` library).

Grid: ``--algos`` (default PPO, SAC, TQC, RecurrentPPO) x ``--setups`` x ``--seeds`` (default 0-4). Set-ups:

- ``decay_1m``: the converged rope's free decay with ``c_p = 0`` and the damper 1 m above the car
  (``ropesway_gym.evaluation.tasks``), where the damper is the only damping; trained with ``train.py --task
  decay_1m`` on
  random free decays of that rope (:data:`TRAIN_ON`), scored on the task's own episodes.
- ``paper``: the 2-mode paper plant on the ``random`` scenario, as the shipped agents.
- ``building`` and ``building_converged``: the paper plant and the converged plant (200 elements) on the building
  families (``ropesway_gym.excitation.building``): trained on ``building_random`` with the sensor noise level (0.5-2
  cm) and
  the actuator delay (3-8 samples) randomised per episode, scored on held-out seeds of ``building_random``, on
  ``building_heldout`` and on ``disturbed_ood``, under the nominal noise and delay.
- ``building_variants``: the paper plant on ``building_random`` with the rope randomised too (16 ropes,
  ``ROPES_TRAIN``: the car's floor, the rope's damping, the car's mass), scored on held-out ropes
  (``building_random_ropes``, :data:`ROPES_TEST`) and on the nominal rope's building suite.
- ``car_trip``: the paper plant with the car travelling through the resonant length (``scenario="car_trip"``,
  ``ropesway_gym.physics.moving_plant``), noise and delay randomised as the building's, scored on held-out trips.
- ``wind``: the converged rope under sustained wind sway of a building tuned to it, ``c_p = 0`` and low (the tasks
  ``wind_1200s`` and ``wind_lowcp_1200s``, scored by the steady RMS sway over their last 400 s); trained on 300-s
  ``wind_random`` episodes of both ropes, noise and delay randomised as the building's.
- ``wind_estimate``, ``decay_estimate``: ``wind`` and ``decay_1m``, the agents observing also what the observer laws
  act on (``estimate=True``: the Kalman estimates of the damper point and the first mode,
  :class:`ropesway_gym.control.observer.ObserverFeatures`).
- ``decay_residual``: ``decay_estimate`` with the action a residual on the clipped negative-stiffness law those
  estimates give (``residual=True``: the env adds the agent's action to the law's in normalised units, so the zero
  action is the law): can learning improve on the best classical reference rather than rediscover it?
- ``decay_long``, ``decay_residual_long``: ``decay_estimate`` and ``decay_residual`` on 600-s training episodes,
  the task's length (:data:`TRAIN_ON`); ``decay_residual_gamma``: ``decay_residual_long`` with a discount of 0.999
  (:data:`BUDGETS`).

Each run is ``train.py`` with the budget of :data:`BUDGETS` (env steps, and overrides of the algorithm's yml
recorded in the run's ``config.yml``) in ``<runs>/<setup>/<algo>/s<seed>/``, ``--jobs`` at a time. A run
that is complete is skipped; an interrupted one resumes from its newest checkpoint set (``train.py --resume``),
so the study runs in chunks: run the same command again. ``--budget-scale`` multiplies every budget (a finished
run then extends). Each run that finishes is evaluated at once into its record,
``baselines/results/learned_study_runs/<setup>/<algo>/s<seed>.json`` (``--records``; committed, unlike the run
directories): a run with a record counts as finished, so a study whose sessions end, or that is spread over
machines, goes on from the committed records, and the report is regenerated from them.

Evaluation and report (also alone with ``--report-only``): every finished run's ``best_model`` (picked by its
validation return, seeds 10000+) is scored on held-out episodes (seeds >= 1_000_000) by the task's metric;
scores are normalised, 0 = no damping and the best passive damper's difference from it the unit (+1 where it
helps, -1 where it is worse than no damping); per algorithm, the IQM and mean over runs
with stratified bootstrap 95% intervals, the probability of improvement over each reference, performance
profiles and sample-efficiency curves (validation returns, normalised the same way). Writes
``baselines/results/learned_study.{md,json}`` and figures ``learned_study_*.png``::

    ropesway study [--setups decay_1m paper] [--algos ppo sac tqc recurrentppo] [--seeds 0 1 2 3 4] [--jobs 2]
                   [--runs runs/study] [--budget-scale 1] [--report-only] [--no-report] [--ship] [--reps 2000]
                   [--out DIR]

(``python baselines/learned_study.py`` is the same command.) ``--ship`` copies the best run (by validation return)
of each set-up and algorithm to ``agents/<algo>/`` (:data:`~ropesway_gym.experiments.study_runs.SHIP_AS`) with
``ropesway ship``; while training, as each run finishes. A best run of which only the record is left (its directory
on another machine, or lost) is trained again first with ``--retrain``. A set-up with no runs or records (runs that
predate the records) keeps its last report's analysis, marked as carried over, and so do the set-ups a ``--setups``
subset leaves out.

This module is the study's design: its set-ups (:data:`SETUPS`; "plants" in older records and flags, and
``--plants`` is still accepted), their training families and budgets, run folders, the training command of one run,
the held-out test episodes, and the command (:func:`main`). A set-up is a named combination of the env kwargs its
runs train on, their budgets and their test episodes; the physical model it runs on is its ``plant``
(``EnvConfig.plant``: ``"paper"`` or ``"converged"``).
:mod:`~ropesway_gym.experiments.study_runs` trains the runs, evaluates them and the references into the records
and ships the best; :mod:`~ropesway_gym.experiments.study_report` aggregates them (the statistics of
:mod:`~ropesway_gym.evaluation.stats`) into the report and its figures; ``sweep.py`` drives the same runs as Optuna
trials.

A run is ``ropesway train`` (:mod:`ropesway_gym.rl.training`) with a set-up's budget (:data:`BUDGETS`: env steps and
overrides of the algorithm's yml) in ``<runs>/<setup>/<algo>/s<seed>/``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ropesway_gym._paths import REPO, RESULTS
from ropesway_gym.config import EnvConfig
from ropesway_gym.evaluation.stats import REPS
from ropesway_gym.evaluation.tasks import RANDOMISED, ROPES_TRAIN, WIND_ROPES, get_task
from ropesway_gym.rl.names import canonical_algo

#: The repository (its ``agents/hyperparams`` are the runs' yml; runs start there).
ROOT = REPO

SETUPS = (
    "decay_1m", "paper", "building", "building_converged", "building_variants", "car_trip", "wind", "wind_estimate",
    "decay_estimate", "decay_residual", "decay_long", "decay_residual_long", "decay_residual_gamma",
    "decay_clone", "decay_clone_episode", "decay_clone_amplitude", "decay_clone_long", "wind_clone_long",
    "decay_clone_search", "decay_clone_final", "wind_clone_final", "decay_estimate_final", "paper_room",
    "paper_decay_rate",
)  # fmt: skip
#: The set-ups scored on the task ``decay_1m`` (its test episodes and references; each variant's training in
#: :data:`TASK_SETUP_KWARGS`, :data:`BUDGETS` and :data:`TRAIN_ON`).
DECAY_SETUPS = (
    "decay_1m", "decay_estimate", "decay_residual", "decay_long", "decay_residual_long", "decay_residual_gamma",
    "decay_clone", "decay_clone_episode", "decay_clone_amplitude", "decay_clone_long", "decay_clone_search",
    "decay_clone_final", "decay_estimate_final",
)  # fmt: skip
#: The set-ups scored on the wind tasks ``wind_1200s`` and ``wind_lowcp_1200s`` (the first is the one of record).
WIND_SETUPS = ("wind", "wind_estimate", "wind_clone_long", "wind_clone_final")
#: Set-ups scored by RMS sway on held-out scenarios (the others are tasks of ``ropesway_gym.evaluation.tasks``), and
#: the env
#: kwargs their test episodes add to the scenario.
SCENARIO_SETUPS: dict[str, dict[str, Any]] = {
    "paper": {}, "building": {}, "building_converged": {"plant": "converged"}, "building_variants": {},
    "car_trip": {}, "paper_room": {"room_sensor": True}, "paper_decay_rate": {},
}  # fmt: skip
#: Set-ups scored on tasks of ``ropesway_gym.evaluation.tasks`` (each by its own metric), and their tasks: the first
#: is the one
#: the runs' env kwargs start from. ``wind``: the converged rope, ``c_p = 0`` and low, in 1200 s of wind sway.
TASK_SETUPS: dict[str, tuple[str, ...]] = {
    **{p: ("wind_1200s", "wind_lowcp_1200s") for p in WIND_SETUPS}, **{p: ("decay_1m",) for p in DECAY_SETUPS},
}  # fmt: skip
#: What a task set-up's runs see besides the task (their training and test episodes alike): ``wind_estimate``
#: observes the observer laws' Kalman estimates too (``EnvConfig(estimate=True)``, ``ropesway_gym.control.observer``).
TASK_SETUP_KWARGS: dict[str, dict[str, Any]] = {
    "wind_estimate": {"estimate": True},
    "decay_estimate": {"estimate": True},
    "decay_residual": {"estimate": True, "residual": True},
    "decay_long": {"estimate": True},
    "decay_residual_long": {"estimate": True, "residual": True},
    "decay_residual_gamma": {"estimate": True, "residual": True},
    "decay_clone": {"estimate": True},
    "decay_clone_episode": {"estimate": True},
    "decay_clone_amplitude": {"estimate": True, "estimate_scale": "amplitude"},
    "decay_clone_long": {"estimate": True},
    "wind_clone_long": {"estimate": True},
    "decay_clone_search": {"estimate": True},
    "decay_clone_final": {"estimate": True},
    "wind_clone_final": {"estimate": True},
    "decay_estimate_final": {"estimate": True},
}
ALGOS = ("ppo", "sac", "tqc", "recurrentppo")


#: How the report and the figures name an algorithm.
LABEL = {"ppo": "PPO", "sac": "SAC", "tqc": "TQC", "recurrentppo": "RecurrentPPO", "a2c": "A2C", "td3": "TD3"}

#: Per set-up and algorithm: env steps and overrides of ``agents/hyperparams/<algo>.yml``. Chosen so that a run
#: takes ~6 min on one core of this 2-core machine: on-policy algorithms by env steps (the native vector env),
#: off-policy ones by gradient steps (8 native envs, one gradient step per 8 transitions, a [64, 64] network:
#: 2.9x faster per gradient step than [256, 256] here, TQC 1.9x).
OFF_POLICY = {"n_envs": 8, "vec_env": "native", "net_arch": [64, 64]}
BUDGETS: dict[str, dict[str, tuple[int, dict[str, Any]]]] = {
    "decay_1m": {
        "ppo": (1_000_000, {}),
        "recurrentppo": (300_000, {}),
        "sac": (150_000, OFF_POLICY),
        "tqc": (90_000, OFF_POLICY),
    },
    "paper": {
        "ppo": (2_000_000, {}),
        "recurrentppo": (400_000, {}),
        "sac": (200_000, OFF_POLICY),
        "tqc": (120_000, OFF_POLICY),
    },
}
for _setup in ("building", "building_converged", "building_variants", "car_trip", "wind", "wind_estimate",
               "paper_room", "paper_decay_rate"):  # fmt: skip
    BUDGETS[_setup] = BUDGETS["paper"]
#: ``decay_estimate``: the on-policy runs' budgets raised to the ~6 min per run of the rule above. On decay_1m's
#: budgets (first study, git b0cd76d) its RecurrentPPO runs took ~2 min (106-123 s) and its PPO runs 2-6 min against
#: SAC's 3-9 and TQC's 4-12, and every RecurrentPPO run's validation return was still rising at its last validation
#: (IQM 2.29x the best passive damper's zeta_eq, the 3x target missed). Runs on the old budgets extend from their
#: final checkpoint set (``train.py --resume``), which restarts PPO's linear learning-rate schedule at the fraction
#: of the new budget left.
BUDGETS["decay_estimate"] = {**BUDGETS["decay_1m"], "ppo": (2_000_000, {}), "recurrentppo": (900_000, {})}
#: ``decay_residual``: ``decay_estimate`` with the action a residual on clipped negative stiffness (``residual=True``:
#: the zero action is that law), the same budgets.
BUDGETS["decay_residual"] = BUDGETS["decay_long"] = BUDGETS["decay_estimate"]
#: ``decay_residual_long``: the same, PPO and RecurrentPPO starting with a small exploration noise about the law
#: (``log_std_init=-2.5``: a standard deviation of 0.08 in normalised action, a sixth of a decade of damping). With
#: the yml's -0.5 (0.6, more than a decade) the first PPO run's validation return fell from 2349 at its first
#: validation to 1792 (the law's: 2517), its best model's ``zeta_eq`` 0.00517 against the law's 0.00693.
QUIET = {"log_std_init": -2.5}
BUDGETS["decay_residual_long"] = {
    **BUDGETS["decay_estimate"], "ppo": (2_000_000, QUIET), "recurrentppo": (900_000, QUIET),
}  # fmt: skip
#: ``decay_residual_gamma``: ``decay_residual_long`` with a discount of 0.999 (a horizon of ~1000 decisions, 100 s,
#: eight periods of the first mode) instead of the yml's 0.99 and 0.995 (one to two periods): on the decay-rate
#: reward the discounted return is the log-energy decrement over the horizon, so this one asks for the decay over
#: eight periods. With the shorter horizon every run left the law at once (first validation 1480 against its 2517).
FAR = {**QUIET, "gamma": 0.999}
BUDGETS["decay_residual_gamma"] = {
    **BUDGETS["decay_estimate"], "ppo": (2_000_000, FAR), "recurrentppo": (900_000, FAR),
}  # fmt: skip
#: ``decay_clone*``: PPO started from the behaviour clone of clipped negative stiffness (``ropesway clone``, issue 30:
#: the clone reaches the law's zeta_eq), on ``decay_estimate``'s episodes: the actor held for the first 200k steps
#: while the critic learns, a tenth of the yml's learning rate, 4x its batch and a small exploration noise (``std
#: 0.08`` in normalised action). ``decay_clone_episode``: advantages over whole episodes (64 envs x 2000 steps per
#: update, ``gae_lambda = 1``: no bootstrapping from the critic inside an episode). ``decay_clone_amplitude``: the
#: clone of the amplitude-scaled observation (``estimate_scale="amplitude"``).
FINE = {"actor_hold": 200_000, "log_std_init": -2.5, "learning_rate": "lin_3e-5", "batch_size": 2048}
BUDGETS["decay_clone"] = BUDGETS["decay_clone_amplitude"] = {"ppo": (1_000_000, FINE)}
BUDGETS["decay_clone_episode"] = {
    "ppo": (1_000_000, {**FINE, "actor_hold": 256_000, "n_envs": 64, "n_steps": 2000, "gae_lambda": 1.0,
                        "batch_size": 4096}),
}  # fmt: skip
#: ``decay_clone_long``: 600-s episodes (the task's length, as ``decay_long``), whole-episode advantages and a
#: horizon longer than the episode (``gamma = 0.9999``): the one set-up whose validation return and best model
#: followed the law's ``zeta_eq`` (0.99 of it, one run, ``baselines/results/finetune.md``: F_long_gamma_s0).
BUDGETS["decay_clone_long"] = {
    "ppo": (2_000_000, {**FINE, "actor_hold": 384_000, "n_envs": 32, "n_steps": 6000, "gae_lambda": 1.0,
                        "gamma": 0.9999, "batch_size": 4096}),
}  # fmt: skip
#: ``decay_clone_search``: ``decay_clone_long``'s episodes and clone with the hyperparameters of the best trial (19)
#: of the task-objective search ``search_ppo_decay_clone_long_task`` (``ropesway sweep status``; issue 30, item 3):
#: short rollouts (512 envs x 16 decisions) with whole-episode advantages (``gae_lambda = 1``), a learning rate of
#: 1.56e-5, clip 0.1. That trial scored 0.00711 on ``decay_1m``'s test seeds (one run).
BUDGETS["decay_clone_search"] = {
    "ppo": (2_000_000, {**FINE, "actor_hold": 384_000, "n_envs": 512, "n_steps": 16, "gae_lambda": 1.0,
                        "gamma": 0.995, "batch_size": 4096, "learning_rate": "lin_1.56e-05", "n_epochs": 5,
                        "clip_range": 0.1, "ent_coef": 4.569112545568755e-06, "log_std_init": -0.8880981772056363}),
}  # fmt: skip
#: ``decay_clone_final``: the same with the best trial (44) of the finished search (40 trials, 34 complete): a
#: horizon longer than the episode (``gamma = 0.9999``), clip 0.3, a learning rate of 1.31e-5 and a wider exploration
#: noise (``log_std_init = -0.59``). That trial scored 0.00713 on ``decay_1m``'s test seeds (one run).
BUDGETS["decay_clone_final"] = {
    "ppo": (2_000_000, {**FINE, "actor_hold": 384_000, "n_envs": 512, "n_steps": 16, "gae_lambda": 1.0,
                        "gamma": 0.9999, "batch_size": 4096, "learning_rate": "lin_1.31e-05", "n_epochs": 5,
                        "clip_range": 0.3, "ent_coef": 7.725124042783944e-07, "log_std_init": -0.5922556060670234}),
}  # fmt: skip
#: ``decay_estimate_final``: RecurrentPPO on ``decay_estimate``'s episodes and budget with the best trial (35) of the
#: finished task-objective search ``search_recurrentppo_decay_estimate_task`` (40 trials; ``ropesway sweep status``,
#: issue 30, item 3): 256-decision sequences, whole-rollout advantages (``gae_lambda = 1``) under a 100-s horizon
#: (``gamma = 0.999``), 5 epochs of batches of 512, clip 0.1, a learning rate of 3.56e-4, an LSTM of 32. That trial
#: scored ``zeta_eq`` 0.00535 on ``decay_1m``'s validation seeds (one run; the law: 0.00692).
BUDGETS["decay_estimate_final"] = {
    "recurrentppo": (900_000, {"n_steps": 256, "gae_lambda": 1.0, "gamma": 0.999, "batch_size": 512,
                               "learning_rate": "lin_0.000356", "n_epochs": 5, "clip_range": 0.1,
                               "ent_coef": 1.1171312175575257e-07, "log_std_init": -0.852381534702565,
                               "lstm_hidden_size": 32}),
}  # fmt: skip
#: ``wind_clone_long``: ``decay_clone_long``'s recipe on ``wind_estimate``'s episodes (``RopeSway-WindEstimate-v0``:
#: 300-s ``wind_random`` episodes of both wind ropes, noise and delay randomised), from the wind clone
#: (``ropesway clone --family wind``): whole episodes per update (64 envs x 3000 decisions, the id's full episode,
#: 192k steps), ``gae_lambda = 1`` and ``gamma = 0.9999`` (the decay-rate return over the whole episode, the log of
#: its energy ratio), the actor held for the first two updates while the critic learns. 15 updates (2.88M steps):
#: ~10 min a run on one core.
BUDGETS["wind_clone_long"] = {
    "ppo": (2_880_000, {**FINE, "actor_hold": 384_000, "n_envs": 64, "n_steps": 3000, "gae_lambda": 1.0,
                        "gamma": 0.9999, "batch_size": 4096}),
}  # fmt: skip
#: ``wind_clone_final``: ``wind_clone_long``'s episodes, clone and budget with the best trial (30) of the finished
#: task-objective search ``search_ppo_wind_clone_long_task`` (40 trials; ``ropesway sweep status``, issue 30, item 3):
#: rollouts of 32 envs x 6000 decisions (two 300-s episodes each), GAE ``lambda = 0.95`` under a horizon longer
#: than the episode (``gamma = 0.9999``), 5 epochs, clip 0.3, a learning rate of 4.36e-4. That trial swayed 3.133 m on
#: ``wind_1200s``'s three validation seeds (the clone: 3.277 m; one run).
BUDGETS["wind_clone_final"] = {
    "ppo": (2_880_000, {**FINE, "actor_hold": 384_000, "n_envs": 32, "n_steps": 6000, "gae_lambda": 0.95,
                        "gamma": 0.9999, "batch_size": 4096, "learning_rate": "lin_0.000436", "n_epochs": 5,
                        "clip_range": 0.3, "ent_coef": 0.0007781889059490084, "log_std_init": -2.4490142347731556}),
}  # fmt: skip
#: The set-ups whose settings a search found: set-up -> (its study in ``baselines/results/search/<name>.journal``, the
#: trial). Their :data:`BUDGETS` overrides are that trial's (``tests/test_learned_study.py`` reads the journal).
SEARCHED = {"decay_clone_search": ("search_ppo_decay_clone_long_task", 19),
            "decay_clone_final": ("search_ppo_decay_clone_long_task", 44),
            "wind_clone_final": ("search_ppo_wind_clone_long_task", 30),
            "decay_estimate_final": ("search_recurrentppo_decay_estimate_task", 35)}  # fmt: skip
#: The clone each ``decay_clone*`` (and ``wind_clone*``) set-up's runs start from (``train.py --init-from``), under
#: the repository: ``ropesway clone --variants raw amplitude`` (and ``--family wind``) writes them.
INIT_FROM = {"decay_clone": "runs/clone/raw", "decay_clone_episode": "runs/clone/raw",
             "decay_clone_amplitude": "runs/clone/amplitude", "decay_clone_long": "runs/clone/raw",
             "wind_clone_long": "runs/clone/wind", "decay_clone_search": "runs/clone/raw",
             "decay_clone_final": "runs/clone/raw", "wind_clone_final": "runs/clone/wind"}  # fmt: skip
#: What a set-up's runs train on (env kwargs, over the task's own for a task). A task: random free decays of its
#: rope (the ``free_random`` initial sway, 0-1.5 m at mid-rope in any phase; the task starts at 1.6 m), 200-s
#: episodes, rewarded by the
#: energy's decay rate (``reward="decay_rate"``: the damping ratio in percent per decision, whose episode sum is
#: the mean decay rate the task is scored by). Two first studies (7 and 4 runs) showed why. On the task's own
#: episodes every env starts from the same state and they advance in step, so each update saw one stage of the
#: decay only: validation returns fell as training went on. With random starts but the default reward (minus the
#: energy), returns barely tell dampers apart (validation: zero -1613, best passive -1364, negative stiffness
#: -1294, across-episode spread +-800); every algorithm's best model was its first validation, the untrained
#: policy, whose middle action is 10 kN s/m, about the best passive damper, and its returns fell after that.
#: The ``paper`` set-up's runs train on the paper plant's ``random`` scenario, as the shipped agents.
#: The building set-ups train on the building mixture with the sensor noise and the actuator delay randomised.
# (RANDOMISED, ROPES_TRAIN and WIND_ROPES are the package's: ropesway_gym.evaluation.tasks, with the training families.)
#: ``building_variants`` also randomises the rope (``rope_variants``, one drawn per episode, issue 15): the car's
#: floor (rope length 200-390 m, so the rope's frequency moves by 40%), the rope's damping (Table 1's 0.0315 and
#: 0.01 N s/m^2) and the car's mass (2500 and 4500 kg against the nominal 3500): every combination, 16 ropes.
#: Held-out ropes for its tests: between the training ones in every field.
ROPES_TEST = [{"l": 230.0, "c_p": 0.02, "m_e": 3000.0}, {"l": 290.0, "c_p": 0.015, "m_e": 4000.0},
              {"l": 355.0, "c_p": 0.025, "m_e": 3500.0}]  # fmt: skip
#: ``wind`` trains on its two tasks' ropes (``c_p = 0`` and ``LOW_C_P``, the damper 1 m above the car), on the
#: ``wind_random`` scenario: the tasks' wind and building, the rope starting anywhere in the range of their steady
#: sway, in 300-s episodes (the tasks' 1200 s start at rest, and their sway takes ~1200 s to build up), rewarded
#: by the energy's decay rate (``reward="decay_rate"``: under forcing the log-energy decrement of each decision, the
#: damper's dissipation less what the building feeds in, as a damping ratio). With the default reward (minus the
#: energy) a first PPO run of each set-up fell from its first validation, the untrained policy (about the best passive
#: damper), and stayed below it: on 300-s episodes the energy is set by where the episode starts, and what a
#: decision changes of it is a small part (validation returns: zero -107k, best passive -83k, negative stiffness
#: -69k, across episodes +-60k). The decay rate credits each decision with what it does; summed over an episode it
#: is the log of the energy's ratio, the same on every scale of sway.
TRAIN_ON: dict[str, dict[str, Any]] = {
    "decay_1m": {"scenario": "free_random", "max_episode_steps": 2000, "reward": "decay_rate"},
    "paper": {"scenario": "random"},
    #: ``paper_room``: ``paper`` with the machine room's displacement in the observation (``room_sensor=True``):
    #: does knowing the disturbance as it acts close the gap to the ceiling (issue 30; the ceiling told a zero
    #: forecast is 1% below the best passive damper, told the motion to come 36%)?
    "paper_room": {"scenario": "random", "room_sensor": True},
    #: ``paper_decay_rate``: ``paper`` rewarded by the energy's decay rate (``reward="decay_rate"``, as the wind
    #: set-ups): its discounted return is the start's log energy less a discounted mean of the log energy over the
    #: episode, so every episode counts by its relative reduction. Minus the energy weighs an episode by its sway
    #: squared: a gust episode of ``disturbed_random`` (0.19 m under the best passive damper) a quarter of a harmonic
    #: one (0.38 m), and every ``paper`` run is worse than passive on the gusts.
    "paper_decay_rate": {"scenario": "random", "reward": "decay_rate"},
    "building": {"scenario": "building_random", **RANDOMISED},
    "building_converged": {"plant": "converged", "scenario": "building_random", **RANDOMISED},
    "building_variants": {"scenario": "building_random", **RANDOMISED, "rope_variants": ROPES_TRAIN},
    "car_trip": {"scenario": "car_trip", **RANDOMISED},
    "wind": {
        "scenario": "wind_random",
        "max_episode_steps": 3000,
        "reward": "decay_rate",
        **RANDOMISED,
        "rope_variants": WIND_ROPES,
    },
}
for _setup, _base in (("wind_estimate", "wind"), ("decay_estimate", "decay_1m"), ("decay_residual", "decay_1m"),
                      ("decay_estimate_final", "decay_1m"),
                      *((p, "wind" if p.startswith("wind") else "decay_1m") for p in INIT_FROM)):  # fmt: skip
    TRAIN_ON[_setup] = {**TRAIN_ON[_base], **TASK_SETUP_KWARGS[_setup]}
#: ``decay_long``: ``decay_estimate`` on 600-s episodes, the task's length. On the task's episodes the shipped
#: RecurrentPPO of ``decay_estimate`` (s4) matches clipped negative stiffness's energy decay rate over the first
#: 200 s (0.31-0.37% a decision against 0.32-0.36%) but not after (0.38% against 0.45-0.55%), and on 200-s
#: validation episodes its return is above the law's (698 against 573; 714 against 667 without the effort term).
TRAIN_ON["decay_long"] = {**TRAIN_ON["decay_estimate"], "max_episode_steps": 6000}
TRAIN_ON["decay_clone_long"] = TRAIN_ON["decay_clone_search"] = TRAIN_ON["decay_clone_final"] = TRAIN_ON["decay_long"]
#: ``decay_residual_long``: ``decay_residual`` on 600-s episodes. On 200-s episodes the first run of every algorithm
#: left the law it starts from (the law's validation return 573, the runs' best 573-676) for a lower ``zeta_eq``
#: (0.0039-0.0047 against the law's 0.0069).
TRAIN_ON["decay_residual_long"] = {**TRAIN_ON["decay_residual"], "max_episode_steps": 6000}
TRAIN_ON["decay_residual_gamma"] = TRAIN_ON["decay_residual_long"]
#: The registered training family (``ropesway_gym.evaluation.tasks.FAMILIES``) of each shipped set-up: its runs train on
#: exactly that id's env (``tests/test_learned_study.py``), and its best runs ship as ``agents/<algo>/<id>_1``.
SETUP_FAMILY = {"decay_1m": "decay_train", "paper": "paper_random", "building": "building",
                "building_converged": "building_converged", "building_variants": "building_variants",
                "car_trip": "car_trip", "wind": "wind_train", "wind_estimate": "wind_estimate",
                "decay_estimate": "decay_estimate", "decay_long": "decay_long",
                "decay_clone_search": "decay_long", "decay_clone_final": "decay_long",
                "wind_clone_final": "wind_estimate", "decay_estimate_final": "decay_estimate"}  # fmt: skip
#: Validations and checkpoint sets per run.
N_VALIDATIONS, N_CHECKPOINTS = 5, 4


def run_dir(runs: Path, setup: str, algo: str, seed: int) -> Path:
    return runs / setup / algo / f"s{seed}"


def has_budget(setup: str, algo: str) -> bool:
    """Whether ``setup`` trains ``algo`` (the clone set-ups train PPO only: the clone is a PPO policy)."""
    return algo in BUDGETS[setup]


def budget(setup: str, algo: str, scale: float) -> int:
    """A run's env steps: its :data:`BUDGETS` entry times ``--budget-scale``."""
    return round(BUDGETS[setup][algo][0] * scale)


def train_env_kwargs(setup: str) -> dict[str, Any]:
    """The env kwargs a set-up's runs train (and ``train.py`` validates) on: :data:`TRAIN_ON` over the task's."""
    return {**(get_task(TASK_SETUPS[setup][0]).make_kwargs() if setup in TASK_SETUPS else {}), **TRAIN_ON[setup]}


def sessions(path: Path) -> list[dict[str, Any]]:
    """A run's training sessions, one line of its ``train_time.txt`` each (``from``, ``to`` steps, ``wall_s``)."""
    f = path / "train_time.txt"
    return [json.loads(line) for line in f.read_text().splitlines() if line.strip()] if f.exists() else []


def steps_done(path: Path) -> int:
    """Env steps a run has finished (0 if none)."""
    done = sessions(path)
    return int(done[-1]["to"]) if done else 0


def study_hyperparams(setup: str, algo: str, steps: int, hyperparams: dict[str, Any]) -> dict[str, Any]:
    """The overrides of ``agents/hyperparams/<algo>.yml`` a run of ``steps`` gets: :data:`BUDGETS`' for ``setup``,
    ``N_VALIDATIONS`` validations and ``N_CHECKPOINTS`` checkpoint sets, then ``hyperparams``."""
    return {**BUDGETS[setup][algo][1], "eval_freq": steps // N_VALIDATIONS, "checkpoint_freq": steps // N_CHECKPOINTS,
            **hyperparams}  # fmt: skip


def train_argv(
    setup: str, algo: str, seed: int, steps: int, log_dir: Path, run_name: str, hyperparams: dict[str, Any]
) -> list[str]:
    """``train.py``'s arguments for a run on ``setup``'s study settings (:func:`study_hyperparams`, :data:`TRAIN_ON`)
    in ``<log_dir>/<algo>/<run_name>``; ``--resume`` when that run has checkpoint sets."""
    hp = study_hyperparams(setup, algo, steps, hyperparams)
    argv = ["--algo", algo, "--seed", str(seed), "--timesteps", str(steps)]
    argv += ["--log-dir", str(log_dir), "--run-name", run_name, "--no-progress"]
    argv += ["--task", TASK_SETUPS[setup][0]] if setup in TASK_SETUPS else []
    argv += [
        "--env-kwargs",
        *(f"{k}={json.dumps(v) if isinstance(v, list) else v}" for k, v in TRAIN_ON[setup].items()),
    ]
    argv += ["--hyperparams", *(f"{k}={json.dumps(v)}" for k, v in hp.items())]
    checkpoints = log_dir / algo / run_name / "checkpoints"
    if checkpoints.is_dir() and any(checkpoints.glob("step_*")):
        argv.append("--resume")
    elif setup in INIT_FROM:
        argv += ["--init-from", str(ROOT / INIT_FROM[setup])]
    return argv


def train_command(runs: Path, setup: str, algo: str, seed: int, scale: float) -> tuple[list[str], int]:
    """The ``train.py`` command of one run and its budget in env steps."""
    steps = budget(setup, algo, scale)
    argv = train_argv(setup, algo, seed, steps, runs / setup, f"s{seed}", {})
    return [sys.executable, "-m", "ropesway_gym.rl.training", *argv], steps


def best_validation(path: Path) -> float:
    """A run's best mean validation return (``evaluations.npz``)."""
    return float(np.load(path / "evaluations.npz")["results"].mean(axis=1).max())


def train_one(runs: Path, setup: str, algo: str, seed: int, scale: float) -> tuple[str, float, str]:
    """Train (or resume) one run; returns its name, wall time and the last lines of its output."""
    cmd, steps = train_command(runs, setup, algo, seed, scale)
    path = run_dir(runs, setup, algo, seed)
    path.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with (path / "study_log.txt").open("a") as log:
        log.write(" ".join(cmd) + "\n")
        log.flush()
        proc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, cwd=ROOT)
    wall = time.perf_counter() - t0
    lines = (path / "study_log.txt").read_text().splitlines()
    status = "done" if proc.returncode == 0 and steps_done(path) >= steps else f"FAILED (exit {proc.returncode})"
    vals = [line for line in lines if line.startswith("validation")]
    return f"{setup}/{algo}/s{seed}", wall, f"{status}; {vals[-1] if vals else 'no validation'}"


#: Held-out test episodes: seeds no training or validation uses (train.py's envs are seeded from 2^31 on,
#: ``training.training_seed``; validation from 10_000; runs before Dec 2026 trained on seeds from 0).
DECAY_TEST = (1_000_000, 10)
#: Per task set-up: the first seed and the number of its test episodes (the wind tasks' episodes are 1200 s long).
TASK_TESTS = {**{p: (1_900_000, 10) for p in WIND_SETUPS}, **{p: DECAY_TEST for p in DECAY_SETUPS}}
#: The ``paper`` set-up's held-out suite (that of the retired 200-s baselines/benchmark.py): scenario -> (first seed,
#: episodes).
PAPER_TESTS = {"free_random": (1_200_000, 20), "disturbed_random": (1_300_000, 20), "disturbed_ood": (1_400_000, 20)}
#: The building set-ups' held-out suite (nominal noise and delay): scenario -> (first seed, episodes).
BUILDING_TESTS = {
    "building_random": (1_500_000, 20), "building_heldout": (1_600_000, 20), "disturbed_ood": (1_400_000, 20),
}  # fmt: skip
#: Per scenario set-up: its test suite, and the test the targets are read on (in the training range, held out).
#: The moving car's held-out trips (nominal noise and delay).
CAR_TESTS = {"car_trip": (1_700_000, 20)}
#: ``building_variants``: the building suite on the nominal rope, and the training mixture on the held-out ropes.
VARIANT_TESTS = {"building_random_ropes": (1_800_000, 20), **BUILDING_TESTS}
SUITES = {"paper": (PAPER_TESTS, "disturbed_random"), "building": (BUILDING_TESTS, "building_random"),
          "building_converged": (BUILDING_TESTS, "building_random"),
          "building_variants": (VARIANT_TESTS, "building_random_ropes"),
          "car_trip": (CAR_TESTS, "car_trip")}  # fmt: skip
SUITES["paper_room"] = SUITES["paper_decay_rate"] = SUITES["paper"]
#: Test tasks that are not a scenario alone: name -> env kwargs (a task's name is otherwise its scenario).
TASK_KWARGS: dict[str, dict[str, Any]] = {
    "building_random_ropes": {"scenario": "building_random", "rope_variants": ROPES_TEST},
}
#: train.py's validation set: seeds 10_000 + i, 10 episodes.
VALIDATION = (10_000, 10)
#: Constant dampers swept for a scenario set-up's best passive damper (N s/m), as ``bench.SWEEP``.
SWEEP = tuple(float(c) for c in np.round(10.0 ** np.arange(3.0, 6.01, 0.25), 1))
#: Bumped when what an evaluation records changes: older ``study_eval.json`` files are recomputed.
EVAL_VERSION = 1


#: Set-ups whose agents are not shipped: with ``residual=True`` the closed loop runs through the negative-stiffness
#: law's switch, and one float32 ulp of the observation moves an episode's return by ~8e-4 (measured, PPO s0 of
#: ``decay_residual``), past what ``tests/test_agents.py`` can check a recording against (a spread below
#: ``MAX_RTOL / SAFETY`` = 1e-4).
#: The clone set-ups were steps of the diagnosis (issue 30) and are not shipped, but for the recipes of record:
#: ``decay_clone_search`` and ``decay_clone_final`` (the decay search's best settings at 19 and at 40 trials), which
#: compete for ``RopeSway-DecayLong-v0_1``, the family they train on, and ``wind_clone_final`` (the wind search's),
#: which competes with ``wind_estimate``'s runs for ``RopeSway-WindEstimate-v0_1``.
RECIPES_OF_RECORD = ("decay_clone_search", "decay_clone_final", "wind_clone_final")
#: ``paper_room`` and ``paper_decay_rate`` are diagnoses of the paper plant's target, on an observation or a reward
#: no registered id has.
NOT_SHIPPED = ("decay_residual", "decay_residual_long", "decay_residual_gamma", "paper_room", "paper_decay_rate",
               *(s for s in INIT_FROM if s not in RECIPES_OF_RECORD))  # fmt: skip


def test_tasks(setup: str) -> dict[str, tuple[EnvConfig, int | None, list[int]]]:
    """The held-out test episodes of a set-up: name -> (config, steps, seeds)."""
    if setup in SCENARIO_SETUPS:
        return {
            name: (
                EnvConfig(**TASK_KWARGS.get(name, {"scenario": name}), **SCENARIO_SETUPS[setup]),
                None,
                list(range(seed, seed + n)),
            )
            for name, (seed, n) in SUITES[setup][0].items()
        }
    seed, n = TASK_TESTS[setup]
    kw = TASK_SETUP_KWARGS.get(setup, {})
    return {
        name: (get_task(name).config.replace(**kw), get_task(name).steps, list(range(seed, seed + n)))
        for name in TASK_SETUPS[setup]
    }


# ------------------------------------------------------------------------------------------- the command
#: Where the study keeps what outlives the machine that trained it (committed): per finished run, its evaluation
#: (``<records>/<setup>/<algo>/s<seed>.json``: held-out test scores and validation curve), and per set-up the
#: references' (``references.json``). Run directories (``--runs``: models, checkpoints, logs) are not committed; a
#: run with a record counts as finished, so a study spread over machines or sessions goes on from the records.
RECORDS = RESULTS / "learned_study_runs"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """``ropesway study``'s arguments (``python baselines/learned_study.py``'s)."""
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--setups", "--plants", dest="setups", nargs="+", default=list(SETUPS), choices=SETUPS,
                    help="the set-ups to train and report (--plants: the old spelling)")  # fmt: skip
    ap.add_argument("--algos", nargs="+", default=list(ALGOS), choices=ALGOS, type=canonical_algo)
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                    help="training runs at a time (default: 2)")  # fmt: skip
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "study")
    ap.add_argument("--records", type=Path, default=RECORDS, help="the runs' and references' evaluations (committed)")
    ap.add_argument("--budget-scale", type=float, default=1.0)
    ap.add_argument("--report-only", action="store_true", help="evaluate finished runs and write the report")
    ap.add_argument("--no-report", action="store_true", help="train only")
    ap.add_argument("--out", type=Path, default=RESULTS, help="where the report and its figures are written")
    ap.add_argument("--ship", action="store_true", help="ship the best run per set-up and algorithm (agents/)")
    ap.add_argument("--retrain", action="store_true", help="with --ship: train a best run that is only a record")
    ap.add_argument("--reps", type=int, default=REPS, help="bootstrap replications of the intervals")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        ap.error(f"--jobs={args.jobs} is not allowed: --jobs must be >= 1")
    if not args.budget_scale > 0:
        ap.error(f"--budget-scale={args.budget_scale} is not allowed: --budget-scale must be > 0")
    if args.reps < 1:
        ap.error(f"--reps={args.reps} is not allowed: --reps must be >= 1")
    return args


def main(argv: list[str] | None = None) -> None:
    """``ropesway study``: train the runs not finished, then write the report, then ship (as the flags say)."""
    import torch

    from ropesway_gym.experiments.study_report import report_all
    from ropesway_gym.experiments.study_runs import ship_best, train_all

    args = parse_args(argv)
    torch.set_num_threads(1)  # small networks, batches of 10-20 episodes: more threads only spin on 2 cores
    if not args.report_only:
        train_all(args)
    if not args.no_report:
        report_all(args)
    if args.ship:
        ship_best(args)
