"""RK4 convergence order, energy of the inviscid body, and drift in a current."""

import math

import numpy as np
import pytest

from auvtrack.simulation import OpenLoop, Plant, simulate
from auvtrack.vehicles import Remus100Params

P = Remus100Params()
M = 299.0 / 9.81
K_T = 3.86 / (1500 * 2 * math.pi / 60) ** 2


def _final(params, x0, cmd, duration, period, substeps, plant=None):
    plant = plant or Plant(params)
    res = simulate(plant, OpenLoop(lambda t: cmd), x0, duration, period, substeps)
    return res


def test_rk4_converges_with_order_four():
    # A smooth transient into a port turn: rudder already at its command (servo at rest, no
    # rate limit), v > 0 and r < 0 throughout so the |v|, |r| terms stay smooth.
    n = math.sqrt(1.62 * 1.4**2 / K_T)
    delta = math.radians(8.0)
    x0 = np.array([0.0, 0.0, 0.3, 1.4, 0.01, -0.05, n, delta])
    cmd = (n, delta)
    period = 0.2
    ref = _final(P, x0, cmd, 6.0, period, 64)
    assert np.all(ref["v"] > 0) and np.all(ref["r"] < 0)
    errors = []
    for sub in (1, 2, 4):
        res = _final(P, x0, cmd, 6.0, period, sub)
        errors.append(np.max(np.abs(res.data[-1, :6] - ref.data[-1, :6])))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 12) & (ratios < 20)), (errors, ratios)
    orders = np.log2(ratios)
    assert np.all(np.abs(orders - 4) < 0.4)


def _energy(x):
    """1/2 nu^T M nu with M = M_RB + M_A from the table (symmetric: Y_rdot = N_vdot = 1.93)."""
    mass = np.array([[M + 0.93, 0, 0], [0, M + 35.5, -1.93], [0, -1.93, 3.45 + 4.88]])
    nu = x[:, 3:6]
    return 0.5 * np.einsum("ki,ij,kj->k", nu, mass, nu)


def test_energy_of_unforced_undamped_body_is_conserved():
    body = P.inviscid()
    x0 = np.array([0.0, 0.0, 0.0, 1.0, 0.2, 0.3, 0.0, 0.0])
    drifts = []
    for sub in (1, 2):
        res = _final(body, x0, (0.0, 0.0), 20.0, 0.1, sub)
        e = _energy(res.data)
        # the motion is not trivial: energy moves between surge, sway and yaw
        assert np.ptp(res["r"]) > 0.1
        drifts.append(np.max(np.abs(e - e[0])) / e[0])
    assert drifts[0] < 1e-4
    assert drifts[1] < drifts[0] / 8, drifts


def ConstantCurrent(north, east):  # noqa: N802
    from auvtrack.environment.current import CurrentRealisation

    return CurrentRealisation.constant(north, east)


def test_still_vehicle_drifts_exactly_with_the_current():
    plant = Plant(P, current=ConstantCurrent(0.3, -0.2))
    res = _final(P, np.zeros(8), (0.0, 0.0), 30.0, 0.05, 2, plant=plant)
    assert np.all(res.data[:, 2:8] == 0.0)  # no water-relative motion, no rotation
    np.testing.assert_allclose(res["x_n"], 0.3 * res.time, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res["y_e"], -0.2 * res.time, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res["meas_vel_north"], 0.3, rtol=0, atol=1e-15)


def test_vehicle_at_rest_over_ground_is_carried_toward_the_current():
    vc = 0.3
    plant = Plant(P, current=ConstantCurrent(vc, 0.0))
    x0 = np.zeros(8)
    x0[3] = -vc  # at rest relative to the ground: the water flows past from ahead
    res = _final(P, x0, (0.0, 0.0), 60.0, 0.05, 2, plant=plant)
    ground = res["meas_vel_north"]
    assert ground[0] == 0.0
    assert np.all(np.diff(ground) > 0) and np.all(ground < vc)
    # closed form of m11 u' = X_u|u| u|u| from u0 = -Vc: u(t) = u0 / (1 + a |u0| t)
    a = 1.62 / (M + 0.93)
    u_exact = -vc / (1 + a * vc * res.time)
    np.testing.assert_allclose(res["u"], u_exact, rtol=1e-9)
    np.testing.assert_allclose(res["x_n"], vc * res.time - np.log1p(a * vc * res.time) / a,
                               rtol=1e-9, atol=1e-9)
    assert ground[-1] > 0.4 * vc


def test_ground_velocity_measurement_in_a_current_turn():
    # ground velocity = R(psi) nu_r + V_c at every sample, in a turn
    plant = Plant(P, current=ConstantCurrent(-0.1, 0.25))
    n = math.sqrt(1.62 * 1.2**2 / K_T)
    x0 = np.array([0, 0, 0, 1.2, 0, 0, n, 0.0])
    res = simulate(plant, OpenLoop(lambda t: (n, 0.1)), x0, 10.0)
    dxn = np.gradient(res["x_n"], res.time)
    k = slice(5, -5)
    np.testing.assert_allclose(dxn[k], res["meas_vel_north"][k], atol=2e-3)
    assert np.allclose(res["meas_vel_east"] - (np.sin(res["psi"]) * res["u"]
                                               + np.cos(res["psi"]) * res["v"]), 0.25)


@pytest.mark.parametrize("period", [0.05, 0.1])
def test_zero_order_hold_result_independent_of_period_for_constant_input(period):
    # with a constant command, the controller period only sets the log rate
    n = math.sqrt(1.62 * 1.0**2 / K_T)
    x0 = np.array([0, 0, 0, 1.0, 0, 0, n, 0.0])
    a = simulate(Plant(P), OpenLoop(lambda t: (n, 0.05)), x0, 4.0, period, int(round(
        period / 0.025)))
    b = simulate(Plant(P), OpenLoop(lambda t: (n, 0.05)), x0, 4.0, 0.025, 1)
    np.testing.assert_allclose(a.data[-1, :8], b.data[-1, :8], rtol=1e-12, atol=1e-12)
