"""The benchmark of record (``ropesway_gym.experiments.bench``, ``ropesway bench``)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from ropesway_gym.evaluation.tasks import Task
from ropesway_gym.experiments import bench
from ropesway_gym.experiments.bench import BENCH, BenchTask, Leaderboard, agent_config, normalise, with_task

ROOT = Path(__file__).resolve().parents[1]
#: A line per result as it is measured (bench._report): a passive sweep, or a row on the test seeds.
SWEPT = re.compile(r"^\w+: best passive damper \S+ kN s/m on the validation seeds$", re.M)
LINE = re.compile(r"^\w+: [^:\n]+: (-?\d[\d.e+-]*|-) \(mean of \d+\), \d+ s$", re.M)
#: A short paper-plant task: 10 s of test 2's forcing, RMS sway, 2 validation and 2 test seeds.
TINY = BenchTask(Task("tiny", "10 s of paper test 2", {"scenario": "resonant"}, 10.0, "steady_rms", (0.0, 10.0)),
                 "paper (2 modes)", (10_000, 2), (1_000_000, 2))  # fmt: skip
with_task(TINY)


@pytest.fixture(scope="module")
def board() -> Leaderboard:
    return bench.run(["tiny"], shipped=False, progress=False, say=lambda s: None)


def test_seeds_of_every_task_are_disjoint_from_validation_and_training() -> None:
    for b in BENCH.values():
        val, test = set(b.seeds("validation")), set(b.seeds("test"))
        assert not val & test, b.name
        assert min(test) >= 1_000_000 and min(val) >= 10_000, b.name  # training envs start from seed 0
        assert b.quick is not None and b.quick.seconds < b.task.seconds


def test_zero_scores_0_and_the_best_passive_damper_1(board: Leaderboard) -> None:
    t = board.tasks["tiny"]
    assert t["rows"]["zero"]["score"] == pytest.approx(0.0, abs=1e-12)
    assert t["rows"][t["passive_label"]]["score"] == pytest.approx(1.0)
    assert {r["group"] for r in t["rows"].values()} == {"zero", "best passive", *bench.CLASSICAL}
    for r in t["rows"].values():
        assert len(r["values"]) == 2 and r["low"] <= r["mean"] <= r["high"]
        assert r["score_low"] <= r["score"] <= r["score_high"]
    # the rows' effort is the damping applied: none for zero, the constant's own for the passive damper
    assert t["rows"]["zero"]["mean_damping"] == 0.0
    assert t["rows"][t["passive_label"]]["mean_damping"] == pytest.approx(t["c_passive"], rel=1e-3)


def test_a_rows_interval_is_student_t_over_its_episodes() -> None:
    """The 95% interval of a row's mean is Student-t over the episodes (t_{0.975, 3} = 3.1824 for 4 of them); a
    failed episode (NaN) is left out of it, and the row says so."""
    v = [1.0, 2.0, 3.0, 4.0]
    half = 3.182446 * np.std(v, ddof=1) / 2
    r = bench.row_result(bench.Row("x", "reference", "zero"), "zero", v, [0.0] * 4)
    assert r["mean"] == 2.5 and (r["low"], r["high"]) == pytest.approx((2.5 - half, 2.5 + half), rel=1e-6)
    r = bench.row_result(bench.Row("x", "reference", "zero"), "zero", [*v, float("nan")], [0.0] * 5)
    assert (r["mean"], r["low"], r["high"]) == pytest.approx((2.5, 2.5 - half, 2.5 + half), rel=1e-6)
    assert r["note"] == "1 episodes failed (blow-up)"


def test_two_jobs_give_the_same_numbers_and_a_line_per_result(
    board: Leaderboard, capsys: pytest.CaptureFixture[str]
) -> None:
    """In a pool of 2 processes the scores are those of one process; each result is printed as it is measured (a
    line on stdout per sweep and per row), under the progress bar (stderr)."""
    again = bench.run(["tiny"], jobs=2, shipped=False, progress=True, say=lambda s: None)
    rows = board.tasks["tiny"]["rows"]
    assert list(again.tasks["tiny"]["rows"]) == list(rows)
    for label, r in rows.items():
        assert again.tasks["tiny"]["rows"][label]["values"] == r["values"], label
    out, err = capsys.readouterr()
    assert len(SWEPT.findall(out)) == 1 and len(LINE.findall(out)) == len(rows)
    for label, r in rows.items():
        assert f"tiny: {label}: {np.mean(r['values']):.5g} (mean of 2), " in out
    assert "test: 100%" in err and f"{len(rows)}/{len(rows)}" in err


def _no_work(*args: object, **kwargs: object) -> None:
    raise AssertionError("an episode ran before the arguments were checked")


PPO_DIR = ROOT / "agents" / "ppo" / "RopeSway-PaperRandom-v0_1"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--agent", "X=/nonexistent/path"],
            "agent='X=/nonexistent/path' is not allowed: agent must be NAME=PATH with PATH a run folder",
        ),
        (["--agent", f"={PPO_DIR}"], f"--agent '={PPO_DIR}' is not allowed: give NAME=PATH"),
        (["--agent", "X="], "--agent 'X=' is not allowed: give NAME=PATH"),
        (["--agent", "a=agents"], "path='agents' is not allowed: a run folder must contain config.yml"),
        (["--tasks", "nope"], "argument --tasks: invalid choice: 'nope'"),
        (["--jobs", "0"], "--jobs=0 is not allowed"),
    ],
)
def test_ropesway_bench_refuses_bad_arguments_before_any_episode(
    args: list[str], message: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:  # fmt: skip
    """``ropesway bench --agent X=/nonexistent`` and the like are refused in seconds with a message naming the
    argument, before any episode and before anything is written."""
    from ropesway_gym.cli import main

    monkeypatch.setattr(bench, "_work", _no_work)
    monkeypatch.chdir(ROOT)  # relative agent paths
    with pytest.raises(SystemExit) as e:
        main(["bench", "--tasks", "paper_test1", "--quick", "--no-shipped", "--jobs", "1", "--no-progress", "--out",
              str(tmp_path / "out"), *args])  # fmt: skip
    assert message in f"{e.value.code}\n{capsys.readouterr().err}"
    assert not (tmp_path / "out").exists()


def test_ropesway_bench_end_to_end_without_a_progress_bar(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The command on paper test 1, quick: the leaderboard's files, the summary and a line per result on stdout, no
    progress bar; and the physics of the task: the uncontrolled rope of test 1 (c_p = 0) keeps its energy."""
    from ropesway_gym.cli import main

    argv = ["--tasks", "paper_test1", "--quick", "--no-shipped", "--no-progress", "--jobs", "1", "--out", str(tmp_path)]
    assert main(["bench", *argv]) == 0
    out, err = capsys.readouterr()
    data = json.loads((tmp_path / "leaderboard.json").read_text())
    t = data["tasks"]["paper_test1"]
    assert data["settings"]["command"] == "ropesway bench " + " ".join(argv) and data["settings"]["quick"]
    assert "A quick smoke run" in (tmp_path / "leaderboard.md").read_text()
    assert "## Summary" in out and f"Written: {tmp_path / 'leaderboard.json'}" in out
    assert len(SWEPT.findall(out)) == 1 and len(LINE.findall(out)) == len(t["rows"]) == 2 + len(bench.CLASSICAL)
    assert "%|" not in err
    # free vibration from q(0) = 20, q_dot(0) = 5 without damping: RMS sway about its 1.6-m amplitude / sqrt(2)
    assert t["rows"]["zero"]["mean"] == pytest.approx(1.6 / np.sqrt(2), rel=0.1)
    assert t["rows"][t["passive_label"]]["mean"] < 0.5 * t["rows"]["zero"]["mean"]


def test_the_best_passive_damper_is_the_best_constant_on_the_validation_seeds(board: Leaderboard) -> None:
    t = board.tasks["tiny"]
    tried = {float(c): v for c, v in t["passive_sweep"].items()}
    assert len(tried) >= len(bench.SWEEP)
    assert min(tried, key=lambda c: tried[c]) == t["c_passive"]  # RMS sway: lower is better
    # and it is a damper, not the zero policy: test 2's resonance is damped by some constant
    assert t["rows"][t["passive_label"]]["mean"] < t["rows"]["zero"]["mean"]


def test_normalised_score_is_linear_between_zero_and_the_passive_damper() -> None:
    """0 for zero, 1 for the passive damper, linear between; the interval is paired by episode: a row that is the
    passive damper's episodes shifted by a constant has a zero-width interval, however the episodes spread."""
    t = {"passive_label": "p", "rows": {
        "zero": {"mean": 2.0, "values": [1.0, 3.0]},
        "p": {"mean": 1.0, "values": [0.5, 1.5]},
        "x": {"mean": 0.5, "values": [0.0, 1.0]},
        "y": {"mean": 0.5, "values": [-0.5, 1.5]},
    }}  # fmt: skip
    normalise(t)
    x, y = t["rows"]["x"], t["rows"]["y"]
    assert (x["score"], x["score_low"], x["score_high"]) == pytest.approx((1.5, 1.5, 1.5))
    assert y["score"] == pytest.approx(1.5) and y["score_low"] < 1.5 < y["score_high"]
    # y - p = [-1, 0]: t_{0.975, 1} sd / sqrt(2) = 12.706 * 0.7071 / 1.4142, over |best passive - zero| = 1
    half = 12.706 * np.std([-1.0, 0.0], ddof=1) / np.sqrt(2)
    assert y["score_high"] - 1.5 == pytest.approx(half, rel=1e-4)
    assert t["rows"]["zero"]["score"] == pytest.approx(0.0)


def test_leaderboard_round_trips_through_json_and_writes_its_files(board: Leaderboard, tmp_path: Path) -> None:
    files = board.write(tmp_path)
    assert {f.name for f in files} >= {"leaderboard.json", "leaderboard.md"}
    again = Leaderboard.from_dict(json.loads((tmp_path / "leaderboard.json").read_text()))
    assert again.markdown() == board.markdown()
    md = board.markdown()
    assert "## tiny" in md and "| negative stiffness |" in md and "normalised score" in md


def test_an_agent_runs_with_the_observation_it_was_trained_with() -> None:
    path = ROOT / "agents" / "ppo" / "RopeSway-DecayEstimate-v0_1"  # trained with estimate=True
    cfg = agent_config(BENCH["decay_1m"].task.config, path)
    assert cfg.estimate and not BENCH["decay_1m"].task.config.estimate
    # the rope, its excitation, sensors and actuator are the task's
    for k in ("scenario", "plant", "n_elements", "params", "delay_steps", "noise_level", "cutoff_hz"):
        assert getattr(cfg, k) == getattr(BENCH["decay_1m"].task.config, k)


def test_a_bad_agent_is_refused_before_any_episode(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="agent"):
        bench.run(["tiny"], agents={"mine": str(tmp_path / "nothing")}, shipped=False, progress=False)
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="empty"):
        bench.run(["tiny"], agents={"mine": str(tmp_path / "empty")}, shipped=False, progress=False)


def test_unknown_task_is_refused_naming_the_known_ones() -> None:
    with pytest.raises(ValueError, match="decay_1m"):
        bench.run(["nope"], progress=False)


def test_ropesway_list_names_ids_tasks_and_references(capsys: pytest.CaptureFixture[str]) -> None:
    from ropesway_gym.cli import main

    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for word in ("RopeSway-v0", "RopeSway-WindHeldout1200s-v0", "decay_1m", "car_trip", "negative_stiffness"):
        assert word in out


def test_wind_heldout_sways_the_building_over_other_terrains() -> None:
    from ropesway_gym.config import plant_model
    from ropesway_gym.excitation.building import BuildingParams, force_spectrum
    from ropesway_gym.excitation.scenarios import get_scenario
    from ropesway_gym.excitation.wind import ALPHA_CITY, KAPPA_CITY

    model = plant_model(BENCH["wind_heldout_1200s"].task.config)
    sc = get_scenario("wind_heldout")
    rms = [float(np.std(sc.sample(model, np.random.default_rng(s)).disturbance.f1)) for s in range(3)]
    assert all(0.005 < r < 1.0 for r in rms), rms  # the roof sways by centimetres to decimetres
    b, f = BuildingParams(frequency=0.08, damping=0.02), np.array([0.05, 0.08, 0.12])
    city = force_spectrum(b, 400.0, 40.0, "along", f)
    assert np.array_equal(city, force_spectrum(b, 400.0, 40.0, "along", f, (ALPHA_CITY, KAPPA_CITY)))
    rough = force_spectrum(b, 400.0, 40.0, "along", f, (0.4, 0.03))
    # at the same roof speed a rougher terrain's slower profile below the roof outweighs its stronger gusts here
    assert np.all(np.abs(rough / city - 1.0) > 0.1)


def test_an_agent_that_cannot_run_a_task_is_a_row_that_says_why(tmp_path: Path) -> None:
    """An agent trained with the observer's estimates cannot run a car trip (``estimate=True`` refuses a moving car):
    the task gets a row saying so, and the run goes on (it used to end there, losing every result)."""
    trip = BenchTask(Task("tiny_trip", "10 s of a car trip", {"scenario": "car_trip", "plant": "converged",
                                                               "n_elements": 40}, 10.0, "steady_rms", (0.0, 10.0)),
                     "converged", (10_000, 2), (1_700_000, 2))  # fmt: skip
    with_task(trip)
    agent = ROOT / "agents" / "ppo" / "RopeSway-DecayEstimate-v0_1"
    said: list[str] = []
    board = bench.run(["tiny_trip"], agents={"mine": str(agent)}, shipped=False, progress=False, say=said.append)
    row = board.tasks["tiny_trip"]["rows"]["mine"]
    assert row["note"].startswith("not run: ") and "moving car" in row["note"] and not np.isfinite(row["mean"])
    assert any("mine is not run" in s for s in said)
    assert "| mine | not run |" in board.markdown()
    assert np.isfinite(board.tasks["tiny_trip"]["rows"]["negative stiffness"]["mean"])


def test_a_row_that_fails_is_recorded_and_the_others_are_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(bench.CLASSICAL, "broken law", ("negative_stiffness", {"no_such_gain": 1.0}))
    said: list[str] = []
    board = bench.run(["tiny"], shipped=False, progress=False, say=said.append)
    row = board.tasks["tiny"]["rows"]["broken law"]
    assert row["note"].startswith("failed: ValueError: no_such_gain=1.0 is not allowed")
    assert not np.isfinite(row["mean"])
    assert any("broken law FAILED" in s for s in said)
    assert np.isfinite(board.tasks["tiny"]["rows"]["negative stiffness"]["mean"])


def test_an_agent_given_as_a_model_in_its_run_folder_is_that_model() -> None:
    """``--agent NAME=RUN/<model>.zip`` runs that model of the run (``best_model.zip`` of a train.py run, the study's
    pick) with the run's statistics and interface: here a zoo folder's own model, the same row as the folder."""
    agent = ROOT / "agents" / "ppo" / "RopeSway-PaperRandom-v0_1"
    board = bench.run(["tiny"], agents={"folder": str(agent), "model": str(agent / "RopeSway-PaperRandom-v0.zip")},
                      shipped=False, progress=False, say=lambda s: None)  # fmt: skip
    rows = board.tasks["tiny"]["rows"]
    assert np.isfinite(rows["folder"]["mean"]) and rows["model"]["values"] == rows["folder"]["values"]


def _bench_refuses(args: list[str], out: Path, monkeypatch: pytest.MonkeyPatch,
                   capsys: pytest.CaptureFixture[str]) -> str:  # fmt: skip
    """``ropesway bench`` on paper test 1 (quick, no shipped agents) with ``args``: refused (SystemExit) before any
    episode; the message."""
    from ropesway_gym.cli import main

    monkeypatch.setattr(bench, "_work", _no_work)
    with pytest.raises(SystemExit) as e:
        main(["bench", "--tasks", "paper_test1", "--quick", "--no-shipped", "--jobs", "1", "--no-progress", "--out",
              str(out), *args])  # fmt: skip
    return f"{e.value.code}\n{capsys.readouterr().err}"


@pytest.mark.parametrize(
    "name", ["zero", "control_1_t", "negative stiffness", "active bound", "best passive", "best passive (30 kN s/m)",
             "PPO", "SAC", "TQC", "RecurrentPPO"],
)  # fmt: skip
def test_ropesway_bench_refuses_an_agent_named_as_a_row_of_its_own(
    name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """``--agent zero=PATH`` would overwrite the zero row, every score's origin; ``--agent PPO=PATH`` the shipped
    agent's (reserved with ``--no-shipped`` too): refused naming --agent, the name and the reserved names."""
    message = _bench_refuses(["--agent", f"{name}={PPO_DIR}"], tmp_path / "out", monkeypatch, capsys)
    assert f"--agent {name}={PPO_DIR} is not allowed: NAME {name!r} is a row of the benchmark's own" in message
    assert "'zero', 'best passive', 'control_1_t'" in message and "'RecurrentPPO'" in message
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("names", [("mine", "mine"), (" mine", "mine")])
def test_ropesway_bench_refuses_an_agent_name_given_twice(
    names: tuple[str, str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """``dict(args.agent)`` kept the last of two ``--agent mine=...``: the first run was silently dropped."""
    model = PPO_DIR / "RopeSway-PaperRandom-v0.zip"
    args = ["--agent", f"{names[0]}={PPO_DIR}", "--agent", f"{names[1]}={model}"]
    message = _bench_refuses(args, tmp_path / "out", monkeypatch, capsys)
    assert f"--agent mine={model} is not allowed: the name 'mine' is given twice" in message
    assert f"(also --agent mine={PPO_DIR}); each NAME must be unique" in message
    assert not (tmp_path / "out").exists()


def test_bench_refuses_a_blank_agent_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    message = _bench_refuses(["--agent", f"  ={PPO_DIR}"], tmp_path / "out", monkeypatch, capsys)
    assert f"--agent '  ={PPO_DIR}' is not allowed: give NAME=PATH" in message
    assert not (tmp_path / "out").exists()
    for name in ("  ", "", " mine"):
        with pytest.raises(ValueError, match=f"--agent {name!r}=.* is not allowed: NAME must be a non-blank name"):
            bench.run(["tiny"], agents={name: str(PPO_DIR)}, shipped=False, progress=False)


def test_ropesway_bench_refuses_an_unwritable_out_before_any_episode(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """An ``--out`` that cannot be written was found by ``Leaderboard.write``, after the whole run: everything
    measured was lost in a traceback. (A file where a folder must go: root may write anywhere else.)"""
    (tmp_path / "file").write_text("")
    out = tmp_path / "file" / "out"
    message = _bench_refuses([], out, monkeypatch, capsys)
    assert f"--out={str(out)!r} is not allowed: it must be a writable directory" in message


def _copy_agent(tmp_path: Path) -> Path:
    import shutil

    agent = tmp_path / "agent"
    shutil.copytree(PPO_DIR, agent)
    return agent


def test_ropesway_bench_refuses_an_agent_that_does_not_load_before_any_episode(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A corrupt model was found on the test seeds, after the validation stage, and became a failed row."""
    agent = _copy_agent(tmp_path)
    (agent / "RopeSway-PaperRandom-v0.zip").write_bytes(b"not a zip")
    message = _bench_refuses(["--agent", f"mine={agent}"], tmp_path / "out", monkeypatch, capsys)
    assert f"--agent mine={agent} is not allowed: it does not run on task paper_test1: ValueError: " in message
    assert "RopeSway-PaperRandom-v0.zip does not load as a ppo model" in message
    assert not (tmp_path / "out").exists()


def test_ropesway_bench_refuses_an_agent_whose_observation_does_not_fit_before_any_episode(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A run that says it saw 4 observations of history (``n_history: 4``) and a model that takes one: no
    :data:`bench.INTERFACE` adaptation fits it; refused naming the agent, before any episode."""
    agent = _copy_agent(tmp_path)
    args_yml = agent / "RopeSway-PaperRandom-v0" / "args.yml"
    args_yml.write_text(args_yml.read_text().replace("  scenario: random\n", "  scenario: random\n  n_history: 4\n"))
    message = _bench_refuses(["--agent", f"mine={agent}"], tmp_path / "out", monkeypatch, capsys)
    assert f"--agent mine={agent} is not allowed: it does not run on task paper_test1: ValueError: " in message
    assert "takes observations of shape" in message
    assert not (tmp_path / "out").exists()


def test_an_agent_is_not_loaded_on_tasks_it_does_not_run_on(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A paper-plant agent is not a row of a converged task: its model is not tried there (the run goes on to its
    first episode, here refused by the stub)."""
    agent = _copy_agent(tmp_path)
    (agent / "RopeSway-PaperRandom-v0.zip").write_bytes(b"not a zip")
    monkeypatch.setattr(bench, "_work", _no_work)
    with pytest.raises(AssertionError, match="an episode ran"):
        bench.run(["decay_1m"], agents={"mine": str(agent)}, quick=True, shipped=False, progress=False,
                  say=lambda s: None)  # fmt: skip
