"""The heading-drift fault: the compass reads rate x (t - start) off while it is active, checked
against that hand computation in the fault kernel and in a closed-loop run."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.analysis.runs import run_scenario
from auvtrack.scenarios.config import ScenarioError, load_scenario
from auvtrack.simulation import MEASUREMENT_LABELS
from auvtrack.simulation.faults import Fault, FaultHooks

PSI = MEASUREMENT_LABELS.index("psi")


def test_the_compass_reads_rate_times_elapsed_time_off_inside_the_window():
    # 0.5 deg/s from 10 s for 20 s: 0 before, 0.5 x 6 = 3 deg at 16 s, right again at 30 s
    h = FaultHooks([Fault("heading-drift", 10.0, 20.0, rate_deg_s=0.5),
                    Fault("sensor-dropout", 0.0, 1e6, signal="r")])  # another signal's fault
    y = np.arange(10.0)
    got = {t: h.measurement(t, y) for t in (5.0, 10.0, 16.0, 29.5, 30.0)}
    expected = {5.0: 0.0, 10.0: 0.0, 16.0: math.radians(3.0), 29.5: math.radians(9.75),
                30.0: 0.0}
    for t, off in expected.items():
        assert got[t][PSI] == pytest.approx(y[PSI] + off, abs=1e-15), t
        assert np.array_equal(np.delete(got[t], PSI), np.delete(y, PSI))  # psi alone


def test_without_a_duration_it_drifts_to_the_end_and_the_rate_may_be_negative():
    h = FaultHooks([Fault("heading-drift", 4.0, rate_deg_s=-0.25)])
    assert h.measurement(1004.0, np.zeros(10))[PSI] == pytest.approx(math.radians(-250.0))
    assert h.faults[0].end_s == math.inf


def test_a_heading_drift_in_a_scenario(tmp_path):
    with pytest.raises(ScenarioError, match="a 'heading-drift' fault needs rate_deg_s"):
        load_scenario("paper", ['faults=[{kind="heading-drift", start_s=5.0}]'])
    with pytest.raises(ScenarioError, match="signal does not apply to a 'heading-drift' fault"):
        load_scenario("paper", ['faults=[{kind="heading-drift", start_s=5.0, rate_deg_s=1.0, '
                                'signal="r"}]'])
    # noise-free sensors: what the controller measured minus the true heading is the drift
    sc = load_scenario("paper", ['controller.name="di-pd"', 'waves.spectrum="none"',
                                 'faults=[{kind="heading-drift", start_s=8.0, rate_deg_s=0.4}]'])
    out = run_scenario(sc, controllers=("di-pd",))
    res = out.results["di-pd"]
    assert res.status == "ok"
    t = np.asarray(res.time)
    diff = np.asarray(res["psi_unwrapped"]) - np.unwrap(np.asarray(res["psi"]))
    diff = np.remainder(diff + math.pi, 2.0 * math.pi) - math.pi
    want = np.where(t >= 8.0, math.radians(0.4) * (t - 8.0), 0.0)
    np.testing.assert_allclose(diff, want, atol=1e-9)
    assert want[-1] > math.radians(5.0)  # the run is long enough for the drift to matter
    m = out.metrics["di-pd"]
    assert m["faults"][0]["end_s"] == math.inf and math.isnan(m["max_position_error_after_fault_m"])
