"""Irregular long-crested (or cos²-spread) waves and their first-order loads on a submerged hull.

Conventions
-----------
NED frame, ``x_n`` north and ``y_e`` east [m], depth ``z`` positive down [m]. A component travels
**toward** ``beta`` (clockwise from north). Its surface elevation and, from linear (Airy)
deep-water theory, its horizontal orbital velocity and local acceleration at depth ``z`` are

    theta = omega t - k (x_n cos beta + y_e sin beta) + phi,
    zeta  = A cos(theta),
    u     = omega A e^{-k z} cos(theta)      (along beta; forward under a crest),
    a     = du/dt = -omega^2 A e^{-k z} sin(theta),

with the deep-water dispersion relation ``k = omega^2 / g``. An irregular sea is the sum of N
such components, ``A_i = sqrt(2 S(omega_i) d_omega)`` (Faltinsen 1990; Fossen 2021, wave models).

Wave loads
----------
On a slender submerged body, strip theory gives per strip of cross-section ``A(x)`` the
Froude-Krylov plus added-mass (Morison inertia) force ``dF = rho (1 + C_a) A(x) a_w(x, t) dx``
from the water's acceleration ``a_w`` at the strip (Faltinsen, Sea Loads on Ships and Offshore
Structures, 1990; Fossen's MSS ``spheroidRAO`` does the same for a prolate spheroid). The
Froude-Krylov part ``rho A a_w dx`` is the linear pressure-gradient force; ``C_a`` is the 2-D
added-mass coefficient (1 for a circle). Sway uses the lateral component of ``a_w`` and ``C_a``;
surge the axial component and its own, small, coefficient; the yaw moment is
``N = sum x dF_y``. Loads are first order: no drift, no viscous drag on the orbital velocity
(which the plant may add to the current if wanted). A moving hull samples the field at its own
position, so the Doppler shift to the encounter frequency is built in.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from numbers import Integral, Real
from typing import NamedTuple

import numpy as np

from auvtrack._jit import inline, jit
from auvtrack._layout import layout
from auvtrack.vehicles.remus100 import LOAD
from auvtrack.vehicles.sixdof import LOAD as LOAD6

__all__ = [
    "GRAVITY",
    "REMUS_AXIAL_ADDED_MASS_COEFFICIENT",
    "WATER_DENSITY",
    "JonswapValidityWarning",
    "WaveField",
    "WaveParams",
    "WaveScratch",
    "cylinder_strips",
    "encounter_frequency",
    "jonswap",
    "jonswap_validity_ratio",
    "make_wave_scratch",
    "pierson_moskowitz",
    "realise_waves",
]

GRAVITY = 9.81
"""Acceleration of gravity [m/s^2] (the value Prestero's REMUS 100 model uses)."""

WATER_DENSITY = 1025.0
"""Density of sea water [kg/m^3]."""

#: Axial added-mass coefficient of the REMUS 100 hull: -X_udot / (rho V) = 0.93 / (306 / 9.81)
#: (Prestero 2001: X_udot = -0.93 kg, B = 306 N); a slender body has little axial added mass.
REMUS_AXIAL_ADDED_MASS_COEFFICIENT = 0.03

_SPECTRA = ("jonswap", "pierson-moskowitz", "none")
_SPREADINGS = ("none", "cos2")
_JONSWAP_BAND = (1.25, 1.75)  # omega_p sqrt(Hs); DNV-RP-C205: 3.6 <= Tp/sqrt(Hs) <= 5


class JonswapValidityWarning(UserWarning):
    """JONSWAP requested outside its validity band 1.25 <= omega_p sqrt(Hs) <= 1.75."""


def _is_real(value) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool)


def _check_finite(name: str, value) -> None:
    if not _is_real(value) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")


# --------------------------------------------------------------------------------------------
# Spectra
# --------------------------------------------------------------------------------------------
def pierson_moskowitz(omega, hs: float, t0: float):
    """Modified Pierson-Moskowitz (ITTC) wave spectrum ``S(omega)`` [m^2 s/rad].

    ``S = A omega^-5 exp(-B omega^-4)``, ``A = 487 Hs^2 / T0^4``, ``B = 1949 / T0^4``, zero for
    ``omega <= 0``. ``T0`` is the modal (peak) period: the maximum sits at
    ``(4B/5)^(1/4) = 6.2838 / T0``, i.e. ``2 pi / T0`` within 0.01 %, and
    ``m0 = A / (4B) = 0.062468 Hs^2`` (Hs^2/16 within 0.05 %, from the rounded constants).

    Parameters
    ----------
    omega : float or array_like
        Wave frequency [rad/s].
    hs : float
        Significant wave height [m].
    t0 : float
        Modal (peak) period [s], ``> 0``.

    Returns
    -------
    float or numpy.ndarray
        Spectral density [m^2 s/rad], the shape of ``omega``.

    Examples
    --------
    >>> s = pierson_moskowitz([0.0, 2.0 * np.pi / 2.5], hs=0.3, t0=2.5)
    >>> s[0], round(float(s[1]), 5)
    (np.float64(0.0), 0.0032)
    """
    if t0 <= 0:
        raise ValueError(f"t0 must be > 0, got {t0!r}")
    w = np.asarray(omega, dtype=np.float64)
    a = 487.0 * hs**2 / t0**4
    b = 1949.0 / t0**4
    pos = w > 0
    wp = np.where(pos, w, 1.0)
    s = np.where(pos, a * wp**-5 * np.exp(-b * wp**-4), 0.0)
    return s[()] if s.ndim == 0 else s


def jonswap(omega, hs: float, tp: float, gamma: float = 3.3):
    """JONSWAP wave spectrum in the DNV-RP-C205 form [m^2 s/rad].

    ``S_J = (1 - 0.287 ln gamma) S_PM(omega; Hs, T0=Tp) gamma^exp(-(omega - omega_p)^2 /
    (2 sigma^2 omega_p^2))``, ``omega_p = 2 pi / Tp``, ``sigma = 0.07`` for ``omega <= omega_p``
    and 0.09 above, with :func:`pierson_moskowitz` as ``S_PM`` (so ``gamma = 1`` gives exactly the
    ITTC spectrum). The normalisation ``1 - 0.287 ln gamma`` is approximate: numerically
    ``m0 / (Hs^2/16)`` is 0.9995 (gamma=1), 0.9973 (2), 1.0019 (3.3), 0.9994 (5), 0.982 (7).
    Valid for roughly ``3.6 <= Tp / sqrt(Hs) <= 5`` (see :func:`jonswap_validity_ratio`).

    Parameters
    ----------
    omega : float or array_like
        Wave frequency [rad/s].
    hs : float
        Significant wave height [m].
    tp : float
        Peak period [s], ``> 0``.
    gamma : float
        Peak-enhancement factor, ``1 <= gamma <= 7`` (3.3: mean JONSWAP value).

    Returns
    -------
    float or numpy.ndarray
        Spectral density [m^2 s/rad], zero for ``omega <= 0``.

    Examples
    --------
    >>> round(float(jonswap(2.0 * np.pi / 2.5, hs=0.3, tp=2.5)), 5)
    0.00695
    """
    if tp <= 0:
        raise ValueError(f"tp must be > 0, got {tp!r}")
    if not 1.0 <= gamma <= 7.0:
        raise ValueError(f"gamma must lie in [1, 7], got {gamma!r}")
    w = np.asarray(omega, dtype=np.float64)
    wp = 2.0 * math.pi / tp
    sigma = np.where(w <= wp, 0.07, 0.09)
    peak = gamma ** np.exp(-((w - wp) ** 2) / (2.0 * sigma**2 * wp**2))
    s = (1.0 - 0.287 * math.log(gamma)) * pierson_moskowitz(w, hs, tp) * peak
    s = np.asarray(s)
    return s[()] if s.ndim == 0 else s


def jonswap_validity_ratio(hs: float, tp: float) -> float:
    """``omega_p sqrt(Hs)`` (rad/s, Hs in m); JONSWAP is meant for 1.25 ... 1.75.

    Examples
    --------
    >>> round(jonswap_validity_ratio(0.3, 2.5), 3)
    1.377
    """
    return 2.0 * math.pi / tp * math.sqrt(hs)


# --------------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class WaveParams:
    """Parameters of an irregular sea.

    Parameters
    ----------
    spectrum : {"jonswap", "pierson-moskowitz", "none"}
        Wave spectrum; ``"none"`` is still water (then ``significant_height_m`` must be 0).
    significant_height_m : float
        Significant wave height ``Hs`` [m], ``>= 0``.
    peak_period_s : float
        Peak (modal) period ``Tp`` [s], ``> 0`` unless ``spectrum="none"``.
    gamma : float
        JONSWAP peak-enhancement factor, ``1 <= gamma <= 7``.
    direction_to_deg : float
        Mean direction the waves travel toward, clockwise from north [deg].
    n_components : int
        Number of harmonic components ``N >= 1`` (one frequency bin each).
    omega_min, omega_max : float or None
        Frequency band [rad/s] split into N equal bins; default ``0.5 omega_p`` and
        ``4 omega_p``, which hold 99.5 % of the Pierson-Moskowitz variance (the loss is all in
        the short waves, which die out within a metre of depth anyway).
    spreading : {"none", "cos2"}
        ``"none"``: long-crested. ``"cos2"``: each component gets its own direction drawn from
        ``D(theta) = (2/pi) cos^2(theta - mean)`` on ``|theta - mean| <= 90 deg`` (single
        summation: one direction per frequency keeps the sea ergodic).

    Notes
    -----
    A JONSWAP sea with ``omega_p sqrt(Hs)`` outside ``[1.25, 1.75]`` (``3.6 <= Tp/sqrt(Hs) <= 5``,
    DNV-RP-C205) is built anyway, since the formula is still defined and one may want to study
    it, but a :class:`JonswapValidityWarning` is issued. Physically impossible values raise.

    Examples
    --------
    >>> p = WaveParams("jonswap", significant_height_m=0.3, peak_period_s=2.5)
    >>> p.omega_band()
    (1.2566370614359172, 10.053096491487338)
    >>> WaveParams("jonswap", significant_height_m=-0.3, peak_period_s=2.5)
    Traceback (most recent call last):
    ...
    ValueError: significant_height_m must be >= 0, got -0.3
    """

    spectrum: str = "none"
    significant_height_m: float = 0.0
    peak_period_s: float = 0.0
    gamma: float = 3.3
    direction_to_deg: float = 0.0
    n_components: int = 100
    omega_min: float | None = None
    omega_max: float | None = None
    spreading: str = "none"

    def __post_init__(self) -> None:
        if self.spectrum not in _SPECTRA:
            raise ValueError(f"spectrum must be one of {_SPECTRA}, got {self.spectrum!r}")
        if self.spreading not in _SPREADINGS:
            raise ValueError(f"spreading must be one of {_SPREADINGS}, got {self.spreading!r}")
        for name in ("significant_height_m", "peak_period_s", "gamma", "direction_to_deg"):
            _check_finite(name, getattr(self, name))
        if self.significant_height_m < 0:
            raise ValueError(
                f"significant_height_m must be >= 0, got {self.significant_height_m!r}"
            )
        if self.peak_period_s < 0:
            raise ValueError(f"peak_period_s must be >= 0, got {self.peak_period_s!r}")
        if not 1.0 <= self.gamma <= 7.0:
            raise ValueError(f"gamma must lie in [1, 7], got {self.gamma!r}")
        if not isinstance(self.n_components, Integral) or isinstance(self.n_components, bool):
            raise ValueError(f"n_components must be an integer, got {self.n_components!r}")
        if self.n_components < 1:
            raise ValueError(f"n_components must be >= 1, got {self.n_components!r}")
        for name in ("omega_min", "omega_max"):
            value = getattr(self, name)
            if value is not None:
                _check_finite(name, value)
                if value <= 0:
                    raise ValueError(f"{name} must be > 0, got {value!r}")
        if self.spectrum == "none":
            if self.significant_height_m != 0:
                raise ValueError(
                    "significant_height_m must be 0 with spectrum='none', got "
                    f"{self.significant_height_m!r}"
                )
            return
        if self.peak_period_s <= 0:
            raise ValueError(f"peak_period_s must be > 0, got {self.peak_period_s!r}")
        lo, hi = self.omega_band()
        if not lo < hi:
            raise ValueError(f"omega_max must be > omega_min={lo!r}, got {hi!r}")
        if self.spectrum == "jonswap" and self.significant_height_m > 0:
            ratio = jonswap_validity_ratio(self.significant_height_m, self.peak_period_s)
            if not _JONSWAP_BAND[0] <= ratio <= _JONSWAP_BAND[1]:
                warnings.warn(
                    f"JONSWAP with significant_height_m={self.significant_height_m!r}, "
                    f"peak_period_s={self.peak_period_s!r} has omega_p*sqrt(Hs)={ratio:.3f}, "
                    f"outside its validity band {_JONSWAP_BAND}",
                    JonswapValidityWarning,
                    stacklevel=3,
                )

    @property
    def peak_frequency(self) -> float:
        """``omega_p = 2 pi / Tp`` [rad/s] (nan for still water)."""
        return 2.0 * math.pi / self.peak_period_s if self.peak_period_s > 0 else math.nan

    def omega_band(self) -> tuple[float, float]:
        """Frequency band ``(omega_min, omega_max)`` [rad/s] after applying the defaults."""
        wp = self.peak_frequency
        lo = 0.5 * wp if self.omega_min is None else float(self.omega_min)
        hi = 4.0 * wp if self.omega_max is None else float(self.omega_max)
        return lo, hi

    def spectral_density(self, omega):
        """The spectrum ``S(omega)`` [m^2 s/rad] these parameters describe (0 for still water)."""
        if self.spectrum == "none":
            return np.zeros_like(np.asarray(omega, dtype=np.float64))
        if self.spectrum == "pierson-moskowitz":
            return pierson_moskowitz(omega, self.significant_height_m, self.peak_period_s)
        return jonswap(omega, self.significant_height_m, self.peak_period_s, self.gamma)


# --------------------------------------------------------------------------------------------
# Realised field
# --------------------------------------------------------------------------------------------
def _readonly(a) -> np.ndarray:
    a = np.array(a, dtype=np.float64, copy=True).reshape(-1)
    a.flags.writeable = False
    return a


_CHUNK = 8192  # sample points per block when evaluating a field over many points


@dataclass(frozen=True, eq=False)
class WaveField:
    """A realised sea: N harmonic components, precomputed once per run.

    Build it with :func:`realise_waves`, :meth:`regular`, or directly from arrays.

    Parameters
    ----------
    omega : array_like
        Component frequencies [rad/s], shape (N,), ``> 0``.
    amplitude : array_like
        Component amplitudes ``A_i`` [m], shape (N,).
    phase : array_like
        Phases ``phi_i`` [rad], shape (N,).
    direction_rad : array_like
        Directions the components travel toward, clockwise from north [rad], shape (N,).
    gravity : float
        Acceleration of gravity [m/s^2] used for ``k = omega^2 / g``.
    params : WaveParams or None
        The parameters the field was realised from (provenance only).

    Attributes
    ----------
    wavenumber : numpy.ndarray
        Deep-water wavenumbers ``k_i = omega_i^2 / g`` [rad/m].
    cos_direction, sin_direction : numpy.ndarray
        ``cos(beta_i)``, ``sin(beta_i)``.

    Examples
    --------
    >>> f = WaveField.regular(amplitude_m=0.1, period_s=2.5)
    >>> round(float(f.elevation(0.0, 0.0, 0.0)), 12)
    0.1
    """

    omega: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    direction_rad: np.ndarray
    gravity: float = GRAVITY
    params: WaveParams | None = None
    wavenumber: np.ndarray = field(init=False, repr=False)
    cos_direction: np.ndarray = field(init=False, repr=False)
    sin_direction: np.ndarray = field(init=False, repr=False)
    _kx: np.ndarray = field(init=False, repr=False)
    _ky: np.ndarray = field(init=False, repr=False)
    _acc_amplitude: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        arrays = {}
        for name in ("omega", "amplitude", "phase", "direction_rad"):
            a = _readonly(getattr(self, name))
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{name} must be finite")
            arrays[name] = a
        n = arrays["omega"].size
        for name, a in arrays.items():
            if a.size != n:
                raise ValueError(f"{name} must have {n} elements like omega, got {a.size}")
        if np.any(arrays["omega"] <= 0):
            raise ValueError("omega must be > 0 for every component")
        _check_finite("gravity", self.gravity)
        if self.gravity <= 0:
            raise ValueError(f"gravity must be > 0, got {self.gravity!r}")
        for name, a in arrays.items():
            object.__setattr__(self, name, a)
        w, beta = arrays["omega"], arrays["direction_rad"]
        k = _readonly(w**2 / self.gravity)
        cos_d, sin_d = _readonly(np.cos(beta)), _readonly(np.sin(beta))
        object.__setattr__(self, "wavenumber", k)
        object.__setattr__(self, "cos_direction", cos_d)
        object.__setattr__(self, "sin_direction", sin_d)
        object.__setattr__(self, "_kx", _readonly(k * cos_d))
        object.__setattr__(self, "_ky", _readonly(k * sin_d))
        object.__setattr__(self, "_acc_amplitude", _readonly(w**2 * arrays["amplitude"]))

    @classmethod
    def regular(
        cls,
        amplitude_m: float,
        period_s: float,
        direction_to_deg: float = 0.0,
        phase_rad: float = 0.0,
        gravity: float = GRAVITY,
    ) -> WaveField:
        """A single regular (Airy) wave of amplitude ``A`` [m] (height 2A) and period [s].

        Examples
        --------
        >>> f = WaveField.regular(0.15, 2.5, direction_to_deg=90.0)
        >>> f.n_components, round(float(f.wavenumber[0]), 4)
        (1, 0.6439)
        """
        _check_finite("amplitude_m", amplitude_m)
        _check_finite("period_s", period_s)
        if period_s <= 0:
            raise ValueError(f"period_s must be > 0, got {period_s!r}")
        return cls(
            omega=[2.0 * math.pi / period_s],
            amplitude=[amplitude_m],
            phase=[phase_rad],
            direction_rad=[math.radians(direction_to_deg)],
            gravity=gravity,
        )

    @property
    def n_components(self) -> int:
        """Number of harmonic components."""
        return int(self.omega.size)

    @property
    def significant_height_m(self) -> float:
        """``4 sqrt(m0)`` of the realised components, ``m0 = sum A_i^2 / 2`` [m]."""
        return 4.0 * math.sqrt(0.5 * float(np.sum(self.amplitude**2)))

    def _field_sum(self, t, x_n, y_e, depth, use_sin: bool, weights: np.ndarray):
        """sum_i trig(theta_i) e^{-k_i z} weights[i, :] at broadcast points, chunked."""
        t, x, y, z = np.broadcast_arrays(
            *(np.asarray(v, dtype=np.float64) for v in (t, x_n, y_e, depth))
        )
        if np.any(z < 0):
            raise ValueError("depth must be >= 0 (positive down)")
        shape = t.shape
        t, x, y, z = (v.reshape(-1) for v in (t, x, y, z))
        out = np.empty((t.size, weights.shape[1]))
        for start in range(0, t.size, _CHUNK):
            sl = slice(start, start + _CHUNK)
            theta = (
                np.multiply.outer(t[sl], self.omega)
                - np.multiply.outer(x[sl], self._kx)
                - np.multiply.outer(y[sl], self._ky)
                + self.phase
            )
            m = np.sin(theta) if use_sin else np.cos(theta)
            if np.any(z[sl] != 0):
                m *= np.exp(-np.multiply.outer(z[sl], self.wavenumber))
            out[sl] = m @ weights
        out = out.reshape(shape + (weights.shape[1],))
        return tuple(out[..., j][()] for j in range(weights.shape[1]))

    def elevation(self, t, x_n=0.0, y_e=0.0):
        """Surface elevation ``zeta`` [m] (positive up) at time ``t`` [s] and NED ``(x_n, y_e)``.

        Inputs broadcast against each other; the result has their broadcast shape.

        Examples
        --------
        >>> f = WaveField.regular(0.1, 2.0)   # travelling north
        >>> round(float(f.elevation(0.5, 0.0, 0.0)), 12)   # a quarter period: zero crossing
        0.0
        """
        (zeta,) = self._field_sum(t, x_n, y_e, 0.0, False, self.amplitude[:, None])
        return zeta

    def orbital_velocity(self, t, x_n, y_e, depth):
        """Horizontal orbital velocity ``(u_north, u_east)`` [m/s] at depth ``depth`` [m].

        ``u = omega A e^{-k z} cos(theta)`` along each component's direction.

        Examples
        --------
        >>> f = WaveField.regular(0.1, 2.0)
        >>> un, ue = f.orbital_velocity(0.0, 0.0, 0.0, 0.0)   # under the crest: forward
        >>> round(float(un), 6), round(float(ue), 6)
        (0.314159, 0.0)
        """
        w = (self.omega * self.amplitude)[:, None] * np.stack(
            [self.cos_direction, self.sin_direction], axis=1
        )
        return self._field_sum(t, x_n, y_e, depth, False, w)

    def orbital_acceleration(self, t, x_n, y_e, depth):
        """Horizontal water acceleration ``(a_north, a_east)`` [m/s^2] at depth ``depth`` [m].

        ``a = du/dt = -omega^2 A e^{-k z} sin(theta)`` along each component's direction (linear
        theory: the local derivative, convective terms are second order).

        Examples
        --------
        >>> f = WaveField.regular(0.1, 2.0)
        >>> an, ae = f.orbital_acceleration(0.5, 0.0, 0.0, 0.0)   # theta = pi/2
        >>> round(float(an), 6)
        -0.98696
        """
        w = -self._acc_amplitude[:, None] * np.stack(
            [self.cos_direction, self.sin_direction], axis=1
        )
        return self._field_sum(t, x_n, y_e, depth, True, w)

    def loads(
        self,
        t: float,
        x_n: float,
        y_e: float,
        psi: float,
        depth: float,
        strip_x,
        strip_volume,
        added_mass_coefficient: float = 1.0,
        axial_added_mass_coefficient: float = REMUS_AXIAL_ADDED_MASS_COEFFICIENT,
        rho: float = WATER_DENSITY,
    ) -> np.ndarray:
        """First-order wave force and moment on a submerged slender hull, body frame.

        Strip ``j`` sits at body ``(strip_x[j], 0)``, i.e. at NED
        ``(x_n + x_j cos psi, y_e + x_j sin psi)``, and feels
        ``dF_j = rho (1 + C) V_j a_w(x_j, t)`` with ``C = added_mass_coefficient`` on the lateral
        and ``axial_added_mass_coefficient`` on the axial component of the water acceleration.

        Parameters
        ----------
        t : float
            Time [s].
        x_n, y_e : float
            NED position of the body-frame origin (centre of buoyancy) [m].
        psi : float
            Heading [rad].
        depth : float
            Depth of the hull axis [m], ``>= 0``.
        strip_x : array_like
            Body-frame x of the strip centres from the centre of buoyancy [m], positive forward.
        strip_volume : array_like
            Volume of each strip ``A(x_j) dx_j`` [m^3], the shape of ``strip_x``.
        added_mass_coefficient : float
            2-D lateral added-mass coefficient ``C_a`` (1 for a circular section).
        axial_added_mass_coefficient : float
            Axial added-mass coefficient (REMUS 100: ``-X_udot/(rho V) ~ 0.03``).
        rho : float
            Water density [kg/m^3].

        Returns
        -------
        numpy.ndarray
            ``[X, Y, N]``: surge force [N], sway force [N] (positive to starboard), yaw moment
            [N m] (positive bow to starboard).

        Examples
        --------
        >>> f = WaveField.regular(0.25, 3.2, direction_to_deg=90.0, phase_rad=np.pi / 2)
        >>> sx, sv = cylinder_strips(1.33, 0.191, 40)
        >>> X, Y, N = f.loads(0.0, 0.0, 0.0, 0.0, 2.0, sx, sv)   # beam sea, peak phase
        >>> round(float(Y), 1), bool(abs(X) < 1e-9 and abs(N) < 1e-9)
        (-34.3, True)
        """
        w = wave_record(self, depth, strip_x, strip_volume, added_mass_coefficient,
                        axial_added_mass_coefficient, rho)
        out = np.zeros(len(LOAD))
        if w.has:
            wave_kernel(float(t), float(x_n), float(y_e), float(psi), w, True,
                        make_wave_scratch(w), out)
        return out



# the rows of WaveRecord.wv, one column per component: omega [rad/s], the acceleration
# amplitude -omega^2 A e^{-k z} at the hull's depth z [m/s^2], the wavenumber's north and east
# parts [rad/m], the phase [rad], cos and sin of the direction toward
WV = layout("WaveComponent", "omega acc_amplitude kx ky phase cos_dir sin_dir",
                   units="rad/s m/s^2 rad/m rad/m rad - -")
# the point (t [s], x_n [m], y_e [m]) where the wave kernel last evaluated the phases afresh
ANCHOR = layout("WaveAnchor", "t x_n y_e", units="s m m")


class WaveRecord(NamedTuple):
    """A wave field on a hull as the kernels read it (:meth:`WaveField.record`).

    ``wv`` (7, N) rows (``WV``): omega, -omega^2 A e^{-k z} (the acceleration amplitude
    at the hull's depth z), k_x, k_y, phase, cos(beta), sin(beta); the strips' x, volume and
    volume * x; ``uniform`` whether the strips are equally spaced (by ``strip_dx``);
    ``coef_axial`` = rho (1 + C_ax), ``coef_lateral`` = rho (1 + C_a); ``depth`` the depth
    z [m] the amplitudes are evaluated at. ``has`` false: no waves.
    """

    has: bool
    wv: np.ndarray
    strip_x: np.ndarray
    strip_vol: np.ndarray
    strip_volx: np.ndarray
    uniform: bool
    strip_dx: float
    coef_axial: float
    coef_lateral: float
    depth: float


class WaveScratch(NamedTuple):
    """The wave kernel's scratch (:func:`make_wave_scratch`): per component (N,) the sin and
    cos of the phase at the current strip, of the strip-to-strip step, the sums over the strips
    of sin * volume and sin * volume * x, the anchor's sin and cos of the strip-0 phase and its
    axial wavenumber, the sums of cos * volume and cos * volume * x and the depth factor
    (:func:`wave_kernel6` only); and the anchor's point (``ANCHOR``)."""

    sin_phase: np.ndarray
    cos_phase: np.ndarray
    sin_step: np.ndarray
    cos_step: np.ndarray
    sum_vol: np.ndarray
    sum_volx: np.ndarray
    sin_anchor: np.ndarray
    cos_anchor: np.ndarray
    k_axial_anchor: np.ndarray
    sum_cvol: np.ndarray
    sum_cvolx: np.ndarray
    depth_factor: np.ndarray
    anchor: np.ndarray


def make_wave_scratch(w: WaveRecord) -> WaveScratch:
    """Scratch for :func:`wave_kernel` on record ``w`` (at least one slot per array).

    Examples
    --------
    >>> ws = make_wave_scratch(wave_record(WaveField.regular(0.1, 2.0), 2.0, [0.5, -0.5],
    ...                                    [0.01, 0.01]))
    >>> ws.sin_phase.shape, ws.anchor.shape
    ((1,), (3,))
    """
    n = max(w.wv.shape[1], 1)
    per_component = {f: np.empty(n) for f in WaveScratch._fields if f != "anchor"}
    return WaveScratch(**per_component, anchor=np.zeros(len(ANCHOR)))


def wave_record(field_, depth: float, strip_x, strip_volume, added_mass_coefficient: float = 1.0,
                axial_added_mass_coefficient: float = REMUS_AXIAL_ADDED_MASS_COEFFICIENT,
                rho: float = WATER_DENSITY) -> WaveRecord:
    """The record of wave field ``field_`` (None: no waves) acting at ``depth`` [m] on the
    strips (see :meth:`WaveField.loads` for the arguments)."""
    if depth < 0:
        raise ValueError(f"depth must be >= 0 (positive down), got {depth!r}")
    sx = np.ascontiguousarray(strip_x, dtype=np.float64)
    sv = np.ascontiguousarray(strip_volume, dtype=np.float64)
    if sx.ndim != 1 or sx.shape != sv.shape:
        raise ValueError("strip_x and strip_volume must be 1-D of the same length, got shapes "
                         f"{sx.shape} and {sv.shape}")
    dx = float(sx[1] - sx[0]) if sx.size > 1 else 0.0
    # the rotation recurrence needs equal spacing (hull_strips makes it so)
    uniform = bool(sx.size > 1 and np.allclose(np.diff(sx), dx, rtol=1e-12, atol=0.0))
    strips = {"strip_x": sx, "strip_vol": sv, "strip_volx": sv * sx, "uniform": uniform,
              "strip_dx": dx, "coef_axial": rho * (1.0 + axial_added_mass_coefficient),
              "coef_lateral": rho * (1.0 + added_mass_coefficient), "depth": float(depth)}
    if field_ is None or field_.n_components == 0:
        return WaveRecord(has=False, wv=np.zeros((len(WV), 0)), **strips)
    f = field_
    wv = np.empty((len(WV), f.n_components))
    wv[WV.omega] = f.omega
    wv[WV.acc_amplitude] = -f._acc_amplitude * np.exp(-f.wavenumber * float(depth))
    wv[WV.kx], wv[WV.ky], wv[WV.phase] = f._kx, f._ky, f.phase
    wv[WV.cos_dir], wv[WV.sin_dir] = f.cos_direction, f.sin_direction
    return WaveRecord(has=True, wv=wv, **strips)


# 1/((2m)(2m+1)) and 1/((2m-1)(2m)), m = 11..1: Horner form of the sine and cosine series
_SIN_C = tuple(1.0 / ((2 * m) * (2 * m + 1)) for m in range(11, 0, -1))
_COS_C = tuple(1.0 / ((2 * m - 1) * (2 * m)) for m in range(11, 0, -1))
SMALL_ANGLE = 1.5  # [rad] the series to degree 22/23 is exact to < 1e-19 below this


def _sincos_small(b):
    """(sin b, cos b) by the series to degree 23/22, for |b| <= SMALL_ANGLE.

    Written out with constant indices: a loop over the coefficient tuple is not unrolled by
    Numba and runs about five times slower (the loops calling this vectorise).
    """
    b2 = b * b
    sn = 1.0 - b2 * _SIN_C[0]
    cs = 1.0 - b2 * _COS_C[0]
    sn = 1.0 - b2 * _SIN_C[1] * sn
    cs = 1.0 - b2 * _COS_C[1] * cs
    sn = 1.0 - b2 * _SIN_C[2] * sn
    cs = 1.0 - b2 * _COS_C[2] * cs
    sn = 1.0 - b2 * _SIN_C[3] * sn
    cs = 1.0 - b2 * _COS_C[3] * cs
    sn = 1.0 - b2 * _SIN_C[4] * sn
    cs = 1.0 - b2 * _COS_C[4] * cs
    sn = 1.0 - b2 * _SIN_C[5] * sn
    cs = 1.0 - b2 * _COS_C[5] * cs
    sn = 1.0 - b2 * _SIN_C[6] * sn
    cs = 1.0 - b2 * _COS_C[6] * cs
    sn = 1.0 - b2 * _SIN_C[7] * sn
    cs = 1.0 - b2 * _COS_C[7] * cs
    sn = 1.0 - b2 * _SIN_C[8] * sn
    cs = 1.0 - b2 * _COS_C[8] * cs
    sn = 1.0 - b2 * _SIN_C[9] * sn
    cs = 1.0 - b2 * _COS_C[9] * cs
    sn = 1.0 - b2 * _SIN_C[10] * sn
    cs = 1.0 - b2 * _COS_C[10] * cs
    return b * sn, cs


_sincos_small = inline(_sincos_small)  # inlined into its callers (cached with them)


def _wave_sums(t, x_n, y_e, psi, w, anchor, ws, vertical):
    """The strip sums of :func:`wave_kernel` into the scratch ``ws``: per component the sums
    of sin(phase) * volume (``sum_vol``) and * volume * x (``sum_volx``), with ``vertical``
    also of cos(phase) (``sum_cvol``, ``sum_cvolx``); see :func:`wave_kernel`."""
    wv, strip_x, strip_vol, strip_volx = w.wv, w.strip_x, w.strip_vol, w.strip_volx
    uniform, strip_dx = w.uniform, w.strip_dx
    c = math.cos(psi)
    s = math.sin(psi)
    n_comp = wv.shape[1]
    m = strip_x.shape[0]
    sa, ca, sb, cb = ws.sin_phase, ws.cos_phase, ws.sin_step, ws.cos_step
    sv, svx = ws.sum_vol, ws.sum_volx
    s_an, c_an, k_an = ws.sin_anchor, ws.cos_anchor, ws.k_axial_anchor
    wa = ws.anchor
    if uniform:
        x0 = strip_x[0]
        bmax = 0.0
        dmax = 0.0
        dt = t - wa[ANCHOR.t]
        dxn = x_n - wa[ANCHOR.x_n]
        dye = y_e - wa[ANCHOR.y_e]
        for i in range(n_comp):
            k_axial = wv[WV.kx, i] * c + wv[WV.ky, i] * s
            if anchor:
                sa[i] = (wv[WV.omega, i] * t - wv[WV.kx, i] * x_n - wv[WV.ky, i] * y_e
                         + wv[WV.phase, i] - k_axial * x0)
                k_an[i] = k_axial
            else:  # phase change since the anchor
                d = wv[WV.omega, i] * dt - wv[WV.kx, i] * dxn - wv[WV.ky, i] * dye - (k_axial - k_an[i]) * x0
                sa[i] = d
                dmax = max(dmax, abs(d))
            sb[i] = k_axial * strip_dx  # theta_{j+1} = theta_j - b
            bmax = max(bmax, abs(sb[i]))
        if bmax <= SMALL_ANGLE:
            for i in range(n_comp):  # vectorisable: no calls
                sb[i], cb[i] = _sincos_small(sb[i])
        else:
            for i in range(n_comp):
                b = sb[i]
                sb[i] = math.sin(b)
                cb[i] = math.cos(b)
        if anchor or dmax > SMALL_ANGLE:
            for i in range(n_comp):
                if not anchor:  # fallback: the phase itself
                    sa[i] = (wv[WV.omega, i] * t - wv[WV.kx, i] * x_n - wv[WV.ky, i] * y_e + wv[WV.phase, i]
                             - (wv[WV.kx, i] * c + wv[WV.ky, i] * s) * x0)
                a = sa[i]
                sa[i] = math.sin(a)
                ca[i] = math.cos(a)
            if anchor:
                for i in range(n_comp):
                    s_an[i] = sa[i]
                    c_an[i] = ca[i]
                wa[ANCHOR.t] = t
                wa[ANCHOR.x_n] = x_n
                wa[ANCHOR.y_e] = y_e
        else:
            for i in range(n_comp):  # vectorisable: rotate the anchor by d
                sn, cs = _sincos_small(sa[i])
                sa[i] = s_an[i] * cs + c_an[i] * sn
                ca[i] = c_an[i] * cs - s_an[i] * sn
        for i in range(n_comp):
            sv[i] = 0.0
            svx[i] = 0.0
        if vertical:
            cv, cvx = ws.sum_cvol, ws.sum_cvolx
            for i in range(n_comp):
                cv[i] = 0.0
                cvx[i] = 0.0
            for j in range(m):
                vol = strip_vol[j]
                volx = strip_volx[j]
                for i in range(n_comp):  # vectorisable over components
                    si, ci = sa[i], ca[i]
                    sv[i] += si * vol
                    svx[i] += si * volx
                    cv[i] += ci * vol
                    cvx[i] += ci * volx
                    sa[i] = si * cb[i] - ci * sb[i]
                    ca[i] = ci * cb[i] + si * sb[i]
        else:
            for j in range(m):
                vol = strip_vol[j]
                volx = strip_volx[j]
                for i in range(n_comp):  # vectorisable over components
                    si, ci = sa[i], ca[i]
                    sv[i] += si * vol
                    svx[i] += si * volx
                    sa[i] = si * cb[i] - ci * sb[i]
                    ca[i] = ci * cb[i] + si * sb[i]
    else:
        for i in range(n_comp):
            theta0 = wv[WV.omega, i] * t - wv[WV.kx, i] * x_n - wv[WV.ky, i] * y_e + wv[WV.phase, i]
            k_axial = wv[WV.kx, i] * c + wv[WV.ky, i] * s
            acc = 0.0
            accx = 0.0
            for j in range(m):
                st = math.sin(theta0 - k_axial * strip_x[j])
                acc += st * strip_vol[j]
                accx += st * strip_volx[j]
            sv[i] = acc
            svx[i] = accx
            if vertical:
                cacc = 0.0
                caccx = 0.0
                for j in range(m):
                    ct = math.cos(theta0 - k_axial * strip_x[j])
                    cacc += ct * strip_vol[j]
                    caccx += ct * strip_volx[j]
                ws.sum_cvol[i] = cacc
                ws.sum_cvolx[i] = caccx


_wave_sums = inline(_wave_sums)  # inlined into both wave kernels (cached with them)


@jit
def wave_kernel(t, x_n, y_e, psi, w, anchor, ws, out):
    """The wave load on the hull into ``out`` (``LOAD``: X, Y, N), record ``w``
    (:class:`WaveRecord`), scratch ``ws`` (:class:`WaveScratch`).

    Strip j feels rho (1 + C) V_j a_w(x_j, t), C the lateral or axial added-mass coefficient
    (``coef_lateral``, ``coef_axial``) on the component of the water acceleration a_w; each
    harmonic's phase along the hull is theta_i - k_ax,i x_j, k_ax,i = k_i cos(beta_i - psi).

    ``w.wv`` rows (``WV``): omega, g = -omega^2 A e^{-k z}, kx, ky, phase, cos(beta),
    sin(beta); ``ws.anchor`` the anchor's (t, x_n, y_e). With uniformly spaced strips
    (``hull_strips`` makes them so) sin(theta_i - k_ax,i x_j) is advanced strip to strip by a
    rotation (angle addition), the rotation's sin/cos of the small step angle by its Taylor
    series, and the strip loop runs over all components at once (SIMD).

    Anchoring: with ``anchor`` true the strip-0 phases theta_a,i are evaluated with libm and kept
    (``ws.sin_anchor``, ``ws.cos_anchor``, ``ws.k_axial_anchor``, the point in ``ws.anchor``); a
    later call with ``anchor`` false (the other
    RK4 stages of the same step) rotates them by the small phase change
    d_i = omega_i (t - t_a) - kx_i (x - x_a) - ky_i (y - y_a) - (k_ax,i - k_ax,a,i) x_0, again
    by the series (no libm call), or falls back to libm if some |d_i| exceeds SMALL_ANGLE. Two
    libm calls per component and RK4 step instead of per component and stage. The rounding
    differs from the reference by ~1e-13 relative.
    """
    wv = w.wv
    c = math.cos(psi)
    s = math.sin(psi)
    n_comp = wv.shape[1]
    _wave_sums(t, x_n, y_e, psi, w, anchor, ws, False)
    sv, svx = ws.sum_vol, ws.sum_volx
    fx = 0.0
    fy = 0.0
    fn = 0.0
    for i in range(n_comp):
        g = wv[WV.acc_amplitude, i]
        cos_rel = wv[WV.cos_dir, i] * c + wv[WV.sin_dir, i] * s
        sin_rel = wv[WV.sin_dir, i] * c - wv[WV.cos_dir, i] * s
        g_lat = g * sin_rel
        fx += g * cos_rel * sv[i]
        fy += g_lat * sv[i]
        fn += g_lat * svx[i]
    out[LOAD.X] = w.coef_axial * fx
    out[LOAD.Y] = w.coef_lateral * fy
    out[LOAD.N] = w.coef_lateral * fn



@jit
def wave_kernel6(t, x_n, y_e, z, psi, w, anchor, ws, out):
    """The wave load on the hull of a 6-DOF vehicle into ``out`` (``sixdof.LOAD``: X, Y, Z, K,
    M, N), record ``w`` (:class:`WaveRecord`, made at the reference depth z_0), scratch ``ws``.

    The surge, sway and yaw loads of :func:`wave_kernel`, and the heave force and pitch moment
    of the vertical orbital acceleration, which in deep water lags the horizontal by a quarter
    period: a_down = omega^2 A e^{-k z} cos(theta) (theta the component's phase, the elevation
    A cos(theta)), so strip j feels dZ_j = rho (1 + C_a) V_j a_down(x_j) and the pitch moment
    is M = -sum x_j dZ_j (roll: none, the strips are on the axis). Every component is scaled
    by e^{-k (z - z_0)} for the hull's depth ``z`` (evaluated with the phases at the anchor, so
    once per RK4 step). The body frame is taken level (the loads of a small-angle hull).
    """
    wv = w.wv
    c = math.cos(psi)
    s = math.sin(psi)
    n_comp = wv.shape[1]
    _wave_sums(t, x_n, y_e, psi, w, anchor, ws, True)
    sv, svx, cv, cvx = ws.sum_vol, ws.sum_volx, ws.sum_cvol, ws.sum_cvolx
    fac = ws.depth_factor
    if anchor:
        for i in range(n_comp):
            k = math.sqrt(wv[WV.kx, i] * wv[WV.kx, i] + wv[WV.ky, i] * wv[WV.ky, i])
            fac[i] = math.exp(-k * (z - w.depth))
    fx = 0.0
    fy = 0.0
    fz = 0.0
    fm = 0.0
    fn = 0.0
    for i in range(n_comp):
        g = wv[WV.acc_amplitude, i] * fac[i]
        cos_rel = wv[WV.cos_dir, i] * c + wv[WV.sin_dir, i] * s
        sin_rel = wv[WV.sin_dir, i] * c - wv[WV.cos_dir, i] * s
        g_lat = g * sin_rel
        fx += g * cos_rel * sv[i]
        fy += g_lat * sv[i]
        fn += g_lat * svx[i]
        fz -= g * cv[i]
        fm += g * cvx[i]
    out[LOAD6.X] = w.coef_axial * fx
    out[LOAD6.Y] = w.coef_lateral * fy
    out[LOAD6.Z] = w.coef_lateral * fz
    out[LOAD6.K] = 0.0
    out[LOAD6.M] = w.coef_lateral * fm
    out[LOAD6.N] = w.coef_lateral * fn


def _cos2_offsets(u: np.ndarray) -> np.ndarray:
    """Inverse CDF of D(theta) = (2/pi) cos^2(theta) on [-pi/2, pi/2] (bisection, vectorised).

    CDF: F(theta) = 1/2 + (theta + sin(theta) cos(theta)) / pi, monotone on the interval.
    """
    target = math.pi * (u - 0.5)
    lo = np.full_like(u, -0.5 * math.pi)
    hi = np.full_like(u, 0.5 * math.pi)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        below = mid + 0.5 * np.sin(2.0 * mid) < target
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    return 0.5 * (lo + hi)


def realise_waves(params: WaveParams, rng: np.random.Generator | None = None) -> WaveField:
    """Draw one irregular sea from ``params`` (once per run).

    The band ``[omega_min, omega_max]`` is split into N equal bins of width ``d_omega``; in each
    bin one frequency is drawn uniformly (so the record has no period ``2 pi / d_omega``), with
    amplitude ``sqrt(2 S(omega_i) d_omega)``, a uniform phase in ``[0, 2 pi)`` and, with cos²
    spreading, its own direction. Draw order from ``rng``: N bin offsets, N phases, N direction
    quantiles (spreading only).

    Parameters
    ----------
    params : WaveParams
        Sea description.
    rng : numpy.random.Generator, optional
        The run's generator; not needed (and not touched) for still water.

    Returns
    -------
    WaveField

    Examples
    --------
    >>> p = WaveParams("jonswap", 0.3, 2.5, n_components=200)
    >>> f = realise_waves(p, np.random.default_rng(0))
    >>> f.n_components, bool(abs(f.significant_height_m - 0.3) < 0.015)
    (200, True)
    """
    if not isinstance(params, WaveParams):
        raise TypeError(f"params must be a WaveParams, got {type(params).__name__}")
    if params.spectrum == "none" or params.significant_height_m == 0:
        empty = np.empty(0)
        return WaveField(empty, empty, empty, empty, params=params)
    if rng is None:
        raise ValueError("rng must be a numpy.random.Generator for a random sea, got None")
    n = params.n_components
    lo, hi = params.omega_band()
    d_omega = (hi - lo) / n
    omega = lo + d_omega * (np.arange(n) + rng.random(n))
    amplitude = np.sqrt(2.0 * params.spectral_density(omega) * d_omega)
    phase = rng.uniform(0.0, 2.0 * math.pi, n)
    direction = np.full(n, math.radians(params.direction_to_deg))
    if params.spreading == "cos2":
        direction = direction + _cos2_offsets(rng.random(n))
    return WaveField(omega, amplitude, phase, direction, params=params)


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------
def encounter_frequency(omega, speed, chi, gravity: float = GRAVITY):
    """Frequency at which a moving vehicle meets deep-water waves [rad/s].

    ``omega_e = omega - (omega^2 / g) U cos(chi)``, where ``chi`` is the direction the waves
    travel toward minus the vehicle's course: 0 following seas (``omega_e < omega``), pi head
    seas (``omega_e > omega``), pi/2 beam seas (``omega_e = omega``).

    Parameters
    ----------
    omega : float or array_like
        Wave frequency [rad/s].
    speed : float or array_like
        Vehicle speed over ground ``U`` [m/s].
    chi : float or array_like
        Wave-to-course angle [rad].

    Examples
    --------
    >>> round(float(encounter_frequency(2.0, 1.5, np.pi)), 4)   # head seas
    2.6116
    """
    w = np.asarray(omega, dtype=np.float64)
    we = w - w**2 / gravity * np.asarray(speed, dtype=np.float64) * np.cos(chi)
    return we[()] if np.ndim(we) == 0 else we


def cylinder_strips(
    length_m: float, diameter_m: float, n_strips: int = 40, x_center_m: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Strips of a uniform circular cylinder for :meth:`WaveField.loads`.

    Parameters
    ----------
    length_m, diameter_m : float
        Hull length and diameter [m].
    n_strips : int
        Number of equal strips.
    x_center_m : float
        Body x of the cylinder's mid-length relative to the centre of buoyancy [m].

    Returns
    -------
    (strip_x, strip_volume) : tuple of numpy.ndarray
        Strip centres [m] and volumes ``pi D^2/4 * L/n`` [m^3].

    Examples
    --------
    >>> x, v = cylinder_strips(1.33, 0.191, 4)
    >>> x.tolist(), round(float(v.sum()), 5)
    ([-0.49875, -0.16625, 0.16625, 0.49875], 0.03811)
    """
    for name, value in (("length_m", length_m), ("diameter_m", diameter_m)):
        _check_finite(name, value)
        if value <= 0:
            raise ValueError(f"{name} must be > 0, got {value!r}")
    _check_finite("x_center_m", x_center_m)
    if not isinstance(n_strips, Integral) or isinstance(n_strips, bool) or n_strips < 1:
        raise ValueError(f"n_strips must be an integer >= 1, got {n_strips!r}")
    dx = length_m / n_strips
    strip_x = x_center_m + (np.arange(n_strips) + 0.5) * dx - 0.5 * length_m
    strip_volume = np.full(n_strips, 0.25 * math.pi * diameter_m**2 * dx)
    return strip_x, strip_volume
