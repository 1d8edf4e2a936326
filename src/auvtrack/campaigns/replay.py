"""Replay one campaign run exactly: same sampled scenario, same run seed, full output."""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from auvtrack.campaigns import runner
from auvtrack.campaigns.spec import RunPlan, plan_run, scenario_for_run
from auvtrack.scenarios.config import ScenarioError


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


def replay_run(folder: Path, k: int, out: Path, figures: bool = True) -> Replay:
    """Re-run run ``k`` of the campaign in ``folder``, write it with
    :func:`auvtrack.analysis.report.write_run` into ``out`` and compare its result rows, cell by
    cell as text (floats by ``repr``: exact), with the campaign's ``results.csv``.
    """
    from auvtrack.analysis.report import write_run

    folder = Path(folder)
    spec, base, label = runner.load_saved_campaign(folder)
    plan = plan_run(spec, k)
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
            for c in spec.controllers}
    rep = Replay(plan, "ok", rows=rows, outcome=outcome)
    saved = {}
    if results.is_file():
        with open(results, encoding="utf-8", newline="") as f:
            for r in csv.reader(f):
                if r and r[0] == str(k) and len(r) == len(cols):
                    saved[r[2]] = r
    if not saved:
        rep.campaign_row_missing = True
        return rep
    for c, row in rows.items():
        old = saved.get(c)
        if old is None:
            rep.mismatches.append(f"{c}: no campaign row")
            continue
        for col, a, b in zip(cols, row, old, strict=True):
            rep.n_compared += 1
            if a != b:
                rep.mismatches.append(f"{c}.{col}: replay {a} vs campaign {b}")
    return rep
