"""Throughput of the native vector env against the single env, SyncVectorEnv and Gymnasium's references.

Run: ``python -m ropesway_gym.experiments.vector_throughput [--quick]`` (``python baselines/bench_vector.py`` is the
same command). Everything is measured side by side in one run (single process, one core: ``OPENBLAS_NUM_THREADS=1``,
which the script sets): env-steps (agent decisions) per second with random actions, after a warm-up.
"""

from __future__ import annotations

import argparse
import platform
import tracemalloc
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import ropesway_gym  # noqa: F401
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.experiments.speed import rate


def single(env_id: str, seconds: float, **kw: Any) -> float:
    env = gym.make(env_id, max_episode_steps=10**9, **kw)
    env.reset(seed=0)
    a = env.action_space.sample()
    return rate(lambda: env.step(a), 1, seconds)


def vector(make: Callable[[int], gym.vector.VectorEnv], n: int, seconds: float) -> float:
    envs = make(n)
    envs.reset(seed=0)
    envs.action_space.seed(0)
    a = envs.action_space.sample()
    return rate(lambda: envs.step(a), n, seconds)


def memory_per_env(n: int) -> float:
    """Bytes allocated per sub-environment to build, reset and step a RopeSwayVectorEnv of n envs."""
    tracemalloc.start()
    envs = RopeSwayVectorEnv(n)
    envs.reset(seed=0)
    envs.step(np.zeros((n, 1), np.float32))
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    del envs
    return current / n


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="shorter timings (about 10 s in all)")
    args = ap.parse_args(argv)
    sec = 0.15 if args.quick else 1.0
    sizes = [1, 64, 1024] if args.quick else [1, 64, 1024, 4096]

    def rope(n: int, **kw: Any) -> gym.vector.VectorEnv:
        return gym.make_vec("RopeSway-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw)

    def cartpole(n: int) -> gym.vector.VectorEnv:
        return gym.make_vec("CartPole-v1", num_envs=n, vectorization_mode="vector_entry_point")

    def sync(n: int) -> gym.vector.VectorEnv:
        return gym.make_vec("RopeSway-v0", num_envs=n, vectorization_mode="sync")

    print(f"# RopeSway-v0 vector throughput ({platform.machine()}, Python {platform.python_version()}, one core)")
    print()
    r_single, r_pend = single("RopeSway-v0", sec), single("Pendulum-v1", sec)
    print("| single env (gym.make) | env-steps/s |")
    print("|---|---|")
    print(f"| RopeSway-v0 (n_modes 2) | {r_single:,.0f} |")
    print(f"| Pendulum-v1 | {r_pend:,.0f} |")
    print(f"| ratio | {r_single / r_pend:.3f} |")
    print()
    r_sync = vector(sync, 4, sec)
    print("| num_envs | RopeSwayVectorEnv | SyncVectorEnv(RopeSway) | CartPoleVectorEnv | vs Sync | vs CartPole |")
    print("|---|---|---|---|---|---|")
    for n in sizes:
        r_vec, r_cp = vector(rope, n, sec), vector(cartpole, n, sec)
        print(
            f"| {n} | {r_vec:,.0f} | {r_sync:,.0f} (4 envs) | {r_cp:,.0f} "
            f"| {r_vec / r_sync:.0f}x | {r_vec / r_cp:.2f} |"
        )
    print()
    print("| n_modes (1024 envs) | env-steps/s | us per env-step |")
    print("|---|---|---|")
    for m in [2, 10, 50] if args.quick else [2, 10, 50, 200]:
        r = vector(lambda n, m=m: rope(n, n_modes=m), 1024, sec)  # type: ignore[misc]
        print(f"| {m} | {r:,.0f} | {1e6 / r:.2f} |")
    print()
    n_mem = 1024 if args.quick else 4096
    print(f"Memory: {memory_per_env(n_mem) / 1024:.1f} KiB per env at {n_mem} envs (tracemalloc, n_modes 2).")


if __name__ == "__main__":
    main()
