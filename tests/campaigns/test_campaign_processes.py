"""A campaign's processes end with it (SIGKILL, SIGTERM), one campaign per folder, a per-run
timeout, rows that are not the campaign's, and planning that does not grow with ``runs``."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from auvtrack.campaigns import runner
from auvtrack.campaigns.executors import LocalExecutor, SerialExecutor
from auvtrack.campaigns.runner import read_results, run_campaign
from auvtrack.campaigns.spec import CampaignError, load_campaign
from auvtrack.cli import main

LINUX_PROC = pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux /proc")


def table(out):
    return read_results(out).sort_values(["run", "controller"]).reset_index(drop=True)


def _children(pid: int) -> list[int]:
    """Child processes of ``pid`` (of any of its threads), from /proc."""
    kids = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            kids += [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            pass
    return kids


def _running(pid: int) -> bool:
    """``pid`` exists and is not a zombie (a dead child its new parent has not reaped yet)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return Path("/proc/self").exists() is False  # no /proc: os.kill has answered
    return state not in ("Z", "X")


def _wait_for_rows(path: Path, n: int, proc, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.is_file() and len(path.read_text().splitlines()) >= n + 1:
            return
        if proc.poll() is not None:
            raise AssertionError(f"the campaign ended early: {proc.stderr.read().decode()!r}")
        time.sleep(0.05)
    raise AssertionError("no result row in time")


def _start_campaign(cfg, out, *extra):
    cmd = [sys.executable, "-m", "auvtrack", "campaign", str(cfg), "--out", str(out),
           "--quiet", "--no-figures", *extra]
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)


# ----- the workers end with the campaign --------------------------------------------------------
@LINUX_PROC
@pytest.mark.parametrize("sig", ["SIGKILL", "SIGTERM"])
def test_local_workers_end_with_a_killed_or_terminated_campaign(sig, tiny_campaign, tmp_path):
    runs = 40
    cfg = tiny_campaign(runs=runs)
    out = tmp_path / "c"
    proc = _start_campaign(cfg, out, "--workers", "2")
    _wait_for_rows(out / "results.csv", 2, proc)  # a run on disk, the workers busy
    workers = _children(proc.pid)
    assert len(workers) == 2 and all(_running(w) for w in workers), workers
    os.kill(proc.pid, getattr(signal, sig))  # the main process only, as `timeout` or a batch
    proc.wait(timeout=30)  # scheduler does
    err = proc.stderr.read().decode()
    if sig == "SIGTERM":  # stopped as by Ctrl-C: one line, its own exit status
        assert proc.returncode == 143 and "Traceback" not in err, (proc.returncode, err[-400:])
        assert err.strip().splitlines()[-1].startswith("error: terminated (SIGTERM)")
    else:
        assert proc.returncode == -signal.SIGKILL
    deadline = time.monotonic() + 5.0
    while any(_running(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [w for w in workers if _running(w)], "workers outlived their campaign"
    # what was computed is kept and the same command resumes to the uninterrupted table
    n_done = len(set(read_results(out)["run"]))
    assert 1 <= n_done < runs
    assert main(["campaign", str(cfg), "--out", str(out), "--executor", "serial", "--quiet",
                 "--no-figures"]) == 0
    ref = tmp_path / "ref"
    run_campaign(load_campaign(cfg), ref, SerialExecutor(), figures=False)
    pd.testing.assert_frame_equal(table(out), table(ref), check_exact=True)


@pytest.mark.skipif(os.name != "posix", reason="the POSIX watchdog")
def test_the_watchdog_alone_ends_a_worker_whose_parent_was_killed(tmp_path):
    # the parent-pid watchdog is the fallback where PR_SET_PDEATHSIG is missing: switch the
    # death signal off (prctl option 0 is refused by the kernel) and kill the parent
    pidfile = tmp_path / "worker.pid"
    script = textwrap.dedent(f"""
        import os, time
        from auvtrack.campaigns import executors
        executors._PR_SET_PDEATHSIG = 0

        def task(t):
            open({str(pidfile)!r}, "w").write(str(os.getpid()))
            time.sleep(t)

        if __name__ == "__main__":
            for _ in executors.LocalExecutor(1).map_unordered(task, [120.0]):
                pass
    """)
    path = tmp_path / "parent.py"
    path.write_text(script)
    proc = subprocess.Popen([sys.executable, str(path)], stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while not (pidfile.is_file() and pidfile.read_text()) and time.monotonic() < deadline:
        time.sleep(0.05)
    worker = int(pidfile.read_text())
    assert _running(worker)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    deadline = time.monotonic() + 5.0
    while _running(worker) and time.monotonic() < deadline:
        time.sleep(0.05)
    if _running(worker):
        os.kill(worker, signal.SIGKILL)
        raise AssertionError("the watchdog did not end the orphaned worker")


def test_a_dead_worker_loses_only_its_own_run(tiny_campaign, tmp_path, monkeypatch):
    if not hasattr(os, "fork"):
        pytest.skip("the patched worker needs the fork start method")
    spec = load_campaign(tiny_campaign(runs=4))
    doomed = runner.plan_run(spec, 1).run_seed
    real = runner._run_scenario

    def dies_on_run_1(sc, seed, controllers):
        if seed == doomed:
            os._exit(9)
        return real(sc, seed, controllers)

    monkeypatch.setattr(runner, "_run_scenario", dies_on_run_1)
    res = run_campaign(spec, tmp_path / "o", LocalExecutor(workers=1), figures=False)
    assert len(res.lost) == 1 and res.lost[0].startswith("run 1: worker process")
    assert "exit code 9" in res.lost[0]
    assert sorted(set(read_results(tmp_path / "o")["run"])) == [0, 2, 3]  # its worker replaced


# ----- one campaign per folder ------------------------------------------------------------------
@LINUX_PROC
def test_a_second_campaign_on_the_folder_is_refused_and_a_dead_ones_lock_is_not(
        tiny_campaign, tmp_path, capsys):
    cfg = tiny_campaign(runs=40)
    out = tmp_path / "c"
    proc = _start_campaign(cfg, out, "--workers", "1")
    try:
        _wait_for_rows(out / "results.csv", 2, proc)
        before = (out / "results.csv").read_text()
        rc = main(["campaign", str(cfg), "--out", str(out), "--executor", "serial", "--quiet",
                   "--no-figures"])
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2 and len(err) == 1, err
        assert err[0].startswith("error:") and "in use by another campaign" in err[0]
        assert f"pid {proc.pid}" in err[0]
        # the refused campaign wrote nothing
        assert (out / "results.csv").read_text().startswith(before)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    assert (out / runner.LOCK_NAME).is_file()  # left behind by the killed campaign: stale
    rc = main(["campaign", str(cfg), "--out", str(out), "--executor", "serial", "--quiet",
               "--no-figures"])
    assert rc == 0
    df = table(out)
    assert sorted(df["run"]) == sorted(list(range(40)) * 2)


def test_the_lock_holds_within_one_process_too(tmp_path):
    with runner.folder_lock(tmp_path), pytest.raises(CampaignError, match="in use"):
        with runner.folder_lock(tmp_path):
            pass
    with runner.folder_lock(tmp_path):  # released
        pass


def test_a_read_only_folder_is_not_locked_and_fails_as_before(tiny_campaign, tmp_path, capsys):
    if os.name != "posix" or os.geteuid() == 0:
        pytest.skip("needs a user the file permissions apply to")
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o555)
    try:
        rc = main(["campaign", str(tiny_campaign(runs=2)), "--out", str(out), "--quiet"])
    finally:
        out.chmod(0o755)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "Permission" in err[0]


# ----- the per-run timeout ----------------------------------------------------------------------
@pytest.mark.parametrize("value, needle", [("0", "timeout_s=0: Input should be greater than 0"),
                                           ("-1.5", "timeout_s=-1.5"), ("inf", "timeout_s=inf"),
                                           ('"soon"', "timeout_s='soon'")])
def test_timeout_s_is_validated(value, needle, tiny_campaign, tmp_path, capsys):
    cfg = tiny_campaign(runs=2)
    text = cfg.read_text().replace("seed = 11", f"seed = 11\ntimeout_s = {value}")
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    rc = main(["campaign", str(bad), "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("error:") and needle in err[0]


def test_a_run_past_timeout_s_is_recorded_as_timeout_and_its_worker_replaced(
        tiny_campaign, tmp_path, monkeypatch):
    if not hasattr(os, "fork"):
        pytest.skip("the patched worker needs the fork start method")
    cfg = tiny_campaign(runs=4)
    cfg.write_text(cfg.read_text().replace("seed = 11", "seed = 11\ntimeout_s = 5.0"))
    spec = load_campaign(cfg)
    assert spec.timeout_s == 5.0
    stuck = runner.plan_run(spec, 2).run_seed
    pidfile = tmp_path / "stuck.pid"
    real = runner._run_scenario

    def hangs_on_run_2(sc, seed, controllers):
        if seed == stuck:
            pidfile.write_text(str(os.getpid()))
            time.sleep(120)  # a run that never ends
        return real(sc, seed, controllers)

    monkeypatch.setattr(runner, "_run_scenario", hangs_on_run_2)
    t0 = time.monotonic()
    res = run_campaign(spec, tmp_path / "t", LocalExecutor(workers=2), figures=False)
    took = time.monotonic() - t0
    assert res.complete and not res.lost and took < 60, took
    df = table(tmp_path / "t")
    st = df.groupby("run")["status"].agg(set).to_dict()
    assert st == {0: {"ok"}, 1: {"ok"}, 2: {"timeout"}, 3: {"ok"}}
    row = df[df["run"] == 2].iloc[0]
    assert "timeout_s=5" in row["error"] and row["run_seed"] == stuck
    assert pd.isna(row["max_position_error_m"])
    worker = int(pidfile.read_text())  # the worker that ran it was killed
    with pytest.raises(ProcessLookupError):
        os.kill(worker, 0)
    # the other runs are those of a campaign without the timeout
    monkeypatch.setattr(runner, "_run_scenario", real)
    ref = tmp_path / "ref"
    run_campaign(spec.model_copy(update={"timeout_s": None}), ref, SerialExecutor(),
                 figures=False)
    def others(folder):  # the file's lines (both complete: sorted) but run 2's
        return [x for x in (folder / "results.csv").read_text().splitlines()
                if not x.startswith("2,")]
    assert others(tmp_path / "t") == others(ref) and len(others(ref)) == 1 + 3 * 2


def test_the_serial_executor_records_a_run_that_took_too_long():
    out = list(SerialExecutor().map_unordered(lambda t: time.sleep(t) or t, [0.0, 0.3, 0.0],
                                              timeout_s=0.15, on_timeout=lambda t: "late"))
    assert [r for _, r, _ in out] == [0.0, "late", 0.0]


def test_timeout_s_is_part_of_the_saved_campaign_only_when_set(tiny_campaign, tmp_path):
    spec = load_campaign(tiny_campaign(runs=2))
    assert "timeout_s" not in runner.saved_campaign(spec)["campaign"]  # old folders resume
    timed = spec.model_copy(update={"timeout_s": 30.0})
    assert runner.saved_campaign(timed)["campaign"]["timeout_s"] == 30.0
    run_campaign(spec, tmp_path / "o", SerialExecutor(), max_runs=1, figures=False)
    with pytest.raises(CampaignError, match="differs in timeout_s"):
        run_campaign(timed, tmp_path / "o", SerialExecutor(), figures=False)


# ----- rows that are not this campaign's --------------------------------------------------------
def test_rows_outside_the_campaign_are_warned_about_once_and_dropped(tiny_campaign, tmp_path,
                                                                      capsys):
    cfg = tiny_campaign(runs=3)
    spec = load_campaign(cfg)
    ref = tmp_path / "ref"
    run_campaign(spec, ref, SerialExecutor(), figures=False)
    out = tmp_path / "o"
    run_campaign(spec, out, SerialExecutor(), figures=False)  # complete
    lines = (out / "results.csv").read_text().splitlines()
    row0 = lines[1].split(",", 1)[1]
    with open(out / "results.csv", "a") as f:
        f.write(f"999,{row0}\n-1,{row0}\nseven,{row0}\n{lines[1]}\n{lines[2]}\n")
        f.write(lines[1].replace(",di-pd,", ",nobody,") + "\n")
    capsys.readouterr()
    rc = main(["campaign", str(cfg), "--out", str(out), "--quiet", "--no-figures"])
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert rc == 0 and len(err) == 1 and err[0].startswith("warning:"), err
    for needle in ("3 row(s) with a run index outside 0..2 (first: '999')",
                   "1 row(s) of a controller not in the campaign (first: 'nobody')",
                   "2 duplicate row(s)"):
        assert needle in err[0], err[0]
    assert "3/3 runs complete" in captured.out and "incomplete" not in captured.out
    assert (out / "results.csv").read_bytes() == (ref / "results.csv").read_bytes()
    rc = main(["campaign", str(cfg), "--out", str(out), "--quiet", "--no-figures"])
    assert rc == 0 and capsys.readouterr().err == ""  # dropped: said once


def test_a_stray_row_does_not_count_towards_an_incomplete_campaign(tiny_campaign, tmp_path):
    spec = load_campaign(tiny_campaign(runs=3))
    out = tmp_path / "o"
    run_campaign(spec, out, SerialExecutor(), max_runs=2, figures=False)
    lines = (out / "results.csv").read_text().splitlines()
    with open(out / "results.csv", "a") as f:  # a complete-looking run 999
        for line in lines[1:3]:
            f.write("999," + line.split(",", 1)[1] + "\n")
    res = run_campaign(spec, out, SerialExecutor(), max_runs=0, figures=False)
    assert (res.n_complete, res.n_runs, res.complete) == (2, 3, False)
    res = run_campaign(spec, out, SerialExecutor(), figures=False)
    assert (res.n_complete, res.n_skipped, res.complete) == (3, 2, True)


# ----- planning that does not grow with the number of runs -----------------------------------------
def test_ten_million_runs_plan_only_the_runs_flown(tiny_campaign, tmp_path, monkeypatch):
    cfg = tiny_campaign(runs=10**7)
    spec = load_campaign(cfg)
    planned = []
    real_plan = runner.plan_run
    monkeypatch.setattr(runner, "plan_run", lambda s, k: planned.append(k) or real_plan(s, k))
    res = run_campaign(spec, tmp_path / "big", SerialExecutor(), max_runs=2, figures=False)
    assert res.n_complete == 2 and res.n_runs == 10**7 and planned == [0, 1]
    res = run_campaign(spec, tmp_path / "big", SerialExecutor(), max_runs=2, figures=False)
    assert res.n_skipped == 2 and planned == [0, 1, 2, 3]
    # run k of a ten-million-run campaign is run k of any campaign with that seed
    small = tmp_path / "small"
    run_campaign(load_campaign(tiny_campaign(runs=4)), small, SerialExecutor(), figures=False)
    pd.testing.assert_frame_equal(table(tmp_path / "big"), table(small), check_exact=True)


class _Counting:
    """An iterable of tasks that counts how far it has been read."""

    def __init__(self, tasks):
        self.tasks, self.taken = list(tasks), 0

    def __iter__(self):
        for t in self.tasks:
            self.taken += 1
            yield t


def test_the_local_executor_reads_its_tasks_a_window_at_a_time():
    tasks = _Counting([0.05] * 12)
    ex = LocalExecutor(workers=2)
    ahead = []
    for n, _ in enumerate(ex.map_unordered(time.sleep, tasks), start=1):
        ahead.append(tasks.taken - n)
    # read when a worker is free: the run being yielded and at most one other in flight
    assert len(ahead) == 12 and max(ahead) <= 1, ahead


def test_cli_refuses_negative_max_runs(tiny_campaign, tmp_path, capsys):
    rc = main(["campaign", str(tiny_campaign()), "--out", str(tmp_path / "o"), "--max-runs", "-1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and err == ["error: --max-runs must be >= 0, got -1"]
