"""The README: short, its generated blocks made again from the registry and the committed leaderboard, and the
numbers it quotes printed again by the commands it quotes (those that take under a minute).

Cross-machine tolerance of the quoted returns: the printed numbers depend on torch's kernels (the agent) and on
numba's compiled integrator. Measured on the development machine: scaling the agent's every action by 1 +- 1e-6 (about
eight float32 ulps, more than a different summation order changes a [64, 64] network's output) moves the episode's
return by 3e-4 (606.1160 -> 606.1157 / 606.1162) and its final sway by less than 1e-5 m: the closed loop is a decay,
and it damps such differences. The tests allow 0.01 on a return (30x that, plus the print's rounding) and 0.002 m on
a sway.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

from ropesway_gym.experiments import catalog
from ropesway_gym.experiments.bench import BENCH, Leaderboard

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_readme_is_short() -> None:
    assert len(README.splitlines()) <= 150


def test_readme_generated_blocks_are_made_again_identically() -> None:
    """The env-id table and the leaderboard's summary are generated (``ropesway docs --readme README.md``), not
    typed: made again from the registry and ``baselines/results/leaderboard.json``, they are the README's."""
    assert catalog.readme(README) == README
    for name in catalog.BLOCKS:
        start, end = catalog.markers(name)
        assert README.index(start) < README.index(end)
    ids = re.findall(r"^\| `(RopeSway-[A-Za-z0-9]+-v0|RopeSway-v0)` \|", README, re.M)
    assert ids == [r["id"] for r in catalog.env_ids()] and len(ids) >= 20
    board = Leaderboard.from_dict(json.loads((ROOT / "baselines" / "results" / "leaderboard.json").read_text()))
    assert not board.settings["quick"] and set(board.tasks) == set(BENCH)


def test_the_env_table_names_agents_by_the_projects_algorithm_names() -> None:
    """One name per algorithm: the table says ``recurrentppo``; ``ppo_lstm`` is only zoo's folder."""
    from ropesway_gym.rl.agents import canonical_algo, zoo_name

    assert all(canonical_algo(z) == ours and zoo_name(ours) == z for z, ours in catalog.ZOO_ALGOS.items())
    table = catalog.env_table()
    assert "ppo_lstm" not in table and "recurrentppo" in table


def test_a_stale_block_is_found_and_rewritten() -> None:
    stale = README.replace("| `RopeSway-v0` | default |", "| `RopeSway-v0` | typed by hand |")
    assert stale != README and catalog.readme(stale) == README
    out = subprocess.run([sys.executable, "-m", "ropesway_gym.cli", "docs", "--readme", "README.md", "--check"],
                         capture_output=True, text=True, cwd=ROOT)  # fmt: skip
    assert out.returncode == 0, out.stdout + out.stderr
    assert "up to date" in out.stdout


def _numbers(text: str) -> list[float]:
    return [float(x) for x in re.findall(r"[-+]?\d+\.\d+", text)]


def test_readme_usage_block_prints_what_the_readme_says() -> None:
    """The usage block runs as written and prints the returns and sways the ``text`` block after it quotes."""
    m = re.search(r"## Usage\s+```python\n(.*?)```\s+prints.*?```text\n(.*?)```", README, re.S)
    assert m is not None
    code, quoted = m.group(1), m.group(2)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    got, want = out.stdout.strip().splitlines(), quoted.strip().splitlines()
    assert [g.split(":")[0] for g in got] == [w.split(":")[0] for w in want]
    for g, w in zip(got, want, strict=True):
        (g_ret, g_sway), (w_ret, w_sway) = _numbers(g), _numbers(w)
        assert abs(g_ret - w_ret) <= 0.01 and abs(g_sway - w_sway) <= 0.002, (g, w)
    record = json.loads((ROOT / "agents/ppo/RopeSway-DecayEstimate-v0_1/evaluation.json").read_text())
    assert abs(record["returns"][record["seeds"].index(20000)] - _numbers(want[1])[0]) <= 0.01


def test_readme_zoo_enjoy_command_prints_the_quoted_return() -> None:
    """The README's rl-baselines3-zoo command, run as written, prints the mean reward the README quotes."""
    m = re.search(r"this prints `Mean reward: (-?\d+\.\d+) \+/- 0\.00`:\s+```bash\n(python -m rl_zoo3\.enjoy .*?)\n```",
                  README, re.S)  # fmt: skip
    assert m is not None
    quoted, command = float(m.group(1)), m.group(2).split()
    out = subprocess.run([sys.executable, *command[1:]], capture_output=True, text=True, cwd=ROOT, check=True)
    got = re.search(r"Mean reward: (-?\d+\.\d+)", out.stdout)
    assert got is not None, out.stdout[-2000:]
    assert abs(float(got.group(1)) - quoted) <= 0.01
