"""Steady turns and the steering envelope of the REMUS 100, from the steady-state equations.

A steady turn is an equilibrium of the surge-sway-yaw equations on the water-relative velocity
(``auvtrack.vehicles.remus100``): u' = v' = r' = 0 with the rudder held and the propeller thrust
balancing the surge force,

    0 = X(u, v, r) + T,     0 = Y(u, v, r, delta),     0 = N(u, v, r, delta),

with X, Y, N the rigid-body Coriolis plus hydrodynamic forces of
:func:`auvtrack.vehicles.remus100.hydrodynamic_forces` (Prestero 2001, eq. 3.x; the Munk moment is
inside N_uv).  In still water the vehicle then runs on a circle of radius R = U/|r| at the speed
U = sqrt(u^2 + v^2) along the path, with drift (sideslip) angle beta = atan2(v, u).

How the roots are found
-----------------------
Y and N are linear in the rudder angle, so for a given speed U and yaw rate r the rudder can be
eliminated with N = 0, leaving one scalar equation in the drift angle.  Its roots are bracketed on
a grid and refined with :func:`scipy.optimize.brentq`, then the full system is polished with
:func:`scipy.optimize.root` and the residual checked.  For a given *rudder* the yaw rate is
scanned as well.  The bare hull is unstable in yaw (Munk moment), so the steady-turn curve r(delta)
is S-shaped: small rudder angles have up to three equilibria, and wide circles (here R > ~13 m at
1.4 m/s) need a little *counter* rudder and are unstable equilibria that only a closed loop holds.
For a given rudder we take the root that turns in the commanded direction (sign of the rudder's
yaw moment) with the largest yaw rate: the stable, physical branch.  ``open_loop_stable`` reports
the eigenvalues of the linearised surge-sway-yaw dynamics at the equilibrium.

Sign conventions: NED, r > 0 turns to starboard (clockwise seen from above).  With Prestero's
N_uudr < 0 a *positive* rudder angle turns to port, so a starboard circle needs negative rudder.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq, root

from auvtrack.vehicles.remus100 import (
    INPUT,
    N_INPUT,
    N_STATE,
    STATE,
    Remus100Params,
    dynamics,
    hydrodynamic_forces,
)

SPEC_MIN_SPEED_M_S = 0.25  # REMUS 100 vehicle spec, lower end of the speed range [m/s]

_BETA_MAX = math.radians(45.0)  # drift angles searched [rad]
_N_BETA = 361
_MIN_RADIUS_M = 0.2  # smallest radius searched, far inside any fin's reach [m]
_MAX_RADIUS_M = 1.0e4  # a straight line for all practical purposes [m]
_RESIDUAL_TOL = 1e-7  # [N], [N m]


class NoSteadyTurnError(ValueError):
    """The steady-state equations have no solution for the requested turn."""


@dataclass(frozen=True)
class SteadyTurn:
    """One steady turn (an equilibrium of the surge-sway-yaw equations), SI units.

    Attributes
    ----------
    speed_m_s : float
        Speed along the path U = sqrt(u^2 + v^2) [m/s] (water-relative).
    surge_speed_m_s, sway_speed_m_s : float
        Body velocities u, v [m/s].
    yaw_rate_rad_s : float
        r [rad/s]; > 0 turns to starboard.
    rudder_rad : float
        Steady rudder angle delta [rad].
    drift_angle_rad : float
        beta = atan2(v, u) [rad].
    radius_m : float
        U / |r| [m].
    thrust_n, shaft_speed_rad_s, shaft_speed_rpm : float
        Propeller thrust that balances the surge force [N] and the shaft speed giving it.
    open_loop_stable : bool
        Whether the equilibrium is stable with rudder and shaft speed held (all eigenvalues of the
        linearised u, v, r dynamics in the open left half-plane).
    max_real_eigenvalue : float
        Largest real part of those eigenvalues [1/s].
    residual : float
        Largest absolute residual of the three steady equations at the solution [N or N m].
    """

    speed_m_s: float
    surge_speed_m_s: float
    sway_speed_m_s: float
    yaw_rate_rad_s: float
    rudder_rad: float
    drift_angle_rad: float
    radius_m: float
    thrust_n: float
    shaft_speed_rad_s: float
    shaft_speed_rpm: float
    open_loop_stable: bool
    max_real_eigenvalue: float
    residual: float

    @property
    def rudder_deg(self) -> float:
        return math.degrees(self.rudder_rad)

    @property
    def yaw_rate_deg_s(self) -> float:
        return math.degrees(self.yaw_rate_rad_s)

    @property
    def drift_angle_deg(self) -> float:
        return math.degrees(self.drift_angle_rad)

    @property
    def turn_direction(self) -> str:
        return "starboard" if self.yaw_rate_rad_s > 0 else "port"

    def to_dict(self) -> dict:
        d = asdict(self)
        d.update(rudder_deg=self.rudder_deg, yaw_rate_deg_s=self.yaw_rate_deg_s,
                 drift_angle_deg=self.drift_angle_deg, turn_direction=self.turn_direction)
        return d


# ----- validation ------------------------------------------------------------------------------
def _finite(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return value


def _check_params(params) -> None:
    if not isinstance(params, Remus100Params):
        raise TypeError(f"params must be a Remus100Params, got {type(params).__name__}")


# ----- the steady equations --------------------------------------------------------------------
def _forces(u, v, r, delta, p: Remus100Params):
    """(X without thrust, Y, N) of the plant's force model; works elementwise on arrays."""
    return hydrodynamic_forces(u, v, r, delta, p)


def _rudder_eliminated(beta, r, speed, p: Remus100Params):
    """Sway residual Y after eliminating the rudder with N = 0, and that rudder angle.

    Y and N are affine in delta: F = F0 + F1 delta, so N = 0 gives delta = -N0/N1.
    """
    u = speed * np.cos(beta)
    v = speed * np.sin(beta)
    _, y0, n0 = _forces(u, v, r, 0.0, p)
    _, y1, n1 = _forces(u, v, r, 1.0, p)
    n1 = n1 - n0
    y1 = y1 - y0
    with np.errstate(divide="ignore", invalid="ignore"):  # no rudder authority: inf/nan, rejected
        delta = -n0 / n1
        return y0 + y1 * delta, delta


def _drift_roots(r: float, speed: float, p: Remus100Params) -> list[float]:
    """All drift angles in +/-45 deg at which a turn with (U, r) balances Y and N."""
    betas = np.linspace(-_BETA_MAX, _BETA_MAX, _N_BETA)
    res, _ = _rudder_eliminated(betas, r, speed, p)
    roots = []
    for i in np.flatnonzero(np.sign(res[:-1]) * np.sign(res[1:]) <= 0):
        if res[i] == 0.0:
            roots.append(float(betas[i]))
            continue
        if res[i + 1] == 0.0:
            continue  # counted as the left end of the next interval
        roots.append(brentq(lambda b: float(_rudder_eliminated(b, r, speed, p)[0]),
                            betas[i], betas[i + 1], xtol=1e-14, rtol=1e-14))
    return roots


def _rudder_on_grid(r_grid: np.ndarray, speed: float, p: Remus100Params
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Approximate required rudder and drift angle for each yaw rate of a grid (for bracketing).

    Vectorised over a (drift angle x yaw rate) grid; the drift root nearest zero is located by
    linear interpolation between grid points. NaN where no drift angle balances the turn.
    """
    betas = np.linspace(-_BETA_MAX, _BETA_MAX, _N_BETA)[:, None]
    res, _ = _rudder_eliminated(betas, r_grid[None, :], speed, p)
    change = np.sign(res[:-1]) * np.sign(res[1:]) <= 0
    w = np.where(change, res[:-1] / np.where(res[:-1] == res[1:], 1.0, res[:-1] - res[1:]), 0.0)
    b_cross = betas[:-1] + w * (betas[1:] - betas[:-1])
    b_cross = np.where(change, b_cross, np.inf)
    pick = np.argmin(np.abs(b_cross), axis=0)
    beta_at = b_cross[pick, np.arange(r_grid.size)]
    beta_at = np.where(np.isfinite(beta_at), beta_at, np.nan)
    _, delta = _rudder_eliminated(np.nan_to_num(beta_at), r_grid, speed, p)
    return np.where(np.isfinite(beta_at), delta, np.nan), beta_at


def _linearised_eigenvalues(u, v, r, delta, shaft, p: Remus100Params) -> np.ndarray:
    """Eigenvalues of d(u', v', r')/d(u, v, r) with rudder and shaft speed held."""
    x = np.zeros(N_STATE)
    x[STATE.u], x[STATE.v], x[STATE.r] = u, v, r
    x[STATE.shaft_speed], x[STATE.rudder_angle] = shaft, delta
    cmd = np.empty(N_INPUT)
    cmd[INPUT.shaft_speed_cmd], cmd[INPUT.rudder_angle_cmd] = shaft, delta
    nu = [STATE.u, STATE.v, STATE.r]
    jac = np.empty((len(nu), len(nu)))
    for j, idx in enumerate(nu):
        h = 1e-6 * max(1.0, abs(x[idx]))
        xp, xm = x.copy(), x.copy()
        xp[idx] += h
        xm[idx] -= h
        jac[:, j] = (dynamics(0.0, xp, cmd, p)[nu] - dynamics(0.0, xm, cmd, p)[nu]) / (2 * h)
    return np.linalg.eigvals(jac)


def _make_turn(u: float, v: float, r: float, delta: float, p: Remus100Params) -> SteadyTurn:
    fx, fy, fn = _forces(u, v, r, delta, p)
    thrust_n = -fx
    shaft = math.copysign(math.sqrt(abs(thrust_n) / p.thrust_coefficient), thrust_n)
    residual = max(abs(fy), abs(fn))  # X balances by construction of the thrust
    if residual > _RESIDUAL_TOL:
        raise NoSteadyTurnError(f"steady-turn solution did not verify (residual {residual:.3g})")
    eig = _linearised_eigenvalues(u, v, r, delta, shaft, p)
    speed = math.hypot(u, v)
    return SteadyTurn(
        speed_m_s=speed, surge_speed_m_s=u, sway_speed_m_s=v, yaw_rate_rad_s=r, rudder_rad=delta,
        drift_angle_rad=math.atan2(v, u), radius_m=speed / abs(r) if r != 0 else math.inf,
        thrust_n=thrust_n, shaft_speed_rad_s=shaft, shaft_speed_rpm=shaft * 60.0 / (2 * math.pi),
        open_loop_stable=bool(np.all(eig.real < 0)), max_real_eigenvalue=float(eig.real.max()),
        residual=residual)


def _polish(beta0: float, second0: float, speed: float, p: Remus100Params, *, unknown: str,
            fixed: float) -> tuple[float, float]:
    """Refine (beta, delta) at fixed r, or (beta, r) at fixed delta, with scipy.optimize.root."""

    def fun(z):
        beta, other = z
        u, v = speed * math.cos(beta), speed * math.sin(beta)
        r, delta = (fixed, other) if unknown == "delta" else (other, fixed)
        _, fy, fn = _forces(u, v, r, delta, p)
        return [fy, fn]

    sol = root(fun, [beta0, second0], method="hybr", options={"xtol": 1e-14})
    z = sol.x if sol.success and np.all(np.isfinite(sol.x)) else np.array([beta0, second0])
    # keep whichever of the bracketed and the polished solutions has the smaller residual
    if np.max(np.abs(fun(z))) > np.max(np.abs(fun([beta0, second0]))):
        z = np.array([beta0, second0])
    return float(z[0]), float(z[1])


def _turn_at_radius(p: Remus100Params, speed: float, radius: float) -> SteadyTurn:
    r = speed / radius  # signed: radius > 0 is a starboard turn
    roots = _drift_roots(r, speed, p)
    if not roots:
        raise NoSteadyTurnError(f"no steady turn of radius {abs(radius):g} m at {speed:g} m/s "
                                f"(no drift angle within +/-{math.degrees(_BETA_MAX):g} deg)")
    beta0 = min(roots, key=abs)  # the gentlest drift: the physical branch
    delta0 = float(_rudder_eliminated(beta0, r, speed, p)[1])
    beta, delta = _polish(beta0, delta0, speed, p, unknown="delta", fixed=r)
    return _make_turn(speed * math.cos(beta), speed * math.sin(beta), r, delta, p)


def _turn_at_rudder(p: Remus100Params, speed: float, delta: float) -> SteadyTurn:
    # Direction of the rudder's yaw moment N_uudr * delta: the commanded turn.
    _, _, n0 = _forces(speed, 0.0, 0.0, 0.0, p)
    _, _, n1 = _forces(speed, 0.0, 0.0, delta, p)
    sign = math.copysign(1.0, n1 - n0)
    r_grid = sign * np.geomspace(speed / _MAX_RADIUS_M, speed / _MIN_RADIUS_M, 400)
    g, beta_at = _rudder_on_grid(r_grid, speed, p)
    g = g - delta
    ok = np.isfinite(g[:-1]) & np.isfinite(g[1:]) & (np.sign(g[:-1]) * np.sign(g[1:]) <= 0)
    candidates = np.flatnonzero(ok)
    if candidates.size == 0:
        raise NoSteadyTurnError(f"no steady turn with rudder {math.degrees(delta):g} deg at "
                                f"{speed:g} m/s")
    i = int(candidates[-1])  # the largest yaw rate in the commanded direction

    def g_of(rr: float) -> float:
        roots = _drift_roots(rr, speed, p)
        if not roots:
            return math.nan
        return float(_rudder_eliminated(min(roots, key=abs), rr, speed, p)[1]) - delta

    try:
        r0 = brentq(g_of, float(r_grid[i]), float(r_grid[i + 1]), xtol=1e-14, rtol=1e-13)
    except ValueError:  # NaN inside the bracket: fall back to linear interpolation
        w = g[i] / (g[i] - g[i + 1])
        r0 = float(r_grid[i] + w * (r_grid[i + 1] - r_grid[i]))
    roots = _drift_roots(r0, speed, p)
    beta0 = min(roots, key=abs) if roots else float(beta_at[i])
    beta, r = _polish(beta0, r0, speed, p, unknown="r", fixed=delta)
    return _make_turn(speed * math.cos(beta), speed * math.sin(beta), r, delta, p)


def steady_turn(params: Remus100Params, speed_m_s: float, radius_m: float | None = None,
                rudder_rad: float | None = None) -> SteadyTurn:
    """Solve the steady-turn equations for a given path speed and either radius or rudder.

    Parameters
    ----------
    params : Remus100Params
    speed_m_s : float
        Speed along the path U [m/s], > 0 (the thrust is whatever holds it).
    radius_m : float, optional
        Turning radius [m]; > 0 turns to starboard (r > 0), < 0 to port.
    rudder_rad : float, optional
        Rudder angle [rad], non-zero; the turn is in the direction of the rudder's yaw moment
        (port for delta > 0 with Prestero's N_uudr < 0).  Give exactly one of the two.

    Returns
    -------
    SteadyTurn

    Raises
    ------
    NoSteadyTurnError
        If the equations have no solution (a ``ValueError``).

    Examples
    --------
    >>> t = steady_turn(Remus100Params(), 1.4, radius_m=8.0)
    >>> round(t.rudder_deg, 1), round(t.yaw_rate_deg_s, 2)
    (-5.7, 10.03)
    """
    _check_params(params)
    speed = _finite("speed_m_s", speed_m_s)
    if speed <= 0:
        raise ValueError(f"speed_m_s must be > 0, got {speed_m_s!r}")
    if (radius_m is None) == (rudder_rad is None):
        raise ValueError("give exactly one of radius_m and rudder_rad")
    if radius_m is not None:
        radius = _finite("radius_m", radius_m)
        if radius == 0:
            raise ValueError("radius_m must be non-zero (sign gives the direction)")
        return _turn_at_radius(params, speed, radius)
    delta = _finite("rudder_rad", rudder_rad)
    if delta == 0:
        raise ValueError("rudder_rad must be non-zero (zero rudder is straight running)")
    return _turn_at_rudder(params, speed, delta)


def steady_turn_at_shaft_speed(params: Remus100Params, shaft_speed_rad_s: float,
                               rudder_rad: float) -> SteadyTurn:
    """The steady turn with both shaft speed and rudder held (the turning circle's end state).

    The path speed U is the one at which the thrust k_T n|n| balances the surge force of the
    steady turn :func:`steady_turn` ``(params, U, rudder_rad=...)``; found with brentq.

    Examples
    --------
    >>> p = Remus100Params()
    >>> n = straight_shaft_speed(p, 1.4)
    >>> t = steady_turn_at_shaft_speed(p, n, math.radians(10))
    >>> t.speed_m_s < 1.4, t.turn_direction
    (True, 'port')
    """
    _check_params(params)
    n = _finite("shaft_speed_rad_s", shaft_speed_rad_s)
    if n <= 0:
        raise ValueError(f"shaft_speed_rad_s must be > 0, got {shaft_speed_rad_s!r}")
    delta = _finite("rudder_rad", rudder_rad)
    target = params.thrust_coefficient * n * n

    def excess(speed: float) -> float:
        return steady_turn(params, speed, rudder_rad=delta).thrust_n - target

    hi = math.sqrt(target / -params.x_uu)  # the straight-line speed for this thrust
    lo = 0.05 * hi
    try:
        for _ in range(30):  # the thrust a turn needs grows like U^2: this ends quickly
            if excess(hi) >= 0:
                break
            hi *= 1.5
        u_ss = brentq(excess, lo, hi, xtol=1e-13, rtol=1e-13)
    except ValueError as exc:
        raise NoSteadyTurnError(f"no steady turn at shaft speed {n:g} rad/s and rudder "
                                f"{math.degrees(delta):g} deg: {exc}") from None
    return steady_turn(params, u_ss, rudder_rad=delta)


def straight_shaft_speed(params: Remus100Params, speed_m_s: float) -> float:
    """Shaft speed [rad/s] for straight running at ``speed_m_s``: k_T n^2 = -X_u|u| U^2."""
    _check_params(params)
    speed = _finite("speed_m_s", speed_m_s)
    if speed < 0:
        raise ValueError(f"speed_m_s must be >= 0, got {speed_m_s!r}")
    return math.sqrt(-params.x_uu * speed * speed / params.thrust_coefficient)


# ----- the envelope ----------------------------------------------------------------------------
@dataclass(frozen=True)
class EnvelopeResult:
    """Whether a circle of a given radius and speed is inside the vehicle's steady-turn envelope.

    ``required_*`` are None when the steady equations have no solution.  ``reasons`` lists every
    limit the circle breaks (empty when ``feasible``).  ``min_feasible_radius_m`` is the smallest
    radius at this speed whose steady turn keeps rudder and shaft within their limits (None if no
    radius does); the speed specification does not enter it.
    """

    vehicle: str
    radius_m: float
    speed_m_s: float
    turn_direction: str
    yaw_rate_deg_s: float
    required_rudder_deg: float | None
    required_thrust_n: float | None
    required_shaft_speed_rpm: float | None
    drift_angle_deg: float | None
    open_loop_stable: bool | None
    rudder_limit_deg: float
    max_thrust_n: float
    max_shaft_speed_rpm: float
    min_feasible_radius_m: float | None
    feasible: bool
    reasons: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)


def _limit_reasons(p: Remus100Params, turn: SteadyTurn) -> list[str]:
    reasons = []
    if abs(turn.rudder_deg) > p.rudder_limit_deg:
        reasons.append(f"rudder {turn.rudder_deg:.2f} deg is beyond the limit "
                       f"+/-{p.rudder_limit_deg:g} deg")
    if turn.shaft_speed_rad_s > p.max_shaft_speed or turn.thrust_n < 0:
        n_max_rpm = p.max_shaft_speed * 60 / (2 * math.pi)
        reasons.append(f"thrust {turn.thrust_n:.2f} N (shaft {turn.shaft_speed_rpm:.0f} rpm) is "
                       f"beyond the maximum {p.thrust_coefficient * p.max_shaft_speed**2:.2f} N "
                       f"({n_max_rpm:.0f} rpm)")
    return reasons


def _within_limits(p: Remus100Params, speed: float, radius: float) -> bool:
    try:
        turn = _turn_at_radius(p, speed, radius)
    except NoSteadyTurnError:
        return False
    return not _limit_reasons(p, turn)


@lru_cache(maxsize=256)  # a pure function of a frozen vehicle: every run of a campaign asks it
def min_feasible_radius(params: Remus100Params, speed_m_s: float, *, starboard: bool = True,
                        rtol: float = 1e-6) -> float | None:
    """Smallest radius [m] at ``speed_m_s`` whose steady turn keeps rudder and thrust in limits.

    Bisection (geometric) over the radius on the steady equations, between 0.2 m and 10 km;
    returns None if even the 10 km circle is beyond the limits (e.g. too fast for the propeller).

    Examples
    --------
    >>> round(min_feasible_radius(Remus100Params(), 1.4), 2)
    6.04
    """
    _check_params(params)
    speed = _finite("speed_m_s", speed_m_s)
    if speed <= 0:
        raise ValueError(f"speed_m_s must be > 0, got {speed_m_s!r}")
    sgn = 1.0 if starboard else -1.0
    lo, hi = _MIN_RADIUS_M, _MAX_RADIUS_M
    if not _within_limits(params, speed, sgn * hi):
        return None
    if _within_limits(params, speed, sgn * lo):
        return lo
    while hi / lo > 1.0 + rtol:
        mid = math.sqrt(lo * hi)
        if _within_limits(params, speed, sgn * mid):
            hi = mid
        else:
            lo = mid
    return hi


def envelope(params: Remus100Params, radius_m: float, speed_m_s: float) -> EnvelopeResult:
    """The steady rudder and thrust a circle needs, and whether the vehicle's limits allow it.

    Parameters
    ----------
    params : Remus100Params
        The vehicle, including its fin-lift scale and rudder limit.
    radius_m : float
        Circle radius [m]; > 0 a starboard (clockwise) circle, < 0 a port one.
    speed_m_s : float
        Speed along the circle [m/s], > 0.

    Returns
    -------
    EnvelopeResult
        ``feasible`` is False, with ``reasons``, when the rudder or the shaft would have to go
        beyond its limit, the speed is outside the 0.25-2.6 m/s specification, or the steady
        equations have no solution.  Everything comes from the steady-state equations; nothing
        is simulated.

    Examples
    --------
    >>> e = envelope(Remus100Params(), 4.8, 1.4)
    >>> e.feasible, round(e.required_rudder_deg)
    (False, -25)
    >>> envelope(Remus100Params.paper_fins(), 4.8, 1.4).feasible
    True
    """
    _check_params(params)
    radius = _finite("radius_m", radius_m)
    speed = _finite("speed_m_s", speed_m_s)
    if radius == 0:
        raise ValueError("radius_m must be non-zero")
    if speed <= 0:
        raise ValueError(f"speed_m_s must be > 0, got {speed_m_s!r}")
    reasons: list[str] = []
    if not SPEC_MIN_SPEED_M_S <= speed <= params.top_speed_m_s:
        reasons.append(f"speed {speed:g} m/s is outside the vehicle's specification "
                       f"{SPEC_MIN_SPEED_M_S:g}-{params.top_speed_m_s:g} m/s")
    try:
        turn: SteadyTurn | None = _turn_at_radius(params, speed, radius)
    except NoSteadyTurnError as exc:
        turn = None
        reasons.append(f"no steady solution: {exc}")
    if turn is not None:
        reasons.extend(_limit_reasons(params, turn))
    r_min = min_feasible_radius(params, speed, starboard=radius > 0)
    return EnvelopeResult(
        vehicle=params.name, radius_m=radius, speed_m_s=speed,
        turn_direction="starboard" if radius > 0 else "port",
        yaw_rate_deg_s=math.degrees(speed / radius),
        required_rudder_deg=None if turn is None else turn.rudder_deg,
        required_thrust_n=None if turn is None else turn.thrust_n,
        required_shaft_speed_rpm=None if turn is None else turn.shaft_speed_rpm,
        drift_angle_deg=None if turn is None else turn.drift_angle_deg,
        open_loop_stable=None if turn is None else turn.open_loop_stable,
        rudder_limit_deg=params.rudder_limit_deg,
        max_thrust_n=params.thrust_coefficient * params.max_shaft_speed**2,
        max_shaft_speed_rpm=params.max_shaft_speed * 60 / (2 * math.pi),
        min_feasible_radius_m=r_min, feasible=not reasons, reasons=reasons)
