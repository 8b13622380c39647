"""The moving car in the environment (issue 16): ``scenario="car_trip"``, the compiled trip plant, ``info["l"]`` and
the reference policies that follow the car.

The plant is checked against :func:`ropesway_gym.physics.moving_model.simulate` with scipy's DOP853 at tight
tolerances (which
lands on the trip's knots; the env's fixed steps do not). The tolerances are the time-discretisation errors
measured on this machine (in each docstring) times about 4: discretisation errors of 1e-8 and more, far above
the floating-point differences between machines (~1e-13) and far below what a wrong term gives (of the order of the
sway itself).
"""

from __future__ import annotations

import json
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest

import ropesway_gym  # noqa: F401  (registers RopeSway-v0)
from ropesway_gym.config import EnvConfig
from ropesway_gym.control.policies import make_reference
from ropesway_gym.excitation.scenarios import RESONANT_LENGTHS, get_scenario
from ropesway_gym.params import RopeParams
from ropesway_gym.physics.disturbances import Harmonic
from ropesway_gym.physics.model import RopeModel, psi
from ropesway_gym.physics.moving_model import CarTrip, MovingModes, building_ends, simulate
from ropesway_gym.physics.moving_plant import SPEED_SCALE, TripElements, TripModes, damper_modes

P = RopeParams()


def harmonic_roof(A: float, f: float, phase: float):  # (x, x', x'') of Harmonic(A, f, phase)
    w = 2 * np.pi * f
    return lambda t: (A * np.sin(w * t + phase), A * w * np.cos(w * t + phase), -A * w * w * np.sin(w * t + phase))


@pytest.mark.parametrize("n_modes", [2, 5])
def test_trip_plant_matches_an_adaptive_solver(n_modes: int) -> None:
    """TripPlant (fixed steps, damper off and on, building moving both ends, a trip through all seven phases) against
    ``simulate(method="DOP853")`` of the same moving-mode model: the error is the Gauss-Legendre method's, order 4.

    Measured after 60 s (relative to the largest state entry), 0.01 s steps: 5e-8 (2 modes), 2.4e-5 (5 modes: the
    fifth mode of the 60 m rope at the trip's end has ``omega h = 0.13``); halving the step divides it by 16.0."""
    trip = CarTrip(380.0, 60.0, t0=3.0)
    A, f, ph = 0.1, 0.09, 0.3
    x0 = np.concatenate([np.linspace(0.5, 0.1, n_modes), np.zeros(n_modes)])
    U = np.array([0.0, 3.0e4])
    ends = building_ends(P, trip, harmonic_roof(A, f, ph))
    ref = [simulate(MovingModes(P, n_modes), trip, float(u), x0, np.array([0.0, 60.0]), ends, method="DOP853",
                    rtol=1e-11, atol=1e-13).x[-1] for u in U]  # fmt: skip
    errors = []
    for substeps in (1, 2):
        plant = TripModes(P, n_modes, 0.01, substeps, 2)
        for i in range(2):
            plant.reset(i, x0[:n_modes], x0[n_modes:], Harmonic(A, f, ph), trip)
        for _ in range(60):
            plant.run(np.repeat(U[:, None], 100, axis=1))
        assert np.allclose(plant.t, 60.0) and trip.knots[-1] < 60.0
        errors.append([np.abs(plant.z[i].ravel() - ref[i]).max() / np.abs(ref[i]).max() for i in range(2)])
    assert max(errors[0]) < 1e-4, errors
    assert 10.0 < errors[0][0] / errors[1][0] < 22.0, errors  # order 4


def test_element_kernel_is_the_moving_grid_step() -> None:
    """TripElements' compiled step (block elimination) is :func:`ropesway_gym.physics.moving_model.simulate`'s Gauss
    step with its
    banded solve, at the same fixed steps, through a trip's knots with the building moving: the same arithmetic
    up to the order of operations (measured 4e-13 of the largest state entry, 40 and 200 elements)."""
    from ropesway_gym.physics.moving_model import _gauss_step

    trip = CarTrip(385.0, 60.0, t0=3.0)
    A, f, ph = 0.1, 0.09, 0.3
    ends = building_ends(P, trip, harmonic_roof(A, f, ph))
    plant = TripElements(P, 40, 2, 0.01, 1, 2)
    U = np.array([0.0, 3.0e4])
    for i in range(2):
        plant.reset(i, np.array([0.5, 0.1]), np.zeros(2), Harmonic(A, f, ph), trip)
    x0 = plant.z[0].ravel().copy()
    for _ in range(20):
        plant.run(np.repeat(U[:, None], 100, axis=1))
    for i in range(2):
        x = x0.copy()
        for k in range(2000):
            x = _gauss_step(plant.grid, trip, ends, float(U[i]), k * 0.01, 0.01, x, True)
        assert np.abs(plant.z[i].ravel() - x).max() < 1e-10 * np.abs(x).max()


def test_element_plant_at_rest_is_the_converged_plant() -> None:
    """With the car parked at the nominal length the moving grid is the static converged plant's grid: the same
    energy and sine coordinates for the same initial sway (the projections differ by the quadrature, 2e-5)."""
    from ropesway_gym.physics.converged import ConvergedRopeModel
    from ropesway_gym.physics.plant import BatchPlant

    q, qd = np.array([0.7, -0.2]), np.array([0.1, 0.05])
    static = BatchPlant(ConvergedRopeModel(P, 200, 2), 0.01)
    static.reset(0, q, qd, Harmonic(0.0, 0.1))
    moving = TripElements(P, 200, 2, 0.01)
    moving.reset(0, q, qd, Harmonic(0.0, 0.1), CarTrip(P.l, P.l))
    assert moving.energy()[0] == pytest.approx(static.energy()[0], rel=1e-9)
    np.testing.assert_allclose(moving.q[0], q, atol=1e-4)
    assert moving.damper_velocity()[0] == pytest.approx(float(qd @ psi(np.arange(1, 3), P.xi_d)) / np.sqrt(P.l))


def test_trip_plant_energy_is_the_static_one_at_rest() -> None:
    """With the car parked the plant's ``V`` is the static model's ``q_dot' M q_dot / 2 + q' K q / 2`` at that
    length, to round-off."""
    plant = TripModes(P, 3, 0.01)
    q, qd = np.array([0.3, -0.1, 0.05]), np.array([0.02, 0.1, -0.3])
    plant.reset(0, q, qd, Harmonic(0.0, 0.1), CarTrip(200.0, 200.0))
    static = RopeModel(replace(P, l=200.0), 3)
    assert plant.energy()[0] == pytest.approx(static.energy(q, qd), rel=1e-12)
    assert plant.sway([0.5])[0, 0] == pytest.approx(float(static.sway(q, 100.0)), rel=1e-12)


def test_car_trip_episodes_pass_through_resonance() -> None:
    """Every drawn trip spans the length whose first frequency is the building's (harmonic episodes)."""
    spec = get_scenario("car_trip")
    model = RopeModel(P, 2)
    rng = np.random.default_rng(0)
    seen = 0
    for _ in range(40):
        ep = spec.draw(model, rng)
        assert ep.trip is not None and np.all(ep.q0 == 0)
        lo, hi = sorted((ep.trip.l0, ep.trip.l1))
        assert 2.0 <= ep.trip.peak_speed <= 8.0 + 1e-9
        if isinstance(ep.disturbance, Harmonic):
            seen += 1
            f_lo = RopeModel(replace(P, l=hi), 2).natural_frequencies[0]
            f_hi = RopeModel(replace(P, l=lo), 2).natural_frequencies[0]
            assert f_lo < ep.disturbance.frequency < f_hi
    assert seen > 10
    assert RESONANT_LENGTHS[0] > 40.0


def test_env_follows_the_trip_and_matches_the_plant() -> None:
    """``gym.make("RopeSway-v0", scenario="car_trip")``: ``info["l"]`` is the trip's ``l(t)``, the observation ends
    with ``l / H``, ``l' / SPEED_SCALE`` and the previous action, and with the damper off (physical action 0) the
    mid-span sway is that of :func:`simulate` with DOP853 on the episode's own trip and building motion."""
    env = gym.make("RopeSway-v0", scenario="car_trip", action_space="physical", noise="none")
    obs, info = env.reset(seed=4)
    core = env.unwrapped.core
    trip, dist = core.plant.trips[0], core.plant.disturbances.disturbances[0]
    assert obs.shape == env.observation_space.shape == (3 * 8 + 3,)
    assert info["l"] == pytest.approx(trip.l0)
    sway, times = [], []
    for _ in range(600):
        obs, _, term, trunc, info = env.step(np.zeros(1, np.float32))
        l, ld, _, _ = trip.state(info["t"])
        assert info["l"] == pytest.approx(l, rel=1e-12) and info["l_dot"] == pytest.approx(ld, abs=1e-12)
        assert obs[-3] == pytest.approx(l / P.H, rel=1e-6) and obs[-2] == pytest.approx(ld / SPEED_SCALE, abs=1e-6)
        sway.append(info["sway_mid"])
        times.append(info["t"])
    assert max(abs(s) for s in sway) > 0.01  # the building moved the rope
    if isinstance(dist, Harmonic):
        roof = harmonic_roof(dist.amplitude, dist.frequency, dist.phase)
    else:
        roof = lambda t: tuple(float(v) for v in dist(t)[:3])  # noqa: E731
    model = MovingModes(core.params, 2)
    t_eval = np.concatenate([[0.0], times[99::100]])
    ref = simulate(model, trip, 0.0, np.zeros(4), t_eval, building_ends(core.params, trip, roof), method="DOP853",
                   rtol=1e-10, atol=1e-12)  # fmt: skip
    l_ref = trip.state(t_eval[1:])[:, 0]
    mid = ref.x[1:, :2] @ psi(np.arange(1, 3), 0.5) / np.sqrt(l_ref)
    assert np.allclose(np.array(sway)[99::100], mid, atol=1e-6 * np.abs(mid).max())


def test_car_trip_is_seeded() -> None:
    a, b = gym.make("RopeSway-v0", scenario="car_trip"), gym.make("RopeSway-v0", scenario="car_trip")
    oa, _ = a.reset(seed=11)
    ob, _ = b.reset(seed=11)
    for _ in range(30):
        act = np.array([0.3], np.float32)
        oa, *_ = a.step(act)
        ob, *_ = b.step(act)
    assert np.array_equal(oa, ob)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"observation": "state"}, "observation"), ({"rope_variants": ({"l": 300.0},)}, "rope_variants")],
)  # fmt: skip
def test_car_trip_refuses_what_it_does_not_support(kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=rf"scenario='car_trip': {name}="):
        gym.make("RopeSway-v0", scenario="car_trip", **kwargs)


def test_observer_laws_are_scheduled_over_the_length() -> None:
    """With a moving car the observer laws carry design models at SCHEDULE_LENGTHS: at a length on the grid the
    model is the static one of that rope (modes' signs fixed, ``beta_j (-1)^(j-1) > 0``), each rope selects the
    nearest, and over a trip the selection follows ``info["l"]``; ``follow_car=False`` keeps one model."""
    from ropesway_gym.control.observer import damper_point_model
    from ropesway_gym.control.policies import SCHEDULE_LENGTHS

    config = EnvConfig(scenario="car_trip")
    pol = make_reference("clipped_lqr", config)
    lengths, models = pol.schedule
    np.testing.assert_array_equal(lengths, SCHEDULE_LENGTHS[SCHEDULE_LENGTHS <= P.H])
    k = 12
    xi = np.asarray(config.positions) / P.l
    static = damper_point_model(config.replace(params=replace(config.rope, l=float(lengths[k])),
                                               sensor_y=tuple(xi * lengths[k])))  # fmt: skip
    sign = np.sign(models[k].beta / static.beta)
    np.testing.assert_allclose(models[k].beta, sign * static.beta, rtol=1e-12)
    np.testing.assert_allclose(models[k].sensors, static.sensors * sign, rtol=1e-12)
    assert models[k].g == pytest.approx(static.g, rel=1e-12) and np.all(models[k].beta * [1, -1][: models[k].r] > 0)
    env = gym.make("RopeSway-v0", scenario="car_trip")
    obs, info = env.reset(seed=4)
    state, start, chosen = None, np.array([True]), set()
    for _ in range(900):
        action, state = pol.predict(obs[None], state, start)
        start = np.array([False])
        nearest = int(np.argmin(np.abs(np.log(info["l"] / lengths))))
        assert state.k[0] == nearest
        chosen.add(nearest)
        obs, _, term, trunc, info = env.step(action[0])
        assert np.isfinite(info["sway_mid"]) and not term
    assert len(chosen) > 3  # the trip crossed several of the models' lengths
    frozen = make_reference("negative_stiffness", config, follow_car=False)
    assert frozen.schedule is None and frozen.predict(obs)[0].shape == (1,)


def test_lyapunov_estimate_follows_the_length() -> None:
    """control_1_t's estimate on a moving car inverts the moving modes at the observed length: from noiseless
    readings of a known first-mode state at l = 150 m it recovers ``q``, and with the car parked its power ``s`` is
    the static model's ``q_dot' C~ q_dot`` at 150 m; with the car moving it is the moving damper's velocity times
    its Galerkin part."""
    config = EnvConfig(scenario="car_trip", noise="none")
    pol = make_reference("control_1_t", config)
    l, n_h, xi = 150.0, config.n_history, np.asarray(config.positions) / config.rope.l
    q1, q1_dot = 0.8, -0.2
    tau = (np.arange(n_h) - (n_h - 1)) * config.decision_period
    q_hist = q1 + q1_dot * tau  # linear in time: the quadratic fit's slope is exact
    w = q_hist[:, None] * psi(1, xi)[None, :] / np.sqrt(l)
    for l_dot in (0.0, 6.0):
        obs = np.concatenate([w.ravel(), [l / P.H, l_dot / SPEED_SCALE, -1.0]])[None]
        q, q_dot = pol.estimate(obs)
        assert q[0, 0] == pytest.approx(q1, rel=1e-9) and q_dot[0, 0] == pytest.approx(q1_dot, rel=1e-9)
        s = pol.power(q_dot, q, obs)[0]
        static = RopeModel(replace(config.rope, l=l), 1)
        v_static = float(static.phi_d[0]) * q1_dot
        if l_dot == 0.0:
            assert s == pytest.approx(q1_dot * static.C_tilde[0, 0] * q1_dot, rel=1e-9)
        else:
            xi_d = (l - P.l_dp) / l
            chi = (1 - xi_d) * np.sqrt(2) * np.pi * np.cos(np.pi * xi_d) - 0.5 * np.sqrt(2) * np.sin(np.pi * xi_d)
            v_d = v_static + q1 * (l_dot / l) * chi / np.sqrt(l)
            assert s == pytest.approx(v_static * v_d, rel=1e-9)
    frozen = make_reference("control_1_t", config, follow_car=False)  # the nominal 390 m rope's modes
    q, _ = frozen.estimate(obs)
    assert q[0, 0] == pytest.approx(q1 * np.sqrt(config.rope.l / l), rel=1e-9)


def test_batched_kinematics_are_the_trips() -> None:
    """TripPlant's compiled ``(l, l', l'', l''')`` equal :meth:`CarTrip.state` before, inside (knots included) and
    after each trip."""
    trips = [CarTrip(300.0, 50.0, 5.0), CarTrip(60.0, 380.0, 2.0, v_max=3.0), CarTrip(100.0, 120.0, 0.0)]
    plant = TripModes(P, 2, 0.01, 1, 3)
    for i, trip in enumerate(trips):
        plant.reset(i, np.zeros(2), np.zeros(2), Harmonic(0.1, 0.1), trip)
    times = list(np.linspace(-5.0, 200.0, 301)) + [k for trip in trips for k in trip.knots]
    for T in times:
        plant.t = np.full(3, T) + np.array([0.0, 0.3, 1.1])
        ref = np.stack([trip.state(t) for trip, t in zip(trips, plant.t, strict=True)])
        np.testing.assert_allclose(plant.kinematics(), ref, rtol=1e-12, atol=1e-9)


def test_car_trip_benchmark_quick(tmp_path) -> None:
    """``ropesway car-trip --quick`` runs every policy it names and writes its table."""
    from ropesway_gym.experiments import car_trip as bench

    bench.main(["--quick", "--out", str(tmp_path), "--no-progress"])
    res = json.loads((tmp_path / "car_trip_benchmark.json").read_text())
    assert res["best_constant"] in bench.CONSTANTS
    assert {"zero", "control_1_t (follows l)", "control_2_t (follows l)"} <= set(res["policies"])
    base = res["policies"][f"constant {res['best_constant'] / 1e3:g} kN s/m"]
    assert base["rms_vs_best"][0] == 0.0
    assert "| control_1_t (follows l) |" in (tmp_path / "car_trip_benchmark.md").read_text()
    # --agents-only: the agents' rows again, the references' kept from that json.
    agents = [k for k in res["policies"] if k.endswith("(car trips)")]
    assert agents, "the shipped car-trip agents are benchmarked by default"
    stale = json.loads(json.dumps(res))
    stale["policies"][agents[0]]["rms"] = [-1.0, -1.0, -1.0]
    stale["policies"]["zero"]["rms"] = [-2.0, -2.0, -2.0]  # a reference row: kept as it is
    (tmp_path / "car_trip_benchmark.json").write_text(json.dumps(stale))
    bench.main(["--quick", "--agents-only", "--out", str(tmp_path), "--no-progress"])
    again = json.loads((tmp_path / "car_trip_benchmark.json").read_text())
    assert again["policies"][agents[0]] == res["policies"][agents[0]]
    assert again["policies"]["zero"]["rms"] == [-2.0, -2.0, -2.0] and list(again["policies"]) == list(res["policies"])
    text = (tmp_path / "car_trip_benchmark.md").read_text()
    assert "Generated by `ropesway car-trip --quick --agents-only" in text
    assert "the references' rows by `ropesway car-trip --quick --out" in text
    bench.main(["--report-only", "--out", str(tmp_path)])  # the same report from the json
    assert (tmp_path / "car_trip_benchmark.md").read_text() == text
    (tmp_path / "car_trip_benchmark.json").write_text(json.dumps(again | {"episodes": 5}))
    with pytest.raises(SystemExit):  # a json of other episodes: refused
        bench.main(["--quick", "--agents-only", "--out", str(tmp_path)])


@pytest.mark.parametrize("plant_cls", [TripModes, TripElements])
def test_damper_velocity_is_the_rate_of_the_sway_where_the_damper_rides(plant_cls) -> None:
    """``damper_velocity()`` (the moving modes' ``phi_d' q' + phi_d_t' q``; the elements' damper node) against the
    central difference of the simulated Galerkin sway at the point ``l_dp`` above the moving car, steps of h. The
    difference's error is ``h^2 w''' / 6`` (measured: it falls 4-fold as h halves): 9.8e-7 of the velocity for the
    modes with h = 1 ms, 2.9e-5 for the 60 elements with h = 0.5 ms (their high modes). The moving-mode term is 3%
    of the velocity, so leaving it out fails."""
    trip = CarTrip(300.0, 200.0, t0=0.5)
    h = 5e-4 if plant_cls is TripElements else 1e-3
    kw = {"n_elements": 60} if plant_cls is TripElements else {}
    plant = plant_cls(P, n_modes=3, dt=h, substeps=1, n_envs=1, **kw)
    plant.reset(0, [0.6, -0.2, 0.1], [0.0, 0.0, 0.0], Harmonic(0.0, 0.1, 0.0), trip)
    plant.run(np.zeros((1, round(3.0 / h))))  # 2.5 s into the trip: moving down at ~2 m/s, accelerating
    w_d, v = [], None
    for k in range(3):
        l = float(plant.kinematics()[0, 0])
        w_d.append(float(plant.sway([1.0 - P.l_dp / l])[0, 0]))
        if k == 1:
            v, l_dot = float(plant.damper_velocity()[0]), float(plant.kinematics()[0, 1])
        plant.run(np.zeros((1, 1)))
    assert abs(l_dot) > 1.0
    fd = (w_d[2] - w_d[0]) / (2 * h)
    assert v == pytest.approx(fd, rel=1e-4)
    if plant_cls is TripModes:
        phi_d, phi_d_t = damper_modes(plant.kinematics()[0, 0], l_dot, P.l_dp, 3)
        assert abs(float(np.sum(plant.q * phi_d_t))) > 0.01 * abs(v)
