"""Path metrics (issue 13) on synthetic runs whose errors are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.analysis.metrics import COMPLETION_TOLERANCE_M, path_metrics
from auvtrack.guidance.paths import LawnmowerPath
from auvtrack.guidance.trajectory import Trajectory
from auvtrack.simulation.result import SimulationResult


def _result(t, north, east):
    return SimulationResult(t, np.column_stack([north, east]), ("x_n", "y_e"), ("m", "m"))


def test_circle_offset_and_time_lag_are_measured():
    r, lag, off = 10.0, 0.5, 0.25  # 0.5 s behind the plan, 0.25 m outside the circle
    traj = Trajectory.circle(r, (0.0, r), 1.2, 0.3, laps=2)
    t = np.arange(0.0, traj.duration + 2.0, 0.05)
    s = np.array([traj.profile.evaluate(max(0.0, v - lag))[0] for v in t])
    phi = -math.pi / 2 + s / r
    north, east = (r + off) * np.cos(phi), r + (r + off) * np.sin(phi)
    m = path_metrics(_result(t, north, east), traj)
    assert m["rms_cross_track_error_m"] == pytest.approx(off, abs=1e-3)
    assert m["max_cross_track_error_cruise_m"] == pytest.approx(off, abs=1e-3)
    # in the cruise the lag is U * lag of arc length
    assert m["max_along_track_error_m"] == pytest.approx(1.2 * lag, abs=2e-3)
    assert m["path_length_m"] == pytest.approx(2 * 2 * math.pi * r)
    # within COMPLETION_TOLERANCE_M of the end: sqrt(2 tol / decel) before the plan stops
    assert m["completion_time_s"] == pytest.approx(
        traj.duration + lag - math.sqrt(2 * COMPLETION_TOLERANCE_M / 0.3), abs=0.051)
    # flown distance: the offset circle's circumference ratio (r + off) / r
    assert m["distance_flown_m"] == pytest.approx(m["path_length_m"] * (r + off) / r, rel=2e-3)


def test_lanes_are_not_confused_and_following_has_no_along_track_error():
    """On a lawnmower the nearest point of a neighbouring lane is never taken."""
    path = LawnmowerPath((0.0, 0.0), 0.0, 3, 12.0, 30.0, 6.0)
    traj = Trajectory.along(path, 1.0, 0.5)
    t = np.arange(0.0, traj.duration, 0.1)
    pts = np.array([traj.at(v) for v in t])
    north = np.array([p.north + 2.0 * math.sin(p.heading) for p in pts])  # 2 m to port
    east = np.array([p.east - 2.0 * math.cos(p.heading) for p in pts])
    m = path_metrics(_result(t, north, east), traj, path_following=True)
    assert m["max_cross_track_error_m"] == pytest.approx(2.0, abs=1e-3)
    assert m["rms_cross_track_error_m"] == pytest.approx(2.0, abs=1e-3)
    assert m["max_along_track_error_m"] is None and m["rms_along_track_error_m"] is None
    assert m["completion_time_s"] is None or m["completion_time_s"] <= t[-1]
