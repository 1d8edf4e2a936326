"""Scenario files, overrides, and the run/compare command line."""

import json

import numpy as np
import pytest

from auvtrack.cli import main
from auvtrack.scenarios.config import ScenarioError, load_scenario, shipped_scenarios
from auvtrack.simulation.scenario import envelope_check, run_scenario


def test_shipped_scenarios_load_and_declare_the_fin_change():
    assert {"paper", "remus100-stock"} <= set(shipped_scenarios())
    sc = load_scenario("paper")
    assert sc.vehicle.fin_lift_scale == 2.0 and sc.vehicle.rudder_limit_deg == 25.0
    assert "fin" in sc.vehicle.note
    assert sc.current.toward_deg == pytest.approx(240.0)  # from 60 deg
    stock = load_scenario("remus100-stock")
    assert stock.trajectory.radius_m == 8.0 and stock.vehicle.rudder_limit_deg == 13.6


def test_envelope_check_paper_feasible_stock_fins_not():
    assert envelope_check(load_scenario("paper"))["feasible"]
    bad = load_scenario("paper", ["vehicle.fin_lift_scale=1.0", "vehicle.rudder_limit_deg=13.6"])
    res = envelope_check(bad)
    assert not res["feasible"] and res["reasons"]


@pytest.mark.parametrize("override,needle", [
    ("current.speed_m_s=abc", "current.speed_m_s"),
    ("current.speed_m_s=-1", "current.speed_m_s"),
    ("current.bogus=1", "unknown key 'current.bogus'"),
    ("controller.name=\"nope\"", "controller.name"),
    ("sensors.noise_std.psi=-1", "sensors.noise_std.psi"),
    ("sensors.noise_std.compass=0.1", "sensors.noise_std.compass"),
    ("simulation.substeps=0", "simulation.substeps"),
    ("controller.heading_natural_frequency=-2", "controller.heading_natural_frequency"),
    ("nodots", "KEY=VALUE"),
])
def test_bad_overrides_name_the_key(override, needle):
    with pytest.raises(ScenarioError) as err:
        load_scenario("paper", [override])
    assert needle in str(err.value)
    assert "\n" not in str(err.value)


def test_cli_user_errors_are_one_line_exit_2(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[current]\nspeed_m_s = 'fast'\n")
    for argv in (["run", str(bad)], ["run", "no-such-scenario"], ["run", "paper", "--set", "x"],
                 ["compare", "paper", "--seed", "-3"],
                 ["run", "paper", "--out", str(bad)], ["compare", "paper", "--out", str(bad)],
                 ["budget", "paper", "--out", str(bad)]):  # an existing file as the folder
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error:")


def test_same_seed_bit_identical_and_different_seeds_differ():
    sc = load_scenario("paper", ["trajectory.radius_m=3.0", "trajectory.centre_east_m=3.0",
                                 "controller.name='di-pd'"])
    a = run_scenario(sc, 3, ("di-pd",)).results["di-pd"]
    b = run_scenario(sc, 3, ("di-pd",)).results["di-pd"]
    c = run_scenario(sc, 4, ("di-pd",)).results["di-pd"]
    assert np.array_equal(a.data, b.data)
    assert not np.array_equal(a.data, c.data)


def test_run_writes_metrics_timeseries_lssvm(tmp_path, capsys):
    out = tmp_path / "paper"
    rc = main(["run", "paper", "--out", str(out), "--no-figures", "--quiet"])
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    for key in ("max_abs_error_x_m", "max_abs_error_y_m", "rms_position_error_cruise_m",
                "distance_to_reach_speed_m", "heading_change_deg", "lssvm_test_rmse_speed",
                "lssvm_train_rmse_heading", "envelope", "seed"):
        assert key in m
    assert m["seed"] == 1 and m["envelope"]["feasible"]
    # the paper's claims that this implementation meets (see the closing note for the others)
    assert m["max_abs_error_x_m"] < 1.0 and m["max_abs_error_y_m"] < 1.0
    assert m["heading_change_deg"] >= 360.0
    assert (out / "timeseries.csv").is_file() and (out / "lssvm.npz").is_file()
    from auvtrack.simulation import SimulationResult

    res = SimulationResult.load(out / "result.npz")
    assert res.config["seed"] == 1 and res.status == "ok"
    # the offline LSSVM's error on the 200 held-out samples is well below its target's spread
    for ch in ("speed", "heading"):
        assert m[f"lssvm_test_rmse_{ch}"] < 0.3 * m[f"lssvm_target_std_{ch}"]


def test_shipped_fault_example_loads():
    sc = load_scenario("paper-faults")
    assert [f.kind for f in sc.faults] == ["rudder-jam", "thrust-loss"]
    assert sc.controller.adaptation.law == "robust"


def test_top_speed_sets_the_propeller_limit():
    """vehicle.top_speed_m_s: maximum thrust balances the drag at that speed (scales with its
    square), and reaches the plant, the nominal model and the propulsion check."""
    from auvtrack.simulation.scenario import acceleration_margin, make_controller, vehicle_of

    base = load_scenario("paper")
    fast = load_scenario("paper", ["vehicle.top_speed_m_s=3.9"])
    p0, p1 = vehicle_of(base), vehicle_of(fast)
    t0 = p0.thrust_coefficient * p0.max_shaft_speed**2
    t1 = p1.thrust_coefficient * p1.max_shaft_speed**2
    assert t0 == pytest.approx(-p0.x_uu * 2.6**2, rel=1e-12)
    assert t1 / t0 == pytest.approx((3.9 / 2.6) ** 2, rel=1e-12)
    assert make_controller(fast, "di-pd").nominal.max_shaft_speed == pytest.approx(p1.max_shaft_speed)
    m0, m1 = acceleration_margin(base), acceleration_margin(fast)
    assert m0["max_thrust_n"] == pytest.approx(t0, rel=1e-9)
    assert m1["max_thrust_n"] == pytest.approx(t1, rel=1e-9)
    assert m1["required_thrust_n"] == pytest.approx(m0["required_thrust_n"], rel=1e-12)
    with pytest.raises(ScenarioError, match="top_speed_m_s"):
        load_scenario("paper", ["vehicle.top_speed_m_s=-1"])
