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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from auvtrack.guidance.trajectory import Trajectory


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

    def __post_init__(self) -> None:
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
    xn, ye, psi, u, v = y[0], y[1], y[2], y[3], y[4]
    vgn, vge = y[6], y[7]
    d = traj.at(t)
    ch, sh = math.cos(d.heading), math.sin(d.heading)
    dn, de = xn - d.north, ye - d.east
    e_along = dn * ch + de * sh
    e_cross = -dn * sh + de * ch
    # current = ground velocity - water-relative velocity in NED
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
