"""The learned-agents study's report (:mod:`~ropesway_gym.experiments.study`): per set-up, the runs' held-out scores
normalised against the references' (:func:`normalise`) and aggregated over runs with the statistics of
:mod:`ropesway_gym.evaluation.stats` (:func:`analyse`: IQM and mean with stratified-bootstrap intervals, the
probability of improvement, performance profiles, sample-efficiency curves), the issue's targets checked on them
(:func:`targets`), the Markdown report (:func:`report`) and the figures (:func:`plot`). :func:`report_all` writes
``learned_study.{md,json}`` and ``learned_study_<setup>.png`` from the records of
:mod:`~ropesway_gym.experiments.study_runs` (``ropesway study --report-only``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from ropesway_gym.evaluation.stats import REPS, aggregates, interval, iqm_per_column, probability_of_improvement
from ropesway_gym.evaluation.tasks import get_task
from ropesway_gym.experiments import study
from ropesway_gym.experiments.stamp import git_commit as git_rev
from ropesway_gym.experiments.stamp import machine
from ropesway_gym.experiments.study import (
    ALGOS,
    BUDGETS,
    DECAY_SETUPS,
    LABEL,
    SCENARIO_SETUPS,
    SETUPS,
    SUITES,
    TASK_SETUPS,
    has_budget,
)
from ropesway_gym.experiments.study_runs import evaluate_references, fmt_tests, run_result


# ------------------------------------------------------------------------------------------- statistics
def mean_of(tests: dict[str, dict[str, list[float]]], key: str = "value") -> np.ndarray:
    """Per test task, the mean over its episodes."""
    return np.array([np.mean(v[key]) for v in tests.values()])


def lower_is_better(setup: str) -> bool:
    """A set-up scored by sway (lower better), not by ``zeta_eq`` (higher better)."""
    return setup not in TASK_SETUPS or get_task(TASK_SETUPS[setup][0]).metric != "zeta_eq"


def strongest(setup: str) -> str:
    """The classical reference a set-up's runs are compared with in the report's P(improvement) column, the
    strongest on its tests: negative stiffness on the converged rope's tasks (decay: ``leaderboard.md``'s ``decay_1m``;
    wind: 36% below the best passive damper, this study's references), control_2_t on the scenario set-ups
    (:data:`~ropesway_gym.experiments.study.SCENARIO_SETUPS`)."""
    return "negative stiffness" if setup in TASK_SETUPS else "control_2_t"


def normalise(setup: str, refs: dict[str, Any], values: np.ndarray) -> np.ndarray:
    """Per test task: 0 = no damping (``zero``), the best passive damper's difference from it the unit, and higher
    always better (``zeta_eq`` up, RMS sway down): the best passive damper scores 1 where it helps, and -1 on a task
    where it is worse than no damping (``disturbed_ood``, ``building_heldout``), so that a policy better than none
    never scores below 0 there."""
    z, p = mean_of(refs["tests"]["zero"]), mean_of(refs["tests"][refs["passive"]])
    better = -1.0 if lower_is_better(setup) else 1.0  # RMS sway: lower is better; zeta_eq: higher
    return better * (values - z) / np.abs(p - z)


def collect(args: argparse.Namespace, setup: str) -> dict[str, list[dict[str, Any]]]:
    """Every finished run of a set-up, evaluated or from its record: algorithm -> runs (seed order)."""
    out: dict[str, list[dict[str, Any]]] = {}
    for algo in (a for a in args.algos if has_budget(setup, a)):
        for seed in args.seeds:
            t0 = time.perf_counter()
            ev = run_result(args, setup, algo, seed)
            if ev is None:
                continue
            out.setdefault(algo, []).append(ev)
            print(f"  {setup}/{algo}/s{seed}: {fmt_tests(ev['tests'])} ({time.perf_counter() - t0:.0f} s)", flush=True)
    return out


def analyse(
    setup: str, refs: dict[str, Any], runs: dict[str, list[dict[str, Any]]], reps: int = REPS
) -> dict[str, Any]:
    """The study's statistics of one set-up (everything the report and the figures show); ``reps`` bootstrap
    replications per interval (:func:`ropesway_gym.evaluation.stats.interval`)."""
    names = list(study.test_tasks(setup))
    raw = {a: np.array([mean_of(r["tests"]) for r in rs]) for a, rs in runs.items()}  # (runs, tasks)
    damping = {a: np.array([mean_of(r["tests"], "damping") for r in rs]) for a, rs in runs.items()}
    scores = {a: normalise(setup, refs, v) for a, v in raw.items()}
    ref_raw = {k: mean_of(v) for k, v in refs["tests"].items()}
    ref_scores = {k: normalise(setup, refs, v)[None, :] for k, v in ref_raw.items()}
    out: dict[str, Any] = {"tasks": names, "references": {}, "algorithms": {}}
    for k in refs["tests"]:
        out["references"][k] = {
            "value": ref_raw[k].tolist(), "score": ref_scores[k][0].tolist(),
            "damping": mean_of(refs["tests"][k], "damping").tolist(),
        }  # fmt: skip
    if not scores:
        return out
    pts, cis = interval(scores, aggregates, reps)
    raw_pts, raw_cis = interval(raw, iqm_per_column, reps)
    dmp_pts, dmp_cis = interval(damping, iqm_per_column, reps)
    pairs = {f"{a}|{k}": (scores[a], ref_scores[k]) for a in scores for k in ref_scores if k != "zero"}
    pairs |= {f"{a}|{b}": (scores[a], scores[b]) for a in scores for b in scores if a != b}
    poi, poi_ci = interval(pairs, probability_of_improvement, reps)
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
        p_, ci_ = interval({a: c}, iqm_per_column, reps)
        curves[a] = {"timesteps": t, "iqm": p_[a].tolist(), "low": ci_[a][0].tolist(), "high": ci_[a][1].tolist()}
    out["curves"] = curves
    taus = np.linspace(-0.5, max(3.0, 1.1 * max(float(v.max()) for v in scores.values())), 121)
    # Performance profiles: the fraction of runs (all tasks pooled) scoring above tau, as rliable's score
    # distributions, with the same seeded stratified bootstrap.
    prof, prof_ci = interval(scores, lambda x: np.array([np.mean(x > tau) for tau in taus]), reps)
    out["profiles"] = {"taus": taus.tolist()}
    out["profiles"] |= {a: [prof[a].tolist(), prof_ci[a][0].tolist(), prof_ci[a][1].tolist()] for a in prof}
    return out


# ------------------------------------------------------------------------------------------- report
#: Per set-up: what its test tasks are scored by, and the format of a value.
METRIC = {p: ("zeta_eq", "{:.5f}") for p in DECAY_SETUPS}
METRIC |= {p: ("RMS mid-rope sway over the last third (m)", "{:.3f}") for p in study.WIND_SETUPS}
METRIC |= {p: ("RMS mid-rope sway (m)", "{:.3f}") for p in SCENARIO_SETUPS}


def ci(v: list[float], f: str = "{:.2f}") -> str:
    """``[estimate, low, high]`` as ``estimate [low, high]``."""
    return f"{f.format(v[0])} [{f.format(v[1])}, {f.format(v[2])}]"


def targets(setup: str, a: dict[str, Any], refs: dict[str, Any]) -> list[str]:
    """The issue's targets, checked on this study's numbers."""
    lines = []
    algos = a["algorithms"]
    if not algos:
        return ["- no finished runs yet"]
    best = max(algos, key=lambda k: algos[k]["score"]["iqm"][0])
    b = algos[best]
    if setup in DECAY_SETUPS:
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
    elif setup.startswith("wind"):  # issue 30: at least as far below the best passive damper as the best law; 40%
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
        test = SUITES[setup][1]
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
    """The Markdown report of ``results`` (:func:`report_all`'s): the budgets, then per set-up its targets, its
    table of algorithms and references, its runs and the algorithms against each other."""
    lines = [
        "# Learned agents against the classical references",
        "",
        f"Made by `ropesway study` ({results['machine']}, git {results['git']}). Every learned row is "
        f"over training runs (seeds {args.seeds}); each run is its best model by validation return, scored on "
        "held-out episodes. Normalised score per test task: 0 = no damping, the best passive damper's difference "
        "from it the unit, higher better (the best passive damper scores 1 where it helps and -1 where it is worse "
        "than no damping), averaged over the tasks. IQM and mean with "
        f"stratified bootstrap 95% intervals over runs (rliable, {args.reps} replications); P(improvement) = P(a run "
        "of the row beats the column), with its interval. References: the mean over the same test episodes.",
        "",
        "| set-up | algorithm | env steps | overrides of the yml | train wall time per run (s, mean) |",
        "|---|---|---|---|---|",
    ]
    for setup, r in results["setups"].items():
        for algo in (a for a in ALGOS if has_budget(setup, a)):  # every set-up's runs, not only this call's
            steps, hp = BUDGETS[setup][algo]
            walls = r["algorithms"].get(algo, {}).get("train_wall_s", [])
            earlier = r.get("earlier", {})
            wall = f"{np.mean(walls):.0f}" if walls else "not finished"
            if not walls and algo in earlier.get("algorithms", {}):
                wall = f"earlier runs (git {earlier['git']})"
            lines.append(
                f"| {setup} | {LABEL[algo]} | {round(steps * args.budget_scale):,} | "
                f"{json.dumps(hp) if hp else '-'} | {wall} |"
            )
    for setup, r in results["setups"].items():
        refs = results["references"][setup]
        metric, f = METRIC[setup]
        tasks = r["tasks"]
        lines += ["", f"## {setup}", ""]
        if "carried_from" in r:
            lines += [
                f"Carried over from the report of git {r['carried_from']}: these runs predate the committed records "
                "(`learned_study_runs/`) and their directories are not on the machine that wrote this report.",
                "",
            ]
        lines.append("Targets:")
        lines += targets(setup, r, refs)
        lines += ["", f"Metric per test task: {metric}; mean damping in kN s/m.", ""]
        head = "| policy | runs | score IQM | score mean | " + " | ".join(f"{t}: IQM" for t in tasks)
        head += f" | mean U (IQM) | P(> best passive) | P(> {strongest(setup)}) |"
        lines += [head, "|" + "---|" * (head.count("|") - 1)]
        for algo, s in r["algorithms"].items():
            vals = " | ".join(ci(v, f) for v in s["value_iqm"])
            u = ", ".join(f"{v[0] / 1e3:.0f}" for v in s["damping_iqm"])
            imp = s["improvement"]
            lines.append(
                f"| {LABEL[algo]} | {s['runs']} | {ci(s['score']['iqm'])} | {ci(s['score']['mean'])} | {vals} | "
                f"{u} | {ci(imp[refs['passive']])} | {ci(imp[strongest(setup)])} |"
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
        if "earlier" in r:
            e = r["earlier"]
            lines += ["", f"Earlier runs of the other algorithms, as the report of git {e['git']} gave them (before "
                      "the committed records, on the code of that time; not recomputed against this report's "
                      "references, and not in the tables above):", ""]  # fmt: skip
            for algo, s in e["algorithms"].items():
                vals = ", ".join(f"{t} {ci(v, f)}" for t, v in zip(e["tasks"], s["value_iqm"], strict=True))
                lines.append(f"- {LABEL[algo]} ({s['runs']} runs), IQM: {vals}")
        lines += ["", f"![{setup}](learned_study_{setup}.png)"]
    return "\n".join(lines) + "\n"


def plot(setup: str, r: dict[str, Any], refs: dict[str, Any], file: Path) -> None:
    """A set-up's figure (its :func:`analyse`): the normalised scores' IQM and mean against the references, the
    performance profiles and the sample-efficiency curves."""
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
    fig.suptitle(f"Learned agents, {setup} ({TITLE[setup]})")
    fig.tight_layout()
    fig.savefig(file)
    plt.close(fig)


#: What each set-up's figure says it is.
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
    "decay_clone_search": "as decay_clone_long, with the search's best trial's hyperparameters (trial 19)",
    "decay_clone_final": "as decay_clone_long, with the finished search's best trial's hyperparameters (trial 44)",
    "decay_estimate_final": "as decay_estimate, RecurrentPPO with the finished search's best trial's hyperparameters "
    "(trial 35)",
    "paper": "2-mode paper plant, held-out scenarios",
    "paper_room": "as paper, the agents observing the machine room's displacement too",
    "paper_decay_rate": "as paper, rewarded by the energy's decay rate",
    "building": "2-mode paper plant, building families",
    "building_converged": "converged plant, building families",
    "building_variants": "2-mode paper plant, building families, 16 ropes: other floors, rope damping, car mass",
    "car_trip": "2-mode paper plant, the car travelling through resonance",
    "wind": "converged rope, c_p = 0 and 0.002, 1200 s of wind sway of a building tuned to the rope",
    "wind_estimate": "as wind, the agents observing the observer laws' Kalman estimates too",
    "wind_clone_long": "as wind_estimate, PPO from the clone of negative stiffness, whole 300-s episodes, "
    "discount 0.9999",
    "wind_clone_final": "as wind_clone_long, with the finished wind search's best trial's hyperparameters (trial 30)",
}


def setups_of(results: dict[str, Any]) -> dict[str, Any]:
    """A ``learned_study.json``'s analyses by set-up: its ``"setups"``, or ``"plants"`` in a file written before the
    set-ups were called so (the same content)."""
    return dict(results.get("setups", results.get("plants", {})))


def earlier_runs(old: dict[str, Any], algos: set[str], git: str | None) -> dict[str, Any] | None:
    """The algorithms of a set-up's last analysis (``old``) that this one has no runs of, when that analysis was
    carried over (runs from before the records): their numbers as they were reported (``"git"``, ``"tasks"``,
    ``"algorithms"``: each one's ``runs`` and ``value_iqm``), so that re-running one algorithm of such a set-up
    does not drop the others from the report. Already carried ``"earlier"`` runs stay; None if nothing is left."""
    kept = dict(old.get("earlier", {}).get("algorithms", {}))
    if "carried_from" in old:
        kept |= old.get("algorithms", {})
    kept = {a: {"runs": v["runs"], "value_iqm": v["value_iqm"]} for a, v in kept.items() if a not in algos}
    if not kept:
        return None
    origin = old.get("earlier", {}).get("git", old.get("carried_from", old.get("git", git)))
    return {"git": origin, "tasks": old.get("earlier", {}).get("tasks", old.get("tasks", [])), "algorithms": kept}


def report_all(args: argparse.Namespace) -> dict[str, Any]:
    """Evaluate every finished run of ``args.setups`` (:func:`collect`) and the references, analyse them, and write
    ``learned_study.{json,md}`` and the figures to ``args.out``; set-ups without runs carry their last report's
    analysis over, and set-ups ``args.setups`` leaves out keep theirs."""
    results: dict[str, Any] = {
        "machine": machine(),
        "git": git_rev(),
        "budgets": BUDGETS,
        "setups": {},
        "references": {},
    }
    args.out.mkdir(parents=True, exist_ok=True)
    previous_file = args.out / "learned_study.json"
    previous = json.loads(previous_file.read_text()) if previous_file.exists() else {}
    before = setups_of(previous)
    for setup in args.setups:
        print(f"evaluating {setup}", flush=True)
        runs = collect(args, setup)
        old = before.get(setup, {})
        if not runs and old.get("algorithms"):
            # Runs from before the records, whose directories are not on this machine: the last report's numbers.
            origin = old.get("carried_from", old.get("git", previous.get("git")))
            results["setups"][setup] = old | {"carried_from": origin}
            results["references"][setup] = previous["references"][setup]
            print(f"  no run of {setup} here: its analysis carried over from git {origin}", flush=True)
            continue
        if not runs:
            print(f"  no finished run of {setup}: left out of the report", flush=True)
            continue
        refs = evaluate_references(args.records, setup)
        results["references"][setup] = refs
        results["setups"][setup] = analyse(setup, refs, runs, args.reps) | {"git": results["git"]}
        earlier = earlier_runs(old, set(runs), previous.get("git"))
        if earlier:
            results["setups"][setup]["earlier"] = earlier
        for line in targets(setup, results["setups"][setup], refs):
            print(line, flush=True)
    for setup in before:  # set-ups this call leaves out (``--setups``) keep the last report's
        if setup not in args.setups and setup in SETUPS:
            results["setups"][setup] = before[setup]
            results["references"][setup] = previous["references"][setup]
    order = [p for p in SETUPS if p in results["setups"]]
    results["setups"] = {p: results["setups"][p] for p in order}
    results["references"] = {p: results["references"][p] for p in order}
    for setup in order:  # every set-up's figure from its analysis, the carried and kept ones too
        plot(setup, results["setups"][setup], results["references"][setup], args.out / f"learned_study_{setup}.png")
    (args.out / "learned_study.json").write_text(json.dumps(results, indent=1))
    (args.out / "learned_study.md").write_text(report(args, results))
    print(f"wrote {args.out / 'learned_study.md'}", flush=True)
    return results
