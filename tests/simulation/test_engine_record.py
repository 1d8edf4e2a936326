"""The engine that actually ran is recorded: on the result, in each controller's metrics, in
metrics.json and in a campaign's rows; the compiled loop is the default everywhere."""

import json

import numpy as np
import pytest

from auvtrack.analysis.runs import run_scenario
from auvtrack.cli import main
from auvtrack.scenarios.config import CONTROLLER_NAMES, load_scenario
from auvtrack.simulation import scenario as S
from auvtrack.simulation.fast import jit_mode, simulate_fast
from auvtrack.simulation.loop import OpenLoop, simulate
from auvtrack.simulation.plant import Plant
from auvtrack.simulation.result import SimulationResult
from auvtrack.vehicles import Remus100Params

COMPILED = "compiled" if jit_mode().startswith("numba") else "python"


def test_each_loop_names_itself_and_a_fallback_says_python():
    sc = load_scenario("paper")
    st = S.rngs(1)
    plant = S.make_plant(sc, st["current"], st["waves"], 2.0)
    ctrl = S.make_controller(sc, "di-pd")
    assert simulate_fast(plant, ctrl, S.initial_state(sc), 2.0).engine == COMPILED
    assert simulate(plant, ctrl, S.initial_state(sc), 2.0).engine == "python"
    # an unsupported controller: simulate_fast runs the reference loop, and says so
    notes = []
    res = simulate_fast(Plant(Remus100Params()), OpenLoop(lambda t: (100.0, 0.0)), np.zeros(8),
                        1.0, notice=notes.append)
    assert res.engine == "python" and len(notes) == 1 and "OpenLoop" in notes[0]


def test_engine_survives_save_and_load(tmp_path):
    r = SimulationResult(np.arange(3.0), np.ones((3, 1)), ("a",), ("m",), engine="compiled")
    assert SimulationResult.load(r.save(tmp_path / "r.npz")).engine == "compiled"


def test_run_scenario_defaults_to_the_compiled_loop():
    sc = load_scenario("paper")
    out = run_scenario(sc, 1, ("di-pd", "pid"))
    for name in ("di-pd", "pid"):
        assert out.results[name].engine == COMPILED
        assert out.metrics[name]["engine"] == COMPILED
    ref = run_scenario(sc, 1, ("di-pd",), engine="reference")
    assert ref.metrics["di-pd"]["engine"] == "python"
    # same run either way (the equivalence itself is tests/simulation/test_fast_path.py's)
    assert ref.metrics["di-pd"]["max_position_error_m"] == pytest.approx(
        out.metrics["di-pd"]["max_position_error_m"], abs=1e-9)


def test_ideal_compensator_runs_python():
    from auvtrack.analysis.error_budget import _run_ideal

    sc = load_scenario("paper")
    assert _run_ideal(sc, 1)["engine"] == "python"


def test_cli_run_metrics_json_records_engine(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["run", "paper", "--set", 'controller.name="di-pd"',
               "--out", str(out), "--no-figures", "--quiet"])
    assert rc == 0
    assert json.loads((out / "metrics.json").read_text())["engine"] == COMPILED
    rc = main(["compare", "paper", "--out", str(tmp_path / "c"), "--no-figures", "--quiet"])
    assert rc == 0
    doc = json.loads((tmp_path / "c" / "metrics.json").read_text())
    assert len(doc["controllers"]) == len(CONTROLLER_NAMES)
    engines = {n: m["engine"] for n, m in doc["controllers"].items()}
    assert engines.pop("ideal-compensator") == "python"  # a bound, flown by the Python loop
    assert set(engines.values()) == {COMPILED}
    capsys.readouterr()
