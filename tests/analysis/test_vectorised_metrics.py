"""The metrics sample the trajectory and the profile's phases over whole arrays
(``Trajectory.sample``, ``profile.phases``): the same values, bit for bit, as one scalar call
per sample (``Trajectory.position``, ``profile.evaluate``, ``profile.phase``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.analysis.learning import lap_of_samples, learning_metrics
from auvtrack.analysis.metrics import compute_metrics, desired_positions, planned_arc_length
from auvtrack.guidance.paths import LawnmowerPath, LinePath
from auvtrack.guidance.trajectory import Trajectory
from auvtrack.simulation.result import SimulationResult

TRAJECTORIES = {
    "circle-2-laps": Trajectory.circle(4.8, (0.0, 4.8), 1.4, 0.2, laps=2),
    "triangular-line": Trajectory.along(LinePath((0.0, 0.0), 30.0, 3.0), 1.4, 0.2),
    "lawnmower": Trajectory.along(LawnmowerPath((0.0, 0.0), 0.0, 3, 12.0, 30.0, 6.0), 1.0, 0.5),
    "timed": Trajectory.timed([(0.0, 0.0), (5.0, 1.0), (10.0, 0.0), (15.0, 2.0), (20.0, 0.0)],
                              [0.0, 4.0, 7.0, 11.0, 16.0], dt=0.05),
}


def _times(traj: Trajectory) -> np.ndarray:
    """A grid past both ends plus every phase boundary and its floating-point neighbours."""
    p = traj.profile
    edges = [0.0, p.accel_time, p.accel_time + p.cruise_time, p.duration]
    near = [np.nextafter(e, d) for e in edges for d in (-np.inf, np.inf)]
    return np.concatenate([np.linspace(-1.0, traj.duration + 3.0, 397), edges, near])


@pytest.mark.parametrize("name", sorted(TRAJECTORIES))
def test_phases_positions_and_arc_length_match_the_scalar_calls(name):
    traj = TRAJECTORIES[name]
    t = _times(traj)
    phases = traj.profile.phases(t)
    assert phases.tolist() == [traj.profile.phase(float(v)) for v in t]
    assert {"accelerate", "decelerate", "rest"} <= set(phases.tolist())  # no cruise: triangular
    xd, yd = desired_positions(traj, t)
    ref = np.array([traj.position(float(v)) for v in t])
    np.testing.assert_array_equal(xd, ref[:, 0])
    np.testing.assert_array_equal(yd, ref[:, 1])
    np.testing.assert_array_equal(planned_arc_length(traj, t),
                                  [traj.profile.evaluate(float(v))[0] for v in t])


def test_lap_of_samples_matches_the_scalar_profile():
    traj = TRAJECTORIES["circle-2-laps"]
    t = _times(traj)
    s = np.array([traj.profile.evaluate(float(v))[0] for v in t])
    ref = np.clip(np.floor(s / traj.path.length).astype(int), 0, 1)
    np.testing.assert_array_equal(lap_of_samples(traj, t), ref)
    assert set(ref.tolist()) == {0, 1}


def _run(traj: Trajectory, lag: float) -> SimulationResult:
    """A synthetic run: the plan followed ``lag`` s late, with a wandering offset."""
    t = np.arange(0.0, traj.duration + 4.0, 0.05)
    rows = np.array([traj.at(max(0.0, v - lag)) for v in t])
    rng = np.random.default_rng(3)
    north = np.array([r.north for r in rows]) + 0.1 * np.sin(0.7 * t) + rng.normal(0, 0.01, t.size)
    east = np.array([r.east for r in rows]) + 0.1 * np.cos(0.3 * t)
    psi = np.array([r.heading for r in rows])
    rudder = 0.3 * np.sin(0.5 * t)
    shaft = np.full(t.size, 120.0)
    return SimulationResult(t, np.column_stack([north, east, psi, rudder, shaft]),
                            ("x_n", "y_e", "psi", "rudder_angle", "shaft_speed"),
                            ("m", "m", "rad", "rad", "rad/s"))


@pytest.mark.parametrize("name", ["circle-2-laps", "timed"])
def test_tracking_metrics_equal_a_per_sample_reference(name):
    traj = TRAJECTORIES[name]
    res = _run(traj, 0.4)
    t = res.time
    m = compute_metrics(res, traj)
    # the reference: one scalar call per sample
    ref = np.array([traj.position(float(v)) for v in t])
    e = np.hypot(res["x_n"] - ref[:, 0], res["y_e"] - ref[:, 1])
    cruise = np.array([traj.profile.phase(float(v)) == "cruise" for v in t])
    lap = t <= traj.duration + 1e-9
    assert 0 < cruise.sum() < t.size
    assert m["rms_position_error_cruise_m"] == float(np.sqrt(np.mean(e[cruise] ** 2)))
    assert m["max_position_error_cruise_m"] == float(np.max(e[cruise]))
    assert m["max_position_error_m"] == float(np.max(e[lap]))
    from auvtrack.guidance.paths import project_track

    s_proj, e_cross = project_track(traj.path, traj.profile.length, res["x_n"], res["y_e"])
    along = s_proj - np.array([traj.profile.evaluate(float(v))[0] for v in t])
    assert m["max_along_track_error_m"] == float(np.max(np.abs(along)))
    assert m["rms_along_track_error_m"] == float(np.sqrt(np.mean(along * along)))
    assert m["rms_cross_track_error_cruise_m"] == float(np.sqrt(np.mean(e_cross[cruise] ** 2)))


def test_per_lap_cruise_rms_equals_a_per_sample_reference():
    traj = TRAJECTORIES["circle-2-laps"]
    res = _run(traj, 0.4)
    t = res.time
    got = learning_metrics(res, traj)["per_lap_cruise_rms_m"]
    ref = np.array([traj.position(float(v)) for v in t])
    e = np.hypot(res["x_n"] - ref[:, 0], res["y_e"] - ref[:, 1])
    s = np.array([traj.profile.evaluate(float(v))[0] for v in t])
    lap = np.clip(np.floor(s / traj.path.length).astype(int), 0, 1)
    cruise = np.array([traj.profile.phase(float(v)) == "cruise" for v in t]) & (
        t <= traj.duration + 1e-9)
    want = [float(np.sqrt(np.mean(e[(lap == k) & cruise] ** 2))) for k in range(2)]
    assert got == want and all(math.isfinite(v) for v in got)
