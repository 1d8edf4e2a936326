"""Path geometry (issue 13) against closed forms: lengths, end points, curvature, the
lemniscate's perimeter and implicit equation, consistency of heading, curvature and position."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.guidance.paths import (
    FigureEightPath,
    LawnmowerPath,
    LinePath,
    PointsPath,
    WaypointPath,
    max_abs_curvature,
    project_track,
)
from auvtrack.guidance.trajectory import CirclePath, Trajectory

LEMNISCATE_PERIMETER = 5.244115108584239  # 2 * lemniscate constant, per unit a (closed form)


def _all_paths():
    return {
        "line": LinePath((3.0, -2.0), 30.0, 40.0),
        "waypoints": WaypointPath(((0.0, 0.0), (30.0, 0.0), (30.0, 30.0), (60.0, 10.0)), 8.0),
        "lawnmower": LawnmowerPath((0.0, 0.0), 45.0, 3, 16.0, 30.0, 6.0, "port"),
        "figure-eight": FigureEightPath((5.0, 5.0), 40.0, 20.0),
        "points": PointsPath(((0.0, 0.0), (10.0, 1.0), (20.0, 5.0), (25.0, 15.0))),
        "circle": CirclePath(6.0, (0.0, 6.0)),
    }


def test_line_is_the_closed_form():
    p = LinePath((3.0, -2.0), 30.0, 40.0)
    for s in (0.0, 7.3, 40.0):
        n, e, h = p.point(s)
        assert n == pytest.approx(3.0 + s * math.cos(math.radians(30.0)), abs=1e-12)
        assert e == pytest.approx(-2.0 + s * math.sin(math.radians(30.0)), abs=1e-12)
        assert h == pytest.approx(math.radians(30.0), abs=1e-15)
    assert p.length == pytest.approx(40.0, rel=1e-15) and not p.closed


def test_waypoint_fillets_are_tangent_circles_of_the_given_radius():
    wp = ((0.0, 0.0), (30.0, 0.0), (30.0, 30.0), (60.0, 10.0))
    r = 8.0
    p = WaypointPath(wp, r)
    # closed form: legs shortened by the tangent distances r tan(theta/2), plus r theta per turn
    t1, t2 = math.pi / 2, math.atan2(-20.0, 30.0) - math.pi / 2
    legs = 30.0 + 30.0 + math.hypot(30.0, 20.0)
    expect = legs - 2 * r * math.tan(abs(t1) / 2) - 2 * r * math.tan(abs(t2) / 2) \
        + r * (abs(t1) + abs(t2))
    assert p.length == pytest.approx(expect, abs=1e-9)
    assert p.point(0.0)[:2] == pytest.approx(wp[0], abs=1e-12)
    assert p.point(p.length)[:2] == pytest.approx(wp[-1], abs=1e-9)
    # inside the first fillet the curvature is 1/r (starboard), on the legs 0
    s_in = 30.0 - r + 0.5 * r * t1
    assert p.curvature(s_in) == pytest.approx(1.0 / r, abs=1e-12)
    assert p.curvature(5.0) == 0.0
    # the fillet's points are r from its centre (30 - r, r)
    for s in np.linspace(30.0 - r + 0.1, 30.0 - r + r * t1 - 0.1, 7):
        n, e, _ = p.point(s)
        assert math.hypot(n - (30.0 - r), e - r) == pytest.approx(r, abs=1e-3)


def test_overlapping_fillets_and_bad_waypoints_are_refused():
    with pytest.raises(ValueError, match="fillet_radius_m=20.*need"):
        WaypointPath(((0.0, 0.0), (10.0, 0.0), (10.0, 10.0)), 20.0)
    with pytest.raises(ValueError, match="coincide"):
        WaypointPath(((0.0, 0.0), (0.0, 0.0), (10.0, 10.0)), 2.0)
    with pytest.raises(ValueError, match="reverses"):
        WaypointPath(((0.0, 0.0), (10.0, 0.0), (0.0, 0.0)), 2.0)


def test_lawnmower_length_and_end_point():
    p = LawnmowerPath((0.0, 0.0), 0.0, lanes=4, lane_spacing_m=16.0, lane_length_m=30.0,
                      turn_radius_m=6.0)
    assert p.length == pytest.approx(4 * 30.0 + 3 * (math.pi * 6.0 + 4.0), abs=1e-9)
    n, e, h = p.point(p.length)
    assert (n, e) == pytest.approx((0.0, 48.0), abs=1e-9)  # 4 lanes: ends at the start line
    assert math.cos(h) == pytest.approx(-1.0, abs=1e-12)  # heading south on the last lane
    with pytest.raises(ValueError, match="lane_spacing_m=10 is below"):
        LawnmowerPath((0.0, 0.0), 0.0, 2, 10.0, 30.0, 6.0)


def test_figure_eight_is_the_lemniscate():
    a = 20.0
    p = FigureEightPath((5.0, 5.0), 2 * a, heading_deg=20.0)
    assert p.closed and p.lap_heading == 0.0
    assert p.length == pytest.approx(LEMNISCATE_PERIMETER * a, rel=1e-6)
    k, _ = max_abs_curvature(p)
    assert k == pytest.approx(3.0 / a, rel=1e-4)  # curvature 3 r / a^2, largest at the tips
    c, s = math.cos(math.radians(20.0)), math.sin(math.radians(20.0))
    for q in np.linspace(0.0, p.length, 37):
        n, e, _ = p.point(q)
        x = c * (n - 5.0) + s * (e - 5.0)
        y = -s * (n - 5.0) + c * (e - 5.0)
        f = (x * x + y * y) ** 2 - a * a * (x * x - y * y)
        grad = math.hypot(4 * x * (x * x + y * y) - 2 * a * a * x,
                          4 * y * (x * x + y * y) + 2 * a * a * y)
        assert abs(f) <= 1e-3 * max(grad, 1e-9)  # within 1 mm of the curve
    # closed: a second lap repeats the first
    assert p.point(p.length + 3.0) == pytest.approx(p.point(3.0), abs=1e-9)
    assert p.curvature(0.25 * p.length) == pytest.approx(3.0 / a, rel=1e-4)  # starboard first
    port = FigureEightPath((5.0, 5.0), 2 * a, heading_deg=20.0, first_turn="port")
    assert port.curvature(0.25 * p.length) == pytest.approx(-3.0 / a, rel=1e-4)


def test_points_on_a_circle_give_its_curvature():
    r = 12.0
    ang = np.linspace(0.0, math.pi, 49)
    pts = tuple((r * math.sin(a), r - r * math.cos(a)) for a in ang)  # starboard half circle
    p = PointsPath(pts)
    assert p.length == pytest.approx(math.pi * r, rel=1e-4)
    for s in np.linspace(2.0, p.length - 2.0, 9):
        assert p.curvature(s) == pytest.approx(1.0 / r, rel=2e-3)


@pytest.mark.parametrize("name", list(_all_paths()))
def test_heading_and_curvature_are_those_of_the_points(name):
    """d(north, east)/ds = (cos h, sin h) and dh/ds = curvature, by finite differences."""
    p = _all_paths()[name]
    h = 1e-3
    for s in np.linspace(0.5, p.length - 0.5, 41):
        n0, e0, h0 = p.point(s - h)
        n1, e1, h1 = p.point(s + h)
        _, _, hm = p.point(s)
        # the table's chords deviate from its interpolated heading by <= k ds / 2
        tol = 0.5 * 0.05 * max(abs(p.curvature(s)), 0.01)
        assert (n1 - n0) / (2 * h) == pytest.approx(math.cos(hm), abs=tol)
        assert (e1 - e0) / (2 * h) == pytest.approx(math.sin(hm), abs=tol)
        assert math.hypot(n1 - n0, e1 - e0) == pytest.approx(2 * h, rel=1e-3)
        k = p.curvature(s)
        if abs(p.curvature(s - 0.06) - p.curvature(s + 0.06)) < 1e-9:  # not at a junction
            assert (h1 - h0) / (2 * h) == pytest.approx(k, abs=1e-6 + 1e-3 * abs(k))


def test_timed_points_are_flown_as_given():
    # a straight run at 1.5 m/s sampled every 2 s: the profile is s = 1.5 t
    t = np.arange(0.0, 21.0, 2.0)
    traj = Trajectory.timed([(1.5 * v, 0.0) for v in t], t + 100.0)  # any time origin
    assert traj.duration == pytest.approx(20.0)
    for tk in (0.5, 7.3, 19.0):
        s, ds, dds = traj.profile.evaluate(tk)
        assert (s, ds, dds) == pytest.approx((1.5 * tk, 1.5, 0.0), abs=1e-9)
        assert traj.at(tk).north == pytest.approx(1.5 * tk, abs=1e-6)


def test_projection_gives_the_distance_to_a_circle():
    path = CirclePath(10.0, (0.0, 10.0))
    ang = np.linspace(-math.pi / 2, math.pi, 60)  # along the circle, 0.7 m outside it
    rr = 10.7
    n, e = rr * np.cos(ang), 10.0 + rr * np.sin(ang)
    s, cross = project_track(path, path.length, n, e)
    np.testing.assert_allclose(cross, -0.7, atol=2e-4)  # outside a starboard turn: to port
    np.testing.assert_allclose(s, 10.0 * (ang - ang[0]), atol=2e-3)


def test_trajectory_along_refuses_laps_on_an_open_path():
    with pytest.raises(ValueError, match="only a closed path"):
        Trajectory.along(LinePath((0.0, 0.0), 0.0, 10.0), 1.0, 0.2, laps=2)
