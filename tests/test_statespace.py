"""The LTI form of the plant (statespace.py), each part against something computed independently of it.

* free response: the plant's Gauss-Legendre steps are, for a linear system, the (2,2) Padé approximant
  ``R(hA)`` of ``expm(hA)``; the exact zero-order hold differs from them by a bound derived from that;
* eigenvalues: the Galerkin model's own first-order form ``RopeModel.A(U)`` (q coordinates), and the converged
  model's secular-equation eigenvalues ``ConvergedRopeModel.eigenvalue(c)`` (Newton, O(N));
* the damper-force input: the model at ``U0`` with the feedback ``u_d = -dU v_d`` is the model at ``U0 + dU``;
* the disturbance input: the plant (exact ``f(t)``) against the model (``f`` held), errors predicted by the hold;
* outputs: ``SwaySensors``, ``BatchPlant.q`` and the env's ``info``;
* truncation, the StateSpace helpers on closed forms, and the argument checks.

Measured (this file's cases): the plant within 1e-13 (relative) of the Padé steps, the exact hold within 0.2-0.65
of the bound derived from them; poles within 0.13 eps ||A||; the held-f error (4 cm on 1.7 m at h = 0.1 s) is the
half-sample delay to 1.6% of it, the midpoint-held one (1.7e-4 m) its h^2/24 term to 0.7%, and halving h divides
them by 2.00 and 4.00.
"""

from __future__ import annotations

from dataclasses import replace
from functools import cache

import gymnasium as gym
import numpy as np
import pytest

import ropesway_gym  # noqa: F401  (registers RopeSway-v0)
from ropesway_gym.devices.sensors import SwaySensors
from ropesway_gym.params import RopeParams
from ropesway_gym.physics.converged import ConvergedRopeModel
from ropesway_gym.physics.disturbances import Harmonic, NoDisturbance
from ropesway_gym.physics.model import BoundaryMotion, RopeModel
from ropesway_gym.physics.plant import BatchPlant
from ropesway_gym.physics.statespace import StateSpace, modal_form, plant_statespace

EPS = np.finfo(float).eps
DT = 0.01  # the env's sample
FRAME_SKIP = 10  # the env's decision: 0.1 s
U_OPT = 8.8e3  # about the best passive damper 1 m above the car (physics notes, section 4), N s/m
ELEMENTS = 40  # converged plant: 40 modes, up to 4.4 Hz; enough to have a stiff damper mode, and fast
POSITIONS = ("sway_0", "sway_1", "sway_2", "sway_mid")
AMP, FREQ, T_END, H = 0.2, 0.08, 60.0, DT * FRAME_SKIP  # the paper's test 2; compared every decision


@cache
def model(kind: str, c_p: float = 0.0) -> RopeModel | ConvergedRopeModel:
    p = RopeParams(c_p=c_p)
    if kind == "converged":
        return ConvergedRopeModel(p, ELEMENTS)
    return RopeModel(p, int(kind.removeprefix("paper")))


KINDS = ["paper2", "paper10", "converged"]


def q0_state(m: RopeModel | ConvergedRopeModel) -> tuple[np.ndarray, np.ndarray]:
    """The paper's test 1 start (q_1 = 20, q_dot_1 = 5) in the coordinates BatchPlant.reset takes."""
    n_q = modal_form(m).from_q.shape[0]
    q, q_dot = np.zeros(n_q), np.zeros(n_q)
    q[0], q_dot[0] = 20.0, 5.0
    return q, q_dot


def gl2_stability(z: np.ndarray) -> np.ndarray:
    """Stability function of the 2-stage Gauss-Legendre method: the (2,2) Padé approximant of exp(z)
    (Hairer & Wanner II, Thm. IV.3.10): one step of it on x' = A x is x <- R(hA) x."""
    return (1 + z / 2 + z * z / 12) / (1 - z / 2 + z * z / 12)


def test_modal_form_is_what_the_plant_integrates() -> None:
    """modal_form gives the integrator's lam, beta, G0, G1 and the q maps, so the states are interchangeable."""
    for kind in KINDS:
        m = model(kind, 0.0315)
        mf, bp = modal_form(m), BatchPlant(m, DT)
        gl = bp.integrator
        for mine, plants in ((mf.lam, gl.lam), (mf.beta, gl.beta), (mf.G0, gl.G0 * gl.m), (mf.G1, gl.G1 * gl.m)):
            np.testing.assert_allclose(mine, plants, rtol=1e-13, atol=1e-13 * np.abs(plants).max())
        np.testing.assert_array_equal(mf.from_q, bp.from_q)
        np.testing.assert_array_equal(mf.to_q, bp.to_q)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("U0", [0.0, U_OPT])
@pytest.mark.parametrize("frame_skip", [1, FRAME_SKIP])
def test_free_response_matches_the_plant_within_the_gauss_legendre_error(kind: str, U0: float, frame_skip: int) -> None:
    """k = 1000 samples (10 s) from the paper's test-1 start, damper held at U0, no disturbance; the discrete
    model at the sample (frame_skip 1) or the decision period (10 samples).

    The plant's step on a linear system is exactly x <- R(hA) x (gl2_stability), so (1) the plant equals
    R(hA)^k x0 up to round-off: each step is a few linear solves, a few ulp; k steps, 16 k eps relative (measured
    <= 1e-13); this checks A against the plant's own integrator. (2) With A = W diag(s) W^-1 and c = W^-1 x0,
    expm(k h A) x0 - R(hA)^k x0 = sum_i c_i w_i (a_i^k - b_i^k), a = exp(h s), b = R(h s), both of modulus <= 1
    (A-stable), so |a^k - b^k| <= min(k |a - b|, |a|^k + |b|^k): for the oscillating modes k |a - b| ~ k |hs|^5/720
    (the order-4 local error), for the damper's stiff mode (s = -1.3e3 1/s) the decay of both.
    """
    m = model(kind)
    ss = plant_statespace(m, U0)
    period = DT * frame_skip
    sd = ss.to_discrete(period)
    k = 1000
    bp = BatchPlant(m, DT)
    bp.reset(0, *q0_state(m), NoDisturbance())
    x0 = bp.z[0].reshape(-1)
    bp.run(np.full((1, k), U0))
    plant = bp.z[0].reshape(-1)

    hA = DT * ss.A
    eye = np.eye(ss.n_states)
    R = np.linalg.solve(eye - hA / 2 + hA @ hA / 12, eye + hA / 2 + hA @ hA / 12)
    pade = np.linalg.matrix_power(R, k) @ x0
    roundoff = 16 * k * EPS * np.linalg.norm(x0)
    assert np.linalg.norm(plant - pade) <= roundoff

    exact = np.linalg.matrix_power(sd.A, k // frame_skip) @ x0
    s, W = np.linalg.eig(ss.A)
    c = np.linalg.solve(W, x0)
    a, b = np.exp(DT * s), gl2_stability(DT * s)
    factor = np.minimum(k * np.abs(a - b), np.abs(a) ** k + np.abs(b) ** k)
    bound = float(np.sum(np.abs(c) * np.linalg.norm(W, axis=0) * factor))
    err = np.linalg.norm(exact - plant)
    assert err <= bound + 2 * roundoff, (err, bound)


@pytest.mark.parametrize("U0", [0.0, U_OPT])
def test_paper_model_is_its_first_order_form_in_q(U0: float) -> None:
    """With q = V eta, the modal A, B of the Galerkin model are model.A(U0) and model.b (q coordinates, no
    eigen-decomposition): A's damper term, B's forcing with its U0 G1 part, and u_d entering as phi(y_d) / rho."""
    for kind in ("paper2", "paper10"):
        m = model(kind, 0.0315)
        assert isinstance(m, RopeModel)
        mf, ss = modal_form(m), plant_statespace(m, U0)
        n = m.n_modes
        T = np.kron(np.eye(2), mf.own_map)  # (q, q_dot) = T (eta, eta_dot), T orthogonal
        Aq = m.A(U0)
        np.testing.assert_allclose(T @ ss.A @ T.T, Aq, rtol=0, atol=1e-13 * np.abs(Aq).max())
        bf = np.stack([m.b(BoundaryMotion.from_f1(m.params, *e), U0) for e in np.eye(3)], axis=1)
        np.testing.assert_allclose(T @ ss.B[:, 1:], bf, rtol=0, atol=1e-13 * np.abs(bf).max())
        np.testing.assert_allclose(T @ ss.B[:, 0], np.r_[np.zeros(n), m.phi_d / m.params.rho], rtol=1e-13)


def nearest(points: np.ndarray, s: complex) -> float:
    return float(np.min(np.abs(points - s)))


@pytest.mark.parametrize("c_p", [0.0, 0.0315])
@pytest.mark.parametrize(("U0", "dU"), [(0.0, U_OPT), (U_OPT, 4e4), (U_OPT, 1e6), (U_OPT, -U_OPT)])
def test_damper_force_feedback_is_the_model_at_more_damping(c_p: float, U0: float, dU: float) -> None:
    """u_d is the damper force beyond U0's: the model at U0 with u_d = -dU v_d has the poles of the damping
    U0 + dU, and with u_d = -dU v_s (the stroke velocity, with its feedthrough from f1') is that model whole.

    Poles by the QR algorithm are backward stable, within a few eps ||A|| of the exact ones for these
    well-conditioned eigenvalues (measured <= 0.13 eps ||A||): tolerance 10 eps ||A||. References: eig of
    RopeModel.A(U) (q coordinates) for the Galerkin model; ConvergedRopeModel.eigenvalue (modes 1-6) for the
    converged one, also at U0 itself (the open loop's A)."""
    for kind in ("paper2", "paper10", "converged"):
        m = model(kind, c_p)
        ss = plant_statespace(m, U0)
        cl = ss.feedback(-dU, "u_d", "damper_velocity")
        tol = 10 * EPS * max(np.linalg.norm(ss.A, 2), np.linalg.norm(cl.A, 2))
        if isinstance(m, RopeModel):
            refs = [(ss, np.linalg.eigvals(m.A(U0))), (cl, np.linalg.eigvals(m.A(U0 + dU)))]
            for sys, ref in refs:
                poles = sys.poles()
                assert max(nearest(poles, s) for s in ref) <= tol
                assert max(nearest(ref, s) for s in poles) <= tol
        else:
            for sys, U in ((ss, U0), (cl, U0 + dU)):
                poles = sys.poles()
                assert max(nearest(poles, m.eigenvalue(U, j)) for j in range(1, 7)) <= tol
        whole = ss.feedback(-dU, "u_d", "damper_stroke_velocity")
        target = plant_statespace(m, U0 + dU)
        for name in "ABCD":
            want = getattr(target, name)
            np.testing.assert_allclose(getattr(whole, name), want, rtol=0, atol=1e-13 * max(1, np.abs(want).max()))


def damper_line_velocity(p: RopeParams) -> np.ndarray:
    """ubar_t(y_d) per unit (f1, f1', f1''), from eq. (6) and (BC_relation) directly: (1 - xi_d) f1' + xi_d f2'
    with f2 = r f1, minus f2' for a damper on the car."""
    r, xi = p.f2_ratio, p.xi_d
    v = (1 - xi) + xi * r - (r if p.damper_velocity == "relative" else 0.0)
    return np.array([0.0, v, 0.0])


@pytest.mark.parametrize("damper_velocity", ["absolute", "relative"])
def test_stroke_velocity_feedthrough_is_the_line_velocity_at_the_damper(damper_velocity: str) -> None:
    for kind in ("paper2", "converged"):
        base = model(kind, 0.0315)
        p = replace(base.params, damper_velocity=damper_velocity)
        m = ConvergedRopeModel(p, ELEMENTS) if kind == "converged" else RopeModel(p, 2)
        ss = plant_statespace(m)
        row = ss.D[ss.output_index("damper_stroke_velocity")[0], 1:]
        np.testing.assert_allclose(row, damper_line_velocity(p), rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(ss.D[:, 0], 0.0)  # no output feeds through from u_d


def half_sample_delay_case(kind: str, U0: float) -> dict[str, np.ndarray]:
    """Plant with a Harmonic disturbance (exact f(t)), its sway outputs every 0.1 s over 60 s from rest, their
    velocities (the plant's eta_dot through the same rows) and accelerations (central differences of those)."""
    m = model(kind, 0.0315)
    ss = plant_statespace(m, U0)
    Cp = ss.C[ss.output_index(POSITIONS)]
    n = ss.n_states // 2
    bp = BatchPlant(m, DT)
    n_q = bp.from_q.shape[0]
    bp.reset(0, np.zeros(n_q), np.zeros(n_q), Harmonic(AMP, FREQ))
    y, yd = [], []
    for _ in range(round(T_END / H)):
        bp.run(np.full((1, FRAME_SKIP), U0))
        z = bp.z[0].reshape(-1)
        y.append(Cp @ z)
        yd.append(Cp[:, :n] @ z[n:])
    Y, Yd = np.array(y), np.array(yd)
    return {"y": Y, "yd": Yd, "ydd": (Yd[2:] - Yd[:-2]) / (2 * H), "Cp": Cp}


@pytest.mark.parametrize("kind", ["paper2", "converged"])
@pytest.mark.parametrize("U0", [0.0, U_OPT])
def test_disturbance_input_against_the_plant_with_a_harmonic(kind: str, U0: float) -> None:
    """The discrete model (period h = 0.1 s and 0.05 s) driven by f = (f1, f1', f1'') of Harmonic(0.2 m, 0.08 Hz)
    held over each period, against BatchPlant with that Harmonic (exact f(t), GL2 error ~1e-10, negligible);
    compared: the sway outputs (3 sensors, mid-rope) every 0.1 s over 60 s from rest (they grow to 1.7 m).

    The hold's error, for position outputs (C B = 0), to leading order (Euler-Maclaurin on the convolution):

    * f(t_k) held (what a controller has): e = y_model - y = -(h/2) (y' - C e^{At} B f(0)) + O(h^2): half a period
      of delay (the e^{At} B f(0) term: the held f misses the start's jump of f1'). The remainder is about
      (h^2/6) y'', i.e. (h omega / 3) relative to (h/2) y' with omega = 2 pi 0.08: tolerance twice that, 3.4%.
    * f(t_k + h/2) held: e = (h^2/24) (y'' - C e^{At} (A B f(0) - B f'(0))) + O(h^3), y'' by central differences
      of the plant's y' every 0.1 s. The remainder: O(h^3) (relative ~h omega) plus the differences' error,
      (0.1^2 / 6) omega^2 = 4e-4 relative for the first mode, more for the higher modes the converged model's
      damper moves (measured 4e-4 to 7e-3 at both h): tolerance 3%.
    * halving h halves the first error and quarters the second: ratios within 5% of 2 and 4.
    """
    ref = half_sample_delay_case(kind, U0)
    m = model(kind, 0.0315)
    ss = plant_statespace(m, U0)
    Cp, Y, Yd, Ydd = ref["Cp"], ref["y"], ref["yd"], ref["ydd"]
    w = 2 * np.pi * FREQ
    f0, f0_dot = np.array([0.0, AMP * w, 0.0]), np.array([AMP * w, 0.0, -AMP * w**3])  # f(0), f'(0) of the sine
    Bf = ss.B[:, 1:]
    n_rec = Y.shape[0]
    # C e^{A t} v at the compared times t = H, 2H, ... (the start-up transients above)
    Ad = ss.to_discrete(H).A
    tr1, tr2 = [], []
    v1, v2 = Bf @ f0, ss.A @ Bf @ f0 - Bf @ f0_dot
    for _ in range(n_rec):
        v1, v2 = Ad @ v1, Ad @ v2
        tr1.append(Cp @ v1)
        tr2.append(Cp @ v2)
    T1, T2 = np.array(tr1), np.array(tr2)
    dist = Harmonic(AMP, FREQ)
    worst: dict[tuple[str, float], float] = {}
    for h in (H, H / 2):
        sd = ss.to_discrete(h)
        K, every = round(T_END / h), round(H / h)
        t = np.arange(K) * h
        for hold, offset in (("start", 0.0), ("middle", 0.5)):
            f = np.array([dist(tk + offset * h) for tk in t])
            x, _ = sd.simulate(np.zeros(ss.n_states), np.hstack([np.zeros((K, 1)), f]))
            e = x[every::every] @ Cp.T - Y
            worst[hold, h] = float(np.abs(e).max())
            if hold == "start":
                scale = h / 2 * np.abs(Yd).max()
                resid = np.abs(e + h / 2 * (Yd - T1)).max()
                assert resid <= 2 * (h * w / 3) * scale, (resid / scale, 2 * h * w / 3)
            else:
                scale = h * h / 24 * np.abs(Ydd).max()
                resid = np.abs(e[1:-1] - h * h / 24 * (Ydd - T2[1:-1])).max()
                assert resid <= 0.03 * scale, resid / scale
    assert worst["start", H] / worst["start", H / 2] == pytest.approx(2.0, rel=0.05)
    assert worst["middle", H] / worst["middle", H / 2] == pytest.approx(4.0, rel=0.05)


@pytest.mark.parametrize("kind", ["paper2", "paper10", "converged"])
def test_sensor_and_q_outputs_match_the_plant_readings(kind: str) -> None:
    """On the plant's state after 3 s of free vibration: the sway rows give SwaySensors' readings (no noise) of the
    coordinates its Phi acts on (q for the Galerkin model, eta for the converged), and the q rows BatchPlant.q."""
    m = model(kind)
    y_s = (50.0, 195.0, 300.0, 389.5)
    ss = plant_statespace(m, U_OPT, sensor_y=y_s, q_outputs=True)
    bp = BatchPlant(m, DT)
    bp.reset(0, *q0_state(m), NoDisturbance())
    bp.run(np.full((1, 300), U_OPT))
    x = bp.z[0].reshape(-1)
    y = ss.output(x)
    sensors = SwaySensors(m, y_s, noise="none")
    coords = bp.q if isinstance(m, RopeModel) else bp.z[:, 0]
    readings = sensors.measure_batch(coords, np.zeros((1, len(y_s))))[0]
    names = [f"sway_{i}" for i in range(len(y_s))]
    np.testing.assert_allclose(y[ss.output_index(names)], readings, rtol=1e-12, atol=1e-12)
    n_q = bp.q.shape[1]
    q_names = [f"q_{j}" for j in range(1, n_q + 1)]
    qd_names = [f"q_dot_{j}" for j in range(1, n_q + 1)]
    np.testing.assert_allclose(y[ss.output_index(q_names)], bp.q[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(y[ss.output_index(qd_names)], bp.q_dot[0], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("plant", ["paper", "converged"])
def test_mid_sway_and_damper_velocity_are_the_envs_info(plant: str) -> None:
    """The env's info["sway_mid"] and info["damper_velocity"] (envs/rope_sway.py) from its plant's state, after
    a few decisions of free vibration with some damping."""
    kwargs = {"n_elements": ELEMENTS} if plant == "converged" else {}
    env = gym.make("RopeSway-v0", scenario="free_vibration", plant=plant, **kwargs)
    raw = env.unwrapped
    ss = plant_statespace(raw.plant_model, sensor_y=raw.sensor_y)
    _, info = env.reset(seed=0)
    for a in (-0.5, 0.0, 0.5):
        _, _, _, _, info = env.step(np.array([a], dtype=np.float32))
    x = raw.plant.z.reshape(-1)
    y = ss.output(x)
    for name in ("sway_mid", "damper_velocity"):
        assert y[ss.output_index(name)[0]] == pytest.approx(info[name], rel=1e-12, abs=1e-14)
    env.close()


@pytest.mark.parametrize("kind", ["paper10", "converged"])
def test_truncation_is_the_first_modes_block(kind: str) -> None:
    m = model(kind, 0.0315)
    full = plant_statespace(m, U_OPT, q_outputs=True)
    N = full.n_states // 2
    for r in (1, 3, N):
        red = plant_statespace(m, U_OPT, n_retained=r, q_outputs=True)
        keep = np.r_[np.arange(r), N + np.arange(r)]
        np.testing.assert_array_equal(red.A, full.A[np.ix_(keep, keep)])
        np.testing.assert_array_equal(red.B, full.B[keep])
        np.testing.assert_array_equal(red.C, full.C[:, keep])
        np.testing.assert_array_equal(red.D, full.D)
        assert red.state_names == tuple(full.state_names[i] for i in keep)
        assert red.output_names == full.output_names and red.input_names == full.input_names
        sampled = plant_statespace(m, U_OPT, n_retained=r, q_outputs=True, dt=H)
        np.testing.assert_array_equal(sampled.A, red.to_discrete(H).A)
        assert sampled.dt == H


def test_state_space_helpers_on_closed_forms() -> None:
    """Scalar x' = -a x + b u: Ad = e^{-a h}, Bd = b (1 - e^{-a h}) / a; feedback with feedthrough by hand."""
    a, b, h = 3.0, 2.0, 0.2
    ss = StateSpace([[-a]], [[b, 1.0]], [[1.0], [2.0]], [[0.5, 0.0], [0.0, 0.0]], None, ("u", "v"), ("y", "z"), ("x",))
    sd = ss.to_discrete(h)
    assert sd.A[0, 0] == pytest.approx(np.exp(-a * h), rel=1e-14)
    assert sd.B[0, 0] == pytest.approx(b * (1 - np.exp(-a * h)) / a, rel=1e-14)
    assert sd.B[0, 1] == pytest.approx((1 - np.exp(-a * h)) / a, rel=1e-14)
    # u = w + g y with y = x + 0.5 u: u = (w + g x) / (1 - 0.5 g)
    g = 0.8
    cl = ss.feedback(g, "u", "y")
    k = 1 / (1 - 0.5 * g)
    np.testing.assert_allclose(cl.A, [[-a + b * k * g]])
    np.testing.assert_allclose(cl.B, [[b * k, 1.0]])
    np.testing.assert_allclose(cl.C, [[1 + 0.5 * k * g], [2.0]])
    np.testing.assert_allclose(cl.D, [[0.5 * k, 0.0], [0.0, 0.0]])
    sub = sd.select(inputs="v", outputs=["z", "y"])
    assert sub.input_names == ("v",) and sub.output_names == ("z", "y") and sub.B.shape == (1, 1)
    u = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 2.0]])
    x, y = sd.simulate([1.0], u)
    xs = [np.array([1.0])]
    for uk in u:
        xs.append(sd.step(xs[-1], uk))
    np.testing.assert_allclose(x, np.array(xs), rtol=1e-15)
    np.testing.assert_allclose(y, x[:-1] @ sd.C.T + u @ sd.D.T, rtol=1e-15)
    assert StateSpace([[0.0]], [[1.0]], [[1.0]], [[0.0]]).state_names == ("x[0]",)
    assert not ss.A.flags.writeable  # frozen: the arrays are read-only too
    # the discrete plant's poles are exp(h s) of the continuous ones
    c = plant_statespace(model("paper2"), U_OPT)
    zs = np.sort_complex(plant_statespace(model("paper2"), U_OPT, dt=H).poles())
    np.testing.assert_allclose(zs, np.sort_complex(np.exp(H * c.poles())), rtol=1e-12)


def bad_plant_calls() -> list[tuple[dict, str]]:
    other = modal_form(model("paper10"))
    return [
        ({"model": "paper"}, "model"),
        ({"model": None}, "model"),
        ({"U0": -1.0}, "U0"),
        ({"U0": float("nan")}, "U0"),
        ({"U0": "0"}, "U0"),
        ({"U0": True}, "U0"),
        ({"n_retained": 0}, "n_retained"),
        ({"n_retained": 3}, "n_retained"),
        ({"n_retained": 2.0}, "n_retained"),
        ({"n_retained": True}, "n_retained"),
        ({"sensor_y": 195.0}, "sensor_y"),
        ({"sensor_y": "195"}, "sensor_y"),
        ({"sensor_y": [0.0]}, "sensor_y"),
        ({"sensor_y": [390.0]}, "sensor_y"),
        ({"sensor_y": [float("nan")]}, "sensor_y"),
        ({"sensor_y": ["195"]}, "sensor_y"),
        ({"sensor_y": [True]}, "sensor_y"),
        ({"sensor_y": [[100.0]]}, "sensor_y"),
        ({"dt": 0.0}, "dt"),
        ({"dt": -0.1}, "dt"),
        ({"dt": float("inf")}, "dt"),
        ({"dt": "0.1"}, "dt"),
        ({"q_outputs": "yes"}, "q_outputs"),
        ({"modal": other}, "modal"),
    ]


@pytest.mark.parametrize(("kwargs", "name"), bad_plant_calls())
def test_bad_plant_statespace_arguments_raise_naming_them(kwargs: dict, name: str) -> None:
    args = {"model": model("paper2"), **kwargs}
    with pytest.raises(ValueError, match=rf"(?s)^{name}=.* is not allowed: {name} must be"):
        plant_statespace(**args)


def test_modal_form_refuses_other_models() -> None:
    with pytest.raises(ValueError, match=r"(?s)^model=.* is not allowed: model must be"):
        modal_form("paper")  # type: ignore[arg-type]


GOOD = {"A": [[0.0, 1.0], [-1.0, 0.0]], "B": [[0.0], [1.0]], "C": [[1.0, 0.0]], "D": [[0.0]]}


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"A": [[0.0, 1.0]]}, "A"),
        ({"A": [[0.0, float("nan")], [0.0, 0.0]]}, "A"),
        ({"A": [["a", "b"], ["c", "d"]]}, "A"),
        ({"B": [[1.0]]}, "B"),
        ({"C": [[1.0, 0.0, 0.0]]}, "C"),
        ({"D": [[0.0, 0.0]]}, "D"),
        ({"dt": 0.0}, "dt"),
        ({"dt": True}, "dt"),
        ({"input_names": ("u", "v")}, "input_names"),
        ({"output_names": ("y", 1)}, "output_names"),
        ({"state_names": ("x", "x")}, "state_names"),
    ],
)
def test_bad_state_space_arguments_raise_naming_them(kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=rf"(?s)^{name}=.* is not allowed: {name} must be"):
        StateSpace(**{**GOOD, **kwargs})


def test_bad_state_space_method_arguments_raise_naming_them() -> None:
    ss = StateSpace(**GOOD, input_names=("u",), output_names=("y",))
    sd = ss.to_discrete(0.1)
    cases = [
        (lambda: sd.to_discrete(0.1), "self.dt"),
        (lambda: ss.to_discrete(0.0), "dt"),
        (lambda: ss.step([0.0, 0.0]), "dt"),
        (lambda: ss.simulate([0.0, 0.0], [[0.0]]), "dt"),
        (lambda: sd.simulate([0.0], [[0.0]]), "x0"),
        (lambda: sd.simulate([0.0, 0.0], [0.0]), "u"),
        (lambda: ss.feedback([[1.0, 2.0]], "u", "y"), "gain"),
        (lambda: ss.feedback(1.0, "w", "y"), "inputs"),
        (lambda: ss.select(outputs=["z"]), "outputs"),
    ]
    for call, name in cases:
        with pytest.raises(ValueError, match=rf"(?s)^{name}=.* is not allowed: {name} must be"):
            call()
