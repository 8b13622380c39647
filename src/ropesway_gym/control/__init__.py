"""The classical laws: the Kalman observer of the damper point, the paper's Lyapunov controllers, passive dampers,
clipped LQR and negative stiffness, all behind Stable-Baselines3's ``predict``.
"""

from typing import Any


def __getattr__(name: str) -> Any:  # its modules load when first used
    from ropesway_gym import submodule

    return submodule(__name__, name)
