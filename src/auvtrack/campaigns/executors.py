"""Where campaign runs execute: in this process, in local worker processes, or on Dask.

Each executor maps a picklable function over tasks and yields ``(task, result, error)`` in the
order the runs *finish*; ``error`` is the exception text when the call could not be made or its
result not fetched (a worker that died, say), else ``None``. Results never depend on the executor:
every task carries its own seed.
"""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from typing import Any


class SerialExecutor:
    """Run tasks one after the other in this process (tests, debugging)."""

    name = "serial"

    def map_unordered(self, fn: Callable, tasks: Iterable) -> Iterator[tuple[Any, Any, str | None]]:
        for t in tasks:
            try:
                yield t, fn(t), None
            except Exception as exc:  # noqa: BLE001 - recorded as a failed run
                yield t, None, f"{type(exc).__name__}: {exc}"

    def close(self) -> None:
        pass


class LocalExecutor:
    """A :class:`concurrent.futures.ProcessPoolExecutor` with ``workers`` processes (default: all
    cores)."""

    name = "local"

    def __init__(self, workers: int | None = None):
        if workers is not None and workers < 1:
            raise ValueError(f"--workers must be >= 1, got {workers}")
        self.workers = workers or os.cpu_count() or 1

    def map_unordered(self, fn, tasks):
        tasks = list(tasks)
        if not tasks:
            return
        # workers ignore SIGINT: Ctrl-C reaches the whole process group, and the parent alone
        # decides (it stops them below) instead of every worker printing a traceback
        pool = ProcessPoolExecutor(max_workers=min(self.workers, len(tasks)),
                                   initializer=_ignore_sigint)
        finished = False
        try:
            futures = {pool.submit(fn, t): t for t in tasks}
            for fut in as_completed(futures):
                try:
                    yield futures[fut], fut.result(), None
                except Exception as exc:  # noqa: BLE001 - e.g. BrokenProcessPool
                    yield futures[fut], None, f"{type(exc).__name__}: {exc}"
            finished = True
        finally:
            if finished:
                pool.shutdown(wait=True)
            else:  # interrupted (Ctrl-C, an error in the caller): stop the workers now
                _terminate(pool)

    def close(self) -> None:
        pass


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _terminate(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and kill the workers (their runs are not recorded: a resumed
    campaign redoes them)."""
    pool.shutdown(wait=False, cancel_futures=True)
    stop = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if stop is not None:
        stop()
        return
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for p in procs:
        p.terminate()
    deadline = time.monotonic() + 1.0  # one second for all of them together, then SIGKILL
    for p in procs:
        p.join(timeout=max(0.0, deadline - time.monotonic()))
    for p in procs:
        if p.is_alive():
            p.kill()
            p.join(timeout=1.0)


class DaskExecutor:
    """Dask distributed: an existing scheduler (``address``) or a loopback ``LocalCluster``.

    ``local_workers=N`` starts ``LocalCluster(n_workers=N, threads_per_worker=1, processes=True,
    host="127.0.0.1", dashboard_address=None)``, so nothing listens beyond loopback.

    Ctrl-C (issue 12): the runs not finished are cancelled in one message to the scheduler and
    the client (and local cluster) closed within a few seconds; the runs already on disk stay,
    so ``auvtrack campaign`` resumes. A local cluster's workers ignore SIGINT, as
    :class:`LocalExecutor`'s do.
    """

    name = "dask"

    def __init__(self, address: str | None = None, local_workers: int | None = None):
        from auvtrack._optional import require

        distributed = require("distributed", "dask", "--executor dask")
        Client, LocalCluster = distributed.Client, distributed.LocalCluster

        if (address is None) == (local_workers is None):
            raise ValueError("--executor dask needs exactly one of --scheduler ADDRESS or "
                             "--local-workers N")
        self.cluster = None
        if local_workers is not None:
            if local_workers < 1:
                raise ValueError(f"--local-workers must be >= 1, got {local_workers}")
            # the workers ignore SIGINT (as LocalExecutor's): Ctrl-C reaches the whole process
            # group, and the parent alone decides (it cancels the runs and closes the cluster)
            # instead of every worker process dying with a traceback. They are spawned with
            # the parent's disposition, SIG_IGN, which Python then keeps.
            with _sigint_ignored():
                self.cluster = LocalCluster(n_workers=local_workers, threads_per_worker=1,
                                            processes=True, host="127.0.0.1",
                                            dashboard_address=None)
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(address, timeout=20)
            except (OSError, TimeoutError) as exc:
                self.close()
                raise ValueError(f"cannot reach the Dask scheduler {address!r}: {exc}") from None

    def map_unordered(self, fn, tasks):
        from distributed import as_completed as dask_completed

        tasks = list(tasks)
        if not tasks:
            return
        futures = [self.client.submit(fn, t, pure=False) for t in tasks]
        self._outstanding = futures
        owner = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        finished = False
        try:
            for fut in dask_completed(futures):
                try:
                    yield owner[fut.key], fut.result(), None
                except Exception as exc:  # noqa: BLE001 - recorded as a failed run
                    yield owner[fut.key], None, f"{type(exc).__name__}: {exc}"
                fut.release()
            finished = True
        finally:  # interrupted (Ctrl-C, an error in the caller): cancel the rest now
            self._interrupted = not finished
            self._cancel_outstanding()

    def _cancel_outstanding(self) -> None:
        """Cancel every future not yet finished, in one message to the scheduler (one call per
        future took seconds for a few thousand runs). Their runs are not recorded: a resumed
        campaign redoes them."""
        futures, self._outstanding = getattr(self, "_outstanding", []), []
        left = [f for f in futures if not f.done()]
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
                  local_workers: int | None = None):
    """An executor by name: ``"local"`` (default), ``"dask"`` or ``"serial"``."""
    if kind == "local":
        return LocalExecutor(workers)
    if kind == "serial":
        return SerialExecutor()
    if kind == "dask":
        return DaskExecutor(scheduler, local_workers)
    raise ValueError(f"--executor must be local, dask or serial, got {kind!r}")
