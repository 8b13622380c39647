"""Share of training wall time spent in the environment, for the shipped PPO and SAC configurations.

    python -m ropesway_gym.experiments.profile_training --algo ppo --timesteps 100000
    python -m ropesway_gym.experiments.profile_training --algo sac --timesteps 10000

(``python baselines/profile_training.py`` is the same command.)

Two measurements of the same configuration (``agents/hyperparams/<algo>.yml``, validation runs included):

1. cProfile over ``ropesway train`` (``ropesway_gym.rl.training``): cumulative time inside
   ``RopeSwayEnv.step/reset`` and
   ``RopeSwayVectorEnv.step/reset`` (the environment), and inside SB3's vec-env layer around it (Monitor,
   VecNormalize, the native-env adapter), against the whole run. The profiler slows Python code more than
   torch's compiled kernels, so this share is an upper bound.
2. Without a profiler: the wall time of ``train.py``, against the wall time of stepping the same envs (same
   vec-env layer, same number of env steps and validation episodes) with random actions.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import tempfile
import time

import numpy as np

from ropesway_gym.rl import training as train


def env_time(stats: pstats.Stats) -> tuple[float, float]:
    """Cumulative seconds inside the env's step/reset, and inside SB3's ``VecEnv.step`` (wrappers included)."""
    env, layer = 0.0, 0.0
    for (file, _, name), (_, _, _, ct, _) in stats.stats.items():  # type: ignore[attr-defined]
        if name in ("step", "reset") and file.endswith(("envs/rope_sway.py", "envs/rope_sway_vector.py")):
            env += ct
        if name == "step" and file.endswith("base_vec_env.py"):  # VecEnv.step: the outermost wrapper's
            layer += ct
    return env, layer


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--algo", choices=["ppo", "sac"], required=True)
    ap.add_argument("--timesteps", type=int, default=None, help="default: 500000 (ppo), 10000 (sac)")
    ap.add_argument("--eval-freq", type=int, default=None, help="validation period (default: the yml's)")
    ap.add_argument(
        "--hyperparams",
        nargs="*",
        default=[],
        metavar="K=V",
        help="overrides, e.g. learning_starts=500 to measure SAC's steady state in a short run",
    )
    args = ap.parse_args(argv)
    steps = args.timesteps or (500_000 if args.algo == "ppo" else 10_000)
    hp = train.load_hyperparams(args.algo, "RopeSway-v0", train.parse_kv(args.hyperparams, "--hyperparams"))
    n_envs = int(hp.get("n_envs", 1))
    # Validation as often, relative to the run, as in a full run.
    eval_freq = args.eval_freq or int(hp.get("eval_freq", 20_000))
    n_eval = int(hp.get("n_eval_episodes", 10))
    evals = steps // eval_freq
    print(
        f"{args.algo}: {steps} env steps, {n_envs} envs ({hp.get('vec_env', 'dummy')}), "
        f"{evals} validation runs of {n_eval} episodes"
    )

    def argv_train(tmp: str) -> list[str]:
        return [
            "--algo",
            args.algo,
            "--timesteps",
            str(steps),
            "--log-dir",
            tmp,
            "--no-progress",
            "--hyperparams",
            f"eval_freq={eval_freq}",
        ]

    with tempfile.TemporaryDirectory() as tmp:
        prof = cProfile.Profile()
        t0 = time.perf_counter()
        prof.runcall(train.main, argv_train(tmp))
        wall_prof = time.perf_counter() - t0
    stats = pstats.Stats(prof)
    env_s, layer_s = env_time(stats)

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        train.main(argv_train(tmp))
        wall = time.perf_counter() - t0

    env_kwargs = dict(hp.get("env_kwargs") or {})
    venv = train.make_env("RopeSway-v0", env_kwargs, n_envs, 0, str(hp.get("vec_env", "dummy")))
    venv.reset()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (64, n_envs, 1)).astype(np.float32)
    t0 = time.perf_counter()
    for k in range(steps // n_envs):
        venv.step(actions[k % 64])
    env_train = time.perf_counter() - t0
    eval_env = train.make_env("RopeSway-v0", env_kwargs, n_eval, 0, "native")  # train.py validates on it
    eval_env.reset()
    eval_actions = rng.uniform(-1, 1, (64, n_eval, 1)).astype(np.float32)
    t0 = time.perf_counter()
    for k in range(evals * 2000):
        eval_env.step(eval_actions[k % 64])
    env_val = time.perf_counter() - t0
    env_only = env_train + env_val

    print("| measurement | training wall (s) | in the env (s) | share |")
    print("|---|---|---|---|")
    print(
        f"| cProfile: RopeSwayEnv / RopeSwayVectorEnv step+reset | {wall_prof:.1f} | {env_s:.1f} | "
        f"{100 * env_s / wall_prof:.1f}% |"
    )
    print(
        f"| cProfile: SB3 VecEnv.step incl. wrappers (train + validation) | {wall_prof:.1f} | {layer_s:.1f} | "
        f"{100 * layer_s / wall_prof:.1f}% |"
    )
    print(
        f"| no profiler: same env steps with random actions (training {env_train:.1f} s + validation "
        f"{env_val:.1f} s) | {wall:.1f} | {env_only:.1f} | {100 * env_only / wall:.1f}% |"
    )


if __name__ == "__main__":
    main()
