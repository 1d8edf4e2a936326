"""Dask: a TLS scheduler (mutual TLS with certificates made here, on loopback only), one-line
refusals of addresses the executor cannot use, a local cluster that listens on loopback only,
a window of runs in flight, a warning when no worker is connected, and the per-run timeout."""

from __future__ import annotations

import os
import shutil
import subprocess
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from auvtrack.campaigns.executors import DaskExecutor, SerialExecutor, check_scheduler_address
from auvtrack.campaigns.runner import run_campaign
from auvtrack.campaigns.spec import load_campaign
from auvtrack.cli import main

distributed = pytest.importorskip("distributed")


def _cluster(**kw):
    """An in-process cluster, its HTTP endpoint on a free loopback port."""
    return distributed.LocalCluster(processes=False, dashboard_address=None,
                                    scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}, **kw)


# ----- refusals, before anything is contacted ---------------------------------------------------
@pytest.mark.parametrize("args, needle", [
    (["--scheduler", "ucx://127.0.0.1:8786"], "protocol 'ucx' is not supported"),
    (["--scheduler", "ws://127.0.0.1:8786"], "protocol 'ws' is not supported"),
    (["--scheduler", "tls://127.0.0.1:8786"], "needs --tls-ca-file, --tls-cert and --tls-key"),
    (["--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", "ca.pem"],
     "needs --tls-cert, --tls-key as well"),
    (["--scheduler", "tcp://127.0.0.1:8786", "--tls-ca-file", "a", "--tls-cert", "b",
      "--tls-key", "c"], "need a tls:// scheduler"),
    (["--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", "nope.pem", "--tls-cert", "b",
      "--tls-key", "c"], "--tls-ca-file 'nope.pem': no such file"),
    (["--scheduler", "tcp://127.0.0.1"], "expected tcp://HOST:PORT"),
    (["--local-workers", "1", "--tls-ca-file", "a", "--tls-cert", "b", "--tls-key", "c"],
     "need --scheduler tls://HOST:PORT"),
    (["--local-workers", "1", "--dask-no-worker-warning-s", "0"],
     "must be a positive number of seconds"),
    (["--local-workers", "1", "--dask-no-worker-warning-s", "nan"],
     "must be a positive number of seconds"),
])
def test_unusable_dask_settings_are_one_error_line(args, needle, tiny_campaign, tmp_path, capsys,
                                                   monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        rc = main(["campaign", str(tiny_campaign()), "--out", str(tmp_path / "o"), "--quiet",
                   "--executor", "dask", *args])
    except SystemExit as exc:  # refused by the argument parser: its one line, status 2
        rc = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("error:"), err
    assert needle in err[0], err[0]
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("args", [["--tls-cert", "x"], ["--dask-no-worker-warning-s", "5"]])
def test_dask_flags_need_the_dask_executor(args, tiny_campaign, tmp_path, capsys):
    rc = main(["campaign", str(tiny_campaign()), "--out", str(tmp_path / "o"), *args])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "need" in err[0] and "--executor dask" in err[0]


def test_dask_tls_configuration_counts_as_tls_settings(monkeypatch):
    import dask

    with pytest.raises(ValueError, match="needs --tls-ca-file"):
        check_scheduler_address("tls://127.0.0.1:8786")
    with dask.config.set({"distributed.comm.tls.ca-file": "ca.pem",
                          "distributed.comm.tls.client.cert": "c.pem"}):
        check_scheduler_address("tls://127.0.0.1:8786")  # Dask's own settings are used


# ----- TLS on loopback ---------------------------------------------------------------------------
def _openssl(*args, cwd):
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True, timeout=60)


def _make_pki(d: Path, name: str) -> dict[str, str]:
    """A CA and one certificate it signed for 127.0.0.1 (server and client use)."""
    d.mkdir()
    _openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out",
             "ca.pem", "-days", "2", "-subj", f"/CN={name} test CA",
             "-addext", "basicConstraints=critical,CA:TRUE",
             "-addext", "keyUsage=critical,keyCertSign,cRLSign", cwd=d)
    _openssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "node.key", "-out", "node.csr",
             "-subj", "/CN=127.0.0.1", cwd=d)
    (d / "ext.cnf").write_text("subjectAltName=IP:127.0.0.1\nbasicConstraints=CA:FALSE\n"
                               "keyUsage=digitalSignature,keyEncipherment\n"
                               "extendedKeyUsage=serverAuth,clientAuth\n"
                               "subjectKeyIdentifier=hash\nauthorityKeyIdentifier=keyid\n")
    _openssl("x509", "-req", "-in", "node.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
             "-CAcreateserial", "-out", "node.pem", "-days", "2", "-extfile", "ext.cnf", cwd=d)
    return {"ca_file": str(d / "ca.pem"), "cert": str(d / "node.pem"),
            "key": str(d / "node.key")}


@pytest.fixture(scope="module")
def tls_cluster(tmp_path_factory):
    if shutil.which("openssl") is None:
        pytest.skip("needs the openssl command to make test certificates")
    from distributed.security import Security

    d = tmp_path_factory.mktemp("pki")
    pki = _make_pki(d / "good", "auvtrack")
    rogue = _make_pki(d / "rogue", "someone else")
    sec = Security(tls_ca_file=pki["ca_file"], tls_scheduler_cert=pki["cert"],
                   tls_scheduler_key=pki["key"], tls_worker_cert=pki["cert"],
                   tls_worker_key=pki["key"], tls_client_cert=pki["cert"],
                   tls_client_key=pki["key"], require_encryption=True)
    with _cluster(n_workers=1, threads_per_worker=1, protocol="tls://", host="127.0.0.1",
                  security=sec) as cluster:
        assert cluster.scheduler_address.startswith("tls://127.0.0.1:")
        yield cluster.scheduler_address, pki, rogue


def test_a_campaign_on_a_tls_scheduler_equals_the_local_run(tls_cluster, tiny_campaign, tmp_path,
                                                            capsys):
    address, pki, _ = tls_cluster
    cfg = tiny_campaign(runs=3)
    ref = tmp_path / "ref"
    run_campaign(load_campaign(cfg), ref, SerialExecutor(), figures=False)
    out = tmp_path / "tls"
    rc = main(["campaign", str(cfg), "--out", str(out), "--quiet", "--no-figures",
               "--executor", "dask", "--scheduler", address, "--tls-ca-file", pki["ca_file"],
               "--tls-cert", pki["cert"], "--tls-key", pki["key"]])
    assert rc == 0, capsys.readouterr().err
    assert (out / "results.csv").read_bytes() == (ref / "results.csv").read_bytes()


def test_a_certificate_the_scheduler_does_not_trust_is_one_error_line(tls_cluster, tiny_campaign,
                                                                       tmp_path, capsys):
    address, pki, rogue = tls_cluster
    rc = main(["campaign", str(tiny_campaign()), "--out", str(tmp_path / "o"), "--quiet",
               "--executor", "dask", "--scheduler", address, "--tls-ca-file", pki["ca_file"],
               "--tls-cert", rogue["cert"], "--tls-key", rogue["key"]])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("error: cannot reach the Dask "
                                                           f"scheduler {address!r}"), err


# ----- the local cluster listens on loopback only -----------------------------------------------
def _descendants(pid: int) -> list[int]:
    kids = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            kids += [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            pass
    return kids + [g for k in kids for g in _descendants(k)]


def _socket_inodes(pid: int) -> set[str]:
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").glob("*"):
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    return inodes


def _listening() -> dict[str, str]:
    """inode -> local address (hex, as in /proc/net/tcp*) of every TCP socket in LISTEN state."""
    found = {}
    for name in ("tcp", "tcp6"):
        path = Path("/proc/net") / name
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            f = line.split()
            if f[3] == "0A":
                found[f[9]] = f[1].rsplit(":", 1)[0]
    return found


LOOPBACK = {"0100007F", "00000000000000000000000001000000", "0000000000000000FFFF00000100007F"}


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc/net")
def test_the_local_cluster_listens_on_loopback_only_and_starts_no_dashboard():
    before = _socket_inodes(os.getpid())
    ex = DaskExecutor(local_workers=1)
    try:
        pids = [os.getpid(), *_descendants(os.getpid())]
        mine = set().union(*(_socket_inodes(p) for p in pids)) - before
        listening = {i: a for i, a in _listening().items() if i in mine}
        assert len(listening) >= 3, listening  # scheduler, its HTTP endpoint, a worker, ...
        assert set(listening.values()) <= LOOPBACK, listening
        assert ex.cluster.scheduler.address.startswith("tcp://127.0.0.1:")
        # the scheduler's HTTP endpoint (health, metrics) serves no dashboard
        (host, port), = {sk.getsockname()[:2] for sk in
                         ex.cluster.scheduler.http_server._sockets.values()}
        assert host == "127.0.0.1"
        with pytest.raises(urllib.error.HTTPError, match="404"):
            urllib.request.urlopen(f"http://127.0.0.1:{port}/status", timeout=10)
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=10) as r:
            assert r.status == 200
    finally:
        ex.close()


# ----- a window of runs, and no worker for a while --------------------------------------------------
def test_runs_are_submitted_a_window_at_a_time(tiny_campaign, tmp_path, monkeypatch):
    spec = load_campaign(tiny_campaign(runs=12))
    with _cluster(n_workers=1, threads_per_worker=1) as cluster:
        ex = DaskExecutor(address=cluster.scheduler_address)
        most, submit = [], ex.client.submit
        live = []

        def spy(*a, **kw):
            fut = submit(*a, **kw)
            live.append(fut)
            most.append(sum(not f.done() for f in live))
            return fut

        monkeypatch.setattr(ex.client, "submit", spy)
        res = run_campaign(spec, tmp_path / "w", ex, figures=False)
    assert res.complete and len(live) == 12
    assert max(most) <= 4, most  # one thread: the window is the minimum, 2 x 2


def test_no_worker_for_a_while_is_one_warning_and_the_campaign_goes_on(tiny_campaign, tmp_path,
                                                                      capsys):
    cfg = tiny_campaign(runs=3)
    ref = tmp_path / "ref"
    run_campaign(load_campaign(cfg), ref, SerialExecutor(), figures=False)
    with _cluster(n_workers=0, threads_per_worker=1) as cluster:
        ex = DaskExecutor(address=cluster.scheduler_address, no_worker_warning_s=0.5)
        joined = threading.Timer(3.0, lambda: cluster.scale(1))  # a worker comes, late
        joined.start()
        capsys.readouterr()
        t0 = time.monotonic()
        res = run_campaign(load_campaign(cfg), tmp_path / "nw", ex, figures=False)
        joined.join()
    err = capsys.readouterr().err.strip().splitlines()
    assert res.complete and time.monotonic() - t0 >= 3.0
    assert len(err) == 1 and err[0].startswith("warning: no Dask worker connected to "), err
    assert "still waiting" in err[0]
    assert (tmp_path / "nw" / "results.csv").read_bytes() == (ref / "results.csv").read_bytes()


def test_a_dask_run_past_the_timeout_is_cancelled_and_recorded():
    with _cluster(n_workers=1, threads_per_worker=2) as cluster:
        ex = DaskExecutor(address=cluster.scheduler_address)
        t0 = time.monotonic()
        got = {t: (r, e) for t, r, e in ex.map_unordered(
            lambda t: time.sleep(t) or t, [0.0, 6.0, 0.1], timeout_s=2.0,
            on_timeout=lambda t: "late")}
        took = time.monotonic() - t0
        ex.close()
    assert got == {0.0: (0.0, None), 6.0: ("late", None), 0.1: (0.1, None)}
    assert 2.0 <= took < 5.0, took
