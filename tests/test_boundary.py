"""Boundary motion as a batched signal of both ends (disturbances.py, plant.py): tabulated records, two-end signals.

Each check is against something computed another way:

* :class:`Tabulated` built from samples of a sum of sines against that sum's exact values and derivatives, within
  the optimal error bounds of cubic-spline interpolation (Hall & Meyer, J. Approx. Theory 16, 1976, for the
  complete spline on a uniform grid, ``||f^(r) - s^(r)|| <= C_r h^(4-r) ||f''''||`` with
  ``C_0 = 5/384, C_1 = 1/24 + sqrt(3)/216, C_2 = 3/8``). The tables use not-a-knot ends (no derivative data in a
  record): their difference to the complete spline is a spline through zeros at the knots, set by the end
  conditions (themselves O(h^4) in value) and decaying by ``2 - sqrt(3) = 0.27`` per knot from each end, so at
  6 knots from an end it is below 4e-4 of its end value and the complete-spline bounds hold there.
* The compiled spline loop against scipy's own ``CubicSpline`` evaluated per sample (round-off).
* A two-end signal with ``f2 = f2_ratio f1`` against the eq. (BC_relation) path: the same linear forcing map,
  ``G6 (c, r c) = G3 c``, so the same trajectory to round-off.
* An independent car motion (``f1 = 0``) against the finite-difference solution of PDE (1) (reference.py) and
  against ``solve_ivp`` of the Galerkin model's own right-hand side (``RopePlant.rhs``, six boundary values).
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from ropesway_gym import RopeSwayEnv, RopeSwayVectorEnv
from ropesway_gym.excitation.scenarios import Episode, Scenario
from ropesway_gym.params import RopeParams
from ropesway_gym.physics.converged import ConvergedRopeModel
from ropesway_gym.physics.disturbances import (
    Disturbance,
    DisturbanceBank,
    Gust,
    Harmonic,
    NoDisturbance,
    Tabulated,
    TwoEnds,
)
from ropesway_gym.physics.model import RopeModel, boundary_mixing
from ropesway_gym.physics.pde import solve_deflection
from ropesway_gym.physics.plant import BatchPlant, PlantModel, RopePlant

Array = NDArray[np.float64]

# A sum of sines near the rope's first frequencies (0.078, 0.16, 0.23 Hz).
A = np.array([0.1, 0.04, 0.02])
NU = np.array([0.078, 0.16, 0.23])
PHI = np.array([0.3, 1.1, 2.0])
W = 2 * np.pi * NU
M4 = float(np.sum(A * W**4))  # ||f''''|| bound of the sum
HALL_MEYER = (5.0 / 384.0, 1.0 / 24.0 + np.sqrt(3.0) / 216.0, 3.0 / 8.0)


def sines(t: Array) -> Array:
    """The sum and its first two derivatives, stacked last."""
    th = W * np.asarray(t)[..., None] + PHI
    return np.stack([(A * np.sin(th)).sum(-1), (A * W * np.cos(th)).sum(-1), -(A * W**2 * np.sin(th)).sum(-1)], -1)


def bank_of(*dists: Disturbance, f2_ratio: float = 0.0) -> DisturbanceBank:
    bank = DisturbanceBank(len(dists), f2_ratio)
    for i, d in enumerate(dists):
        bank.set(i, d)
    return bank


def spline_errors(h: float, t_end: float = 60.0) -> Array:
    """Max errors of value, first and second derivative of the tabulated sum (compiled path), 6 knots inside."""
    t = np.arange(round(t_end / h) + 1) * h
    bank = bank_of(Tabulated(t, sines(t)[:, 0]))
    sub = np.linspace(0.0, h, 7)[:-1] + 0.013 * h  # six points per interval, off the knots too
    t0 = np.array([6 * h])
    n = round((t_end - 12 * h) / h)
    f = bank.grid(t0, n, h, sub)[0]
    tt = t0[0] + (np.arange(n)[:, None] * h + sub).reshape(-1)
    return np.abs(f - sines(tt)).max(axis=0)


def test_tabulated_sum_of_sines_within_spline_error_bound() -> None:
    """Values within ``5/384 h^4 ||f''''||``, derivatives within their bounds; the value error is h^4-scale.

    Measured (h = 0.5 s, ||f''''|| <= 0.134 m/s^4): errors / bounds 0.21, 0.17, 0.19 for value, f', f'' (the
    interior error of a uniform cubic spline is ~h^4 f''''/384 at mid-intervals, a fifth of the bound); halving h
    divides the value error by 17.4 (16 asymptotically), f' by 8.6, f'' by 3.9."""
    h = 0.5
    e = spline_errors(h)
    bounds = np.array([c * h ** (4 - r) * M4 for r, c in enumerate(HALL_MEYER)])
    assert np.all(e <= bounds), f"errors {e} exceed the Hall-Meyer bounds {bounds}"
    assert np.all(e >= 0.05 * bounds), f"errors {e} suspiciously far below the bounds {bounds}: not a spline?"
    ratio = e / spline_errors(h / 2)
    assert 13.0 < ratio[0] < 19.0, f"value error ratio {ratio[0]:.3g} for h -> h/2, expected 16 (h^4)"
    assert ratio[1] > 7.0 and 3.3 < ratio[2] < 4.8, f"derivative error ratios {ratio[1:]}, expected >= 8 and 4"


def test_tabulated_equals_scipy_cubic_spline_per_sample() -> None:
    """The compiled loop (batch grid, the batch's pointwise call, ``d(t)``) against scipy's ``CubicSpline`` of the
    same samples evaluated per sample, to round-off: 1e-13 of each derivative's peak (scipy sums the powers of
    ``t - x_m``, the loop runs Horner's scheme: a few ulp of the cubic's terms; measured 1.4e-15). Zero outside
    the table, at and between the knots, two ends and BC_relation."""
    rng = np.random.default_rng(0)
    t = 3.0 + 0.2 * np.arange(101)  # [3, 23] s
    f1 = np.cumsum(rng.normal(0.0, 0.01, t.size))  # a rough record: large derivatives
    f2 = np.sin(t) * 0.05
    d1, d2 = Tabulated(t, f1), Tabulated(t, f1, f2)
    r = 0.3
    bank = bank_of(d1, d2, Harmonic(0.1, 0.08), f2_ratio=r)
    assert bank.n_channels == 6
    sub = np.array([0.0, 0.037, 0.1])  # 0.0: the knots themselves
    t0 = np.array([1.0, 2.5, 0.0])
    n = 130  # 1 .. 27 s: before, across and after the table
    f = bank.grid(t0, n, 0.2, sub)
    # the loop's times, rounded as it rounds them: (t0 + k dt) + sub
    times = ((t0[:, None, None] + np.arange(n)[None, :, None] * 0.2) + sub).reshape(t0.size, -1)
    for i, ends in enumerate([(f1, r * f1), (f1, f2)]):
        ti = times[i]
        inside = (ti >= t[0]) & (ti <= t[-1])
        expected = np.zeros((ti.size, 6))
        for e, y in enumerate(ends):
            cs = CubicSpline(t, y)
            for nu in range(3):
                expected[inside, 3 * e + nu] = cs(ti[inside], nu)
        scale = np.abs(expected).max(axis=0)
        pointwise = np.array([bank.disturbances[i].boundary(float(x), r) for x in ti])
        for got in (f[i], bank(times)[i], pointwise):
            worst = (np.abs(got - expected) / scale).max()
            assert worst < 1e-13, f"env {i}: {worst:.3g} of the peak off scipy's CubicSpline"
        assert np.all(f[i][~inside] == 0.0), "outside the table the motion is held at zero"
    np.testing.assert_allclose(f[2][:, :3], sines_of(Harmonic(0.1, 0.08), times[2]), rtol=1e-11, atol=1e-14)
    np.testing.assert_allclose(f[2][:, 3:], r * f[2][:, :3], rtol=1e-15, atol=0.0)


def sines_of(d: Disturbance, t: Array) -> Array:
    return np.array([d(float(x)) for x in t])


def trajectory(model: PlantModel, dists: list[Disturbance], U: Array, dt: float = 0.05, steps: int = 400) -> Array:
    """``q`` of a batch of ropes from rest, one disturbance each, dampers ``U`` (n_envs,) held: (steps, n, n_q)."""
    plant = BatchPlant(model, dt, 1, len(dists))
    n_q = plant.from_q.shape[0]
    for i, d in enumerate(dists):
        plant.reset(i, np.zeros(n_q), np.zeros(n_q), d)
    out = []
    for _ in range(steps // 10):
        plant.run(np.repeat(U[:, None], 10, axis=1))
        out.append(plant.q)
    return np.array(out)


@pytest.mark.parametrize("plant", ["paper", "converged"])
def test_two_end_signal_with_bc_relation_equals_f1_path(plant: str) -> None:
    """``TwoEnds(g, r g)`` and ``Tabulated(t, f1, r f1)`` give the eq. (BC_relation) path's trajectory, and a
    3-channel rope in a 6-channel batch its own: the forcing is the same linear map, so round-off only.

    Measured: max |dq| / max |q| 3.0e-15 (paper, 10 modes), 3.7e-15 (converged, 80 elements), in the mixed batch
    3.5e-15 and 3.6e-15; tolerance 1e-12."""
    params = RopeParams()
    model: PlantModel = RopeModel(params, 10) if plant == "paper" else ConvergedRopeModel(params, 80, 4)
    r = params.f2_ratio
    gust = Gust(A, NU, PHI, start=1.0, duration=15.0)
    car = Gust(r * A, NU, PHI, start=1.0, duration=15.0)
    t = np.arange(0.0, 25.0, 0.1)
    rec = sines(t)[:, 0] * np.sin(np.pi * t / 25.0) ** 4
    U = np.array([3e3, 3e3, 8e3, 8e3])
    ref = trajectory(model, [gust, Tabulated(t, rec)], U[:2])  # 3 channels: today's path
    assert BatchPlant(model, 0.05, 1, 1).disturbances.n_channels == 3
    two = trajectory(model, [TwoEnds(gust, car), Tabulated(t, rec, r * rec)], U[:2])
    mixed = trajectory(model, [gust, Tabulated(t, rec), TwoEnds(NoDisturbance(), Harmonic(0.01, 0.1)), gust], U)
    scale = np.abs(ref).max()
    assert scale > 1e-3
    np.testing.assert_allclose(two, ref, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(mixed[:, :2], ref, rtol=0, atol=1e-12 * scale)


# The case of test_pde_reference.py "absolute" (l_dp = 39 m so the damper is well resolved, U near its optimum),
# with the car moving alone: the FD solver takes f2 = f2_over_f1 f1, so the car-only response is the difference of
# its solutions for f2_over_f1 = 1 and 0 (PDE (1) is linear), in deflections w_1 - w_0 = u_car - xi f2.
L_DP, U_PDE, DT = 39.0, 300.0, 0.25
T = np.arange(161) * DT
GUST = Gust(amplitudes=np.array([0.2]), frequencies=np.array([0.078]), phases=np.array([0.0]), start=0.0, duration=80.0)


def deflection(model: RopeModel, d: Disturbance, y: Array) -> Array:
    plant = RopePlant(model, DT)
    plant.reset(np.zeros(model.n_modes), np.zeros(model.n_modes), d)
    out = [model.sway(plant.q, y)]
    for _ in T[1:]:
        plant.step(U_PDE)
        out.append(model.sway(plant.q, y))
    return np.array(out)


def test_independent_car_motion_matches_pde() -> None:
    """``f1 = 0``, ``f2`` a gust at the first frequency (0.2 m): the Galerkin plant (Richardson 2 w_40 - w_20, as
    test_pde_reference.py) against the FD difference of PDE (1) at l/4, l/2, 3l/4 over 40 s.

    Measured: peak |w| 0.25 m; |w_G - w_FD| 4.6e-3 / 2.3e-3 / 1.2e-3 m at N = 20 / 40 / 80 (first order in 1/N:
    the damper's kink), Richardson 2 w_40 - w_20 1.4e-4 m (2 w_80 - w_40 vs FD(320): 2.6e-5 m); the FD difference
    of 160 cells is 1.5e-5 m from that of 320. Tolerance 3e-4 m, ~2x the Richardson residual (test_pde_reference's
    is 4e-4 m for the machine room's gust), 800x below the peak."""
    params = RopeParams(l_dp=L_DP, H=780.0)
    y = np.array([0.25, 0.5, 0.75]) * params.l
    fd = [
        solve_deflection(RopeParams(l_dp=L_DP, f2_over_f1=k), U_PDE, GUST, T, 160, y, rtol=1e-8, atol=1e-10)
        for k in (1.0, 0.0)
    ]
    ref = fd[0] - fd[1]
    car = TwoEnds(NoDisturbance(), GUST)
    w20, w40 = (deflection(RopeModel(params, n), car, y) for n in (20, 40))
    w = 2 * w40 - w20
    peak = np.abs(ref).max()
    assert peak > 0.05
    e = np.abs(w - ref).max()
    assert e < 3e-4, f"|w_Galerkin - w_FD| = {e:.3g} m for the car's motion alone"
    assert 1.6 < np.abs(w20 - ref).max() / np.abs(w40 - ref).max() < 2.4, "first order in 1/N"


def test_independent_car_motion_matches_galerkin_ode() -> None:
    """``f1 = 0``, ``f2`` harmonic at the second frequency: the plant (compiled bank, 6-channel integrator) against
    ``solve_ivp`` (DOP853, rtol 1e-11) of ``RopePlant.rhs`` (``A(U) x + b(t, U)`` from the model's six boundary
    values). Measured (peak 0.93 m): 4.8e-7 of the peak at h = 0.05 s, 3.0e-8 at 0.025 s, 1.9e-9 at 0.0125 s: the
    Gauss-Legendre step's fourth order, converging to the ODE's solution (a forcing error would show as a floor).
    Tolerance 1e-6, and a ratio 12-20 for h -> h/2."""
    params = RopeParams()
    model = RopeModel(params, 6)
    car = TwoEnds(NoDisturbance(), Harmonic(0.02, float(model.natural_frequencies[1]), 0.4))
    U = 5e3
    errors = []
    for substeps in (1, 2):
        plant = RopePlant(model, 0.05, substeps)
        plant.reset(np.zeros(6), np.zeros(6), car)
        xs = [plant.x]
        for _ in range(400):
            plant.step(U)
            xs.append(plant.x)
        t = np.arange(401) * 0.05
        sol = solve_ivp(plant.rhs, (0, t[-1]), np.zeros(12), "DOP853", t, args=(U,), rtol=1e-12, atol=1e-15)
        ref = sol.y.T[:, :6]
        errors.append(np.abs(np.array(xs)[:, :6] - ref).max() / np.abs(ref).max())
    assert errors[0] < 1e-6, f"plant vs solve_ivp: {errors[0]:.3g} of the peak"
    assert 12.0 < errors[0] / errors[1] < 20.0, f"error ratio {errors[0] / errors[1]:.3g} for h -> h/2, expected 16"


def test_mixed_scenario_vector_env_matches_single_envs() -> None:
    """A scenario drawing either a harmonic (3 channels) or a two-end record (6): the vector env batches them on 6
    channels, each single env on its own; same transitions to round-off (the 3-channel ropes' forcing computed
    as ``G6 (c, r c)`` instead of ``G3 c``). Measured: rewards 3.3e-15 relative, observations (float32) equal.
    Tolerances: rewards 1e-12, observations 1e-6 (float32 rounding of values that differ by round-off)."""
    t = np.arange(0.0, 30.0, 0.05)

    def draw(model: RopeModel, rng: np.random.Generator) -> Episode:
        q0 = rng.normal(0.0, 0.5, model.n_modes)
        if rng.uniform() < 0.5:
            return Episode(q0, np.zeros(model.n_modes), Harmonic(0.1, float(model.natural_frequencies[0])))
        rec = 0.05 * np.sin(2 * np.pi * 0.08 * t) * np.sin(np.pi * t / 30.0) ** 2
        return Episode(q0, np.zeros(model.n_modes), Tabulated(t, rec, -rec))

    mixed = Scenario("mixed", 0.0315, draw, "harmonic or a two-end record")
    n = 4
    vec = RopeSwayVectorEnv(n, max_episode_steps=40, scenario=mixed)
    singles = [RopeSwayEnv(scenario=mixed) for _ in range(n)]
    obs, _ = vec.reset(seed=0)  # seeds 0..3 draw harmonic, harmonic, record, record
    for i, env in enumerate(singles):
        o, _ = env.reset(seed=i)
        np.testing.assert_allclose(obs[i], o, rtol=1e-6)
    kinds = {env.unwrapped.core.plant.disturbances.n_channels for env in singles}
    assert kinds == {3, 6} and vec.core.plant.disturbances.n_channels == 6
    rng = np.random.default_rng(0)
    for _ in range(30):
        a = rng.uniform(-1, 1, (n, 1)).astype(np.float32)
        obs, reward, *_ = vec.step(a)
        for i, env in enumerate(singles):
            o, r, *_ = env.step(a[i])
            np.testing.assert_allclose(obs[i], o, rtol=1e-6, atol=1e-9)
            np.testing.assert_allclose(reward[i], r, rtol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"t": [0.0, 1.0, 2.5, 3.0], "f1": np.zeros(4)}, "t"),  # not uniform
        ({"t": [3.0, 2.0, 1.0, 0.0], "f1": np.zeros(4)}, "t"),  # decreasing
        ({"t": [0.0, 0.0, 0.0, 0.0], "f1": np.zeros(4)}, "t"),
        ({"t": [0.0, 1.0, np.nan, 3.0], "f1": np.zeros(4)}, "t"),
        ({"t": [0.0, 1.0, 2.0], "f1": np.zeros(3)}, "t"),  # too short for a cubic
        ({"t": np.zeros((2, 4)), "f1": np.zeros(4)}, "t"),
        ({"t": np.arange(5.0), "f1": np.zeros(4)}, "f1"),  # lengths
        ({"t": np.arange(5.0), "f1": [0, 1, np.inf, 0, 0]}, "f1"),
        ({"t": np.arange(5.0), "f1": ["a"] * 5}, "f1"),
        ({"t": np.arange(5.0), "f1": np.zeros(5), "f2": np.zeros(6)}, "f2"),
        ({"t": np.arange(5.0), "f1": np.zeros(5), "f2": [0, 0, np.nan, 0, 0]}, "f2"),
    ],
)
def test_tabulated_bad_inputs_name_the_parameter(kwargs: dict[str, object], name: str) -> None:
    with pytest.raises(ValueError, match=rf"(?s)^{name}=.* is not allowed: {name} must "):
        Tabulated(**kwargs)  # type: ignore[arg-type]


def test_other_bad_inputs_name_the_parameter() -> None:
    with pytest.raises(ValueError, match=r"^car=.* is not allowed: car must be a Disturbance of the machine room"):
        TwoEnds(NoDisturbance(), TwoEnds(NoDisturbance(), NoDisturbance()))
    with pytest.raises(ValueError, match=r"^machine_room=.* is not allowed: machine_room must be a Disturbance"):
        TwoEnds(0.1, NoDisturbance())  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^channels=4 is not allowed: channels must be 3 or 6"):
        boundary_mixing(4, 0.1)


def test_mixing_matrix_and_custom_two_end_disturbance() -> None:
    """``E`` maps the channels to the six boundary values; a custom two-end ``__call__`` (per-sample Python path)
    gives the same batch values as the compiled two-end form of the same motion."""
    E = boundary_mixing(3, 0.25)
    assert E.shape == (6, 3) and np.array_equal(E @ [1.0, 2.0, 3.0], [1.0, 2.0, 3.0, 0.25, 0.5, 0.75])
    assert np.array_equal(boundary_mixing(6, 0.25), np.eye(6))
    h = Harmonic(0.02, 0.1, 0.3)

    class CarOnly(Disturbance):
        @property
        def channels(self) -> int:
            return 6

        def __call__(self, t: float) -> tuple[float, ...]:
            return (0.0, 0.0, 0.0, *h(t))

    bank = bank_of(CarOnly(), TwoEnds(NoDisturbance(), h), Harmonic(0.1, 0.08), f2_ratio=0.5)
    f = bank.grid(np.array([0.0, 0.0, 1.0]), 20, 0.1, np.array([0.02, 0.07]))
    np.testing.assert_allclose(f[0], f[1], rtol=1e-12, atol=1e-15)
    assert np.array_equal(f[2][:, 3:], 0.5 * f[2][:, :3])


def test_bank_stores_shared_tables_once_and_frees_replaced_ones() -> None:
    """Resets with new records (as a scenario drawing a new Tabulated per episode) keep the bank's spline storage
    bounded (freed tables compacted away), a table shared by environments is stored once, and the values equal
    those of a bank made afresh with the final disturbances (bit for bit: the same loop on the same numbers)."""
    rng = np.random.default_rng(1)
    t = np.arange(400) * 0.1
    shared = Tabulated(t, np.sin(t))
    bank = DisturbanceBank(4, 0.2)
    for i in range(4):
        bank.set(i, shared)
    assert bank._pool.c_used == 399
    dists: list[Disturbance] = [shared] * 4
    for _ in range(300):
        i = int(rng.integers(4))
        dists[i] = Tabulated(t, rng.normal(size=t.size), rng.normal(size=t.size)) if i % 2 else Harmonic(0.1, 0.08)
        bank.set(i, dists[i])
        bank.grid(np.zeros(4), 1, 0.1, np.zeros(1))
    assert bank._pool.c_used <= 2 * bank._pool.live + 4096 + 2 * 399
    args = (np.array([0.3, 1.0, 2.0, 3.5]), 50, 0.1, np.array([0.02, 0.07]))
    assert np.array_equal(bank.grid(*args), bank_of(*dists, f2_ratio=0.2).grid(*args))
