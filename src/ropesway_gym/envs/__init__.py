"""Gymnasium environments of ropesway_gym (one per file)."""

from ropesway_gym.envs.rope_sway import RopeSwayEnv

__all__ = ["RopeSwayEnv"]
