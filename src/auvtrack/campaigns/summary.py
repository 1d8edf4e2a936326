"""The end-of-campaign summary: per controller, success rate and error-metric percentiles.

Percentiles are taken over the runs whose status is ``"ok"`` (a diverged, failed, invalid or
non-finite run counts against the success rate and is listed in the figures, but its errors are
not mixed into the distribution of a working controller).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from auvtrack.campaigns.runner import ERROR_METRICS, atomic_write_text, read_results
from auvtrack.campaigns.spec import CampaignSpec


def summarize(df, controllers: list[str]) -> list[dict[str, Any]]:
    """One record per (controller, error metric): n_runs, n_ok, success_rate, median, p95,
    worst and the run index of the worst."""
    records = []
    for c in controllers:
        sub = df[df["controller"] == c]
        ok = sub[sub["status"] == "ok"]
        n, n_ok = len(sub), len(ok)
        for m in ERROR_METRICS:
            vals = ok[m].to_numpy(dtype=float)
            rec = {"controller": c, "metric": m, "n_runs": n, "n_ok": n_ok,
                   "success_rate": n_ok / n if n else float("nan"),
                   "median": float("nan"), "p95": float("nan"), "worst": float("nan"),
                   "worst_run": None}
            if n_ok:
                i = int(np.argmax(vals))
                rec.update(median=float(np.median(vals)), p95=float(np.percentile(vals, 95)),
                           worst=float(vals[i]), worst_run=int(ok["run"].to_numpy()[i]))
            records.append(rec)
    return records


def format_summary(records: list[dict[str, Any]], status_counts: dict[str, dict[str, int]]
                   ) -> str:
    """A plain-text table of :func:`summarize` records."""
    lines = [f"{'controller':<20}{'metric':<30}{'success':>9}{'median':>10}{'p95':>10}"
             f"{'worst':>10}{'worst run':>10}"]
    for r in records:
        wr = "-" if r["worst_run"] is None else str(r["worst_run"])
        lines.append(f"{r['controller']:<20}{r['metric']:<30}"
                     f"{r['n_ok']:>4}/{r['n_runs']:<4}{r['median']:>10.3f}{r['p95']:>10.3f}"
                     f"{r['worst']:>10.3f}{wr:>10}")
    for c, counts in status_counts.items():
        lines.append(f"{c}: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    return "\n".join(lines)


def write_summary(spec: CampaignSpec, out: Path, figures: bool = True):
    """Write ``summary.csv``, ``summary.json`` (and the figures) of a complete campaign folder.

    Returns ``(text_table, files)``.
    """
    import pandas as pd

    out = Path(out)
    df = read_results(out)
    records = summarize(df, spec.controllers)
    counts = {c: {str(k): int(v) for k, v in
                  df[df["controller"] == c]["status"].value_counts().items()}
              for c in spec.controllers}
    files = [atomic_write_text(out / "summary.csv", pd.DataFrame(records).to_csv(index=False))]
    doc = {c: {"status_counts": counts[c],
               "metrics": {r["metric"]: {k: r[k] for k in ("median", "p95", "worst", "worst_run")}
                           for r in records if r["controller"] == c},
               "n_runs": next(r["n_runs"] for r in records if r["controller"] == c),
               "success_rate": next(r["success_rate"] for r in records
                                    if r["controller"] == c)}
           for c in spec.controllers}
    files.append(atomic_write_text(out / "summary.json",
                                   json.dumps(doc, indent=2, allow_nan=True) + "\n"))
    if figures:
        from auvtrack.campaigns.plots import campaign_figures

        files += campaign_figures(df, spec, out)
    return format_summary(records, counts), files
