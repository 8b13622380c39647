"""Scoring episodes: the named tasks and training families (:mod:`~ropesway_gym.evaluation.tasks`), the one rollout
loop (:mod:`~ropesway_gym.evaluation.episodes`), the metrics (:mod:`~ropesway_gym.evaluation.metrics`: ``zeta_eq``,
steady amplitude, RMS) and the intervals (:mod:`~ropesway_gym.evaluation.stats`).

``from ropesway_gym.evaluation import rollout`` (the module path of earlier releases) still gives the rollout's
names: they load from :mod:`~ropesway_gym.evaluation.episodes` when first asked for.
"""

from typing import Any

#: The names of the earlier ``ropesway_gym.evaluation`` module, now in ``evaluation.episodes``.
_ROLLOUT = ("Rollout", "TaskScores", "config_and_steps", "rollout", "score_task")


def __getattr__(name: str) -> Any:
    if name in _ROLLOUT:
        from ropesway_gym.evaluation import episodes as module

        return getattr(module, name)
    from ropesway_gym import submodule  # its modules load when first used

    return submodule(__name__, name)
