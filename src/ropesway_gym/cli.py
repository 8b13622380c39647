"""The ``ropesway`` command: ``list``, ``bench``, ``train``, ``sweep``, ``ship``, ``reproduce``, ``study``,
``semi-active``, ``decay-rates``, ``building``, ``car-trip``, ``clone``, ``datasets``, ``curves`` and ``docs``
(``ropesway <command> --help``).

Conventions shared by every subcommand: ``--out`` where results go, ``--quick`` for a smoke run, ``--jobs`` worker
processes, ``--no-progress`` to turn the progress bar off, ``--agent NAME=PATH`` for a user's trained run.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any


def _agent(text: str) -> tuple[str, str]:
    name, sep, path = text.partition("=")
    name = name.strip()
    if not sep or not name or not path:
        raise argparse.ArgumentTypeError(f"--agent {text!r} is not allowed: give NAME=PATH (a run folder)")
    return name, path


def _common(p: argparse.ArgumentParser, out: str) -> None:
    p.add_argument("--out", type=Path, default=Path(out), help=f"where results are written (default: {out})")
    p.add_argument("--quick", action="store_true", help="a smoke run: short episodes, few seeds; ranks nothing")
    p.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1), help="worker processes (default: 2)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def cmd_list(args: argparse.Namespace) -> int:
    """Print the env ids, the benchmark's tasks, the reference policies and the shipped agents."""
    import gymnasium as gym

    import ropesway_gym  # noqa: F401  (registers the ids)
    from ropesway_gym.control.policies import REFERENCES
    from ropesway_gym.experiments.bench import AGENTS_DIR, BENCH, CLASSICAL

    print("Env ids (gymnasium.make):")
    for env_id, spec in gym.registry.items():
        if env_id.startswith("RopeSway"):
            kw = ", ".join(f"{k}={v!r}" for k, v in spec.kwargs.items() if k != "params") or "defaults"
            print(f"  {env_id:28s} {spec.max_episode_steps} decisions; {kw}")
    print("\nBenchmark tasks (ropesway bench --tasks ...):")
    for name, b in BENCH.items():
        print(f"  {name:20s} [{b.model}] {b.task.description}")
    print("\nReference policies (ropesway_gym.control.policies.make_reference):")
    print("  " + ", ".join(REFERENCES) + "  (rows of the benchmark: zero, best passive, " + ", ".join(CLASSICAL) + ")")
    print(f"\nShipped agents ({AGENTS_DIR}):")
    if AGENTS_DIR.is_dir():
        for p in sorted(AGENTS_DIR.glob("*/*_*")):
            if p.is_dir():
                print(f"  {p.parent.name}/{p.name}")
    else:
        print("  none here (they are in the repository's agents/ folder)")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """Run the benchmark of record and write its leaderboard."""
    from ropesway_gym.experiments import bench

    if args.jobs < 1:
        raise SystemExit(f"--jobs={args.jobs} is not allowed: give an integer >= 1")
    if args.report_only:
        import json

        board = bench.Leaderboard.from_dict(json.loads((args.out / "leaderboard.json").read_text()))
    else:
        from ropesway_gym._checks import writable_dir

        seen: dict[str, str] = {}
        for name, path in args.agent:
            if name in seen:
                raise SystemExit(f"--agent {name}={path} is not allowed: the name {name!r} is given twice (also "
                                 f"--agent {name}={seen[name]}); each NAME must be unique")  # fmt: skip
            seen[name] = path
        command = bench.command_line("bench", args.argv)
        made = _missing_dirs(args.out)
        writable_dir("--out", args.out)  # before any work: a folder that cannot be written loses nothing measured
        try:
            board = bench.run(args.tasks, seen, args.quick, args.jobs, not args.no_shipped,
                              progress=not args.no_progress, command=command)  # fmt: skip
        except ValueError as e:
            for d in made:  # refused: the folders --out's check made go again, and nothing is left written
                try:
                    d.rmdir()
                except OSError:
                    break
            raise SystemExit(str(e)) from None
    files = board.write(args.out)
    if args.readme is not None:
        from ropesway_gym.experiments import catalog

        args.readme.write_text(catalog.readme(args.readme.read_text(), {"leaderboard summary": board.summary()}))
        files.append(args.readme)
    text = board.markdown()
    print(text[text.index("## Summary") : text.index("\nTasks: ")])
    print("Written: " + ", ".join(str(f) for f in files))
    return 0


def _missing_dirs(path: Path) -> list[Path]:
    """``path`` and those of its parents that do not exist, deepest first."""
    return [p for p in (path, *path.parents) if not p.exists()]


def cmd_clone(args: argparse.Namespace) -> int:
    """Behaviour cloning and DAgger of clipped negative stiffness, scored on decay_1m (``--family wind``:
    wind_1200s)."""
    from ropesway_gym.experiments import clone

    if args.rounds < 0:
        raise SystemExit(f"--rounds={args.rounds} is not allowed: give an integer >= 0")
    if args.finetune:
        try:
            clone.finetune_report(args.finetune, args.out, args.quick)
        except (ValueError, OSError) as e:
            raise SystemExit(f"--finetune: {e}") from None
        return 0
    variants = args.variants or (["raw", "amplitude"] if args.family == "decay" else ["raw"])
    import torch

    # a [64, 64] network in batches of 1024: a second thread only spins; with the other core busy (the ceiling),
    # round 0 of the wind clone took 1472 s on torch's two threads and 110 s on one (same loss, 0.006973)
    torch.set_num_threads(1)
    clone.run(args.out, variants, args.rounds, seed=args.seed, quick=args.quick, runs=args.runs, family=args.family)
    return 0


def cmd_datasets(args: argparse.Namespace) -> int:
    """Minari datasets of the classical laws; with --clone, behaviour cloning from one and its decay_1m score."""
    from ropesway_gym.experiments import datasets

    if args.episodes < 1:
        raise SystemExit(f"--episodes={args.episodes} is not allowed: give an integer >= 1")
    if args.clone:
        from ropesway_gym.experiments.clone import score

        name = datasets.dataset_id("decay_estimate", "negative_stiffness")
        path = datasets.clone_from_dataset(name, args.runs / "from_dataset")
        s, law = score(path, args.quick), score(None, args.quick)
        print(f"clone of {name}: zeta_eq {s['zeta_eq']:.5f} [{s['low']:.5f}, {s['high']:.5f}] on decay_1m = "
              f"{s['zeta_eq'] / law['zeta_eq']:.2f} of the law ({law['zeta_eq']:.5f}); {path}")  # fmt: skip
        return 0
    datasets.run(args.families, args.policies, args.episodes, args.quick)
    return 0


def cmd_curves(args: argparse.Namespace) -> int:
    """Learning curves and explained variance of training runs."""
    from ropesway_gym.experiments import curves

    try:
        curves.run(args.runs, args.name, args.out)
    except ValueError as e:
        raise SystemExit(str(e)) from None
    return 0


def cmd_docs(args: argparse.Namespace) -> int:
    """The README's generated blocks, the docs' generated pages, the README's picture."""
    from ropesway_gym.experiments import catalog

    if args.readme is None and args.pages is None and args.picture is None:
        raise SystemExit("ropesway docs: give --readme README.md, --pages DIR and/or --picture PATH")
    if args.readme is not None:
        text = args.readme.read_text()
        new = catalog.readme(text)
        if args.check:
            if new != text:
                print(f"{args.readme}: its generated blocks are stale; run ropesway docs --readme {args.readme}")
                return 1
            print(f"{args.readme}: its generated blocks are up to date")
        else:
            args.readme.write_text(new)
            print(f"Written: {args.readme}")
    if args.pages is not None:
        print(f"Written: {len(catalog.write_pages(args.pages))} files under {args.pages}")
    if args.picture is not None:
        catalog.picture(args.picture)
        print(f"Written: {args.picture}")
    return 0


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="ropesway", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("list", help="env ids, benchmark tasks, reference policies, shipped agents")
    p.set_defaults(func=cmd_list)
    p = sub.add_parser("bench", help="the benchmark of record: every controller on the tasks that rank them",
                       description=(__import__("ropesway_gym.experiments.bench", fromlist=["x"]).__doc__ or "")
                       .split("\n\n")[0])  # fmt: skip
    _common(p, "ropesway-results")
    from ropesway_gym.experiments.bench import BENCH

    p.add_argument(
        "--tasks",
        nargs="+",
        choices=list(BENCH),
        default=None,
        metavar="TASK",
        help=f"a subset of the tasks: {', '.join(BENCH)}",
    )
    p.add_argument("--agent", type=_agent, action="append", default=[], metavar="NAME=PATH",
                   help="a trained run (train.py's folder or zoo's layout) as a row, on its plant's tasks")  # fmt: skip
    p.add_argument("--no-shipped", action="store_true", help="without the shipped agents")
    p.add_argument("--report-only", action="store_true", help="rewrite the report from --out's leaderboard.json")
    p.add_argument("--readme", type=Path, default=None, help="also rewrite the generated blocks of this README")
    p.set_defaults(func=cmd_bench)
    p = sub.add_parser("clone", help="behaviour cloning + DAgger of negative stiffness into the agents' network",
                       description=(__import__("ropesway_gym.experiments.clone", fromlist=["x"]).__doc__ or "")
                       .split("\n\n")[0])  # fmt: skip
    _common(p, "ropesway-results")
    from ropesway_gym.experiments.clone import FAMILIES, VARIANTS

    p.add_argument("--family", choices=list(FAMILIES), default="decay",
                   help="decay: RopeSway-DecayEstimate-v0 scored on decay_1m (clone.md); wind: "
                   "RopeSway-WindEstimate-v0 scored on wind_1200s (clone_wind.md)")  # fmt: skip
    p.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=None,
                   help="default: raw amplitude (decay), raw (wind)")  # fmt: skip
    p.add_argument("--rounds", type=int, default=4, help="DAgger rounds after round 0 on the law's states")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--runs", type=Path, default=Path("runs") / "clone", help="where the clones' run folders go")
    p.add_argument("--finetune", type=Path, nargs="+", default=None, metavar="RUN",
                   help="instead: score these fine-tuning runs (train.py folders) and write finetune.md")  # fmt: skip
    p.set_defaults(func=cmd_clone)
    p = sub.add_parser("datasets", help="Minari datasets of the classical laws on the decay and wind families",
                       description=(__import__("ropesway_gym.experiments.datasets", fromlist=["x"]).__doc__ or "")
                       .split("\n\n")[0])  # fmt: skip
    from ropesway_gym.experiments.datasets import FAMILY_TASK, POLICIES

    p.add_argument("--families", nargs="+", choices=list(FAMILY_TASK), default=list(FAMILY_TASK))
    p.add_argument("--policies", nargs="+", choices=list(POLICIES), default=list(POLICIES))
    p.add_argument("--episodes", type=int, default=20, help="episodes per dataset (default 20)")
    p.add_argument("--quick", action="store_true", help="2 episodes of 200 decisions each")
    p.add_argument("--clone", action="store_true", help="instead: clone the decay negative-stiffness dataset, score it")
    p.add_argument("--runs", type=Path, default=Path("runs") / "clone", help="where the clone's run folder goes")
    p.set_defaults(func=cmd_datasets)
    p = sub.add_parser("curves", help="learning curves and the critic's explained variance of training runs",
                       description=(__import__("ropesway_gym.experiments.curves", fromlist=["x"]).__doc__ or "")
                       .split("\n\n")[0])  # fmt: skip
    p.add_argument("runs", type=Path, nargs="+", metavar="RUN", help="train.py run folders")
    p.add_argument("--name", required=True, help="the report's name: curves_<NAME>.{json,md,png}")
    p.add_argument("--out", type=Path, default=Path("ropesway-results"), help="where the report goes")
    p.set_defaults(func=cmd_curves)
    p = sub.add_parser("docs", help="the README's generated blocks and the documentation's generated pages",
                       description=(__import__("ropesway_gym.experiments.catalog", fromlist=["x"]).__doc__ or "")
                       .split("\n\n")[0])  # fmt: skip
    p.add_argument("--readme", type=Path, default=None, help="rewrite this README's generated blocks")
    p.add_argument("--check", action="store_true", help="with --readme: only say whether its blocks are up to date")
    p.add_argument("--pages", type=Path, default=None, help="write the docs' generated pages here (made anew)")
    p.add_argument("--picture", type=Path, default=None, help="draw the README's picture of the rope (needs pygame)")
    p.set_defaults(func=cmd_docs)
    sub.add_parser("train", add_help=False, help="train an SB3 agent (ropesway_gym.rl.training; python train.py)")
    sub.add_parser(
        "sweep",
        add_help=False,
        help="seed grids and hyperparameter searches as Optuna studies (ropesway_gym.experiments.sweep)",
    )
    sub.add_parser(
        "ship", add_help=False, help="a trained run as an agent folder in zoo's layout (ropesway_gym.experiments.ship)"
    )
    sub.add_parser("reproduce", add_help=False,
                   help="the paper's section 4 reproduced (ropesway_gym.experiments.reproduce)")  # fmt: skip
    sub.add_parser("study", add_help=False,
                   help="the learned-agents study: seeds x algorithms x set-ups, rliable's aggregates over runs "
                   "(ropesway_gym.experiments.study)")  # fmt: skip
    for command, what in (
        ("semi-active", "the semi-active laws against the best passive damper; the active ceiling, what limits cost"),
        ("decay-rates", "zeta_eq of the references in a free decay of the converged rope"),
        ("building", "every policy on the building families and the converged rope's wind tasks"),
        ("car-trip", "every policy while the car travels through resonance"),
        ("authority-budget", "the rope's own first-mode damping against the best passive damper, per damper post"),
        ("decay-objective", "the learned agents' training objective against decay_1m's zeta_eq, beside the laws"),
        ("damping-convergence", "the first mode's best damping from the damper against the number of modes"),
        ("converged-plant", "the converged plant's convergence study: the damper's damping against model size"),
    ):
        sub.add_parser(command, add_help=False, help=f"{what} (ropesway_gym.experiments.{OWN_PARSERS[command]})")
    return ap


#: The subcommands with their own parsers, shared with their scripts: the module of
#: ``ropesway_gym.experiments`` whose ``main`` each is.
OWN_PARSERS = {
    "reproduce": "reproduce", "sweep": "sweep", "ship": "ship", "study": "study", "semi-active": "semi_active",
    "decay-rates": "decay_rates", "building": "building", "car-trip": "car_trip",
    "authority-budget": "authority_budget", "decay-objective": "decay_objective",
    "damping-convergence": "damping_convergence", "converged-plant": "converged_plant",
}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["train"]:  # its own parser, shared with python train.py
        from ropesway_gym.rl.training import main as train

        train(argv[1:])
        return 0
    if argv[:1] and argv[0] in OWN_PARSERS:  # their own parsers, shared with their scripts
        run = __import__(f"ropesway_gym.experiments.{OWN_PARSERS[argv[0]]}", fromlist=["main"]).main
        code = run(argv[1:])  # an exit code, or None, or (semi-active, decay-rates) what it measured
        return code if isinstance(code, int) else 0
    args = parser().parse_args(argv)
    args.argv = argv[1:]
    result: Any = args.func(args)
    return int(result or 0)


if __name__ == "__main__":
    raise SystemExit(main())
