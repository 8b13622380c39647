"""Named tasks on the converged rope where the damper's authority dominates, and the metric each is scored by.

With Table 1's rope damping the rope damps its first mode at 1.53% by itself, nine times what the best damper
1 m above the car adds (0.175%; ``baselines/authority_budget.py``): there every law is a small share of the
damping and a benchmark measures noise. The tasks here take that share away:

========================  ======================================================================================
``decay_1m``              the paper's test-1 start (``q(0) = 20, q_dot(0) = 5``), ``c_p = 0``, ``l_dp = 1 m``: 600 s
``decay_3m``              the same with the damper 3 m above the car
``decay_lowcp_1m``        the test-1 start with a low rope damping, ``c_p = 0.002`` (``zeta_rope = 0.097%``), 1 m
``decay_lowcp_3m``        the same, 3 m
``resonant_lowcp_1m``     at rest, the machine room moving 2 cm at the rope's exact first frequency, ``c_p = 0.002``,
                          ``l_dp = 1 m``: 1500 s
``wind_1200s``            sustained building sway: along-wind at 35-45 m/s on a building tuned to 0.95-1.05 times
                          the rope's first frequency (scenario ``wind_resonant``), ``c_p = 0``, ``l_dp = 1 m``: 1200 s
``wind_lowcp_1200s``      the same with ``c_p = 0.002``
``wind_heldout_1200s``    held out of the wind tasks' training: along-wind at 30-35 or 45-50 m/s over other terrains
                          on a building at 0.85-0.95 or 1.05-1.2 times the rope's first frequency (scenario
                          ``wind_heldout``), ``c_p = 0``, ``l_dp = 1 m``: 1200 s
========================  ======================================================================================

All keep the env's defaults otherwise: three laser sensors with +-1 cm uniform noise, the 10 Hz actuator filter,
the 5-sample delay, decisions every 0.1 s, the converged plant of 200 elements. A free decay is scored by the
equivalent first-mode damping ratio ``zeta_eq`` of ``info["q"][:, 0]``
(:func:`ropesway_gym.evaluation.metrics.equivalent_damping`)
over ``window``; the resonant task by the mid-rope sway's amplitude over ``window``
(:func:`ropesway_gym.evaluation.metrics.steady_amplitude`), whose drift says how steady it is; the wind tasks by the RMS
mid-rope sway over the last third (:func:`ropesway_gym.evaluation.metrics.steady_rms`), random forcing having no steady
amplitude. The episode length is
``steps`` (``seconds`` / 0.1 s) and may be changed for any of them (``Task.with_seconds``).

Each task is registered with Gymnasium as ``RopeSway-<Name>-v0`` (``gymnasium.make("RopeSway-Decay1m-v0")``,
``gymnasium.make_vec("RopeSway-Decay1m-v0", num_envs=8, vectorization_mode="vector_entry_point")``), and
``train.py --task decay_1m`` trains on it.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal

from ropesway_gym._checks import is_finite, require

if TYPE_CHECKING:  # the config (numba, scipy) loads when a task's config is asked for, not at registration
    from ropesway_gym.config import EnvConfig

Metric = Literal["zeta_eq", "steady_amplitude", "steady_rms"]

#: ``EnvConfig``'s default ``dt`` (s) and ``frame_skip`` (``tests/test_package.py`` checks they are).
DEFAULT_DT, DEFAULT_FRAME_SKIP = 0.01, 10
#: The low rope damping of the ``lowcp`` tasks (N s/m^2): first-mode ratio ``c_p / (2 rho omega_1) = 0.097%``.
LOW_C_P = 0.002


@dataclass(frozen=True)
class Task:
    """A named task: the env's arguments, the episode length and how an episode is scored.

    Attributes:
        name: the task's key in :data:`TASKS`.
        description: one line.
        env_kwargs: ``EnvConfig`` arguments (YAML scalars; ``params`` a dict of :class:`RopeParams` fields).
        seconds: episode length, s.
        metric: ``"zeta_eq"`` (free decay), ``"steady_amplitude"`` (harmonic forcing) or ``"steady_rms"``
            (random forcing).
        window: the part of the episode the metric is fitted over, s.
    """

    name: str
    description: str
    env_kwargs: dict[str, Any] = field(hash=False)
    seconds: float
    metric: Metric
    window: tuple[float, float]

    def __post_init__(self) -> None:
        ok = is_finite(self.seconds) and self.seconds > 0
        require(ok, "seconds", self.seconds, "a finite number > 0 s")
        lo, hi = self.window
        require(0 <= lo < hi <= self.seconds, "window", self.window, f"(t0, t1) with 0 <= t0 < t1 <= {self.seconds}")
        ok = self.metric in ("zeta_eq", "steady_amplitude", "steady_rms")
        require(ok, "metric", self.metric, "'zeta_eq', 'steady_amplitude' or 'steady_rms'")

    @cached_property
    def config(self) -> EnvConfig:
        from ropesway_gym.config import EnvConfig

        return EnvConfig(**self.env_kwargs)

    @property
    def steps(self) -> int:
        """Decisions per episode: ``seconds`` over the decision period ``dt * frame_skip`` (the env's defaults
        unless ``env_kwargs`` sets them; read without building the config, so that registering loads nothing)."""
        kw = self.env_kwargs
        return round(self.seconds / (kw.get("dt", DEFAULT_DT) * kw.get("frame_skip", DEFAULT_FRAME_SKIP)))

    @property
    def gym_id(self) -> str:
        return "RopeSway-" + "".join(w.capitalize() for w in self.name.split("_")) + "-v0"

    def with_seconds(self, seconds: float, window: tuple[float, float] | None = None) -> Task:
        """The same task with episodes of ``seconds``. Unless ``window`` is given, a free decay keeps its window's
        start and its distance from the end; a harmonically forced task's window keeps its distances from the end; a
        randomly forced one's scales with the episode (the last third stays the last third)."""
        S, (w0, w1) = self.seconds, self.window
        if window is None and self.metric == "steady_rms":
            window = (w0 * seconds / S, w1 * seconds / S)
        elif window is None:
            window = (w0 if self.metric == "zeta_eq" else seconds - (S - w0), seconds - (S - w1))
        return replace(self, seconds=float(seconds), window=(float(window[0]), float(window[1])))

    def make_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for ``RopeSwayVectorEnv`` (and train.py's ``env_kwargs``): the env's arguments and
        ``max_episode_steps``."""
        return {**self.env_kwargs, "max_episode_steps": self.steps}


def _task(name: str, description: str, scenario: str, c_p: float, l_dp: float, seconds: float, window: tuple) -> Task:
    kwargs = {"scenario": scenario, "plant": "converged", "n_elements": 200, "params": {"c_p": c_p, "l_dp": l_dp}}
    metric: Metric = "steady_amplitude" if scenario.startswith("resonant") else "zeta_eq"
    if scenario.startswith("wind"):
        metric = "steady_rms"
    return Task(name, description, kwargs, seconds, metric, window)


TASKS: dict[str, Task] = {
    t.name: t
    for t in (
        _task("decay_1m", "free decay, c_p = 0, damper 1 m above the car (test 1's physics)", "free_vibration",
              0.0, 1.0, 600.0, (50.0, 550.0)),
        _task("decay_3m", "free decay, c_p = 0, damper 3 m above the car", "free_vibration", 0.0, 3.0, 600.0,
              (50.0, 550.0)),
        _task("decay_lowcp_1m", f"free decay, c_p = {LOW_C_P} (zeta_rope 0.097%), damper 1 m above the car",
              "free_vibration", LOW_C_P, 1.0, 600.0, (50.0, 550.0)),
        _task("decay_lowcp_3m", f"free decay, c_p = {LOW_C_P}, damper 3 m above the car", "free_vibration",
              LOW_C_P, 3.0, 600.0, (50.0, 550.0)),
        _task("resonant_lowcp_1m", f"driven at the first frequency, c_p = {LOW_C_P}, damper 1 m above the car",
              "resonant_f1", LOW_C_P, 1.0, 1500.0, (1200.0, 1500.0)),
        _task("wind_1200s", "sustained wind sway of a building tuned to the rope, c_p = 0, damper 1 m above the car",
              "wind_resonant", 0.0, 1.0, 1200.0, (800.0, 1200.0)),
        _task("wind_lowcp_1200s", f"the same with c_p = {LOW_C_P}", "wind_resonant", LOW_C_P, 1.0, 1200.0,
              (800.0, 1200.0)),
        _task("wind_heldout_1200s", "wind held out of wind_1200s' training: building not tuned to the rope, other"
              " speeds and terrains, c_p = 0, damper 1 m above the car", "wind_heldout", 0.0, 1.0, 1200.0,
              (800.0, 1200.0)),
    )
}  # fmt: skip


# ---------------------------------------------------------------------------------------------- training families
@dataclass(frozen=True)
class Family:
    """A training family: the env an agent is trained on, registered as :attr:`gym_id` with exactly these
    keyword arguments and episode length, so that ``rl_zoo3.train --env <id>`` trains on what the shipped agents of
    ``agents/<algo>/<id>_1`` were trained on and ``rl_zoo3.enjoy --env <id>`` runs them on it.

    Attributes:
        name: the family's key in :data:`FAMILIES`.
        description: one line.
        env_kwargs: ``EnvConfig`` arguments, as YAML scalars and lists (as a run's ``config.yml`` records them).
        steps: decisions per episode (``max_episode_steps``).
    """

    name: str
    description: str
    env_kwargs: dict[str, Any] = field(hash=False)
    steps: int = 2000

    @property
    def gym_id(self) -> str:
        return "RopeSway-" + "".join(w.capitalize() for w in self.name.split("_")) + "-v0"

    @cached_property
    def config(self) -> EnvConfig:
        from ropesway_gym.config import EnvConfig

        return EnvConfig(**self.env_kwargs)

    def make_kwargs(self) -> dict[str, Any]:
        """``env_kwargs`` and ``max_episode_steps``: what ``gymnasium.make(gym_id)`` gives the env."""
        return {**self.env_kwargs, "max_episode_steps": self.steps}


#: The building families randomise the sensor noise (0.5-2 cm) and the actuator delay (3-8 samples) per episode.
RANDOMISED: dict[str, Any] = {"noise_level_range": [0.005, 0.02], "delay_steps_range": [3, 8]}
#: The rope variants of ``building_variants``: the car's floor (rope length 200-390 m, so the first frequency moves by
#: 40%), the rope's damping (0.01 and Table 1's 0.0315 N s/m^2), the car's mass (2500 and 4500 kg against 3500).
ROPES_TRAIN: list[dict[str, float]] = [{"l": l, "c_p": c, "m_e": m} for l in (200.0, 260.0, 320.0, 390.0)
                                       for c in (0.01, 0.0315) for m in (2500.0, 4500.0)]  # fmt: skip
#: The wind families' ropes: ``wind_1200s``' and ``wind_lowcp_1200s``'.
WIND_ROPES: list[dict[str, float]] = [{"c_p": 0.0}, {"c_p": LOW_C_P}]
_DECAY = {**TASKS["decay_1m"].env_kwargs, "scenario": "free_random", "reward": "decay_rate"}
_WIND = {**TASKS["wind_1200s"].env_kwargs, "scenario": "wind_random", "reward": "decay_rate", **RANDOMISED,
         "rope_variants": WIND_ROPES}  # fmt: skip

#: The training families of the shipped agents (``agents/README.md``), each registered as ``RopeSway-<Name>-v0``.
FAMILIES: dict[str, Family] = {
    f.name: f
    for f in (
        Family("paper_random", "paper plant: random initial sway and none / harmonic / gusty disturbance",
               {"scenario": "random"}),
        Family("converged_random", "the same on the converged rope", {"plant": "converged", "scenario": "random"}),
        Family("building", "paper plant: the building mixture (wind, records, long-period motion), noise and delay "
               "randomised", {"scenario": "building_random", **RANDOMISED}),
        Family("building_converged", "the same on the converged rope",
               {"plant": "converged", "scenario": "building_random", **RANDOMISED}),
        Family("building_variants", "the building mixture on 16 ropes (floor, rope damping, car mass)",
               {"scenario": "building_random", **RANDOMISED, "rope_variants": ROPES_TRAIN}),
        Family("car_trip", "paper plant: the car travelling through resonance, noise and delay randomised",
               {"scenario": "car_trip", **RANDOMISED}),
        Family("decay_train", "decay_1m's rope from random first-mode sway, rewarded by the decay rate, 200 s",
               _DECAY),
        Family("decay_estimate", "decay_train, the observer's estimates in the observation", {**_DECAY,
               "estimate": True}),
        Family("decay_long", "decay_estimate on 600-s episodes, the task's length", {**_DECAY, "estimate": True},
               6000),
        Family("wind_train", "wind_1200s' wind from 0-12 m of sway, both ropes, noise and delay randomised, 300 s",
               _WIND, 3000),
        Family("wind_estimate", "wind_train, the observer's estimates in the observation",
               {**_WIND, "estimate": True}, 3000),
    )
}  # fmt: skip


def get_task(name: str) -> Task:
    require(isinstance(name, str) and name in TASKS, "task", name, f"one of {sorted(TASKS)}")
    return TASKS[name]


def merged_params(registered: dict[str, Any], kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` (as Gymnasium passes them: the registered ones with the caller's over them, one level deep) with a
    caller's ``params`` dict over the registered ``params`` instead of replacing it: ``{"l_dp": 2.0}`` on a task keeps
    its ``c_p = 0``. A ``RopeParams`` given whole is kept as it is.

    >>> merged_params({"params": {"c_p": 0.0, "l_dp": 1.0}}, {"params": {"l_dp": 2.0}})["params"]
    {'c_p': 0.0, 'l_dp': 2.0}
    """
    base, given = registered.get("params"), kwargs.get("params")
    if isinstance(base, dict) and isinstance(given, dict) and given is not base:
        return {**kwargs, "params": {**base, **given}}
    return kwargs


class _Maker:
    """The entry point of one registered id (``ropesway_gym.evaluation.tasks:make_<name>``, a string, so the spec stays
    Gymnasium's plain kind): the env of :mod:`ropesway_gym.envs.rope_sway` or :mod:`ropesway_gym.envs.rope_sway_vector`
    made with :func:`merged_params` of its registered kwargs."""

    def __init__(self, registered: dict[str, Any], vector: bool) -> None:
        self.registered, self.vector = registered, vector

    def __call__(self, **kwargs: Any) -> Any:
        if self.vector:
            from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv

            return RopeSwayVectorEnv(**merged_params(self.registered, kwargs))
        from ropesway_gym.envs.rope_sway import RopeSwayEnv

        return RopeSwayEnv(**merged_params(self.registered, kwargs))


def register_tasks() -> None:
    """Register every task and training family with Gymnasium as its ``gym_id`` (done by ``import ropesway_gym``);
    each id's entry points merge a caller's ``params`` over the registered ones (:func:`merged_params`)."""
    from gymnasium.envs.registration import register, registry

    entries = [*((t.name, t.gym_id, t.steps, t.env_kwargs) for t in TASKS.values()),
               *((f.name, f.gym_id, f.steps, f.env_kwargs) for f in FAMILIES.values())]  # fmt: skip
    for name, gym_id, steps, kwargs in entries:
        globals()[f"make_{name}"] = _Maker(copy.deepcopy(kwargs), vector=False)
        globals()[f"make_vector_{name}"] = _Maker(copy.deepcopy(kwargs), vector=True)
        if gym_id in registry:
            continue
        register(
            id=gym_id,
            entry_point=f"{__name__}:make_{name}",
            vector_entry_point=f"{__name__}:make_vector_{name}",
            max_episode_steps=steps,
            kwargs=copy.deepcopy(kwargs),
        )
