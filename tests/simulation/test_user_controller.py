"""Your own controller (issue 13): the worked example flies from a file outside the package in
``run``, ``compare`` and a tiny campaign (local and Dask executors), in the same loop."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from auvtrack.cli import main
from auvtrack.scenarios.config import ScenarioError, load_scenario

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "sliding_mode_heading.py"
SPEC = "sliding_mode_heading.py:SlidingModeHeading"
# calm water, a 6 m circle at 1.2 m/s: short runs; the stock paper fins
CHEAP = ["trajectory.radius_m=6.0", "trajectory.cruise_speed_m_s=1.2", "current.speed_m_s=0.0",
         "waves.spectrum='none'"]


@pytest.fixture
def user_dir(tmp_path) -> Path:
    d = tmp_path / "mine"
    d.mkdir()
    shutil.copy(EXAMPLE, d / EXAMPLE.name)
    (d / "smc.toml").write_text(f'[vehicle]\nfin_lift_scale = 2.0\nrudder_limit_deg = 25.0\n'
                                f'[controller]\nname = "{SPEC}"\n[controller.options]\n'
                                'lambda = 1.5\n')
    return d


def _args(over):
    return [a for o in over for a in ("--set", o)]


def _csv(path: Path) -> pd.DataFrame:
    """A timeseries.csv with its ``label [unit]`` header reduced to the labels."""
    df = pd.read_csv(path)
    return df.rename(columns=lambda c: c.split(" [")[0])


def test_run_flies_a_user_controller_from_a_file_relative_to_the_scenario(user_dir, tmp_path):
    out = tmp_path / "run"
    # a scenario that names code flies it only when the user allows it (docs/trust.md)
    rc = main(["run", str(user_dir / "smc.toml"), "--out", str(out), "--quiet", "--allow-code",
               *_args(CHEAP)])
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    # the key is short (the class); the code it came from is kept, resolved
    assert m["controller"] == "SlidingModeHeading"
    assert m["controller_class"] == f"{(user_dir / EXAMPLE.name).resolve()}:SlidingModeHeading"
    assert m["controller_options"] == {"lambda": 1.5}  # the shared [controller.options]
    assert m["status"] == "ok"
    assert m["vehicle"]["name"].startswith("remus100")
    assert m["rms_position_error_cruise_m"] < 0.3  # it tracks the circle in calm water
    ts = _csv(out / "timeseries.csv")
    assert {"s_heading", "e_psi", "x_n", "rudder_angle_cmd"} <= set(ts.columns)
    # sliding mode: once reached (after the start-up), the surface stays in the boundary layer
    cruise = ts[(ts["time"] > 15.0) & (ts["time"] < ts["time"].max() - 10.0)]
    assert (cruise["s_heading"].abs() <= 0.3).mean() > 0.95
    # its run statistics (run_statistics(state)) in metrics.json, as the logged surface says
    assert m["smc_samples"] == len(ts)
    assert m["smc_reaching_fraction"] == pytest.approx((ts["s_heading"].abs() > 0.3).mean(),
                                                       abs=1e-12)
    for fig in ("fig5_path.png",):
        matches = list(out.glob(fig)) or list(out.glob("*.png"))
        assert matches and matches[0].stat().st_size > 0


def test_compare_with_controllers_option_relative_to_the_working_directory(user_dir, tmp_path,
                                                                           monkeypatch, capsys):
    monkeypatch.chdir(user_dir)
    out = tmp_path / "cmp"
    rc = main(["compare", "paper", "--controllers", f"di-pd,{SPEC}", "--out", str(out),
               "--quiet", "--no-figures", *_args(CHEAP)])
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    assert list(m["controllers"]) == ["di-pd", "SlidingModeHeading"]
    assert m["controllers"]["SlidingModeHeading"]["controller_class"] == \
        f"{(user_dir / EXAMPLE.name).resolve()}:SlidingModeHeading"
    assert all(c["status"] == "ok" for c in m["controllers"].values())
    assert (out / "timeseries_di-pd.csv").is_file()
    assert (out / "timeseries_SlidingModeHeading.csv").is_file()
    # both flew the same plant and reference from the same start
    a = _csv(out / "timeseries_di-pd.csv")
    b = _csv(out / "timeseries_SlidingModeHeading.csv")
    assert len(a) == len(b) and a["x_n"].iloc[0] == b["x_n"].iloc[0]
    assert not np.allclose(a["rudder_angle_cmd"], b["rudder_angle_cmd"])


def test_a_tiny_campaign_with_the_user_controller_local_and_dask(user_dir, tmp_path):
    from auvtrack.campaigns.executors import DaskExecutor, LocalExecutor
    from auvtrack.campaigns.runner import read_results, run_campaign
    from auvtrack.campaigns.spec import load_campaign

    camp = user_dir / "camp.toml"
    # the class named directly (the shared options) and twice more under labels, each with
    # its own options (issue 20)
    camp.write_text(f'scenario = "paper"\ncontrollers = ["{SPEC}", "soft", "stiff"]\nruns = 2\n'
                    'seed = 5\n[parameters]\n'
                    '"current.speed_m_s" = {dist = "uniform", low = 0.0, high = 0.2}\n'
                    '[scenario_overrides]\n"trajectory.radius_m" = 6.0\n'
                    '"trajectory.cruise_speed_m_s" = 1.2\n"controller.name" = "di-pd"\n'
                    f'[plugins.soft]\nclass = "{SPEC}"\noptions = {{k = 1.0, phi = 0.6}}\n'
                    f'[plugins.stiff]\nclass = "{SPEC}"\noptions = {{k = 4.0, phi = 0.15}}\n')
    spec = load_campaign(camp)
    assert spec.controllers[0] == f"{(user_dir / EXAMPLE.name).resolve()}:SlidingModeHeading"
    assert spec.keys == ("SlidingModeHeading", "soft", "stiff")
    tables = []
    for name, ex in (("local", LocalExecutor(workers=2)), ("dask", DaskExecutor(local_workers=1))):
        run_campaign(spec, tmp_path / name, ex, figures=False)
        df = read_results(tmp_path / name).sort_values(["run", "controller"]).reset_index(drop=True)
        assert (df["status"] == "ok").all(), df[["controller", "status", "error"]]
        assert len(df) == 6 and (df["max_position_error_m"] < 2.0).all()
        assert sorted(set(df["controller"])) == ["SlidingModeHeading", "soft", "stiff"]
        by = df.set_index(["controller", "run"])["rms_position_error_cruise_m"]
        assert by["soft"].to_list() != by["stiff"].to_list()  # each flew its own options
        extra = [json.loads(x) for x in df["extra_metrics"]]
        assert all(0.0 <= e["smc_reaching_fraction"] < 0.5 and e["smc_samples"] > 100
                   for e in extra)  # the controller's statistics reach the campaign's rows
        assert not any("controller_class" in e for e in extra)  # provenance: campaign.json
        tables.append(df)
    pd.testing.assert_frame_equal(tables[0], tables[1], check_exact=True)
    saved = json.loads((tmp_path / "local" / "campaign.json").read_text())
    assert "Prestero" in saved["vehicle"]["provenance"]["source"]


def test_malformed_run_statistics_fail_the_run_in_one_line(user_dir, tmp_path, capsys):
    tail = "\n\nclass {name}(SlidingModeHeading):\n    def run_statistics(self, st):\n" \
           "        return {value}\n"
    cases = [("NotADict", "[1, 2]", "run_statistics() must return a dict of numbers, got list"),
             ("BadKey", '{"Bad Key": 1.0}', "run_statistics() key 'Bad Key': expected 1 to 64"),
             ("Taken", '{"status": 1.0}', "run_statistics() key 'status' is a metric auvtrack"),
             ("NotNumber", '{"x": "a"}', "run_statistics()['x'] must be a number, got str"),
             ("Raises", "1 / 0", "run_statistics() raised ZeroDivisionError")]
    for name, value, msg in cases:
        f = user_dir / f"stat_{name}.py"
        f.write_text(EXAMPLE.read_text() + tail.format(name=name, value=value))
        out = tmp_path / name
        rc = main(["run", "paper", "--set", f"controller.name='{f}:{name}'", "--out", str(out),
                   "--quiet", "--no-figures", *_args(CHEAP)])
        err = capsys.readouterr().err
        m = json.loads((out / "metrics.json").read_text())
        assert m["status"] == "failed" and msg in m["message"], (name, m["message"])
        assert "\n" not in m["message"] and "rms_position_error_cruise_m" in m  # kept
        assert rc == 1, (name, rc, err)


def test_user_controller_errors_are_one_line(user_dir, tmp_path, capsys):
    bad = user_dir / "bad.py"
    bad.write_text("import numpy as np\nclass Wrong:\n    output_labels = ()\n"
                   "    output_units = ()\n    def __init__(self, parts):\n        pass\n"
                   "    def initial_state(self, t0, y0):\n        return None\n"
                   "    def update(self, t, y, s):\n        return np.zeros(3), s, np.empty(0)\n")
    # status 2: the controller cannot be built; 1: it was built and failed in flight (a run
    # that failed, its samples up to then saved)
    cases = [("bad.py:Nope", "has no class 'Nope'", 2),
             ("missing.py:X", "no file", 2),
             ("bad.py:Wrong", "the command must be (shaft speed", 1),
             ("not a spec:X", "neither a module path (package.module) nor a .py file", 2)]
    for spec, msg, code in cases:
        (user_dir / "e.toml").write_text(f'[controller]\nname = "{spec}"\n')
        rc = main(["run", str(user_dir / "e.toml"), "--out", str(tmp_path / "e"), "--quiet",
                   "--no-figures", "--allow-code", *_args(CHEAP)])
        err = capsys.readouterr().err
        assert rc == code and err.startswith("error:") and err.count("\n") == 1 and msg in err, err
    rc = main(["compare", "paper", "--controllers", "di-pd,,pid"])
    err = capsys.readouterr().err
    assert rc == 2 and "--controllers expects NAME[,NAME...]" in err
    with pytest.raises(ScenarioError, match="controller 'lqr' is not one of"):
        load_scenario("paper", ["controller.name='lqr'"])


def test_module_spec_and_public_parts(user_dir, monkeypatch):
    """A ``package.module:Class`` spelling, and the parts a controller is built from."""
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.simulation.scenario import controller_parts, make_controller

    sc = load_scenario("paper", CHEAP)
    parts = controller_parts(sc)
    d = parts.trajectory.at(10.0)
    assert math.hypot(d.north - 0.0, d.east - 4.8) == pytest.approx(6.0)  # on the circle
    assert parts.nominal.rudder_limit == pytest.approx(math.radians(25.0))
    # the nominal model carries the scenario's model errors: rudder gain 30 % high
    assert parts.nominal.rudder_gain == pytest.approx(1.3 * 2.0 * -6.15)
    shutil.copy(user_dir / EXAMPLE.name, user_dir / "smc_module.py")
    monkeypatch.syspath_prepend(str(user_dir))
    out = run_scenario(sc, controllers=("smc_module:SlidingModeHeading",))
    assert out.metrics["SlidingModeHeading"]["status"] == "ok"
    assert out.metrics["SlidingModeHeading"]["controller_class"] == "smc_module:SlidingModeHeading"
    with pytest.raises(ValueError, match=r"LoopOptions\(parts\) failed"):
        make_controller(sc, "auvtrack.control.controllers:LoopOptions")  # not a controller
