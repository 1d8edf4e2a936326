"""Tracking metrics of one run, computed from the plant's true state and the trajectory."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from auvtrack.guidance.trajectory import Trajectory
from auvtrack.simulation.result import SimulationResult


def desired_positions(traj: Trajectory, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Planned north and east [m] at every time of ``t`` (``Trajectory.sample``: the compiled
    kernel ``Trajectory.position`` evaluates one time at a time)."""
    rows = traj.sample(t)
    return rows[:, 0], rows[:, 1]


def planned_arc_length(traj: Trajectory, t: np.ndarray) -> np.ndarray:
    """The profile's arc length s_d(t) [m] at every time of ``t`` (``profile.evaluate(t)[0]``,
    from ``Trajectory.sample``)."""
    return traj.sample(t)[:, 3]


COMPLETION_TOLERANCE_M = 0.1  # the path counts as complete this close to its end [m]


def path_metrics(res: SimulationResult, traj: Trajectory, path_following: bool = False
                 ) -> dict[str, Any]:
    """Cross-track and along-track errors of the TRUE position against the planned path, and
    time and distance to complete it.

    Each true position is projected onto the path (nearest point, searched near the previous
    one's arc length: :func:`auvtrack.guidance.paths.project_track`); the cross-track error is
    its signed distance (> 0 to starboard of the path), the along-track error s_proj - s_d(t)
    (> 0 ahead of the plan; None in path following, which has no time constraint). "cruise"
    is the constant-speed part: the profile's cruise phase in time when tracking, the cruise
    span of arc length when following the path. ``completion_time_s`` is the first time the
    projection comes within ``COMPLETION_TOLERANCE_M`` of the path's end (None if never);
    ``distance_flown_m`` the ground distance until then (the whole run if never).

    Examples
    --------
    >>> from auvtrack.guidance.paths import LinePath
    >>> from auvtrack.simulation.result import SimulationResult
    >>> traj = Trajectory.along(LinePath((0.0, 0.0), 0.0, 20.0), 1.0, 0.5)
    >>> t = np.arange(0.0, traj.duration + 1.0, 0.1)
    >>> north = np.array([traj.at(v).north for v in t])
    >>> east = np.full_like(t, 0.3)  # 0.3 m to starboard, on time
    >>> data = np.column_stack([north, east])
    >>> res = SimulationResult(t, data, ("x_n", "y_e"), ("m", "m"))
    >>> m = path_metrics(res, traj)
    >>> round(m["rms_cross_track_error_m"], 9), round(m["max_along_track_error_m"], 9)
    (0.3, 0.0)
    """
    from auvtrack.guidance.paths import project_track

    t = res.time
    prof = traj.profile
    total = prof.length
    s_proj, e_cross = project_track(traj.path, total, res["x_n"], res["y_e"])
    if path_following:
        a = getattr(prof, "accel_distance", 0.0)
        b = total - getattr(prof, "decel_distance", 0.0)
        cruise = (s_proj >= a) & (s_proj <= b) & (t >= prof.accel_time)
        along = None
    else:
        cruise = prof.phases(t) == "cruise"
        along = s_proj - planned_arc_length(traj, t)
    done = np.flatnonzero(s_proj >= total - COMPLETION_TOLERANCE_M)
    steps = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(res["x_n"]),
                                                      np.diff(res["y_e"])))])
    end = int(done[0]) if done.size else t.shape[0] - 1

    def rms(v):
        return float(np.sqrt(np.mean(v * v))) if v.size else float("nan")

    def mx(v):
        return float(np.max(np.abs(v))) if v.size else float("nan")

    return {
        "max_cross_track_error_m": mx(e_cross),
        "rms_cross_track_error_m": rms(e_cross),
        "max_cross_track_error_cruise_m": mx(e_cross[cruise]),
        "rms_cross_track_error_cruise_m": rms(e_cross[cruise]),
        "max_along_track_error_m": None if along is None else mx(along),
        "rms_along_track_error_m": None if along is None else rms(along),
        "path_length_m": float(total),
        "distance_flown_m": float(steps[end]),
        "completion_time_s": float(t[done[0]]) if done.size else None,
    }


def compute_metrics(res: SimulationResult, traj: Trajectory, scenario=None,
                    speed_tolerance: float = 0.02) -> dict[str, Any]:
    """Metrics of the paper's claims and more.

    ``max_abs_error_x_m``/``_y_m`` over the lap (t <= trajectory end), the cruise-phase RMS of the
    position error, the distance travelled until the ground speed first comes within
    ``speed_tolerance`` of the cruise speed, the unwrapped heading change over the lap (closed
    paths only; None for an open one), actuator statistics, and the path metrics of
    :func:`path_metrics` (path following when the scenario's guidance mode is not tracking).
    """
    t = res.time
    xd, yd = desired_positions(traj, t)
    ex, ey = res["x_n"] - xd, res["y_e"] - yd
    e = np.hypot(ex, ey)
    lap = t <= traj.duration + 1e-9
    cruise = traj.profile.phases(t) == "cruise"
    dt = t[1] - t[0] if t.shape[0] > 1 else 1.0
    vn = np.gradient(res["x_n"], dt) if t.shape[0] > 2 else np.zeros_like(t)
    ve = np.gradient(res["y_e"], dt) if t.shape[0] > 2 else np.zeros_like(t)
    ground_speed = np.hypot(vn, ve)
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(res["x_n"]),
                                                          np.diff(res["y_e"])))])
    target = traj.profile.peak_speed
    hit = np.flatnonzero(np.abs(ground_speed - target) <= speed_tolerance)
    rudder = res["rudder_angle"]
    lim = None
    if scenario is not None:
        lim = math.radians(scenario.vehicle.rudder_limit_deg)
    m: dict[str, Any] = {
        "status": res.status,
        "message": res.message,
        "duration_s": float(t[-1]),
        "completed": bool(res.status == "ok"),
        "max_abs_error_x_m": float(np.max(np.abs(ex[lap]))),
        "max_abs_error_y_m": float(np.max(np.abs(ey[lap]))),
        "max_position_error_m": float(np.max(e[lap])),
        "rms_position_error_lap_m": float(np.sqrt(np.mean(e[lap] ** 2))),
        "rms_position_error_cruise_m": float(np.sqrt(np.mean(e[cruise] ** 2)))
        if np.any(cruise) else float("nan"),
        "max_position_error_cruise_m": float(np.max(e[cruise])) if np.any(cruise) else float("nan"),
        "final_position_error_m": float(e[lap][-1]),
        "distance_to_reach_speed_m": float(travelled[hit[0]]) if hit.size else float("nan"),
        "time_to_reach_speed_s": float(t[hit[0]]) if hit.size else float("nan"),
        "heading_change_deg": float(math.degrees(res["psi"][lap][-1] - res["psi"][0]))
        if getattr(traj.path, "closed", True) else None,
        "max_abs_rudder_deg": float(np.degrees(np.max(np.abs(rudder)))),
        "rudder_saturated_fraction": float(np.mean(np.abs(rudder) >= lim - math.radians(0.05)))
        if lim else float("nan"),
        "rms_rudder_rate_deg_s": float(np.degrees(np.sqrt(np.mean(np.diff(rudder) ** 2))) / dt)
        if t.shape[0] > 1 else 0.0,
        "max_shaft_speed_rpm": float(np.max(np.abs(res["shaft_speed"])) * 60 / (2 * math.pi)),
    }
    following = scenario is not None and scenario.controller.guidance.mode != "tracking"
    m.update(path_metrics(res, traj, following))
    for ch, key in (("speed", "w_norm_s"), ("heading", "w_norm_psi")):
        if key in res:
            w = res[key]
            m[f"w_norm_initial_{ch}"] = float(w[0])
            m[f"w_norm_final_{ch}"] = float(w[-1])
            m[f"w_norm_max_{ch}"] = float(np.max(w))
    for ch, key in (("speed", "adapt_s"), ("heading", "adapt_psi")):
        if key in res:
            m[f"adaptation_active_fraction_{ch}"] = float(np.mean(res[key] > 0))
    return m
