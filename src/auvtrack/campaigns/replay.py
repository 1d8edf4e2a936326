"""Replay one campaign run exactly: same sampled scenario, same run seed, full output.

A campaign folder is treated as received from someone else (``docs/trust.md``): only regular
files inside it are read (``campaign.json``, ``results.csv``; no symbolic link followed), a
user controller's relative file is relative to the folder, never to the working directory, and
the default output folder ``DIR/replay-K`` must not be a link out of it.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from auvtrack._safe import FolderError, check_no_link, open_inside, read_inside
from auvtrack.analysis.metrics import MACHINE_DEPENDENT
from auvtrack.campaigns import runner
from auvtrack.campaigns.spec import (
    CampaignError,
    CampaignSpec,
    RunPlan,
    _format_error,
    check_labels,
    plan_run,
    scenario_for_run,
)
from auvtrack.scenarios.config import (
    ScenarioError,
    resolve_plugin_classes,
    resolve_relative_files,
)

#: the largest campaign.json read [bytes] (one campaign and its base scenario: a few kB)
MAX_CAMPAIGN_JSON = 16 * 1024 * 1024


@dataclass
class Replay:
    """The outcome of :func:`replay_run`."""

    plan: RunPlan
    status: str
    error: str = ""
    rows: dict[str, list[str]] = field(default_factory=dict)
    mismatches: list[str] = field(default_factory=list)
    n_compared: int = 0
    campaign_row_missing: bool = False
    outcome: Any = None


def load_replay(folder: Path) -> tuple[CampaignSpec, dict[str, Any], str]:
    """The campaign, base scenario and scenario label of the campaign folder ``folder``, read
    from its ``campaign.json`` (a regular file inside it); a relative user-controller file or
    vehicle/path file is made absolute against ``folder``. Nothing is imported.

    Examples
    --------
    >>> load_replay(Path("no-such-folder"))
    Traceback (most recent call last):
    ...
    auvtrack.campaigns.spec.CampaignError: 'no-such-folder' is not a campaign folder (no campaign.json)
    """
    from auvtrack.control.user import resolve_controller_spec

    folder = Path(folder)
    label = str(folder / "campaign.json")
    try:
        raw = read_inside(folder, "campaign.json", MAX_CAMPAIGN_JSON, repr(label))
    except FolderError as exc:
        raise CampaignError(str(exc)) from None
    if raw is None:
        raise CampaignError(f"{str(folder)!r} is not a campaign folder (no campaign.json)")
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (ValueError, RecursionError) as exc:
        raise CampaignError(f"{label!r} is damaged: {' '.join(str(exc).split())}") from None
    camp = doc.get("campaign") if isinstance(doc, dict) else None
    base = doc.get("base_scenario") if isinstance(doc, dict) else None
    if not isinstance(camp, dict) or not isinstance(base, dict):
        raise CampaignError(f"{label!r} is damaged: expected a table with the tables 'campaign' "
                            "and 'base_scenario'")
    camp = dict(camp)
    if isinstance(camp.get("controllers"), list):  # relative to the folder, not the cwd
        camp["controllers"] = [resolve_controller_spec(c, folder.resolve()) if isinstance(c, str)
                               else c for c in camp["controllers"]]
    if isinstance(camp.get("plugins"), dict):
        camp["plugins"] = resolve_plugin_classes(camp["plugins"], folder.resolve())
    try:
        spec = CampaignSpec.model_validate(camp)
    except ValidationError as exc:
        raise CampaignError(_format_error(exc, repr(label))) from None
    base = resolve_relative_files(base, folder.resolve())
    check_labels(spec, label, base)  # a label flown is defined in the saved base scenario
    return spec, base, str(doc.get("scenario_label", ""))


def _saved_rows(folder: Path, k: int, n_cols: int) -> dict[str, list[str]]:
    """Run ``k``'s rows of ``folder/results.csv`` by controller (a regular file inside)."""
    label = str(folder / "results.csv")
    try:
        fh = open_inside(folder, "results.csv", repr(label))
    except FolderError as exc:
        raise CampaignError(str(exc)) from None
    if fh is None:
        return {}
    saved: dict[str, list[str]] = {}
    with io.TextIOWrapper(fh, encoding="utf-8", errors="replace", newline="") as text:
        reader = csv.reader(text)
        try:
            for r in reader:  # streamed: a campaign's results can be large
                if r and r[0] == str(k) and len(r) == n_cols:
                    saved[r[2]] = r
        except csv.Error as exc:
            raise CampaignError(f"{label!r} line {reader.line_num}: {exc}") from None
    return saved


def replay_run(folder: Path, k: int, out: Path | None = None, figures: bool = True) -> Replay:
    """Re-run run ``k`` of the campaign in ``folder``, write it with
    :func:`auvtrack.analysis.report.write_run` into ``out`` (default ``folder/replay-K``, which
    must not be a link) and compare its result rows, cell by cell as text (floats by ``repr``:
    exact), with the campaign's ``results.csv``.
    """
    from auvtrack.analysis.report import write_run

    folder = Path(folder)
    spec, base, label = load_replay(folder)
    plan = plan_run(spec, k)
    if out is None:
        check_no_link(folder, f"replay-{k}")
        out = folder / f"replay-{k}"
    try:
        sc = scenario_for_run(base, plan, label)
    except ScenarioError as exc:
        return Replay(plan, "invalid", str(exc))
    outcome = runner._run_scenario(sc, plan.run_seed, tuple(spec.controllers))
    write_run(outcome, Path(out), figures=figures)
    results = folder / "results.csv"
    cols = runner.file_columns(spec, results)  # an older campaign's file: its own columns
    metric_columns = runner.metric_columns_of(spec, cols)
    head = {"run": plan.index, "run_seed": plan.run_seed, **plan.parameters}
    rows = {c: [runner.format_cell(v) for v in
                ({**head, "controller": c,
                  **runner.metric_row(outcome.metrics[c], spec.failure_bound_m,
                                      metric_columns)}.get(col)
                 for col in cols)]
            for c in spec.keys}
    rep = Replay(plan, "ok", rows=rows, outcome=outcome)
    saved = _saved_rows(folder, k, len(cols))
    if not saved:
        rep.campaign_row_missing = True
        return rep
    written = dict(zip(spec.keys, spec.controllers, strict=True))
    for c, row in rows.items():
        old = saved.get(c)
        if old is None and written[c] in saved:  # a folder from before the short keys: its
            old = list(saved[written[c]])  # rows named a plug-in by its resolved spec
            old[2] = c
        if old is None:
            rep.mismatches.append(f"{c}: no campaign row")
            continue
        for col, a, b in zip(cols, row, old, strict=True):
            if col in MACHINE_DEPENDENT:  # wall-clock (the NMPC's solve times)
                continue
            rep.n_compared += 1
            if a != b:
                rep.mismatches.append(f"{c}.{col}: replay {a} vs campaign {b}")
    return rep
