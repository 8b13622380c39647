"""The semi-active ceiling (ropesway_gym.experiments.ceiling): its state map, its OCP and a short oracle run."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("casadi")

from ropesway_gym.control.observer import damper_point_model
from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
from ropesway_gym.evaluation.tasks import TASKS
from ropesway_gym.experiments import ceiling
from ropesway_gym.physics.statespace import modal_form


@pytest.fixture(scope="module")
def decay_env():
    cfg = ceiling.oracle_config(TASKS["decay_1m"].config)
    env = RopeSwayVectorEnv(1, 600, config=cfg)
    _, info = env.reset(seed=0)
    modal = modal_form(env.core.plant_model)
    return env, cfg, modal, info


def test_oracle_config_has_no_noise_delay_or_filter(decay_env):
    _, cfg, _, _ = decay_env
    assert (cfg.noise, cfg.delay_steps, cfg.cutoff_hz, cfg.action_space) == ("none", 0, None, "physical")


def test_state_map_agrees_with_info(decay_env):
    """(1) w_d read from the plant is the integral of info["damper_velocity"] (trapezoid over the 0.01-s samples of
    an env deciding every sample), and the retained modes are the design model's: advancing the read state with
    (S1)-(S3) for 1 s at a constant damping predicts the plant's retained modes."""
    env, cfg, modal, _ = decay_env
    env.reset(seed=0)
    core = env.core
    x0 = ceiling.design_state(core, modal)
    m = damper_point_model(cfg, ceiling.N_RETAINED, modal)
    # w_d against the integral of the damper velocity at the samples: a finer env (one sample per decision)
    fine = RopeSwayVectorEnv(1, 1000, config=cfg.replace(frame_skip=1))
    _, info = fine.reset(seed=0)
    r = m.r
    w = [ceiling.design_state(fine.core, modal)[-1]]
    s = [float(m.beta @ ceiling.design_state(fine.core, modal)[:r])]
    v = [float(info["damper_velocity"][0])]
    U = 8.66e3
    for _ in range(300):
        _, _, _, _, info = fine.step(np.array([[U]], np.float32))
        w.append(ceiling.design_state(fine.core, modal)[-1])
        s.append(float(m.beta @ ceiling.design_state(fine.core, modal)[:r]))
        v.append(float(info["damper_velocity"][0]))
    # from 0.5 s on: the start's fast transient at the damper (the left-out modes ringing at ~20 Hz as the damper
    # engages) is not resolved by a trapezoid on 0.01-s samples
    w, v, s = np.array(w[50:]), np.array(v[50:]), np.array(s[50:])
    w_int = w[0] + np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * cfg.dt)])
    span = np.ptp(w)
    assert span > 1e-3  # the damper point moves by millimetres over 2.5 s
    assert np.max(np.abs(w - w_int)) < 2e-3 * span
    # a wrong map (the retained modes' deflection s = beta_r' eta_r for w_d) fails it
    assert np.max(np.abs(s - (s[0] + w_int - w[0]))) > 2e-3 * span
    # the retained modes: the plant after 1 s against (S1)-(S3) from the read state
    for _ in range(10):
        env.step(np.array([[U]], np.float32))
    x1 = ceiling.design_state(core, modal)
    pred = ceiling.simulate(m, x0, np.full(10, U), cfg.decision_period)[-1]
    assert np.linalg.norm(pred[: 2 * r] - x1[: 2 * r]) < 2e-3 * np.linalg.norm(x1[: 2 * r])
    # and the map's modes are the plant's: its energy is nearly all in them on test 1's start
    assert ceiling.energy(m, x0) == pytest.approx(float(core.plant.energy()[0]), rel=5e-3)


def test_ocp_beats_constant_damping(decay_env):
    """(2) On a 5-s horizon, U within [0, c_max] and the optimum's predicted cost no worse than the best of a sweep
    of constant dampings on the same discretised design model (its own feasible points)."""
    env, cfg, modal, _ = decay_env
    env.reset(seed=0)
    m = damper_point_model(cfg, ceiling.N_RETAINED, modal)
    ocp = ceiling.make_ocp(cfg, m, "decay", 5.0)
    x = ceiling.design_state(env.core, modal)
    plan = ocp.solve(x)
    assert plan.ok, plan.status
    assert np.all(plan.U >= 0) and np.all(plan.U <= cfg.c_max)
    constant = {U: ocp.solve(x, fixed_U=U).cost for U in (0.0, 1e3, 3e3, 8.66e3, 2e4, 5e4, 2e5, 1e6)}
    best = min(constant.values())
    assert plan.cost <= best + 1e-9
    assert plan.cost < best - 1e-4  # and it is better, not just as good: semi-active beats passive
    # the collocation agrees with exact (expm) integration of the design model at a constant damping
    fixed = ocp.solve(x, fixed_U=8.66e3)
    exact = ceiling.simulate(m, x, np.full(ocp.n_fine, 8.66e3), cfg.decision_period)
    e_exact = ceiling.energy(m, exact[-1]) / ceiling.energy(m, x)
    e_coll = ceiling.energy(m, fixed.states[ocp.n_fine])
    assert 1 - e_coll == pytest.approx(1 - e_exact, rel=0.1)  # the energy taken away in 1 s, to 10%
    with pytest.raises(ValueError, match="fixed_U"):
        ocp.solve(x, fixed_U=-1.0)


def test_short_run_decays_faster_than_passive():
    """(3) 60 s of decay_1m (the benchmark's quick task, window 5-55 s) with a 5-s horizon: zeta_eq above the best
    passive damper's on the same episode."""
    from ropesway_gym.control.policies import make_reference
    from ropesway_gym.evaluation.episodes import score_task
    from ropesway_gym.experiments.bench import BENCH

    task = BENCH["decay_1m"].run_task(quick=True)
    ep = ceiling.run_episode(task, 1_000_000, horizon_s=5.0, say=lambda s: None)
    zeta = ceiling.score(task, ep)
    cfg = ceiling.oracle_config(task.config).replace(action_space="normalized")
    passive = score_task(task, make_reference("constant", cfg, damping=8.66e3), [1_000_000], cfg).values[0]
    assert ep.ok.mean() > 0.95
    assert zeta > 1.5 * passive, (zeta, passive)
    assert np.all((ep.damping >= 0) & (ep.damping <= task.config.c_max))


def test_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match="task_name"):
        ceiling.run_ceiling("decay_3m")
    with pytest.raises(ValueError, match="horizon_s"):
        cfg = ceiling.oracle_config(TASKS["decay_1m"].config)
        ceiling.make_ocp(cfg, damper_point_model(cfg), "decay", -1.0)


def test_n_retained_is_honoured(decay_env):
    """(4) The retained modes are a parameter: the design state and the OCP have 2r + 1 states for ``n_retained =
    r``, the state's modes are the plant's first r, and a bad ``n_retained`` is refused by name."""
    env, cfg, modal, _ = decay_env
    env.reset(seed=0)
    core = env.core
    for r in (1, 6):
        x = ceiling.design_state(core, modal, r)
        assert x.shape == (2 * r + 1,)
        np.testing.assert_array_equal(x[:r], core.plant.z[0][0, :r])
        assert x[-1] == pytest.approx(float(modal.beta @ core.plant.z[0][0]))
    ocp = ceiling.make_ocp(cfg, None, "decay", 0.3, n_retained=6)
    assert ocp.m.r == 6 and ocp.nx == 13
    plan = ocp.solve(ceiling.design_state(core, modal, 6))
    assert plan.ok and plan.states.shape == (ocp.n + 1, 13)
    for bad in (0, modal.n_modes, 2.5, True, "3"):
        with pytest.raises(ValueError, match="n_retained"):
            ceiling.design_state(core, modal, bad)
    with pytest.raises(ValueError, match=r"n_retained=0 is not allowed.*\[1, 198\]"):
        ceiling.make_ocp(cfg, None, "decay", 1.0, n_retained=0)
    with pytest.raises(ValueError, match="n_retained"):
        ceiling.make_ocp(cfg, damper_point_model(cfg, 3, modal), "decay", 1.0, n_retained=6)
    with pytest.raises(ValueError, match="n_retained"):
        ceiling.run_ceiling("decay_1m", n_retained=-1)
    with pytest.raises(SystemExit):
        ceiling.main(["--modes", "x"])


def test_impairments_remove_one_at_a_time():
    """(5) The impairment rows run the law on the task's config with exactly the listed changes: the nominal row is
    the law's score on the task itself, the oracle row the law's score on :func:`oracle_config`'s device (in the env's
    own action space), the two differ, and the report has a row per impairment."""
    from ropesway_gym.control.policies import make_reference
    from ropesway_gym.evaluation.episodes import score_task
    from ropesway_gym.experiments.bench import BENCH

    out = ceiling.impairments("decay_1m", episodes=1, quick=True, say=lambda s: None)
    task = BENCH["decay_1m"].run_task(quick=True)
    rows = out["rows"]
    assert list(rows) == list(ceiling.IMPAIRMENTS)
    nominal = score_task(task, make_reference("negative_stiffness", task.config), out["seeds"]).values
    assert rows["nominal (noise, 10 Hz filter, 5-sample delay)"]["values"] == pytest.approx(list(nominal), rel=1e-12)
    cfg = ceiling.oracle_config(task.config).replace(action_space=task.config.action_space)
    oracle = score_task(task, make_reference("negative_stiffness", cfg), out["seeds"], cfg).values
    last = rows["oracle env (no noise, filter or delay)"]["values"]
    assert last == pytest.approx(list(oracle), rel=1e-12)
    assert abs(last[0] - nominal[0]) > 1e-6
    md = ceiling.markdown([], [out])
    assert all(f"| {name} |" in md for name in ceiling.IMPAIRMENTS)
    with pytest.raises(ValueError, match="episodes"):
        ceiling.impairments("decay_1m", episodes=0)


def test_the_first_mode_measure_weighs_the_first_mode_only(decay_env):
    """(6) ``measure="first"``: at a fixed damping the OCP's cost is the first mode's energy over the horizon (its mean
    plus its end value, over E(0)) as exact (expm) integration of the design model gives it, to the collocation's
    accuracy; the total-energy measure's cost differs, and an unknown measure is refused by name."""
    env, cfg, modal, _ = decay_env
    env.reset(seed=0)
    m = damper_point_model(cfg, ceiling.N_RETAINED, modal)
    x = ceiling.design_state(env.core, modal)
    x[1] += 0.3 * x[0] * np.sqrt(m.lam[0] / m.lam[1])  # energy in mode 2 too, so that the two measures differ
    h, n, U = cfg.decision_period, 10, 2e4
    first = ceiling.make_ocp(cfg, m, "decay", n * h, measure="first")
    total = ceiling.make_ocp(cfg, m, "decay", n * h)
    xs = ceiling.simulate(m, x, np.full(n, U), h)
    fine = np.concatenate([ceiling.simulate(m, xk, np.full(20, U), h / 20)[:-1] for xk in xs[:-1]] + [xs[-1:]])
    e1 = 0.5 * m.rho * fine[:, m.r] ** 2 + 0.5 * m.lam[0] * fine[:, 0] ** 2
    mean = float(np.sum(0.5 * (e1[1:] + e1[:-1])) / (len(e1) - 1))
    expected = (mean + e1[-1]) / ceiling.energy(m, x)
    assert first.solve(x, fixed_U=U).cost == pytest.approx(expected, rel=1e-3)
    assert abs(total.solve(x, fixed_U=U).cost - expected) > 1e-2
    with pytest.raises(ValueError, match="measure"):
        ceiling.make_ocp(cfg, m, "decay", 1.0, measure="sway")


def test_fractions_of_the_ceiling(tmp_path):
    """(7) Every row as a fraction of the ceiling: on a decay zeta_eq over the ceiling's and (row - passive) /
    (ceiling - passive) over all test seeds; on a sway the reduction of the passive sway over the ceiling's, on the
    ceiling's seeds only (the other seeds' values must not count); a learned-study record is a row too."""
    rows = {
        "zero": {"group": "zero", "values": [0.0, 0.0], "mean_damping": 0.0},
        "best passive (1 kN s/m)": {"group": "best passive", "values": [0.002, 0.002], "mean_damping": 1e3},
        "law": {"group": "negative stiffness", "values": [0.006, 0.008], "mean_damping": 5e5},
    }
    board = {
        "tasks": {
            "decay_1m": {"test_seeds": [7, 8], "rows": rows},
            "wind_1200s": {
                "test_seeds": [5, 6],
                "rows": {
                    "zero": {"group": "zero", "values": [9.0, 9.0], "mean_damping": 0.0},
                    "best passive (1 kN s/m)": {"group": "best passive", "values": [4.0, 100.0], "mean_damping": 1e3},
                    "law": {"group": "negative stiffness", "values": [3.0, -50.0], "mean_damping": 5e5},
                },
            },
        }
    }
    (tmp_path / "wind_clone_long" / "ppo").mkdir(parents=True)
    record = {"tests": {"wind_1200s": {"value": [2.5, 1e3], "damping": [4e5, 0.0]}}}
    (tmp_path / "wind_clone_long" / "ppo" / "s0.json").write_text(json.dumps(record))
    results = [{"task": "decay_1m", "metric": "zeta_eq", "seeds": [7], "mean": 0.01},
               {"task": "wind_1200s", "metric": "steady_rms", "seeds": [5], "mean": 2.0}]  # fmt: skip
    md = "\n".join(ceiling.fractions(results, board, tmp_path))
    assert "| law | 0.007 | 0.700 | 0.625 | 500 |" in md  # (0.006 + 0.008) / 2 / 0.01; (0.007 - 0.002) / 0.008
    assert "| law | 3 | 0.500 | 500 |" in md  # seed 5 only: (4 - 3) / (4 - 2)
    assert "| wind_clone_long ppo s0 (learned study) | 2.5 | 0.750 | 400 |" in md
    assert "| zero" not in md


def test_the_recipes_records_are_the_ceiling_tasks_episodes():
    """A recipe's record of a ceiling task (``RECORD_TASK``) holds the benchmark's episodes: the same configuration
    but for what the agents observe besides (``estimate``, ``room_sensor``: the plant never sees them), the same
    seeds in the same order, the same length; so its values line up with the leaderboard's, seed by seed (the same
    rope and disturbance; with ``room_sensor`` the room's readings draw noise too, so the sway sensors' noise is
    another realisation)."""
    import inspect

    from ropesway_gym.envs.rope_sway_vector import RopeSwayVectorEnv
    from ropesway_gym.experiments import study
    from ropesway_gym.experiments.bench import BENCH

    for task, recipes in ceiling.RECIPES.items():
        b = BENCH[task]
        for setup in recipes:
            config, steps, seeds = study.test_tasks(setup)[ceiling.RECORD_TASK.get(task, task)]
            seen = {"estimate": False, "estimate_scale": "metres", "room_sensor": False}
            assert config.replace(**seen) == b.task.config, (task, setup)
            episode = steps or inspect.signature(RopeSwayVectorEnv).parameters["max_episode_steps"].default
            assert seeds == list(b.seeds("test")) and episode == b.task.steps, (task, setup)


def test_a_cut_off_run_resumes_from_its_finished_episodes(tmp_path, monkeypatch):
    """Each finished episode goes to the store as it ends; run again, the stored ones are read, not run, and a
    changed setting (here the horizon) is a different episode."""
    calls = []

    def fake_episode(task, seed, horizon_s, objective, say, r, measure=None, forecast="zero"):
        calls.append((seed, horizon_s, forecast))
        n = task.steps
        t = task.config.decision_period * np.arange(1, n + 1)
        sway = np.full(n, 0.01 * seed % 7 + horizon_s)
        return ceiling.Episode(seed, t, sway, sway, np.full(n, 1e5), np.ones(n, np.int64), np.ones(n, bool), 1.0)

    monkeypatch.setattr(ceiling, "run_episode", fake_episode)
    store = tmp_path / ceiling.EPISODES_FILE
    first = ceiling.run_ceiling("wind_1200s", 2, quick=True, say=lambda m: None, store=store)
    assert len(calls) == 2 and len(json.loads(store.read_text())) == 2
    again = ceiling.run_ceiling("wind_1200s", 3, quick=True, say=lambda m: None, store=store)
    assert len(calls) == 3 and calls[-1][0] == first["seeds"][-1] + 1
    assert again["values"][:2] == first["values"] and again["mean_damping"][:2] == first["mean_damping"]
    ceiling.run_ceiling("wind_1200s", 1, horizon_s=5.0, quick=True, say=lambda m: None, store=store)
    assert calls[-1] == (first["seeds"][0], 5.0, "zero") and len(json.loads(store.read_text())) == 4
    # the forecast is a setting too; the zero forecast's names are those of before there was a choice
    told = ceiling.run_ceiling("wind_1200s", 1, quick=True, say=lambda m: None, store=store, forecast="exact")
    assert calls[-1] == (first["seeds"][0], 10.0, "exact") and told["forecast"] == "exact"
    keys = list(json.loads(store.read_text()))
    assert len(keys) == 5 and sum("forecast=exact" in k for k in keys) == 1 and "forecast" not in keys[0]
    # a task's results are kept per forecast: the exact one joins the zero one, and replaces only its own
    both = ceiling.merged([first], [told])
    assert [r.get("forecast", "zero") for r in both] == ["zero", "exact"]
    assert ceiling.merged(both, [again])[0] is again and ceiling.merged(both, [again])[1] is told
    first = {**told, "measure": "first"}  # another measure is another row, after the total energy's
    assert ceiling.merged(both, [first]) == [both[0], told, first]
    assert "--forecast exact --measure first --quick" in ceiling.markdown([first])
    md = ceiling.markdown(both)
    assert "--forecast exact --quick" in md and md.count("| wind_1200s (quick) |") == 2
    assert "--measure" not in md  # the task's own measure is not repeated


def test_the_exact_forecast_predicts_the_forced_plant():
    """(8) The wind-aware oracle's design model: from the true state 200 s into a wind_1200s episode at a constant
    damping, the OCP's collocation told the episode's own machine-room motion predicts the plant's first mode 10 s on
    to 1% (measured 0.1% on the machine it was written on; the rest is the coarse intervals' Radau damping and the
    left-out modes), and told a zero forecast it misses by more than 5% (measured 8.6%): the forcing
    is in the model, with its sign. A forecast of the wrong shape, or one given to a problem without forcing, is
    refused by name."""
    cfg = ceiling.oracle_config(TASKS["wind_1200s"].config)
    env = RopeSwayVectorEnv(1, 12000, config=cfg)
    env.reset(seed=1_900_000)
    core = env.core
    modal = modal_form(core.plant_model)
    m = damper_point_model(cfg, ceiling.N_RETAINED, modal)
    U = np.array([[8.66e3]], np.float32)
    for _ in range(2000):
        env.step(U)
    x0 = ceiling.design_state(core, modal)
    plans = {}
    for told in ceiling.FORECASTS:
        ocp = ceiling.make_ocp(cfg, m, "sway", 10.0, forecast=told)
        assert (ocp.forcing is None) == (told == "zero")
        plans[told] = (ocp, ocp.solve(x0, fixed_U=float(U[0, 0]), forecast=ceiling._forecast(ocp, core)))
    for _ in range(100):
        env.step(U)
    x1 = ceiling.design_state(core, modal)
    i = [0, m.r]  # the first mode's coordinate and velocity, in units of unit energy
    errors = {}
    for told, (ocp, plan) in plans.items():
        assert plan.ok and ocp.horizon == pytest.approx(10.0)
        pred = plan.states[-1] * plan.scale
        errors[told] = np.linalg.norm((pred[i] - x1[i]) / ocp.S[i]) / np.linalg.norm(x1[i] / ocp.S[i])
    assert errors["exact"] < 0.01 and errors["zero"] > 0.05, errors
    ocp = plans["exact"][0]
    with pytest.raises(ValueError, match="forecast"):
        ocp.solve(x0)
    with pytest.raises(ValueError, match="forecast"):
        ocp.solve(x0, forecast=np.zeros((ocp.n_forecast - 1, 3)))
    with pytest.raises(ValueError, match="forecast"):
        plans["zero"][0].solve(x0, forecast=np.zeros((ocp.n_forecast, 3)))
    with pytest.raises(ValueError, match="forecast"):
        ceiling.make_ocp(cfg, m, "sway", 10.0, forecast="perfect")


@pytest.fixture(scope="module")
def paper_env():
    """paper_disturbed's second test episode (a harmonic machine-room motion from the start) on the oracle's device,
    60 s in at a constant damping."""
    from ropesway_gym.experiments.bench import BENCH

    cfg = ceiling.oracle_config(BENCH["paper_disturbed"].task.config)
    env = RopeSwayVectorEnv(1, 2000, config=cfg)
    env.reset(seed=1_300_001)
    for _ in range(600):
        env.step(np.array([[3e5]], np.float32))
    return env, cfg, modal_form(env.core.plant_model)


def test_the_paper_plant_keeps_all_its_modes(paper_env):
    """(9) On the paper plant the design model is the plant's own modal form (M), both modes (:class:`ModalOCP`):
    from the true state at a constant damping, the collocation told the episode's own machine-room motion predicts
    the plant's state 10 s on to 0.5% (measured 0.07% on the machine it was written on: the coarse intervals' Radau
    damping; the plant is integrated by its own scheme), and told a zero forecast it misses by more than 10%
    (measured 37%): the forcing, the damper's share of it (``U G1 f``) included, is in the model with its sign."""
    env, cfg, modal = paper_env
    core = env.core
    assert ceiling.whole_plant(cfg) and ceiling.retained(cfg, None) == modal.n_modes == 2
    x0 = ceiling.modal_state(core)
    np.testing.assert_array_equal(x0, core.plant.z[0].ravel())
    U = 3e5
    plans = {}
    for told in ceiling.FORECASTS:
        ocp = ceiling.make_modal_ocp(cfg, modal, "sway", 10.0, forecast=told)
        assert (ocp.forcing is None) == (told == "zero") and ocp.horizon == pytest.approx(10.0)
        plans[told] = (ocp, ocp.solve(x0, fixed_U=U, forecast=ceiling._forecast(ocp, core)))
    for _ in range(100):
        env.step(np.array([[U]], np.float32))
    x1 = ceiling.modal_state(core)
    errors = {}
    for told, (ocp, plan) in plans.items():
        assert plan.ok, plan.status
        pred = plan.states[-1] * plan.scale
        errors[told] = np.linalg.norm((pred - x1) / ocp.S) / np.linalg.norm(x1 / ocp.S)
    assert errors["exact"] < 5e-3 and errors["zero"] > 0.1, errors


def test_the_paper_plants_optimum_beats_constant_damping(paper_env):
    """(10) The paper plant's OCP (exact forecast, 10 s): U within [0, c_max], its predicted cost no worse than the
    best of a sweep of constant dampings on the same model (its own feasible points) and better than it (measured:
    12% lower); bad input is refused by name."""
    env, cfg, modal = paper_env
    core = env.core
    ocp = ceiling.make_modal_ocp(cfg, modal, "sway", 10.0, forecast="exact")
    x, f = ceiling.modal_state(core), ceiling._forecast(ocp, core)
    plan = ocp.solve(x, forecast=f)
    assert plan.ok, plan.status
    assert np.all(plan.U >= 0) and np.all(plan.U <= cfg.c_max)
    best = min(ocp.solve(x, fixed_U=U, forecast=f).cost for U in (0.0, 1e4, 1e5, 3e5, 1e6))
    assert plan.cost <= best + 1e-9
    assert plan.cost < best * (1 - 1e-3)
    ocp.reset()
    with pytest.raises(ValueError, match="forecast"):
        ocp.solve(x)
    with pytest.raises(ValueError, match="x"):
        ocp.solve(x[:2], forecast=f)
    with pytest.raises(ValueError, match="fixed_U"):
        ocp.solve(x, fixed_U=2 * cfg.c_max, forecast=f)
    with pytest.raises(ValueError, match=r"n_retained=3 is not allowed.*None or 2"):
        ceiling.retained(cfg, 3)
    with pytest.raises(ValueError, match="measure"):
        ceiling.make_modal_ocp(cfg, modal, "sway", 10.0, measure="sway")


def test_a_short_paper_run_sways_less_than_passive():
    """(11) 40 s of paper_disturbed's harmonic episode (the benchmark's quick task) with the exact forecast: RMS
    mid-rope sway below every constant damper's of a sweep on the same episode and device (the paper's best passive
    damper is ``c_max``; measured 0.158 m against the sweep's best 0.280 m), with the damping in ``[0, c_max]``."""
    from ropesway_gym.control.policies import make_reference
    from ropesway_gym.evaluation.episodes import score_task
    from ropesway_gym.experiments.bench import BENCH

    task = BENCH["paper_disturbed"].run_task(quick=True)
    ep = ceiling.run_episode(task, 1_300_001, forecast="exact", say=lambda s: None)
    rms = ceiling.score(task, ep)
    cfg = ceiling.oracle_config(task.config).replace(action_space="normalized")
    passive = [score_task(task, make_reference("constant", cfg, damping=U), [1_300_001], cfg).values[0]
               for U in (1e5, 3e5, 1e6)]  # fmt: skip
    assert ep.ok.mean() > 0.95
    assert rms < 0.95 * min(passive), (rms, passive)
    assert np.all((ep.damping >= 0) & (ep.damping <= task.config.c_max))


def test_rows_by_the_kind_of_disturbance():
    """(12) The report splits a sway task's rows by the kind of machine-room motion each episode draws: the kinds
    are the env's own draws (paper_disturbed's first test seed a gust, its second a harmonic motion), and each cell is
    the mean over that kind's episodes and its reduction of the best passive damper's mean there; one kind, no
    table."""
    assert ceiling.disturbance_kinds("paper_disturbed", (1_300_000, 1_300_001)) == ("Gust", "Harmonic")
    lines = ceiling.by_kind(["b", "a", "b"], {"row": [1.0, 2.0, 3.0]}, [2.0, 4.0, 2.0])
    assert "| row | 2 (50%) | 2 (0%) |" in lines and "| row | a (1 episodes) | b (2 episodes) |" in lines
    assert ceiling.by_kind(["a", "a"], {"row": [1.0, 2.0]}, [2.0, 2.0]) == []
