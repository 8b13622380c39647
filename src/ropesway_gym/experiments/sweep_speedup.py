"""Speed-up of sweep.py's workers: one grid study trained by 1 worker, then the same grid by N workers.

    python -m ropesway_gym.experiments.sweep_speedup [--workers 2] [--seeds 0 1 2 3] [--budget-scale 0.05]

``python baselines/bench_sweep.py`` is the same command.

Each measurement is a fresh study (SQLite in a temporary folder) of PPO runs of the learned-agents study's ``paper``
set-up (the paper plant), seeds ``--seeds``, each ``--budget-scale`` times that study's budget (0.05: 100k env
steps). It prints the wall time of each and their ratio. On a machine with N free cores the ratio approaches N,
less the study's own overhead (worker start-up, the SQLite lock, runs of unequal length at the end).
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time


def timed_grid(workers: int, seeds: list[str], scale: float) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "ropesway_gym.experiments.sweep", "grid", "--setups", "paper", "--algos", "ppo",
               "--seeds", *seeds, "--budget-scale", str(scale), "--runs", f"{tmp}/runs", "--storage",
               f"sqlite:///{tmp}/s.db", "--workers", str(workers), "--poll", "1"]  # fmt: skip
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stderr=subprocess.DEVNULL)  # per-trial lines show progress; no Optuna log
        return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seeds", nargs="+", default=["0", "1", "2", "3"])
    ap.add_argument("--budget-scale", type=float, default=0.05)
    args = ap.parse_args(argv)
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores; grid of {len(args.seeds)} PPO runs "
          f"on the paper plant at budget scale {args.budget_scale}", flush=True)  # fmt: skip
    one = timed_grid(1, args.seeds, args.budget_scale)
    print(f"1 worker: {one:.0f} s", flush=True)
    many = timed_grid(args.workers, args.seeds, args.budget_scale)
    print(f"{args.workers} workers: {many:.0f} s; speed-up {one / many:.2f}x", flush=True)


if __name__ == "__main__":
    main()
