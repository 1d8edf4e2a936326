"""The integral and actuator metrics against hand computations on known signals, through
``analysis.runs.run_metrics`` (what every metrics.json and campaign row holds).

The run is synthetic: the plan of a circle flown with a chosen error e(t) to the east of the
planned position. The samples are offset from the phase boundaries, so the cruise samples are
those from the first grid time after the acceleration to the last before the deceleration."""

import math

import numpy as np
import pytest

from auvtrack.analysis.runs import run_metrics
from auvtrack.guidance.trajectory import Trajectory
from auvtrack.scenarios.config import load_scenario
from auvtrack.simulation.result import SimulationResult

R, V, A = 2.0, 1.0, 0.5  # circle radius [m], cruise speed [m/s], acceleration [m/s^2]
DT, T0 = 0.05, 0.01  # sample period, first sample [s]
T_C = V / A  # the cruise phase starts (closed form of the trapezoidal profile)
T_D = T_C + (2 * math.pi * R - V * V / A) / V  # ... and ends
TRAJ = Trajectory.circle(R, (0.0, R), V, A, laps=1)
T = T0 + DT * np.arange(int((TRAJ.duration + 1.0) / DT))
FIRST = T0 + DT * math.ceil((T_C - T0) / DT)  # first and last cruise sample
LAST = T0 + DT * math.floor((T_D - T0) / DT)


def metrics_of(error, rudder=None, shaft=None, u=None):
    """run_metrics of the circle flown with position error ``error(t)`` [m] (to the east)."""
    rows = TRAJ.sample(T)
    zero = np.zeros_like(T)
    cols = {"x_n": rows[:, 0], "y_e": rows[:, 1] + error(T), "psi": zero,
            "u": zero if u is None else u(T), "shaft_speed": zero if shaft is None else shaft(T),
            "rudder_angle": zero if rudder is None else rudder(T)}
    res = SimulationResult(T, np.column_stack(list(cols.values())), tuple(cols), ("-",) * 6)
    return run_metrics(res, TRAJ, load_scenario("paper"))


def test_the_cruise_samples_are_the_closed_form_ones():
    assert abs(TRAJ.profile.accel_time - T_C) < 1e-12 and FIRST > T_C and LAST < T_D
    assert np.isclose(T, FIRST).sum() == 1 and np.isclose(T, LAST).sum() == 1


@pytest.mark.parametrize("alpha, beta", [(0.3, 0.0), (0.1, 0.02)])
def test_iae_of_a_constant_and_a_ramp(alpha, beta):
    m = metrics_of(lambda t: alpha + beta * (t - T_C))
    # the integral of alpha + beta (t - T_C) from FIRST to LAST (the trapezoid rule is exact)
    want = alpha * (LAST - FIRST) + beta / 2 * ((LAST - T_C) ** 2 - (FIRST - T_C) ** 2)
    assert m["iae_position_m_s"] == pytest.approx(want, rel=1e-12)
