"""Semi-active control of the converged rope against the best classical references, on the tasks where the damper
matters (``ropesway_gym.evaluation.tasks``), under the env's sensors, noise, 10 Hz filter and 5-sample delay.

For each task it runs, with one episode per seed:

- ``zero`` and the best passive damper: the exact optimum (``ConvergedRopeModel.optimal_damper``) and the best of a
  sweep of constant dampers around it, measured;
- the paper's control_1_t and control_2_t;
- the laws on the Kalman observer of ``ropesway_gym.control.observer`` (the reduced modal model with the damper's static
  correction, advanced with the actuator's known delay and lag): clipped-optimal LQR (continuous and bang-bang
  clip) and clipped negative stiffness, each tuned first on ``decay_1m`` with a tuning seed not among ``--seeds``.

It scores free decays by ``zeta_eq`` (``metrics.equivalent_damping``) and the resonant task by the mid-rope
amplitude (``metrics.steady_amplitude``), with 95% intervals, the mean damping used and the ratio to the best
passive damper. On ``decay_1m`` it then measures the ceiling, an active force at the damper point with the same
sensors, noise, filter and delay (LQG with a prescribed decay rate, unclipped; the plant is the converged model in
``statespace.plant_statespace`` form, exact to round-off against the env's plant, ``tests/test_statespace.py``),
and what clipping, the filter, the delay and the noise each cost the best semi-active law.

Writes ``baselines/results/semi_active.md`` and ``.json`` (``--out``) and prints each figure as it is measured, under
a progress bar (``--no-progress`` turns it off).

    ropesway semi-active [--seeds 0 1 2 3 4] [--tasks decay_1m ...] [--tune-seed 100] [--no-tune]
                         [--decay-seconds 600] [--forced-seconds 1500] [--quick] [--report-only]

``python baselines/semi_active.py`` is the same command.

The report is rewritten after each task, so an interrupted run keeps what it measured.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ropesway_gym._checks import writable_dir
from ropesway_gym.config import EnvConfig
from ropesway_gym.control.policies import make_reference
from ropesway_gym.evaluation.episodes import score_task
from ropesway_gym.evaluation.stats import mean_interval
from ropesway_gym.evaluation.tasks import TASKS, Task
from ropesway_gym.experiments.active import active_lqg, converged_model
from ropesway_gym.experiments.bench import command_line, progress_bar, read_results, rebuilt_note, study_flags

#: Tuning grids (on decay_1m, the tuning seed).
NS_GRID = (0.7, 0.8, 0.9, 0.95, 0.97, 0.99)  # at 1 the segment's stiffness is cancelled: the point is unrestrained
LQR_GRID = (1.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
ACTIVE_GRID = ((1e-4, 0.0), (1e-6, 0.0), (1e-8, 0.0), (1e-6, 0.05), (1e-6, 0.1), (1e-8, 0.2))
#: The tasks of this study: those scored by ``zeta_eq`` or the steady amplitude (the wind tasks, scored by the
#: steady RMS sway, are :mod:`ropesway_gym.experiments.building`'s).
SEMI_ACTIVE_TASKS = tuple(n for n, t in TASKS.items() if t.metric != "steady_rms")
#: The command the committed report was made by (a report whose json does not say); such a json's key
#: ``committed_in`` (added by hand: the script recorded no commit) says in which commits its numbers were committed.
SCRIPT = "python baselines/semi_active.py"


def score(task: Task, policy: Any, seeds: Sequence[int], config: EnvConfig | None = None) -> dict[str, Any]:
    """Run ``policy`` on ``task`` (or on ``config``, the task's with changes) and score every episode
    (``evaluation.score_task``), with the mean and its 95% interval over the episodes."""
    r = score_task(task, policy, seeds, config)
    m, lo, hi = mean_interval(r.values)
    return {
        "per_seed": r.values.tolist(), "extra": r.extra, "mean": m, "low": lo, "high": hi,
        "mean_damping": float(np.mean(r.mean_damping)), "blowups": int(r.terminated.sum()),
    }  # fmt: skip


# ---------------------------------------------------------------------------------------------- the run
def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--tasks", nargs="+", default=list(SEMI_ACTIVE_TASKS), choices=SEMI_ACTIVE_TASKS)
    ap.add_argument("--tune-seed", type=int, default=100)
    ap.add_argument("--decay-seconds", type=float, default=None, help="free-decay episodes, s (default: the tasks')")
    ap.add_argument("--forced-seconds", type=float, default=None, help="forced episodes, s (default: the task's)")
    ap.add_argument("--no-tune", action="store_true", help="the laws' tuned defaults instead of tuning again")
    ap.add_argument("--quick", action="store_true", help="60-s episodes, no tuning: a smoke test of the script")
    ap.add_argument("--report-only", action="store_true", help="rewrite semi_active.md from semi_active.json")
    study_flags(ap)
    argv = sys.argv[1:] if argv is None else argv
    args = ap.parse_args(argv)
    if args.tune_seed in args.seeds:
        raise SystemExit(f"--tune-seed={args.tune_seed} is not allowed: it must not be one of --seeds {args.seeds}")
    out = writable_dir("--out", args.out)
    if args.report_only:
        found = read_results(out / "semi_active.json")
        text = report(found, command_line("semi-active", argv))
        (out / "semi_active.md").write_text(text)
        print(text)
        return found
    tasks = {n: TASKS[n] for n in args.tasks}
    for n, t in tasks.items():
        seconds = args.decay_seconds if t.metric == "zeta_eq" else args.forced_seconds
        if seconds is not None:
            try:
                tasks[n] = t.with_seconds(seconds)
            except ValueError as e:
                raise SystemExit(f"--{'decay' if t.metric == 'zeta_eq' else 'forced'}-seconds={seconds}: {e}") from None
    if args.quick:
        short = {"zeta_eq": (5.0, 55.0), "steady_amplitude": (30.0, 60.0)}
        tasks = {n: t.with_seconds(60.0, short[t.metric]) for n, t in tasks.items()}
    command = command_line("semi-active", argv)
    found = run(tasks, args.seeds, args.tune_seed, not (args.quick or args.no_tune), args.quick,
                None if args.quick else out, not args.no_progress, command)  # fmt: skip
    print(report(found))
    return found


def run(
    tasks: dict[str, Task],
    seeds: list[int],
    tune_seed: int,
    tune: bool,
    quick: bool,
    out: Path | None,
    progress: bool = True,
    command: str = "ropesway semi-active",
) -> dict[str, Any]:
    """Every row of every task of ``tasks`` on ``seeds`` (the laws tuned first on ``decay_1m``, or the first task,
    with ``tune_seed``, if ``tune``), then the ceiling and the costs on ``decay_1m`` (``quick``: two of the
    ceiling's weights). Writes the report to ``out`` after each task (None: nowhere) and returns what it measured."""
    t0 = time.perf_counter()
    found: dict[str, Any] = {"seeds": seeds, "tune_seed": tune_seed, "tasks": {}, "command": command}
    active_grid = ACTIVE_GRID[:2] if quick else ACTIVE_GRID
    bar = progress_bar(progress)
    bar.reset(total=(len(NS_GRID) + 2 * len(LQR_GRID)) * tune + 11 * len(tasks)
              + (len(active_grid) + 5) * ("decay_1m" in tasks))  # fmt: skip
    bar.set_description("semi-active")

    def say(msg: str) -> None:
        bar.update()
        bar.write(f"[{time.perf_counter() - t0:6.0f} s] {msg}")

    try:
        # 1. tuning on decay_1m (or the first task), one seed not among the evaluation seeds
        tune_task = tasks.get("decay_1m", next(iter(tasks.values())))
        best = {"ns": 0.99, "lqr": 1e-2, "bang": 1.0}  # the tuning's result on decay_1m, seed 100 (the laws' defaults)
        tuning: dict[str, list[tuple[float, float]]] = {"ns": [], "lqr": [], "bang": []}
        if tune:
            cfg = tune_task.config
            for key, grid, make in (
                ("ns", NS_GRID, lambda v: make_reference("negative_stiffness", cfg, k_ratio=v)),
                ("lqr", LQR_GRID, lambda v: make_reference("clipped_lqr", cfg, effort=v)),
                ("bang", LQR_GRID, lambda v: make_reference("clipped_lqr", cfg, effort=v, clip="bang_bang")),
            ):
                for v in grid:
                    z = score(tune_task, make(v), [tune_seed])["mean"]
                    tuning[key].append((v, z))
                    say(f"tune {key} {v:g}: zeta_eq {z:.5f}")
                best[key] = max(tuning[key], key=lambda p: p[1])[0]
        found["tuning"] = {"task": tune_task.name, "grids": tuning, "best": best}
        bar.write(f"tuned: {best}")

        # 2. every task, every reference
        for name, task in tasks.items():
            cfg = task.config
            c_opt, z_opt = converged_model(cfg).optimal_damper()
            rows: dict[str, Any] = {}
            for label, ref, kw in _rows(c_opt, best):
                rows[label] = r = score(task, make_reference(ref, cfg, **kw), seeds)
                say(
                    f"{name}: {label}: {task.metric} {r['mean']:.5g} [{r['low']:.5g}, {r['high']:.5g}],"
                    f" mean U {r['mean_damping'] / 1e3:.1f} kN s/m"
                )
            passive = {k: v for k, v in rows.items() if k.startswith("passive")}
            sign = 1.0 if task.metric == "zeta_eq" else -1.0
            ref_label = max(passive, key=lambda k: sign * passive[k]["mean"])
            found["tasks"][name] = {"c_opt": c_opt, "zeta_opt_exact": z_opt, "best_passive": ref_label, "rows": rows,
                                    "metric": task.metric, "seconds": task.seconds, "window": task.window}  # fmt: skip
            if out is not None:  # what is measured so far, after each task
                found["wall_s"] = time.perf_counter() - t0
                write(out, found)

        # 3. the ceiling and the costs, on the tuning task
        if "decay_1m" in tasks:
            found["ceiling"] = _ceiling(tasks["decay_1m"], seeds, best, active_grid, say)
    finally:
        bar.close()
    found["wall_s"] = time.perf_counter() - t0
    found["complete"] = True
    if out is not None:
        write(out, found)
    return found


def _rows(c_opt: float, best: dict[str, float]) -> list[tuple[str, str, dict[str, Any]]]:
    """A task's rows, ``(label, make_reference name, keyword arguments)``: zero, the exact passive optimum
    ``c_opt`` and a sweep around it, the paper's laws, the observer laws with the ``best`` tuned gains."""
    rows: list[tuple[str, str, dict[str, Any]]] = [
        ("zero", "zero", {}),
        (f"passive, exact optimum ({c_opt / 1e3:.2f} kN s/m)", "constant", {"damping": c_opt}),
    ]
    for f in (0.5, 0.7, 1.4, 2.0):
        rows.append((f"passive {c_opt * f / 1e3:.2f} kN s/m (sweep)", "constant", {"damping": c_opt * f}))
    return [
        *rows,
        ("control_1_t (paper)", "control_1_t", {}),
        ("control_2_t (paper)", "control_2_t", {}),
        (f"clipped LQR (effort {best['lqr']:g})", "clipped_lqr", {"effort": best["lqr"]}),
        (f"bang-bang LQR (effort {best['bang']:g})", "clipped_lqr", {"effort": best["bang"], "clip": "bang_bang"}),
        (f"clipped negative stiffness (k = {best['ns']:g}/g)", "negative_stiffness", {"k_ratio": best["ns"]}),
    ]


def _ceiling(task: Task, seeds: list[int], best: dict[str, float], grid: Sequence[tuple[float, float]],
             say: Callable[[str], None]) -> dict[str, Any]:  # fmt: skip
    """The active LQG's ``zeta_eq`` for each ``(effort, decay)`` of ``grid`` and at the clipped LQR's gain (what
    clipping costs), and clipped negative stiffness without the noise, the filter and the delay (what each costs)."""
    ceiling = {}
    for effort, decay in grid:
        r = active_lqg(task, effort, decay, seeds)
        ceiling[f"effort {effort:g}, decay {decay:g}/s"] = r
        say(f"active LQG effort {effort:g}, decay {decay:g}/s: zeta_eq {r['mean']:.4f}")
    clip_gain = active_lqg(task, best["lqr"], 0.0, seeds)  # the same LQR gain active and clipped
    say(f"active LQG at the clipped LQR's gain (effort {best['lqr']:g}): zeta_eq {clip_gain['mean']:.5f}")
    costs = {}
    for label, changes in (
        ("none of them (no noise, no filter, no delay)", {"noise": "none", "cutoff_hz": None, "delay_steps": 0}),
        ("without noise", {"noise": "none"}),
        ("without the filter", {"cutoff_hz": None}),
        ("without the delay", {"delay_steps": 0}),
    ):
        cfg = task.config.replace(**changes)
        costs[label] = r = score(task, make_reference("negative_stiffness", cfg, k_ratio=best["ns"]), seeds, cfg)
        say(f"negative stiffness {label}: zeta_eq {r['mean']:.5f}")
    return {"grid": ceiling, "clipped_lqr_gain_active": clip_gain, "costs": costs}


def write(out: Path, found: dict[str, Any]) -> None:
    (out / "semi_active.json").write_text(json.dumps(found, indent=1, default=float))
    (out / "semi_active.md").write_text(report(found))


def report(found: dict[str, Any], rebuilt: str | None = None) -> str:
    """The Markdown report of ``found`` (what :func:`run` measured, or its ``.json``). ``rebuilt``: the command that
    rewrites it from the ``.json`` (``--report-only``), said in the report where the numbers are an old script's."""
    lines = [
        "# Semi-active control of the converged rope against the best classical references\n",
        "Converged plant (200 elements), the env's sensors (l/4, l/2, 3l/4, +-1 cm uniform noise), 10 Hz filter,"
        f" 5-sample delay, decisions every 0.1 s; seeds {found['seeds']} (one episode each), 95% Student-t"
        " intervals over them. Free decays: zeta_eq of q_1 (Theil-Sen fit of the envelope); the resonant task: the"
        " mid-rope amplitude (m; drift = relative change over the window, 0 once steady). Laws on the observer"
        f" tuned on {found['tuning']['task']} with seed {found['tune_seed']}: {found['tuning']['best']}.\n",
    ]
    for name, t in found["tasks"].items():
        ref = t["rows"][t["best_passive"]]["mean"]
        zeta = t["metric"] == "zeta_eq"
        lines.append(f"\n## {name} ({t['seconds']:g} s, window {t['window'][0]:g}-{t['window'][1]:g} s)\n")
        lines.append(
            f"Best passive damper: exact optimum {t['c_opt'] / 1e3:.2f} kN s/m, zeta_1 = {t['zeta_opt_exact']:.5f}"
            f" (exact); the reference below is the best measured passive row, {t['best_passive']}.\n"
        )
        head = "zeta_eq" if zeta else "amplitude (m)"
        ratio = "/ best passive" if zeta else "best passive / this (amplitude reduction)"
        lines.append(
            f"| policy | {head} [95%] | per seed | {ratio} | beats the best passive (intervals apart) |"
            " mean damping (kN s/m) |\n|---|---|---|---|---|---|"
        )
        best = t["rows"][t["best_passive"]]
        for label, r in t["rows"].items():
            apart = r["low"] > best["high"] if zeta else r["high"] < best["low"]
            verdict = "-" if label == t["best_passive"] else ("yes" if apart else "no")
            per = ", ".join(f"{v:.5f}" if zeta else f"{v:.3f}" for v in r["per_seed"])
            if not zeta:
                per += " (drift " + ", ".join(f"{e[0]:+.2f}" for e in r["extra"]) + ")"
            rat = r["mean"] / ref if zeta else (ref / r["mean"] if r["mean"] > 0 else float("inf"))
            fmt = ".5f" if zeta else ".3f"
            lines.append(
                f"| {label} | {r['mean']:{fmt}} [{r['low']:{fmt}}, {r['high']:{fmt}}] | {per} | {rat:.2f} | {verdict} |"
                f" {r['mean_damping'] / 1e3:.1f} |"
            )
    if "ceiling" in found:
        c = found["ceiling"]
        ref = found["tasks"]["decay_1m"]["rows"][found["tasks"]["decay_1m"]["best_passive"]]["mean"]
        lines.append("\n## The ceiling and the costs (decay_1m)\n")
        lines.append("| law | zeta_eq (mean over seeds) | / best passive |\n|---|---|---|")
        for label, r in c["grid"].items():
            lines.append(f"| active LQG, {label} | {r['mean']:.4f} | {r['mean'] / ref:.1f} |")
        g = c["clipped_lqr_gain_active"]
        lines.append(f"| active LQG at the clipped LQR's gain | {g['mean']:.5f} | {g['mean'] / ref:.2f} |")
        for label, r in c["costs"].items():
            lines.append(f"| clipped negative stiffness, {label} | {r['mean']:.5f} | {r['mean'] / ref:.2f} |")
    done = "" if found.get("complete") else " so far (the run goes on)"
    command = found.get("command", SCRIPT)
    lines.append(f"\nMade by `{command}` in {found['wall_s']:.0f} s{done}.\n")
    note = rebuilt_note(found, command, rebuilt)
    lines += [note + "\n"] if note else []
    return "\n".join(lines)
