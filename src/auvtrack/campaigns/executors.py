"""Where campaign runs execute: in this process, in local worker processes, or on Dask.

Each executor maps a picklable function over tasks and yields ``(task, result, error)`` in the
order the runs *finish*; ``error`` is the exception text when the call could not be made or its
result not fetched (a worker that died, say), else ``None``. Results never depend on the executor:
every task carries its own seed.

The tasks are taken from their iterable lazily, a bounded window at a time (as many as the local
workers; twice the Dask threads), so that a campaign of ten million runs needs no more memory than
one of twenty and its first result arrives as soon as one run has been flown.

``map_unordered(fn, tasks, timeout_s=T, on_timeout=g)`` stops a run after ``T`` seconds of wall
time in its worker and yields ``(task, g(task), None)`` instead of its result: the local executor
kills the worker that ran it and starts another, Dask cancels it (a Dask worker cannot stop a
thread, so the run goes on in the background and its result is dropped), and the serial
executor, which cannot stop a run in its own thread, gives a run that took longer the same
record when it returns.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading
import time
import uuid
from asyncio import CancelledError
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import Any
from urllib.parse import urlsplit

#: ``prctl`` option of Linux: the signal this process receives when its parent ends
_PR_SET_PDEATHSIG = 1
#: how often a local worker checks that the campaign's process is still there [s]
WATCHDOG_PERIOD_S = 0.25


def _warn(text: str) -> None:
    print(f"warning: {' '.join(text.split())}", file=sys.stderr, flush=True)


class SerialExecutor:
    """Run tasks one after the other in this process (tests, debugging).

    Examples
    --------
    >>> [r for _, r, _ in SerialExecutor().map_unordered(abs, [-1, 2])]
    [1, 2]
    """

    name = "serial"

    def map_unordered(self, fn: Callable, tasks: Iterable, *, timeout_s: float | None = None,
                      on_timeout: Callable | None = None
                      ) -> Iterator[tuple[Any, Any, str | None]]:
        for t in tasks:
            t0 = time.perf_counter()
            try:
                result = fn(t)
            except Exception as exc:  # noqa: BLE001 - recorded as a failed run
                yield t, None, f"{type(exc).__name__}: {exc}"
                continue
            if timeout_s is not None and on_timeout is not None and (
                    time.perf_counter() - t0 > timeout_s):
                result = on_timeout(t)
            yield t, result, None

    def close(self) -> None:
        pass


def _timed_out(task: Any, timeout_s: float, on_timeout: Callable | None) -> tuple[Any, str | None]:
    """``(result, error)`` of a run stopped after ``timeout_s``: ``on_timeout``'s record, or
    an error (not a result: a resume retries it) without one."""
    if on_timeout is None:
        return None, f"the run took longer than timeout_s={timeout_s:g} s"
    return on_timeout(task), None


# ----- local worker processes ------------------------------------------------------------------
def _die_with_parent(parent_pid: int) -> None:
    """End this worker process when the campaign's process ends, however it ends (SIGKILL,
    SIGTERM, a crash): Linux's ``PR_SET_PDEATHSIG`` kills it at once; a watchdog thread, on every
    platform, ends it within ``WATCHDOG_PERIOD_S`` of the parent's end (its parent pid changes on
    POSIX; ``multiprocessing``'s parent sentinel becomes ready on Windows)."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0,
                                                    0)
        except (OSError, AttributeError):  # no prctl in this libc: the watchdog alone
            pass
    ppid = os.getppid()  # the campaign's process, or a fork server that ends with it

    def parent_gone() -> bool:
        if os.name != "posix":
            return False
        if os.getppid() != ppid:
            return True
        if ppid != parent_pid:
            try:
                os.kill(parent_pid, 0)
            except ProcessLookupError:
                return True
            except OSError:
                pass
        return False

    if parent_gone():  # the parent ended before the death signal was set
        os._exit(1)
    parent = multiprocessing.parent_process()
    sentinel = getattr(parent, "sentinel", None) if os.name != "posix" else None

    def watch() -> None:
        from multiprocessing.connection import wait

        while True:
            if sentinel is not None:
                if wait([sentinel], timeout=WATCHDOG_PERIOD_S):
                    os._exit(1)
            else:
                time.sleep(WATCHDOG_PERIOD_S)
            if parent_gone():
                os._exit(1)

    threading.Thread(target=watch, name="auvtrack-watchdog", daemon=True).start()


def _worker_main(conn, fn: Callable, parent_pid: int) -> None:
    """A local worker: run ``fn`` on each task received, send back ``(result, error, elapsed)``.

    It ignores SIGINT (Ctrl-C reaches the whole process group, and the parent alone decides:
    it stops the workers instead of every worker printing a traceback) and takes SIGTERM's
    default action (a forked worker would otherwise inherit the parent's handler)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent(parent_pid)
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        t0 = time.perf_counter()
        try:
            result, error = fn(task), None
        except Exception as exc:  # noqa: BLE001 - reported to the parent
            result, error = None, f"{type(exc).__name__}: {exc}"
        elapsed = time.perf_counter() - t0
        try:
            conn.send((result, error, elapsed))
        except (EOFError, OSError):
            return
        except Exception as exc:  # noqa: BLE001 - a result that does not pickle
            conn.send((None, f"{type(exc).__name__}: {exc}", elapsed))


class _Worker:
    """One local worker process, its pipe, and the task it runs (``None`` when idle)."""

    def __init__(self, ctx, fn: Callable):
        parent_end, child_end = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child_end, fn, os.getpid()),
                                daemon=True, name="auvtrack-worker")
        self.proc.start()
        child_end.close()
        self.conn = parent_end
        self.task: Any = None
        self.started = 0.0

    def send(self, task: Any) -> None:
        self.conn.send(task)
        self.task, self.started = task, time.monotonic()

    def exit_text(self) -> str:
        self.proc.join(timeout=1.0)
        code = self.proc.exitcode
        how = (f"killed by signal {-code}" if code is not None and code < 0
               else f"exit code {code}")
        return f"worker process {self.proc.pid} died ({how})"

    def kill(self) -> None:
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join(timeout=1.0)
        self.conn.close()


class LocalExecutor:
    """``workers`` local processes (default: all cores), one run at a time each.

    The workers end with the campaign's process however it ends (Ctrl-C, SIGTERM, SIGKILL); a
    worker that dies loses only its own run (reported as an error, retried by a resume) and is
    replaced; a run past ``timeout_s`` has its worker killed and replaced.

    Examples
    --------
    >>> ex = LocalExecutor(workers=2)
    >>> sorted(r for _, r, _ in ex.map_unordered(abs, [-3, 1, -2]))
    [1, 2, 3]
    """

    name = "local"

    def __init__(self, workers: int | None = None):
        if workers is not None and workers < 1:
            raise ValueError(f"--workers must be >= 1, got {workers}")
        self.workers = workers or os.cpu_count() or 1

    def map_unordered(self, fn, tasks, *, timeout_s=None, on_timeout=None):
        from multiprocessing.connection import wait

        ctx = multiprocessing.get_context()
        it = iter(tasks)
        pool: list[_Worker] = []
        exhausted = finished = False
        try:
            while True:
                # hand a task to every idle worker (starting workers up to the limit)
                while not exhausted:
                    idle = next((w for w in pool if w.task is None), None)
                    if idle is None and len(pool) >= self.workers:
                        break
                    try:
                        task = next(it)
                    except StopIteration:
                        exhausted = True
                        break
                    lost = self._dispatch(ctx, fn, pool, idle, task)
                    if lost is not None:
                        yield task, None, lost
                busy = [w for w in pool if w.task is not None]
                if not busy:
                    break
                wait_s = None
                if timeout_s is not None:
                    now = time.monotonic()
                    wait_s = max(0.0, min(w.started + timeout_s - now for w in busy))
                ready = set(wait([w.conn for w in busy] + [w.proc.sentinel for w in busy],
                                 timeout=wait_s))
                for w in busy:
                    task = w.task
                    if w.conn in ready or w.proc.sentinel in ready:
                        try:
                            result, error, elapsed = w.conn.recv()
                        except (EOFError, OSError):  # the worker died with its run
                            text = w.exit_text()
                            pool.remove(w)
                            w.kill()
                            yield task, None, text
                            continue
                        w.task = None
                        if (error is None and timeout_s is not None and on_timeout is not None
                                and elapsed > timeout_s):
                            result = on_timeout(task)
                        yield task, result, error
                    elif timeout_s is not None and time.monotonic() - w.started > timeout_s:
                        pool.remove(w)  # past its time: this worker is killed and replaced
                        w.kill()
                        yield task, *_timed_out(task, timeout_s, on_timeout)
            finished = True
        finally:
            if finished:
                _stop(pool)
            else:  # interrupted (Ctrl-C, SIGTERM, an error in the caller): stop them now
                _terminate(pool)

    @staticmethod
    def _dispatch(ctx, fn, pool: list[_Worker], idle: _Worker | None, task) -> str | None:
        """Send ``task`` to ``idle`` (or a new worker); a worker found dead is replaced once.
        Returns the error text if the task could not be handed to any worker."""
        for attempt in range(2):
            w = idle if (idle is not None and attempt == 0) else None
            if w is not None and not w.proc.is_alive():
                pool.remove(w)
                w.kill()
                w = None
            if w is None:
                w = _Worker(ctx, fn)
                pool.append(w)
            try:
                w.send(task)
                return None
            except (BrokenPipeError, EOFError, OSError) as exc:
                pool.remove(w)
                w.kill()
                error = f"{type(exc).__name__}: {exc}"
        return error

    def close(self) -> None:
        pass


def _stop(pool: list[_Worker]) -> None:
    """Let idle workers exit (a ``None`` task), then make sure that they did."""
    for w in pool:
        try:
            w.conn.send(None)
        except (OSError, EOFError):
            pass
    deadline = time.monotonic() + 5.0
    for w in pool:
        w.proc.join(timeout=max(0.0, deadline - time.monotonic()))
    _terminate(pool)


def _terminate(pool: list[_Worker]) -> None:
    """Kill the workers (their runs are not recorded: a resumed campaign redoes them): SIGTERM,
    one second for all of them together, then SIGKILL."""
    procs = [w.proc for w in pool]
    for p in procs:
        if p.is_alive():
            p.terminate()
    deadline = time.monotonic() + 1.0
    for p in procs:
        p.join(timeout=max(0.0, deadline - time.monotonic()))
    for w in pool:
        w.kill()


# ----- Dask ------------------------------------------------------------------------------------
#: the scheduler protocols ``--scheduler`` accepts
DASK_PROTOCOLS = ("tcp", "tls")
#: how often the Dask executor looks at the cluster while it waits for runs [s]
DASK_POLL_S = 0.5
#: runs in flight per Dask worker thread (at least ``2 * DASK_WINDOW_PER_THREAD``)
DASK_WINDOW_PER_THREAD = 2


def check_scheduler_address(address: str, tls: dict[str, str] | None = None,
                            protocols: tuple[str, ...] = DASK_PROTOCOLS) -> None:
    """Refuse, in one line, a scheduler address this executor cannot use.

    ``tcp://HOST:PORT`` (or ``HOST:PORT``) and ``tls://HOST:PORT`` are accepted; ``tls://``
    needs the three TLS files, on the command line (``tls``) or in Dask's own configuration
    (``distributed.comm.tls.ca-file``, ``.client.cert``, ``.client.key``).

    Examples
    --------
    >>> check_scheduler_address("tcp://127.0.0.1:8786")
    >>> check_scheduler_address("ucx://127.0.0.1:8786")
    Traceback (most recent call last):
    ...
    ValueError: --scheduler 'ucx://127.0.0.1:8786': protocol 'ucx' is not supported; use tcp://HOST:PORT or tls://HOST:PORT
    """
    if not isinstance(address, str) or not address.strip():
        raise ValueError(f"--scheduler must be an address like tcp://HOST:PORT, got {address!r}")
    proto = address.split("://", 1)[0].lower() if "://" in address else "tcp"
    if proto not in protocols:
        raise ValueError(f"--scheduler {address!r}: protocol {proto!r} is not supported; use "
                         "tcp://HOST:PORT or tls://HOST:PORT")
    if proto == "inproc":  # an in-process cluster (from Python only): no host or port
        return
    rest = address.split("://", 1)[-1]
    try:
        port = urlsplit(f"//{rest}").port
    except ValueError:
        port = None
    if port is None:
        raise ValueError(f"--scheduler {address!r}: expected {proto}://HOST:PORT")
    if tls and proto != "tls":
        raise ValueError(f"--tls-ca-file, --tls-cert and --tls-key need a tls:// scheduler, got "
                         f"--scheduler {address!r}")
    if proto == "tls":
        if tls:
            missing = [flag for flag, key in (("--tls-ca-file", "ca_file"), ("--tls-cert", "cert"),
                                              ("--tls-key", "key")) if not tls.get(key)]
            if missing:
                raise ValueError(f"--scheduler {address!r} needs {', '.join(missing)} as well "
                                 "(all three TLS files)")
            for flag, key in (("--tls-ca-file", "ca_file"), ("--tls-cert", "cert"),
                              ("--tls-key", "key")):
                if not os.path.isfile(tls[key]):
                    raise ValueError(f"{flag} {tls[key]!r}: no such file")
        elif not _dask_tls_configured():
            raise ValueError(f"--scheduler {address!r} needs --tls-ca-file, --tls-cert and "
                             "--tls-key (or Dask's distributed.comm.tls configuration)")


def _dask_tls_configured() -> bool:
    import dask

    get = dask.config.get
    return all(get(k, None) for k in ("distributed.comm.tls.ca-file",
                                      "distributed.comm.tls.client.cert"))


def _timed_call(fn: Callable, task: Any, topic: str | None):
    """Run ``fn(task)`` on a Dask worker: announce its start on ``topic`` (for the client's
    timeout) and return ``(result, elapsed seconds)``."""
    if topic is not None:
        from distributed import get_worker

        worker = get_worker()
        worker.log_event(topic, str(worker.get_current_task()))
    t0 = time.perf_counter()
    result = fn(task)
    return result, time.perf_counter() - t0


class DaskExecutor:
    """Dask distributed: an existing scheduler (``address``) or a loopback ``LocalCluster``.

    ``local_workers=N`` starts ``LocalCluster(n_workers=N, threads_per_worker=1, processes=True,
    host="127.0.0.1", dashboard_address=None)``: no dashboard, and every socket (the scheduler,
    the workers, their HTTP endpoints, on ports the system picks) listens on loopback only.

    ``address`` is ``tcp://HOST:PORT`` or ``tls://HOST:PORT``; TLS takes ``tls`` =
    ``{"ca_file": ..., "cert": ..., "key": ...}`` (mutual TLS: the CA that signed the
    scheduler's certificate, this client's certificate and key, as
    :class:`distributed.security.Security`) or else Dask's own configuration.

    Runs are submitted a window at a time (``DASK_WINDOW_PER_THREAD`` per worker thread, at
    least 4). With no worker connected for ``no_worker_warning_s`` seconds it prints one
    warning line on stderr and goes on waiting (workers may join later; Ctrl-C stops, the same
    command resumes); another line follows if the workers come back and go again.

    Ctrl-C: the runs not finished are cancelled in one message to the scheduler and the client
    (and local cluster) closed within a few seconds; the runs already on disk stay, so
    ``auvtrack campaign`` resumes. A local cluster's workers ignore SIGINT, as
    :class:`LocalExecutor`'s do.
    """

    name = "dask"

    def __init__(self, address: str | None = None, local_workers: int | None = None, *,
                 tls: dict[str, str] | None = None, no_worker_warning_s: float = 60.0):
        from auvtrack._optional import require

        distributed = require("distributed", "dask", "--executor dask")
        Client, LocalCluster = distributed.Client, distributed.LocalCluster

        if (address is None) == (local_workers is None):
            raise ValueError("--executor dask needs exactly one of --scheduler ADDRESS or "
                             "--local-workers N")
        if not (isinstance(no_worker_warning_s, (int, float)) and no_worker_warning_s > 0
                and no_worker_warning_s < float("inf")):
            raise ValueError(f"--dask-no-worker-warning-s must be a positive number of seconds, "
                             f"got {no_worker_warning_s!r}")
        self.no_worker_warning_s = float(no_worker_warning_s)
        self.address = address
        self.cluster = None
        if local_workers is not None:
            if local_workers < 1:
                raise ValueError(f"--local-workers must be >= 1, got {local_workers}")
            if tls:
                raise ValueError("--tls-ca-file, --tls-cert and --tls-key need --scheduler "
                                 "tls://HOST:PORT, not --local-workers")
            # the workers ignore SIGINT (as LocalExecutor's): Ctrl-C reaches the whole process
            # group, and the parent alone decides (it cancels the runs and closes the cluster)
            # instead of every worker process dying with a traceback. They are spawned with
            # the parent's disposition, SIG_IGN, which Python then keeps.
            with _sigint_ignored():
                self.cluster = LocalCluster(n_workers=local_workers, threads_per_worker=1,
                                            processes=True, host="127.0.0.1",
                                            dashboard_address=None,
                                            # its plain HTTP endpoint: loopback, any free port
                                            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
            self.client = Client(self.cluster)
        else:
            check_scheduler_address(address, tls, DASK_PROTOCOLS + ("inproc",))
            kwargs: dict[str, Any] = {}
            if tls:
                from distributed.security import Security

                kwargs["security"] = Security(tls_ca_file=tls["ca_file"],
                                              tls_client_cert=tls["cert"],
                                              tls_client_key=tls["key"], require_encryption=True)
            try:
                self.client = Client(address, timeout=20, **kwargs)
            except (OSError, TimeoutError, ValueError) as exc:
                self.close()
                raise ValueError(f"cannot reach the Dask scheduler {address!r}: "
                                 f"{' '.join(str(exc).split()) or type(exc).__name__}"
                                 ) from None

    def _threads(self) -> int | None:
        """Worker threads connected now (``None`` if the scheduler did not answer)."""
        try:
            return int(sum(self.client.nthreads().values()))
        except Exception:  # noqa: BLE001 - the scheduler is away: as_completed will say
            return None

    def map_unordered(self, fn, tasks, *, timeout_s=None, on_timeout=None):
        from distributed import wait as dask_wait

        it = iter(tasks)
        topic = f"auvtrack-run-start-{uuid.uuid4().hex}" if timeout_s is not None else None
        started: dict[str, float] = {}
        if topic is not None:
            # a run started again (its worker died) starts its clock again
            self.client.subscribe_topic(topic, lambda event: started.__setitem__(
                str(event[1]), time.monotonic()))
        in_flight: dict[str, tuple[Any, Any]] = {}  # key -> (future, task)
        self._outstanding = in_flight
        exhausted = finished = False
        threads = self._threads() or 0
        checked = no_worker_since = time.monotonic()
        warned = False
        try:
            while True:
                window = max(2, threads) * DASK_WINDOW_PER_THREAD
                while not exhausted and len(in_flight) < window:
                    try:
                        task = next(it)
                    except StopIteration:
                        exhausted = True
                        break
                    fut = self.client.submit(_timed_call, fn, task, topic, pure=False)
                    in_flight[fut.key] = (fut, task)
                if not in_flight:
                    break
                try:
                    done = dask_wait([f for f, _ in in_flight.values()], timeout=DASK_POLL_S,
                                     return_when="FIRST_COMPLETED").done
                except TimeoutError:
                    done = ()
                for fut in done:
                    _, task = in_flight.pop(fut.key)
                    started.pop(str(fut.key), None)
                    try:
                        result, elapsed = fut.result()
                    except (Exception, CancelledError) as exc:  # noqa: BLE001 - KilledWorker,
                        # cancelled by another client: not a result, a resume retries it
                        yield task, None, f"{type(exc).__name__}: {exc}"
                    else:
                        if timeout_s is not None and on_timeout is not None and (
                                elapsed > timeout_s):
                            result = on_timeout(task)
                        yield task, result, None
                    fut.release()
                if timeout_s is not None:
                    now = time.monotonic()
                    late = [k for k in in_flight
                            if str(k) in started and now - started[str(k)] > timeout_s]
                    if late:
                        self.client.cancel([in_flight[k][0] for k in late], force=True)
                    for k in late:
                        fut, task = in_flight.pop(k)
                        started.pop(str(k), None)
                        yield task, *_timed_out(task, timeout_s, on_timeout)
                now = time.monotonic()
                if now - checked >= DASK_POLL_S:
                    checked = now
                    seen = self._threads()
                    threads = threads if seen is None else seen
                    if seen:  # workers are back: a later outage warns again
                        no_worker_since, warned = now, False
                    elif not warned and now - no_worker_since >= self.no_worker_warning_s:
                        warned = True
                        where = self.address or "the local cluster"
                        _warn(f"no Dask worker connected to {where} for "
                              f"{now - no_worker_since:.0f} s; still waiting ({len(in_flight)} "
                              "runs queued; Ctrl-C stops, the same command resumes)")
            finished = True
        finally:  # interrupted (Ctrl-C, an error in the caller): cancel the rest now
            self._interrupted = not finished
            self._cancel_outstanding()
            if topic is not None:
                try:
                    self.client.unsubscribe_topic(topic)
                except Exception:  # noqa: BLE001 - the scheduler is gone
                    pass

    def _cancel_outstanding(self) -> None:
        """Cancel every future not yet finished, in one message to the scheduler (one call per
        future took seconds for a few thousand runs). Their runs are not recorded: a resumed
        campaign redoes them."""
        outstanding, self._outstanding = getattr(self, "_outstanding", {}), {}
        left = [f for f, _ in outstanding.values() if not f.done()]
        client = getattr(self, "client", None)
        if left and client is not None:
            try:
                client.cancel(left, force=True)
            except Exception:  # noqa: BLE001 - the scheduler is gone: nothing left to cancel
                pass

    def close(self) -> None:
        """Close the client, then the local cluster. After an interruption each may take at
        most ``INTERRUPTED_CLOSE_S`` seconds (Ctrl-C returns within 5 s); a run still going on
        a worker then is the scheduler's to drop (a local cluster's workers end with this
        process)."""
        interrupted = getattr(self, "_interrupted", False)
        self._cancel_outstanding()
        for part in (getattr(self, "client", None), self.cluster):
            if part is None:
                continue
            try:
                if interrupted:
                    part.close(timeout=INTERRUPTED_CLOSE_S)
                else:
                    part.close()
            except Exception:  # noqa: BLE001 - not closed in time after Ctrl-C: exiting anyway
                if not interrupted:
                    raise


#: how long closing the Dask client, then the local cluster, may take after an interruption [s]
INTERRUPTED_CLOSE_S = 1.5


@contextmanager
def _sigint_ignored():
    """SIGINT ignored in this block (when this is the main thread; elsewhere as is)."""
    try:
        old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: signals are not ours to set
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def make_executor(kind: str = "local", workers: int | None = None, scheduler: str | None = None,
                  local_workers: int | None = None, *, tls: dict[str, str] | None = None,
                  no_worker_warning_s: float = 60.0):
    """An executor by name: ``"local"`` (default), ``"dask"`` or ``"serial"``.

    Examples
    --------
    >>> make_executor("serial").name
    'serial'
    """
    if kind == "local":
        return LocalExecutor(workers)
    if kind == "serial":
        return SerialExecutor()
    if kind == "dask":
        return DaskExecutor(scheduler, local_workers, tls=tls,
                            no_worker_warning_s=no_worker_warning_s)
    raise ValueError(f"--executor must be local, dask or serial, got {kind!r}")
