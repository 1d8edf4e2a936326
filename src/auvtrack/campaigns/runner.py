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
import io
import json
import math
import os
import sys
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
from auvtrack.scenarios.config import ScenarioError

_DROPPED = ("status", "message", "seed", "controller", "envelope")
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
    try:
        sc = scenario_for_run(task.base, plan, task.label)
    except (ScenarioError, CampaignError) as exc:
        return [{**head, "controller": c, "status": "invalid", "error": _one_line(exc)}
                for c in task.controllers]
    try:
        outcome = _run_scenario(sc, plan.run_seed, task.controllers)
    except Exception as exc:  # noqa: BLE001 - a crashed run is recorded, the campaign goes on
        return [{**head, "controller": c, "status": "failed",
                 "error": _one_line(f"{type(exc).__name__}: {exc}")} for c in task.controllers]
    return [{**head, "controller": c,
             **metric_row(outcome.metrics[c], task.failure_bound_m, task.metric_columns)}
            for c in task.controllers]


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
    doc = {"format": 1, "campaign": spec.model_dump(mode="json"), "base_scenario": base,
           "scenario_label": label,
           # issue 13: the base scenario's vehicle, its file and provenance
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


def _read_raw(path: Path, cols: list[str]) -> list[list[str]]:
    text = path.read_text(encoding="utf-8")
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]  # a line cut by a kill: that run is redone
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return []
    if rows[0] != cols:
        raise CampaignError(f"{str(path)!r} has other columns than this campaign writes; use "
                            f"another --out folder")
    return [r for r in rows[1:] if len(r) == len(cols)]


def _complete_runs(rows: list[list[str]], controllers: list[str]) -> dict[int, list[list[str]]]:
    by_run: dict[int, dict[str, list[str]]] = {}
    for r in rows:
        by_run.setdefault(int(r[0]), {}).setdefault(r[2], r)  # first copy wins
    return {k: [v[c] for c in sorted(v)] for k, v in by_run.items()
            if all(c in v for c in controllers)}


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

    Examples
    --------
    >>> from auvtrack.campaigns.spec import load_campaign
    >>> res = run_campaign(load_campaign("paper-mc"), Path("mc"))  # doctest: +SKIP
    """
    from auvtrack.campaigns.executors import LocalExecutor

    if max_runs is not None and max_runs < 0:
        raise ValueError(f"max_runs must be >= 0, got {max_runs}")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise CampaignError(f"--out {str(out)!r} exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    doc = saved_campaign(spec)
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
    raw = _read_raw(results, cols) if results.is_file() else []
    done = _complete_runs(raw, spec.controllers)
    kept = [r for k in sorted(done) for r in done[k]]
    if not results.is_file() or len(kept) != len(raw):
        atomic_write_text(results, _csv_lines([cols, *kept]))  # drop partial runs
    pending = [k for k in range(spec.runs) if k not in done]
    if max_runs is not None:
        pending = pending[:max_runs]
    base, label = doc["base_scenario"], doc["scenario_label"]
    tasks = [RunTask(plan_run(spec, k), base, label, tuple(spec.controllers), spec.failure_bound_m,
                     metric_columns_of(spec, cols)) for k in pending]

    executor = executor or LocalExecutor()
    n_skipped = len(done)
    lost: list[str] = []
    bar = _progress_bar(spec.runs, len(done), quiet)
    runs = executor.map_unordered(execute_run, tasks)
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
                done[task.plan.index] = lines
                bar.update(1)
    finally:
        # interrupted (Ctrl-C) or not, the executor's own clean-up runs now, before close():
        # the local one stops its workers, Dask cancels the runs not yet finished
        stop = getattr(runs, "close", None)
        if stop is not None:
            stop()
        bar.close()
        executor.close()

    outcome = CampaignOutcome(out, spec.runs, len(done), n_skipped, lost=lost)
    if outcome.complete:
        atomic_write_text(results, _csv_lines([cols, *[r for k in sorted(done) for r in done[k]]]))
        from auvtrack.campaigns.summary import write_summary

        outcome.summary, outcome.files = write_summary(spec, out, figures=figures)
    return outcome
