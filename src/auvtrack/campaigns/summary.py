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

from auvtrack.analysis.formatting import controller_label, fmt
from auvtrack.analysis.metrics import headline, metric, metrics_in
from auvtrack.campaigns.results import (  # noqa: F401  (campaign_modes, SUMMARY_METRICS: re-exported)
    SUMMARY_METRICS,
    atomic_write_text,
    campaign_modes,
    read_results,
)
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


def summary_metrics(df, modes: tuple[str, ...] | None = None) -> tuple[str, ...]:
    """The summary metrics of the campaign's modes (by default :func:`campaign_modes` of
    ``df``) that the results table ``df`` has as columns, in order (the registry's
    ``summary`` view: the timed reference's errors only when tracking, the cross-track error
    leading in path following)."""
    modes = campaign_modes(df) if modes is None else modes
    return tuple(m.name for m in metrics_in("summary", modes) if m.name in df.columns)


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
                   paired: list[dict[str, Any]] | None = None,
                   modes: tuple[str, ...] = ("tracking",)) -> str:
    """A plain-text summary of :func:`summarize` records: the headline error of the campaign's
    mode(s) first, the status counts, one row per metric and controller (label and unit, three
    significant digits: median, p95, worst and its run, the mean and its 95 % bootstrap
    interval), and the paired comparisons of the headline errors (every metric's are in
    ``summary_paired.csv``).

    Examples
    --------
    >>> rec = [{"controller": "di-pd", "metric": "rms_cross_track_error_cruise_m",
    ...         "n_runs": 2, "n_ok": 2, "median": 0.1134, "p95": 0.12, "worst": 0.121,
    ...         "worst_run": 1, "mean": 0.11, "ci95_low": 0.1, "ci95_high": 0.12}]
    >>> print(format_summary(rec, {"di-pd": {"ok": 2}}, modes=("following",)))
    ... # doctest: +NORMALIZE_WHITESPACE
    headline error: cruise RMS cross-track error [m] (path following: the timed reference does
    not apply)
    runs: di-pd ok 2
    metric [unit]                     controller  ok  median  p95  worst (run)  mean [95 % CI]
    cruise RMS cross-track error [m]  di-pd  2/2  0.113  0.12  0.121 (1)  0.11 [0.1, 0.12]
    """
    heads = [headline(m) for m in modes]
    lines = ["headline error: " + "; ".join(
        h.axis_label + (" (path following: the timed reference does not apply)"
                        if m == "following" else " (tracking: against the timed reference)"
                        if len(modes) > 1 else "") for h, m in zip(heads, modes, strict=True))]
    lines.append("runs: " + "; ".join(
        f"{controller_label(c)} " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
        for c, counts in status_counts.items()))
    if records:
        lab = max(len(metric(r["metric"]).axis_label) for r in records) + 2
        cw = max(12, max(len(controller_label(r["controller"])) for r in records) + 2)
        lines.append(f"{'metric [unit]':<{lab}}{'controller':<{cw}}{'ok':>7}{'median':>10}"
                     f"{'p95':>10}{'worst (run)':>16}   mean [95 % CI]")
        for r in records:
            wr = "" if r["worst_run"] is None else f" ({r['worst_run']})"
            ci = f"{fmt(r.get('mean'))} [{fmt(r.get('ci95_low'))}, {fmt(r.get('ci95_high'))}]" \
                if "mean" in r else ""
            lines.append(f"{metric(r['metric']).axis_label:<{lab}}"
                         f"{controller_label(r['controller']):<{cw}}"
                         f"{str(r['n_ok']) + '/' + str(r['n_runs']):>7}{fmt(r['median']):>10}"
                         f"{fmt(r['p95']):>10}{fmt(r['worst']) + wr:>16}   {ci}")
    shown = {h.name for h in heads}
    for r in paired or []:
        if r["metric"] not in shown:
            continue
        lines.append(f"{controller_label(r['controller_a'])} - "
                     f"{controller_label(r['controller_b'])}, {metric(r['metric']).axis_label}: "
                     f"mean {fmt(r['paired_mean_diff'])} [{fmt(r['paired_ci95_low'])}, "
                     f"{fmt(r['paired_ci95_high'])}] over {r['n_pairs']} paired runs, Wilcoxon "
                     f"p = {fmt(r['wilcoxon_p'])}")
    if paired:
        lines.append("(the paired comparisons of every metric: summary_paired.csv)")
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
    modes = campaign_modes(df)
    metrics = summary_metrics(df, modes)
    records = summarize(df, list(spec.keys), rng, metrics)
    paired = paired_comparisons(df, list(spec.keys), metrics,
                                bootstrap_streams(rng, metrics, 1))
    counts = {c: {str(k): int(v) for k, v in
                  df[df["controller"] == c]["status"].value_counts().items()}
              for c in list(spec.keys)}
    files = [atomic_write_text(out / "summary.csv", pd.DataFrame(records).to_csv(index=False))]
    if paired:
        files.append(atomic_write_text(out / "summary_paired.csv",
                                       pd.DataFrame(paired).to_csv(index=False)))
    head = headline(modes[0]).name if len(modes) == 1 else None
    doc = {c: {"headline_metric": head, "status_counts": counts[c],
               "metrics": {r["metric"]: {k: r[k] for k in ("median", "p95", "worst", "worst_run",
                                                           "mean", "ci95_low", "ci95_high")}
                           for r in records if r["controller"] == c},
               "paired": _paired_of(c, paired),
               "n_runs": next(r["n_runs"] for r in records if r["controller"] == c),
               "success_rate": next(r["success_rate"] for r in records
                                    if r["controller"] == c)}
           for c in list(spec.keys)}
    files.append(atomic_write_text(out / "summary.json",
                                   json.dumps(doc, indent=2, allow_nan=True) + "\n"))
    if figures:
        from auvtrack.campaigns.plots import campaign_figures

        files += campaign_figures(df, spec, out, metrics, modes)
    return format_summary(records, counts, paired, modes), files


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
