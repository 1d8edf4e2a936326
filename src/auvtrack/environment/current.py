"""Horizontal ocean current: constant, or first-order Gauss-Markov in speed and direction.

Conventions
-----------
The current is horizontal and irrotational, uniform in space, with speed ``V_c`` [m/s] and
direction ``beta_c`` [rad], the direction the water flows **toward**, clockwise from north
(Fossen's convention; ``direction_to_deg=90`` is water flowing east). In the north-east frame

    v_north = V_c cos(beta_c),    v_east = V_c sin(beta_c),

and in the body frame of a vehicle with heading ``psi`` (Fossen 2021, ocean-current models)

    u_c = V_c cos(beta_c - psi),  v_c = V_c sin(beta_c - psi).

Slowly varying current
----------------------
Fossen (Handbook of Marine Craft Hydrodynamics and Motion Control, 2nd ed., 2021, ocean-current
models) models the speed as a first-order Gauss-Markov process ``dV_c/dt + mu V_c = w``, clipped to
``[V_min, V_max]``. Here the process reverts to the nominal speed ``V_0`` instead of to zero,
i.e. it is the Ornstein-Uhlenbeck process

    dV = -(V - V_0) / T dt + sigma sqrt(2 / T) dW,

with time constant ``T = 1/mu`` (``speed_time_constant_s``) and *stationary* standard deviation
``sigma`` (``speed_noise_std``), so that ``w`` has intensity ``2 sigma^2 / T``. It is discretised
exactly on the grid ``t_k = k dt`` (no Euler error, any ``dt``):

    V_{k+1} = V_0 + (V_k - V_0) e^{-dt/T} + sigma sqrt(1 - e^{-2 dt/T}) n_k,   n_k ~ N(0, 1),

and the state is saturated to ``[speed_min_m_s, speed_max_m_s]`` after each step, as in Fossen's
formulation. The direction follows the same law around the nominal direction with its own
time constant and stationary standard deviation (``direction_noise_std_deg``), unbounded.

Between grid nodes, speed and direction are interpolated linearly and the NED velocity is
``V(t) (cos beta(t), sin beta(t))``; ``acceleration_ned`` is the exact time derivative of that
velocity, so the two are consistent (the bounds on the speed hold everywhere, not only at nodes).
Outside ``[0, t_end]`` the end values are held and the acceleration is zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from numbers import Real
from typing import NamedTuple

import numpy as np

from auvtrack._jit import inline, jit
from auvtrack._layout import layout

__all__ = [
    "CurrentParams",
    "CurrentRealisation",
    "CurrentSample",
    "body_current",
    "body_current_derivative",
    "depth_factor",
    "realise_current",
]

_CURRENT_MODELS = ("constant", "gauss-markov")
_INITIAL_STATES = ("nominal", "stationary")
_PROFILES = ("constant", "power-law")


def _check_finite(name: str, value: float) -> None:
    if not isinstance(value, Real) or isinstance(value, bool) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")


@dataclass(frozen=True)
class CurrentParams:
    """Parameters of a horizontal ocean current.

    Parameters
    ----------
    speed_m_s : float
        Nominal (mean) current speed ``V_0`` [m/s], ``>= 0``.
    direction_to_deg : float
        Nominal direction the water flows toward, clockwise from north [deg].
    model : {"constant", "gauss-markov"}
        ``"constant"``: speed and direction fixed at the nominal values.
        ``"gauss-markov"``: first-order Gauss-Markov (Ornstein-Uhlenbeck) processes around the
        nominal values, see the module docstring for the exact SDE and its discretisation.
    speed_time_constant_s : float
        Correlation time ``T = 1/mu`` of the speed process [s], ``> 0``.
    speed_noise_std : float
        Stationary standard deviation of the speed process [m/s], ``>= 0`` (not the intensity of
        the white noise ``w``, which is ``2 sigma^2 / T``).
    speed_min_m_s, speed_max_m_s : float
        Saturation bounds of the speed [m/s], ``0 <= min <= speed_m_s <= max`` (max may be inf).
    direction_time_constant_s : float
        Correlation time of the direction process [s], ``> 0``.
    direction_noise_std_deg : float
        Stationary standard deviation of the direction process [deg], ``>= 0``; 0 keeps the
        direction constant.
    initial : {"nominal", "stationary"}
        State at ``t = 0``: the nominal values, or a draw from the stationary distribution
        (saturated to the bounds).
    vertical_speed_m_s : float
        The water's vertical speed [m/s], down positive (a six-degree-of-freedom vehicle's sea;
        a horizontal-plane vehicle does not see it), in ``[-1, 1]``.
    profile : {"constant", "power-law"}
        How the horizontal current varies with depth ``z`` (a six-degree-of-freedom vehicle's
        sea). ``"constant"``: the same at every depth. ``"power-law"``: the seabed boundary
        layer's power law (DNV-RP-C205, tidal current), scaled so that the nominal current
        holds at the reference depth ``z_ref`` (the scenario's ``environment.depth_m``):
        ``V(z) = V (D - z)^a / (D - z_ref)^a`` above the seabed ``D``, zero at and below it,
        the surface value above the surface (:func:`depth_factor`).
    profile_exponent : float
        The power law's exponent ``a`` (1/7 in DNV-RP-C205), in ``(0, 1]``.
    seabed_depth_m : float
        The seabed's depth ``D`` [m] of the power law (``> 0``; inf with ``"constant"``).

    Examples
    --------
    >>> p = CurrentParams(speed_m_s=0.2, direction_to_deg=60.0)
    >>> p.model
    'constant'
    >>> CurrentParams(speed_m_s=-1.0)
    Traceback (most recent call last):
    ...
    ValueError: speed_m_s must be >= 0, got -1.0
    """

    speed_m_s: float = 0.0
    direction_to_deg: float = 0.0
    model: str = "constant"
    speed_time_constant_s: float = 300.0
    speed_noise_std: float = 0.0
    speed_min_m_s: float = 0.0
    speed_max_m_s: float = math.inf
    direction_time_constant_s: float = 300.0
    direction_noise_std_deg: float = 0.0
    initial: str = "nominal"
    vertical_speed_m_s: float = 0.0
    profile: str = "constant"
    profile_exponent: float = 1.0 / 7.0
    seabed_depth_m: float = math.inf

    def __post_init__(self) -> None:
        if self.model not in _CURRENT_MODELS:
            raise ValueError(f"model must be one of {_CURRENT_MODELS}, got {self.model!r}")
        if self.initial not in _INITIAL_STATES:
            raise ValueError(f"initial must be one of {_INITIAL_STATES}, got {self.initial!r}")
        if self.profile not in _PROFILES:
            raise ValueError(f"profile must be one of {_PROFILES}, got {self.profile!r}")
        _check_finite("vertical_speed_m_s", self.vertical_speed_m_s)
        if abs(self.vertical_speed_m_s) > 1.0:
            raise ValueError(f"vertical_speed_m_s must lie in [-1, 1], got "
                             f"{self.vertical_speed_m_s!r}")
        _check_finite("profile_exponent", self.profile_exponent)
        if not 0.0 < self.profile_exponent <= 1.0:
            raise ValueError(f"profile_exponent must lie in (0, 1], got {self.profile_exponent!r}")
        bed = self.seabed_depth_m
        if not isinstance(bed, Real) or isinstance(bed, bool) or math.isnan(bed) or bed <= 0:
            raise ValueError(f"seabed_depth_m must be > 0 (inf allowed), got {bed!r}")
        if self.profile == "power-law" and math.isinf(bed):
            raise ValueError("seabed_depth_m must be finite with profile='power-law', got inf")
        for name in (
            "speed_m_s",
            "direction_to_deg",
            "speed_time_constant_s",
            "speed_noise_std",
            "speed_min_m_s",
            "direction_time_constant_s",
            "direction_noise_std_deg",
        ):
            _check_finite(name, getattr(self, name))
        smax = self.speed_max_m_s
        if not isinstance(smax, Real) or isinstance(smax, bool) or math.isnan(smax):
            raise ValueError(f"speed_max_m_s must be a number (inf allowed), got {smax!r}")
        for name in ("speed_m_s", "speed_noise_std", "speed_min_m_s", "direction_noise_std_deg"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        for name in ("speed_time_constant_s", "direction_time_constant_s"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if smax < self.speed_min_m_s:
            raise ValueError(
                f"speed_max_m_s must be >= speed_min_m_s={self.speed_min_m_s!r}, got {smax!r}"
            )
        if not self.speed_min_m_s <= self.speed_m_s <= smax:
            raise ValueError(
                f"speed_m_s must lie in [speed_min_m_s, speed_max_m_s] = "
                f"[{self.speed_min_m_s!r}, {smax!r}], got {self.speed_m_s!r}"
            )

    @property
    def direction_to_rad(self) -> float:
        """Nominal direction the water flows toward [rad]."""
        return math.radians(self.direction_to_deg)

    def profile_exponent_or_zero(self) -> float:
        """The exponent :func:`depth_factor` takes: 0 for a ``"constant"`` profile."""
        return self.profile_exponent if self.profile == "power-law" else 0.0


@jit
def depth_factor(z, ref_depth, seabed, exponent):
    """The factor [-] of the current's depth profile at depth ``z`` [m] (down positive):
    ``((seabed - z) / (seabed - ref_depth)) ** exponent`` above the seabed, 0 at and below
    it, the surface's value above the surface; 1 everywhere with ``exponent = 0`` (a constant
    profile, :class:`CurrentParams`).

    Examples
    --------
    >>> depth_factor(5.0, 5.0, 40.0, 1 / 7), depth_factor(50.0, 5.0, 40.0, 1 / 7)
    (1.0, 0.0)
    >>> round(depth_factor(0.0, 5.0, 40.0, 1 / 7), 6)  # (40/35)^(1/7)
    1.019259
    >>> depth_factor(3.0, 5.0, 40.0, 0.0)
    1.0
    """
    if exponent == 0.0:
        return 1.0
    zz = z if z > 0.0 else 0.0
    if zz >= seabed:
        return 0.0
    return ((seabed - zz) / (seabed - ref_depth)) ** exponent


class CurrentSample(NamedTuple):
    """Current at one time (or an array of times): NED velocity [m/s], acceleration [m/s^2],
    speed [m/s] and direction toward [rad]."""

    v_north: float | np.ndarray
    v_east: float | np.ndarray
    a_north: float | np.ndarray
    a_east: float | np.ndarray
    speed: float | np.ndarray
    direction_to_rad: float | np.ndarray


# the kernels' arrays: the velocity (north, east) [m/s] at one time, a CurrentSample row
CURRENT = layout("CurrentVelocity", "north east", units="m/s m/s")
SAMPLE = layout("CurrentSampleRow", CurrentSample._fields)


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64, copy=True)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class CurrentRealisation:
    """One realisation of the current on a uniform time grid (one per run).

    Build it with :func:`realise_current`. Speed and direction are interpolated linearly between
    nodes; the NED velocity is ``V(t) (cos beta(t), sin beta(t))`` and the acceleration its exact
    derivative. Outside ``[times[0], times[-1]]`` the end values are held (zero acceleration).

    Attributes
    ----------
    times : numpy.ndarray
        Grid times ``k dt`` [s], shape (n,), n >= 2, starting at 0.
    speed : numpy.ndarray
        Current speed at the nodes [m/s], shape (n,).
    direction_to_rad : numpy.ndarray
        Direction the water flows toward at the nodes [rad], shape (n,), clockwise from north.

    Examples
    --------
    >>> c = realise_current(CurrentParams(0.2, 90.0), duration_s=10.0, dt_s=1.0)
    >>> vn, ve = c.velocity_ned(3.7)
    >>> round(vn, 12), round(ve, 12)
    (0.0, 0.2)
    >>> c.acceleration_ned(3.7)
    (0.0, 0.0)
    """

    times: np.ndarray
    speed: np.ndarray
    direction_to_rad: np.ndarray
    dt_s: float = field(init=False)

    def __post_init__(self) -> None:
        times = _readonly(self.times)
        speed = _readonly(self.speed)
        direction = _readonly(self.direction_to_rad)
        if times.ndim != 1 or times.size < 2:
            raise ValueError(f"times must be 1-D with at least 2 nodes, got shape {times.shape}")
        if speed.shape != times.shape or direction.shape != times.shape:
            raise ValueError(
                f"speed and direction_to_rad must have the shape of times {times.shape}, got "
                f"{speed.shape} and {direction.shape}"
            )
        dt = float(times[1] - times[0])
        if times[0] != 0.0 or dt <= 0 or not np.allclose(np.diff(times), dt, rtol=1e-9, atol=0):
            raise ValueError("times must be a uniform grid starting at 0 with a positive step")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "speed", speed)
        object.__setattr__(self, "direction_to_rad", direction)
        object.__setattr__(self, "dt_s", dt)

    @classmethod
    def constant(cls, north: float, east: float) -> CurrentRealisation:
        """A current constant in time, (north, east) [m/s].

        Examples
        --------
        >>> CurrentRealisation.constant(0.2, 0.0).velocity_ned(7.0)
        (0.2, 0.0)
        """
        speed, direction = math.hypot(north, east), math.atan2(east, north)
        return cls(np.array([0.0, 1.0]), np.full(2, speed), np.full(2, direction))

    @property
    def duration_s(self) -> float:
        """Last grid time [s]."""
        return float(self.times[-1])

    def at(self, t) -> CurrentSample:
        """Current at time ``t`` [s] (float or array of any shape).

        Returns
        -------
        CurrentSample
            ``(v_north, v_east, a_north, a_east, speed, direction_to_rad)``, floats for a scalar
            ``t``, arrays of the shape of ``t`` otherwise.

        Examples
        --------
        >>> c = realise_current(CurrentParams(0.5, 0.0), duration_s=5.0, dt_s=1.0)
        >>> c.at([0.0, 2.5]).v_north
        array([0.5, 0.5])
        """
        times = np.asarray(t, dtype=np.float64)
        out = np.empty((times.size, len(SAMPLE)))
        current_samples(np.ascontiguousarray(times.reshape(-1)), self.record, out)
        if times.ndim == 0:
            return CurrentSample(**{f: float(out[0, q]) for f, q in SAMPLE._asdict().items()})
        return CurrentSample(**{f: out[:, q].reshape(times.shape)
                                for f, q in SAMPLE._asdict().items()})

    def velocity_ned(self, t):
        """Current velocity ``(v_north, v_east)`` [m/s] at time ``t`` [s] (float or array).

        Examples
        --------
        >>> c = realise_current(CurrentParams(1.0, 180.0), duration_s=5.0, dt_s=1.0)
        >>> vn, ve = c.velocity_ned(1.0)
        >>> round(vn, 12)
        -1.0
        """
        if np.ndim(t) == 0:
            return current_velocity(float(t), self.record)
        sample = self.at(t)
        return sample.v_north, sample.v_east

    @cached_property
    def record(self) -> CurrentRecord:
        """The kernels' typed record of this realisation (:class:`CurrentRecord`)."""
        return CurrentRecord(has=True, speed=np.ascontiguousarray(self.speed),
                             direction=np.ascontiguousarray(self.direction_to_rad),
                             dt=float(self.dt_s), steps=NO_STEPS)

    def acceleration_ned(self, t):
        """Current acceleration ``(a_north, a_east)`` [m/s^2] at time ``t`` [s].

        The exact time derivative of :meth:`velocity_ned` (piecewise-smooth; at a grid node the
        derivative of the interval that starts there).

        Examples
        --------
        >>> c = realise_current(CurrentParams(1.0, 45.0), duration_s=5.0, dt_s=1.0)
        >>> c.acceleration_ned(2.0)
        (0.0, 0.0)
        """
        sample = self.at(t)
        return sample.a_north, sample.a_east


#: a step change of the current as the kernels read it (a row of ``CurrentRecord.steps``):
#: its window, the changes of speed and direction (toward), and the direction to use where the
#: base current is zero; applied while start <= t < end
STEP_ROW = layout("StepRow", "start end delta_speed delta_direction direction",
                  units="s s m/s rad rad")
NO_STEPS = np.zeros((0, len(STEP_ROW)))


class CurrentRecord(NamedTuple):
    """A current as the kernels read it: the realisation's grid (``has`` false: no current)
    and step changes, rows of ``STEP_ROW``."""

    has: bool
    speed: np.ndarray
    direction: np.ndarray
    dt: float
    steps: np.ndarray


NO_CURRENT = CurrentRecord(has=False, speed=np.zeros(2), direction=np.zeros(2), dt=1.0,
                           steps=NO_STEPS)


def current_record(current) -> CurrentRecord:
    """The record of ``current`` (None, :class:`CurrentRealisation` or any object with a
    ``record`` of this type)."""
    if current is None:
        return NO_CURRENT
    if not isinstance(getattr(current, "record", None), CurrentRecord):
        raise TypeError(f"current {type(current).__name__} has no kernel record (a "
                        f"CurrentRecord); use a CurrentRealisation")
    return current.record


@inline
def _grid_at(t, c):
    """Speed, direction and their time derivatives of the realisation's grid at ``t``: linear
    between nodes, held (derivatives 0) outside the grid."""
    n = c.speed.shape[0]
    s = t / c.dt
    if s <= 0.0 or s >= n - 1:
        k = 0 if s <= 0.0 else n - 1
        return c.speed[k], c.direction[k], 0.0, 0.0
    k = min(int(s), n - 2)
    f = s - k
    v0, v1 = c.speed[k], c.speed[k + 1]
    b0, b1 = c.direction[k], c.direction[k + 1]
    return v0 + f * (v1 - v0), b0 + f * (b1 - b0), (v1 - v0) / c.dt, (b1 - b0) / c.dt


@jit
def current_samples(times, c, out):
    """:class:`CurrentSample` rows (``SAMPLE``: v_north, v_east, a_north, a_east, speed,
    direction) of the grid of record ``c`` at every time of ``times`` into ``out`` (n, 6); the
    exact derivative of the velocity (at a node, that of the interval starting there)."""
    for i in range(times.shape[0]):
        sp, di, dsp, ddi = _grid_at(times[i], c)
        co, si = math.cos(di), math.sin(di)
        out[i, SAMPLE.v_north] = sp * co
        out[i, SAMPLE.v_east] = sp * si
        out[i, SAMPLE.a_north] = dsp * co - sp * ddi * si
        out[i, SAMPLE.a_east] = dsp * si + sp * ddi * co
        out[i, SAMPLE.speed] = sp
        out[i, SAMPLE.direction_to_rad] = di


@jit
def current_kernel(t, c, out):
    """The current's velocity at ``t`` into ``out`` (``CURRENT``: north, east [m/s])."""
    vn = 0.0
    ve = 0.0
    if c.has:
        sp, di, _, _ = _grid_at(t, c)
        vn = sp * math.cos(di)
        ve = sp * math.sin(di)
    steps = c.steps
    active = False
    for i in range(steps.shape[0]):
        if steps[i, STEP_ROW.start] <= t < steps[i, STEP_ROW.end]:
            active = True
    if active:
        speed = math.hypot(vn, ve)
        direction = math.atan2(ve, vn) if speed > 1e-12 else steps[0, STEP_ROW.direction]
        for i in range(steps.shape[0]):
            if steps[i, STEP_ROW.start] <= t < steps[i, STEP_ROW.end]:
                speed = max(0.0, speed + steps[i, STEP_ROW.delta_speed])
                direction += steps[i, STEP_ROW.delta_direction]
        vn = speed * math.cos(direction)
        ve = speed * math.sin(direction)
    out[CURRENT.north] = vn
    out[CURRENT.east] = ve


def current_velocity(t: float, c: CurrentRecord) -> tuple[float, float]:
    """(north, east) [m/s] of record ``c`` at ``t`` [s] (one kernel call)."""
    out = np.empty(len(CURRENT))
    current_kernel(float(t), c, out)
    return float(out[CURRENT.north]), float(out[CURRENT.east])


def realise_current(
    params: CurrentParams,
    duration_s: float,
    dt_s: float,
    rng: np.random.Generator | None = None,
) -> CurrentRealisation:
    """Precompute one realisation of the current on the grid ``0, dt, ..., >= duration``.

    Parameters
    ----------
    params : CurrentParams
        Current parameters.
    duration_s : float
        Time span to cover [s], ``> 0``; the grid ends at ``ceil(duration/dt) * dt``.
    dt_s : float
        Grid step [s], ``> 0``. The Gauss-Markov process is discretised exactly, so ``dt`` only
        sets the interpolation resolution (a current varying over minutes needs about 1 s).
    rng : numpy.random.Generator, optional
        The run's generator. Required when the realisation is random (Gauss-Markov model with a
        non-zero noise, or ``initial="stationary"``); not touched otherwise.

    Returns
    -------
    CurrentRealisation

    Examples
    --------
    >>> p = CurrentParams(0.2, 60.0, model="gauss-markov", speed_time_constant_s=60.0,
    ...                   speed_noise_std=0.05, speed_max_m_s=0.3)
    >>> c = realise_current(p, 600.0, 1.0, np.random.default_rng(1))
    >>> c.times.size, bool(c.speed.max() <= 0.3)
    (601, True)
    """
    if not isinstance(params, CurrentParams):
        raise TypeError(f"params must be a CurrentParams, got {type(params).__name__}")
    _check_finite("duration_s", duration_s)
    _check_finite("dt_s", dt_s)
    if duration_s <= 0:
        raise ValueError(f"duration_s must be > 0, got {duration_s!r}")
    if dt_s <= 0:
        raise ValueError(f"dt_s must be > 0, got {dt_s!r}")
    n_steps = max(1, math.ceil(duration_s / dt_s - 1e-9))
    times = np.arange(n_steps + 1, dtype=np.float64) * dt_s
    v0 = float(params.speed_m_s)
    b0 = params.direction_to_rad
    speed = np.full(n_steps + 1, v0)
    direction = np.full(n_steps + 1, b0)
    if params.model == "gauss-markov":
        lo, hi = float(params.speed_min_m_s), float(params.speed_max_m_s)
        sigma_v = float(params.speed_noise_std)
        sigma_b = math.radians(params.direction_noise_std_deg)
        stationary = params.initial == "stationary"
        if (sigma_v > 0 or sigma_b > 0) and rng is None:
            raise ValueError("rng must be a numpy.random.Generator for a random current, got None")
        if sigma_v > 0:
            speed = _ou_path(
                v0, sigma_v, params.speed_time_constant_s, dt_s, n_steps, rng, stationary, lo, hi
            )
        if sigma_b > 0:
            direction = _ou_path(
                b0,
                sigma_b,
                params.direction_time_constant_s,
                dt_s,
                n_steps,
                rng,
                stationary,
                -math.inf,
                math.inf,
            )
    return CurrentRealisation(times, speed, direction)


def _ou_path(mean, sigma, tau, dt, n_steps, rng, stationary, lo, hi) -> np.ndarray:
    """Exact discretisation of dX = -(X - mean)/tau dt + sigma sqrt(2/tau) dW, saturated."""
    phi = math.exp(-dt / tau)
    q = sigma * math.sqrt(-math.expm1(-2.0 * dt / tau))
    noise = rng.standard_normal(n_steps + 1)
    x = mean + sigma * float(noise[0]) if stationary else mean
    x = min(max(x, lo), hi)
    out = np.empty(n_steps + 1)
    out[0] = x
    # Sequential because of the saturation; plain floats keep the loop cheap (~0.3 us/step).
    increments = (q * noise[1:]).tolist()
    for k, e in enumerate(increments, start=1):
        x = mean + (x - mean) * phi + e
        x = min(max(x, lo), hi)
        out[k] = x
    return out


def body_current(v_north, v_east, psi):
    """Current velocity in the body frame of a vehicle with heading ``psi``.

    ``u_c = V_c cos(beta_c - psi)``, ``v_c = V_c sin(beta_c - psi)`` (Fossen 2021),
    computed as the rotation ``R(psi)^T [v_north, v_east]``.

    Parameters
    ----------
    v_north, v_east : float or array_like
        NED current velocity [m/s].
    psi : float or array_like
        Heading, clockwise from north [rad].

    Returns
    -------
    (u_c, v_c) : tuple of float or numpy.ndarray
        Surge and sway components of the current [m/s].

    Examples
    --------
    >>> u_c, v_c = body_current(0.0, 1.0, 0.0)   # water flowing east, vehicle heading north
    >>> round(u_c, 12), round(v_c, 12)
    (0.0, 1.0)
    """
    c, s = np.cos(psi), np.sin(psi)
    u_c = c * v_north + s * v_east
    v_c = -s * v_north + c * v_east
    if np.ndim(u_c) == 0:
        return float(u_c), float(v_c)
    return u_c, v_c


def body_current_derivative(v_north, v_east, a_north, a_east, psi, r):
    """Time derivative of the body-frame current ``(du_c/dt, dv_c/dt)`` [m/s^2].

    ``d/dt R(psi)^T v_c^n = R(psi)^T a_c^n + r [v_c, -u_c]``; for a current constant in NED this
    is Fossen's ``nu_c_dot = [r v_c, -r u_c]``.

    Parameters
    ----------
    v_north, v_east : float or array_like
        NED current velocity [m/s].
    a_north, a_east : float or array_like
        NED current acceleration [m/s^2].
    psi : float or array_like
        Heading [rad].
    r : float or array_like
        Yaw rate [rad/s].

    Examples
    --------
    >>> du, dv = body_current_derivative(1.0, 0.0, 0.0, 0.0, 0.0, 0.1)
    >>> round(du, 12), round(dv, 12)
    (0.0, -0.1)
    """
    u_c, v_c = body_current(v_north, v_east, psi)
    au, av = body_current(a_north, a_east, psi)
    return au + r * v_c, av - r * u_c
