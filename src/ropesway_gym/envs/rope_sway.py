"""``RopeSway-v0``: semi-active damping of an elevator rope's sway, as a Gymnasium environment."""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import replace
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from numpy.typing import NDArray

from ropesway_gym._checks import is_finite, is_int, is_name, real_array
from ropesway_gym._checks import require as _require
from ropesway_gym.actuator import Actuator, DampingMapping
from ropesway_gym.converged import DEFAULT_ELEMENTS, ConvergedRopeModel
from ropesway_gym.model import RopeModel
from ropesway_gym.params import RopeParams
from ropesway_gym.plant import RopePlant
from ropesway_gym.scenarios import Scenario, get_scenario
from ropesway_gym.sensors import NoiseBuffer, NoiseKind, StateNoise, SwaySensors

Array = NDArray[np.float64]
_FIRST = np.zeros(1, np.intp)

#: A state whose energy exceeds this many reward units (about 1 km of sway) is a numerical blow-up.
BLOWUP_ENERGY = 1.0e6


class RopeSwayEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """
    ## Description

    A main hoist rope of a high-rise elevator, hanging from the machine room (y = 0) to a parked car
    (y = l = 390 m), sways when the building moves. A semi-active damper between the car and the rope,
    ``l_dp`` above the car, can only dissipate: the agent sets its coefficient ``U >= 0`` (N s/m). The
    rope is the Galerkin model ``M q'' + (C + C~ U) q' + K q = F(t) + F~(t) U`` of Benosman,
    "Semi-Active Control of the Sway Dynamics for Elevator Ropes" (arXiv 1501.04317), eq. (ODE_model),
    with the sign and argument typos of its ``F~`` fixed (see ``ropesway_gym.model``).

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

    ## Rewards

    ``r = -V / V_ref - ctrl_cost_weight * U / c_max`` at the end of each decision, where ``V`` is the
    rope's mechanical energy (eq. lyapunov1-t) and ``V_ref`` that of the first mode alone with 1 m of
    sway at mid-rope (so ``-r`` is roughly the squared sway amplitude in metres), and ``U`` is the
    mean damping applied over the decision. ``ctrl_cost_weight`` defaults to 0.1.

    ## Starting State

    Set by ``scenario``: ``"resonant"`` (default; the paper's test 2: at rest, machine room moving
    ``f1 = 0.2 sin(2 pi 0.08 t)`` m, ``c_p = 0.0315``), ``"free_vibration"`` (test 1:
    ``q(0) = 20, q_dot(0) = 5`` in the first mode, ``c_p = 0``, no disturbance) or ``"random"`` (random
    initial sway up to 1.5 m and no, harmonic or gusty disturbance near the first frequency). The
    sensor history is filled with the first reading.

    ## Episode End

    Truncation after ``max_episode_steps`` = 2000 decisions (200 s at the default periods). The
    episode terminates only on a numerical blow-up (non-finite state or energy above
    ``BLOWUP_ENERGY * V_ref``), with ``info["numerical_blowup"] = True``; the observation returned
    then is the last finite one, never NaN, and ``step`` raises ``gymnasium.error.ResetNeeded`` until ``reset``
    (as it does before the first ``reset``).

    ## Arguments

    ``scenario`` (a name above or a ``ropesway_gym.scenarios.Scenario`` of your own), ``params`` (a
    ``RopeParams``; default Table 1 with the scenario's ``c_p``; given, it is used as it is),
    ``plant`` (``"paper"``: the paper's ``n_modes``-mode Galerkin plant; ``"converged"``: the finite-element
    plant of ``ropesway_gym.converged``, whose response to the damper is converged, with ``n_elements``
    elements, default 200; the same sensors, actuator, disturbances, scenarios, observation, action and reward,
    with ``q, q_dot`` in ``info`` and ``observation="state"`` the rope's coordinates on the first ``n_modes``
    sine modes, and its modal state in ``env.unwrapped.plant.z``), ``n_modes`` (2), ``dt`` (0.01 s),
    ``frame_skip`` (10), ``substeps`` (1), ``c_max`` (1e6 N s/m),
    ``action_decades`` (4), ``action_space``, ``delay_steps`` (5), ``cutoff_hz`` (10, None for no
    filter), ``sensor_y``, ``noise`` ("uniform", "gaussian" or "none"), ``noise_level`` (0.01 m),
    ``observation``, ``n_history`` (8), ``ctrl_cost_weight`` (0.1), ``max_sway`` (20 m),
    ``render_mode`` ("rgb_array" or "human"). Each is checked when the env is made: a bad value (a string for
    a number, a bool for an integer, a bare number for ``sensor_y``) raises a ``ValueError`` that names it.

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

    def __init__(
        self,
        scenario: str | Scenario = "resonant",
        params: RopeParams | None = None,
        plant: Literal["paper", "converged"] = "paper",
        n_elements: int | None = None,
        n_modes: int = 2,
        dt: float = 0.01,
        frame_skip: int = 10,
        substeps: int = 1,
        c_max: float = 1.0e6,
        action_decades: float = 4.0,
        action_space: Literal["normalized", "physical"] = "normalized",
        delay_steps: int = 5,
        cutoff_hz: float | None = 10.0,
        sensor_y: tuple[float, ...] | None = None,
        noise: NoiseKind = "uniform",
        noise_level: float = 0.01,
        observation: Literal["sway", "state"] = "sway",
        n_history: int = 8,
        ctrl_cost_weight: float = 0.1,
        max_sway: float = 20.0,
        render_mode: str | None = None,
    ) -> None:
        self.scenario = scenario if isinstance(scenario, Scenario) else get_scenario(scenario)
        self.params = params if params is not None else replace(RopeParams(), c_p=self.scenario.c_p)
        if not isinstance(self.params, RopeParams):
            raise ValueError(f"params={params!r} is not allowed: params must be a RopeParams or None")
        # Checked here; dt, substeps (RopePlant), n_modes (RopeModel), n_elements (fe_grid), c_max (DampingMapping),
        # delay_steps, cutoff_hz (Actuator), sensor_y's positions, noise and noise_level (SwaySensors) where used.
        _require(is_int(frame_skip, 1), "frame_skip", frame_skip, "an integer >= 1")
        _require(is_int(n_history, 1), "n_history", n_history, "an integer >= 1")
        decades = action_decades
        _require(is_finite(decades) and decades > 0, "action_decades", decades, "a finite number > 0")
        modes = ("normalized", "physical")
        _require(is_name(action_space, modes), "action_space", action_space, "'normalized' or 'physical'")
        _require(is_name(observation, ("sway", "state")), "observation", observation, "'sway' or 'state'")
        w = ctrl_cost_weight
        _require(is_finite(w) and w >= 0, "ctrl_cost_weight", w, "a finite number >= 0")
        _require(is_finite(max_sway) and max_sway > 0, "max_sway", max_sway, "a finite number > 0 m")
        _require(
            render_mode is None or is_name(render_mode, tuple(self.metadata["render_modes"])),
            "render_mode",
            render_mode,
            f"None or one of {self.metadata['render_modes']}",
        )
        _require(
            sensor_y is None or (isinstance(sensor_y, (Sequence, np.ndarray)) and not isinstance(sensor_y, str)),
            "sensor_y",
            sensor_y,
            "None or a sequence of positions (m), e.g. (195.0,)",
        )

        _require(is_name(plant, ("paper", "converged")), "plant", plant, "'paper' or 'converged'")
        _require(n_elements is None or plant == "converged", "n_elements", n_elements, "None unless plant='converged'")
        #: The paper's Galerkin model: its coordinates ``q`` are the scenarios', the state observation's and
        #: ``info``'s; for ``plant="paper"`` also the plant.
        self.model = RopeModel(self.params, n_modes)
        self.plant_kind = plant
        #: The model the plant integrates and the sensors read (its ``mode_shapes`` act on the plant's coordinates).
        self.plant_model: RopeModel | ConvergedRopeModel = (
            self.model
            if plant == "paper"
            else ConvergedRopeModel(self.params, DEFAULT_ELEMENTS if n_elements is None else n_elements, n_modes)
        )
        self.plant = RopePlant(self.plant_model, dt, substeps)
        self.mapping = DampingMapping(c_max, action_decades)
        self.actuator = Actuator(c_max, dt, delay_steps, cutoff_hz)
        l = self.params.l
        positions = (0.25 * l, 0.5 * l, 0.75 * l) if sensor_y is None else sensor_y
        self.sensors = SwaySensors(self.plant_model, positions, noise, noise_level)
        self.sensor_y = tuple(float(y) for y in self.sensors.y)
        self._phi_mid = self.plant_model.mode_shapes(0.5 * l)
        self._phi_d = self.plant_model.mode_shapes(self.params.y_d)
        self.state_noise = StateNoise(self.model, noise, noise_level)
        self.frame_skip = int(frame_skip)
        self.n_history = int(n_history)
        self.observation_mode = observation
        self.action_mode = action_space
        self.ctrl_cost_weight = float(ctrl_cost_weight)
        self.max_sway = float(max_sway)
        self.render_mode = render_mode
        self.decision_period = self.plant.dt * self.frame_skip
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.decision_period))}

        if action_space == "normalized":
            self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        else:
            self.action_space = spaces.Box(0.0, np.float32(c_max), (1,), np.float32)
        self._action_low, self._action_high = self.action_space.low, self.action_space.high
        if observation == "sway":
            n = self.n_history * self.sensors.n_sensors
            low = np.concatenate([np.full(n, -self.max_sway), [-1.0]]).astype(np.float32)
            self.observation_space = spaces.Box(low, -low, dtype=np.float32)
        else:
            # q bounded by max_sway of the first mode at mid-rope, q_dot by that at the highest frequency.
            n = self.model.n_modes
            q_max = self.max_sway / float(self.model.mode_shapes(0.5 * l)[0])
            w_max = 2 * np.pi * float(self.model.natural_frequencies[-1])
            self._state_bound = np.concatenate([np.full(n, q_max), np.full(n, q_max * w_max)])
            low = np.concatenate([-self._state_bound, [-1.0]]).astype(np.float32)
            self.observation_space = spaces.Box(low, -low, dtype=np.float32)

        # Sensor noise, then the state noise of observation="state": drawn per decision, one generator call.
        n_draws = self.sensors.n_sensors + (2 * self.model.n_modes if observation == "state" else 0)
        self._noise = NoiseBuffer(noise, n_draws, 1)
        self._history: deque[Array] = deque(maxlen=self.n_history)
        self._prev_action = -1.0
        self._obs = np.zeros(self.observation_space.shape, np.float32)
        self._last_U = 0.0
        self._renderer: Any = None
        #: Why ``step`` needs a ``reset`` first (None: it does not).
        self._reset_needed: str | None = "step() was called before reset(): call reset() first"

    # ------------------------------------------------------------------ Gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        _check_options(options, ())
        super().reset(seed=seed)
        episode = self.scenario.draw(self.model, self.np_random)
        self.plant.reset(episode.q0, episode.q_dot0, episode.disturbance)
        self.actuator.reset()
        self.sensors.reset(self.np_random)
        self.state_noise.reset(self.np_random)
        self._noise.attach(0, self.np_random)
        self._prev_action = -1.0
        self._last_U = 0.0
        self._history.clear()
        self._reset_needed = None
        q, q_dot = self.plant.q, self.plant.q_dot
        self._read(q, q_dot, fill=True)
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), self._info(q, q_dot, self.plant.energy(), U_cmd=0.0, blowup=False)

    def step(self, action: NDArray[np.float32]) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        if self._reset_needed is not None:
            raise ResetNeeded(self._reset_needed)
        a = real_array("action", action, (1,))
        a = np.clip(a, self._action_low, self._action_high)
        if self.action_mode == "normalized":
            U_cmd = float(self.mapping.to_damping(a[0]))
            self._prev_action = float(a[0])
        else:
            U_cmd = float(a[0])
            self._prev_action = float(self.mapping.to_action(U_cmd))
        z_before = self.plant.z  # plant steps replace the array, so no copy is needed
        U_k = self.actuator.batch.run(np.array([U_cmd]), self.frame_skip)[0]
        bad = int(self.plant.batch.run(U_k[None])[0])
        blowup = bad >= 0
        if blowup:
            self.plant.z = z_before  # keep the last finite state for info
        self._last_U = float(U_k[bad])  # the last sample's, or the one after which the state was not finite
        U_sum = float(U_k.sum())
        q, q_dot = self.plant.q, self.plant.q_dot
        energy = self.plant.energy()
        if energy > BLOWUP_ENERGY * self.model.energy_ref:
            blowup = True
        if blowup:  # the observation stays the last finite one
            reward = -BLOWUP_ENERGY - self.ctrl_cost_weight
            self._reset_needed = (
                f"the episode ended in a numerical blow-up at t = {self.plant.t:g} s: call reset() before step()"
            )
        else:
            self._read(q, q_dot)
            U_mean = U_sum / self.frame_skip
            reward = -energy / self.model.energy_ref - self.ctrl_cost_weight * U_mean / self.mapping.c_max
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), float(reward), blowup, False, self._info(q, q_dot, energy, U_cmd, blowup)

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is None:
            gym.logger.warn(
                'Calling render without specifying render_mode, e.g. gym.make("RopeSway-v0", render_mode="rgb_array")'
            )
            return None
        from ropesway_gym.rendering import RopeRenderer

        if self._renderer is None:
            self._renderer = RopeRenderer(self.params, self.render_mode, self.metadata["render_fps"])
        return self._renderer.draw(self)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ helpers
    def _read(self, q: Array, q_dot: Array, fill: bool = False) -> None:
        """Read the sensors (into the history; ``fill``: all of it) and form the observation."""
        u = self._noise.take(_FIRST)
        n_s = self.sensors.n_sensors
        w = self.sensors.measure_batch(self._sensed(q)[None], u[:, :n_s])[0]
        for _ in range(self.n_history if fill else 1):
            self._history.append(w)
        if self.observation_mode == "sway":
            body = np.clip(np.concatenate(list(self._history)), -self.max_sway, self.max_sway)
        else:
            x = self.state_noise.measure_batch(np.concatenate([q, q_dot])[None], u[:, n_s:])[0]
            body = np.clip(x, -self._state_bound, self._state_bound)
        self._obs = np.concatenate([body, [self._prev_action]]).astype(np.float32)

    def _sensed(self, q: Array) -> Array:
        """The coordinates the sensors' rows act on: ``q`` for the paper plant, the modal ``eta`` for the converged."""
        return q if self.plant_kind == "paper" else self.plant.z[0]

    def _info(self, q: Array, q_dot: Array, energy: float, U_cmd: float, blowup: bool) -> dict[str, Any]:
        f1 = self.plant.disturbance(self.plant.t)[0]
        return {
            "t": self.plant.t,
            "q": q,
            "q_dot": q_dot,
            "sway_mid": float(self.model.sway(q, 0.5 * self.params.l))
            if self.plant_kind == "paper"
            else float(self.plant.z[0] @ self._phi_mid),
            "damper_velocity": float((q_dot if self.plant_kind == "paper" else self.plant.z[1]) @ self._phi_d),
            "damping": self._last_U,
            "damping_cmd": U_cmd,
            "energy": energy,
            "f1": float(f1),
            "numerical_blowup": blowup,
        }


def _check_options(options: Any, known: tuple[str, ...]) -> None:
    """``reset``'s ``options`` must be None or a dict with keys in ``known``."""
    allowed = f"None or a dict with keys in {list(known)}" if known else "None or {} (this reset takes no options)"
    _require(options is None or isinstance(options, dict), "options", options, allowed)
    for key in options or ():
        _require(key in known, "options", options, f"{allowed}; unknown key {key!r}")
