#!/usr/bin/env python
"""Benchmark every policy on RopeSway-v0: passive baselines, the paper's Lyapunov controllers, learned agents.

Policies: ``ZeroPolicy``, the best constant damper (a sweep of constant coefficients on the validation set picks
it), ``LyapunovPolicy`` (control_1_t), ``LyapunovReconstructionPolicy`` (control_2_t), the shipped PPO and SAC
agents in ``agents/`` and any ``--agent NAME=PATH`` (a run folder of ``train.py`` or in rl-baselines3-zoo's layout,
or ``algo:model.zip``).
All run on the environment the agents were trained on (same noise, filter, delay, sampling, action mapping);
only the scenario changes. Writes ``benchmark.md``, ``benchmark.json`` and figures to ``--out``.

    python baselines/benchmark.py              # full suite, 20 episodes per scenario
    python baselines/benchmark.py --quick      # smoke run: 2 episodes of 100 decisions per scenario

Every ``--agent`` is checked (and loaded once) before any episode runs. A progress bar (stderr; ``--no-progress``
turns it off) and a line per finished batch of episodes (stdout) show how it goes.
"""

from __future__ import annotations

import argparse
import itertools
import json
import multiprocessing as mp
import os
import sys
import textwrap
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, cast

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # numpy's small products: no BLAS threads
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from tqdm import tqdm

import ropesway_gym  # noqa: F401  (registers RopeSway-v0)
from ropesway_gym._checks import writable_dir
from ropesway_gym.config import EnvConfig, PlantKind
from ropesway_gym.control.policies import make_reference
from ropesway_gym.evaluation.episodes import rollout
from ropesway_gym.evaluation.stats import mean_interval
from ropesway_gym.experiments.figures import apply_style, legend_below
from ropesway_gym.experiments.stamp import git_commit as git_rev
from ropesway_gym.experiments.stamp import machine

apply_style()

ROOT = Path(__file__).resolve().parents[1]
ENV_ID = "RopeSway-v0"
#: Scenario suite: name -> (description, first seed). Seeds >= 1_000_000 are used by nothing else: training
#: envs start from seeds 0..n_envs-1 and the validation set (train.py, constant-damper sweep) from 10_000.
SUITE: dict[str, tuple[str, int]] = {
    "free_vibration": ("paper test 1 (20 sensor-noise seeds)", 1_000_000),
    "resonant": ("paper test 2 (20 sensor-noise seeds)", 1_100_000),
    "free_random": ("held-out seeds: random initial sway, no disturbance", 1_200_000),
    "disturbed_random": ("held-out seeds: random sway and disturbance in the training range", 1_300_000),
    "disturbed_ood": ("disturbances outside the training range (amplitude and frequency)", 1_400_000),
}
HELD_OUT = ("free_random", "disturbed_random", "disturbed_ood")
VALIDATION = ("random", 10_000)
#: Shipped agents (``agents/README.md``), trained on the paper plant; and a PPO trained on the converged plant.
PAPER_RANDOM = "RopeSway-PaperRandom-v0_1"  # the paper plant's training family (ropesway_gym.evaluation.tasks.FAMILIES)
SHIPPED = {"PPO": ROOT / "agents" / "ppo" / PAPER_RANDOM, "SAC": ROOT / "agents" / "sac" / PAPER_RANDOM}
SHIPPED_CONVERGED = ROOT / "agents" / "ppo" / "RopeSway-ConvergedRandom-v0_1"
SHIPPED_CONVERGED_NAME = "PPO (trained on converged)"
#: Constant coefficients swept (N s/m): 0.1 decade steps from 1 kN s/m to c_max.
SWEEP = tuple(float(c) for c in np.round(10.0 ** np.arange(3.0, 6.01, 0.25), 1))
METRICS = {
    "rms_sway": ("RMS sway (m)", "root mean square of the true mid-rope sway over the episode"),
    "peak_sway": ("peak sway (m)", "largest |mid-rope sway|"),
    "steady_sway": ("steady sway (m)", "largest |mid-rope sway| over the last quarter of the episode"),
    "mean_energy": ("mean energy (J)", "rope mechanical energy, mean over the episode"),
    "mean_damping": ("mean U (kN s/m)", "applied damping coefficient, mean"),
    "peak_damping": ("peak U (kN s/m)", "applied damping coefficient, largest"),
    "damper_energy": ("damper work (kJ)", "energy dissipated in the damper, int U v_d^2 dt"),
    "return": ("return", "sum of rewards"),
}
SCALE = {"mean_damping": 1e-3, "peak_damping": 1e-3, "damper_energy": 1e-3}
#: A policy of a task: ``("agent", {"path": PATH})``, or a name of ``REFERENCES`` and its keyword arguments.
Spec = tuple[str, dict[str, Any]]


#: The reference policies every run includes, by the names of its rows: a name of
#: ``ropesway_gym.control.policies.REFERENCES`` and its keyword arguments.
BUILT_IN: dict[str, Spec] = {
    "zero": ("zero", {}),
    "lyapunov (control_1_t)": ("lyapunov", {}),
    "lyapunov reconstruction (control_2_t)": ("reconstruction", {}),
}


# ----------------------------------------------------------------------------- running episodes
def load_learned(path: str, config: EnvConfig) -> Any:
    """A learned agent from a run folder (``train.py``'s or in zoo's layout) or ``algo:model.zip``, checked to take
    the observations of the env of ``config``."""
    from ropesway_gym.rl.agents import load_agent

    algo, sep, rest = path.partition(":")
    if sep and rest.endswith(".zip"):
        return load_agent(rest, algo=algo, config=config)
    return load_agent(path, config=config)


def is_shipped(path: Path) -> bool:
    """Whether an agent folder of ``agents/`` holds its model."""
    from ropesway_gym.rl.agents import run_files

    try:
        return run_files(path).model.is_file()
    except ValueError:  # no such folder
        return False


def run_episodes(spec: Spec, scenario: str, seed: int, n: int, steps: int, plant: str = "paper") -> dict[str, Any]:
    """``n`` episodes of ``scenario`` on ``plant`` from seeds ``seed .. seed + n - 1``, in one batch of envs.
    ``spec``: ``("agent", {"path": ...})`` or a reference policy's name and keyword arguments."""
    config = EnvConfig(scenario=scenario, plant=cast(PlantKind, plant))
    kind, kwargs = spec
    policy = load_learned(kwargs["path"], config) if kind == "agent" else make_reference(kind, config, **kwargs)
    keys = {"sway": "sway_mid", "damping": "damping", "energy": "energy", "v_d": "damper_velocity"}
    r = rollout(policy, config, range(seed, seed + n), steps, tuple(keys.values()))
    rec = {name: r.traces[key] for name, key in keys.items()} | {"reward": r.traces["reward"]}  # NaN after the end
    alive_t, T = r.alive, steps
    # Damper work: U v_d^2 by the trapezoidal rule over decisions (U is the applied damping at decision end).
    p = rec["damping"] * rec["v_d"] ** 2
    p_prev = np.vstack([(rec["damping"][:1] * r.initial["damper_velocity"] ** 2), p[:-1]])
    w = np.where(alive_t, 0.5 * (p + p_prev) * config.decision_period, 0.0)
    q = T - T // 4
    per_episode = {
        "rms_sway": np.sqrt(np.nanmean(rec["sway"] ** 2, axis=0)),
        "peak_sway": np.nanmax(np.abs(rec["sway"]), axis=0),
        "steady_sway": np.nanmax(np.abs(rec["sway"][q:]), axis=0),
        "mean_energy": np.nanmean(rec["energy"], axis=0),
        "mean_damping": np.nanmean(rec["damping"], axis=0),
        "peak_damping": np.nanmax(rec["damping"], axis=0),
        "damper_energy": w.sum(axis=0),
        "return": np.nansum(rec["reward"], axis=0),
    }
    return {
        "episodes": {k: v.tolist() for k, v in per_episode.items()},
        "blowups": int((~alive_t[-1]).sum()) if T else 0,
        "trace": {"sway": rec["sway"][:, 0].tolist(), "damping": rec["damping"][:, 0].tolist()},
    }


def summarise(values: Sequence[float]) -> dict[str, float]:
    """Mean and the half-width of its 95% confidence interval (Student t)."""
    m, lo, hi = mean_interval(values)
    return {"mean": m, "ci95": (hi - lo) / 2}


Task = tuple[str, Spec, str, int, int, int, str]


TaskResult = tuple[str, str, dict[str, Any]]


def _task(args: Task) -> TaskResult:
    name, spec, scenario, seed, n, steps, plant = args
    return name, scenario, run_episodes(spec, scenario, seed, n, steps, plant)


def _indexed(item: tuple[int, Task]) -> tuple[int, TaskResult]:
    return item[0], _task(item[1])


def _finished(tasks: list[Task], jobs: int) -> Iterator[tuple[int, TaskResult]]:
    """(index, result) of each task as it finishes, in a pool of ``jobs`` processes if ``jobs`` > 1."""
    if jobs <= 1:
        yield from map(_indexed, enumerate(tasks))
        return
    with mp.get_context("spawn").Pool(jobs) as pool:
        yield from pool.imap_unordered(_indexed, enumerate(tasks))


def run_all(tasks: list[Task], jobs: int, progress: bool = True, desc: str = "benchmark") -> list[TaskResult]:
    """The results of ``tasks`` in their order. As each task finishes, a progress bar (stderr, unless not
    ``progress``) advances and a line (stdout) says what it found."""
    results: list[Any] = [None] * len(tasks)
    for i, (name, scen, res) in tqdm(_finished(tasks, jobs), desc=desc, total=len(tasks), disable=not progress):
        results[i] = name, scen, res
        ep = res["episodes"]
        tqdm.write(
            f"{tasks[i][6]} plant, {name} / {scen}: RMS sway {np.mean(ep['rms_sway']):.3f} m, "
            f"mean damping {np.mean(ep['mean_damping']) / 1e3:.1f} kN s/m"
        )
    return results


# ----------------------------------------------------------------------------- analysis
def constant_for_sway(sweep: dict[float, float], target: float) -> float | None:
    """Smallest constant coefficient whose mean RMS sway is at most ``target`` (log-interpolated), or None."""
    cs = sorted(sweep)
    for lo, hi in itertools.pairwise(cs):
        if sweep[lo] > target >= sweep[hi]:
            f = (sweep[lo] - target) / (sweep[lo] - sweep[hi])
            return float(10 ** (np.log10(lo) + f * (np.log10(hi) - np.log10(lo))))
        if sweep[lo] <= target:
            return lo
    return cs[-1] if sweep[cs[-1]] <= target else None


def paired(a: Sequence[float], b: Sequence[float]) -> dict[str, float]:
    """Mean of ``a - b`` over episodes with the same seeds, and its 95% interval half-width."""
    return summarise(np.asarray(a, float) - np.asarray(b, float))


def verdicts(raw: dict[str, Any], table: dict[str, Any], references: list[str], agents: list[str]) -> list[str]:
    """For each held-out scenario and agent: (1) RMS sway against the best reference that uses no more effort
    (mean U at most the agent's; references are zero, the Lyapunov laws and every constant of the sweep);
    (2) return against the best reference by return. Both with the intervals of the means and of the paired
    difference (same seeds)."""
    lines = []
    for scen in HELD_OUT:
        for a in agents:
            r = table[a][scen]
            affordable = [p for p in references if table[p][scen]["mean_damping"]["mean"] <= r["mean_damping"]["mean"]]
            best = min(affordable, key=lambda p: table[p][scen]["rms_sway"]["mean"])
            b = table[best][scen]
            d = paired(raw[a][scen]["episodes"]["rms_sway"], raw[best][scen]["episodes"]["rms_sway"])
            apart = r["rms_sway"]["mean"] + r["rms_sway"]["ci95"] < b["rms_sway"]["mean"] - b["rms_sway"]["ci95"]
            if apart:
                word = "**beats** (intervals apart)"
            elif d["mean"] + d["ci95"] < 0:
                word = "beats only by the paired difference (intervals of the means overlap)"
            elif d["mean"] - d["ci95"] > 0:
                word = "is **worse** than"
            else:
                word = "is not significantly different from"
            lines.append(
                f"- {scen}, RMS sway at no more effort: {a} {word} {best}: {r['rms_sway']['mean']:.4f} ± "
                f"{r['rms_sway']['ci95']:.4f} m vs {b['rms_sway']['mean']:.4f} ± {b['rms_sway']['ci95']:.4f} m, "
                f"paired difference {d['mean']:+.4f} ± {d['ci95']:.4f} m; mean U {r['mean_damping']['mean'] / 1e3:.1f} "
                f"vs {b['mean_damping']['mean'] / 1e3:.1f} kN s/m"
            )
            best_r = max(references, key=lambda p: table[p][scen]["return"]["mean"])
            br = table[best_r][scen]
            dr = paired(raw[a][scen]["episodes"]["return"], raw[best_r][scen]["episodes"]["return"])
            apart_r = r["return"]["mean"] - r["return"]["ci95"] > br["return"]["mean"] + br["return"]["ci95"]
            sig = "intervals apart" if apart_r else ("paired only" if dr["mean"] - dr["ci95"] > 0 else "")
            word_r = "higher" if dr["mean"] > 0 else "lower"
            lines.append(
                f"- {scen}, return: {a} {r['return']['mean']:.1f} ± {r['return']['ci95']:.1f} vs best reference "
                f"{best_r} {br['return']['mean']:.1f} ± {br['return']['ci95']:.1f}: {word_r}, paired difference "
                f"{dr['mean']:+.1f} ± {dr['ci95']:.1f}" + (f" ({sig})" if sig and dr["mean"] > 0 else "")
            )
    return lines


# ----------------------------------------------------------------------------- output
def fmt(s: dict[str, float], scale: float = 1.0) -> str:
    m, h = s["mean"] * scale, s["ci95"] * scale
    digits = max(0, 3 - int(np.floor(np.log10(abs(m))))) if m != 0 and np.isfinite(m) else 3
    digits = min(digits, 6)
    return f"{m:.{digits}f} ± {h:.{digits}f}"


def plot_traces(results: dict[str, Any], names: list[str], dt: float, file: Path, plant: str) -> None:
    fig, axes = plt.subplots(2, 2, figsize=(13, 7), sharex="col")
    for j, scen in enumerate(("free_vibration", "resonant")):
        for name in names:
            tr = results[name][scen]["trace"]
            t = dt * np.arange(1, len(tr["sway"]) + 1)
            axes[0, j].plot(t, tr["sway"], lw=0.8, label=name)
            axes[1, j].plot(t, np.asarray(tr["damping"]) / 1e3, lw=0.8, label=name)
        axes[0, j].set_title(f"{plant} plant, {scen}: {SUITE[scen][0]}, seed {SUITE[scen][1]}", fontsize=9)
        axes[0, j].set_ylabel("mid-rope sway (m)")
        axes[1, j].set_ylabel("damping U (kN s/m)")
        axes[1, j].set_yscale("symlog", linthresh=1.0)
        axes[1, j].set_xlabel("t (s)")
    fig.tight_layout()
    legend_below(fig, axes[0, 0], ncol=4)
    fig.savefig(file)
    plt.close(fig)


def plot_tradeoff(
    table: dict[str, Any], sweep: dict[str, dict[float, dict[str, Any]]], names: list[str], file: Path, plant: str
) -> None:
    """RMS sway against mean damping per scenario, one panel each in a 2 x 3 grid with the legend in the sixth;
    the damping axis is symmetric-log (linear below 1 kN s/m), so a policy that never damps sits at 0."""
    scens = list(SUITE)
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    flat = axes.ravel()
    markers = "osD^vP*Xh<>"
    handles: list[Any] = []
    for ax, scen in zip(flat, scens, strict=False):
        cs = sorted(sweep[scen])
        (line,) = ax.plot(
            [sweep[scen][c]["mean_damping"]["mean"] / 1e3 for c in cs],
            [sweep[scen][c]["rms_sway"]["mean"] for c in cs],
            "k.-",
            lw=1.0,
            label="constant U (sweep)",
        )
        hs = [line]
        for k, name in enumerate(names):
            s = table[name][scen]
            hs.append(
                ax.errorbar(
                    s["mean_damping"]["mean"] / 1e3,
                    s["rms_sway"]["mean"],
                    xerr=s["mean_damping"]["ci95"] / 1e3,
                    yerr=s["rms_sway"]["ci95"],
                    fmt=markers[k % len(markers)],
                    color=f"C{k}",
                    ms=7,
                    mfc="none",
                    mew=1.5,
                    capsize=3,
                    label=name,
                )
            )
        handles = handles or hs
        ax.set_xscale("symlog", linthresh=1.0)
        ax.set_xlim(left=-0.3)  # U = 0 (the zero policy) inside the frame
        ax.set_xlabel("mean damping U (kN s/m; linear below 1)")
        ax.set_ylabel("RMS mid-rope sway (m)")
        ax.set_title(textwrap.fill(f"{scen}: {SUITE[scen][0]}", 48))
    for ax in flat[len(scens) :]:
        ax.axis("off")
    flat[-1].legend(handles, [h.get_label() for h in handles], loc="center", title="bars: 95% interval over episodes")
    fig.suptitle(f"{plant} plant: sway against damping effort (lower left is better)")
    fig.tight_layout()
    fig.savefig(file)
    plt.close(fig)


def replot(out: Path, plant: str) -> None:
    """The trade-off figure of a plant again, from its json report (what ``run_benchmark`` drew it from)."""
    stem = "benchmark" if plant == "paper" else f"benchmark_{plant}"
    r = json.loads((out / f"{stem}.json").read_text())
    table, cs = r["table"], r["how"]["sweep"]
    sweep = {s: {c: table[f"constant {c:g}"][s] for c in cs} for s in SUITE}
    best = f"best constant ({r['how']['best_constant'] / 1e3:g} kN s/m)"
    shown = ["zero", best, "lyapunov (control_1_t)", "lyapunov reconstruction (control_2_t)", *r["how"]["agents"]]
    plot_tradeoff(table, sweep, shown, out / f"{stem}_tradeoff.png", plant)
    print(f"redrew {out / f'{stem}_tradeoff.png'}")


def main(argv: list[str] | None = None) -> dict[str, dict[str, Any]]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=20, help="episodes per scenario (default 20)")
    ap.add_argument("--steps", type=int, default=2000, help="decisions per episode (default 2000 = 200 s)")
    ap.add_argument("--sweep-episodes", type=int, default=None, help="episodes per sweep point (default: --episodes)")
    ap.add_argument("--agent", action="append", default=[], metavar="NAME=PATH", help="a saved SB3 agent to add")
    ap.add_argument("--no-shipped", action="store_true", help="leave out the shipped PPO and SAC agents")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--out", type=Path, default=None, help="default baselines/results (quick: baselines/results_quick)")
    ap.add_argument("--quick", action="store_true", help="2 episodes of 100 decisions, 3 sweep points")
    ap.add_argument("--replot", action="store_true", help="redraw the trade-off figures from the json reports only")
    ap.add_argument(
        "--plant",
        choices=["paper", "converged", "both"],
        default="both",
        help="plant fidelity: the paper's 2-mode plant, the converged one, or both (default)",
    )
    ap.add_argument("--no-progress", action="store_true", help="no progress bars (the per-task lines remain)")
    args = ap.parse_args(argv)
    for name, v in (("--episodes", args.episodes), ("--steps", args.steps), ("--jobs", args.jobs)):
        if v < 1:  # checked before --quick replaces them: a bad value is refused, not ignored
            raise SystemExit(f"{name}={v} is not allowed: {name} must be >= 1")
    if args.quick:
        args.episodes, args.steps = 2, 100
    if args.sweep_episodes is not None and args.sweep_episodes < 1:
        raise SystemExit(f"--sweep-episodes={args.sweep_episodes} is not allowed: --sweep-episodes must be >= 1")
    args.agents = check_agents(args.agent, [] if args.no_shipped else [*SHIPPED, SHIPPED_CONVERGED_NAME])
    out = args.out or ROOT / "baselines" / ("results_quick" if args.quick else "results")
    writable_dir("--out", out)
    if args.replot:
        for plant in ("paper", "converged") if args.plant == "both" else (args.plant,):
            replot(out, plant)
        return {}
    results = {}
    for plant in ("paper", "converged") if args.plant == "both" else (args.plant,):
        results[plant] = run_benchmark(args, plant, out)
    return results


def check_agents(items: list[str], reserved: list[str]) -> dict[str, str]:
    """Name -> path of every ``--agent NAME=PATH``, all checked before any episode runs: NAME is not empty, not
    given twice, not a built-in policy's nor one of ``reserved`` (the shipped agents); PATH exists, loads, and takes
    the suite's observations (those of the default env: the same for every scenario and plant)."""
    agents: dict[str, str] = {}
    for item in items:
        name, sep, path = item.partition("=")
        name = name.strip()
        algo, colon, rest = path.partition(":")
        why = ""
        if not sep or not name or not path:
            why = "--agent must be NAME=PATH with a non-empty NAME and PATH"
        elif name in agents:
            why = f"NAME {name!r} is given by an earlier --agent too; every agent needs its own NAME"
        elif name in BUILT_IN or name.startswith(("constant ", "best constant")):
            why = f"NAME {name!r} is the name of a built-in policy; pick another"
        elif name in reserved:
            why = f"NAME {name!r} is the name of a shipped agent; pick another (or leave them out: --no-shipped)"
        elif not Path(rest if colon and rest.endswith(".zip") else path).exists():
            why = f"PATH {path!r} does not exist"
        else:
            try:
                load_learned(path, EnvConfig())
            except Exception as e:  # whatever stops it loading: say so now, not after the sweep
                why = f"PATH {path!r} does not load with ropesway_gym.rl.agents.load_agent: {e}"
        if why:
            raise SystemExit(f"--agent={item!r} is not allowed: {why}")
        agents[name] = path
    return agents


def run_benchmark(args: argparse.Namespace, plant: str, out: Path) -> dict[str, Any]:
    """The whole suite on one plant; writes ``benchmark[_converged].{md,json}`` and figures to ``out``."""
    stem = "benchmark" if plant == "paper" else f"benchmark_{plant}"
    n_sweep = args.sweep_episodes or args.episodes
    sweep_cs = SWEEP[::6] if args.quick else SWEEP
    t0 = time.perf_counter()

    # 1. Constant-damper sweep, on the validation set and on every scenario (the passive trade-off curve).
    tasks: list[Task] = [
        (f"constant {c:g}", ("constant", {"damping": c}), VALIDATION[0], VALIDATION[1], n_sweep, args.steps, plant)
        for c in sweep_cs
    ]
    tasks += [
        (f"constant {c:g}", ("constant", {"damping": c}), s, seed, n_sweep, args.steps, plant)
        for c in sweep_cs
        for s, (_, seed) in SUITE.items()
    ]
    # 2. Policies.
    agents: dict[str, str] = {}
    if not args.no_shipped:
        agents.update({k: str(p) for k, p in SHIPPED.items() if is_shipped(p)})
        if plant == "converged" and is_shipped(SHIPPED_CONVERGED):
            agents[SHIPPED_CONVERGED_NAME] = str(SHIPPED_CONVERGED)
    agents.update(args.agents)
    policies: dict[str, Spec] = {**BUILT_IN, **{name: ("agent", {"path": path}) for name, path in agents.items()}}
    tasks += [
        (name, spec, s, seed, args.episodes, args.steps, plant)
        for name, spec in policies.items()
        for s, (_, seed) in SUITE.items()
    ]
    raw: dict[str, dict[str, Any]] = {}
    for name, scen, res in run_all(tasks, args.jobs, not args.no_progress, f"benchmark, {plant} plant"):
        raw.setdefault(name, {})[scen] = res

    validation = {c: summarise(raw[f"constant {c:g}"][VALIDATION[0]]["episodes"]["rms_sway"])["mean"] for c in sweep_cs}
    c_best = min(validation, key=lambda c: validation[c])
    best_name = f"best constant ({c_best / 1e3:g} kN s/m)"
    raw[best_name] = raw[f"constant {c_best:g}"]
    table = {name: {s: {m: summarise(raw[name][s]["episodes"][m]) for m in METRICS} for s in SUITE} for name in [*raw]}
    sweep = {s: {c: table[f"constant {c:g}"][s] for c in sweep_cs} for s in SUITE}
    shown = ["zero", best_name, "lyapunov (control_1_t)", "lyapunov reconstruction (control_2_t)", *agents]
    references = ["zero", best_name, "lyapunov (control_1_t)", "lyapunov reconstruction (control_2_t)"]

    # The paper's claim: the Lyapunov controllers need less effort than a constant damper with the same sway.
    claim = []
    for s in SUITE:
        curve = {c: sweep[s][c]["rms_sway"]["mean"] for c in sweep_cs}
        for name in ("lyapunov (control_1_t)", "lyapunov reconstruction (control_2_t)"):
            r = table[name][s]
            c_eq = constant_for_sway(curve, r["rms_sway"]["mean"])
            claim.append(
                {
                    "scenario": s,
                    "policy": name,
                    "rms_sway": r["rms_sway"]["mean"],
                    "mean_damping": r["mean_damping"]["mean"],
                    "constant_for_same_sway": c_eq,
                }
            )

    wall = time.perf_counter() - t0
    plot_traces(raw, shown, EnvConfig().decision_period, out / f"{stem}_traces.png", plant)
    plot_tradeoff(table, sweep, shown, out / f"{stem}_tradeoff.png", plant)
    result = {
        "how": {
            "episodes": args.episodes,
            "sweep_episodes": n_sweep,
            "decisions_per_episode": args.steps,
            "deterministic": True,
            "plant": plant,
            "suite": SUITE,
            "validation": VALIDATION,
            "sweep": list(sweep_cs),
            "best_constant": c_best,
            "agents": agents,
            "wall_time_s": wall,
            "machine": machine(),
            "git": git_rev(),
            "command": " ".join([Path(sys.executable).name, *sys.argv]),
        },
        "table": table,
        "validation_sweep": validation,
        "claim": claim,
        "verdicts": verdicts(raw, table, references + [f"constant {c:g}" for c in sweep_cs], list(agents))
        if agents
        else [],
        "blowups": {n: {s: raw[n][s]["blowups"] for s in SUITE} for n in raw},
    }
    (out / f"{stem}.json").write_text(json.dumps(result, indent=1))
    (out / f"{stem}.md").write_text(report(result, shown, stem))
    print(f"== plant: {plant}")
    print(summary(result, shown))
    print(
        f"benchmark ({plant} plant): {len(tasks)} batches of {args.episodes} episodes, wall time {wall:.0f} s "
        f"-> {out / stem}.md"
    )
    return result


def summary(r: dict[str, Any], shown: list[str]) -> str:
    """The comparison for the terminal: RMS sway (m) / mean U (kN s/m) per policy and scenario, then verdicts."""
    scens = list(r["how"]["suite"])
    width = max(len(n) for n in shown)
    lines = [f"{'RMS sway m / mean U kN s/m':<{width}} | " + " | ".join(f"{s:>17}" for s in scens)]
    for name in shown:
        cells = [
            f"{r['table'][name][s]['rms_sway']['mean']:7.4f} / {r['table'][name][s]['mean_damping']['mean'] / 1e3:7.1f}"
            for s in scens
        ]
        lines.append(f"{name:<{width}} | " + " | ".join(f"{c:>17}" for c in cells))
    return "\n".join([*lines, "", *r["verdicts"]])


def report(r: dict[str, Any], shown: list[str], stem: str = "benchmark") -> str:
    h = r["how"]
    if h["plant"] == "paper":
        plant = (
            'the paper\'s 2-mode plant (`plant="paper"`, the default). Caveat: it overstates what a damper 1 m '
            "above the car can do by two orders of magnitude (README, `baselines/results/converged_plant.md`); "
            "these numbers rank policies on the paper's model, not on a real rope (`benchmark_converged.md`)"
        )
    else:
        plant = (
            'the converged finite-element plant (`plant="converged"`, 199 modes), whose damper physics matches '
            'the exact solution; PPO and SAC were trained on the paper plant, "PPO (trained on converged)" on this one'
        )
    L = [
        f"# RopeSway-v0 benchmark: {h['plant']} plant",
        "",
        "Generated by `python baselines/benchmark.py`"
        + (" (quick)" if h["decisions_per_episode"] < 2000 else "")
        + f"; do not edit. Git {h['git']}, {h['machine']}, wall time {h['wall_time_s']:.0f} s.",
        "",
        "How the numbers were made:",
        f"- {h['episodes']} episodes per scenario, {h['decisions_per_episode']} decisions of 0.1 s each, "
        "deterministic policies, seeds consecutive from the scenario's first seed (below); a 95% confidence "
        "interval (Student t over episodes) follows each mean.",
        '- Every policy acts on the same environment: `gym.make("RopeSway-v0", scenario=...)` with its defaults '
        "(3 sway sensors with +-1 cm noise, 8-reading history, 5-sample delay, 10 Hz actuator filter, 0.01 s "
        "sampling, decision every 0.1 s, log action mapping over 4 decades up to c_max = 1e6 N s/m), on " + plant + ".",
        f"- The best constant damper is the coefficient of the sweep {[f'{c:g}' for c in h['sweep']]} N s/m with "
        f"the lowest mean RMS sway on the validation set (scenario `{h['validation'][0]}`, seeds from "
        f"{h['validation'][1]}, {h['sweep_episodes']} episodes): **{h['best_constant']:g} N s/m**.",
        "- Metrics use the true (noise-free) mid-rope sway and the damping actually applied: "
        + "; ".join(f"{v[0]}: {v[1]}" for v in METRICS.values())
        + ".",
        "",
        "| scenario | description | first seed |",
        "|---|---|---|",
        *[f"| {s} | {d} | {seed} |" for s, (d, seed) in h["suite"].items()],
        "",
    ]
    if r["verdicts"]:
        L += [
            "## Learned against reference policies (held-out scenarios)",
            "",
            "RMS sway is the primary metric, compared with the best reference policy whose mean damping is no "
            "larger (effort = mean U; references: zero, both Lyapunov laws, every constant of the sweep); the "
            "return (which prices effort) second. Every policy sees the same seeds, so the paired difference "
            "(mean and 95% interval over episodes) is given too.",
            "",
            *r["verdicts"],
            "",
        ]
    for s in h["suite"]:
        L += [
            f"## {s}",
            "",
            "| policy | " + " | ".join(v[0] for v in METRICS.values()) + " |",
            "|---|" + "---|" * len(METRICS),
        ]
        for name in shown:
            row = r["table"][name][s]
            L.append(f"| {name} | " + " | ".join(fmt(row[m], SCALE.get(m, 1.0)) for m in METRICS) + " |")
        L.append("")
    L += [
        "## The paper's claim: less effort than a constant damper with the same sway?",
        "",
        "Constant coefficient needed for the controller's mean RMS sway, interpolated on the sweep "
        "(`none` if no constant damper of the sweep reaches it).",
        "",
        "| scenario | controller | RMS sway (m) | mean U (kN s/m) | constant U, same sway (kN s/m) | less effort? |",
        "|---|---|---|---|---|---|",
    ]
    for c in r["claim"]:
        eq = c["constant_for_same_sway"]
        less = "n/a (no constant reaches it)" if eq is None else ("yes" if c["mean_damping"] < eq else "no")
        eq_s = "none" if eq is None else f"{eq / 1e3:.1f}"
        L.append(
            f"| {c['scenario']} | {c['policy']} | {c['rms_sway']:.4f} | {c['mean_damping'] / 1e3:.1f} | {eq_s} "
            f"| {less} |"
        )
    L += [
        "",
        "## Constant-damper sweep (validation set, mean RMS sway in m)",
        "",
        "| U (N s/m) | " + " | ".join(f"{c:g}" for c in r["validation_sweep"]) + " |",
        "|---|" + "---|" * len(r["validation_sweep"]),
        "| RMS sway | " + " | ".join(f"{v:.4f}" for v in r["validation_sweep"].values()) + " |",
        "",
        f"Figures: `{stem}_traces.png` (sway and damping of every policy on the paper's two experiments, "
        "first seed), `{stem}_tradeoff.png` (effort against sway per scenario; the black line is the constant "
        "damper sweep).",
        "",
    ]
    blown = {n: b for n, b in r["blowups"].items() if any(b.values())}
    L.append(f"Numerical blow-ups: {blown if blown else 'none'}.")
    return "\n".join(L) + "\n"


if __name__ == "__main__":
    main()
