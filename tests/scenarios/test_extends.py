"""Scenarios that extend scenarios (``extends = "paper"``): the merge rules, the chain, paths
relative to the file that wrote them, one-line errors, and ``--print-scenario``.

``data/shipped_scenarios.json`` holds every shipped scenario as it loaded when each was still
a full copy (validated, every default filled in, None left out, the package's scenario folder
written ``<scenarios>``), generated once from the tree before the rewrite with ``extends``.
A shipped scenario changed on purpose: regenerate it with
``python tests/scenarios/test_extends.py --write`` and review the diff.
"""

from __future__ import annotations

import json
import sys
from importlib import resources
from pathlib import Path

import pytest

from auvtrack.cli import main
from auvtrack.scenarios.config import (
    ScenarioError,
    load_scenario,
    read_scenario_dict,
    shipped_scenarios,
)

FIXTURE = Path(__file__).parent / "data" / "shipped_scenarios.json"
REWRITTEN = ("learning", "learning-fin-loss", "paper-faults", "remus100-stock", "line",
             "waypoints", "lawnmower", "figure-eight", "csv")


def _portable(sc) -> dict:
    """``sc`` as the fixture stores it: None left out, the scenario folder written as a name."""
    root = str(Path(str(resources.files("auvtrack.scenarios"))).resolve())

    def clean(o):
        if isinstance(o, dict):
            return {k: clean(v) for k, v in o.items() if v is not None}
        if isinstance(o, list):
            return [clean(v) for v in o]
        return o.replace(root, "<scenarios>") if isinstance(o, str) else o

    return clean(sc.model_dump(mode="json"))


def test_every_shipped_scenario_loads_as_its_full_copy_did():
    before = json.loads(FIXTURE.read_text())
    assert sorted(before) == shipped_scenarios()
    for name in shipped_scenarios():
        assert _portable(load_scenario(name)) == before[name], name
    # and the rewrite is one: each of these now says only what differs from its base
    for name in REWRITTEN:
        text = resources.files("auvtrack.scenarios").joinpath(f"{name}.toml").read_text()
        assert "\nextends = " in text and len(text.splitlines()) < 55, name


def test_the_chain_line_remus100_stock_paper():
    sc, stock, paper = load_scenario("line"), load_scenario("remus100-stock"), \
        load_scenario("paper")
    assert (sc.trajectory.kind, sc.trajectory.length_m) == ("line", 80.0)  # line's own
    assert "radius_m" not in type(sc.trajectory).model_fields  # a new kind: the circle's keys go
    assert sc.vehicle.rudder_limit_deg == stock.vehicle.rudder_limit_deg == 13.6  # from stock
    assert stock.trajectory.radius_m == 8.0 and stock.trajectory.start_angle_deg == -90.0
    assert sc.waves == paper.waves and sc.current == paper.current  # from paper, two up
    assert sc.controller.adaptation.freeze_when_saturated is True  # line's own
    assert paper.controller.adaptation.freeze_when_saturated is False


def _write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_merge_rules(tmp_path):
    _write(tmp_path / "base" / "c.toml", '''name = "c"
description = "the root"
seed = 7
[current]
speed_m_s = 0.2
direction_from_deg = 60.0
[sensors.noise_std]
psi = 0.01
u = 0.02
[[faults]]
kind = "rudder-jam"
angle_deg = 0.0
start_s = 10.0
duration_s = 2.0
[[faults]]
kind = "thrust-loss"
fraction = 0.5
start_s = 15.0
duration_s = 5.0
''')
    _write(tmp_path / "base" / "b.toml", '''extends = "c.toml"
name = "b"
[current]
direction_to_deg = 0.0
[sensors.noise_std]
psi = 0.03
[controller.adaptation]
law = "sigma"
sigma = 0.2
speed_gamma = 5.0
''')
    a = _write(tmp_path / "a.toml", '''extends = "base/b.toml"
[[faults]]
kind = "sensor-dropout"
signal = "psi"
start_s = 3.0
duration_s = 1.0
[controller.adaptation]
law = "paper"
''')
    sc = load_scenario(str(a), ["current.speed_m_s=0.4", "sensors.noise_std.u=0.05"])
    assert sc.seed == 7  # from c, two files up
    assert (sc.name, sc.description) == ("scenario", "")  # a scenario's own, not inherited
    assert sc.current.speed_m_s == 0.4  # --set after the merge
    # b's direction_to_deg dropped c's direction_from_deg (one of the two may be given)
    assert sc.current.direction_from_deg is None and sc.current.direction_to_deg == 0.0
    assert dict(sc.sensors.noise_std) == {"psi": 0.03, "u": 0.05}  # key by key
    assert [f.kind for f in sc.faults] == ["sensor-dropout"]  # an array replaces the base's
    # another law starts the table afresh: b's sigma (not an option of "paper") and its gain go
    ad = sc.controller.adaptation
    assert (ad.law, ad.speed_gamma) == ("paper", 1.0) and not hasattr(ad, "sigma")
    b = load_scenario(str(tmp_path / "base" / "b.toml"))
    assert (b.controller.adaptation.sigma, b.controller.adaptation.speed_gamma) == (0.2, 5.0)
    assert len(b.faults) == 2 and b.name == "b"


def test_files_stay_relative_to_the_file_that_names_them(tmp_path):
    shipped_vehicle = resources.files("auvtrack.vehicles").joinpath("remus100.toml").read_text()
    _write(tmp_path / "lib" / "auv" / "mine.toml", shipped_vehicle)
    _write(tmp_path / "lib" / "ctl.py", "class Mine:\n    pass\n")
    _write(tmp_path / "lib" / "path.csv", "north,east\n0,0\n20,0\n40,10\n")
    _write(tmp_path / "lib" / "base.toml", '''extends = "line"
[vehicle]
file = "auv/mine.toml"
[trajectory]
kind = "csv"
file = "path.csv"
[controller]
name = "ctl.py:Mine"
''')
    child = _write(tmp_path / "runs" / "child.toml", 'extends = "../lib/base.toml"\nseed = 3\n')
    data, label = read_scenario_dict(str(child))
    lib = (tmp_path / "lib").resolve()
    assert label == str(child) and "extends" not in data
    # a vehicle file is a whole vehicle: the [vehicle] table starts afresh (line's name and
    # remus100-stock's fin overrides, written for the remus100, do not replace its values)
    assert data["vehicle"] == {"file": str(lib / "auv" / "mine.toml")}
    assert Path(data["trajectory"]["file"]).resolve() == lib / "path.csv"
    assert data["controller"]["name"] == f"{lib / 'ctl.py'}:Mine"
    # a file the child names itself is relative to the child
    _write(tmp_path / "runs" / "other.csv", "north,east\n0,0\n30,0\n")
    own = _write(tmp_path / "runs" / "own.toml",
                 'extends = "../lib/base.toml"\n[trajectory]\nfile = "other.csv"\n')
    data, _ = read_scenario_dict(str(own))
    assert Path(data["trajectory"]["file"]).resolve() == (tmp_path / "runs" / "other.csv").resolve()
    sc = load_scenario(str(child), ['controller.name="di-pd"'])
    assert sc.vehicle.file == str(lib / "auv" / "mine.toml") and sc.seed == 3


@pytest.mark.parametrize("files, start, needle", [
    ({"a.toml": 'extends = "a.toml"\n'}, "a.toml", "cycle: {d}/a.toml -> a.toml"),
    ({"a.toml": 'extends = "b.toml"\n', "b.toml": 'extends = "sub/c.toml"\n',
      "sub/c.toml": 'extends = "../a.toml"\n'}, "a.toml",
     "cycle: {d}/a.toml -> b.toml -> sub/c.toml -> ../a.toml"),
    ({"a.toml": 'extends = "nope"\n'}, "a.toml",
     "extends 'nope', which is neither a shipped scenario"),
    ({"a.toml": 'extends = "b.toml"\n', "b.toml": 'extends = "gone.toml"\n'}, "a.toml",
     "scenario 'b.toml' extends 'gone.toml', which is neither a shipped scenario"),
    ({"a.toml": "extends = 3\n"}, "a.toml", "extends=3: expected the name of a shipped scenario"),
])
def test_a_cycle_or_a_missing_base_is_one_line(tmp_path, capsys, files, start, needle):
    for name, text in files.items():
        _write(tmp_path / name, text)
    path = str(tmp_path / start)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    msg = str(err.value)
    assert "\n" not in msg
    assert needle.format(d=tmp_path) in msg, msg
    assert main(["run", path]) == 2
    out = capsys.readouterr().err.strip().splitlines()
    assert len(out) == 1 and out[0].startswith("error:")


def test_missing_base_names_it_and_where_it_was_looked_for(tmp_path):
    a = _write(tmp_path / "a.toml", 'extends = "nope"\n')
    with pytest.raises(ScenarioError, match=r"scenario '.*a.toml' extends 'nope', which is "
                       r"neither a shipped scenario \(csv, .*paper.*\) nor a file "
                       r"\(looked for .*/nope\)"):
        load_scenario(str(a))


def test_extends_in_set_is_not_a_key():
    with pytest.raises(ScenarioError, match="unknown key 'extends'"):
        load_scenario("paper", ['extends="line"'])


@pytest.mark.parametrize("name", shipped_scenarios())
def test_print_scenario_loads_back_to_the_same_scenario(tmp_path, capsys, monkeypatch, name):
    monkeypatch.chdir(tmp_path)  # nothing may be written: no auvtrack-out/ appears
    sets = ["current.speed_m_s=0.25", "controller.guidance.lookahead_m=5.0"]
    argv = [a for s in sets for a in ("--set", s)]
    assert main(["run", name, "--print-scenario", *argv]) == 0
    text = capsys.readouterr().out
    assert "\nextends" not in text and not (tmp_path / "auvtrack-out").exists()
    printed = _write(tmp_path / "printed.toml", text)
    assert load_scenario(str(printed)) == load_scenario(name, sets)
    assert main(["scenarios", "--show", name, *argv]) == 0
    shown = capsys.readouterr().out
    assert shown.splitlines()[1:] == text.splitlines()[1:]  # the same but the command line


def test_print_scenario_applies_seed(capsys, tmp_path):
    assert main(["run", "paper", "--print-scenario", "--seed", "42"]) == 0
    printed = _write(tmp_path / "p.toml", capsys.readouterr().out)
    assert load_scenario(str(printed)).seed == 42
    assert main(["run", "paper", "--print-scenario", "--set", "current.speed_m_s=-1"]) == 2
    assert "current.speed_m_s" in capsys.readouterr().err


def _write_fixture() -> None:  # pragma: no cover - run by hand, see the module docstring
    out = {n: _portable(load_scenario(n)) for n in shipped_scenarios()}
    FIXTURE.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
    print(f"wrote {FIXTURE}")


if __name__ == "__main__" and sys.argv[1:] == ["--write"]:  # pragma: no cover
    _write_fixture()
