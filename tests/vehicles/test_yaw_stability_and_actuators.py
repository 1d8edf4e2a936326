"""Open-loop yaw instability, a closed-loop heading PD, and the actuator models."""

import math
from pathlib import Path

import numpy as np
import pytest

from auvtrack.simulation import OpenLoop, Plant, simulate
from auvtrack.vehicles import Remus100Params, dynamics

P = Remus100Params()
M = 299.0 / 9.81
K_T = 3.86 / (1500 * 2 * math.pi / 60) ** 2


def n_for(speed):
    """Straight-line shaft speed from the table: k_T n^2 = 1.62 U^2."""
    return math.sqrt(1.62 * speed**2 / K_T)


def straight(speed, **overrides):
    x = np.zeros(8)
    x[3], x[6] = speed, n_for(speed)
    for k, v in overrides.items():
        x[{"psi": 2, "v": 4, "r": 5, "rudder": 7}[k]] = v
    return x


# ----- yaw stability -----------------------------------------------------------------------------
def test_straight_running_is_unstable_in_yaw():
    speed = 1.5
    x0 = straight(speed)
    cmd = np.array([x0[6], 0.0])
    jac = np.empty((8, 8))
    for j in range(8):
        h = 1e-7 * max(1.0, abs(x0[j]))
        e = np.zeros(8)
        e[j] = h
        jac[:, j] = (dynamics(0, x0 + e, cmd, P) - dynamics(0, x0 - e, cmd, P)) / (2 * h)
    eig = np.linalg.eigvals(jac)
    assert eig.real.max() > 0.1
    # independently: the linear sway-yaw matrices from the table, (M_RB + M_A)^-1 D_lin
    mass = np.array([[M + 35.5, -1.93], [-1.93, 3.45 + 4.88]])
    lin = np.array([[-28.6 * speed, (5.22 - M) * speed], [-24.0 * speed, -2.00 * speed]])
    eig_ref = np.linalg.eigvals(np.linalg.solve(mass, lin))
    assert eig_ref.real.max() > 0
    assert np.sort(eig.real)[-1] == pytest.approx(np.sort(eig_ref.real)[-1], rel=1e-5)


def test_tiny_yaw_perturbation_grows_open_loop():
    x0 = straight(1.5, r=1e-5)
    res = simulate(Plant(P), OpenLoop(lambda t: (n_for(1.5), 0.0)), x0, 10.0)
    r = np.abs(res["r"])
    assert r[-1] > 100 * r[0]
    assert abs(res["psi"][-1]) > math.radians(1.0)


class HeadingPD:
    """Rudder from heading error and yaw rate; a positive rudder turns to port here."""

    output_labels = ("heading_error",)
    output_units = ("rad",)

    def __init__(self, psi_ref, shaft, kp=1.5, kd=1.0, limit=0.2374):  # 13.6 deg
        self.psi_ref, self.shaft, self.kp, self.kd, self.limit = psi_ref, shaft, kp, kd, limit

    def initial_state(self, t0, y0):
        return None

    def update(self, t, y, state):
        err = math.remainder(self.psi_ref - y[2], 2 * math.pi)
        rudder = float(np.clip(-(self.kp * err - self.kd * y[5]), -self.limit, self.limit))
        return np.array([self.shaft, rudder]), None, np.array([err])


def test_heading_pd_holds_course():
    x0 = straight(1.5, psi=math.radians(15.0), r=0.05)
    res = simulate(Plant(P), HeadingPD(0.0, n_for(1.5)), x0, 40.0)
    err = np.abs(res["heading_error"])
    late = res.time > 30.0
    assert err[late].max() < math.radians(0.1)
    assert np.abs(res["r"][late]).max() < 1e-3
    assert res["u"][-1] == pytest.approx(1.5, rel=1e-3)
    # and the same start without the loop does not hold course
    free = simulate(Plant(P), OpenLoop(lambda t: (n_for(1.5), 0.0)), x0, 40.0)
    assert abs(math.remainder(free["psi"][-1], 2 * math.pi)) > math.radians(30)


# ----- actuators ---------------------------------------------------------------------------------
def run_cmd(x0, cmd, duration, period=0.01, params=P):
    return simulate(Plant(params), OpenLoop(lambda t: cmd), x0, duration, period, 2)


def test_rudder_angle_limit():
    res = run_cmd(straight(1.0), (n_for(1.0), math.radians(40)), 2.0)
    d = res["rudder_angle"]
    assert d.max() <= P.rudder_limit * (1 + 1e-12)
    assert d[-1] == pytest.approx(P.rudder_limit, rel=1e-6)
    res = run_cmd(straight(1.0), (n_for(1.0), -math.radians(40)), 2.0,
                  params=Remus100Params.paper_fins())
    assert res["rudder_angle"][-1] == pytest.approx(-math.radians(25.0), rel=1e-6)


def test_rudder_rate_limit():
    res = run_cmd(straight(1.0), (n_for(1.0), P.rudder_limit), 1.0)
    d, t = res["rudder_angle"], res.time
    rate = np.diff(d) / np.diff(t)
    assert rate.max() <= P.rudder_rate_limit * (1 + 1e-9)
    # while the lag would ask for more than 40 deg/s the rudder moves at exactly 40 deg/s:
    # (13.6 - delta)/0.1 > 40 while delta < 9.6 deg, i.e. for t < 0.24 s
    k = int(np.searchsorted(t, 0.2))
    assert math.degrees(d[k]) == pytest.approx(40.0 * t[k], rel=1e-9)


def test_low_speed_rudder_rate_limit_against_a_hand_computation(tmp_path):
    from auvtrack.vehicles import VehicleFileError, load_vehicle

    slow = Remus100Params(rudder_rate_limit_low_speed_deg_s=10.0, low_speed_m_s=0.5)
    cmd = np.array([0.0, math.radians(10.0)])  # the lag asks for 100 deg/s: rate-limited
    for u, limit_deg_s in ((0.3, 10.0), (-0.3, 10.0), (0.5, 40.0), (1.0, 40.0)):
        x = straight(0.0)
        x[3] = u
        assert dynamics(0.0, x, cmd, slow)[7] == math.radians(limit_deg_s), u
        assert dynamics(0.0, x, -cmd, slow)[7] == -math.radians(limit_deg_s), u
    # flown: at u = 0.3 m/s (no thrust, u decays but stays < 0.5) the rudder ramps at exactly
    # 10 deg/s, so after 0.5 s it stands at 5 deg (the lag would give 100 deg/s)
    res = run_cmd(straight(0.3), (0.0, math.radians(10.0)), 0.5, params=slow)
    assert res["u"].max() < 0.5
    assert math.degrees(res["rudder_angle"][-1]) == pytest.approx(5.0, rel=1e-12)
    # the shipped default (low_speed_m_s = 0) never applies it: the same run as before
    x = straight(0.3)
    assert np.array_equal(dynamics(0.0, x, cmd, P), dynamics(0.0, x, cmd,
                          Remus100Params(rudder_rate_limit_low_speed_deg_s=1.0)))
    # a vehicle file may set it, or leave it out (then none)
    text = (Path(__file__).parents[2] / "src/auvtrack/vehicles/remus100.toml").read_text()
    mine = tmp_path / "slow.toml"
    mine.write_text(text.replace("low_speed_m_s = 0.0", "low_speed_m_s = 0.5").replace(
        "rudder_rate_limit_low_speed_deg_s = 40.0", "rudder_rate_limit_low_speed_deg_s = 10.0"))
    assert load_vehicle(mine).record == slow.record
    old = tmp_path / "old.toml"
    old.write_text("\n".join(ln for ln in text.splitlines() if "low_speed" not in ln))
    assert load_vehicle(old).low_speed_m_s == 0.0
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("low_speed_m_s = 0.0", "low_speed_m_s = -1.0"))
    with pytest.raises(VehicleFileError, match=r"actuators\.low_speed_m_s must be >= 0, got -1\.0"):
        load_vehicle(bad)


def test_rudder_first_order_lag():
    # a 1 deg step: the lag's initial rate 10 deg/s is under the rate limit
    step = math.radians(1.0)
    res = run_cmd(straight(1.0), (n_for(1.0), step), 1.0)
    t, d = res.time, res["rudder_angle"]
    expected = step * (1 - np.exp(-t / 0.1))
    assert np.max(np.abs(d - expected)) < 1e-6 * step
    k = int(np.searchsorted(t, 0.1))
    assert d[k] / step == pytest.approx(1 - math.exp(-1), rel=1e-6)


def test_shaft_first_order_lag_and_limit():
    n0, n1 = n_for(1.0), n_for(1.2)
    res = run_cmd(straight(1.0), (n1, 0.0), 1.5)
    t, n = res.time, res["shaft_speed"]
    assert np.max(np.abs(n - (n1 + (n0 - n1) * np.exp(-t / 0.3)))) < 1e-6 * n1
    sat = run_cmd(straight(1.0), (1e4, 0.0), 3.0)
    n_max = math.sqrt(1.62 * 2.6**2 / K_T)
    assert sat["shaft_speed"].max() <= n_max * (1 + 1e-12)
    assert sat["shaft_speed"][-1] == pytest.approx(n_max, rel=1e-4)
    assert P.max_shaft_speed == pytest.approx(n_max, rel=1e-12)


def test_max_shaft_speed_gives_the_top_speed():
    x0 = straight(2.4)
    x0[6] = n_for(2.6)
    res = simulate(Plant(P), OpenLoop(lambda t: (1e4, 0.0)), x0, 60.0, 0.1, 2)
    assert res["u"][-1] == pytest.approx(2.6, rel=1e-5)
    assert res["u"].max() <= 2.6 * (1 + 1e-9)
