"""The sensors (laser sway sensors, noise) and the actuator (action mapping, delay, 10 Hz filter, clip)."""

from typing import Any


def __getattr__(name: str) -> Any:  # its modules load when first used
    from ropesway_gym import submodule

    return submodule(__name__, name)
