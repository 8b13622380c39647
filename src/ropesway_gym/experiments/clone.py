"""The representation check of issue 30: behaviour cloning and DAgger of clipped negative stiffness into the
learned agents' own network and observation, scored on the benchmark's ``decay_1m`` test episodes against the law.

``ropesway clone [--variants raw amplitude] [--rounds 4] [--out baselines/results]`` clones the law
(:func:`ropesway_gym.rl.imitation.clone`) into the PPO network of ``RopeSway-DecayEstimate-v0`` (its
``agents/hyperparams/ppo.yml`` entry: [64, 64] tanh MLP, normalised observations) on that id's training episodes,
scores the clone after every round on ``decay_1m``'s test seeds (the benchmark's, :data:`ropesway_gym.experiments.
bench.BENCH`), and writes ``clone.json`` and ``clone.md``. A variant is env kwargs over the id's:

- ``raw``: the observation the shipped agents see (estimates in metres of mid-rope sway);
- ``amplitude``: the estimates over their first-mode amplitude, with its logarithm as one more feature
  (``estimate_scale="amplitude"`` of :class:`ropesway_gym.config.EnvConfig`).

The fraction of the law's ``zeta_eq`` a clone reaches says whether the network and the observation can express the
law (near 1) or not (well below).
"""

from __future__ import annotations

import functools
import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ropesway_gym.evaluation.stats import mean_interval
from ropesway_gym.experiments.stamp import describe, stamp

#: The variants: env kwargs over ``RopeSway-DecayEstimate-v0``'s.
VARIANTS: dict[str, dict[str, Any]] = {"raw": {}, "amplitude": {"estimate_scale": "amplitude"}}
ENV_ID = "RopeSway-DecayEstimate-v0"


def score(path: Path | None, quick: bool = False, model_file: str | None = None) -> dict[str, Any]:
    """``decay_1m``'s metric on its test seeds for the run folder ``path`` (None: the law itself; ``model_file``:
    e.g. ``best_model.zip`` instead of the final model)."""
    from ropesway_gym.control.policies import make_reference
    from ropesway_gym.evaluation.episodes import score_task
    from ropesway_gym.experiments.bench import BENCH, agent_config

    b = BENCH["decay_1m"]
    task, seeds = b.run_task(quick), b.seeds("test", quick)
    if path is None:
        r = score_task(task, make_reference("negative_stiffness", task.config), seeds)
    else:
        from ropesway_gym.rl.agents import load_agent

        r = score_task(task, load_agent(path, model_file=model_file), seeds, agent_config(task.config, path))
    values = np.where(r.terminated, np.nan, r.values)
    mean, low, high = mean_interval(values)
    return {"zeta_eq": mean, "low": low, "high": high, "values": values.tolist(),
            "mean_damping": float(np.mean(r.mean_damping))}  # fmt: skip


def run(
    out: Path,
    variants: Sequence[str] = tuple(VARIANTS),
    rounds: int = 4,
    steps: int = 2000,
    n_envs: int = 64,
    epochs: int = 30,
    seed: int = 0,
    quick: bool = False,
    runs: Path = Path("runs") / "clone",
    say: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Clone per variant, score every round; write ``out/clone.json`` and ``out/clone.md``; return the result."""
    from ropesway_gym.rl.imitation import clone

    say = say or functools.partial(print, flush=True)
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        raise ValueError(f"variants={list(variants)!r} is not allowed: each must be one of {list(VARIANTS)}")
    if quick:
        rounds, steps, n_envs, epochs = min(rounds, 1), 200, 8, 3
    t0 = time.perf_counter()
    law = score(None, quick)
    say(f"negative stiffness on decay_1m: zeta_eq {law['zeta_eq']:.5f} [{law['low']:.5f}, {law['high']:.5f}]")
    result: dict[str, Any] = {"law": law, "variants": {}, "settings": {
        "env": ENV_ID, "rounds": rounds, "steps": steps, "n_envs": n_envs, "epochs": epochs, "seed": seed,
        "quick": quick}}  # fmt: skip
    for name in variants:
        rows: list[dict[str, Any]] = []

        def after(r: int, path: Path, info: dict[str, Any]) -> None:
            s = score(path, quick)
            s["fraction"] = s["zeta_eq"] / law["zeta_eq"]
            rows.append({"round": r, **info, **s})  # noqa: B023
            say(f"{name} round {r}: zeta_eq {s['zeta_eq']:.5f} [{s['low']:.5f}, {s['high']:.5f}] = "  # noqa: B023
                f"{s['fraction']:.2f} of the law, mean damping {s['mean_damping'] / 1e3:.0f} kN s/m")  # fmt: skip

        clone(runs / name, ENV_ID, "ppo", rounds, steps, n_envs, epochs, seed, VARIANTS[name], say=say,
              after_round=after)  # fmt: skip
        result["variants"][name] = {"env_kwargs": VARIANTS[name], "rounds": rows}
    result["wall_s"] = time.perf_counter() - t0
    result["stamp"] = stamp()
    out.mkdir(parents=True, exist_ok=True)
    (out / "clone.json").write_text(json.dumps(result, indent=1))
    (out / "clone.md").write_text(markdown(result))
    say(f"written: {out / 'clone.json'}, {out / 'clone.md'} ({result['wall_s']:.0f} s)")
    return result


def markdown(result: dict[str, Any]) -> str:
    law, s = result["law"], result["settings"]
    lines = [
        "# Behaviour cloning of clipped negative stiffness (issue 30: representation)",
        "",
        f"Made by `ropesway clone{' --quick' if s['quick'] else ''}` in {result['wall_s']:.0f} s; "
        f"{describe(result['stamp'])}.",
        "",
        f"The law on `decay_1m`'s {len(law['values'])} test episodes: zeta_eq {law['zeta_eq']:.5f} "
        f"[{law['low']:.5f}, {law['high']:.5f}] (95% t-interval), mean damping {law['mean_damping'] / 1e3:.0f} kN s/m.",
        f"Each clone: {s['env']}'s PPO network and observation; round 0 on the law's states, then DAgger rounds on "
        f"the clone's, each {s['n_envs']} ropes x {s['steps']} decisions of the id's training episodes, "
        f"{s['epochs']} epochs on the aggregate after each round.",
        "",
        "| variant | round | states | loss | zeta_eq [95%] | fraction of the law | mean damping (kN s/m) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, v in result["variants"].items():
        for r in v["rounds"]:
            lines.append(
                f"| {name} | {r['round']} | {r['states']:,} | {r['loss']:.4f} | {r['zeta_eq']:.5f} "
                f"[{r['low']:.5f}, {r['high']:.5f}] | {r['fraction']:.2f} | {r['mean_damping'] / 1e3:.0f} |"
            )
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------- fine-tuning
#: Settings a fine-tuning row reports: hyperparameters, then env kwargs.
FINETUNE_KEYS = ("n_envs", "n_steps", "gae_lambda", "gamma", "learning_rate", "batch_size", "actor_hold",
                 "log_std_init")  # fmt: skip


def _model_of(path: Path) -> str | None:
    """The model a run is scored by: its final one, or else its newest checkpoint set's (a run cut short)."""
    if (path / "model.zip").is_file():
        return None
    sets = sorted((path / "checkpoints").glob("step_*/model.zip"))
    if not sets:
        raise ValueError(f"path={str(path)!r} is not allowed: it holds no model.zip and no checkpoint set")
    return str(sets[-1].relative_to(path))


def finetune_row(path: Path, law: dict[str, Any], quick: bool = False) -> dict[str, Any]:
    """One fine-tuning run (a ``train.py`` run folder): its settings, its validation returns (first, best, last)
    and, for its final model, ``decay_1m``'s metric on the test seeds as a fraction of the law's."""
    from ropesway_gym.rl.agents import read_zoo_yaml

    config = read_zoo_yaml(path / "config.yml")
    hp = config.get("hyperparams") or {}
    pk = hp.get("policy_kwargs") or {}
    settings = {k: hp.get(k, pk.get(k)) for k in FINETUNE_KEYS}
    settings["ctrl_cost_weight"] = (config.get("env_kwargs") or {}).get("ctrl_cost_weight", 0.1)
    history = np.load(path / "evaluations.npz")
    means = history["results"].mean(axis=1)
    model = _model_of(path)
    s = score(path, quick, model)
    best = score(path, quick, "best_model.zip") if (path / "best_model.zip").is_file() else None
    command = (path / "command.txt").read_text().strip().splitlines() if (path / "command.txt").is_file() else []
    return {
        "run": path.name, "init_from": config.get("init_from"), "settings": settings,
        "validation": {"steps": history["timesteps"].tolist(), "mean": means.tolist()},
        "model": model or "model.zip", "command": command[0] if command else "", **s,
        "fraction": s["zeta_eq"] / law["zeta_eq"],
        "best": None if best is None else {**best, "fraction": best["zeta_eq"] / law["zeta_eq"]},
    }  # fmt: skip


def finetune_report(paths: Sequence[Path], out: Path, quick: bool = False, say: Callable[[str], None] | None = None,
                    ) -> dict[str, Any]:  # fmt: skip
    """Score fine-tuning runs (:func:`finetune_row`) against the law; write ``out/finetune.json`` and ``.md``."""
    say = say or functools.partial(print, flush=True)
    law = score(None, quick)
    rows = []
    for p in paths:
        rows.append(finetune_row(Path(p), law, quick))
        r = rows[-1]
        say(f"{r['run']}: validation {r['validation']['mean'][0]:.1f} -> {r['validation']['mean'][-1]:.1f}; "
            f"zeta_eq {r['zeta_eq']:.5f} = {r['fraction']:.2f} of the law")  # fmt: skip
    result = {"law": law, "runs": rows, "stamp": stamp()}
    out.mkdir(parents=True, exist_ok=True)
    (out / "finetune.json").write_text(json.dumps(result, indent=1))
    (out / "finetune.md").write_text(finetune_markdown(result))
    return result


def finetune_markdown(result: dict[str, Any]) -> str:
    law = result["law"]
    lines = [
        "# Fine-tuning the clone with PPO, and PPO from scratch (issue 30: optimisation)",
        "",
        f"Made by `ropesway clone --finetune RUN ...`; {describe(result['stamp'])}. Validation: train.py's fixed "
        "set (10 episodes of the run's training env, seeds 10000+, deterministic). zeta_eq: the final model (or the "
        f"newest checkpoint of a run cut short) on `decay_1m`'s {len(law['values'])} test episodes; the law's "
        f"{law['zeta_eq']:.5f}.",
        "",
        "| run | from | n_envs x n_steps | gamma | gae_lambda | learning rate | actor held | log_std | effort weight "
        "| validation: first -> best -> last | zeta_eq [95%] | of the law | mean U (kN s/m) | best model: zeta_eq, "
        "of the law |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result["runs"]:
        s, v = r["settings"], r["validation"]["mean"]
        lines.append(
            f"| {r['run']} | {'clone' if r['init_from'] else 'scratch'} | {s['n_envs']} x {s['n_steps']} | "
            f"{s['gamma']} | {s['gae_lambda']} | {s['learning_rate']} | {s['actor_hold'] or 0:,} | "
            f"{s['log_std_init']} | "
            f"{s['ctrl_cost_weight']} | {v[0]:.1f} -> {max(v):.1f} -> {v[-1]:.1f} | {r['zeta_eq']:.5f} "
            f"[{r['low']:.5f}, {r['high']:.5f}] | {r['fraction']:.2f} | {r['mean_damping'] / 1e3:.0f} | "
            + ("-" if not r.get("best") else f"{r['best']['zeta_eq']:.5f}, {r['best']['fraction']:.2f}")
            + " |"
        )
    lines += [
        "",
        "Commands (each run folder's `command.txt`; runs made before commit f4c938b recorded `ropesway` "
        "without its `train` subcommand):",
        "",
    ]
    lines += [f"- {r['run']}: `{r['command']}`" for r in result["runs"]]
    return "\n".join(lines) + "\n"
