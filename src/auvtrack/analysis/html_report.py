"""``auvtrack report DIR``: one self-contained HTML page for a run, a comparison or a campaign.

The page holds the metrics (``metrics.json``; for a campaign ``summary.json`` and the rows of
``results.csv``) as tables, every PNG figure under the folder embedded as a ``data:`` URI, the
scenario as TOML (``scenario.toml`` of a run or comparison; the campaign and its base scenario
from ``campaign.json``), and the versions of auvtrack, Python and every dependency
(:mod:`importlib.metadata`). It loads nothing from the network: no scripts, fonts or links.

A headline table comes first, its rows the registry's metrics
(:data:`auvtrack.analysis.metrics.METRICS`) with their labels and units: the ``table`` view
for a run or a comparison, the medians of the ``summary`` view for a campaign. The rest of
the JSON is rendered generically: entries of a table whose values share the same keys (the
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
    if (folder / "campaign.json").is_file():
        return "campaign"
    m = folder / "metrics.json"
    if m.is_file():
        doc = _read_json(m)
        return "compare" if isinstance(doc, dict) and isinstance(doc.get("controllers"), dict) \
            else "run"
    raise ValueError(f"DIR {str(folder)!r} holds neither metrics.json (a run or a comparison) "
                     "nor campaign.json (a campaign)")


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"cannot read {str(path)!r}: {exc}") from None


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

    names = list(records)
    head = ["quantity"] + (["value"] if len(names) == 1 else names)
    rows = [[m.axis_label] + [records[n].get(m.name, "") for n in names]
            for m in metrics_in("table") if any(m.name in records[n] for n in names)]
    return "<h3>Headline</h3>" + _table(head, rows, "kv" if len(names) == 1 else "wide")


def _campaign_headline(summary: dict[str, Any]) -> str:
    """The median over the successful runs of each summary metric (the registry's ``summary``
    view), one row per controller."""
    from auvtrack.analysis.metrics import metrics_in

    ctrls = [c for c, v in summary.items() if isinstance(v, dict) and "metrics" in v]
    specs = [m for m in metrics_in("summary")
             if any(m.name in summary[c]["metrics"] for c in ctrls)]
    if not ctrls or not specs:
        return ""
    rows = [[c] + [summary[c]["metrics"].get(m.name, {}).get("median", "") for m in specs]
            for c in ctrls]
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


def _figures(folder: Path) -> list[tuple[str, str]]:
    out = []
    for p in sorted(folder.rglob("*.png")):
        data = p.read_bytes()
        out.append((str(p.relative_to(folder)),
                    "data:image/png;base64," + base64.b64encode(data).decode("ascii")))
    return out


def _results_table(path: Path, limit: int = 2000) -> str:
    with path.open(encoding="utf-8", newline="") as fh:
        rows = list(csv.reader(fh))
    if len(rows) < 2:
        return ""
    header, body = rows[0], rows[1:limit + 1]
    more = f"<p>(first {limit} of {len(rows) - 1} rows)</p>" if len(rows) - 1 > limit else ""

    def cell(x: str) -> Any:
        try:  # integers (seeds) whole: a reviewer replays a run from its seed
            return int(x)
        except ValueError:
            pass
        try:
            return float(x)
        except ValueError:
            return x

    return (f"<h3>Runs ({html.escape(path.name)})</h3>" + more
            + _table(header, [[r[0]] + [cell(x) for x in r[1:]] for r in body], "runs"))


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
    toml_text = ""
    if kind == "campaign":
        camp = _read_json(folder / "campaign.json")
        name = camp.get("campaign", {}).get("name", folder.name)
        title = f"auvtrack campaign {name}"
        if (folder / "summary.json").is_file():
            summary = _read_json(folder / "summary.json")
            parts.append("<h2>Summary</h2>")
            if isinstance(summary, dict):
                parts.append(_campaign_headline(summary))
            parts.append(_json_tables(summary, "summary.json"))
        else:
            parts.append("<h2>Summary</h2><p>No summary.json: the campaign is not complete "
                         "(run the same campaign command again to resume).</p>")
        if (folder / "results.csv").is_file():
            parts.append(_results_table(folder / "results.csv"))
        toml_text = ("# the campaign\n" + _toml(camp.get("campaign", {}))
                     + "\n# its base scenario (" + str(camp.get("scenario_label", "")) + ")\n"
                     + _toml(camp.get("base_scenario", {})))
    else:
        m = _read_json(folder / "metrics.json")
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
        if (folder / "scenario.toml").is_file():
            toml_text = (folder / "scenario.toml").read_text(encoding="utf-8")
    figs = _figures(folder)
    parts.append(f"<h2>Figures ({len(figs)})</h2>")
    for cap, uri in figs:
        parts.append(f'<figure><img src="{uri}" alt="{esc(cap)}"><figcaption>{esc(cap)}'
                     "</figcaption></figure>")
    parts.append("<h2>Scenario</h2>")
    parts.append(f"<pre>{esc(toml_text)}</pre>" if toml_text else
                 "<p>No scenario.toml in this folder (outputs written before it was added).</p>")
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
