r"""The rope as a linear time-invariant model ``x' = A x + B u, y = C x + D u`` (or its sampled form). numpy/scipy.

For an LQR, a Kalman filter and clipped-optimal semi-active control the plant is needed as a state-space model
in the form of python-control's ``ss(A, B, C, D, dt)`` (imitated by :class:`StateSpace`, without depending on
python-control).

The modal form
--------------
Both plant models reduce, for the static car, to N oscillators coupled only by the rank-one damper
(:mod:`ropesway_gym.physics.integrator`):

    rho eta'' + c_p eta' + diag(lam) eta + U beta (beta' eta') = (G0 + U G1) f(t),    f = (f1, f1', f1''),   (M)

* the paper's Galerkin model (eq. (ODE_model), ``M q'' + (C + C~ U) q' + K q = F(t) + F~(t) U`` with
  ``M = rho I``, ``C = c_p I``, ``C~ = phi(y_d) phi(y_d)'``): ``K = V diag(lam) V'``, ``eta = V' q``,
  ``beta = V' phi(y_d)``, ``G0 f = V' F``, ``G1 f = V' F~``;
* the converged finite-element model (:mod:`ropesway_gym.physics.converged`): already modal, ``beta = V' e_d``.

``f1`` is the machine-room displacement of eq. (BC1), ``f2 = r f1`` follows from eq. (BC_relation), and
``U = k_dp`` (N s/m) is the damper coefficient of PDE (1). Units: ``eta`` in m^(3/2) (like ``q``: the deflection
is ``w = sum_j q_j phi_j`` (eq. discretization_1) with ``phi_j`` in m^(-1/2)), ``lam`` in N/m^2, ``beta`` in m^(-1/2),
``G0, G1`` per unit of ``f``. :func:`modal_form` collects them from the plant-model protocol
(:class:`ropesway_gym.physics.plant.PlantModel`), the same quantities :class:`ropesway_gym.physics.plant.BatchPlant`
integrates.

The damper as an input
----------------------
The damper acts on the rope as a point force at ``y_d = l - l_dp``. PDE (1)'s term ``k_dp u_t delta(y - y_d)``,
with ``u = w + ubar`` (change of coordinates (6), ``ubar = (1 - xi) f1 + xi f2`` the line joining the rope's
ends), is the force ``F_d = -U (w_t(y_d) + ubar_t(y_d))`` (positive in the direction of ``w``), which enters
(M) through the virtual work ``F_d delta w(y_d) = F_d beta' delta eta``, i.e. as ``beta F_d``: its part
``-U beta (beta' eta')`` on the left, its part ``-U beta ubar_t(y_d) = U G1 f`` on the right
(``G1 = -beta ubar_d'`` with ``ubar_t(y_d) = ubar_d' f``; for ``damper_velocity="relative"`` the car's velocity
``f2'`` is subtracted from ``ubar_t``). Hence

* ``damper_velocity`` ``v_d = w_t(y_d) = beta' eta'`` (m/s): the deflection's velocity at the damper, what the env
  reports as ``info["damper_velocity"]``;
* ``damper_stroke_velocity`` ``v_s = v_d + ubar_d' f`` (m/s): the velocity the damper resists (the rope's absolute
  velocity at ``y_d`` for PDE (1), or relative to the car); ``F_d = -U v_s``, and a semi-active damper can only
  give forces with ``F_d v_s <= 0``.

:func:`plant_statespace` holds the damping at a constant ``U0`` inside ``A`` (the passive part) and makes the rest
of the damper force an input: ``u_d = F_d + U0 v_s`` (N), so a damper of coefficient ``U`` is the feedback
``u_d = -(U - U0) v_s`` (``-U v_s`` for ``U0 = 0``: the ``-U (v_d - v_ref)`` of a semi-active damper with
``v_ref = -ubar_d' f``). With ``x = (eta, eta')``:

    A = [[0, I], [-diag(lam) / rho, -(c_p I + U0 beta beta') / rho]],
    B = [[0, 0], [beta / rho, (G0 + U0 G1) / rho]]    (inputs u_d, f1, f1', f1''),

and the outputs are rows of ``x`` (plus ``D = ubar_d'`` for ``v_s``): the sway ``w(y_s)`` at the sensors
(Remark 2: the deflection relative to the line joining the ends, what the laser sensors measure), the mid-rope
sway ``w(l / 2)``, ``v_d``, ``v_s`` and optionally the paper's coordinates ``q``, ``q'``.

Sampling
--------
:meth:`StateSpace.to_discrete` is the exact zero-order hold: the inputs held over each period ``h``,
``[[Ad, Bd], [0, I]] = expm([[A, B], [0, 0]] h)``, which is what the plant does with ``U`` (held over each sample)
and what a controller does with ``u_d`` (held over each decision, ``dt * frame_skip``). The disturbance ``f`` is
not held by the plant, which sees the exact ``f(t)``: driven by ``f(t_k)`` held over ``[t_k, t_k + h)`` the model
lags the plant by half a period (``y(t - h/2)``, an error ``-(h/2) y' + O(h^2)``); driven by ``f(t_k + h/2)``
it agrees to ``O(h^2)`` (``tests/test_statespace.py`` measures both).

Modal truncation
----------------
``n_retained`` keeps the first (lowest) modes: ``A, B, C`` of the truncated model are the first modes' block of
the full one, exactly (the modes are coupled only through ``beta``, whose entries are kept). Truncating the
converged plant gives a reduced modal model for control design; it has no static correction, so it overstates the
damping a damper near the car gives (:mod:`ropesway_gym.physics.converged`, "Size and time step"): check a design on the
full model.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ropesway_gym._checks import is_finite, is_int, require

if TYPE_CHECKING:  # the protocol only: importing plant.py would import numba
    from ropesway_gym.physics.plant import PlantModel

Array = NDArray[np.float64]

#: Names of the disturbance inputs: the machine-room displacement of eq. (BC1) and its two derivatives.
DISTURBANCE_NAMES = ("f1", "f1_dot", "f1_ddot")


# ---------------------------------------------------------------------------------------------- the modal form
#: What :func:`modal_form` reads of a model: the plant-model protocol (:class:`ropesway_gym.physics.plant.PlantModel`).
_PROTOCOL = ("params", "lam", "beta", "from_q", "to_q", "forcing_basis", "mode_shapes", "own")


@dataclass(frozen=True, eq=False)
class ModalForm:
    """The rope in the modal form (M) of the module docstring, for the static car.

    Attributes:
        lam: modal stiffnesses (N,), ascending, N/m^2.
        rho, c_p: mass (kg/m) and distributed damping (N s/m^2) per unit length, shared by all modes.
        beta: the damper's row (N,), m^(-1/2): ``w(y_d) = beta' eta``.
        G0, G1: forcing (N, 3) by ``f = (f1, f1', f1'')`` without and per unit of damper coefficient.
        from_q: (n_q, N), ``eta = q @ from_q``; to_q: (N, n_q), ``q = eta @ to_q`` (the paper's coordinates).
        own_map: (n_own, N), the model's own coordinates (those its ``mode_shapes`` act on) ``= own_map @ eta``:
            ``V`` (``q = V eta``) for the Galerkin model, the identity for the converged one.
        model: the model this is the modal form of.
    """

    lam: Array
    rho: float
    c_p: float
    beta: Array
    G0: Array
    G1: Array
    from_q: Array
    to_q: Array
    own_map: Array
    model: PlantModel

    def __repr__(self) -> str:
        return f"ModalForm({self.n_modes} modes of {type(self.model).__name__})"

    @property
    def n_modes(self) -> int:
        return int(self.lam.size)

    @property
    def ubar_d(self) -> Array:
        """``ubar_d`` (3,): the velocity ``ubar_t(y_d) = ubar_d' f`` (m/s) that the damper resists besides the
        deflection's, from ``G1 = -beta ubar_d'`` (module docstring)."""
        return -(self.beta @ self.G1) / (self.beta @ self.beta)

    def mode_shapes(self, y: ArrayLike) -> Array:
        """Rows ``phi(y)`` in modal coordinates, ``w(y) = phi(y) @ eta`` (m); shape ``(N,)`` or ``(len(y), N)``."""
        return self.model.mode_shapes(np.asarray(y, dtype=float)) @ self.own_map

    def state_from_q(self, q: ArrayLike, q_dot: ArrayLike) -> Array:
        """The modal state ``x = (eta, eta')`` (2 N,) of the paper's coordinates ``(q, q')`` (as BatchPlant.reset)."""
        return np.concatenate([np.asarray(q, float) @ self.from_q, np.asarray(q_dot, float) @ self.from_q])


def modal_form(model: PlantModel) -> ModalForm:
    """The modal form (M) of ``model`` (module docstring), read through the plant-model protocol
    (:class:`ropesway_gym.physics.plant.PlantModel`) that :class:`ropesway_gym.physics.plant.BatchPlant` integrates,
    so the
    coordinates are the plant's: :class:`RopeModel` (static car; the eigen-coordinates ``eta = V' q`` of ``K``)
    or :class:`ConvergedRopeModel` (modal already). ``G0, G1`` are its ``forcing_basis()``: ``F + F~ U`` per unit
    of ``f``, with ``f2 = r f1`` (eq. (BC_relation)).
    """
    missing = [a for a in _PROTOCOL if not hasattr(model, a)]
    if missing or isinstance(model, type):
        raise ValueError(
            f"model={model!r} is not allowed: model must be a plant model (RopeModel, ConvergedRopeModel:"
            f" {', '.join(_PROTOCOL)})"
        )
    p = model.params
    G0, G1 = model.forcing_basis()
    n = model.lam.size
    out = ModalForm(
        lam=_frozen(model.lam), rho=float(p.rho), c_p=float(p.c_p), beta=_frozen(model.beta), G0=_frozen(G0),
        G1=_frozen(G1), from_q=_frozen(model.from_q), to_q=_frozen(model.to_q),
        own_map=_frozen(np.asarray(model.own(np.eye(n))).T), model=model,
    )  # fmt: skip
    # The damper's forcing is the point force through beta (module docstring): G1 = -beta ubar_d'.
    rank_one = np.allclose(out.G1, -np.outer(out.beta, out.ubar_d), rtol=1e-12, atol=1e-12 * np.abs(out.G1).max())
    require(rank_one, "model", model, "a model whose damper forcing G1 is -beta ubar_d' (a point damper at y_d)")
    return out


# ---------------------------------------------------------------------------------------------- the LTI model
@dataclass(frozen=True, eq=False)
class StateSpace:
    """``x' = A x + B u, y = C x + D u`` (``dt`` None, continuous) or ``x[k+1] = A x[k] + B u[k], y[k] = C x[k] +
    D u[k]`` (sampled every ``dt`` s), as python-control's ``ss(A, B, C, D, dt)``.

    The matrices are stored as read-only float arrays; names default to ``x[i]``, ``u[i]``, ``y[i]`` and must be
    unique. Checked when made: shapes ``A (n, n)``, ``B (n, m)``, ``C (p, n)``, ``D (p, m)``, finite real entries,
    ``dt`` None or a finite number > 0.
    """

    A: Array
    B: Array
    C: Array
    D: Array
    dt: float | None = None
    input_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()
    state_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        A = _matrix("A", self.A)
        n = A.shape[0]
        require(A.shape == (n, n), "A", self.A, f"square, got shape {A.shape}")
        B = _matrix("B", self.B)
        require(B.shape[0] == n, "B", self.B, f"of shape (n, m) with n = {n} states, got shape {B.shape}")
        C = _matrix("C", self.C)
        require(C.shape[1] == n, "C", self.C, f"of shape (p, n) with n = {n} states, got shape {C.shape}")
        D = _matrix("D", self.D)
        want = (C.shape[0], B.shape[1])
        require(D.shape == want, "D", self.D, f"of shape (p, m) = {want}, got shape {D.shape}")
        require(self.dt is None or (is_finite(self.dt) and self.dt > 0), "dt", self.dt, "None or a finite number > 0 s")
        for name, value in (("A", A), ("B", B), ("C", C), ("D", D)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "dt", None if self.dt is None else float(self.dt))
        for attr, size, prefix in (("input_names", B.shape[1], "u"), ("output_names", C.shape[0], "y")):
            object.__setattr__(self, attr, _names(attr, getattr(self, attr), size, prefix))
        object.__setattr__(self, "state_names", _names("state_names", self.state_names, n, "x"))

    def __repr__(self) -> str:
        return (
            f"StateSpace(n_states={self.n_states}, inputs={self.input_names}, outputs={self.output_names},"
            f" dt={self.dt})"
        )

    @property
    def n_states(self) -> int:
        return int(self.A.shape[0])

    @property
    def n_inputs(self) -> int:
        return int(self.B.shape[1])

    @property
    def n_outputs(self) -> int:
        return int(self.C.shape[0])

    @property
    def discrete(self) -> bool:
        """True for a sampled model (``dt`` not None)."""
        return self.dt is not None

    def poles(self) -> NDArray[np.complex128]:
        """Eigenvalues of ``A`` (1/s if continuous; multipliers per period if discrete)."""
        return np.linalg.eigvals(self.A).astype(complex)

    def input_index(self, names: str | Sequence[str]) -> list[int]:
        """Positions of the inputs ``names`` (one name or several)."""
        return _index("inputs", self.input_names, names)

    def output_index(self, names: str | Sequence[str]) -> list[int]:
        """Positions of the outputs ``names`` (one name or several)."""
        return _index("outputs", self.output_names, names)

    def select(
        self, inputs: str | Sequence[str] | None = None, outputs: str | Sequence[str] | None = None
    ) -> StateSpace:
        """The same system with only the inputs and outputs named (all if None), in the order given."""
        i = list(range(self.n_inputs)) if inputs is None else self.input_index(inputs)
        o = list(range(self.n_outputs)) if outputs is None else self.output_index(outputs)
        return StateSpace(
            self.A, self.B[:, i], self.C[o], self.D[np.ix_(o, i)], self.dt,
            tuple(self.input_names[k] for k in i), tuple(self.output_names[k] for k in o), self.state_names,
        )  # fmt: skip

    def feedback(self, gain: ArrayLike, inputs: str | Sequence[str], outputs: str | Sequence[str]) -> StateSpace:
        """Close the static loop ``u[inputs] = v + gain @ y[outputs]`` (positive feedback: e.g. a damper of extra
        coefficient ``dU`` is ``feedback(-dU, "u_d", "damper_stroke_velocity")``); ``v`` is the new input of those
        names. ``gain`` is ``(len(inputs), len(outputs))`` (a number for one of each). For a discrete model the
        loop is closed at the sampling instants (not the sampled continuous loop)."""
        i, o = self.input_index(inputs), self.output_index(outputs)
        K = np.asarray(gain, dtype=float)
        K = K.reshape(1, 1) if K.ndim == 0 else K
        require(
            K.shape == (len(i), len(o)) and bool(np.isfinite(K).all()),
            "gain",
            gain,
            f"finite, of shape (len(inputs), len(outputs)) = {(len(i), len(o))}",
        )
        # u = w + S K R (C x + D u)  =>  u = W (w + S K R C x), W = (I - S K R D)^-1.
        SKR = np.zeros((self.n_inputs, self.n_outputs))
        SKR[np.ix_(i, o)] = K
        W = np.linalg.inv(np.eye(self.n_inputs) - SKR @ self.D)
        G = W @ SKR @ self.C
        return StateSpace(
            self.A + self.B @ G, self.B @ W, self.C + self.D @ G, self.D @ W, self.dt,
            self.input_names, self.output_names, self.state_names,
        )  # fmt: skip

    def to_discrete(self, dt: float) -> StateSpace:
        """The exact zero-order-hold sampling of a continuous model at period ``dt`` (s):
        ``[[Ad, Bd], [0, I]] = expm([[A, B], [0, 0]] dt)``, ``C, D`` unchanged."""
        require(self.dt is None, "self.dt", self.dt, "None (a continuous model) to be sampled")
        require(is_finite(dt) and dt > 0, "dt", dt, "a finite number > 0 s")
        Ad, Bd = zoh(self.A, self.B, dt)
        return StateSpace(Ad, Bd, self.C, self.D, float(dt), self.input_names, self.output_names, self.state_names)

    def output(self, x: ArrayLike, u: ArrayLike | None = None) -> Array:
        """``y = C x + D u`` (``u`` zero if None); ``x`` (n,) or (K, n), ``u`` (m,) or (K, m)."""
        x = np.asarray(x, dtype=float)
        y = x @ self.C.T
        return y if u is None else y + np.asarray(u, dtype=float) @ self.D.T

    def step(self, x: ArrayLike, u: ArrayLike | None = None) -> Array:
        """The next state ``A x + B u`` of a discrete model (``u`` zero if None)."""
        require(self.dt is not None, "dt", self.dt, "a sampling period: step a model made by to_discrete(dt)")
        x = np.asarray(x, dtype=float)
        out = x @ self.A.T
        return out if u is None else out + np.asarray(u, dtype=float) @ self.B.T

    def simulate(self, x0: ArrayLike, u: ArrayLike) -> tuple[Array, Array]:
        """Run a discrete model from ``x0`` (n,) with inputs ``u`` (K, m): states ``x[0..K]`` (K + 1, n) and outputs
        ``y[k] = C x[k] + D u[k]`` (K, p)."""
        require(self.dt is not None, "dt", self.dt, "a sampling period: simulate a model made by to_discrete(dt)")
        x0 = np.asarray(x0, dtype=float)
        require(x0.shape == (self.n_states,), "x0", x0, f"of shape ({self.n_states},)")
        u = np.asarray(u, dtype=float)
        require(u.ndim == 2 and u.shape[1] == self.n_inputs, "u", u, f"of shape (K, {self.n_inputs})")
        x = np.empty((u.shape[0] + 1, self.n_states))
        x[0] = x0
        Bu = u @ self.B.T
        AT = self.A.T
        for k in range(u.shape[0]):
            x[k + 1] = x[k] @ AT + Bu[k]
        return x, self.output(x[:-1], u)


def zoh(A: Array, B: Array, h: float) -> tuple[Array, Array]:
    """Exact zero-order-hold sampling ``(Ad, Bd)`` of ``x' = A x + B u`` at period ``h``: ``[[Ad, Bd], [0, I]] =
    expm([[A, B], [0, 0]] h)``; ``B`` (n, m) or (n,) (one input), ``Bd`` of the same shape."""
    n = A.shape[0]
    B2 = B.reshape(n, -1)
    M = np.zeros((n + B2.shape[1], n + B2.shape[1]))
    M[:n, :n], M[:n, n:] = A * h, B2 * h
    E = scipy.linalg.expm(M)
    return E[:n, :n], E[:n, n:].reshape(B.shape)


def plant_statespace(
    model: PlantModel,
    U0: float = 0.0,
    n_retained: int | None = None,
    sensor_y: ArrayLike | None = None,
    dt: float | None = None,
    q_outputs: bool = False,
    modal: ModalForm | None = None,
) -> StateSpace:
    """The rope as an LTI model about the constant damping ``U0`` (module docstring for the equations and signs).

    Args:
        model: the paper's Galerkin model (static car) or the converged finite-element model.
        U0: damper coefficient held inside ``A`` (N s/m), the passive part; ``u_d`` is the rest of the damper force.
        n_retained: keep the first (lowest) ``n_retained`` modes (all if None): the reduced modal model.
        sensor_y: sensor positions (m from the machine room, in (0, l)); None gives the env's default
            (l/4, l/2, 3 l/4); ``()`` no sensor outputs.
        dt: None for the continuous model, else the zero-order-hold sampling at this period (s): the sample ``dt``
            of the plant, or the decision period ``dt * frame_skip`` of an agent.
        q_outputs: also output the paper's coordinates ``q_j`` and ``q_dot_j`` (j = 1..n_q; for the converged
            model the projection of the retained modes' deflection on the sine modes, ``q = eta @ to_q``).
        modal: the :func:`modal_form` of ``model``, if already computed.

    States ``eta_1..eta_r, eta_dot_1..eta_dot_r`` (r = ``n_retained``); inputs ``u_d`` (N), ``f1`` (m), ``f1_dot``
    (m/s), ``f1_ddot`` (m/s^2); outputs ``sway_0..sway_{s-1}`` (m, at ``sensor_y[i]``), ``sway_mid`` (m),
    ``damper_velocity`` and ``damper_stroke_velocity`` (m/s), then ``q_j``, ``q_dot_j`` if ``q_outputs``.
    """
    if modal is None:
        modal = modal_form(model)
    require(modal.model is model, "modal", modal, "None or modal_form(model) of this model")
    require(is_finite(U0) and U0 >= 0, "U0", U0, "a finite number >= 0 N s/m")
    N = modal.n_modes
    ok = n_retained is None or (is_int(n_retained, 1) and n_retained <= N)
    require(ok, "n_retained", n_retained, f"None or an integer in [1, {N}] (the model's modes)")
    require(dt is None or (is_finite(dt) and dt > 0), "dt", dt, "None (continuous) or a finite number > 0 s")
    require(isinstance(q_outputs, (bool, np.bool_)), "q_outputs", q_outputs, "a bool")
    l = model.params.l
    ys = _positions(sensor_y, l)
    r = N if n_retained is None else int(n_retained)
    U0 = float(U0)

    lam, beta, rho = modal.lam[:r], modal.beta[:r], modal.rho
    Z, I = np.zeros((r, r)), np.eye(r)
    A = np.block([[Z, I], [-np.diag(lam) / rho, -(modal.c_p * I + U0 * np.outer(beta, beta)) / rho]])
    G = (modal.G0[:r] + U0 * modal.G1[:r]) / rho
    B = np.zeros((2 * r, 4))
    B[r:, 0] = beta / rho
    B[r:, 1:] = G

    zr = np.zeros(r)
    pos = [modal.mode_shapes(ys).reshape(ys.size, N)[:, :r], modal.mode_shapes(0.5 * l)[None, :r]]
    rows = [np.hstack([P, np.zeros_like(P)]) for P in pos]
    rows += [np.concatenate([zr, beta])[None], np.concatenate([zr, beta])[None]]
    names = [f"sway_{i}" for i in range(ys.size)] + ["sway_mid", "damper_velocity", "damper_stroke_velocity"]
    if q_outputs:
        Tq = modal.to_q[:r].T  # (n_q, r): q = Tq eta
        rows += [np.hstack([Tq, np.zeros_like(Tq)]), np.hstack([np.zeros_like(Tq), Tq])]
        n_q = Tq.shape[0]
        names += [f"q_{j}" for j in range(1, n_q + 1)] + [f"q_dot_{j}" for j in range(1, n_q + 1)]
    C = np.vstack(rows)
    D = np.zeros((C.shape[0], 4))
    D[names.index("damper_stroke_velocity"), 1:] = modal.ubar_d
    states = tuple(f"eta_{j}" for j in range(1, r + 1)) + tuple(f"eta_dot_{j}" for j in range(1, r + 1))
    ss = StateSpace(A, B, C, D, None, ("u_d", *DISTURBANCE_NAMES), tuple(names), states)
    return ss if dt is None else ss.to_discrete(dt)


# ---------------------------------------------------------------------------------------------- helpers
def _frozen(a: Any) -> Array:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


def _matrix(name: str, value: Any) -> Array:
    try:
        a = np.array(value)
    except ValueError:  # ragged
        a = np.empty(0, object)
    ok = a.dtype.kind in "iuf" and a.ndim == 2 and bool(np.isfinite(a).all())
    require(ok, name, value, "a 2-D array of finite real numbers")
    return _frozen(a)


def _names(attr: str, names: Any, size: int, prefix: str) -> tuple[str, ...]:
    if names is None or (isinstance(names, (tuple, list)) and len(names) == 0):
        return tuple(f"{prefix}[{i}]" for i in range(size))
    ok = (
        isinstance(names, (tuple, list))
        and len(names) == size
        and all(isinstance(s, str) for s in names)
        and len(set(names)) == size
    )
    require(ok, attr, names, f"a sequence of {size} unique strings (or empty for {prefix}[0], {prefix}[1], ...)")
    return tuple(names)


def _index(kind: str, known: tuple[str, ...], names: str | Sequence[str]) -> list[int]:
    wanted = [names] if isinstance(names, str) else list(names)
    for s in wanted:
        require(isinstance(s, str) and s in known, kind, names, f"names among {list(known)}")
    return [known.index(s) for s in wanted]


def _positions(sensor_y: ArrayLike | None, l: float) -> Array:
    if sensor_y is None:
        return np.array([0.25 * l, 0.5 * l, 0.75 * l])
    ok = isinstance(sensor_y, (Sequence, np.ndarray)) and not isinstance(sensor_y, str)
    try:
        y = np.array(sensor_y, dtype=float) if ok else np.empty(0)
    except (TypeError, ValueError):
        ok, y = False, np.empty(0)
    ok = ok and y.ndim == 1 and bool(np.all(np.isfinite(y) & (y > 0) & (y < l)))
    ok = ok and not any(isinstance(v, (bool, np.bool_, str)) for v in np.asarray(sensor_y, dtype=object).ravel())
    require(ok, "sensor_y", sensor_y, f"None or a sequence of positions in (0, l) = (0, {l}) m")
    return y
