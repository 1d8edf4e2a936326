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
from dataclasses import dataclass, fields
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from auvtrack._jit import jit
from auvtrack._layout import layout
from auvtrack.guidance.paths import POINT
from auvtrack.guidance.trajectory import (
    TRAJ,
    Trajectory,
    TrapezoidalSpeedProfile,
    path_kernel,
    trajectory_kernel,
)
from auvtrack.vehicles.measurements import MEAS


class GuidanceMode(IntEnum):
    """The guidance mode as the kernels read it (``GuidanceRecord.mode``); its name, in lower
    case, is ``GuidanceParams.mode``.

    Examples
    --------
    >>> GuidanceMode["ILOS"].value, GUIDANCE_MODES
    (2, ('tracking', 'los', 'ilos'))
    """

    TRACKING = 0
    LOS = 1
    ILOS = 2


GUIDANCE_MODES = tuple(m.name.lower() for m in GuidanceMode)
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
    """Estimator states owned by the controller's state (a plug-in keeps one in its own state:
    :meth:`auvtrack.simulation.user_controller.ControllerParts.new_guidance_state`).

    Attributes
    ----------
    current_north, current_east : float
        The filtered current estimate [m/s].
    drift : float
        The filtered drift angle atan2(v, u) [rad].
    initialised : bool
        False until the first sample has set the filters.
    s_path : float
        Path following: the arc length of the vehicle's last projection onto the path [m]
        (the next one is searched from it).
    y_int : float
        ILOS: the integral state [m].
    """

    current_north: float = 0.0
    current_east: float = 0.0
    drift: float = 0.0
    initialised: bool = False
    s_path: float = 0.0  # path following: arc length of the vehicle's projection [m]
    y_int: float = 0.0  # ILOS integral state [m]

    def to_array(self) -> np.ndarray:
        """The state as the kernels hold it (float64, the ``GS`` layout; ``initialised`` as
        0.0 or 1.0).

        Examples
        --------
        >>> GuidanceState(current_east=0.1, initialised=True).to_array()[[GS.current_east,
        ...                                                                 GS.initialised]]
        array([0.1, 1. ])
        """
        return np.array([float(getattr(self, f)) for f in GS._fields])

    def set_from(self, gs: np.ndarray) -> None:
        """Take the values of a kernel state array (in place)."""
        for f, q in GS._asdict().items():
            setattr(self, f, float(gs[q]))
        self.initialised = bool(gs[GS.initialised] != 0.0)


# the estimator state as the kernels hold it, a float64 array (GuidanceState's fields in order)
GS = layout("GuidanceEstimator", tuple(f.name for f in fields(GuidanceState)))
GS_CN, GS_CE, GS_DRIFT, GS_INIT, GS_SPATH, GS_YINT = GS  # the older names of its slots


@dataclass(frozen=True)
class ChannelReferences:
    """What the guidance hands to the two channels at one sample (the kernels write it as an
    array in the ``REF`` layout, these fields in order; a plug-in controller gets it from
    :meth:`auvtrack.simulation.user_controller.ControllerParts.references`).

    The speed channel flies the arc length s along the path, the heading channel the heading.
    When tracking (guidance ``"tracking"``) the reference is the timed point p_d(t) of the plan;
    in path following (``"los"``, ``"ilos"``) it is the vehicle's own projection onto the path,
    so that ``s_vehicle == s_ref`` and ``e_along == 0`` there by construction.

    Attributes
    ----------
    s_vehicle : float
        The vehicle's arc length along the path [m]: s_d(t) + ``e_along`` when tracking, the
        projection's arc length in path following.
    s_rate_vehicle : float
        Its rate [m/s]: the measured ground velocity along the path tangent.
    s_ref : float
        The reference arc length [m]: the plan's s_d(t) when tracking, the projection's in path
        following.
    s_rate_ref : float
        The reference speed along the path [m/s] (over ground): the plan's speed at t when
        tracking; in path following the speed profile at the vehicle's progress (the start
        ramp in time, the cruise speed, then the braking curve sqrt(2 d (L - s)) that stops at
        the path's end).
    s_accel_ref : float
        Its rate [m/s^2].
    heading_ref : float
        The heading reference [rad], unwrapped like the path heading: the path tangent, minus
        the line-of-sight angle atan((e_cross [+ kappa y_int]) / lookahead), plus the crab
        angle against the estimated current, minus the filtered drift angle (each faded in
        with the planned speed).
    heading_rate_ff : float
        The path's yaw rate at the reference [rad/s]: curvature [1/m] times the reference
        speed (the heading channel's feedforward).
    heading_accel_ff : float
        Its rate [rad/s^2].
    e_along : float
        Along-track error [m], > 0 ahead of the reference point (0 in path following).
    e_cross : float
        Cross-track error [m], the signed distance from the path, > 0 to starboard of its
        tangent (from the measured position).
    water_speed_ref : float
        The reference speed through the water along the path [m/s]: ``s_rate_ref`` less the
        estimated current along the tangent.
    current_north, current_east : float
        The estimated current [m/s] (ground velocity minus the water-relative velocity rotated
        to north-east, low-pass filtered over ``GuidanceParams.current_filter_s``).
    """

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


# the channel references as the kernels write them, a float64 array (ChannelReferences' fields)
REF = layout("ChannelReferenceVector", tuple(f.name for f in fields(ChannelReferences)))


class GuidanceRecord(NamedTuple):
    """The guidance as the kernels read it (:func:`guidance_record`): the parameters with the
    filters' gains for the controller period and the mode (a :class:`GuidanceMode` code)."""

    lookahead: float
    smax: float
    fade_start: float
    fade_speed: float
    a_current: float
    a_drift: float
    current_compensation: bool
    drift_compensation: bool
    mode: int
    kappa: float


def guidance_record(params: GuidanceParams, dt: float) -> GuidanceRecord:
    """The record of ``params`` for controller period ``dt`` [s]."""
    return GuidanceRecord(lookahead=float(params.lookahead_m),
                          smax=math.sin(math.radians(params.max_crab_deg)),
                          fade_start=float(params.fade_start_m_s),
                          fade_speed=float(params.fade_speed_m_s),
                          a_current=min(1.0, dt / params.current_filter_s),
                          a_drift=min(1.0, dt / params.drift_filter_s),
                          current_compensation=bool(params.current_compensation),
                          drift_compensation=bool(params.drift_compensation),
                          mode=int(GuidanceMode[params.mode.upper()]), kappa=float(params.ilos_kappa))


@jit
def project_kernel(xn, ye, pa, s, total, pbuf):
    """:func:`project_on_path` on path record ``pa`` (``pbuf`` scratch, ``POINT``)."""
    for _ in range(PROJECTION_STEPS):
        path_kernel(s, pa, pbuf)
        ch, sh = math.cos(pbuf[POINT.heading]), math.sin(pbuf[POINT.heading])
        dn, de = xn - pbuf[POINT.north], ye - pbuf[POINT.east]
        along = dn * ch + de * sh
        cross = -dn * sh + de * ch
        step = along / max(1.0 - pbuf[POINT.curvature] * cross, 0.5)
        step = min(max(step, -MAX_PROJECTION_STEP_M), MAX_PROJECTION_STEP_M)
        s = min(max(s + step, 0.0), total)
    return s


@jit
def path_speed_kernel(t, s, pr):
    """:func:`path_speed` on profile record ``pr``."""
    a, d, vp = pr.a, pr.d, pr.vp
    if t <= 0.0:
        u_t, a_t = 0.0, 0.0
    elif t < pr.ta:
        u_t, a_t = a * t, a
    else:
        u_t, a_t = vp, 0.0
    rem = pr.length - s
    if rem <= 0.0:
        return 0.0, 0.0
    u_e = math.sqrt(2.0 * d * rem)
    if u_e < u_t:
        return u_e, -d
    return u_t, a_t


@jit
def guidance_kernel(t, y, tr, g, period, gs, d, ref):
    """The channel references (see :func:`guidance_references`) into ``ref`` (``REF``) from
    the measurement ``y`` (``MEAS``); the estimator state ``gs`` (``GS``) is updated in place;
    ``d`` scratch (``TRAJ``: the plan at ``t`` when tracking, else the path's point),
    trajectory record ``tr``, guidance record ``g``."""
    xn, ye, psi, u, v = y[MEAS.x_n], y[MEAS.y_e], y[MEAS.psi], y[MEAS.u], y[MEAS.v]
    vgn, vge = y[MEAS.vel_north], y[MEAS.vel_east]
    mode = g.mode
    if mode == GuidanceMode.TRACKING:
        trajectory_kernel(t, tr, d)
        ch, sh = math.cos(d[TRAJ.heading]), math.sin(d[TRAJ.heading])
        dn, de = xn - d[TRAJ.north], ye - d[TRAJ.east]
        e_along = dn * ch + de * sh
        e_cross = -dn * sh + de * ch
        speed = d[TRAJ.speed]
        accel = d[TRAJ.accel]
        s_ref = d[TRAJ.s]
        s_veh = d[TRAJ.s] + e_along
        k_rate = d[TRAJ.yaw_rate]
        k_acc = d[TRAJ.yaw_accel]
        heading_path = d[TRAJ.heading]
    else:  # path following
        s_ref = project_kernel(xn, ye, tr.path, gs[GS.s_path], tr.profile.length, d)
        gs[GS.s_path] = s_ref
        path_kernel(s_ref, tr.path, d)
        ch, sh = math.cos(d[POINT.heading]), math.sin(d[POINT.heading])
        dn, de = xn - d[POINT.north], ye - d[POINT.east]
        e_cross = -dn * sh + de * ch
        e_along = 0.0
        speed, accel = path_speed_kernel(t, s_ref, tr.profile)
        s_veh = s_ref
        k_rate = d[POINT.curvature] * speed
        k_acc = d[POINT.curvature] * accel
        heading_path = d[POINT.heading]
    # current = ground velocity - water-relative velocity in NED, low-pass filtered
    cpsi, spsi = math.cos(psi), math.sin(psi)
    cn = vgn - (cpsi * u - spsi * v)
    ce = vge - (spsi * u + cpsi * v)
    beta = math.atan2(v, u) if u > 0.2 else 0.0
    if gs[GS.initialised] == 0.0:
        gs[GS.current_north], gs[GS.current_east], gs[GS.drift] = cn, ce, beta
        gs[GS.initialised] = 1.0
    else:
        a = g.a_current
        gs[GS.current_north] += a * (cn - gs[GS.current_north])
        gs[GS.current_east] += a * (ce - gs[GS.current_east])
        b = g.a_drift
        gs[GS.drift] += b * (beta - gs[GS.drift])
    c_par = gs[GS.current_north] * ch + gs[GS.current_east] * sh
    c_perp = -gs[GS.current_north] * sh + gs[GS.current_east] * ch
    water_speed = speed - c_par
    fade = min(1.0, max(0.0, (speed - g.fade_start) / (g.fade_speed - g.fade_start)))
    look = g.lookahead
    kappa = g.kappa if mode == GuidanceMode.ILOS else 0.0
    y_int = gs[GS.y_int]
    if mode == GuidanceMode.TRACKING:
        heading = heading_path - fade * math.atan(e_cross / look)
    else:
        heading = heading_path - fade * math.atan((e_cross + kappa * y_int) / look)
    if g.current_compensation:
        smax = g.smax
        ratio = -c_perp / max(water_speed, g.fade_speed)
        heading += fade * math.asin(min(max(ratio, -smax), smax))
    if g.drift_compensation:
        heading -= fade * gs[GS.drift]
    if mode == GuidanceMode.ILOS:
        q = e_cross + kappa * y_int
        gs[GS.y_int] = y_int + period * look * e_cross / (look * look + q * q)
    ref[REF.s_vehicle] = s_veh
    ref[REF.s_rate_vehicle] = vgn * ch + vge * sh
    ref[REF.s_ref] = s_ref
    ref[REF.s_rate_ref] = speed
    ref[REF.s_accel_ref] = accel
    ref[REF.heading_ref] = heading
    ref[REF.heading_rate_ff] = k_rate
    ref[REF.heading_accel_ff] = k_acc
    ref[REF.e_along] = e_along
    ref[REF.e_cross] = e_cross
    ref[REF.water_speed_ref] = water_speed
    ref[REF.current_north] = gs[GS.current_north]
    ref[REF.current_east] = gs[GS.current_east]


def guidance_references(t: float, y, traj: Trajectory, params: GuidanceParams,
                        state: GuidanceState, dt: float) -> ChannelReferences:
    """Compute the channel references from measurement ``y`` (``MEASUREMENT_LABELS`` order).

    Updates the estimator ``state`` in place (it belongs to the controller's state).
    """
    gs = state.to_array()
    ref = np.empty(len(REF))
    guidance_kernel(float(t), np.ascontiguousarray(y, dtype=np.float64), traj.record,
                    guidance_record(params, dt), float(dt), gs, np.empty(len(TRAJ)), ref)
    state.set_from(gs)
    return ChannelReferences(**{f: float(ref[q]) for f, q in REF._asdict().items()})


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
    u, a = path_speed_kernel(float(t), float(s), profile.record)
    return float(u), float(a)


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
    return float(project_kernel(float(xn), float(ye), path.record, float(s), float(total),
                                np.empty(len(POINT))))
