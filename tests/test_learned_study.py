"""The learned-agents study (``ropesway study``, :mod:`ropesway_gym.experiments.study` and its ``study_runs`` and
``study_report``): its commands, its resume rule, and its statistics on runs whose scores are known."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ropesway_gym._paths import AGENTS
from ropesway_gym.evaluation import stats
from ropesway_gym.experiments import ship

pytest.importorskip("rliable")
pytest.importorskip("stable_baselines3")
from rliable import metrics as rm

from ropesway_gym.experiments import study, study_report, study_runs


def test_probability_of_improvement_is_rliables() -> None:
    """The vectorised P(X > Y) equals rliable's Mann-Whitney form, ties and unequal run counts included."""
    rng = np.random.default_rng(0)
    for _ in range(300):
        x = rng.integers(0, 4, (int(rng.integers(1, 6)), 3)).astype(float)
        y = rng.integers(0, 4, (int(rng.integers(1, 6)), 3)).astype(float)
        assert stats.probability_of_improvement(x, y) == pytest.approx(rm.probability_of_improvement(x, y), abs=1e-12)
    x = np.array([[1.0], [2.0], [3.0]])
    assert stats.probability_of_improvement(x, x) == 0.5
    assert stats.probability_of_improvement(x + 10, x) == 1.0


def test_train_command_resumes_only_a_run_with_checkpoints(tmp_path: Path) -> None:
    cmd, steps = study.train_command(tmp_path, "decay_1m", "sac", 3, 0.5)
    assert steps == study.BUDGETS["decay_1m"]["sac"][0] // 2
    assert cmd[cmd.index("--timesteps") + 1] == str(steps) and cmd[cmd.index("--seed") + 1] == "3"
    assert "--resume" not in cmd
    assert cmd[cmd.index("--task") + 1] == "decay_1m" and "scenario=free_random" in cmd
    hp = cmd[cmd.index("--hyperparams") + 1 :]
    assert "n_envs=8" in hp and "net_arch=[64, 64]" in hp and f"eval_freq={steps // study.N_VALIDATIONS}" in hp
    (tmp_path / "decay_1m" / "sac" / "s3" / "checkpoints" / "step_100").mkdir(parents=True)
    assert "--resume" in study.train_command(tmp_path, "decay_1m", "sac", 3, 0.5)[0]
    paper = study.train_command(tmp_path, "paper", "ppo", 0, 1.0)[0]
    assert "--task" not in paper and paper[paper.index("--env-kwargs") + 1] == "scenario=random"


def test_building_setups_train_randomised_and_test_nominal(tmp_path: Path) -> None:
    """The building set-ups' runs train on the building mixture with noise and delay randomised (the kwargs train.py
    parses back are the study's and a valid EnvConfig), and are tested on held-out seeds under nominal noise and
    delay, on their own plant."""
    from ropesway_gym.config import EnvConfig
    from ropesway_gym.rl import training as train

    for setup in ("building", "building_converged"):
        cmd = study.train_command(tmp_path, setup, "ppo", 0, 1.0)[0]
        assert "--task" not in cmd
        kv = train.parse_kv(cmd[cmd.index("--env-kwargs") + 1 : cmd.index("--hyperparams")], "--env-kwargs")
        assert kv == study.TRAIN_ON[setup] and EnvConfig(**kv).delay_steps_range == (3, 8)
        tests = study.test_tasks(setup)
        assert set(tests) == {"building_random", "building_heldout", "disturbed_ood"}
        for config, _, seeds in tests.values():
            assert config.noise_level_range is None and config.delay_steps_range is None and min(seeds) >= 1_000_000
            assert config.plant == ("converged" if setup == "building_converged" else "paper")


def test_scores_are_higher_for_better_policies_even_where_passive_hurts() -> None:
    """RMS tasks: the best passive damper scores 1 where it lowers the sway and -1 where it raises it; a policy
    with less sway than no damping scores above 0 on both."""
    ep = lambda v: {"value": [v] * 4, "damping": [0.0] * 4}  # noqa: E731
    refs = {"passive": "p", "tests": {"zero": {"a": ep(1.0), "b": ep(0.2)}, "p": {"a": ep(0.5), "b": ep(0.4)}}}
    assert study_report.normalise("paper", refs, np.array([0.5, 0.4])) == pytest.approx([1.0, -1.0])
    assert np.all(study_report.normalise("building", refs, np.array([0.9, 0.15])) > 0)
    assert study_report.normalise("decay_1m", {"passive": "p", "tests": {"zero": {"a": ep(0.0)}, "p": {"a": ep(2.0)}}},
                           np.array([1.0])) == pytest.approx([0.5])  # fmt: skip


def test_steps_done_reads_the_last_session(tmp_path: Path) -> None:
    assert study.steps_done(tmp_path) == 0
    lines = ['{"from": 0, "to": 500, "wall_s": 1}', '{"from": 500, "to": 900, "wall_s": 1}']
    (tmp_path / "train_time.txt").write_text("\n".join(lines) + "\n")
    assert study.steps_done(tmp_path) == 900


def fake_refs() -> dict[str, Any]:
    """decay_1m references: zero, the best passive damper at zeta 0.002 and negative stiffness at 0.006."""
    ep = lambda v, u: {"decay_1m": {"value": [v] * 10, "damping": [u] * 10}}  # noqa: E731
    return {
        "passive": "best passive (8.8 kN s/m)",
        "tests": {
            "zero": ep(0.0, 0.0),
            "best passive (8.8 kN s/m)": ep(0.002, 8.8e3),
            "control_1_t": ep(0.003, 9e3),
            "clipped LQR": ep(0.005, 5e5),
            "negative stiffness": ep(0.006, 4.8e5),
        },
        "validation": {"zero": -1000.0, "best passive": -500.0},
    }


def fake_run(seed: int, zeta: float, damping: float) -> dict[str, Any]:
    returns = [-1000.0, -750.0, -500.0 + 100 * zeta / 0.002]
    return {
        "seed": seed,
        "tests": {"decay_1m": {"value": [zeta] * 10, "damping": [damping] * 10}},
        "validation": {"timesteps": [100, 200, 300], "returns": returns},
        "train_wall_s": 60.0,
    }


def test_analyse_gives_known_aggregates_and_the_targets_follow_them(tmp_path: Path, monkeypatch: Any) -> None:
    refs = fake_refs()
    strong = [0.0080, 0.0085, 0.0090, 0.0095, 0.0200]  # 4x-10x passive, above 1.2 x negative stiffness
    weak = [0.0010, 0.0020, 0.0030, 0.0040, 0.0050]
    runs = {
        "sac": [fake_run(s, z, 1e5) for s, z in enumerate(strong)],
        "ppo": [fake_run(s, z, 1e4) for s, z in enumerate(weak)],
    }
    a = study_report.analyse("decay_1m", refs, runs, reps=200)  # the point estimates do not depend on reps
    sac, ppo = a["algorithms"]["sac"], a["algorithms"]["ppo"]
    # IQM of 5 runs: the mean of the middle 3 (rliable trims 25% each side).
    assert sac["score"]["iqm"][0] == pytest.approx(np.mean(strong[1:4]) / 0.002)
    assert sac["score"]["mean"][0] == pytest.approx(np.mean(strong) / 0.002)
    assert sac["score"]["iqm"][1] <= sac["score"]["iqm"][0] <= sac["score"]["iqm"][2]
    assert sac["improvement"]["negative stiffness"][0] == 1.0 and ppo["improvement"]["negative stiffness"][0] == 0.0
    assert ppo["improvement"][refs["passive"]][0] == pytest.approx(0.5 * 0.2 + 3 / 5)  # one tie, three above
    assert sac["improvement"]["ppo"][0] == 1.0
    assert a["curves"]["ppo"]["iqm"][:2] == pytest.approx([0.0, 0.5])  # validation returns normalised
    lines = study_report.targets("decay_1m", a, refs)
    assert "SAC" in lines[0] and "target 3x: met" in lines[0] and "intervals apart: met" in lines[1]
    # Only the weak runs: every target is missed, and the report says so.
    b = study_report.analyse("decay_1m", refs, {"ppo": runs["ppo"]}, reps=200)
    lines = study_report.targets("decay_1m", b, refs)
    assert "target 3x: missed" in lines[0] and "intervals apart: missed" in lines[1]
    study_report.plot("decay_1m", a, refs, tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 10_000
    json.dumps(a)  # the json report can hold it


def test_intervals_are_the_same_every_time() -> None:
    """Same scores, same intervals: the bootstrap is seeded (rliable itself draws from numpy's global generator)."""
    x = {"a": np.array([[1.0], [2.0], [3.0], [4.0], [9.0]])}
    iqm = lambda v: np.array([rm.aggregate_iqm(v), rm.aggregate_mean(v)])  # noqa: E731
    first = stats.interval(x, iqm)[1]["a"]
    np.random.seed(123)  # noqa: NPY002  (whatever the global state was)
    assert np.array_equal(stats.interval(x, iqm)[1]["a"], first)
    assert first[0, 1] < first[1, 1]  # a real interval, not a point


def test_a_finished_run_leaves_a_record_the_study_goes_on_from(tmp_path: Path, monkeypatch: Any) -> None:
    """A run trained here is evaluated into its record; with its directory gone (another machine, a new session)
    the record still counts it finished and gives the same result; a record of a smaller budget or of an older
    evaluation does not."""
    args = study.parse_args(["--runs", str(tmp_path / "runs"), "--records", str(tmp_path / "rec"), "--seeds", "2"])
    steps = study.budget("car_trip", "sac", 1.0)
    path = study.run_dir(args.runs, "car_trip", "sac", 2)
    path.mkdir(parents=True)
    assert (
        not study_runs.finished(args, "car_trip", "sac", 2)
        and study_runs.run_result(args, "car_trip", "sac", 2) is None
    )
    (path / "train_time.txt").write_text(json.dumps({"from": 0, "to": steps, "wall_s": 60.0}) + "\n")
    fake = fake_run(2, 0.2, 1e4) | {"version": study.EVAL_VERSION, "steps": steps}
    monkeypatch.setattr(study_runs, "evaluate_run", lambda p, setup: dict(fake))
    ev = study_runs.run_result(args, "car_trip", "sac", 2)
    assert ev is not None and ev["seed"] == 2 and ev["path"] == "car_trip/sac/s2"
    rec = study_runs.record_path(args.records, "car_trip", "sac", 2)
    assert json.loads(rec.read_text()) == ev
    (path / "train_time.txt").unlink()
    monkeypatch.setattr(
        study_runs, "evaluate_run", lambda p, setup: pytest.fail("a recorded run is not evaluated again")
    )
    assert study_runs.finished(args, "car_trip", "sac", 2) and study_report.collect(args, "car_trip") == {"sac": [ev]}
    assert not study_runs.finished(study.parse_args([*sys_args(args), "--budget-scale", "2"]), "car_trip", "sac", 2)
    rec.write_text(json.dumps(ev | {"version": study.EVAL_VERSION - 1}))
    assert not study_runs.finished(args, "car_trip", "sac", 2)


def sys_args(args: Any) -> list[str]:
    return ["--runs", str(args.runs), "--records", str(args.records), "--seeds", *map(str, args.seeds)]


@pytest.mark.parametrize("key", ["setups", "plants"])
def test_a_setup_without_runs_or_records_keeps_the_last_report(tmp_path: Path, monkeypatch: Any, key: str) -> None:
    """Runs from before the records: the report carries the set-up's last analysis over, says so, and evaluates
    nothing; a set-up with neither runs nor an analysis is left out. A ``learned_study.json`` written before the
    set-ups were called so keeps them under ``"plants"``: read the same (the report writes ``"setups"``)."""
    refs = fake_refs()
    a = study_report.analyse(
        "decay_1m", refs, {"sac": [fake_run(s, 0.004 + 0.001 * s, 1e5) for s in range(3)]}, reps=200
    )
    out = tmp_path / "out"
    out.mkdir()
    previous = {"git": "abc1234", key: {"decay_1m": a}, "references": {"decay_1m": refs}}
    (out / "learned_study.json").write_text(json.dumps(previous))
    monkeypatch.setattr(study_report, "evaluate_references", lambda *x: pytest.fail("nothing to evaluate"))
    args = study.parse_args(["--setups", "decay_1m", "paper", "--algos", "sac", "--runs", str(tmp_path / "runs"),
                             "--records", str(tmp_path / "rec"), "--out", str(out), "--reps", "200"])  # fmt: skip
    results = study_report.report_all(args)
    assert list(results["setups"]) == ["decay_1m"]  # paper: neither runs nor an analysis to carry, left out
    assert results["setups"]["decay_1m"]["carried_from"] == "abc1234"
    assert results["setups"]["decay_1m"]["algorithms"] == json.loads(json.dumps(a))["algorithms"]
    md = (out / "learned_study.md").read_text()
    assert "Carried over from the report of git abc1234" in md and "| SAC | 3 |" in md
    # A call on other set-ups keeps this one as it is.
    args.setups = ["paper"]
    assert study_report.report_all(args)["setups"]["decay_1m"] == results["setups"]["decay_1m"]
    assert "plants" not in json.loads((out / "learned_study.json").read_text())


def test_rerunning_one_algorithm_of_a_carried_setup_keeps_the_others(tmp_path: Path, monkeypatch: Any) -> None:
    """A carried-over set-up (runs from before the records) whose SAC is run again: the tables hold the new SAC
    runs only, and PPO's carried numbers stay, marked with the report they came from; a later report keeps them,
    until PPO too is run again."""
    refs = fake_refs()
    before = {"sac": [fake_run(s, 0.004, 1e5) for s in range(3)], "ppo": [fake_run(s, 0.003, 1e4) for s in range(3)]}
    old = study_report.analyse("decay_1m", refs, before, reps=200)
    out = tmp_path / "out"
    out.mkdir()
    previous = {"git": "abc1234", "setups": {"decay_1m": old | {"carried_from": "0ld0ld0"}},
                "references": {"decay_1m": refs}}  # fmt: skip
    (out / "learned_study.json").write_text(json.dumps(previous))
    new = {"sac": [fake_run(s, 0.005, 1e5) for s in range(3)], "ppo": []}
    monkeypatch.setattr(study_report, "collect", lambda args, setup: {a: r for a, r in new.items() if r})
    monkeypatch.setattr(study_report, "evaluate_references", lambda *x: refs)
    args = study.parse_args(["--setups", "decay_1m", "--algos", "sac", "ppo", "--runs", str(tmp_path / "runs"),
                             "--records", str(tmp_path / "rec"), "--out", str(out), "--reps", "200"])  # fmt: skip
    r = study_report.report_all(args)["setups"]["decay_1m"]
    assert list(r["algorithms"]) == ["sac"] and "carried_from" not in r
    assert r["earlier"]["git"] == "0ld0ld0" and list(r["earlier"]["algorithms"]) == ["ppo"]
    assert r["earlier"]["algorithms"]["ppo"]["value_iqm"] == old["algorithms"]["ppo"]["value_iqm"]
    md = (out / "learned_study.md").read_text()
    assert (
        "\n| SAC | 3 |" in md and "\n| PPO |" not in md and "| PPO | 1,000,000 | - | earlier runs (git 0ld0ld0) |" in md
    )
    assert "as the report of git 0ld0ld0 gave them" in md and "- PPO (3 runs), IQM: decay_1m 0.00300" in md
    assert study_report.report_all(args)["setups"]["decay_1m"]["earlier"] == r["earlier"]  # kept
    new["ppo"] = [fake_run(s, 0.002, 1e4) for s in range(3)]
    assert "earlier" not in study_report.report_all(args)["setups"]["decay_1m"]  # run again: in the tables


def test_the_old_flag_spellings_still_parse() -> None:
    """The set-ups were once called plants: ``ropesway study --plants`` and ``ropesway decay-objective --plant`` give
    what ``--setups`` and ``--setup`` give (``tests/test_sweeps.py``: ``ropesway sweep``'s)."""
    from ropesway_gym.experiments import decay_objective

    new = study.parse_args(["--setups", "decay_clone_long", "wind_clone_long", "--algos", "ppo"])
    old = study.parse_args(["--plants", "decay_clone_long", "wind_clone_long", "--algos", "ppo"])
    assert new.setups == ["decay_clone_long", "wind_clone_long"] and vars(old) == vars(new)
    assert study.parse_args([]).setups == list(study.SETUPS)
    for flag in ("--setup", "--plant"):
        assert decay_objective.parse_args([flag, "decay_long"]).setup == "decay_long"
    assert decay_objective.parse_args([]).setup == "decay_estimate"


def test_building_variants_train_on_16_ropes_and_test_on_others(tmp_path: Path) -> None:
    """``building_variants``: trained on the building mixture with the rope randomised over 16 ropes (floor, rope
    damping, car mass) as well as noise and delay; tested on held-out ropes between the training ones and on the
    nominal rope, under nominal noise and delay. The references run on the held-out ropes."""
    from ropesway_gym.config import EnvConfig
    from ropesway_gym.control.policies import make_reference
    from ropesway_gym.evaluation.episodes import rollout
    from ropesway_gym.rl import training as train

    cmd = study.train_command(tmp_path, "building_variants", "sac", 0, 1.0)[0]
    kv = train.parse_kv(cmd[cmd.index("--env-kwargs") + 1 : cmd.index("--hyperparams")], "--env-kwargs")
    assert kv == study.TRAIN_ON["building_variants"]
    config = EnvConfig(**kv)
    ropes = config.rope_variants
    assert ropes is not None and len(ropes) == 16 and len({(r.l, r.c_p, r.m_e) for r in ropes}) == 16
    tests = study.test_tasks("building_variants")
    assert set(tests) == {"building_random_ropes", "building_random", "building_heldout", "disturbed_ood"}
    held, _, seeds = tests["building_random_ropes"]
    assert held.scenario == "building_random" and held.rope_variants is not None and min(seeds) >= 1_000_000
    train_ropes = {(r.l, r.c_p, r.m_e) for r in ropes}
    assert not train_ropes & {(r.l, r.c_p, r.m_e) for r in held.rope_variants}
    for name, (c, _, _) in tests.items():
        assert c.noise_level_range is None and c.delay_steps_range is None
        assert (c.rope_variants is None) == (name != "building_random_ropes")
    r = rollout(make_reference("control_2_t", config), held, seeds[:2], 50, ("sway_mid",))
    assert np.all(np.isfinite(r.traces["sway_mid"])) and np.any(r.traces["sway_mid"] != 0)


def test_wind_trains_on_both_ropes_and_tests_on_the_1200_s_tasks(tmp_path: Path) -> None:
    """``wind``: trained with ``--task wind_1200s`` (the converged rope, damper 1 m above the car) on 300-s
    ``wind_random`` episodes of both ropes (``c_p = 0`` and ``LOW_C_P``), noise and delay randomised; tested on the
    two 1200-s wind tasks under nominal noise and delay, scored by sway (lower better)."""
    from ropesway_gym.config import EnvConfig
    from ropesway_gym.evaluation.tasks import LOW_C_P, get_task
    from ropesway_gym.rl import training as train

    cmd = study.train_command(tmp_path, "wind", "tqc", 0, 1.0)[0]
    assert cmd[cmd.index("--task") + 1] == "wind_1200s"
    kv = train.parse_kv(cmd[cmd.index("--env-kwargs") + 1 : cmd.index("--hyperparams")], "--env-kwargs")
    assert kv == study.TRAIN_ON["wind"]
    kwargs = study.train_env_kwargs("wind")
    assert kwargs.pop("max_episode_steps") == 3000
    config = EnvConfig(**kwargs)
    assert config.plant == "converged" and config.n_elements == 200 and config.scenario == "wind_random"
    assert config.rope_variants is not None and sorted(r.c_p for r in config.rope_variants) == [0.0, LOW_C_P]
    assert {r.l_dp for r in config.rope_variants} == {1.0} and config.noise_level_range is not None
    tests = study.test_tasks("wind")
    assert set(tests) == {"wind_1200s", "wind_lowcp_1200s"}
    for name, (c, steps, seeds) in tests.items():
        assert c == get_task(name).config and steps == 12_000 and len(seeds) == 10 and min(seeds) >= 1_000_000
        assert c.noise_level_range is None and c.delay_steps_range is None and c.rope_variants is None
    assert study_report.lower_is_better("wind") and not study_report.lower_is_better("decay_1m")
    assert study_report.strongest("wind") == "negative stiffness"
    # wind_estimate: the same tasks and training, the agents observing the observer's estimates in both
    assert study.TRAIN_ON["wind_estimate"] == {**study.TRAIN_ON["wind"], "estimate": True}
    for name, (c, _, _) in study.test_tasks("wind_estimate").items():
        assert c == get_task(name).config.replace(estimate=True)
    # decay_estimate: decay_1m's training and test, with the estimates; both keep the plain set-ups' references
    assert study.TRAIN_ON["decay_estimate"] == {**study.TRAIN_ON["decay_1m"], "estimate": True}
    ((c, steps, seeds),) = study.test_tasks("decay_estimate").values()
    assert (
        c == get_task("decay_1m").config.replace(estimate=True) and seeds == study.test_tasks("decay_1m")["decay_1m"][2]
    )
    # decay_residual: decay_estimate's, the action a residual on negative stiffness
    assert study.TRAIN_ON["decay_residual"] == {**study.TRAIN_ON["decay_estimate"], "residual": True}
    ((c, _, seeds),) = study.test_tasks("decay_residual").values()
    assert c == get_task("decay_1m").config.replace(estimate=True, residual=True)
    assert seeds == study.test_tasks("decay_1m")["decay_1m"][2]
    # decay_long: decay_estimate's on the task's 600 s
    assert study.TRAIN_ON["decay_long"] == {**study.TRAIN_ON["decay_estimate"], "max_episode_steps": 6000}
    assert study.test_tasks("decay_long") == study.test_tasks("decay_estimate")
    long = {**study.TRAIN_ON["decay_residual"], "max_episode_steps": 6000}
    assert study.TRAIN_ON["decay_residual_long"] == long
    same = {"wind_estimate": "wind", "wind_clone_long": "wind", "wind_clone_final": "wind",
            **{p: "decay_1m" for p in study.DECAY_SETUPS[1:]}}  # fmt: skip
    assert study_runs.SAME_REFERENCES == same


@pytest.mark.parametrize("setup", sorted(study.SEARCHED))
def test_a_searched_recipe_trains_with_its_trials_settings(setup: str) -> None:
    """A recipe of a search (``study.SEARCHED``) trains with exactly what ``train.py`` was given in that trial (its
    ``hyperparams``, in the committed journal), but for the validation and checkpoint periods (the trial's budget
    may be scaled); the same env steps and the same training episodes."""
    pytest.importorskip("optuna")
    import optuna

    from ropesway_gym.rl.trials import make_storage

    name, number = study.SEARCHED[setup]
    storage = make_storage(f"journal:{study.RESULTS / 'search' / (name + '.journal')}")
    trial = optuna.load_study(study_name=name, storage=storage).trials[number]
    assert trial.state == optuna.trial.TrialState.COMPLETE
    given = {k: v for k, v in trial.user_attrs["hyperparams"].items() if k not in ("eval_freq", "checkpoint_freq")}
    (algo, (steps, hp)), *_ = study.BUDGETS[setup].items()
    assert hp == given
    base = {"search_ppo_decay_clone_long_task": "decay_clone_long",
            "search_ppo_wind_clone_long_task": "wind_clone_long",
            "search_recurrentppo_decay_estimate_task": "decay_estimate"}[name]  # fmt: skip
    assert steps == study.BUDGETS[base][algo][0] and study.train_env_kwargs(setup) == study.train_env_kwargs(base)
    assert study.INIT_FROM.get(setup) == study.INIT_FROM.get(base)


@pytest.mark.parametrize("setup", sorted(study_runs.SHIP_AS))
def test_every_setup_ships_to_a_folder_ship_py_accepts(setup: str) -> None:
    """``SHIP_AS``: a folder named ``<registered RopeSway env>_<N>`` (``agents/ship.py``'s rule), whose env with the
    set-up's training kwargs is the env the runs train (``write_zoo_files``' check); set-ups that share one train on
    one env (``ship_best`` ships the best run of them all there)."""
    env_id = ship.folder_env(Path("agents") / "ppo" / study_runs.SHIP_AS[setup])
    assert ship.same_env("RopeSway-v0", env_id, study.train_env_kwargs(setup))
    for other, folder in study_runs.SHIP_AS.items():
        if folder == study_runs.SHIP_AS[setup]:
            assert study.train_env_kwargs(other) == study.train_env_kwargs(setup), (setup, other)


def test_every_setup_ships_or_says_why_not() -> None:
    assert set(study_runs.SHIP_AS) | set(study.NOT_SHIPPED) == set(study.SETUPS)
    assert not set(study_runs.SHIP_AS) & set(study.NOT_SHIPPED)


def test_ship_retrains_a_best_run_that_is_only_a_record(tmp_path: Path, monkeypatch: Any) -> None:
    """``--ship``: the best run by validation return is shipped from ``--runs``; when only its record is left it is
    reported and nothing is trained or shipped, unless ``--retrain``, which trains that seed (and no other), compares
    its held-out scores with the record's and ships it."""
    base = ["--runs", str(tmp_path / "runs"), "--records", str(tmp_path / "rec"), "--seeds", "0", "1"]
    base += ["--setups", "decay_1m", "--algos", "sac"]
    steps = study.budget("decay_1m", "sac", 1.0)
    for seed, zeta in ((0, 0.002), (1, 0.004)):  # s1 has the higher validation return
        rec = study_runs.record_path(tmp_path / "rec", "decay_1m", "sac", seed)
        rec.parent.mkdir(parents=True, exist_ok=True)
        rec.write_text(json.dumps(fake_run(seed, zeta, 1e4) | {"version": study.EVAL_VERSION, "steps": steps}))
    trained: list[int] = []
    shipped: list[list[str]] = []

    def train_one(runs: Path, setup: str, algo: str, seed: int, scale: float) -> tuple[str, float, str]:
        trained.append(seed)
        path = study.run_dir(runs, setup, algo, seed)
        path.mkdir(parents=True)
        (path / "train_time.txt").write_text(json.dumps({"from": 0, "to": steps, "wall_s": 1.0}) + "\n")
        return f"{setup}/{algo}/s{seed}", 1.0, "done; validation ..."

    monkeypatch.setattr(study_runs, "train_one", train_one)
    monkeypatch.setattr(study_runs, "shipped_seed", lambda dest: None)
    monkeypatch.setattr(study_runs, "evaluate_run", lambda p, setup: fake_run(1, 0.004, 1e4))
    monkeypatch.setattr(study_runs.subprocess, "run", lambda cmd, check: shipped.append([str(c) for c in cmd]))
    study_runs.ship_best(study.parse_args(base))
    assert trained == [] and shipped == []
    study_runs.ship_best(study.parse_args([*base, "--retrain"]))
    assert trained == [1] and len(shipped) == 1
    assert shipped[0][-2:] == [str(study.run_dir(tmp_path / "runs", "decay_1m", "sac", 1)),
                               str(AGENTS / "sac" / study_runs.SHIP_AS["decay_1m"])]  # fmt: skip


def test_setups_that_share_a_folder_ship_the_best_run_of_them_all(tmp_path: Path, monkeypatch: Any) -> None:
    """``decay_long`` and ``decay_clone_search`` both ship to ``RopeSway-DecayLong-v0_1`` (with ``decay_clone_final``,
    which has no run here): shipping either ships the run with the best validation return of both, never one over a
    better one of the other."""
    assert study_runs.SHIP_AS["decay_long"] == study_runs.SHIP_AS["decay_clone_search"]
    base = ["--runs", str(tmp_path / "runs"), "--records", str(tmp_path / "rec"), "--seeds", "0", "--algos", "ppo"]
    for setup, zeta in (("decay_long", 0.004), ("decay_clone_search", 0.007)):
        steps = study.budget(setup, "ppo", 1.0)
        rec = study_runs.record_path(tmp_path / "rec", setup, "ppo", 0)
        rec.parent.mkdir(parents=True, exist_ok=True)
        rec.write_text(json.dumps(fake_run(0, zeta, 1e4) | {"version": study.EVAL_VERSION, "steps": steps}))
        path = study.run_dir(tmp_path / "runs", setup, "ppo", 0)
        path.mkdir(parents=True)
        (path / "train_time.txt").write_text(json.dumps({"from": 0, "to": steps, "wall_s": 1.0}) + "\n")
    shipped: list[list[str]] = []
    monkeypatch.setattr(study_runs, "steps_done", lambda p: 10**9 if p.exists() else 0)
    monkeypatch.setattr(study_runs.subprocess, "run", lambda cmd, check: shipped.append([str(c) for c in cmd]))
    for setup in ("decay_long", "decay_clone_search"):
        study_runs.ship_best(study.parse_args([*base, "--setups", setup]))
    best = str(study.run_dir(tmp_path / "runs", "decay_clone_search", "ppo", 0))
    assert [cmd[-2] for cmd in shipped] == [best, best]
    assert shipped[0][-1] == str(AGENTS / "ppo" / "RopeSway-DecayLong-v0_1")


def test_every_shipped_setup_trains_on_its_registered_family() -> None:
    """A set-up's runs train on exactly the env of its family's id (what ``rl_zoo3.train --env <id>`` makes)."""
    from ropesway_gym.evaluation.tasks import FAMILIES
    from ropesway_gym.rl.agents import make_kwargs

    assert set(study.SETUP_FAMILY) == set(study.SETUPS) - set(study.NOT_SHIPPED)
    for setup, family in study.SETUP_FAMILY.items():
        f = FAMILIES[family]
        assert make_kwargs("RopeSway-v0", study.train_env_kwargs(setup)) == f.make_kwargs(), setup
        assert make_kwargs(f.gym_id, {}) == f.make_kwargs()


def test_the_command_refuses_what_it_cannot_do(capsys: Any) -> None:
    """``ropesway study``'s arguments: no jobs, no budget or no bootstrap replications are refused, naming the flag
    and its value (``--reps`` reaches the report's intervals, which refuse it too)."""
    for flag in ("--jobs", "--budget-scale", "--reps"):
        with pytest.raises(SystemExit):
            study.parse_args([flag, "0"])
        err = capsys.readouterr().err
        assert f"error: {flag}=0" in err and f"is not allowed: {flag} must be" in err
    assert study.parse_args(["--reps", "50"]).reps == 50 and study.parse_args([]).reps == stats.REPS
    with pytest.raises(ValueError, match="reps=0 is not allowed"):
        stats.interval({"a": np.ones((3, 1))}, np.mean, reps=0)
