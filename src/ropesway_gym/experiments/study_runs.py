"""The learned-agents study's runs (:mod:`~ropesway_gym.experiments.study`): training them (:func:`train_all`,
:func:`retrain`), scoring them and the classical references on the held-out test episodes (:func:`measure`,
:func:`evaluate_run`, :func:`evaluate_references`) into the committed records (:func:`run_result`), and shipping the
best run of each set-up and algorithm (:func:`ship_best`). :mod:`~ropesway_gym.experiments.study_report` makes the
report of the records.

The functions that take ``args`` read ``ropesway study``'s arguments
(:func:`ropesway_gym.experiments.study.parse_args`): ``setups``, ``algos``, ``seeds``, ``jobs``, ``runs``,
``records``, ``budget_scale``, ``ship``, ``retrain``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor, as_completed
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from ropesway_gym._paths import AGENTS
from ropesway_gym.config import EnvConfig, plant_model
from ropesway_gym.control.policies import make_reference
from ropesway_gym.evaluation.episodes import config_and_steps, rollout, score_task
from ropesway_gym.evaluation.tasks import FAMILIES, get_task
from ropesway_gym.experiments import study
from ropesway_gym.experiments.study import (
    DECAY_SETUPS,
    EVAL_VERSION,
    LABEL,
    NOT_SHIPPED,
    SCENARIO_SETUPS,
    SETUP_FAMILY,
    SWEEP,
    TASK_SETUPS,
    VALIDATION,
    WIND_SETUPS,
    budget,
    has_budget,
    run_dir,
    sessions,
    steps_done,
    train_env_kwargs,
    train_one,
)
from ropesway_gym.rl.agents import load_agent, zoo_name


# ------------------------------------------------------------------------------------------- records
def record_path(records: Path, setup: str, algo: str, seed: int) -> Path:
    """A run's record: ``<records>/<setup>/<algo>/s<seed>.json`` (:data:`ropesway_gym.experiments.study.RECORDS`)."""
    return records / setup / algo / f"s{seed}.json"


def read_record(records: Path, setup: str, algo: str, seed: int, scale: float) -> dict[str, Any] | None:
    """A run's record, if it is of the current evaluation and of at least the run's budget."""
    f = record_path(records, setup, algo, seed)
    if not f.exists():
        return None
    rec = json.loads(f.read_text())
    ok = rec.get("version") == EVAL_VERSION and rec.get("steps", 0) >= budget(setup, algo, scale)
    return dict(rec) if ok else None


def finished(args: argparse.Namespace, setup: str, algo: str, seed: int) -> bool:
    """A run has trained its budget here (``--runs``), or has a record of it (``--records``)."""
    done = steps_done(run_dir(args.runs, setup, algo, seed)) >= budget(setup, algo, args.budget_scale)
    return done or read_record(args.records, setup, algo, seed, args.budget_scale) is not None


def run_result(args: argparse.Namespace, setup: str, algo: str, seed: int) -> dict[str, Any] | None:
    """A finished run's evaluation (:func:`evaluate_run` on a run trained here, which also writes its record; else
    its record), or None for a run not finished."""
    path = run_dir(args.runs, setup, algo, seed)
    if steps_done(path) >= budget(setup, algo, args.budget_scale):
        ev = evaluate_run(path, setup)
        ev |= {"seed": seed, "path": f"{setup}/{algo}/s{seed}"}
        f = record_path(args.records, setup, algo, seed)
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(json.dumps(ev, indent=1) + "\n")
        return ev
    return read_record(args.records, setup, algo, seed, args.budget_scale)


def fmt_tests(tests: dict[str, dict[str, list[float]]]) -> str:
    """A run's test scores on one line: per task, the mean metric and the mean damping."""
    return ", ".join(
        f"{k} {np.mean(v['value']):.4g} at {np.mean(v['damping']) / 1e3:.0f} kN s/m" for k, v in tests.items()
    )


# ------------------------------------------------------------------------------------------- training
def train_all(args: argparse.Namespace) -> None:
    """Train the runs not finished (:func:`finished`), ``--jobs`` at a time. Each run that finishes is evaluated at
    once and its record written, so a study cut short keeps every finished run; with ``--ship`` the run is shipped
    when it is its set-up and algorithm's best so far."""
    todo = []
    for setup in args.setups:  # seed-major: a study cut short has every algorithm at nearly as many seeds
        for seed in args.seeds:
            for algo in args.algos:
                if has_budget(setup, algo) and not finished(args, setup, algo, seed):
                    todo.append((setup, algo, seed))
    n_all = sum(has_budget(p, a) for p in args.setups for a in args.algos) * len(args.seeds)
    print(f"training: {len(todo)} of {n_all} runs to do, {args.jobs} at a time, in {args.runs}", flush=True)
    t0 = time.perf_counter()
    with ThreadPoolExecutor(args.jobs) as pool:
        futures = {pool.submit(train_one, args.runs, p, a, s, args.budget_scale): (p, a, s) for p, a, s in todo}
        for k, fut in enumerate(as_completed(futures), 1):
            name, wall, what = fut.result()
            elapsed = (time.perf_counter() - t0) / 60
            print(f"[{k}/{len(todo)}, {elapsed:.1f} min] {name}: {wall:.0f} s, {what}", flush=True)
            setup, algo, seed = futures[fut]
            if what.startswith("done"):
                ev = run_result(args, setup, algo, seed)
                assert ev is not None
                print(
                    f"  recorded {record_path(args.records, setup, algo, seed)}: {fmt_tests(ev['tests'])}", flush=True
                )
                if args.ship:
                    ship_best(args, [setup], [algo])


# ------------------------------------------------------------------------------------------- evaluation
def measure(setup: str, policy: Any) -> dict[str, dict[str, list[float]]]:
    """Per test task, per episode: the task's metric (``zeta_eq`` of a decay, the steady RMS sway of a wind task; the
    RMS mid-rope sway of a scenario set-up), the mean damping (N s/m)."""
    out: dict[str, dict[str, list[float]]] = {}
    for name, (config, steps, seeds) in study.test_tasks(setup).items():
        if setup in SCENARIO_SETUPS:
            r = rollout(policy, config, seeds, steps, ("sway_mid", "damping"))
            value = r.rms()
            damping = np.nanmean(r.traces["damping"], axis=0)
        else:
            sc = score_task(get_task(name), policy, seeds, config)
            value, damping = sc.values, sc.mean_damping
        out[name] = {"value": [float(v) for v in value], "damping": [float(d) for d in damping]}
    return out


def evaluate_run(path: Path, setup: str) -> dict[str, Any]:
    """A finished run's best model (by validation return) on the test episodes, cached in ``study_eval.json``."""
    cache = path / "study_eval.json"
    done = steps_done(path)
    if cache.exists():
        old = json.loads(cache.read_text())
        if old.get("version") == EVAL_VERSION and old.get("steps") == done:
            return dict(old)
    model_file = "best_model.zip" if (path / "best_model.zip").exists() else "model.zip"
    agent = load_agent(path, model_file=model_file)
    ev = np.load(path / "evaluations.npz")
    curve = {"timesteps": ev["timesteps"].tolist(), "returns": ev["results"].mean(axis=1).tolist()}
    wall = sum(x["wall_s"] for x in sessions(path))
    result = {
        "version": EVAL_VERSION, "steps": done, "model": model_file, "train_wall_s": wall,
        "tests": measure(setup, agent), "validation": curve,
    }  # fmt: skip
    cache.write_text(json.dumps(result))
    return result


def reference_policies(setup: str, config: EnvConfig, c_passive: float) -> dict[str, Callable[[], Any]]:
    """The references of a set-up by row name, each as a function that builds it (a cached row builds nothing):
    the classical laws, the best passive damper and, on a task, the agents shipped before this study, trained
    on the paper plant (one run each)."""
    ref = lambda name, **kw: lambda: make_reference(name, config, **kw)  # noqa: E731
    refs: dict[str, Callable[[], Any]] = {"zero": ref("zero"), "control_1_t": ref("control_1_t")}
    if setup not in TASK_SETUPS or setup.startswith("wind"):
        refs["control_2_t"] = ref("control_2_t")
    if setup in TASK_SETUPS:
        refs["clipped LQR"] = ref("clipped_lqr")
        refs["negative stiffness"] = ref("negative_stiffness")
    refs[passive_name(c_passive)] = ref("constant", damping=c_passive)
    if setup in TASK_SETUPS:
        for algo in ("ppo", "sac"):
            path = AGENTS / algo / "RopeSway-PaperRandom-v0_1"
            if (path / "RopeSway-v0.zip").exists():
                refs[f"shipped {LABEL[algo]} (paper plant, 1 run)"] = partial(load_agent, path)
    return refs


#: Set-ups whose references are another's: ``wind_estimate``'s episodes are ``wind``'s, the observation with the
#: estimates in front changing no trajectory (``tests/test_estimate.py``), and the shipped agents among the
#: references read the observation without them.
SAME_REFERENCES = {**{p: "wind" for p in WIND_SETUPS[1:]}, **{p: "decay_1m" for p in DECAY_SETUPS[1:]}}


def passive_name(c: float) -> str:
    """The best passive damper's row name, with its damping ``c`` (N s/m)."""
    return f"best passive ({c / 1e3:.3g} kN s/m)"


def evaluate_references(records: Path, setup: str) -> dict[str, Any]:
    """The references on the same test episodes, and the validation returns of ``zero`` and of the best passive
    damper (the sample-efficiency curves' 0 and 1); kept in ``<records>/<setup>/references.json``."""
    if setup in SAME_REFERENCES:  # the same episodes: what the agents see besides changes no reference's trajectory
        return evaluate_references(records, SAME_REFERENCES[setup])
    cache = records / setup / "references.json"
    old = json.loads(cache.read_text()) if cache.exists() else None
    if old is not None and old.get("version") != EVAL_VERSION:
        old = None
    val_config, val_steps = config_and_steps(train_env_kwargs(setup))  # train.py's validation episodes
    val_seeds = list(range(VALIDATION[0], VALIDATION[0] + VALIDATION[1]))

    def val_return(policy: Any) -> float:
        return float(rollout(policy, val_config, val_seeds, val_steps).total("reward").mean())

    if setup in SCENARIO_SETUPS:  # best constants on the validation set: by RMS sway (the benchmark's rule), by return
        rms, ret = {}, {}
        for c in SWEEP:
            r = rollout(make_reference("constant", val_config, damping=c), val_config, val_seeds, None, ("sway_mid",))
            rms[c] = float(np.mean(r.rms()))
            ret[c] = float(r.total("reward").mean())
        c_best, c_return = min(rms, key=lambda c: rms[c]), max(ret, key=lambda c: ret[c])
    else:  # the exact optimum of the converged plant's first mode (ConvergedRopeModel.optimal_damper); on the wind
        # tasks it is also the best constant on their tuning seeds (building_benchmark.md: 8.82 against 8.8 kN s/m)
        c_best = c_return = float(plant_model(val_config).optimal_damper()[0])  # type: ignore[union-attr]
    passive = passive_name(c_best)
    policies = reference_policies(setup, val_config, c_best)
    if old is not None and set(policies) <= set(old["tests"]):
        return dict(old)
    tests = dict(old["tests"]) if old else {}  # a cache from before a policy was added keeps the others
    for name, build in policies.items():
        if name in tests:
            continue
        t0 = time.perf_counter()
        tests[name] = measure(setup, build())
        print(f"  reference {name} on {setup}: {time.perf_counter() - t0:.0f} s", flush=True)
    result = {
        "version": EVAL_VERSION, "passive": passive, "c_passive": c_best, "tests": tests,
        "validation": {
            "zero": val_return(make_reference("zero", val_config)),
            "best passive": val_return(make_reference("constant", val_config, damping=c_return)),
            "c_return": c_return,
        },
    }  # fmt: skip
    cache.parent.mkdir(parents=True, exist_ok=True)
    cache.write_text(json.dumps(result, indent=1) + "\n")
    return result


# ------------------------------------------------------------------------------------------- shipping
#: Where the best run of each set-up is shipped: ``agents/<zoo's algo name>/<this>`` (``ppo_lstm`` for RecurrentPPO).
SHIP_AS = {setup: FAMILIES[family].gym_id + "_1" for setup, family in SETUP_FAMILY.items()}
#: (A folder is named by a registered env, the task's for a task set-up (``ropesway ship`` refuses others): the
#: set-ups that train on one task's env with other observations are told apart by the folder's number.)


def shipped_seed(dest: Path) -> int | None:
    """The training seed of the agent shipped in ``dest`` (its ``train_config.yml``), or None."""
    f = dest / "train_config.yml"
    if not f.exists():
        return None
    seeds = [line.split(":", 1)[1] for line in f.read_text().splitlines() if line.startswith("seed:")]
    return int(seeds[0]) if seeds else None


def retrain(args: argparse.Namespace, setup: str, algo: str, seed: int) -> None:
    """Train a run whose record is all that is left (``--retrain``), then compare its held-out scores with the
    record's: on the machine that trained it the same seed gives the same run, unless the run was resumed (a resumed
    run's envs draw new random streams) or trained on another machine. The record is left as it is until the next
    report, which evaluates the run trained here into it."""
    print(f"retrain: {setup}/{algo}/s{seed} (only its record is left), {budget(setup, algo, args.budget_scale)} steps",
          flush=True)  # fmt: skip
    name, wall, what = train_one(args.runs, setup, algo, seed, args.budget_scale)
    print(f"retrain: {name}: {wall:.0f} s, {what}", flush=True)
    if not what.startswith("done"):
        return
    ev = evaluate_run(run_dir(args.runs, setup, algo, seed), setup)
    rec = json.loads(record_path(args.records, setup, algo, seed).read_text())
    for task, t in ev["tests"].items():
        new, old = np.mean(t["value"]), np.mean(rec["tests"][task]["value"])
        print(f"retrain: {name} {task}: {new:.6g} (record {old:.6g}, {new / old - 1:+.2%})", flush=True)


def ship_best(args: argparse.Namespace, setups: list[str] | None = None, algos: list[str] | None = None) -> None:
    """Per set-up and algorithm, the finished run with the best validation return (not the test score: the test
    episodes pick nothing), shipped by ``ropesway ship`` (:mod:`ropesway_gym.experiments.ship`) to
    ``agents/<algo>/<SHIP_AS[setup]>``. Set-ups that ship to one folder (they train on one family's env, so their
    validation episodes are the same) compete for it: the best run of all of them is shipped. Runs are compared by
    their records; the best must be trained here (its model is in ``--runs``) unless it is the one shipped, or
    ``--retrain`` trains it (:func:`retrain`)."""
    for setup in setups or args.setups:
        if setup in NOT_SHIPPED:
            print(f"ship: {setup}'s agents are not shipped (NOT_SHIPPED)", flush=True)
            continue
        rivals = [s for s in SHIP_AS if SHIP_AS[s] == SHIP_AS[setup]]
        for algo in algos or args.algos:
            best, best_return = None, -np.inf
            for s, seed in ((s, seed) for s in rivals for seed in args.seeds):
                # by the records; a run trained here without one is evaluated into one first
                ev = read_record(args.records, s, algo, seed, args.budget_scale) or run_result(args, s, algo, seed)
                if ev is not None and max(ev["validation"]["returns"]) > best_return:
                    best, best_return = (s, seed), max(ev["validation"]["returns"])
            if best is None:
                print(f"ship: no finished {setup}/{algo} run", flush=True)
                continue
            if best[0] != setup:
                print(f"ship: the best {SHIP_AS[setup]} {algo} run is {best[0]}'s s{best[1]} ({best_return:.1f})",
                      flush=True)  # fmt: skip
            winner, seed = best
            dest = AGENTS / zoo_name(algo) / SHIP_AS[setup]
            path = run_dir(args.runs, winner, algo, seed)
            steps = budget(winner, algo, args.budget_scale)
            if steps_done(path) < steps:  # only its record is here
                if shipped_seed(dest) == seed:
                    print(f"ship: the best {winner}/{algo} run is s{seed} ({best_return:.1f}), the one shipped",
                          flush=True)  # fmt: skip
                    continue
                if not args.retrain:
                    kept = f"{dest} kept" if dest.exists() else "nothing shipped"
                    print(
                        f"ship: the best {winner}/{algo} run is s{seed} ({best_return:.1f}); its model is not in "
                        f"{args.runs}: {kept} (--retrain trains it again here)",
                        flush=True,
                    )
                    continue
                retrain(args, winner, algo, seed)
                if steps_done(path) < steps:  # the training failed
                    continue
            print(f"ship: {path} (best validation return {best_return:.1f}) -> {dest}", flush=True)
            cmd = [sys.executable, "-m", "ropesway_gym.experiments.ship", str(path), str(dest)]
            subprocess.run(cmd, check=True)
