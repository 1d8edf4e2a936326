"""The built-in NMPC (auvtrack.control.mpc): its CasADi model against the plant's compiled
right-hand side, the servo inversion against the servo integrated, the offset-free estimate
against M^-1 tau, and the loop's bookkeeping (failures, overruns, computation delay)."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

casadi = pytest.importorskip("casadi")

from auvtrack.cli import main  # noqa: E402
from auvtrack.control import mpc as M  # noqa: E402
from auvtrack.control.nominal import ModelErrors  # noqa: E402
from auvtrack.guidance.paths import LinePath  # noqa: E402
from auvtrack.guidance.trajectory import Trajectory  # noqa: E402
from auvtrack.scenarios.config import ScenarioError, load_scenario  # noqa: E402
from auvtrack.simulation.loop import simulate  # noqa: E402
from auvtrack.simulation.plant import Plant  # noqa: E402
from auvtrack.vehicles.remus100 import Remus100Params, dynamics_kernel  # noqa: E402

VEHICLES = [Remus100Params(), Remus100Params.paper_fins(),
            M.nominal_vehicle(Remus100Params.paper_fins(), ModelErrors(-0.6, -0.5, 0.6)),
            M.nominal_vehicle(Remus100Params(), ModelErrors(), coupling=True)]


@pytest.mark.parametrize("vehicle", VEHICLES, ids=lambda p: p.name)
def test_the_casadi_model_is_the_plants_compiled_right_hand_side(vehicle):
    """At random states, commands beyond the limits included, and currents."""
    f = M.rhs_function("servo")
    vp = M.vehicle_vector(vehicle.record)
    rng = np.random.default_rng(7)
    lo = [-50, -50, -7, -0.5, -0.6, -1.0, -400, -0.8]
    hi = [50, 50, 7, 2.8, 0.6, 1.0, 400, 0.8]
    out = np.empty(8)
    for _ in range(300):
        x = rng.uniform(lo, hi)
        cmd = rng.uniform([-500, -1.2], [500, 1.2])
        cur = rng.uniform(-0.5, 0.5, 2)
        dynamics_kernel(x, cmd, vehicle.record, cur[0], cur[1], 0.0, 0.0, 0.0, out)
        got = np.asarray(f(x, cmd, vp, cur, np.zeros(3))).ravel()
        np.testing.assert_allclose(got, out, rtol=1e-12, atol=1e-12)


def test_the_nlp_model_takes_the_rudder_rate_and_an_acceleration_error():
    """Rudder mode ``rate``: the same hull, the rate as given; ``accel`` adds to u', v', r'."""
    p = Remus100Params.paper_fins()
    f = M.rhs_function("rate")
    vp = M.vehicle_vector(p.record)
    rng = np.random.default_rng(3)
    out = np.empty(8)
    for _ in range(100):
        x = rng.uniform([-5, -5, -3, 0, -0.3, -0.5, 0, -0.4], [5, 5, 3, 2, 0.3, 0.5, 250, 0.4])
        n_cmd, rate, acc = rng.uniform(0, 250), rng.uniform(-0.6, 0.6), rng.normal(size=3)
        dynamics_kernel(x, np.array([n_cmd, 0.0]), p.record, 0.1, -0.2, 0.0, 0.0, 0.0, out)
        got = np.asarray(f(x, [n_cmd, rate], vp, [0.1, -0.2], acc)).ravel()
        np.testing.assert_allclose(got[:7], out[:7] + np.r_[0, 0, 0, acc, 0], rtol=1e-12,
                                   atol=1e-12)
        assert got[7] == rate


def _servo_end(delta0: float, cmd: float, period: float, rec, steps: int = 4000) -> float:
    """The plant's rudder after ``period`` with ``cmd`` held: its kernel, fine RK4."""
    x = np.zeros(8)
    x[3], x[7] = 1.0, delta0
    out = np.empty(8)

    def rate(d):
        x[7] = d
        dynamics_kernel(x, np.array([0.0, cmd]), rec, 0.0, 0.0, 0.0, 0.0, 0.0, out)
        return out[7]

    h, d = period / steps, delta0
    for _ in range(steps):
        k1 = rate(d)
        k2 = rate(d + 0.5 * h * k1)
        k3 = rate(d + 0.5 * h * k2)
        k4 = rate(d + h * k3)
        d += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return d


@pytest.mark.parametrize("step_deg", [0.3, -1.0, 1.5, 1.9, -1.99])
def test_the_servo_command_takes_the_servo_to_the_planned_angle(step_deg):
    rec = Remus100Params.paper_fins().record
    period = 0.05  # the rate limit (40 deg/s) allows 2 deg in one period
    delta0 = math.radians(5.0)
    target = delta0 + math.radians(step_deg)
    cmd = M.servo_command(delta0, target, period, rec)
    assert _servo_end(delta0, cmd, period, rec) == pytest.approx(target, abs=1e-7)


def test_the_servo_command_beyond_the_rate_limit_runs_the_servo_at_its_rate():
    rec = Remus100Params.paper_fins().record
    cmd = M.servo_command(0.0, math.radians(10.0), 0.05, rec)
    assert _servo_end(0.0, cmd, 0.05, rec) == pytest.approx(rec.rudder_rate * 0.05, abs=1e-7)
    assert M.servo_command(0.4, 0.6, 0.05, rec) == rec.rudder_limit  # clipped to the stop


def test_the_nominal_vehicle_carries_the_declared_errors():
    p = Remus100Params.paper_fins()
    q = M.nominal_vehicle(p, ModelErrors(damping=-0.5, added_mass=0.2, rudder=0.4))
    assert q.y_vv == pytest.approx(0.5 * p.y_vv) and q.n_ur == pytest.approx(0.5 * p.n_ur)
    assert q.y_vdot == pytest.approx(1.2 * p.y_vdot) and q.n_rdot == pytest.approx(1.2 * p.n_rdot)
    assert q.fin_lift_scale == pytest.approx(2.8)
    assert (q.n_uv, q.n_vv, q.n_vdot) == (0.0, 0.0, 0.0)  # no sway-yaw coupling declared
    assert q.max_shaft_speed == pytest.approx(p.max_shaft_speed)  # the same propeller
    c = M.nominal_vehicle(p, ModelErrors(damping=-0.5), coupling=True)
    assert c.n_uv == pytest.approx(0.5 * p.n_uv) and c.n_vdot == pytest.approx(0.7 * p.n_vdot)


@pytest.mark.parametrize("kw, message", [
    ({"horizon_s": 0.0}, "controller.mpc.horizon_s must be a finite number > 0, got 0.0"),
    ({"step_s": 7.0}, "controller.mpc.step_s=7.0 must not exceed controller.mpc.horizon_s=6.0"),
    ({"max_iter": 2.5}, "controller.mpc.max_iter must be an integer > 0, got 2.5"),
    ({"solver": "snopt"}, "controller.mpc.solver must be one of sqp, ipopt, got 'snopt'"),
    ({"cross_weight": -1.0}, "controller.mpc.cross_weight must be a finite number >= 0"),
    ({"real_time_iteration": True, "solver": "ipopt"}, "needs solver = \"sqp\""),
])
def test_bad_settings_are_one_line_errors(kw, message):
    with pytest.raises(ValueError) as exc:
        M.MPCParams(**kw)
    assert message in str(exc.value) and "\n" not in str(exc.value)


def test_the_scenario_section_validates_and_fills_the_defaults():
    sc = load_scenario("paper", ["controller.mpc.horizon_s=4.5"])
    assert sc.controller.mpc.params() == M.MPCParams(horizon_s=4.5)
    with pytest.raises(ScenarioError, match="controller.mpc.step_s=7.0 must not exceed"):
        load_scenario("paper", ["controller.mpc.step_s=7.0"])
    with pytest.raises(ScenarioError, match=r"controller.mpc.solver='x'"):
        load_scenario("paper", ['controller.mpc.solver="x"'])


# ----- the controller in the loop ------------------------------------------------------------
LINE = Trajectory.along(LinePath((0.0, 0.0), 0.0, 12.0), 1.0, 0.25)
SHORT = M.MPCParams(horizon_s=1.0, step_s=0.1)


def _meas(x: np.ndarray) -> np.ndarray:
    c, s = math.cos(x[2]), math.sin(x[2])
    return np.array([x[0], x[1], x[2], x[3], x[4], x[5], c * x[3] - s * x[4],
                     s * x[3] + c * x[4], x[6], x[7]])


def test_it_tracks_a_line_with_the_true_model_in_calm_water():
    p = Remus100Params.paper_fins()
    ctrl = M.NMPCController(LINE, p, SHORT)
    res = simulate(Plant(p), ctrl, np.zeros(8), LINE.duration, 0.05, 2)
    ref = LINE.sample(res.time)
    err = np.hypot(res["x_n"] - ref[:, 0], res["y_e"] - ref[:, 1])
    assert res.status == "ok" and res.engine == "python"
    # an exact model and no disturbance: on the plan's point once the shaft has spun up
    # (the start lags by the shaft's 0.3 s), and at every node of the cruise
    cruise = (res.time > LINE.profile.accel_time) & (res.time < LINE.duration - 4.0)
    assert np.max(err) < 0.1 and np.max(err[cruise]) < 0.01
    assert np.all(res["mpc_status"] < M.FAILED)


def test_the_disturbance_estimate_is_the_models_acceleration_error():
    """A constant body load tau on the plant, the true model: d = M^-1 tau."""
    p = Remus100Params.paper_fins()
    tau = (2.0, 3.0, -0.5)
    ctrl = M.NMPCController(LINE, p, M.MPCParams(horizon_s=1.0, disturbance_filter_s=0.0))
    # a short run: the estimate is the mean error over the last period, M^-1 tau while the
    # load has not yet changed the velocity (and with it the damping) appreciably
    res = simulate(Plant(p, extra_load=lambda t, x: tau), ctrl, np.zeros(8), 0.2, 0.05, 2)
    mm = p.mass_matrix
    expected = np.r_[tau[0] / mm[0, 0], np.linalg.solve(mm[1:, 1:], tau[1:])]
    got = np.array([res["dist_u"][-1], res["dist_v"][-1], res["dist_r"][-1]])
    np.testing.assert_allclose(got, expected, rtol=1e-2)


def test_a_failed_solve_flies_the_last_plan_shifted():
    p = Remus100Params.paper_fins()
    ctrl = M.NMPCController(LINE, p, SHORT)
    x = np.zeros(8)
    st = ctrl.initial_state(0.0, _meas(x))
    cmd0, st, out = ctrl.update(0.0, _meas(x), st)
    bad = _meas(x)
    bad[2] = np.nan  # a measurement the solver cannot start from
    X, U = ctrl._shift(st, 0.05)
    cmd1, st1, out1 = ctrl.update(0.05, bad, st)
    assert out1[ctrl.output_labels.index("mpc_status")] == M.FAILED
    np.testing.assert_array_equal(cmd1, ctrl._command(X, U))
    np.testing.assert_array_equal(st1.plan_u, U)


def test_overruns_are_counted_and_with_discard_late_the_solve_is_dropped():
    p = Remus100Params.paper_fins()
    fast = 1e-6  # a "period" every solve overruns
    keep = M.NMPCController(LINE, p, SHORT, period_s=fast)
    drop = M.NMPCController(LINE, p, M.MPCParams(horizon_s=1.0, discard_late=True),
                            period_s=fast)
    y = _meas(np.zeros(8))
    for ctrl, failed in ((keep, False), (drop, True)):
        st = ctrl.initial_state(0.0, y)
        _, _, out = ctrl.update(0.0, y, st)
        ms, status = out[0], out[ctrl.output_labels.index("mpc_status")]
        assert ms > fast * 1e3
        assert bool(status == M.FAILED) is failed
        stats = M.solve_statistics(np.array([ms]), np.array([status]), fast)
        assert stats["mpc_overruns"] == 1 and stats["mpc_solve_failures"] == int(failed)


def test_with_computation_delay_each_command_is_applied_one_period_later():
    p = Remus100Params.paper_fins()
    ctrl = M.NMPCController(LINE, p, M.MPCParams(horizon_s=1.0, computation_delay=True))
    x = np.zeros(8)
    x[6], x[7] = 10.0, 0.01
    st = ctrl.initial_state(0.0, _meas(x))
    c0, st, _ = ctrl.update(0.0, _meas(x), st)
    np.testing.assert_array_equal(c0, [10.0, 0.01])  # what was already on its way
    planned = st.pending.copy()
    c1, st, _ = ctrl.update(0.05, _meas(x), st)
    np.testing.assert_array_equal(c1, planned)


def test_one_solver_serves_every_vehicle_of_a_structure():
    a = M.NMPCController(LINE, Remus100Params(), SHORT)
    b = M.NMPCController(LINE, Remus100Params.paper_fins(), SHORT)
    assert a.problem is b.problem  # the coefficients are the NLP's parameters


# ----- the command line ----------------------------------------------------------------------
SHORT_LINE = ["--set", "trajectory.length_m=20", "--set", 'controller.name="di-pd"',
              "--set", "controller.mpc.horizon_s=3.0", "--set", "waves.spectrum='none'"]


def test_compare_flies_nmpc_beside_the_built_ins_with_its_solve_statistics(tmp_path, capsys):
    out = tmp_path / "cmp"
    rc = main(["compare", "line", "--controllers", "di-pd,nmpc", "--out", str(out),
               "--no-figures", "--quiet", *SHORT_LINE])
    assert rc == 0
    doc = json.loads((out / "metrics.json").read_text())
    m = doc["controllers"]["nmpc"]
    assert m["engine"] == "python" and m["status"] == "ok"
    for key in ("mpc_solve_median_ms", "mpc_solve_p95_ms", "mpc_solve_max_ms",
                "mpc_solve_failures", "mpc_overruns"):
        assert key in m
    assert m["mpc_solve_median_ms"] <= m["mpc_solve_p95_ms"] <= m["mpc_solve_max_ms"]
    assert m["rms_position_error_cruise_m"] < 0.15  # DI + PD: 0.036 m; the start-up counts
    capsys.readouterr()


def test_nmpc_without_casadi_is_one_error_line_naming_the_extra(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "casadi", None)  # import casadi -> ImportError
    rc = main(["compare", "line", "--controllers", "di-pd,nmpc", "--out", str(tmp_path / "c"),
               "--no-figures", "--quiet", *SHORT_LINE])
    out, err = capsys.readouterr()
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert 'pip install "auvtrack[mpc]"' in lines[0] and "casadi" in lines[0]
    assert not (tmp_path / "c").exists()
