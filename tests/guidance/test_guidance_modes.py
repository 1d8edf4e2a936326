"""Path-following guidance (issue 13): the LOS steady offset in a side current against its
closed form, ILOS removing it, the projection and the speed law of path following."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.guidance.outer_loop import GuidanceParams, path_speed, project_on_path
from auvtrack.guidance.paths import project_track
from auvtrack.guidance.trajectory import CirclePath, TrapezoidalSpeedProfile
from auvtrack.scenarios.config import load_scenario
from auvtrack.simulation import scenario as S


def _side_current_run(mode: str, name: str = "di-pd"):
    """The shipped line (north at 1.4 m/s, the paper's current 0.2 m/s from 60 deg), calm sea,
    without the crab-angle estimator: pure (I)LOS against the current."""
    sc = load_scenario("line", [f'controller.guidance.mode="{mode}"', 'waves.spectrum="none"',
                                "controller.guidance.current_compensation=false",
                                "trajectory.length_m=100.0"])
    out = S.run_scenario(sc, controllers=(name,))
    res, traj = out.results[name], S.trajectory_of(sc)
    s, e = project_track(traj.path, traj.profile.length, res["x_n"], res["y_e"])
    steady = (s > 60.0) & (s < 85.0)  # cruise, after the transients
    return e[steady], sc


@pytest.mark.parametrize("name", ["di-pd", "pid"])
def test_ilos_removes_the_steady_offset_los_leaves_in_a_side_current(name):
    e_los, sc = _side_current_run("los", name)
    e_ilos, _ = _side_current_run("ilos", name)
    # closed form of LOS's offset: the water-relative velocity must point atan(e / Delta) off
    # the path to hold it against the current, (U + c_par, -c_perp) with U the ground speed
    c = sc.current
    to = math.radians(c.toward_deg)
    c_par, c_perp = 0.2 * math.cos(to), 0.2 * math.sin(to)  # path heads north
    look = sc.controller.guidance.lookahead_m
    expect = -look * (-c_perp) / (1.4 - c_par)
    assert expect == pytest.approx(-0.462, abs=1e-3)
    assert np.mean(e_los) == pytest.approx(expect, rel=0.05)
    assert abs(np.mean(e_ilos)) < 0.02  # < 5 % of LOS's offset


def test_projection_on_a_circle_is_the_polar_angle():
    c = CirclePath(8.0, (0.0, 8.0))  # starts at (0, 0) heading north, starboard
    for ang in np.linspace(-80.0, 80.0, 9):
        a = math.radians(ang)
        for rr in (7.0, 8.0, 9.5):
            n, e = rr * math.cos(a), 8.0 + rr * math.sin(a)  # bearing a from the centre
            s0 = 8.0 * (a + math.pi / 2)  # the start point is at bearing -90 deg
            s = project_on_path(n, e, c, max(0.0, s0 - 1.0), 100.0)
            assert s == pytest.approx(s0, abs=1e-6)


def test_path_speed_ramps_in_time_and_brakes_to_the_end():
    p = TrapezoidalSpeedProfile(length=50.0, cruise_speed=1.4, accel=0.2)
    assert path_speed(3.0, 0.5, p) == (pytest.approx(0.6), 0.2)
    assert path_speed(20.0, 10.0, p) == (1.4, 0.0)
    rem = 2.0  # braking: sqrt(2 d (L - s))
    assert path_speed(40.0, 50.0 - rem, p) == (pytest.approx(math.sqrt(2 * 0.2 * rem)), -0.2)
    assert path_speed(40.0, 50.0, p) == (0.0, 0.0)


def test_guidance_mode_is_validated():
    with pytest.raises(ValueError, match="guidance.mode must be one of"):
        GuidanceParams(mode="pure-pursuit")
    with pytest.raises(ValueError, match="ilos_kappa"):
        GuidanceParams(ilos_kappa=0.0)


def test_a_triangular_profile_peaks_where_the_ramps_meet_even_for_a_tiny_acceleration():
    # too short to reach the cruise speed: the ramps meet at v with v^2/(2a) + v^2/(2d) = L
    p = TrapezoidalSpeedProfile(length=3.0, cruise_speed=1.4, accel=0.2, decel=0.5)
    v = p.peak_speed
    assert v < 1.4
    assert v**2 / 0.4 + v**2 / 1.0 == pytest.approx(3.0, rel=1e-14)
    # an acceleration so small that a d / (a + d) would underflow: still a positive peak and
    # a finite (enormous) duration, which the scenario check then refuses in one line
    tiny = TrapezoidalSpeedProfile(length=12.0, cruise_speed=0.8, accel=1e-300)
    assert tiny.peak_speed > 0 and math.isfinite(tiny.duration) and tiny.duration > 1e100
