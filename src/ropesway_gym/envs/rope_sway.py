"""``RopeSway-v0``: semi-active damping of an elevator rope's sway, as a Gymnasium environment."""

from __future__ import annotations

from math import isfinite
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.error import ResetNeeded
from numpy.typing import NDArray

from ropesway_gym._checks import real_array, require
from ropesway_gym.config import EnvConfig
from ropesway_gym.envs.core import BLOWUP_ENERGY, NOISE_BUFFER_VALUES, RopeSwayCore, spaces
from ropesway_gym.physics.plant import BatchPlant, RopePlant

Array = NDArray[np.float64]
_FIRST = np.zeros(1, np.intp)
_ACTIVE = np.ones(1, bool)
_SCALARS = ("t", "sway_mid", "damper_velocity", "damping", "damping_cmd", "energy", "f1", "l", "l_dot")

__all__ = ["BLOWUP_ENERGY", "RopeSwayEnv"]


class RopeSwayEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """
    ## Description

    A main hoist rope of a high-rise elevator, hanging from the machine room (y = 0) to a parked car
    (y = l = 390 m), sways when the building moves. A semi-active damper between the car and the rope,
    ``l_dp`` above the car, can only dissipate: the agent sets its coefficient ``U >= 0`` (N s/m). The
    rope is the Galerkin model ``M q'' + (C + C~ U) q' + K q = F(t) + F~(t) U`` of Benosman,
    "Semi-Active Control of the Sway Dynamics for Elevator Ropes" (arXiv 1501.04317), eq. (ODE_model),
    with the sign and argument typos of its ``F~`` fixed (see ``ropesway_gym.physics.model``).

    The plant is sampled every ``dt`` (0.01 s): each sample the actuator applies the damping it was
    commanded ``delay_steps`` (5) samples earlier, through a first-order filter with a ``cutoff_hz``
    (10 Hz) cut-off, as in the paper's section 4, held over the sample. The agent decides every
    ``frame_skip`` samples (default 10, i.e. every 0.1 s; one sway period is about 13 s), and the
    laser sensors are read once per decision, at its end.

    ## Action Space

    ``Box(-1, 1, (1,), float32)`` (default, ``action_space="normalized"``): ``a`` maps to the damping
    ``U = c_max (10^(D s) - 1) / (10^D - 1)``, ``s = (a + 1) / 2``, ``D = 4`` decades: ``a = -1`` is the
    damper off, ``a = 1`` is ``c_max`` = 1e6 N s/m, and a, -0.5, 0, 0.5 give about 0.9, 9.9 and
    99 kN s/m. ``env.unwrapped.mapping`` converts both ways. With ``action_space="physical"`` the
    action is ``U`` itself, ``Box(0, c_max, (1,))``. Out-of-range actions are clipped; NaN, inf, a
    shape other than ``(1,)`` or anything but real numbers (complex, strings, bools) raise ``ValueError``.

    ## Observation Space

    ``observation="sway"`` (default): the last ``n_history`` (8) sensor readings, one every decision,
    oldest first, then the previous action; ``Box`` of shape ``(n_history * n_sensors + 1,)``.

    | Index                 | Observation                                          | Min       | Max      | Unit |
    |-----------------------|------------------------------------------------------|-----------|----------|------|
    | ``k * n_sensors + s`` | sway ``w(y_s)`` at sensor ``s``, reading ``k`` (0 = oldest) | -max_sway | max_sway | m |
    | ``-1``                | previous action (normalised, -1 = damper off)        | -1        | 1        | -    |

    The sensors sit at ``sensor_y`` = (97.5, 195, 292.5) m, a quarter, half and three quarters down the
    rope, with uniform noise of +-``noise_level`` = 1 cm. ``observation="state"`` is the paper's
    variant instead: the plant's modal states ``(q, q_dot)`` with noise equivalent to +-1 cm of sway
    on each, then the previous action; shape ``(2 n_modes + 1,)``, clipped to the ``q`` of ``max_sway``
    in the first mode at mid-rope (and that times the highest natural angular frequency for ``q_dot``).
    ``estimate=True`` (sway observation, no moving car) puts five numbers in front of the readings: the Kalman
    observer's estimates the observer laws act on (:class:`ropesway_gym.control.observer.ObserverFeatures`: the damper
    point's displacement, velocity over ``omega_1`` and the retained modes' deflection there, the first mode's
    mid-rope sway and velocity over ``omega_1``, in m of mid-rope sway, bounded by ``5 max_sway``).
    ``room_sensor=True`` (sway observation, no moving car) puts the last ``n_history`` readings of the machine
    room's displacement ``f1`` (m, the sway sensors' noise, oldest first) between the sway readings and the
    previous action.

    ## Rewards

    ``r = -V / V_ref - ctrl_cost_weight * U / c_max`` at the end of each decision, where ``V`` is the
    rope's mechanical energy (eq. lyapunov1-t) and ``V_ref`` that of the first mode alone with 1 m of
    sway at mid-rope (so ``-r`` is roughly the squared sway amplitude in metres), and ``U`` is the
    mean damping applied over the decision. ``ctrl_cost_weight`` defaults to 0.1.

    ``reward="decay_rate"`` replaces ``-V / V_ref`` by the decision's log-energy decrement as a first-mode damping
    ratio in percent, ``100 ln((V_before + e) / (V_after + e)) / (2 omega_1 T)`` (``T`` the decision period,
    ``e`` = 1e-6 ``V_ref``): a free decay at ratio ``zeta`` earns ``100 zeta`` per decision whatever its
    amplitude, and an episode's sum is its mean decay rate, the ``zeta_eq`` the free-decay tasks are scored by.
    Energy pumped in by a disturbance counts against it: it is meant for free decays.

    ## Starting State

    Set by ``scenario``: ``"resonant"`` (default; the paper's test 2: at rest, machine room moving
    ``f1 = 0.2 sin(2 pi 0.08 t)`` m, ``c_p = 0.0315``), ``"free_vibration"`` (test 1:
    ``q(0) = 20, q_dot(0) = 5`` in the first mode, ``c_p = 0``, no disturbance) or ``"random"`` (random
    initial sway up to 1.5 m and no, harmonic or gusty disturbance near the first frequency); the benchmark's
    held-out ``free_random``, ``disturbed_random``, ``disturbed_ood``; and the building families, where the rope's
    ends move with the building's first mode under wind or ground motion (``ropesway_gym.excitation.building``):
    ``wind_along``, ``wind_across``, ``quake_records`` (FEMA P695, the ``ground`` extra), ``quake_long_period``,
    their mixture ``building_random`` for training and ``building_heldout`` outside its ranges, and
    ``wind_resonant`` (``ropesway_gym.excitation.scenarios`` lists them all). The sensor history is filled with the
    first
    reading.

    ## Episode End

    Truncation after ``max_episode_steps`` = 2000 decisions (200 s at the default periods). The
    episode terminates only on a numerical blow-up (non-finite state or energy above
    ``BLOWUP_ENERGY * V_ref``), with ``info["numerical_blowup"] = True``; the observation returned
    then is the last finite one, never NaN, and ``step`` raises ``gymnasium.error.ResetNeeded`` until ``reset``
    (as it does before the first ``reset``).

    ## Arguments

    ``scenario`` (a name above or a ``ropesway_gym.excitation.scenarios.Scenario`` of your own), ``params`` (a
    ``RopeParams``; default Table 1 with the scenario's ``c_p``; given, it is used as it is),
    ``plant`` (``"paper"``: the paper's ``n_modes``-mode Galerkin plant; ``"converged"``: the finite-element
    plant of ``ropesway_gym.physics.converged``, whose response to the damper is converged, with ``n_elements``
    elements, default 200; the same sensors, actuator, disturbances, scenarios, observation, action and reward,
    with ``q, q_dot`` in ``info`` and ``observation="state"`` the rope's coordinates on the first ``n_modes``
    sine modes, and its modal state in ``env.unwrapped.plant.z``), ``n_modes`` (2), ``dt`` (0.01 s),
    ``frame_skip`` (10), ``substeps`` (1), ``c_max`` (1e6 N s/m),
    ``action_decades`` (4), ``action_space``, ``delay_steps`` (5), ``cutoff_hz`` (10, None for no
    filter), ``sensor_y``, ``noise`` ("uniform", "gaussian" or "none"), ``noise_level`` (0.01 m),
    ``noise_level_range`` and ``delay_steps_range`` (None; ``(low, high)``: each episode draws its noise level, m,
    and its delay, samples, uniformly from it, for domain randomisation), ``rope_variants`` (None; a sequence of
    dicts of ``RopeParams`` fields, e.g. ``({"l": 300.0}, {"l": 390.0, "c_p": 0.01})``: each episode's rope is
    one of them, drawn uniformly, integrated with its own model, its sensors at sensor_y or at its own quarter
    points, ``sway_mid`` at its own middle; the observation bounds, the reward's unit and the reference policies
    keep the nominal rope), ``observation``, ``n_history`` (8), ``estimate`` (False),
    ``ctrl_cost_weight`` (0.1), ``reward`` ("energy"), ``max_sway`` (20 m),
    ``render_mode`` ("rgb_array" or "human"). All but ``render_mode`` are the fields of
    :class:`ropesway_gym.config.EnvConfig`, which may be given whole as ``config=`` (keyword arguments then
    replace its fields). Each is checked when the env is made: a bad value (a string for a number, a bool for an
    integer, a bare number for ``sensor_y``) raises a ``ValueError`` that names it.

    >>> import gymnasium as gym
    >>> import ropesway_gym
    >>> env = gym.make("RopeSway-v0", scenario="free_vibration")
    >>> env.observation_space.shape, env.action_space.shape
    ((25,), (1,))
    >>> obs, info = env.reset(seed=0)
    >>> round(info["sway_mid"], 3)
    1.432
    >>> obs, reward, terminated, truncated, info = env.step(np.array([0.0], dtype=np.float32))
    >>> round(info["damping_cmd"])  # N s/m: action 0 is two decades above c_max / 10^4
    9901
    >>> float(env.unwrapped.mapping.to_action(info["damping_cmd"]))  # doctest: +ELLIPSIS
    0.0...

    ## Version History

    * v0: initial version.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(self, config: EnvConfig | None = None, render_mode: str | None = None, **kwargs: Any) -> None:
        require(config is None or isinstance(config, EnvConfig), "config", config, "an EnvConfig or None")
        #: The validated configuration (``config`` with ``kwargs`` applied).
        self.config = c = (config or EnvConfig()).replace(**kwargs)
        require(
            render_mode is None or render_mode in self.metadata["render_modes"],
            "render_mode",
            render_mode,
            f"None or one of {self.metadata['render_modes']}",
        )
        #: The batched core with one rope: physics, reward, observation and info.
        self.core = core = RopeSwayCore(c, 1, NOISE_BUFFER_VALUES)
        #: The plant: a :class:`RopePlant` (a batch of one), or the core's :class:`TripPlant` with a moving car.
        self.plant: Any = core.plant
        if isinstance(core.plant, BatchPlant):
            self.plant = RopePlant(core.plant_model, c.dt, c.substeps, batch=core.plant)
        self.action_space, self.observation_space = spaces(core)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / c.decision_period))}
        self._renderer: Any = None
        #: Why ``step`` needs a ``reset`` first (None: it does not).
        self._reset_needed: str | None = "step() was called before reset(): call reset() first"

    # ------------------------------------------------------------------ what policies and renderers read
    @property
    def params(self) -> Any:
        return self.core.params

    @property
    def model(self) -> Any:
        return self.core.model

    @property
    def plant_model(self) -> Any:
        return self.core.plant_model

    @property
    def mapping(self) -> Any:
        return self.core.mapping

    @property
    def sensors(self) -> Any:
        return self.core.sensors

    @property
    def sensor_y(self) -> tuple[float, ...]:
        return self.config.positions

    @property
    def n_history(self) -> int:
        return self.config.n_history

    @property
    def frame_skip(self) -> int:
        return self.config.frame_skip

    @property
    def decision_period(self) -> float:
        return self.config.decision_period

    @property
    def observation_mode(self) -> str:
        return self.config.observation

    @property
    def action_mode(self) -> str:
        return self.config.action_space

    # ------------------------------------------------------------------ Gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        check_options(options, ())
        super().reset(seed=seed)
        self.core.reset_env(0, self.np_random)
        self.core.read(_FIRST, fill=True)
        self._reset_needed = None
        if self.render_mode == "human":
            self.render()
        return self.core.obs[0].copy(), self._info(np.zeros(1, bool))

    def step(self, action: NDArray[np.float32]) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        if self._reset_needed is not None:
            raise ResetNeeded(self._reset_needed)
        if type(action) is np.ndarray and action.shape == (1,) and action.dtype.kind == "f" and isfinite(action[0]):
            a = action.astype(np.float64)  # the common case, checked in fewer steps
        else:
            a = real_array("action", action, (1,))
        reward, blown, energy = self.core.step(a, _ACTIVE)
        blowup = bool(blown[0])
        if blowup:
            self._reset_needed = (
                f"the episode ended in a numerical blow-up at t = {float(self.core.plant.t[0]):g} s: call reset()"
                " before step()"
            )
        if self.render_mode == "human":
            self.render()
        return self.core.obs[0].copy(), float(reward[0]), blowup, False, self._info(blown, energy)

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is None:
            gym.logger.warn(
                'Calling render without specifying render_mode, e.g. gym.make("RopeSway-v0", render_mode="rgb_array")'
            )
            return None
        from ropesway_gym.envs.rendering import RopeRenderer

        if self._renderer is None:
            self._renderer = RopeRenderer(
                self.params, self.render_mode, self.metadata["render_fps"], moving=self.core.moving
            )
        return self._renderer.draw(self)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _info(self, blowup: NDArray[np.bool_], energy: Array | None = None) -> dict[str, Any]:
        """The core's info of the one rope, as Python scalars (``q``, ``q_dot`` as arrays)."""
        cd = self.core.compiled
        if cd is not None and cd.fresh:  # the numbers of the compiled step, as the core's info gives them
            t, sway_mid, damper_velocity, damping, damping_cmd, e, f1 = cd.info[0].tolist()
            return {
                "t": t,
                "q": cd.q[0].copy(),
                "q_dot": cd.q_dot[0].copy(),
                "sway_mid": sway_mid,
                "damper_velocity": damper_velocity,
                "damping": damping,
                "damping_cmd": damping_cmd,
                "energy": e if energy is None else float(energy[0]),
                "f1": f1,
                "numerical_blowup": bool(blowup[0]),
            }
        info = self.core.info(blowup, energy)
        return {
            k: float(v[0]) if k in _SCALARS else v[0] if k in ("q", "q_dot") else bool(v[0]) for k, v in info.items()
        }


def check_options(options: Any, known: tuple[str, ...]) -> None:
    """``reset``'s ``options`` must be None or a dict with keys in ``known``."""
    allowed = f"None or a dict with keys in {list(known)}" if known else "None or {} (this reset takes no options)"
    require(options is None or isinstance(options, dict), "options", options, allowed)
    for key in options or ():
        require(key in known, "options", options, f"{allowed}; unknown key {key!r}")
