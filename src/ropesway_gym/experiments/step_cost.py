"""Step cost of the converged plant against its size: env-steps (decisions of 0.1 s) per second and us per decision.

Run: ``python -m ropesway_gym.experiments.step_cost [--quick]`` (``python baselines/bench_converged.py`` is the same
command). Single process, one core (no BLAS threads: ``OPENBLAS_NUM_THREADS=1``, which the script sets), random
actions held for the run, after a warm-up; the single env (``gym.make``) and the native vector env of 64 ropes
(``gym.make_vec``), for the paper's 2-mode plant and the converged plant with 25 to 1600 elements (the default is
200). Per decision the cost is O(N): 10 Gauss-Legendre samples (O(N) each), the sensors and the energy in modal
coordinates (precomputed rows), ``info["q"]`` by an (N, n_q) product.
"""

from __future__ import annotations

import argparse
import math
import platform
import time
from typing import Any

import gymnasium as gym
import numpy as np

import ropesway_gym  # noqa: F401
from ropesway_gym.experiments.speed import rate

SIZES = (25, 50, 100, 200, 400, 800, 1600)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="sizes up to 200, 0.3 s per measurement")
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--num-envs", type=int, default=64)
    args = ap.parse_args(argv)
    if not (math.isfinite(args.seconds) and args.seconds > 0) or args.num_envs < 1:
        ap.error(f"--seconds={args.seconds} --num-envs={args.num_envs} is not allowed: need seconds > 0, num-envs >= 1")
    seconds = 0.3 if args.quick else args.seconds
    sizes = [s for s in SIZES if s <= 200] if args.quick else list(SIZES)
    n = args.num_envs
    print(f"# Converged plant: step cost against size ({platform.processor() or platform.machine()}, one core)\n")
    print(f"| plant | modes N | single env: steps/s | us/decision | vector env ({n}): steps/s | us/decision/env |")
    print("|---|---|---|---|---|---|")
    for size in [None, *sizes]:
        kw: dict[str, Any] = {"plant": "paper"} if size is None else {"plant": "converged", "n_elements": size}
        env = gym.make("RopeSway-v0", max_episode_steps=10**9, **kw)
        env.reset(seed=0)
        a = env.action_space.sample()
        r1 = rate(lambda: env.step(a), 1, seconds)  # noqa: B023 (called in this iteration)
        vec = gym.make_vec("RopeSway-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw)
        vec.reset(seed=0)
        av = np.tile(a, (n, 1))
        rv = rate(lambda: vec.step(av), n, seconds)  # noqa: B023
        modes = env.unwrapped.plant_model.n_modes  # type: ignore[attr-defined]
        name = "paper (2 modes)" if size is None else f"converged, {size} elements"
        print(f"| {name} | {modes} | {r1:.0f} | {1e6 / r1:.0f} | {rv:.0f} | {1e6 / rv:.1f} |", flush=True)
        env.close()
        vec.close()
    print(f"\n(timed {seconds:g} s per entry, {time.strftime('%Y-%m-%d')})")


if __name__ == "__main__":
    main()
