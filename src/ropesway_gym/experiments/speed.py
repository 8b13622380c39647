"""Speed where users feel it: the figures of :mod:`ropesway_gym.experiments.speed_compare` (``bench_speed.py``;
printed, never asserted).

* :func:`rate`: env-steps per second of a step function.
* :func:`probe`: in the calling process, steps per second of the single env (paper and converged plant) against
  ``Pendulum-v1`` and of the native vector env against ``CartPoleVectorEnv``, side by side, interleaved over rounds
  (medians), as JSON.
* :func:`first_step`: a fresh process's ``import ropesway_gym`` (beyond ``import gymnasium``) and its first
  ``gym.make`` + ``reset`` + ``step``, with numba's disk cache warm or empty.
* :func:`ppo_wall`: the wall time of PPO with the shipped hyperparameters of ``RopeSway-v0`` through
  rl-baselines3-zoo's path (``rl_zoo3.train``: a ``DummyVecEnv`` of ``gym.make`` envs) and through
  ``ropesway train`` (the native vector env); and, as the floor of both, zoo's path on a zero-cost env with the same
  spaces, episode length and hyperparameters (:data:`NULL_ENV`): what is left is Stable-Baselines3's own time.
* :func:`import_numba`: a fresh process's ``import numba``, the floor of any first step that runs compiled code.

Each runs against the checkout whose ``src`` is given (``PYTHONPATH``), so one run can time an earlier commit beside
this one. This module imports nothing of ``ropesway_gym`` at its top: :func:`probe` runs it as a script under
another checkout's package (``python speed.py probe``).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve()


def rate(step: Callable[[], object], n_envs: int, seconds: float) -> float:
    """Env-steps per second of ``step`` (which advances ``n_envs`` env-steps), timed for about ``seconds`` after 3
    warm-up calls."""
    for _ in range(3):
        step()
    calls, t0 = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - t0) < seconds:
        step()
        calls += 1
    return calls * n_envs / elapsed


def _env(src: Path | None, cache: Path | None = None) -> dict[str, str]:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    if src is not None:
        env["PYTHONPATH"] = str(src) + os.pathsep + env.get("PYTHONPATH", "")
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = str(cache)
    return env


def _measure_in_process(seconds: float, rounds: int, sizes: list[int]) -> dict[str, Any]:
    """The throughput figures of :func:`probe`, in this process."""
    import gymnasium as gym

    import ropesway_gym  # noqa: F401  (registers the ids)

    def single(env_id: str, **kw: Any) -> Callable[[], object]:
        env = gym.make(env_id, **kw)
        env.reset(seed=0)
        a = env.action_space.sample()

        def step() -> None:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()

        return step

    def vector(env_id: str, n: int) -> Callable[[], object]:
        envs = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
        envs.reset(seed=0)
        envs.action_space.seed(0)
        a = envs.action_space.sample()
        return lambda: envs.step(a)

    steppers: dict[str, tuple[Callable[[], object], int]] = {
        "single/Pendulum-v1": (single("Pendulum-v1"), 1),
        "single/RopeSway-v0 paper": (single("RopeSway-v0"), 1),
        "single/RopeSway-v0 converged": (single("RopeSway-v0", plant="converged"), 1),
        # the observer's features (compiled), and the numpy path: a moving car, rope variants
        "single/RopeSway-DecayEstimate-v0": (single("RopeSway-DecayEstimate-v0"), 1),
        "single/RopeSway-v0 car_trip": (single("RopeSway-v0", scenario="car_trip"), 1),
        "single/RopeSway-BuildingVariants-v0": (single("RopeSway-BuildingVariants-v0"), 1),
    }
    for n in sizes:
        steppers[f"vector/CartPoleVectorEnv {n}"] = (vector("CartPole-v1", n), n)
        steppers[f"vector/RopeSwayVectorEnv {n}"] = (vector("RopeSway-v0", n), n)
    runs: dict[str, list[float]] = {k: [] for k in steppers}
    for _ in range(rounds):  # interleaved: each figure sees the same load as its reference
        for key, (step, n) in steppers.items():
            runs[key].append(rate(step, n, seconds))
    return {k: statistics.median(v) for k, v in runs.items()}


def probe(src: Path | None, seconds: float = 1.0, rounds: int = 3, sizes: tuple[int, ...] = (1, 64, 1024)) -> Any:
    """:func:`_measure_in_process` in a fresh process under the package of ``src`` (None: this one)."""
    out = subprocess.run(
        [sys.executable, str(HERE), "probe", str(seconds), str(rounds), ",".join(map(str, sizes))],
        env=_env(src), capture_output=True, text=True, check=False,
    )  # fmt: skip
    if out.returncode:
        raise RuntimeError(f"the throughput probe failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


_FIRST = """
import time
t0 = time.perf_counter()
import gymnasium as gym
t1 = time.perf_counter()
import ropesway_gym
t2 = time.perf_counter()
import numpy as np
env = gym.make("RopeSway-v0", plant={plant!r})
env.reset(seed=0)
env.step(np.zeros(1, np.float32))
t3 = time.perf_counter()
print(t2 - t1, t3 - t2)
"""


def first_step(src: Path | None, plant: str, cache: Path | None = None) -> tuple[float, float]:
    """A fresh process's ``import ropesway_gym`` after ``import gymnasium`` and its first make + reset + step (s),
    with numba's disk cache at ``cache`` (None: the default, warm)."""
    out = subprocess.run(
        [sys.executable, "-c", _FIRST.format(plant=plant)], env=_env(src, cache), capture_output=True, text=True,
        check=False,
    )  # fmt: skip
    if out.returncode:
        raise RuntimeError(f"the first-step probe failed:\n{out.stderr[-3000:]}")
    a, b = out.stdout.split()
    return float(a), float(b)


#: A zero-cost env with ``RopeSway-v0``'s spaces and episode length, registered as ``RopeSwayNull-v0`` when imported:
#: zoo's path on it is the floor of PPO's wall time whatever the env (:func:`ppo_wall`, ``path="null"``).
NULL_ENV = """
import gymnasium as gym
import numpy as np
import ropesway_gym  # noqa: F401

_like = gym.make("RopeSway-v0")

class NullEnv(gym.Env):
    observation_space, action_space = _like.observation_space, _like.action_space

    def __init__(self, **kwargs):
        self._zero = np.zeros(self.observation_space.shape, np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self._zero, {}

    def step(self, action):
        return self._zero, 0.0, False, False, {}

gym.register("RopeSwayNull-v0", entry_point=NullEnv, max_episode_steps=_like.spec.max_episode_steps)
"""


def ppo_wall(src: Path | None, path: str, timesteps: int, conf: Path) -> float:
    """Wall time (s) of ``timesteps`` steps of PPO on ``RopeSway-v0`` with the hyperparameters of ``conf``:
    ``path`` "zoo" (``rl_zoo3.train``, a DummyVecEnv of single envs), "native" (``ropesway_gym.rl.training``, the
    native vector env) or "null" (zoo's path on :data:`NULL_ENV` with ``RopeSway-v0``'s entry of ``conf``), in a
    fresh process under the package of ``src``."""
    import yaml

    with tempfile.TemporaryDirectory() as tmp:
        env = _env(src)
        env_id = "RopeSway-v0"
        if path == "null":
            Path(tmp, "ropesway_null.py").write_text(NULL_ENV)
            entry = yaml.safe_load(conf.read_text())[env_id]
            entry.pop("env_kwargs", None)
            conf = Path(tmp, "null.yml")
            conf.write_text(yaml.safe_dump({"RopeSwayNull-v0": entry}))
            env["PYTHONPATH"] = tmp + os.pathsep + env.get("PYTHONPATH", "")
            env_id, package = "RopeSwayNull-v0", "ropesway_null"
        else:
            package = "ropesway_gym"
        if path in ("zoo", "null"):
            cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", env_id, "--gym-packages",
                   package, "-conf", str(conf), "-n", str(timesteps), "--eval-freq", "-1", "-f", tmp,
                   "--seed", "0", "--num-threads", "1", "--log-interval", "-2", "--device", "cpu"]  # fmt: skip
        else:
            cmd = [sys.executable, "-m", "ropesway_gym.rl.training", "--algo", "ppo", "--env", "RopeSway-v0",
                   "--timesteps", str(timesteps), "--log-dir", tmp, "--no-progress"]  # fmt: skip
        t0 = time.perf_counter()
        out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False, cwd=tmp)
        wall = time.perf_counter() - t0
    if out.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{out.stderr[-3000:]}")
    return wall


def import_numba(src: Path | None) -> float:
    """A fresh process's ``import numba`` (s): the floor of the first step of any env that runs compiled code."""
    code = "import time; t0 = time.perf_counter(); import numba; print(time.perf_counter() - t0)"
    out = subprocess.run([sys.executable, "-c", code], env=_env(src), capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


if __name__ == "__main__" and sys.argv[1:2] == ["probe"]:
    seconds, rounds, sizes = float(sys.argv[2]), int(sys.argv[3]), [int(x) for x in sys.argv[4].split(",")]
    sys.path.remove(str(HERE.parent))  # this file's folder is not a package root
    print(json.dumps(_measure_in_process(seconds, rounds, sizes)))
