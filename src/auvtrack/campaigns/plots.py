"""Campaign figures: metric ECDFs per controller, each metric against each varied parameter,
every run, worst runs. One panel per summary metric (the registry's, as many as there are)."""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

import numpy as np

from auvtrack.analysis.formatting import controller_label
from auvtrack.analysis.metrics import failure_metric, metric
from auvtrack.campaigns.results import SUMMARY_METRICS, campaign_modes
from auvtrack.campaigns.spec import CampaignSpec


def _panels(plt, n: int, legend_rows: int = 0):
    """A figure of ``n`` panels (5 x 3.75 in each; the cells left over hidden) and its axes;
    ``legend_rows`` rows of legend (0.3 in each) are kept free below the panels."""
    from auvtrack.analysis.figures import panel_grid

    rows, cols = panel_grid(n)
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 3.75 * rows + 0.3 * legend_rows),
                             squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat[:n])


def _legend_below(fig, handles, labels, rows: int) -> None:
    """One legend for every panel, in a strip below them (outside every curve), and the
    panels laid out above it."""
    height = fig.get_figheight()
    strip = (0.3 * rows + 0.15) / height
    fig.legend(handles, labels, loc="lower center", ncol=max(1, -(-len(labels) // rows)),
               fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, strip, 1, 1))

_UNITS = (("_m_s2", "m/s²"), ("_m_s", "m/s"), ("_deg_s", "deg/s"), ("_deg", "deg"),
          ("_rpm", "rpm"), ("_m", "m"), ("_s", "s"), ("_hz", "Hz"))


def parameter_label(key: str) -> str:
    """Axis label of a dotted scenario parameter, with its unit read from the name."""
    for suffix, unit in _UNITS:
        if key.endswith(suffix):
            return f"{key} [{unit}]"
    if ".model_errors." in f".{key}":
        return f"{key} (relative error) [-]"
    return f"{key} [-]"


def _save(fig, path: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    from auvtrack.simulation.io import mkstemp_for

    fd, tmp = mkstemp_for(path, prefix=f".{path.name}.")
    with os.fdopen(fd, "wb") as f:
        f.write(buf.getvalue())
    os.replace(tmp, path)
    return path


def campaign_figures(df, spec: CampaignSpec, out: Path,
                     metrics: tuple[str, ...] = SUMMARY_METRICS,
                     modes: tuple[str, ...] | None = None) -> list[Path]:
    """Write ``ecdf.png``, ``error_vs_<parameter>.png``, ``per_run.png`` and ``worst_runs.png``
    into ``out``: one panel per metric of ``metrics``; the legends in a strip below the
    panels, controllers by their short names (:func:`~auvtrack.analysis.formatting
    .controller_label`); ``worst_runs.png`` ranks the runs by the metric the failure bound
    bounds in the campaign's mode (``modes``, by default :func:`~auvtrack.campaigns.results
    .campaign_modes` of ``df``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    files = []
    ok = df[df["status"] == "ok"]
    ctrls = list(spec.keys)
    colors = {c: f"C{i}" for i, c in enumerate(ctrls)}
    modes = campaign_modes(df) if modes is None else modes
    rows = 1 if len(ctrls) <= 4 else 2

    fig, axes = _panels(plt, len(metrics), rows)
    handles: dict[str, Any] = {}
    for ax, m in zip(axes, metrics, strict=True):
        for c in ctrls:
            v = np.sort(ok[ok["controller"] == c][m].to_numpy(dtype=float))
            v = v[np.isfinite(v)]
            n_all = int((df["controller"] == c).sum())
            if len(v):
                y = np.arange(1, len(v) + 1) / n_all  # failed runs keep the curve below 1
                (line,) = ax.step(np.r_[v[0], v], np.r_[0.0, y], where="post",
                                  color=colors[c])
                ax.plot(v, y, "o", ms=3, color=colors[c])  # one dot per run
                handles.setdefault(f"{controller_label(c)} ({len(v)}/{n_all} ok)", line)
        ax.set_xlabel(metric(m).axis_label)
        ax.set_ylabel("fraction of runs [-]")
        ax.set_ylim(0, 1.02)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{spec.name}: ECDF of the metrics over {spec.runs} runs "
                 "(a curve below 1: runs that did not end ok)")
    _legend_below(fig, list(handles.values()), list(handles), rows)
    files.append(_save(fig, out / "ecdf.png"))
    plt.close(fig)

    for key in spec.varied_parameters:
        fig, axes = _panels(plt, len(metrics), rows)
        for ax, m in zip(axes, metrics, strict=True):
            for c in ctrls:
                sub = ok[ok["controller"] == c]
                ax.scatter(sub[key], sub[m], s=18, alpha=0.8, color=colors[c],
                           label=controller_label(c))
            ax.set_xlabel(parameter_label(key))
            ax.set_ylabel(metric(m).axis_label)
            ax.grid(True, alpha=0.3)
        fig.suptitle(f"{spec.name}: the metrics against {key} (successful runs)")
        _legend_below(fig, *axes[0].get_legend_handles_labels(), rows)
        safe = key.replace(".", "_")
        files.append(_save(fig, out / f"error_vs_{safe}.png"))
        plt.close(fig)

    files.append(per_run_figure(df, spec, out / "per_run.png", metrics))

    n_show = 10
    fig, axes = plt.subplots(1, len(ctrls), figsize=(5 * len(ctrls), 0.45 * n_show + 2.2),
                             squeeze=False)
    m = failure_metric(modes[0]).name
    if m not in df.columns:  # results.csv of a campaign begun before the metric was a column
        m = "max_position_error_m"
    for ax, c in zip(axes.flat, ctrls, strict=True):
        sub = df[df["controller"] == c].copy()
        good = sub[sub["status"] == "ok"].sort_values(m, ascending=False).head(n_show)
        bad = sub[sub["status"] != "ok"]
        ax.barh([f"run {int(r)}" for r in good["run"]][::-1], good[m].to_numpy()[::-1],
                color=colors[c])
        ax.set_xlabel(metric(m).axis_label)
        ax.set_ylabel("campaign run")
        note = ("not ok: " + ", ".join(f"run {int(r)} ({s})" for r, s in
                                       zip(bad["run"], bad["status"], strict=True))[:90]) if len(bad) else ""
        ax.set_title(f"{controller_label(c)}: worst {len(good)} successful runs"
                     + (f"\n{note}" if note else ""), fontsize=9)
        ax.grid(True, axis="x", alpha=0.3)
    fig.suptitle(f"{spec.name}: worst runs (replay one with `auvtrack replay DIR --run K`)")
    fig.tight_layout()
    files.append(_save(fig, out / "worst_runs.png"))
    plt.close(fig)
    return files


def per_run_figure(df, spec: CampaignSpec, path: Path,
                   metrics: tuple[str, ...] = SUMMARY_METRICS) -> Path:
    """``per_run.png``: every successful run as a dot per controller and metric of
    ``metrics``, the same run joined across controllers (the paired comparison), and the mean
    as a bar.

    Examples
    --------
    >>> import pandas as pd, tempfile
    >>> from auvtrack.campaigns.spec import load_campaign
    >>> rows = [{"run": k, "controller": c, "status": "ok", **{m: 0.1 * k + (c == "di-pd")
    ...          for m in SUMMARY_METRICS}} for k in range(3) for c in ("di-pd", "adaptive-lssvm")]
    >>> per_run_figure(pd.DataFrame(rows), load_campaign("paper-mc"),
    ...                Path(tempfile.mkdtemp()) / "per_run.png").name
    'per_run.png'
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = df[df["status"] == "ok"]
    ctrls = list(spec.keys)
    fig, axes = _panels(plt, len(metrics))
    for ax, m in zip(axes, metrics, strict=True):
        wide = ok.pivot_table(index="run", columns="controller", values=m, aggfunc="first")
        cols = [c for c in ctrls if c in wide.columns]
        x = np.arange(len(cols), dtype=float)
        pos = {}  # per controller: run -> x position of its dot
        for i, c in enumerate(cols):
            col = wide[c].dropna()
            v = col.to_numpy(dtype=float)
            # spread the dots by rank (deterministic) so that equal values stay visible
            off = (np.argsort(np.argsort(v)) / max(len(v) - 1, 1) - 0.5) * 0.16
            pos[c] = dict(zip(col.index, x[i] + off, strict=True))
        if len(cols) > 1:  # one grey line per run present for every controller
            for run, row in wide[cols].dropna().iterrows():
                ax.plot([pos[c][run] for c in cols], row.to_numpy(dtype=float), color="0.75",
                        lw=0.6, zorder=1)
        for i, c in enumerate(cols):
            v = wide[c].dropna().to_numpy(dtype=float)
            if not len(v):
                continue
            ax.scatter(list(pos[c].values()), v, s=16, color=f"C{ctrls.index(c)}", zorder=2,
                       label=f"{controller_label(c)} ({len(v)} ok)" if ax is axes[0] else None)
            ax.hlines(v.mean(), x[i] - 0.25, x[i] + 0.25, color="k", lw=2, zorder=3)
        ax.set_xticks(x, [controller_label(c) for c in cols], fontsize=8)
        ax.set_xlim(-0.6, len(cols) - 0.4)
        ax.set_ylabel(metric(m).axis_label)
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].plot([], [], color="k", lw=2, label="mean")
    axes[0].plot([], [], color="0.75", lw=0.6, label="same run")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="lower center", ncol=4, fontsize=8)
    fig.suptitle(f"{spec.name}: every successful run (grey lines join the same run)")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    path = _save(fig, Path(path))
    plt.close(fig)
    return path
