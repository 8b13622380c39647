"""Rendering of ``RopeSway-v0``: rgb_array frames, RecordVideo, the human window and the pygame dependency."""

from __future__ import annotations

import re
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import DependencyNotInstalled

import ropesway_gym  # noqa: F401  (registers RopeSway-v0)
from ropesway_gym.control.policies import ConstantDampingPolicy
from ropesway_gym.envs.rendering import SCREEN_SIZE, RopeRenderer, damper_colour
from ropesway_gym.params import RopeParams

pytest.importorskip("pygame")

W, H = SCREEN_SIZE
ROPE_RGB = (25, 45, 110)


def make(**kwargs):
    env = gym.make("RopeSway-v0", render_mode="rgb_array", **kwargs)
    env.reset(seed=0)
    return env


def run(env, action: float, n: int) -> None:
    for _ in range(n):
        env.step(np.array([action], dtype=np.float32))


def test_rgb_array_frame_shape_and_dtype():
    env = make()
    frame = env.render()
    assert isinstance(frame, np.ndarray)
    assert frame.shape == (H, W, 3) == (600, 400, 3)
    assert frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10  # a picture, not a blank frame
    env.close()


def test_frames_at_different_times_differ():
    env = make()
    first = env.render()
    run(env, 0.0, 20)
    assert not np.array_equal(first, env.render())
    env.close()


def test_rope_is_drawn_where_its_exaggerated_sway_is():
    env = make(scenario="free_vibration")  # no building motion: f1 = f2 = 0
    u = env.unwrapped
    env.render()
    renderer = u._renderer
    rows = slice(renderer.y_px(0.1 * u.params.l).astype(int), renderer.y_px(0.9 * u.params.l).astype(int))
    u.plant.x = np.zeros(2 * u.model.n_modes)
    straight = env.render()
    mid = 0.5 * u.params.l
    q = np.zeros(u.model.n_modes)
    q[0] = 2.0 / u.model.mode_shapes(mid)[0]  # 2 m of sway at mid-rope, same time
    u.plant.x = np.concatenate([q, np.zeros_like(q)])
    bowed = env.render()
    assert not np.array_equal(straight[rows], bowed[rows])
    row = round(float(renderer.y_px(mid)))
    for frame, expected in ((straight, renderer.x_centre), (bowed, float(renderer.x_px(2.0)))):
        cols = np.flatnonzero(np.all(frame[row] == ROPE_RGB, axis=1))
        assert cols.size > 0
        assert abs(cols.mean() - expected) <= 3
    assert float(renderer.x_px(2.0)) - renderer.x_centre >= 80  # the sway is exaggerated
    env.close()


def _damper_band(env) -> np.ndarray:
    u = env.unwrapped
    frame = env.render()
    y = round(float(u._renderer.y_px(u.params.y_d)))
    return frame[y - 12 : y + 13]


def _count(pixels: np.ndarray, rgb: tuple[int, int, int]) -> int:
    return int(np.all(pixels == rgb, axis=-1).sum())


def test_damper_drawing_shows_the_applied_damping():
    env = make()
    run(env, 0.0, 5)
    u = env.unwrapped
    c_max = u.mapping.c_max
    u.core.last_U[0] = 0.0
    off = _damper_band(env)
    u.core.last_U[0] = c_max
    full = _damper_band(env)
    assert not np.array_equal(off, full)
    assert _count(off, damper_colour(1.0)) == 0
    assert _count(full, damper_colour(1.0)) > 100
    assert _count(off, damper_colour(0.0)) > 100
    env.close()


@pytest.mark.parametrize("damping", [0.0, 1.0e4, 1.0e6])
def test_damper_responds_to_commanded_damping_through_delay_and_filter(damping):
    env = make()
    policy = ConstantDampingPolicy(env, damping=damping)
    obs, _ = env.reset(seed=0)
    for _ in range(3):  # 30 samples: past the 5-sample delay and the 10 Hz filter
        obs, *_ = env.step(policy.predict(obs)[0])
    u = env.unwrapped
    assert u.core.last_U[0] == pytest.approx(damping, rel=1e-3, abs=1e-6)
    level = (u.mapping.to_action(damping) + 1) / 2 if damping > 0 else 0.0
    assert _count(_damper_band(env), damper_colour(float(level))) > 100
    env.close()


def test_render_survives_a_non_finite_state():
    env = make()
    u = env.unwrapped
    u.plant.x = np.full(2 * u.model.n_modes, np.nan)
    u.core.last_U[0] = np.inf
    frame = env.render()
    assert frame.shape == (H, W, 3)
    u.plant.x = np.full(2 * u.model.n_modes, 1.0e300)
    assert env.render().shape == (H, W, 3)
    env.close()


def test_record_video_writes_an_mp4(tmp_path):
    env = gym.make("RopeSway-v0", render_mode="rgb_array", max_episode_steps=30)
    env = gym.wrappers.RecordVideo(
        env, video_folder=str(tmp_path / "videos"), episode_trigger=lambda e: True, disable_logger=True
    )
    env.reset(seed=0)
    truncated = terminated = False
    while not (truncated or terminated):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1
    assert videos[0].stat().st_size > 1000


def test_human_mode_opens_a_window_and_returns_none(monkeypatch):
    import pygame

    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    env = gym.make("RopeSway-v0", render_mode="human")
    env.reset(seed=0)  # renders
    run(env, 0.0, 2)  # renders each step
    assert pygame.display.get_init()
    assert pygame.display.get_surface().get_size() == SCREEN_SIZE
    assert env.render() is None
    env.close()
    assert not pygame.display.get_init()
    assert env.unwrapped._renderer is None


def test_render_without_render_mode_warns_and_returns_none():
    env = gym.make("RopeSway-v0")
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None
    env.close()


def test_close_then_render_again():
    env = make()
    env.render()
    env.close()
    assert env.unwrapped._renderer is None
    assert env.render().shape == (H, W, 3)
    env.close()


def test_missing_pygame_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pygame", None)  # makes ``import pygame`` raise ImportError
    with pytest.raises(DependencyNotInstalled, match=re.escape('pip install "ropesway_gym[render]"')):
        RopeRenderer(RopeParams(), "rgb_array", 10)


def test_bad_render_mode_is_rejected():
    with pytest.raises(ValueError, match="render_mode"):
        RopeRenderer(RopeParams(), "ansi", 10)


def test_pygame_is_imported_lazily():
    code = "import sys, ropesway_gym, ropesway_gym.envs.rendering; assert 'pygame' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("plant", ["paper", "converged"])
def test_a_moving_car_is_drawn_at_its_length_with_the_rope_where_its_sway_is(plant):
    """car_trip: the section is the building's height, the car's top is on the row of y = l(t) (it moves down the
    frame as the rope lengthens), and the rope crosses mid-span where the plant's sway puts it."""
    env = make(scenario="car_trip", plant=plant, **({"n_elements": 40} if plant == "converged" else {}))
    u = env.unwrapped
    renderer_rows, lengths = [], []
    for _ in range(2):
        l = float(u.plant.kinematics()[0, 0])
        frame = env.render()
        r = u._renderer
        assert r.l == pytest.approx(l) and r.car_px == pytest.approx(100 + l / u.params.H * 440)
        car_row = frame[round(r.car_px) + 2, round(r.x_centre) - 60 : round(r.x_centre) + 60]
        assert _count(car_row, (60, 110, 160)) > 50  # the car's colour on its top row
        mid = 0.5 * l
        f1 = float(u.plant.roof()[0])
        u_mid = float(u.plant.sway([0.5])[0, 0]) + 0.5 * f1 + 0.5 * float(r.building_offset(l, f1))
        cols = np.flatnonzero(np.all(frame[round(float(r.y_px(mid)))] == ROPE_RGB, axis=1))
        assert cols.size > 0 and abs(cols.mean() - float(r.x_px(u_mid))) <= 3
        renderer_rows.append(r.car_px)
        lengths.append(l)
        for _ in range(600):  # 60 s: past the longest wait, into the trip
            env.step(np.array([0.0], dtype=np.float32))
    assert abs(lengths[1] - lengths[0]) > 20 and np.sign(renderer_rows[1] - renderer_rows[0]) == np.sign(
        lengths[1] - lengths[0]
    )
    env.close()
