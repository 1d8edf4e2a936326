"""The metric registry (``analysis.metrics.METRICS``): every list of metrics is derived from it,
the outputs it drives keep their names and order, and any number of summary metrics works."""

import html
import json
import re

import numpy as np
import pandas as pd
import pytest

from auvtrack.analysis import metrics as M
from auvtrack.analysis.metrics import METRICS, MetricSpec, metric, metrics_in

#: The metric columns of results.csv as campaigns wrote them before the registry: a campaign
#: folder written then must resume, so these stay the first columns, in this order.
COLUMNS_BEFORE_THE_REGISTRY = (
    "max_abs_error_x_m", "max_abs_error_y_m", "max_position_error_m", "rms_position_error_lap_m",
    "rms_position_error_cruise_m", "max_position_error_cruise_m", "final_position_error_m",
    "distance_to_reach_speed_m", "time_to_reach_speed_s", "heading_change_deg", "duration_s",
    "completed", "max_abs_rudder_deg", "rudder_saturated_fraction", "rms_rudder_rate_deg_s",
    "max_shaft_speed_rpm", "w_norm_initial_speed", "w_norm_final_speed", "w_norm_max_speed",
    "w_norm_initial_heading", "w_norm_final_heading", "w_norm_max_heading",
    "adaptation_active_fraction_speed", "adaptation_active_fraction_heading",
    "lssvm_train_rmse_speed", "lssvm_test_rmse_speed", "lssvm_train_rmse_heading",
    "lssvm_test_rmse_heading", "envelope_feasible", "envelope_required_rudder_deg",
)
#: Bookkeeping the simulation layer adds to every record (not metrics of the registry).
BOOKKEEPING = {"seed", "controller", "engine", "is_reference", "envelope", "lssvm_target_std_speed",
               "lssvm_C_speed", "lssvm_sigma_speed", "lssvm_target_std_heading",
               "lssvm_C_heading", "lssvm_sigma_heading"}


def test_old_columns_and_views_are_kept():
    from auvtrack.analysis.report import SUMMARY_KEYS
    from auvtrack.campaigns.results import METRIC_COLUMNS, SUMMARY_METRICS

    assert METRIC_COLUMNS[:len(COLUMNS_BEFORE_THE_REGISTRY)] == COLUMNS_BEFORE_THE_REGISTRY
    # the summary's first four (their bootstrap draws keep their order: bit-identical CIs)
    assert SUMMARY_METRICS[:4] == ("max_abs_error_x_m", "max_abs_error_y_m",
                                   "rms_position_error_cruise_m", "max_position_error_m")
    assert [k for k, _ in SUMMARY_KEYS] == [
        "max_abs_error_x_m", "max_abs_error_y_m", "rms_position_error_cruise_m",
        "rms_cross_track_error_cruise_m", "distance_to_reach_speed_m", "heading_change_deg",
        "max_abs_rudder_deg", "rudder_saturated_fraction", "max_cross_track_error_m"]
    # every summary metric of before keeps its place; the cross-track ones come after them
    assert SUMMARY_METRICS[:10] == (
        "max_abs_error_x_m", "max_abs_error_y_m", "rms_position_error_cruise_m",
        "max_position_error_m", "iae_position_m_s", "ise_position_m2_s", "itae_position_m_s2",
        "rudder_total_variation_deg", "shaft_total_variation_rpm", "propulsion_energy_j")
    assert SUMMARY_METRICS[10:] == ("rms_cross_track_error_cruise_m", "max_cross_track_error_m")
    assert dict(SUMMARY_KEYS)["max_abs_error_x_m"] == "max |e_x| over the path [m]"


def test_a_real_run_reports_exactly_the_registry_metrics():
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import load_scenario

    out = run_scenario(load_scenario("paper-faults"), controllers=("di-pd", "pid"))
    fault_keys = {"max_position_error_during_fault_m", "rms_position_error_during_fault_m",
                  "max_position_error_after_fault_m", "rms_position_error_after_fault_m",
                  "max_path_distance_during_fault_m", "max_path_distance_after_fault_m",
                  "faults"}
    for name, m in out.metrics.items():
        res = out.results[name]
        want = [s.name for g in M.GROUPS[:5] for s in METRICS
                if s.group == g and all(k in res for k in s.requires)]
        keys = list(m)
        assert keys[:len(want)] == want  # the record's order: the groups, then registry order
        learning = [s.name for s in METRICS if s.group == "learning"]
        rest = keys[len(want):]
        assert [k for k in rest if k in learning] == learning
        undeclared = set(rest) - set(learning) - fault_keys - BOOKKEEPING
        assert undeclared == set(), undeclared
        # the metrics another layer records are where the registry says
        for s in METRICS:
            if s.group == "run" and s.column:
                assert s.value_of(m) is not None or s.name.startswith("lssvm_"), s.name


def test_every_metric_is_documented_and_views_are_ranked():
    for s in METRICS:
        assert s.label and s.unit and len(s.description) > 10, s.name
        assert (s.compute is None) == (s.group == "run")
    for view in M.VIEWS:
        ranks = [getattr(s, view) for s in metrics_in(view)]
        assert ranks == list(range(1, len(ranks) + 1))
    assert metric("completed").group == "outcome"


@pytest.mark.parametrize("kwargs, message", [
    ({"name": "Bad-Name"}, "metric name must be lower_snake_case, got 'Bad-Name'"),
    ({"group": "misc"}, "metric x_m: group must be one of"),
    ({"summary": -1}, "metric x_m: summary must be an int >= 0, got -1"),
    ({"compute": None}, "metric x_m: compute must be given for group 'tracking'"),
    ({"per_controller": False, "table": 1}, "table compares controllers"),
])
def test_a_bad_spec_is_refused_in_one_line(kwargs, message):
    args = {"name": "x_m", "label": "x", "unit": "m", "description": "an example metric",
            "group": "tracking", "compute": lambda s: 0.0, **kwargs}
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace("|", r"\|")):
        MetricSpec(**args)
    with pytest.raises(ValueError, match="metric must be one of the registry's names, got 'nope'"):
        metric("nope")


def test_a_metric_is_left_out_of_a_run_that_did_not_log_its_signals():
    from auvtrack.guidance.paths import LinePath
    from auvtrack.guidance.trajectory import Trajectory
    from auvtrack.simulation.result import SimulationResult

    traj = Trajectory.along(LinePath((0.0, 0.0), 0.0, 20.0), 1.0, 0.5)
    t = np.arange(0.0, traj.duration, 0.1)
    north, east = M.desired_positions(traj, t)
    z = np.zeros_like(t)
    labels = ("x_n", "y_e", "psi", "rudder_angle", "shaft_speed")
    res = SimulationResult(t, np.column_stack([north, east, z, z, z]), labels, ("-",) * 5)
    assert "w_norm_max_speed" not in M.compute_metrics(res, traj)
    w = np.linspace(1.0, 3.0, t.size)
    res = SimulationResult(t, np.column_stack([north, east, z, z, z, w]), (*labels, "w_norm_s"),
                           ("-",) * 6)
    m = M.compute_metrics(res, traj)
    assert (m["w_norm_initial_speed"], m["w_norm_final_speed"], m["w_norm_max_speed"]) == (
        1.0, 3.0, 3.0)
    assert "w_norm_max_heading" not in m


def _table(metrics, runs=5):
    rng = np.random.default_rng(4)
    rows = [{"run": k, "controller": c, "status": "ok",
             **{m: float(rng.uniform(0.5, 2.0)) + (c == "pid") for m in metrics}}
            for k in range(runs) for c in ("di-pd", "pid")]
    return pd.DataFrame(rows)


def test_campaign_figures_take_any_number_of_metrics(tmp_path):
    from auvtrack.campaigns.plots import campaign_figures
    from auvtrack.campaigns.spec import load_campaign

    spec = load_campaign("paper-mc").model_copy(update={"controllers": ["di-pd", "pid"]})
    for n in (1, 5, 7):  # the grids were 2 x 2: a fifth metric crashed them
        metrics = M.column_names()[:n]
        df = _table((*metrics, "max_position_error_m"))  # worst_runs.png ranks by it
        for p in spec.varied_parameters:
            df[p] = np.linspace(0.0, 1.0, len(df))
        (tmp_path / str(n)).mkdir()
        files = campaign_figures(df, spec, tmp_path / str(n), metrics)
        assert {"ecdf.png", "per_run.png", "worst_runs.png"} <= {f.name for f in files}
        assert len(files) == 3 + len(spec.varied_parameters)
        assert all(f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for f in files)


def test_adding_a_summary_metric_moves_no_other_interval():
    from auvtrack.campaigns.statistics import stats_rng
    from auvtrack.campaigns.summary import SHARED_STREAM_METRICS, summarize

    first = SHARED_STREAM_METRICS
    df = _table((*first, "new_a_m", "new_b_m"))
    key = ("controller", "metric")

    def by(records):
        return {tuple(r[k] for k in key): r for r in records}

    four = by(summarize(df, ["di-pd", "pid"], stats_rng(9), first))
    six = by(summarize(df, ["di-pd", "pid"], stats_rng(9), (*first, "new_a_m", "new_b_m")))
    alone = by(summarize(df, ["di-pd", "pid"], stats_rng(9), ("new_b_m",)))
    for k, r in four.items():
        assert six[k] == r
    for k, r in alone.items():
        assert six[k] == r
    lows = {six[("pid", m)]["ci95_low"] for m in ("new_a_m", "new_b_m")}
    assert len(lows) == 2 and all(np.isfinite(list(lows)))


def test_the_html_headline_is_the_registry_table(tmp_path):
    from auvtrack.analysis.html_report import render_report

    (tmp_path / "metrics.json").write_text(json.dumps(
        {"status": "ok", "controller": "pid", "max_abs_error_x_m": 0.25,
         "heading_change_deg": 360.0}))
    page = render_report(tmp_path)
    head = page.split("<h3>Headline</h3>", 1)[1].split("</table>", 1)[0]
    thead = head.split("<thead>", 1)[1].split("</thead>")[0]
    cols = [html.unescape(c) for c in re.findall(r"<th[^>]*>([^<]*)</th>", thead)]
    assert cols == ["controller", "max |e_x| over the path [m]",
                    "heading change over the path [deg]", "status"]
    assert "<tr><th>pid</th><td>0.25</td><td>360</td><td>ok</td></tr>" in head
    assert "cruise RMS" not in thead  # not in this record: no column


def test_a_campaign_begun_before_metrics_were_added_resumes_with_its_own_columns(tmp_path):
    import csv
    import sys
    from pathlib import Path

    from auvtrack.campaigns import runner
    from auvtrack.campaigns.executors import SerialExecutor
    from auvtrack.campaigns.replay import replay_run
    from auvtrack.campaigns.spec import CampaignError, load_campaign

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "campaigns"))
    from tiny_campaign import TINY

    (tmp_path / "tiny.toml").write_text(TINY.format(runs=3))
    spec = load_campaign(tmp_path / "tiny.toml")
    full, old = tmp_path / "full", tmp_path / "old"
    runner.run_campaign(spec, full, SerialExecutor(), figures=False)
    runner.run_campaign(spec, old, SerialExecutor(), max_runs=1, figures=False)
    # results.csv as the code before the registry wrote it: its metric columns only
    path = old / "results.csv"
    with open(path, newline="") as f:
        head, *rows = list(csv.reader(f))
    legacy = runner.columns(spec, COLUMNS_BEFORE_THE_REGISTRY)
    keep = [head.index(c) for c in legacy]
    with open(path, "w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows([legacy] + [[r[i] for i in keep]
                                                                 for r in rows])
    res = runner.run_campaign(spec, old, SerialExecutor(), figures=False)
    assert res.complete and res.n_skipped == 1
    a, b = runner.read_results(old), runner.read_results(full)
    assert list(a.columns) == legacy
    same = [c for c in legacy if c != "extra_metrics"]
    pd.testing.assert_frame_equal(a[same], b[same], check_exact=True)
    added = [c for c in b.columns if c not in legacy]
    assert added  # the registry has grown since: the new rows hold those in extra_metrics
    for i in range(len(a)):
        extra = json.loads(a["extra_metrics"][i] or "{}")
        if a["run"][i] == 0:  # the row written before: as it was
            assert not set(added) & set(extra)
        else:
            # (a metric the run did not log the signals of, a 6-DOF one or the NMPC's solve
            # times of a run without it, is in neither)
            assert {k: extra.pop(k) for k in added if k in extra} == {
                k: b[k][i] for k in added if not pd.isna(b[k][i])}
        assert extra == json.loads(b["extra_metrics"][i] or "{}")
    assert set(pd.read_csv(old / "summary.csv")["metric"]) == set(
        m for m in runner.SUMMARY_METRICS if m in legacy)
    rep = replay_run(old, 2, tmp_path / "replay", figures=False)
    assert rep.n_compared == 2 * len(legacy) and not rep.mismatches
    # a header that is not an older layout of this campaign's is still refused
    with open(path, newline="") as f:
        head, *rows = list(csv.reader(f))
    head[3 + len(spec.parameters)], head[4 + len(spec.parameters)] = head[4 + len(
        spec.parameters)], head[3 + len(spec.parameters)]
    with open(path, "w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows([head] + rows)
    with pytest.raises(CampaignError, match="has other columns than this campaign writes"):
        runner.run_campaign(spec, old, SerialExecutor(), figures=False)
