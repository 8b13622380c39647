"""The representation check of issue 30: behaviour cloning and DAgger of clipped negative stiffness into the
learned agents' own network and observation, scored on a benchmark task's test episodes against the law.

``ropesway clone [--family decay|wind] [--variants raw amplitude] [--rounds 4] [--out baselines/results]`` clones
the law (:func:`ropesway_gym.rl.imitation.clone`) into the PPO network of a family's training id (its
``agents/hyperparams/ppo.yml`` entry: [64, 64] tanh MLP, normalised observations) on that id's training episodes,
scores the clone after every round on the family's task's test seeds (the benchmark's, :data:`ropesway_gym.
experiments.bench.BENCH`), and writes ``<stem>.json`` and ``<stem>.md`` (:data:`FAMILIES`):

- ``decay``: ``RopeSway-DecayEstimate-v0`` scored on ``decay_1m`` by ``zeta_eq``; ``clone.{json,md}``, the clones in
  ``runs/clone/<variant>``;
- ``wind``: ``RopeSway-WindEstimate-v0`` (300-s ``wind_random`` episodes, both wind ropes, noise and delay
  randomised) scored on ``wind_1200s`` by the steady RMS sway over its last third, against the law and the best
  passive damper; ``clone_wind.{json,md}``, the clones in ``runs/clone/wind`` (``wind_<variant>`` but ``raw``).

A variant is env kwargs over the id's:

- ``raw``: the observation the shipped agents see (estimates in metres of mid-rope sway);
- ``amplitude``: the estimates over their first-mode amplitude, with its logarithm as one more feature
  (``estimate_scale="amplitude"`` of :class:`ropesway_gym.config.EnvConfig`).

How much of the law a clone reaches (its ``zeta_eq`` over the law's; on the wind task the fraction of the law's
reduction of the best passive damper's RMS sway) says whether the network and the observation can express the law
(near 1) or not (well below).
"""

from __future__ import annotations

import functools
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ropesway_gym.evaluation.stats import mean_interval
from ropesway_gym.experiments.stamp import describe, stamp

#: The variants: env kwargs over the family's training id's.
VARIANTS: dict[str, dict[str, Any]] = {"raw": {}, "amplitude": {"estimate_scale": "amplitude"}}
ENV_ID = "RopeSway-DecayEstimate-v0"


@dataclass(frozen=True)
class Family:
    """What a clone is trained on and scored by.

    Attributes:
        env_id: the training id (its ``ppo.yml`` entry is the network, its episodes the training states).
        task: the benchmark task (:data:`ropesway_gym.experiments.bench.BENCH`) each round is scored on.
        stem: the results' file name (``<stem>.json``, ``<stem>.md``).
        prefix: the clones' run folders under ``--runs``: ``<prefix>`` for ``raw`` and ``<prefix>_<variant>``
            otherwise; without one, ``<variant>``.
        steps, n_envs, epochs: a round's decisions per rope, its ropes, the passes over the aggregate after it.
    """

    env_id: str
    task: str
    stem: str
    prefix: str = ""
    steps: int = 2000
    n_envs: int = 64
    epochs: int = 30

    def folder(self, variant: str) -> str:
        if not self.prefix:
            return variant
        return self.prefix if variant == "raw" else f"{self.prefix}_{variant}"

    @property
    def metric(self) -> str:
        from ropesway_gym.experiments.bench import BENCH

        return BENCH[self.task].task.metric

    @property
    def higher_is_better(self) -> bool:
        return self.metric == "zeta_eq"


#: The families. ``wind``: whole training episodes (3000 decisions, 300 s) of 128 ropes a round, 384k states (the
#: wind id's states are spread over two ropes, random noise, delay and starting sway); a round of the law and the fit
#: after it take ~3 min on one core, the five rounds ~15 min.
FAMILIES: dict[str, Family] = {
    "decay": Family(ENV_ID, "decay_1m", "clone"),
    "wind": Family("RopeSway-WindEstimate-v0", "wind_1200s", "clone_wind", "wind", steps=3000, n_envs=128),
}


def score(
    path: Path | None, quick: bool = False, model_file: str | None = None, task: str = "decay_1m", **reference: Any
) -> dict[str, Any]:
    """``task``'s metric on its test seeds (keyed by the metric's name: ``zeta_eq``, ``steady_rms``) for the run
    folder ``path`` (None: the law itself, or the reference ``reference`` names, e.g. ``name="constant",
    damping=8.8e3``; ``model_file``: e.g. ``best_model.zip`` instead of the final model)."""
    from ropesway_gym.control.policies import make_reference
    from ropesway_gym.evaluation.episodes import score_task
    from ropesway_gym.experiments.bench import BENCH, agent_config

    b = BENCH[task]
    run_task, seeds = b.run_task(quick), b.seeds("test", quick)
    if path is None:
        kw = dict(reference)
        r = score_task(run_task, make_reference(kw.pop("name", "negative_stiffness"), run_task.config, **kw), seeds)
    else:
        from ropesway_gym.rl.agents import load_agent

        r = score_task(run_task, load_agent(path, model_file=model_file), seeds, agent_config(run_task.config, path))
    values = np.where(r.terminated, np.nan, r.values)
    mean, low, high = mean_interval(values)
    return {b.task.metric: mean, "low": low, "high": high, "values": values.tolist(),
            "mean_damping": float(np.mean(r.mean_damping))}  # fmt: skip


def passive_damping(task: str) -> float:
    """The best passive damper of ``task``'s rope (N s/m): the exact optimum of its first mode, the study's
    (:func:`ropesway_gym.experiments.study_runs.evaluate_references`; on the wind tasks also the best constant on
    their tuning seeds)."""
    from ropesway_gym.config import plant_model
    from ropesway_gym.experiments.bench import BENCH

    return float(plant_model(BENCH[task].task.config).optimal_damper()[0])  # type: ignore[union-attr]


def reach(family: Family, s: dict[str, Any], law: dict[str, Any], passive: dict[str, Any] | None) -> dict[str, float]:
    """How much of the law a score reaches: ``fraction`` (``zeta_eq`` over the law's; a sway, the fraction of the
    law's reduction of the best passive damper's: 1 = the law, 0 = the passive damper) and, for a sway,
    ``below_passive`` (1 - its sway over the passive damper's)."""
    m = family.metric
    if family.higher_is_better or passive is None:
        return {"fraction": s[m] / law[m]}
    p = passive[m]
    return {"fraction": (p - s[m]) / (p - law[m]), "below_passive": 1.0 - s[m] / p}


def run(
    out: Path,
    variants: Sequence[str] = ("raw", "amplitude"),
    rounds: int = 4,
    steps: int | None = None,
    n_envs: int | None = None,
    epochs: int | None = None,
    seed: int = 0,
    quick: bool = False,
    runs: Path = Path("runs") / "clone",
    say: Callable[[str], None] | None = None,
    family: str = "decay",
) -> dict[str, Any]:
    """Clone per variant, score every round; write ``out/<stem>.json`` and ``out/<stem>.md``; return the result.
    ``steps``, ``n_envs``, ``epochs``: the family's (:data:`FAMILIES`) unless given."""
    from ropesway_gym.rl.imitation import clone

    say = say or functools.partial(print, flush=True)
    if family not in FAMILIES:
        raise ValueError(f"family={family!r} is not allowed: give one of {list(FAMILIES)}")
    fam = FAMILIES[family]
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        raise ValueError(f"variants={list(variants)!r} is not allowed: each must be one of {list(VARIANTS)}")
    steps, n_envs, epochs = steps or fam.steps, n_envs or fam.n_envs, epochs or fam.epochs
    if quick:
        rounds, steps, n_envs, epochs = min(rounds, 1), 200, 8, 3
    t0 = time.perf_counter()
    m = fam.metric
    law = score(None, quick, task=fam.task)
    say(f"negative stiffness on {fam.task}: {m} {law[m]:.5f} [{law['low']:.5f}, {law['high']:.5f}]")
    passive = None
    if not fam.higher_is_better:
        c = passive_damping(fam.task)
        passive = {"damping": c, **score(None, quick, task=fam.task, name="constant", damping=c)}
        law |= reach(fam, law, law, passive)
        say(f"best passive ({c / 1e3:.3g} kN s/m) on {fam.task}: {m} {passive[m]:.5f}; the law "
            f"{100 * law['below_passive']:.0f}% below it")  # fmt: skip
    result: dict[str, Any] = {"law": law, "variants": {}, "settings": {
        "env": fam.env_id, "rounds": rounds, "steps": steps, "n_envs": n_envs, "epochs": epochs, "seed": seed,
        "quick": quick}}  # fmt: skip
    if passive is not None:
        result |= {"family": family, "task": fam.task, "metric": m, "passive": passive}
    for name in variants:
        rows: list[dict[str, Any]] = []

        def after(r: int, path: Path, info: dict[str, Any]) -> None:
            s = score(path, quick, task=fam.task)
            s |= reach(fam, s, law, passive)
            rows.append({"round": r, **info, **s})  # noqa: B023
            extra = "" if "below_passive" not in s else f", {100 * s['below_passive']:.0f}% below the best passive"
            u = s["mean_damping"] / 1e3
            say(f"{name} round {r}: {m} {s[m]:.5f} [{s['low']:.5f}, {s['high']:.5f}] = "  # noqa: B023
                f"{s['fraction']:.2f} of the law{extra}, mean damping {u:.0f} kN s/m")  # fmt: skip

        clone(runs / fam.folder(name), fam.env_id, "ppo", rounds, steps, n_envs, epochs, seed, VARIANTS[name],
              say=say, after_round=after)  # fmt: skip
        result["variants"][name] = {"env_kwargs": VARIANTS[name], "rounds": rows}
    result["wall_s"] = time.perf_counter() - t0
    result["stamp"] = stamp()
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{fam.stem}.json").write_text(json.dumps(result, indent=1))
    (out / f"{fam.stem}.md").write_text(markdown(result))
    say(f"written: {out / f'{fam.stem}.json'}, {out / f'{fam.stem}.md'} ({result['wall_s']:.0f} s)")
    return result


def markdown(result: dict[str, Any]) -> str:
    law, s = result["law"], result["settings"]
    fam = FAMILIES[result.get("family", "decay")]
    m = fam.metric
    flag = "" if fam.prefix == "" else f" --family {result['family']}"
    head = (
        f"The law on `{fam.task}`'s {len(law['values'])} test episodes: {m} {law[m]:.5f} "
        f"[{law['low']:.5f}, {law['high']:.5f}] (95% t-interval), mean damping {law['mean_damping'] / 1e3:.0f} kN s/m"
    )
    if "passive" in result:
        p = result["passive"]
        head += (f", {100 * law['below_passive']:.0f}% below the best passive damper ({p['damping'] / 1e3:.3g} kN s/m"
                 f", the first mode's optimum): {p[m]:.5f} [{p['low']:.5f}, {p['high']:.5f}].")  # fmt: skip
    else:
        head += "."
    lines = [
        "# Behaviour cloning of clipped negative stiffness (issue 30: representation)"
        + ("" if fam.higher_is_better else f" on `{fam.task}`"),
        "",
        f"Made by `ropesway clone{flag}{' --quick' if s['quick'] else ''}` in {result['wall_s']:.0f} s; "
        f"{describe(result['stamp'])}.",
        "",
        head,
        f"Each clone: {s['env']}'s PPO network and observation; round 0 on the law's states, then DAgger rounds on "
        f"the clone's, each {s['n_envs']} ropes x {s['steps']} decisions of the id's training episodes, "
        f"{s['epochs']} epochs on the aggregate after each round.",
        "",
    ]
    if fam.higher_is_better:
        lines += [
            "| variant | round | states | loss | zeta_eq [95%] | fraction of the law | mean damping (kN s/m) |",
            "|---|---|---|---|---|---|---|",
        ]
    else:
        lines += [
            "Fraction of the law: of its reduction of the best passive damper's sway (1 = the law, 0 = the passive "
            "damper).",
            "",
            f"| variant | round | states | loss | {m} (m) [95%] | below best passive | fraction of the law | "
            "mean damping (kN s/m) |",
            "|---|---|---|---|---|---|---|---|",
        ]
    for name, v in result["variants"].items():
        for r in v["rounds"]:
            below = "" if fam.higher_is_better else f" {100 * r['below_passive']:.1f}% |"
            lines.append(
                f"| {name} | {r['round']} | {r['states']:,} | {r['loss']:.4f} | {r[m]:.5f} "
                f"[{r['low']:.5f}, {r['high']:.5f}] |{below} {r['fraction']:.2f} | {r['mean_damping'] / 1e3:.0f} |"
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
