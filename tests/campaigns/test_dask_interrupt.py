"""Ctrl-C during a Dask campaign (issue 12): the runs not finished are cancelled, the call
returns within 5 s, and what finished is on disk, so the campaign resumes.

The interrupt is raised in this process, where Ctrl-C lands: in the caller's loop (the progress
bar's update) or inside the executor's wait for the next run (Dask's ``wait``). The
cluster is in-process (``processes=False``), so no worker processes are started.
"""

from __future__ import annotations

import time

import pytest

from auvtrack.campaigns import runner
from auvtrack.campaigns.executors import DaskExecutor, SerialExecutor
from auvtrack.campaigns.runner import read_results, run_campaign
from auvtrack.campaigns.spec import load_campaign

distributed = pytest.importorskip("distributed")

RUNS = 12


@pytest.fixture
def cluster():
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as c:
        yield c


class _InterruptingBar:
    """A progress bar on which Ctrl-C arrives once the first run is on disk."""

    def update(self, n=1):
        raise KeyboardInterrupt

    def close(self):
        pass


def _interrupting_wait(real):
    calls = []

    def wait(futures, *a, **kw):  # one run finishes, then Ctrl-C while waiting for the next
        calls.append(1)
        if len(calls) > 1:
            raise KeyboardInterrupt
        return real(futures, return_when="FIRST_COMPLETED")
    return wait


@pytest.mark.parametrize("where", ["caller", "executor"])
def test_ctrl_c_cancels_the_dask_runs_returns_and_resumes(where, cluster, tiny_campaign,
                                                          tmp_path, monkeypatch):
    spec = load_campaign(tiny_campaign(runs=RUNS))
    out = tmp_path / "c"
    if where == "caller":
        monkeypatch.setattr(runner, "_progress_bar", lambda *a: _InterruptingBar())
    else:
        monkeypatch.setattr(distributed, "wait", _interrupting_wait(distributed.wait))
    ex = DaskExecutor(address=cluster.scheduler_address)
    futures, cancels, at_close = [], [], []
    submit, cancel, close = ex.client.submit, ex.client.cancel, ex.close

    def spy_submit(*a, **kw):
        futures.append(submit(*a, **kw))
        return futures[-1]

    def spy_cancel(fs, *a, **kw):
        cancels.append(len(list(fs)) if not hasattr(fs, "key") else 1)
        return cancel(fs, *a, **kw)

    def spy_close():
        at_close.extend(f.status for f in futures)
        close()

    monkeypatch.setattr(ex.client, "submit", spy_submit)
    monkeypatch.setattr(ex.client, "cancel", spy_cancel)
    monkeypatch.setattr(ex, "close", spy_close)
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        run_campaign(spec, out, ex, figures=False)
    took = time.monotonic() - t0
    # the whole call, runs included, in well under the 5 s allowed after the interrupt
    assert took < 5.0, f"interrupted campaign took {took:.1f} s"
    # a window of runs was submitted (not all: 2 per worker thread, at least 4); the runs not
    # finished were cancelled before the executor closed, in one message
    assert 4 <= len(futures) < RUNS and "pending" not in at_close, at_close
    assert len(cancels) == 1 and 1 <= cancels[0] < len(futures), cancels
    deadline = time.monotonic() + 5.0  # cancelled: the scheduler forgets the runs not done
    while cluster.scheduler.tasks and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not cluster.scheduler.tasks
    n_done = len(set(read_results(out)["run"]))
    assert 1 <= n_done < RUNS
    monkeypatch.undo()
    res = run_campaign(spec, out, SerialExecutor(), figures=False)  # resumes the rest
    assert res.complete and res.n_skipped == n_done
    assert sorted(set(read_results(out)["run"])) == list(range(RUNS))
