"""The engine that actually ran is recorded: on the result, in each controller's metrics, in
metrics.json and in a campaign's rows; the compiled loop is the default everywhere."""

import json

import numpy as np

from auvtrack._jit import jit_mode
from auvtrack.analysis.runs import run_scenario
from auvtrack.cli import main
from auvtrack.scenarios.config import CONTROLLER_NAMES, load_scenario
from auvtrack.simulation import scenario as S
from auvtrack.simulation.loop import OpenLoop, simulate
from auvtrack.simulation.plant import Plant
from auvtrack.simulation.result import SimulationResult
from auvtrack.vehicles import Remus100Params

COMPILED = "compiled" if jit_mode().startswith("numba") else "python"


class PythonWrapped:
    """A built-in controller called from Python (no ``record``): the Python driver's case."""

    def __init__(self, inner):
        self.inner = inner
        self.output_labels, self.output_units = inner.output_labels, inner.output_units

    def initial_state(self, t0, y0):
        return self.inner.initial_state(t0, y0)

    def update(self, t, y, st):
        return self.inner.update(t, y, st)


def test_each_loop_names_itself_and_both_drivers_agree():
    sc = load_scenario("paper")
    st = S.rngs(1)
    plant = S.make_plant(sc, st["current"], st["waves"], 4.0)
    for name in ("di-pd", "pid"):
        ctrl = S.make_controller(sc, name)
        a = simulate(plant, ctrl, S.initial_state(sc), 4.0, sensors=S.sensors_of(sc),
                     rng=np.random.default_rng(5))
        b = simulate(plant, PythonWrapped(ctrl), S.initial_state(sc), 4.0,
                     sensors=S.sensors_of(sc), rng=np.random.default_rng(5))
        assert a.engine == COMPILED and b.engine == "python"
        # the same kernels, driven from the compiled loop and from Python
        np.testing.assert_allclose(b.data, a.data, rtol=1e-12, atol=1e-12)
    res = simulate(Plant(Remus100Params()), OpenLoop(lambda t: (100.0, 0.0)), np.zeros(8), 1.0)
    assert res.engine == "python"


def test_engine_survives_save_and_load(tmp_path):
    r = SimulationResult(np.arange(3.0), np.ones((3, 1)), ("a",), ("m",), engine="compiled")
    assert SimulationResult.load(r.save(tmp_path / "r.npz")).engine == "compiled"


def test_run_scenario_defaults_to_the_compiled_loop():
    sc = load_scenario("paper")
    out = run_scenario(sc, 1, ("di-pd", "pid"))
    for name in ("di-pd", "pid"):
        assert out.results[name].engine == COMPILED
        assert out.metrics[name]["engine"] == COMPILED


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
