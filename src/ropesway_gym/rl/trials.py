"""Training runs as Optuna trials, shared by worker processes on one or many machines through one study in storage.

``sweep.py`` drives two kinds of study with this module:

- **grid**: a fixed set of named runs (``"<setup>/<algo>/s<seed>"`` of the learned-agents study), each trained to
  completion once. Every worker enqueues the runs the study lacks, then takes waiting trials until each run has a
  complete trial (:func:`grid_worker`);
- **search**: trials sampled by the study's sampler (TPE) and stopped early by its pruner, up to a number of
  finished trials over all workers (:func:`search_worker`).

Storage is a URL (:func:`make_storage`): ``sqlite:///runs/sweeps/optuna.db`` (the default: embedded, nothing to
start; one machine, or a file system with working locks), any SQLAlchemy URL (``postgresql://user:pw@host/db``,
``mysql+pymysql://...``) for many machines, or ``journal:<path>``, Optuna's journal file (one append-only file on a
shared file system, no server).

**Interrupted trials.** A worker records a heartbeat on its running trial every ``heartbeat`` s (the trial's user
attribute ``heartbeat``, wall-clock seconds, from a thread). A running trial whose heartbeat is older than ``grace``
s belongs to a worker that was killed or lost its machine: any worker marks it failed (:func:`fail_stale`; only one
succeeds) and that worker enqueues it again, with the same parameters and ``retry_of`` naming the first attempt, so
the retry resumes the first attempt's run from its checkpoints. Optuna's own heartbeat covers RDB storages only;
this one covers the journal too. It assumes the machines' clocks agree to well within ``grace`` (NTP).

**Never counted twice.** A grid run counts once: a trial whose run already has a complete trial, or a running or
waiting one with a lower number, is pruned at once as a duplicate (``duplicate_of``), so two workers that took
the same run in a race never both train it. A search counts finished trials (complete or pruned); failed ones do
not count, and a retry replaces its failed attempt; a trial taken in a race beyond the number asked for is pruned
unrun (``surplus``) and not counted either.

This module imports Optuna (``pip install "ropesway_gym[sweep]"``); ``import ropesway_gym`` does not import it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import optuna
from optuna.distributions import BaseDistribution, CategoricalDistribution
from optuna.storages import BaseStorage, JournalStorage, RDBStorage
from optuna.storages.journal import JournalFileBackend
from optuna.trial import FrozenTrial, Trial, TrialState

from ropesway_gym._checks import require

#: The grid's one parameter: the name of the run a trial trains.
RUN = "run"
#: Seconds between heartbeats, and the age after which a running trial's worker counts as gone.
HEARTBEAT, GRACE = 30.0, 180.0


def make_storage(url: str) -> BaseStorage:
    """The storage a URL names: ``journal:<path>`` (Optuna's journal file), or an SQLAlchemy URL (``sqlite:///...``,
    ``postgresql://...``); an SQLite file's folder is created, and its writers wait up to 60 s for the lock."""
    allowed = "a URL: sqlite:///<file>, another SQLAlchemy URL, or journal:<file>"
    require(isinstance(url, str) and bool(url), "storage", url, allowed)
    if url.startswith("journal:"):
        path = Path(url[len("journal:") :])
        path.parent.mkdir(parents=True, exist_ok=True)
        return JournalStorage(JournalFileBackend(str(path)))
    require("://" in url, "storage", url, allowed)
    sqlite = url.startswith("sqlite:///")
    if sqlite:
        Path(url[len("sqlite:///") :]).parent.mkdir(parents=True, exist_ok=True)
    for attempt in range(10):  # workers started together race to create the schema: the losers find it made
        try:
            storage = RDBStorage(url, engine_kwargs={"connect_args": {"timeout": 60}} if sqlite else {})
            break
        except Exception as e:  # sqlalchemy's IntegrityError or OperationalError, by database
            if type(e).__name__ not in ("IntegrityError", "OperationalError"):  # a bad URL, a missing driver: no race
                raise ValueError(f"storage={url!r} is not allowed: {type(e).__name__}: {e}") from e
            if attempt == 9:
                raise
            time.sleep(0.2 * (attempt + 1))
    if sqlite:
        _serialise_sqlite(storage.engine)
    return storage


def _serialise_sqlite(engine: Any) -> None:
    """Make every SQLite transaction take the write lock when it begins (``BEGIN IMMEDIATE``).

    Python's sqlite3 driver opens a transaction only at the first write, so Optuna's "read a waiting trial, then
    mark it running" is two steps, and two workers could both pop one waiting trial (seen in tests: a trial run by
    both). Taking the lock at ``BEGIN`` makes read-then-write atomic, as ``SELECT ... FOR UPDATE`` does on
    PostgreSQL and MySQL (SQLAlchemy's recipe for pysqlite)."""
    from sqlalchemy import event

    @event.listens_for(engine, "connect")
    def _connect(dbapi_connection: Any, _record: Any) -> None:
        dbapi_connection.isolation_level = None  # the driver's own BEGIN off: the "begin" event below emits it

    @event.listens_for(engine, "begin")
    def _begin(connection: Any) -> None:
        connection.exec_driver_sql("BEGIN IMMEDIATE")

    engine.dispose()  # connections made before the listeners would keep the driver's behaviour


def open_study(
    url: str,
    name: str,
    sampler: optuna.samplers.BaseSampler | None = None,
    pruner: optuna.pruners.BasePruner | None = None,
) -> optuna.Study:
    """The study ``name`` in storage ``url`` (maximising), created by the first worker that asks for it."""
    storage = make_storage(url)
    try:
        return optuna.create_study(
            storage=storage, study_name=name, sampler=sampler, pruner=pruner, direction="maximize", load_if_exists=True
        )
    except optuna.exceptions.DuplicatedStudyError:  # another worker created it between our check and our insert
        return optuna.load_study(storage=storage, study_name=name, sampler=sampler, pruner=pruner)


class Heartbeat:
    """Context manager: record ``time.time()`` as the trial's ``heartbeat`` user attribute every ``every`` s."""

    def __init__(self, study: optuna.Study, trial: Trial, every: float = HEARTBEAT) -> None:
        self.storage, self.trial_id, self.every = study._storage, trial._trial_id, every
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._beat, daemon=True)

    def _beat(self) -> None:
        while True:
            try:
                self.storage.set_trial_user_attr(self.trial_id, "heartbeat", time.time())
            except Exception:  # the trial was finished meanwhile (by us, or failed as stale by another worker)
                return
            if self.stop.wait(self.every):
                return

    def __enter__(self) -> Heartbeat:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop.set()
        self.thread.join()


def last_beat(t: FrozenTrial) -> float:
    """A running trial's last sign of life (its heartbeat, else its start), wall-clock seconds."""
    beat = t.user_attrs.get("heartbeat")
    if beat is not None:
        return float(beat)
    return t.datetime_start.timestamp() if t.datetime_start is not None else time.time()


def fail_stale(study: optuna.Study, grace: float = GRACE, log: Callable[[str], None] = print) -> list[FrozenTrial]:
    """Mark failed every running trial silent for more than ``grace`` s, and enqueue each again (same parameters,
    ``retry_of`` = the first attempt's number). Returns the trials this call failed: when several workers try, the
    storage lets one succeed, so each is retried once."""
    now, failed = time.time(), []
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        if now - last_beat(t) <= grace:
            continue
        try:
            study._storage.set_trial_user_attr(t._trial_id, "stale", True)  # a finished trial takes no attribute
            study._storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
        except Exception:  # another worker failed it first, or it finished meanwhile
            continue
        study.enqueue_trial(dict(t.params), user_attrs={"retry_of": root_number(t)})
        log(f"trial {t.number} ({t.params}) silent for {now - last_beat(t):.0f} s: failed, enqueued again")
        failed.append(t)
    return failed


def root_number(trial: Trial | FrozenTrial) -> int:
    """The number of a trial's first attempt (itself, or the trial it retries)."""
    return int(trial.user_attrs.get("retry_of", trial.number))


def attempt(
    study: optuna.Study,
    trial: Trial,
    fn: Callable[[Trial], float],
    heartbeat: float,
    log: Callable[[str], None],
    label: str,
    retry_on_interrupt: bool,
) -> None:
    """Run ``fn(trial)`` with a :class:`Heartbeat` and tell the study how it ended: its value; pruned
    (:class:`optuna.TrialPruned`); failed, with the error as user attribute ``error``; or, on Ctrl-C, failed (and
    enqueued again if ``retry_on_interrupt``) before the interrupt goes on."""
    try:
        with Heartbeat(study, trial, heartbeat):
            value = fn(trial)
    except optuna.TrialPruned:
        study.tell(trial, state=TrialState.PRUNED)
        log(f"{label}: pruned")
        return
    except KeyboardInterrupt:
        study.tell(trial, state=TrialState.FAIL)
        if retry_on_interrupt:
            study.enqueue_trial(dict(trial.params), user_attrs={"retry_of": root_number(trial)})
        raise
    except Exception as e:
        trial.set_user_attr("error", f"{type(e).__name__}: {e}"[:2000])
        study.tell(trial, state=TrialState.FAIL)
        log(f"{label} FAILED: {type(e).__name__}: {e}")
        return
    study.tell(trial, value)
    log(f"{label}: value {value:.4g}" + (f" {trial.params}" if RUN not in trial.params else ""))


# ------------------------------------------------------------------------------------------------------ grid
def grid_status(study: optuna.Study, runs: Sequence[str]) -> dict[str, dict[str, int]]:
    """Per run: how many of its trials are in each state (``COMPLETE``, ``RUNNING``, ...)."""
    out: dict[str, dict[str, int]] = {r: {} for r in runs}
    for t in study.get_trials(deepcopy=False):
        run = t.params.get(RUN) if t.params else t.system_attrs.get("fixed_params", {}).get(RUN)
        if run in out:
            out[run][t.state.name] = out[run].get(t.state.name, 0) + 1
    return out


def duplicate_of(study: optuna.Study, trial: Trial, run: str) -> int | None:
    """The trial this one must give way to, if any: one of the same run that is complete, or running or waiting
    with a lower number."""
    for t in study.get_trials(deepcopy=False):
        if t.number == trial.number or t.params.get(RUN, t.system_attrs.get("fixed_params", {}).get(RUN)) != run:
            continue
        if t.state == TrialState.COMPLETE or (
            t.state in (TrialState.RUNNING, TrialState.WAITING) and t.number < trial.number
        ):
            return t.number
    return None


def first_failure(study: optuna.Study, run: str) -> int | None:
    """The number of the first attempt of ``run``'s failed trials (:func:`root_number`), None if none failed."""
    failed = [
        t for t in study.get_trials(deepcopy=False, states=(TrialState.FAIL,))
        if t.params.get(RUN, t.system_attrs.get("fixed_params", {}).get(RUN)) == run
    ]  # fmt: skip
    return min(root_number(t) for t in failed) if failed else None


def grid_worker(
    study: optuna.Study,
    runs: dict[str, Callable[[Trial], float]],
    *,
    grace: float = GRACE,
    heartbeat: float = HEARTBEAT,
    poll: float = 10.0,
    max_failures: int = 3,
    log: Callable[[str], None] = print,
) -> dict[str, dict[str, int]]:
    """Work on a grid study until each of ``runs`` (name -> a function that trains it and returns its value) has a
    complete trial, or has failed ``max_failures`` times. Other workers may run the same function on other
    machines. Returns :func:`grid_status`."""
    require(len(runs) > 0, "runs", runs, "at least one run")
    names = sorted(runs)
    dist: dict[str, BaseDistribution] = {RUN: CategoricalDistribution(names)}
    while True:
        fail_stale(study, grace, log)
        status = grid_status(study, names)
        left = [r for r in names if not status[r].get("COMPLETE") and status[r].get("FAIL", 0) < max_failures]
        if not left:  # done; a run enqueued twice in a race may have left a waiting twin: take it and prune it
            while study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
                twin = study.ask(dist)
                twin.set_user_attr("duplicate_of", duplicate_of(study, twin, str(twin.params[RUN])))
                study.tell(twin, state=TrialState.PRUNED)
            return grid_status(study, names)
        for r in left:  # runs with no trial under way: enqueue (a race may enqueue twice; duplicate_of sorts it out)
            if not status[r].get("WAITING") and not status[r].get("RUNNING"):
                first = first_failure(study, r)  # a run that failed is retried as such, whichever worker enqueues it
                study.enqueue_trial({RUN: r}, user_attrs=None if first is None else {"retry_of": first})
        waiting = study.get_trials(deepcopy=False, states=(TrialState.WAITING,))
        if not waiting:  # every run left is under way elsewhere: wait, in case a worker dies and its run comes back
            time.sleep(poll)
            continue
        trial = study.ask(dist)
        run = str(trial.params[RUN])
        first = duplicate_of(study, trial, run)
        if first is not None or run not in left:
            trial.set_user_attr("duplicate_of", first)
            study.tell(trial, state=TrialState.PRUNED)
            continue
        log(f"trial {trial.number}: {run}")
        # A failed run is recorded, and retried while it has failed fewer than max_failures times.
        attempt(study, trial, runs[run], heartbeat, log, f"trial {trial.number}: {run}", retry_on_interrupt=False)


# ---------------------------------------------------------------------------------------------------- search
def counts(t: FrozenTrial) -> bool:
    """Whether a trial counts towards a search's number of trials: not failed, not a surplus one."""
    return t.state != TrialState.FAIL and not t.user_attrs.get("surplus")


def search_worker(
    study: optuna.Study,
    objective: Callable[[Trial], float],
    n_trials: int,
    *,
    grace: float = GRACE,
    heartbeat: float = HEARTBEAT,
    poll: float = 10.0,
    log: Callable[[str], None] = print,
) -> int:
    """Work on a search study until it holds ``n_trials`` finished trials (complete or pruned) over all workers.
    ``objective`` raises :class:`optuna.TrialPruned` when the pruner says so. A trial that raises anything else is
    recorded as failed and not retried (a bug, not an interruption). Returns the study's number of finished trials."""
    require(isinstance(n_trials, int) and n_trials >= 1, "n_trials", n_trials, "an integer >= 1")
    while True:
        fail_stale(study, grace, log)
        trials = study.get_trials(deepcopy=False)
        done = sum(counts(t) and t.state.is_finished() for t in trials)
        running = sum(counts(t) and t.state == TrialState.RUNNING for t in trials)
        waiting = sum(t.state == TrialState.WAITING for t in trials)
        if done >= n_trials:
            return done
        if not waiting and done + running >= n_trials:  # the last trials are under way elsewhere
            time.sleep(poll)
            continue
        trial = study.ask()
        ahead = sum(
            counts(t) and t.number < trial.number and (t.state.is_finished() or t.state == TrialState.RUNNING)
            for t in study.get_trials(deepcopy=False)
        )
        root = trial.user_attrs.get("retry_of")
        twin = root is not None and any(  # two workers failed the same stale trial (the journal lets both succeed)
            t.user_attrs.get("retry_of") == root and t.number < trial.number and t.state != TrialState.FAIL
            for t in study.get_trials(deepcopy=False)
        )
        if ahead >= n_trials or twin:  # taken in a race beyond what was asked, or a second retry: not run or counted
            trial.set_user_attr("surplus", True)
            study.tell(trial, state=TrialState.PRUNED)
            continue
        log(f"trial {trial.number}" + (f" (retry of {root_number(trial)})" if "retry_of" in trial.user_attrs else ""))
        attempt(study, trial, objective, heartbeat, log, f"trial {trial.number}", retry_on_interrupt=True)


# ---------------------------------------------------------------------------------------------- search spaces
#: PPO's rollout shapes, ``n_envs x n_steps``: the shipped 512 x 16 (every advantage bootstrapped off the critic
#: after 1.6 s), and whole 200-s or 600-s episodes (64 x 2000, 32 x 6000), with which fine-tuning PPO from the clone
#: of negative stiffness rose where 512 x 16 fell (``baselines/results/finetune.md``, issue 30).
ROLLOUTS = {"512x16": (512, 16), "64x2000": (64, 2000), "32x6000": (32, 6000)}


def ppo_space(t: Trial) -> dict[str, Any]:
    """PPO: the rollout shape (:data:`ROLLOUTS`), discount up to a horizon longer than any episode, ``gae_lambda``
    up to 1 (no bootstrapping inside a rollout), exploration std from 0.05 to 0.6 of the normalised action."""
    n_envs, n_steps = ROLLOUTS[t.suggest_categorical("rollout", list(ROLLOUTS))]
    return {"n_envs": n_envs, "n_steps": n_steps, **_policy_gradient_space(t)}


def _policy_gradient_space(t: Trial) -> dict[str, Any]:
    """What PPO and RecurrentPPO search alike: everything but the rollout's shape."""
    return {
        "learning_rate": f"lin_{t.suggest_float('learning_rate', 1e-5, 1e-3, log=True):.3g}",
        "batch_size": t.suggest_categorical("batch_size", [512, 2048, 4096]),
        "n_epochs": t.suggest_categorical("n_epochs", [5, 10, 20]),
        "gamma": t.suggest_categorical("gamma", [0.995, 0.999, 0.9999]),
        "gae_lambda": t.suggest_categorical("gae_lambda", [0.95, 0.99, 1.0]),
        "clip_range": t.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "ent_coef": t.suggest_float("ent_coef", 1e-7, 1e-2, log=True),
        "log_std_init": t.suggest_float("log_std_init", -3.0, -0.5),
    }


def recurrent_ppo_space(t: Trial) -> dict[str, Any]:
    """RecurrentPPO: its own rollout lengths (the LSTM's sequences) on the set-up's ``n_envs`` and the LSTM's width,
    the rest as PPO's. No ``rollout`` parameter: until Dec 2026 this space drew PPO's too and dropped its value,
    a dimension of the search with no effect on the run."""
    return {**_policy_gradient_space(t), "n_steps": t.suggest_categorical("rnn_steps", [64, 128, 256]),
            "lstm_hidden_size": t.suggest_categorical("lstm_hidden_size", [32, 64, 128])}  # fmt: skip


def sac_space(t: Trial) -> dict[str, Any]:
    """SAC and TQC: learning rate, batch, discount, target update, update ratio, warm-up, entropy, network."""
    every = t.suggest_categorical("train_freq", [1, 4, 8])
    return {
        "learning_rate": t.suggest_float("learning_rate", 1e-4, 2e-3, log=True),
        "batch_size": t.suggest_categorical("batch_size", [128, 256, 512]),
        "gamma": t.suggest_categorical("gamma", [0.99, 0.995, 0.998]),
        "tau": t.suggest_categorical("tau", [0.005, 0.01, 0.02]),
        "train_freq": every,
        "gradient_steps": every * t.suggest_categorical("gradient_steps_per_step", [1, 2]),
        "learning_starts": t.suggest_categorical("learning_starts", [1000, 5000]),
        "ent_coef": t.suggest_categorical("ent_coef", ["auto", "auto_0.1", "auto_0.01"]),
        "net_arch": t.suggest_categorical("net_arch", ["64", "256"]),
    }


#: Per algorithm: trial -> overrides of the study's hyperparameters for its set-up. Our own ranges, around the
#: shipped settings (agents/hyperparams), SB3's defaults and the fine-tuning diagnosis. A study made with an
#: earlier space (before the rollout shapes: ``search_recurrentppo_decay_estimate``, one trial) does not resume
#: with this one: start it under a new ``--study-name``.
SPACES: dict[str, Callable[[Trial], dict[str, Any]]] = {
    "ppo": ppo_space,
    "recurrentppo": recurrent_ppo_space,
    "sac": sac_space,
    "tqc": sac_space,
}
