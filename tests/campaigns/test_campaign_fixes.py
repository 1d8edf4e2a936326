"""Campaign fixes of issue 12: bad dotted paths refused up front, lost workers are not results,
Ctrl-C stops the campaign and its workers quickly and the folder resumes."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from auvtrack.campaigns import runner
from auvtrack.campaigns.executors import LocalExecutor, SerialExecutor
from auvtrack.campaigns.runner import read_results, run_campaign
from auvtrack.campaigns.spec import CampaignError, load_campaign
from auvtrack.cli import main


@pytest.mark.parametrize("key, what", [("current.speed_m_s.gust", "current.speed_m_s is a value"),
                                       ("faults.x", "faults is a list"),
                                       ("waves.sea_state.x", "waves.sea_state is a value")])
@pytest.mark.parametrize("table", ["parameters", "scenario_overrides"])
def test_path_below_a_value_or_into_a_list_is_one_error_before_any_run(
        tiny_campaign, tmp_path, capsys, key, what, table):
    value = '{dist = "fixed", value = 0.1}' if table == "parameters" else "0.1"
    text = tiny_campaign(runs=2).read_text().replace(f"[{table}]", f'[{table}]\n"{key}" = {value}')
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    with pytest.raises(CampaignError, match="not a scenario field"):
        load_campaign(cfg)
    rc = main(["campaign", str(cfg), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("error:")
    assert key in err[0] and what in err[0]
    assert not (tmp_path / "out").exists()  # nothing ran, not even the folder


def test_free_form_tables_still_take_any_key(tiny_campaign, tmp_path):
    text = tiny_campaign(runs=2).read_text().replace(
        "[parameters]", '[parameters]\n"sensors.noise_std.meas_u" = {dist = "fixed", value = 0.01}')
    cfg = tmp_path / "ok.toml"
    cfg.write_text(text)
    assert "sensors.noise_std.meas_u" in load_campaign(cfg).parameters


class _LosesRun1:
    """An executor whose worker dies on run 1 (as a killed or out-of-memory process would)."""

    def map_unordered(self, fn, tasks):
        for t in tasks:
            if t.plan.index == 1:
                yield t, None, "BrokenProcessPool: a process in the pool was terminated abruptly"
            else:
                yield t, fn(t), None

    def close(self):
        pass


def test_a_lost_worker_is_not_a_result_and_resume_retries_it(tiny_campaign, tmp_path, capsys):
    cfg = tiny_campaign(runs=3)
    spec = load_campaign(cfg)
    out = tmp_path / "out"
    res = run_campaign(spec, out, _LosesRun1(), figures=False)
    assert not res.complete and res.n_complete == 2
    assert len(res.lost) == 1 and res.lost[0].startswith("run 1: BrokenProcessPool")
    assert sorted(set(read_results(out)["run"])) == [0, 2]
    assert not (out / "summary.json").exists()
    res = run_campaign(spec, out, SerialExecutor(), figures=False)
    assert res.complete and res.n_skipped == 2 and not res.lost
    assert sorted(read_results(out)["run"]) == [0, 0, 1, 1, 2, 2]
    assert (read_results(out)["status"] == "ok").all()


def test_a_killed_local_worker_is_retried(tiny_campaign, tmp_path, monkeypatch):
    if not hasattr(os, "fork"):
        pytest.skip("the patched worker needs the fork start method")
    spec = load_campaign(tiny_campaign(runs=2))
    doomed = runner.plan_run(spec, 1).run_seed
    real = runner._run_scenario

    def dies_on_run_1(sc, seed, controllers):
        if seed == doomed:
            os._exit(9)  # the worker process vanishes, as under SIGKILL or the OOM killer
        return real(sc, seed, controllers)

    monkeypatch.setattr(runner, "_run_scenario", dies_on_run_1)
    res = run_campaign(spec, tmp_path / "out", LocalExecutor(workers=1), figures=False)
    assert not res.complete and res.lost
    assert any(line.startswith("run 1:") for line in res.lost)
    df = read_results(tmp_path / "out")
    assert 1 not in set(df["run"]) and (df["status"] == "ok").all()
    monkeypatch.setattr(runner, "_run_scenario", real)
    res = run_campaign(spec, tmp_path / "out", SerialExecutor(), figures=False)
    assert res.complete and sorted(set(read_results(tmp_path / "out")["run"])) == [0, 1]


def _children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(c) for c in path.read_text().split()] if path.exists() else []


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux /proc")
def test_ctrl_c_stops_campaign_and_workers_within_5_s_and_resumes(tiny_campaign, tmp_path):
    # enough work that the campaign is still running when the interrupt lands (a run of the
    # tiny campaign costs about 20 ms; with 8 of them the campaign finished before the
    # interrupt in two fresh-venv runs of the suite)
    runs = 40
    cfg = tiny_campaign(runs=runs)
    out = tmp_path / "c"
    cmd = [sys.executable, "-m", "auvtrack", "campaign", str(cfg), "--out", str(out),
           "--workers", "2", "--quiet", "--no-figures"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True,  # its own process group, as a terminal's
                            # Ctrl-C's default action, as in a terminal, whatever this process
                            # inherited (Python keeps an inherited SIG_IGN)
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    results = out / "results.csv"
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:  # interrupt once a run is on disk and workers are busy
        if results.is_file() and len(results.read_text().splitlines()) >= 3:
            break
        time.sleep(0.05)
    workers = _children(proc.pid)
    assert workers, "the campaign should be running its workers"
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does
    proc.wait(timeout=30)
    took = time.monotonic() - t0
    err = proc.stderr.read().decode()
    assert took < 5.0, f"stopping took {took:.1f} s"
    assert proc.returncode == 130 and "Traceback" not in err and "error: interrupted" in err, (
        f"rc {proc.returncode}, {len(results.read_text().splitlines()) - 1} result rows, "
        f"stderr: {err[-400:]!r}")
    time.sleep(0.2)
    alive = [w for w in workers if Path(f"/proc/{w}").exists()
             and "Z" not in Path(f"/proc/{w}/stat").read_text().split()[2]]
    assert not alive, f"workers still running: {alive}"
    n_done = len(set(read_results(out)["run"]))
    assert 1 <= n_done < runs
    rc = main(cmd[3:5] + ["--out", str(out), "--executor", "serial", "--quiet", "--no-figures"])
    assert rc == 0
    df = read_results(out)
    assert sorted(df["run"]) == sorted(list(range(runs)) * 2) and (df["status"] == "ok").all()
