"""Equivalent first-mode damping of the reference policies in a free decay of the converged rope.

The paper's test-1 start on the converged plant (``c_p = 0``, ``l_dp = 1 m``), with the env's sensors, noise,
10 Hz filter and 5-sample delay, for ``--seconds`` (600); ``zeta_eq`` of each episode is the decay rate of the
first mode's envelope (``ropesway_gym.evaluation.metrics.equivalent_damping``, fitted over ``--window``), against the
best
passive damper's exact modal ratio. Writes ``baselines/results/decay_rates.md`` (``--out``) and prints it.

    python baselines/decay_rates.py [--seeds 0 1 2] [--seconds 600] [--window 50 550]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from ropesway_gym._checks import writable_dir
from ropesway_gym.config import EnvConfig
from ropesway_gym.control.policies import make_reference
from ropesway_gym.evaluation.episodes import rollout
from ropesway_gym.evaluation.metrics import equivalent_damping
from ropesway_gym.physics.converged import ConvergedRopeModel

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> dict[str, list[float]]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--seconds", type=float, default=600.0)
    ap.add_argument("--window", type=float, nargs=2, default=[50.0, 550.0])
    ap.add_argument("--elements", type=int, default=200)
    ap.add_argument("--out", type=Path, default=ROOT / "baselines" / "results")
    args = ap.parse_args(argv)
    if not 0 <= args.window[0] < args.window[1] <= args.seconds:
        raise SystemExit(f"--window={args.window} is not allowed: it must lie in [0, --seconds = {args.seconds}]")
    out = writable_dir("--out", args.out)
    config = EnvConfig(scenario="free_vibration", plant="converged", n_elements=args.elements)
    model = ConvergedRopeModel(config.rope, args.elements)
    c_opt, zeta = model.optimal_damper()
    w1 = 2 * np.pi * model.natural_frequencies[0]
    steps = round(args.seconds / config.decision_period)
    t = config.decision_period * np.arange(1, steps + 1)
    rows, found = [], {}
    t0 = time.perf_counter()
    for label, name, kw in (
        (f"best passive damper ({c_opt / 1e3:.2f} kN s/m)", "constant", {"damping": c_opt}),
        ("control_1_t (paper)", "lyapunov", {}),
        ("control_2_t (paper)", "reconstruction", {}),
        ("zero", "zero", {}),
    ):
        run = rollout(make_reference(name, config, **kw), config, args.seeds, steps, keys=("q", "damping"))
        fits = [equivalent_damping(t, run.traces["q"][:, i, 0], w1, tuple(args.window)) for i in range(len(args.seeds))]
        z = [f.zeta_eq for f in fits]
        found[label] = z
        cells = ", ".join(f"{f.zeta_eq:.5f} [{f.low:.5f}, {f.high:.5f}]" for f in fits)
        line = f"| {label} | {cells} | {np.mean(z) / zeta:.2f} | {np.nanmean(run.traces['damping']) / 1e3:.1f} |"
        print(line, flush=True)
        rows.append(line)
    text = (
        "# Free decay of the converged rope: equivalent first-mode damping\n\n"
        f"Test-1 start, converged plant ({args.elements} elements), c_p = 0, l_dp = 1 m, the env's sensors, noise,"
        f" filter and delay; {args.seconds:g} s, fitted over {args.window[0]:g}-{args.window[1]:g} s; seeds"
        f" {args.seeds}. The best passive damper's exact modal ratio is {zeta:.5f} at {c_opt:.0f} N s/m.\n\n"
        "| policy | zeta_eq per seed [95% interval] | / best passive | mean damping (kN s/m) |\n|---|---|---|---|\n"
        + "\n".join(rows)
        + f"\n\nMade by `python baselines/decay_rates.py` in {time.perf_counter() - t0:.0f} s.\n"
    )
    (out / "decay_rates.md").write_text(text)
    print(text)
    return found


if __name__ == "__main__":
    main()
