"""Hostile input, generated: command lines, scenario names, vehicle files, campaign files and
results folders (campaign.json, metrics.json, results.csv, links, pipes) either succeed or end
with one clean ``error:`` line (status 2; 1 for a run that failed) -- never a traceback, never a
hang, never a byte read from outside the folder (docs/trust.md).

The default examples keep the suite fast; ``-m slow`` runs the long versions."""

from __future__ import annotations

import json
import os
import shutil
import signal
import tomllib
from contextlib import contextmanager
from importlib import resources
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from auvtrack.cli import main

CHEAP = {"controller": {"name": "di-pd"}, "current": {"speed_m_s": 0.0},
         "waves": {"spectrum": "none"},
         "trajectory": {"radius_m": 2.0, "centre_east_m": 2.0, "cruise_speed_m_s": 0.8,
                        "laps": 1}}
SECRET = b"TOP-SECRET-TOKEN-8d1f"


class Hang(BaseException):
    """The command did not finish within the guard's time."""


@contextmanager
def no_hang(seconds: float = 90.0):
    """Fail (instead of blocking the suite) if the body runs longer than ``seconds``."""
    def on_alarm(*_):
        raise Hang(f"no answer within {seconds} s")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def run_cli(argv, capsys) -> tuple[int, list[str]]:
    """``main(argv)``: its status and stderr lines, with the invariants every command keeps."""
    capsys.readouterr()
    with no_hang():
        try:
            rc = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse: --help, --version, usage errors
            rc = exc.code if isinstance(exc.code, int) else 2
    out = capsys.readouterr()
    err = [ln for ln in out.err.splitlines() if ln.strip()]
    event(f"exit {rc}")
    assert not any("Traceback" in ln for ln in err), err
    assert "\x1b" not in out.out + out.err  # terminal controls are escaped when printed
    assert rc in (0, 1, 2), (rc, err)
    if rc == 2:
        assert len(err) == 1 and err[0].startswith("error:"), err
    elif rc == 1:
        assert err and all(ln.startswith("error:") for ln in err if "error" in ln), err
    return rc, err


FUZZ = settings(max_examples=15, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                       HealthCheck.data_too_large])
LONG = settings(max_examples=300, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                       HealthCheck.data_too_large])

# ----- generated values ------------------------------------------------------------------------
hostile_text = st.one_of(
    st.text(max_size=12),
    st.sampled_from(["..", ".", "/", "../../x", "a/b", "\x1b[31mred\x1b]0;t\x07", "$x_$", "${",
                     "a,b", 'q"uote', "x\ny", "\u202eevil", "-rf", "~", "nul\x00", " ", "",
                     "é" * 50, "x" * 300, "C:\\x", "%s%n", "{0}", "<script>"]))
json_scalars = st.one_of(st.none(), st.booleans(), st.integers(-2**70, 2**70),
                         st.floats(allow_nan=True, allow_infinity=True), hostile_text)
json_values = st.recursive(json_scalars, lambda ch: st.one_of(
    st.lists(ch, max_size=4), st.dictionaries(hostile_text, ch, max_size=4)), max_leaves=12)


def mutate(doc, draw, depth: int = 0):
    """``doc`` with a few leaves or tables replaced, dropped or added (hostile values)."""
    if isinstance(doc, dict) and doc and depth < 6:
        out = dict(doc)
        for _ in range(draw(st.integers(0, 2))):
            key = draw(st.sampled_from(sorted(out)))
            what = draw(st.sampled_from(["recurse", "recurse", "replace", "drop", "add"]))
            if what == "recurse":
                out[key] = mutate(out[key], draw, depth + 1)
            elif what == "replace":
                out[key] = draw(json_values)
            elif what == "drop":
                del out[key]
            else:
                out[draw(hostile_text)] = draw(json_values)
            if not out:
                break
        return out
    if isinstance(doc, list) and doc and depth < 6 and draw(st.booleans()):
        out = list(doc)
        i = draw(st.integers(0, len(out) - 1))
        out[i] = mutate(out[i], draw, depth + 1)
        return out
    return draw(json_values) if draw(st.integers(0, 3)) == 0 else doc


def toml_text(doc) -> bytes:
    """``doc`` as TOML where TOML can say it (else JSON text: invalid TOML, also an input)."""
    def clean(o):
        if isinstance(o, dict):
            return {str(k): clean(v) for k, v in o.items() if v is not None}
        if isinstance(o, list):
            return [clean(v) for v in o if v is not None]
        return o

    try:
        return tomli_w.dumps(clean(doc)).encode("utf-8", "surrogatepass")
    except (TypeError, ValueError):
        return json.dumps(doc).encode("utf-8", "surrogatepass")


# ----- command lines ---------------------------------------------------------------------------
TOKENS = st.one_of(
    st.sampled_from(["--seed", "--run", "--out", "--set", "--controllers", "--workers",
                     "--radius", "--speed", "--vehicle", "--json", "--allow-code", "--quiet",
                     "--no-figures", "--fin-lift-scale", "--rudder-limit-deg", "--help", "-x",
                     "0", "-1", "1e309", "nan", "inf", "3", "2.5", "true", "paper", "paper-mc",
                     "remus100", "di-pd", "x.py:C", "os:system", "controller.name=os:system",
                     "runs=true", "seed=-1", "DIR", "FILE", "/dev/zero", "/etc/passwd"]),
    hostile_text)


def _command_line_checks(cmd, tokens, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "DIR").mkdir(exist_ok=True)
    (tmp_path / "FILE").write_bytes(b"runs = 1\n")
    argv = [cmd, *tokens]
    if cmd == "campaign":  # nothing that flies many runs or starts a cluster
        argv += ["--executor", "serial", "--max-runs", "0", "--quiet", "--no-figures"]
    if cmd == "replay" and "--run" not in tokens:
        argv += ["--run", "0"]
    run_cli(argv, capsys)


@FUZZ
@given(cmd=st.sampled_from(["envelope", "scenarios", "report", "replay", "campaign", "bogus"]),
       tokens=st.lists(TOKENS, max_size=6))
def test_fuzzed_command_lines(cmd, tokens, tmp_path, capsys, monkeypatch):
    _command_line_checks(cmd, tokens, tmp_path, capsys, monkeypatch)


# ----- scenario names and strings --------------------------------------------------------------
@FUZZ
@given(name=hostile_text, note=hostile_text, desc=hostile_text)
def test_fuzzed_scenario_names_stay_inside_the_output_folder(name, note, desc, tmp_path, capsys,
                                                            monkeypatch):
    work = tmp_path / "w"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    monkeypatch.chdir(work)
    doc = {**CHEAP, "name": name, "description": desc, "vehicle": {"note": note}}
    (work / "s.toml").write_bytes(toml_text(doc))
    rc, _ = run_cli(["run", "s.toml", "--quiet", "--no-figures"], capsys)
    made = [p.relative_to(work).as_posix() for p in work.rglob("*") if p.name != "s.toml"]
    assert all(p == "auvtrack-out" or p.startswith("auvtrack-out/") for p in made), made
    if rc == 0:
        outs = [p for p in (work / "auvtrack-out").iterdir()]
        assert len(outs) == 1 and (outs[0] / "metrics.json").is_file()
        assert outs[0].name.strip("._-") and "/" not in outs[0].name


# ----- vehicle files ---------------------------------------------------------------------------
VEHICLE = tomllib.loads(resources.files("auvtrack.vehicles").joinpath("remus100.toml")
                        .read_text(encoding="utf-8"))


@FUZZ
@given(data=st.data())
def test_fuzzed_vehicle_files(data, tmp_path, capsys):
    doc = mutate(VEHICLE, data.draw)
    path = tmp_path / "v.toml"
    path.write_bytes(toml_text(doc))
    run_cli(["envelope", "--radius", "5", "--speed", "1", "--vehicle", path, "--json"], capsys)
    from auvtrack.scenarios.config import load_scenario

    try:  # the loader's verdict is one line too
        load_scenario("paper", [f"vehicle.file={json.dumps(str(path))}"])
    except ValueError as exc:
        assert "\n" not in str(exc)


# ----- campaign files --------------------------------------------------------------------------
CAMPAIGN = {"name": "fz", "scenario": "paper", "controllers": ["di-pd", "pid"], "runs": 3,
            "seed": 7, "failure_bound_m": 10.0,
            "parameters": {"current.speed_m_s": {"dist": "uniform", "low": 0.0, "high": 0.2},
                           "waves.significant_height_m": {"dist": "normal", "mean": 0.1,
                                                          "std": 0.05, "low": 0.0},
                           "current.model": {"dist": "choice",
                                             "values": ["constant", "gauss-markov"]},
                           "trajectory.laps": {"dist": "list", "values": [1, 2]}},
            "scenario_overrides": {"trajectory.radius_m": 6.0, "controller.name": "di-pd"}}


def _check_campaign(doc, tmp_path, capsys):
    from auvtrack.campaigns.spec import load_campaign

    path = tmp_path / "c.toml"
    path.write_bytes(toml_text(doc))
    try:
        spec = load_campaign(str(path))
    except ValueError as exc:
        assert "\n" not in str(exc)
        spec = None
    if spec is not None and spec.runs > 1000:
        event("valid, many runs: the loader's verdict only")
        return
    out = tmp_path / "out"
    shutil.rmtree(out, ignore_errors=True)
    rc, _ = run_cli(["campaign", path, "--out", out, "--executor", "serial", "--max-runs", "0",
                     "--quiet", "--no-figures"], capsys)
    if spec is None:  # the loader refused it: so does the command (a valid file may be too)
        assert rc == 2


@FUZZ
@given(data=st.data())
def test_fuzzed_campaign_files(data, tmp_path, capsys):
    _check_campaign(mutate(CAMPAIGN, data.draw), tmp_path, capsys)


# ----- results folders: report -----------------------------------------------------------------
@pytest.fixture(scope="module")
def real_folders(tmp_path_factory):
    """A real run folder and a real 2-run campaign folder (DI + PD, cheap) to mutate."""
    d = tmp_path_factory.mktemp("real")
    sets = [a for k, v in (("controller.name", '"di-pd"'), ("trajectory.radius_m", "6.0"),
                           ("trajectory.cruise_speed_m_s", "1.2"), ("waves.spectrum", '"none"'),
                           ("current.speed_m_s", "0.0"))
            for a in ("--set", f"{k}={v}")]
    assert main(["run", "paper", "--out", str(d / "run"), "--quiet", *sets]) == 0
    camp = d / "c.toml"
    camp.write_bytes(toml_text({**CAMPAIGN, "runs": 2, "controllers": ["di-pd"],
                                "parameters": {"current.speed_m_s": CAMPAIGN["parameters"][
                                    "current.speed_m_s"]},
                                "scenario_overrides": {"trajectory.radius_m": 6.0,
                                                       "trajectory.cruise_speed_m_s": 1.2,
                                                       "waves.spectrum": "none",
                                                       "controller.name": "di-pd"}}))
    assert main(["campaign", str(camp), "--out", str(d / "camp"), "--executor", "serial",
                 "--quiet"]) == 0
    return d / "run", d / "camp"


FILE_KINDS = st.sampled_from(["keep", "keep", "mutate", "json", "bytes", "absent", "link",
                              "fifo", "folder"])


def _hostile_folder(draw, src: Path, dst: Path, secret: Path) -> None:
    shutil.rmtree(dst, ignore_errors=True)
    shutil.copytree(src, dst)
    names = sorted({p.relative_to(dst).as_posix() for p in dst.rglob("*") if p.is_file()}
                   | {"campaign.json", "metrics.json", "summary.json", "results.csv",
                      "scenario.toml", "x.png", "sub/y.png"})
    for rel in draw(st.lists(st.sampled_from(names), max_size=4, unique=True)):
        p = dst / rel
        kind = draw(FILE_KINDS)
        if kind == "keep":
            continue
        if p.is_dir():
            shutil.rmtree(p)
        else:
            p.unlink(missing_ok=True)
        p.parent.mkdir(parents=True, exist_ok=True)
        if kind == "mutate" and rel.endswith(".json") and (src / rel).is_file():
            p.write_text(json.dumps(mutate(json.loads((src / rel).read_text()), draw)))
        elif kind == "mutate" and rel.endswith(".csv") and (src / rel).is_file():
            lines = (src / rel).read_text().splitlines(keepends=True)
            i = draw(st.integers(0, len(lines)))
            lines.insert(i, draw(st.sampled_from([
                "\n", ",,,\n", '"unclosed\n', "A" * 140_000 + "\n", "\x00\n",
                "0,1,di-pd\n", ",".join(["x"] * 500) + "\n"])))
            p.write_text("".join(lines))
        elif kind in ("json", "mutate"):
            p.write_text(json.dumps(draw(json_values)))
        elif kind == "bytes":
            p.write_bytes(draw(st.binary(max_size=64)))
        elif kind == "link":
            os.symlink(secret, p)
        elif kind == "fifo":
            os.mkfifo(p)
        elif kind == "folder":
            p.mkdir()
    if draw(st.booleans()):  # a linked folder full of figures
        os.symlink(secret.parent, dst / "linked.png")


def _report_checks(draw, real_folders, tmp_path, capsys):
    secret = tmp_path / "outside" / "secret.png"
    secret.parent.mkdir(exist_ok=True)
    secret.write_bytes(SECRET)
    src = draw(st.sampled_from(real_folders))
    dst = tmp_path / "f"
    _hostile_folder(draw, src, dst, secret)
    rc, _ = run_cli(["report", dst], capsys)
    if rc == 0:
        page = (dst / "report.html").read_bytes()
        import base64

        assert SECRET not in page and base64.b64encode(SECRET) not in page
    assert secret.read_bytes() == SECRET  # nothing written through a link


@FUZZ
@given(data=st.data())
def test_fuzzed_report_folders(data, real_folders, tmp_path, capsys):
    _report_checks(data.draw, real_folders, tmp_path, capsys)


# ----- results folders: replay -----------------------------------------------------------------
def _replay_checks(draw, real_folders, tmp_path, capsys):
    from auvtrack.campaigns.replay import load_replay
    from auvtrack.campaigns.spec import plan_run, scenario_for_run
    from auvtrack.simulation.scenario import duration_of

    camp = real_folders[1]
    dst = tmp_path / "r"
    shutil.rmtree(dst, ignore_errors=True)
    shutil.copytree(camp, dst)
    doc = json.loads((camp / "campaign.json").read_text())
    (dst / "campaign.json").write_text(json.dumps(mutate(doc, draw)))
    k = draw(st.sampled_from([0, 1, -1, 5, 2**70]))
    try:  # the loader's verdict, and whether the run is cheap enough to fly here
        spec, base, label = load_replay(dst)
        sc = scenario_for_run(base, plan_run(spec, k), label)
        cheap = set(spec.controllers) <= {"di-pd", "pid"} and duration_of(sc) <= 40 and \
            sc.waves.n_components <= 100
    except ValueError as exc:
        assert "\n" not in str(exc)
        cheap = True  # refused before any run
    if not cheap:
        event("valid, too long to fly")
        return
    run_cli(["replay", dst, "--run", k, "--no-figures"], capsys)


@FUZZ
@given(data=st.data())
def test_fuzzed_replay_folders(data, real_folders, tmp_path, capsys):
    _replay_checks(data.draw, real_folders, tmp_path, capsys)


# ----- the long versions -----------------------------------------------------------------------
@pytest.mark.slow
@LONG
@given(data=st.data())
def test_fuzzed_report_and_replay_folders_long(data, real_folders, tmp_path, capsys):
    _report_checks(data.draw, real_folders, tmp_path, capsys)
    _replay_checks(data.draw, real_folders, tmp_path, capsys)


@pytest.mark.slow
@LONG
@given(data=st.data(), cmd=st.sampled_from(["envelope", "scenarios", "report", "replay",
                                            "campaign"]),
       tokens=st.lists(TOKENS, max_size=8))
def test_fuzzed_inputs_long(data, cmd, tokens, tmp_path, capsys, monkeypatch):
    _command_line_checks(cmd, tokens, tmp_path, capsys, monkeypatch)
    _check_campaign(mutate(CAMPAIGN, data.draw), tmp_path, capsys)
    doc = mutate(VEHICLE, data.draw)
    (tmp_path / "v.toml").write_bytes(toml_text(doc))
    run_cli(["envelope", "--radius", "5", "--speed", "1", "--vehicle", tmp_path / "v.toml",
             "--json"], capsys)


def test_the_generators_make_what_they_claim():
    """The strategies above do produce the hostile cases (a fuzz that never makes a link, a
    control character or a changed document would pass without testing anything)."""
    from hypothesis import find

    assert "\x1b" in find(hostile_text, lambda s: "\x1b" in s)
    assert ".." == find(hostile_text, lambda s: s == "..")
    assert find(FILE_KINDS, lambda k: k == "fifo") == "fifo"
    mutated = st.composite(lambda draw: mutate(CAMPAIGN, draw))()
    assert find(mutated, lambda d: d != CAMPAIGN) != CAMPAIGN
    assert find(mutated, lambda d: isinstance(d, dict) and "runs" not in d).get("runs") is None
