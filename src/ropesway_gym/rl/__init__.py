"""Training learned agents: :mod:`~ropesway_gym.rl.training` (``ropesway train``, ``python train.py``).

Imports Stable-Baselines3 and torch when a module of it is imported, not before (``pip install
"ropesway_gym[rl]"``).
"""

from typing import Any


def __getattr__(name: str) -> Any:  # its modules load when first used
    from ropesway_gym import submodule

    return submodule(__name__, name)
