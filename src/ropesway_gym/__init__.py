"""ropesway_gym: semi-active damping of elevator rope sway as a Gymnasium environment.

``import ropesway_gym`` registers ``RopeSway-v0`` (with its native vector env for ``gym.make_vec``). The
physics (``params``, ``model``, ``integrator``, ``plant``) imports numpy, and numba for the three inner loops
(integrator, actuator lag, sums of sines); ``envs`` wraps it for
Gymnasium; ``policies`` holds the paper's Lyapunov controllers and passive baselines behind
Stable-Baselines3's ``predict``.
"""

from gymnasium.envs.registration import register

from ropesway_gym import policies
from ropesway_gym.actuator import DampingMapping
from ropesway_gym.envs.rope_sway import RopeSwayEnv
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.model import RopeModel
from ropesway_gym.params import RopeParams
from ropesway_gym.tasks import TASKS, register_tasks

__version__ = "0.1.0"
__all__ = ["TASKS", "DampingMapping", "RopeModel", "RopeParams", "RopeSwayEnv", "RopeSwayVectorEnv", "policies"]

register(
    id="RopeSway-v0",
    entry_point="ropesway_gym.envs.rope_sway:RopeSwayEnv",
    vector_entry_point="ropesway_gym.envs.rope_sway_vector:RopeSwayVectorEnv",
    max_episode_steps=2000,
)
register_tasks()  # RopeSway-Decay1m-v0 and the other named tasks of ropesway_gym.tasks
