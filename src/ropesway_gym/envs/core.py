"""The environment's batched core: ``n_envs`` ropes under one :class:`~ropesway_gym.config.EnvConfig`.

Plant, actuator, sensors and noise, and the reward, the observation, the info and the blow-up handling, each
written once here. ``RopeSwayEnv`` is this core with one rope behind Gymnasium's ``Env``, ``RopeSwayVectorEnv``
the same with ``n_envs`` ropes, per-rope generators and autoreset behind ``VectorEnv``. Nothing here imports
gymnasium except :func:`spaces` (the spaces the two wrappers declare).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ropesway_gym._checks import require
from ropesway_gym.config import EnvConfig, plant_model
from ropesway_gym.control.observer import ObserverFeatures, n_features
from ropesway_gym.devices.actuator import BatchActuator, DampingMapping
from ropesway_gym.devices.sensors import NoiseBuffer, StateNoise, SwaySensors, scale_noise
from ropesway_gym.envs.decision import CompiledDecision, decay_gains, supports
from ropesway_gym.physics.converged import DEFAULT_ELEMENTS
from ropesway_gym.physics.model import RopeModel
from ropesway_gym.physics.moving_plant import SPEED_SCALE, TripElements, TripModes, TripPlant
from ropesway_gym.physics.plant import BatchPlant, PlantModel, dot_rows

Array = NDArray[np.float64]
Index = NDArray[np.intp]

#: A state whose energy exceeds this many reward units (about 1 km of sway) is a numerical blow-up.
BLOWUP_ENERGY = 1.0e6
#: ``reward="decay_rate"``: energy added to both sides of the ratio, in reward units (about 1 mm of sway), so
#: that a rope at rest has a finite rate.
DECAY_FLOOR = 1.0e-6
_NOW = np.zeros(1)  # time offset of info["f1"]
#: ``estimate=True``: the features' bound in the observation, times ``max_sway``. The damper point's velocity
#: reaches 1.2 max_sway (in m of mid-rope sway) on ``wind_random`` when a locked point is released.
FEATURE_BOUND = 5.0
#: Noise values buffered per rope by the envs (:class:`NoiseBuffer`): the values drawn do not depend on it.
NOISE_BUFFER_VALUES = 1024


class RopeSwayCore:
    """``n_envs`` ropes of one configuration, stepped together.

    Args:
        config: the environment's configuration.
        n_envs: number of ropes.
        noise_buffer: noise values buffered per rope (:class:`NoiseBuffer`: as many decisions' draws as fit,
            at least one, per generator call); the values drawn do not depend on it.

    Each rope draws its episode and its noise from the generator given to :meth:`reset_env`. Arrays are
    per rope (first axis ``n_envs``): :attr:`obs` the observations, and :meth:`info` the info.
    """

    def __init__(self, config: EnvConfig, n_envs: int = 1, noise_buffer: int = 0) -> None:
        c = self.config = config
        c.scenario_spec.check_extras()  # now, not at a reset deep into training
        self.n_envs = n = int(n_envs)
        self.params = c.rope
        #: The paper's Galerkin model: its coordinates ``q`` are the scenarios', the state observation's and
        #: ``info``'s; for ``plant="paper"`` also the plant.
        self.model = RopeModel(self.params, c.n_modes)
        #: The model the plant integrates and the sensors read (:class:`ropesway_gym.physics.plant.PlantModel`).
        self.plant_model: PlantModel = self.model if c.plant == "paper" else plant_model(c)
        #: ``reward="decay_rate"``: ``100 / (2 omega_1 T)``, T the decision period: a free decay at first-mode damping
        #: ratio zeta loses ``2 zeta omega_1 T`` of its log energy per decision, so the reward is zeta in percent.
        self.rate_scale = 100.0 / (4 * np.pi * float(self.plant_model.natural_frequencies[0]) * c.decision_period)
        # rope_variants: one Galerkin model (scenarios, q) and one plant model per rope episodes are drawn from,
        # after the nominal ones (index 0, used by no episode then).
        variants = c.rope_variants or ()
        self.models: tuple[RopeModel, ...] = (self.model, *(RopeModel(p, c.n_modes) for p in variants))
        self.plant_models: tuple[PlantModel, ...] = (
            self.plant_model,
            *(m if c.plant == "paper" else plant_model(c, m.params) for m in self.models[1:]),
        )
        #: A moving-car scenario (``Scenario.moving``): the plant is :class:`TripPlant`, the sensors sit at fixed
        #: fractions of the current span, and the observation adds ``l / H`` and ``l' / SPEED_SCALE``.
        self.moving = c.scenario_spec.moving
        self.plant: BatchPlant | TripPlant
        if self.moving:
            for name, value, ok, allowed in (
                ("observation", c.observation, c.observation == "sway", "'sway' with a moving-car scenario"),
                ("rope_variants", c.rope_variants, c.rope_variants is None, "None with a moving-car scenario"),
            ):
                require(ok, name, value, allowed, f"scenario={c.scenario_spec.name!r}: ")
            if c.plant == "paper":
                self.plant = TripModes(self.params, c.n_modes, c.dt, c.substeps, n)
            else:
                n_el = DEFAULT_ELEMENTS if c.n_elements is None else c.n_elements
                self.plant = TripElements(self.params, n_el, c.n_modes, c.dt, c.substeps, n)
            self.sensor_xi = np.asarray(c.positions, dtype=float) / self.params.l
        else:
            self.plant = BatchPlant(self.plant_model, c.dt, c.substeps, n, variants=self.plant_models[1:])
        self.mapping = DampingMapping(c.c_max, c.action_decades)
        self.actuator = BatchActuator(c.c_max, c.dt, c.delay_steps, c.cutoff_hz, n, max_delay=c.max_delay)
        # One set of sensors per rope model (each rope's own quarter points unless sensor_y is given).
        self.sensors_of = tuple(
            SwaySensors(pm, c.positions_on(pm.params), c.noise, c.noise_level)  # type: ignore[arg-type]
            for pm in self.plant_models
        )
        self.sensors = self.sensors_of[0]
        self.state_noise = StateNoise(self.model, c.noise, c.noise_level)
        l = self.params.l
        # Mid-rope sway and damper velocity as rows on the modal state: w = own(eta) @ phi = eta @ (own(I) @ phi),
        # one row per model (each rope's own middle and damper).
        rows = []
        for pm in self.plant_models:
            to_own = pm.own(np.eye(pm.n_modes))
            rows.append((to_own @ pm.mode_shapes(0.5 * pm.params.l), to_own @ pm.mode_shapes(pm.params.y_d)))
        self._phi_mid = np.stack([r[0] for r in rows])  # (K, N)
        self._phi_d = np.stack([r[1] for r in rows])
        self.phi_mid, self.phi_d = self._phi_mid[0], self._phi_d[0]  # the nominal rope's
        own = self.plant_model.own(np.eye(self.plant_model.n_modes))  # own(eta) = eta @ own, None: the identity
        self._own = None if np.array_equal(own, np.eye(own.shape[0])) else np.ascontiguousarray(own)
        #: ``estimate=True``: the observer whose estimates start the observation (in metres of mid-rope sway).
        self.features = ObserverFeatures(c, n) if c.estimate else None
        self.n_features = n_features(c)
        #: The features' unit: ``max_sway`` in metres, 1 over the amplitude (``estimate_scale="amplitude"``).
        self.feature_unit = 1.0 if c.estimate_scale == "amplitude" else c.max_sway
        if c.observation == "state":  # q bounded by max_sway of the first mode at mid-rope, q_dot by that times
            q_max = c.max_sway / float(self.model.mode_shapes(0.5 * l)[0])  # the highest natural frequency
            w_max = 2 * np.pi * float(self.model.natural_frequencies[-1])
            m = self.model.n_modes
            self.state_bound = np.concatenate([np.full(m, q_max), np.full(m, q_max * w_max)])
            self.obs_high = np.concatenate([self.state_bound, [1.0]]).astype(np.float32)
        else:
            extra = [1.0, 1.0] if self.moving else []  # l / H, l' / SPEED_SCALE
            self.obs_high = np.concatenate(
                [
                    np.full(self.n_features, FEATURE_BOUND * self.feature_unit),
                    np.full(c.n_history * self.sensors.n_sensors, c.max_sway),
                    extra,
                    np.full(c.n_history if c.room_sensor else 0, c.max_sway),
                    [1.0],
                ]
            ).astype(np.float32)
        if c.action_space == "normalized":
            self.action_low, self.action_high = np.float32(-1.0), np.float32(1.0)
        else:
            self.action_low, self.action_high = np.float32(0.0), np.float32(c.c_max)
        # Sensor noise, then the state noise of observation="state" or the room sensor's: drawn per decision, one
        # generator call.
        size = self.sensors.n_sensors + (2 * self.model.n_modes if c.observation == "state" else 0) + c.room_sensor
        self.noise = NoiseBuffer(c.noise, size, n, noise_buffer // max(size, 1))
        #: Each rope's noise level, m (``noise_level_range``: drawn per episode).
        self.noise_level = np.full(n, c.noise_level)
        self.history = np.zeros((n, c.n_history, self.sensors.n_sensors))
        #: ``room_sensor=True``: the machine room's displacement readings, oldest first (m).
        self.room_history = np.zeros((n, c.n_history if c.room_sensor else 0))
        self.obs = np.zeros((n, self.obs_high.size), np.float32)
        self.prev_action = np.full(n, -1.0)
        self.U_cmd = np.zeros(n)
        self.last_U = np.zeros(n)
        self._all = np.arange(n)
        #: The compiled decision (:mod:`ropesway_gym.envs.decision`) if the configuration allows it, else None.
        self.compiled = CompiledDecision(self) if supports(self) else None

    # ------------------------------------------------------------------ episodes
    def reset_env(self, i: int, rng: np.random.Generator) -> None:
        """Rope ``i``'s next episode from ``rng`` (the scenario's draw, then its noise), observation included."""
        self.noise.sync(i)
        c = self.config
        k = 0 if c.rope_variants is None else 1 + int(rng.integers(len(c.rope_variants)))  # the episode's rope
        episode = self.config.scenario_spec.draw(self.models[k], rng)
        if isinstance(self.plant, TripPlant):
            assert episode.trip is not None  # Scenario.draw checked it
            self.plant.reset(i, episode.q0, episode.q_dot0, episode.disturbance, episode.trip)
        else:
            self.plant.reset(i, episode.q0, episode.q_dot0, episode.disturbance, variant=k)
        self.actuator.reset(i)
        if c.noise_level_range is not None:  # domain randomisation, drawn after the scenario
            self.noise_level[i] = rng.uniform(*c.noise_level_range)
        if c.delay_steps_range is not None:
            self.actuator.set_delay(i, int(rng.integers(c.delay_steps_range[0], c.delay_steps_range[1] + 1)))
        self.noise.attach(i, rng)
        self.prev_action[i] = -1.0
        self.U_cmd[i] = self.last_U[i] = 0.0
        if self.compiled is not None:
            self.compiled.dirty, self.compiled.fresh = True, False

    def step(self, actions: Array, active: NDArray[np.bool_]) -> tuple[Array, NDArray[np.bool_], Array]:
        """One decision of every rope with ``actions`` (n_envs,) (real, finite; clipped to the action space here);
        ropes not ``active`` get no command. Returns the reward, the blow-up flags and the energy (n_envs,).

        A rope that blows up (non-finite state, or energy above ``BLOWUP_ENERGY`` reward units) keeps its last
        finite state and observation and gets the reward ``-BLOWUP_ENERGY - ctrl_cost_weight``."""
        cd = self.compiled
        if cd is not None:
            if cd.dirty:
                cd.refresh()
            if cd.ready:
                return cd.step(actions, active)
            cd.fresh = False
        c = self.config
        a = np.clip(actions, self.action_low, self.action_high)
        if c.residual:  # the action is added to the negative-stiffness law's (float32, as a policy's action)
            assert self.features is not None
            base = self.mapping.to_action(self.features.negative_stiffness(c.c_max)).astype(np.float32)
            a = np.clip(base + a, self.action_low, self.action_high)
        if c.action_space == "normalized":
            U_cmd, prev_action = self.mapping.to_damping(a), a
        else:
            U_cmd, prev_action = a, self.mapping.to_action(a)
        self.U_cmd[:] = np.where(active, U_cmd, 0.0)  # in place: the compiled decision holds these arrays
        self.prev_action[:] = np.where(active, prev_action, self.prev_action)
        plant, z_before = self.plant, self.plant.z
        energy_before = plant.energy() if c.reward == "decay_rate" else None
        U_k = self.actuator.run(self.U_cmd, c.frame_skip)
        bad = plant.run(U_k)  # a blown-up rope stops after the period where it became non-finite
        blown = bad >= 0
        self.last_U[:] = U_k[self._all, bad]  # the last period's, or that one's
        if blown.any():  # keep the last finite state
            plant.z = np.where(blown[:, None, None], z_before, plant.z)
        energy = plant.energy()
        ref = self.model.energy_ref
        blown |= energy > BLOWUP_ENERGY * ref
        U_mean = U_k.sum(axis=1) / c.frame_skip
        if energy_before is None:  # reward="energy"
            gain = -energy / ref
        else:  # the log-energy decrement of the decision, as a damping ratio in percent
            floor = DECAY_FLOOR * ref
            with np.errstate(invalid="ignore"):  # a blown-up rope's reward is replaced below
                gain = decay_gains(energy_before, energy, floor, self.rate_scale)
        reward = np.where(blown, -BLOWUP_ENERGY - c.ctrl_cost_weight, gain - c.ctrl_cost_weight * U_mean / c.c_max)
        if self.features is not None:
            self.features.advance(self.U_cmd)
        self.read(np.flatnonzero(active & ~blown))
        return reward, blown, energy

    # ------------------------------------------------------------------ observation and info
    def read(self, idx: Index, fill: bool = False) -> None:
        """Read the sensors of ropes ``idx`` into their histories (``fill``: all of it) and form their
        observations: the sensor history or the noisy state, clipped to the observation space, then the
        previous action."""
        if idx.size == 0:
            return
        c = self.config
        u = self.noise.take(idx)
        level = self.noise_level[idx, None] if c.noise_level_range is not None else None  # per rope if drawn
        sel = slice(None) if idx.size == self.n_envs else idx  # views, not copies, in the common case
        n_s = self.sensors.n_sensors
        z = self.plant.z[sel]
        if isinstance(self.plant, TripPlant):  # sensors at fixed fractions of the current span
            w = self.plant.sway(self.sensor_xi)[sel] + scale_noise(
                u[:, :n_s], c.noise, c.noise_level if level is None else level
            )
        elif not self.plant.varied:  # own(eta) as the compiled decision forms it
            own = z[:, 0] if self._own is None else dot_rows(z[:, 0], self._own)
            w = self.sensors.measure_batch(own, u[:, :n_s], level)
        else:  # each rope through its own model's sensor rows
            w = np.empty((idx.size, n_s))
            var = self.plant.variant[idx]
            for k in np.unique(var):
                r = np.flatnonzero(var == k)
                lv = None if level is None else level[r]
                w[r] = self.sensors_of[k].measure_batch(self.plant_models[k].own(z[r, 0]), u[r, :n_s], lv)
        h = self.history
        if fill:
            h[sel] = w[:, None, :]
        else:
            h[sel, :-1] = h[sel, 1:]  # numpy handles the overlap of the views
            h[sel, -1] = w
        if c.observation == "sway":
            body = np.clip(h[sel].reshape(idx.size, -1), -c.max_sway, c.max_sway)
        else:
            x = np.concatenate([self.plant.q[sel], self.plant.q_dot[sel]], axis=1)
            noisy = self.state_noise.measure_batch(x, u[:, n_s:], level)
            body = np.clip(noisy, -self.state_bound, self.state_bound)
        if self.moving:
            kin = self.plant.kinematics()[sel]  # type: ignore[union-attr]
            body = np.concatenate([body, kin[:, :1] / self.params.H, kin[:, 1:2] / SPEED_SCALE], axis=1)
        if c.room_sensor:  # f1 at the decision's end, read with the sway sensors' noise
            f1 = self._f1()[sel]
            reading = f1 + scale_noise(u[:, -1], c.noise, c.noise_level if level is None else level[:, 0])
            rh = self.room_history
            if fill:
                rh[sel] = reading[:, None]
            else:
                rh[sel, :-1] = rh[sel, 1:]
                rh[sel, -1] = reading
            room = np.clip(rh[sel], -c.max_sway, c.max_sway)
        n_f = self.n_features
        if self.features is not None:  # the observer reads what the observation holds: float32, clipped
            readings = body[:, -n_s:].astype(np.float32).astype(np.float64)
            (self.features.reset if fill else self.features.correct)(idx, readings)
            bound = FEATURE_BOUND * self.feature_unit
            self.obs[sel, :n_f] = np.clip(self.features.values(idx), -bound, bound)
        self.obs[sel, n_f:-1] = body if not c.room_sensor else np.concatenate([body, room], axis=1)
        self.obs[sel, -1] = self.prev_action[sel]

    def info(self, blowup: NDArray[np.bool_], energy: Array | None = None) -> dict[str, Any]:
        """Per-rope arrays: ``t``, ``q``, ``q_dot`` (the paper's coordinates), ``sway_mid`` (m), ``damper_velocity``
        (m/s), ``damping`` (applied over the last sample), ``damping_cmd`` (N s/m), ``energy`` (J), ``f1`` (m),
        ``numerical_blowup``; with a moving car also ``l`` (rope length, m) and ``l_dot`` (m/s), and ``q``, ``q_dot``
        are the moving-mode coefficients."""
        plant = self.plant
        z = plant.z
        cd = self.compiled
        if cd is not None and cd.fresh:  # the numbers of the compiled step
            nums = cd.info
            return {
                "t": nums[:, 0].copy(),
                "q": cd.q.copy(),
                "q_dot": cd.q_dot.copy(),
                "sway_mid": nums[:, 1].copy(),
                "damper_velocity": nums[:, 2].copy(),
                "damping": nums[:, 3].copy(),
                "damping_cmd": nums[:, 4].copy(),
                "energy": nums[:, 5].copy() if energy is None else energy,
                "f1": nums[:, 6].copy(),
                "numerical_blowup": blowup,
            }
        if isinstance(plant, TripPlant):
            kin = plant.kinematics()
            return {
                "t": plant.t.copy(),
                "q": plant.q,
                "q_dot": plant.q_dot,
                "sway_mid": plant.sway([0.5])[:, 0],
                "damper_velocity": plant.damper_velocity(),
                "damping": self.last_U.copy(),
                "damping_cmd": self.U_cmd.copy(),
                "energy": plant.energy() if energy is None else energy,
                "f1": plant.roof(),
                "l": kin[:, 0],
                "l_dot": kin[:, 1],
                "numerical_blowup": blowup,
            }
        return {
            "t": plant.t.copy(),
            "q": plant.q,
            "q_dot": plant.q_dot,
            "sway_mid": plant.per_rope(z[:, 0], self._phi_mid[:, :, None])[:, 0],
            "damper_velocity": plant.per_rope(z[:, 1], self._phi_d[:, :, None])[:, 0],
            "damping": self.last_U.copy(),
            "damping_cmd": self.U_cmd.copy(),
            "energy": plant.energy() if energy is None else energy,
            "f1": self._f1(),
            "numerical_blowup": blowup,
        }

    def _f1(self) -> Array:
        """Each rope's machine-room displacement ``f1`` now (m, eq. BC1; a static car's plant)."""
        assert isinstance(self.plant, BatchPlant)
        return self.plant.disturbances.grid(self.plant.t, 1, 0.0, _NOW)[:, 0, 0]


def spaces(core: RopeSwayCore) -> tuple[Any, Any]:
    """The single rope's action and observation spaces (``gymnasium.spaces.Box``)."""
    from gymnasium import spaces as sp

    action = sp.Box(core.action_low, core.action_high, (1,), np.float32)
    return action, sp.Box(-core.obs_high, core.obs_high, dtype=np.float32)
