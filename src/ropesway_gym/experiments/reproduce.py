"""Reproduce section 4 ("Numerical example") of Benosman, "Semi-Active Control of the Sway Dynamics for
Elevator Ropes" (arXiv 1501.04317) with ``RopeSway-v0``.

Test 1 (free vibration, controller control_1_t) and test 2 (resonant disturbance, controller control_2_t),
each against the uncontrolled rope and a passive damper, with the env's sensor observation (laser sensors)
and the paper's ``observation="state"``; sweeps of what the paper does not give (damper position ``l_dp``,
sampling time ``dt``, decision period); an analytic frequency response to explain test 2's uncontrolled
amplitude. Writes PNG figures, ``reproduction.md`` and ``results.json`` to ``--out``.

    ropesway reproduce                # full run, ~2-3 min on 2 cores (python baselines/reproduce_paper.py too)
    ropesway reproduce --quick        # smoke run, ~10 s, to baselines/results_quick

A progress bar (stderr; ``--no-progress`` turns it off) and a line per finished run (stdout) show how it goes.
"""

from __future__ import annotations

import argparse
import functools
import json
import multiprocessing as mp
import os
import platform
import subprocess
import sys
import time
from collections.abc import Iterable, Iterator
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any, cast

import matplotlib

matplotlib.use("Agg")

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
from scipy.optimize import brentq
from tqdm import tqdm

from ropesway_gym._checks import writable_dir
from ropesway_gym._paths import REPO, RESULTS
from ropesway_gym.config import EnvConfig, ObservationMode
from ropesway_gym.control.policies import LyapunovReconstructionPolicy, make_reference
from ropesway_gym.evaluation.episodes import rollout
from ropesway_gym.excitation.scenarios import Episode, Scenario
from ropesway_gym.experiments.bench import command_line
from ropesway_gym.experiments.figures import apply_style, legend_below
from ropesway_gym.experiments.stamp import cpu_name
from ropesway_gym.params import DamperVelocity, RopeParams
from ropesway_gym.physics.disturbances import Harmonic
from ropesway_gym.physics.model import BoundaryMotion, RopeModel

apply_style()

# ----------------------------------------------------------------------------- the paper's numbers
PAPER = {
    "t1_unc_max": 1.5,  # m, "without control the rope sway reaches a maximum value of about 1.5 m"
    "t1_ratio": 0.5,  # "reduces the sway amplitude by half"
    "t1_peak_U": 40e3,  # N s/m, "bounded by a maximum value of 40 kN sec/m"
    "t2_unc": 8.4,  # m, steady-state maximum sway, uncontrolled
    "t2_ctrl": 2.4,  # m, steady-state maximum sway, controller control_2_t
}
C_P = {"free_vibration": 0.0, "resonant": 0.0315}  # N s/m^2: test 1 sets c_p = 0, test 2 uses Table 1
F_DIST = 0.08  # Hz, the paper's disturbance frequency
A_DIST = 0.2  # m, its amplitude
OBS_LABEL = {"sway": "sensor obs.", "state": "state obs. (paper)"}
POLICY_LABEL = {
    "zero": "no control",
    "control_1_t": "controller (control_1_t)",
    "control_2_t": "controller (control_2_t)",
    "constant": "passive damper",
}


# ----------------------------------------------------------------------------- one simulation
@dataclass(frozen=True)
class RunSpec:
    """One episode. ``frequency`` replaces the resonant scenario's 0.08 Hz when given."""

    scenario: str
    policy: str  # a name of ropesway_gym.control.policies.REFERENCES: zero | constant | control_1_t | control_2_t
    duration: float  # s
    seed: int = 0
    observation: ObservationMode = "sway"
    dt: float = 0.01
    decision: float = 0.1  # decision period, s (frame_skip = decision / dt)
    l_dp: float = 1.0
    damping: float = 0.0  # N s/m, for the passive damper
    frequency: float | None = None
    f2_ratio: float | None = None  # replaces eq. (BC_relation)'s f2 / f1 when given (a what-if)
    damper_velocity: DamperVelocity = "absolute"  # PDE (1) as printed, or "relative" to the car

    @property
    def frame_skip(self) -> int:
        k = round(self.decision / self.dt)
        if k < 1 or abs(k * self.dt - self.decision) > 1e-9:
            raise ValueError(f"decision period {self.decision} s is not a multiple of dt = {self.dt} s")
        return k

    @property
    def policy_kwargs(self) -> dict[str, float]:
        """The policy's arguments for ``ropesway_gym.control.policies.make_reference``, whose defaults are the
        paper's gains
        (test 1: u_max = 1e9 N s/m; test 2: u_max_p = 1e9, v_1max = v_2max = 1e5 N s/m, F_max = F~_max = 1)."""
        return {"damping": self.damping} if self.policy == "constant" else {}

    @property
    def steps(self) -> int:
        """Decisions in the episode."""
        return round(self.duration / self.decision)

    @property
    def cost(self) -> float:
        """Rough CPU cost: plant steps plus per-decision overhead."""
        return self.duration / self.dt + 3.0 * self.duration / self.decision


def make_config(spec: RunSpec) -> EnvConfig:
    """The env of one run: ``RopeSway-v0``'s defaults but for what the spec sets."""
    # params override the scenario's c_p: pass it
    params = RopeParams(
        l_dp=spec.l_dp, c_p=C_P[spec.scenario], damper_velocity=spec.damper_velocity, f2_over_f1=spec.f2_ratio
    )
    scenario: str | Scenario = spec.scenario
    if spec.frequency is not None:  # the resonant scenario at another frequency (the rope starts at rest)
        dist = Harmonic(amplitude=A_DIST, frequency=spec.frequency)
        scenario = Scenario(
            f"harmonic {spec.frequency:.4f} Hz",
            C_P["resonant"],
            lambda model, rng: Episode(np.zeros(model.n_modes), np.zeros(model.n_modes), dist),
            "paper test 2 at another frequency",
        )
    return EnvConfig(
        scenario=scenario, params=params, dt=spec.dt, frame_skip=spec.frame_skip, observation=spec.observation
    )


def simulate(spec: RunSpec) -> dict[str, Any]:
    """Run one episode; return the time series at the decision instants (t = 0 included)."""
    t0 = time.perf_counter()
    config = make_config(spec)
    keys = ("t", "sway_mid", "damping", "damping_cmd")
    r = rollout(make_reference(spec.policy, config, **spec.policy_kwargs), config, [spec.seed], spec.steps, keys)
    series = {k: np.concatenate([r.initial[k], r.traces[k][r.alive[:, 0], 0]]) for k in keys}
    return {
        "spec": spec,
        "t": series["t"],
        "sway": series["sway_mid"],
        "U": series["damping"],
        "U_cmd": series["damping_cmd"],
        "f_n": float(model_for(config.rope, config.n_modes).natural_frequencies[0]),
        "blowup": bool(r.terminated[0]),
        "wall": time.perf_counter() - t0,
    }


def describe(spec: RunSpec) -> str:
    """``scenario / policy`` and every setting that differs from its default (duration aside)."""
    label = f"{spec.scenario} / {POLICY_LABEL[spec.policy]}"
    for f in fields(spec)[3:]:  # after scenario, policy, duration
        v = getattr(spec, f.name)
        if v != f.default:
            text = kn(v) if f.name == "damping" else f"{v:.4g}" if isinstance(v, float) else v
            label += f", {f.name}={text}"
    return label


def _finished(todo: list[RunSpec], jobs: int) -> Iterator[dict[str, Any]]:
    """The result of each run as it finishes, in a pool of ``jobs`` processes if ``jobs`` > 1."""
    if jobs <= 1:
        yield from map(simulate, todo)
        return
    with mp.get_context("fork").Pool(jobs) as pool:
        yield from pool.imap_unordered(simulate, todo)


def run_all(
    specs: Iterable[RunSpec], jobs: int, progress: bool = True, desc: str = "runs"
) -> dict[RunSpec, dict[str, Any]]:
    """Simulate every spec. As each run finishes, a progress bar (stderr, unless not ``progress``) advances and
    a line (stdout) says what it found."""
    todo = sorted(set(specs), key=lambda s: -s.cost)  # longest first, for load balance
    res: dict[RunSpec, dict[str, Any]] = {}
    for r in tqdm(_finished(todo, jobs), desc=desc, total=len(todo), disable=not progress):
        res[r["spec"]] = r
        t, sway, U = r["t"], np.abs(r["sway"]), r["U"]
        tqdm.write(
            f"{describe(r['spec'])}: max sway {sway.max():.3g} m, final amplitude "
            f"{sway[t > t[-1] - 1.0 / r['f_n']].max():.3g} m, peak damping {kn(U.max())}, mean {kn(U[1:].mean())}"
            + (" (numerical blow-up)" if r["blowup"] else "")
        )
    return res


# ----------------------------------------------------------------------------- metrics
def envelope(t: np.ndarray, x: np.ndarray, period: float) -> np.ndarray:
    """Trailing running maximum of ``abs(x)`` over one period (NaN for the first period)."""
    dtd = t[1] - t[0]
    n = max(1, int(np.ceil(period / dtd)))
    a = np.abs(x)
    out = np.full_like(a, np.nan)
    if a.size >= n:
        out[n - 1 :] = np.lib.stride_tricks.sliding_window_view(a, n).max(axis=1)
    return out


def metrics(r: dict[str, Any], window: float) -> dict[str, float]:
    t, s, U = r["t"], r["sway"], r["U"]
    period = 1.0 / r["f_n"]
    env = envelope(t, s, period)
    end = t[-1]
    return {
        "max_sway": float(np.max(np.abs(s))),
        "final_amp": float(np.max(np.abs(s[t > end - period]))),  # amplitude over the last period
        "ss_max": float(np.max(np.abs(s[t > end - window]))),  # maximum over the final stretch
        "ss_prev": float(np.max(np.abs(s[(t > end - 2 * window) & (t <= end - window)]))),  # stretch before
        "peak_U": float(np.max(U)),
        "mean_U": float(np.mean(U[1:])),
        "peak_U_cmd": float(np.max(r["U_cmd"])),
        "env": env,
        "wall": r["wall"],
        "blowup": r["blowup"],
    }


def time_to_ratio(t: np.ndarray, env_ctrl: np.ndarray, ref_amp: float, ratio: float = 0.5) -> float:
    """First time from which the controlled envelope stays at or below ``ratio * ref_amp`` (NaN if never)."""
    ok = env_ctrl <= ratio * ref_amp
    ok[np.isnan(env_ctrl)] = False
    if not ok[-1]:
        return float("nan")
    bad = np.flatnonzero(~ok)
    return float(t[bad[-1] + 1]) if bad.size else float(t[0])


# ----------------------------------------------------------------------------- analytic steady state
@functools.lru_cache(maxsize=64)
def model_for(params: RopeParams, n_modes: int) -> RopeModel:
    return RopeModel(params, n_modes)


def steady_amplitude(
    params: RopeParams,
    f: float | np.ndarray,
    n_modes: int = 2,
    absolute: bool = False,
    amplitude: float = A_DIST,
    f2_ratio: float | None = None,
) -> np.ndarray | float:
    """Steady-state amplitude of the mid-rope sway for f1 = amplitude sin(2 pi f t), damper off.

    F(t) is linear in (f1, f1', f1''): its phasor is F(sin part) + i F(cos part); then
    q = (K - w^2 M + i w C)^-1 F. ``absolute`` adds the quasi-static line (u instead of w).
    ``f`` may be an array (one model is built for all frequencies). ``f2_ratio`` replaces eq. (BC_relation)'s
    f2 / f1 (a what-if for the paper's numbers).
    """
    r = params.f2_ratio if f2_ratio is None else f2_ratio
    m = model_for(params, n_modes)
    phi = m.mode_shapes(0.5 * params.l)
    freqs = np.atleast_1d(np.asarray(f, dtype=float))
    out = np.empty(freqs.size)
    for k, fk in enumerate(freqs):
        w = 2 * np.pi * fk
        a0, a2 = amplitude, -amplitude * w * w  # sin part: f1, f1''; cos part: f1'
        F_re, _ = m.forcing(BoundaryMotion(a0, 0.0, a2, r * a0, 0.0, r * a2))
        F_im, _ = m.forcing(BoundaryMotion(0.0, amplitude * w, 0.0, 0.0, r * amplitude * w, 0.0))
        q = np.linalg.solve(m.K - w * w * m.M + 1j * w * m.C, F_re + 1j * F_im)
        s = complex(phi @ q)
        if absolute:
            s += 0.5 * amplitude * (1.0 + r)  # (1 - xi) f1 + xi f2 at xi = 1/2, in phase with f1
        out[k] = abs(s)
    return float(out[0]) if np.ndim(f) == 0 else out


def resonance_peak(params: RopeParams, n_modes: int = 2, f2_ratio: float | None = None) -> tuple[float, float]:
    f_n = float(model_for(params, n_modes).natural_frequencies[0])
    fs = np.linspace(0.97 * f_n, 1.03 * f_n, 1201)
    a = np.asarray(steady_amplitude(params, fs, n_modes, f2_ratio=f2_ratio))
    i = int(np.argmax(a))
    return float(fs[i]), float(a[i])


def swapped_ratio(p: RopeParams) -> float:
    """f2 / f1 = sin(pi l / (2 H)): eq. (BC_relation) with the car's height H - l in place of the rope length l."""
    return float(np.sin(np.pi * p.l / (2.0 * p.H)))


def analysis_test2() -> dict[str, Any]:
    p = RopeParams(c_p=C_P["resonant"])
    out: dict[str, Any] = {}
    for n in (1, 2, 4, 10, 50):
        out[f"modes{n}"] = {
            "f_n": float(RopeModel(p, n).natural_frequencies[0]),
            "amp": steady_amplitude(p, F_DIST, n),
            "peak": resonance_peak(p, n),
        }
    out["absolute"] = steady_amplitude(p, F_DIST, 2, absolute=True)
    out["undamped"] = steady_amplitude(replace(p, c_p=0.0), F_DIST, 2)
    one_rope = replace(p, n_ropes=1)
    out["one_rope"] = {
        "f_n": float(RopeModel(one_rope, 2).natural_frequencies[0]),
        "amp": steady_amplitude(one_rope, F_DIST),
    }
    M_cs = brentq(lambda M: RopeModel(replace(p, M_cs=M), 2).natural_frequencies[0] - F_DIST, 0.0, 1.0e4)
    out["tuned"] = {"M_cs": M_cs, "amp": steady_amplitude(replace(p, M_cs=M_cs), F_DIST)}
    # BC_relation with l and H - l swapped: f2 = f1 sin(pi l / (2 H)) ~ f1, both rope ends move (almost) together
    r_sw = swapped_ratio(p)
    out["swapped"] = {
        "ratio": r_sw,
        **{f"amp{n}": steady_amplitude(p, F_DIST, n, f2_ratio=r_sw) for n in (1, 2, 50)},
        **{f"peak{n}": resonance_peak(p, n, f2_ratio=r_sw) for n in (1, 2, 50)},
    }
    out["f2_ratio"] = p.f2_ratio
    # c_p that would give the paper's 8.4 m at the (tuned) resonance
    out["cp_needed"] = brentq(
        lambda c: steady_amplitude(replace(p, M_cs=M_cs, c_p=c), F_DIST) - PAPER["t2_unc"], 1e-4, 0.0315
    )
    # frequency response for the figure
    fs = np.linspace(0.06, 0.10, 801)
    out["curve"] = {
        "f": fs,
        "2": steady_amplitude(p, fs, 2),
        "1": steady_amplitude(p, fs, 1),
        "50": steady_amplitude(p, fs, 50),
        "2sw": steady_amplitude(p, fs, 2, f2_ratio=r_sw),
    }
    return out


# ----------------------------------------------------------------------------- figures
def _save(fig: plt.Figure, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def running_minmax(
    t: np.ndarray, y: np.ndarray, window: float, npts: int = 600
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centred running minimum and maximum of y over ``window`` seconds, at ``npts`` instants: the envelope
    of a long oscillating signal, drawn as a band (small PNGs, no aliasing)."""
    n = max(1, round(float(window / (t[1] - t[0]))))
    n = min(n, y.size)
    win = np.lib.stride_tricks.sliding_window_view(y, n)  # window k is centred on sample k + n // 2
    k = np.unique(np.linspace(0, win.shape[0] - 1, npts).astype(int))
    return t[k + n // 2], win[k].min(axis=1), win[k].max(axis=1)


def plot_series(
    path: Path,
    title: str,
    runs: list[tuple[str, dict[str, Any], dict[str, Any]]],
    key: str,
    ylabel: str,
    scale: float = 1.0,
    xlim: tuple[float, float] | None = None,
) -> None:
    """Time series of ``key`` for several runs: lines on a zoom, min/max bands over a whole long run."""
    fig, ax = plt.subplots(figsize=(9, 3.6))
    for label, r, style in runs:
        t, y = r["t"], r[key] / scale
        if xlim is not None:
            keep = (t >= xlim[0]) & (t <= xlim[1])
            ax.plot(t[keep], y[keep], label=label, **style)
            continue
        tb, lo, hi = running_minmax(t, y, 1.0 / r["f_n"])
        if style.get("ls") in ("--", ":"):  # outline only, so the bands below stay visible
            ax.plot(tb, hi, label=label, **style)
            ax.plot(tb, lo, **style)
        else:
            ax.fill_between(tb, lo, hi, color=style["color"], alpha=0.45 if style["lw"] < 1 else 0.7, lw=0, label=label)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title + ("" if xlim is not None else " (envelope: min/max over one period)"))
    legend_below(fig, ax, ncol=len(runs))
    if xlim is not None:
        ax.set_xlim(*xlim)
    _save(fig, path)


def plot_sway(path: Path, title: str, runs: list[tuple[str, dict[str, Any], dict[str, Any]]], xlim=None) -> None:
    plot_series(path, title, runs, "sway", "sway at y = 195 m (m)", 1.0, xlim)


def plot_damping(path: Path, title: str, runs: list[tuple[str, dict[str, Any], dict[str, Any]]], xlim=None) -> None:
    plot_series(path, title, runs, "U", "damping coefficient U (kN s/m)", 1e3, xlim)


def plot_frequency_response(path: Path, an: dict[str, Any]) -> None:
    c = an["curve"]
    fig, ax = plt.subplots(figsize=(10, 3.8))
    ax.semilogy(c["f"], c["2"], label="2-mode plant (env, paper's plant)", lw=1.8)
    ax.semilogy(c["f"], c["1"], label="1-mode model (paper's design model)", lw=1.0, ls="--")
    ax.semilogy(c["f"], c["50"], label="50 modes (converged)", lw=1.0, ls=":")
    ax.semilogy(c["f"], c["2sw"], label="2 modes, f2 = sin(pi l / 2H) f1 ~ f1 (hypothesis)", lw=1.0, color="C4")
    ax.axvline(F_DIST, color="k", lw=0.8)
    ax.axhline(PAPER["t2_unc"], color="r", lw=0.8, ls="--", label=f"paper, uncontrolled: {PAPER['t2_unc']} m")
    ax.set_xlabel("disturbance frequency (Hz), f1 = 0.2 sin(2 pi f t) m")
    ax.set_ylabel("steady sway amplitude at 195 m (m)")
    ax.set_title("Uncontrolled steady state vs disturbance frequency (c_p = 0.0315)")
    ax.grid(alpha=0.3, which="both")
    legend_below(fig, ax, ncol=3)
    _save(fig, path)


# ----------------------------------------------------------------------------- markdown helpers
def fmt(x: float, digits: int = 3, unit: str = "") -> str:
    if x is None or not np.isfinite(x):
        return "never"
    return f"{x:.{digits}g}{unit}"


def kn(x: float) -> str:
    v = x / 1e3
    return f"{v:.0f} kN s/m" if abs(v) >= 1000 else f"{v:.3g} kN s/m"


def stats(values: list[float], unit: str = "", scale: float = 1.0, digits: int = 3) -> str:
    """'mean (min-max, n seeds)' or a single value."""
    v = np.asarray(values, dtype=float) / scale
    if not np.all(np.isfinite(v)):
        n_bad = int(np.sum(~np.isfinite(v)))
        return f"not reached in {n_bad} of {v.size} runs" if n_bad < v.size else "not reached"
    if v.size == 1:
        return f"{v[0]:.{digits}g}{unit} (1 seed)"
    if np.ptp(v) == 0:
        return f"{v[0]:.{digits}g}{unit} ({v.size} seeds, identical)"
    return f"{v.mean():.{digits}g}{unit} ({v.min():.{digits}g}-{v.max():.{digits}g}, {v.size} seeds)"


def near(target: float, values: list[float]) -> str:
    """Verdict on how close ``values`` come to the paper's ``target``."""
    lo, hi = min(values), max(values)
    if lo <= target <= hi:
        return f"**brackets the paper's {target:g} m**"
    worst = max(abs(v / target - 1) for v in values)
    return f"within {100 * worst:.0f}% of the paper's {target:g} m" + (" (**close**)" if worst < 0.1 else "")


def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def git_state() -> str:
    try:
        root = REPO
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "src"], cwd=root, capture_output=True, text=True)
        return head.stdout.strip() + (" (src/ has uncommitted changes)" if dirty.stdout.strip() else "")
    except OSError:
        return "unknown"


# ----------------------------------------------------------------------------- stage 1: the runs to make
OBS_MODES = ("sway", "state")
CTRL = {"free_vibration": "control_1_t", "resonant": "control_2_t"}  # each test's controller


@dataclass(frozen=True)
class Plan:
    """Durations (s), seeds and swept values: the full run, or a seconds-long smoke run (``quick``)."""

    quick: bool
    T1: float  # test 1
    T2: float  # test 2
    W2: float  # test 2's final stretch, for its steady-state maximum
    seeds: tuple[int, ...]
    ldps: tuple[float, ...]
    dts: tuple[float, ...]
    decisions: tuple[float, ...]

    @classmethod
    def make(cls, quick: bool) -> Plan:
        if quick:
            return cls(True, 20.0, 30.0, 8.0, (0,), (0.5, 1.0), (0.01, 0.02), (0.1, 0.2))
        return cls(False, 600.0, 1200.0, 200.0, (0, 1, 2), (0.5, 1.0, 2.0), (0.005, 0.01, 0.02), (0.01, 0.05, 0.1, 0.2))

    def window(self, scenario: str) -> float:
        """The final stretch over which a run's steady-state maximum is taken."""
        return min(100.0, self.T1 / 4) if scenario == "free_vibration" else self.W2

    def S(self, scen: str, pol: str, **kw: Any) -> RunSpec:
        """A run of the plan: ``scen``'s duration."""
        return RunSpec(scen, pol, self.T1 if scen == "free_vibration" else self.T2, **kw)


@dataclass(frozen=True)
class Specs:
    """The runs that depend on no other run (phase 1), by what they are for."""

    main: list[RunSpec]  # the two tests: no control, and the controllers on every seed and observation
    natural: list[RunSpec]  # no control and control_2_t with the disturbance on the plant's resonance peak
    hyp: list[RunSpec]  # f2 ~ f1 at its resonance: no control, then control_2_t, control_1_t for each damper velocity
    rel2: list[RunSpec]  # control_2_t, control_1_t with a relative-velocity damper at the stated conditions
    sweeps: dict[str, list[RunSpec]]  # l_dp, dt and decision period
    f_peak: float  # Hz, the 2-mode plant's resonance peak
    f_sw: float  # Hz, the peak with f2 ~ f1

    def all(self) -> list[RunSpec]:
        return self.main + self.natural + self.hyp + self.rel2 + [s for v in self.sweeps.values() for s in v]


def phase1_specs(plan: Plan) -> Specs:
    S, seeds = plan.S, plan.seeds
    main_specs: list[RunSpec] = [S("free_vibration", "zero"), S("resonant", "zero")]
    for o in OBS_MODES:
        for sd in seeds:
            main_specs += [
                S("free_vibration", "control_1_t", observation=o, seed=sd),
                S("resonant", "control_2_t", observation=o, seed=sd),
            ]
        main_specs.append(S("resonant", "control_1_t", observation=o, seed=seeds[0]))  # comparison only: one seed
    f_peak = resonance_peak(RopeParams(c_p=C_P["resonant"]))[0]
    natural = [S("resonant", p, frequency=f_peak) for p in ("zero", "control_2_t")]
    r_sw = swapped_ratio(RopeParams())
    f_sw = resonance_peak(RopeParams(c_p=C_P["resonant"]), 2, f2_ratio=r_sw)[0]
    hyp = [S("resonant", "zero", frequency=f_sw, f2_ratio=r_sw)] + [
        S("resonant", p, frequency=f_sw, f2_ratio=r_sw, damper_velocity=dv)
        for dv in ("absolute", "relative")
        for p in ("control_2_t", "control_1_t")
    ]
    rel2 = [S("resonant", p, damper_velocity="relative") for p in ("control_2_t", "control_1_t")]
    sweeps: dict[str, list[RunSpec]] = {"l_dp": [], "dt": [], "decision": []}
    for scen in ("free_vibration", "resonant"):
        for o in OBS_MODES:
            sweeps["l_dp"] += [S(scen, CTRL[scen], observation=o, l_dp=v) for v in plan.ldps]
            sweeps["dt"] += [S(scen, CTRL[scen], observation=o, dt=v) for v in plan.dts]
            sweeps["decision"] += [S(scen, CTRL[scen], observation=o, decision=v) for v in plan.decisions]
    return Specs(main_specs, natural, hyp, rel2, sweeps, f_peak, f_sw)


def passive_specs(plan: Plan, m1: dict[RunSpec, dict[str, Any]]) -> list[RunSpec]:
    """Phase 2: passive dampers at the controllers' mean damping (and at test 1's peak), from phase 1's metrics."""
    S, sd0 = plan.S, plan.seeds[0]
    lyap1 = S("free_vibration", "control_1_t", observation="sway", seed=sd0)
    rec2 = S("resonant", "control_2_t", observation="sway", seed=sd0)
    return [
        S("free_vibration", "constant", damping=round(m1[lyap1]["mean_U"], -1)),
        S("free_vibration", "constant", damping=round(m1[lyap1]["peak_U"], -1)),
        S("resonant", "constant", damping=round(m1[rec2]["mean_U"], -1)),
    ]


# ----------------------------------------------------------------------------- stage 3: metrics
@dataclass
class Study:
    """Everything the figures and the report read: the plan and its runs, each run's metrics, the analysis."""

    plan: Plan
    specs: Specs
    passive: list[RunSpec]
    res: dict[RunSpec, dict[str, Any]]
    M: dict[RunSpec, dict[str, Any]] = field(init=False)
    an: dict[str, Any] = field(init=False)

    def __post_init__(self) -> None:
        self.M = {s: metrics(r, self.plan.window(s.scenario)) for s, r in self.res.items()}
        self.an = analysis_test2()
        S, sd0 = self.plan.S, self.plan.seeds[0]
        self.z1, self.z2 = S("free_vibration", "zero"), S("resonant", "zero")
        self.unc1 = self.M[self.z1]["max_sway"]  # test 1's uncontrolled maximum
        self.f_n = float(RopeModel(RopeParams(c_p=C_P["resonant"]), 2).natural_frequencies[0])
        self.c1s = S("free_vibration", "control_1_t", seed=sd0)  # test 1, control_1_t, sensor obs., first seed
        self.c1x = S("free_vibration", "control_1_t", observation="state", seed=sd0)
        self.c2s = S("resonant", "control_2_t", seed=sd0)  # test 2, control_2_t, sensor obs., first seed
        self.c2x = S("resonant", "control_2_t", observation="state", seed=sd0)
        self.l2 = S("resonant", "control_1_t", seed=sd0)
        #: The settings used, read back from the configuration of a run at the defaults.
        self.env = make_config(S("resonant", "zero"))

    def t_half(self, spec: RunSpec) -> float:
        return time_to_ratio(self.res[spec]["t"], self.M[spec]["env"], self.unc1)

    def over_seeds(self, scen: str, pol: str, o: str, key: str | None = None, fn: Any = None) -> list[float]:
        vals = []
        for sd in self.plan.seeds:
            sp = self.plan.S(scen, pol, observation=o, seed=sd)
            if sp in self.M:  # some comparison runs use the first seed only
                vals.append(fn(sp) if fn is not None else self.M[sp][str(key)])
        return vals

    def seedrow(
        self, q: str, paper: str, scen: str, pol: str, key: str, reason: str, unit: str = " m", scale: float = 1.0
    ) -> list[list[str]]:
        return [
            [
                f"{q}, {OBS_LABEL[o]}",
                paper,
                stats(self.over_seeds(scen, pol, o, key), unit, scale),
                reason if o == "sway" else "",
            ]
            for o in OBS_MODES
        ]


# ----------------------------------------------------------------------------- stage 4: figures
def figures(st: Study, out: Path) -> list[str]:
    """The PNG figures of both tests and the frequency response; their names."""
    res, T1, T2 = st.res, st.plan.T1, st.plan.T2
    thin = {"color": "0.55", "lw": 0.7}
    bold = {"color": "C0", "lw": 1.8}
    alt = {"color": "C1", "lw": 0.9, "ls": "--"}
    pas = {"color": "C2", "lw": 0.9, "ls": ":"}
    zoom1 = (0.0, min(T1, 60.0))
    zoom1b = (max(0.0, T1 - 60.0), T1)
    zoom2 = (max(0.0, T2 - 60.0), T2)
    runs1 = [
        ("no control", res[st.z1], thin),
        ("control_1_t, sensor obs.", res[st.c1s], bold),
        ("control_1_t, state obs.", res[st.c1x], alt),
    ]
    t1title = "Test 1: free vibration, q(0)=20, q_dot(0)=5, c_p=0, u_max=1e9, l_dp=1 m"
    plot_sway(out / "test1_sway.png", t1title, runs1)
    plot_sway(out / "test1_sway_zoom.png", t1title + " (zoom, end of run)", runs1, zoom1b)
    plot_damping(out / "test1_damping.png", "Test 1: output of controller (control_1_t)", runs1[1:])
    plot_damping(out / "test1_damping_zoom.png", "Test 1: output of controller (control_1_t), zoom", runs1[1:], zoom1)
    runs2 = [
        ("no control", res[st.z2], thin),
        ("control_2_t, sensor obs.", res[st.c2s], bold),
        ("control_2_t, state obs.", res[st.c2x], alt),
        ("control_1_t, sensor obs.", res[st.l2], pas),
    ]
    t2title = "Test 2: f1 = 0.2 sin(2 pi 0.08 t), c_p = 0.0315, l_dp = 1 m"
    plot_sway(out / "test2_sway.png", t2title, runs2)
    plot_sway(out / "test2_sway_zoom.png", t2title + " (zoom, steady state)", runs2, zoom2)
    plot_damping(out / "test2_damping.png", "Test 2: output of controller (control_2_t)", runs2[1:])
    plot_damping(out / "test2_damping_zoom.png", "Test 2: output of controllers, zoom (steady state)", runs2[1:], zoom2)
    natural = st.specs.natural
    nat = [("no control", res[natural[0]], thin), ("control_2_t, sensor obs.", res[natural[1]], bold)]
    plot_sway(out / "test2_natural_freq_sway.png", f"Test 2 at the plant's resonance, {st.specs.f_peak:.4f} Hz", nat)
    plot_frequency_response(out / "test2_frequency_response.png", st.an)
    return sorted(p.name for p in out.glob("test[12]_*.png"))  # its own, not the other studies' in the same folder


# ----------------------------------------------------------------------------- stage 5: report
def header_section(st: Study, cmd: str, jobs: int, wall: float) -> list[str]:
    E, plan = st.env, st.plan
    P2 = E.rope
    cutoff = E.cutoff_hz if E.cutoff_hz is not None else float("inf")
    return [
        "# Reproduction of Benosman (arXiv 1501.04317), section 4, with RopeSway-v0",
        "",
        "Generated by `ropesway reproduce` (`ropesway_gym.experiments.reproduce`); it computes every number below.",
        "",
        f"- Command: `{cmd}`"
        + (" (**quick smoke run: short episodes, numbers not meaningful**)" if plan.quick else ""),
        f"- Seeds: {', '.join(map(str, plan.seeds))} (the seed drives the measurement noise only; the uncontrolled "
        "and passive runs do not depend on it). Several seeds: mean (min-max).",
        f"- Durations: test 1 {plan.T1:g} s, test 2 {plan.T2:g} s; test 2 steady state = maximum |sway| over the "
        f"final {plan.W2:g} s (the rope's damping time constant 2 rho / c_p is {2 * P2.rho / P2.c_p:.0f} s).",
        f"- Plant: {E.n_modes} modes, per-rope car mass (f_1 = {st.f_n:.4f} Hz), dt = {E.dt:g} s, decision "
        f"period {E.decision_period:g} s (frame_skip {E.frame_skip}), delay {E.delay_steps} samples, "
        f"{cutoff:.3g} Hz actuator filter, +-{100 * E.noise_level:g} cm {E.noise} noise, "
        f"l_dp = {P2.l_dp:g} m (unless swept), controllers designed on 1 mode as in the paper.",
        f"- Observations: *sensor* = env default ({len(E.positions)} laser sensors at "
        f"{'/'.join(f'{y:g}' for y in E.positions)} m, q by least squares, q_dot by a quadratic fit over the last "
        f"{E.n_history} decisions); *state* = the paper's variant (noise on the fed-back q, q_dot).",
        f"- Machine: {os.cpu_count()}-core CPU ({cpu_name()}), Python {platform.python_version()}, "
        f"numpy {np.__version__}, gymnasium {gym.__version__}; {jobs} worker processes; "
        f"src at git {git_state()}.",
        f"- Wall time: {wall:.0f} s for {len(st.res)} episodes "
        f"({sum(r['wall'] for r in st.res.values()):.0f} s of CPU in the workers).",
        "",
        "## Paper vs ours",
        "",
    ]


def test1_rows(st: Study) -> list[list[str]]:
    M, T1, unc1, seeds = st.M, st.plan.T1, st.unc1, st.plan.seeds
    p0 = RopeParams(c_p=0.0)
    m_free = RopeModel(p0, 2)
    w1 = 2 * np.pi * float(m_free.natural_frequencies[0])
    phi_mid = float(m_free.mode_shapes(0.5 * p0.l)[0])
    a0_formula = np.hypot(20.0, 5.0 / w1) * phi_mid
    C11 = {v: float(RopeModel(RopeParams(l_dp=v, c_p=0.0), 1).C_tilde[0, 0]) for v in (0.5, 1.0, 2.0)}
    unc1_env = M[st.z1]["env"][~np.isnan(M[st.z1]["env"])]
    ratio1 = {
        o: [M[st.plan.S("free_vibration", "control_1_t", observation=o, seed=sd)]["final_amp"] / unc1 for sd in seeds]
        for o in OBS_MODES
    }
    th = {o: st.over_seeds("free_vibration", "control_1_t", o, fn=st.t_half) for o in OBS_MODES}
    rows: list[list[str]] = [
        [
            "T1: max sway at 195 m, no control",
            f"about {PAPER['t1_unc_max']} m",
            f"{unc1:.3g} m",
            f"q(0) = 20 alone gives {20 * phi_mid:.3g} m; with q_dot(0) = 5 the free amplitude is "
            f"sqrt(20^2 + (5/w_1)^2) phi_1(l/2) = {a0_formula:.3g} m. Envelope constant within "
            f"{unc1_env.min():.4g}-{unc1_env.max():.4g} m (c_p = 0, energy-conserving integrator).",
        ],
    ]
    rows += [
        [
            f"T1: amplitude ratio controlled / uncontrolled after {T1:g} s, {OBS_LABEL[o]}",
            f"{PAPER['t1_ratio']} ('by half')",
            stats(ratio1[o]),
            "The paper gives no time axis; see the next row for when half is reached." if o == "sway" else "",
        ]
        for o in OBS_MODES
    ]
    rows += [
        [
            f"T1: time when the amplitude stays below half the uncontrolled one, {OBS_LABEL[o]}",
            "not given",
            stats(th[o], " s"),
            "One-period running maximum of abs(sway) vs 0.5 x the uncontrolled maximum." if o == "sway" else "",
        ]
        for o in OBS_MODES
    ]
    peak_off = abs(np.mean(st.over_seeds("free_vibration", "control_1_t", "sway", "peak_U")) / PAPER["t1_peak_U"] - 1)
    rows += st.seedrow(
        "T1: peak damping, control_1_t",
        f"{PAPER['t1_peak_U'] / 1e3:g} kN s/m",
        "free_vibration",
        "control_1_t",
        "peak_U",
        f"l_dp is not in the paper; U scales with C~_11 = phi_1(l - l_dp)^2 ~ l_dp^2 (C~_11 = {C11[0.5]:.3g}, "
        f"{C11[1.0]:.3g}, {C11[2.0]:.3g} 1/m for l_dp = 0.5, 1, 2 m). l_dp = 1 m is within "
        f"{100 * peak_off:.0f}% of the paper; see the l_dp sweep.",
        " kN s/m",
        1e3,
    )
    rows += st.seedrow(
        "T1: mean damping, control_1_t", "not given", "free_vibration", "control_1_t", "mean_U", "", " kN s/m", 1e3
    )
    pasv1m, pasv1p, _ = st.passive
    rows += [
        [
            f"T1: amplitude ratio after {T1:g} s, passive damper U = {kn(pasv1m.damping)} (control_1_t's mean)",
            "-",
            f"{M[pasv1m]['final_amp'] / unc1:.3g}",
            "Passive baseline at the same mean damping (remark after Theorem 1: a constant U also converges).",
        ],
        [
            f"T1: amplitude ratio after {T1:g} s, passive damper U = {kn(pasv1p.damping)} (control_1_t's peak)",
            "-",
            f"{M[pasv1p]['final_amp'] / unc1:.3g}",
            "On the 2-mode plant more damping always helps up to ~1e6 N s/m (physics notes, section 2).",
        ],
    ]
    return rows


def test2_rows(st: Study) -> list[list[str]]:
    M, an, z2, f_n, natural = st.M, st.an, st.z2, st.f_n, st.specs.natural
    rec_pol = cast(LyapunovReconstructionPolicy, make_reference("control_2_t", st.env))
    pasv2 = st.passive[2]
    rows = [
        [
            "T2: steady max sway, no control",
            f"{PAPER['t2_unc']} m",
            f"{M[z2]['ss_max']:.3g} m (transient max {M[z2]['max_sway']:.3g} m)",
            f"Analytic steady state on this plant {an['modes2']['amp']:.3g} m. 0.08 Hz is "
            f"{100 * (F_DIST / f_n - 1):.1f}% above f_1 = {f_n:.4f} Hz; detuning caps the response "
            f"(even with c_p = 0: {an['undamped']:.3g} m). At the resonance peak ({an['modes2']['peak'][0]:.4f} Hz) "
            f"{an['modes2']['peak'][1]:.3g} m. See 'Why not 8.4 m'.",
        ]
    ]
    rows += st.seedrow(
        "T2: steady max sway, control_2_t",
        f"{PAPER['t2_ctrl']} m",
        "resonant",
        "control_2_t",
        "ss_max",
        "Starts from a smaller uncontrolled response (previous row); the relative reduction is the comparable figure.",
    )
    for o in OBS_MODES:
        v = [
            M[st.plan.S("resonant", "control_2_t", observation=o, seed=sd)]["ss_max"] / M[z2]["ss_max"]
            for sd in st.plan.seeds
        ]
        rows.append(
            [
                f"T2: ratio controlled / uncontrolled, control_2_t, {OBS_LABEL[o]}",
                f"{PAPER['t2_ctrl'] / PAPER['t2_unc']:.3g}",
                stats(v),
                f"control_2_t acts like a constant ~{kn(M[st.c2s]['mean_U'])} damper here (see Checks); from a "
                "resonant uncontrolled response the ratio is smaller (next row)."
                if o == "sway"
                else "",
            ]
        )
    rows += [
        [
            f"T2 at the plant's resonance peak ({st.specs.f_peak:.4f} Hz): no control / control_2_t, sensor obs.",
            f"{PAPER['t2_unc']} m / {PAPER['t2_ctrl']} m",
            f"{M[natural[0]]['ss_max']:.3g} m / {M[natural[1]]['ss_max']:.3g} m "
            f"(ratio {M[natural[1]]['ss_max'] / M[natural[0]]['ss_max']:.3g})",
            "Disturbance moved onto the 2-mode plant's resonance, the paper's stated intent ('equal to the first "
            "resonance frequency').",
        ],
    ]
    rows += st.seedrow(
        "T2: peak damping, control_2_t",
        "not given",
        "resonant",
        "control_2_t",
        "peak_U",
        "Bounded by u_max_p + v_1max + v_2max (clipped at c_max); v_1 and v_2 saturate at "
        f"{kn(rec_pol.v1_max)} each for most of each cycle (test2_damping_zoom.png).",
        " kN s/m",
        1e3,
    )
    rows += st.seedrow(
        "T2: mean damping, control_2_t", "not given", "resonant", "control_2_t", "mean_U", "", " kN s/m", 1e3
    )
    rows += st.seedrow(
        "T2: steady max sway, control_1_t (for comparison)", "-", "resonant", "control_1_t", "ss_max", ""
    )
    rows += st.seedrow("T2: peak damping, control_1_t", "-", "resonant", "control_1_t", "peak_U", "", " kN s/m", 1e3)
    rows.append(
        [
            f"T2: steady max sway, passive damper U = {kn(pasv2.damping)} (control_2_t's mean)",
            "-",
            f"{M[pasv2]['ss_max']:.3g} m",
            "The remark after Theorem 2 warns a constant U might destabilise; on this linear plant it cannot "
            "(constant coefficients, dissipative), it only changes the forced response.",
        ]
    )
    return rows


def model_rows(a: dict[str, Any]) -> list[list[str]]:
    """Frequency and amplitude of the uncontrolled test 2 by number of modes."""
    hrows = []
    for n in (1, 2, 4, 10, 50):
        d = a[f"modes{n}"]
        note = {1: "the paper's design model", 2: "the paper's (and env's) plant", 50: "converged"}.get(n, "")
        hrows.append(
            [
                f"{n} mode{'s' if n > 1 else ''}" + (f" ({note})" if note else ""),
                f"{d['f_n']:.4f}",
                f"{d['amp']:.3g}",
                f"{d['peak'][1]:.3g} at {d['peak'][0]:.4f} Hz",
            ]
        )
    return hrows


def hypothesis_rows(a: dict[str, Any]) -> list[list[str]]:
    """Hypotheses for the paper's 8.4 m, each with its amplitude and verdict."""
    sw = a["swapped"]
    return [
        ["as stated (0.08 Hz, c_p = 0.0315)", f"{a['modes2']['amp']:.3g}", "our number"],
        [
            "no rope damping at all (c_p = 0), 0.08 Hz",
            f"{a['undamped']:.3g}",
            "0.08 Hz is off resonance: no damping value reaches 8.4 m",
        ],
        [
            "absolute displacement u instead of w",
            f"{a['absolute']:.3g}",
            f"the quasi-static line changes it by {a['absolute'] - a['modes2']['amp']:+.2g} m",
        ],
        [
            f"all the car on one rope (f_1 = {a['one_rope']['f_n']:.3f} Hz)",
            f"{a['one_rope']['amp']:.2g}",
            "far from resonance",
        ],
        [
            f"1-mode model as plant (f_1 = {a['modes1']['f_n']:.4f} Hz)",
            f"{a['modes1']['amp']:.3g}",
            f"closer to resonance, still {PAPER['t2_unc'] / a['modes1']['amp']:.2g}x short",
        ],
        [
            f"exact tuning: M_cs = {a['tuned']['M_cs']:.0f} kg puts f_1 at 0.08 Hz",
            f"{a['tuned']['amp']:.3g}",
            "the best the stated c_p allows",
        ],
        [
            f"f2 = sin(pi l / 2H) f1 = {sw['ratio']:.3f} f1 (BC_relation with l and H - l swapped) instead "
            f"of {a['f2_ratio']:.3f} f1, 0.08 Hz",
            f"{sw['amp2']:.3g}",
            "both rope ends move together: about twice the forcing; still detuned",
        ],
        [
            "same f2, at the resonance peak: 1 / 2 / 50 modes",
            f"{sw['peak1'][1]:.3g} / {sw['peak2'][1]:.3g} / {sw['peak50'][1]:.3g}",
            near(PAPER["t2_unc"], [sw["peak1"][1], sw["peak2"][1], sw["peak50"][1]]),
        ],
        ["same f2, 1-mode model as plant, 0.08 Hz", f"{sw['amp1']:.3g}", near(PAPER["t2_unc"], [sw["amp1"]])],
        [
            "peak-to-peak of the tuned response",
            f"{2 * a['tuned']['amp']:.3g}",
            "same order, but test 1's 1.5 m is an amplitude, not peak-to-peak",
        ],
        [
            "tuned, and c_p lowered until 8.4 m",
            f"{PAPER['t2_unc']:g}",
            f"needs c_p = {a['cp_needed']:.3g} N s/m^2 ({a['cp_needed'] / 0.0315:.2f} x Table 1)",
        ],
    ]


def why_not_section(st: Study) -> list[str]:
    """Why test 2's uncontrolled sway is not the paper's 8.4 m: the analytic response, hypotheses, simulations."""
    a, M, z2, W2, sd0 = st.an, st.M, st.z2, st.plan.W2, st.plan.seeds[0]
    hyp, rel2 = st.specs.hyp, st.specs.rel2
    m2 = RopeModel(RopeParams(), 2)
    phi_ratio_d = float(m2.mode_shapes(m2.params.y_d)[0] / m2.mode_shapes(0.5 * m2.params.l)[0])
    return [
        "## Why not 8.4 m (test 2, uncontrolled)",
        "",
        "Analytic steady-state amplitude at mid-rope, damper off, f1 = 0.2 sin(2 pi f t) (frequency response of "
        "the Galerkin model; see `test2_frequency_response.png`). The time-domain run confirms the 2-mode value: "
        f"{M[z2]['ss_max']:.4g} m simulated vs {a['modes2']['amp']:.4g} m analytic; drift between the last two "
        f"{W2:g} s stretches {abs(M[z2]['ss_max'] - M[z2]['ss_prev']):.1e} m.",
        "",
        table(["model", "f_1 (Hz)", "amplitude at 0.08 Hz (m)", "resonance peak (m)"], model_rows(a)),
        "",
        "Hypotheses for the paper's 8.4 m (2-mode plant unless stated):",
        "",
        table(["hypothesis", "amplitude (m)", "verdict"], hypothesis_rows(a)),
        "",
        "Conclusion: with Table 1's parameters and 0.08 Hz, a consistent 2-mode model gives "
        f"{a['modes2']['amp']:.2g} m (converged model {a['modes50']['amp']:.2g} m). The paper's 8.4 m needs the "
        "disturbance on the resonance "
        f"(which the paper says it intended) *and* about {PAPER['t2_unc'] / a['tuned']['amp']:.2g}x less damping or "
        "more forcing than the stated model gives (e.g. a smaller effective c_p, or a larger forcing such as "
        "both rope ends moving with f1); the paper does not say which. The controlled "
        "figure should be compared as a ratio.",
        "",
        "The one single change found that lands on 8.4 m is f2 ~ f1 (both ends of the rope moving with the "
        "building's top) with the disturbance on the resonance. It is only a hypothesis: the paper's text defines "
        "f2 = f1 sin(pi (H - l) / 2H), i.e. f2 = f1 for a rope of length 0. Simulated in the env (boundary motion "
        f"overridden, 2 modes, {st.specs.f_sw:.4f} Hz, sensor obs., seed {sd0}, steady max over the final {W2:g} s):",
        "",
        table(
            ["damper", "no control", "control_2_t", "control_1_t", "control_2_t: mean / peak damping"],
            [
                [
                    f"{dv} velocity" + (" (PDE (1), env default)" if dv == "absolute" else " (mounted on the car)"),
                    f"{M[hyp[0]]['ss_max']:.3g} m",
                    f"{M[hs[0]]['ss_max']:.3g} m",
                    f"{M[hs[1]]['ss_max']:.3g} m",
                    f"{kn(M[hs[0]]['mean_U'])} / {kn(M[hs[0]]['peak_U'])}",
                ]
                for dv, hs in (("absolute", hyp[1:3]), ("relative", hyp[3:5]))
            ]
            + [["paper", f"{PAPER['t2_unc']:g} m", f"{PAPER['t2_ctrl']:g} m", "-", "not given"]],
        ),
        "",
        "With the absolute-velocity damper and both rope ends moving, the term F~ U of (ODE_model) is a forcing "
        "proportional to U: the controllers raise U to c_max, and on 2 global modes, which are tiny at the damper "
        "(phi_1(y_d) / phi_1(l/2) = "
        f"{phi_ratio_d:.1e}), "
        "holding the damper point still in absolute terms needs a huge modal amplitude. So the hypothesis fits "
        "the paper's uncontrolled 8.4 m, and its controlled 2.4 m only with a damper that acts on the velocity "
        "relative to the car (or without the F~ U term).",
        "",
        "At the stated conditions (0.08 Hz, f2 = "
        f"{a['f2_ratio']:.3f} f1), for comparison: relative-velocity damper, sensor obs., seed "
        f"{sd0}: control_2_t {M[rel2[0]]['ss_max']:.3g} m, control_1_t {M[rel2[1]]['ss_max']:.3g} m "
        f"(absolute: {M[st.plan.S('resonant', 'control_2_t', seed=sd0)]['ss_max']:.3g} m and "
        f"{M[st.plan.S('resonant', 'control_1_t', seed=sd0)]['ss_max']:.3g} m).",
        "",
    ]


def sweep_rows(st: Study, key: str, values: tuple[float, ...], label: Any, extra: Any = None) -> list[list[str]]:
    """One row per swept value: each test's controller, on each observation."""
    rws = []
    for v in values:
        row = [label(v)]
        for scen in ("free_vibration", "resonant"):
            for o in OBS_MODES:
                sp = next(
                    s
                    for s in st.specs.sweeps[key]
                    if s.scenario == scen and s.observation == o and getattr(s, key) == v
                )
                mm = st.M[sp]
                if scen == "free_vibration":
                    row.append(
                        f"{kn(mm['peak_U'])}, ratio {mm['final_amp'] / st.unc1:.3g}, "
                        f"t_half {fmt(st.t_half(sp), 3, ' s')}"
                    )
                else:
                    row.append(f"{mm['ss_max']:.3g} m, peak {kn(mm['peak_U'])}")
        rws.append(row + (extra(v) if extra else []))
    return rws


def sweeps_section(st: Study) -> list[str]:
    E, plan = st.env, st.plan
    hdr = ["value"] + [
        f"{'T1 control_1_t' if s == 'free_vibration' else 'T2 control_2_t'}, {OBS_LABEL[o]}"
        for s in ("free_vibration", "resonant")
        for o in OBS_MODES
    ]
    return [
        "## Sweeps of what the paper does not give",
        "",
        f"Seed {plan.seeds[0]}. T1 cells: peak damping, amplitude ratio (last period / uncontrolled) after "
        f"{plan.T1:g} s, time from which the amplitude stays below half. T2 cells: steady max sway over the final "
        f"{plan.W2:g} s (uncontrolled: {st.M[st.z2]['ss_max']:.3g} m), peak damping. Other settings at their "
        "defaults (l_dp = 1 m, dt = 0.01 s, decision period 0.1 s).",
        "",
        "### Damper position l_dp",
        "",
        table(
            [*hdr, "C~_11 (1/m)"],
            sweep_rows(
                st,
                "l_dp",
                plan.ldps,
                lambda v: f"l_dp = {v:g} m",
                lambda v: [f"{RopeModel(RopeParams(l_dp=v), 1).C_tilde[0, 0]:.3g}"],
            ),
        ),
        "",
        f"### Sampling time dt (decision period kept at 0.1 s; the {E.delay_steps}-sample delay is {E.delay_steps} dt)",
        "",
        table(
            [*hdr, "delay (s)"],
            sweep_rows(st, "dt", plan.dts, lambda v: f"dt = {v:g} s", lambda v: [f"{E.delay_steps * v:.3g}"]),
        ),
        "",
        "### Decision period (dt = 0.01 s; frame_skip = period / dt; the sensor history is "
        f"{E.n_history} decisions long)",
        "",
        table(
            [*hdr, "q_dot fit window (s)"],
            sweep_rows(
                st,
                "decision",
                plan.decisions,
                lambda v: f"{v:g} s (frame_skip {round(v / 0.01)})",
                lambda v: [f"{E.n_history * v:.3g}"],
            ),
        ),
        "",
    ]


def checks_section(st: Study, figs: list[str]) -> list[str]:
    M, W2, sd0, c2s, c1s = st.M, st.plan.W2, st.plan.seeds[0], st.c2s, st.c1s
    rec_pol = cast(LyapunovReconstructionPolicy, make_reference("control_2_t", st.env))
    v_sum = rec_pol.v1_max + rec_pol.v2_max
    p2, m1d = RopeParams(c_p=C_P["resonant"]), RopeModel(RopeParams(c_p=C_P["resonant"]), 1)
    w_d = 2 * np.pi * F_DIST
    Fs, Fts = m1d.forcing(BoundaryMotion.from_f1(p2, A_DIST, 0.0, -A_DIST * w_d * w_d))
    Fc, Ftc = m1d.forcing(BoundaryMotion.from_f1(p2, 0.0, A_DIST * w_d, 0.0))
    tt, UU = st.res[c2s]["t"], st.res[c2s]["U"]
    frac180 = float(np.mean(UU[tt > tt[-1] - W2] >= 0.9 * v_sum))
    F_amp, Ft_amp = float(np.abs(Fs + 1j * Fc)[0]), float(np.abs(Fts + 1j * Ftc)[0])
    blow = [s for s, m in M.items() if m["blowup"]]
    drift = max(abs(m["ss_max"] - m["ss_prev"]) for s, m in M.items() if s.scenario == "resonant")
    pasv2 = st.passive[2]
    return [
        "## Checks",
        "",
        f"- Numerical blow-ups: {len(blow)}.",
        f"- Test 2 steady state reached: |max over final {W2:g} s - max over the {W2:g} s before| <= "
        f"{drift:.2g} m over all test-2 runs.",
        f"- Theorem 2's disturbance bounds for test 2 on the 1-mode design model: max |F| = {F_amp:.3g}, max |F~| = "
        f"{Ft_amp:.2g} (paper: F_max = F~_max = 1). With F~_max = 1 the gains T_1, T_2 are so large that v_1 + v_2 "
        f"saturates near v_1max + v_2max = {kn(v_sum)}: U >= {kn(0.9 * v_sum)} for {frac180:.0%} of the final {W2:g} s "
        f"(sensor obs., seed {sd0}). control_2_t acts close to a constant damper (passive damper at its mean: "
        f"{M[pasv2]['ss_max']:.3g} m vs {M[c2s]['ss_max']:.3g} m).",
        "- Commanded vs applied peak damping (the filter and the decision hold smooth the command): test 1 "
        f"{kn(M[c1s]['peak_U_cmd'])} commanded, {kn(M[c1s]['peak_U'])} applied (sensor obs., seed {sd0}).",
        "",
        "## Figures",
        "",
        *[f"- `{f}`" for f in figs],
        "",
    ]


def report(st: Study, cmd: str, jobs: int, wall: float, figs: list[str]) -> str:
    """``reproduction.md``."""
    paper_vs_ours = table(["quantity", "paper", "ours", "reason for any difference"], test1_rows(st) + test2_rows(st))
    md = [*header_section(st, cmd, jobs, wall), paper_vs_ours, ""]
    md += why_not_section(st) + sweeps_section(st) + checks_section(st, figs)
    return "\n".join(md)


def raw_results(st: Study, wall: float) -> dict[str, Any]:
    """``results.json``: every run's spec and metrics, and the analysis of test 2 (its curve aside)."""
    raw = []
    for s, m in sorted(st.M.items(), key=lambda kv: (kv[0].scenario, kv[0].policy, kv[0].observation, kv[0].seed)):
        d = asdict(s)
        d.update({k: v for k, v in m.items() if k != "env"})
        if s.scenario == "free_vibration" and s.policy != "zero":
            d["t_half"] = st.t_half(s)
        raw.append(d)
    an_json = {k: v for k, v in st.an.items() if k != "curve"}
    return {"runs": raw, "analysis_test2": an_json, "wall_s": wall}


# ----------------------------------------------------------------------------- main
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default baselines/results, --quick: baselines/results_quick)",
    )
    ap.add_argument("--quick", action="store_true", help="short smoke run (~10 s): short episodes, one seed")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1), help="worker processes (default 2)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bars (the per-run lines remain)")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        raise SystemExit(f"--jobs={args.jobs} is not allowed: --jobs must be >= 1")
    out: Path = args.out or (RESULTS.parent / ("results_quick" if args.quick else "results"))
    writable_dir("--out", out)
    progress = not args.no_progress
    t_start = time.perf_counter()

    plan = Plan.make(args.quick)  # 1. specs
    specs = phase1_specs(plan)
    res = run_all(specs.all(), args.jobs, progress, "reproduction, phase 1")  # 2. runs
    passive = passive_specs(plan, {s: metrics(r, plan.window(s.scenario)) for s, r in res.items()})
    res.update(run_all(passive, args.jobs, progress, "reproduction, phase 2 (passive dampers)"))
    st = Study(plan, specs, passive, res)  # 3. metrics
    figs = figures(st, out)  # 4. figures
    wall = time.perf_counter() - t_start  # 5. report
    cmd = command_line("reproduce", sys.argv[1:] if argv is None else argv)
    (out / "reproduction.md").write_text(report(st, cmd, args.jobs, wall, figs))
    (out / "results.json").write_text(json.dumps(raw_results(st, wall), indent=1, default=float))
    print(f"wrote {out}/reproduction.md, results.json and {len(figs)} figures in {wall:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
