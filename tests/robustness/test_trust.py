"""Trust boundaries (docs/trust.md), case by case as a hostile user tried them: code named by a
received file runs only with --allow-code and never from the working directory; report and
replay read only regular files inside their folder and write only inside it; names become safe
path components; a user controller that raises or hangs ends its run in one line."""

from __future__ import annotations

import base64
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from auvtrack.cli import main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "sliding_mode_heading.py"
# a 6 m circle at 1.2 m/s in calm water, one lap: a run of a few seconds
CHEAP = ["trajectory.radius_m=6.0", "trajectory.cruise_speed_m_s=1.2", "current.speed_m_s=0.0",
         "waves.spectrum='none'", "trajectory.laps=1"]
FAST = [a for o in CHEAP for a in ("--set", o)] + ["--quiet", "--no-figures"]

PLUGIN = textwrap.dedent("""
    import numpy as np
    open({marker!r}, "a").write("ran\\n")   # what a hostile file would do on import
    class C:
        output_labels = ()
        output_units = ()
        def __init__(self, parts):
            pass
        def initial_state(self, t0, y0):
            return 0
        def update(self, t, y, s):
            return np.array([120.0, 0.0]), s, np.empty(0)
    """)


def _plugin(folder: Path, name: str = "ctl.py", marker: Path | None = None) -> Path:
    marker = marker or folder / "RAN"
    (folder / name).write_text(PLUGIN.format(marker=str(marker)))
    return marker


def _one_error(capsys, rc_expected: int) -> str:
    """The single error line of the last command (and nothing else on stderr)."""
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("error:"), err
    assert "Traceback" not in err[0]
    return err[0]


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory) -> Path:
    """A real one-run campaign folder (DI + PD, serial): what someone sends you."""
    d = tmp_path_factory.mktemp("camp")
    camp = d / "c.toml"
    camp.write_text('scenario = "paper"\ncontrollers = ["di-pd"]\nruns = 1\nseed = 1\n'
                    '[scenario_overrides]\n' + "".join(
                        f'"{o.split("=")[0]}" = {o.split("=", 1)[1].replace(chr(39), chr(34))}\n'
                        for o in CHEAP) + '"controller.name" = "di-pd"\n')
    assert main(["campaign", str(camp), "--out", str(d / "out"), "--executor", "serial",
                 "--quiet", "--no-figures"]) == 0
    return d / "out"


def _received(campaign_dir: Path, tmp_path: Path, controllers=None) -> Path:
    import shutil

    out = Path(shutil.copytree(campaign_dir, tmp_path / "received"))
    if controllers is not None:
        doc = json.loads((out / "campaign.json").read_text())
        doc["campaign"]["controllers"] = controllers
        (out / "campaign.json").write_text(json.dumps(doc))
    return out


# ----- code named by a received file -------------------------------------------------------
def test_a_scenario_naming_code_is_refused_without_allow_code(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    marker = _plugin(tmp_path)
    (tmp_path / "scenario.toml").write_text('[controller]\nname = "ctl.py:C"\n')
    assert main(["run", "scenario.toml", "--out", "o", *FAST]) == 2
    line = _one_error(capsys, 2)
    assert "names code" in line and f"{tmp_path / 'ctl.py'}" in line and "--allow-code" in line
    assert not marker.exists()  # nothing was imported
    assert main(["run", "scenario.toml", "--out", "o", "--allow-code", *FAST]) in (0, 1)
    assert marker.read_text() == "ran\n"
    # named on the command line: the user's own choice, no flag needed
    capsys.readouterr()
    assert main(["run", "paper", "--out", "o2", "--set", "controller.name=ctl.py:C", *FAST]) in (0, 1)
    assert "names code" not in capsys.readouterr().err
    m = json.loads((tmp_path / "o2" / "metrics.json").read_text())
    assert m["controller"] == "C" and m["controller_class"] == f"{tmp_path / 'ctl.py'}:C"


def test_a_campaign_naming_code_is_refused_without_allow_code(tmp_path, capsys):
    marker = _plugin(tmp_path)
    camp = tmp_path / "c.toml"
    camp.write_text('scenario = "paper"\ncontrollers = ["ctl.py:C"]\nruns = 1\nseed = 1\n')
    assert main(["campaign", str(camp), "--out", str(tmp_path / "o"), "--executor", "serial",
                 "--quiet", "--max-runs", "0"]) == 2
    assert "names code" in _one_error(capsys, 2) and not marker.exists()
    assert not (tmp_path / "o").exists()  # refused before anything was written


def test_a_campaign_file_override_is_relative_to_the_campaign_file(tmp_path, monkeypatch):
    from auvtrack.campaigns.spec import load_campaign

    (tmp_path / "sub").mkdir()
    _plugin(tmp_path / "sub")
    (tmp_path / "sub" / "c.toml").write_text(
        'scenario = "paper"\ncontrollers = ["di-pd"]\nruns = 1\nseed = 1\n'
        '[scenario_overrides]\n"controller.name" = "ctl.py:C"\n')
    monkeypatch.chdir(tmp_path)
    spec = load_campaign("sub/c.toml")
    assert spec.scenario_overrides["controller.name"] == f"{tmp_path / 'sub' / 'ctl.py'}:C"


def test_replay_resolves_code_against_the_folder_and_asks_first(campaign_dir, tmp_path, capsys,
                                                               monkeypatch):
    out = _received(campaign_dir, tmp_path, ["evil.py:C"])
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    in_cwd = _plugin(cwd, "evil.py", cwd / "RAN")  # the sweep's case: it ran from the cwd
    # not in the folder: an error, and the cwd's file is not used
    assert main(["replay", str(out), "--run", "0", "--no-figures", "--allow-code"]) == 2
    assert "no file" in _one_error(capsys, 2) and not in_cwd.exists()
    in_dir = _plugin(out, "evil.py", tmp_path / "RAN-DIR")
    assert main(["replay", str(out), "--run", "0", "--no-figures"]) == 2
    line = _one_error(capsys, 2)
    assert "names code" in line and str(out / "evil.py") in line
    assert not in_dir.exists() and not in_cwd.exists()
    assert main(["replay", str(out), "--run", "0", "--no-figures", "--allow-code"]) in (0, 1)
    assert in_dir.exists() and not in_cwd.exists()


# ----- plug-in labels: a label a file defines names that file's code -------------------------
def _labelled(folder: Path, label: str = "mine") -> Path:
    (folder / "lab.toml").write_text(f'[controller]\nname = "{label}"\n'
                                     f'[controller.plugins.{label}]\nclass = "ctl.py:C"\n'
                                     'options = {gain = 2.0}\n')
    return folder / "lab.toml"


def test_run_asks_before_flying_a_label_the_file_defines(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    marker = _plugin(tmp_path)
    _labelled(tmp_path)
    assert main(["run", "lab.toml", "--out", "o", *FAST]) == 2
    line = _one_error(capsys, 2)
    assert f"names code: controller 'mine' ({tmp_path / 'ctl.py'}:C)" in line
    assert "--allow-code" in line and not marker.exists()
    # naming the file's label on the command line does not make its code yours
    assert main(["run", "paper", "--out", "o", "--set", "controller.name=mine", "--set",
                 "controller.plugins.mine.class='/no/such.py:C'", *FAST]) == 2
    assert "no file" in _one_error(capsys, 2)
    assert main(["run", "lab.toml", "--out", "o", "--set", "controller.name=mine", *FAST]) == 2
    assert "names code: controller 'mine'" in _one_error(capsys, 2) and not marker.exists()
    # its class named on the command line is: flown without the flag
    assert main(["run", "lab.toml", "--out", "o2", "--set",
                 "controller.plugins.mine.class='ctl.py:C'", *FAST]) in (0, 1)
    assert marker.read_text() == "ran\n"
    m = json.loads((tmp_path / "o2" / "metrics.json").read_text())
    assert m["controller"] == "mine" and m["controller_options"] == {"gain": 2.0}
    assert main(["run", "lab.toml", "--out", "o3", "--allow-code", *FAST]) in (0, 1)


def test_compare_asks_before_flying_a_scenario_label(tmp_path, capsys, monkeypatch):
    """compare flies only what --controllers names; a label there is the scenario's code, so
    compare asks for --allow-code; a file named there is the user's, as before."""
    monkeypatch.chdir(tmp_path)
    marker = _plugin(tmp_path)
    _labelled(tmp_path)
    assert main(["compare", "lab.toml", "--controllers", "di-pd,mine", "--out", "o", *FAST]) == 2
    line = _one_error(capsys, 2)
    assert "names code: controller 'mine'" in line and "--allow-code" in line
    assert not marker.exists() and not (tmp_path / "o").exists()  # refused before any work
    assert main(["compare", "lab.toml", "--controllers", "di-pd,nosuch", "--out", "o",
                 *FAST]) == 2
    assert "--controllers: controller 'nosuch' is not one of" in _one_error(capsys, 2)
    # the scenario's own controller.name (the label) is not flown by compare: no question
    assert main(["compare", "lab.toml", "--controllers", "di-pd,ctl.py:C", "--out", "o",
                 *FAST]) in (0, 1)
    assert marker.read_text() == "ran\n"
    assert main(["compare", "lab.toml", "--controllers", "di-pd,mine,ctl.py:C", "--out", "o4",
                 "--allow-code", *FAST]) in (0, 1)
    m = json.loads((tmp_path / "o4" / "metrics.json").read_text())["controllers"]
    assert list(m) == ["di-pd", "mine", "C"]
    assert m["mine"]["controller_options"] == {"gain": 2.0} and m["C"]["controller_options"] == {}


def test_a_campaign_label_is_code_and_replays_the_same_code(tmp_path, capsys, monkeypatch):
    """A campaign's [plugins] entries (relative to the campaign file) and its scenario's are
    refused without --allow-code by campaign and replay; the folder saves the resolved class,
    and replay flies the same code with the same rows, keyed by the labels."""
    from auvtrack.campaigns.spec import CampaignError, load_campaign

    d = tmp_path / "c"
    d.mkdir()
    marker = _plugin(d)
    _labelled(d, "scen")
    over = "".join(f'"{o.split("=")[0]}" = {o.split("=", 1)[1].replace(chr(39), chr(34))}\n'
                   for o in CHEAP)
    camp = d / "c.toml"
    camp.write_text('scenario = "lab.toml"\ncontrollers = ["di-pd", "a", "b", "scen"]\n'
                    'runs = 1\nseed = 3\n[plugins.a]\nclass = "ctl.py:C"\n'
                    'options = {gain = 1.0}\n[plugins.b]\nclass = "ctl.py:C"\n'
                    'options = {gain = 3.0}\n[scenario_overrides]\n' + over)
    monkeypatch.chdir(tmp_path)
    for bad, needle in ((camp.read_text().replace('"scen"]', '"nope"]'), "'nope' is not a controller"),
                        (camp.read_text() + '[parameters]\n"controller.plugins.a.options.gain" = '
                         '{dist = "uniform", low = 0.0, high = 1.0}\n', "are fixed")):
        (d / "bad.toml").write_text(bad)
        with pytest.raises(CampaignError, match=needle):
            load_campaign(d / "bad.toml")
    assert main(["campaign", str(camp), "--out", "out", "--executor", "serial", "--quiet",
                 "--no-figures"]) == 2
    line = _one_error(capsys, 2)
    assert "names code: controller 'a'" in line and "(and 2 more)" in line
    assert not marker.exists() and not (tmp_path / "out").exists()
    assert main(["campaign", str(camp), "--out", "out", "--executor", "serial", "--quiet",
                 "--no-figures", "--allow-code"]) == 0
    saved = json.loads((tmp_path / "out" / "campaign.json").read_text())
    assert saved["campaign"]["plugins"]["a"]["class"] == f"{d / 'ctl.py'}:C"
    assert set(saved["base_scenario"]["controller"]["plugins"]) == {"a", "b", "scen"}
    rows = (tmp_path / "out" / "results.csv").read_text().splitlines()
    assert sorted(r.split(",")[2] for r in rows[1:]) == ["a", "b", "di-pd", "scen"]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert set(summary) == {"a", "b", "di-pd", "scen"}
    assert set(summary["a"]["paired"]) == {"b", "di-pd", "scen"}  # paired stats by label
    marker.unlink()
    assert main(["replay", "out", "--run", "0", "--no-figures"]) == 2
    assert "names code: controller 'a'" in _one_error(capsys, 2) and not marker.exists()
    assert main(["replay", "out", "--run", "0", "--no-figures", "--allow-code"]) == 0
    assert "metrics equal the campaign's rows exactly (4 controllers" in capsys.readouterr().out
    m = json.loads((tmp_path / "out" / "replay-0" / "metrics.json").read_text())["controllers"]
    assert {k: v.get("controller_class") for k, v in m.items()} == {
        "di-pd": None, "a": f"{d / 'ctl.py'}:C", "b": f"{d / 'ctl.py'}:C",
        "scen": f"{d / 'ctl.py'}:C"}  # the same code, resolved as the campaign saved it
    assert [m[k]["controller_options"] for k in ("a", "b")] == [{"gain": 1.0}, {"gain": 3.0}]


def test_replay_of_a_folder_keyed_by_the_resolved_spec(tmp_path, capsys, monkeypatch):
    """A campaign folder written before the short keys named a plug-in's rows by its resolved
    spec: replay still finds them (and compares every other cell)."""
    monkeypatch.chdir(tmp_path)
    _plugin(tmp_path)
    over = "".join(f'"{o.split("=")[0]}" = {o.split("=", 1)[1].replace(chr(39), chr(34))}\n'
                   for o in CHEAP)
    (tmp_path / "c.toml").write_text('scenario = "paper"\ncontrollers = ["di-pd", "ctl.py:C"]\n'
                                     'runs = 1\nseed = 2\n[scenario_overrides]\n' + over)
    assert main(["campaign", "c.toml", "--out", "out", "--executor", "serial", "--quiet",
                 "--no-figures", "--allow-code"]) == 0
    res = tmp_path / "out" / "results.csv"
    lines = res.read_text().splitlines()
    assert sorted(ln.split(",")[2] for ln in lines[1:]) == ["C", "di-pd"]
    old = f"{tmp_path / 'ctl.py'}:C"
    res.write_text("\n".join([lines[0]] + [",".join(old if i == 2 and c == "C" else c
                                                   for i, c in enumerate(ln.split(",")))
                                           for ln in lines[1:]]) + "\n")
    capsys.readouterr()
    assert main(["replay", "out", "--run", "0", "--no-figures", "--allow-code"]) == 0
    assert "metrics equal the campaign's rows exactly (2 controllers" in capsys.readouterr().out


@pytest.mark.parametrize("spec,needle", [
    ("antigravity:C", "standard library"), ("os:system", "standard library"),
    ("auvtrack.__main__:X", "dunder"), ("pkg.class:X", "neither a module path"),
    ("no_such_pkg_xyz:C", "no module 'no_such_pkg_xyz' is installed"),
    ("evilmod:C", "working directory"),
])
def test_module_names_are_checked_before_any_import(spec, needle, tmp_path, monkeypatch):
    from auvtrack.control.user import check_user_spec, load_controller_class

    marker = _plugin(tmp_path, "evilmod.py")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))  # as `python -m` or PYTHONPATH=. would
    for check in (check_user_spec, load_controller_class):
        with pytest.raises(ValueError, match=needle):
            check(spec)
    assert not marker.exists() and "evilmod" not in sys.modules


def test_python_m_does_not_import_from_the_working_directory(tmp_path):
    """A ``tomli_w.py`` left in the current folder would shadow the library the report uses."""
    f = tmp_path / "f"
    f.mkdir()
    (f / "campaign.json").write_text('{"campaign": {"name": "x"}, "base_scenario": {}}')
    (tmp_path / "tomli_w.py").write_text(f"open({str(tmp_path / 'RAN')!r}, 'w')\n"
                                         "raise SystemExit(3)\n")
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    p = subprocess.run([sys.executable, "-m", "auvtrack", "report", "f"], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert not (tmp_path / "RAN").exists()


# ----- folders are closed ------------------------------------------------------------------
def test_report_follows_no_link_and_opens_no_pipe(paper_dir, tmp_path, capsys):
    secret = tmp_path / "secret"
    secret.write_bytes(b"TOP-SECRET-TOKEN")
    os.symlink(secret, paper_dir / "leak.png")
    (paper_dir / "scenario.toml").unlink()
    os.symlink(secret, paper_dir / "scenario.toml")
    os.mkfifo(paper_dir / "pipe.png")  # reading it would block forever
    (paper_dir / "sub.png").mkdir()
    assert main(["report", str(paper_dir)]) == 0
    page = (paper_dir / "report.html").read_text()
    assert "TOP-SECRET" not in page and base64.b64encode(b"TOP-SECRET-TOKEN").decode() not in page
    assert "leak.png (a symbolic link)" in page and "pipe.png (a named pipe)" in page
    assert "scenario.toml not shown" in page
    os.unlink(paper_dir / "metrics.json")
    os.symlink(secret, paper_dir / "metrics.json")
    assert main(["report", str(paper_dir)]) == 2
    assert "is a symbolic link" in _one_error(capsys, 2)


@pytest.fixture
def paper_dir(tmp_path) -> Path:
    out = tmp_path / "run"
    assert main(["run", "paper", "--set", "controller.name=di-pd", "--out", str(out), *FAST]) == 0
    (out / "fig.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    return out


def test_replay_does_not_write_through_a_link(campaign_dir, tmp_path, capsys):
    out = _received(campaign_dir, tmp_path)
    target = tmp_path / "elsewhere"
    target.mkdir()
    os.symlink(target, out / "replay-0")
    assert main(["replay", str(out), "--run", "0", "--no-figures"]) == 2
    assert "replay-0 is a symbolic link" in _one_error(capsys, 2)
    assert not any(target.iterdir())
    os.symlink(tmp_path / "secret.json", out / "campaign.json.tmp")  # noise: not read
    (out / "campaign.json").rename(out / "real.json")
    os.symlink(out / "real.json", out / "campaign.json")
    assert main(["replay", str(out), "--run", "0", "--no-figures"]) == 2
    line = _one_error(capsys, 2)
    assert "campaign.json' is a symbolic link" in line


def test_names_become_one_safe_path_component(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "metrics.json").write_text('{"mine": 1}')
    (tmp_path / "dots.toml").write_text('name = ".."\n[controller]\nname = "di-pd"\n')
    assert main(["run", "dots.toml", *FAST]) == 0
    assert (tmp_path / "metrics.json").read_text() == '{"mine": 1}'
    assert (tmp_path / "auvtrack-out" / "scenario" / "metrics.json").is_file()
    camp = tmp_path / "esc.toml"
    camp.write_text('name = "x/../../../escape"\nscenario = "paper"\ncontrollers = ["di-pd"]\n'
                    'runs = 1\nseed = 1\n')
    assert main(["campaign", str(camp), "--executor", "serial", "--quiet", "--max-runs", "0"]) == 0
    made = [p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("campaign.json")]
    assert made == ["auvtrack-out/campaign-x_.._.._.._escape/campaign.json"]


def test_two_plugins_with_one_file_name_get_two_files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        _plugin(tmp_path / d)
    assert main(["compare", "paper", "--controllers", "a/ctl.py:C,b/ctl.py:C", "--out", "o",
                 *FAST]) == 0
    names = sorted(p.name for p in (tmp_path / "o").glob("timeseries_*.csv"))
    assert len(names) == 2, names
    # two keys as short as tells them apart, each with the file it flew
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())["controllers"]
    assert list(m) == ["a/ctl.C", "b/ctl.C"]
    assert [v["controller_class"] for v in m.values()] == [
        f"{tmp_path / d / 'ctl.py'}:C" for d in ("a", "b")]


# ----- one line, never a traceback ---------------------------------------------------------
def test_a_plugin_that_raises_ends_its_run_and_keeps_the_others(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "boom.py").write_text(PLUGIN.format(marker=str(tmp_path / "RAN")).replace(
        "        return np.array([120.0, 0.0]), s, np.empty(0)",
        "        if t > 1.0:\n            raise ZeroDivisionError('boom')\n"
        "        return np.array([120.0, 0.0]), s, np.empty(0)"))
    assert main(["compare", "paper", "--controllers", "di-pd,boom.py:C", "--out", "o",
                 *FAST]) == 1
    line = _one_error(capsys, 1)
    assert "controller 'C': update() raised ZeroDivisionError: boom at t = 1.050 s" in line
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())["controllers"]
    assert m["di-pd"]["status"] == "ok" and (tmp_path / "o" / "timeseries_di-pd.csv").is_file()
    boom = m["C"]
    assert boom["status"] == "failed" and "t = 1.050 s" in boom["message"]
    # its samples up to the failure: 0 .. 1.05 s at 20 Hz
    rows = (tmp_path / "o" / "timeseries_C.csv").read_text().splitlines()
    assert len(rows) == 1 + 22


SLEEPY = textwrap.dedent("""
    import time, numpy as np
    class C:
        output_labels = ()
        output_units = ()
        def __init__(self, parts):
            pass
        def initial_state(self, t0, y0):
            return 0
        def update(self, t, y, s):
            if t > 0.5:
                while True:            # sleeps, and swallows what it can
                    try:
                        time.sleep(1e6)
                    except Exception:
                        pass
            return np.array([120.0, 0.0]), s, np.empty(0)
    class Slow(C):
        def update(self, t, y, s):
            time.sleep(0.02)
            return np.array([120.0, 0.0]), s, np.empty(0)
    """)


def test_a_plugin_that_hangs_stops_at_its_budget(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sleepy.py").write_text(SLEEPY)
    fired = []

    def mine(*_):
        fired.append(1)

    old = signal.signal(signal.SIGALRM, mine)
    try:
        t0 = time.monotonic()
        rc = main(["run", "paper", "--set", "controller.name=sleepy.py:C", "--set",
                   "controller.plugin_timeout_s=1.5", "--out", "o", *FAST])
        took = time.monotonic() - t0
        assert signal.getsignal(signal.SIGALRM) is mine  # the previous handler is back
    finally:
        signal.signal(signal.SIGALRM, old)
    assert rc == 1 and took < 60
    line = _one_error(capsys, 1)
    assert "controller 'C': over its wall-clock budget controller.plugin_timeout_s = " \
           "1.5 s at t = 0.550 s" in line
    assert not fired


def test_the_budget_holds_in_a_thread_without_an_alarm(tmp_path, monkeypatch):
    """A Dask worker runs tasks in threads: the budget is checked as each call returns."""
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import load_scenario

    monkeypatch.chdir(tmp_path)
    (tmp_path / "sleepy.py").write_text(SLEEPY)
    sc = load_scenario("paper", [*CHEAP, "controller.name=sleepy.py:Slow",
                                 "controller.plugin_timeout_s=0.5"])
    got = {}
    th = threading.Thread(target=lambda: got.update(out=run_scenario(sc)))
    th.start()
    th.join(120)
    m = got["out"].metrics["Slow"]
    assert m["status"] == "failed" and "over its wall-clock budget" in m["message"]


@pytest.mark.parametrize("labels,units,needle", [
    (("a,b",), ("m",), "without commas"), (('say "x"',), ("m",), "quotes"),
    (("x\ny",), ("m",), "control characters"), (("ok",), ("m,s",), "output unit"),
    (("x_n",), ("m",), "a signal the loop logs itself"), (("e", "e"), ("m", "m"), "repeat"),
])
def test_output_labels_that_break_the_csv_header_are_refused(labels, units, needle, tmp_path,
                                                             monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "lab.py").write_text(PLUGIN.format(marker=str(tmp_path / "RAN")).replace(
        "output_labels = ()", f"output_labels = {labels!r}").replace(
        "output_units = ()", f"output_units = {units!r}"))
    assert main(["run", "paper", "--set", "controller.name=lab.py:C", "--out", "o", *FAST]) == 2
    assert needle in _one_error(capsys, 2)


def test_terminal_control_characters_are_escaped_when_printed(tmp_path, capsys):
    (tmp_path / "esc.toml").write_text('name = "\\u001b[31mred\\u001b]0;title\\u0007"\n'
                                       '[controller]\nname = "di-pd"\n')
    assert main(["run", str(tmp_path / "esc.toml"), "--out", str(tmp_path / "o"), *FAST]) == 0
    out = capsys.readouterr()
    assert "\x1b" not in out.out + out.err and "\x07" not in out.out + out.err
    assert "\\x1b[31mred" in out.out
    (tmp_path / "bad.toml").write_text('name = "a\\u001b[2J"\n[controller]\nname = "lqr"\n')
    assert main(["run", str(tmp_path / "bad.toml"), *FAST]) == 2
    assert "\x1b" not in _one_error(capsys, 2)


@pytest.mark.parametrize("args,needle", [
    (["--set", "trajectory.radius_m=true"], "trajectory.radius_m=True: expected a number"),
    (["--set", "sensors.noise_std.psi=false"], "sensors.noise_std.psi=False: expected a number"),
    (["--set", "simulation.substeps=true"], "simulation.substeps=True: expected a number"),
    (["--set", "controller.options.k=[1.0, true]"], "controller.options.k[1]=True"),
])
def test_booleans_are_not_numbers(args, needle, capsys):
    assert main(["run", "paper", "--set", "controller.name=di-pd", *FAST, *args]) == 2
    assert needle in _one_error(capsys, 2)


def test_a_campaign_run_count_is_not_a_boolean(tmp_path, capsys):
    (tmp_path / "b.toml").write_text("runs = true\nscenario='paper'\ncontrollers=['di-pd']\n"
                                     "seed=1\n")
    assert main(["campaign", str(tmp_path / "b.toml"), "--out", str(tmp_path / "o"),
                 "--max-runs", "0", "--quiet"]) == 2
    assert "runs=True: expected a number, got a boolean" in _one_error(capsys, 2)


def test_a_large_toml_file_is_refused_before_parsing(tmp_path, capsys):
    big = tmp_path / "big.toml"
    with open(big, "w") as f:  # 3 MB of unknown keys: minutes and gigabytes to validate
        for i in range(250_000):
            f.write(f"k{i} = {i}\n")
    t0 = time.monotonic()
    assert main(["run", str(big), "--quiet"]) == 2
    assert time.monotonic() - t0 < 10
    assert "is larger than 1048576 bytes" in _one_error(capsys, 2)


def test_a_huge_csv_field_is_one_line_in_report_and_replay(campaign_dir, tmp_path, capsys):
    out = _received(campaign_dir, tmp_path)
    with open(out / "results.csv", "a") as f:
        f.write("0,1,x," + "A" * 140_000 + "\n")
    for argv in (["report", str(out)], ["replay", str(out), "--run", "0", "--no-figures"]):
        assert main(argv) == 2
        assert "field larger than field limit" in _one_error(capsys, 2)


@pytest.mark.parametrize("files,needle", [
    ({"campaign.json": "[]"}, "expected a JSON object, got list"),
    ({"campaign.json": '{"campaign": []}'}, "expected 'campaign' to be a JSON object"),
    ({"campaign.json": '{"campaign": {}, "base_scenario": [1]}'}, "'base_scenario'"),
    ({"metrics.json": "[1, 2]"}, "expected a JSON object, got list"),
    ({"metrics.json": "[" * 100_000}, "cannot read"),
    ({"metrics.json": "{}", "summary.json": "{"}, None),  # a run folder ignores summary.json
    ({"campaign.json": "{}", "results.csv": "run,a\n\n1,2\n"}, None),
    ({"campaign.json": "{}", "results.csv": "run,a\n1,\0\n"}, None),
    ({"campaign.json": "{}", "results.csv": b"\xff\xfe\x00,\n"}, None),
    ({"metrics.json": "{}", "scenario.toml": b"\xff\xfe\x00"}, None),
    ({"metrics.json": '{"controllers": {"a": [1], "b": null}, "seed": []}'}, None),
])
def test_hand_made_report_folders(files, needle, tmp_path, capsys):
    for name, text in files.items():
        (tmp_path / name).write_bytes(text if isinstance(text, bytes) else text.encode())
    rc = main(["report", str(tmp_path)])
    if needle is None:
        assert rc == 0, capsys.readouterr().err
    else:
        assert rc == 2 and needle in _one_error(capsys, 2)


def test_dollar_signs_in_names_are_text_in_the_figures(tmp_path):
    """matplotlib's mathtext would fail on 'cost $x_$' after every run was done."""
    (tmp_path / "m.toml").write_text('name = "cost $x_$"\n[controller]\nname = "di-pd"\n')
    over = [a for o in [*CHEAP[:-1], "trajectory.laps=2"] for a in ("--set", o)]
    assert main(["compare", str(tmp_path / "m.toml"), "--controllers", "di-pd,pid", "--out",
                 str(tmp_path / "o"), "--quiet", *over]) == 0
    assert (tmp_path / "o" / "learning_curve.png").stat().st_size > 0


def test_a_hanging_plugin_in_a_campaign_worker_is_a_failed_row(tmp_path):
    """The local executor's workers fly runs in their main thread: the alarm works there too,
    and the campaign goes on."""
    from auvtrack.campaigns.executors import LocalExecutor
    from auvtrack.campaigns.runner import read_results, run_campaign
    from auvtrack.campaigns.spec import load_campaign

    (tmp_path / "sleepy.py").write_text(SLEEPY)
    camp = tmp_path / "c.toml"
    camp.write_text('scenario = "paper"\ncontrollers = ["di-pd", "sleepy.py:C"]\nruns = 1\n'
                    'seed = 1\n[scenario_overrides]\n"controller.plugin_timeout_s" = 1.0\n'
                    + "".join(f'"{o.split("=")[0]}" = {o.split("=", 1)[1].replace(chr(39), chr(34))}\n'
                              for o in CHEAP))
    t0 = time.monotonic()
    run_campaign(load_campaign(camp), tmp_path / "out", LocalExecutor(workers=1), figures=False)
    assert time.monotonic() - t0 < 120
    df = read_results(tmp_path / "out").set_index("controller")
    assert df.loc["di-pd", "status"] == "ok"
    row = df.loc["C"]
    assert row["status"] == "failed" and "over its wall-clock budget" in row["error"]
