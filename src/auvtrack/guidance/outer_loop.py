"""The outer (guidance) loop: from position error to the two channels' references.

Trajectory tracking is split as the paper's block diagram splits the vehicle:

* speed channel: the vehicle's along-track displacement s_v = s_d(t) + e_along, where
  e_along = (p - p_d)·T is the position error along the path tangent T at the desired point, and
  its rate, the ground velocity along T. Its reference is the planned arc length s_d(t).
* heading channel: psi and r. The heading reference is the path tangent plus
  - a cross-track correction psi_ct = -atan(e_cross / lookahead) (line-of-sight),
  - a crab angle asin(-V_c,perp / U_w) that cancels the current across the path, with the
    current estimated from measurements only (ground velocity minus the water-relative velocity
    rotated to NED, low-pass filtered),
  - minus the vehicle's own drift angle beta = atan2(v, u) (filtered), so the velocity through
    the water, not the nose, points along the path in a turn.
  Crab and drift corrections fade in with the planned speed: at rest the rudder has no authority
  and the heading would otherwise swing to face the current.

Guidance modes (``GuidanceParams.mode``):

* ``"tracking"`` (above): the reference is the planned point p_d(t); a time constraint.
* ``"los"``, ``"ilos"``: path following, no time constraint. The reference point is the
  vehicle's own projection onto the path, found by three Newton steps on the arc length from
  the previous sample's (so a crossing or a neighbouring lane is never taken for it); the
  along-track error is zero by construction and the speed channel tracks the profile's speed
  at the vehicle's progress: the start ramp in time from rest, the cruise speed, and the
  braking curve sqrt(2 d (L - s)) to stop at the end of the path. The heading reference is the
  path tangent minus the line-of-sight angle, psi_d = pi_p - atan(y_e / Delta) (LOS; Fossen,
  Handbook of Marine Craft Hydrodynamics and Motion Control, 2nd ed., 2021, sec. 12.4), or
  the integral LOS of Børhaug et al. (2008), psi_d = pi_p - atan((y_e + kappa y_int) / Delta),
  dy_int/dt = Delta y_e / (Delta^2 + (y_e + kappa y_int)^2), which removes the steady
  cross-track offset a side current leaves under LOS (as MSS ``ILOSpsi`` does, forward Euler
  at the controller period). Crab and drift corrections apply as in tracking.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from auvtrack.guidance.trajectory import Trajectory, TrapezoidalSpeedProfile

GUIDANCE_MODES = ("tracking", "los", "ilos")
PROJECTION_STEPS = 3  # Newton steps on the arc length per sample (path following)
MAX_PROJECTION_STEP_M = 2.0


@dataclass(frozen=True)
class GuidanceParams:
    """Outer-loop parameters.

    Attributes
    ----------
    lookahead_m : float
        Line-of-sight lookahead distance for the cross-track correction [m].
    max_crab_deg : float
        Limit of the crab angle [deg].
    fade_start_m_s, fade_speed_m_s : float
        Crab, drift and cross-track corrections fade in linearly between these planned speeds
        [m/s]: below ``fade_start_m_s`` the rudder has too little authority to act on them and
        the heading reference is the path tangent alone.
    current_filter_s, drift_filter_s : float
        Time constants of the current and drift-angle estimators [s].
    current_compensation, drift_compensation : bool
        Switch the crab and drift corrections.
    """

    lookahead_m: float = 2.0
    max_crab_deg: float = 30.0
    fade_start_m_s: float = 0.3
    fade_speed_m_s: float = 1.0
    current_filter_s: float = 3.0
    drift_filter_s: float = 1.0
    current_compensation: bool = True
    drift_compensation: bool = True
    mode: str = "tracking"
    ilos_kappa: float = 0.3

    def __post_init__(self) -> None:
        if self.mode not in GUIDANCE_MODES:
            raise ValueError(f"guidance.mode must be one of {GUIDANCE_MODES}, got {self.mode!r}")
        k = self.ilos_kappa
        if not isinstance(k, (int, float)) or isinstance(k, bool) or not math.isfinite(k) or k <= 0:
            raise ValueError(f"guidance.ilos_kappa must be a finite number > 0, got {k!r}")
        for name in ("lookahead_m", "max_crab_deg", "fade_start_m_s", "fade_speed_m_s",
                 "current_filter_s",
                     "drift_filter_s"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) \
                    or v <= 0:
                raise ValueError(f"guidance.{name} must be a finite number > 0, got {v!r}")
        if self.fade_start_m_s >= self.fade_speed_m_s:
            raise ValueError(f"guidance.fade_start_m_s ({self.fade_start_m_s}) must be below "
                             f"guidance.fade_speed_m_s ({self.fade_speed_m_s})")
        if self.max_crab_deg >= 90:
            raise ValueError(f"guidance.max_crab_deg must be < 90, got {self.max_crab_deg}")


@dataclass
class GuidanceState:
    """Estimator states owned by the controller's state."""

    current_north: float = 0.0
    current_east: float = 0.0
    drift: float = 0.0
    initialised: bool = False
    s_path: float = 0.0  # path following: arc length of the vehicle's projection [m]
    y_int: float = 0.0  # ILOS integral state [m]


@dataclass(frozen=True)
class ChannelReferences:
    """What the guidance hands to the two channels at one sample."""

    s_vehicle: float  # [m]
    s_rate_vehicle: float  # [m/s]
    s_ref: float  # planned arc length [m]
    s_rate_ref: float  # [m/s]
    s_accel_ref: float  # [m/s^2]
    heading_ref: float  # [rad], unwrapped like the path heading
    heading_rate_ff: float  # path yaw rate [rad/s]
    heading_accel_ff: float  # [rad/s^2]
    e_along: float  # [m]
    e_cross: float  # [m]
    water_speed_ref: float  # planned speed through the water along the path [m/s]
    current_north: float  # estimated current [m/s]
    current_east: float


def guidance_references(t: float, y, traj: Trajectory, params: GuidanceParams,
                        state: GuidanceState, dt: float) -> ChannelReferences:
    """Compute the channel references from measurement ``y`` (``MEASUREMENT_LABELS`` order).

    Updates the estimator ``state`` in place (it belongs to the controller's state).
    """
    xn, ye = y[0], y[1]
    vgn, vge = y[6], y[7]
    if params.mode != "tracking":
        return _path_following(t, y, traj, params, state, dt)
    d = traj.at(t)
    ch, sh = math.cos(d.heading), math.sin(d.heading)
    dn, de = xn - d.north, ye - d.east
    e_along = dn * ch + de * sh
    e_cross = -dn * sh + de * ch
    # current = ground velocity - water-relative velocity in NED
    _estimate(y, params, state, dt)
    c_par = state.current_north * ch + state.current_east * sh
    c_perp = -state.current_north * sh + state.current_east * ch
    water_speed = d.speed - c_par
    fade = min(1.0, max(0.0, (d.speed - params.fade_start_m_s)
                        / (params.fade_speed_m_s - params.fade_start_m_s)))
    heading = d.heading - fade * math.atan(e_cross / params.lookahead_m)
    if params.current_compensation:
        smax = math.sin(math.radians(params.max_crab_deg))
        ratio = -c_perp / max(water_speed, params.fade_speed_m_s)
        heading += fade * math.asin(min(max(ratio, -smax), smax))
    if params.drift_compensation:
        heading -= fade * state.drift
    s_rate = vgn * ch + vge * sh
    return ChannelReferences(
        s_vehicle=d.s + e_along, s_rate_vehicle=s_rate, s_ref=d.s, s_rate_ref=d.speed,
        s_accel_ref=d.accel, heading_ref=heading, heading_rate_ff=d.yaw_rate,
        heading_accel_ff=d.yaw_accel, e_along=e_along, e_cross=e_cross,
        water_speed_ref=water_speed, current_north=state.current_north,
        current_east=state.current_east)


def _estimate(y, params: GuidanceParams, state: GuidanceState, dt: float) -> None:
    """The current and drift-angle estimators (low-pass filters), in place on ``state``."""
    psi, u, v = y[2], y[3], y[4]
    vgn, vge = y[6], y[7]
    cpsi, spsi = math.cos(psi), math.sin(psi)
    cn = vgn - (cpsi * u - spsi * v)
    ce = vge - (spsi * u + cpsi * v)
    beta = math.atan2(v, u) if u > 0.2 else 0.0
    if not state.initialised:
        state.current_north, state.current_east, state.drift = cn, ce, beta
        state.initialised = True
    else:
        a = min(1.0, dt / params.current_filter_s)
        state.current_north += a * (cn - state.current_north)
        state.current_east += a * (ce - state.current_east)
        b = min(1.0, dt / params.drift_filter_s)
        state.drift += b * (beta - state.drift)


def path_speed(t: float, s: float, profile: TrapezoidalSpeedProfile) -> tuple[float, float]:
    """Path following's speed reference [m/s] and its rate [m/s^2] at time ``t`` and arc
    length ``s``: the profile's start ramp in time, its cruise speed, and the braking curve
    sqrt(2 d (L - s)) that stops at the end of the path.

    Examples
    --------
    >>> p = TrapezoidalSpeedProfile(length=100.0, cruise_speed=1.4, accel=0.2)
    >>> path_speed(2.0, 0.4, p), path_speed(50.0, 40.0, p), path_speed(90.0, 100.0, p)
    ((0.4, 0.2), (1.4, 0.0), (0.0, 0.0))
    """
    a, d, vp = profile.accel, profile._dec, profile.peak_speed
    if t <= 0.0:
        u_t, a_t = 0.0, 0.0
    elif t < profile.accel_time:
        u_t, a_t = a * t, a
    else:
        u_t, a_t = vp, 0.0
    rem = profile.length - s
    if rem <= 0.0:
        return 0.0, 0.0
    u_e = math.sqrt(2.0 * d * rem)
    if u_e < u_t:
        return u_e, -d
    return u_t, a_t


def project_on_path(xn: float, ye: float, path, s: float, total: float) -> float:
    """Arc length of the vehicle's projection onto ``path``: ``PROJECTION_STEPS`` Newton steps
    on the along-track offset from ``s`` (each at most ``MAX_PROJECTION_STEP_M``), kept in
    [0, ``total``].

    Examples
    --------
    >>> from auvtrack.guidance.trajectory import CirclePath  # exact: 5 pi / 4
    >>> round(project_on_path(5.0, 5.0, CirclePath(5.0, (0.0, 0.0), 0.0), 3.5, 100.0), 6)
    3.926991
    """
    for _ in range(PROJECTION_STEPS):
        pn, pe, ph = path.point(s)
        k = path.curvature(s)
        ch, sh = math.cos(ph), math.sin(ph)
        dn, de = xn - pn, ye - pe
        along = dn * ch + de * sh
        cross = -dn * sh + de * ch
        step = along / max(1.0 - k * cross, 0.5)
        step = min(max(step, -MAX_PROJECTION_STEP_M), MAX_PROJECTION_STEP_M)
        s = min(max(s + step, 0.0), total)
    return s


def _path_following(t: float, y, traj: Trajectory, params: GuidanceParams,
                    state: GuidanceState, dt: float) -> ChannelReferences:
    """LOS / ILOS guidance (see the module docstring); updates ``state`` in place."""
    xn, ye = y[0], y[1]
    vgn, vge = y[6], y[7]
    path, profile = traj.path, traj.profile
    s = project_on_path(xn, ye, path, state.s_path, profile.length)
    state.s_path = s
    pn, pe, ph = path.point(s)
    k = path.curvature(s)
    ch, sh = math.cos(ph), math.sin(ph)
    dn, de = xn - pn, ye - pe
    e_cross = -dn * sh + de * ch
    speed, accel = path_speed(t, s, profile)
    _estimate(y, params, state, dt)
    c_par = state.current_north * ch + state.current_east * sh
    c_perp = -state.current_north * sh + state.current_east * ch
    water_speed = speed - c_par
    fade = min(1.0, max(0.0, (speed - params.fade_start_m_s)
                        / (params.fade_speed_m_s - params.fade_start_m_s)))
    look = params.lookahead_m
    kappa = params.ilos_kappa if params.mode == "ilos" else 0.0
    y_int = state.y_int
    heading = ph - fade * math.atan((e_cross + kappa * y_int) / look)
    if params.current_compensation:
        smax = math.sin(math.radians(params.max_crab_deg))
        ratio = -c_perp / max(water_speed, params.fade_speed_m_s)
        heading += fade * math.asin(min(max(ratio, -smax), smax))
    if params.drift_compensation:
        heading -= fade * state.drift
    if kappa > 0.0:
        q = e_cross + kappa * y_int
        state.y_int = y_int + dt * look * e_cross / (look * look + q * q)
    return ChannelReferences(
        s_vehicle=s, s_rate_vehicle=vgn * ch + vge * sh, s_ref=s, s_rate_ref=speed,
        s_accel_ref=accel, heading_ref=heading, heading_rate_ff=k * speed,
        heading_accel_ff=k * accel, e_along=0.0, e_cross=e_cross,
        water_speed_ref=water_speed, current_north=state.current_north,
        current_east=state.current_east)
