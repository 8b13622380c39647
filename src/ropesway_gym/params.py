"""Physical parameters of the rope, with the paper's symbols and units.

Defaults are Table 1 of Benosman, "Semi-Active Control of the Sway Dynamics for Elevator Ropes"
(arXiv 1501.04317). Parameters the paper does not give (``l_dp``, ``M_cs``, ``g``) are documented
where they are defined. This module imports the standard library only.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields
from typing import Any, Literal

DamperVelocity = Literal["absolute", "relative"]


def _check(name: str, value: object, ok: bool, allowed: str) -> None:
    if not ok:
        raise ValueError(f"{name}={value!r} is not allowed: {name} must be {allowed}")


def _finite(name: str, value: Any) -> float:
    """``value`` as a plain float if it is a finite real number (numpy ones too; not a bool or a string)."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)
    _check(name, value, ok, "a finite number")
    return float(value)


@dataclass(frozen=True)
class RopeParams:
    """Physical parameters of one main hoist rope (Table 1 and eq. (tension1)).

    Attributes:
        rho: linear mass density of the rope, kg/m (Table 1: 2.11).
        l: rope length from the machine room (y = 0) to the car (y = l), m (Table 1: 390).
        m_e: mass of the car, kg (Table 1: 3500). It hangs on ``n_ropes`` ropes, so each rope
            carries ``m_e / n_ropes``; this is what puts the first natural frequency at 0.078 Hz,
            the paper's 0.08 Hz resonance.
        n_ropes: number of main ropes sharing the car's weight (Table 1: 8).
        H: height of the building, m (Table 1: 402.8); enters eq. (BC_relation).
        c_p: distributed damping of the rope, N s/m per metre of rope (Table 1: 0.0315).
        l_dp: distance from the car top to the damper's attachment point, m. Not given by the
            paper; 1 m reproduces its 40 kN s/m peak damping (see ``baselines/``).
        M_cs: mass of the compensating sheave, kg. Not given by the paper; 0 keeps the first
            natural frequency at 0.078 Hz. Shared by the ropes like the car.
        g: gravitational acceleration, m/s^2.
        f2_over_f1: replaces eq. (BC_relation)'s ``f2 / f1 = sin(pi (H - l) / (2 H))`` when given (a what-if
            for studies, e.g. both rope ends moving together); None (default) keeps the paper's relation.
        damper_velocity: which velocity the damper resists. ``"absolute"`` is PDE (1) as printed
            (force ``-U u_t(y_d)``); ``"relative"`` is a damper mounted on the car, resisting the
            rope's velocity relative to the car (force ``-U (u_t(y_d) - f2_dot)``).
    """

    rho: float = 2.11
    l: float = 390.0
    m_e: float = 3500.0
    n_ropes: int = 8
    H: float = 402.8
    c_p: float = 0.0315
    l_dp: float = 1.0
    M_cs: float = 0.0
    g: float = 9.81
    f2_over_f1: float | None = None
    damper_velocity: DamperVelocity = "absolute"

    def __post_init__(self) -> None:
        # Stored as plain floats and ints (picklable, YAML-friendly), whatever real numbers were given.
        for f in fields(self):
            if f.name not in ("n_ropes", "damper_velocity", "f2_over_f1"):
                object.__setattr__(self, f.name, _finite(f.name, getattr(self, f.name)))
        _check("rho", self.rho, self.rho > 0, "> 0 kg/m")
        _check("l", self.l, self.l > 0, "> 0 m")
        _check("m_e", self.m_e, self.m_e >= 0, ">= 0 kg")
        _check(
            "n_ropes",
            self.n_ropes,
            isinstance(self.n_ropes, numbers.Integral) and not isinstance(self.n_ropes, bool) and self.n_ropes >= 1,
            "an integer >= 1",
        )
        object.__setattr__(self, "n_ropes", int(self.n_ropes))
        _check("H", self.H, self.H >= self.l, f">= l = {self.l} m (the rope hangs inside the building)")
        _check("c_p", self.c_p, self.c_p >= 0, ">= 0 N s/m^2")
        _check("l_dp", self.l_dp, 0 < self.l_dp < self.l, f"in (0, l) = (0, {self.l}) m")
        _check("M_cs", self.M_cs, self.M_cs >= 0, ">= 0 kg")
        _check("g", self.g, self.g > 0, "> 0 m/s^2")
        if self.f2_over_f1 is not None:
            object.__setattr__(self, "f2_over_f1", _finite("f2_over_f1", self.f2_over_f1))
        _check(
            "damper_velocity",
            self.damper_velocity,
            isinstance(self.damper_velocity, str) and self.damper_velocity in ("absolute", "relative"),
            "'absolute' or 'relative'",
        )

    @property
    def y_d(self) -> float:
        """Damper position measured from the machine room, ``l - l_dp`` (m)."""
        return self.l - self.l_dp

    @property
    def xi_d(self) -> float:
        """Normalised damper position ``(l - l_dp) / l``, the argument of ``psi`` in eq. (ODE_model_coefficients)."""
        return (self.l - self.l_dp) / self.l

    @property
    def f2_ratio(self) -> float:
        """``f2 / f1 = sin(pi (H - l) / (2 H))``, eq. (BC_relation), for the static car (or ``f2_over_f1``)."""
        if self.f2_over_f1 is not None:
            return float(self.f2_over_f1)
        return math.sin(math.pi * (self.H - self.l) / (2.0 * self.H))

    def tension(self, y: float, a: float = 0.0) -> float:
        """Tension of one rope at ``y`` (N), eq. (tension1) with car and sheave shared by ``n_ropes``."""
        per_rope = self.m_e / self.n_ropes
        return (per_rope + self.rho * (self.l - y)) * (self.g - a) + 0.5 * self.M_cs / self.n_ropes * self.g
