"""A worker of a toy study, for tests/test_sweeps.py: runs that only log their start and end.

    python tests/sweep_worker.py grid STORAGE NAME LOGDIR N_RUNS [--block RUN]
    python tests/sweep_worker.py search STORAGE NAME LOGDIR N_TRIALS

A grid run ``r<k>`` appends ``start`` and ``end`` lines to ``LOGDIR/r<k>.log`` around a 0.2-s sleep and returns
``k``; with ``--block RUN``, that run's first attempt (a trial with no ``retry_of``) sleeps for 10 minutes instead,
so the test can kill its worker mid-run. A search trial samples ``x`` in [-1, 1] and logs to ``LOGDIR/t<n>.log``.
Heartbeat every 0.5 s, grace 5 s (a loaded machine can hold a heartbeat back by a second: a shorter grace
would fail live trials), poll 0.2 s.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

import optuna

from ropesway_gym.rl import trials

BEAT = {"heartbeat": 0.5, "grace": 5.0, "poll": 0.2}


def main() -> None:
    mode, storage, name, logdir, n = sys.argv[1], sys.argv[2], sys.argv[3], Path(sys.argv[4]), int(sys.argv[5])
    block = sys.argv[sys.argv.index("--block") + 1] if "--block" in sys.argv else None
    optuna.logging.set_verbosity(optuna.logging.WARNING)

    def log(path: Path, line: str) -> None:
        with path.open("a") as f:
            f.write(line + "\n")

    def job(k: int) -> Callable[[optuna.Trial], float]:
        def run(trial: optuna.Trial) -> float:
            run_name = f"r{k}"
            log(logdir / f"{run_name}.log", f"start {trial.number}")
            time.sleep(600 if run_name == block and "retry_of" not in trial.user_attrs else 0.2)
            log(logdir / f"{run_name}.log", f"end {trial.number}")
            return float(k)

        return run

    study = trials.open_study(storage, name, optuna.samplers.RandomSampler(seed=len(sys.argv)))
    if mode == "grid":
        trials.grid_worker(study, {f"r{k}": job(k) for k in range(n)}, **BEAT)
    else:

        def objective(trial: optuna.Trial) -> float:
            x = trial.suggest_float("x", -1.0, 1.0)
            log(logdir / f"t{trial.number}.log", "run")
            time.sleep(0.2)
            return -x * x

        trials.search_worker(study, objective, n, **BEAT)


if __name__ == "__main__":
    main()
