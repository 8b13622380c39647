"""The named tasks, the steady-amplitude metric, the damper-point observer and the semi-active laws on it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ropesway_gym  # noqa: F401  (registers the tasks)
from ropesway_gym.config import EnvConfig
from ropesway_gym.control.laws import clip_force, lqr_gain
from ropesway_gym.control.observer import DamperObserver, damper_point_model
from ropesway_gym.control.policies import make_reference
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.evaluation.episodes import rollout
from ropesway_gym.evaluation.metrics import equivalent_damping, steady_amplitude
from ropesway_gym.evaluation.tasks import TASKS, get_task
from ropesway_gym.excitation.scenarios import first_frequency
from ropesway_gym.params import RopeParams
from ropesway_gym.physics.converged import ConvergedRopeModel
from ropesway_gym.physics.model import RopeModel
from ropesway_gym.physics.statespace import zoh

DECAY = TASKS["decay_1m"].config


# ---------------------------------------------------------------------------------------------- tasks
@pytest.mark.parametrize("name", sorted(TASKS))
def test_every_task_is_registered_with_its_rope_and_length(name: str) -> None:
    task = TASKS[name]
    env = gym.make(task.gym_id)
    config = env.unwrapped.config
    assert env.spec.max_episode_steps == task.steps == round(task.seconds / 0.1)
    assert config.plant == "converged" and config.rope.l_dp == task.env_kwargs["params"]["l_dp"]
    assert config.rope.c_p == task.env_kwargs["params"]["c_p"]
    env.close()
    venv = gym.make_vec(task.gym_id, num_envs=2, vectorization_mode="vector_entry_point")
    assert venv.max_episode_steps == task.steps
    venv.close()


def test_task_lengths_and_errors() -> None:
    t = TASKS["decay_1m"].with_seconds(1000.0)
    assert t.window == (50.0, 950.0) and t.steps == 10000
    r = TASKS["resonant_lowcp_1m"].with_seconds(3000.0)
    assert r.window == (2700.0, 3000.0)
    with pytest.raises(ValueError, match="task="):
        get_task("decay_2m")
    with pytest.raises(ValueError, match="window="):
        TASKS["decay_1m"].with_seconds(40.0)


def test_params_as_a_dict_and_its_errors() -> None:
    c = EnvConfig(params={"c_p": 0.0, "l_dp": 3.0})
    assert c.rope == RopeParams(c_p=0.0, l_dp=3.0)
    assert EnvConfig.from_dict(c.to_dict()) == c
    with pytest.raises(ValueError, match=r"params=.*unknown \['cp'\]"):
        EnvConfig(params={"cp": 0.0})


def test_resonant_frequency_is_the_converged_plants_first() -> None:
    """The exact (Bessel) first frequency against the 200-element plant's: independent solutions, 1e-4 apart
    (the elements' discretisation error, measured 1.3e-5)."""
    p = RopeParams(c_p=0.002)
    f_exact = first_frequency(RopeModel(p, 2))
    f_fe = ConvergedRopeModel(p, 200).natural_frequencies[0]
    assert abs(f_fe / f_exact - 1) < 1e-4


# ---------------------------------------------------------------------------------------------- the metric
def test_steady_amplitude_of_a_driven_oscillator() -> None:
    """x = A sin(w t) + a decaying transient: the amplitude is A once the transient has gone, with no drift; a
    growing envelope drifts up."""
    t = np.arange(0, 600, 0.1)
    w = 2 * np.pi * 0.0777
    x = 1.3 * np.sin(w * t) + 0.5 * np.exp(-0.02 * t) * np.cos(1.01 * w * t)
    a = steady_amplitude(t, x, (400.0, 600.0))
    assert abs(a.amplitude / 1.3 - 1) < 1e-3 and abs(a.drift) < 1e-3 and a.low <= a.amplitude <= a.high
    grow = steady_amplitude(t, (1 - np.exp(-t / 300)) * np.sin(w * t), (300.0, 600.0))
    assert grow.drift > 0.1
    with pytest.raises(ValueError, match="peaks"):
        steady_amplitude(t, np.sin(w * t), (0.0, 10.0))


# ---------------------------------------------------------------------------------------------- the observer
def test_static_correction_is_the_segment_below_the_damper() -> None:
    """``g`` of the left-out modes against the closed form of a string pinned at both ends loaded at ``l_dp`` from
    one: ``l_dp (l - l_dp) / (T l)``, with the tension at the car (the rope's tension varies by 0.1% over the
    segment, the closed form assumes it constant over the whole rope: 3%)."""
    m = damper_point_model(DECAY, 3)
    p = DECAY.rope
    g_string = p.l_dp * (p.l - p.l_dp) / (p.tension(p.l) * p.l)
    assert abs(m.g / g_string - 1) < 0.03


@pytest.mark.parametrize("c", [3e3, 8.82e3, 3e4])
def test_design_model_damping_matches_the_exact_modal_ratio(c: float) -> None:
    """The design model (3 modes + static correction) with a constant damper against the converged plant's exact
    first-mode ratio (the secular equation over all 199 modes): within 3%. Without the static correction the
    3-mode model is off by orders of magnitude (checked too), the reason the observer has it."""
    m = damper_point_model(DECAY, 3)
    lam = np.linalg.eigvals(m.joint(np.array([c]))[0])
    osc = lam[lam.imag > 0]
    s = osc[np.argmin(np.abs(osc))]
    exact = ConvergedRopeModel(DECAY.rope, 200).damping_ratio(c)
    assert abs(-s.real / abs(s) / exact - 1) < 0.03
    r = m.r
    A = np.zeros((2 * r, 2 * r))
    A[:r, r:] = np.eye(r)
    A[r:, :r] = -np.diag(m.lam) / m.rho
    A[r:, r:] = -c * np.outer(m.beta, m.beta) / m.rho
    naive = np.linalg.eigvals(A)
    naive = naive[naive.imag > 0]
    s0 = naive[np.argmin(np.abs(naive))]
    assert not abs(-s0.real / abs(s0) / exact - 1) < 0.03


def _track(U0: float, noise: str, seconds: float = 100.0) -> tuple[float, float, float]:
    """RMS errors (relative to the plant's RMS) of the observer's w_d, v_d and first mode, from 30 s on, with a
    constant damper on decay_1m."""
    cfg = DECAY.replace(noise=noise, action_space="physical")
    env = RopeSwayVectorEnv(1, 10_000, config=cfg)
    obs, _ = env.reset(seed=[3])
    core = env.core
    ob = DamperObserver(cfg, 1, 3)
    n_s = len(cfg.positions)
    ob.reset(np.ones(1, bool), obs[:, -1 - n_s : -1].astype(float))
    rec = []
    steps = round(seconds / cfg.decision_period)
    for _ in range(steps):
        z = core.plant.z[0]
        rec.append([ob.w_d[0], z[0] @ core.phi_d, ob.v_d[0], z[1] @ core.phi_d, ob.x[0, 0], z[0, 0]])
        obs, *_ = env.step(np.array([[U0]], np.float32))
        ob.advance(np.array([U0]))
        ob.correct(obs[:, -1 - n_s : -1].astype(float))
    R = np.array(rec)[300:]
    return tuple(float(np.std(R[:, i] - R[:, i + 1]) / np.std(R[:, i + 1])) for i in (0, 2, 4))  # type: ignore


@pytest.mark.parametrize("U0", [0.0, 8.82e3, 1e6])
def test_observer_tracks_the_damper_point(U0: float) -> None:
    """Under the env's noise the observer's first mode stays within 0.1% of the plant's and the damper point's
    displacement and velocity within 20% and 10% (measured, seed 3, 30-100 s: eta_1 0.03-0.05%; w_d 3.4%, 1.1%,
    9.5% and v_d 15%, 4.3%, 4.0% for U = 0, c_opt and c_max. U = 0 leaves the left-out modes' free vibration,
    which no reduced model sees; at c_max the locked point creeps by (S3) with tau = 230 s, which the sensors far
    from it barely see)."""
    w, v, eta = _track(U0, "uniform")
    assert eta < 1e-3
    if U0 > 0:
        assert w < 0.2 and v < 0.1


def test_kalman_covariance_stays_symmetric_positive() -> None:
    ob = DamperObserver(DECAY, 2, 3)
    ob.reset(np.ones(2, bool), np.zeros((2, 3)))
    for U in (0.0, 1e4, 1e6):
        ob.advance(np.full(2, U))
        ob.correct(np.zeros((2, 3)))
        assert np.allclose(ob.P, np.swapaxes(ob.P, 1, 2))
        assert np.linalg.eigvalsh(ob.P).min() > -1e-9 * np.abs(ob.P).max()


def test_lqr_prescribed_decay_rate() -> None:
    """``decay`` moves every closed-loop pole of the sampled design model inside the circle ``exp(-decay h)``."""
    m = damper_point_model(DECAY, 3)
    h = DECAY.decision_period
    A, b = m.continuous()
    Ad, bd = zoh(A, b, h)
    for decay in (0.0, 0.05, 0.2):
        K = lqr_gain(m, h, 1e-6, decay)
        poles = np.linalg.eigvals(Ad - np.outer(bd, K))
        assert np.abs(poles).max() < np.exp(-decay * h) + 1e-12
    with pytest.raises(ValueError, match="effort="):
        lqr_gain(m, h, 0.0)


# ---------------------------------------------------------------------------------------------- the laws
def test_clip_only_dissipates() -> None:
    rng = np.random.default_rng(0)
    F, v = rng.normal(size=1000), rng.normal(size=1000)
    U = clip_force(F, v, 5.0)
    assert (U >= 0).all() and (U <= 5.0).all()
    assert (U[F * v >= 0] == 0).all()
    ok = (F * v < 0) & (-F / v <= 5.0)
    assert np.allclose(-U[ok] * v[ok], F[ok])
    bang = clip_force(F, v, 5.0, bang_bang=True)
    assert set(np.unique(bang)) == {0.0, 5.0} and (bang[F * v < 0] == 5.0).all()


def test_semi_active_laws_beat_the_best_passive_damper() -> None:
    """On a 150-s decay_1m (fit 20-140 s), under the env's noise, filter and delay: both laws on the observer damp
    the first mode more than the exact passive optimum (at 600 s: 3.94x, and 2.7x at effort 1e-4;
    baselines/results/semi_active.md). A batch of two rows with the same seed gives the same trajectory in each
    (the observer works per row)."""
    t_task = TASKS["decay_1m"].with_seconds(150.0, (20.0, 140.0))
    c_opt, zeta_opt = ConvergedRopeModel(DECAY.rope, 200).optimal_damper()
    t = 0.1 * np.arange(1, t_task.steps + 1)
    w1 = 2 * np.pi * 0.0777107
    for name, kw in (("negative_stiffness", {}), ("clipped_lqr", {"effort": 1e-4})):
        run = rollout(make_reference(name, DECAY, **kw), DECAY, [5, 5], t_task.steps, keys=("q",))
        q = run.traces["q"][:, :, 0]
        np.testing.assert_allclose(q[:, 0], q[:, 1], rtol=0, atol=1e-9 * np.abs(q).max())
        z = equivalent_damping(t, q[:, 0], w1, t_task.window).zeta_eq
        assert z > 1.5 * zeta_opt, (name, z / zeta_opt)


def test_observer_laws_refuse_the_state_observation() -> None:
    with pytest.raises(ValueError, match="observation="):
        make_reference("negative_stiffness", DECAY.replace(observation="state"))
    with pytest.raises(ValueError, match="clip="):
        make_reference("clipped_lqr", DECAY, clip="soft")


def test_semi_active_study_runs(tmp_path) -> None:
    """``ropesway semi-active --quick`` on decay_1m: every row, the ceiling; a tuning seed among the seeds refused."""
    from ropesway_gym.experiments import semi_active

    found = semi_active.main(["--quick", "--tasks", "decay_1m", "--seeds", "0", "--out", str(tmp_path)])
    rows = found["tasks"]["decay_1m"]["rows"]
    assert rows["zero"]["mean"] < 1e-4 and "ceiling" in found
    with pytest.raises(SystemExit, match="--tune-seed=0 is not allowed"):
        semi_active.main(["--quick", "--seeds", "0", "--tune-seed", "0", "--out", str(tmp_path)])


def test_design_model_is_the_reduced_statespace_model() -> None:
    """The observer's and the LQR's (S2) is ``statespace.plant_statespace``'s reduced modal model: the same ``A``
    and damper-force column of ``B`` for 3 retained modes."""
    from ropesway_gym.config import plant_model
    from ropesway_gym.physics.statespace import plant_statespace

    m = damper_point_model(DECAY, 3)
    A, b = m.continuous()
    ss = plant_statespace(plant_model(DECAY), 0.0, n_retained=3)
    np.testing.assert_allclose(A, ss.A, rtol=0, atol=1e-15 * np.abs(ss.A).max())
    np.testing.assert_allclose(b, ss.B[:, ss.input_index("u_d")[0]], rtol=1e-14, atol=0)
