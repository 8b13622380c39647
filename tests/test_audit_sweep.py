"""The audit of issue 29, sweep.py: --budget-scale in range, status on a study or file that is not there, a bad
storage URL refused at once, a grid whose runs failed exits non-zero."""

from __future__ import annotations

import importlib
import time
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")
from ropesway_gym.rl import trials  # noqa: E402


@pytest.fixture(scope="module")
def sweep():  # type: ignore[no-untyped-def]
    return importlib.import_module("ropesway_gym.experiments.sweep")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["grid", "--budget-scale", "inf"], "--budget-scale=inf is not allowed: --budget-scale must be a finite"),
        (["grid", "--budget-scale", "1e-9"], "--budget-scale=1e-09 is not allowed: it gives building/ppo 0 env steps"),
        (["search", "--algo", "ppo", "--budget-scale", "1e-3"], "it gives decay_1m/ppo"),
        (["grid", "--budget-scale", "1000"], "must be a finite number > 0 and <= 100"),
    ],
)
def test_budget_scale_is_refused_out_of_range(
    sweep, argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """Weak spot: --budget-scale inf or 1e-9 was accepted, every trial failed, and the command exited 0."""
    with pytest.raises(SystemExit):
        sweep.parse_args(argv)
    assert message in capsys.readouterr().err


def test_status_of_a_missing_file_creates_nothing(sweep, tmp_path: Path) -> None:
    """Weak spot: status on a missing path created the folder and an empty database."""
    db = tmp_path / "no" / "optuna.db"
    with pytest.raises(SystemExit, match=rf"--storage='sqlite:///{db}' is not allowed: {db} does not exist"):
        sweep.main(["status", "--storage", f"sqlite:///{db}"])
    assert not (tmp_path / "no").exists()


def test_status_of_an_unknown_study_lists_the_known_ones(sweep, tmp_path: Path) -> None:
    """Weak spot: status on an unknown study was a raw KeyError."""
    url = f"sqlite:///{tmp_path / 'optuna.db'}"
    optuna.create_study(study_name="mine", storage=trials.make_storage(url))
    with pytest.raises(SystemExit, match=r"--study-name='nope' is not allowed: .* holds \['mine'\]"):
        sweep.main(["status", "--storage", url, "--study-name", "nope"])


def test_a_bad_storage_url_is_refused_at_once() -> None:
    """Weak spot: a bogus storage URL took 16 s (ten retries) to fail."""
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=r"storage='nosuch://host/db' is not allowed: NoSuchModuleError"):
        trials.make_storage("nosuch://host/db")
    assert time.perf_counter() - t0 < 5


def test_a_grid_whose_runs_failed_exits_non_zero(sweep, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sweep.trials, "grid_worker", lambda *a, **k: {"paper/ppo/s0": {"FAIL": 3}})
    url = f"sqlite:///{tmp_path / 'optuna.db'}"
    with pytest.raises(SystemExit, match=r"\['paper/ppo/s0'\] failed"):
        sweep.main(["grid", "--storage", url, "--setups", "paper", "--algos", "ppo", "--seeds", "0"])


def test_objective_task_needs_a_task_setup(sweep, capsys: pytest.CaptureFixture[str]) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(SystemExit):
        sweep.parse_args(["search", "--algo", "ppo", "--setup", "paper", "--objective", "task"])
    assert "--objective task is not allowed with --setup='paper'" in capsys.readouterr().err
    args = sweep.parse_args(["search", "--algo", "ppo", "--setup", "decay_clone_long", "--objective", "task"])
    assert args.objective == "task"


def test_task_value_is_the_tasks_metric_on_its_validation_seeds(sweep, monkeypatch: pytest.MonkeyPatch) -> None:  # type: ignore[no-untyped-def]
    """``--objective task`` scores the run's best model on its task's validation seeds, the benchmark's: here with the
    law standing in for the run's model, it is the law's own zeta_eq on those seeds (and a forced task's sway counts
    negative, to be maximised)."""
    from ropesway_gym.control.policies import make_reference
    from ropesway_gym.evaluation.episodes import score_task
    from ropesway_gym.experiments import bench
    from ropesway_gym.rl import agents

    b = bench.BENCH["decay_1m"]
    law = make_reference("negative_stiffness", b.task.config)
    monkeypatch.setattr(agents, "load_agent", lambda path, model_file=None: law)
    monkeypatch.setattr(bench, "agent_config", lambda config, path: config)
    value = sweep.task_value(Path("unused"), "decay_clone_long")
    expected = float(score_task(b.task, law, b.seeds("validation")).values.mean())
    assert value == pytest.approx(expected, rel=1e-12) and 0.006 < value < 0.008
    with pytest.raises(SystemExit, match="not scored on a task"):
        sweep.task_value(Path("unused"), "paper")


def test_a_resumed_search_draws_new_start_up_samples(sweep) -> None:  # type: ignore[no-untyped-def]
    """A worker joining a study that already holds trials samples other start-up points than the first worker did
    (a sampler seeded by the seed and the worker alone repeated them), and the same ones for the same count."""

    def first_point(n_trials: int) -> float:
        study = optuna.create_study(sampler=sweep.make_sampler(0, 0, n_trials), direction="maximize")
        trial = study.ask()
        return float(trial.suggest_float("x", 0.0, 1.0))

    assert first_point(0) == first_point(0)
    assert first_point(0) != first_point(3)


def test_importances_rank_the_parameter_the_value_depends_on(sweep, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    """Issue 30, item 3: `status` reports Optuna's parameter importances. On a study whose value depends on ``x``
    only, ``x`` ranks first; with fewer than MIN_IMPORTANCE_TRIALS complete trials nothing is claimed."""
    storage = f"journal:{tmp_path / 's.journal'}"
    study = optuna.create_study(study_name="imp", storage=trials.make_storage(storage),
                                sampler=optuna.samplers.RandomSampler(seed=0))  # fmt: skip
    objective = lambda t: (t.suggest_float("x", -1, 1) ** 2) + 1e-6 * t.suggest_float("y", -1, 1)  # noqa: E731
    study.optimize(objective, n_trials=sweep.MIN_IMPORTANCE_TRIALS - 1)
    assert sweep.importances(study) == {}
    study.optimize(objective, n_trials=30)
    imp = sweep.importances(study)
    assert list(imp) == ["x", "y"] and imp["x"] > 0.8, imp
    sweep.main(["status", "--storage", storage, "--study-name", "imp"])
    assert "importance x" in capsys.readouterr().out


def test_the_task_objective_is_not_pruned_on_validation_returns(sweep) -> None:  # type: ignore[no-untyped-def]
    """Issue 30: with ``--objective task`` a trial's reports are validation returns, which the task metric does not
    follow, so nothing prunes on them; ``--objective return`` keeps the median pruner."""
    assert isinstance(sweep.make_pruner("task"), optuna.pruners.NopPruner)
    assert isinstance(sweep.make_pruner("return"), optuna.pruners.MedianPruner)


def test_status_test_refuses_a_best_trial_without_its_model(sweep, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """``status --test SETUP`` scores the best trial's best model on the task's test seeds; where that model is not
    on this machine it says so, naming --test, the trial and the run, instead of a raw traceback."""
    storage = f"journal:{tmp_path / 't.journal'}"
    study = optuna.create_study(study_name="t", storage=trials.make_storage(storage), direction="maximize")

    def objective(t: optuna.Trial) -> float:
        t.set_user_attr("run_dir", str(tmp_path / "gone"))
        return t.suggest_float("x", 0, 1)

    study.optimize(objective, n_trials=2)
    with pytest.raises(SystemExit, match=r"--test='decay_clone_long' is not allowed here: trial \d's run .*gone"):
        sweep.main(["status", "--storage", storage, "--study-name", "t", "--test", "decay_clone_long"])
