"""Environment throughput: agent decisions per second and simulated seconds per wall second.

Run: ``python -m ropesway_gym.experiments.throughput [--modes 2 10 50] [--steps 2000] [--scenario random] [--plant
paper] [--n-envs 1]`` (``python baselines/bench_env.py`` is the same command). Prints one markdown row per mode
count, timed over ``--steps`` decisions of random actions after a warm-up (single process, one core): one env, or with
``--n-envs N`` the native vector env of N ropes (decisions counted per rope). ``--scenario car_trip`` times the moving
car (``ropesway_gym.physics.moving_plant``); ``--plant converged`` the converged plant (``--modes`` is then ignored:
200 elements).
"""

from __future__ import annotations

import argparse
import platform
import time
from typing import Any

import gymnasium as gym
import numpy as np

import ropesway_gym  # noqa: F401


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    ap.add_argument("--modes", type=int, nargs="+", default=[2, 10, 50])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--scenario", default="random")
    ap.add_argument("--plant", choices=("paper", "converged"), default="paper")
    ap.add_argument("--n-envs", type=int, default=1)
    args = ap.parse_args(argv)
    for name, v in (("--n-envs", args.n_envs), ("--steps", args.steps), *(("--modes", m) for m in args.modes)):
        if v < 1:
            ap.error(f"{name}={v} is not allowed: {name} must be >= 1")
    print(
        f"# RopeSway-v0 throughput ({platform.processor() or platform.machine()}, Python {platform.python_version()}): "
        f"scenario={args.scenario}, plant={args.plant}, {args.n_envs} env(s)"
    )
    print("| n_modes | rope-decisions/s | ms per rope-decision | simulated s per wall s (all ropes) |")
    print("|---|---|---|---|")
    modes = args.modes if args.plant == "paper" else args.modes[:1]
    B = args.n_envs
    for n in modes:
        kwargs = {"scenario": args.scenario, "plant": args.plant, "n_modes": n, "max_episode_steps": args.steps + 10}
        env: Any
        if B == 1:
            env = gym.make("RopeSway-v0", **kwargs)
        else:
            env = gym.make_vec("RopeSway-v0", num_envs=B, vectorization_mode="vector_entry_point", **kwargs)
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        actions = rng.uniform(-1, 1, (args.steps + 10, B, 1)).astype(np.float32)
        for a in actions[:10]:
            env.step(a if B > 1 else a[0])
        t0 = time.perf_counter()
        for a in actions[10:]:
            env.step(a if B > 1 else a[0])
        wall = time.perf_counter() - t0
        period = env.unwrapped.config.decision_period
        rate = args.steps * B / wall  # rope-decisions per second
        print(f"| {n} | {rate:.0f} | {1e3 / rate:.3f} | {rate * period:.0f} |")


if __name__ == "__main__":
    main()
