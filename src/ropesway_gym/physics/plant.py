"""The rope as a sampled-data plant: model (ODE_model) + disturbance + integrator."""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ropesway_gym._checks import is_finite, is_int
from ropesway_gym.params import RopeParams
from ropesway_gym.physics.disturbances import Disturbance, DisturbanceBank
from ropesway_gym.physics.integrator import GL2_C, ModalGaussLegendre
from ropesway_gym.physics.model import BoundaryMotion, RopeModel

Array = NDArray[np.float64]


@njit(cache=True)
def dot_rows(x: Array, M: Array) -> Array:
    """``x @ M`` for ``x`` (B, N) and ``M`` (N, K), each sum in order from ``0.0``: the products the env reads the
    plant through (sensors, ``q``, the info), the same numbers in its numpy path and its compiled decision
    (:mod:`ropesway_gym.envs.decision`), where a BLAS product would order them its own way."""
    B, N = x.shape
    K = M.shape[1]
    out = np.empty((B, K))
    for b in range(B):
        for k in range(K):
            acc = 0.0
            for n in range(N):
                acc += x[b, n] * M[n, k]
            out[b, k] = acc
    return out


class PlantModel(Protocol):
    """What a plant model gives :class:`BatchPlant` and the env: the rope in the modal form

        rho eta'' + c_p eta' + diag(lam) eta + U beta (beta' eta') = G0 f(t) + U G1 f(t),

    its outputs as rows acting on its own coordinates (``own(eta)``: ``q`` for the Galerkin model, ``eta``
    for the finite-element one) and the maps to and from the paper's sine coordinates ``q`` of the scenarios,
    the state observation and ``info``. :class:`RopeModel` and :class:`ConvergedRopeModel` implement it."""

    params: RopeParams
    n_modes: int

    @property
    def lam(self) -> Array: ...
    @property
    def beta(self) -> Array: ...
    @property
    def from_q(self) -> Array: ...
    @property
    def to_q(self) -> Array: ...
    @property
    def energy_ref(self) -> float: ...
    @property
    def natural_frequencies(self) -> Array: ...
    def forcing_basis(self, channels: int = 3) -> tuple[Array, Array]: ...
    def mode_shapes(self, y: Any) -> Array: ...
    def own(self, eta: Array) -> Array: ...


class BatchPlant:
    """``n_envs`` ropes of one :class:`RopeModel`, each with its own state, time and disturbance, advanced together
    with their dampers held over each step.

    :meth:`run` advances all ropes over the samples of one decision in one compiled call.
    The integrator (:class:`ModalGaussLegendre`) works in the eigen-coordinates ``eta = V' q`` of ``K``,
    where the rope is N independent oscillators coupled by the rank-one damper, so a step costs O(N);
    ``q, q_dot`` are converted on access. For the static car the forcing is linear in the disturbances' channels
    ``f(t)``, so ``F + F~ U = (F0 + U F1) f(t)`` with ``F0, F1`` tabulated once from :meth:`RopeModel.forcing`
    (``forcing_basis``): ``f = (f1, f1', f1'')`` (3 channels, ``f2`` by eq. BC_relation) while every rope's
    disturbance is of the machine room alone, ``(f1, f1', f1'', f2, f2', f2'')`` (6) when one moves both ends
    (:attr:`DisturbanceBank.n_channels`; a second integrator, made on first use).

    With a :class:`ConvergedRopeModel` (``plant="converged"``) the model is already modal (``V' M0 V = I``):
    the state is its ``(eta, eta_dot)``, and ``q, q_dot`` are the paper's sine-mode coordinates of the deflection,
    in and out through precomputed ``from_q``, ``to_q`` (O(N n_q)).

    Args:
        model: the Galerkin model, or the converged finite-element model.
        dt: sampling time (s); the damper coefficient is held constant over each step.
        substeps: Gauss-Legendre steps per sampling period (1 is accurate to ~1e-10 for the
            paper's 2-mode rope at dt = 0.01 s; more are useful for many-mode plants).
        n_envs: number of ropes.
        variants: other models of the same kind and size (other ropes: length, damping, car mass, ...), for domain
            randomisation: each rope is integrated with model ``variant[i]`` (0: ``model``, ``k``: ``variants[k -
            1]``), set at :meth:`reset`. ``q``, ``q_dot`` and :meth:`energy` are each rope's own.
    """

    def __init__(
        self, model: PlantModel, dt: float, substeps: int = 1, n_envs: int = 1, variants: tuple[PlantModel, ...] = ()
    ) -> None:
        if not (is_finite(dt) and dt > 0):
            raise ValueError(f"dt={dt!r} is not allowed: dt must be a finite number > 0 s")
        if not is_int(substeps, 1):
            raise ValueError(f"substeps={substeps!r} is not allowed: substeps must be an integer >= 1")
        p = model.params
        n = model.n_modes
        self.model = model
        self.dt = float(dt)
        self.substeps = int(substeps)
        self.n_envs = int(n_envs)
        G0, G1 = model.forcing_basis()
        self.lam = model.lam
        #: ``eta = q @ from_q`` and ``q = eta @ to_q``: (n_q, N) and (N, n_q).
        self.from_q, self.to_q = model.from_q, model.to_q
        #: The 3-channel integrator ``(f1, f1', f1'')``; :meth:`integrator_for` gives the 6-channel one.
        self.integrator = ModalGaussLegendre(self.lam, p.rho, p.c_p, model.beta, G0, G1, self.dt / self.substeps)
        self.disturbances = DisturbanceBank(self.n_envs, p.f2_ratio)
        h = self.integrator.h  # collocation times of the substeps, from the start of a sample:
        self._sub = (np.arange(self.substeps)[:, None] * h + GL2_C * h).reshape(-1)
        #: Time of each rope (s), shape (n_envs,).
        self.t = np.zeros(self.n_envs)
        #: Modal states ``(eta, eta_dot)``, shape ``(n_envs, 2, N)``; each step replaces the array (never mutates it).
        self.z = np.zeros((self.n_envs, 2, n))
        #: The models, ``model`` first, and each rope's index into them.
        self.models: tuple[PlantModel, ...] = (model, *variants)
        for k, v in enumerate(variants, 1):
            if type(v) is not type(model) or v.n_modes != n or v.from_q.shape != model.from_q.shape:
                raise ValueError(
                    f"variants[{k - 1}]={v!r} is not allowed: variants must be models of the same kind and size as "
                    f"model ({type(model).__name__}, {n} modes)"
                )
        self.variant = np.zeros(self.n_envs, np.intp)
        self._lam = np.stack([m.lam for m in self.models])  # (K, N)
        self._rho = np.array([m.params.rho for m in self.models])
        self._to_q = np.stack([m.to_q for m in self.models])  # (K, N, n_q)
        #: Integrators by (model, channels), made on first use.
        self._integrators: dict[tuple[int, int], ModalGaussLegendre] = {(0, 3): self.integrator}

    def reset(
        self, i: int, q: ArrayLike, q_dot: ArrayLike, disturbance: Disturbance, t: float = 0.0, variant: int = 0
    ) -> None:
        """Rope ``i`` to the Galerkin state ``(q, q_dot)`` at time ``t`` with a new disturbance (for the converged
        plant ``q`` are the paper's sine-mode coordinates of its first ``n_q`` modes), integrated from now on with
        model ``variant``."""
        if not (0 <= variant < len(self.models)):
            raise ValueError(f"variant={variant!r} is not allowed: variant must be in [0, {len(self.models) - 1}]")
        model = self.models[variant]
        n = model.from_q.shape[0]
        x = np.stack([np.broadcast_to(q, (n,)), np.broadcast_to(q_dot, (n,))]).astype(float)
        self.z = self.z.copy()
        self.z[i] = x @ model.from_q
        self.variant[i] = variant
        self.disturbances.set_f2_ratio(i, model.params.f2_ratio)
        self.disturbances.set(i, disturbance)
        self.t = self.t.copy()
        self.t[i] = float(t)

    @property
    def varied(self) -> bool:
        """Whether the ropes may have different models (``variants`` given)."""
        return len(self.models) > 1

    def per_rope(self, x: Array, table: Array) -> Array:
        """``x[i] @ table[variant[i]]`` for every rope (``x @ table[0]`` when there are no variants)."""
        if not self.varied:
            return dot_rows(x, table[0])
        return np.einsum("bn,bnm->bm", x, table[self.variant])

    @property
    def q(self) -> Array:
        """Galerkin displacements ``q`` (n_envs, N; n_q for the converged plant: the projection on its sine modes)."""
        return self.per_rope(self.z[:, 0], self._to_q)

    @property
    def q_dot(self) -> Array:
        """Galerkin velocities ``q_dot`` (n_envs, N; n_q for the converged plant)."""
        return self.per_rope(self.z[:, 1], self._to_q)

    def energy(self) -> Array:
        """``V = q_dot' M q_dot / 2 + q' K q / 2`` (eq. lyapunov1-t) of each rope, J, computed in the modal
        coordinates (``M = rho I``, ``K = V diag(lambda) V'``): O(N)."""
        eta, eta_dot = self.z[:, 0], self.z[:, 1]
        if not self.varied:
            return 0.5 * self.model.params.rho * np.sum(eta_dot * eta_dot, axis=1) + 0.5 * np.sum(
                self.lam * eta * eta, axis=1
            )
        v = self.variant
        return 0.5 * self._rho[v] * np.sum(eta_dot * eta_dot, axis=1) + 0.5 * np.sum(self._lam[v] * eta * eta, axis=1)

    def integrator_for(self, channels: int, variant: int = 0) -> ModalGaussLegendre:
        """The integrator of model ``variant`` whose input is ``channels`` (3 or 6) boundary channels (made on first
        use)."""
        key = (variant, channels)
        if key not in self._integrators:
            m = self.models[variant]
            G0, G1 = m.forcing_basis(channels)
            p = m.params
            self._integrators[key] = ModalGaussLegendre(m.lam, p.rho, p.c_p, m.beta, G0, G1, self.integrator.h)
        return self._integrators[key]

    def forcing(self, n_samples: int) -> Array:
        """Input signal ``f`` at the collocation times of the next ``n_samples`` samples of every rope,
        shape ``(n_envs, n_samples, substeps, 2, n_channels)``: one batched evaluation instead of one per sample."""
        f = self.disturbances.grid(self.t, n_samples, self.dt, self._sub)
        return f.reshape(self.n_envs, n_samples, self.substeps, 2, f.shape[-1])

    def run(self, U: Array, f: Array | None = None) -> NDArray[np.intp]:
        """Advance ``K = U.shape[1]`` sampling periods, damper ``U[:, k]`` held over period k; ``f`` is their
        :meth:`forcing` (computed here if None). Returns, per rope, the first period after which its state is not
        finite (-1 if none): that rope stops there, with that state and the time at the end of that period."""
        K = U.shape[1]
        f = self.forcing(K) if f is None else f
        if not self.varied:
            self.z, bad = self.integrator_for(f.shape[-1]).run(U, f, self.z)
        else:  # each model's ropes together
            z, bad = np.empty_like(self.z), np.empty(self.n_envs, np.intp)
            for k in np.unique(self.variant):
                idx = np.flatnonzero(self.variant == k)
                z[idx], bad[idx] = self.integrator_for(f.shape[-1], int(k)).run(U[idx], f[idx], self.z[idx])
            self.z = z
        self.t = self.t + self.dt * np.where(bad < 0, K, bad + 1)
        return bad

    def step(self, U: Array, f: Array | None = None) -> None:
        """Advance one sampling period with damper coefficients ``U`` (n_envs,) held; ``f`` is this sample's
        :meth:`forcing` (computed here if None)."""
        self.run(U[:, None], None if f is None else f[:, None])


class RopePlant:
    """One rope: :class:`BatchPlant` with a batch of one, state ``x = (q, q_dot)`` and scalar arguments.

    Args:
        model: the Galerkin model.
        dt: sampling time (s); the damper coefficient is held constant over each step.
        substeps: Gauss-Legendre steps per sampling period.
    """

    def __init__(self, model: PlantModel, dt: float, substeps: int = 1, batch: BatchPlant | None = None) -> None:
        #: The batch of one this wraps (``batch``, if given: e.g. the env core's).
        self.batch = BatchPlant(model, dt, substeps, 1) if batch is None else batch
        self.model, self.dt, self.substeps = model, self.batch.dt, self.batch.substeps
        self.integrator = self.batch.integrator

    @property
    def disturbance(self) -> Disturbance:
        return self.batch.disturbances.disturbances[0]

    @property
    def t(self) -> float:
        return float(self.batch.t[0])

    @property
    def z(self) -> Array:
        """Modal state ``(eta, eta_dot)``, shape ``(2, N)``; each step replaces the array (never mutates it)."""
        return self.batch.z[0]

    @z.setter
    def z(self, value: Array) -> None:
        self.batch.z = np.asarray(value, dtype=float).reshape(1, 2, self.model.n_modes)

    @property
    def x(self) -> Array:
        """The Galerkin state ``(q, q_dot)``, shape ``(2 N,)`` (``(2 n_q,)`` for the converged plant)."""
        return (self.z @ self.batch.to_q).reshape(-1)

    @x.setter
    def x(self, value: Array) -> None:
        self.z = np.asarray(value, dtype=float).reshape(2, self.batch.from_q.shape[0]) @ self.batch.from_q

    def reset(self, q: Array, q_dot: Array, disturbance: Disturbance, t: float = 0.0) -> None:
        self.batch.reset(0, q, q_dot, disturbance, t)

    @property
    def q(self) -> Array:
        return self.batch.q[0]

    @property
    def q_dot(self) -> Array:
        return self.batch.q_dot[0]

    def energy(self) -> float:
        """The rope's mechanical energy ``V`` (eq. lyapunov1-t), J."""
        return float(self.batch.energy()[0])

    def boundary(self, t: float) -> BoundaryMotion:
        """The six boundary values at ``t`` (``E c``: :meth:`Disturbance.boundary`)."""
        return BoundaryMotion(*(float(x) for x in self.disturbance.boundary(t, self.model.params.f2_ratio)))

    def step(self, U: float) -> None:
        """Advance one sampling period with damper coefficient ``U`` (N s/m) held."""
        self.batch.step(np.array([float(U)]))

    def rhs(self, t: float, x: Array, U: float) -> Array:
        """Continuous right-hand side ``A(U) x + b(t, U)`` straight from the Galerkin model, for reference solvers."""
        if not isinstance(self.model, RopeModel):
            raise ValueError("rhs is only for the Galerkin model (plant='paper')")
        return self.model.A(U) @ x + self.model.b(self.boundary(t), U)
