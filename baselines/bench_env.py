"""Environment throughput: agent decisions per second and simulated seconds per wall second.

Run: ``python baselines/bench_env.py [--modes 2 10 50] [--steps 2000]``. Prints one markdown row per
mode count, timed over one episode of random actions after a warm-up (single process, one core).
"""

from __future__ import annotations

import argparse
import platform
import time

import gymnasium as gym
import numpy as np

import ropesway_gym  # noqa: F401


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--modes", type=int, nargs="+", default=[2, 10, 50])
    ap.add_argument("--steps", type=int, default=2000)
    args = ap.parse_args()
    print(
        f"# RopeSway-v0 throughput ({platform.processor() or platform.machine()}, Python {platform.python_version()})"
    )
    print("| n_modes | decisions/s | samples/s (dt = 0.01 s) | simulated s per wall s |")
    print("|---|---|---|---|")
    for n in args.modes:
        env = gym.make("RopeSway-v0", scenario="random", n_modes=n, max_episode_steps=args.steps + 10)
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        actions = rng.uniform(-1, 1, (args.steps + 10, 1)).astype(np.float32)
        for a in actions[:10]:
            env.step(a)
        t0 = time.perf_counter()
        for a in actions[10:]:
            env.step(a)
        wall = time.perf_counter() - t0
        fs = env.unwrapped.frame_skip
        print(f"| {n} | {args.steps / wall:.0f} | {args.steps * fs / wall:.0f} | {args.steps * fs * 0.01 / wall:.0f} |")


if __name__ == "__main__":
    main()
