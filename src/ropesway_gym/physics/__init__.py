"""The rope's physics: Galerkin and finite-element models, the integrator, the batched plants (static and moving car),
the plant as an LTI model, the boundary motion they integrate, and the PDE solved independently.
"""

from typing import Any


def __getattr__(name: str) -> Any:  # its modules load when first used
    from ropesway_gym import submodule

    return submodule(__name__, name)
