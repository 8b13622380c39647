"""The authority budget: how much of the rope's first-mode damping a damper near the car can be.

For each scenario's rope damping ``c_p`` (the paper's test 1 has ``c_p = 0``; every other scenario Table 1's
0.0315 N s/m^2) and damper posts ``l_dp`` of 1 m (the paper's), 2 m and 3 m above the car, it gives

- the rope's own first-mode damping ratio ``zeta_rope = c_p / (2 rho omega_1)``: distributed damping proportional
  to the mass gives every mode ``s = -c_p / (2 rho) +- i sqrt(omega^2 - (c_p / 2 rho)^2)``, so that ratio exactly;
- the best passive damper: the coefficient ``c_opt`` that maximises the first mode's damping ratio and that ratio
  ``zeta_1`` (rope and damper together), on the converged plant (``ConvergedRopeModel.optimal_damper``) and checked
  against the exact hanging-rope solution (``reference.hanging_rope_damping_ratio``, Bessel functions), and on
  the paper's 2-mode plant (eigenvalues of ``RopeModel.A(c)``), whose damper authority is an artifact;
- the damper's share of the total, ``(zeta_1 - zeta_rope) / zeta_1``.

Writes ``baselines/results/authority_budget.md`` (``--out``) and prints it.

    ropesway authority-budget [--posts 1 2 3] [--elements 200]

``python baselines/authority_budget.py`` is the same command.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ropesway_gym._checks import writable_dir
from ropesway_gym._paths import RESULTS
from ropesway_gym.excitation.scenarios import SCENARIOS
from ropesway_gym.experiments.bench import command_line
from ropesway_gym.params import RopeParams
from ropesway_gym.physics.converged import DEFAULT_ELEMENTS, ConvergedRopeModel
from ropesway_gym.physics.model import RopeModel
from ropesway_gym.physics.pde import hanging_rope_damping_ratio, hanging_rope_eigenvalue

#: Search range of the damper coefficient (N s/m); the env's c_max is 1e6.
C_RANGE = (1e2, 1e6)


def rope_zeta(p: RopeParams) -> tuple[float, float]:
    """``(omega_1, zeta_rope)``: the exact undamped first angular frequency (rad/s) and ``c_p / (2 rho omega_1)``."""
    s = hanging_rope_eigenvalue(RopeParams(**{**p.__dict__, "c_p": 0.0}), 0.0, 2j * np.pi * 0.0777)
    omega = abs(s)
    return omega, p.c_p / (2 * p.rho * omega)


def paper_plant_best(p: RopeParams) -> tuple[float, float]:
    """Best constant damper of the 2-mode Galerkin plant on a grid over ``C_RANGE``: ``(c_opt, zeta_1)``, with
    ``zeta_1`` the damping ratio ``-Re s / |s|`` of its slowest oscillating eigenvalue pair (the first mode; where
    the damper overdamps a pair into real roots, the other pair is the first oscillating one)."""
    model = RopeModel(p, 2)
    best = (0.0, 0.0)
    for c in np.geomspace(*C_RANGE, 401):
        lam = np.linalg.eigvals(model.A(c))
        lam = lam[lam.imag > 1e-9 * np.abs(lam)]
        s = lam[np.argmin(np.abs(lam))]
        best = max(best, (float(-s.real / abs(s)), float(c)))
    return best[1], best[0]


def budget(c_p: float, l_dp: float, n_elements: int) -> dict[str, Any]:
    """One row: the rope's own damping, the best passive damper on both plants and the exact check."""
    p = RopeParams(c_p=c_p, l_dp=l_dp)
    omega, z_rope = rope_zeta(p)
    conv = ConvergedRopeModel(p, n_elements)
    c_opt, z_conv = conv.optimal_damper(1, C_RANGE)
    z_exact = hanging_rope_damping_ratio(p, c_opt, 1j * omega)
    c_paper, z_paper = paper_plant_best(p)
    return {
        "c_p": c_p,
        "l_dp": l_dp,
        "f_1": omega / (2 * np.pi),
        "zeta_rope": z_rope,
        "converged": {"c_opt": c_opt, "zeta_1": z_conv, "zeta_1_exact": z_exact, "share": 1 - z_rope / z_conv},
        "paper": {"c_opt": c_paper, "zeta_1": z_paper, "share": 1 - z_rope / z_paper},
    }


def scenarios_with(c_p: float) -> str:
    return ", ".join(f"`{s.name}`" for s in SCENARIOS.values() if s.c_p == c_p)


def report(rows: list[dict[str, Any]], n_elements: int, wall: float, command: str = "ropesway authority-budget") -> str:
    head = (
        "| scenarios | c_p (N s/m^2) | l_dp (m) | rope's own zeta_1 | converged: c_opt (kN s/m) | zeta_1 with the best"
        " damper (exact) | damper's share | paper 2-mode plant: c_opt (kN s/m) | zeta_1 | damper's share |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n"
    )
    body = "".join(
        f"| {scenarios_with(r['c_p'])} | {r['c_p']:g} | {r['l_dp']:g} | {100 * r['zeta_rope']:.3f}% "
        f"| {r['converged']['c_opt'] / 1e3:.2f} | {100 * r['converged']['zeta_1']:.3f}% "
        f"({100 * r['converged']['zeta_1_exact']:.3f}%) | {100 * r['converged']['share']:.0f}% "
        f"| {r['paper']['c_opt'] / 1e3:.0f} | {100 * r['paper']['zeta_1']:.2f}% | {100 * r['paper']['share']:.0f}% |\n"
        for r in rows
    )
    return (
        "# Authority budget: the rope's own damping against the best passive damper\n\n"
        f"First mode (f_1 = {rows[0]['f_1']:.4f} Hz), Table 1 rope, the car's mass shared by 8 ropes. Converged plant:"
        f" {n_elements} linear finite elements with a node at the damper; in brackets the exact hanging-rope solution"
        " (Bessel functions) at the same coefficient. The damper's share is (zeta_1 - zeta_rope) / zeta_1. The"
        f" 2-mode plant's optimum is searched in [{C_RANGE[0]:g}, {C_RANGE[1]:g}] N s/m (the env's c_max): its"
        " damping is an artifact of two global sine modes (README, 'The 2-mode plant overstates what the damper"
        " can do').\n\n" + head + body + f"\nMade by `{command}` in {wall:.1f} s.\n"
    )


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--posts", type=float, nargs="+", default=[1.0, 2.0, 3.0], help="l_dp values (m)")
    ap.add_argument("--elements", type=int, default=DEFAULT_ELEMENTS, help="elements of the converged plant")
    ap.add_argument("--out", type=Path, default=RESULTS)
    argv = sys.argv[1:] if argv is None else argv
    args = ap.parse_args(argv)
    if args.elements < 10:
        raise SystemExit(f"--elements={args.elements} is not allowed: --elements must be >= 10")
    for v in args.posts:
        if not 0 < v < RopeParams().l:
            raise SystemExit(f"--posts {v} is not allowed: a post must be in (0, l) m")
    out = writable_dir("--out", args.out)
    t0 = time.perf_counter()
    rows = []
    for c_p in sorted({s.c_p for s in SCENARIOS.values()}):
        for l_dp in args.posts:
            rows.append(r := budget(c_p, l_dp, args.elements))
            print(
                f"c_p {c_p:g}, l_dp {l_dp:g} m: rope {100 * r['zeta_rope']:.3f}%, best damper"
                f" {r['converged']['c_opt'] / 1e3:.2f} kN s/m -> {100 * r['converged']['zeta_1']:.3f}%"
                f" (damper's share {100 * r['converged']['share']:.0f}%)",
                flush=True,
            )
    text = report(rows, args.elements, time.perf_counter() - t0, command_line("authority-budget", argv))
    (out / "authority_budget.md").write_text(text)
    print(text)
    return rows


if __name__ == "__main__":
    main()
