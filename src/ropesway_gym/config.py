"""The environment's configuration: every argument of ``RopeSway-v0`` as one frozen, validated dataclass.

:class:`EnvConfig` is to the environment what :class:`~ropesway_gym.params.RopeParams` is to the rope. It is
checked when made (each bad value raises a ``ValueError`` naming it), picklable, and converts to and from a
plain dict of YAML scalars (:meth:`EnvConfig.to_dict`, :meth:`EnvConfig.from_dict`). ``RopeSwayEnv(**kwargs)``,
``RopeSwayVectorEnv(num_envs, **kwargs)`` and the reference policies are all built from one.
Rendering and the episode length are not part of it: they belong to the Gymnasium wrappers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields, replace
from functools import cached_property
from typing import Any, Literal

import numpy as np

from ropesway_gym._checks import is_finite, is_int, is_name, require
from ropesway_gym.devices.sensors import NoiseKind
from ropesway_gym.excitation.scenarios import Scenario, get_scenario
from ropesway_gym.params import RopeParams
from ropesway_gym.physics.converged import DEFAULT_ELEMENTS, ConvergedRopeModel
from ropesway_gym.physics.model import RopeModel

PlantKind = Literal["paper", "converged"]
ActionMode = Literal["normalized", "physical"]
ObservationMode = Literal["sway", "state"]
RewardKind = Literal["energy", "decay_rate"]

#: The largest value each size or scale of :class:`EnvConfig` may take. Beyond them the env would end in a raw
#: ``MemoryError``, an infinite reward or physics that means nothing, never in a result:
#:
#: - ``c_max`` 1e12 N s/m, a million times the default: the damper is then a clamp. The integrator's round-off
#:   starts adding energy to a passive rope near 1e20 (paper plant) and blows the converged plant up at 1e18-1e20;
#: - ``action_decades`` 100: ``c_max 10^D`` must be finite (below 1e308) in any order of the mapping's products for
#:   every allowed ``c_max`` (1e112 at most), and 100 decades below ``c_max`` is already below any damping;
#: - ``ctrl_cost_weight`` 1e6 (the blow-up penalty's scale, 1e7 times the default): rewards and returns stay finite;
#: - ``dt`` 1 s: the first mode's period is 12.8 s, and a coarser sample does not resolve the rope's sway;
#: - ``substeps`` 1000 Gauss-Legendre steps per sample (the default is 1; more is only time);
#: - ``frame_skip``, ``delay_steps`` (and ``delay_steps_range``'s high) 10_000 samples, ``n_history`` 1000 readings,
#:   ``n_modes`` 1000 (the README's largest is 800; building the model takes 5 s), ``n_elements`` 5000 (25 times the
#:   default; 2 s to build at 2000).
MAXIMA: dict[str, float] = {
    "c_max": 1.0e12,
    "action_decades": 100.0,
    "ctrl_cost_weight": 1.0e6,
    "dt": 1.0,
    "frame_skip": 10_000,
    "substeps": 1000,
    "delay_steps": 10_000,
    "n_history": 1000,
    "n_modes": 1000,
    "n_elements": 5000,
}


def _at_most(top: float | None) -> str:
    return "" if top is None else f" and <= {top:g}"


@dataclass(frozen=True)
class EnvConfig:
    """Arguments of ``RopeSway-v0`` (the ``RopeSwayEnv`` docstring says what each does). Sizes and scales are
    bounded above by :data:`MAXIMA`.

    Attributes:
        scenario: a name of :data:`ropesway_gym.excitation.scenarios.SCENARIOS` or a :class:`Scenario`.
        params: the rope; None is Table 1 with the scenario's ``c_p`` (:attr:`rope`); a dict of
            :class:`RopeParams` fields is Table 1 with those changed (``{"c_p": 0.0, "l_dp": 3.0}``).
        plant: ``"paper"`` (the ``n_modes``-mode Galerkin plant) or ``"converged"`` (finite elements).
        n_elements: elements of the converged plant (None: its default); only with ``plant="converged"``.
        n_modes: Galerkin modes of the paper plant; the sine coordinates ``q`` of ``info`` and of the state
            observation for both.
        dt: sampling time, s.
        frame_skip: samples per decision.
        substeps: Gauss-Legendre steps per sample.
        c_max: the damper's largest coefficient, N s/m.
        action_decades: decades of the logarithmic action mapping.
        action_space: ``"normalized"`` (``Box(-1, 1)``) or ``"physical"`` (``Box(0, c_max)``, N s/m).
        delay_steps: actuator transport delay, samples.
        cutoff_hz: actuator first-order filter cut-off, Hz (None: no filter).
        sensor_y: laser sensor positions, m from the machine room (None: a quarter, half and three quarters down).
        noise: sensor noise, ``"uniform"``, ``"gaussian"`` or ``"none"``.
        noise_level: its half-width (uniform) or standard deviation (Gaussian), m.
        noise_level_range: ``(low, high)`` m: each episode draws its noise level uniformly from it (domain
            randomisation; ``noise_level`` is then unused). None: ``noise_level`` always.
        delay_steps_range: ``(low, high)`` samples: each episode draws its actuator delay uniformly from the
            integers ``low..high``. None: ``delay_steps`` always.
        rope_variants: the ropes episodes are drawn from, uniformly, each a dict of :class:`RopeParams` fields
            changed from :attr:`rope` (``({"l": 300.0}, {"l": 390.0, "c_p": 0.01})``; stored as ``RopeParams``),
            e.g. other car floors (``l``), rope damping or car masses, for domain randomisation. :attr:`rope` stays
            the nominal rope: the observation bounds, the reward's unit and the reference policies' model. None:
            :attr:`rope` always.
        observation: ``"sway"`` (sensor history and previous action) or ``"state"`` (the paper's noisy ``q, q_dot``).
        n_history: sensor readings in the sway observation.
        estimate: ``observation="sway"`` only: the observation starts with the Kalman observer's estimates
            (:class:`ropesway_gym.control.observer.ObserverFeatures`: the damper point's displacement and velocity, the
            retained modes' deflection there, the first mode's mid-rope sway and velocity, predicted over the
            actuator's delay), what the observer laws act on, before the sensor history. No moving car.
        estimate_scale: ``estimate=True`` only: ``"metres"`` (the estimates in metres of first-mode sway at
            mid-rope) or ``"amplitude"`` (the estimates over the first mode's estimated amplitude ``A =
            hypot(a_1, a_1_dot)`` at mid-rope, floored at :data:`ropesway_gym.control.observer.AMPLITUDE_FLOOR`,
            then ``log10(A / max_sway)`` as one more feature): the clipped negative-stiffness law is homogeneous of
            degree 0 in the state, and with this scale its inputs keep one range over a decay of any depth.
        residual: ``estimate=True`` and ``action_space="normalized"`` only: the action is a residual on the clipped
            negative-stiffness law computed from those estimates
            (:func:`ropesway_gym.control.laws.negative_stiffness`):
            the env adds it to that law's action, in normalised units, and clips the sum, so the zero action is the
            law itself (residual policy learning: Silver et al. 2018, Johannink et al. 2019).
        room_sensor: ``observation="sway"`` only, no moving car: the observation adds the last ``n_history``
            readings of the machine room's lateral displacement ``f1(t)`` (eq. BC1: the rope's top end), one each
            decision after the sway sensors' history, with the sway sensors' noise (m): a displacement sensor on
            the building at the machine room (a GNSS receiver, or a double-integrated accelerometer). What the
            disturbance does now, not what it will do (issue 30: the paper plant's ceiling gains on knowing it).
        ctrl_cost_weight: weight of the effort term of the reward.
        reward: ``"energy"`` (minus the rope's energy in reward units) or ``"decay_rate"`` (the energy's decay
            over the decision as a first-mode damping ratio, in percent; for free decays).
        max_sway: bound of the observation space, m.
    """

    scenario: str | Scenario = "resonant"
    params: RopeParams | dict[str, Any] | None = None
    plant: PlantKind = "paper"
    n_elements: int | None = None
    n_modes: int = 2
    dt: float = 0.01
    frame_skip: int = 10
    substeps: int = 1
    c_max: float = 1.0e6
    action_decades: float = 4.0
    action_space: ActionMode = "normalized"
    delay_steps: int = 5
    cutoff_hz: float | None = 10.0
    sensor_y: tuple[float, ...] | None = None
    noise: NoiseKind = "uniform"
    noise_level: float = 0.01
    noise_level_range: tuple[float, float] | None = None
    delay_steps_range: tuple[int, int] | None = None
    rope_variants: tuple[RopeParams, ...] | None = None
    observation: ObservationMode = "sway"
    n_history: int = 8
    estimate: bool = False
    estimate_scale: str = "metres"
    residual: bool = False
    room_sensor: bool = False
    ctrl_cost_weight: float = 0.1
    reward: RewardKind = "energy"
    max_sway: float = 20.0

    def __post_init__(self) -> None:
        if not isinstance(self.scenario, Scenario):
            require(isinstance(self.scenario, str), "scenario", self.scenario, "a scenario name or a Scenario")
            get_scenario(self.scenario)  # refuses an unknown name, listing the known ones
        if isinstance(self.params, dict):  # a YAML-friendly override of Table 1, e.g. {"c_p": 0.0, "l_dp": 3.0}
            unknown = sorted(set(self.params) - {f.name for f in fields(RopeParams)})
            require(not unknown, "params", self.params, f"a RopeParams or a dict of its fields; unknown {unknown}")
            object.__setattr__(self, "params", RopeParams(**self.params))
        require(
            self.params is None or isinstance(self.params, RopeParams),
            "params",
            self.params,
            "a RopeParams, a dict of its fields (the rest Table 1's) or None",
        )
        require(is_name(self.plant, ("paper", "converged")), "plant", self.plant, "'paper' or 'converged'")
        top = MAXIMA["n_elements"]
        paper = self.plant != "converged"  # e.g. plant='paper' on a task registered with n_elements
        why = f" (plant={self.plant!r} given: pass n_elements=None with it)" if paper else ""
        require(
            self.n_elements is None
            or (self.plant == "converged" and is_int(self.n_elements, 2) and self.n_elements <= top),
            "n_elements",
            self.n_elements,
            f"None, or an integer >= 2 and <= {top} with plant='converged'{why}",
        )
        for name, low in (("n_modes", 1), ("frame_skip", 1), ("substeps", 1), ("delay_steps", 0), ("n_history", 1)):
            value, top = getattr(self, name), MAXIMA[name]
            require(is_int(value, low) and value <= top, name, value, f"an integer >= {low} and <= {top}")
        for name, unit in (("dt", "s"), ("c_max", "N s/m"), ("action_decades", ""), ("max_sway", "m")):
            value, limit = getattr(self, name), MAXIMA.get(name)
            ok = is_finite(value) and value > 0 and (limit is None or value <= limit)
            require(ok, name, value, f"a finite number > 0{_at_most(limit)} {unit}".rstrip())
        for name, unit in (("noise_level", "m"), ("ctrl_cost_weight", "")):
            value, limit = getattr(self, name), MAXIMA.get(name)
            ok = is_finite(value) and value >= 0 and (limit is None or value <= limit)
            require(ok, name, value, f"a finite number >= 0{_at_most(limit)} {unit}".rstrip())
        require(
            self.cutoff_hz is None or (is_finite(self.cutoff_hz) and self.cutoff_hz > 0),
            "cutoff_hz",
            self.cutoff_hz,
            "a finite number > 0 Hz or None (no filter)",
        )
        modes = ("normalized", "physical")
        require(is_name(self.action_space, modes), "action_space", self.action_space, "'normalized' or 'physical'")
        require(is_name(self.observation, ("sway", "state")), "observation", self.observation, "'sway' or 'state'")
        require(isinstance(self.estimate, bool), "estimate", self.estimate, "True or False")
        if self.estimate:
            ok = self.observation == "sway"
            require(ok, "estimate", self.estimate, "False with observation='state' (the observer reads the sensors)")
            name = self.scenario_spec.name
            why = f"False with the moving car of scenario='{name}' (the observer's model is the static car's)"
            require(not self.scenario_spec.moving, "estimate", self.estimate, why)
        scales = ("metres", "amplitude")
        require(is_name(self.estimate_scale, scales), "estimate_scale", self.estimate_scale, "'metres' or 'amplitude'")
        if self.estimate_scale != "metres":
            require(self.estimate, "estimate_scale", self.estimate_scale, "'metres' unless estimate=True")
        require(isinstance(self.residual, bool), "residual", self.residual, "True or False")
        if self.residual:
            ok = self.estimate and self.action_space == "normalized"
            require(ok, "residual", self.residual, "False unless estimate=True and action_space='normalized'")
        require(isinstance(self.room_sensor, bool), "room_sensor", self.room_sensor, "True or False")
        if self.room_sensor:
            ok = self.observation == "sway" and not self.scenario_spec.moving
            why = "False with observation='state' or a moving-car scenario (the sway observation of a static car only)"
            require(ok, "room_sensor", self.room_sensor, why)
        ok = is_name(self.reward, ("energy", "decay_rate"))
        require(ok, "reward", self.reward, "'energy' or 'decay_rate'")
        require(
            is_name(self.noise, ("uniform", "gaussian", "none")), "noise", self.noise, "'uniform', 'gaussian' or 'none'"
        )
        for name, check, unit in (("noise_level_range", is_finite, "m"), ("delay_steps_range", is_int, "samples")):
            r = getattr(self, name)
            if r is None:
                continue
            pair = isinstance(r, (Sequence, np.ndarray)) and not isinstance(r, str) and len(r) == 2
            ok = pair and all((check(v) if check is is_finite else is_int(v, 0)) for v in r)
            limit = MAXIMA["delay_steps"] if name == "delay_steps_range" else None
            ok = ok and r[0] >= 0 and r[0] <= r[1] and (limit is None or r[1] <= limit)
            bound = "" if limit is None else f" <= {limit}"
            require(ok, name, r, f"None or (low, high) with 0 <= low <= high{bound} ({unit})")
            object.__setattr__(self, name, tuple(float(v) if check is is_finite else int(v) for v in r))
        if self.rope_variants is not None:
            v = self.rope_variants
            ok = isinstance(v, (Sequence, np.ndarray)) and not isinstance(v, (str, dict)) and len(v) > 0
            require(ok, "rope_variants", v, "None or a non-empty sequence of dicts of RopeParams fields")
            names = {f.name for f in fields(RopeParams)}
            ropes = []
            for k, d in enumerate(v):
                if isinstance(d, RopeParams):
                    ropes.append(d)
                    continue
                ok = isinstance(d, dict) and set(d) <= names
                require(ok, f"rope_variants[{k}]", d, f"a dict of RopeParams fields ({sorted(names)}) or a RopeParams")
                try:
                    ropes.append(replace(self.rope, **d))
                except ValueError as e:
                    raise ValueError(f"rope_variants[{k}]={d!r}: {e}") from None
            object.__setattr__(self, "rope_variants", tuple(ropes))
        y = self.sensor_y
        if y is not None:
            require(
                isinstance(y, (Sequence, np.ndarray)) and not isinstance(y, str) and len(y) > 0,
                "sensor_y",
                y,
                "None or a non-empty sequence of positions (m), e.g. (195.0,)",
            )
            l = min(r.l for r in (self.rope, *(self.rope_variants or ())))
            require(
                all(is_finite(v) and 0 < v < l for v in y),
                "sensor_y",
                y,
                f"None or a sequence of finite positions in (0, l) = (0, {l}) m (l of the shortest rope)",
            )
        # Plain Python numbers and tuples: picklable, hashable and YAML-friendly.
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "sensor_y" and v is not None:
                object.__setattr__(self, f.name, tuple(float(x) for x in v))
            elif f.name in ("noise_level_range", "delay_steps_range", "rope_variants"):
                pass  # made tuples above
            elif is_int(v, -(2**62)):
                object.__setattr__(self, f.name, int(v))
            elif is_finite(v):
                object.__setattr__(self, f.name, float(v))

    # ------------------------------------------------------------------ derived
    @cached_property
    def scenario_spec(self) -> Scenario:
        """The :class:`Scenario` (looked up by name)."""
        return self.scenario if isinstance(self.scenario, Scenario) else get_scenario(self.scenario)

    @cached_property
    def rope(self) -> RopeParams:
        """The rope used: ``params``, or Table 1 with the scenario's ``c_p``."""
        if isinstance(self.params, RopeParams):  # a dict was made a RopeParams in __post_init__
            return self.params
        return replace(RopeParams(), c_p=self.scenario_spec.c_p)

    @property
    def positions(self) -> tuple[float, ...]:
        """The sensor positions used (m)."""
        return self.positions_on(self.rope)

    def positions_on(self, rope: RopeParams) -> tuple[float, ...]:
        """The sensor positions on ``rope`` (m): ``sensor_y``, or a quarter, half and three quarters of its length."""
        l = rope.l
        return self.sensor_y if self.sensor_y is not None else (0.25 * l, 0.5 * l, 0.75 * l)

    @property
    def max_delay(self) -> int:
        """The longest actuator delay an episode can have, samples."""
        return self.delay_steps if self.delay_steps_range is None else max(self.delay_steps, self.delay_steps_range[1])

    @property
    def decision_period(self) -> float:
        """Seconds between decisions, ``dt * frame_skip``."""
        return self.dt * self.frame_skip

    # ------------------------------------------------------------------ conversion
    def replace(self, **changes: Any) -> EnvConfig:
        """A copy with ``changes`` (validated again); a ``TypeError`` naming an unknown one and the known ones."""
        known = [f.name for f in fields(self)]
        for key, value in changes.items():
            if key not in known:
                raise TypeError(f"{key}={value!r} is not allowed: RopeSway-v0 has no argument {key!r}; its arguments "
                                f"are {known} (and render_mode, max_episode_steps)")  # fmt: skip
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The arguments as plain YAML scalars, lists and dicts (``params`` as a dict); a custom :class:`Scenario`
        has no such form and raises ``ValueError``."""
        require(isinstance(self.scenario, str), "scenario", self.scenario, "a name to be written as a dict")
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["params"] = asdict(self.params) if isinstance(self.params, RopeParams) else None
        for name in ("sensor_y", "noise_level_range", "delay_steps_range"):
            v = getattr(self, name)
            out[name] = None if v is None else list(v)
        out["rope_variants"] = None if self.rope_variants is None else [asdict(r) for r in self.rope_variants]
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> EnvConfig:
        """The inverse of :meth:`to_dict` (``params`` may be a dict or a :class:`RopeParams`)."""
        data = dict(data)
        unknown = sorted(set(data) - {f.name for f in fields(cls)})
        require(not unknown, "config", data, f"a dict of EnvConfig's fields; unknown {unknown}")
        if isinstance(data.get("params"), dict):
            data["params"] = RopeParams(**data["params"])
        return cls(**data)


def plant_model(config: EnvConfig, rope: RopeParams | None = None) -> RopeModel | ConvergedRopeModel:
    """The model the env of ``config`` integrates (for ``rope``, default the config's): the paper's
    ``n_modes``-mode Galerkin model, or the converged finite-element model of ``n_elements`` (default
    ``DEFAULT_ELEMENTS``)."""
    c = config
    p = c.rope if rope is None else rope
    if c.plant == "paper":
        return RopeModel(p, c.n_modes)
    return ConvergedRopeModel(p, DEFAULT_ELEMENTS if c.n_elements is None else c.n_elements, c.n_modes)
