"""Campaign execution: executor independence, resume, failures recorded, exact replay."""

import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from auvtrack.campaigns import runner
from auvtrack.campaigns.executors import DaskExecutor, LocalExecutor, SerialExecutor
from auvtrack.campaigns.runner import ERROR_METRICS, read_results, run_campaign
from auvtrack.campaigns.spec import CampaignError, load_campaign
from auvtrack.cli import main


def table(out):
    return read_results(out).sort_values(["run", "controller"]).reset_index(drop=True)


def _tiny(tmp_path, runs=3, extra=""):
    from tiny_campaign import TINY

    path = tmp_path / f"tiny-{runs}.toml"
    path.write_text(TINY.format(runs=runs) + extra)
    return path


@pytest.fixture(scope="module")
def serial_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("serial")
    spec = load_campaign(_tiny(d))
    res = run_campaign(spec, d / "out", SerialExecutor(), figures=True)
    return spec, d / "out", res


def test_serial_campaign_complete_with_summary_and_figures(serial_run):
    spec, out, res = serial_run
    assert res.complete and res.n_runs == 3
    df = table(out)
    assert list(zip(df["run"], df["controller"], strict=True)) == [(k, c) for k in range(3)
                                                      for c in ("di-pd", "pid")]
    assert (df["status"] == "ok").all()
    for m in ERROR_METRICS:
        assert df[m].notna().all() and (df[m] > 0).all()
    summ = pd.read_csv(out / "summary.csv")
    # summary percentiles recomputed independently from the table
    for c in ("di-pd", "pid"):
        v = df[df["controller"] == c]["max_position_error_m"]
        row = summ[(summ["controller"] == c) & (summ["metric"] == "max_position_error_m")].iloc[0]
        assert row["worst"] == v.max() and row["median"] == v.median()
        assert row["success_rate"] == 1.0
    for name in ("ecdf.png", "worst_runs.png", "error_vs_current_speed_m_s.png",
                 "error_vs_current_direction_from_deg.png",
                 "error_vs_waves_significant_height_m.png", "summary.json", "campaign.json"):
        assert (out / name).stat().st_size > 0
    assert (out / "ecdf.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_local_and_dask_executors_give_identical_tables(serial_run, tmp_path):
    spec, out, _ = serial_run
    ref = table(out)
    run_campaign(spec, tmp_path / "local", LocalExecutor(workers=2), figures=False)
    pd.testing.assert_frame_equal(table(tmp_path / "local"), ref, check_exact=True)
    run_campaign(spec, tmp_path / "dask", DaskExecutor(local_workers=2), figures=False)
    pd.testing.assert_frame_equal(table(tmp_path / "dask"), ref, check_exact=True)
    # the final files are sorted and written the same way: byte-identical
    assert (tmp_path / "dask" / "results.csv").read_bytes() == (out / "results.csv").read_bytes()


def test_resume_after_max_runs_equals_uninterrupted(serial_run, tmp_path):
    spec, out, _ = serial_run
    part = run_campaign(spec, tmp_path / "r", SerialExecutor(), max_runs=1, figures=False)
    assert not part.complete and part.n_complete == 1
    assert len(read_results(tmp_path / "r")) == 2
    assert not (tmp_path / "r" / "summary.csv").exists()
    rest = run_campaign(spec, tmp_path / "r", SerialExecutor(), figures=False)
    assert rest.complete and rest.n_skipped == 1
    pd.testing.assert_frame_equal(table(tmp_path / "r"), table(out), check_exact=True)


def test_killed_campaign_resumes_to_same_table(tmp_path):
    cfg = _tiny(tmp_path, runs=4)
    out = tmp_path / "k"
    cmd = [sys.executable, "-m", "auvtrack", "campaign", str(cfg), "--out", str(out),
           "--executor", "serial", "--quiet", "--no-figures"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    results = out / "results.csv"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # kill once the first run is on disk
        if results.is_file() and len(results.read_text().splitlines()) >= 3:
            break
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    n_before = len(results.read_text().splitlines()) - 1
    assert 2 <= n_before < 8, "the kill must land part-way"
    # a line torn by the kill must not poison the resume
    with open(results, "a") as f:
        f.write("3,123,di-pd,0.1")
    rc = main(cmd[3:])
    assert rc == 0
    ref = tmp_path / "ref"
    run_campaign(load_campaign(cfg), ref, SerialExecutor(), figures=False)
    pd.testing.assert_frame_equal(table(out), table(ref), check_exact=True)


def test_failed_and_invalid_runs_recorded_rest_complete(tmp_path, monkeypatch):
    from tiny_campaign import TINY

    text = TINY.format(runs=4).replace(
        "[scenario_overrides]",
        '"environment.depth_m" = {dist = "list", values = [2.0, 2.0, -1.0, 2.0]}\n'
        "[scenario_overrides]")
    cfg = tmp_path / "fail.toml"
    cfg.write_text(text)
    spec = load_campaign(cfg)
    assert "environment.depth_m" in spec.parameters
    real = runner._run_scenario

    def flaky(sc, seed, controllers):
        if abs(sc.environment.depth_m - 2.0) < 1e-12 and seed == runner.plan_run(spec, 1).run_seed:
            raise RuntimeError("thruster model blew up")
        return real(sc, seed, controllers)

    monkeypatch.setattr(runner, "_run_scenario", flaky)
    res = run_campaign(spec, tmp_path / "f", SerialExecutor(), figures=True)
    assert res.complete
    df = table(tmp_path / "f")
    st = df.groupby("run")["status"].first().to_dict()
    assert st == {0: "ok", 1: "failed", 2: "invalid", 3: "ok"}
    err = df.groupby("run")["error"].first()
    assert "RuntimeError: thruster model blew up" in err[1]
    assert "environment.depth_m=-1.0" in err[2]
    assert df[df["run"].isin([1, 2])][list(ERROR_METRICS)].isna().all().all()
    summ = pd.read_csv(tmp_path / "f" / "summary.csv")
    assert (summ["success_rate"] == 0.5).all()


def test_nonfinite_and_divergence_bound(tmp_path):
    row = runner.metric_row({"status": "ok", "message": "", "max_position_error_m": float("nan"),
                             "envelope": {"feasible": True}}, None)
    assert row["status"] == "nonfinite" and "max_position_error_m" in row["error"]
    row = runner.metric_row({"status": "ok", "message": "", "max_position_error_m": 12.5}, 10.0)
    assert row["status"] == "diverged" and "12.500 m exceeds failure_bound_m=10" in row["error"]
    row = runner.metric_row({"status": "ok", "message": "", "max_position_error_m": 9.0}, 10.0)
    assert row["status"] == "ok"


def test_resume_refuses_a_different_campaign(serial_run, tmp_path, capsys):
    spec, out, _ = serial_run
    other = spec.model_copy(update={"seed": spec.seed + 1})
    with pytest.raises(CampaignError, match="different campaign.*seed"):
        run_campaign(other, out, SerialExecutor())
    cfg = _tiny(tmp_path, runs=5)
    rc = main(["campaign", str(cfg), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("error:") and "runs" in err[0]


def test_replay_reproduces_metrics_exactly(serial_run, tmp_path, capsys):
    spec, out, _ = serial_run
    rc = main(["replay", str(out), "--run", "1", "--out", str(tmp_path / "rp"), "--no-figures"])
    text = capsys.readouterr().out
    assert rc == 0 and "metrics equal the campaign's rows exactly" in text
    import json

    m = json.loads((tmp_path / "rp" / "metrics.json").read_text())
    df = table(out)
    for c in ("di-pd", "pid"):
        row = df[(df["run"] == 1) & (df["controller"] == c)].iloc[0]
        for k in ERROR_METRICS:
            assert m["controllers"][c][k] == row[k]
    assert (tmp_path / "rp" / "timeseries_pid.csv").stat().st_size > 0


def test_replay_detects_a_tampered_row(serial_run, tmp_path, capsys):
    import shutil

    spec, out, _ = serial_run
    copy = tmp_path / "c"
    shutil.copytree(out, copy)
    df = pd.read_csv(copy / "results.csv", dtype=str, keep_default_na=False)
    i = df.index[(df["run"] == "0") & (df["controller"] == "pid")][0]
    df.loc[i, "max_abs_error_x_m"] = repr(float(df.loc[i, "max_abs_error_x_m"]) + 1e-12)
    df.to_csv(copy / "results.csv", index=False)
    rc = main(["replay", str(copy), "--run", "0", "--no-figures"])
    text = capsys.readouterr().out
    assert rc == 1 and "pid.max_abs_error_x_m" in text
