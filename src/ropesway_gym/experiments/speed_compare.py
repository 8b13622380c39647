"""Speed where users feel it, against an earlier commit: single env against Pendulum-v1, native vector env against
CartPoleVectorEnv, time to the first step, and PPO through rl-baselines3-zoo's path and through ``ropesway train``.

Run: ``python -m ropesway_gym.experiments.speed_compare [--before REV] [--quick] [--timesteps N]`` (``python
baselines/bench_speed.py`` is the same command). Every figure of one checkout is measured in fresh processes under its
package (``ropesway_gym.experiments.speed``); ``--before`` checks ``REV`` out into a temporary worktree and measures
it the same way, so the two columns come from one run on one machine.
Throughputs are medians of interleaved rounds: each figure and its reference (Pendulum-v1, CartPoleVectorEnv) see
the same load. Nothing is asserted: the figures are printed.
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
from pathlib import Path
from typing import Any

from ropesway_gym._paths import REPO
from ropesway_gym.experiments import speed
from ropesway_gym.experiments.stamp import machine

#: The checkout measured as "this checkout" (its ``src``), and where ``--before``'s worktree is made from.
ROOT = REPO


def measure(name: str, src: Path, root: Path, args: argparse.Namespace) -> dict[str, Any]:
    print(f"# {name}: measuring ({src})", flush=True)
    out: dict[str, Any] = {"rates": speed.probe(src, args.seconds, args.rounds)}
    for key, value in out["rates"].items():
        print(f"  {key}: {value:,.0f} env-steps/s", flush=True)
    out["import numba"] = min(speed.import_numba(src) for _ in range(3))
    print(f"  import numba: {out['import numba']:.2f} s", flush=True)
    with tempfile.TemporaryDirectory() as cold:
        for plant in ("paper", "converged"):
            speed.first_step(src, plant)  # warms the default cache
            out[f"first/{plant}/warm"] = speed.first_step(src, plant)
            out[f"first/{plant}/cold"] = speed.first_step(src, plant, Path(cold) / plant)
            print(f"  first step {plant}: warm {out[f'first/{plant}/warm']}, cold {out[f'first/{plant}/cold']}",
                  flush=True)  # fmt: skip
    if args.timesteps:
        conf = root / "agents" / "hyperparams" / "ppo.yml"
        for path in ("zoo", "native", "null"):
            out[f"ppo/{path}"] = speed.ppo_wall(src, path, args.timesteps, conf)
            print(f"  PPO {args.timesteps} steps, {path}: {out[f'ppo/{path}']:.1f} s", flush=True)
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    ap.add_argument("--before", default=None, metavar="REV", help="also measure this git revision (e.g. fc39607)")
    ap.add_argument("--quick", action="store_true", help="0.3-s rounds, PPO 10k steps")
    ap.add_argument("--timesteps", type=int, default=None, help="PPO steps per path (default 100000; 0: skip)")
    args = ap.parse_args(argv)
    args.seconds, args.rounds = (0.3, 3) if args.quick else (1.0, 5)
    if args.timesteps is None:
        args.timesteps = 10_000 if args.quick else 100_000
    if args.timesteps < 0:
        ap.error(f"--timesteps={args.timesteps} is not allowed: --timesteps must be >= 0")
    columns = {"this checkout": measure("this checkout", ROOT / "src", ROOT, args)}
    if args.before:
        with tempfile.TemporaryDirectory() as tmp:
            tree = Path(tmp) / "before"
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), args.before], check=True,
                           capture_output=True)  # fmt: skip
            try:
                columns = {args.before: measure(args.before, tree / "src", tree, args), **columns}
            finally:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=False)
    names = list(columns)
    print()
    print(f"## Speed ({machine()})")
    print()
    print("| figure | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))

    def row(label: str, cell: Any) -> None:
        print(f"| {label} | " + " | ".join(cell(columns[n]) for n in names) + " |")

    r = lambda c, k: c["rates"][k]  # noqa: E731
    row("single env, paper plant / Pendulum-v1",
        lambda c: f"{r(c, 'single/RopeSway-v0 paper') / r(c, 'single/Pendulum-v1'):.2f}x")  # fmt: skip
    row("single env, converged plant / Pendulum-v1",
        lambda c: f"{r(c, 'single/RopeSway-v0 converged') / r(c, 'single/Pendulum-v1'):.2f}x")  # fmt: skip
    row("single env, paper plant (env-steps/s)", lambda c: f"{r(c, 'single/RopeSway-v0 paper'):,.0f}")
    for key, label in (("RopeSway-DecayEstimate-v0", "RopeSway-DecayEstimate-v0 (the observer's features)"),
                       ("RopeSway-v0 car_trip", "moving car (numpy path)"),
                       ("RopeSway-BuildingVariants-v0", "rope variants (numpy path)")):  # fmt: skip
        row(f"single env, {label} / Pendulum-v1",
            lambda c, k=key: f"{r(c, 'single/' + k) / r(c, 'single/Pendulum-v1'):.3f}x"
            if "single/" + k in c["rates"] else "-")  # fmt: skip
    for n in (1, 64, 1024):
        ratio = lambda c, n=n: r(c, f"vector/RopeSwayVectorEnv {n}") / r(c, f"vector/CartPoleVectorEnv {n}")  # noqa: E731
        row(f"native vector env, {n} envs / CartPoleVectorEnv", lambda c, f=ratio: f"{f(c):.2f}x")
    row("native vector env, 1024 envs (env-steps/s)", lambda c: f"{r(c, 'vector/RopeSwayVectorEnv 1024'):,.0f}")
    row("import numba alone, fresh process (s): the floor of a first step", lambda c: (
        f"{c['import numba']:.2f}" if "import numba" in c else "-"))  # fmt: skip
    for plant in ("paper", "converged"):
        row(f"import ropesway_gym beyond gymnasium (s), then first step of {plant}: warm cache",
            lambda c, p=plant: "{:.2f} + {:.2f}".format(*c[f"first/{p}/warm"]))  # fmt: skip
        row(
            f"the same, numba's cache empty ({plant})",
            lambda c, p=plant: "{:.2f} + {:.2f}".format(*c[f"first/{p}/cold"]),
        )
    if args.timesteps:
        for path, label in (("zoo", "zoo path"), ("native", "native path"),
                            ("null", "zoo path on a zero-cost env (the floor)")):  # fmt: skip
            row(f"PPO {args.timesteps:,} steps, {label} (s)",
                lambda c, p=path: f"{c[f'ppo/{p}']:.0f}" if f"ppo/{p}" in c else "-")  # fmt: skip


if __name__ == "__main__":
    main()
