"""What moves the rope: the building's first mode under wind and ground motion, the wind spectra, the FEMA P695 records,
and the named scenarios that draw an episode's start and excitation.
"""

from typing import Any


def __getattr__(name: str) -> Any:  # its modules load when first used
    from ropesway_gym import submodule

    return submodule(__name__, name)
