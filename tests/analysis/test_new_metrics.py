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


def _trapezoid_error(df_a, df_b):
    """Trapezoid rule minus the integral of a polynomial of degree <= 3 with derivative df_a,
    df_b at the ends (Euler-Maclaurin: h^2 / 12 (f'(b) - f'(a)), nothing more)."""
    return DT * DT / 12 * (df_b - df_a)


@pytest.mark.parametrize("alpha, beta", [(0.3, 0.0), (0.1, 0.02)])
def test_ise_and_itae_of_a_constant_and_a_ramp(alpha, beta):
    m = metrics_of(lambda t: alpha + beta * (t - T_C))
    a, b = FIRST - T_C, LAST - T_C  # tau at the first and last cruise sample
    # ISE: f = (alpha + beta tau)^2, f' = 2 beta (alpha + beta tau)
    ise = (alpha * alpha * (b - a) + alpha * beta * (b * b - a * a) + beta * beta * (b**3 - a**3) / 3
           + _trapezoid_error(2 * beta * (alpha + beta * a), 2 * beta * (alpha + beta * b)))
    assert m["ise_position_m2_s"] == pytest.approx(ise, rel=1e-12)
    # ITAE: f = tau (alpha + beta tau), f' = alpha + 2 beta tau; tau from the cruise start
    itae = (alpha * (b * b - a * a) / 2 + beta * (b**3 - a**3) / 3
            + _trapezoid_error(alpha + 2 * beta * a, alpha + 2 * beta * b))
    assert m["itae_position_m_s2"] == pytest.approx(itae, rel=1e-12)


def test_integrals_of_a_sinusoid_converge_to_the_closed_form():
    w = 2 * math.pi / 3.0  # e = 0.2 + 0.1 sin(w t) > 0
    m = metrics_of(lambda t: 0.2 + 0.1 * np.sin(w * t))
    a, b = FIRST, LAST
    iae = 0.2 * (b - a) - 0.1 / w * (math.cos(w * b) - math.cos(w * a))
    ise = (0.04 * (b - a) - 0.04 / w * (math.cos(w * b) - math.cos(w * a))
           + 0.01 * ((b - a) / 2 - (math.sin(2 * w * b) - math.sin(2 * w * a)) / (4 * w)))
    # the trapezoid rule's error is O(h^2 |f''| T / 12) < 1e-4 relative here
    assert m["iae_position_m_s"] == pytest.approx(iae, rel=1e-4)
    assert m["ise_position_m2_s"] == pytest.approx(ise, rel=1e-4)


def test_rudder_total_variation_of_a_sinusoid_sampled_at_its_extrema():
    amp, quarter = math.radians(12.0), 10  # a quarter period is 10 samples: extrema are samples
    m = metrics_of(lambda t: 0.0, rudder=lambda t: amp * np.sin(
        math.pi / 2 * np.round((t - T0) / DT) / quarter))
    n = T.size
    q = (n - 1) // quarter  # whole quarter periods: each one changes the angle by amp
    k = np.arange(q * quarter, n)  # then the last, monotone piece
    tail = abs(math.sin(math.pi / 2 * k[-1] / quarter) - math.sin(math.pi / 2 * k[0] / quarter))
    assert m["rudder_total_variation_deg"] == pytest.approx(math.degrees(amp * (q + tail)),
                                                            rel=1e-12)


def test_shaft_total_variation_of_a_triangle():
    up, down = T[60], T[200]  # 50 -> 150 rad/s at `up`, then down to 100 rad/s at `down`
    m = metrics_of(lambda t: 0.0, shaft=lambda t: np.interp(t, [T[0], up, down],
                                                            [50.0, 150.0, 100.0]))
    assert m["shaft_total_variation_rpm"] == pytest.approx((100.0 + 50.0) * 60 / (2 * math.pi),
                                                           rel=1e-12)


def test_propulsion_energy_of_known_shaft_speeds_and_surge_speeds():
    from auvtrack.simulation.scenario import vehicle_of

    kt = vehicle_of(load_scenario("paper")).thrust_coefficient  # thrust k_T n|n| [N]
    a, b = T[0], T[-1]
    m = metrics_of(lambda t: 0.0, shaft=lambda t: np.full_like(t, 100.0),
                   u=lambda t: np.full_like(t, 1.2))
    assert m["propulsion_energy_j"] == pytest.approx(kt * 100.0**2 * 1.2 * (b - a), rel=1e-12)
    # astern: negative thrust, a ramp of u (exact under the trapezoid rule)
    m = metrics_of(lambda t: 0.0, shaft=lambda t: np.full_like(t, -80.0),
                   u=lambda t: 0.5 + 0.1 * t)
    want = -kt * 80.0**2 * (0.5 * (b - a) + 0.05 * (b * b - a * a))
    assert m["propulsion_energy_j"] == pytest.approx(want, rel=1e-12)
    # a ramp of the shaft speed n = c t: power kt c^2 u t^2, a quadratic
    c, u0 = 9.0, 0.8
    m = metrics_of(lambda t: 0.0, shaft=lambda t: c * t, u=lambda t: np.full_like(t, u0))
    k = kt * c * c * u0
    want = k * (b**3 - a**3) / 3 + _trapezoid_error(2 * k * a, 2 * k * b)
    assert m["propulsion_energy_j"] == pytest.approx(want, rel=1e-12)
    assert math.isnan(run_metrics_without_a_scenario()["propulsion_energy_j"])


def run_metrics_without_a_scenario():
    from auvtrack.analysis.metrics import compute_metrics

    zero = np.zeros_like(T)
    rows = TRAJ.sample(T)
    labels = ("x_n", "y_e", "psi", "u", "shaft_speed", "rudder_angle")
    res = SimulationResult(T, np.column_stack([rows[:, 0], rows[:, 1], zero, zero + 1.0,
                                               zero + 50.0, zero]), labels, ("-",) * 6)
    return compute_metrics(res, TRAJ)


def test_every_controller_reports_them_in_metrics_json(tmp_path):
    import json

    from auvtrack.analysis.report import write_run
    from auvtrack.analysis.runs import run_scenario

    new = ("iae_position_m_s", "ise_position_m2_s", "itae_position_m_s2",
           "rudder_total_variation_deg", "shaft_total_variation_rpm", "propulsion_energy_j")
    out = run_scenario(load_scenario("line"), controllers=("di-pd", "pid"))
    write_run(out, tmp_path, figures=False)
    doc = json.loads((tmp_path / "metrics.json").read_text())["controllers"]
    for c in ("di-pd", "pid"):
        assert all(math.isfinite(doc[c][k]) and doc[c][k] > 0 for k in new), doc[c]
