r"""A converged rope plant: PDE (1) by piecewise-linear finite elements with a node at the damper. numpy/scipy only.

Why this discretisation
-----------------------
The paper's model (:mod:`ropesway_gym.physics.model`) is a Galerkin method with global sine modes. A point damper
puts a slope jump into the rope at ``y_d = l - l_dp``, ``T(y_d) [w_y] = U w_t(y_d)``, which sines
represent only at first order in 1 / N: the 2-mode plant promises ~100 times the damping a real rope
gets, and 800 modes are still 5% off (physics notes, section 2). Here the same Galerkin (Ritz) method
uses local "hat" functions ``N_k(y)`` on a grid that has a **node at the damper**. Then the kink is in the
trial space exactly: on each side of the damper the damped mode shapes are smooth (wavenumber ``j pi / l``),
so the discretisation error is the ordinary ``O((j pi h / l)^2)`` of linear elements, uniformly in the damper
coefficient. No grading towards the damper or the car is needed (measured in
``baselines/converged_plant.py``: a grid refined to 0.1 m near the damper leaves the best ``zeta_1`` the same to
six digits, and raises the highest frequency from 21 Hz to 240 Hz, which the 0.01 s sampling cannot resolve).

Weak form of (1) in the deflection ``w`` of eq. (6) (``w = 0`` at both ends), ``w = sum_k w_k N_k``:

    rho M0 w'' + c_p M0 w' + K w + U e_d (e_d' w') = F(t) + F~(t) U,

* ``M0_kl = int N_k N_l dy`` (consistent mass), ``K_kl = int T(y) N_k' N_l' dy`` with the per-rope tension
  (tension1) (linear in ``y``, so its element mean ``T(y_mid)`` is exact);
* the damper is rank one: ``C~ = e_d e_d'`` (``N_k(y_d) = delta_kd``);
* ``F_k = int N_k [-rho ubar_tt - c_p ubar_t - rho g (f2 - f1) / l] dy`` with the line
  ``ubar = (1 - xi) f1 + xi f2`` of (6), and ``F~ = -e_d ubar_t(y_d)`` (``-e_d (ubar_t(y_d) - f2')`` for the
  relative damper): the same terms as the Galerkin ``F, F~`` of eq. (ODE_model_coefficients), with ``N_k``
  in place of ``phi_k``.

``K`` and ``M0`` are tridiagonal, assembled once and generalized-eigendecomposed once,
``K V = M0 V diag(lambda)``, ``V' M0 V = I``. In the modal coordinates ``eta`` (``w_nodes = V eta``)

    rho eta'' + c_p eta' + diag(lambda) eta + U beta (beta' eta') = G0 f(t) + U G1 f(t),    beta = V' e_d,

exactly the form :class:`ropesway_gym.physics.integrator.ModalGaussLegendre` integrates at O(N) per step.

Size and time step
------------------
``n_elements`` (default :data:`DEFAULT_ELEMENTS` = 200, i.e. 199 modes for the 1 m damper) uniform elements
of ``h ~ l / n_elements``, on ``[0, y_d]`` and ``[y_d, l]`` separately. Measured on the paper's rope against
the exact Bessel-function solution (:func:`ropesway_gym.physics.pde.hanging_rope_eigenvalue`): first-mode
damping ratio within 1e-4 relative for every ``U`` in ``[1e2, 1e6]`` N s/m, natural frequencies within
1.1e-3 up to mode 10 (0.8 Hz) and 4.4e-3 up to mode 20. The highest mode is 21 Hz, ``omega_max dt = 1.3``
at the 0.01 s sampling: every mode is resolved by the 4th-order Gauss-Legendre step (its phase error there is
~0.4%, below the spatial error of that mode), so there are no substeps and no truncated modes. The damper
itself can be stiff (``U / (rho h)`` up to ~1e6 1/s at ``c_max``); the A-stable, algebraically stable step
stays bounded and passive, and its first-mode damping ratio (eigenvalues of the one-sample map) is that of
the continuous model to 3e-8 for every ``U`` up to 1e6 N s/m (``baselines/converged_plant.py``). Truncating the
modes above a frequency instead (no static correction) would stiffen the rope at the damper and overstate the
damping again: keeping only the modes below 10 Hz raises the best ``zeta_1`` by 35%.

Coordinates
-----------
The plant's state is the modal ``(eta, eta_dot)``. Scenarios set, and ``info`` / ``observation="state"``
report, the paper's sine-mode coordinates ``q`` of its first ``n_q`` modes (eq. discretization_1), so
policies and scenarios are the same on both plants: :attr:`from_q` maps ``q`` to ``eta`` (the deflection
``sum_j q_j phi_j`` interpolated at the nodes), :attr:`to_q` maps ``eta`` to ``q_j = int w phi_j dy`` (exact
projection of the piecewise-linear deflection). Sensor readings use :meth:`mode_shapes` rows in modal
coordinates, precomputed: O(N) per reading.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ropesway_gym.params import RopeParams
from ropesway_gym.physics.model import BoundaryMotion, RopeModel, unit_forcing

Array = NDArray[np.float64]

#: Elements of the converged plant (module docstring: why this is converged).
DEFAULT_ELEMENTS = 200


def fe_grid(params: RopeParams, n_elements: int) -> tuple[Array, int]:
    """Nodes ``y_0 = 0 < ... < y_n = l`` (m) and the index ``d`` of the damper node ``y_d = l - l_dp``.

    Uniform elements of about ``h = l / n_elements``: ``max(1, round(y_d / h))`` of them on ``[0, y_d]`` and
    ``max(1, round(l_dp / h))`` on ``[y_d, l]``.
    """
    if not (isinstance(n_elements, (int, np.integer)) and not isinstance(n_elements, bool) and n_elements >= 2):
        raise ValueError(f"n_elements={n_elements!r} is not allowed: n_elements must be an integer >= 2")
    h = params.l / n_elements
    n_left, n_right = max(1, round(params.y_d / h)), max(1, round(params.l_dp / h))
    y = np.concatenate([np.linspace(0.0, params.y_d, n_left + 1), np.linspace(params.y_d, params.l, n_right + 1)[1:]])
    return y, n_left


class ConvergedRopeModel:
    """PDE (1), static car, by linear finite elements with a node at the damper, in modal coordinates.

    Args:
        params: rope parameters.
        n_elements: about how many elements (:func:`fe_grid`); the state has ``n_elements - 1`` modes or so.
        n_q: number of the paper's sine-mode coordinates ``q`` for states given and reported (module docstring).
        nodes: a grid of one's own instead of :func:`fe_grid`'s (for studies), with ``y_d`` a node.

    Attributes:
        y: grid nodes (m); ``d``: index of the damper node.
        lam: modal stiffnesses ``lambda`` (N,), ascending; ``V``: nodal values of the modes at the interior
            nodes (N, N), ``V' M0 V = I``.
        beta: the damper's row ``V' e_d`` (N,).
        from_q: (n_q, N), ``eta = q @ from_q``; to_q: (N, n_q), ``q = eta @ to_q``.
        coords: the paper's Galerkin model of ``n_q`` modes, whose coordinates ``q`` are.
    """

    def __init__(
        self, params: RopeParams, n_elements: int = DEFAULT_ELEMENTS, n_q: int = 2, nodes: ArrayLike | None = None
    ) -> None:
        self.params = params
        if nodes is None:
            self.y, d = fe_grid(params, n_elements)
        else:  # a grid of one's own (studies): increasing from 0 to l, with y_d a node
            self.y = np.asarray(nodes, dtype=float)
            d = int(np.argmin(np.abs(self.y - params.y_d)))
            ok = self.y[0] == 0 and self.y[-1] == params.l and np.all(np.diff(self.y) > 0) and 0 < d < self.y.size - 1
            if not (ok and abs(self.y[d] - params.y_d) < 1e-9 * params.l):
                raise ValueError(
                    f"nodes={nodes!r} is not allowed: nodes must increase from 0 to l = {params.l} m through y_d"
                )
        self.n_elements = self.y.size - 1
        self.d = d - 1  # interior index (node 0 is the machine room)
        h = np.diff(self.y)
        T = np.array([params.tension(v) for v in 0.5 * (self.y[:-1] + self.y[1:])])
        k = T / h
        # Tridiagonal K and M0 on the interior nodes 1..n-1 (element e joins nodes e and e + 1).
        K = np.diag(k[:-1] + k[1:]) - np.diag(k[1:-1], 1) - np.diag(k[1:-1], -1)
        M0 = np.diag((h[:-1] + h[1:]) / 3.0) + np.diag(h[1:-1] / 6.0, 1) + np.diag(h[1:-1] / 6.0, -1)
        self.K, self.M0 = K, M0
        import scipy.linalg

        self.lam, self.V = scipy.linalg.eigh(K, M0)
        self.n_modes = self.lam.size
        self.beta = self.V[self.d].copy()
        self.coords = RopeModel(params, n_q)

        # Load integrals: int N_k and int N_k y over the interior nodes, exact for hat functions.
        self._int_N = 0.5 * (h[:-1] + h[1:])
        ya, yb = self.y[:-1], self.y[1:]
        rise = h * (ya + 2 * yb) / 6.0  # int of N on the element where N rises to 1 at its right node
        fall = h * (2 * ya + yb) / 6.0
        self._int_Ny = rise[:-1] + fall[1:]
        unit = np.eye(6)
        cols = [self._nodal_forcing(BoundaryMotion(*e)) for e in unit]
        self._F_basis = self.V.T @ np.stack([c[0] for c in cols], axis=1)  # modal, (N, 6)
        self._F_tilde_basis = np.outer(self.beta, [c[1] for c in cols])

        # q <-> eta. Interpolation of sum_j q_j phi_j at the nodes, then eta = V' M0 w.
        y_int = self.y[1:-1]
        self.from_q = (self.coords.mode_shapes(y_int).T @ M0) @ self.V  # (n_q, N)
        # q_j = int w phi_j: Gauss-Legendre on each element (6 points: phi_j N_k is smooth on an element).
        xg, wg = np.polynomial.legendre.leggauss(6)
        t = 0.5 * (xg + 1.0)
        yq = ya[:, None] + h[:, None] * t  # (n_el, 6)
        phi = self.coords.mode_shapes(yq.reshape(-1)).reshape(h.size, t.size, n_q)
        wq = 0.5 * h[:, None] * wg  # (n_el, 6)
        right = np.einsum("eg,eg,egj->ej", wq, np.broadcast_to(t, yq.shape), phi)  # int N_{e+1} phi_j on element e
        left = np.einsum("eg,eg,egj->ej", wq, np.broadcast_to(1.0 - t, yq.shape), phi)  # int N_e phi_j
        B = right[:-1] + left[1:]  # (n_int, n_q)
        self.to_q = self.V.T @ B  # (N, n_q)

    def _nodal_forcing(self, b: BoundaryMotion) -> tuple[Array, float]:
        """Nodal ``F`` (n_int,) and the damper's ``-ubar_t(y_d)`` (module docstring), static car."""
        p = self.params
        l = p.l
        # -rho ubar_tt - c_p ubar_t - rho g (f2 - f1) / l, linear in y: alpha + gamma y
        alpha = -p.rho * b.f1_ddot - p.c_p * b.f1_dot - p.rho * p.g * (b.f2 - b.f1) / l
        gamma = (-p.rho * (b.f2_ddot - b.f1_ddot) - p.c_p * (b.f2_dot - b.f1_dot)) / l
        F = alpha * self._int_N + gamma * self._int_Ny
        xi_d = p.xi_d
        ubar_t = (1 - xi_d) * b.f1_dot + xi_d * b.f2_dot
        if p.damper_velocity == "relative":
            ubar_t -= b.f2_dot
        return F, -ubar_t

    def forcing(self, boundary: BoundaryMotion) -> tuple[Array, Array]:
        """``G(t) = V' F(t)`` and ``V' F~(t)`` in modal coordinates (the right-hand side above), each (N,)."""
        b = boundary
        bv = np.array([b.f1, b.f1_dot, b.f1_ddot, b.f2, b.f2_dot, b.f2_ddot])
        return self._F_basis @ bv, self._F_tilde_basis @ bv

    def forcing_basis(self, channels: int = 3) -> tuple[Array, Array]:
        """``G0, G1`` (N, channels): :meth:`forcing`, already modal, per unit of ``(f1, f1', f1'')`` (the car by eq.
        BC_relation), or of ``(f1, f1', f1'', f2, f2', f2'')`` for 6 channels (the plant-model protocol,
        :class:`ropesway_gym.physics.plant.PlantModel`; :func:`ropesway_gym.physics.model.unit_forcing`)."""
        return unit_forcing(self, channels)

    def own(self, eta: Array) -> Array:
        """The coordinates :meth:`mode_shapes` acts on: the modal ``eta`` itself."""
        return eta

    def mode_shapes(self, y: ArrayLike) -> Array:
        """Deflection of each mode at ``y`` (linear between nodes): ``w(y) = mode_shapes(y) @ eta``; shape ``(N,)``
        or ``(len(y), N)``. Precompute it for fixed positions (sensors): a reading is then O(N)."""
        y = np.asarray(y, dtype=float)
        ya = np.atleast_1d(y)
        nodal = np.zeros((ya.size, self.y.size))
        i = np.clip(np.searchsorted(self.y, ya, side="right") - 1, 0, self.y.size - 2)
        t = (ya - self.y[i]) / (self.y[i + 1] - self.y[i])
        rows = np.arange(ya.size)
        nodal[rows, i] = 1.0 - t
        nodal[rows, i + 1] += t
        out = nodal[:, 1:-1] @ self.V
        return out[0] if y.ndim == 0 else out

    def sway(self, eta: Array, y: ArrayLike) -> Array:
        """Deflection ``w(y)`` (m) of the modal state ``eta``."""
        return self.mode_shapes(y) @ eta

    @cached_property
    def natural_frequencies(self) -> Array:
        """Undamped natural frequencies (Hz), ascending: ``sqrt(lambda / rho) / (2 pi)``."""
        return np.sqrt(self.lam / self.params.rho) / (2 * np.pi)

    @property
    def energy_ref(self) -> float:
        """The reward's energy unit, the same as the paper plant's (:attr:`RopeModel.energy_ref`), J."""
        return self.coords.energy_ref

    def eigenvalue(self, c: float, mode: int = 1) -> complex:
        """Complex eigenvalue ``s`` (1/s, ``Im s > 0``) of mode ``mode`` with a constant damper ``c`` (N s/m).

        With ``eta = v e^(s t)`` the rank-one damper gives the secular equation
        ``1 + c s sum_j beta_j^2 / D_j(s) = 0``, ``D_j = rho s^2 + c_p s + lambda_j``; multiplied by ``D_mode``
        to remove its pole, it is solved by Newton's method from ``s = i omega_mode``, continued in ``c``: O(N)
        per iteration.
        """
        if not (np.isfinite(c) and c >= 0):
            raise ValueError(f"c={c!r} is not allowed: c must be a finite number >= 0 N s/m")
        m = mode - 1
        rho, c_p, lam = self.params.rho, self.params.c_p, self.lam
        b2 = self.beta**2
        others = np.arange(lam.size) != m
        s = complex(-0.5 * c_p / rho, np.sqrt(lam[m] / rho))
        for cc in np.geomspace(1e-3, c, 80) if c > 1e-3 else [c]:
            for _ in range(60):
                D = rho * s * s + c_p * s + lam
                dD = 2 * rho * s + c_p
                S = np.sum(b2[others] / D[others])
                dS = -np.sum(b2[others] * dD / D[others] ** 2)
                g = D[m] + cc * s * b2[m] + cc * s * D[m] * S
                dg = dD + cc * b2[m] + cc * (D[m] * S + s * dD * S + s * D[m] * dS)
                step = g / dg
                s -= step
                if abs(step) < 1e-14 * abs(s):
                    break
        return complex(s)

    def damping_ratio(self, c: float, mode: int = 1) -> float:
        """Damping ratio ``-Re s / |s|`` of mode ``mode`` with a constant damper ``c`` (:meth:`eigenvalue`)."""
        s = self.eigenvalue(c, mode)
        return float(-s.real / abs(s))

    def optimal_damper(self, mode: int = 1, c_range: tuple[float, float] = (1e2, 1e6)) -> tuple[float, float]:
        """The constant damper coefficient (N s/m) in ``c_range`` that maximises mode ``mode``'s damping ratio, and
        that ratio: a bounded scalar search on ``log10 c`` (the ratio has a single maximum, Krenk 2000)."""
        from scipy.optimize import minimize_scalar

        res = minimize_scalar(
            lambda x: -self.damping_ratio(10.0**x, mode),
            bounds=np.log10(c_range),
            method="bounded",
            options={"xatol": 1e-4},
        )
        return float(10.0**res.x), float(-res.fun)
