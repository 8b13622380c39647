"""Equivalent first-mode damping of the reference policies in a free decay of the converged rope.

The paper's test-1 start on the converged plant (``c_p = 0``, ``l_dp = 1 m``), with the env's sensors, noise,
10 Hz filter and 5-sample delay, for ``--seconds`` (600); ``zeta_eq`` of each episode is the decay rate of the
first mode's envelope (``ropesway_gym.evaluation.metrics.equivalent_damping``, fitted over ``--window``: the task's
metric, :func:`ropesway_gym.evaluation.episodes.score_task`), against the best passive damper's exact modal ratio
(``ConvergedRopeModel.optimal_damper``). Writes ``baselines/results/decay_rates.md`` (``--out``) and prints it.

    ropesway decay-rates [--seeds 0 1 2] [--seconds 600] [--window 50 550] [--elements 200]

``python baselines/decay_rates.py`` is the same command.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import numpy as np

from ropesway_gym._checks import writable_dir
from ropesway_gym.control.policies import make_reference
from ropesway_gym.evaluation.episodes import score_task
from ropesway_gym.evaluation.tasks import Task
from ropesway_gym.experiments.active import converged_model
from ropesway_gym.experiments.bench import command_line, progress_bar, study_flags


def decay_task(seconds: float = 600.0, window: tuple[float, float] = (50.0, 550.0), elements: int = 200) -> Task:
    """The free decay of this study: the paper's test 1 (``scenario="free_vibration"``) on the converged plant of
    ``elements``, scored by ``zeta_eq`` over ``window``."""
    kwargs = {"scenario": "free_vibration", "plant": "converged", "n_elements": elements}
    return Task("decay_rates", "test 1's free decay on the converged plant", kwargs, seconds, "zeta_eq", window)


def main(argv: list[str] | None = None) -> dict[str, list[float]]:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--seconds", type=float, default=600.0)
    ap.add_argument("--window", type=float, nargs=2, default=[50.0, 550.0])
    ap.add_argument("--elements", type=int, default=200)
    study_flags(ap)
    argv = sys.argv[1:] if argv is None else argv
    args = ap.parse_args(argv)
    command = command_line("decay-rates", argv)
    if not 0 <= args.window[0] < args.window[1] <= args.seconds:
        raise SystemExit(f"--window={args.window} is not allowed: it must lie in [0, --seconds = {args.seconds}]")
    out = writable_dir("--out", args.out)
    task = decay_task(args.seconds, tuple(args.window), args.elements)
    config = task.config
    c_opt, zeta = converged_model(config).optimal_damper()
    rows, found = [], {}
    t0 = time.perf_counter()
    policies: tuple[tuple[str, str, dict[str, Any]], ...] = (
        (f"best passive damper ({c_opt / 1e3:.2f} kN s/m)", "constant", {"damping": c_opt}),
        ("control_1_t (paper)", "control_1_t", {}),
        ("control_2_t (paper)", "control_2_t", {}),
        ("zero", "zero", {}),
    )
    bar = progress_bar(not args.no_progress, unit="policy")
    bar.reset(total=len(policies))
    bar.set_description("decay rates")
    try:
        for label, name, kw in policies:
            r = score_task(task, make_reference(name, config, **kw), args.seeds)
            found[label] = r.values.tolist()
            cells = ", ".join(f"{z:.5f} [{lo:.5f}, {hi:.5f}]" for z, (lo, hi) in zip(r.values, r.extra, strict=True))
            line = f"| {label} | {cells} | {np.mean(r.values) / zeta:.2f} | {np.mean(r.mean_damping) / 1e3:.1f} |"
            bar.update()
            bar.write(line)
            rows.append(line)
    finally:
        bar.close()
    text = (
        "# Free decay of the converged rope: equivalent first-mode damping\n\n"
        f"Test-1 start, converged plant ({args.elements} elements), c_p = 0, l_dp = 1 m, the env's sensors, noise,"
        f" filter and delay; {args.seconds:g} s, fitted over {args.window[0]:g}-{args.window[1]:g} s; seeds"
        f" {args.seeds}. The best passive damper's exact modal ratio is {zeta:.5f} at {c_opt:.0f} N s/m.\n\n"
        "| policy | zeta_eq per seed [95% interval] | / best passive | mean damping (kN s/m) |\n|---|---|---|---|\n"
        + "\n".join(rows)
        + f"\n\nMade by `{command}` in {time.perf_counter() - t0:.0f} s.\n"
    )
    (out / "decay_rates.md").write_text(text)
    print(text)
    return found
