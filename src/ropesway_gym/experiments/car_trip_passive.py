"""Sway while the car travels through the resonant length (issue 16): passive dampers on both plants.

The building sways harmonically at the first natural frequency the rope has at ``--resonant-length`` (static car),
roof amplitude ``--roof`` m, in the paper's mode shape; the machine room follows the roof and the car floor its own
height (:func:`ropesway_gym.physics.moving_model.building_ends`). The rope starts at rest. Cases:

* ``parked``: the car stands at the resonant length for ``--parked`` s (the static worst case);
* ``down_8``, ``down_2``: a trip from ``--top`` m of rope (car high in the building) to 390 m (ground floor) at
  8 m/s or 2 m/s (1 m/s^2, 2 m/s^3), which passes through the resonant length, then ``--after`` s at rest;
* ``up_8``: the same trip upwards.

Each case runs on the paper plant (2 moving modes, :class:`~ropesway_gym.physics.moving_model.MovingModes`) and on
the converged plant (linear elements on the moving grid, :class:`~ropesway_gym.physics.moving_model.MovingElements`)
for constant damper coefficients, and reports the peak deflection at mid-span (m) and the rope length where it
happened. Writes ``baselines/results/car_trip.{md,json}`` (``--out``).

    python -m ropesway_gym.experiments.car_trip_passive                # about 6 min on this 2-core machine
    python -m ropesway_gym.experiments.car_trip_passive --quick        # a smoke run
    python -m ropesway_gym.experiments.car_trip_passive --report-only  # car_trip.md again from car_trip.json

``python baselines/car_trip.py`` is the same command. (Every policy on the car trip, the env's task, is
:mod:`ropesway_gym.experiments.car_trip`, ``ropesway car-trip``.)
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ropesway_gym._paths import RESULTS
from ropesway_gym.experiments.bench import command_line, rebuilt_note
from ropesway_gym.params import RopeParams
from ropesway_gym.physics.model import RopeModel
from ropesway_gym.physics.moving_model import CarTrip, MovingElements, MovingModes, building_ends, simulate

#: This study's command (it is no ``ropesway`` subcommand).
COMMAND = "python -m ropesway_gym.experiments.car_trip_passive"
#: The command the committed report was made by (a json that does not say); where a json's numbers were made by
#: it, its key ``committed_in`` says in which commit they were committed (added by hand).
SCRIPT = "python baselines/car_trip.py"


def report(found: dict[str, Any], rebuilt: str | None = None) -> str:
    """The Markdown report of ``found`` (``{"meta": ..., "rows": ...}``, what :func:`main` measured, or its
    ``.json``). ``rebuilt``: the command that rewrites it from the ``.json`` (``--report-only``), said in the report
    where the numbers are an old script's."""
    m, rows = found["meta"], found["rows"]
    command = found.get("command", SCRIPT)
    lines = [
        f"# Sway during car trips through the resonant length (`{command}`)",
        "",
        f"Building sway at {m['f_res_Hz']:.4f} Hz (the rope's first frequency at l = {m['resonant_length']:g} m, "
        f"static car), roof amplitude {m['roof_m']} m, paper mode shape; rope at rest at t = 0; constant damper "
        f"coefficients. Trips between l = {m['top_m']:g} m and 390 m (1 m/s^2, 2 m/s^3), then {m['after_s']:g} s at "
        f"rest; `parked`: {m['parked_s']:g} s at the resonant length. Peak deflection at mid-span relative to the line "
        "between the rope's ends (m), and the rope length when it happened.",
        "",
    ]
    note = rebuilt_note(found, command, rebuilt, ours=COMMAND)
    lines += [note, ""] if note else []
    lines += ["| case | plant | U (N s/m) | peak sway (m) | at l (m) | last 10 s (m) |", "|---|---|---|---|---|---|"]
    lines += [f"| {r['case']} | {r['plant']} | {r['U']:.0f} | {r['peak']:.3f} | {r['at_l']:.0f} | {r['final']:.3f} |"
              for r in rows]  # fmt: skip
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    ap.add_argument("--resonant-length", type=float, default=300.0)
    ap.add_argument("--roof", type=float, default=0.1, help="roof amplitude (m)")
    ap.add_argument("--top", type=float, default=50.0, help="rope length (m) at the trip's upper floor")
    ap.add_argument("--parked", type=float, default=300.0)
    ap.add_argument("--after", type=float, default=60.0)
    ap.add_argument("--dampers", type=float, nargs="+", default=[0.0, 2e3, 8.8e3, 4e4])
    ap.add_argument("--elements", type=int, default=200)
    ap.add_argument("--dt", type=float, default=0.02)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--report-only", action="store_true", help="rewrite car_trip.md from --out's car_trip.json")
    argv = sys.argv[1:] if argv is None else argv
    args = ap.parse_args(argv)
    command = command_line("", argv, program=COMMAND)
    if args.report_only:
        path = args.out / "car_trip.json"
        if not path.is_file():
            raise SystemExit(f"--report-only: {path} is not there: run the study (without --report-only) first")
        (args.out / "car_trip.md").write_text(report(json.loads(path.read_text()), command))
        print(f"wrote {args.out / 'car_trip.md'}")
        return
    if args.quick:
        args.parked, args.after, args.dampers, args.elements = 60.0, 10.0, [0.0, 8.8e3], 40

    p = RopeParams()
    f_res = float(RopeModel(replace(p, l=args.resonant_length), 40).natural_frequencies[0])
    w = 2 * math.pi * f_res
    X = args.roof

    def roof(t: float) -> tuple[float, float, float]:
        return X * math.sin(w * t), X * w * math.cos(w * t), -X * w * w * math.sin(w * t)

    cases = {
        "parked": (CarTrip(args.resonant_length, args.resonant_length), args.parked),
        "down_8": (CarTrip(args.top, 390.0, t0=1.0, v_max=8.0), args.after),
        "down_2": (CarTrip(args.top, 390.0, t0=1.0, v_max=2.0), args.after),
        "up_8": (CarTrip(390.0, args.top, t0=1.0, v_max=8.0), args.after),
    }
    plants: dict[str, Any] = {
        "paper (2 modes)": lambda: MovingModes(p, 2),
        f"converged ({args.elements} elements)": lambda: MovingElements(p, args.elements),
    }
    print(
        f"building at {f_res:.4f} Hz (the rope's f1 at l = {args.resonant_length:g} m), roof amplitude {X} m",
        flush=True,
    )
    rows = []
    for case, (trip, after) in cases.items():
        T = (trip.t0 + trip.duration + after) if case != "parked" else after
        t = np.arange(0.0, T + 1e-9, 0.5)
        ends = building_ends(p, trip, roof)
        for pname, make in plants.items():
            plant = make()
            for U in args.dampers:
                t0 = time.time()
                x0 = np.zeros(2 * plant.n_dof)
                X_ = simulate(plant, trip, U, x0, t, ends, dt=args.dt).x
                mid = np.array(
                    [
                        plant.fields(x, trip.kinematics(s), ends(s), [trip.kinematics(s).l / 2])[0][0]
                        for s, x in zip(t, X_, strict=True)
                    ]
                )
                line = np.array([0.5 * (ends(s).f1 + ends(s).f2) for s in t])
                sway = np.abs(mid - line)
                i = int(np.argmax(sway))
                row = {
                    "case": case, "plant": pname, "U": U, "peak": float(sway[i]), "at_l": float(trip.state(t[i])[0]),
                    "at_t": float(t[i]), "final": float(sway[-int(10 / 0.5) :].max()), "seconds": time.time() - t0,
                }  # fmt: skip
                rows.append(row)
                print(
                    f"{case:7s} {pname:26s} U={U:8.0f}: peak mid-span sway {row['peak']:.3f} m at "
                    f"l = {row['at_l']:.0f} m (t = {row['at_t']:.0f} s), last 10 s {row['final']:.3f} m "
                    f"[{row['seconds']:.0f} s]",
                    flush=True,
                )
    meta = {"resonant_length": args.resonant_length, "f_res_Hz": f_res, "roof_m": X, "top_m": args.top,
            "parked_s": args.parked, "after_s": args.after, "dt": args.dt, "elements": args.elements}  # fmt: skip
    if args.quick:
        return
    args.out.mkdir(parents=True, exist_ok=True)
    found = {"meta": meta, "rows": rows, "command": command}
    (args.out / "car_trip.json").write_text(json.dumps(found, indent=1))
    (args.out / "car_trip.md").write_text(report(found))
    print(f"wrote {args.out / 'car_trip.md'}")


if __name__ == "__main__":
    main()
