"""The audit of issue 29, scripts: --quick does not hide a bad count (``ropesway bench --jobs``, bench_env.py's
--steps); --steps 0 is refused, not a division by zero."""

from __future__ import annotations

import sys

import pytest
from script_loader import load_script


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
    ("script", "argv", "message"),
    [
        ("bench_env", ["--steps", "0"], "--steps=0 is not allowed"),
        ("bench_env", ["--modes", "0"], "--modes=0 is not allowed"),
        ("bench_converged", ["--seconds", "0"], "--seconds=0.0 --num-envs=64 is not allowed"),
    ],
)
def test_bench_scripts_refuse_empty_measurements(
    script: str, argv: list[str], message: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    module = load_script(script, f"baselines/{script}.py")
    monkeypatch.setattr(sys, "argv", [script, *argv])
    with pytest.raises(SystemExit):
        module.main()
    assert message in capsys.readouterr().err
