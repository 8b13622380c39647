"""Optuna studies shared by worker processes (ropesway_gym.rl.trials, sweep.py): every grid run trained exactly once
by two concurrent workers, a killed worker's trial failed and retried, a search stopped at its number of trials;
SQLite and journal storage alike. The workers are tests/sweep_worker.py (toy runs that log their start and end)."""

from __future__ import annotations

import importlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")
from optuna.trial import TrialState  # noqa: E402

from ropesway_gym.rl import trials  # noqa: E402

WORKER = Path(__file__).with_name("sweep_worker.py")
STORAGES = ["sqlite", "journal"]


def storage_url(tmp_path: Path, kind: str) -> str:
    return f"sqlite:///{tmp_path / 'study.db'}" if kind == "sqlite" else f"journal:{tmp_path / 'study.log'}"


def start(mode: str, url: str, logdir: Path, n: int, *extra: str) -> subprocess.Popen[bytes]:
    cmd = [sys.executable, str(WORKER), mode, url, "toy", str(logdir), str(n), *extra]
    return subprocess.Popen(cmd, start_new_session=True)


def finish(*procs: subprocess.Popen[bytes]) -> None:
    for p in procs:
        assert p.wait(timeout=120) == 0


def runs_of(study: optuna.Study) -> dict[str, list[optuna.trial.FrozenTrial]]:
    out: dict[str, list[optuna.trial.FrozenTrial]] = {}
    for t in study.get_trials():
        out.setdefault(t.params.get(trials.RUN, "?"), []).append(t)
    return out


@pytest.mark.parametrize("kind", STORAGES)
def test_two_workers_train_every_grid_run_exactly_once(tmp_path: Path, kind: str) -> None:
    url, n = storage_url(tmp_path, kind), 8
    finish(start("grid", url, tmp_path, n), start("grid", url, tmp_path, n))
    study = optuna.load_study(study_name="toy", storage=trials.make_storage(url))
    by_run = runs_of(study)
    assert sorted(by_run) == sorted(f"r{k}" for k in range(n))
    for run, attempts in by_run.items():
        complete = [t for t in attempts if t.state == TrialState.COMPLETE]
        assert len(complete) == 1 and complete[0].value == float(run[1:])
        assert all(
            t.state == TrialState.PRUNED and "duplicate_of" in t.user_attrs for t in attempts if t not in complete
        )
        lines = (tmp_path / f"{run}.log").read_text().split()
        assert lines == ["start", str(complete[0].number), "end", str(complete[0].number)], "trained more than once"


@pytest.mark.parametrize("kind", STORAGES)
def test_a_killed_workers_trial_is_retried_once(tmp_path: Path, kind: str) -> None:
    url, n = storage_url(tmp_path, kind), 3
    doomed = start("grid", url, tmp_path, n, "--block", "r0")
    deadline = time.time() + 60
    log = tmp_path / "r0.log"
    while not (log.exists() and log.read_text().endswith("\n")):  # the start line written, not just the file made
        assert time.time() < deadline and doomed.poll() is None
        time.sleep(0.1)
    os.killpg(doomed.pid, signal.SIGKILL)  # no chance to tell the study anything
    doomed.wait()
    finish(start("grid", url, tmp_path, n), start("grid", url, tmp_path, n))
    study = optuna.load_study(study_name="toy", storage=trials.make_storage(url))
    r0 = runs_of(study)["r0"]
    failed = [t for t in r0 if t.state == TrialState.FAIL]
    complete = [t for t in r0 if t.state == TrialState.COMPLETE]
    assert len(failed) == 1 and failed[0].user_attrs["stale"] is True
    assert len(complete) == 1 and complete[0].user_attrs["retry_of"] == failed[0].number
    first, retry = str(failed[0].number), str(complete[0].number)
    assert (tmp_path / "r0.log").read_text().split() == ["start", first, "start", retry, "end", retry]
    for run in ("r1", "r2"):
        assert sum(t.state == TrialState.COMPLETE for t in runs_of(study)[run]) == 1


@pytest.mark.parametrize("kind", STORAGES)
def test_two_workers_stop_a_search_at_its_number_of_trials(tmp_path: Path, kind: str) -> None:
    url, n = storage_url(tmp_path, kind), 6
    finish(start("search", url, tmp_path, n), start("search", url, tmp_path, n))
    study = optuna.load_study(study_name="toy", storage=trials.make_storage(url))
    counted = [t for t in study.get_trials() if trials.counts(t)]
    assert len(counted) == n and all(t.state == TrialState.COMPLETE for t in counted)
    ran = sorted(int(p.stem[1:]) for p in tmp_path.glob("t*.log"))
    assert ran == sorted(t.number for t in counted), "a surplus trial ran, or a counted one did not"


def test_bad_storage_names_the_parameter(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"storage='runs/optuna\.db' is not allowed: storage must be a URL"):
        trials.make_storage("runs/optuna.db")


def test_sweep_grid_is_the_learned_studys_runs() -> None:
    sweep = importlib.import_module("ropesway_gym.experiments.sweep")
    args = sweep.parse_args(["grid", "--setups", "paper", "decay_1m", "--algos", "ppo", "sac", "--seeds", "0", "3"])
    assert args.study_name == "learned_study" and args.runs == sweep.ROOT / "runs" / "study"
    assert sorted(sweep.grid_runs(args)) == sorted(
        f"{p}/{a}/s{s}" for p in ("paper", "decay_1m") for a in ("ppo", "sac") for s in (0, 3)
    )
    assert sweep.strip_workers(["grid", "--workers", "2", "--seeds", "1", "--workers=3"]) == ["grid", "--seeds", "1"]
    search = sweep.parse_args(["search", "--algo", "sac", "--setup", "paper"])
    assert search.study_name == "search_sac_paper" and search.trials == 40


def test_sweep_takes_the_old_spellings_of_its_setup_flags() -> None:
    """The set-ups were once called plants: ``--plants`` and ``--plant`` parse to what ``--setups`` and ``--setup``
    give, and a search's default study name (the journals' ``search_<algo>_<set-up>``) is unchanged."""
    sweep = importlib.import_module("ropesway_gym.experiments.sweep")
    grid = [sweep.parse_args(["grid", flag, "decay_clone_long", "--algos", "ppo"]) for flag in ("--setups", "--plants")]
    assert vars(grid[0]) == vars(grid[1]) and grid[1].setups == ["decay_clone_long"]
    search = [
        sweep.parse_args(["search", "--algo", "ppo", flag, "decay_clone_long"]) for flag in ("--setup", "--plant")
    ]
    assert vars(search[0]) == vars(search[1]) and search[1].setup == "decay_clone_long"
    assert search[1].study_name == "search_ppo_decay_clone_long"
    task = sweep.parse_args(["search", "--algo", "ppo", "--plant", "decay_clone_long", "--objective", "task"])
    assert task.setup == "decay_clone_long" and task.objective == "task"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["grid", "--workers", "0"], "--workers=0 is not allowed: --workers must be >= 1"),
        (["search", "--algo", "ppo", "--trials", "0"], "--trials=0 is not allowed"),
        (["grid", "--grace", "5", "--heartbeat", "10"], "need grace > heartbeat > 0"),
        (["grid", "--budget-scale", "0"], "--budget-scale=0.0 is not allowed"),
    ],
)
def test_sweep_refuses_bad_arguments(argv: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    sweep = importlib.import_module("ropesway_gym.experiments.sweep")
    with pytest.raises(SystemExit):
        sweep.parse_args(argv)
    assert message in capsys.readouterr().err


def test_a_failed_run_reenqueued_by_another_worker_is_a_retry() -> None:
    """The interleaving of the killed-worker race, made deterministic: worker A has failed a stale trial but not yet
    enqueued its retry when worker B finds the run with nothing under way and enqueues it; B's trial is the retry of
    the first attempt all the same (``retry_of``), and the run trains once more."""
    study = optuna.create_study(direction="maximize")
    study.enqueue_trial({trials.RUN: "r0"})
    first = study.ask({trials.RUN: optuna.distributions.CategoricalDistribution(["r0"])})
    study._storage.set_trial_user_attr(first._trial_id, "stale", True)
    study._storage.set_trial_state_values(first._trial_id, TrialState.FAIL)  # A, paused before its enqueue
    calls: list[int] = []
    trials.grid_worker(study, {"r0": lambda t: calls.append(t.number) or 1.0}, poll=0.01, log=lambda s: None)
    complete = [t for t in study.get_trials() if t.state == TrialState.COMPLETE]
    assert len(calls) == 1 and len(complete) == 1 and complete[0].user_attrs["retry_of"] == first.number


@pytest.mark.parametrize("algo", ["ppo", "recurrentppo", "sac", "tqc"])
def test_every_search_space_gives_settings_train_py_takes(algo: str) -> None:
    """Each space's samples (20 random trials) are hyperparameters the algorithm's checks accept, and PPO's include
    each rollout shape, ``gae_lambda = 1`` and a small exploration std (the fine-tuning diagnosis)."""
    optuna = pytest.importorskip("optuna")
    pytest.importorskip("sb3_contrib")
    from ropesway_gym.rl import trials
    from ropesway_gym.rl.training import ALGOS, algo_kwargs, check_algo_kwargs, check_run_keys, with_overrides

    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    seen: list[dict] = []
    for _ in range(20):
        trial = study.ask()
        hp = trials.SPACES[algo](trial)
        if isinstance(hp.get("net_arch"), str):
            hp["net_arch"] = [int(hp["net_arch"])] * 2
        full = with_overrides({"policy": "MlpLstmPolicy" if algo == "recurrentppo" else "MlpPolicy"}, hp)
        check_run_keys(full)
        check_algo_kwargs(ALGOS[algo], algo_kwargs(full))
        seen.append(hp)
        study.tell(trial, 0.0)
        # every parameter the sampler drew reaches the run (a drawn value that is dropped is a dimension of the
        # search with no effect: RecurrentPPO's space drew PPO's rollout shape until Dec 2026)
        reaches = {
            "rollout": ("n_envs", "n_steps"),
            "rnn_steps": ("n_steps",),
            "gradient_steps_per_step": ("gradient_steps",),
        }
        for name in trial.params:
            assert all(k in hp for k in reaches.get(name, (name,))), (algo, name, hp)
    if algo == "ppo":
        assert {(h["n_envs"], h["n_steps"]) for h in seen} == set(trials.ROLLOUTS.values())
        assert any(h["gae_lambda"] == 1.0 for h in seen) and min(h["log_std_init"] for h in seen) < -2.0
