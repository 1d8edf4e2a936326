"""What the adaptive element learned: per-lap errors, weight change, its own contribution.

The figure of merit of a learning element is not the weight norm ||W|| (the offline alpha sum to
zero, so an update is almost orthogonal to W and ||W|| hardly moves) but how far adaptation
moved the weights, ||W - W0||, what that change adds to the compensation now, (W - W0)^T beta,
and whether the error falls lap after lap on a path that repeats.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from auvtrack.analysis.metrics import desired_positions, planned_arc_length
from auvtrack.guidance.trajectory import Trajectory
from auvtrack.simulation.result import SimulationResult

__all__ = ["lap_of_samples", "per_lap_cruise_rms", "learning_metrics"]


def n_laps(traj: Trajectory) -> int | None:
    """Laps of a closed path (profile length / path length), None for an open path."""
    path = traj.path
    if not getattr(path, "closed", True):
        return None
    return max(1, int(round(traj.profile.length / path.length)))


def lap_of_samples(traj: Trajectory, t: np.ndarray) -> np.ndarray | None:
    """Lap index (0-based) of the planned position at each time: floor(s_plan / lap length),
    the last sample of the last lap counted in it; None for an open path.

    Examples
    --------
    >>> import numpy as np
    >>> traj = Trajectory.circle(1.0, (0.0, 1.0), 1.0, 0.5, laps=2)
    >>> lap_of_samples(traj, np.array([0.0, traj.duration])).tolist()
    [0, 1]
    """
    laps = n_laps(traj)
    if laps is None:
        return None
    s = planned_arc_length(traj, t)
    return np.clip(np.floor(s / traj.path.length).astype(int), 0, laps - 1)


def per_lap_cruise_rms(error: np.ndarray, lap: np.ndarray, cruise: np.ndarray, laps: int
                       ) -> list[float | None]:
    """RMS of ``error`` over each lap's constant-speed samples (None where a lap has none).

    Examples
    --------
    >>> import numpy as np
    >>> per_lap_cruise_rms(np.array([3.0, 4.0, 1.0, 9.0]), np.array([0, 0, 1, 1]),
    ...                    np.array([True, True, True, False]), 2)
    [3.5355339059327378, 1.0]
    """
    out: list[float | None] = []
    for k in range(laps):
        sel = (lap == k) & cruise
        out.append(float(np.sqrt(np.mean(error[sel] ** 2))) if np.any(sel) else None)
    return out


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x ** 2))) if x.size else float("nan")


def learning_metrics(res: SimulationResult, traj: Trajectory, scenario=None) -> dict[str, Any]:
    """The adaptation issue's metrics of one run.

    ``per_lap_cruise_rms_m`` (the RMS position error over each lap's constant-speed part, from
    the true position and the time-parametrised plan; null for an open path),
    ``w_change_norm_speed``/``_heading`` (final ||W - W0||), ``rms_adaptive_contribution_speed``
    /``_heading`` (RMS of (W - W0)^T beta), ``rudder_saturated_fraction_cruise``,
    ``rms_shaft_accel_rad_s2`` (whole run, from the shaft-speed state). Channels without an
    adaptive element report 0 for the weight metrics.
    """
    t = res.time
    m: dict[str, Any] = {}
    xd, yd = desired_positions(traj, t)
    err = np.hypot(res["x_n"] - xd, res["y_e"] - yd)
    inside = t <= traj.duration + 1e-9
    cruise = (traj.profile.phases(t) == "cruise") & inside
    lap = lap_of_samples(traj, t)
    m["per_lap_cruise_rms_m"] = None if lap is None else per_lap_cruise_rms(
        err, lap, cruise, n_laps(traj))
    for ch, suffix in (("speed", "s"), ("heading", "psi")):
        key = f"w_change_{suffix}"
        m[f"w_change_norm_{ch}"] = float(res[key][-1]) if key in res else 0.0
        key = f"vad_learned_{suffix}"
        m[f"rms_adaptive_contribution_{ch}"] = _rms(res[key]) if key in res else 0.0
    rudder = res["rudder_angle"]
    if scenario is not None and np.any(cruise):
        lim = math.radians(scenario.vehicle.rudder_limit_deg)
        m["rudder_saturated_fraction_cruise"] = float(
            np.mean(np.abs(rudder[cruise]) >= lim - math.radians(0.05)))
    else:
        m["rudder_saturated_fraction_cruise"] = float("nan")
    dt = float(t[1] - t[0]) if t.shape[0] > 1 else 1.0
    m["rms_shaft_accel_rad_s2"] = _rms(np.diff(res["shaft_speed"]) / dt)
    return m
