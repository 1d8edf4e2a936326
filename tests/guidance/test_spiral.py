"""The spiral path kind: its geometry against the Archimedean spiral's closed forms (arc length,
curvature) and a numerical differentiation of its closed-form position, and the scenario's
refusal of a spiral tighter than the vehicle turns."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from auvtrack.analysis.runs import run_scenario
from auvtrack.guidance.paths import SpiralPath, path_at
from auvtrack.scenarios.config import ScenarioError, load_scenario
from auvtrack.simulation.scenario import envelope_check, trajectory_of

CASES = [  # centre, start radius, end radius, turns, start bearing [deg], clockwise
    ((3.0, -2.0), 20.0, 10.0, 2.0, 0.0, True),
    ((0.0, 0.0), 6.0, 15.0, 1.5, 135.0, False),
]


def _closed_form(centre, r0, r1, turns, start_deg, clockwise):
    """The spiral r = r0 + b theta written independently of the path class: position at the
    angle turned, arc length from the start (the integral of sqrt(r^2 + b^2) d theta in closed
    form) and its inverse, and the signed curvature."""
    sign = 1.0 if clockwise else -1.0
    b = (r1 - r0) / (2.0 * math.pi * turns)

    def pos(th):
        r, u = r0 + b * th, math.radians(start_deg) + sign * th
        return centre[0] + r * math.cos(u), centre[1] + r * math.sin(u)

    def prim(r):  # d/dr of it is sqrt(r^2 + b^2) / b
        q = math.hypot(r, b)
        return (r * q + b * b * math.log(r + q)) / (2.0 * b)

    def arc(th):
        return prim(r0 + b * th) - prim(r0)

    def theta_at(s):
        return brentq(lambda th: arc(th) - s, 0.0, 2.0 * math.pi * turns, xtol=1e-13)

    def curvature(th):
        r = r0 + b * th
        return sign * (r * r + 2.0 * b * b) / (r * r + b * b) ** 1.5

    return pos, arc, theta_at, curvature


@pytest.mark.parametrize("case", CASES)
def test_spiral_against_its_closed_form(case):
    p = SpiralPath(*case)
    pos, arc, theta_at, curvature = _closed_form(*case)
    assert not p.closed
    assert p.length == pytest.approx(arc(2.0 * math.pi * case[3]), rel=1e-6)
    h = 1e-6
    for s in np.linspace(0.0, p.length, 37):
        th = theta_at(s)
        n, e, psi, k = path_at(p, s)  # the kernel's evaluation
        assert math.hypot(n - pos(th)[0], e - pos(th)[1]) < 2e-4
        (na, ea), (nb, eb) = pos(th - h), pos(th + h)  # the tangent, differentiated numerically
        tangent = math.atan2(eb - ea, nb - na)
        assert abs(math.remainder(psi - tangent, 2.0 * math.pi)) < 1e-5
        assert k == pytest.approx(curvature(th), rel=1e-4)
    # the heading is unwrapped: it turns by the curvature integrated along the path
    quad = np.trapezoid([curvature(theta_at(s)) for s in np.linspace(0, p.length, 4001)],
                        dx=p.length / 4000)
    assert p.point(p.length)[2] - p.point(0.0)[2] == pytest.approx(quad, rel=1e-6)


def test_tightest_radius_is_the_inner_ends_radius_of_curvature():
    _, _, _, curvature = _closed_form((0.0, 0.0), 20.0, 10.0, 2.0, 0.0, True)
    assert SpiralPath.tightest_radius(20.0, 10.0, 2.0) == pytest.approx(
        1.0 / curvature(4.0 * math.pi), rel=1e-12)
    k = np.abs(SpiralPath((0.0, 0.0), 20.0, 10.0, 2.0).table[:, 3])
    assert 1.0 / k.max() == pytest.approx(SpiralPath.tightest_radius(20.0, 10.0, 2.0), rel=1e-5)


SPIRAL = 'trajectory={kind="spiral", start_radius_m=20.0, end_radius_m=%s, turns=1.5}'


def test_a_spiral_tighter_than_the_vehicle_turns_is_refused():
    sc = load_scenario("paper", [SPIRAL % "3.0"])  # the paper's fins turn 4.8 m at 1.4 m/s
    with pytest.raises(ValueError, match=r"^trajectory\.end_radius_m=3 \(a tightest turn of "
                                         r"2\.\d+ m\): the vehicle's smallest steady turn"):
        trajectory_of(sc)
    with pytest.raises(ScenarioError, match="only closed paths"):
        load_scenario("paper", [SPIRAL.replace("}", ", laps=2}") % "8.0"])


def test_a_spiral_flies_and_its_envelope_is_at_the_inner_end():
    sc = load_scenario("paper", [SPIRAL % "8.0"])
    traj = trajectory_of(sc)
    env = envelope_check(sc)
    rho = SpiralPath.tightest_radius(20.0, 8.0, 1.5)
    assert env["worst_point"]["s_m"] == pytest.approx(traj.path.length, abs=0.06)
    assert env["worst_point"]["curvature_1_m"] == pytest.approx(1.0 / rho, rel=1e-4)
    out = run_scenario(sc, controllers=("di-pd",))
    assert out.results["di-pd"].status == "ok"
    assert out.metrics["di-pd"]["path_length_m"] == pytest.approx(traj.path.length)
    assert out.metrics["di-pd"]["max_cross_track_error_m"] < 1.0
