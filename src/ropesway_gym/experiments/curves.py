"""Learning curves of training runs, and whether they rise (issue 30, item 4): per run the validation return at every
validation (``learning_curve.csv``, train.py's fixed validation episodes), the best and the final one, whether the
final model is within the validation noise of the best, and the value function's explained variance over training
(``train/explained_variance`` of the run's TensorBoard log; ``1 - Var[return - value] / Var[return]`` over each
rollout, SB3's definition: 1 a perfect critic, 0 no better than a constant, below 0 worse).

``ropesway curves RUN [RUN ...] --name NAME [--out ropesway-results]`` writes ``curves_<NAME>.{json,md,png}``.

The noise: the same ``n`` episodes are validated each time, so the difference between two validations is paired,
episode by episode. With the run's per-episode returns (train.py's ``evaluations.npz``, SB3's ``EvalCallback``
layout) the noise is the paired standard error ``std(best_i - final_i) / sqrt(n)``; without them (a run of before
Dec 2026, or one whose file does not match its curve), the final validation's own standard error ``std / sqrt(n)``,
an upper bound for similar policies. "Within noise" means ``best - final <= 2`` of these. Where episodes differ
far more than policies do (the wind: 300-s episodes whose returns spread over +-1800), only the paired one can tell:
on ``wind_clone_final``'s s1 the fall from 255.5 to -211.7 is within 2 unpaired standard errors (1131) and not
within 2 paired ones.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ropesway_gym._checks import require
from ropesway_gym.experiments.stamp import describe, stamp


def validation_curve(run: Path) -> list[dict[str, float]]:
    """A run's validations: ``timesteps``, ``mean_return``, ``std_return`` (train.py's ``learning_curve.csv``)."""
    path = run / "learning_curve.csv"
    require(path.is_file(), "run", str(run), "a train.py run folder with its learning_curve.csv")
    with path.open() as fh:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def scalars(run: Path, tag: str) -> list[tuple[int, float]]:
    """``(step, value)`` of a TensorBoard scalar in the run's ``tb/`` log (empty if there is none)."""
    files = sorted((run / "tb").glob("**/events.out.tfevents.*")) if (run / "tb").is_dir() else []
    if not files:
        return []
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out: dict[int, float] = {}
    for f in files:
        acc = EventAccumulator(str(f), size_guidance={"scalars": 0})
        acc.Reload()
        if tag in acc.Tags().get("scalars", []):
            out |= {int(e.step): float(e.value) for e in acc.Scalars(tag)}
    return sorted(out.items())


def episodes_per_validation(run: Path) -> int:
    """The run's ``n_eval_episodes`` (its ``config.yml``'s hyperparameters; train.py's default 10)."""
    import yaml

    cfg = yaml.safe_load((run / "config.yml").read_text()) if (run / "config.yml").is_file() else {}
    return int(((cfg or {}).get("hyperparams") or {}).get("n_eval_episodes", 10))


def episode_returns(run: Path, curve: Sequence[dict[str, float]]) -> NDArray[np.float64] | None:
    """Per validation of ``curve``, its episodes' returns (``evaluations.npz``), or None when the run has no such
    file or it does not hold the curve's validations (the same steps, episodes averaging to the curve's means)."""
    path = run / "evaluations.npz"
    if not path.is_file():
        return None
    with np.load(path) as f:
        steps, results = f["timesteps"], f["results"]
    if len(steps) != len(curve) or results.ndim != 2:
        return None
    for row, t, r in zip(curve, steps, results, strict=True):
        if int(t) != int(row["timesteps"]) or not math.isclose(float(np.mean(r)), row["mean_return"], rel_tol=1e-4,
                                                                abs_tol=1e-3):  # fmt: skip
            return None
    return np.asarray(results, dtype=np.float64)


def run_summary(run: Path) -> dict[str, Any]:
    """One run's curve and its verdict."""
    curve = validation_curve(run)
    require(len(curve) >= 2, "run", str(run), "a run with at least two validations")
    n = episodes_per_validation(run)
    i_best = max(range(len(curve)), key=lambda i: curve[i]["mean_return"])
    best, final = curve[i_best], curve[-1]
    per_episode = episode_returns(run, curve)
    if per_episode is not None and len(per_episode[-1]) >= 2:
        diff = per_episode[i_best] - per_episode[-1]
        se = float(np.std(diff, ddof=1) / math.sqrt(len(diff)))
    else:
        se = final["std_return"] / math.sqrt(n)
    ev = scalars(run, "train/explained_variance")
    return {
        "run": str(run), "episodes": n, "curve": curve,
        "first": curve[0]["mean_return"], "best": best["mean_return"], "best_step": best["timesteps"],
        "final": final["mean_return"], "final_step": final["timesteps"], "standard_error": se,
        "paired": per_episode is not None,
        "within_noise": best["mean_return"] - final["mean_return"] <= 2 * se,
        "rises": final["mean_return"] >= curve[0]["mean_return"],
        "explained_variance": ev,
    }  # fmt: skip


def summarise(runs: Sequence[Path], name: str) -> dict[str, Any]:
    rows = [run_summary(Path(r)) for r in runs]
    return {"name": name, "stamp": stamp(), "runs": rows,
            "within_noise": sum(r["within_noise"] for r in rows), "rise": sum(r["rises"] for r in rows)}  # fmt: skip


def markdown(result: dict[str, Any]) -> str:
    rows = result["runs"]
    lines = [
        f"# Learning curves: {result['name']}",
        "",
        f"Made by `ropesway curves {' '.join(r['run'] for r in rows)} --name {result['name']}` on "
        f"{describe(result['stamp'])}. Validation return: train.py's fixed validation episodes; noise: the paired "
        "standard error of best - final over those episodes (s.e. paired), or without the run's per-episode "
        "returns the final validation's own, std / sqrt(episodes) (s.e.); within noise: best - final <= 2 of it. "
        "Explained variance: SB3's `train/explained_variance` of the value function over each rollout (1 a perfect "
        "critic, 0 no better than a constant).",
        "",
        f"**{result['rise']} of {len(rows)} runs end at or above their first validation; {result['within_noise']} of "
        f"{len(rows)} end within the noise of their best.**",
        "",
        "| run | first | best (step) | final (step) | best - final | 2 s.e. | within noise | explained variance: "
        "first, min, last |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ev = [v for _, v in r["explained_variance"]]
        evs = f"{ev[0]:.2f}, {min(ev):.2f}, {ev[-1]:.2f}" if ev else "-"
        lines.append(
            f"| `{r['run']}` | {r['first']:.1f} | {r['best']:.1f} ({r['best_step']:.0f}) | {r['final']:.1f} "
            f"({r['final_step']:.0f}) | {r['best'] - r['final']:.1f} | {2 * r['standard_error']:.1f}"
            f"{' (paired)' if r.get('paired') else ''} | "
            f"{'yes' if r['within_noise'] else 'no'} | {evs} |"
        )
    lines += ["", f"![curves](curves_{result['name']}.png)", ""]
    return "\n".join(lines)


def figure(result: dict[str, Any], path: Path) -> None:
    from ropesway_gym.experiments.figures import legend_below, pyplot

    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(11, 3.8))
    for k, r in enumerate(result["runs"]):
        label = Path(r["run"]).name
        t = [c["timesteps"] for c in r["curve"]]
        m = [c["mean_return"] for c in r["curve"]]
        ax[0].plot(t, m, "o-", ms=3, color=f"C{k}", label=label)
        if r["explained_variance"]:
            s, v = zip(*r["explained_variance"], strict=True)
            ax[1].plot(s, v, "o-", ms=3, color=f"C{k}", label=label)
    ax[0].set_xlabel("env steps")
    ax[0].set_ylabel("validation return (mean over episodes)")
    ax[0].set_title("validation return per run")
    ax[1].axhline(0.0, color="0.3", lw=0.8)
    ax[1].set_xlabel("env steps")
    ax[1].set_ylabel("explained variance (1)")
    ax[1].set_title("value function's explained variance per run")
    fig.suptitle(f"Learning curves: {result['name']}")
    fig.tight_layout()
    legend_below(fig, ax[0], ncol=min(len(result["runs"]), 6))
    fig.savefig(path)
    plt.close(fig)


def run(runs: Sequence[Path], name: str, out: Path) -> dict[str, Any]:
    """Summarise ``runs`` and write ``curves_<name>.{json,md,png}`` to ``out``."""
    require(bool(runs), "runs", list(runs), "at least one run folder")
    require(name.replace("_", "").isalnum(), "name", name, "letters, digits and underscores")
    result = summarise(runs, name)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"curves_{name}.json").write_text(json.dumps(result, indent=1) + "\n")
    (out / f"curves_{name}.md").write_text(markdown(result))
    try:
        figure(result, out / f"curves_{name}.png")
    except ImportError:
        pass
    print(markdown(result))
    return result
