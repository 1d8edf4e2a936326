"""Each fault on the `paper` scenario with the adaptive LSSVM controller (slow: one offline
training, then one closed loop per fault). Run with ``-m slow -s`` to see the numbers."""

import numpy as np
import pytest

from auvtrack.scenarios.config import apply_overrides, read_scenario_dict, scenario_from_dict
from auvtrack.simulation.faults import fault_metrics
from auvtrack.simulation.loop import simulate
from auvtrack.simulation.scenario import (
    collect_and_train,
    duration_of,
    fault_hooks,
    faults_of,
    initial_state,
    make_controller,
    make_plant,
    rngs,
    sensors_of,
    trajectory_of,
)

FAULTS = {
    "rudder-jam": {"kind": "rudder-jam", "angle_deg": 0.0, "start_s": 10.0, "duration_s": 2.0},
    "thrust-loss": {"kind": "thrust-loss", "fraction": 0.5, "start_s": 10.0, "duration_s": 5.0},
    "sensor-dropout": {"kind": "sensor-dropout", "signal": "psi", "start_s": 10.0,
                       "duration_s": 2.0},
    "noise-burst": {"kind": "noise-burst", "signal": "psi", "std": 0.05, "start_s": 10.0,
                    "duration_s": 5.0},
    "current-step": {"kind": "current-step", "delta_speed_m_s": 0.2, "delta_direction_deg": 90.0,
                     "start_s": 10.0, "duration_s": 10.0},
}


def _scenario(faults):
    data, _ = read_scenario_dict("paper")
    data = apply_overrides(data, [])
    data["faults"] = faults
    return scenario_from_dict(data, "paper+faults")


def run_faults(names=tuple(FAULTS)):
    base = _scenario([])
    streams = rngs(base.seed)
    _, elements, _, _ = collect_and_train(base, streams)
    out = {}
    for name in names:
        sc = _scenario([FAULTS[name]])
        streams = rngs(sc.seed)
        plant = make_plant(sc, streams["current"], streams["waves"], duration_of(sc), faults_of(sc))
        ctrl = make_controller(sc, "adaptive-lssvm", elements)
        traj = trajectory_of(sc)
        res = simulate(plant, ctrl, initial_state(sc), duration_of(sc),
                       sc.simulation.controller_period_s, sc.simulation.substeps, sensors_of(sc),
                       np.random.default_rng(streams["sensors"].bit_generator.seed_seq),
                       sc.simulation.divergence_bound_m, traj.position,
                       hooks=fault_hooks(sc, streams))
        m = fault_metrics(res, traj, faults_of(sc))
        m["status"] = res.status
        m["finite"] = bool(np.all(np.isfinite(res.data)))
        out[name] = m
    return out


@pytest.mark.slow
def test_each_fault_runs_to_the_end_without_nan():
    out = run_faults()
    for name, m in out.items():
        print(f"{name:>15}: status {m['status']}, max path distance during "
              f"{m['max_path_distance_during_fault_m']:.3f} m, after "
              f"{m['max_path_distance_after_fault_m']:.3f} m; position error during max "
              f"{m['max_position_error_during_fault_m']:.3f} m, after RMS "
              f"{m['rms_position_error_after_fault_m']:.3f} m")
        assert m["status"] == "ok" and m["finite"], name
        # measured on seed 1: every fault stays within 2 m of the circle (the bound)
        assert m["max_path_distance_during_fault_m"] < 2.0, name
        assert m["max_path_distance_after_fault_m"] < 2.0, name


@pytest.mark.slow
@pytest.mark.parametrize("law", ["paper", "sigma", "emod", "projection", "robust"])
def test_each_law_flies_the_paper_scenario(law):
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import load_scenario

    sc = load_scenario("paper", [f'controller.adaptation.law="{law}"'])
    out = run_scenario(sc)
    m = out.metrics["adaptive-lssvm"]
    assert m["status"] == "ok"
    assert m["max_abs_error_x_m"] < 1.0 and m["max_abs_error_y_m"] < 1.0
