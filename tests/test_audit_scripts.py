"""The audit of issue 29, scripts: --quick does not hide a bad count (``ropesway bench --jobs``, the throughput
benchmark's --steps); --steps 0 is refused, not a division by zero."""

from __future__ import annotations

import importlib

import pytest


@pytest.mark.parametrize("jobs", ["0", "-1"])
def test_bench_quick_refuses_bad_counts(jobs: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """``ropesway bench --quick`` does not hide a bad count: ``--jobs 0`` is refused before anything runs (the
    retired baselines/benchmark.py's ``--episodes 0`` and ``--steps -1``; bench has no such counts)."""
    from ropesway_gym.cli import main
    from ropesway_gym.experiments import bench

    def no_run(*args: object, **kwargs: object) -> None:
        raise AssertionError("the benchmark ran before --jobs was checked")

    monkeypatch.setattr(bench, "run", no_run)
    with pytest.raises(SystemExit, match=f"--jobs={jobs} is not allowed"):
        main(["bench", "--quick", "--no-shipped", "--tasks", "paper_test1", "--jobs", jobs])


@pytest.mark.parametrize(
    ("module", "argv", "message"),
    [
        ("throughput", ["--steps", "0"], "--steps=0 is not allowed"),
        ("throughput", ["--modes", "0"], "--modes=0 is not allowed"),
        ("step_cost", ["--seconds", "0"], "--seconds=0.0 --num-envs=64 is not allowed"),
    ],
)
def test_bench_scripts_refuse_empty_measurements(module: str, argv: list[str], message: str,
                                                 capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    """The speed benchmarks (``ropesway_gym.experiments.throughput``, ``.step_cost``: ``baselines/bench_env.py``,
    ``bench_converged.py``) refuse a measurement of nothing before timing anything."""
    main = importlib.import_module(f"ropesway_gym.experiments.{module}").main
    with pytest.raises(SystemExit):
        main(argv)
    assert message in capsys.readouterr().err
