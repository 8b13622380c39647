#!/usr/bin/env python
"""Ship a trained run as a small agent folder and record its evaluation on fixed seeds.

    python agents/ship.py runs/sac/RopeSway-v0_s0 agents/sac/RopeSway-v0
    python agents/ship.py --replot agents/sac/RopeSway-v0      # redraw learning_curve.png only

Copies the run's best model (best validation score) with the normalisation statistics saved with it, the
resolved config, the command line, the learning curve and the training time; plots the learning curve; draws on it the
mean returns of the reference policies on the same validation set; then evaluates the shipped agent
deterministically on ``--episodes`` episodes of the training scenario from seeds
``RECORD_SEED ..`` (one env per seed) and writes ``evaluation.json``. ``tests/test_agents.py`` reloads every
shipped agent and checks that it reproduces these numbers.
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import yaml

import ropesway_gym  # noqa: F401  (registers RopeSway-v0)
from ropesway_gym.config import EnvConfig
from ropesway_gym.evaluation import config_and_steps, rollout
from ropesway_gym.learned import load_agent
from ropesway_gym.policies import make_reference

RECORD_SEED = 20_000
VALIDATION_SEED = 10_000  # train.py's validation set
FILES = (
    ("best_model.zip", "model.zip"),
    ("best_vecnormalize.pkl", "vecnormalize.pkl"),
    ("config.yml", "config.yml"),
    ("command.txt", "command.txt"),
    ("learning_curve.csv", "learning_curve.csv"),
    ("train_time.txt", "train_time.txt"),
)


def setting(agent_dir: Path, steps: int | None = None) -> tuple[str, dict[str, Any], EnvConfig, int | None]:
    """The agent's training env: its id, its keyword arguments (``max_episode_steps=steps`` if given), and these
    as the configuration and episode length :func:`ropesway_gym.evaluation.rollout` takes."""
    config = yaml.safe_load((agent_dir / "config.yml").read_text())
    env_id, kwargs = str(config["env"]), dict(config["env_kwargs"])
    if env_id.rpartition(":")[2] != "RopeSway-v0":
        raise ValueError(f"env={env_id!r} is not allowed: env must be RopeSway-v0 (the agent's {agent_dir})")
    if steps is not None:
        kwargs["max_episode_steps"] = steps
    return (env_id, kwargs, *config_and_steps(kwargs))


def evaluate(agent_dir: Path, seeds: list[int], steps: int | None = None) -> dict[str, Any]:
    """Deterministic episodes of the agent's training env, one per seed.

    One episode at a time: a network's forward pass on a batch of observations differs in the last bits from
    the same rows one by one, and the recorded evaluations were made one by one."""
    env_id, kwargs, config, n_steps = setting(agent_dir, steps)
    agent = load_agent(agent_dir)
    returns, rms = [], []
    for seed in seeds:
        r = rollout(agent, config, [seed], n_steps, ("sway_mid",))
        returns.append(float(r.total("reward")[0]))
        rms.append(float(np.sqrt(r.total("sway_mid", power=2)[0] / r.lengths[0])))
    return {"env": env_id, "env_kwargs": kwargs, "seeds": seeds, "returns": returns, "rms_sway": rms}


class Nudged:
    """``agent`` seeing each observation but the first of a batch moved by one float32 ulp, in a random direction
    (from ``rng``) per entry and step."""

    def __init__(self, agent: Any, rng: np.random.Generator) -> None:
        self.agent, self.rng = agent, rng

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[Any, Any]:
        obs = np.array(observation)
        up = self.rng.random(obs[1:].shape) < 0.5
        obs[1:] = np.nextafter(obs[1:], np.where(up, np.float32(np.inf), np.float32(-np.inf)))
        return self.agent.predict(obs, state, episode_start, deterministic)


def sensitivity(agent_dir: Path, seed: int, n: int = 4, steps: int | None = None) -> dict[str, list[float]]:
    """Relative change of the return and of the RMS mid-rope sway of the episode from ``seed`` when every
    observation is moved by one float32 ulp, in a random direction per entry and step (``n`` draws, stepped
    together with an unperturbed copy in the native vector env).

    This is the size of a last-bit difference in the closed loop: another CPU's torch kernels or host-compiled
    numba change results by a few ulps per step, and the 2000-step closed loop amplifies that as it amplifies
    these perturbations. ``tests/test_agents.py`` takes its tolerance from it."""
    _, _, config, n_steps = setting(agent_dir, steps)
    r = rollout(
        Nudged(load_agent(agent_dir), np.random.default_rng(seed)), config, [seed] * (n + 1), n_steps, ("sway_mid",)
    )
    total = r.total("reward")
    rms = np.sqrt(r.total("sway_mid", power=2) / r.lengths)
    return {
        "returns": [float(x) for x in (total[1:] - total[0]) / abs(total[0])],
        "rms_sway": [float(x) for x in (rms[1:] - rms[0]) / rms[0]],
    }


def validation_references(agent_dir: Path, n: int = 10) -> dict[str, float]:
    """Mean return of the shipped agent and the reference policies on train.py's validation set (seeds
    10000 + i, one episode each, in the native vector env)."""
    _, _, config, steps = setting(agent_dir)
    policies: dict[str, Any] = {
        "this agent": load_agent(agent_dir),
        "zero": make_reference("zero", config),
        "lyapunov (control_1_t)": make_reference("lyapunov", config),
        "lyapunov reconstruction (control_2_t)": make_reference("reconstruction", config),
        **{f"constant {c:g} N s/m": make_reference("constant", config, damping=c) for c in (1e4, 1e5, 3e5, 5e5, 1e6)},
    }
    if config.plant == "converged":  # the strongest semi-active reference there (baselines/semi_active.py)
        policies["negative stiffness (observer)"] = make_reference("negative_stiffness", config)
    seeds = [VALIDATION_SEED + i for i in range(n)]
    return {name: float(rollout(p, config, seeds, steps).total("reward").mean()) for name, p in policies.items()}


def plot_curve(agent_dir: Path, references: dict[str, float] | None = None) -> None:
    """The validation returns against env steps: the mean over the validation episodes with +-1 standard error
    (the spread between episodes is the scenario's, not the agent's), and the references on the same set."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = list(csv.DictReader((agent_dir / "learning_curve.csv").open()))
    config = yaml.safe_load((agent_dir / "config.yml").read_text())
    n = int(config.get("hyperparams", {}).get("n_eval_episodes", 10))
    t = np.array([float(r["timesteps"]) for r in rows])
    m = np.array([float(r["mean_return"]) for r in rows])
    se = np.array([float(r["std_return"]) for r in rows]) / np.sqrt(n)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    ax.plot(t, m, "o-", ms=4, lw=2, color="C0", label=f"this agent: mean of {n} validation episodes")
    ax.fill_between(t, m - se, m + se, color="C0", alpha=0.2, label="+-1 standard error")
    others = {k: v for k, v in (references or {}).items() if k != "this agent"}
    for k, (name, value) in enumerate(sorted(others.items(), key=lambda kv: -kv[1])[:4]):
        ax.axhline(value, color=f"C{k + 1}", ls="--", lw=1.2, label=f"{name}: {value:.0f}")
    ax.legend(fontsize=9, loc="lower right")
    ax.grid(alpha=0.3)
    ax.set_xlabel("env steps")
    ax.set_ylabel("validation return")
    ax.set_title(f"{agent_dir.parent.name.upper()} on {agent_dir.name}")
    fig.tight_layout()
    fig.savefig(agent_dir / "learning_curve.png", dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", type=Path, help="a train.py run (or, with --replot, a shipped agent)")
    ap.add_argument("dest", type=Path, nargs="?")
    ap.add_argument("--episodes", type=int, default=5)
    ap.add_argument("--replot", action="store_true", help="redraw a shipped agent's learning_curve.png only")
    args = ap.parse_args(argv)
    if args.replot:
        recorded = json.loads((args.run_dir / "evaluation.json").read_text())
        plot_curve(args.run_dir, recorded.get("validation_returns"))
        print(f"redrew {args.run_dir / 'learning_curve.png'}")
        return
    if args.dest is None:
        raise SystemExit("dest is required (where to ship the run)")
    if not (args.run_dir / "best_model.zip").exists():
        raise SystemExit(f"run_dir={str(args.run_dir)!r} is not allowed: it has no best_model.zip")
    args.dest.mkdir(parents=True, exist_ok=True)
    for src, name in FILES:
        if (args.run_dir / src).exists():
            shutil.copy(args.run_dir / src, args.dest / name)
    references = validation_references(args.dest)
    plot_curve(args.dest, references)
    result = evaluate(args.dest, list(range(RECORD_SEED, RECORD_SEED + args.episodes)))
    result["validation_returns"] = references
    spread = [sensitivity(args.dest, seed) for seed in result["seeds"]]
    result["sensitivity_1ulp"] = {k: [max(map(abs, d[k])) for d in spread] for k in ("returns", "rms_sway")}
    (args.dest / "evaluation.json").write_text(json.dumps(result, indent=1))
    print(f"shipped {args.run_dir} -> {args.dest}: mean return {np.mean(result['returns']):.2f}")


if __name__ == "__main__":
    main()
