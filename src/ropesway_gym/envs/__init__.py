"""Gymnasium environments of ropesway_gym (one per file)."""

from ropesway_gym.envs.rope_sway import RopeSwayEnv
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv

__all__ = ["RopeSwayEnv", "RopeSwayVectorEnv"]
