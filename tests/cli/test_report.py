"""``auvtrack report DIR``: parse the page; every image decodes, the tables hold the JSON values."""

import base64
import io
import json
import math
import re
import shutil
import tomllib
from html.parser import HTMLParser

import matplotlib.image as mpimg
import pytest

from auvtrack.analysis.html_report import flatten
from auvtrack.cli import main

TINY = """
name = "tiny-report"
scenario = "paper"
controllers = ["di-pd", "pid"]
runs = 2
seed = 11
[parameters]
"current.speed_m_s" = {dist = "uniform", low = 0.0, high = 0.3}
[scenario_overrides]
trajectory.radius_m = 3.0
trajectory.cruise_speed_m_s = 1.0
controller.name = "di-pd"
"""


class Page(HTMLParser):
    """Images, tables (rows of cell texts) and every attribute that could load something."""

    def __init__(self):
        super().__init__()
        self.images, self.tables, self.links, self.tags = [], [], [], set()
        self.pre, self._in_pre = [], False
        self._cell = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.add(tag)
        if tag == "img":
            self.images.append(a.get("src", ""))
        for k in ("href", "src"):
            if k in a and tag != "img":
                self.links.append(a[k])
        if tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self._cell = ""
        elif tag == "pre":
            self._in_pre = True
            self.pre.append("")

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self.tables[-1][-1].append(self._cell)
            self._cell = None
        elif tag == "pre":
            self._in_pre = False

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data
        if self._in_pre:
            self.pre[-1] += data


def _report(folder, capsys):
    assert main(["report", str(folder)]) == 0
    assert "report.html" in capsys.readouterr().out
    page = Page()
    page.feed((folder / "report.html").read_text(encoding="utf-8"))
    return page


def _check_self_contained_and_images(page, folder):
    assert not page.links and "script" not in page.tags and "link" not in page.tags
    pngs = sorted(folder.rglob("*.png"))
    assert len(page.images) == len(pngs) >= 2
    for src in page.images:
        head, data = src.split(",", 1)
        assert head == "data:image/png;base64"
        raw = base64.b64decode(data, validate=True)
        assert raw[:8] == b"\x89PNG\r\n\x1a\n"
        img = mpimg.imread(io.BytesIO(raw), format="png")
        assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100


def _same(cell: str, value) -> bool:
    if value is None:  # a value the run does not have: an en dash, never Python's None
        return cell == "–"
    if isinstance(value, bool) or isinstance(value, str):
        return cell == str(value)
    if isinstance(value, (int, float)):
        x = float(cell)
        if math.isnan(value):
            return math.isnan(x)
        return x == pytest.approx(value, rel=1e-5, abs=1e-12)
    if isinstance(value, list):
        return cell == ", ".join("–" if v is None else str(v) if not isinstance(v, float)
                                 else f"{v:.6g}" for v in value)
    return False


def _kv_rows(page) -> dict:
    rows = {}
    for t in page.tables:
        for r in t[1:]:
            if len(r) == 2:
                rows.setdefault(r[0], r[1])
    return rows


def test_run_report(paper_run_dir, tmp_path, capsys):
    folder = tmp_path / "run"
    shutil.copytree(paper_run_dir, folder)
    page = _report(folder, capsys)
    _check_self_contained_and_images(page, folder)
    metrics = json.loads((folder / "metrics.json").read_text())
    rows = _kv_rows(page)
    n = 0
    for key, value in flatten(metrics).items():
        if isinstance(metrics[key.split(".", 1)[0]], dict):  # its own table (envelope, vehicle),
            assert key.split(".", 1)[1] in rows, key       # keys without the prefix
            continue
        assert _same(rows[key], value), (key, rows[key], value)
        n += 1
    assert n > 20
    assert _same(rows["max_abs_error_y_m"], metrics["max_abs_error_y_m"])
    scenario = tomllib.loads(page.pre[0])  # the scenario block is valid TOML of this run
    assert scenario["controller"]["name"] == "di-pd" and scenario["trajectory"]["radius_m"] == 4.8
    versions = _kv_rows(page)
    for pkg in ("auvtrack", "numpy", "scipy", "matplotlib", "numba", "python"):
        assert pkg in versions


def test_compare_report(tmp_path, capsys):
    from auvtrack.analysis.report import write_run
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import load_scenario

    out = run_scenario(load_scenario("paper", ["trajectory.radius_m=6"]), 2,
                       controllers=("di-pd", "pid"))
    folder = tmp_path / "cmp"
    write_run(out, folder)
    page = _report(folder, capsys)
    _check_self_contained_and_images(page, folder)
    metrics = json.loads((folder / "metrics.json").read_text())["controllers"]
    html = (folder / "report.html").read_text(encoding="utf-8")
    # the headline first: controllers as rows, the registry's table view with units
    head = next(t for t in page.tables if t[0][0] == "controller")
    assert [r[0] for r in head[1:]] == ["di-pd", "pid"]
    assert head[0][1:3] == ["max |e_x| over the path [m]", "max |e_y| over the path [m]"]
    assert html.index("<h3>Headline</h3>") < html.index("Figures (")
    figs = re.findall(r'alt="([^"]+)"', html)
    kinds = [f.startswith("compare_") for f in figs]  # comparisons before anything else
    assert kinds[0] and kinds == sorted(kinds, reverse=True)
    wide = next(t for t in page.tables if t[0][:3] == ["metric", "di-pd", "pid"])
    table = {r[0]: r[1:] for r in wide[1:]}
    n = 0
    for j, c in enumerate(("di-pd", "pid")):
        for key, value in flatten(metrics[c]).items():
            assert _same(table[key][j], value), (key, c)
            n += 1
    assert n > 40
    assert tomllib.loads(page.pre[0])["trajectory"]["radius_m"] == 6.0


def test_campaign_report(tmp_path, capsys):
    from auvtrack.campaigns.executors import SerialExecutor
    from auvtrack.campaigns.runner import run_campaign
    from auvtrack.campaigns.spec import campaign_from_dict

    spec = campaign_from_dict(tomllib.loads(TINY), "tiny")
    folder = tmp_path / "mc"
    res = run_campaign(spec, folder, SerialExecutor())
    assert res.complete
    page = _report(folder, capsys)
    _check_self_contained_and_images(page, folder)
    summary = json.loads((folder / "summary.json").read_text())
    checked = 0
    for t in page.tables:  # every scalar of summary.json is in a table under its column
        head = t[0]
        for c in [h for h in head[1:] if h in summary]:
            j = head.index(c)
            rows = {r[0]: r[j] for r in t[1:]}
            for key, value in flatten(summary[c]).items():
                assert _same(rows[key], value), (c, key)
                checked += 1
    assert checked >= 2 * len(flatten(summary["di-pd"]))
    html = (folder / "report.html").read_text(encoding="utf-8")
    # a reviewer's order: the status counts, the headline per controller, the paired
    # comparisons, then the figures; the raw summary behind <details>
    marks = [html.index(m) for m in ("<h3>Runs</h3>", "<h3>Headline (the successful runs)",
                                     "<h3>Paired comparisons of the headline error",
                                     "Figures (", "<summary>The summary as written")]
    assert marks == sorted(marks)
    assert "campaign campaign" not in html and "<title>Campaign tiny-report" in html
    head = next(t for t in page.tables if t[0][0] == "controller" and "runs" in t[0])
    assert [r[0] for r in head[1:]] == ["di-pd", "pid"] and head[1][2] == "100 %"
    runs = next(t for t in page.tables if "run" in t[0] and "controller" in t[0])
    assert len(runs) - 1 == 4  # 2 runs x 2 controllers, the rows of results.csv
    toml = page.pre[0]
    assert 'name = "tiny-report"' in toml and "radius_m = 3.0" in toml


def test_report_of_a_folder_without_outputs_is_one_error(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "metrics.json" in err[0]
