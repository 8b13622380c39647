"""Every policy on the building families (``ropesway_gym.excitation.building``): the rope's ends moved by a
building's first mode under wind, recorded earthquakes and long-period ground motion.

Part 1, the paper plant, 200 s episodes, the env's nominal sensors (+-1 cm), 10 Hz filter and 5-sample delay, on
``building_random`` (held-out seeds of the training mixture), ``building_heldout`` (buildings, winds and records
outside it), each family alone, and ``disturbed_ood`` (the old scenarios' out-of-range test). Policies: zero; the
constant dampers of a sweep, the best of which on ``building_random``'s tuning seeds (100000+, not among the test
seeds) is "best constant" (:func:`ropesway_gym.experiments.bench.best_constant`); control_1_t, control_2_t; the
agents given by ``--agent NAME=PATH`` (default: the shipped paper-plant PPO, SAC and RecurrentPPO of
``agents/*/RopeSway-PaperRandom-v0_1``, trained on ``random``). Score: the RMS mid-rope sway over the episode (m,
:func:`ropesway_gym.evaluation.episodes.sway_scores`), and the mean damping applied (kN s/m).

Part 2, the converged plant (200 elements): the tasks ``wind_1200s`` (``c_p = 0``) and ``wind_lowcp_1200s``,
1200 s of along-wind sway of a building tuned to the rope, scored by the RMS mid-rope sway over the last third
(``metrics.steady_rms``). Policies: zero, a sweep of constant dampers around the exact passive optimum (the best by
the tuning seeds), and the benchmark's classical rows (:data:`ropesway_gym.experiments.bench.CLASSICAL`:
control_1_t, control_2_t and the observer laws of :mod:`ropesway_gym.experiments.semi_active`, clipped LQR and
clipped negative stiffness).

Means over episodes with Student-t 95% intervals; each row against the best constant's, paired by episode
(:func:`ropesway_gym.experiments.bench.relative_to`). Writes ``building_benchmark.md`` and ``.json`` to ``--out``
(rewritten after each scenario, so an interrupted run keeps what it measured; scenarios and tasks a run leaves out
keep their figures from the ``.json`` already there) and prints each figure as it goes, under a progress bar.
``--damper-velocity relative`` measures the same with a damper resisting the rope's velocity relative to the car
(``RopeParams``'s option; the paper's PDE (1) is ``absolute``) and writes ``building_benchmark_relative.*``.

    ropesway building [--episodes 20] [--task-episodes 10] [--agent NAME=PATH ...] [--quick]

``python baselines/building_benchmark.py`` is the same command.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np

from ropesway_gym._checks import writable_dir
from ropesway_gym.config import EnvConfig
from ropesway_gym.control.policies import make_reference
from ropesway_gym.evaluation.episodes import score_task, sway_scores
from ropesway_gym.evaluation.stats import mean_interval
from ropesway_gym.evaluation.tasks import TASKS
from ropesway_gym.experiments.active import converged_model
from ropesway_gym.experiments.bench import (
    CLASSICAL,
    best_constant,
    command_line,
    constant_label,
    progress_bar,
    read_results,
    rebuilt_note,
    relative_to,
    shipped_agents,
    study_flags,
)
from ropesway_gym.experiments.stamp import machine
from ropesway_gym.params import DamperVelocity, RopeParams

SCENARIOS = (
    "building_random", "building_heldout", "wind_along", "wind_across", "quake_records", "quake_long_period",
    "disturbed_ood",
)  # fmt: skip
#: First test seed per scenario (nothing else uses seeds >= 2_000_000); tuning seeds from 100_000.
TEST_SEED = 2_000_000
TUNE_SEED = 100_000
CONSTANTS = (1e3, 3e3, 1e4, 3e4, 1e5, 3e5, 1e6)
WIND_TASKS = ("wind_1200s", "wind_lowcp_1200s")
#: The command the committed reports were made by (a report whose json does not say); such a json's key
#: ``committed_in`` (added by hand: the script recorded no commit) says in which commits its numbers were committed.
SCRIPT = "python baselines/building_benchmark.py"


def shipped() -> dict[str, str]:
    """The default agents: the shipped paper-plant PPO, SAC and RecurrentPPO trained on ``random``."""
    return shipped_agents("RopeSway-PaperRandom-v0_1", "random", ("ppo", "sac", "ppo_lstm"))


def rope_of(damper_velocity: DamperVelocity, scenario: str) -> RopeParams:
    """Table 1 with the scenario's rope damping and the damper velocity asked for."""
    return replace(EnvConfig(scenario=scenario).rope, damper_velocity=damper_velocity)


def policies_for(config: EnvConfig, agents: dict[str, Any], constants: tuple[float, ...]) -> dict[str, Any]:
    out: dict[str, Any] = {"zero": make_reference("zero", config)}
    for c in constants:
        out[constant_label(c)] = make_reference("constant", config, damping=c)
    out["control_1_t"] = make_reference("control_1_t", config)
    out["control_2_t"] = make_reference("control_2_t", config)
    out.update(agents)
    return out


def write(out: Path, results: dict[str, Any], rebuilt: str | None = None) -> None:
    stem = results["stem"]
    (out / f"{stem}.json").write_text(json.dumps(results, indent=1))
    (out / f"{stem}.md").write_text(report(results, rebuilt))


def report(results: dict[str, Any], rebuilt: str | None = None) -> str:
    """The Markdown report of ``results`` (what :func:`run` measured, or its ``.json``). ``rebuilt``: the command
    that rewrites it from the ``.json`` (``--report-only``), said in the report where the numbers are an old
    script's."""
    command = results.get("command", SCRIPT)
    lines = [
        "# Building benchmark",
        "",
        f"Generated by `{command}` "
        f"({results['episodes']} episodes per scenario, {results['task_episodes']} per task; {results['machine']}). "
        f"Damper resisting the rope's {results['damper_velocity']} velocity. "
        "Deterministic policies; means over episodes with Student-t 95% intervals. The env's nominal sensors "
        "(+-1 cm), 10 Hz filter and 5-sample delay. 'best constant' is the constant damper with the least RMS sway "
        "on the tuning seeds of building_random (paper plant) or of the task (converged plant).",
        "",
    ]
    note = rebuilt_note(results, command, rebuilt)
    lines += [note, ""] if note else []
    lines += [
        "## Paper plant, 200 s: RMS mid-rope sway (m) [95% CI], mean damping (kN s/m)",
        "",
    ]
    paper = results["paper"]
    if paper and results["best_constant"] is not None:
        names = list(next(iter(paper.values()))["policies"])
        lines += ["| policy | " + " | ".join(paper) + " |", "|---" * (len(paper) + 1) + "|"]
        for n in names:
            cells = []
            for sc in paper.values():
                r = sc["policies"].get(n)
                cells.append("" if r is None else f"{r['rms'][0]:.3f} [{r['rms'][1]:.3f}, {r['rms'][2]:.3f}] / "
                             f"{r['damping'] / 1e3:.0f}")  # fmt: skip
            lines.append(f"| {n} | " + " | ".join(cells) + " |")
        lines += ["", f"best constant on building_random's tuning seeds: {results['best_constant'] / 1e3:g} kN s/m", ""]
        lines += [
            "RMS sway against the best constant's, paired by episode: mean of (RMS / best constant's RMS - 1) "
            "[95% CI], %",
            "",
            "| policy | " + " | ".join(paper) + " |",
            "|---" * (len(paper) + 1) + "|",
        ]
        for n in names:
            cells = []
            for sc in paper.values():
                p = sc["policies"].get(n, {}).get("paired")
                cells.append("" if p is None else f"{100 * p[0]:+.0f} [{100 * p[1]:+.0f}, {100 * p[2]:+.0f}]")
            lines.append(f"| {n} | " + " | ".join(cells) + " |")
        lines.append("")
    lines += ["## Converged plant, wind tasks: steady RMS mid-rope sway over the last third (m) [95% CI]", ""]
    for name, t in results["tasks"].items():
        lines += [f"### {name}", "", f"best constant: {t['best_constant'] / 1e3:g} kN s/m (tuning seeds); "
                  f"exact passive optimum of the first mode {t['c_opt'] / 1e3:.1f} kN s/m", "",
                  "| policy | RMS sway (m) | mean damping (kN s/m) | vs best constant, paired by episode [95% CI] |",
                  "|---|---|---|---|"]  # fmt: skip
        for n, r in t["policies"].items():
            p = r.get("paired")
            vs = "" if p is None else f"{100 * p[0]:+.0f}% [{100 * p[1]:+.0f}, {100 * p[2]:+.0f}]"
            lines.append(f"| {n} | {r['rms'][0]:.3f} [{r['rms'][1]:.3f}, {r['rms'][2]:.3f}] | "
                         f"{r['damping'] / 1e3:.1f} | {vs} |")  # fmt: skip
        lines.append("")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--task-episodes", type=int, default=10)
    ap.add_argument("--tune-episodes", type=int, default=10)
    ap.add_argument("--agent", nargs="*", default=None, help="NAME=PATH (default: the shipped paper agents)")
    ap.add_argument("--scenarios", nargs="*", default=list(SCENARIOS), choices=list(SCENARIOS))
    ap.add_argument("--tasks", nargs="*", default=list(WIND_TASKS), choices=list(WIND_TASKS))
    ap.add_argument(
        "--damper-velocity",
        choices=("absolute", "relative"),
        default="absolute",
        help="the velocity the damper resists (RopeParams.damper_velocity); 'relative': building_benchmark_relative.*",
    )
    ap.add_argument("--quick", action="store_true", help="2 episodes of 200 decisions, tasks shortened to 300 s")
    ap.add_argument("--report-only", action="store_true", help="rewrite the .md from the --out .json")
    study_flags(ap)
    argv = sys.argv[1:] if argv is None else argv
    args = ap.parse_args(argv)
    for name in ("episodes", "task_episodes", "tune_episodes"):
        if getattr(args, name) < 1:
            raise SystemExit(f"--{name.replace('_', '-')}={getattr(args, name)} is not allowed: it must be >= 1")
    out = writable_dir("--out", args.out)
    stem = "building_benchmark" + ("" if args.damper_velocity == "absolute" else f"_{args.damper_velocity}")
    if args.report_only:
        write(out, read_results(out / f"{stem}.json"), command_line("building", argv))
        print(f"wrote {out / (stem + '.md')}")
        return
    from ropesway_gym.rl.agents import load_agent

    specs = shipped() if args.agent is None else dict(a.split("=", 1) for a in args.agent)
    seen = EnvConfig(scenario="building_random")  # the observations of every env here
    agents = {n: load_agent(p, config=seen) for n, p in specs.items()}
    episodes, steps = (2, 200) if args.quick else (args.episodes, 2000)
    results: dict[str, Any] = {
        "stem": stem, "damper_velocity": args.damper_velocity,
        "episodes": episodes, "task_episodes": args.task_episodes, "paper": {}, "tasks": {}, "best_constant": None,
        "machine": machine(), "command": command_line("building", argv),
    }  # fmt: skip
    old = out / f"{stem}.json"
    if old.exists() and not args.quick:  # what this run does not measure keeps its last measurement
        prev = json.loads(old.read_text())
        results["paper"] = {k: v for k, v in prev.get("paper", {}).items() if k not in args.scenarios}
        results["tasks"] = {k: v for k, v in prev.get("tasks", {}).items() if k not in args.tasks}
        results["best_constant"] = prev.get("best_constant")
    tune_n = 2 if args.quick else args.tune_episodes
    bar = progress_bar(not args.no_progress)
    bar.reset(total=(len(CONSTANTS) + len(args.scenarios) * (len(CONSTANTS) + 3 + len(agents))) * bool(args.scenarios)
              + len(args.tasks) * 11)  # fmt: skip
    bar.set_description("building")
    t0 = time.perf_counter()

    def say(msg: str) -> None:
        bar.write(f"[{time.perf_counter() - t0:6.0f}s] {msg}")

    try:
        if args.scenarios:
            paper_plant(args.scenarios, args.damper_velocity, agents, episodes, steps, tune_n, out, results, bar, say)
        for name in args.tasks:
            wind_task(name, args.damper_velocity, args.quick, args.task_episodes, results, bar, say)
            write(out, results)
    finally:
        bar.close()
    print(f"wrote {out / (stem + '.md')} in {time.perf_counter() - t0:.0f} s")


def paper_plant(scenarios: list[str], damper_velocity: DamperVelocity, agents: dict[str, Any], episodes: int,
                steps: int, tune_n: int, out: Path, results: dict[str, Any], bar: Any,
                say: Callable[[str], None]) -> None:  # fmt: skip
    """Part 1: the best constant by the tuning seeds of building_random, then every policy on each scenario's test
    seeds, written after each scenario."""
    base = EnvConfig(scenario="building_random", params=rope_of(damper_velocity, "building_random"))
    tune = list(range(TUNE_SEED, TUNE_SEED + tune_n))

    def tuning(c: float) -> float:
        bar.update()
        return float(sway_scores(make_reference("constant", base, damping=c), base, tune, steps)["rms"].mean())

    best_c, tuned = best_constant(tuning, CONSTANTS)
    results["best_constant"] = best_c
    say("tuning on building_random: " + ", ".join(f"{c / 1e3:g} kN s/m {v:.3f} m" for c, v in tuned.items()))
    best_key = f"{constant_label(best_c)} (best constant)"
    for k, sc in enumerate(scenarios):
        config = EnvConfig(scenario=sc, params=rope_of(damper_velocity, sc))
        seeds = list(range(TEST_SEED + 100_000 * k, TEST_SEED + 100_000 * k + episodes))
        res: dict[str, Any] = {}
        for name, pol in policies_for(config, agents, CONSTANTS).items():
            e = sway_scores(pol, config, seeds, steps)
            key = best_key if name == constant_label(best_c) else name
            res[key] = {"rms": mean_interval(e["rms"]), "damping": float(np.mean(e["damping"])),
                        "per_episode": e["rms"].tolist()}  # fmt: skip
            bar.update()
            say(f"{sc:18s} {key:34s} RMS {res[key]['rms'][0]:.3f} m [{res[key]['rms'][1]:.3f}, "
                f"{res[key]['rms'][2]:.3f}]  damping {res[key]['damping'] / 1e3:.0f} kN s/m")  # fmt: skip
        for r in res.values():  # paired by seed against the best constant
            r["paired"] = relative_to(r["per_episode"], res[best_key]["per_episode"])
        results["paper"][sc] = {"seeds": [seeds[0], seeds[-1]], "policies": res}
        write(out, results)


def wind_task(name: str, damper_velocity: DamperVelocity, quick: bool, task_episodes: int, results: dict[str, Any],
              bar: Any, say: Callable[[str], None]) -> None:  # fmt: skip
    """Part 2: a converged plant's wind task, the best of a sweep around the exact passive optimum by the tuning
    seeds, then zero, it and the classical rows on the test seeds."""
    task = TASKS[name] if not quick else TASKS[name].with_seconds(300.0, (100.0, 300.0))
    cfg = task.config.replace(params=replace(task.config.rope, damper_velocity=damper_velocity))
    c_opt = converged_model(cfg).optimal_damper()[0]
    tune = list(range(TUNE_SEED, TUNE_SEED + (1 if quick else 2)))

    def tuning(c: float) -> float:
        bar.update()
        return float(score_task(task, make_reference("constant", cfg, damping=c), tune, cfg).values.mean())

    best, tuned = best_constant(tuning, tuple(float(c_opt * f) for f in (0.5, 1.0, 2.0, 4.0, 8.0)))
    say(f"tuning on {name}: " + ", ".join(f"{c / 1e3:.1f} kN s/m {v:.3f} m" for c, v in tuned.items()))
    seeds = list(range(TEST_SEED, TEST_SEED + (2 if quick else task_episodes)))
    pols = {"zero": make_reference("zero", cfg), "best constant": make_reference("constant", cfg, damping=best)}
    pols.update({label: make_reference(ref, cfg, **kw) for label, (ref, kw) in CLASSICAL.items()})
    res: dict[str, Any] = {}
    for pname, pol in pols.items():
        s = score_task(task, pol, seeds, cfg)
        res[pname] = {"rms": mean_interval(s.values), "damping": float(np.mean(s.mean_damping)),
                      "per_episode": s.values.tolist()}  # fmt: skip
        if pname != "zero":  # paired by seed: the episode's RMS over the best constant's, minus 1
            res[pname]["paired"] = relative_to(s.values, res["best constant"]["per_episode"])
        bar.update()
        say(f"{name:18s} {pname:16s} RMS {res[pname]['rms'][0]:.3f} m [{res[pname]['rms'][1]:.3f}, "
            f"{res[pname]['rms'][2]:.3f}]  damping {res[pname]['damping'] / 1e3:.1f} kN s/m")  # fmt: skip
    results["tasks"][name] = {"best_constant": best, "c_opt": float(c_opt), "tuning": tuned, "policies": res}
