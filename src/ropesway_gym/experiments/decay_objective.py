"""Where the learned agents' free decays fall behind clipped negative stiffness: the training objective against the
task's metric, on ``decay_1m`` (the converged rope, ``c_p = 0``, the damper 1 m above the car).

For each policy it prints

- its return on the learned study's validation episodes of a set-up (``--setup``, default ``decay_estimate``:
  200-s random free decays, ``reward="decay_rate"``), with the default effort term and without it;
- on the task's own held-out episodes (600 s from the paper's test-1 start; the first ``--episodes`` seeds of
  ``ropesway_gym.experiments.study.DECAY_TEST``), the energy's decay rate per decision (the ``decay_rate`` reward
  without the effort term: a first-mode damping ratio in percent) averaged over the segments ``--segments`` (s), and
  ``zeta_eq``, the task's score (the first mode's envelope over 50-550 s).

Policies: the references ``negative_stiffness`` and ``best passive`` (the task's optimal constant damper), and any
agent directories given (``load_agent``; a run directory's ``best_model.zip``, as the study scores it; an agent
trained with ``residual=True`` is run on the residual env).

    ropesway decay-objective [agents/ppo_lstm/RopeSway-DecayEstimate-v0_1 ...] [--setup decay_estimate]
                             [--episodes 4] [--segments 0 50 200 400 600]

``python baselines/decay_objective.py`` is the same command.
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path
from typing import Any

import numpy as np

from ropesway_gym.config import plant_model
from ropesway_gym.control.policies import make_reference
from ropesway_gym.evaluation.episodes import config_and_steps, rollout, score_task
from ropesway_gym.evaluation.tasks import get_task
from ropesway_gym.experiments import study
from ropesway_gym.rl.agents import load_agent, run_files


def agent_kwargs(path: Path) -> dict[str, Any]:
    """The env kwargs an agent was trained with that change what its actions mean (``residual``)."""
    return {"residual": True} if run_files(path).env_kwargs.get("residual") else {}


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """``ropesway decay-objective``'s arguments."""
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("agents", nargs="*", type=Path, help="agent directories (load_agent)")
    ap.add_argument("--setup", "--plant", dest="setup", default="decay_estimate", choices=study.DECAY_SETUPS,
                    help="the study's set-up whose validation episodes score the returns (--plant: the old "
                    "spelling)")  # fmt: skip
    ap.add_argument("--episodes", type=int, default=4)
    ap.add_argument("--segments", nargs="+", type=float, default=[0.0, 50.0, 200.0, 400.0, 600.0])
    args = ap.parse_args(argv)
    if args.episodes < 1:
        ap.error(f"--episodes={args.episodes} is not allowed: --episodes must be >= 1")
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    task = get_task("decay_1m")
    val_config, val_steps = config_and_steps(study.train_env_kwargs(args.setup))
    val_config = val_config.replace(residual=False)
    val_seeds = list(range(study.VALIDATION[0], study.VALIDATION[0] + study.VALIDATION[1]))
    test_config = task.config.replace(estimate=True)
    test_seeds = list(range(study.DECAY_TEST[0], study.DECAY_TEST[0] + args.episodes))
    c_best = float(plant_model(test_config).optimal_damper()[0])  # type: ignore[union-attr]
    policies: dict[str, tuple[Any, dict[str, Any]]] = {
        "negative stiffness": (make_reference("negative_stiffness", test_config), {}),
        f"best passive ({c_best / 1e3:.3g} kN s/m)": (make_reference("constant", test_config, damping=c_best), {}),
    }
    for path in args.agents:
        best = path / "best_model.zip"  # a run directory: its best model by validation, as the study scores it
        policies[str(path)] = (
            load_agent(path, **({"model_file": best.name} if best.exists() else {})),
            agent_kwargs(path),
        )
    edges = np.asarray(args.segments)
    decisions = np.round(edges / test_config.decision_period).astype(int)
    print(f"validation episodes of {args.setup}: seeds {val_seeds[0]}+ ({len(val_seeds)}), {val_steps} decisions")
    print(f"test: decay_1m, seeds {test_seeds[0]}+ ({len(test_seeds)}); segments {edges.tolist()} s")
    for name, (policy, kw) in policies.items():
        returns = []
        for w in (val_config.ctrl_cost_weight, 0.0):
            r = rollout(policy, val_config.replace(ctrl_cost_weight=w, **kw), val_seeds, val_steps, ())
            returns.append(float(np.nansum(r.traces["reward"], axis=0).mean()))
        cfg = test_config.replace(reward="decay_rate", ctrl_cost_weight=0.0, **kw)
        r = rollout(policy, cfg, test_seeds, task.steps, ("damping",))
        rates = [float(np.nanmean(r.traces["reward"][a:b])) for a, b in itertools.pairwise(decisions)]
        sc = score_task(task, policy, test_seeds, test_config.replace(**kw))
        print(
            f"{name}: validation return {returns[0]:.1f} ({returns[1]:.1f} without the effort term); decay_1m: "
            f"decay rate per segment (%) {' '.join(f'{x:.3f}' for x in rates)}, zeta_eq {np.mean(sc.values):.5f}, "
            f"mean U {np.mean(sc.mean_damping) / 1e3:.0f} kN s/m",
            flush=True,
        )


if __name__ == "__main__":
    main()
