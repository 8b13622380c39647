r"""Direct finite-difference solution of PDE (1) for the static car: an independent check of :mod:`model`.

This module exists to validate the Galerkin model of :mod:`ropesway_gym.physics.model` (matrices and forcing
of eq. (ODE_model_coefficients), in particular the sign of the damper's boundary-motion term
``F~``). It is written from PDE (1) and its boundary conditions (2) alone: it does not use the
change of coordinates (6), the mode shapes or anything of ``model.py``/``plant.py``, and imports
only :mod:`ropesway_gym.params`, numpy and scipy. It is much slower than the Galerkin plant and is
meant for tests and studies, not for the environment.

What it solves
--------------
PDE (1) for the static car (``l`` constant, ``v = a = 0``), on ``0 < y < l``::

    rho u_tt = (T(y) u_y)_y - c_p u_t - U delta(y - y_d) (u_t - v_ref(t)),            (1)
    u(0, t) = f1(t),   u(l, t) = f2(t) = f2_ratio f1(t),                              (2), (BC_relation)

with the per-rope tension ``T(y)`` of eq. (tension1) (:meth:`RopeParams.tension`), the damper at
``y_d = l - l_dp`` with a constant coefficient ``U = k_dp`` (N s/m), and ``v_ref = 0`` for the
damper of PDE (1) as printed (``damper_velocity="absolute"``) or ``v_ref = f2'`` for a damper
mounted on the car (``"relative"``).

Discretisation (method of lines)
--------------------------------
Uniform grid ``y_k = k h``, ``h = l / n_cells``, ``k = 0..n_cells``. The grid must put the damper on
a node, ``y_d = d h`` (i.e. ``l_dp n_cells / l`` is an integer; :func:`solve_pde` checks it). On the
control volume ``[y_k - h/2, y_k + h/2]`` of each interior node the flux form of (1) reads::

    rho h u_k'' = T_{k+1/2} (u_{k+1} - u_k) / h - T_{k-1/2} (u_k - u_{k-1}) / h
                  - c_p h u_k' - [k = d] U (u_d' - v_ref),

with the tension evaluated exactly at the half nodes, ``T_{k+1/2} = T(y_k + h/2)``, and the Dirac
damper applied as a point force on node ``d``. ``u_0 = f1(t)`` and ``u_n = f2(t)`` are imposed
exactly (they enter the equations of nodes 1 and ``n - 1`` as known values), so the
non-homogeneous boundary conditions are not transformed away.

Order of accuracy: second order in ``h``. Away from ``y_d`` this is the standard conservative
three-point scheme (truncation error ``O(h^2)``). The solution has a slope jump at the damper,
``T(y_d) [u_y] = U (u_t(y_d) - v_ref)``; since ``y_d`` is a node, each one-sided flux difference
only sees a smooth branch, and the point force balances the jump exactly, so the kink does not
degrade the order (the tests measure the convergence). Output at points that are not nodes is
interpolated linearly (also ``O(h^2)``); put the output points on nodes where possible.

Time integration: :func:`scipy.integrate.solve_ivp` with an implicit method (``Radau`` by default,
order 5, or ``BDF``) and the exact constant sparse Jacobian of the linear system. Implicit
integration is needed because the damper node is stiff: its velocity relaxes at the rate
``U / (rho h)``, ``~5e3 1/s`` for ``U = 1e4`` N s/m and ``h = 1`` m. Radau is the better choice:
with a smooth start its work does not grow with ``n_cells`` and BDF's does (measured for a 40 s
gust at rtol 1e-8: about 5.3e3 function evaluations for 390, 780 and 1560 cells with Radau, 2.1e4,
4.0e4 and 8.2e4 with BDF).

Smooth starts
-------------
Both this solver and the Galerkin model converge fast only if the data are compatible at
``t = 0``. Starting at rest on the line (6) with ``f1'(0) != 0`` (e.g. ``Harmonic`` with zero
phase) switches the damper force on as a step, which launches slope discontinuities (kinks)
travelling along the rope; any grid or mode set resolves those only at first order. For sharp
comparisons start from a state with no damper force, e.g. from rest with a disturbance whose
``f1, f1', f1''`` vanish at ``t = 0`` (``Gust``).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp
from scipy.linalg import eigh_tridiagonal
from scipy.special import jv, yv

from ropesway_gym.params import RopeParams

Array = NDArray[np.float64]
#: ``f1(t) -> (f1, f1', f1'')`` in m, m/s, m/s^2, e.g. :class:`ropesway_gym.physics.disturbances.Harmonic`.
BoundaryFn = Callable[[float], tuple[float, float, float]]
ProfileFn = Callable[[Array], ArrayLike]


@dataclass(frozen=True)
class PDESolution:
    """Displacement ``u(y, t)`` of PDE (1) at the requested times and positions.

    Attributes:
        t: times (s), shape ``(n_t,)``.
        y: output positions from the machine room (m), shape ``(n_y,)``.
        u: lateral displacement ``u(y, t)`` (m), shape ``(n_t, n_y)``.
        f1: ``f1(t)`` and its derivatives at ``t``, shape ``(n_t, 3)``; ``f2 = f2_ratio f1`` (BC_relation).
        n_cells: number of grid cells.
        nfev: right-hand-side evaluations of the time integrator.
    """

    t: Array
    y: Array
    u: Array
    f1: Array
    n_cells: int
    nfev: int


def grid(params: RopeParams, n_cells: int) -> tuple[Array, int]:
    """Nodes ``y_k = k l / n_cells`` and the index ``d`` of the damper node ``y_d = l - l_dp``.

    Raises ``ValueError`` unless ``y_d`` is a node, i.e. unless ``l_dp n_cells / l`` is an integer.
    """
    if not (isinstance(n_cells, (int, np.integer)) and n_cells >= 2):
        raise ValueError(f"n_cells={n_cells!r} is not allowed: n_cells must be an integer >= 2")
    h = params.l / n_cells
    d_float = params.y_d / h
    d = round(d_float)
    if abs(d_float - d) > 1e-9 * n_cells or not (0 < d < n_cells):
        raise ValueError(
            f"n_cells={n_cells!r} is not allowed: the damper at y_d = {params.y_d} m must be a grid node, "
            f"i.e. l_dp * n_cells / l = {params.l_dp * n_cells / params.l} must be an integer"
        )
    return np.linspace(0.0, params.l, n_cells + 1), int(d)


def quasi_static_line(params: RopeParams, y: ArrayLike, f1: float, f2: float | None = None) -> Array:
    """The straight line ``(1 - xi) f1 + xi f2``, ``xi = y / l``, of the change of coordinates (6).

    ``f2`` defaults to ``f2_ratio f1`` (BC_relation). Works equally for velocities (pass ``f1'``).
    """
    xi = np.asarray(y, dtype=float) / params.l
    f2 = params.f2_ratio * f1 if f2 is None else f2
    return (1.0 - xi) * f1 + xi * f2


def deflection(params: RopeParams, sol: PDESolution) -> Array:
    """Deflection ``w = u - (1 - xi) f1 - xi f2`` of eq. (6) at ``sol.y``, shape ``(n_t, n_y)``.

    This is the quantity the Galerkin model represents as ``w = sum_j q_j phi_j`` (eq.
    discretization_1), i.e. what ``RopeModel.sway(q, y)`` returns, and what the laser sensors see.
    """
    xi = sol.y / params.l
    f1 = sol.f1[:, :1]
    return sol.u - (1.0 - xi) * f1 - xi * (params.f2_ratio * f1)


def _tension_coefficients(params: RopeParams, n_cells: int) -> Array:
    """``a_{k+1/2} = T(y_k + h/2) / (rho h^2)``, k = 0..n_cells-1: the flux-form coefficients of (1)."""
    y, _ = grid(params, n_cells)
    h = params.l / n_cells
    T_half = np.array([params.tension(yk) for yk in 0.5 * (y[:-1] + y[1:])])
    return T_half / (params.rho * h * h)


def natural_frequencies(params: RopeParams, n_cells: int, n_freq: int = 3) -> Array:
    """Lowest ``n_freq`` undamped natural frequencies (Hz) of the discretised rope (U = c_p = 0, fixed ends).

    The eigenvalues ``omega^2`` of the symmetric tridiagonal operator ``-(T u_y)_y / rho`` of the
    scheme; second order in ``h`` like the time-domain solution.
    """
    a = _tension_coefficients(params, n_cells)
    m = n_cells - 1
    if not (isinstance(n_freq, (int, np.integer)) and 1 <= n_freq <= m):
        raise ValueError(f"n_freq={n_freq!r} is not allowed: n_freq must be an integer in [1, n_cells - 1 = {m}]")
    lam = eigh_tridiagonal(a[:m] + a[1:], -a[1:m], select="i", select_range=(0, n_freq - 1))[0]
    return np.sqrt(lam) / (2.0 * np.pi)


def _operators(params: RopeParams, U: float, n_cells: int) -> tuple[sp.csc_matrix, Array, Array, int]:
    """Jacobian ``J`` of the first-order system ``x = (u_1..u_{n-1}, u_1'..u_{n-1}')`` and boundary couplings.

    Returns ``J``, the coefficients ``a_1 = T_{1/2} / (rho h^2)`` and ``a_n = T_{n-1/2} / (rho h^2)``
    multiplying ``f1`` in node 1 and ``f2`` in node ``n - 1``, and the interior index of the damper.
    """
    _, d = grid(params, n_cells)
    h = params.l / n_cells
    m = n_cells - 1  # interior nodes 1..n-1
    a = _tension_coefficients(params, n_cells)  # T_{k+1/2} / (rho h^2), k = 0..n-1
    # Stiffness (tension) operator on the interior nodes, flux form.
    L = sp.diags(
        [a[1:m], -(a[:m] + a[1 : m + 1]), a[1:m]],
        offsets=[-1, 0, 1],
        shape=(m, m),
        format="csc",
    )
    damp = np.full(m, -params.c_p / params.rho)
    damp[d - 1] -= U / (params.rho * h)
    D = sp.diags(damp, format="csc")
    J = sp.bmat([[None, sp.identity(m, format="csc")], [L, D]], format="csc")
    return J, a[0], a[m], d - 1


def solve_pde(
    params: RopeParams,
    U: float,
    disturbance: BoundaryFn,
    u0_fn: ProfileFn,
    ut0_fn: ProfileFn,
    t_eval: ArrayLike,
    n_cells: int,
    y_out: ArrayLike,
    *,
    method: Literal["Radau", "BDF"] = "Radau",
    rtol: float = 1e-9,
    atol: float = 1e-11,
) -> PDESolution:
    """Solve PDE (1) with boundary conditions (2) for a constant damper coefficient ``U`` (static car).

    Args:
        params: rope parameters; ``params.damper_velocity`` selects the damper's reference velocity.
        U: damper coefficient ``k_dp >= 0`` (N s/m), held constant.
        disturbance: ``f1(t) -> (f1, f1', f1'')`` at the machine room; ``f2 = f2_ratio f1`` (BC_relation).
        u0_fn, ut0_fn: initial displacement ``u(y, 0)`` and velocity ``u_t(y, 0)`` as vectorised
            functions of ``y``; :func:`initial_from_deflection` builds them from a deflection.
        t_eval: output times (s), increasing, starting at or after 0.
        n_cells: number of grid cells; ``y_d`` must be a node (see :func:`grid`).
        y_out: output positions in ``[0, l]`` (m); linearly interpolated between nodes.
        method: implicit integrator of :func:`scipy.integrate.solve_ivp`.
        rtol, atol: its tolerances (atol in m and m/s).

    Returns:
        A :class:`PDESolution` with ``u`` of shape ``(len(t_eval), len(y_out))``.
    """
    if not (np.isfinite(U) and U >= 0):
        raise ValueError(f"U={U!r} is not allowed: U must be a finite number >= 0 N s/m")
    t_eval = np.atleast_1d(np.asarray(t_eval, dtype=float))
    y_out = np.atleast_1d(np.asarray(y_out, dtype=float))
    if np.any(y_out < 0) or np.any(y_out > params.l):
        raise ValueError(f"y_out={y_out.tolist()!r} is not allowed: positions must lie in [0, l] = [0, {params.l}] m")
    y, _ = grid(params, n_cells)
    J, a_first, a_last, d_int = _operators(params, U, n_cells)
    m = n_cells - 1
    r = params.f2_ratio
    relative = params.damper_velocity == "relative"
    rho_h = params.rho * params.l / n_cells

    def boundary_forcing(t: float) -> Array:
        f1, f1_dot, _ = disturbance(t)
        b = np.zeros(2 * m)
        b[m] += a_first * f1  # node 1 sees u_0 = f1
        b[2 * m - 1] += a_last * r * f1  # node n-1 sees u_n = f2
        if relative:
            b[m + d_int] += U / rho_h * r * f1_dot  # damper resists u_t(y_d) - f2'
        return b

    def rhs(t: float, x: Array) -> Array:
        return J @ x + boundary_forcing(t)

    yi = y[1:-1]
    x0 = np.concatenate(
        [
            np.broadcast_to(np.asarray(u0_fn(yi), dtype=float), (m,)),
            np.broadcast_to(np.asarray(ut0_fn(yi), dtype=float), (m,)),
        ]
    )
    res = solve_ivp(rhs, (0.0, float(t_eval[-1])), x0, method=method, t_eval=t_eval, jac=J, rtol=rtol, atol=atol)
    if not res.success:
        raise RuntimeError(f"solve_ivp failed: {res.message}")
    f1_hist = np.array([disturbance(float(t)) for t in t_eval])
    u_nodes = np.empty((t_eval.size, n_cells + 1))
    u_nodes[:, 0] = f1_hist[:, 0]
    u_nodes[:, -1] = r * f1_hist[:, 0]
    u_nodes[:, 1:-1] = res.y[:m].T
    u = np.stack([np.interp(y_out, y, row) for row in u_nodes])
    return PDESolution(t=t_eval, y=y_out, u=u, f1=f1_hist, n_cells=int(n_cells), nfev=int(res.nfev))


def initial_from_deflection(
    params: RopeParams,
    disturbance: BoundaryFn,
    w0_fn: ProfileFn | None = None,
    wt0_fn: ProfileFn | None = None,
) -> tuple[ProfileFn, ProfileFn]:
    """``u(y, 0)`` and ``u_t(y, 0)`` from a deflection ``w`` and the boundary motion at ``t = 0``, eq. (6).

    ``u = w + (1 - xi) f1 + xi f2``; ``w0_fn``, ``wt0_fn`` default to zero (the Galerkin state
    ``q = q_dot = 0``).
    """
    f1, f1_dot, _ = disturbance(0.0)

    def u0(y: Array) -> Array:
        w = np.zeros_like(y) if w0_fn is None else np.asarray(w0_fn(y), dtype=float)
        return w + quasi_static_line(params, y, f1)

    def ut0(y: Array) -> Array:
        wt = np.zeros_like(y) if wt0_fn is None else np.asarray(wt0_fn(y), dtype=float)
        return wt + quasi_static_line(params, y, f1_dot)

    return u0, ut0


def solve_deflection(
    params: RopeParams,
    U: float,
    disturbance: BoundaryFn,
    t_eval: ArrayLike,
    n_cells: int,
    y_out: Sequence[float] | ArrayLike,
    w0_fn: ProfileFn | None = None,
    wt0_fn: ProfileFn | None = None,
    **kwargs: object,
) -> Array:
    """Deflection ``w(y_out, t_eval)`` (eq. (6)) of PDE (1) started from deflection ``w0``, ``wt0`` (zero by default).

    A convenience around :func:`solve_pde` and :func:`deflection` whose output compares directly with
    ``RopeModel.sway(q(t), y_out)``; ``kwargs`` go to :func:`solve_pde`. Shape ``(n_t, n_y)``.
    """
    u0, ut0 = initial_from_deflection(params, disturbance, w0_fn, wt0_fn)
    sol = solve_pde(params, U, disturbance, u0, ut0, t_eval, n_cells, y_out, **kwargs)  # type: ignore[arg-type]
    return deflection(params, sol)


def taut_string_frequency(c: float, T: float, rho: float, L: float, a: float) -> complex:
    """Exact complex first-mode angular frequency ``omega`` (rad/s; ``u ~ exp(i omega t)``) of a uniform taut
    string with a viscous damper ``c`` at ``a`` from one end.

    With ``u = X(y) exp(i omega t)`` the damper's force makes the slope jump, ``T [X'] = i c omega X(a)``;
    with ``X = sin(k y)`` left and ``sin(k (L - y))`` right of the damper this gives (Krenk, "Vibrations of
    a taut cable with an external damper", J. Appl. Mech. 67, 2000)

        cot(k a) + cot(k (L - a)) = -i c / sqrt(T rho),        omega = k sqrt(T / rho),

    solved by Newton's method from ``k = pi / L``, continued in ``c``.
    """
    r = c / np.sqrt(T * rho)
    k = np.pi / L + 0j
    for rr in np.geomspace(1e-6, r, 200) if r > 1e-6 else [r]:  # continuation in the damper strength
        for _ in range(50):
            f = 1 / np.tan(k * a) + 1 / np.tan(k * (L - a)) + 1j * rr
            df = -a / np.sin(k * a) ** 2 - (L - a) / np.sin(k * (L - a)) ** 2
            step = f / df
            k -= step
            if abs(step) < 1e-14 * abs(k):
                break
    return complex(k * np.sqrt(T / rho))


def taut_string_damping_ratio(c: float, T: float, rho: float, L: float, a: float) -> float:
    """Exact first-mode damping ratio ``Im(omega) / |omega|`` of the damped taut string
    (:func:`taut_string_frequency`, Krenk 2000); asymptotically its maximum over ``c`` is ``a / (2 L)``, at
    ``c = sqrt(T rho) L / (pi a)``."""
    omega = taut_string_frequency(c, T, rho, L, a)
    return float(abs(omega.imag) / abs(omega))


def hanging_rope_eigenvalue(params: RopeParams, c: float, s0: complex) -> complex:
    """Exact complex eigenvalue ``s`` (1/s) of PDE (1) for the static car with a constant damper ``c`` (N s/m),
    the root of the characteristic equation nearest ``s0`` (e.g. ``i omega`` of an undamped mode).

    With ``u = X(y) e^(s t)``, ``f1 = f2 = 0`` and the tension of eq. (tension1), ``T(y) = rho g zeta``,
    ``zeta = l - y + T(l) / (rho g)``, PDE (1) becomes ``g (zeta X_zeta)_zeta = (s^2 + c_p s / rho) X`` away from
    the damper, solved by ``J0(x), Y0(x)``, ``x = 2 kappa sqrt(zeta)``, ``kappa^2 = -(s^2 + c_p s / rho) / g``.
    ``X_L`` (zero at the machine room) and ``X_R`` (zero at the car) meet at ``y_d`` with the damper's slope
    jump ``T(y_d) [X_y] = c s X(y_d)``:

        G(s) = T(y_d) (X_L' X_R - X_R' X_L)(zeta_d) - c s X_L X_R = 0          (' = d / d zeta),

    solved by Newton's method (central-difference derivative). Independent of any grid or mode set; this is
    the hanging rope's exact solution (the undamped first mode is 0.07771 Hz for Table 1). Continue in ``c``
    from an undamped root for large dampers (the root moves far from ``i omega``).
    """
    g, rho = params.g, params.rho
    z_car, z_d, z_top = (params.tension(v) / (rho * g) for v in (params.l, params.y_d, 0.0))
    T_d = params.tension(params.y_d)

    def G(s: complex) -> complex:
        kap = np.sqrt(-(s * s + params.c_p * s / rho) / g + 0j)
        x_car, x_d, x_top = (2 * kap * np.sqrt(z) for z in (z_car, z_d, z_top))
        XL = jv(0, x_d) * yv(0, x_top) - yv(0, x_d) * jv(0, x_top)
        XR = jv(0, x_d) * yv(0, x_car) - yv(0, x_d) * jv(0, x_car)
        dx = -kap / np.sqrt(z_d)  # d J0(x) / d zeta = -J1(x) kappa / sqrt(zeta)
        XL_z = dx * (jv(1, x_d) * yv(0, x_top) - yv(1, x_d) * jv(0, x_top))
        XR_z = dx * (jv(1, x_d) * yv(0, x_car) - yv(1, x_d) * jv(0, x_car))
        return complex(T_d * (XL_z * XR - XR_z * XL) - c * s * XL * XR)

    s = complex(s0)
    for _ in range(100):
        d = 1e-7 * abs(s)
        step = G(s) / ((G(s + d) - G(s - d)) / (2 * d))
        s -= step
        if abs(step) < 1e-13 * abs(s):
            break
    return s


def hanging_rope_damping_ratio(params: RopeParams, c: float, s0: complex, n_continuation: int = 30) -> float:
    """Exact damping ratio ``-Re s / |s|`` of the mode whose undamped eigenvalue is near ``s0``, with a constant
    damper ``c``: :func:`hanging_rope_eigenvalue` continued from ``c = 0`` over a geometric ladder."""
    s = hanging_rope_eigenvalue(params, 0.0, s0)
    for cc in np.geomspace(1e-2, c, n_continuation) if c > 1e-2 else [c]:
        s = hanging_rope_eigenvalue(params, float(cc), s)
    return float(-s.real / abs(s))


def damped_exponentials(x: ArrayLike, dt: float, order: int) -> Array:
    """Complex exponents ``s_k`` (1/s) of ``x(t_n) ~ sum_k a_k exp(s_k t_n)``, ``t_n = n dt``, by the matrix-pencil
    method (Hua and Sarkar, 1990): a model-free measurement of the decay rates ``-Re s_k`` and frequencies
    ``Im s_k`` in a sampled free response, e.g. a simulated sway record. ``order`` is the number of exponentials
    kept (two per oscillating mode). Returns them sorted by ``|Im s|``.
    """
    x = np.asarray(x, dtype=float)
    L = x.size // 3
    Y = np.lib.stride_tricks.sliding_window_view(x, L + 1)  # Hankel, (n - L, L + 1)
    _, _, Vh = np.linalg.svd(Y, full_matrices=False)
    Vr = Vh[:order].T  # dominant right singular vectors, (L + 1, order)
    z = np.linalg.eigvals(np.linalg.pinv(Vr[:-1]) @ Vr[1:])
    s = np.log(z.astype(complex)) / dt
    return s[np.argsort(np.abs(s.imag))]


# ---------------------------------------------------------------------------------------------- the moving car
#: ``t -> (l, l', l'')``: the rope length (m) and its derivatives, e.g. ``lambda t: CarTrip(...).state(t)[:3]``.
LengthFn = Callable[[float], tuple[float, float, float]]
#: ``t -> (f1, f1', f1'', f2, f2', f2'')``: both ends' lateral motion.
EndsFn = Callable[[float], tuple[float, float, float, float, float, float]]


@dataclass(frozen=True)
class MovingPDESolution:
    """PDE (1) with a moving car on the grid ``zeta_k = k / n_cells`` of the stretched span (heights ``z = zeta l``
    above the car). ``u`` and ``p`` (the lateral velocity of the rope's material points, ``u_t`` at fixed ``z``) at
    every node including the ends, shape ``(n_t, n_cells + 1)``; ``l`` the rope length at ``t``."""

    t: Array
    zeta: Array
    l: Array
    u: Array
    p: Array
    nfev: int

    def at(self, z: float) -> tuple[Array, Array]:
        """``u`` and ``p`` at the height ``z`` (m) above the car (linear between nodes), each ``(n_t,)``."""
        zeta = z / self.l
        return (
            np.array([np.interp(s, self.zeta, row) for s, row in zip(zeta, self.u, strict=True)]),
            np.array([np.interp(s, self.zeta, row) for s, row in zip(zeta, self.p, strict=True)]),
        )


def solve_moving_pde(
    params: RopeParams,
    length: LengthFn,
    U: float,
    ends: EndsFn,
    u0_fn: ProfileFn,
    p0_fn: ProfileFn,
    t_eval: ArrayLike,
    n_cells: int,
    *,
    breaks: Sequence[float] = (),
    rtol: float = 1e-9,
    atol: float = 1e-11,
) -> MovingPDESolution:
    r"""Solve PDE (1) for a moving car by finite differences, written from (1) alone (no modes, no change (6)).

    Every material point of the span moves down at ``v = l'``, so in the height above the car ``z = l(t) - y``
    (fixed for a material point) PDE (1) is ``rho u_tt + c_p u_t - (T u_z)_z + U delta(z - l_dp) (u_t - v_ref) = 0``
    with ``u_t`` at fixed ``z``, on ``0 < z < l(t)``, ``u(0) = f2``, ``u(l(t)) = f1``, and ``T = (m_e / n + rho z)
    (g - l'') + M_cs g / (2 n)``. Mapped to the fixed interval ``zeta = z / l in [0, 1]`` (``nu = l' / l``), with
    ``p = u_t`` at fixed ``z`` as the second unknown::

        u_t|zeta = p + zeta nu u_zeta,
        rho p_t|zeta = rho zeta nu p_zeta - c_p p + l^-2 (T u_zeta)_zeta
                       - U (p(zeta_d) - v_ref) delta(zeta - zeta_d) / l,

    central differences (flux form for the tension), second order in ``1 / n_cells``. The top end's velocity
    ``p(1) = f1' - nu u_zeta(1)`` (from ``u(l(t), t) = f1``) by a one-sided second-order difference. The damper,
    ``zeta_d = l_dp / l(t)``, moves across the grid: its velocity is interpolated linearly between the two nodes
    around it and its force shared between them with the same weights (first order in the kink's position).
    Integrated by ``solve_ivp`` (Radau, the sparse Jacobian of the linear system at each time).

    Args:
        length: ``t -> (l, l', l'')``.
        U: damper coefficient (N s/m), constant; ``v_ref = f2'`` for ``damper_velocity="relative"``, else 0.
        ends: ``t -> (f1, f1', f1'', f2, f2', f2'')``.
        u0_fn, p0_fn: ``u`` and ``p`` at ``t_eval[0]`` as functions of the height ``z`` (m) above the car.
        breaks: times where the jerk jumps (a trip's knots): the integration restarts there.
    """
    if not (np.isfinite(U) and U >= 0):
        raise ValueError(f"U={U!r} is not allowed: U must be a finite number >= 0 N s/m")
    if not (isinstance(n_cells, (int, np.integer)) and n_cells >= 4):
        raise ValueError(f"n_cells={n_cells!r} is not allowed: n_cells must be an integer >= 4")
    p = params
    n, m = int(n_cells), int(n_cells) - 1
    dz = 1.0 / n
    zeta = np.linspace(0.0, 1.0, n + 1)
    half = 0.5 * (zeta[:-1] + zeta[1:])
    t_eval = np.atleast_1d(np.asarray(t_eval, dtype=float))
    relative = p.damper_velocity == "relative"

    # x' = A(t) x + b(t) for x = (u_1..u_{n-1}, p_1..p_{n-1}); A(t) is a sum of fixed sparse blocks times scalars.
    zi = zeta[1:-1]
    adv = zi / (2 * dz)  # times nu
    ADV = sp.diags([-adv[1:], adv[:-1]], [-1, 1], shape=(m, m))

    # (T u_zeta)_zeta / (rho l^2) with T = T0 + T1 zeta at the half nodes, T0 = m_e / n (g - a) + M_cs g / (2 n),
    # T1 = rho l (g - a): unit-coefficient flux operators for both parts.
    def flux(cw: Array) -> sp.spmatrix:
        return sp.diags([cw[1:m], -(cw[:m] + cw[1:]), cw[1:m]], [-1, 0, 1], shape=(m, m))

    FLUX0, FLUX1 = flux(np.ones(n)), flux(half)
    I_m, Z_m = sp.identity(m), sp.csr_matrix((m, m))
    TOP = sp.lil_matrix((m, m))  # p_n = f1' - nu (3 f1 - 4 u_{n-1} + u_{n-2}) / (2 dz) seen by node n - 1's advection
    TOP[m - 1, m - 1], TOP[m - 1, m - 2] = adv[-1] * 4 / (2 * dz), -adv[-1] / (2 * dz)  # times nu^2
    blocks = {
        "const": sp.bmat([[Z_m, I_m], [Z_m, -p.c_p / p.rho * I_m]]),
        "nu": sp.bmat([[ADV, None], [None, ADV]]),
        "nu2": sp.bmat([[Z_m, None], [TOP, Z_m]]),
        "flux0": sp.bmat([[Z_m, None], [FLUX0, Z_m]]),
        "flux1": sp.bmat([[Z_m, None], [FLUX1, Z_m]]),
    }
    blocks = {k_: v.tocsr() for k_, v in blocks.items()}

    def system(t: float) -> tuple[sp.csr_matrix, Array]:
        l, ld, ldd = length(t)
        f1, f1d, _, f2, f2d, _ = ends(t)
        nu, ga = ld / l, p.g - ldd
        T0 = p.m_e / p.n_ropes * ga + 0.5 * p.M_cs / p.n_ropes * p.g
        k2 = 1.0 / (p.rho * l * l * dz * dz)
        A = (
            blocks["const"] + nu * blocks["nu"] + nu * nu * blocks["nu2"]
            + (T0 * k2) * blocks["flux0"] + (p.rho * l * ga * k2) * blocks["flux1"]
        )  # fmt: skip
        b_ = np.zeros(2 * m)
        c_lo, c_hi = (T0 + p.rho * l * ga * half[0]) * k2, (T0 + p.rho * l * ga * half[-1]) * k2
        p_top = f1d - nu * 3 * f1 / (2 * dz)  # the known part of p_n
        b_[0] -= nu * adv[0] * f2
        b_[m - 1] += nu * adv[-1] * f1
        b_[m] += c_lo * f2 - nu * adv[0] * f2d
        b_[2 * m - 1] += c_hi * f1 + nu * adv[-1] * p_top
        # The damper between nodes j and j + 1 (nodes 0 and n are the ends, whose p is known).
        zd = p.l_dp / l / dz
        j = min(int(np.floor(zd)), n - 1)
        th = zd - j
        wts = {j: 1.0 - th, j + 1: th}
        gain = U / (p.rho * l * dz)
        v_ref = f2d if relative else 0.0
        rows, cols, vals = [], [], []
        for r, wr in wts.items():
            if not 1 <= r <= m:
                continue
            b_[m + r - 1] += gain * wr * v_ref
            for s_, ws in wts.items():
                if 1 <= s_ <= m:
                    rows.append(m + r - 1)
                    cols.append(m + s_ - 1)
                    vals.append(-gain * wr * ws)
                elif s_ == 0:
                    b_[m + r - 1] -= gain * wr * ws * f2d
        if rows:
            A = A + sp.csr_matrix((vals, (rows, cols)), shape=(2 * m, 2 * m))
        return A.tocsr(), b_

    def rhs(t: float, x: Array) -> Array:
        A, b = system(t)
        return A @ x + b

    l0 = length(float(t_eval[0]))[0]
    zi = zeta[1:-1] * l0
    x0 = np.concatenate([np.asarray(u0_fn(zi), dtype=float), np.asarray(p0_fn(zi), dtype=float)])
    t0, t1 = float(t_eval[0]), float(t_eval[-1])
    cuts = np.union1d([t0, t1], [k for k in breaks if t0 < k < t1])
    x, out, nfev = x0, np.empty((t_eval.size, 2 * m)), 0
    for a, b in itertools.pairwise(cuts):
        if b <= a:
            continue
        sel = (t_eval >= a) & ((t_eval <= b) if b == t1 else (t_eval < b))
        res = solve_ivp(
            rhs, (a, b), x, method="Radau", t_eval=np.concatenate([t_eval[sel][t_eval[sel] < b], [b]]),
            jac=lambda t, x: system(t)[0], rtol=rtol, atol=atol,
        )  # fmt: skip
        if not res.success:
            raise RuntimeError(f"solve_ivp failed: {res.message}")
        out[sel] = res.y[:, : sel.sum()].T
        x, nfev = res.y[:, -1], nfev + res.nfev
    ls = np.array([length(float(t))[0] for t in t_eval])
    u = np.zeros((t_eval.size, n + 1))
    pv = np.zeros_like(u)
    u[:, 1:-1], pv[:, 1:-1] = out[:, :m], out[:, m:]
    for i, t in enumerate(t_eval):
        l, ld, _ = length(float(t))
        f1, f1d, _, f2, f2d, _ = ends(float(t))
        u[i, 0], u[i, -1] = f2, f1
        pv[i, 0] = f2d
        pv[i, -1] = f1d - ld / l * (3 * f1 - 4 * u[i, -2] + u[i, -3]) / (2 * dz)
    return MovingPDESolution(t=t_eval, zeta=zeta, l=ls, u=u, p=pv, nfev=int(nfev))
