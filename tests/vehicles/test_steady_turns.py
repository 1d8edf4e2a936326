"""Steady turns: an independent solution of the steady-state equations against the plant.

The reference solution here is written from Prestero's coefficient table
(shared/reference/remus100.md) and the rigid-body equations, without calling any auvtrack code,
then compared with the time-domain turning circle and with auvtrack.vehicles.envelope.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import fsolve

from auvtrack.simulation import Plant
from auvtrack.simulation.maneuvers import _turning_metrics, fit_circle, turning_circle, zigzag
from auvtrack.vehicles import Remus100Params
from auvtrack.vehicles.envelope import (
    NoSteadyTurnError,
    envelope,
    min_feasible_radius,
    steady_turn,
    steady_turn_at_shaft_speed,
    straight_shaft_speed,
)

# ----- independent model: Prestero (2001) horizontal-plane coefficients -----------------------
M = 299.0 / 9.81
C = dict(Xuu=-1.62, Xvr=35.5, Xrr=-1.93, Yvv=-1.31e3, Yrr=0.632, Yuv=-28.6, Yur=5.22,
         Yd=9.64, Nvv=-3.18, Nrr=-94.0, Nuv=-24.0, Nur=-2.00, Nd=-6.15)
K_T = 3.86 / (1500 * 2 * math.pi / 60) ** 2  # thrust law fitted to Table C.9 [N/(rad/s)^2]


def steady_equations(u, v, r, delta, thrust, fin=1.0):
    """Residuals of surge, sway, yaw at u' = v' = r' = 0 (x_g = 0: m(u'-vr)=X, m(v'+ur)=Y)."""
    c = C
    ex = M * v * r + c["Xuu"] * u * abs(u) + c["Xvr"] * v * r + c["Xrr"] * r * r + thrust
    ey = (-M * u * r + c["Yvv"] * v * abs(v) + c["Yrr"] * r * abs(r) + c["Yuv"] * u * v
          + c["Yur"] * u * r + fin * c["Yd"] * u * u * delta)
    en = (c["Nvv"] * v * abs(v) + c["Nrr"] * r * abs(r) + c["Nuv"] * u * v + c["Nur"] * u * r
          + fin * c["Nd"] * u * u * delta)
    return np.array([ex, ey, en])


def reference_turn_fixed_shaft(approach_speed, delta, fin=1.0):
    """(u, v, r) of the steady turn with the approach's shaft speed and the rudder held."""
    n = math.sqrt(-C["Xuu"] * approach_speed**2 / K_T)
    thrust = K_T * n * n
    s = -math.copysign(1.0, delta)  # positive rudder turns to port (N_delta < 0)
    guess = [0.85 * approach_speed, -0.05 * s * approach_speed, 0.15 * s * approach_speed]
    sol, info, ier, msg = fsolve(lambda z: steady_equations(*z, delta, thrust, fin), guess,
                                 full_output=True, xtol=1e-13)
    assert ier == 1, msg
    assert np.max(np.abs(steady_equations(*sol, delta, thrust, fin))) < 1e-9
    assert math.copysign(1.0, sol[2]) == s
    return sol


def reference_turn_at_radius(speed, radius, fin=1.0):
    """(u, v, r, delta, thrust) of the steady circle of radius R at speed U (R > 0: starboard)."""
    r = speed / radius

    def eqs(z):
        beta, delta = z
        return steady_equations(speed * math.cos(beta), speed * math.sin(beta), r, delta, 0.0,
                                fin)[1:]

    (beta, delta), info, ier, msg = fsolve(eqs, [0.0, -0.1 * math.copysign(1, radius)],
                                           full_output=True, xtol=1e-13)
    assert ier == 1, msg
    u, v = speed * math.cos(beta), speed * math.sin(beta)
    thrust = -steady_equations(u, v, r, delta, 0.0, fin)[0]
    return u, v, r, delta, thrust


# ----- time domain against the independent steady state ----------------------------------------
@pytest.mark.parametrize(("rudder_deg", "fin", "limit"), [(13.6, 1.0, 13.6), (-6.0, 1.0, 13.6),
                                                          (25.0, 2.0, 25.0)])
def test_turning_circle_matches_independent_steady_solution(rudder_deg, fin, limit):
    p = Remus100Params().with_fins(fin, limit)
    u, v, r = reference_turn_fixed_shaft(1.4, math.radians(rudder_deg), fin)
    tc = turning_circle(p, rudder_deg, 1.4)
    speed = math.hypot(u, v)
    assert tc["steady_radius_m"] == pytest.approx(speed / abs(r), rel=0.01)
    assert tc["steady_yaw_rate_deg_s"] == pytest.approx(math.degrees(r), rel=0.01)
    assert tc["steady_speed_m_s"] == pytest.approx(speed, rel=0.01)
    assert tc["steady_drift_angle_deg"] == pytest.approx(math.degrees(math.atan2(v, u)), rel=0.01)


def test_steady_turn_solver_matches_independent_solution():
    p = Remus100Params()
    for radius in (4.8, 8.0, -6.0, 20.0):
        u, v, r, delta, thrust = reference_turn_at_radius(1.4, radius)
        t = steady_turn(p, 1.4, radius_m=radius)
        assert t.rudder_rad == pytest.approx(delta, rel=1e-7)
        assert t.sway_speed_m_s == pytest.approx(v, rel=1e-7)
        assert t.thrust_n == pytest.approx(thrust, rel=1e-7)
        assert t.shaft_speed_rad_s == pytest.approx(math.sqrt(thrust / K_T), rel=1e-7)
    n = math.sqrt(-C["Xuu"] * 1.4**2 / K_T)
    u, v, r = reference_turn_fixed_shaft(1.4, math.radians(10.0))
    t = steady_turn_at_shaft_speed(p, n, math.radians(10.0))
    assert (t.surge_speed_m_s, t.sway_speed_m_s, t.yaw_rate_rad_s) == pytest.approx(
        (u, v, r), rel=1e-7)
    assert t.open_loop_stable


@settings(max_examples=25, deadline=None)
@given(radius=st.floats(4.0, 500.0), speed=st.floats(0.3, 2.5),
       starboard=st.booleans())
def test_steady_turn_satisfies_the_independent_equations(radius, speed, starboard):
    radius = radius if starboard else -radius
    t = steady_turn(Remus100Params(), speed, radius_m=radius)
    res = steady_equations(t.surge_speed_m_s, t.sway_speed_m_s, t.yaw_rate_rad_s, t.rudder_rad,
                           t.thrust_n)
    assert np.max(np.abs(res)) < 1e-8 * max(1.0, speed**2)
    assert t.radius_m == pytest.approx(abs(radius), rel=1e-12)
    # every term of the model scales with U^2: rudder and drift do not depend on the speed
    t1 = steady_turn(Remus100Params(), 1.0, radius_m=radius)
    assert t.rudder_rad == pytest.approx(t1.rudder_rad, rel=1e-6, abs=1e-12)
    assert t.thrust_n == pytest.approx(t1.thrust_n * speed**2, rel=1e-6)


def test_fixed_rudder_picks_the_commanded_stable_branch():
    # Small rudder on a yaw-unstable hull: three equilibria; the one returned turns the way the
    # rudder pushes, is stable, and is the fsolve root reached from a guess on that side.
    p = Remus100Params()
    for deg in (0.5, -0.5, 3.0):
        t = steady_turn(p, 1.4, rudder_rad=math.radians(deg))
        assert math.copysign(1, t.yaw_rate_rad_s) == -math.copysign(1, deg)
        assert t.open_loop_stable
        assert t.residual < 1e-9
    # the counter-rudder, unstable wide circle is an equilibrium too, and is reported unstable
    wide = steady_turn(p, 1.4, radius_m=60.0)
    assert wide.rudder_rad > 0 and wide.yaw_rate_rad_s > 0 and not wide.open_loop_stable


def test_steady_turn_arguments_are_validated():
    p = Remus100Params()
    with pytest.raises(ValueError, match="exactly one"):
        steady_turn(p, 1.4)
    with pytest.raises(ValueError, match="exactly one"):
        steady_turn(p, 1.4, radius_m=5.0, rudder_rad=0.1)
    with pytest.raises(ValueError, match="speed_m_s"):
        steady_turn(p, -1.0, radius_m=5.0)
    with pytest.raises(ValueError, match="radius_m"):
        steady_turn(p, 1.0, radius_m=float("nan"))
    with pytest.raises(NoSteadyTurnError):
        steady_turn(p, 1.4, radius_m=0.3)


# ----- envelope ---------------------------------------------------------------------------------
def test_envelope_paper_circle_stock_is_infeasible():
    u, v, r, delta, thrust = reference_turn_at_radius(1.4, 4.8)
    e = envelope(Remus100Params(), 4.8, 1.4)
    assert e.required_rudder_deg == pytest.approx(math.degrees(delta), rel=1e-6)
    assert e.required_rudder_deg == pytest.approx(-25.2, abs=0.1)
    assert e.required_thrust_n == pytest.approx(thrust, rel=1e-6)
    assert e.required_shaft_speed_rpm == pytest.approx(
        math.sqrt(thrust / K_T) * 60 / (2 * math.pi), rel=1e-6)
    assert e.yaw_rate_deg_s == pytest.approx(16.71, abs=0.01)
    assert not e.feasible
    assert len(e.reasons) == 1 and "rudder" in e.reasons[0] and "13.6" in e.reasons[0]


def test_envelope_paper_circle_with_declared_fins_is_feasible():
    u, v, r, delta, thrust = reference_turn_at_radius(1.4, 4.8, fin=2.0)
    e = envelope(Remus100Params.paper_fins(), 4.8, 1.4)
    assert e.required_rudder_deg == pytest.approx(math.degrees(delta), rel=1e-6)
    assert e.required_rudder_deg == pytest.approx(-12.6, abs=0.1)
    assert e.feasible and e.reasons == []
    assert e.min_feasible_radius_m < 4.8


def test_envelope_eight_metre_circle_stock():
    e = envelope(Remus100Params(), 8.0, 1.4)
    assert e.required_rudder_deg == pytest.approx(-5.67, abs=0.01)
    assert e.feasible
    port = envelope(Remus100Params(), -8.0, 1.4)
    assert port.required_rudder_deg == pytest.approx(-e.required_rudder_deg, rel=1e-9)
    assert port.turn_direction == "port"


def test_envelope_reasons_speed_thrust_and_no_solution():
    p = Remus100Params()
    slow = envelope(p, 10.0, 0.1)
    assert not slow.feasible and any("speed" in s and "0.25" in s for s in slow.reasons)
    fast = envelope(p, 10.0, 2.6)  # the turn's extra drag needs more than the top-speed thrust
    assert not fast.feasible and any("thrust" in s for s in fast.reasons)
    assert fast.min_feasible_radius_m is None
    tight = envelope(p, 0.3, 1.4)
    assert not tight.feasible and tight.required_rudder_deg is None
    assert any("no steady solution" in s for s in tight.reasons)
    import json

    json.loads(json.dumps(tight.to_dict(), allow_nan=False))
    for bad in ({"radius_m": 0.0, "speed_m_s": 1.0}, {"radius_m": 5.0, "speed_m_s": 0.0},
                {"radius_m": 5.0, "speed_m_s": float("inf")}):
        with pytest.raises(ValueError):
            envelope(p, **bad)


def test_envelope_agrees_with_turning_circle_steady_state():
    p = Remus100Params()
    tc = turning_circle(p, 10.0, 1.4)
    # 10 deg rudder turns to port: a negative (port) radius at the turn's own steady speed
    e = envelope(p, -tc["steady_radius_m"], tc["steady_speed_m_s"])
    assert e.required_rudder_deg == pytest.approx(10.0, rel=0.01)
    thrust_held = K_T * straight_shaft_speed(p, 1.4) ** 2
    assert e.required_thrust_n == pytest.approx(thrust_held, rel=0.01)
    assert e.feasible


@pytest.mark.parametrize("params", [Remus100Params(), Remus100Params.paper_fins()])
def test_min_feasible_radius_is_the_limit_rudder_circle(params):
    r_min = min_feasible_radius(params, 1.4)
    at = envelope(params, r_min * (1 + 1e-4), 1.4)
    inside = envelope(params, r_min * (1 - 1e-3), 1.4)
    assert at.feasible and not inside.feasible
    assert abs(at.required_rudder_deg) == pytest.approx(params.rudder_limit_deg, rel=1e-3)
    # the same circle in the time domain: full rudder, approach at 1.4 m/s (the radius of this
    # model does not depend on speed: every term scales with U^2)
    tc = turning_circle(params, -params.rudder_limit_deg, 1.4)
    assert tc["steady_radius_m"] == pytest.approx(r_min, rel=0.01)
    assert at.min_feasible_radius_m == pytest.approx(r_min, rel=1e-9)


# ----- manoeuvre definitions --------------------------------------------------------------------
def _synthetic_track(radius, sign):
    """Straight north to (0, 0) at t = 5 s, then an exact circle (instant turn) at 1 m/s."""
    from auvtrack.simulation import SimulationResult

    t = np.arange(0, 5 + 3 * 2 * math.pi * radius, 0.01)
    th = np.clip(t - 5.0, 0, None) / radius
    xn = np.where(t < 5, t - 5.0, radius * np.sin(th))
    ye = sign * radius * (1 - np.cos(th))
    psi = sign * th
    r = np.where(t < 5, 0.0, sign / radius)
    cols = {"x_n": xn, "y_e": ye, "psi": psi, "u": np.ones_like(t), "v": np.zeros_like(t),
            "r": r, "meas_vel_north": np.cos(psi), "meas_vel_east": np.sin(psi)}
    k_exec = int(np.searchsorted(t, 5.0 - 1e-9))
    return SimulationResult(t, np.column_stack(list(cols.values())), tuple(cols),
                            ("",) * len(cols)), k_exec


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_turning_metrics_definitions_on_an_exact_circle(sign):
    res, k_exec = _synthetic_track(5.0, sign)
    m = _turning_metrics(res, k_exec, sign)
    assert m["advance_m"] == pytest.approx(5.0, abs=1e-3)
    assert m["transfer_m"] == pytest.approx(5.0, abs=1e-3)
    assert m["tactical_diameter_m"] == pytest.approx(10.0, abs=1e-3)
    assert m["steady_radius_m"] == pytest.approx(5.0, rel=1e-9)
    assert m["time_to_90_s"] == pytest.approx(5.0 * math.pi / 2, abs=1e-3)
    assert fit_circle(np.array([1.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))[2] == (
        pytest.approx(1.0))


def test_turning_circle_is_mirror_symmetric():
    p = Remus100Params()
    a = turning_circle(p, 13.6, 1.4)
    b = turning_circle(p, -13.6, 1.4)
    assert a["turn_direction"] == "port" and b["turn_direction"] == "starboard"
    for key in ("advance_m", "transfer_m", "tactical_diameter_m", "steady_radius_m"):
        assert a[key] == pytest.approx(b[key], rel=1e-9)
    assert a["steady_yaw_rate_deg_s"] == pytest.approx(-b["steady_yaw_rate_deg_s"], rel=1e-9)
    # the circle of a starboard turn lies east of a northbound approach
    assert b["steady_circle_centre_ne_m"][1] > 0 > a["steady_circle_centre_ne_m"][1]
    assert a["advance_m"] > a["steady_radius_m"]
    # the initial kick outward shifts the circle a little: tactical diameter ~ steady diameter
    assert a["tactical_diameter_m"] == pytest.approx(2 * a["steady_radius_m"], rel=0.05)


def _ConstantCurrent(vn, ve):  # noqa: N802 - a constant current as a realisation
    from auvtrack.environment.current import CurrentRealisation

    return CurrentRealisation.constant(vn, ve)


def test_turning_circle_in_a_current_measures_the_water_relative_circle():
    p = Remus100Params()
    still = turning_circle(p, 13.6, 1.4)
    drift = turning_circle(p, 13.6, 1.4, plant=Plant(p, current=_ConstantCurrent(0.2, -0.1)))
    assert drift["steady_radius_m"] == pytest.approx(still["steady_radius_m"], rel=1e-6)
    assert drift["steady_yaw_rate_deg_s"] == pytest.approx(still["steady_yaw_rate_deg_s"],
                                                           rel=1e-9)
    with pytest.raises(ValueError, match="plant.vehicle"):
        turning_circle(p, 10.0, 1.4, plant=Plant(Remus100Params.paper_fins()))


def test_zigzag_reverses_at_the_heading_and_reports_overshoots():
    p = Remus100Params()
    zz = zigzag(p, 10.0, 10.0, 1.4)
    res = zz["result"]
    h = math.radians(10.0)
    change = -(np.unwrap(res["psi"]) - res["psi"][100])  # 10 deg rudder turns to port
    rev = [int(round(t / 0.05)) for t in zz["reversal_times_s"]]
    assert len(rev) >= 3
    cmd = res["rudder_angle_cmd"]
    for i, k in enumerate(rev[:4]):
        side = 1 if i % 2 == 0 else -1  # the rudder leaves +D at even reversals
        assert side * change[k - 1] < h <= side * change[k] + 1e-12
        assert cmd[k] == pytest.approx(-side * math.radians(10.0))
    first = math.degrees(change[rev[0]:rev[1] + 1].max() - h)
    second = math.degrees(-change[rev[1]:rev[2] + 1].min() - h)
    assert zz["first_overshoot_deg"] == pytest.approx(first, rel=1e-12)
    assert zz["second_overshoot_deg"] == pytest.approx(second, rel=1e-12)
    assert 0 < zz["first_overshoot_deg"] < 20 and 0 < zz["second_overshoot_deg"] < 20
    assert 0 < zz["initial_turning_time_s"] <= zz["reversal_times_s"][0] - 5.0 + 1e-9


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"rudder_deg": 20.0, "speed_m_s": 1.4}, "rudder limit"),
    ({"rudder_deg": 0.0, "speed_m_s": 1.4}, "non-zero"),
    ({"rudder_deg": 10.0, "speed_m_s": 0.0}, "speed_m_s"),
    ({"rudder_deg": 10.0, "speed_m_s": 3.0}, "top speed"),
])
def test_maneuver_arguments_are_validated(kwargs, match):
    with pytest.raises(ValueError, match=match):
        turning_circle(Remus100Params(), **kwargs)
    with pytest.raises(ValueError, match=match):
        zigzag(Remus100Params(), heading_deg=10.0, **kwargs)
    with pytest.raises(ValueError, match="heading_deg"):
        zigzag(Remus100Params(), 10.0, 0.0, 1.4)
