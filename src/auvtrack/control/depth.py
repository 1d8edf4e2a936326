"""The depth autopilot of a six-degree-of-freedom vehicle: depth -> pitch -> stern plane.

A cascade of two PI(D) loops on the measured depth, pitch, pitch rate and heave speed (the
structure of Fossen's REMUS autopilot in PythonVehicleSimulator, Fossen 2021 sec. 16.x):

* the depth reference ``z_r`` follows the commanded depth ``z_c`` (the schedule) through a
  first-order low-pass of time constant ``reference_time_constant_s``;
* outer loop, depth -> pitch: theta_d = sat(kp_z (z - z_r) + ki_z int (z - z_r) dt,
  +/- theta_max) (too deep: nose up);
* inner loop, pitch -> stern plane: delta_s = delta_trim + kp_theta (theta - theta_d)
  + ki_theta int (theta - theta_d) dt + kd_theta q + kw w, clipped to the stern-plane limit (a
  positive stern plane dives, Prestero's sign; the pitch-rate term damps the pitch mode, which
  Prestero's REMUS needs: it is open-loop unstable in pitch);
* the integrators stop while the stern plane or the pitch command is saturated (anti-windup).

The autopilot writes the stern-plane command of the loop's command (``sixdof.INPUT``); the
horizontal channels (speed, heading) are the loop's controller's. Its state lives in an array
the loop owns (``DEPTH_STATE``), its outputs go to the log (``DEPTH_OUT``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import cached_property
from typing import NamedTuple

import numpy as np

from auvtrack._jit import inline, jit
from auvtrack._layout import layout, units
from auvtrack.vehicles.measurements import MEAS6
from auvtrack.vehicles.sixdof import INPUT as INPUT6

DEPTH_STATE = layout("DepthAutopilotState", "depth_ref depth_int pitch_int started",
                     units="m m_s rad_s -")
DEPTH_OUT = layout("DepthAutopilotOutput", "depth_ref depth_cmd pitch_ref",
                   units="m m rad")
DEPTH_OUT_LABELS, DEPTH_OUT_UNITS = DEPTH_OUT._fields, units(DEPTH_OUT)
# the schedule's rows: from time t [s] on, the commanded depth [m]
SCHEDULE = layout("DepthScheduleRow", "t depth", units="s m")


@dataclass(frozen=True)
class DepthAutopilot:
    """Gains and limits of the depth autopilot (see the module docstring), SI units.

    ``schedule`` is ((t, depth), ...): from time t [s] on, hold that depth [m] (the first row
    from t = 0); ``stern_plane_trim_deg`` the feedforward (a level-flight trim's stern plane,
    :func:`auvtrack.vehicles.trim.trim`); ``stern_plane_limit_deg`` the vehicle's limit.
    The default gains are those of PythonVehicleSimulator's REMUS depth autopilot (Kp_z 0.1,
    T_z 100 s, Kp_theta 5, Kd_theta 2, Ki_theta 0.3, K_w 5, the reference's natural frequency
    0.02 rad/s as a 50 s time constant), the pitch command limited to 30 deg.

    Examples
    --------
    >>> a = DepthAutopilot(schedule=((0.0, 2.0), (20.0, 5.0)))
    >>> a.depth_at(10.0), a.depth_at(25.0)
    (2.0, 5.0)
    """

    schedule: tuple[tuple[float, float], ...] = ((0.0, 2.0),)
    kp_depth: float = 0.1  # [rad/m]
    ki_depth: float = 0.001  # [rad/(m s)]
    pitch_limit_deg: float = 30.0  # [deg]
    kp_pitch: float = 5.0  # [-] (rad of plane per rad of pitch error)
    ki_pitch: float = 0.3  # [1/s]
    kd_pitch: float = 2.0  # [s] on the pitch rate q
    k_heave: float = 5.0  # [s/m] on the heave speed w
    reference_time_constant_s: float = 50.0  # [s]
    stern_plane_trim_deg: float = 0.0  # [deg]
    stern_plane_limit_deg: float = 13.6  # [deg]
    period: float = 0.05  # the controller period [s]

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "schedule":
                continue
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"depth_autopilot.{f.name} must be a finite number, got {v!r}")
        for name in ("kp_depth", "ki_depth", "kp_pitch", "ki_pitch", "kd_pitch", "k_heave",
                     "reference_time_constant_s"):
            if getattr(self, name) < 0:
                raise ValueError(f"depth_autopilot.{name} must be >= 0, got "
                                 f"{getattr(self, name)!r}")
        for name in ("pitch_limit_deg", "stern_plane_limit_deg", "period"):
            if getattr(self, name) <= 0:
                raise ValueError(f"depth_autopilot.{name} must be > 0, got "
                                 f"{getattr(self, name)!r}")
        rows = tuple(tuple(float(v) for v in row) for row in self.schedule)
        if not rows or any(len(r) != 2 for r in rows):
            raise ValueError(f"depth_autopilot.schedule must be (time, depth) pairs, got "
                             f"{self.schedule!r}")
        if rows[0][0] != 0.0 or any(b[0] <= a[0] for a, b in zip(rows, rows[1:], strict=False)):
            raise ValueError("depth_autopilot.schedule times must start at 0 and increase, got "
                             f"{[r[0] for r in rows]}")
        if any(not (math.isfinite(d) and d >= 0) for _, d in rows):
            raise ValueError(f"depth_autopilot.schedule depths must be finite and >= 0, got "
                             f"{[r[1] for r in rows]}")
        object.__setattr__(self, "schedule", rows)

    def depth_at(self, t: float) -> float:
        """The commanded depth [m] at time ``t`` [s] (the schedule, piecewise constant)."""
        d = self.schedule[0][1]
        for t0, z in self.schedule:
            if t >= t0:
                d = z
        return d

    @cached_property
    def record(self) -> DepthRecord:
        """The kernels' record (:class:`DepthRecord`)."""
        return depth_record(self)

    def initial_state(self, z0: float) -> np.ndarray:
        """The autopilot's state (``DEPTH_STATE``) starting at depth ``z0`` [m]: the reference
        filter at the vehicle, the integrators empty."""
        s = np.zeros(len(DEPTH_STATE))
        s[DEPTH_STATE.depth_ref] = z0
        return s


class DepthRecord(NamedTuple):
    """The depth autopilot as the kernel reads it; ``on`` false: no autopilot (the loop of a
    horizontal-plane plant)."""

    on: bool
    schedule: np.ndarray
    kp_depth: float
    ki_depth: float
    pitch_limit: float
    kp_pitch: float
    ki_pitch: float
    kd_pitch: float
    k_heave: float
    alpha: float
    plane_trim: float
    plane_limit: float
    period: float


def depth_record(a: DepthAutopilot | None) -> DepthRecord:
    """The record of ``a``; ``None`` gives the record of no autopilot."""
    if a is None:
        return DepthRecord(on=False, schedule=np.zeros((1, len(SCHEDULE))), kp_depth=0.0,
                           ki_depth=0.0, pitch_limit=0.0, kp_pitch=0.0, ki_pitch=0.0,
                           kd_pitch=0.0, k_heave=0.0, alpha=0.0, plane_trim=0.0,
                           plane_limit=0.0, period=1.0)
    tau = a.reference_time_constant_s
    return DepthRecord(on=True, schedule=np.array(a.schedule, dtype=np.float64),
                       kp_depth=a.kp_depth, ki_depth=a.ki_depth,
                       pitch_limit=math.radians(a.pitch_limit_deg), kp_pitch=a.kp_pitch,
                       ki_pitch=a.ki_pitch, kd_pitch=a.kd_pitch, k_heave=a.k_heave,
                       alpha=1.0 - math.exp(-a.period / tau) if tau > 0 else 1.0,
                       plane_trim=math.radians(a.stern_plane_trim_deg),
                       plane_limit=math.radians(a.stern_plane_limit_deg), period=a.period)


@jit
def depth_update(t, y, d, s, cmd, out):
    """One sample of the depth autopilot: measurement ``y`` (``MEAS6``), record ``d``, state
    ``s`` (``DEPTH_STATE``, in place); writes the stern-plane command of ``cmd``
    (``sixdof.INPUT``) and ``out`` (``DEPTH_OUT``). Does nothing if ``d.on`` is false."""
    _depth_step(t, y, d, s, cmd, out, 0.0)


@jit
def depth_update_residual(t, y, d, s, cmd, out, plane_residual):
    """:func:`depth_update` with ``plane_residual`` [rad] added to the stern-plane command
    before its limit (the stern-plane saturation, and so the anti-windup, see the sum): the
    slot of a learning element acting on the depth channel (the Gymnasium environment's
    residual mode). A zero residual is :func:`depth_update` bit for bit.

    Examples
    --------
    >>> a = DepthAutopilot(schedule=((0.0, 5.0),))
    >>> y = np.zeros(len(MEAS6))
    >>> y[MEAS6.z_d] = 5.0
    >>> cmd, out = np.zeros(3), np.zeros(len(DEPTH_OUT))
    >>> depth_update_residual(0.0, y, a.record, a.initial_state(5.0), cmd, out, 0.05)
    >>> round(float(cmd[INPUT6.stern_plane_cmd]), 12)  # level at the ordered depth: the residual
    0.05
    """
    _depth_step(t, y, d, s, cmd, out, plane_residual)


@inline
def _depth_step(t, y, d, s, cmd, out, plane_residual):
    """The body of :func:`depth_update` and :func:`depth_update_residual` (written once)."""
    if not d.on:
        return
    schedule = d.schedule
    z_cmd = schedule[0, SCHEDULE.depth]
    for i in range(schedule.shape[0]):
        if t >= schedule[i, SCHEDULE.t]:
            z_cmd = schedule[i, SCHEDULE.depth]
    if s[DEPTH_STATE.started] == 0.0:
        s[DEPTH_STATE.started] = 1.0
    else:
        s[DEPTH_STATE.depth_ref] += d.alpha * (z_cmd - s[DEPTH_STATE.depth_ref])
    z_ref = s[DEPTH_STATE.depth_ref]
    e_z = y[MEAS6.z_d] - z_ref
    theta_d = d.kp_depth * e_z + d.ki_depth * s[DEPTH_STATE.depth_int]
    pitch_sat = False
    if theta_d > d.pitch_limit:
        theta_d = d.pitch_limit
        pitch_sat = True
    elif theta_d < -d.pitch_limit:
        theta_d = -d.pitch_limit
        pitch_sat = True
    e_theta = y[MEAS6.theta] - theta_d
    e_theta = math.atan2(math.sin(e_theta), math.cos(e_theta))
    ds = (d.plane_trim + d.kp_pitch * e_theta + d.ki_pitch * s[DEPTH_STATE.pitch_int]
          + d.kd_pitch * y[MEAS6.q] + d.k_heave * y[MEAS6.w])
    if plane_residual != 0.0:  # exactly the autopilot without one
        ds += plane_residual
    plane_sat = False
    if ds > d.plane_limit:
        ds = d.plane_limit
        plane_sat = True
    elif ds < -d.plane_limit:
        ds = -d.plane_limit
        plane_sat = True
    if not plane_sat:  # anti-windup: the integrators stop while saturated
        s[DEPTH_STATE.pitch_int] += d.period * e_theta
        if not pitch_sat:
            s[DEPTH_STATE.depth_int] += d.period * e_z
    cmd[INPUT6.stern_plane_cmd] = ds
    out[DEPTH_OUT.depth_ref] = z_ref
    out[DEPTH_OUT.depth_cmd] = z_cmd
    out[DEPTH_OUT.pitch_ref] = theta_d
