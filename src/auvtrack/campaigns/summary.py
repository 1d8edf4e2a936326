"""The end-of-campaign summary: per controller, success rate, error-metric percentiles, mean and
its 95 % bootstrap interval; per pair of controllers the paired differences and a Wilcoxon test
(:mod:`auvtrack.campaigns.statistics`; also in ``summary_paired.csv``).

Percentiles are taken over the runs whose status is ``"ok"`` (a diverged, failed, invalid or
non-finite run counts against the success rate and is listed in the figures, but its errors are
not mixed into the distribution of a working controller).

The metrics are the registry's summary metrics (:data:`auvtrack.campaigns.results
.SUMMARY_METRICS`) that ``results.csv`` has as columns (a campaign begun before a metric was
added has none of it). The bootstrap resamples of the four the summary had from its first
version come from the campaign's statistics generator, drawn in the order they always were;
every other metric's come from a generator of its own (:func:`bootstrap_streams`), so adding a
metric to the summary leaves every other interval as it was, bit for bit.
"""

from __future__ import annotations

import json
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from auvtrack.campaigns.results import SUMMARY_METRICS, atomic_write_text, read_results
from auvtrack.campaigns.spec import CampaignSpec

#: The summary's metrics of its first version: their intervals share the campaign's statistics
#: generator (frozen: a metric added later gets a generator of its own instead).
SHARED_STREAM_METRICS = ("max_abs_error_x_m", "max_abs_error_y_m", "rms_position_error_cruise_m",
                         "max_position_error_m")


def bootstrap_streams(rng: np.random.Generator, metrics, part: int = 0
                      ) -> dict[str, np.random.Generator]:
    """The bootstrap generator of each metric: ``rng`` itself for the
    :data:`SHARED_STREAM_METRICS`, for any other a child of ``rng``'s seed sequence keyed by the
    metric's name and ``part`` (0 the per-controller intervals, 1 the paired ones): the same
    for every campaign of that seed, whatever other metrics are summarised.

    Examples
    --------
    >>> from auvtrack.campaigns.statistics import stats_rng
    >>> a = bootstrap_streams(stats_rng(1), ["max_abs_error_x_m", "new_metric_m"])
    >>> b = bootstrap_streams(stats_rng(1), ["new_metric_m"])
    >>> float(a["new_metric_m"].random()) == float(b["new_metric_m"].random())
    True
    """
    ss = rng.bit_generator.seed_seq
    out = {}
    for m in metrics:
        if m in SHARED_STREAM_METRICS:
            out[m] = rng
        else:
            key = (*ss.spawn_key, zlib.crc32(m.encode("utf-8")), int(part))
            out[m] = np.random.default_rng(np.random.SeedSequence(ss.entropy, spawn_key=key))
    return out


def summary_metrics(df) -> tuple[str, ...]:
    """The summary metrics that the results table ``df`` has as columns, in order."""
    return tuple(m for m in SUMMARY_METRICS if m in df.columns)


def summarize(df, controllers: list[str], rng: np.random.Generator | None = None,
              metrics: tuple[str, ...] | None = None) -> list[dict[str, Any]]:
    """One record per (controller, metric of ``metrics``, by default :func:`summary_metrics`):
    n_runs, n_ok, success_rate, median, p95, worst and the run index of the worst, the mean
    and its 95 % bootstrap interval (``ci95_low``, ``ci95_high``; resamples from
    :func:`bootstrap_streams` of ``rng``, by default the statistics generator of seed 0, see
    :mod:`auvtrack.campaigns.statistics`)."""
    from auvtrack.campaigns.statistics import bootstrap_mean_ci, stats_rng

    rng = stats_rng(0) if rng is None else rng
    metrics = summary_metrics(df) if metrics is None else tuple(metrics)
    streams = bootstrap_streams(rng, metrics, 0)
    records = []
    for c in controllers:
        sub = df[df["controller"] == c]
        ok = sub[sub["status"] == "ok"]
        n, n_ok = len(sub), len(ok)
        for m in metrics:
            vals = ok[m].to_numpy(dtype=float)
            rec = {"controller": c, "metric": m, "n_runs": n, "n_ok": n_ok,
                   "success_rate": n_ok / n if n else float("nan"),
                   "median": float("nan"), "p95": float("nan"), "worst": float("nan"),
                   "worst_run": None}
            if n_ok:
                i = int(np.argmax(vals))
                rec.update(median=float(np.median(vals)), p95=float(np.percentile(vals, 95)),
                           worst=float(vals[i]), worst_run=int(ok["run"].to_numpy()[i]))
            rec["mean"], rec["ci95_low"], rec["ci95_high"] = bootstrap_mean_ci(vals, streams[m])
            records.append(rec)
    return records


def format_summary(records: list[dict[str, Any]], status_counts: dict[str, dict[str, int]],
                   paired: list[dict[str, Any]] | None = None) -> str:
    """A plain-text table of :func:`summarize` records (and the paired comparisons)."""
    lines = [f"{'controller':<20}{'metric':<30}{'success':>9}{'median':>10}{'p95':>10}"
             f"{'worst':>10}{'worst run':>10}"]
    for r in records:
        wr = "-" if r["worst_run"] is None else str(r["worst_run"])
        lines.append(f"{r['controller']:<20}{r['metric']:<30}"
                     f"{r['n_ok']:>4}/{r['n_runs']:<4}{r['median']:>10.3f}{r['p95']:>10.3f}"
                     f"{r['worst']:>10.3f}{wr:>10}")
    for c, counts in status_counts.items():
        lines.append(f"{c}: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    if records and "mean" in records[0]:
        lines.append(f"{'controller':<20}{'metric':<30}{'mean':>10}  95 % bootstrap CI")
        lines += [f"{r['controller']:<20}{r['metric']:<30}{r['mean']:>10.3f}  "
                  f"[{r['ci95_low']:.3f}, {r['ci95_high']:.3f}]" for r in records]
    for r in paired or []:
        lines.append(f"{r['controller_a']} - {r['controller_b']}, {r['metric']}: mean "
                     f"{r['paired_mean_diff']:+.3f} [{r['paired_ci95_low']:+.3f}, "
                     f"{r['paired_ci95_high']:+.3f}] over {r['n_pairs']} paired runs, Wilcoxon "
                     f"p = {r['wilcoxon_p']:.3g}")
    return "\n".join(lines)


def write_summary(spec: CampaignSpec, out: Path, figures: bool = True):
    """Write ``summary.csv``, ``summary.json`` (and the figures) of a complete campaign folder.

    Returns ``(text_table, files)``.
    """
    import pandas as pd

    from auvtrack.campaigns.statistics import paired_comparisons, stats_rng

    out = Path(out)
    df = read_results(out)
    rng = stats_rng(spec.seed)  # the bootstrap draws from the campaign's seed
    metrics = summary_metrics(df)
    records = summarize(df, spec.controllers, rng, metrics)
    paired = paired_comparisons(df, spec.controllers, metrics,
                                bootstrap_streams(rng, metrics, 1))
    counts = {c: {str(k): int(v) for k, v in
                  df[df["controller"] == c]["status"].value_counts().items()}
              for c in spec.controllers}
    files = [atomic_write_text(out / "summary.csv", pd.DataFrame(records).to_csv(index=False))]
    if paired:
        files.append(atomic_write_text(out / "summary_paired.csv",
                                       pd.DataFrame(paired).to_csv(index=False)))
    doc = {c: {"status_counts": counts[c],
               "metrics": {r["metric"]: {k: r[k] for k in ("median", "p95", "worst", "worst_run",
                                                           "mean", "ci95_low", "ci95_high")}
                           for r in records if r["controller"] == c},
               "paired": _paired_of(c, paired),
               "n_runs": next(r["n_runs"] for r in records if r["controller"] == c),
               "success_rate": next(r["success_rate"] for r in records
                                    if r["controller"] == c)}
           for c in spec.controllers}
    files.append(atomic_write_text(out / "summary.json",
                                   json.dumps(doc, indent=2, allow_nan=True) + "\n"))
    if figures:
        from auvtrack.campaigns.plots import campaign_figures

        files += campaign_figures(df, spec, out, metrics)
    return format_summary(records, counts, paired), files


_PAIRED_KEYS = ("n_pairs", "paired_mean_diff", "paired_ci95_low", "paired_ci95_high",
                "wilcoxon_p")


def _paired_of(c: str, paired: list[dict[str, Any]]) -> dict[str, dict[str, dict[str, Any]]]:
    """``{other: {metric: stats}}`` of controller ``c``, the difference always ``c - other``
    (a pair computed as other - c is negated, its interval flipped; the p-value is symmetric)."""
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for r in paired:
        if c == r["controller_a"]:
            other, rec = r["controller_b"], {k: r[k] for k in _PAIRED_KEYS}
        elif c == r["controller_b"]:
            other = r["controller_a"]
            rec = {"n_pairs": r["n_pairs"], "paired_mean_diff": -r["paired_mean_diff"],
                   "paired_ci95_low": -r["paired_ci95_high"],
                   "paired_ci95_high": -r["paired_ci95_low"], "wilcoxon_p": r["wilcoxon_p"]}
        else:
            continue
        out.setdefault(other, {})[r["metric"]] = rec
    return out
