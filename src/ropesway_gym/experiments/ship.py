"""Ship a trained run as an agent folder in rl-baselines3-zoo's layout and record its evaluation on fixed seeds.

    ropesway ship runs/sac/RopeSway-v0_s0 agents/sac/RopeSway-PaperRandom-v0_1
    ropesway ship --replot agents/sac/RopeSway-PaperRandom-v0_1      # redraw learning_curve.png only

(``python agents/ship.py ...`` is the same command.)

The destination is ``agents/<algo>/<env id>_<N>/`` (``agents/README.md`` says which ``N`` is which agent). It
receives the run's best model (best validation score) as ``<env id>.zip`` with the normalisation statistics saved
with it as ``<env id>/vecnormalize.pkl``, zoo's ``<env id>/config.yml`` and ``<env id>/args.yml`` (so that
``python -m rl_zoo3.enjoy --algo <algo> --env <env id> -f agents --exp-id <N> --gym-packages ropesway_gym`` runs it
with its normalisation), and our own files: the resolved config as ``train_config.yml``, the command line, the
learning curve and the training time. It plots the learning curve; draws on it the mean returns of the reference
policies on the same validation set; then evaluates the shipped agent deterministically on ``--episodes``
episodes of the training env from seeds ``RECORD_SEED ..`` (one env per seed) and writes ``evaluation.json``.
``tests/test_agents.py`` reloads every shipped agent and checks that it reproduces these numbers.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import yaml

import ropesway_gym  # noqa: F401  (registers RopeSway-v0)
from ropesway_gym.config import EnvConfig
from ropesway_gym.control.policies import make_reference
from ropesway_gym.evaluation.episodes import config_and_steps, rollout
from ropesway_gym.rl.agents import (
    PROJECT_KEYS,
    is_rope_env,
    load_agent,
    make_kwargs,
    read_zoo_yaml,
    rope_env_ids,
    run_files,
    zoo_name,
)

RECORD_SEED = 20_000
VALIDATION_SEED = 10_000  # train.py's validation set
#: A train.py run's files, and where a shipped agent keeps them (``{env}``: the agent folder's env id).
FILES = (
    ("best_model.zip", "{env}.zip"),
    ("best_vecnormalize.pkl", "{env}/vecnormalize.pkl"),
    ("config.yml", "train_config.yml"),
    ("command.txt", "command.txt"),
    ("learning_curve.csv", "learning_curve.csv"),
    ("train_time.txt", "train_time.txt"),
)


def folder_env(agent_dir: Path) -> str:
    """The env id an agent folder ``<env id>_<N>`` is named by (a registered RopeSway env)."""
    m = re.fullmatch(r"(.+)_(\d+)", agent_dir.name)
    if m is None or not is_rope_env(m.group(1)):
        raise ValueError(
            f"dest={str(agent_dir)!r} is not allowed: an agent folder is named <env id>_<N>, <env id> a RopeSway env "
            f"({', '.join(sorted(rope_env_ids()))})"
        )
    return m.group(1)


def setting(agent_dir: Path, steps: int | None = None) -> tuple[str, dict[str, Any], EnvConfig, int | None]:
    """The agent's training env: its id, the keyword arguments ``gymnasium.make`` gives it (the registered ones
    with the run's over them; ``max_episode_steps=steps`` if given), and these as the configuration and episode
    length :func:`ropesway_gym.evaluation.episodes.rollout` takes."""
    run = run_files(agent_dir)
    env_id = run.env_id
    if not is_rope_env(env_id):
        raise ValueError(f"env={env_id!r} is not allowed: env must be a RopeSway env (the agent's {agent_dir})")
    kwargs = run.make_kwargs()
    if steps is not None:
        kwargs["max_episode_steps"] = steps
    return (env_id, kwargs, *config_and_steps(kwargs))


def same_env(trained_id: str, env_id: str, env_kwargs: dict[str, Any]) -> bool:
    """Whether ``env_id`` with ``env_kwargs`` makes the env (config and episode length) ``trained_id`` does."""
    trained = config_and_steps(make_kwargs(trained_id, env_kwargs))
    shipped = config_and_steps(make_kwargs(env_id, env_kwargs))
    return (trained[0].to_dict(), trained[1]) == (shipped[0].to_dict(), shipped[1])


def write_zoo_files(agent_dir: Path) -> None:
    """zoo's ``<env id>/config.yml`` and ``<env id>/args.yml`` of an agent folder, from its ``train_config.yml``:
    the hyperparameters without :data:`~ropesway_gym.rl.agents.PROJECT_KEYS` and with the run's env kwargs (zoo's
    enjoy builds the env from these), and the command line's ``algo``, ``env``, ``env_kwargs``, ``seed``,
    ``n_timesteps`` (the steps trained; ``config.yml`` keeps the yml's, as zoo's does) and ``gym_packages``.

    The folder's env id may differ from the one the run trained on (``train.py --task decay_1m`` trains
    ``RopeSway-v0`` with the task's kwargs; its agent is ``RopeSway-Decay1m-v0``, whose registered kwargs are the
    task's): refused unless both give the same env."""
    env_id = folder_env(agent_dir)
    config = read_zoo_yaml(agent_dir / "train_config.yml")
    env_kwargs = dict(config["env_kwargs"])
    if not same_env(str(config["env"]), env_id, env_kwargs):
        raise ValueError(
            f"dest={str(agent_dir)!r} is not allowed: {env_id} with the run's env kwargs {env_kwargs} is another env "
            f"than the run's {config['env']}"
        )
    hyperparams = {k: v for k, v in config["hyperparams"].items() if k not in PROJECT_KEYS}
    hyperparams["env_kwargs"] = env_kwargs
    args = {
        "algo": config["algo"], "env": env_id, "env_kwargs": env_kwargs, "gym_packages": ["ropesway_gym"],
        "n_timesteps": int(config["n_timesteps"]), "seed": int(config["seed"]),
    }  # fmt: skip
    (agent_dir / env_id).mkdir(exist_ok=True)
    (agent_dir / env_id / "config.yml").write_text(yaml.safe_dump(hyperparams))
    (agent_dir / env_id / "args.yml").write_text(yaml.safe_dump(args))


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
        rms.append(float(r.rms("sway_mid")[0]))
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
    """The change of the return and of the RMS mid-rope sway of the episode from ``seed`` when every observation is
    moved by one float32 ulp, in a random direction per entry and step (``n`` draws, stepped together with an
    unperturbed copy in the native vector env): ``"returns"`` relative to ``"reward_scale"``, the sum of the
    unperturbed episode's rewards' magnitudes (not to its return, which is near zero where gains and losses cancel:
    seed 20000 of the wind search's PPO returns -27.8 over 3000 decisions whose rewards' magnitudes sum to 2110, so
    that one change is 76 times larger against the return), ``"rms_sway"`` relative to the sway.

    This is the size of a last-bit difference in the closed loop: another CPU's torch kernels or host-compiled
    numba change results by a few ulps per step, and the 2000-step closed loop amplifies that as it amplifies
    these perturbations. ``tests/test_agents.py`` takes its tolerance from it."""
    _, _, config, n_steps = setting(agent_dir, steps)
    r = rollout(
        Nudged(load_agent(agent_dir), np.random.default_rng(seed)), config, [seed] * (n + 1), n_steps, ("sway_mid",)
    )
    total = r.total("reward")
    scale = float(np.sum(np.where(r.alive[:, 0], np.abs(r.traces["reward"][:, 0]), 0.0)))
    rms = r.rms("sway_mid")
    return {
        "returns": [float(x) for x in (total[1:] - total[0]) / scale],
        "rms_sway": [float(x) for x in (rms[1:] - rms[0]) / rms[0]],
        "reward_scale": [scale],
    }


def validation_references(agent_dir: Path, n: int = 10) -> dict[str, float]:
    """Mean return of the shipped agent and the reference policies on train.py's validation set (seeds
    10000 + i, one episode each, in the native vector env)."""
    _, _, config, steps = setting(agent_dir)
    policies: dict[str, Any] = {
        "this agent": load_agent(agent_dir),
        "zero": make_reference("zero", config),
        "control_1_t": make_reference("control_1_t", config),
        "control_2_t": make_reference("control_2_t", config),
        **{f"constant {c:g} N s/m": make_reference("constant", config, damping=c) for c in (1e4, 1e5, 3e5, 5e5, 1e6)},
    }
    if config.plant == "converged":  # the strongest semi-active reference there (ropesway semi-active)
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
    run = run_files(agent_dir)
    config = read_zoo_yaml(run.train_config) if run.train_config is not None else {}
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
    ax.set_title(f"{run.algo.upper()} on {run.env_id} ({agent_dir.name})")
    fig.tight_layout()
    fig.savefig(agent_dir / "learning_curve.png", dpi=100)
    plt.close(fig)


def move(src: Path, dest: Path) -> None:
    """Ship the agent of folder ``src`` again as ``dest``, another env id whose registered kwargs give the same env
    (``RopeSway-v0_3`` trained with ``scenario="random"`` becomes ``RopeSway-PaperRandom-v0_1``): the model and its
    statistics renamed, zoo's files written anew, the curve redrawn, ``evaluation.json`` kept, and checked: the
    first recorded episode must come out the same (to 1e-9)."""
    old = run_files(src)
    env_id = folder_env(dest)
    if dest.parent.name != src.parent.name:
        raise ValueError(f"dest={str(dest)!r} is not allowed: the agent of {src} goes in {src.parent.name}/")
    (dest / env_id).mkdir(parents=True, exist_ok=True)
    for _, name in FILES:
        if not name.startswith("{env}") and (src / name).exists():
            shutil.copy(src / name, dest / name)
    shutil.copy(old.model, dest / f"{env_id}.zip")
    if old.stats.is_file():
        shutil.copy(old.stats, dest / env_id / "vecnormalize.pkl")
    write_zoo_files(dest)
    recorded = json.loads((src / "evaluation.json").read_text())
    _, kwargs, _, _ = setting(dest)
    recorded["env"], recorded["env_kwargs"] = env_id, kwargs
    again = evaluate(dest, recorded["seeds"][:1])
    # The model is the same file, so only the env could differ, and another env moves a return by percents: 1e-9
    # leaves room for the round-off of other floating-point orders (1e-15 measured) and none for another env.
    if not abs(again["returns"][0] - recorded["returns"][0]) <= 1e-9 * abs(recorded["returns"][0]):
        raise ValueError(f"{dest}: return {again['returns'][0]!r} against the recorded {recorded['returns'][0]!r}")
    (dest / "evaluation.json").write_text(json.dumps(recorded, indent=1))
    plot_curve(dest, recorded.get("validation_returns"))


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", type=Path, help="a train.py run (or, with --replot, a shipped agent)")
    ap.add_argument("dest", type=Path, nargs="?")
    ap.add_argument("--episodes", type=int, default=5)
    ap.add_argument("--replot", action="store_true", help="redraw a shipped agent's learning_curve.png only")
    ap.add_argument("--move", action="store_true", help="ship a shipped agent (run_dir) again as dest, another id")
    args = ap.parse_args(argv)
    if args.move:
        try:
            move(args.run_dir, args.dest)
        except ValueError as e:
            raise SystemExit(str(e)) from None
        print(f"moved {args.run_dir} -> {args.dest}")
        return
    if args.replot:
        recorded = json.loads((args.run_dir / "evaluation.json").read_text())
        plot_curve(args.run_dir, recorded.get("validation_returns"))
        print(f"redrew {args.run_dir / 'learning_curve.png'}")
        return
    if args.dest is None:
        raise SystemExit("dest is required (where to ship the run)")
    if not (args.run_dir / "best_model.zip").exists():
        raise SystemExit(f"run_dir={str(args.run_dir)!r} is not allowed: it has no best_model.zip")
    try:
        env_id = folder_env(args.dest)
    except ValueError as e:
        raise SystemExit(str(e)) from None
    algo = str(read_zoo_yaml(args.run_dir / "config.yml")["algo"])
    if args.dest.parent.name != zoo_name(algo):  # zoo looks for <folder>/<zoo's algo name>/<env id>_<N>
        raise SystemExit(
            f"dest={str(args.dest)!r} is not allowed: a {algo} agent goes in a folder named {zoo_name(algo)}/"
        )
    (args.dest / env_id).mkdir(parents=True, exist_ok=True)
    for src, name in FILES:
        target = args.dest / name.format(env=env_id)
        if (args.run_dir / src).exists():
            shutil.copy(args.run_dir / src, target)
        elif target.exists():  # left from an earlier agent in this folder
            target.unlink()
    try:
        write_zoo_files(args.dest)
    except ValueError as e:
        raise SystemExit(str(e)) from None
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
