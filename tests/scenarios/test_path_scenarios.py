"""The trajectory schema of every path kind (issue 13): shipped examples, one-line errors."""

from __future__ import annotations

import pytest

from auvtrack.cli import main
from auvtrack.scenarios.config import ScenarioError, load_scenario
from auvtrack.simulation.scenario import envelope_check, trajectory_of

KINDS = ("line", "waypoints", "lawnmower", "figure-eight", "csv")


@pytest.mark.parametrize("kind", KINDS)
def test_shipped_path_scenarios_are_inside_the_envelope(kind):
    sc = load_scenario(kind)
    assert sc.trajectory.kind == kind
    assert sc.vehicle.fin_lift_scale == 1.0 and sc.vehicle.rudder_limit_deg == 13.6  # stock
    env = envelope_check(sc)
    assert env["feasible"], env.get("reasons")
    assert env["with_current_worst_case"]["feasible"]
    traj = trajectory_of(sc)
    assert traj.path.closed == (kind == "figure-eight")


def test_envelope_reports_the_worst_point_of_the_path():
    env = envelope_check(load_scenario("figure-eight"))
    w = env["worst_point"]
    assert abs(w["curvature_1_m"]) == pytest.approx(0.1, rel=1e-3)  # 3 / a at a tip, a = 30 m
    assert abs(w["north_m"]) == pytest.approx(30.0, abs=0.05)  # the tips are on the axis
    assert env["radius_m"] == pytest.approx(1.0 / w["curvature_1_m"], rel=1e-9)


@pytest.mark.parametrize("override, match", [
    (["trajectory.kind=\"line\""], "radius_m does not apply to kind 'line'"),
    (["trajectory={kind=\"line\"}"], "needs trajectory.length_m"),
    (["trajectory={kind=\"line\", length_m=10.0, laps=2}"], "only closed paths"),
    (["trajectory={kind=\"waypoints\", waypoints=[[0.0, 0.0]], fillet_radius_m=5.0}"],
     "waypoints"),
    (["trajectory={kind=\"waypoints\", waypoints=[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]], "
      "fillet_radius_m=20.0}"], "fillet_radius_m=20"),
    (["trajectory={kind=\"csv\", file=\"/nonexistent/p.csv\"}"], "cannot read it"),
])
def test_bad_trajectories_give_one_line_errors(override, match):
    with pytest.raises(ScenarioError, match=match) as exc:
        load_scenario("paper", override)
    assert "\n" not in str(exc.value)


def test_csv_file_is_relative_to_the_scenario_and_checked(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "p.csv").write_text("t,north,east\n0,0,0\n5,5,0\n10,10,1\n15,14,4\n")
    f = tmp_path / "my.toml"
    f.write_text('name = "mine"\n[trajectory]\nkind = "csv"\nfile = "sub/p.csv"\n'
                 '[controller]\nname = "di-pd"\n')
    sc = load_scenario(str(f))
    traj = trajectory_of(sc)
    assert traj.duration == pytest.approx(15.0)  # flown as given
    with pytest.raises(ScenarioError, match="needs a speed profile"):
        load_scenario(str(f), ['controller.guidance.mode="los"'])
    (tmp_path / "sub" / "p.csv").write_text("t,north,east\n0,0,0\n5,5,0\n5,10,1\n")
    with pytest.raises(ScenarioError, match="line 4: t=5 does not increase"):
        load_scenario(str(f))
    (tmp_path / "sub" / "p.csv").write_text("x,y\n0,0\n5,5\n")
    with pytest.raises(ScenarioError, match="header 'x,y' must be"):
        load_scenario(str(f))


def test_a_fillet_tighter_than_the_vehicle_turns_is_refused(capsys, tmp_path):
    over = ["--set", "vehicle.fin_lift_scale=1.0", "--set", "vehicle.rudder_limit_deg=13.6"]
    sc = load_scenario("waypoints", ["trajectory.fillet_radius_m=4.0"])
    with pytest.raises(ValueError, match=r"fillet_radius_m=4: the vehicle's smallest steady "
                                         r"turn at 1.4 m/s is 6.04 m"):
        trajectory_of(sc)
    code = main(["run", "waypoints", "--set", "trajectory.fillet_radius_m=4.0", *over,
                 "--out", str(tmp_path), "--no-figures", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error:") and "fillet" in err[0]


def test_open_paths_have_no_heading_change_and_report_path_metrics():
    from auvtrack.analysis.runs import run_scenario

    sc = load_scenario("line", ['waves.spectrum="none"', "trajectory.length_m=20.0",
                                'controller.name="di-pd"'])
    m = run_scenario(sc, controllers=("di-pd",)).metrics["di-pd"]
    assert m["heading_change_deg"] is None
    assert m["path_length_m"] == pytest.approx(20.0)
    assert m["completion_time_s"] is not None and m["rms_along_track_error_m"] is not None
    for key in ("max_cross_track_error_m", "rms_cross_track_error_cruise_m", "distance_flown_m"):
        assert isinstance(m[key], float)


def test_fault_metrics_on_a_path_other_than_a_circle():
    from auvtrack.analysis.runs import run_scenario

    sc = load_scenario("line", ['waves.spectrum="none"', "trajectory.length_m=30.0",
                                'controller.name="di-pd"',
                                'faults=[{kind="rudder-jam", start_s=10.0, duration_s=3.0, '
                                'angle_deg=5.0}]'])
    m = run_scenario(sc, controllers=("di-pd",)).metrics["di-pd"]
    # a jammed rudder pushes the vehicle off the line: the path distance sees it
    assert m["max_path_distance_during_fault_m"] > 0.05
    assert m["max_path_distance_after_fault_m"] >= 0.0
