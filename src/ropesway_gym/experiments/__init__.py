"""The experiment layer: what the project measures, written once.

* :mod:`~ropesway_gym.evaluation.stats`: means and intervals over episodes (and, with rliable, over runs);
* :mod:`~ropesway_gym.experiments.stamp`: the machine, the versions and the git commit a result was made with;
* :mod:`~ropesway_gym.experiments.study`: the learned-agents study (``ropesway study``): its design and command, its
  runs (:mod:`~ropesway_gym.experiments.study_runs`) and its report (:mod:`~ropesway_gym.experiments.study_report`);
* :mod:`~ropesway_gym.experiments.bench`: the benchmark of record (``ropesway bench``): named tasks with their
  validation and test seeds, every classical reference and the best shipped agent per algorithm, one leaderboard.

Imports point down: this package uses the envs, policies and learned agents, and nothing below it imports it.
"""

from typing import Any


def __getattr__(name: str) -> Any:  # its modules load when first used
    from ropesway_gym import submodule

    return submodule(__name__, name)
