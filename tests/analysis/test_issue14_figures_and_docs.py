"""Figures of issue 14 (actuator limits, along/cross-track errors, compare ranking, per-run dots)
and the doctests of the modules it added."""

import doctest
import importlib
import io
import math

import matplotlib.image as mpimg
import numpy as np
import pytest

from auvtrack.analysis.figures import actuator_limits, compare_figures, track_errors
from auvtrack.guidance.trajectory import Trajectory
from auvtrack.simulation.result import SimulationResult


def _result(traj, t, dn, de, config=None):
    pts = np.array([traj.position(float(tk)) for tk in t])
    data = np.column_stack([pts[:, 0] + dn, pts[:, 1] + de])
    return SimulationResult(t, data, ("x_n", "y_e"), ("m", "m"), config=config or {})


def test_track_errors_of_known_offsets():
    traj = Trajectory.circle(4.8, (0.0, 4.8), 1.4, 0.2, -90.0, True, 1)
    t = np.linspace(8.0, 20.0, 25)  # cruise: heading = path tangent
    centre = np.array([0.0, 4.8])
    pts = np.array([traj.position(float(tk)) for tk in t])
    radial = (pts - centre) / 4.8  # outward unit vectors
    d = 0.3
    along, cross = track_errors(_result(traj, t, d * radial[:, 0], d * radial[:, 1]), traj)
    # outward from a clockwise (starboard) circle is to port: cross-track -d, along-track 0
    np.testing.assert_allclose(cross, -d, atol=1e-9)
    np.testing.assert_allclose(along, 0.0, atol=1e-9)
    tangent = np.column_stack([-radial[:, 1], radial[:, 0]])  # clockwise: (n, e) -> (-e, n)
    along, cross = track_errors(_result(traj, t, 0.2 * tangent[:, 0], 0.2 * tangent[:, 1]), traj)
    np.testing.assert_allclose(along, 0.2, atol=1e-9)
    np.testing.assert_allclose(cross, 0.0, atol=1e-9)


def test_actuator_limits_are_the_vehicles():
    from auvtrack.scenarios.config import load_scenario

    sc = load_scenario("paper")
    r = SimulationResult(np.arange(2.0), np.zeros((2, 1)), ("a",), ("-",),
                         config={"scenario": sc.model_dump(mode="json")})
    rudder, shaft = actuator_limits(r)
    assert rudder == pytest.approx(25.0)
    # thrust k_T n^2 balances the drag -X_u|u| U^2 at the top speed 2.6 m/s (Prestero's X_u|u|)
    from auvtrack.simulation.scenario import vehicle_of

    k_t = vehicle_of(sc).thrust_coefficient
    assert shaft == pytest.approx(math.sqrt(1.62 * 2.6 ** 2 / k_t) * 60 / (2 * math.pi), rel=1e-9)


def test_compare_figures_written_and_readable(tmp_path):
    traj = Trajectory.circle(4.8, (0.0, 4.8), 1.4, 0.2, -90.0, True, 1)
    t = np.linspace(0.0, traj.duration, 200)
    results = {}
    for k, name in enumerate(("a", "b", "c")):
        r = _result(traj, t, 0.1 * (k + 1) * np.sin(t), 0.05 * k * np.cos(t))
        data = np.column_stack([r.data, np.zeros((t.size, 2))])
        results[name] = SimulationResult(t, data, ("x_n", "y_e", "rudder_angle", "shaft_speed"),
                                         ("m", "m", "rad", "rad/s"))
    metrics = {n: {"max_abs_error_x_m": 0.1 * (k + 1), "max_abs_error_y_m": 0.1,
                   "max_position_error_m": 0.2 * (k + 1), "rms_position_error_cruise_m": 0.05}
               for k, n in enumerate(results)}
    paths = compare_figures(results, traj, tmp_path, metrics)
    assert {p.name for p in paths} == {"compare_path.png", "compare_metrics.png",
                                       "compare_errors.png", "compare_actuators.png"}
    for p in paths:
        img = mpimg.imread(io.BytesIO(p.read_bytes()), format="png")
        assert img.shape[0] > 300 and img.shape[1] > 300
    # one panel per controller: (1.7 n + 1.2) in high at 110 dpi, n = 3
    assert mpimg.imread(str(tmp_path / "compare_errors.png")).shape[0] == round(6.3 * 110)


@pytest.mark.parametrize("name", ["auvtrack._optional", "auvtrack.simulation.io",
                                  "auvtrack.analysis.figures", "auvtrack.analysis.reproduction",
                                  "auvtrack.analysis.html_report", "auvtrack.analysis.report",
                                  "auvtrack.campaigns.plots", "auvtrack.cli.scenarios",
                                  "auvtrack.envs", "auvtrack.envs.tracking"])
def test_doctests(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS, verbose=False)
    assert res.failed == 0
