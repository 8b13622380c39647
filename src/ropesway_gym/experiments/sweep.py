"""Seed sweeps and hyperparameter searches as Optuna studies, on one machine or many::

    ropesway sweep grid   [--setups decay_1m paper] [--algos ppo sac tqc recurrentppo] [--seeds 0 1 2 3 4]
    ropesway sweep search --algo ppo --setup decay_1m --trials 40
    ropesway sweep status [--study-name NAME]                     # what a study holds; the best search trial
    common: [--storage URL] [--study-name NAME] [--workers N] [--budget-scale X]

``grid`` trains the runs of the learned-agents study (``ropesway study``, :mod:`~ropesway_gym.experiments.study`: its
budgets, training distributions and run directories ``<runs>/<setup>/<algo>/s<seed>``), each once, as the trials of
one study; ``ropesway study --report-only`` then evaluates them and writes the rliable tables. ``search`` tunes one
algorithm on one set-up's training distribution: TPE proposes hyperparameters (:data:`SPACES`, over the study's
own settings for that set-up), a median pruner stops trials whose validation return falls below the median of
earlier trials at the same step, and a trial's value is its best validation return (train.py's fixed
validation set). Runs go to ``<runs>/<study name>/trial_<n>`` (``runs/sweeps``).

Storage (``--storage``): ``sqlite:///runs/sweeps/optuna.db`` by default (embedded, nothing to start); any
SQLAlchemy URL, e.g. ``postgresql://user:password@host/db`` (``pip install psycopg2-binary``); or
``journal:<file>``, Optuna's journal file on a shared file system. On several machines, run the same command on
each, with the same ``--storage`` and ``--study-name``: the workers share the trials. ``--workers N`` starts N
workers on this machine (each trains with one torch thread). An interrupted trial (a killed worker, a lost
machine) is failed after its heartbeat stops (``--grace`` s) and retried; the retry resumes the run from its
checkpoints when it can read them (the same machine, or a shared ``--runs``). See ``ropesway_gym.rl.trials``.
``python sweep.py ...`` at the repository's top is the same command.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import socket
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import numpy as np
import optuna
import torch

from ropesway_gym._paths import REPO
from ropesway_gym.experiments import study as study_spec  # the study's runs: budgets, families, run directories
from ropesway_gym.rl import trials
from ropesway_gym.rl.names import canonical_algo

ROOT = REPO
DEFAULT_STORAGE = f"sqlite:///{ROOT / 'runs' / 'sweeps' / 'optuna.db'}"
#: ``--budget-scale``'s range: a run's budget at least ``MIN_STEPS`` env steps (a far shorter run ends before its
#: first validation, and its trial fails), at most ``MAX_BUDGET_SCALE`` times the study's.
MIN_STEPS, MAX_BUDGET_SCALE = 10_000, 100.0


# ------------------------------------------------------------------------------------------------------ grid
def grid_runs(args: argparse.Namespace) -> dict[str, Callable[[optuna.Trial], float]]:
    """The study's runs by name, each a function that trains (or resumes, or finds finished) the run."""

    def train(setup: str, algo: str, seed: int) -> Callable[[optuna.Trial], float]:
        def run(trial: optuna.Trial) -> float:
            name, wall, status = study_spec.train_one(args.runs, setup, algo, seed, args.budget_scale)
            trial.set_user_attr("wall_s", round(wall, 1))
            trial.set_user_attr("host", socket.gethostname())
            print(f"{name}: {wall:.0f} s, {status}", flush=True)
            if not status.startswith("done"):
                raise RuntimeError(f"{name}: {status}")
            return study_spec.best_validation(study_spec.run_dir(args.runs, setup, algo, seed))

        return run

    return {f"{p}/{a}/s{s}": train(p, a, s) for p in args.setups for a in args.algos for s in args.seeds
            if study_spec.has_budget(p, a)}  # fmt: skip


# ---------------------------------------------------------------------------------------------------- search
SPACES = trials.SPACES


def search_objective(args: argparse.Namespace, train: ModuleType) -> Callable[[optuna.Trial], float]:
    """A trial: train ``args.algo`` on ``args.setup`` with the study's settings and the trial's hyperparameters,
    report each validation to the pruner; its value is the best validation return."""
    steps = study_spec.budget(args.setup, args.algo, args.budget_scale)

    def objective(trial: optuna.Trial) -> float:
        hp = SPACES[args.algo](trial)
        if isinstance(hp.get("net_arch"), str):
            hp["net_arch"] = [int(hp["net_arch"])] * 2
        log_dir, name = args.runs / args.study_name, f"trial_{trials.root_number(trial)}"
        argv = study_spec.train_argv(args.setup, args.algo, args.seed, steps, log_dir, name, hp)
        # what train.py was given: `status` prints it for the best trial
        trial.set_user_attr("hyperparams", study_spec.study_hyperparams(args.setup, args.algo, steps, hp))
        pruned = False

        def report(step: int, mean: float) -> bool:
            nonlocal pruned
            trial.report(mean, step)
            pruned = trial.should_prune()
            return not pruned

        path = train.main(argv, on_validation=report)
        trial.set_user_attr("run_dir", str(path))
        if pruned:
            raise optuna.TrialPruned()
        if args.objective == "task":
            value = task_value(path, args.setup)
            trial.set_user_attr("best_validation_return", study_spec.best_validation(path))
            print(f"trial {trials.root_number(trial)}: task metric on validation seeds {value:.6g}", flush=True)
            return value
        return study_spec.best_validation(path)

    return objective


def task_value(path: Path, setup: str, which: str = "validation") -> float:
    """``--objective task``: the run's best model scored by its set-up's task (the first of
    ``study.TASK_SETUPS[setup]``) on that task's validation seeds, the benchmark's (``which="test"``: its test seeds,
    for ``status --test``, which reports and never chooses), as a value to maximise: ``zeta_eq`` of a free decay,
    minus the sway of a forced task. Training's own validation return need not follow it: on ``decay_clone_long``
    two trials whose best validation returns were 2816 and 2698 (the recipe's runs: 2540-2577) scored 0.95 and 0.90
    of the law's ``zeta_eq`` on ``decay_1m``'s test seeds."""
    from ropesway_gym.evaluation.episodes import score_task
    from ropesway_gym.experiments.bench import BENCH, agent_config
    from ropesway_gym.rl.agents import load_agent

    tasks = study_spec.TASK_SETUPS.get(setup)
    if not tasks:
        raise SystemExit(f"--objective task is not allowed for --setup={setup!r}: it is not scored on a task")
    b = BENCH[tasks[0]]
    r = score_task(b.task, load_agent(path, model_file="best_model.zip"), b.seeds(which),
                   agent_config(b.task.config, path))  # fmt: skip
    values = np.where(r.terminated, np.nan, r.values)
    mean = float(np.mean(values)) if np.all(np.isfinite(values)) else -np.inf
    return mean if b.higher_is_better else -mean


# ------------------------------------------------------------------------------------------------------ main
def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="mode", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--storage", default=DEFAULT_STORAGE, help="sqlite:///<f>, SQLAlchemy URL, journal:<f>")
    common.add_argument("--study-name", default=None)
    common.add_argument("--workers", type=int, default=1, help="worker processes on this machine")
    common.add_argument("--budget-scale", type=float, default=1.0)
    common.add_argument("--grace", type=float, default=trials.GRACE, help="s without heartbeat before a retry")
    common.add_argument("--heartbeat", type=float, default=trials.HEARTBEAT, help="s between heartbeats")
    common.add_argument("--poll", type=float, default=10.0, help="s between looks at trials run elsewhere")
    g = sub.add_parser("grid", parents=[common], help="the learned-agents study's runs, each once")
    g.add_argument("--setups", "--plants", dest="setups", nargs="+", default=list(study_spec.SETUPS),
                   choices=study_spec.SETUPS, help="the study's set-ups (--plants: the old spelling)")  # fmt: skip
    g.add_argument("--algos", nargs="+", default=list(study_spec.ALGOS), choices=study_spec.ALGOS, type=canonical_algo)
    g.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    g.add_argument("--runs", type=Path, default=ROOT / "runs" / "study")
    s = sub.add_parser("search", parents=[common], help="TPE search (a median pruner on validation returns)")
    s.add_argument("--algo", required=True, choices=sorted(SPACES), type=canonical_algo)
    s.add_argument("--setup", "--plant", dest="setup", default="decay_1m", choices=study_spec.SETUPS,
                   help="the study's set-up whose training the search tunes (--plant: the old spelling)")  # fmt: skip
    s.add_argument("--trials", type=int, default=40, help="finished trials over all workers")
    s.add_argument("--seed", type=int, default=0, help="training seed of every trial; the sampler's seed + worker")
    s.add_argument("--worker-id", type=int, default=0, help="distinguishes the samplers of this machine's workers")
    s.add_argument("--runs", type=Path, default=ROOT / "runs" / "sweeps")
    s.add_argument("--objective", choices=("return", "task"), default="return",
                   help="a trial's value: its best validation return, or its task's metric on the task's validation "
                   "seeds (task set-ups)")  # fmt: skip
    st = sub.add_parser("status", parents=[common], help="a study's trials")
    st.add_argument("--test", metavar="SETUP", choices=sorted(study_spec.TASK_SETUPS), default=None,
                    help="also score the best complete trial's best model on SETUP's task's test seeds")  # fmt: skip
    args = ap.parse_args(argv)
    if args.workers < 1:
        ap.error(f"--workers={args.workers} is not allowed: --workers must be >= 1")
    if not (math.isfinite(args.budget_scale) and 0 < args.budget_scale <= MAX_BUDGET_SCALE):
        ap.error(f"--budget-scale={args.budget_scale} is not allowed: --budget-scale must be a finite number > 0 and "
                 f"<= {MAX_BUDGET_SCALE:g}")  # fmt: skip
    if args.mode in ("grid", "search"):
        if args.mode == "grid":
            pairs = [(p, a) for p in args.setups for a in args.algos if study_spec.has_budget(p, a)]
            if not pairs:
                ap.error(f"--setups {args.setups} with --algos {args.algos}: no set-up trains any of these algorithms")
        elif study_spec.has_budget(args.setup, args.algo):
            pairs = [(args.setup, args.algo)]
        else:
            ap.error(f"--algo={args.algo!r} is not allowed with --setup={args.setup!r}: it trains "
                     f"{sorted(study_spec.BUDGETS[args.setup])}")  # fmt: skip
        steps, setup, algo = min((study_spec.budget(p, a, args.budget_scale), p, a) for p, a in pairs)
        if steps < MIN_STEPS:
            ap.error(f"--budget-scale={args.budget_scale} is not allowed: it gives {setup}/{algo} {steps} env steps, "
                     f"and a run needs at least {MIN_STEPS:,}")  # fmt: skip
    if not (args.heartbeat > 0 and args.grace > args.heartbeat):
        ap.error(f"--grace={args.grace} with --heartbeat={args.heartbeat} is not allowed: need grace > heartbeat > 0")
    if args.mode == "search" and args.objective == "task" and args.setup not in study_spec.TASK_SETUPS:
        ap.error(f"--objective task is not allowed with --setup={args.setup!r}: it needs a set-up scored on a task "
                 f"({', '.join(study_spec.TASK_SETUPS)})")  # fmt: skip
    if args.mode == "search" and args.trials < 1:
        ap.error(f"--trials={args.trials} is not allowed: --trials must be >= 1")
    if args.study_name is None:
        args.study_name = "learned_study" if args.mode in ("grid", "status") else f"search_{args.algo}_{args.setup}"
    return args


def spawn_workers(argv: list[str], n: int) -> list[subprocess.Popen[bytes]]:
    """``n`` more copies of this command on this machine, each with ``--workers 1`` and its own ``--worker-id``."""
    base = [sys.executable, "-m", "ropesway_gym.experiments.sweep", *argv, "--workers", "1"]
    ids = [["--worker-id", str(i)] if argv[0] == "search" else [] for i in range(1, n + 1)]
    return [subprocess.Popen([*base, *i]) for i in ids]


#: Complete trials below which :func:`importances` says nothing.
MIN_IMPORTANCE_TRIALS = 4


def status(args: argparse.Namespace) -> None:
    for prefix in ("sqlite:///", "journal:"):  # a file that is not there holds no study: say so, create nothing
        if args.storage.startswith(prefix) and not Path(args.storage[len(prefix) :]).is_file():
            raise SystemExit(f"--storage={args.storage!r} is not allowed: {args.storage[len(prefix) :]} does not exist")
    storage = trials.make_storage(args.storage)
    try:
        study = optuna.load_study(study_name=args.study_name, storage=storage)
    except KeyError:
        known = optuna.get_all_study_names(storage)
        raise SystemExit(f"--study-name={args.study_name!r} is not allowed: {args.storage} holds {known}") from None
    found = study.get_trials(deepcopy=False)
    counts: dict[str, int] = {}
    for t in found:
        counts[t.state.name] = counts.get(t.state.name, 0) + 1
    print(f"study {args.study_name!r} in {args.storage}: {len(found)} trials {counts}")
    for t in found:
        extra = {k: v for k, v in t.user_attrs.items() if k not in ("heartbeat", "hyperparams")}
        value = "" if t.value is None else f" value {t.value:.4g}"
        print(f"  {t.number:4d} {t.state.name:8s}{value} {t.params} {extra}")
    done = [t for t in found if t.state == optuna.trial.TrialState.COMPLETE]
    if done:
        best = max(done, key=lambda t: t.value if t.value is not None else -np.inf)
        print(f"best: trial {best.number}, value {best.value:.4g}, {best.params}")
        if "hyperparams" in best.user_attrs:
            given = (f"{k}={json.dumps(v).replace(' ', '')}" for k, v in best.user_attrs["hyperparams"].items())
            print("  train.py --hyperparams " + " ".join(given))
    for param, weight in importances(study).items():
        print(f"  importance {param:16s} {weight:.3f}")
    if args.test and done:
        run = Path(best.user_attrs.get("run_dir", ""))
        if not (run / "best_model.zip").is_file():
            raise SystemExit(f"--test={args.test!r} is not allowed here: trial {best.number}'s run {run} has no "
                             "best_model.zip on this machine")  # fmt: skip
        on_test = task_value(run, args.test, "test")
        print(f"  best trial {best.number} on {args.test}'s test seeds: {abs(on_test):.6g}")


def importances(study: optuna.Study) -> dict[str, float]:
    """Optuna's parameter importances of ``study``'s complete trials, largest first: PED-ANOVA (Optuna's own, needs no
    scikit-learn; fANOVA, its default, does), empty with fewer than :data:`MIN_IMPORTANCE_TRIALS` complete trials."""
    done = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    if len(done) < MIN_IMPORTANCE_TRIALS:
        return {}
    evaluator = optuna.importance.PedAnovaImportanceEvaluator()
    return {k: float(v) for k, v in optuna.importance.get_param_importances(study, evaluator=evaluator).items()}


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parse_args(argv)
    torch.set_num_threads(1)
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # for the workers and runs it starts: one thread each
    if args.mode == "status":
        status(args)
        return
    extra = spawn_workers(strip_workers(argv), args.workers - 1)
    try:
        if args.mode == "grid":
            from ropesway_gym.rl.training import DIE_WITH_PARENT

            # Each run is a train.py child: it dies with this worker (kill -9 too), and its run-folder lock refuses a
            # second training of the folder while it lives.
            os.environ[DIE_WITH_PARENT] = str(os.getpid())
            study = trials.open_study(args.storage, args.study_name)
            final = trials.grid_worker(study, grid_runs(args), grace=args.grace, heartbeat=args.heartbeat,
                                       poll=args.poll)  # fmt: skip
            n = sum(bool(s.get("COMPLETE")) for s in final.values())
            print(f"grid {args.study_name!r}: {n} of {len(final)} runs complete; report: "
                  f"ropesway study --report-only --runs {args.runs}")  # fmt: skip
            if n < len(final):  # the others failed their last attempt
                failed = sorted(r for r, s in final.items() if not s.get("COMPLETE"))
                raise SystemExit(f"grid {args.study_name!r}: {failed} failed (status: ropesway sweep status)")
        else:
            from ropesway_gym.rl import training as train

            study = trials.open_study(args.storage, args.study_name, make_sampler(args.seed, args.worker_id, 0),
                                     make_pruner(args.objective))  # fmt: skip
            study.sampler = make_sampler(args.seed, args.worker_id, len(study.trials))
            n = trials.search_worker(study, search_objective(args, train), args.trials, grace=args.grace,
                                     heartbeat=args.heartbeat, poll=args.poll)  # fmt: skip
            print(f"search {args.study_name!r}: {n} finished trials; best value {study.best_value:.4g}, "
                  f"{study.best_params}")  # fmt: skip
    finally:
        for p in extra:
            p.wait()


def make_pruner(objective: str) -> optuna.pruners.BasePruner:
    """The search's pruner: the median of earlier trials' validation returns at the same step (``--objective
    return``), or none (``--objective task``). The intermediate values a trial reports are validation returns, and
    the task objective does not follow them: with the median pruner every trial of ``search_ppo_decay_clone_long_task``
    from 9 to 13 was stopped at its first validation after the actor's release (400k steps, returns 1029-2582 against
    a median of 2698), while trial 1, whose return there was 2512, ended at 0.00684, the study's second best."""
    if objective == "task":
        return optuna.pruners.NopPruner()
    return optuna.pruners.MedianPruner(n_startup_trials=5, n_warmup_steps=0)


def make_sampler(seed: int, worker_id: int, n_trials: int) -> optuna.samplers.TPESampler:
    """TPE for a worker that joins a study holding ``n_trials`` trials: seeded by ``seed``, the worker and that count,
    so a study resumed in a later chunk draws new start-up samples instead of repeating the first chunk's (seeded by
    ``seed + worker_id`` alone, trials 5-7 of ``search_ppo_decay_clone_long_task`` repeated trials 0-2)."""
    return optuna.samplers.TPESampler(n_startup_trials=8, seed=seed + worker_id + 1000 * n_trials)


def strip_workers(argv: list[str]) -> list[str]:
    """``argv`` without its ``--workers N`` (the spawned workers get ``--workers 1``)."""
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a == "--workers":
            skip = True
        elif not a.startswith("--workers="):
            out.append(a)
    return out


if __name__ == "__main__":
    main()
