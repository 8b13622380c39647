r"""Wind on a tall building: turbulence spectra and the first mode's generalised force spectra. numpy only.

Two excitations, each a one-sided power spectral density of the generalised force ``P(t) = int_0^H p(z, t) phi(z) dz``
of the building's first mode (N^2/Hz), which :mod:`ropesway_gym.excitation.building` turns into motion:

* **Along-wind buffeting** (:func:`along_wind_force_spectrum`), quasi-steady and linearised: the fluctuating drag
  per unit height ``p = rho_a C_D B U(z) u(z, t)``, with the power-law mean profile ``U(z) = U_H (z / H)^alpha``,
  Davenport's spectrum of the gust speed ``u`` (:func:`davenport`; independent of height) and Davenport's
  vertical root-coherence ``exp(-C_z f |z1 - z2| / U_m)``, ``U_m`` the mean of the two speeds, so

      S_P(f) = (rho_a C_D B)^2 S_u(f) int int U(z1) U(z2) phi(z1) phi(z2) coh(f, z1, z2) dz1 dz2.

  Aerodynamic admittance is taken as 1 (conservative; the building is 50 m wide and a gust at 0.1 Hz is 400 m
  long). The mean drag's static deflection does not sway the rope and is left out.
* **Across-wind vortex shedding** (:func:`across_wind_force_spectrum`): narrow-band lift at the Strouhal frequency
  ``f_s = St U_H / B`` with the Gaussian-shaped normalised spectrum of Vickery & Clark (1972),
  ``S(f) = sigma^2 exp(-((1 - f / f_s) / beta)^2) / (sqrt(pi) beta f_s) / norm`` (``norm`` makes it integrate to
  ``sigma^2`` over ``f >= 0``), and an RMS generalised force ``sigma = 1/2 rho_a B C_L int_0^H U(z)^2 phi(z) dz``: a
  fully correlated lift whose effective RMS coefficient ``C_L`` (default 0.1) stands for the sectional coefficient
  and its partial correlation over the height (wind-tunnel RMS across-wind moment coefficients of square tall
  buildings are 0.1-0.2).

:func:`kaimal` is the height-dependent alternative to Davenport's spectrum. Both integrate to ``6`` times their
scale (``6 kappa U_10^2``, ``6 u_*^2``), checked in ``tests/test_building.py``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ropesway_gym._checks import is_finite, require

Array = NDArray[np.float64]

#: Density of air, kg/m^3.
RHO_AIR = 1.25
#: Davenport's surface drag coefficient for a city centre (open country: 0.005).
KAPPA_CITY = 0.015
#: Power-law exponent of the mean wind profile over a city centre.
ALPHA_CITY = 0.3
#: Davenport's vertical coherence decay constant.
C_Z = 10.0


def davenport(f: ArrayLike, U10: float, kappa: float = KAPPA_CITY) -> Array:
    """Davenport's along-wind gust spectrum (m^2/s^2 per Hz, one-sided):
    ``f S_u / (kappa U_10^2) = 4 x^2 / (1 + x^2)^(4/3)``, ``x = 1200 f / U_10`` (U_10: mean speed 10 m up, m/s).
    Its integral is ``6 kappa U_10^2``."""
    f = np.asarray(f, dtype=float)
    x = 1200.0 * f / U10
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(f > 0, 4.0 * kappa * U10**2 * x**2 / (f * (1.0 + x**2) ** (4.0 / 3.0)), 0.0)
    return s


def kaimal(f: ArrayLike, z: float, U_z: float, u_star: float) -> Array:
    """Kaimal's along-wind spectrum at height ``z`` (m) with mean speed ``U_z`` (m/s) and friction velocity
    ``u_star`` (m/s): ``f S_u / u_*^2 = 200 n / (1 + 50 n)^(5/3)``, ``n = f z / U_z``. Its integral is ``6 u_*^2``."""
    f = np.asarray(f, dtype=float)
    n = f * z / U_z
    return np.where(f > 0, 200.0 * u_star**2 * z / U_z / (1.0 + 50.0 * n) ** (5.0 / 3.0), 0.0)


def _strips(U_H: float, H: float, alpha: float, n: int) -> tuple[Array, float, Array]:
    """Checked arguments, then the midpoints ``z`` of ``n`` strips of the height, their width and the mean speed
    ``U(z) = U_H (z / H)^alpha`` there."""
    require(is_finite(U_H) and U_H > 0, "U_H", U_H, "a finite number > 0 m/s (mean wind speed at the roof)")
    require(is_finite(H) and H > 10.0, "H", H, "a finite number > 10 m (building height)")
    dz = H / n
    z = (np.arange(n, dtype=float) + 0.5) * dz
    return z, dz, np.asarray(U_H * (z / H) ** alpha, dtype=float)


def along_wind_force_spectrum(
    f: ArrayLike,
    U_H: float,
    H: float,
    phi: Callable[[Any], Array],
    width: float,
    drag: float = 1.3,
    alpha: float = ALPHA_CITY,
    kappa: float = KAPPA_CITY,
    n_heights: int = 60,
) -> Array:
    """One-sided PSD of the first mode's along-wind generalised force (N^2/Hz) at frequencies ``f`` (Hz): the
    module's buffeting model, the double integral over the height by the midpoint rule on ``n_heights`` strips.

    Args:
        U_H: mean wind speed at the roof, m/s.
        H: building height, m.
        phi: mode shape, ``phi(z)`` with ``phi(H) = 1``.
        width: building width facing the wind, m.
        drag: drag coefficient.
        alpha: power-law exponent of the mean profile.
        kappa: Davenport's surface drag coefficient.
    """
    f = np.asarray(f, dtype=float)
    z, dz, U = _strips(U_H, H, alpha, n_heights)
    a = U * phi(z) * dz  # strip weights
    sep = np.abs(z[:, None] - z[None, :])
    U_m = 0.5 * (U[:, None] + U[None, :])
    U10 = U_H * (10.0 / H) ** alpha
    out = np.empty(f.shape)
    for k, fk in np.ndenumerate(f):
        coh = np.exp(-C_Z * fk * sep / U_m)
        out[k] = a @ coh @ a
    return (RHO_AIR * drag * width) ** 2 * davenport(f, U10, kappa) * out


def strouhal_frequency(U_H: float, width: float, strouhal: float = 0.1) -> float:
    """Vortex-shedding frequency ``St U_H / B`` (Hz)."""
    return strouhal * U_H / width


def across_wind_force_spectrum(
    f: ArrayLike,
    U_H: float,
    H: float,
    phi: Callable[[Any], Array],
    width: float,
    lift: float = 0.1,
    strouhal: float = 0.1,
    bandwidth: float = 0.15,
    alpha: float = ALPHA_CITY,
    n_heights: int = 200,
) -> Array:
    """One-sided PSD of the first mode's across-wind generalised force (N^2/Hz) at ``f`` (Hz): the module's
    vortex-shedding model (``lift`` the effective RMS coefficient ``C_L``, ``strouhal`` St, ``bandwidth`` beta)."""
    z, dz, U = _strips(U_H, H, alpha, n_heights)
    require(is_finite(bandwidth) and bandwidth > 0, "bandwidth", bandwidth, "a finite number > 0")
    from math import erf, pi, sqrt

    f = np.asarray(f, dtype=float)
    sigma = 0.5 * RHO_AIR * width * lift * float(np.sum(U**2 * phi(z)) * dz)
    f_s = strouhal_frequency(U_H, width, strouhal)
    norm = 0.5 * (1.0 + erf(1.0 / bandwidth))  # the Gaussian's share on f >= 0
    shape = np.exp(-(((1.0 - f / f_s) / bandwidth) ** 2)) / (sqrt(pi) * bandwidth * f_s * norm)
    return np.where(f >= 0, sigma**2 * shape, 0.0)
