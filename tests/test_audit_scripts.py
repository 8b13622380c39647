"""The audit of issue 29, scripts: --quick does not hide a bad --episodes or --steps; --steps 0 is refused, not a
division by zero."""

from __future__ import annotations

import sys

import pytest
from script_loader import load_script


@pytest.mark.parametrize(
    ("argv", "message"), [(["--episodes", "0"], "--episodes=0"), (["--steps", "-1"], "--steps=-1")]
)
def test_benchmark_quick_refuses_bad_counts(argv: list[str], message: str) -> None:
    benchmark = load_script("benchmark", "baselines/benchmark.py")
    with pytest.raises(SystemExit, match=f"{message} is not allowed"):
        benchmark.main(["--quick", *argv])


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
