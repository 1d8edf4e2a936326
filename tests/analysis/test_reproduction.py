"""``auvtrack reproduce`` on two seeds: the page's numbers are those of its metrics JSON."""

import json
import math
import re

import numpy as np
import pytest

from auvtrack.analysis.reproduction import heading_360_time
from auvtrack.cli import main

ROW_KEYS = {
    "max \\|e_x\\| over the lap [m]": ("max_abs_error_x_m", 3),
    "max \\|e_y\\| over the lap [m]": ("max_abs_error_y_m", 3),
    "max position error over the lap [m]": ("max_position_error_m", 3),
    "cruise RMS position error [m]": ("rms_position_error_cruise_m", 3),
    "distance to reach 1.4 m/s [m]": ("distance_to_reach_speed_m", 2),
    "time to a heading change of 360° [s]": ("heading_360_time_s", 2),
    "heading change over the lap [deg]": ("heading_change_deg", 1),
}
COLUMNS = (("as configured", "adaptive-lssvm"), ("as configured", "di-pd"),
           ("perfect nominal model", "adaptive-lssvm"), ("perfect nominal model", "di-pd"))
CELL = re.compile(r"^(-?[\d.]+) \((-?[\d.]+)–(-?[\d.]+)\)$")


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    assert main(["reproduce", "--out", str(out), "--seeds", "2", "--quiet"]) == 0
    return json.loads((out / "reproduction.json").read_text()), \
        (out / "reproduction.md").read_text()


def test_table_of_all_values_matches_the_runs(reproduced):
    doc, page = reproduced
    assert doc["seeds"] == [1, 2]
    seen = 0
    for line in page.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
        if cells[0] not in ROW_KEYS:
            continue
        key, nd = ROW_KEYS[cells[0]]
        seen += 1
        for cell, (variant, ctrl) in zip(cells[1:], COLUMNS, strict=True):
            vals = [r[key] for r in doc["runs"][variant][ctrl].values()]  # per seed, recomputed
            assert len(vals) == 2
            mean, lo, hi = (float(x) for x in CELL.match(cell).groups())
            tol = 0.51 * 10 ** -nd
            assert mean == pytest.approx(np.mean(vals), abs=tol)
            assert lo == pytest.approx(min(vals), abs=tol)
            assert hi == pytest.approx(max(vals), abs=tol)
    assert seen == len(ROW_KEYS)


def test_claims_table_and_verdicts(reproduced):
    doc, page = reproduced
    runs = doc["runs"]["as configured"]["adaptive-lssvm"].values()
    measured = {
        "max_error": [max(r["max_abs_error_x_m"], r["max_abs_error_y_m"]) for r in runs],
        "speed_distance": [r["distance_to_reach_speed_m"] for r in runs],
        "heading_360": [r["heading_360_time_s"] for r in runs],
        "robustness": [r["max_position_error_m"] for r in runs],
    }
    bounds = {"max_error": 1.0, "speed_distance": 5.0, "heading_360": 25.0, "robustness": 1.0}
    claims = page[page.index("## Claims"):page.index("## All measured values")]
    rows = [ln for ln in claims.splitlines() if ln.startswith('| "') or ln.startswith("| \"")]
    assert len(rows) == 4
    for c, row in zip(doc["claims"], rows, strict=True):
        assert c["paper"] in row
        strict = sum(v <= bounds[c["id"]] for v in measured[c["id"]])
        if c["id"] in ("speed_distance", "heading_360"):  # the paper says "about"
            about = sum(v <= 1.1 * bounds[c["id"]] for v in measured[c["id"]])
            assert row.rstrip().endswith(f"| {strict} of 2 seeds | {about} of 2 seeds |")
        else:
            about = None
            assert row.rstrip().endswith(f"| {strict} of 2 seeds | — (no \"about\" in the claim) |")
        assert (c["holds_on"], c["holds_on_about"]) == (strict, about)
        for r in c["readings"]:
            assert r in page
    # DI + PD beside each claim, judged by the same rule on its own runs
    dpd = doc["runs"]["as configured"]["di-pd"].values()
    dpd_measured = {
        "max_error": [max(r["max_abs_error_x_m"], r["max_abs_error_y_m"]) for r in dpd],
        "speed_distance": [r["distance_to_reach_speed_m"] for r in dpd],
        "heading_360": [r["heading_360_time_s"] for r in dpd],
        "robustness": [r["max_position_error_m"] for r in dpd],
    }
    dpd_rows = [ln for ln in claims.splitlines() if ln.startswith("| | DI + PD |")]
    assert len(dpd_rows) == 4
    for c, row in zip(doc["claims"], dpd_rows, strict=True):
        strict = sum(v <= bounds[c["id"]] for v in dpd_measured[c["id"]])
        assert f"| {strict} of 2 seeds |" in row
    assert "separate" in claims  # the page says whether the scenario separates the two
    a = doc["summary"]["as configured"]["adaptive-lssvm"]
    assert f"max \\|e_x\\| {a['max_abs_error_x_m']['mean']:.3f} m" in rows[0]
    assert "auvtrack reproduce --out" in page and "--seeds 2" in page
    assert "least squares support vector machine" in page
    # written outside docs/: the theory link is not a bare theory.md that would not resolve
    link = re.search(r"\[the theory page\]\(([^)]+)\)", page)
    assert link is None or link.group(1).endswith("docs/theory.md")


def test_runs_are_physical(reproduced):
    doc, _ = reproduced
    plan = doc["plan"]
    assert plan["lap_length_m"] == pytest.approx(2 * math.pi * 4.8)
    assert plan["accel_distance_m"] == pytest.approx(1.4 ** 2 / (2 * 0.2))
    for variant in doc["runs"].values():
        for per_seed in variant.values():
            for r in per_seed.values():
                assert r["status"] == "ok"
                # a full lap: the heading turns through about 360 deg, and 360 deg is reached
                # after the ramp and before the run ends (plan + 1 s settle)
                assert abs(r["heading_change_deg"] - 360.0) < 15.0
                t360 = r["heading_360_time_s"]
                assert math.isnan(t360) or 7.0 < t360 <= plan["duration_s"] + 1.0
                assert r["distance_to_reach_speed_m"] >= 0.9 * plan["accel_distance_m"]


def test_heading_360_time_closed_form():
    t = np.linspace(0.0, 30.0, 601)
    rate = 2 * math.pi / 21.5  # constant turn: 360 deg at 21.5 s
    assert heading_360_time(t, -rate * t) == pytest.approx(21.5, abs=1e-9)  # either direction
    assert math.isnan(heading_360_time(t, 0.1 * rate * t))
