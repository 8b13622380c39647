"""Train a Stable-Baselines3 agent on RopeSway-v0 (or any registered env).

    python train.py --algo sac [--env RopeSway-v0] [--timesteps N] [--seed S] [--env-kwargs k=v ...]
                    [--hyperparams k=v ...] [--log-dir runs] [--resume]

Hyperparameters come from ``agents/hyperparams/<algo>.yml``: its ``default`` entry, updated by the entry keyed by
the env id (rl-baselines3-zoo's format, read with ``yaml.safe_load``; ``policy_kwargs`` is a mapping, not a
string to evaluate). ``--env-kwargs`` and ``--hyperparams`` values are parsed as YAML scalars or flow collections
(``n_steps=256``, ``net_arch=[64,64]``), never evaluated.

A run directory ``<log-dir>/<algo>/<env>_s<seed>/`` receives ``config.yml`` (the resolved configuration),
``command.txt``, TensorBoard logs (``tb/``), checkpoints (``checkpoints/``: model, normalisation statistics and,
for off-policy algorithms, the replay buffer), the evaluation history (``evaluations.npz``, ``learning_curve.csv``,
on a fixed-seed validation set), ``best_model.zip`` + ``best_vecnormalize.pkl`` (best validation score) and, at
the end, ``model.zip`` + ``vecnormalize.pkl`` and ``train_time.txt``. ``--resume`` continues from the newest
checkpoint, so an interrupted run loses at most one checkpoint interval.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import re
import shlex
import sys
import time
import warnings
from pathlib import Path
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # numpy's small products: no BLAS threads
import gymnasium as gym
import numpy as np
import torch
import yaml
from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecMonitor, VecNormalize

import ropesway_gym
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.learned import ALGOS
from ropesway_gym.sb3_vec import SB3VecEnvAdapter

ROOT = Path(__file__).resolve().parent
HYPERPARAMS = ROOT / "agents" / "hyperparams"
#: Validation episodes start from this seed; the benchmark's held-out episodes use seeds >= 1_000_000.
VALIDATION_SEED = 10_000
#: Keys of a hyperparameter entry that configure the run rather than the algorithm's constructor.
RUN_KEYS = (
    "n_timesteps",
    "n_envs",
    "normalize",
    "env_kwargs",
    "vec_env",
    "eval_freq",
    "n_eval_episodes",
    "checkpoint_freq",
    "policy",
)


def parse_kv(items: list[str], name: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not re.fullmatch(r"[A-Za-z_]\w*", key):
            raise SystemExit(f"{name}={item!r} is not allowed: {name} entries must look like key=value")
        out[key] = yaml.safe_load(value)
    return out


def load_hyperparams(algo: str, env_id: str, overrides: dict[str, Any]) -> dict[str, Any]:
    file = HYPERPARAMS / f"{algo}.yml"
    table = yaml.safe_load(file.read_text())
    if "default" not in table:
        raise SystemExit(f"{file} has no 'default' entry")
    hp = dict(table["default"])
    hp.update(table.get(env_id) or {})
    for key, value in overrides.items():  # net_arch=... and activation_fn=... go into policy_kwargs
        if key in ("net_arch", "log_std_init"):
            hp["policy_kwargs"] = {**(hp.get("policy_kwargs") or {}), key: value}
        else:
            hp[key] = value
    return hp


def algo_kwargs(hp: dict[str, Any]) -> dict[str, Any]:
    kw = {k: v for k, v in hp.items() if k not in RUN_KEYS}
    pk = dict(kw.pop("policy_kwargs", None) or {})
    if "activation_fn" in pk:
        name = str(pk["activation_fn"])
        allowed = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU}
        if name not in allowed:
            raise SystemExit(f"activation_fn={name!r} is not allowed: activation_fn must be one of {sorted(allowed)}")
        pk["activation_fn"] = allowed[name]
    if pk:
        kw["policy_kwargs"] = pk
    for key in ("learning_rate", "clip_range"):  # zoo's "lin_<value>": linear decay from value to 0
        if isinstance(kw.get(key), str) and kw[key].startswith("lin_"):
            kw[key] = linear_schedule(float(kw[key][4:]))
    return kw


def linear_schedule(initial: float) -> Any:
    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


def make_env(env_id: str, env_kwargs: dict[str, Any], n_envs: int, seed: int, vec_env: str) -> VecEnv:
    """``n_envs`` copies of the env; env ``i`` is seeded ``seed + i`` at its first reset. ``vec_env``: ``dummy``
    (one process), ``subproc`` (one process per env) or ``native`` (RopeSway's own batched vector env)."""
    if vec_env not in ("dummy", "subproc", "native"):
        raise SystemExit(f"vec_env={vec_env!r} is not allowed: vec_env must be 'dummy', 'subproc' or 'native'")
    if vec_env == "native":
        if env_id.rpartition(":")[2] != "RopeSway-v0":
            raise SystemExit(f"vec_env='native' is not allowed for env={env_id!r}: it is RopeSway-v0's own")
        # SB3 reads no env info entry: info_keys=() builds empty per-env dicts (plus SB3's terminal keys).
        venv = VecMonitor(SB3VecEnvAdapter(RopeSwayVectorEnv(num_envs=n_envs, **env_kwargs), info_keys=()))
        venv.seed(seed)
        return venv
    cls: type[DummyVecEnv] | type[SubprocVecEnv] = DummyVecEnv if vec_env == "dummy" else SubprocVecEnv
    env_id_full = env_id if ":" in env_id or vec_env == "dummy" else f"ropesway_gym:{env_id}"
    return make_vec_env(env_id_full, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs, vec_env_cls=cls)


def wrap_normalize(env: VecEnv, normalize: Any, gamma: float, stats: Path | None, training: bool) -> VecEnv:
    if not normalize:
        return env
    if stats is not None:
        vn = VecNormalize.load(str(stats), env)
        vn.training = training
        if not training:
            vn.norm_reward = False
        return vn
    opts = {"norm_obs": True, "norm_reward": True} if normalize is True else dict(normalize)
    if not training:
        opts["norm_reward"] = False
    vn = VecNormalize(env, gamma=gamma, training=training, **opts)
    return vn


class ValidationCallback(EvalCallback):
    """``EvalCallback`` on a fixed-seed validation set: the eval env is reseeded before every evaluation, so
    every evaluation sees the same episodes. Saves the normalisation statistics with the best model, keeps
    ``learning_curve.csv`` and, on resume, continues the evaluation history instead of starting it anew."""

    def __init__(self, eval_env: VecEnv, run_dir: Path, seed: int, resume_step: int | None, **kwargs: Any) -> None:
        super().__init__(eval_env, best_model_save_path=str(run_dir), log_path=str(run_dir), **kwargs)
        self.run_dir, self.val_seed = run_dir, seed
        history = run_dir / "evaluations.npz"
        if resume_step is not None and history.exists():  # keep the evaluations up to the checkpoint
            data = np.load(history)
            keep = data["timesteps"] <= resume_step
            self.evaluations_timesteps = list(data["timesteps"][keep])
            self.evaluations_results = [list(r) for r in data["results"][keep]]
            self.evaluations_length = [list(r) for r in data["ep_lengths"][keep]]
            if keep.any():
                self.best_mean_reward = float(np.max(np.mean(data["results"][keep], axis=1)))

    def _init_callback(self) -> None:
        with warnings.catch_warnings():  # validation runs in the native vector env whatever the training env is
            warnings.filterwarnings("ignore", "Training and eval env are not of the same type")
            super()._init_callback()

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self.eval_env.seed(self.val_seed)
            best_before = self.best_mean_reward
            t0 = time.perf_counter()
            ok = super()._on_step()
            self.logger.record("eval/wall_time_s", time.perf_counter() - t0)
            if self.best_mean_reward > best_before and isinstance(self.model.get_vec_normalize_env(), VecNormalize):
                self.model.get_vec_normalize_env().save(str(self.run_dir / "best_vecnormalize.pkl"))  # type: ignore[union-attr]
            self._write_curve()
            return ok
        return super()._on_step()

    def _write_curve(self) -> None:
        with (self.run_dir / "learning_curve.csv").open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["timesteps", "mean_return", "std_return"])
            for t, r in zip(self.evaluations_timesteps, self.evaluations_results, strict=True):
                w.writerow([int(t), f"{np.mean(r):.6g}", f"{np.std(r):.6g}"])


class PrunedCheckpoints(CheckpointCallback):
    """``CheckpointCallback`` that keeps only the newest ``keep`` checkpoints (a replay buffer is large)."""

    def __init__(self, save_freq: int, save_path: Path, keep: int = 2) -> None:
        super().__init__(save_freq, str(save_path), "model", save_replay_buffer=True, save_vecnormalize=True)
        self.keep, self.dir = keep, save_path

    def _on_step(self) -> bool:
        ok = super()._on_step()
        if self.n_calls % self.save_freq == 0:
            steps = sorted({int(m.group(1)) for p in self.dir.iterdir() if (m := re.search(r"_(\d+)_steps", p.name))})
            for old in steps[: -self.keep]:
                for p in self.dir.glob(f"model_*{old}_steps.*"):
                    if re.search(rf"_{old}_steps\.", p.name):
                        p.unlink()
        return ok


def latest_checkpoint(ckpt_dir: Path) -> tuple[int, Path] | None:
    found = [
        (int(m.group(1)), p) for p in ckpt_dir.glob("model_*_steps.zip") if (m := re.search(r"_(\d+)_steps", p.name))
    ]
    return max(found) if found else None


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--algo", required=True, choices=sorted(ALGOS))
    ap.add_argument("--env", default="RopeSway-v0")
    ap.add_argument("--timesteps", type=int, default=None, help="total env steps (default: n_timesteps of the yml)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V")
    ap.add_argument("--hyperparams", nargs="*", default=[], metavar="K=V", help="override entries of the yml")
    ap.add_argument("--log-dir", type=Path, default=ROOT / "runs")
    ap.add_argument("--run-name", default=None, help="default: <env>_s<seed>")
    ap.add_argument("--resume", action="store_true", help="continue from the newest checkpoint of the run")
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--verbose", type=int, default=0)
    args = ap.parse_args(argv)
    if args.timesteps is not None and args.timesteps < 1:
        raise SystemExit(f"--timesteps={args.timesteps} is not allowed: --timesteps must be >= 1")

    run_dir = args.log_dir / args.algo / (args.run_name or f"{args.env}_s{args.seed}")
    overrides = parse_kv(args.hyperparams, "--hyperparams")
    if args.resume and (run_dir / "config.yml").exists():  # the run's own configuration, then any overrides
        saved = yaml.safe_load((run_dir / "config.yml").read_text())
        hp = {**saved["hyperparams"], **overrides}
        env_kwargs = {**saved["env_kwargs"], **parse_kv(args.env_kwargs, "--env-kwargs")}
        total = int(args.timesteps if args.timesteps is not None else saved["n_timesteps"])
    else:
        hp = load_hyperparams(args.algo, args.env, overrides)
        env_kwargs = {**(hp.get("env_kwargs") or {}), **parse_kv(args.env_kwargs, "--env-kwargs")}
        total = int(args.timesteps if args.timesteps is not None else hp["n_timesteps"])
    n_envs = int(hp.get("n_envs", 1))
    ckpt_dir = run_dir / "checkpoints"
    resume_from = latest_checkpoint(ckpt_dir) if args.resume else None
    if args.resume and resume_from is None:
        raise SystemExit(f"--resume: no checkpoint in {ckpt_dir}")
    if not args.resume and ckpt_dir.exists() and any(ckpt_dir.iterdir()):
        raise SystemExit(f"{run_dir} already holds a run: pass --resume to continue it, or another --run-name")
    run_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(args.threads)

    config = {
        "algo": args.algo,
        "env": args.env,
        "env_kwargs": env_kwargs,
        "seed": args.seed,
        "n_timesteps": total,
        "hyperparams": hp,
        "versions": {
            "python": sys.version.split()[0],
            "ropesway_gym": ropesway_gym.__version__,
            "stable_baselines3": __import__("stable_baselines3").__version__,
            "torch": str(torch.__version__),
            "gymnasium": gym.__version__,
        },
    }
    (run_dir / "config.yml").write_text(yaml.safe_dump(config, sort_keys=False))
    with (run_dir / "command.txt").open("a") as f:
        f.write(
            shlex.join([Path(sys.executable).name, *sys.argv[:1], *(argv if argv is not None else sys.argv[1:])]) + "\n"
        )

    gamma = float(hp.get("gamma", 0.99))
    vec_env = str(hp.get("vec_env", "dummy"))
    done = resume_from[0] if resume_from else 0
    # A resumed run's envs start new random streams (seed shifted by the steps done), not the same episodes again.
    env = make_env(args.env, env_kwargs, n_envs, args.seed + done, vec_env)
    stats = ckpt_dir / f"model_vecnormalize_{done}_steps.pkl" if resume_from else None
    env = wrap_normalize(env, hp.get("normalize", False), gamma, stats if stats and stats.exists() else None, True)
    # Validation set: one episode per env, seeds VALIDATION_SEED + i, stepped together in RopeSway's native
    # vector env (wrapped at least as deeply as the training env: SB3 syncs VecNormalize wrapper by wrapper).
    n_eval = int(hp.get("n_eval_episodes", 10))
    eval_vec = "native" if args.env.rpartition(":")[2] == "RopeSway-v0" else "dummy"
    eval_env = make_env(args.env, env_kwargs, n_eval, VALIDATION_SEED, eval_vec)
    eval_env = wrap_normalize(eval_env, hp.get("normalize", False), gamma, None, False)

    Algo = ALGOS[args.algo]
    if resume_from:
        model = Algo.load(resume_from[1], env=env, device="cpu", tensorboard_log=str(run_dir / "tb"))
        buffer = ckpt_dir / f"model_replay_buffer_{done}_steps.pkl"
        if hasattr(model, "replay_buffer") and buffer.exists():
            model.load_replay_buffer(buffer)  # type: ignore[attr-defined]
        print(f"resuming {run_dir} from {done} steps")
    else:
        model = Algo(
            hp.get("policy", "MlpPolicy"),
            env,
            seed=args.seed,
            device="cpu",
            verbose=args.verbose,
            tensorboard_log=str(run_dir / "tb"),
            **algo_kwargs(hp),
        )

    eval_freq = max(1, int(hp.get("eval_freq", 20_000)) // n_envs)
    ckpt_freq = max(1, int(hp.get("checkpoint_freq", 20_000)) // n_envs)
    callbacks = [
        PrunedCheckpoints(ckpt_freq, ckpt_dir),
        ValidationCallback(
            eval_env,
            run_dir,
            VALIDATION_SEED,
            done if resume_from else None,
            eval_freq=eval_freq,
            n_eval_episodes=n_eval,
            deterministic=True,
            verbose=0,
        ),
    ]
    t0 = time.perf_counter()
    remaining = total - model.num_timesteps
    if remaining > 0:
        model.learn(
            remaining,
            callback=callbacks,
            progress_bar=not args.no_progress,
            reset_num_timesteps=not resume_from,
            tb_log_name="run",
        )
    wall = time.perf_counter() - t0
    model.save(run_dir / "model.zip")
    if isinstance(env, VecNormalize):
        env.save(str(run_dir / "vecnormalize.pkl"))
    with (run_dir / "train_time.txt").open("a") as f:
        f.write(json.dumps({"from": done, "to": int(model.num_timesteps), "wall_s": round(wall, 1)}) + "\n")
    env.close()
    eval_env.close()
    print(f"{args.algo} on {args.env}: {model.num_timesteps} steps, {wall:.0f} s this session -> {run_dir}")
    return run_dir


if __name__ == "__main__":
    main()
