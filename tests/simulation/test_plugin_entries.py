"""Plug-in entries (issue 20): ``[controller.plugins.LABEL]`` with a class and its own options,
the same class under two labels, labels as the controllers' keys everywhere, short keys for
plug-ins named directly, and the shared ``[controller.options]`` kept for those."""

from __future__ import annotations

import json
import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest

from auvtrack.scenarios.config import ScenarioError, controller_keys, load_scenario

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "sliding_mode_heading.py"
SMC = "sliding_mode_heading.py:SlidingModeHeading"
OPEN = "auvtrack.simulation.loop:OpenLoop"
# calm water, a 6 m circle at 1.2 m/s, one lap: short runs
CHEAP = ["trajectory.radius_m=6.0", "trajectory.cruise_speed_m_s=1.2", "current.speed_m_s=0.0",
         "waves.spectrum='none'", "trajectory.laps=1"]

# a second plug-in class whose options the sliding-mode example does not know (the NMPC
# plug-in's horizon): it refuses to be built without its option, and reports what it got
ECHO = textwrap.dedent("""
    import numpy as np
    from sliding_mode_heading_copy import SlidingModeHeading  # noqa: F401  (not used)

    class Echo:
        output_labels = ()
        output_units = ()
        def __init__(self, parts):
            if set(parts.options) != {"horizon_s"}:
                raise ValueError(f"expected the option horizon_s only, got {sorted(parts.options)}")
            self.horizon_s = float(parts.options["horizon_s"])
            self.name = parts.name
        def initial_state(self, t0, y0):
            return 0
        def update(self, t, y, s):
            return np.array([120.0, 0.0]), s + 1, np.empty(0)
        def run_statistics(self, s):
            return {"echo_horizon_s": self.horizon_s, "echo_samples": s}
    """).replace("from sliding_mode_heading_copy import SlidingModeHeading  # noqa: F401  "
                 "(not used)\n", "")


@pytest.fixture
def plug_dir(tmp_path) -> Path:
    d = tmp_path / "plugins"
    d.mkdir()
    shutil.copy(EXAMPLE, d / EXAMPLE.name)
    (d / "echo.py").write_text(ECHO)
    (d / "s.toml").write_text(textwrap.dedent(f"""
        extends = "paper"
        [controller]
        name = "soft"
        [controller.options]            # shared: plug-ins named directly
        [controller.plugins.soft]
        class = "{SMC}"
        options = {{k = 1.0, phi = 0.6}}
        [controller.plugins.defaults]   # the same class, its defaults spelled out
        class = "{SMC}"
        options = {{lambda = 1.5, k = 2.0, phi = 0.3, kp_u = 3.0, ki_u = 0.5, k_along = 0.5}}
        [controller.plugins.nmpc-like]
        class = "echo.py:Echo"
        options = {{horizon_s = 6.0}}
        """))
    return d


def test_the_same_class_twice_with_its_own_options_beside_another_class(plug_dir):
    """Each entry is built with its own options: the sliding-mode example with its defaults
    spelled out flies bit for bit as the same class named directly with no options, a softer
    reaching law flies otherwise, and a class with an option the example would refuse (the
    NMPC plug-in's horizon, which crashed it from the shared table) flies beside both."""
    from auvtrack.analysis.runs import run_scenario

    sc = load_scenario(str(plug_dir / "s.toml"), CHEAP)
    direct = f"{plug_dir / EXAMPLE.name}:SlidingModeHeading"
    names = ("di-pd", "soft", "defaults", direct, "nmpc-like")
    out = run_scenario(sc, controllers=names)
    assert list(out.results) == ["di-pd", "soft", "defaults", "SlidingModeHeading", "nmpc-like"]
    m = out.metrics
    # (the echo flies straight on: a result of its own, not a failure)
    assert all(m[k]["status"] == "ok" for k in m if k != "nmpc-like"), \
        {k: (m[k]["status"], m[k]["message"]) for k in m}
    assert m["nmpc-like"]["status"] != "failed", m["nmpc-like"]["message"]
    assert all(m[k]["controller"] == k for k in m)
    # provenance: the resolved class and the options each was built with
    for k in ("soft", "defaults", "SlidingModeHeading"):
        assert m[k]["controller_class"] == direct
    assert m["soft"]["controller_options"] == {"k": 1.0, "phi": 0.6}
    assert m["SlidingModeHeading"]["controller_options"] == {}  # the (empty) shared table
    assert "controller_class" not in m["di-pd"]
    a, b = out.results["defaults"], out.results["SlidingModeHeading"]
    assert a.labels == b.labels and np.array_equal(a.data, b.data)
    soft = out.results["soft"]
    assert not np.allclose(soft.data, a.data)  # its own options reached it
    assert m["nmpc-like"]["echo_horizon_s"] == 6.0
    assert m["nmpc-like"]["echo_samples"] == len(out.results["nmpc-like"].time)  # one a sample


def test_the_shared_table_still_reaches_plugins_named_directly(plug_dir):
    """Backwards compatible: a plug-in named directly gets ``[controller.options]``, shared by
    every plug-in named so (an option one of them does not know is its error)."""
    from auvtrack.analysis.runs import run_scenario

    direct = f"{plug_dir / EXAMPLE.name}:SlidingModeHeading"
    sc = load_scenario("paper", [*CHEAP, "controller.options.k=1.0", "controller.options.phi=0.6",
                                 f"controller.plugins.soft.class='{direct}'",
                                 "controller.plugins.soft.options={k = 1.0, phi = 0.6}"])
    out = run_scenario(sc, controllers=(direct, "soft"))
    assert np.array_equal(out.results["SlidingModeHeading"].data, out.results["soft"].data)
    sc = load_scenario("paper", [*CHEAP, "controller.options.horizon_s=6.0"])
    with pytest.raises(ValueError, match=r"controller 'SlidingModeHeading' \(.*\): "
                                         r"SlidingModeHeading\(parts\) failed: ValueError: unknown "
                                         r"options \['horizon_s'\]"):
        run_scenario(sc, controllers=(direct,))


def test_the_shipped_example_scenario_flies_both_entries(tmp_path, monkeypatch, capsys):
    """``examples/two_sliding_modes.toml``: two labels of the shipped example, asked first."""
    from auvtrack.cli import main

    monkeypatch.chdir(tmp_path)
    toml = str(ROOT / "examples" / "two_sliding_modes.toml")
    fast = [a for o in CHEAP for a in ("--set", o)] + ["--quiet", "--no-figures"]
    assert main(["compare", toml, "--controllers", "di-pd,smc-soft,smc-stiff", "--out", "o",
                 *fast]) == 2
    err = capsys.readouterr().err
    assert "names code: controller 'smc-soft'" in err and "--allow-code" in err
    assert main(["compare", toml, "--controllers", "di-pd,smc-soft,smc-stiff", "--out", "o",
                 "--allow-code", *fast]) == 0
    out = capsys.readouterr().out
    assert "smc-soft" in out and "smc-stiff" in out and "/" not in out.split("\n")[-3]
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())["controllers"]
    assert list(m) == ["di-pd", "smc-soft", "smc-stiff"]
    assert m["smc-stiff"]["controller_options"] == {"k": 4.0, "phi": 0.15, "lambda": 2.0}
    assert {p.name for p in (tmp_path / "o").glob("timeseries_*.csv")} == {
        "timeseries_di-pd.csv", "timeseries_smc-soft.csv", "timeseries_smc-stiff.csv"}
    # the folder's scenario.toml loads back with the entries (their classes absolute)
    back = load_scenario(str(tmp_path / "o" / "scenario.toml"))
    assert back.controller.plugins == load_scenario(toml, CHEAP).controller.plugins


@pytest.mark.parametrize("override,needle", [
    (f"controller.plugins.pid.class='{OPEN}'", "controller.plugins.pid: the label 'pid' is a "
     "built-in controller's name"),
    (f"controller.plugins.9lives.class='{OPEN}'", "controller.plugins: label '9lives': expected 1 "
     "to 64 characters of letters, digits, '_' and '-', starting with a letter"),
    ("controller.plugins.a.class='no_colon'", "controller.plugins.a.class='no_colon': expected "
     "'package.module:ClassName'"),
    ("controller.plugins.a.class='/no/such.py:C'", "controller.plugins.a.class='/no/such.py:C': "
     "controller '/no/such.py:C': no file '/no/such.py'"),
    ("controller.plugins.a.options={k = 1}", "controller.plugins.a.class: Field required"),
    ("controller.plugins.a.klass='x.py:C'", "unknown key 'controller.plugins.a.klass'"),
    ("controller.plugins.a.options={k = {x = 1}}", "controller.plugins.a.options.k"),
    ("controller.name=undefined", "controller 'undefined' is not one of di-pd"),
])
def test_entries_are_checked_at_the_edge_in_one_line(override, needle):
    with pytest.raises(ScenarioError) as exc:
        load_scenario("paper", [override])
    msg = str(exc.value)
    assert needle in msg and "\n" not in msg, msg


def test_an_extended_scenario_merges_an_entry_key_by_key(plug_dir):
    (plug_dir / "d.toml").write_text('extends = "s.toml"\n[controller.plugins.soft.options]\n'
                                     'k = 3.0\n')
    sc = load_scenario(str(plug_dir / "d.toml"))
    assert sc.controller.plugins["soft"].options == {"k": 3.0, "phi": 0.6}
    assert sc.controller.plugins["soft"].class_ == f"{plug_dir / EXAMPLE.name}:SlidingModeHeading"


def test_keys_are_short_unique_and_keep_labels_and_builtins():
    assert controller_keys(["di-pd", "/a/smc.py:S", "soft"]) == ("di-pd", "S", "soft")
    # a class name that is another controller's key, or two classes alike: told apart by as
    # much of the path as it takes, never a label's or a built-in's spelling
    assert controller_keys(["S", "/a/smc.py:S"]) == ("S", "smc.S")
    assert controller_keys(["/x/a/smc.py:S", "/x/b/smc.py:S", "/x/smc.py:S"]) == (
        "a/smc.S", "b/smc.S", "x/smc.S")
    assert controller_keys(["pkg.m:S", "/x/m.py:S"]) == ("pkg.m.S", "m.S")
    many = [f"/r/{a}/{b}/c.py:K" for a in "xy" for b in "uv"] + ["K", "/r/K.py:Q"]
    keys = controller_keys(many)
    assert len(set(keys)) == len(keys) and keys[-2:] == ("K", "Q")
    assert all(":" not in k for k in keys)
