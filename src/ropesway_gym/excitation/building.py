r"""The building that moves the rope: its first mode driven by ground acceleration or wind, giving the machine-room
and car-floor motions ``f1``, ``f2`` of boundary conditions (2) as a
:class:`~ropesway_gym.physics.disturbances.Tabulated`
disturbance (compiled, batched splines). numpy, scipy, and numba for the oscillator's recursion.

Model
-----
Height ``z`` from the ground (0) to the roof ``H`` (the rope's :attr:`~ropesway_gym.params.RopeParams.H`); the
machine room is at the roof, the car floor at ``z = H - l``. The building sways in its first mode ``phi(z)``
(``phi(H) = 1``; the paper's ``sin(pi z / (2 H))`` by default, or ``(z / H)^k``), with uniform mass ``m`` per unit
height. Its roof displacement relative to the ground, ``x(t)``, obeys

    x'' + 2 zeta omega x' + omega^2 x = P(t) / M* - Gamma a_g(t),       M* = m int_0^H phi^2,   Gamma = m int phi / M*

(``P`` the generalised wind force, ``a_g`` the ground acceleration; ``Gamma = 4 / pi`` for the sine, ``(2k + 1) /
(k + 1)`` for the power law). The rope's ends move with the building:

    f1 = g + x,      f2 = g + phi(H - l) x,

``g(t)`` the ground's displacement. With no ground motion and the sine shape, ``f2 = sin(pi (H - l) / (2 H)) f1``:
eq. (BC_relation) is this model's special case (3 channels); otherwise both ends are given (6).

* **Ground motion** (:func:`quake_motion`): ``x`` is the exact response to ``a_g`` interpolated linearly between
  samples (:func:`sdof_displacement`); ``g`` is the record integrated twice through a
  second-order Butterworth high-pass at ``f_hp`` (0.02 Hz, below the rope's and building's frequencies), i.e. the
  relative displacement of a soft oscillator with the sign changed, so processed records give no drift. The motion
  is scaled so the peak of ``|x|`` is ``roof_peak`` m, kept every 0.01 s (records sampled finer are computed at
  their own rate, then decimated: the displacements have no content there), and computed until the building has
  rung down to 1e-3 of its peak (tapered to zero over the last 20 s, then at rest).
* **Wind** (:func:`wind_motion`): ``x`` is stationary Gaussian, synthesised by FFT over one period ``T`` (3600 s by
  default, the averaging period of wind engineering): ``x = sum_k A_k cos(2 pi k t / T + theta_k)``, ``A_k = |H(f_k)|
  sqrt(2 S_P(f_k) / T) / M*``, random phases, ``H`` the mode's receptance. The record is periodic (periodic splines),
  so episodes of any length see the same stationary process. Spectra: :mod:`ropesway_gym.excitation.wind`.

The building is not moved by the rope (a rope of a few tonnes against a building of ``10^8`` kg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ropesway_gym._checks import is_finite, real_array, require
from ropesway_gym.params import RopeParams
from ropesway_gym.physics.disturbances import Tabulated

Array = NDArray[np.float64]
WindKind = Literal["along", "across"]
#: The terrain of the wind: ``(alpha, kappa)``, the mean profile's power-law exponent and Davenport's surface drag
#: coefficient (:func:`ropesway_gym.excitation.wind.along_wind_force_spectrum`).
Terrain = tuple[float, float]

#: Corner frequency of the high-pass through which ground records are integrated to displacement, Hz.
F_HIGHPASS = 0.02
#: A ground-motion response finer than this is kept at this sampling time (displacements: smooth), s.
DT_OUT = 0.01
#: Length of the taper that brings a ground-motion response to rest, s.
TAPER = 20.0


@dataclass(frozen=True)
class BuildingParams:
    """The building's first mode and what the wind sees of it.

    Attributes:
        frequency: first natural frequency, Hz. None: ``1 / (0.025 H)`` (the rule of thumb for tall buildings:
            a 402.8 m tower, Table 1's H, 0.0993 Hz; Taipei 101 measures 0.15 Hz at 508 m).
        damping: damping ratio of the first mode (tall buildings: 0.01-0.02 in wind, more in earthquakes).
        mode_exponent: None for the sine ``sin(pi z / (2 H))`` (the paper's); else ``k`` of ``(z / H)^k``.
        mass_per_height: mass per unit height, kg/m (5e5: a 50 m x 50 m floor plate at 200 kg/m^3).
        width: width facing the wind, m.
        drag: along-wind drag coefficient.
        lift: effective RMS across-wind lift coefficient (:mod:`ropesway_gym.excitation.wind`).
        strouhal: Strouhal number of the section (a square: about 0.1).
    """

    frequency: float | None = None
    damping: float = 0.02
    mode_exponent: float | None = None
    mass_per_height: float = 5.0e5
    width: float = 50.0
    drag: float = 1.3
    lift: float = 0.1
    strouhal: float = 0.1

    def __post_init__(self) -> None:
        if self.frequency is not None:
            require(is_finite(self.frequency) and self.frequency > 0, "frequency", self.frequency, "None or > 0 Hz")
        require(is_finite(self.damping) and 0 < self.damping < 1, "damping", self.damping, "in (0, 1)")
        k = self.mode_exponent
        require(k is None or (is_finite(k) and k > 0), "mode_exponent", k, "None (the sine) or a number > 0")
        for name, unit in (("mass_per_height", "kg/m"), ("width", "m"), ("drag", ""), ("lift", ""), ("strouhal", "")):
            v = getattr(self, name)
            require(is_finite(v) and v > 0, name, v, f"a finite number > 0 {unit}".rstrip())

    def natural_frequency(self, H: float) -> float:
        """The first natural frequency (Hz) of a building ``H`` m tall."""
        return 1.0 / (0.025 * H) if self.frequency is None else float(self.frequency)

    def phi(self, z: ArrayLike, H: float) -> Array:
        """The mode shape at heights ``z`` (m) of a building ``H`` m tall, 1 at the roof."""
        z = np.asarray(z, dtype=float)
        if self.mode_exponent is None:
            return np.sin(0.5 * np.pi * z / H)
        return (np.clip(z, 0.0, None) / H) ** self.mode_exponent

    @property
    def participation(self) -> float:
        """``Gamma = int phi / int phi^2`` (uniform mass): ``4 / pi``, or ``(2k + 1) / (k + 1)``."""
        k = self.mode_exponent
        return 4.0 / math.pi if k is None else (2 * k + 1) / (k + 1)

    def modal_mass(self, H: float) -> float:
        """``M* = m int_0^H phi^2 dz`` (kg): ``m H / 2``, or ``m H / (2k + 1)``."""
        k = self.mode_exponent
        return self.mass_per_height * H * (0.5 if k is None else 1.0 / (2 * k + 1))


def receptance(f: ArrayLike, f_n: float, zeta: float) -> NDArray[np.complex128]:
    """``X / F`` of ``x'' + 2 zeta omega_n x' + omega_n^2 x = F e^{i omega t}`` at frequencies ``f`` (Hz), s^2."""
    w = 2 * np.pi * np.asarray(f, dtype=float)
    wn = 2 * np.pi * f_n
    return np.asarray(1.0 / (wn**2 - w**2 + 2j * zeta * wn * w), dtype=complex)


def sdof_displacement(u: ArrayLike, dt: float, f_n: float, zeta: float) -> Array:
    """``x`` at the samples of ``x'' + 2 zeta omega_n x' + omega_n^2 x = u(t)``, at rest at ``t = 0``, ``u`` linear
    between its samples ``u[k] = u(k dt)``: exact to round-off. With ``A`` the state matrix and ``E = expm([[A dt,
    b dt, 0], [0, 0, 1], [0, 0, 0]])`` (Van Loan), ``Phi = e^{A dt}``, ``G1`` and ``G2`` the blocks of its last two
    columns, the state steps as ``z_{k+1} = Phi z_k + G1 u_k + G2 (u_{k+1} - u_k)`` (``tests/test_building.py``
    checks it against a second solver and the closed form)."""
    from scipy.linalg import expm

    u = real_array("u", u)
    wn = 2 * np.pi * f_n
    M = np.zeros((4, 4))
    M[:2, :2] = np.array([[0.0, 1.0], [-(wn**2), -2 * zeta * wn]]) * dt
    M[1, 2] = dt
    M[2, 3] = 1.0
    E = expm(M)
    return _sdof(E[:2, :2].copy(), E[:2, 2].copy(), E[:2, 3].copy(), u)


@njit(cache=True)
def _sdof(Phi: Array, G1: Array, G2: Array, u: Array) -> Array:
    x = np.zeros(u.size)
    z0 = z1 = 0.0
    for k in range(u.size - 1):
        du = u[k + 1] - u[k]
        z0, z1 = (
            Phi[0, 0] * z0 + Phi[0, 1] * z1 + G1[0] * u[k] + G2[0] * du,
            Phi[1, 0] * z0 + Phi[1, 1] * z1 + G1[1] * u[k] + G2[1] * du,
        )
        x[k + 1] = z0
    return x


def _ends(
    building: BuildingParams, rope: RopeParams, t: ArrayLike, x: ArrayLike, g: ArrayLike | None, periodic: bool
) -> Tabulated:
    """The :class:`Tabulated` ends ``f1 = g + x``, ``f2 = g + phi(H - l) x`` (3 channels when ``g`` is None and
    ``phi(H - l)`` is the rope's eq. (BC_relation) ratio)."""
    phi_car = float(building.phi(rope.H - rope.l, rope.H))
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    if g is None and abs(phi_car - rope.f2_ratio) <= 1e-12:
        return Tabulated(t, x, periodic=periodic)
    g = np.zeros_like(x) if g is None else np.asarray(g, dtype=float)
    return Tabulated(t, g + x, g + phi_car * x, periodic=periodic)


def force_spectrum(
    building: BuildingParams, H: float, U_H: float, kind: WindKind, f: ArrayLike, terrain: Terrain | None = None
) -> Array:
    """The first mode's generalised wind force PSD (N^2/Hz) at ``f`` (Hz) for a building ``H`` m tall in wind of
    mean roof speed ``U_H``: along-wind buffeting or across-wind shedding (:mod:`ropesway_gym.excitation.wind`).
    ``terrain``
    ``(alpha, kappa)``: the mean profile's power-law exponent and Davenport's surface drag coefficient (None: a
    city centre, :data:`ropesway_gym.excitation.wind.ALPHA_CITY` and
    :data:`~ropesway_gym.excitation.wind.KAPPA_CITY`)."""
    from ropesway_gym.excitation import wind

    alpha, kappa = (wind.ALPHA_CITY, wind.KAPPA_CITY) if terrain is None else terrain

    def phi(z: Array) -> Array:
        return building.phi(z, H)

    if kind == "along":
        return wind.along_wind_force_spectrum(f, U_H, H, phi, building.width, building.drag, alpha, kappa)
    lift, strouhal = building.lift, building.strouhal
    return wind.across_wind_force_spectrum(f, U_H, H, phi, building.width, lift, strouhal, alpha=alpha)


def wind_motion(
    building: BuildingParams,
    rope: RopeParams,
    U_H: float,
    rng: np.random.Generator,
    kind: WindKind = "along",
    period: float = 3600.0,
    dt: float = 0.1,
    terrain: Terrain | None = None,
) -> Tabulated:
    """The building's sway in wind of mean speed ``U_H`` at the roof (m/s), ``kind`` ``"along"`` (buffeting) or
    ``"across"`` (vortex shedding) in the rope's plane: one period of the stationary response (module docstring),
    drawn from ``rng``, repeating with ``period`` s; ``terrain`` as in :func:`force_spectrum`."""
    require(kind in ("along", "across"), "kind", kind, "'along' or 'across'")
    require(is_finite(period) and period > 0, "period", period, "a finite number > 0 s")
    require(is_finite(dt) and 0 < dt <= period / 8, "dt", dt, f"in (0, period / 8 = {period / 8}] s")
    N = round(period / dt)
    f = np.arange(N // 2 + 1) / (N * dt)
    H = rope.H
    if kind == "along":  # smooth in f: computed on a log grid and interpolated (the receptance stays exact)
        grid = np.geomspace(f[1], f[-1], 400)
        S_grid = force_spectrum(building, H, U_H, kind, grid, terrain)
        S = np.exp(np.interp(np.log(f[1:]), np.log(grid), np.log(S_grid)))
    else:
        S = force_spectrum(building, H, U_H, kind, f[1:], terrain)
    f_n = building.natural_frequency(H)
    amp = np.abs(receptance(f[1:], f_n, building.damping)) * np.sqrt(2.0 * S / (N * dt)) / building.modal_mass(H)
    spec = np.zeros(f.size, complex)
    spec[1:] = 0.5 * N * amp * np.exp(1j * rng.uniform(0.0, 2 * np.pi, f.size - 1))
    if N % 2 == 0:
        spec[-1] = spec[-1].real  # the Nyquist term of a real signal
    x = np.fft.irfft(spec, N)
    t = np.arange(N + 1) * dt
    return _ends(building, rope, t, np.append(x, x[0]), None, True)


def wind_rms(building: BuildingParams, rope: RopeParams, U_H: float, kind: WindKind = "along") -> float:
    """The expected RMS roof displacement (m) of :func:`wind_motion`, by quadrature of ``|H|^2 S_P / M*^2`` on a
    grid fine around the resonance: what a synthesis should match."""
    from scipy.integrate import trapezoid

    H, f_n, z = rope.H, building.natural_frequency(rope.H), building.damping
    f = np.unique(np.concatenate([np.linspace(1e-4, 2.0, 20001), f_n * (1 + z * np.linspace(-40, 40, 4001))]))
    S = force_spectrum(building, H, U_H, kind, f)
    var = trapezoid(np.abs(receptance(f, f_n, z)) ** 2 * S, f) / building.modal_mass(H) ** 2
    return float(np.sqrt(var))


def quake_motion(
    building: BuildingParams,
    rope: RopeParams,
    acceleration: ArrayLike,
    dt: float,
    roof_peak: float | None = None,
    ground: bool = True,
) -> Tabulated:
    """The ends' motion under the ground ``acceleration`` (m/s^2, sampled at ``k dt``), scaled so that the peak
    roof displacement relative to the ground is ``roof_peak`` m (None: as recorded), and followed until the building
    has rung down (module docstring). ``ground=False`` leaves out the ground's own displacement ``g`` (the rope then
    sees the building's deformation only)."""
    a = real_array("acceleration", acceleration)
    require(a.ndim == 1 and a.size >= 4, "acceleration", acceleration, "a 1-D array of at least 4 samples")
    require(is_finite(dt) and dt > 0, "dt", dt, "a finite number > 0 s")
    require(roof_peak is None or (is_finite(roof_peak) and roof_peak > 0), "roof_peak", roof_peak, "None or > 0 m")
    H = rope.H
    f_n, zeta = building.natural_frequency(H), building.damping
    ring = math.log(1e3) / (zeta * 2 * math.pi * f_n)  # 1e-3 of the amplitude left
    ring = max(ring, math.log(1e3) / (math.sqrt(0.5) * 2 * math.pi * F_HIGHPASS)) + TAPER
    n = a.size + math.ceil(ring / dt)
    a = np.concatenate([a, np.zeros(n - a.size)])
    x = sdof_displacement(-building.participation * a, dt, f_n, zeta)
    g = sdof_displacement(a, dt, F_HIGHPASS, math.sqrt(0.5)) if ground else None
    step = max(1, round(DT_OUT / dt))  # smooth displacements: kept every DT_OUT s at most
    x, g, dt = x[::step], None if g is None else g[::step], dt * step
    if roof_peak is not None:
        peak = float(np.max(np.abs(x)))
        require(peak > 0, "acceleration", "all zero", "nonzero to scale to roof_peak")
        s = roof_peak / peak
        x = s * x
        g = None if g is None else s * g
    t = np.arange(x.size) * dt
    taper = np.clip((t[-1] - t) / TAPER, 0.0, 1.0)
    w = np.sin(0.5 * np.pi * taper) ** 2  # 1 until the last TAPER s, then smoothly to 0
    return _ends(building, rope, t, x * w, None if g is None else g * w, False)
