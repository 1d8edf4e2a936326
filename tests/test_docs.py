"""The documentation site (issue 13): it builds with warnings as errors, and every ```python
block of its pages runs; the docstring examples of the issue's new modules run too."""

from __future__ import annotations

import doctest
import importlib
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted((ROOT / "docs").glob("*.md"))
FENCE = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def test_mkdocs_build_strict(tmp_path):
    for mod in ("mkdocs", "mkdocstrings", "material", "mkdocstrings_handlers.python"):
        if importlib.util.find_spec(mod.split(".")[0]) is None:
            pytest.skip(f"{mod} is not installed (pip install -e '.[docs]')")
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f",
                           str(ROOT / "mkdocs.yml"), "-d", str(tmp_path / "site")],
                          capture_output=True, text=True, timeout=300,
                          env={**__import__("os").environ, "NO_MKDOCS_2_WARNING": "1"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "WARNING" not in proc.stderr, proc.stderr[-3000:]
    api = (tmp_path / "site" / "api" / "index.html").read_text()
    # the reference is generated from the docstrings, not written by hand
    assert 'id="auvtrack.simulation.user_controller.ControllerParts"' in api
    assert "Least-squares support vector regression" in api
    # defaults as the values they take, not the expression that reads them from the file
    assert "_D[" not in api and "weight_n=299.0" in api
    for obj in ("auvtrack.guidance.outer_loop.ChannelReferences",
                "auvtrack.campaigns.runner.run_campaign", "auvtrack.environment.WaveParams",
                "auvtrack.analysis.metrics.MetricSpec"):
        assert f'id="{obj}"' in api, obj
    cite = (tmp_path / "site" / "cite" / "index.html").read_text()
    assert "Research on adaptive AUV tracking control system" in cite


def test_every_page_has_a_nav_entry_and_the_required_pages_exist():
    nav = (ROOT / "mkdocs.yml").read_text()
    for page in ("index.md", "paths.md", "controllers.md", "vehicles.md", "lssvm.md", "api.md",
                 "cite.md"):
        assert (ROOT / "docs" / page).is_file(), page
    for page in PAGES:
        assert page.name in nav, page.name


@pytest.mark.parametrize("page", [p for p in PAGES if FENCE.search(p.read_text())],
                         ids=lambda p: p.name)
def test_page_code_examples_run(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    blocks = FENCE.findall(page.read_text())
    namespace: dict = {"__name__": f"docs_{page.stem}"}
    for i, code in enumerate(blocks):
        exec(compile(code, f"{page.name}[python block {i}]", "exec"), namespace)  # noqa: S102


@pytest.mark.parametrize("name", ["auvtrack.vehicles.vehicle_file", "auvtrack.vehicles.hull",
                                  "auvtrack.vehicles.remus100", "auvtrack.control.user",
                                  "auvtrack.simulation.loop",
                                  "auvtrack.simulation.user_controller"])
def test_issue13_docstring_examples_run(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_worked_example_docstring_runs():
    spec = importlib.util.spec_from_file_location("smc_doc", ROOT / "examples" /
                                                  "sliding_mode_heading.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["smc_doc"] = module
    try:
        spec.loader.exec_module(module)
        result = doctest.testmod(module)
    finally:
        del sys.modules["smc_doc"]
    assert result.attempted > 0 and result.failed == 0
