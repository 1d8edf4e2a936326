"""``auvtrack report DIR``: one self-contained HTML page for a run, a comparison or a campaign.

The page is written for a reviewer, in the order one reads it:

- a headline table first: for a run or a comparison one row per controller (its name as given;
  the ideal compensator marked a reference), one column per metric of the registry's
  ``table`` view of the runs' guidance mode (:func:`auvtrack.analysis.metrics.metrics_in`:
  the timed reference's errors when tracking, the cross-track error leading in path
  following), with units, a legend of the registry's one-line descriptions and three
  significant digits; for a campaign the status counts, the headline error per controller,
  the paired comparisons and every summary metric;
- the figures, the comparisons before each controller's own (:data:`FIGURE_ORDER`), each
  embedded as a ``data:`` URI;
- behind ``<details>``: every metric as written (``metrics.json``; a campaign's
  ``summary.json`` and the rows of ``results.csv``), the scenario as TOML (``scenario.toml``
  of a run or comparison; the campaign and its base scenario from ``campaign.json``), and the
  versions of auvtrack, Python and every dependency (:mod:`importlib.metadata`).

It loads nothing from the network: no scripts, fonts or links.

The folder is treated as received from someone else (``docs/trust.md``): only regular files
inside it are read, no symbolic link is followed (a figure or ``scenario.toml`` that is a link is
left out and listed as skipped), a named pipe is never opened for reading, and each file has a
size limit; a damaged file is one ``error:`` line.

The raw JSON is rendered
generically: entries of a table whose values share the same keys (the controllers of a
comparison or a campaign summary) become the columns of one table, anything else a table of
dotted keys and values, so fields added to ``summary.json`` later appear without a change
here.
"""

from __future__ import annotations

import base64
import csv
import datetime as _dt
import html
import json
import math
import platform
import re
from importlib import metadata
from pathlib import Path
from typing import Any

from auvtrack.analysis.formatting import (
    MISSING,
    controller_label,
    controller_title,
    fmt,
    is_reference,
)

__all__ = ["FIGURE_ORDER", "detect_kind", "figure_rank", "flatten", "format_value",
           "render_report", "versions", "write_report"]


#: the largest JSON file (metrics, summary, campaign) and figure read [bytes]
MAX_JSON_BYTES = 64 * 1024 * 1024
MAX_FIGURE_BYTES = 64 * 1024 * 1024


def _status(folder: Path, name: str) -> str:
    from auvtrack._safe import inside_status

    st = inside_status(folder, name)
    if st not in ("file", "missing"):
        raise ValueError(f"{str(folder / name)!r} is {st}: auvtrack report reads only regular "
                         "files inside DIR")
    return st


def detect_kind(folder: Path) -> str:
    """``"campaign"`` (``campaign.json``), ``"compare"`` (``metrics.json`` with ``controllers``)
    or ``"run"`` (``metrics.json``); ``ValueError`` for anything else.

    Examples
    --------
    >>> import tempfile, json
    >>> d = Path(tempfile.mkdtemp()); _ = (d / "metrics.json").write_text(json.dumps({"a": 1}))
    >>> detect_kind(d)
    'run'
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"DIR {str(folder)!r} is not a folder")
    if _status(folder, "campaign.json") == "file":
        return "campaign"
    if _status(folder, "metrics.json") == "file":
        doc = _read_json(folder, "metrics.json")
        if not isinstance(doc, dict):
            raise ValueError(f"{str(folder / 'metrics.json')!r} is damaged: expected a JSON "
                             f"object, got {type(doc).__name__}")
        return "compare" if isinstance(doc.get("controllers"), dict) else "run"
    raise ValueError(f"DIR {str(folder)!r} holds neither metrics.json (a run or a comparison) "
                     "nor campaign.json (a campaign)")


def _read_json(folder: Path, name: str) -> Any:
    """A JSON file of the folder (a regular file inside it, at most 64 MiB)."""
    from auvtrack._safe import read_inside

    path = Path(folder) / name
    raw = read_inside(folder, name, MAX_JSON_BYTES, repr(str(path)))
    if raw is None:
        raise ValueError(f"cannot read {str(path)!r}: no such file")
    try:
        return json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"cannot read {str(path)!r}: {exc}") from None
    except RecursionError:
        raise ValueError(f"cannot read {str(path)!r}: nested too deeply") from None


def _table_of(doc: Any, key: str, path: str) -> dict[str, Any]:
    """``doc[key]`` if it is a table (missing: empty); ValueError naming the file otherwise."""
    if not isinstance(doc, dict):
        raise ValueError(f"{path!r} is damaged: expected a JSON object, got "
                         f"{type(doc).__name__}")
    v = doc.get(key, {})
    if not isinstance(v, dict):
        raise ValueError(f"{path!r} is damaged: expected {key!r} to be a JSON object, got "
                         f"{type(v).__name__}")
    return v


def flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Nested dicts as ``{"a.b.c": value}``; lists of scalars stay values, lists of dicts are
    indexed (``a.0.b``).

    Examples
    --------
    >>> flatten({"a": {"b": 1, "c": [1, 2]}, "d": [{"e": None}]})
    {'a.b': 1, 'a.c': [1, 2], 'd.0.e': None}
    """
    out: dict[str, Any] = {}
    if isinstance(obj, dict):
        for k, v in obj.items():
            out.update(flatten(v, f"{prefix}{k}."))
    elif isinstance(obj, list) and obj and all(isinstance(v, dict) for v in obj):
        for i, v in enumerate(obj):
            out.update(flatten(v, f"{prefix}{i}."))
    else:
        out[prefix[:-1]] = obj
    return out


def format_value(v: Any) -> str:
    """A cell of the raw tables: floats with 6 significant digits, ``nan``/``inf`` spelled out,
    lists joined, a missing value (None) as "–" (the headline tables use three digits:
    :func:`auvtrack.analysis.formatting.fmt`).

    Examples
    --------
    >>> format_value(0.123456789), format_value(float("nan")), format_value([1, 2.5])
    ('0.123457', 'nan', '1, 2.5')
    >>> format_value(None), format_value(True)
    ('–', 'True')
    """
    if v is None:
        return MISSING
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else
                                            "-inf" if v == -math.inf else f"{v:.6g}")
    if isinstance(v, list):
        return ", ".join(format_value(x) for x in v)
    return str(v)


def _table(header: list[str], rows: list[list[Any]], cls: str = "", fmt_cell=None,
           titles: list[str] | None = None) -> str:
    """A table; the first cell of each row a row header. ``fmt_cell`` formats the other cells
    (default :func:`format_value`); ``titles`` are the header cells' tooltips."""
    fmt_cell = fmt_cell or format_value
    esc = html.escape
    h = "".join(f'<th title="{esc(titles[j])}">{esc(str(c))}</th>' if titles and titles[j]
                else f"<th>{esc(str(c))}</th>" for j, c in enumerate(header))
    body = "".join("<tr>" + "".join(
        f"<td>{esc(fmt_cell(c))}</td>" if j else f"<th>{esc(str(c))}</th>"
        for j, c in enumerate(r)) + "</tr>" for r in rows)
    return f'<table class="{cls}"><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>'


def _legend(specs) -> str:
    """What each column of a headline table is: label, unit, the registry's one-line
    description."""
    esc = html.escape
    items = "".join(f"<li><b>{esc(m.label)}</b> [{esc(m.unit)}]: {esc(m.summary_line)}</li>"
                    for m in specs)
    return f'<ul class="legend">{items}</ul>'


def _mode_note(mode: str) -> str:
    from auvtrack.analysis.metrics import headline

    h = headline(mode)
    what = ("path following (guidance los/ilos): the run is judged against the path; the "
            "timed reference point does not apply" if mode == "following" else
            "trajectory tracking: the run is judged against the timed reference point p_d(t)")
    return (f'<p class="mode">Headline error: <b>{html.escape(h.axis_label)}</b> — '
            f"{html.escape(what)}.</p>")


def _headline(records: dict[str, dict[str, Any]]) -> str:
    """The headline table of one or more controllers' metrics records: one row per controller
    (its name as given; the reference marked), one column per metric of the registry's
    ``table`` view of the runs' mode (label and unit; the description in a legend below),
    three significant digits, and the run's status."""
    from auvtrack.analysis.metrics import metrics_in, mode_of

    names = [n for n, r in records.items() if isinstance(r, dict)]  # a hand-made file: skip
    if not names:
        return ""
    mode = mode_of(records[names[0]])
    specs = [m for m in metrics_in("table", mode) if any(m.name in records[n] for n in names)]
    head = ["controller"] + [m.axis_label for m in specs] + ["status"]
    rows = []
    for n in names:
        r = records[n]
        title = controller_title(str(r.get("controller", n)) if n == "run" else n,
                                 given=r.get("controller_given"))
        if is_reference(r):
            title += " (reference)"
        rows.append([title] + [r.get(m.name) for m in specs] + [r.get("status", "")])
    return ("<h3>Headline</h3>" + _mode_note(mode)
            + _table(head, rows, "headline", fmt_cell=fmt,
                     titles=[""] + [m.description for m in specs] + [""]) + _legend(specs))


def _percent(x: Any) -> str:
    """A fraction as a percentage (three significant digits).

    Examples
    --------
    >>> _percent(1.0), _percent(0.75), _percent(None)
    ('100 %', '75 %', '–')
    """
    return f"{fmt(100.0 * x)} %" if isinstance(x, (int, float)) else fmt(x)


def _campaign_headline(summary: dict[str, Any]) -> str:
    """The campaign's summary a reviewer reads: the status counts per controller, the headline
    error of every controller (rows), the paired comparisons and every summary metric
    (the registry's ``summary`` view), three significant digits."""
    from auvtrack.analysis.metrics import HEADLINES, metric, metrics_in, mode_of

    ctrls = [c for c, v in summary.items()
             if isinstance(v, dict) and isinstance(v.get("metrics"), dict)]
    if not ctrls:
        return ""
    for c in ctrls:  # a hand-made file: entries that are not statistics are left out
        summary[c] = {**summary[c], "metrics": {k: v for k, v in summary[c]["metrics"].items()
                                                if isinstance(v, dict)}}
    heads = {summary[c].get("headline_metric") for c in ctrls}
    modes = tuple(sorted({mode_of({"headline_metric": h}) for h in heads if h}
                         or {"tracking"}))
    parts = ["<h3>Runs</h3>"]
    statuses = sorted({k for c in ctrls for k in summary[c].get("status_counts", {})},
                      key=lambda k: (k != "ok", k))
    parts.append(_table(["controller", "runs", "success rate"] + statuses,
                        [[controller_title(c), summary[c].get("n_runs"),
                          _percent(summary[c].get("success_rate"))]
                         + [summary[c].get("status_counts", {}).get(k, 0) for k in statuses]
                         for c in ctrls], "headline", fmt_cell=fmt))
    for mode in modes:
        parts.append(_mode_note(mode))
    shown = [s for s in metrics_in("summary", modes)
             if any(s.name in summary[c]["metrics"] for c in ctrls)]
    lead = [metric(HEADLINES[m][k]) for m in modes for k in (0, 1)]
    lead = [s for s in lead if any(s.name in summary[c]["metrics"] for c in ctrls)]
    parts.append("<h3>Headline (the successful runs)</h3>")
    head = ["controller"]
    for s in lead:
        head += [f"{s.label}: median [{s.unit}]", "p95", "worst (run)", "mean [95 % CI]"]
    rows = []
    for c in ctrls:
        row = [controller_title(c)]
        for s in lead:
            st = summary[c]["metrics"].get(s.name, {})
            worst = fmt(st.get("worst")) + (f" ({st['worst_run']})"
                                             if st.get("worst_run") is not None else "")
            row += [fmt(st.get("median")), fmt(st.get("p95")), worst,
                    f"{fmt(st.get('mean'))} [{fmt(st.get('ci95_low'))}, "
                    f"{fmt(st.get('ci95_high'))}]"]
        rows.append(row)
    parts.append(_table(head, rows, "headline", fmt_cell=str))
    pairs = []
    for i, a in enumerate(ctrls):
        for b in ctrls[i + 1:]:
            for s in shown:
                st = summary[a].get("paired", {}).get(b, {}).get(s.name)
                if st:
                    pairs.append((s, a, b, st))
    if pairs:
        def pair_rows(sel):
            return [[f"{controller_label(a)} − {controller_label(b)}", s.axis_label,
                     f"{fmt(st.get('paired_mean_diff'))} [{fmt(st.get('paired_ci95_low'))}, "
                     f"{fmt(st.get('paired_ci95_high'))}]", st.get("n_pairs"),
                     fmt(st.get("wilcoxon_p"))]
                    for s, a, b, st in sorted(sel, key=lambda p: shown.index(p[0]))]

        head = ["pair", "metric [unit]", "mean difference [95 % CI]", "paired runs",
                "Wilcoxon p"]
        parts.append("<h3>Paired comparisons of the headline error (the same runs; a − b)"
                     "</h3>")
        parts.append(_table(head, pair_rows([p for p in pairs if p[0] in lead]), "headline",
                            fmt_cell=str))
        rest = [p for p in pairs if p[0] not in lead]
        if rest:
            parts.append(_details("Paired comparisons of the other summary metrics",
                                  _table(head, pair_rows(rest), "headline", fmt_cell=str)))
    parts.append("<h3>Every summary metric (the successful runs)</h3>")
    rows = []
    for s in shown:
        for c in ctrls:
            st = summary[c]["metrics"].get(s.name)
            if st is None:
                continue
            worst = fmt(st.get("worst")) + (f" ({st['worst_run']})"
                                             if st.get("worst_run") is not None else "")
            rows.append([s.axis_label, controller_title(c), fmt(st.get("median")),
                         fmt(st.get("p95")), worst,
                         f"{fmt(st.get('mean'))} [{fmt(st.get('ci95_low'))}, "
                         f"{fmt(st.get('ci95_high'))}]"])
    parts.append(_table(["metric [unit]", "controller", "median", "p95", "worst (run)",
                         "mean [95 % CI]"], rows, "headline", fmt_cell=str))
    parts.append(_legend(shown))
    return "\n".join(parts)


def _json_tables(obj: Any, title: str, level: int = 3) -> str:
    """Tables of a JSON document (see the module docstring)."""
    esc = html.escape
    if not isinstance(obj, dict):
        return f"<h{level}>{esc(title)}</h{level}>" + _table(["key", "value"], [[title, obj]])
    groups: list[tuple[set, list[str]]] = []  # (union of flattened keys, entries)
    scalars = []
    for k, v in obj.items():
        if not (isinstance(v, dict) and v):
            scalars.append(k)
            continue
        keys = set(flatten(v))
        for union, cols in groups:  # entries sharing most of their keys share a table
            if len(keys & union) >= 0.5 * max(len(keys), len(union)):
                union |= keys
                cols.append(k)
                break
        else:
            groups.append((keys, [k]))
    parts = [f"<h{level}>{esc(title)}</h{level}>"]
    if scalars:
        parts.append(_table(["key", "value"], [[k, obj[k]] for k in scalars], "kv"))
    for _union, cols in groups:
        flat = {c: flatten(obj[c]) for c in cols}
        rows = list(dict.fromkeys(r for c in cols for r in flat[c]))  # first-seen order
        if len(cols) > 1:
            parts.append('<div class="scroll">'
                         + _table(["metric"] + cols, [[r] + [flat[c].get(r, "") for c in cols]
                                                      for r in rows], "wide") + "</div>")
        else:
            parts.append(f"<h{level + 1}>{esc(cols[0])}</h{level + 1}>")
            parts.append(_table(["key", "value"], [[r, flat[cols[0]][r]] for r in rows], "kv"))
    return "\n".join(parts)


def _toml(doc: dict[str, Any]) -> str:
    from auvtrack._toml import dumps_toml

    return dumps_toml(doc)


def versions() -> dict[str, str]:
    """Versions of Python, auvtrack and every installed requirement of auvtrack.

    Examples
    --------
    >>> v = versions()
    >>> "auvtrack" in v and "numpy" in v and "python" in v
    True
    """
    out = {"python": platform.python_version(), "platform": platform.platform()}
    try:
        out["auvtrack"] = metadata.version("auvtrack")
        reqs = metadata.requires("auvtrack") or []
    except metadata.PackageNotFoundError:  # pragma: no cover - running from a source tree
        from auvtrack import __version__

        out["auvtrack"], reqs = __version__, []
    for r in reqs:
        name = re.split(r"[\s<>=!~;\[(]", r, maxsplit=1)[0]
        if name in out:
            continue
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed" + (" (optional)" if "extra ==" in r else "")
    return out


#: The order figures are shown in: the comparisons first, then each run's, the path and its
#: errors before the speed, heading, actuators and learning (any other after, by name).
FIGURE_ORDER = ("compare_metrics", "compare_errors", "compare_path", "compare_actuators",
                "learning_curve", "ecdf", "per_run", "worst_runs", "error_vs_",
                "fig9_path", "track_errors", "fig7_error_x", "fig8_error_y",
                "fig3_speed_vs_displacement", "fig5_speed_vs_time",
                "fig4_heading_vs_displacement", "fig6_heading_vs_time", "actuators",
                "adaptation", "compensation", "offline_fit")


def figure_rank(relpath: str) -> tuple[int, int, str]:
    """Sort key of a figure under a results folder: the folder's own figures (comparisons)
    before a subfolder's (one controller's), then :data:`FIGURE_ORDER`, then the name.

    Examples
    --------
    >>> sorted(["adaptive-lssvm/fig3_speed_vs_displacement.png", "compare_path.png",
    ...         "fig9_path.png", "compare_metrics.png"], key=figure_rank)
    ['compare_metrics.png', 'compare_path.png', 'fig9_path.png', \
'adaptive-lssvm/fig3_speed_vs_displacement.png']
    """
    p = Path(relpath)
    stem = p.stem
    rank = next((i for i, k in enumerate(FIGURE_ORDER) if stem.startswith(k)),
                len(FIGURE_ORDER))
    return (len(p.parts) - 1, rank, relpath)


def _figures(folder: Path) -> tuple[list[tuple[str, str]], list[str]]:
    """Every PNG under the folder as (relative path, data URI), no link followed; and the ones
    skipped, each with the reason."""
    from auvtrack._safe import FolderError, read_inside, walk_inside

    out = []
    found, skipped = walk_inside(folder, ".png")
    for rel in sorted(found, key=figure_rank):  # comparisons first, then each controller's
        try:
            data = read_inside(folder, rel, MAX_FIGURE_BYTES)
        except FolderError as exc:
            skipped.append(f"{rel} ({exc})")
            continue
        if data is None:  # gone since the walk
            continue
        out.append((rel, "data:image/png;base64," + base64.b64encode(data).decode("ascii")))
    return out, skipped


def _results_table(folder: Path, name: str = "results.csv", limit: int = 2000) -> str:
    """The first ``limit`` rows of a campaign's results (streamed: any number of rows)."""
    import io

    from auvtrack._safe import open_inside

    path = Path(folder) / name
    fh = open_inside(folder, name, repr(str(path)))
    if fh is None:
        return ""
    rows, n = [], 0
    with io.TextIOWrapper(fh, encoding="utf-8", errors="replace", newline="") as text:
        reader = csv.reader(text)
        try:
            for r in reader:
                if not r:  # a blank line
                    continue
                n += 1
                if n <= limit + 1:
                    rows.append(r)
        except csv.Error as exc:
            raise ValueError(f"{str(path)!r} line {reader.line_num}: {exc}") from None
    if len(rows) < 2:
        return ""
    header, body = rows[0], rows[1:]
    more = f"<p>(first {limit} of {n - 1} rows)</p>" if n - 1 > limit else ""

    def cell(x: str) -> Any:
        try:  # integers (seeds) whole: a reviewer replays a run from its seed
            return int(x)
        except ValueError:
            pass
        try:
            return float(x)
        except ValueError:
            return x

    return (f"<details><summary>Every run ({html.escape(name)}, {n - 1} rows)</summary>"
            + more + '<div class="scroll">'
            + _table(header, [[r[0]] + [cell(x) for x in r[1:]] for r in body], "runs")
            + "</div></details>")


def _toml_or_json(doc: Any) -> str:
    """TOML of a table read from a JSON file; the JSON itself where TOML cannot say it."""
    try:
        return _toml(doc)
    except (TypeError, ValueError, RecursionError):
        return json.dumps(doc, indent=2)


_CSS = """
body{font-family:system-ui,sans-serif;margin:1.5em auto;max-width:1320px;color:#222;padding:0 1em}
h1{font-size:1.5em;margin-bottom:.2em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;
margin-top:1.6em}h3{margin:1.2em 0 .3em}
table{border-collapse:collapse;margin:.4em 0 1em;font-size:.85em}
td,th{border:1px solid #ccc;padding:.2em .5em;text-align:right;vertical-align:top}
tbody th{text-align:left;font-weight:normal;font-family:monospace}
thead th{background:#eee;white-space:normal}thead th:first-child{text-align:left}
table.headline{font-size:.9em}table.headline thead th{max-width:9em}
table.headline tbody th{font-family:system-ui,sans-serif;font-weight:600;white-space:nowrap}
.legend{font-size:.8em;color:#444;margin:.2em 0 1em;padding-left:1.2em}
.mode{margin:.2em 0 .5em}
.figs{display:flex;flex-wrap:wrap;gap:.6em}
figure{margin:0;flex:0 1 auto;max-width:100%}
figcaption{font-family:monospace;font-size:.8em;text-align:center}
img{max-width:100%;border:1px solid #ddd}
pre{background:#f6f6f6;padding:1em;overflow:auto;font-size:.8em}
details{margin:.6em 0}summary{cursor:pointer;font-weight:600}
.scroll{overflow-x:auto;max-width:100%}
.runs{font-size:.75em}
.runs td{white-space:nowrap;max-width:24em;overflow:hidden;text-overflow:ellipsis}
.meta{color:#555;font-size:.85em}
"""


def _scenario_name(folder: Path) -> str:
    """The ``name`` of the folder's scenario.toml (read as every file here: inside the folder,
    no link followed); "" without one."""
    import tomllib

    from auvtrack._safe import FolderError, read_inside
    from auvtrack._toml import MAX_TOML_BYTES

    try:
        raw = read_inside(folder, "scenario.toml", MAX_TOML_BYTES)
        return str(tomllib.loads(raw.decode("utf-8")).get("name", "")) if raw else ""
    except (FolderError, ValueError, UnicodeDecodeError):
        return ""


def _vehicle_note(m: dict[str, Any]) -> str:
    v = m.get("vehicle")
    if not isinstance(v, dict):
        return ""
    text = f"Vehicle: {v.get('name', '')}"
    if v.get("file"):
        text += f" (file {v['file']})"
    if m.get("vehicle_note"):
        text += f" — {m['vehicle_note']}"
    over = v.get("overrides")
    lines = [f"vehicle.{k} {o.get('scenario')} from the scenario replaces {o.get('file')} "
             "from the vehicle" for k, o in over.items() if isinstance(o, dict)] \
        if isinstance(over, dict) else []
    return (f'<p class="meta">{html.escape(text)}</p>'
            + "".join(f'<p class="meta">{html.escape(x)}</p>' for x in lines))


def _details(summary: str, body: str) -> str:
    return f"<details><summary>{html.escape(summary)}</summary>{body}</details>"


def render_report(folder: str | Path) -> str:
    """The HTML page of a run, comparison or campaign folder (see the module docstring).

    Examples
    --------
    >>> page = render_report("auvtrack-out/paper")  # doctest: +SKIP
    """
    folder = Path(folder)
    kind = detect_kind(folder)
    esc = html.escape
    parts = []
    tail = []
    toml_text = skipped_scenario = ""
    if kind == "campaign":
        cpath = str(folder / "campaign.json")
        camp = _read_json(folder, "campaign.json")
        campaign = _table_of(camp, "campaign", cpath)
        base = _table_of(camp, "base_scenario", cpath)
        name = str(campaign.get("name") or folder.name)
        if name == "campaign":  # the default name: the folder says more
            name = folder.name
        title = f"Campaign {name}: {campaign.get('runs', '?')} runs of " \
                f"{base.get('name', campaign.get('scenario', ''))}"
        if _status(folder, "summary.json") == "file":
            summary = _read_json(folder, "summary.json")
            parts.append("<h2>Summary</h2>")
            if isinstance(summary, dict):
                parts.append(_campaign_headline(summary))
            raw_summary = _json_tables(summary, "summary.json")
        else:
            parts.append("<h2>Summary</h2><p>No summary.json: the campaign is not complete "
                         "(run the same campaign command again to resume).</p>")
            raw_summary = ""
        if _status(folder, "results.csv") == "file":
            tail.append(_results_table(folder))
        if raw_summary:
            tail.append(_details("The summary as written (summary.json)", raw_summary))
        toml_text = ("# the campaign\n" + _toml_or_json(campaign)
                     + "\n# its base scenario (" + str(camp.get("scenario_label", "")) + ")\n"
                     + _toml_or_json(base))
    else:
        m = _read_json(folder, "metrics.json")
        scen = _scenario_name(folder)
        if kind == "compare":
            title = (f"Comparison{': ' + scen if scen else ''} "
                     f"({len(m['controllers'])} controllers, seed {m.get('seed')})")
            parts.append("<h2>Metrics</h2>")
            parts.append(_headline(m["controllers"]))
            parts.append(_vehicle_note(m))
            rest = {k: v for k, v in m.items() if k != "controllers"}
            tail.append(_details("Every metric of every controller (metrics.json)",
                                 _json_tables(m["controllers"], "metrics.json: controllers")
                                 + _json_tables(rest, "metrics.json: run")))
        else:
            ctrl = controller_title(str(m.get("controller", "")))
            title = f"Run{': ' + scen if scen else ''}, {ctrl} (seed {m.get('seed')})"
            parts.append("<h2>Metrics</h2>")
            parts.append(_headline({"run": m}))
            parts.append(_vehicle_note(m))
            tail.append(_details("Every metric (metrics.json)", _json_tables(m, "metrics.json")))
        from auvtrack._safe import FolderError, read_inside
        from auvtrack._toml import MAX_TOML_BYTES

        try:
            raw = read_inside(folder, "scenario.toml", MAX_TOML_BYTES)
        except FolderError as exc:
            raw, skipped_scenario = None, str(exc)
        else:
            skipped_scenario = ""
        if raw is not None:
            toml_text = raw.decode("utf-8", errors="replace")
    figs, skipped = _figures(folder)
    parts.append(f"<h2>Figures ({len(figs)})</h2>")
    group = None
    for cap, uri in figs:
        sub = cap.rsplit("/", 1)[0] if "/" in cap else ""
        if sub != group:
            if group is not None:
                parts.append("</div>")
            if sub:
                parts.append(f"<h3>{esc(sub)}</h3>")
            parts.append('<div class="figs">')
            group = sub
        parts.append(f'<figure><img src="{uri}" alt="{esc(cap)}"><figcaption>{esc(cap)}'
                     "</figcaption></figure>")
    if group is not None:
        parts.append("</div>")
    if skipped:
        parts.append("<p>Not embedded (only regular files inside the folder are read): "
                     + esc("; ".join(skipped)) + "</p>")
    parts.append("<h2>Details</h2>")
    parts += tail
    if toml_text:
        scenario_html = f"<pre>{esc(toml_text)}</pre>"
    elif kind != "campaign" and skipped_scenario:
        scenario_html = f"<p>scenario.toml not shown: {esc(skipped_scenario)}</p>"
    else:
        scenario_html = ("<p>No scenario.toml in this folder (outputs written before it was "
                         "added).</p>")
    parts.append(_details("Scenario (TOML)", scenario_html))
    parts.append(_details("Versions", _table(["package", "version"],
                                             [[k, v] for k, v in versions().items()], "kv")))
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    head = (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f"<title>{esc(title)}</title><style>{_CSS}</style></head><body>"
            f"<h1>{esc(title)}</h1><p class=\"meta\">Folder <code>{esc(str(folder))}</code> "
            f"({kind}); report written {stamp} by <code>auvtrack report</code>.</p>")
    return head + "\n".join(parts) + "</body></html>\n"


def write_report(folder: str | Path) -> Path:
    """Write ``folder/report.html`` (:func:`render_report`); returns its path.

    Examples
    --------
    >>> path = write_report("auvtrack-out/paper")  # doctest: +SKIP
    """
    from auvtrack.simulation.io import atomic_write_text

    folder = Path(folder)
    page = render_report(folder)
    return atomic_write_text(folder / "report.html", page)
