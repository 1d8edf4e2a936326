"""``auvtrack report DIR``: one self-contained HTML page for a run, a comparison or a campaign.

The page holds the metrics (``metrics.json``; for a campaign ``summary.json`` and the rows of
``results.csv``) as tables, every PNG figure under the folder embedded as a ``data:`` URI, the
scenario as TOML (``scenario.toml`` of a run or comparison; the campaign and its base scenario
from ``campaign.json``), and the versions of auvtrack, Python and every dependency
(:mod:`importlib.metadata`). It loads nothing from the network: no scripts, fonts or links.

A headline table comes first, its rows the registry's metrics
(:data:`auvtrack.analysis.metrics.METRICS`) with their labels and units: the ``table`` view
for a run or a comparison, the medians of the ``summary`` view for a campaign.

The folder is treated as received from someone else (``docs/trust.md``): only regular files
inside it are read, no symbolic link is followed (a figure or ``scenario.toml`` that is a link is
left out and listed as skipped), a named pipe is never opened for reading, and each file has a
size limit; a damaged file is one ``error:`` line.

The rest of the JSON is rendered generically: entries of a table whose values share the same keys (the
controllers of a comparison or a campaign summary) become the columns of one table, anything
else a table of dotted keys and values, so fields added to ``summary.json`` later appear
without a change here.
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

__all__ = ["detect_kind", "flatten", "format_value", "render_report", "versions",
           "write_report"]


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
    """A cell: floats with 6 significant digits, ``nan``/``inf`` spelled out, lists joined.

    Examples
    --------
    >>> format_value(0.123456789), format_value(float("nan")), format_value([1, 2.5])
    ('0.123457', 'nan', '1, 2.5')
    """
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else
                                            "-inf" if v == -math.inf else f"{v:.6g}")
    if isinstance(v, list):
        return ", ".join(format_value(x) for x in v)
    return str(v)


def _table(header: list[str], rows: list[list[Any]], cls: str = "") -> str:
    h = "".join(f"<th>{html.escape(str(c))}</th>" for c in header)
    body = "".join("<tr>" + "".join(
        f"<td>{html.escape(format_value(c))}</td>" if j else f"<th>{html.escape(str(c))}</th>"
        for j, c in enumerate(r)) + "</tr>" for r in rows)
    return f'<table class="{cls}"><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>'


def _headline(records: dict[str, dict[str, Any]]) -> str:
    """The registry's ``table`` view of one or more controllers' metrics records: one row per
    metric (label and unit), one column per controller."""
    from auvtrack.analysis.metrics import metrics_in

    names = [n for n, r in records.items() if isinstance(r, dict)]  # a hand-made file: skip
    if not names:
        return ""
    head = ["quantity"] + (["value"] if len(names) == 1 else names)
    rows = [[m.axis_label] + [records[n].get(m.name, "") for n in names]
            for m in metrics_in("table") if any(m.name in records[n] for n in names)]
    return "<h3>Headline</h3>" + _table(head, rows, "kv" if len(names) == 1 else "wide")


def _campaign_headline(summary: dict[str, Any]) -> str:
    """The median over the successful runs of each summary metric (the registry's ``summary``
    view), one row per controller."""
    from auvtrack.analysis.metrics import metrics_in

    ctrls = [c for c, v in summary.items()
             if isinstance(v, dict) and isinstance(v.get("metrics"), dict)]
    specs = [m for m in metrics_in("summary")
             if any(isinstance(summary[c]["metrics"].get(m.name), dict) for c in ctrls)]
    if not ctrls or not specs:
        return ""

    def median(c, name):
        v = summary[c]["metrics"].get(name)
        return v.get("median", "") if isinstance(v, dict) else ""

    rows = [[c] + [median(c, m.name) for m in specs] for c in ctrls]
    return ("<h3>Headline (median of the successful runs)</h3>"
            + _table(["controller"] + [m.axis_label for m in specs], rows, "wide"))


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
            parts.append(_table(["metric"] + cols, [[r] + [flat[c].get(r, "") for c in cols]
                                                    for r in rows], "wide"))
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


def _figures(folder: Path) -> tuple[list[tuple[str, str]], list[str]]:
    """Every PNG under the folder as (relative path, data URI), no link followed; and the ones
    skipped, each with the reason."""
    from auvtrack._safe import FolderError, read_inside, walk_inside

    out = []
    found, skipped = walk_inside(folder, ".png")
    for rel in found:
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

    return (f"<h3>Runs ({html.escape(name)})</h3>" + more
            + _table(header, [[r[0]] + [cell(x) for x in r[1:]] for r in body], "runs"))


def _toml_or_json(doc: Any) -> str:
    """TOML of a table read from a JSON file; the JSON itself where TOML cannot say it."""
    try:
        return _toml(doc)
    except (TypeError, ValueError, RecursionError):
        return json.dumps(doc, indent=2)


_CSS = """
body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1100px;color:#222;padding:0 1em}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:.85em;display:block;overflow-x:auto}
td,th{border:1px solid #ccc;padding:.2em .5em;text-align:right}
tbody th{text-align:left;font-weight:normal;font-family:monospace}
thead th{background:#eee}
figure{display:inline-block;margin:.5em;vertical-align:top}
figcaption{font-family:monospace;font-size:.8em;text-align:center}
img{max-width:100%;border:1px solid #ddd}
pre{background:#f6f6f6;padding:1em;overflow:auto;font-size:.8em}
.runs{font-size:.75em}
.runs td{white-space:nowrap;max-width:24em;overflow:hidden;text-overflow:ellipsis}
"""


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
    toml_text = skipped_scenario = ""
    if kind == "campaign":
        cpath = str(folder / "campaign.json")
        camp = _read_json(folder, "campaign.json")
        campaign = _table_of(camp, "campaign", cpath)
        base = _table_of(camp, "base_scenario", cpath)
        name = campaign.get("name", folder.name)
        title = f"auvtrack campaign {name}"
        if _status(folder, "summary.json") == "file":
            summary = _read_json(folder, "summary.json")
            parts.append("<h2>Summary</h2>")
            if isinstance(summary, dict):
                parts.append(_campaign_headline(summary))
            parts.append(_json_tables(summary, "summary.json"))
        else:
            parts.append("<h2>Summary</h2><p>No summary.json: the campaign is not complete "
                         "(run the same campaign command again to resume).</p>")
        if _status(folder, "results.csv") == "file":
            parts.append(_results_table(folder))
        toml_text = ("# the campaign\n" + _toml_or_json(campaign)
                     + "\n# its base scenario (" + str(camp.get("scenario_label", "")) + ")\n"
                     + _toml_or_json(base))
    else:
        m = _read_json(folder, "metrics.json")
        if kind == "compare":
            title = f"auvtrack compare (seed {m.get('seed')})"
            parts.append("<h2>Metrics</h2>")
            parts.append(_headline(m["controllers"]))
            parts.append(_json_tables(m["controllers"], "metrics.json: controllers"))
            rest = {k: v for k, v in m.items() if k != "controllers"}
            parts.append(_json_tables(rest, "metrics.json: run"))
        else:
            title = f"auvtrack run: {m.get('controller', '')} (seed {m.get('seed')})"
            parts.append("<h2>Metrics</h2>")
            if isinstance(m, dict):
                parts.append(_headline({"run": m}))
            parts.append(_json_tables(m, "metrics.json"))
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
    for cap, uri in figs:
        parts.append(f'<figure><img src="{uri}" alt="{esc(cap)}"><figcaption>{esc(cap)}'
                     "</figcaption></figure>")
    if skipped:
        parts.append("<p>Not embedded (only regular files inside the folder are read): "
                     + esc("; ".join(skipped)) + "</p>")
    parts.append("<h2>Scenario</h2>")
    if toml_text:
        parts.append(f"<pre>{esc(toml_text)}</pre>")
    elif kind != "campaign" and skipped_scenario:
        parts.append(f"<p>scenario.toml not shown: {esc(skipped_scenario)}</p>")
    else:
        parts.append("<p>No scenario.toml in this folder (outputs written before it was "
                     "added).</p>")
    parts.append("<h2>Versions</h2>")
    parts.append(_table(["package", "version"], [[k, v] for k, v in versions().items()], "kv"))
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    head = (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f"<title>{esc(title)}</title><style>{_CSS}</style></head><body>"
            f"<h1>{esc(title)}</h1><p>Folder <code>{esc(str(folder))}</code> ({kind}); "
            f"report written {stamp} by <code>auvtrack report</code>.</p>")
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
