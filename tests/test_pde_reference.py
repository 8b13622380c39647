"""The Galerkin model (model.py, plant.py) against a direct finite-difference solution of PDE (1) (reference.py).

reference.py solves PDE (1) with its non-homogeneous boundary conditions (2) in the rope's own
displacement ``u``, without the change of coordinates (6) or any mode shape, so agreement of the
deflection ``w = u - (1 - xi) f1 - xi f2`` with ``RopeModel.sway`` checks M, C, C~, K, F and F~
of eq. (ODE_model_coefficients) together, and in particular the sign of the damper's
boundary-motion term F~ (printed with a + sign in the paper; model.py uses -).

The case (chosen so that the check is sharp; measured numbers in the comments of each test):

* ``l_dp = 39 m = l / 10`` instead of the environment's 1 m. A point damper puts a slope jump
  into the rope (physics notes section 2). Sine modes resolve it only once N is well above
  ``l / l_dp``, and then at first order, error ``C / N``. With ``l / l_dp = 10`` that regime
  starts at N ~ 20; with ``l_dp = 1 m`` it takes hundreds of modes: for the same gust
  (``U = 1e3``, ``H = 780``, peak sway 0.71 m) the measured error is 2.5e-3, 1.9e-3, 1.0e-3,
  3.3e-4 m at N = 40, 80, 160, 320, too slow for RopePlant in a test.
* ``U`` near the optimal passive coefficient for that position, ``c_opt = sqrt(T rho) l /
  (pi l_dp) ~ 330 N s/m`` (Krenk's taut-string result, physics notes section 2; it is ~12 kN s/m
  at l_dp = 1 m), so the damper shapes the response strongly.
* ``f1`` is a gust at the rope's first natural frequency (0.078 Hz), 0.2 m, under the ``sin^4``
  envelope of :class:`Gust` (80 s long, compared over its first 40 s). Starting from rest with
  ``f1 = f1' = f1'' = 0`` there is no damper-force step at t = 0; with ``Harmonic`` (``f1'(0) !=
  0``) the step launches travelling kinks that both methods resolve only at first order, and the
  comparison is blurred (measured for l_dp = 1 m, U = 1e3, H = 780: FD differences to a
  0.25 m grid fall only from 9e-4 to 5e-4 m for h = 1 -> 0.5 m).
* For the absolute damper (PDE (1) as printed) ``H = 780 m``, so ``f2 = 0.71 f1``: the damper near
  the car then resists a large boundary-line velocity and ``F~ U`` is a large part of the forcing.
  For the relative damper the driving velocity is ``(1 - xi_d) (f1' - f2')``, largest for small
  ``f2``: the paper's ``H = 402.8 m`` (``f2 = 0.05 f1``) with ``U = 1e3 N s/m``.

The deflection is compared at the environment's sensors ``l/4, l/2, 3l/4`` (the middle one is
mid-rope), every 0.25 s. The plant steps at ``dt = 0.25 s`` in the forced cases; its
time-discretisation error there is measured at 8e-7 m against ``solve_ivp`` (Radau, rtol 1e-9) for
N = 20 and 40 (fourth order: 2e-8 m at 0.1 s), negligible here. FD grids are multiples of 20
cells, so that ``y_d`` and the sensors are nodes.
"""

from __future__ import annotations

import itertools
from functools import cache

import numpy as np
import pytest
from numpy.typing import NDArray

from ropesway_gym.params import RopeParams
from ropesway_gym.physics.disturbances import Disturbance, Gust, NoDisturbance
from ropesway_gym.physics.model import BoundaryMotion, RopeModel
from ropesway_gym.physics.pde import grid, natural_frequencies, solve_deflection, taut_string_damping_ratio
from ropesway_gym.physics.plant import RopePlant

Array = NDArray[np.float64]

L_DP = 39.0
DT = 0.25
T_END = 40.0
T = np.arange(round(T_END / DT) + 1) * DT
GUST = Gust(amplitudes=np.array([0.2]), frequencies=np.array([0.078]), phases=np.array([0.0]), start=0.0, duration=80.0)
CASES: dict[str, tuple[RopeParams, float]] = {
    "absolute": (RopeParams(l_dp=L_DP, H=780.0), 300.0),
    "relative": (RopeParams(l_dp=L_DP, damper_velocity="relative"), 1000.0),
    "undamped": (RopeParams(l_dp=L_DP, H=780.0), 0.0),
}
Y_OUT = np.array([0.25, 0.5, 0.75]) * RopeParams().l
N_CELLS = 160  # FD reference grid, h = 2.44 m
N_MODES = 40


class FlippedFTilde(RopeModel):
    """The model with the paper's printed sign of ``F~`` (``+phi_i(y_d) u_bar_t``): must fail the check."""

    def forcing(self, boundary: BoundaryMotion) -> tuple[Array, Array]:
        F, F_tilde = super().forcing(boundary)
        return F, -F_tilde


def run_plant(
    model: RopeModel, U: float, disturbance: Disturbance, q0: Array | None = None, substeps: int = 1
) -> Array:
    """Deflection ``w(Y_OUT, T)`` of the Galerkin plant from rest (or from ``q0``), shape ``(len(T), 3)``."""
    n = model.n_modes
    plant = RopePlant(model, DT, substeps)
    plant.reset(np.zeros(n) if q0 is None else q0, np.zeros(n), disturbance)
    out = [model.sway(plant.q, Y_OUT)]
    for _ in T[1:]:
        plant.step(U)
        out.append(model.sway(plant.q, Y_OUT))
    return np.array(out)


@cache
def fd(case: str, n_cells: int = N_CELLS) -> Array:
    params, U = CASES[case]
    return solve_deflection(params, U, GUST, T, n_cells, Y_OUT, rtol=1e-8, atol=1e-10)


@cache
def galerkin(case: str, n_modes: int = N_MODES, flipped: bool = False, params: RopeParams | None = None) -> Array:
    p, U = CASES[case]
    model = (FlippedFTilde if flipped else RopeModel)(params or p, n_modes)
    return run_plant(model, U, GUST)


def err(a: Array, b: Array) -> float:
    return float(np.max(np.abs(a - b)))


def richardson(case: str, **kw: object) -> Array:
    """``2 w_40 - w_20``: removes the ``C / N`` truncation error of the sine modes (measured below)."""
    return 2.0 * galerkin(case, N_MODES, **kw) - galerkin(case, N_MODES // 2, **kw)  # type: ignore[arg-type]


# Measured (this machine, the case above; FD reference 160 cells unless said; peak |w| 0.48 m for
# "absolute", 0.37 m for "relative"; errors are max |w_G - w_FD| over the 3 positions and 0 <= t <= 40 s, m):
#
#   FD grid refinement (vs 320 cells), second order:   80 cells   160 cells
#     absolute                                         6.6e-5     1.3e-5      -> FD(160) error ~1.8e-5
#     relative                                         1.1e-4     2.2e-5      -> FD(160) error ~3e-5
#   Galerkin modes N (RopePlant, dt 0.25 s):            20         40         80         160
#     absolute                                         5.68e-3    2.86e-3    1.43e-3    7.1e-4    ~0.114 / N
#     relative                                         1.13e-2    5.65e-3    2.83e-3    1.43e-3   ~0.226 / N
#   Richardson 2 w_2N - w_N:                           N=20->40: abs 2.2e-4, rel 1.9e-4; N=40->80: 3.9e-5, 5.2e-5
#   F~ sign flipped, N = 40 (Richardson):              abs 0.268 (0.269); rel 0.052 (0.053)
#   relative FD vs the absolute-damper model, N = 40 (Richardson): 0.0165 (0.0136)
#
# The Galerkin error is first order in 1/N (it halves with each doubling of N) and converges to the
# FD solution, so the tolerances are 1.5 x the measured C / N at N = 40 (far above the FD and time
# errors), and about 2 x the measured Richardson residual (whose floor at N = 40 -> 80 is ~5e-5).
TOL = {"absolute": 4.5e-3, "relative": 8.5e-3}
TOL_RICHARDSON = 4e-4


@pytest.mark.parametrize("case", ["absolute", "relative"])
def test_galerkin_matches_pde_with_damper(case: str) -> None:
    ref = fd(case)
    e20, e40 = err(galerkin(case, N_MODES // 2), ref), err(galerkin(case, N_MODES), ref)
    assert e40 < TOL[case], f"{case}: |w_Galerkin - w_FD| = {e40:.3g} m at N = {N_MODES}"
    # First-order convergence towards the FD solution: a modelling error would show as a floor instead.
    assert 1.8 < e20 / e40 < 2.2, f"{case}: error ratio N=20/N=40 is {e20 / e40:.3g}, expected ~2 (C / N)"
    assert err(richardson(case), ref) < TOL_RICHARDSON


@pytest.mark.parametrize("case", ["absolute", "relative"])
def test_flipped_f_tilde_sign_disagrees_with_pde(case: str) -> None:
    """The paper's printed + sign of F~ gives a different rope: it must fail the same check clearly."""
    ref = fd(case)
    e_flip = err(galerkin(case, N_MODES, flipped=True), ref)
    e_flip_r = err(richardson(case, flipped=True), ref)
    # Measured: abs 0.268 m = 60 TOL, rel 0.052 m = 6 TOL; Richardson 0.269 and 0.053 m = 670 and 130 TOL_RICHARDSON.
    assert e_flip > 5 * TOL[case], f"{case}: flipped F~ is only {e_flip:.3g} m off the PDE"
    assert e_flip_r > 50 * TOL_RICHARDSON, f"{case}: flipped F~ (Richardson) is only {e_flip_r:.3g} m off the PDE"


def test_relative_damper_differs_from_absolute() -> None:
    """The ``damper_velocity`` switch acts the same way in both codes: the absolute model misses the relative PDE."""
    params, _ = CASES["relative"]
    absolute = RopeParams(l_dp=params.l_dp, H=params.H)
    w = 2.0 * galerkin("relative", N_MODES, params=absolute) - galerkin("relative", N_MODES // 2, params=absolute)
    e = err(w, fd("relative"))  # measured 0.0136 m = 34 TOL_RICHARDSON
    assert e > 20 * TOL_RICHARDSON, f"absolute-damper model is only {e:.3g} m off the relative-damper PDE"


def test_fd_reference_converges_second_order() -> None:
    """The FD solver's order claimed in reference.py: differences to a 320-cell grid fall 5x from 80 to 160 cells."""
    fine = fd("absolute", 320)
    ratio = err(fd("absolute", 80), fine) / err(fd("absolute", N_CELLS), fine)
    assert 4.0 < ratio < 6.0, f"ratio {ratio:.3g}; (16 - 1) / (4 - 1) = 5 for second order"


def test_undamped_forced_rope_matches_pde() -> None:
    """U = 0: no kink, the sine modes converge fast; a sharp check of F (inertia, c_p and tension-gradient terms) and K.

    Measured vs FD(320 cells), peak 0.71 m: N = 10: 2.2e-4, N = 20: 5.8e-5, N = 40: 7.7e-6, N = 80: 9.0e-6 m;
    FD(320) error ~1e-5 m (160 vs 320 cells: 3.1e-5). Dropping the tension-gradient term ``-rho g (f2 - f1) / l``
    of F raises the N = 40 error to 2.3e-2 m, dropping its ``c_p`` term to 1.6e-2 m: 300-500 x the tolerance.
    """
    ref = fd("undamped", 320)
    assert err(galerkin("undamped", N_MODES), ref) < 5e-5


def test_free_vibration_and_natural_frequencies() -> None:
    """U = 0, f1 = 0, released from rest from ``w0 = sin^3(pi y / l)`` (1 m at mid-rope): trajectories, frequencies.

    ``sin^3`` rather than ``sin``: its ``(T w0_y)_y`` vanishes at the ends, compatible with the fixed ends, so
    no acceleration jump runs along the rope (with ``sin`` both methods converge slowly). Its sine coefficients
    are exact: ``sin^3 = (3 sin - sin 3) / 4``.
    Measured over 40 s: FD 160 / 320 vs 640 cells 1.8e-3 / 3.7e-4 m (second order; FD(640) error ~1.2e-4 m, the
    phase error of mode 3 accumulating); N = 10 / 20 / 40 vs FD(640): 1.5e-3 / 2.1e-4 / 1.3e-4 m with the plant
    at 0.25 / 3 s substeps (at 0.25 s its own phase error in mode 3, ~4e-4 m, would dominate: 5.7e-4 m at N = 20).
    Frequencies, N = 40 vs FD(1280 cells): relative 8e-7, 1.6e-6, 2.9e-6 for the first three; Richardson of FD
    640/1280 gives f1 = 0.077710 Hz, the exact Bessel-function value of the physics notes (0.0777 Hz).
    """
    params, _ = CASES["undamped"]
    model = RopeModel(params, 20)
    q0 = np.zeros(model.n_modes)
    q0[[0, 2]] = np.array([0.75, -0.25]) * np.sqrt(params.l / 2)  # phi_j = sqrt(2 / l) sin(j pi y / l)

    def w0(y: Array) -> Array:
        return np.sin(np.pi * y / params.l) ** 3

    ref = solve_deflection(params, 0.0, NoDisturbance(), T, 640, Y_OUT, w0_fn=w0, rtol=1e-8, atol=1e-10)
    assert np.max(np.abs(ref)) == pytest.approx(1.0, abs=1e-3)
    assert err(run_plant(model, 0.0, NoDisturbance(), q0, substeps=3), ref) < 4e-4
    np.testing.assert_allclose(
        RopeModel(params, N_MODES).natural_frequencies[:3], natural_frequencies(params, 1280, 3), rtol=1e-5
    )


def test_grid_must_put_damper_on_a_node() -> None:
    params = RopeParams(l_dp=L_DP)
    y, d = grid(params, 20)
    assert y[d] == pytest.approx(params.y_d)
    with pytest.raises(ValueError, match="grid node"):
        grid(params, 25)


# --- Damping a point damper adds: Galerkin model against the exact taut-string solution (Krenk 2000) ------------

T_STRING, RHO_STRING, L_STRING, A_DAMPER = 4292.0, 2.11, 390.0, 1.0


def _uniform_string() -> RopeParams:
    """A uniform taut string in RopeParams: g -> 0 with m_e g = T removes the rope's own weight."""
    g = 1e-8
    return RopeParams(rho=RHO_STRING, l=L_STRING, m_e=T_STRING / g, n_ropes=1, H=L_STRING, c_p=0.0, l_dp=A_DAMPER, g=g)


def _galerkin_zeta_1(n_modes: int, c: float) -> float:
    return RopeModel(_uniform_string(), n_modes).damping_ratio(c)


def test_krenk_solution_has_its_asymptotic_optimum() -> None:
    c_opt = np.sqrt(T_STRING * RHO_STRING) * L_STRING / (np.pi * A_DAMPER)
    z = [
        taut_string_damping_ratio(c, T_STRING, RHO_STRING, L_STRING, A_DAMPER) for c in c_opt * np.geomspace(0.3, 3, 9)
    ]
    assert int(np.argmax(z)) == 4  # the optimum sits at c_opt
    assert max(z) == pytest.approx(A_DAMPER / (2 * L_STRING), rel=0.01)


def test_galerkin_matches_krenk_for_a_light_damper() -> None:
    """c = 300 N s/m barely bends the string at the damper: 25 sine modes agree to 0.1%."""
    exact = taut_string_damping_ratio(300.0, T_STRING, RHO_STRING, L_STRING, A_DAMPER)
    assert _galerkin_zeta_1(25, 300.0) == pytest.approx(exact, rel=1e-3)


def test_few_modes_overstate_the_optimal_damper() -> None:
    """The sine-mode model over-predicts the damping a point damper adds and converges slowly from above
    (physics notes, section 2): at the exact optimum c_opt still 1.24x with 200 modes, and the paper's
    2 modes, at their own best c, promise over 100x the exact best."""
    c_opt = np.sqrt(T_STRING * RHO_STRING) * L_STRING / (np.pi * A_DAMPER)
    exact = taut_string_damping_ratio(c_opt, T_STRING, RHO_STRING, L_STRING, A_DAMPER)
    ratios = [_galerkin_zeta_1(n, c_opt) / exact for n in (25, 100, 200)]
    assert all(a > b > 1.0 for a, b in itertools.pairwise(ratios))
    assert ratios[-1] < 1.35
    best_2_modes = max(_galerkin_zeta_1(2, c) for c in np.geomspace(1e4, 1e7, 31))
    assert best_2_modes > 100 * exact
