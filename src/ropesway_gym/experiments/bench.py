"""The benchmark of record (``ropesway bench``): which controller damps the rope best, where controllers differ.

:data:`BENCH` names the tasks. On the paper's 2-mode model (labelled so: the 2-mode model overstates the damper,
``shared/notes/physics.md``) the paper's two tests and two held-out scenario sets; on the converged rope (200 finite
elements) the free decay ``decay_1m``, the resonant ``resonant_lowcp_1m``, sustained wind ``wind_1200s``, wind held
out of the wind agents' training ``wind_heldout_1200s``, the held-out building family and a car trip through
resonance. Each task is run, one deterministic episode per test seed, by every row:

* ``zero`` (damper off) and the **best passive damper**, the constant coefficient that scores best on the task's
  validation seeds (a sweep in quarter decades from 1 kN s/m to ``c_max``, refined around its best; never on test
  seeds);
* the paper's ``control_1_t`` and ``control_2_t``; clipped LQR and clipped negative stiffness on the Kalman
  observer (:mod:`ropesway_gym.control.observer`, gains tuned on ``decay_1m``); on ``decay_1m`` the active bound, an
  unclipped LQG force at the damper point (:mod:`ropesway_gym.experiments.active`);
* per algorithm, the best shipped agent (``agents/<algo>/<family id>_1``) of those trained for the task's family,
  chosen on the validation seeds, run with the observation it was trained with (its ``estimate``, ``n_history``, ...:
  :data:`INTERFACE`);
* any user's run given with ``--agent NAME=PATH``, on the tasks of the plant it was trained on.

Scores: the task's metric per episode (:func:`ropesway_gym.evaluation.episodes.score_task`): ``zeta_eq`` of a free decay
(higher is better), the steady amplitude or RMS of a forced rope, the RMS sway of a paper-plant episode (m, lower is
better); its mean over the test episodes with a 95% Student-t interval; the mean damping applied; and a
**normalised score**, 0 for ``zero`` and 1 for the best passive damper (D4RL's convention), with a 95% interval paired
by episode against the best passive damper (:func:`normalise`). :func:`run` returns a :class:`Leaderboard`, which
writes JSON, Markdown and a figure.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ropesway_gym._checks import require
from ropesway_gym._paths import AGENTS, RESULTS
from ropesway_gym.config import EnvConfig
from ropesway_gym.evaluation.stats import mean_interval
from ropesway_gym.evaluation.tasks import TASKS, Task
from ropesway_gym.experiments.stamp import describe, stamp

#: The repository's shipped agents (``agents/`` beside ``src/``), when the package runs from a checkout.
AGENTS_DIR = AGENTS
#: What an agent sees and how its action maps to damping: the keys of its training env that it is run with on a
#: task. None of them changes the rope, its excitation, sensors or actuator.
INTERFACE = (
    "observation", "n_history", "estimate", "estimate_scale", "residual", "action_space", "action_decades", "c_max",
)  # fmt: skip
#: Constant dampers of the passive sweep, N s/m: quarter decades from 1 kN s/m to 1 MN s/m.
SWEEP = tuple(float(c) for c in np.round(10.0 ** np.arange(3.0, 6.01, 0.25), 1))
#: The classical rows: label -> (``make_reference`` name, keyword arguments).
CLASSICAL: dict[str, tuple[str, dict[str, Any]]] = {
    "control_1_t": ("control_1_t", {}),
    "control_2_t": ("control_2_t", {}),
    "clipped LQR": ("clipped_lqr", {}),
    "negative stiffness": ("negative_stiffness", {}),
}
#: The active bound's LQR weights tried on the validation seeds: ``(effort, decay rate 1/s)``
#: (:func:`ropesway_gym.experiments.active.active_lqg`).
ACTIVE_GRID = ((1e-6, 0.0), (1e-8, 0.0), (1e-6, 0.05))
#: Zoo's algorithm folders of the shipped agents, and their labels.
ALGO_LABELS = {"ppo": "PPO", "sac": "SAC", "tqc": "TQC", "ppo_lstm": "RecurrentPPO"}


@dataclass(frozen=True)
class BenchTask:
    """A task of the benchmark of record.

    Attributes:
        task: the env's arguments, episode length, metric and window (:class:`ropesway_gym.evaluation.tasks.Task`).
        model: which rope model, for the tables (``"paper (2 modes)"`` or ``"converged"``).
        validation: ``(first seed, episodes)`` that tune the passive damper and choose the agents.
        test: ``(first seed, episodes)`` that are scored. Disjoint from training (seeds from 0) and validation.
        agents: per algorithm (zoo's folder name), the shipped agents trained for this task's family, as paths
            under the agents folder; the best on the validation seeds is the algorithm's row.
        quick: the task shortened for ``--quick`` (a smoke run: its numbers rank nothing).
        active: whether the active bound (:func:`ropesway_gym.experiments.active.active_lqg`) is a row: defined on a
        free
            decay of the converged rope.
    """

    task: Task
    model: str
    validation: tuple[int, int]
    test: tuple[int, int]
    agents: dict[str, tuple[str, ...]] = field(default_factory=dict, hash=False)
    quick: Task | None = None
    active: bool = False

    @property
    def name(self) -> str:
        return self.task.name

    @property
    def higher_is_better(self) -> bool:
        return self.task.metric == "zeta_eq"

    def seeds(self, which: str, quick: bool = False) -> list[int]:
        first, n = self.validation if which == "validation" else self.test
        return list(range(first, first + (min(n, 2 if which == "test" else 1) if quick else n)))

    def run_task(self, quick: bool = False) -> Task:
        return self.quick if quick and self.quick is not None else self.task


def _paper(name: str, description: str, scenario: str, test_seed: int, episodes: int = 20) -> BenchTask:
    """A task on the paper's 2-mode plant, 2000 decisions (200 s) as the env's default episode, scored by the RMS
    mid-rope sway over the whole episode."""
    task = Task(name, description, {"scenario": scenario}, 200.0, "steady_rms", (0.0, 200.0))
    return BenchTask(task, "paper (2 modes)", (10_000, 5), (test_seed, episodes), PAPER_AGENTS,
                     task.with_seconds(40.0, (0.0, 40.0)))  # fmt: skip


def _converged(name: str, description: str, scenario: str, test_seed: int, episodes: int, agents: Any) -> BenchTask:
    """A scenario on the converged rope (Table 1's, ``c_p`` the scenario's), 200 s, RMS mid-rope sway."""
    kwargs = {"scenario": scenario, "plant": "converged", "n_elements": 200}
    task = Task(name, description, kwargs, 200.0, "steady_rms", (0.0, 200.0))
    return BenchTask(task, "converged", (10_000, 3), (test_seed, episodes), agents,
                     task.with_seconds(40.0, (0.0, 40.0)))  # fmt: skip


def _shipped(*ids: str, algos: Sequence[str] = tuple(ALGO_LABELS)) -> dict[str, tuple[str, ...]]:
    return {a: tuple(f"{a}/{i}" for i in ids) for a in algos}


PAPER_AGENTS = _shipped("RopeSway-PaperRandom-v0_1")
DECAY_AGENTS = {**_shipped("RopeSway-DecayTrain-v0_1", "RopeSway-DecayEstimate-v0_1"),
                "ppo": ("ppo/RopeSway-DecayTrain-v0_1", "ppo/RopeSway-DecayEstimate-v0_1",
                        "ppo/RopeSway-DecayLong-v0_1"),
                "ppo_lstm": ("ppo_lstm/RopeSway-DecayTrain-v0_1", "ppo_lstm/RopeSway-DecayEstimate-v0_1",
                             "ppo_lstm/RopeSway-DecayLong-v0_1")}  # fmt: skip
WIND_AGENTS = _shipped("RopeSway-WindTrain-v0_1", "RopeSway-WindEstimate-v0_1")
SHORT = {"zeta_eq": (5.0, 55.0), "steady_amplitude": (30.0, 60.0), "steady_rms": (20.0, 60.0)}


def _long(name: str, validation: tuple[int, int], test: tuple[int, int], agents: Any,
          active: bool = False) -> BenchTask:  # fmt: skip
    t = TASKS[name]
    return BenchTask(t, "converged", validation, test, agents, t.with_seconds(60.0, SHORT[t.metric]), active)


#: The benchmark of record, in its tables' order.
BENCH: dict[str, BenchTask] = {
    b.name: b
    for b in (
        _paper("paper_test1", "paper test 1: free vibration from q(0) = 20, q_dot(0) = 5, c_p = 0", "free_vibration",
               1_000_000),
        _paper("paper_test2", "paper test 2: at rest, machine room driven at 0.08 Hz, c_p = 0.0315", "resonant",
               1_100_000),
        _paper("paper_disturbed", "held-out seeds: random sway and disturbances of the training range",
               "disturbed_random", 1_300_000),
        _paper("paper_ood", "disturbances outside the training range (amplitude and frequency)", "disturbed_ood",
               1_400_000),
        _long("decay_1m", (10_000, 2), (1_000_000, 10), DECAY_AGENTS, active=True),
        _long("resonant_lowcp_1m", (10_000, 2), (1_000_000, 5), {}),
        _long("wind_1200s", (10_000, 3), (1_900_000, 10), WIND_AGENTS),
        _long("wind_heldout_1200s", (10_000, 3), (2_000_000, 10), WIND_AGENTS),
        _converged("building_heldout", "held-out buildings, winds and records (Table 1's rope, c_p = 0.0315)",
                   "building_heldout", 1_600_000, 10, _shipped("RopeSway-BuildingConverged-v0_1")),
        _converged("car_trip", "the car travelling through the resonant length (Table 1's rope, c_p = 0.0315)",
                   "car_trip", 1_700_000, 10, _shipped("RopeSway-CarTrip-v0_1")),
    )
}  # fmt: skip


# ---------------------------------------------------------------------------------------------- the rows
@dataclass(frozen=True)
class Row:
    """A policy of a task: a classical reference (``kind="reference"``: ``make_reference(name, config, **kwargs)``)
    or an agent (``kind="agent"``: ``path``, a run folder that :func:`ropesway_gym.rl.agents.load_agent` reads)."""

    label: str
    kind: str
    name: str = ""
    kwargs: dict[str, Any] = field(default_factory=dict, hash=False)
    path: str = ""
    note: str = ""


def _run_folder(path: str | Path) -> Path:
    """The run folder of an agent given as a folder or as one of its models (``RUN/best_model.zip``)."""
    p = Path(path)
    return p.parent if p.suffix == ".zip" else p


def agent_config(config: EnvConfig, path: str | Path) -> EnvConfig:
    """``config`` with what the agent in ``path`` (a run folder, or a model in one) sees and does
    (:data:`INTERFACE`) as it was trained."""
    from ropesway_gym.rl.agents import run_files

    trained = run_files(_run_folder(path)).make_kwargs()
    return config.replace(**{k: trained[k] for k in INTERFACE if k in trained})


def agent_plant(path: str | Path) -> str:
    """The plant an agent was trained on: ``"paper"`` or ``"converged"``."""
    from ropesway_gym.rl.agents import run_files

    return str(run_files(_run_folder(path)).make_kwargs().get("plant", "paper"))


def build(row: Row, config: EnvConfig) -> tuple[Any, EnvConfig]:
    """The policy of ``row`` and the config it runs on (the task's; an agent's with its :data:`INTERFACE`). An
    agent whose observation does not fit raises ``ValueError`` naming it, before any episode."""
    from ropesway_gym.control.policies import make_reference

    if row.kind == "reference":
        return make_reference(row.name, config, **row.kwargs), config
    from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
    from ropesway_gym.rl.agents import load_agent

    cfg = agent_config(config, row.path)
    folder = _run_folder(row.path)  # RUN/best_model.zip: that model of the run, with the run's statistics
    agent = load_agent(folder, model_file=Path(row.path).name) if folder != Path(row.path) else load_agent(row.path)
    env = RopeSwayVectorEnv(1, config=cfg)
    want, got = env.single_observation_space.shape, agent.model.observation_space.shape
    env.close()
    if want != got:
        raise ValueError(
            f"agent {row.label}={row.path!r} is not allowed: it takes observations of shape {got}, and the task's env "
            f"with its training keys {[k for k in INTERFACE if getattr(cfg, k) != getattr(config, k)]} gives {want}"
        )
    return agent, cfg


class PerEpisodeDamping:
    """Constant dampers, one per episode of a batch (N s/m): a passive sweep in one rollout."""

    def __init__(self, config: EnvConfig, dampings: Sequence[float] | np.ndarray) -> None:
        from ropesway_gym.control.policies import make_reference

        self._policy = make_reference("constant", config, damping=0.0)
        self.U = np.asarray(dampings, dtype=float)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        return self._policy.action(self.U).reshape(-1, 1), state


# ---------------------------------------------------------------------------------------------- the units of work
def _scores(task: Task, policy: Any, seeds: Sequence[int], config: EnvConfig) -> tuple[np.ndarray, np.ndarray]:
    """Per episode: the task's metric (NaN where the episode cannot be scored, e.g. a blow-up) and the mean damping."""
    from ropesway_gym.evaluation.episodes import score_task

    r = score_task(task, policy, seeds, config)
    values = np.where(r.terminated, np.nan, r.values)
    return values, r.mean_damping


def _best(scores: dict[Any, float], higher_is_better: bool) -> Any:
    """The key of the best finite score (the largest, or the smallest for a sway)."""
    sign = -1.0 if higher_is_better else 1.0
    return min(scores, key=lambda k: sign * scores[k] if np.isfinite(scores[k]) else np.inf)


def best_constant(
    score: Callable[[float], float], grid: Iterable[float], higher_is_better: bool = False
) -> tuple[float, dict[float, float]]:
    """The constant damper of ``grid`` (N s/m) whose ``score`` (its metric on the tuning or validation seeds, a
    mean over them) is best, and every damper's score: the passive tuning of the studies that sweep a grid of their
    own (:mod:`ropesway_gym.experiments.building`, :mod:`ropesway_gym.experiments.car_trip`)."""
    tried = {c: float(score(c)) for c in grid}
    return _best(tried, higher_is_better), tried


def relative_to(values: Sequence[float] | np.ndarray, reference: Sequence[float] | np.ndarray) -> list[float]:
    """``[mean, low, high]`` of ``values / reference - 1`` over episodes paired by seed (e.g. a row's RMS sway
    against the best constant damper's), with its 95% Student-t interval (:func:`mean_interval`)."""
    return list(mean_interval(np.asarray(values, dtype=float) / np.asarray(reference, dtype=float) - 1.0))


def constant_label(c: float) -> str:
    """A constant damper's row label: ``"constant 30 kN s/m"``."""
    return f"constant {c / 1e3:g} kN s/m"


def shipped_agents(ship_id: str, suffix: str, algos: Iterable[str] = tuple(ALGO_LABELS),
                   agents_dir: Path = AGENTS_DIR) -> dict[str, str]:  # fmt: skip
    """The shipped agents ``agents_dir/<algo>/<ship_id>`` of ``algos`` that are there (their model file too), as
    ``"<label> (<suffix>)"`` -> path, in :data:`ALGO_LABELS`' order."""
    from ropesway_gym.rl.agents import run_files

    found = {}
    for algo in algos:
        path = agents_dir / algo / ship_id
        try:
            if run_files(path).model.is_file():
                found[f"{ALGO_LABELS[algo]} ({suffix})"] = str(path)
        except ValueError:
            continue
    return found


def _sweep(b: BenchTask, quick: bool) -> dict[str, Any]:
    """The best constant damper on the validation seeds: the quarter-decade :data:`SWEEP`, then its best's
    neighbours at an eighth and a sixteenth of a decade, each damper on every validation seed, in one rollout."""
    task, seeds = b.run_task(quick), b.seeds("validation", quick)
    cfg = task.config
    tried: dict[float, float] = {}

    def measure(cs: Sequence[float]) -> None:
        cs = [c for c in cs if c not in tried and 0 < c <= cfg.c_max]
        if not cs:
            return
        v, _ = _scores(task, PerEpisodeDamping(cfg, np.repeat(cs, len(seeds))), list(seeds) * len(cs), cfg)
        for c, vals in zip(cs, np.asarray(v).reshape(len(cs), len(seeds)), strict=True):
            tried[c] = float(np.mean(vals))

    measure(SWEEP[::3] if quick else SWEEP)
    best = _best(tried, b.higher_is_better)
    if not quick:  # refined to a sixteenth of a decade (1.155x): the optimum is flat, a few % at most left
        for step in (0.125, 0.0625):
            measure([float(np.round(best * 10**d, 1)) for d in (-step, step)])
            best = _best(tried, b.higher_is_better)
    return {"c_best": best, "tried": {str(c): v for c, v in sorted(tried.items())}}


def _choose(b: BenchTask, algo: str, paths: Sequence[str], quick: bool) -> dict[str, Any]:
    """The best of an algorithm's shipped agents on the validation seeds (the only one, unmeasured, if one)."""
    if len(paths) == 1 or quick:
        return {"path": paths[0], "validation": {}}
    task, seeds = b.run_task(quick), b.seeds("validation", quick)
    found = {}
    for p in paths:
        policy, cfg = build(Row(p, "agent", path=p), task.config)
        found[p] = float(np.nanmean(_scores(task, policy, seeds, cfg)[0]))
    best = _best(found, b.higher_is_better)
    return {"path": best, "validation": found}


def _active(b: BenchTask, quick: bool) -> dict[str, Any]:
    """The active bound's weights of :data:`ACTIVE_GRID` best on the validation seeds (the first, unmeasured, quick)."""
    from ropesway_gym.experiments.active import active_lqg

    if quick:
        return {"effort": ACTIVE_GRID[0][0], "decay": ACTIVE_GRID[0][1], "validation": {}}
    task, seeds = b.run_task(quick), b.seeds("validation", quick)
    found = {g: float(active_lqg(task, *g, seeds)["mean"]) for g in ACTIVE_GRID}
    best = max(found, key=lambda g: found[g])
    return {"effort": best[0], "decay": best[1], "validation": {f"{e:g}, {d:g}/s": v for (e, d), v in found.items()}}


def _evaluate(b: BenchTask, row: Row, quick: bool) -> dict[str, Any]:
    """A row on the task's test seeds: per episode the metric and the mean damping, and the wall time. A row that
    fails is recorded as failed, with the error, and the other rows' results are kept."""
    t0 = time.perf_counter()
    task, seeds = b.run_task(quick), b.seeds("test", quick)
    nan = [float("nan")] * len(seeds)
    if row.kind == "skip":
        return {"values": nan, "damping": nan, "wall_s": 0.0}
    try:
        if row.kind == "active":
            from ropesway_gym.experiments.active import active_lqg

            r = active_lqg(task, row.kwargs["effort"], row.kwargs["decay"], seeds)
            return {"values": r["per_seed"], "damping": nan, "wall_s": time.perf_counter() - t0}
        policy, cfg = build(row, task.config)
        values, damping = _scores(task, policy, seeds, cfg)
    except Exception as e:
        return {"values": nan, "damping": nan, "wall_s": time.perf_counter() - t0, "error": f"{type(e).__name__}: {e}"}
    return {"values": values.tolist(), "damping": damping.tolist(), "wall_s": time.perf_counter() - t0}


def runs_on(path: str | Path, config: EnvConfig) -> str | None:
    """Why the agent of ``path`` cannot run on ``config`` (another plant, or its training keys refused there, e.g.
    ``estimate=True`` with a moving car), or None if it can."""
    trained = agent_plant(path)
    if trained != config.plant:
        return f"trained on the {trained} plant"
    try:
        agent_config(config, path)
    except ValueError as e:
        return str(e)
    return None


def _loadable(algo: str) -> bool:
    """Whether the algorithm of zoo's folder name ``algo`` imports (SB3, and sb3-contrib for TQC, RecurrentPPO)."""
    from ropesway_gym.rl.agents import algo_class

    try:
        algo_class(algo)
    except (ImportError, ValueError):
        return False
    return True


def _init_worker() -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass


def _work(kind: str, args: tuple[Any, ...]) -> Any:
    name, *rest = args
    b = BENCH_TASKS[name]
    units: dict[str, Callable[..., Any]] = {"sweep": _sweep, "choose": _choose, "active": _active,
                                            "evaluate": _evaluate}  # fmt: skip
    return units[kind](b, *rest)


#: The tasks :func:`_work` finds by name (:data:`BENCH` and those a caller adds, e.g. tests' short ones).
BENCH_TASKS: dict[str, BenchTask] = dict(BENCH)


# ---------------------------------------------------------------------------------------------- the result
@dataclass
class Leaderboard:
    """Per task: its description and each row's scores; writes ``leaderboard.json``, ``.md`` and ``.png``."""

    tasks: dict[str, dict[str, Any]]
    settings: dict[str, Any]
    stamp: dict[str, Any]
    wall_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"settings": self.settings, "stamp": self.stamp, "wall_s": self.wall_s, "tasks": self.tasks}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Leaderboard:
        """From :meth:`to_dict`'s form; the scores computed again from the rows' values (:func:`normalise`)."""
        for t in d["tasks"].values():
            normalise(t)
        return cls(d["tasks"], d["settings"], d["stamp"], d.get("wall_s", 0.0))

    def summary(self) -> str:
        """The summary table: per row group, the normalised score on each task (Markdown)."""
        names = list(self.tasks)
        order = _group_order([r["group"] for t in self.tasks.values() for r in t["rows"].values()])
        lines = ["| policy | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
        for g in order:
            cells = []
            for n in names:
                rs = [r for r in self.tasks[n]["rows"].values() if r["group"] == g]
                cells.append(_f2(rs[0]["score"]) if rs and np.isfinite(rs[0]["score"]) else "-")
            lines.append(f"| {g} | " + " | ".join(cells) + " |")
        return "\n".join(lines)

    def markdown(self) -> str:
        s = self.settings
        lines = [
            "# Leaderboard: the benchmark of record",
            "",
            f"Made by `{s['command']}` in {self.wall_s:.0f} s on {describe(self.stamp)}."
            + (
                " **A quick smoke run: shortened episodes, 2 test seeds; its numbers rank nothing.**"
                if s["quick"]
                else ""
            ),
            "",
            "Every task runs under the env's sensors (three lasers, +-1 cm uniform noise), its 10 Hz actuator filter "
            "and 5-sample delay, decisions every 0.1 s; one deterministic episode per test seed. **Score**: the "
            "normalised score, 0 = no damping (`zero`), 1 = the best passive damper (the constant coefficient best "
            "on the task's validation seeds, never on test seeds); higher is better on every task. Metric: `zeta_eq` "
            "(equivalent first-mode damping ratio of a free decay, higher is better) or a sway in m (lower is "
            "better), mean over the test episodes with its 95% Student-t interval; the score's 95% interval is "
            "paired by episode against the best passive damper (every row runs the same test seeds). Agents: per "
            "algorithm the best shipped agent trained for the task's family, chosen on the validation seeds, run with "
            "the observation it was trained with.",
            "",
            "## Summary: normalised score per task",
            "",
        ]
        lines.append(self.summary())
        lines += ["", "Tasks: " + "; ".join(f"`{n}` ({t['model']}): {t['description']}" for n, t in
                                            self.tasks.items()) + ".", ""]  # fmt: skip
        for n, t in self.tasks.items():
            unit = "zeta_eq" if t["metric"] == "zeta_eq" else f"{t['metric_label']} (m)"
            fmt = ".5f" if t["metric"] == "zeta_eq" else ".3f"
            lines += [
                f"## {n}",
                "",
                f"{t['description']}. Model: {t['model']}; {t['seconds']:g} s episodes, metric over "
                f"{t['window'][0]:g}-{t['window'][1]:g} s; test seeds {t['test_seeds'][0]}-{t['test_seeds'][-1]} "
                f"({len(t['test_seeds'])} episodes), validation seeds {t['validation_seeds'][0]}-"
                f"{t['validation_seeds'][-1]}. Best passive damper: {t['c_passive'] / 1e3:.3g} kN s/m." + _span_note(t),
                "",
                f"| policy | {unit} [95%] | score [95%] | mean U (kN s/m) | note |",
                "|---|---|---|---|---|",
            ]
            for label, r in t["rows"].items():
                if not np.isfinite(r["mean"]):
                    what = "not run" if r["note"].startswith("not run") else "failed"
                    lines.append(f"| {label} | {what} | - | - | {r['note']} |")
                    continue
                u = f"{r['mean_damping'] / 1e3:.1f}" if np.isfinite(r["mean_damping"]) else "-"
                lines.append(
                    f"| {label} | {r['mean']:{fmt}} [{r['low']:{fmt}}, {r['high']:{fmt}}] | {_f2(r['score'])} "
                    f"[{_f2(r['score_low'])}, {_f2(r['score_high'])}] | {u} | {r['note']} |"
                )
            lines.append("")
        return "\n".join(lines)

    def figure(self, path: Path) -> None:
        """Normalised score per task and row group, as horizontal bars, two rows of panels (needs matplotlib)."""
        from ropesway_gym.experiments.figures import pyplot

        plt = pyplot()
        names = list(self.tasks)
        order = _group_order([r["group"] for t in self.tasks.values() for r in t["rows"].values()])
        cols = (len(names) + 1) // 2 if len(names) > 3 else len(names)
        nrows = -(-len(names) // cols)
        fig, axes = plt.subplots(nrows, cols, figsize=(2.3 * cols + 1.6, nrows * (0.3 * len(order) + 1.2)),
                                 sharey=True, squeeze=False)  # fmt: skip
        for ax, n in zip(axes.flat, names, strict=False):
            rows = {r["group"]: r for r in self.tasks[n]["rows"].values()}
            y = np.arange(len(order))
            s = np.array([rows[g]["score"] if g in rows else np.nan for g in order])
            lo = np.array([rows[g]["score_low"] if g in rows else np.nan for g in order])
            hi = np.array([rows[g]["score_high"] if g in rows else np.nan for g in order])
            ok = np.isfinite(s) & np.isfinite(lo) & np.isfinite(hi)
            err = np.maximum(0.0, np.vstack([s[ok] - lo[ok], hi[ok] - s[ok]]))  # 0 for the reference itself
            ax.barh(y[ok], s[ok], xerr=err, color="0.6", ecolor="0.2")
            others = [v for g, v in zip(order, hi, strict=True) if g != "active bound" and np.isfinite(v)]
            lows = [v for g, v in zip(order, lo, strict=True) if g != "active bound" and np.isfinite(v)]
            right = max([1.1, *others]) * 1.1
            ax.set_xlim(min([0.0, *lows]) - 0.05 * right, right)
            for yi, v in zip(y, s, strict=True):
                if np.isfinite(v) and v > right:  # the active bound, far beyond: its value at the edge
                    ax.annotate(f"{v:.0f} ->", (right, yi), ha="right", va="center", fontsize=7)
            ax.axvline(1.0, color="C3", lw=0.8)
            ax.axvline(0.0, color="0.3", lw=0.8)
            ax.set_title(f"{n} ({self.tasks[n]['model'].split(' ')[0]})")
            ax.set_xlabel("normalised score (1)")
            ax.grid(axis="y", visible=False)
        for ax in axes.flat[len(names) :]:
            ax.set_visible(False)
        axes[0][0].set_yticks(np.arange(len(order)), order)
        axes[0][0].invert_yaxis()
        fig.suptitle("Normalised score per task: 0 = no damping (grey line), 1 = the best passive damper (red line); "
                     "bars: mean over test episodes with its 95% interval")  # fmt: skip
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)

    def write(self, out: Path, figure: bool = True) -> list[Path]:
        """Writes ``leaderboard.json`` and ``leaderboard.md`` (and ``leaderboard.png``, if matplotlib is there)."""
        out.mkdir(parents=True, exist_ok=True)
        files = [out / "leaderboard.json", out / "leaderboard.md"]
        files[0].write_text(json.dumps(self.to_dict(), indent=1, default=_json_default) + "\n")
        files[1].write_text(self.markdown())
        if figure:
            try:
                self.figure(out / "leaderboard.png")
                files.append(out / "leaderboard.png")
            except ImportError:
                pass
        return files


#: Below this relative gap between ``zero`` and the best passive damper a task's scores are ratios of small
#: differences, and the tables say so.
SMALL_SPAN = 0.1


def _span_note(t: dict[str, Any]) -> str:
    z, p = t["rows"]["zero"]["mean"], t["rows"][t["passive_label"]]["mean"]
    gap = abs(p - z) / abs(z) if z else float("inf")
    if gap >= SMALL_SPAN:
        return ""
    return (f" **The best passive damper moves the metric by only {gap:.1%} from no damping: the scores are ratios "
            "of small differences, and a large score in either direction is a small change of sway.**")  # fmt: skip


def _f2(x: float) -> str:
    """Two decimals, without the sign of a rounded-off zero."""
    return f"{round(x, 2) + 0.0:.2f}"


def _json_default(x: Any) -> Any:
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    raise TypeError(type(x))


GROUPS = ("zero", "best passive", *CLASSICAL, "active bound")


def _group_order(groups: Iterable[str]) -> list[str]:
    seen = list(dict.fromkeys(groups))
    return [g for g in GROUPS if g in seen] + [g for g in seen if g not in GROUPS]


def row_result(row: Row, group: str, values: Sequence[float], damping: Sequence[float]) -> dict[str, Any]:
    v = np.asarray(values, dtype=float)
    ok = v[np.isfinite(v)]
    m, lo, hi = mean_interval(ok) if ok.size else (np.nan, np.nan, np.nan)
    note = row.note
    if 0 < ok.size < v.size or (ok.size == 0 and not note):
        note += f"; {v.size - ok.size} episodes failed (blow-up)"
    return {"kind": row.kind, "group": group, "name": row.name, "kwargs": row.kwargs, "path": row.path,
            "values": v.tolist(), "mean": m, "low": lo, "high": hi,
            "mean_damping": float(np.mean(damping)), "note": note.strip("; ")}  # fmt: skip


def normalise(task: dict[str, Any]) -> None:
    """Adds each row's normalised score ``(metric - zero) / (best passive - zero)`` (of the means over episodes),
    and its 95% interval paired by episode: ``1 + (d +- half) / (best passive - zero)`` for the per-episode
    differences ``d`` of the row's metric from the best passive damper's (every row runs the same test seeds, so the
    episodes' own spread, one building or wind against another, cancels). A row with failed episodes is paired on
    the episodes both have."""
    passive = task["rows"][task["passive_label"]]
    z, p = task["rows"]["zero"]["mean"], passive["mean"]
    span = p - z
    for r in task["rows"].values():
        if span == 0 or not np.isfinite(span):
            r["score"] = r["score_low"] = r["score_high"] = float("nan")
            continue
        r["score"] = (r["mean"] - z) / span
        d = np.asarray(r["values"], dtype=float) - np.asarray(passive["values"], dtype=float)
        d = d[np.isfinite(d)]
        if d.size < 2:
            r["score_low"] = r["score_high"] = float("nan")
            continue
        _, lo, hi = mean_interval(d)
        a, b = 1 + lo / span, 1 + hi / span
        r["score_low"], r["score_high"] = min(a, b), max(a, b)


# ---------------------------------------------------------------------------------------------- the run
def run(
    names: Sequence[str] | None = None,
    agents: dict[str, str] | None = None,
    quick: bool = False,
    jobs: int = 1,
    shipped: bool = True,
    agents_dir: Path = AGENTS_DIR,
    progress: bool = True,
    say: Callable[[str], None] = print,
    command: str = "ropesway bench",
) -> Leaderboard:
    """Run the benchmark of record: the tasks ``names`` of :data:`BENCH_TASKS` (None: all of :data:`BENCH`), the
    shipped agents (``shipped``, from ``agents_dir``) and the user's ``agents`` (label -> run folder), on ``jobs``
    processes. Prints each result as it is measured (``say``) under a progress bar (``progress``)."""
    names = list(BENCH) if names is None else list(names)
    for n in names:
        require(n in BENCH_TASKS, "task", n, f"one of {list(BENCH_TASKS)}")
    agents = dict(agents or {})
    for label, path in agents.items():
        check_agent_name(label, path)
        require(Path(path).is_dir() or str(path).endswith(".zip"), "agent", f"{label}={path}",
                "NAME=PATH with PATH a run folder (train.py's or zoo's layout)")  # fmt: skip
        agent_plant(path)  # reads the run's files now: a bad folder fails before any episode
    check_agents_load(names, agents, quick)
    t0 = time.perf_counter()
    bar = progress_bar(progress)
    pool = ProcessPoolExecutor(jobs, initializer=_init_worker) if jobs > 1 else None

    def map_units(units: list[tuple[str, tuple[Any, ...]]], what: str) -> list[Any]:
        bar.reset(total=len(units))
        bar.set_description(what)
        results: list[Any] = [None] * len(units)
        if pool is None:
            for i, (kind, args) in enumerate(units):
                results[i] = _work(kind, args)
                bar.update()
                _report(kind, args, results[i], say, bar)
            return results
        futures = {pool.submit(_work, kind, args): i for i, (kind, args) in enumerate(units)}
        for f in as_completed(futures):
            i = futures[f]
            results[i] = f.result()
            bar.update()
            _report(*units[i], results[i], say, bar)
        return results

    try:
        # 1. on the validation seeds: the best passive damper of each task, the best shipped agent per algorithm
        units: list[tuple[str, tuple[Any, ...]]] = [("sweep", (n, quick)) for n in names]
        missing = [a for a in ALGO_LABELS if shipped and not _loadable(a)]
        if missing:
            say(f"skipping the shipped {', '.join(ALGO_LABELS[a] for a in missing)} agents: their algorithms do not "
                'import here (pip install "ropesway_gym[bench]")')  # fmt: skip
        for n in names:
            if shipped:
                for algo, paths in BENCH_TASKS[n].agents.items():
                    if algo in missing:
                        continue
                    there = [str(agents_dir / p) for p in paths if (agents_dir / p).is_dir()]
                    if there:
                        units.append(("choose", (n, algo, there, quick)))
            if BENCH_TASKS[n].active:
                units.append(("active", (n, quick)))
        found = map_units(units, "validation")
        passive = {u[1][0]: r for u, r in zip(units, found, strict=True) if u[0] == "sweep"}
        chosen: dict[str, dict[str, Any]] = {}
        for u, r in zip(units, found, strict=True):
            if u[0] == "choose":
                chosen.setdefault(u[1][0], {})[u[1][1]] = r
        active = {u[1][0]: r for u, r in zip(units, found, strict=True) if u[0] == "active"}
        # 2. on the test seeds: every row of every task
        rows: dict[str, list[tuple[str, Row]]] = {}
        for n in names:
            b = BENCH_TASKS[n]
            c = passive[n]["c_best"]
            rows[n] = [
                ("zero", Row("zero", "reference", "zero")),
                (
                    "best passive",
                    Row(
                        f"best passive ({c / 1e3:.3g} kN s/m)",
                        "reference",
                        "constant",
                        {"damping": c},
                        note="constant, tuned on the validation seeds",
                    ),
                ),
            ]
            rows[n] += [(label, Row(label, "reference", ref, kw)) for label, (ref, kw) in CLASSICAL.items()]
            if n in active:
                a = active[n]
                rows[n].append(("active bound", Row(
                    "active bound", "active", kwargs={"effort": a["effort"], "decay": a["decay"]},
                    note=f"an unclipped LQG force at the damper point (effort {a['effort']:g}, decay "
                         f"{a['decay']:g}/s, chosen on the validation seeds); not semi-active")))  # fmt: skip
            for algo, r in chosen.get(n, {}).items():
                rel = Path(r["path"]).relative_to(agents_dir) if agents_dir in Path(r["path"]).parents else r["path"]
                trained = agent_plant(r["path"])
                other = "" if trained == b.task.config.plant else f" (trained on the {trained} plant)"
                note = f"agents/{rel}{other}"
                rows[n].append((ALGO_LABELS[algo], Row(ALGO_LABELS[algo], "agent", path=r["path"], note=note)))
            for label, path in agents.items():
                why = runs_on(path, b.run_task(quick).config)
                if why is None:
                    rows[n].append((label, Row(label, "agent", path=str(path), note=f"--agent {path}")))
                elif agent_plant(path) == b.task.config.plant:  # its plant's task, which it cannot run: say why
                    say(f"{n}: {label} is not run: {why}")
                    rows[n].append((label, Row(label, "skip", path=str(path), note=f"not run: {why}")))
        units = [("evaluate", (n, row, quick)) for n in names for _, row in rows[n]]
        measured = map_units(units, "test")
    finally:
        bar.close()
        if pool is not None:
            pool.shutdown()
    tasks: dict[str, dict[str, Any]] = {}
    it = iter(measured)
    for n in names:
        b = BENCH_TASKS[n]
        task = b.run_task(quick)
        t: dict[str, Any] = {
            "description": task.description, "model": b.model, "metric": task.metric,
            "metric_label": {"zeta_eq": "zeta_eq", "steady_amplitude": "steady amplitude",
                             "steady_rms": "RMS sway"}[task.metric],
            "higher_is_better": b.higher_is_better, "seconds": task.seconds, "window": list(task.window),
            "env_kwargs": task.env_kwargs, "test_seeds": b.seeds("test", quick),
            "validation_seeds": b.seeds("validation", quick), "c_passive": passive[n]["c_best"],
            "active": active.get(n),
            "passive_sweep": passive[n]["tried"], "agents_chosen": chosen.get(n, {}), "rows": {},
        }  # fmt: skip
        for group, row in rows[n]:
            r = next(it)
            if "error" in r:
                say(f"{n}: {row.label} FAILED: {r['error']}")
                row = Row(row.label, row.kind, row.name, row.kwargs, row.path, f"failed: {r['error']}")
            t["rows"][row.label] = {**row_result(row, group, r["values"], r["damping"]), "wall_s": r["wall_s"]}
            if group == "best passive":
                t["passive_label"] = row.label
        normalise(t)
        tasks[n] = t
    settings = {"tasks": names, "quick": quick, "jobs": jobs, "shipped": shipped, "agents": agents,
                "command": command}  # fmt: skip
    return Leaderboard(tasks, settings, stamp(), time.perf_counter() - t0)


#: The names of the benchmark's own rows and row groups, which a user's agent (``--agent NAME=PATH``) may not take:
#: its row would overwrite theirs (``zero`` is every score's origin). The shipped agents' labels are reserved with
#: or without ``--no-shipped``: a row ``PPO`` is the shipped PPO agent on every leaderboard.
RESERVED = (*GROUPS, *ALGO_LABELS.values())


def check_agent_name(label: str, path: str | Path) -> None:
    """A ``ValueError`` naming ``--agent`` unless ``label`` is a name a user's agent may take: not blank, without
    surrounding whitespace, and none of :data:`RESERVED` (nor the passive row's ``best passive (...)``)."""
    if not isinstance(label, str) or not label.strip() or label != label.strip():
        raise ValueError(f"--agent {label!r}={path} is not allowed: NAME must be a non-blank name without "
                         "surrounding whitespace")  # fmt: skip
    if label in RESERVED or label.startswith("best passive"):
        raise ValueError(f"--agent {label}={path} is not allowed: NAME {label!r} is a row of the benchmark's own, "
                         f"which it would overwrite; give another name than {list(RESERVED)} or "
                         "'best passive ...'")  # fmt: skip


def check_agents_load(names: Sequence[str], agents: dict[str, str], quick: bool = False) -> None:
    """Each agent built once on each task of ``names`` it runs on (:func:`runs_on`), before any work: a model or
    statistics file that does not load, or an observation that does not fit even with the agent's
    :data:`INTERFACE`, is a ``ValueError`` naming the agent, its path, the task and why. The tasks it is not run on
    are not tried."""
    for label, path in agents.items():
        for n in names:
            config = BENCH_TASKS[n].run_task(quick).config
            if runs_on(path, config) is not None:
                continue
            try:
                build(Row(label, "agent", path=str(path)), config)
            except Exception as e:  # a missing or corrupt model, statistics that do not load, another observation
                raise ValueError(f"--agent {label}={path} is not allowed: it does not run on task {n}: "
                                 f"{type(e).__name__}: {e}") from e  # fmt: skip


def _report(kind: str, args: tuple[Any, ...], r: Any, say: Callable[[str], None], bar: Any) -> None:
    if kind == "active":
        msg = f"{args[0]}: active bound's weights effort {r['effort']:g}, decay {r['decay']:g}/s"
    elif kind == "sweep":
        msg = f"{args[0]}: best passive damper {r['c_best'] / 1e3:.3g} kN s/m on the validation seeds"
    elif kind == "choose":
        msg = f"{args[0]}: {ALGO_LABELS[args[1]]} agent {Path(r['path']).name}" + (
            f" (validation {r['validation'][r['path']]:.4g})" if r["validation"] else ""
        )
    else:
        v = np.asarray(r["values"], dtype=float)
        mean = f"{np.mean(v[np.isfinite(v)]):.5g}" if np.isfinite(v).any() else "-"
        msg = f"{args[0]}: {args[1].label}: {mean} (mean of {int(np.isfinite(v).sum())}), {r['wall_s']:.0f} s"
    bar.write(msg) if hasattr(bar, "write") else say(msg)


class _NoBar:
    def reset(self, total: int) -> None: ...
    def set_description(self, s: str) -> None: ...
    def update(self) -> None: ...
    def close(self) -> None: ...

    def write(self, s: str) -> None:
        print(s, flush=True)


def study_flags(ap: argparse.ArgumentParser) -> None:
    """The studies' shared flags (``ropesway semi-active``, ``decay-rates``, ``building``, ``car-trip``): ``--out``,
    where results are written (the committed ``baselines/results/``), and ``--no-progress``."""
    ap.add_argument("--out", type=Path, default=RESULTS, help=f"where results are written (default: {RESULTS})")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")


def command_line(command: str, argv: Sequence[str], program: str = "ropesway") -> str:
    """What a report says it was made by: ``ropesway <command>`` (``program``'s, e.g. ``python -m <module>`` with
    ``command=""``) and the arguments, quoted for a shell."""
    return " ".join(filter(None, (program, command))) + "".join(" " + shlex.quote(a) for a in argv)


def rebuilt_note(results: dict[str, Any], command: str, rebuilt: str | None, ours: str = "ropesway ") -> str | None:
    """The sentence a report rebuilt by ``--report-only`` (the command ``rebuilt``) adds when its numbers were made by
    an old script: the ``command`` its json records does not start with ``ours``. None otherwise."""
    if rebuilt is None or command.startswith(ours):
        return None
    committed = f", committed in {results['committed_in']}" if "committed_in" in results else ""
    return (f"The numbers are those of the old script named above{committed}; this report was rebuilt from its .json "
            f"by `{rebuilt}`.")  # fmt: skip


def read_results(path: Path) -> dict[str, Any]:
    """A study's results file, for ``--report-only``; a missing one is refused naming it."""
    if not path.is_file():
        raise SystemExit(f"--report-only: {path} is not there: run the study (without --report-only) first")
    return dict(json.loads(path.read_text()))


def progress_bar(progress: bool, unit: str = "run") -> Any:
    """A tqdm bar on stderr (``reset``, ``set_description``, ``update``, ``write``, ``close``), or, without
    ``progress`` or tqdm, an object with the same methods that only prints what is written."""
    if not progress:
        return _NoBar()
    try:
        from tqdm import tqdm
    except ImportError:
        return _NoBar()
    return tqdm(total=0, unit=unit, dynamic_ncols=True)


def with_task(b: BenchTask) -> None:
    """Add ``b`` to the tasks :func:`run` finds by name (e.g. a shortened task for a test)."""
    BENCH_TASKS[b.name] = b


__all__ = ["BENCH", "BenchTask", "Leaderboard", "Row", "run"]
