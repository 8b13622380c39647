"""Where the repository's folders are when the package runs from a checkout (an editable install): ``agents/``,
``baselines/results/``, ``runs/``. One definition for every module that reads or writes them."""

from pathlib import Path

#: The repository's root: ``src/ropesway_gym/`` is two levels below it.
REPO = Path(__file__).resolve().parents[2]
#: The shipped agents, in rl-baselines3-zoo's layout.
AGENTS = REPO / "agents"
#: The studies' committed results.
RESULTS = REPO / "baselines" / "results"
