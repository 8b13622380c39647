"""The learned-agents study: several training seeds per algorithm on each plant, scored against the classical
references with the aggregate statistics of Agarwal et al. (2021, "Deep RL at the edge of the statistical
precipice"; the ``rliable`` library).

Grid: ``--algos`` (default PPO, SAC, TQC, RecurrentPPO) x ``--plants`` x ``--seeds`` (default 0-4). Plants:

- ``decay_1m``: the converged rope's free decay with ``c_p = 0`` and the damper 1 m above the car
  (``ropesway_gym.evaluation.tasks``), where the damper is the only damping; trained with ``train.py --task
  decay_1m`` on
  random free decays of that rope (:data:`TRAIN_ON`), scored on the task's own episodes.
- ``paper``: the 2-mode paper plant on the ``random`` scenario, as the shipped agents.
- ``building`` and ``building_converged``: the paper plant and the converged plant (200 elements) on the building
  families (``ropesway_gym.excitation.building``): trained on ``building_random`` with the sensor noise level (0.5-2
  cm) and
  the actuator delay (3-8 samples) randomised per episode, scored on held-out seeds of ``building_random``, on
  ``building_heldout`` and on ``disturbed_ood``, under the nominal noise and delay.
- ``building_variants``: the paper plant on ``building_random`` with the rope randomised too (16 ropes,
  :data:`ROPES_TRAIN`: the car's floor, the rope's damping, the car's mass), scored on held-out ropes
  (``building_random_ropes``, :data:`ROPES_TEST`) and on the nominal rope's building suite.
- ``car_trip``: the paper plant with the car travelling through the resonant length (``scenario="car_trip"``,
  ``ropesway_gym.physics.moving_plant``), noise and delay randomised as the building's, scored on held-out trips.
- ``wind``: the converged rope under sustained wind sway of a building tuned to it, ``c_p = 0`` and low (the tasks
  ``wind_1200s`` and ``wind_lowcp_1200s``, scored by the steady RMS sway over their last 400 s); trained on 300-s
  ``wind_random`` episodes of both ropes, noise and delay randomised as the building's.
- ``wind_estimate``, ``decay_estimate``: ``wind`` and ``decay_1m``, the agents observing also what the observer laws
  act on (``estimate=True``: the Kalman estimates of the damper point and the first mode,
  :class:`ropesway_gym.control.observer.ObserverFeatures`).
- ``decay_residual``: ``decay_estimate`` with the action a residual on the clipped negative-stiffness law those
  estimates give (``residual=True``: the env adds the agent's action to the law's in normalised units, so the zero
  action is the law): can learning improve on the best classical reference rather than rediscover it?
- ``decay_long``, ``decay_residual_long``: ``decay_estimate`` and ``decay_residual`` on 600-s training episodes,
  the task's length (:data:`TRAIN_ON`); ``decay_residual_gamma``: ``decay_residual_long`` with a discount of 0.999
  (:data:`BUDGETS`).

Each run is ``train.py`` with the budget of :data:`BUDGETS` (env steps, and overrides of the algorithm's yml
recorded in the run's ``config.yml``) in ``<runs>/<plant>/<algo>/s<seed>/``, ``--jobs`` at a time. A run
that is complete is skipped; an interrupted one resumes from its newest checkpoint set (``train.py --resume``),
so the study runs in chunks: run the same command again. ``--budget-scale`` multiplies every budget (a finished
run then extends). Each run that finishes is evaluated at once into its record,
``baselines/results/learned_study_runs/<plant>/<algo>/s<seed>.json`` (``--records``; committed, unlike the run
directories): a run with a record counts as finished, so a study whose sessions end, or that is spread over
machines, goes on from the committed records, and the report is regenerated from them.

Evaluation and report (also alone with ``--report-only``): every finished run's ``best_model`` (picked by its
validation return, seeds 10000+) is scored on held-out episodes (seeds >= 1_000_000) by the task's metric;
scores are normalised, 0 = no damping and the best passive damper's difference from it the unit (+1 where it
helps, -1 where it is worse than no damping); per algorithm, the IQM and mean over runs
with stratified bootstrap 95% intervals, the probability of improvement over each reference, performance
profiles and sample-efficiency curves (validation returns, normalised the same way). Writes
``baselines/results/learned_study.{md,json}`` and figures ``learned_study_*.png``.

    python baselines/learned_study.py [--plants decay_1m paper] [--algos ppo sac tqc recurrentppo]
                                      [--seeds 0 1 2 3 4] [--jobs 2] [--runs runs/study] [--budget-scale 1]
                                      [--report-only] [--no-report] [--ship] [--reps 2000] [--out DIR]

``--ship`` copies the best run (by validation return) of each plant and algorithm to ``agents/<algo>/``
(:data:`SHIP_AS`) with ``agents/ship.py``; while training, as each run finishes. A best run of which only the
record is left (its directory on another machine, or lost) is trained again first with ``--retrain``. A plant with
no runs or records (runs that predate the records) keeps its last report's analysis, marked as carried over, and so
do the plants a ``--plants`` subset leaves out.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
import warnings
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor, as_completed
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
from rliable import library as rly
from rliable import metrics as rm

from ropesway_gym.config import EnvConfig, plant_model
from ropesway_gym.control.policies import make_reference
from ropesway_gym.evaluation.episodes import config_and_steps, rollout, score_task
from ropesway_gym.evaluation.tasks import FAMILIES, get_task
from ropesway_gym.experiments.stamp import git_commit as git_rev
from ropesway_gym.experiments.stamp import machine
from ropesway_gym.experiments.study import (
    ALGOS,
    BUDGETS,
    DECAY_PLANTS,
    EVAL_VERSION,
    NOT_SHIPPED,
    PLANT_FAMILY,
    PLANTS,
    SCENARIO_PLANTS,
    SUITES,
    SWEEP,
    TASK_KWARGS,
    TASK_PLANT_KWARGS,
    TASK_PLANTS,
    TASK_TESTS,
    VALIDATION,
    budget,
    has_budget,
    run_dir,
    sessions,
    steps_done,
    train_env_kwargs,
    train_one,
)
from ropesway_gym.rl.agents import load_agent, zoo_name

ROOT = Path(__file__).resolve().parents[1]
#: Where the study keeps what outlives the machine that trained it (committed): per finished run, its evaluation
#: (``<records>/<plant>/<algo>/s<seed>.json``: held-out test scores and validation curve), and per plant the
#: references' (``references.json``). Run directories (``--runs``: models, checkpoints, logs) are not committed; a
#: run with a record counts as finished, so a study spread over machines or sessions goes on from the records.
RECORDS = ROOT / "baselines" / "results" / "learned_study_runs"


def record_path(records: Path, plant: str, algo: str, seed: int) -> Path:
    return records / plant / algo / f"s{seed}.json"


def read_record(records: Path, plant: str, algo: str, seed: int, scale: float) -> dict[str, Any] | None:
    """A run's record, if it is of the current evaluation and of at least the run's budget."""
    f = record_path(records, plant, algo, seed)
    if not f.exists():
        return None
    rec = json.loads(f.read_text())
    ok = rec.get("version") == EVAL_VERSION and rec.get("steps", 0) >= budget(plant, algo, scale)
    return dict(rec) if ok else None


def finished(args: argparse.Namespace, plant: str, algo: str, seed: int) -> bool:
    """A run has trained its budget here (``--runs``), or has a record of it (``--records``)."""
    done = steps_done(run_dir(args.runs, plant, algo, seed)) >= budget(plant, algo, args.budget_scale)
    return done or read_record(args.records, plant, algo, seed, args.budget_scale) is not None


def run_result(args: argparse.Namespace, plant: str, algo: str, seed: int) -> dict[str, Any] | None:
    """A finished run's evaluation (:func:`evaluate_run` on a run trained here, which also writes its record; else
    its record), or None for a run not finished."""
    path = run_dir(args.runs, plant, algo, seed)
    if steps_done(path) >= budget(plant, algo, args.budget_scale):
        ev = evaluate_run(path, plant)
        ev |= {"seed": seed, "path": f"{plant}/{algo}/s{seed}"}
        f = record_path(args.records, plant, algo, seed)
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(json.dumps(ev, indent=1) + "\n")
        return ev
    return read_record(args.records, plant, algo, seed, args.budget_scale)


def train_all(args: argparse.Namespace) -> None:
    """Train the runs not finished (:func:`finished`), ``--jobs`` at a time. Each run that finishes is evaluated at
    once and its record written, so a study cut short keeps every finished run; with ``--ship`` the run is shipped
    when it is its plant and algorithm's best so far."""
    todo = []
    for plant in args.plants:  # seed-major: a study cut short has every algorithm at nearly as many seeds
        for seed in args.seeds:
            for algo in args.algos:
                if has_budget(plant, algo) and not finished(args, plant, algo, seed):
                    todo.append((plant, algo, seed))
    n_all = sum(has_budget(p, a) for p in args.plants for a in args.algos) * len(args.seeds)
    print(f"training: {len(todo)} of {n_all} runs to do, {args.jobs} at a time, in {args.runs}", flush=True)
    t0 = time.perf_counter()
    with ThreadPoolExecutor(args.jobs) as pool:
        futures = {pool.submit(train_one, args.runs, p, a, s, args.budget_scale): (p, a, s) for p, a, s in todo}
        for k, fut in enumerate(as_completed(futures), 1):
            name, wall, what = fut.result()
            elapsed = (time.perf_counter() - t0) / 60
            print(f"[{k}/{len(todo)}, {elapsed:.1f} min] {name}: {wall:.0f} s, {what}", flush=True)
            plant, algo, seed = futures[fut]
            if what.startswith("done"):
                ev = run_result(args, plant, algo, seed)
                assert ev is not None
                print(
                    f"  recorded {record_path(args.records, plant, algo, seed)}: {fmt_tests(ev['tests'])}", flush=True
                )
                if args.ship:
                    ship_best(args, [plant], [algo])


# ------------------------------------------------------------------------------------------- evaluation
def test_tasks(plant: str) -> dict[str, tuple[EnvConfig, int | None, list[int]]]:
    """The held-out test episodes of a plant: name -> (config, steps, seeds)."""
    if plant in SCENARIO_PLANTS:
        return {
            name: (
                EnvConfig(**TASK_KWARGS.get(name, {"scenario": name}), **SCENARIO_PLANTS[plant]),
                None,
                list(range(seed, seed + n)),
            )
            for name, (seed, n) in SUITES[plant][0].items()
        }
    seed, n = TASK_TESTS[plant]
    kw = TASK_PLANT_KWARGS.get(plant, {})
    return {
        name: (get_task(name).config.replace(**kw), get_task(name).steps, list(range(seed, seed + n)))
        for name in TASK_PLANTS[plant]
    }


def measure(plant: str, policy: Any) -> dict[str, dict[str, list[float]]]:
    """Per test task, per episode: the task's metric (``zeta_eq`` of a decay, the steady RMS sway of a wind task; the
    RMS mid-rope sway of a scenario plant), the mean damping (N s/m)."""
    out: dict[str, dict[str, list[float]]] = {}
    for name, (config, steps, seeds) in test_tasks(plant).items():
        if plant in SCENARIO_PLANTS:
            r = rollout(policy, config, seeds, steps, ("sway_mid", "damping"))
            value = r.rms()
            damping = np.nanmean(r.traces["damping"], axis=0)
        else:
            sc = score_task(get_task(name), policy, seeds, config)
            value, damping = sc.values, sc.mean_damping
        out[name] = {"value": [float(v) for v in value], "damping": [float(d) for d in damping]}
    return out


def evaluate_run(path: Path, plant: str) -> dict[str, Any]:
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
        "tests": measure(plant, agent), "validation": curve,
    }  # fmt: skip
    cache.write_text(json.dumps(result))
    return result


def reference_policies(plant: str, config: EnvConfig, c_passive: float) -> dict[str, Callable[[], Any]]:
    """The references of a plant by row name, each as a function that builds it (a cached row builds nothing):
    the classical laws, the best passive damper and, on a task, the agents shipped before this study, trained
    on the paper plant (one run each)."""
    ref = lambda name, **kw: lambda: make_reference(name, config, **kw)  # noqa: E731
    refs: dict[str, Callable[[], Any]] = {"zero": ref("zero"), "control_1_t": ref("lyapunov")}
    if plant not in TASK_PLANTS or plant.startswith("wind"):
        refs["control_2_t"] = ref("reconstruction")
    if plant in TASK_PLANTS:
        refs["clipped LQR"] = ref("clipped_lqr")
        refs["negative stiffness"] = ref("negative_stiffness")
    refs[passive_name(c_passive)] = ref("constant", damping=c_passive)
    if plant in TASK_PLANTS:
        for algo in ("ppo", "sac"):
            path = ROOT / "agents" / algo / "RopeSway-PaperRandom-v0_1"
            if (path / "RopeSway-v0.zip").exists():
                refs[f"shipped {LABEL[algo]} (paper plant, 1 run)"] = partial(load_agent, path)
    return refs


#: Plants whose references are another's: ``wind_estimate``'s episodes are ``wind``'s, the observation with the
#: estimates in front changing no trajectory (``tests/test_estimate.py``), and the shipped agents among the
#: references read the observation without them.
SAME_REFERENCES = {"wind_estimate": "wind", "wind_clone_long": "wind", **{p: "decay_1m" for p in DECAY_PLANTS[1:]}}


def passive_name(c: float) -> str:
    return f"best passive ({c / 1e3:.3g} kN s/m)"


def evaluate_references(records: Path, plant: str) -> dict[str, Any]:
    """The references on the same test episodes, and the validation returns of ``zero`` and of the best passive
    damper (the sample-efficiency curves' 0 and 1); kept in ``<records>/<plant>/references.json``."""
    if plant in SAME_REFERENCES:  # the same episodes: what the agents see besides changes no reference's trajectory
        return evaluate_references(records, SAME_REFERENCES[plant])
    cache = records / plant / "references.json"
    old = json.loads(cache.read_text()) if cache.exists() else None
    if old is not None and old.get("version") != EVAL_VERSION:
        old = None
    val_config, val_steps = config_and_steps(train_env_kwargs(plant))  # train.py's validation episodes
    val_seeds = list(range(VALIDATION[0], VALIDATION[0] + VALIDATION[1]))

    def val_return(policy: Any) -> float:
        return float(rollout(policy, val_config, val_seeds, val_steps).total("reward").mean())

    if plant in SCENARIO_PLANTS:  # best constants on the validation set: by RMS sway (the benchmark's rule), by return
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
    policies = reference_policies(plant, val_config, c_best)
    if old is not None and set(policies) <= set(old["tests"]):
        return dict(old)
    tests = dict(old["tests"]) if old else {}  # a cache from before a policy was added keeps the others
    for name, build in policies.items():
        if name in tests:
            continue
        t0 = time.perf_counter()
        tests[name] = measure(plant, build())
        print(f"  reference {name} on {plant}: {time.perf_counter() - t0:.0f} s", flush=True)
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


# ------------------------------------------------------------------------------------------- statistics
#: Bootstrap replications of the rliable intervals (stratified over runs), from a seeded generator (``--reps``).
REPS = 2000


def mean_of(tests: dict[str, dict[str, list[float]]], key: str = "value") -> np.ndarray:
    """Per test task, the mean over its episodes."""
    return np.array([np.mean(v[key]) for v in tests.values()])


def lower_is_better(plant: str) -> bool:
    """A plant scored by sway (lower better), not by ``zeta_eq`` (higher better)."""
    return plant not in TASK_PLANTS or get_task(TASK_PLANTS[plant][0]).metric != "zeta_eq"


def strongest(plant: str) -> str:
    """The classical reference a plant's runs are compared with in the report's P(improvement) column, the
    strongest on its tests: negative stiffness on the converged rope's tasks (decay: ``benchmark_converged.md``;
    wind: 36% below the best passive damper, this study's references), control_2_t on the paper plant."""
    return "negative stiffness" if plant in TASK_PLANTS else "control_2_t"


def normalise(plant: str, refs: dict[str, Any], values: np.ndarray) -> np.ndarray:
    """Per test task: 0 = no damping (``zero``), the best passive damper's difference from it the unit, and higher
    always better (``zeta_eq`` up, RMS sway down): the best passive damper scores 1 where it helps, and -1 on a task
    where it is worse than no damping (``disturbed_ood``, ``building_heldout``), so that a policy better than none
    never scores below 0 there."""
    z, p = mean_of(refs["tests"]["zero"]), mean_of(refs["tests"][refs["passive"]])
    better = -1.0 if lower_is_better(plant) else 1.0  # RMS sway: lower is better; zeta_eq: higher
    return better * (values - z) / np.abs(p - z)


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """``rliable.metrics.probability_of_improvement`` (``P(X > Y)`` per task, ties counted one half: the
    Mann-Whitney U statistic over ``n_x n_y``, averaged over tasks) by one array comparison instead of a scipy
    test per task: the bootstrap calls it ``reps`` times per pair (``tests/test_learned_study.py`` checks they
    agree)."""
    gt = (x[:, None, :] > y[None, :, :]).mean(axis=(0, 1))
    eq = (x[:, None, :] == y[None, :, :]).mean(axis=(0, 1))
    return float(np.mean(gt + 0.5 * eq))


def iqm_per_column(x: np.ndarray) -> np.ndarray:
    """The IQM over runs of each entry of the last axis (a task, or a validation point)."""
    return np.array([rm.aggregate_iqm(x[..., j]) for j in range(x.shape[-1])])


def interval(score_dict: dict[str, Any], func: Any) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """rliable's stratified-bootstrap point estimates and 95% percentile intervals, seeded.

    rliable 1.2 draws its resampling indices from numpy's global generator (``np.random.choice`` in
    ``StratifiedBootstrap.update_indices``) whatever ``random_state`` says, so the global state is seeded here for
    the call and put back after it."""
    state = np.random.get_state()  # noqa: NPY002  (the legacy global generator is the one rliable draws from)
    np.random.seed(0)  # noqa: NPY002
    try:
        with warnings.catch_warnings():  # arch's notice that random_state will give way to a Generator
            warnings.simplefilter("ignore", FutureWarning)
            return rly.get_interval_estimates(score_dict, func, reps=REPS, random_state=np.random.RandomState(0))
    finally:
        np.random.set_state(state)  # noqa: NPY002


def collect(args: argparse.Namespace, plant: str) -> dict[str, list[dict[str, Any]]]:
    """Every finished run of a plant, evaluated or from its record: algorithm -> runs (seed order)."""
    out: dict[str, list[dict[str, Any]]] = {}
    for algo in (a for a in args.algos if has_budget(plant, a)):
        for seed in args.seeds:
            t0 = time.perf_counter()
            ev = run_result(args, plant, algo, seed)
            if ev is None:
                continue
            out.setdefault(algo, []).append(ev)
            print(f"  {plant}/{algo}/s{seed}: {fmt_tests(ev['tests'])} ({time.perf_counter() - t0:.0f} s)", flush=True)
    return out


def fmt_tests(tests: dict[str, dict[str, list[float]]]) -> str:
    return ", ".join(
        f"{k} {np.mean(v['value']):.4g} at {np.mean(v['damping']) / 1e3:.0f} kN s/m" for k, v in tests.items()
    )


def analyse(plant: str, refs: dict[str, Any], runs: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    """The study's statistics of one plant (everything the report and the figures show)."""
    names = list(test_tasks(plant))
    raw = {a: np.array([mean_of(r["tests"]) for r in rs]) for a, rs in runs.items()}  # (runs, tasks)
    damping = {a: np.array([mean_of(r["tests"], "damping") for r in rs]) for a, rs in runs.items()}
    scores = {a: normalise(plant, refs, v) for a, v in raw.items()}
    ref_raw = {k: mean_of(v) for k, v in refs["tests"].items()}
    ref_scores = {k: normalise(plant, refs, v)[None, :] for k, v in ref_raw.items()}
    out: dict[str, Any] = {"tasks": names, "references": {}, "algorithms": {}}
    for k in refs["tests"]:
        out["references"][k] = {
            "value": ref_raw[k].tolist(), "score": ref_scores[k][0].tolist(),
            "damping": mean_of(refs["tests"][k], "damping").tolist(),
        }  # fmt: skip
    if not scores:
        return out
    agg = lambda x: np.array([rm.aggregate_iqm(x), rm.aggregate_mean(x), rm.aggregate_median(x)])  # noqa: E731
    pts, cis = interval(scores, agg)
    raw_pts, raw_cis = interval(raw, iqm_per_column)
    dmp_pts, dmp_cis = interval(damping, iqm_per_column)
    pairs = {f"{a}|{k}": (scores[a], ref_scores[k]) for a in scores for k in ref_scores if k != "zero"}
    pairs |= {f"{a}|{b}": (scores[a], scores[b]) for a in scores for b in scores if a != b}
    poi, poi_ci = interval(pairs, probability_of_improvement)
    for a in scores:
        stats = ("iqm", "mean", "median")
        out["algorithms"][a] = {
            "runs": len(runs[a]), "seeds": [r["seed"] for r in runs[a]],
            "score": {m: [float(pts[a][j]), *map(float, cis[a][:, j])] for j, m in enumerate(stats)},
            "value_iqm": [[float(raw_pts[a][j]), *map(float, raw_cis[a][:, j])] for j in range(len(names))],
            "damping_iqm": [[float(dmp_pts[a][j]), *map(float, dmp_cis[a][:, j])] for j in range(len(names))],
            "per_run": raw[a].tolist(), "per_run_score": scores[a].tolist(), "per_run_damping": damping[a].tolist(),
            "train_wall_s": [r["train_wall_s"] for r in runs[a]],
            "improvement": {
                k.split("|")[1]: [float(np.ravel(poi[k])[0]), *map(float, np.ravel(poi_ci[k]))]
                for k in poi
                if k.startswith(a + "|")
            },
        }  # fmt: skip
    # Sample efficiency: validation returns normalised (0 = zero, +-1 = best passive on the same validation set).
    v0, v1 = refs["validation"]["zero"], refs["validation"]["best passive"]
    curves = {}
    for a, rs in runs.items():
        n = min(len(r["validation"]["returns"]) for r in rs)
        t = rs[0]["validation"]["timesteps"][:n]
        c = np.array([(np.array(r["validation"]["returns"][:n]) - v0) / abs(v1 - v0) for r in rs])[:, None, :]
        p_, ci_ = interval({a: c}, iqm_per_column)
        curves[a] = {"timesteps": t, "iqm": p_[a].tolist(), "low": ci_[a][0].tolist(), "high": ci_[a][1].tolist()}
    out["curves"] = curves
    taus = np.linspace(-0.5, max(3.0, 1.1 * max(float(v.max()) for v in scores.values())), 121)
    # Performance profiles: the fraction of runs (all tasks pooled) scoring above tau, as rliable's score
    # distributions, with the same seeded stratified bootstrap.
    prof, prof_ci = interval(scores, lambda x: np.array([np.mean(x > tau) for tau in taus]))
    out["profiles"] = {"taus": taus.tolist()}
    out["profiles"] |= {a: [prof[a].tolist(), prof_ci[a][0].tolist(), prof_ci[a][1].tolist()] for a in prof}
    return out


# ------------------------------------------------------------------------------------------- report
LABEL = {"ppo": "PPO", "sac": "SAC", "tqc": "TQC", "recurrentppo": "RecurrentPPO", "a2c": "A2C", "td3": "TD3"}
METRIC = {p: ("zeta_eq", "{:.5f}") for p in DECAY_PLANTS}
METRIC |= {
    p: ("RMS mid-rope sway over the last third (m)", "{:.3f}") for p in ("wind", "wind_estimate", "wind_clone_long")
}
METRIC |= {p: ("RMS mid-rope sway (m)", "{:.3f}") for p in SCENARIO_PLANTS}


def ci(v: list[float], f: str = "{:.2f}") -> str:
    return f"{f.format(v[0])} [{f.format(v[1])}, {f.format(v[2])}]"


def targets(plant: str, a: dict[str, Any], refs: dict[str, Any]) -> list[str]:
    """The issue's targets, checked on this study's numbers."""
    lines = []
    algos = a["algorithms"]
    if not algos:
        return ["- no finished runs yet"]
    best = max(algos, key=lambda k: algos[k]["score"]["iqm"][0])
    b = algos[best]
    if plant in DECAY_PLANTS:
        zp = a["references"][refs["passive"]]["value"][0]
        ns = a["references"]["negative stiffness"]
        z, zl, zh = b["value_iqm"][0]
        u = b["damping_iqm"][0][0]
        lines.append(
            f"- best algorithm by IQM: {LABEL[best]}, zeta_eq {z:.5f} [{zl:.5f}, {zh:.5f}] = {z / zp:.2f}x the "
            f"best passive damper ({zp:.5f}); target 3x: {'met' if zl > 3 * zp else 'missed'} "
            f"(interval's lower end {zl / zp:.2f}x)"
        )
        lines.append(
            f"- against the best classical reference, clipped negative stiffness ({ns['value'][0]:.5f} at "
            f"{ns['damping'][0] / 1e3:.0f} kN s/m): {z / ns['value'][0]:.2f}x; target 1.2x intervals apart: "
            f"{'met' if zl > 1.2 * ns['value'][0] else 'missed'}; the agent's mean damping {u / 1e3:.0f} kN s/m "
            f"({'no more' if u <= ns['damping'][0] else 'more'} than the reference's)"
        )
    elif plant.startswith("wind"):  # issue 30: at least as far below the best passive damper as the best law; 40%
        for j, task in enumerate(a["tasks"]):
            p_rms = a["references"][refs["passive"]]["value"][j]
            ref_rms = {k: v["value"][j] for k, v in a["references"].items() if k != "zero"}
            r_best = min(ref_rms, key=lambda k: ref_rms[k])
            r_u = a["references"][r_best]["damping"][j]
            lines.append(
                f"- {task}: the best reference is {r_best}, {ref_rms[r_best]:.3f} m at {r_u / 1e3:.0f} kN s/m, "
                f"{100 * (1 - ref_rms[r_best] / p_rms):.0f}% below the best passive damper ({p_rms:.3f} m)"
            )
            for name, algo in algos.items():
                m, lo, hi = algo["value_iqm"][j]
                u = algo["damping_iqm"][j][0]
                lines.append(
                    f"  - {LABEL[name]}: IQM {m:.3f} m [{lo:.3f}, {hi:.3f}] at {u / 1e3:.0f} kN s/m, "
                    f"{abs(100 * (1 - m / p_rms)):.0f}% {'below' if m <= p_rms else 'above'} the best passive "
                    f"damper; target the best reference's {100 * (1 - ref_rms[r_best] / p_rms):.0f}% below: "
                    f"{'met' if m <= ref_rms[r_best] else 'missed'} (IQM); stretch 40% below, intervals apart: "
                    f"{'met' if hi < 0.6 * p_rms else 'missed'}; {100 * (m / ref_rms[r_best] - 1):+.1f}% against "
                    f"{r_best}"
                )
    else:
        test = SUITES[plant][1]
        j = a["tasks"].index(test)
        ref_rms = {k: v["value"][j] for k, v in a["references"].items() if k != "zero"}
        r_best = min(ref_rms, key=lambda k: ref_rms[k])
        r_u = a["references"][r_best]["damping"][j]
        for name, algo in algos.items():
            m, lo, hi = algo["value_iqm"][j]
            u = algo["damping_iqm"][j][0]
            red = 1 - m / ref_rms[r_best]
            lines.append(
                f"- {LABEL[name]} on held-out {test}: IQM RMS sway {m:.3f} m [{lo:.3f}, {hi:.3f}], "
                f"{100 * red:.0f}% below the best reference ({r_best}, {ref_rms[r_best]:.3f} m at "
                f"{r_u / 1e3:.0f} kN s/m) at {u / 1e3:.0f} kN s/m; target 20% at no more damping, intervals "
                f"apart: {'met' if hi < 0.8 * ref_rms[r_best] and u <= r_u else 'missed'}"
            )
    return lines


def report(args: argparse.Namespace, results: dict[str, Any]) -> str:
    lines = [
        "# Learned agents against the classical references",
        "",
        f"`python baselines/learned_study.py` ({results['machine']}, git {results['git']}). Every learned row is "
        f"over training runs (seeds {args.seeds}); each run is its best model by validation return, scored on "
        "held-out episodes. Normalised score per test task: 0 = no damping, the best passive damper's difference "
        "from it the unit, higher better (the best passive damper scores 1 where it helps and -1 where it is worse "
        "than no damping), averaged over the tasks. IQM and mean with "
        f"stratified bootstrap 95% intervals over runs (rliable, {REPS} replications); P(improvement) = P(a run "
        "of the row beats the column), with its interval. References: the mean over the same test episodes.",
        "",
        "| plant | algorithm | env steps | overrides of the yml | train wall time per run (s, mean) |",
        "|---|---|---|---|---|",
    ]
    for plant, r in results["plants"].items():
        for algo in (a for a in ALGOS if has_budget(plant, a)):  # every plant's runs, not only this call's
            steps, hp = BUDGETS[plant][algo]
            walls = r["algorithms"].get(algo, {}).get("train_wall_s", [])
            lines.append(
                f"| {plant} | {LABEL[algo]} | {round(steps * args.budget_scale):,} | "
                f"{json.dumps(hp) if hp else '-'} | {np.mean(walls):.0f} |"
                if walls
                else f"| {plant} | {LABEL[algo]} | {round(steps * args.budget_scale):,} | "
                f"{json.dumps(hp) if hp else '-'} | not finished |"
            )
    for plant, r in results["plants"].items():
        refs = results["references"][plant]
        metric, f = METRIC[plant]
        tasks = r["tasks"]
        lines += ["", f"## {plant}", ""]
        if "carried_from" in r:
            lines += [
                f"Carried over from the report of git {r['carried_from']}: these runs predate the committed records "
                "(`learned_study_runs/`) and their directories are not on the machine that wrote this report.",
                "",
            ]
        lines.append("Targets:")
        lines += targets(plant, r, refs)
        lines += ["", f"Metric per test task: {metric}; mean damping in kN s/m.", ""]
        head = "| policy | runs | score IQM | score mean | " + " | ".join(f"{t}: IQM" for t in tasks)
        head += f" | mean U (IQM) | P(> best passive) | P(> {strongest(plant)}) |"
        lines += [head, "|" + "---|" * (head.count("|") - 1)]
        for algo, s in r["algorithms"].items():
            vals = " | ".join(ci(v, f) for v in s["value_iqm"])
            u = ", ".join(f"{v[0] / 1e3:.0f}" for v in s["damping_iqm"])
            imp = s["improvement"]
            lines.append(
                f"| {LABEL[algo]} | {s['runs']} | {ci(s['score']['iqm'])} | {ci(s['score']['mean'])} | {vals} | "
                f"{u} | {ci(imp[refs['passive']])} | {ci(imp[strongest(plant)])} |"
            )
        for name, s in r["references"].items():
            vals = " | ".join(f.format(v) for v in s["value"])
            u = ", ".join(f"{v / 1e3:.0f}" for v in s["damping"])
            lines.append(f"| {name} | - | {np.mean(s['score']):.2f} | | {vals} | {u} | | |")
        lines += ["", "Per run (seed: " + metric + " per test task, mean U kN s/m):", ""]
        for algo, s in r["algorithms"].items():
            cells = [
                f"s{seed}: " + "/".join(f.format(v) for v in vals) + f" at {np.mean(d) / 1e3:.0f}"
                for seed, vals, d in zip(s["seeds"], s["per_run"], s["per_run_damping"], strict=True)
            ]
            lines.append(f"- {LABEL[algo]}: " + "; ".join(cells))
        if len(r["algorithms"]) > 1:
            lines += ["", "P(row beats column) between algorithms:", ""]
            names = list(r["algorithms"])
            lines += ["| | " + " | ".join(LABEL[b] for b in names) + " |", "|" + "---|" * (len(names) + 1)]
            for x in names:
                imp = r["algorithms"][x]["improvement"]
                lines.append(f"| {LABEL[x]} | " + " | ".join("-" if x == y else ci(imp[y]) for y in names) + " |")
        lines += ["", f"![{plant}](learned_study_{plant}.png)"]
    return "\n".join(lines) + "\n"


def plot(plant: str, r: dict[str, Any], refs: dict[str, Any], file: Path) -> None:
    from ropesway_gym.experiments.figures import legend_under, pyplot

    plt = pyplot()
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.8))
    algos = list(r["algorithms"])
    colors = {a: f"C{k}" for k, a in enumerate(ALGOS)}
    ref_style = {
        "zero": ("k", ":"),
        refs["passive"]: ("k", "--"),
        "control_1_t": ("C5", "--"),
        "control_2_t": ("C6", "--"),
        "clipped LQR": ("C7", "-."),
        "negative stiffness": ("C8", "-."),
    }
    others = iter([("grey", "--"), ("grey", ":"), ("C9", "--"), ("C9", ":")] * 4)  # the other references, each its own
    ref_style |= {name: next(others) for name in r["references"] if name not in ref_style}
    # (a) IQM and mean of the normalised score.
    for k, a in enumerate(algos):
        for j, m in enumerate(("iqm", "mean")):
            v = r["algorithms"][a]["score"][m]
            y = k + (0.15 if j == 0 else -0.15)
            ax[0].errorbar(
                v[0],
                y,
                xerr=[[v[0] - v[1]], [v[2] - v[0]]],
                fmt="o" if j == 0 else "s",
                color=colors[a],
                mfc=colors[a] if j == 0 else "white",
                capsize=4,
                label="IQM" if k == 0 and j == 0 else ("mean" if k == 0 else None),
            )
    # The score axis spans the runs' intervals and every reference scoring above -2 (the strongest ones, however far
    # above the runs, stay in view); a reference far below (control_2_t at -20 on car trips, many times worse than
    # no damping) is named in the legend with its score instead of squeezing the runs into a sliver.
    ends = [v for a in algos for m in ("iqm", "mean") for v in r["algorithms"][a]["score"][m][1:]]
    ends += [v for v in (float(np.mean(s["score"])) for s in r["references"].values()) if v >= -2.0]
    x_lo, x_hi = min(-0.5, *ends), max(1.5, *ends)
    pad = 0.08 * (x_hi - x_lo)
    x_lo, x_hi = x_lo - pad, x_hi + pad
    for name, s in r["references"].items():
        c, ls = ref_style[name]
        v = float(np.mean(s["score"]))
        if x_lo <= v <= x_hi:
            ax[0].axvline(v, color=c, ls=ls, lw=1.2, label=name)
        else:
            ax[0].plot([], [], color=c, ls=ls, lw=1.2, label=f"{name}: {v:.1f}, off the axis")
    ax[0].set_xlim(x_lo, x_hi)
    ax[0].set_yticks(range(len(algos)), [f"{LABEL[a]} ({r['algorithms'][a]['runs']} runs)" for a in algos])
    ax[0].set_xlabel("normalised score (0 = no damping, 1 = best passive where it helps)")
    ax[0].set_title("IQM (filled) and mean (open), 95% bootstrap CI")
    legend_under(ax[0], ncol=2)
    # (b) performance profile.
    taus = np.array(r["profiles"]["taus"])
    for a in algos:
        p, lo, hi = (np.array(x) for x in r["profiles"][a])
        ax[1].plot(taus, p, color=colors[a], lw=2, label=LABEL[a])
        ax[1].fill_between(taus, lo, hi, color=colors[a], alpha=0.15)
    for name, s in r["references"].items():
        if name != "zero" and x_lo <= np.mean(s["score"]) <= x_hi:
            c, ls = ref_style[name]
            ax[1].axvline(np.mean(s["score"]), color=c, ls=ls, lw=1.2)
    ax[1].set_xlim(min(x_lo, taus[0]), max(x_hi, taus[-1]))
    ax[1].set_xlabel("normalised score tau")
    ax[1].set_ylabel("fraction of runs with score > tau")
    ax[1].set_title("performance profile (vertical lines: references)")
    legend_under(ax[1], ncol=2)
    # (c) sample efficiency.
    for a in algos:
        c = r["curves"][a]
        ax[2].plot(c["timesteps"], c["iqm"], "o-", ms=3, color=colors[a], lw=2, label=f"{LABEL[a]} IQM")
        ax[2].fill_between(c["timesteps"], c["low"], c["high"], color=colors[a], alpha=0.15)
    ax[2].axhline(1, color="k", ls="--", lw=1.2, label="best passive damper")
    ax[2].axhline(0, color="k", ls=":", lw=1.2, label="no damping")
    ax[2].set_xscale("log")
    ax[2].set_xlabel("env steps")
    ax[2].set_ylabel("normalised validation return")
    ax[2].set_title("sample efficiency (IQM over runs, 95% CI)")
    legend_under(ax[2], ncol=2)
    fig.suptitle(f"Learned agents, {plant} ({TITLE[plant]})")
    fig.tight_layout()
    fig.savefig(file)
    plt.close(fig)


#: What each plant's figure says it is.
TITLE = {
    "decay_1m": "converged rope, c_p = 0, damper 1 m above the car",
    "decay_estimate": "as decay_1m, the agents observing the observer laws' Kalman estimates too",
    "decay_residual": "as decay_estimate, the action a residual on clipped negative stiffness",
    "decay_long": "as decay_estimate, on 600-s training episodes",
    "decay_residual_long": "as decay_residual, on 600-s training episodes",
    "decay_residual_gamma": "as decay_residual_long, discount 0.999",
    "decay_clone": "as decay_estimate, PPO from the clone of negative stiffness, actor held first",
    "decay_clone_episode": "as decay_clone, advantages over whole 200-s episodes",
    "decay_clone_amplitude": "as decay_clone, the estimates scaled by the first mode's amplitude",
    "decay_clone_long": "as decay_clone, whole 600-s episodes, discount 0.9999",
    "paper": "2-mode paper plant, held-out scenarios",
    "building": "2-mode paper plant, building families",
    "building_converged": "converged plant, building families",
    "building_variants": "2-mode paper plant, building families, 16 ropes: other floors, rope damping, car mass",
    "car_trip": "2-mode paper plant, the car travelling through resonance",
    "wind": "converged rope, c_p = 0 and 0.002, 1200 s of wind sway of a building tuned to the rope",
    "wind_estimate": "as wind, the agents observing the observer laws' Kalman estimates too",
    "wind_clone_long": "as wind_estimate, PPO from the clone of negative stiffness, whole 300-s episodes, "
    "discount 0.9999",
}


def report_all(args: argparse.Namespace) -> dict[str, Any]:
    results: dict[str, Any] = {
        "machine": machine(),
        "git": git_rev(),
        "budgets": BUDGETS,
        "plants": {},
        "references": {},
    }
    args.out.mkdir(parents=True, exist_ok=True)
    previous_file = args.out / "learned_study.json"
    previous = json.loads(previous_file.read_text()) if previous_file.exists() else {}
    for plant in args.plants:
        print(f"evaluating {plant}", flush=True)
        runs = collect(args, plant)
        old = previous.get("plants", {}).get(plant, {})
        if not runs and old.get("algorithms"):
            # Runs from before the records, whose directories are not on this machine: the last report's numbers.
            origin = old.get("carried_from", old.get("git", previous.get("git")))
            results["plants"][plant] = old | {"carried_from": origin}
            results["references"][plant] = previous["references"][plant]
            print(f"  no run of {plant} here: its analysis carried over from git {origin}", flush=True)
            continue
        if not runs:
            print(f"  no finished run of {plant}: left out of the report", flush=True)
            continue
        refs = evaluate_references(args.records, plant)
        results["references"][plant] = refs
        results["plants"][plant] = analyse(plant, refs, runs) | {"git": results["git"]}
        for line in targets(plant, results["plants"][plant], refs):
            print(line, flush=True)
    for plant in previous.get("plants", {}):  # plants this call leaves out (``--plants``) keep the last report's
        if plant not in args.plants and plant in PLANTS:
            results["plants"][plant] = previous["plants"][plant]
            results["references"][plant] = previous["references"][plant]
    order = [p for p in PLANTS if p in results["plants"]]
    results["plants"] = {p: results["plants"][p] for p in order}
    results["references"] = {p: results["references"][p] for p in order}
    for plant in order:  # every plant's figure from its analysis, the carried and kept ones too
        plot(plant, results["plants"][plant], results["references"][plant], args.out / f"learned_study_{plant}.png")
    (args.out / "learned_study.json").write_text(json.dumps(results, indent=1))
    (args.out / "learned_study.md").write_text(report(args, results))
    print(f"wrote {args.out / 'learned_study.md'}", flush=True)
    return results


# ------------------------------------------------------------------------------------------- shipping
#: Where the best run of each plant is shipped: ``agents/<zoo's algo name>/<this>`` (``ppo_lstm`` for RecurrentPPO).
SHIP_AS = {plant: FAMILIES[family].gym_id + "_1" for plant, family in PLANT_FAMILY.items()}
#: (A folder is named by a registered env, the task's for a task plant (``agents/ship.py`` refuses others): the
#: plants that train on one task's env with other observations are told apart by the folder's number.)


def shipped_seed(dest: Path) -> int | None:
    """The training seed of the agent shipped in ``dest`` (its ``train_config.yml``), or None."""
    f = dest / "train_config.yml"
    if not f.exists():
        return None
    seeds = [line.split(":", 1)[1] for line in f.read_text().splitlines() if line.startswith("seed:")]
    return int(seeds[0]) if seeds else None


def retrain(args: argparse.Namespace, plant: str, algo: str, seed: int) -> None:
    """Train a run whose record is all that is left (``--retrain``), then compare its held-out scores with the
    record's: on the machine that trained it the same seed gives the same run, unless the run was resumed (a resumed
    run's envs draw new random streams) or trained on another machine. The record is left as it is until the next
    report, which evaluates the run trained here into it."""
    print(f"retrain: {plant}/{algo}/s{seed} (only its record is left), {budget(plant, algo, args.budget_scale)} steps",
          flush=True)  # fmt: skip
    name, wall, what = train_one(args.runs, plant, algo, seed, args.budget_scale)
    print(f"retrain: {name}: {wall:.0f} s, {what}", flush=True)
    if not what.startswith("done"):
        return
    ev = evaluate_run(run_dir(args.runs, plant, algo, seed), plant)
    rec = json.loads(record_path(args.records, plant, algo, seed).read_text())
    for task, t in ev["tests"].items():
        new, old = np.mean(t["value"]), np.mean(rec["tests"][task]["value"])
        print(f"retrain: {name} {task}: {new:.6g} (record {old:.6g}, {new / old - 1:+.2%})", flush=True)


def ship_best(args: argparse.Namespace, plants: list[str] | None = None, algos: list[str] | None = None) -> None:
    """Per plant and algorithm, the finished run with the best validation return (not the test score: the test
    episodes pick nothing), shipped by ``agents/ship.py`` to ``agents/<algo>/<SHIP_AS[plant]>``. Runs are compared
    by their records; the best must be trained here (its model is in ``--runs``) unless it is the one shipped, or
    ``--retrain`` trains it (:func:`retrain`)."""
    for plant in plants or args.plants:
        if plant in NOT_SHIPPED:
            print(f"ship: {plant}'s agents are not shipped (NOT_SHIPPED)", flush=True)
            continue
        for algo in algos or args.algos:
            best, best_return = None, -np.inf
            for seed in args.seeds:  # by the records; a run trained here without one is evaluated into one first
                ev = read_record(args.records, plant, algo, seed, args.budget_scale) or run_result(
                    args, plant, algo, seed
                )
                if ev is not None and max(ev["validation"]["returns"]) > best_return:
                    best, best_return = seed, max(ev["validation"]["returns"])
            if best is None:
                print(f"ship: no finished {plant}/{algo} run", flush=True)
                continue
            dest = ROOT / "agents" / zoo_name(algo) / SHIP_AS[plant]
            path = run_dir(args.runs, plant, algo, best)
            steps = budget(plant, algo, args.budget_scale)
            if steps_done(path) < steps:  # only its record is here
                if shipped_seed(dest) == best:
                    print(
                        f"ship: the best {plant}/{algo} run is s{best} ({best_return:.1f}), the one shipped", flush=True
                    )
                    continue
                if not args.retrain:
                    kept = f"{dest} kept" if dest.exists() else "nothing shipped"
                    print(
                        f"ship: the best {plant}/{algo} run is s{best} ({best_return:.1f}); its model is not in "
                        f"{args.runs}: {kept} (--retrain trains it again here)",
                        flush=True,
                    )
                    continue
                retrain(args, plant, algo, best)
                if steps_done(path) < steps:  # the training failed
                    continue
            print(f"ship: {path} (best validation return {best_return:.1f}) -> {dest}", flush=True)
            subprocess.run([sys.executable, str(ROOT / "agents" / "ship.py"), str(path), str(dest)], check=True)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--plants", nargs="+", default=list(PLANTS), choices=PLANTS)
    ap.add_argument("--algos", nargs="+", default=list(ALGOS), choices=ALGOS)
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "study")
    ap.add_argument("--records", type=Path, default=RECORDS, help="the runs' and references' evaluations (committed)")
    ap.add_argument("--budget-scale", type=float, default=1.0)
    ap.add_argument("--report-only", action="store_true", help="evaluate finished runs and write the report")
    ap.add_argument("--no-report", action="store_true", help="train only")
    ap.add_argument("--out", type=Path, default=ROOT / "baselines" / "results")
    ap.add_argument("--ship", action="store_true", help="ship the best run per plant and algorithm (agents/)")
    ap.add_argument("--retrain", action="store_true", help="with --ship: train a best run that is only a record")
    ap.add_argument("--reps", type=int, default=REPS, help="bootstrap replications of the intervals")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        ap.error(f"--jobs={args.jobs} is not allowed: --jobs must be >= 1")
    if not args.budget_scale > 0:
        ap.error(f"--budget-scale={args.budget_scale} is not allowed: --budget-scale must be > 0")
    return args


def main(argv: list[str] | None = None) -> None:
    global REPS
    args = parse_args(argv)
    REPS = args.reps
    torch.set_num_threads(1)  # small networks, batches of 10-20 episodes: more threads only spin on 2 cores
    if not args.report_only:
        train_all(args)
    if not args.no_report:
        report_all(args)
    if args.ship:
        ship_best(args)


if __name__ == "__main__":
    main()
