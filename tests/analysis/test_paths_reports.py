"""Path following judged by the path, and results a reader can read: the headline error by
guidance mode, the campaign's failure bound on it, figures from the projection, the run's end at
the path's end, vehicle overrides made visible, the ideal compensator a reference."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from auvtrack.analysis import figures as F
from auvtrack.analysis.metrics import METRICS, evaluate, metrics_in
from auvtrack.analysis.signals import RunSignals
from auvtrack.guidance.paths import LinePath
from auvtrack.guidance.trajectory import Trajectory
from auvtrack.simulation.result import SimulationResult


def _line_run(offset_east: float, lag: float, following: bool = True):
    """A run along a 40 m line north: ``offset_east`` [m] to starboard, ``lag`` [m/s] x t
    behind the timed plan (a vehicle that is slower than planned but on the path)."""
    traj = Trajectory.along(LinePath((0.0, 0.0), 0.0, 40.0), 1.0, 0.5)
    t = np.arange(0.0, traj.duration, 0.1)
    plan = traj.sample(t)
    north = np.maximum(plan[:, 0] - lag * t, 0.0)
    z = np.zeros_like(t)
    res = SimulationResult(t, np.column_stack([north, z + offset_east, z, z, z, z + 1.0, z, z]),
                           ("x_n", "y_e", "psi", "rudder_angle", "shaft_speed", "u",
                            "rudder_angle_cmd", "shaft_speed_cmd"),
                           ("m", "m", "rad", "rad", "rad/s", "m/s", "rad", "rad/s"))
    return res, traj, north


def test_the_views_of_each_mode():
    timed = {"max_abs_error_x_m", "max_abs_error_y_m", "max_position_error_m",
             "rms_position_error_cruise_m", "iae_position_m_s", "ise_position_m2_s",
             "itae_position_m_s2"}
    for view in ("summary", "table", "compare"):
        follow = [m.name for m in metrics_in(view, "following")]
        assert not timed & set(follow), view  # no timed reference in path following
        assert follow[:2] == ["rms_cross_track_error_cruise_m", "max_cross_track_error_m"]
        track = [m.name for m in metrics_in(view, "tracking")]
        assert "rms_cross_track_error_cruise_m" in track  # cross-track in every view
        assert "completion_time_s" not in track
    # a campaign that varies the mode shows both
    both = {m.name for m in metrics_in("summary", ("tracking", "following"))}
    assert {"max_abs_error_x_m", "completion_time_s"} <= both


def test_headline_metric_by_mode():
    res, traj, _ = _line_run(0.3, 0.2)
    for following, want in ((True, "rms_cross_track_error_cruise_m"),
                            (False, "rms_position_error_cruise_m")):
        m = evaluate(RunSignals(res, traj, following=following), ("outcome", "path"))
        assert m["headline_metric"] == want and want in {s.name for s in METRICS}
    m = evaluate(RunSignals(res, traj, following=True), ("outcome", "tracking", "path"))
    # on the path 0.3 m to starboard, 0.2 m/s x t behind the plan: the cross-track error is
    # 0.3 m whatever the lag, the position error against the timed point grows with it
    assert m["rms_cross_track_error_cruise_m"] == pytest.approx(0.3, abs=1e-9)
    assert m["max_position_error_m"] > 5.0


def test_failure_bound_applies_to_the_headline_error():
    from auvtrack.campaigns.runner import metric_row

    base = {"status": "ok", "max_position_error_m": 10.627, "max_cross_track_error_m": 0.5}
    row = metric_row({**base, "headline_metric": "rms_cross_track_error_cruise_m"}, 10.0)
    assert row["status"] == "ok"  # far behind the timed point, on the path: not diverged
    row = metric_row({**base, "headline_metric": "rms_cross_track_error_cruise_m",
                      "max_cross_track_error_m": 12.5}, 10.0)
    assert row["status"] == "diverged"
    assert row["error"] == "max |cross-track error| 12.500 m exceeds failure_bound_m=10"
    # a run that never came within 0.02 m/s of the cruise speed is not broken ("NaN if never")
    row = metric_row({**base, "headline_metric": "rms_cross_track_error_cruise_m",
                      "distance_to_reach_speed_m": math.nan}, 10.0)
    assert row["status"] == "ok"
    # tracking (and a record written before headline_metric): the position error, as before
    for rec in (base, {**base, "headline_metric": "rms_position_error_cruise_m"}):
        row = metric_row(rec, 10.0)
        assert row["status"] == "diverged" and "max position error 10.627 m" in row["error"]


def test_campaign_summary_of_a_path_following_campaign():
    from auvtrack.campaigns.statistics import stats_rng
    from auvtrack.campaigns.summary import campaign_modes, format_summary, summarize, summary_metrics

    rng = np.random.default_rng(3)
    rows = []
    for k in range(4):
        for c in ("di-pd", "/somewhere/plugins/bs.py:Backstepping"):
            rows.append({"run": k, "controller": c, "status": "ok",
                         "max_abs_error_x_m": 10.0 + k, "rms_cross_track_error_cruise_m":
                         0.1 + 0.01 * k + (c == "di-pd") * 0.02,
                         "max_cross_track_error_m": float(rng.uniform(1, 2)),
                         "completion_time_s": 160.0 + k,
                         "extra_metrics": json.dumps(
                             {"headline_metric": "rms_cross_track_error_cruise_m"})})
    df = pd.DataFrame(rows)
    assert campaign_modes(df) == ("following",)
    metrics = summary_metrics(df)
    assert metrics == ("rms_cross_track_error_cruise_m", "max_cross_track_error_m",
                       "completion_time_s")  # the columns df has, the timed error left out
    ctrls = ["di-pd", "/somewhere/plugins/bs.py:Backstepping"]
    recs = summarize(df, ctrls, stats_rng(1), metrics)
    text = format_summary(recs, {c: {"ok": 4} for c in ctrls}, None, ("following",))
    lines = text.splitlines()
    assert lines[0].startswith("headline error: cruise RMS cross-track error [m]")
    assert "/somewhere" not in text and "Backstepping" in text  # the class name in columns
    med = {r["controller"]: r["median"] for r in recs
           if r["metric"] == "rms_cross_track_error_cruise_m"}
    assert med["di-pd"] == pytest.approx(0.135)  # median of 0.12, 0.13, 0.14, 0.15
    assert "None" not in text


def _captured_figures(monkeypatch):
    """Every figure that ``figures._save`` would write: {file name: [axes' lines' y data]}."""
    got = {}

    def save(fig, path):
        got[path.name] = [[np.asarray(line.get_ydata(), dtype=float) for line in ax.lines]
                          for ax in fig.axes]
        F.plt.close(fig)
        return path

    monkeypatch.setattr(F, "_save", save)
    return got


def test_path_following_figures_plot_the_projection(monkeypatch, tmp_path):
    res, traj, north = _line_run(0.3, 0.2)
    got = _captured_figures(monkeypatch)
    (tmp_path / "fig7_error_x.png").write_bytes(b"stale")
    F.track_error_figure(res, traj, tmp_path / "track_errors.png", following=True)
    progress, cross = got["track_errors.png"]
    # the progress is the vehicle's own north position (the path runs north from 0), the
    # cross-track error the offset: not the errors against the timed point
    np.testing.assert_allclose(progress[0], north, atol=1e-9)
    np.testing.assert_allclose(cross[0], 0.3, atol=1e-9)
    # compare_errors.png: the same cross-track error, one panel per controller
    F.compare_figures({"a": res, "b": res}, traj, tmp_path, following=True)
    panels = got["compare_errors.png"]
    assert len(panels) == 2 and all(np.allclose(p[0], 0.3) for p in panels)
    names = [t.split(":", 1)[0] for t in got]  # and nothing against the timed reference
    assert "fig7_error_x.png" not in names
    monkeypatch.undo()
    F.run_figures(res, traj, tmp_path, following=True)
    assert not (tmp_path / "fig7_error_x.png").exists()  # a stale one is removed


def test_heading_figures_wrap_multi_lap_headings(monkeypatch, tmp_path):
    traj = Trajectory.circle(5.0, (0.0, 5.0), 1.0, 0.2, -90.0, True, laps=5)
    t = np.arange(0.0, traj.duration, 0.1)
    plan = traj.sample(t)
    z = np.zeros_like(t)
    res = SimulationResult(t, np.column_stack([plan[:, 0], plan[:, 1], plan[:, 2], z, z, z + 1,
                                               z, z]),
                           ("x_n", "y_e", "psi", "rudder_angle", "shaft_speed", "u",
                            "rudder_angle_cmd", "shaft_speed_cmd"), ("-",) * 8)
    got = _captured_figures(monkeypatch)
    F.run_figures(res, traj, tmp_path)
    for name in ("fig4_heading_vs_displacement.png", "fig6_heading_vs_time.png"):
        heading_axis = got[name][0]
        for y in heading_axis:  # five laps: 0..1800 deg unwrapped, within one turn here
            finite = y[np.isfinite(y)]
            assert finite.min() >= -180.0 and finite.max() <= 360.0
            assert finite.max() - finite.min() <= 360.0
    err = got["fig6_heading_vs_time.png"][1][0]
    np.testing.assert_allclose(err, 0.0, atol=1e-9)  # flown as planned: no heading error


def test_adaptation_figure_one_unit_per_axis(monkeypatch, tmp_path):
    res, traj, _ = _line_run(0.0, 0.0)
    n = res.time.size
    extra = {k: np.linspace(0, 1, n) for k in ("w_change_s", "w_change_psi", "vad_learned_s",
                                                "vad_learned_psi", "adapt_s", "adapt_psi",
                                                "vad_s", "vad_psi")}
    res = SimulationResult(res.time, np.column_stack([res.data] + list(extra.values())),
                           res.labels + tuple(extra), res.units + ("-",) * len(extra))
    labels = {}

    def save(fig, path):
        labels[path.name] = [ax.get_ylabel() for ax in fig.axes]
        F.plt.close(fig)
        return path

    monkeypatch.setattr(F, "_save", save)
    F.run_figures(res, traj, tmp_path)
    ylab = labels["adaptation.png"]
    assert not any("m/s²" in y and "rad/s²" in y for y in ylab)
    assert any("[m/s²]" in y for y in ylab) and any("[rad/s²]" in y for y in ylab)


def test_a_path_following_run_ends_at_the_path_end():
    from auvtrack.simulation.loop import OpenLoop, path_end, simulate
    from auvtrack.simulation.plant import Plant
    from auvtrack.vehicles import Remus100Params

    traj = Trajectory.along(LinePath((0.0, 0.0), 0.0, 20.0), 1.0, 0.5)
    ctrl = OpenLoop(lambda t: (150.0, 0.0))  # straight ahead, north, along the path
    end = path_end(traj, 1.0, 0.05)
    res = simulate(Plant(Remus100Params()), ctrl, np.zeros(8), 200.0, path_end=end)
    # independent: on a line north from the origin the projection is the north position
    first = int(np.flatnonzero(res["x_n"] >= 20.0 - 0.1)[0])
    assert res.status == "ok" and res.time.size - 1 == first + 20  # + 1 s of settle
    short = simulate(Plant(Remus100Params()), ctrl, np.zeros(8), 5.0, path_end=end)
    assert short.status == "incomplete" and short.time[-1] == 5.0
    assert "not reached within the time limit of 5.0 s" in short.message
    veer = simulate(Plant(Remus100Params()), OpenLoop(lambda t: (150.0, 0.3)), np.zeros(8),
                    200.0, divergence_bound_m=2.0, path_end=end)
    assert veer.status == "diverged" and veer.message.startswith("cross-track error")
    e = abs(float(veer["y_e"][-1]))  # the line runs north from the origin: |cross| = |east|
    assert e > 2.0 and float(veer["x_n"][-1]) < 20.0


def test_a_scenario_in_path_following_ends_at_its_path_end():
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import load_scenario
    from auvtrack.simulation.scenario import trajectory_of

    sets = ['controller.guidance.mode="los"', "trajectory.length_m=25"]
    out = run_scenario(load_scenario("line", sets), controllers=("di-pd", "pid"))
    for name, res in out.results.items():
        m = out.metrics[name]
        assert res.status == "ok" and res.engine == "compiled", name
        # the metrics' completion time (project_track on the logged positions) + settle_s
        assert res.time[-1] == pytest.approx(m["completion_time_s"] + 1.0, abs=1e-9)
        assert m["headline_metric"] == "rms_cross_track_error_cruise_m"
    # against a 0.5 m/s head current with a motor for 1.6 m/s the vehicle is slower than
    # planned: it completes later than the plan's end, or not by a time limit of 1 x the plan
    slow = sets + ["current.speed_m_s=0.5", "current.direction_from_deg=0",
                   "vehicle.top_speed_m_s=1.6"]
    late = run_scenario(load_scenario("line", slow), controllers=("di-pd",))
    planned = trajectory_of(late.scenario).duration
    assert late.results["di-pd"].status == "ok"
    assert late.metrics["di-pd"]["completion_time_s"] > planned + 5.0
    cut = run_scenario(load_scenario("line", slow + ["trajectory.time_limit_factor=1"]),
                       controllers=("di-pd",))
    res, m = cut.results["di-pd"], cut.metrics["di-pd"]
    assert res.status == "incomplete" and m["completion_time_s"] is None
    assert res.time[-1] == pytest.approx(round((planned + 1.0) / 0.05) * 0.05, abs=1e-9)
    assert "not reached within the time limit" in res.message


def test_vehicle_overrides_are_visible(tmp_path, capsys):
    from importlib import resources

    from auvtrack.analysis.report import vehicle_overrides, vehicle_record
    from auvtrack.cli.run import vehicle_lines
    from auvtrack.scenarios.config import load_scenario

    text = resources.files("auvtrack.vehicles").joinpath("remus100.toml").read_text()
    assert "\nfin_lift_scale = 1.0 " in text
    text = text.replace("\nfin_lift_scale = 1.0 ", "\nfin_lift_scale = 0.7 ", 1)
    (tmp_path / "my-auv.toml").write_text(text)
    # paper's fin change was written for the remus100: a vehicle file keeps its own value
    (tmp_path / "mine.toml").write_text('extends = "paper"\n[vehicle]\nfile = "my-auv.toml"\n')
    sc = load_scenario(str(tmp_path / "mine.toml"))
    assert sc.vehicle.fin_lift_scale == 0.7 and vehicle_overrides(sc) == {}
    # one the scenario sets itself replaces it, and says so
    (tmp_path / "set.toml").write_text('extends = "paper"\n[vehicle]\nfile = "my-auv.toml"\n'
                                       "fin_lift_scale = 2.0\n")
    sc = load_scenario(str(tmp_path / "set.toml"))
    assert vehicle_overrides(sc) == {"fin_lift_scale": {"scenario": 2.0, "file": 0.7}}
    assert vehicle_record(sc, overrides=True)["overrides"] == vehicle_overrides(sc)
    vehicle_lines(sc)
    out = capsys.readouterr().out.splitlines()
    assert "vehicle.fin_lift_scale 2 from the scenario replaces 0.7 from my-auv.toml" in out


def test_reference_rows_old_and_new(tmp_path):
    from auvtrack.analysis.report import summary_table

    rec = {"status": "ok", "rms_position_error_cruise_m": 0.068, "heading_change_deg": None}
    for key in ("is_reference", "is_bound"):  # a results folder written before the rename
        text = summary_table({"ideal-compensator": {**rec, key: True}, "pid": rec})
        head = text.splitlines()[1]
        assert "ideal-compensator (reference)" in head and "bound" not in text
        assert "None" not in text and "–" in text


def test_the_console_says_each_line_once_title_first(tmp_path, capsys):
    from auvtrack.cli import main

    code = main(["run", "line", "--set", 'controller.guidance.mode="los"', "--set",
                 "trajectory.length_m=20", "--set", 'controller.name="pid"', "--no-figures",
                 "--out", str(tmp_path / "o")])
    cap = capsys.readouterr()
    out, err = cap.out.splitlines(), cap.err.splitlines()
    assert code == 0
    assert out[0] == "auvtrack run line: controller pid, seed 1"
    lines = [x for x in out + err if x.strip()]
    assert len(lines) == len(set(lines)), [x for x in lines if lines.count(x) > 1]
    assert not any("None" in x for x in out)
    assert any(x.startswith("headline error: cruise RMS cross-track error") for x in out)
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert m["headline_metric"] == "rms_cross_track_error_cruise_m"
    assert m["vehicle"]["overrides"] == {}
    assert math.isfinite(m[m["headline_metric"]])
