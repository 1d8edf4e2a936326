"""Run a campaign: plan the runs, execute them anywhere, stream rows to ``DIR/results.csv``.

The folder ``DIR`` holds

- ``campaign.json``: the validated campaign and its base scenario table (what ``replay`` and a
  resumed campaign use; a resumed campaign must match it exactly);
- ``results.csv``: one row per run and controller, appended (whole lines, flushed, fsynced) as
  runs finish, sorted by (run, controller) once the campaign is complete;
- ``summary.csv``/``summary.json`` and the figures (see :mod:`auvtrack.campaigns.summary`).

Floats are written with ``repr`` so that they read back bit for bit (pandas needs
``float_precision="round_trip"``, which :func:`read_results` passes).
"""

from __future__ import annotations

import csv
import errno
import io
import itertools
import json
import math
import os
import sys
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from auvtrack.analysis.metrics import METRICS, failure_metric, mode_of

# shared with the summary and the figures (a lower module: no import circle); re-exported
from auvtrack.campaigns.results import (  # noqa: F401
    ERROR_METRICS,
    METRIC_COLUMNS,
    SUMMARY_METRICS,
    atomic_write_text,
    read_results,
)
from auvtrack.campaigns.spec import (
    CampaignError,
    CampaignSpec,
    RunPlan,
    base_scenario_dict,
    plan_run,
    scenario_for_run,
)
from auvtrack.scenarios.config import ScenarioError, controller_keys

_DROPPED = ("status", "message", "seed", "controller", "envelope",
            # a plug-in's code and options: in campaign.json, not in every row
            "controller_class", "controller_options")
#: Column metrics whose value is read from elsewhere in the record (the envelope check's)
_READ = tuple(m for m in METRICS if m.column and m.read is not None)
#: metrics whose NaN is a value ("never reached"), not a sign of a broken run
_NAN_OK = frozenset(m.name for m in METRICS if m.nan_ok)
_TAIL = ["extra_metrics", "status", "error"]


def columns(spec: CampaignSpec, metric_columns: tuple[str, ...] = METRIC_COLUMNS) -> list[str]:
    """Column names of ``results.csv`` for a campaign (``METRIC_COLUMNS`` unless told)."""
    return ["run", "run_seed", "controller", *spec.parameters, *metric_columns, *_TAIL]


def metric_columns_of(spec: CampaignSpec, cols: list[str]) -> tuple[str, ...]:
    """The metric columns among a ``results.csv`` header ``cols`` of campaign ``spec``."""
    return tuple(cols[3 + len(spec.parameters):-len(_TAIL)])


def file_columns(spec: CampaignSpec, path: Path) -> list[str]:
    """The columns to read and append ``path`` (a ``results.csv``) with: this campaign's
    (:func:`columns`), or the file's own header when it was written while the registry had
    fewer metric columns (its metric columns a prefix of ``METRIC_COLUMNS``: a campaign begun
    before a metric was added resumes, and the newer metrics of its new rows go to
    ``extra_metrics``); :class:`CampaignError` for another campaign's file."""
    cols = columns(spec)
    head = None
    if path.is_file():
        with open(path, encoding="utf-8", newline="") as f:
            head = next(csv.reader(f), None)
    if not head or head == cols:
        return cols
    n = 3 + len(spec.parameters)
    older = metric_columns_of(spec, head)
    if (head[:n] == cols[:n] and head[-len(_TAIL):] == _TAIL
            and older == METRIC_COLUMNS[:len(older)]):
        return head
    raise CampaignError(f"{str(path)!r} has other columns than this campaign writes; use "
                        f"another --out folder")


@dataclass(frozen=True)
class RunTask:
    """Everything a worker needs for one run (picklable, self-contained)."""

    plan: RunPlan
    base: dict[str, Any]
    label: str
    controllers: tuple[str, ...]
    failure_bound_m: float | None = None
    #: the metric columns of the ``results.csv`` the rows go to (an older file may have fewer)
    metric_columns: tuple[str, ...] = METRIC_COLUMNS


_limiter: tuple[int, Any] | None = None  # (len(sys.modules) when made, ThreadpoolController)


def _one_thread():
    """``threadpool_limits(1)`` from a kept ``ThreadpoolController``: inspecting the loaded
    libraries costs ~4 ms a run in a worker, so it is redone only when a module has been
    imported since (a native library may have come with it: the first run's training loads
    scikit-learn's OpenMP)."""
    global _limiter
    from threadpoolctl import ThreadpoolController

    if _limiter is None or _limiter[0] != len(sys.modules):
        _limiter = (len(sys.modules), ThreadpoolController())
    return _limiter[1].limit(limits=1)


def _run_scenario(sc, seed: int, controllers: tuple[str, ...]):
    # one BLAS thread per run: the same floating-point result in every executor, and no
    # oversubscription when one process per core runs; the compiled loop wherever it supports
    # the configuration (each controller's metrics record the engine that ran)
    from auvtrack.analysis.runs import run_scenario

    with _one_thread():
        return run_scenario(sc, seed, controllers)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def metric_row(metrics: dict[str, Any], failure_bound_m: float | None,
               metric_columns: tuple[str, ...] = METRIC_COLUMNS) -> dict[str, Any]:
    """Flatten one controller's metrics into result columns (``metric_columns``; any other
    metric into ``extra_metrics``), with status and error text."""
    cols = set(metric_columns)
    row: dict[str, Any] = {}
    extra = {}
    for key, value in metrics.items():
        if key in _DROPPED:
            continue
        if key in cols:
            row[key] = value
        else:
            extra[key] = value
    for m in _READ:
        value = m.value_of(metrics)
        if m.name in cols:
            row[m.name] = value
        elif value is not None:
            extra[m.name] = value
    row["extra_metrics"] = json.dumps(extra, sort_keys=True) if extra else ""
    status = str(metrics.get("status", "ok"))
    error = _one_line(metrics.get("message", ""))
    if status == "ok":
        bad = [k for k in metric_columns if isinstance(row.get(k), float) and k not in _NAN_OK
               and not math.isfinite(row[k])]
        if bad:
            status, error = "nonfinite", f"metric {bad[0]} is not finite ({row[bad[0]]!r})"
    # the bound applies to the run's headline error (the position error when tracking, the
    # cross-track error in path following: there the timed reference does not apply)
    bounded = failure_metric(mode_of(metrics))
    worst = metrics.get(bounded.name)
    if (status == "ok" and failure_bound_m is not None and isinstance(worst, float)
            and worst > failure_bound_m):
        status = "diverged"
        error = (f"{bounded.label} {worst:.3f} m exceeds failure_bound_m="
                 f"{failure_bound_m:g}")
    row["status"], row["error"] = status, error
    return row


def execute_run(task: RunTask) -> list[dict[str, Any]]:
    """Run one campaign run for all its controllers; never raises for a bad sample or a crash.

    Returns one row per controller. A sample that is not a valid scenario gives status
    ``"invalid"``; an exception inside the simulation gives ``"failed"``; both with the reason.
    """
    plan = task.plan
    head = {"run": plan.index, "run_seed": plan.run_seed, **plan.parameters}
    keys = controller_keys(task.controllers)  # the rows' names (a plug-in's label)
    try:
        sc = scenario_for_run(task.base, plan, task.label)
    except (ScenarioError, CampaignError) as exc:
        return [{**head, "controller": c, "status": "invalid", "error": _one_line(exc)}
                for c in keys]
    try:
        outcome = _run_scenario(sc, plan.run_seed, task.controllers)
    except Exception as exc:  # noqa: BLE001 - a crashed run is recorded, the campaign goes on
        return [{**head, "controller": c, "status": "failed",
                 "error": _one_line(f"{type(exc).__name__}: {exc}")} for c in keys]
    return [{**head, "controller": c,
             **metric_row(outcome.metrics[c], task.failure_bound_m, task.metric_columns)}
            for c in keys]


# ----- files -----------------------------------------------------------------------------------
def format_cell(value: Any) -> str:
    """CSV text of a value; floats by ``repr`` (exact round trip), ``None`` as empty."""
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _csv_lines(rows: list[list[str]]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue()


def saved_campaign(spec: CampaignSpec) -> dict[str, Any]:
    """What ``campaign.json`` holds: the campaign and its base scenario (overrides applied)."""
    from auvtrack.analysis.report import vehicle_record
    from auvtrack.scenarios.config import scenario_from_dict

    base, label = base_scenario_dict(spec)
    campaign = spec.model_dump(mode="json")
    if campaign.get("timeout_s") is None:  # as saved before the field existed: such folders
        campaign.pop("timeout_s", None)  # resume
    if not campaign.get("plugins"):  # likewise
        campaign.pop("plugins", None)
    doc = {"format": 1, "campaign": campaign, "base_scenario": base,
           "scenario_label": label,
           # the base scenario's vehicle, its file and provenance
           "vehicle": vehicle_record(scenario_from_dict(base, label))}
    return json.loads(json.dumps(doc))  # normalised, as it reads back


def load_saved_campaign(out: Path) -> tuple[CampaignSpec, dict[str, Any], str]:
    """The campaign, base scenario and scenario label saved in a campaign folder."""
    path = Path(out) / "campaign.json"
    if not path.is_file():
        raise CampaignError(f"{str(out)!r} is not a campaign folder (no campaign.json)")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        return (CampaignSpec.model_validate(doc["campaign"]), doc["base_scenario"],
                doc["scenario_label"])
    except (ValueError, KeyError, TypeError) as exc:
        raise CampaignError(f"{str(path)!r} is damaged: {_one_line(exc)}") from None


def _read_raw(path: Path, cols: list[str]) -> tuple[list[list[str]], bool]:
    """The whole rows of ``results.csv`` and whether the file holds anything else (a line cut
    by a kill, a row of the wrong length)."""
    text = path.read_text(encoding="utf-8")
    torn = bool(text) and not text.endswith("\n")
    if torn:
        text = text[: text.rfind("\n") + 1]  # a line cut by a kill: that run is redone
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return [], torn
    if rows[0] != cols:
        raise CampaignError(f"{str(path)!r} has other columns than this campaign writes; use "
                            f"another --out folder")
    whole = [r for r in rows[1:] if len(r) == len(cols)]
    return whole, torn or len(whole) != len(rows) - 1


def _run_index(text: str, runs: int) -> int | None:
    """The run index of a row, or ``None`` if it is not one of ``0..runs-1``."""
    try:
        k = int(text)
    except ValueError:
        return None
    return k if 0 <= k < runs else None


def _complete_runs(rows: list[list[str]], controllers: list[str], runs: int
                   ) -> tuple[dict[int, list[list[str]]], str]:
    """The complete runs' rows (sorted by controller), and one line on the rows ignored: a run
    index outside ``0..runs-1``, a controller not in the campaign, a second copy of a row."""
    wanted = set(controllers)
    by_run: dict[int, dict[str, list[str]]] = {}
    outside: list[str] = []
    unknown: list[str] = []
    copies = 0
    for r in rows:
        k = _run_index(r[0], runs)
        if k is None:
            outside.append(r[0])
        elif r[2] not in wanted:
            unknown.append(r[2])
        elif r[2] in by_run.setdefault(k, {}):
            copies += 1  # the first copy wins
        else:
            by_run[k][r[2]] = r
    parts = []
    if outside:
        parts.append(f"{len(outside)} row(s) with a run index outside 0..{runs - 1} "
                     f"(first: {outside[0]!r})")
    if unknown:
        parts.append(f"{len(unknown)} row(s) of a controller not in the campaign "
                     f"(first: {unknown[0]!r})")
    if copies:
        parts.append(f"{copies} duplicate row(s) of a run and controller")
    done = {k: [v[c] for c in sorted(v)] for k, v in by_run.items()
            if all(c in v for c in controllers)}
    return done, "; ".join(parts)


def _pending(runs: int, done: bytearray):
    """The run indices not done, in order, one at a time (``runs`` may be ten million)."""
    return (k for k in range(runs) if not done[k])


def timeout_rows(task: RunTask, timeout_s: float) -> list[dict[str, Any]]:
    """The rows of a run stopped after ``timeout_s`` seconds (status ``"timeout"``)."""
    plan = task.plan
    head = {"run": plan.index, "run_seed": plan.run_seed, **plan.parameters}
    return [{**head, "controller": c, "status": "timeout",
             "error": f"the run took longer than timeout_s={timeout_s:g} s and was stopped"}
            for c in controller_keys(task.controllers)]


#: the lock file of a campaign folder (held while a campaign runs in it)
LOCK_NAME = "campaign.lock"
_locked_here: set[str] = set()  # folders locked by this process (POSIX locks are per process)
_locked_here_guard = threading.Lock()


@contextmanager
def folder_lock(out: Path):
    """Hold ``out/campaign.lock`` while a campaign runs in ``out``.

    A second campaign on the same folder (in this process or another) gets a
    :class:`CampaignError`; the lock of a process that ended, however it ended, is released by
    the operating system, so it never blocks. A folder where the lock file cannot be written
    (read-only) is not locked: nothing can be written there either.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d, folder_lock(Path(d)):
    ...     try:
    ...         with folder_lock(Path(d)):
    ...             pass
    ...     except CampaignError as exc:
    ...         print("refused:", "is in use by another campaign" in str(exc))
    refused: True
    """
    key = os.path.realpath(out)
    with _locked_here_guard:
        if key in _locked_here:
            raise CampaignError(f"{str(out)!r} is in use by another campaign (pid {os.getpid()}, "
                                "this process); wait for it to end or use another --out folder")
        _locked_here.add(key)
    try:
        try:
            fd = os.open(Path(out) / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError:
            yield
            return
        try:
            if not _try_lock(fd):
                try:
                    os.lseek(fd, 0, os.SEEK_SET)
                    holder = os.read(fd, 32).decode("ascii", "replace").strip() or "?"
                except OSError:
                    holder = "?"
                raise CampaignError(f"{str(out)!r} is in use by another campaign (pid {holder}); "
                                    "wait for it to end or use another --out folder")
            try:
                os.ftruncate(fd, 0)
                os.lseek(fd, 0, os.SEEK_SET)
                os.write(fd, f"{os.getpid()}\n".encode("ascii"))
            except OSError:
                pass
            yield
        finally:
            os.close(fd)  # releases the lock
    finally:
        with _locked_here_guard:
            _locked_here.discard(key)


def _try_lock(fd: int) -> bool:
    """An exclusive lock on ``fd`` without waiting (POSIX record lock: not inherited by the
    worker processes, so it ends with this process)."""
    try:
        import fcntl
    except ImportError:  # Windows
        import msvcrt

        try:
            os.lseek(fd, 0, os.SEEK_SET)
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
            return True
        except OSError:
            return False
    try:
        fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except OSError as exc:
        if exc.errno in (errno.EACCES, errno.EAGAIN):
            return False
        return True  # a file system without locks (some network mounts): run unlocked


@dataclass
class CampaignOutcome:
    """What :func:`run_campaign` did."""

    out: Path
    n_runs: int
    n_complete: int
    n_skipped: int
    files: list[Path] = field(default_factory=list)
    summary: Any = None
    #: runs whose worker was lost (one line each); not recorded, so a resume retries them
    lost: list[str] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        return self.n_complete == self.n_runs


def _progress_bar(total: int, initial: int, quiet: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="run", file=sys.stderr, dynamic_ncols=True,
                disable=quiet or not sys.stderr.isatty(), desc="campaign")


def run_campaign(spec: CampaignSpec, out: Path, executor=None, *, max_runs: int | None = None,
                 quiet: bool = True, figures: bool = True) -> CampaignOutcome:
    """Run (or resume) a campaign into folder ``out``.

    Runs already complete in ``out/results.csv`` are skipped; ``max_runs`` caps how many new
    runs this call executes (the rest are left for a later call). A run whose worker process was
    lost (killed, out of memory, the executor broken) is not a result: it is listed in
    ``lost`` and left for a later call. The summary and figures are written once every run is
    complete.

    The runs are planned one at a time as the executor asks for them (a run's inputs depend on
    nothing but the campaign and its index), so memory does not grow with ``spec.runs``. While
    it runs, the folder is locked (:func:`folder_lock`). Rows of ``results.csv`` that are not
    this campaign's (a run index outside ``0..runs-1``, an unknown controller, a second copy)
    are reported in one warning line on stderr and dropped.

    Examples
    --------
    >>> from auvtrack.campaigns.spec import load_campaign
    >>> res = run_campaign(load_campaign("paper-mc"), Path("mc"))  # doctest: +SKIP
    """
    if max_runs is not None and max_runs < 0:
        raise ValueError(f"max_runs must be >= 0, got {max_runs}")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise CampaignError(f"--out {str(out)!r} exists and is not a folder")
    doc = saved_campaign(spec)
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out):
        return _run_locked(spec, out, doc, executor, max_runs, quiet, figures)


def _run_locked(spec: CampaignSpec, out: Path, doc: dict[str, Any], executor, max_runs,
                quiet: bool, figures: bool) -> CampaignOutcome:
    from auvtrack.campaigns.executors import LocalExecutor

    saved_path = out / "campaign.json"
    if saved_path.is_file():
        try:
            old = json.loads(saved_path.read_text(encoding="utf-8"))
        except ValueError:
            old = None
        if old != doc:
            diff = sorted(k for k in ("campaign", "base_scenario")
                          if not old or old.get(k) != doc[k])
            what = ", ".join(sorted(k for k in doc["campaign"]
                                    if not old or old.get("campaign", {}).get(k)
                                    != doc["campaign"][k])) if "campaign" in diff else ""
            raise CampaignError(f"{str(out)!r} holds a different campaign (differs in "
                                f"{what or 'the base scenario'}); resume it with the same file "
                                f"or use another --out folder")
    else:
        atomic_write_text(saved_path, json.dumps(doc, indent=2) + "\n")

    results = out / "results.csv"
    cols = file_columns(spec, results)
    raw, untidy = _read_raw(results, cols) if results.is_file() else ([], False)
    complete, ignored = _complete_runs(raw, list(spec.keys), spec.runs)
    if ignored:
        from auvtrack.campaigns.executors import _warn

        _warn(f"{str(results)!r}: {ignored}; ignored and dropped from the file")
    kept = [r for k in sorted(complete) for r in complete[k]]
    if not results.is_file() or untidy or len(kept) != len(raw):
        atomic_write_text(results, _csv_lines([cols, *kept]))  # drop partial runs and strays
    del raw, kept
    done = bytearray(spec.runs)  # one byte a run: 10 MB at the largest campaign
    for k in complete:
        done[k] = 1
    n_done = n_skipped = len(complete)
    del complete
    base, label = doc["base_scenario"], doc["scenario_label"]
    controllers = tuple(spec.controllers)
    metric_cols = metric_columns_of(spec, cols)
    tasks = (RunTask(plan_run(spec, k), base, label, controllers, spec.failure_bound_m,
                     metric_cols)
             for k in itertools.islice(_pending(spec.runs, done), max_runs))

    executor = executor or LocalExecutor()
    options: dict[str, Any] = {}
    if spec.timeout_s is not None:  # only then: an executor need not know about timeouts
        timeout_s = spec.timeout_s
        options = {"timeout_s": timeout_s,
                   "on_timeout": lambda task: timeout_rows(task, timeout_s)}
    lost: list[str] = []
    bar = _progress_bar(spec.runs, n_done, quiet)
    runs = executor.map_unordered(execute_run, tasks, **options)
    try:
        with open(results, "a", encoding="utf-8", newline="") as f:
            for task, rows, err in runs:
                if err is not None:  # the worker itself was lost (killed, out of memory):
                    lost.append(f"run {task.plan.index}: {_one_line(err)}")  # not a result:
                    continue  # a resumed campaign retries it
                lines = [[format_cell(r.get(c)) for c in cols]
                         for r in sorted(rows, key=lambda r: r["controller"])]
                f.write(_csv_lines(lines))  # one write per run: whole lines only
                f.flush()
                os.fsync(f.fileno())
                k = task.plan.index
                if not done[k]:
                    done[k] = 1
                    n_done += 1
                bar.update(1)
    finally:
        # interrupted (Ctrl-C) or not, the executor's own clean-up runs now, before close():
        # the local one stops its workers, Dask cancels the runs not yet finished
        stop = getattr(runs, "close", None)
        if stop is not None:
            stop()
        bar.close()
        executor.close()

    outcome = CampaignOutcome(out, spec.runs, n_done, n_skipped, lost=lost)
    if outcome.complete:
        final, _ = _read_raw(results, cols)
        final.sort(key=lambda r: (int(r[0]), r[2]))  # by run, then controller (stable)
        final = [r for i, r in enumerate(final)
                 if i == 0 or (r[0], r[2]) != (final[i - 1][0], final[i - 1][2])]
        atomic_write_text(results, _csv_lines([cols, *final]))
        del final
        from auvtrack.campaigns.summary import write_summary

        outcome.summary, outcome.files = write_summary(spec, out, figures=figures)
    return outcome
