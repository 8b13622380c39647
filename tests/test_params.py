"""Parameter validation (params.py) and the mode count (model.py)."""

from __future__ import annotations

import math

import pytest

from ropesway_gym.params import RopeParams
from ropesway_gym.physics.model import RopeModel


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"l": 0.0}, "l"),
        ({"l": -5.0}, "l"),
        ({"l_dp": 0.0}, "l_dp"),
        ({"l_dp": 390.0}, "l_dp"),
        ({"m_e": -1.0}, "m_e"),
        ({"M_cs": -1.0}, "M_cs"),
        ({"rho": 0.0}, "rho"),
        ({"n_ropes": 0}, "n_ropes"),
        ({"c_p": -0.1}, "c_p"),
        ({"H": 100.0}, "H"),
        ({"g": float("nan")}, "g"),
        ({"damper_velocity": "sideways"}, "damper_velocity"),
        ({"f2_over_f1": float("inf")}, "f2_over_f1"),
    ],
)
def test_bad_parameters_raise_naming_them(kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=rf"^{name}=.* is not allowed: {name} must be"):
        RopeParams(**kwargs)


@pytest.mark.parametrize("n", [0, -1, 1.5, True])
def test_bad_mode_count_raises(n) -> None:
    with pytest.raises(ValueError, match=r"n_modes=.*integer >= 1"):
        RopeModel(RopeParams(), n)


def test_derived_quantities() -> None:
    p = RopeParams()
    assert p.y_d == 389.0 and p.xi_d == pytest.approx(389 / 390)
    assert p.f2_ratio == pytest.approx(math.sin(math.pi * 12.8 / (2 * 402.8)))  # eq. (BC_relation): 0.050
    assert RopeParams(f2_over_f1=1.0).f2_ratio == 1.0
    # eq. (tension1) per rope: car end 437.5 kg x g, machine room adds the rope's weight
    assert p.tension(p.l) == pytest.approx(3500 / 8 * 9.81)
    assert p.tension(0.0) == pytest.approx((3500 / 8 + 2.11 * 390) * 9.81)
