"""Packaging and command-line hygiene (issue 14): file modes, missing extras, listings, help."""

import os
import stat
import sys
from importlib import resources
from pathlib import Path

import pytest

from auvtrack.cli import build_parser, main
from auvtrack.simulation.io import atomic_write_bytes

REPO = Path(__file__).resolve().parents[2]


def test_every_file_run_writes_is_group_and_other_readable(paper_run_dir):
    files = [p for p in paper_run_dir.rglob("*") if p.is_file()]
    assert len(files) >= 10  # metrics, time series, result, figures
    for p in files:
        mode = stat.S_IMODE(p.stat().st_mode)
        assert mode & 0o044 == 0o044, f"{p.name} has mode {oct(mode)} under umask 022"
        assert mode & 0o022 == 0, f"{p.name} has mode {oct(mode)}: writable by others"


@pytest.mark.parametrize("mask, expected", [(0o022, 0o644), (0o027, 0o640), (0o077, 0o600)])
def test_atomic_writes_take_the_umask_mode(tmp_path, mask, expected):
    old = os.umask(mask)
    try:
        path = atomic_write_bytes(tmp_path / "x.bin", b"abc")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == expected
    assert not [p for p in tmp_path.iterdir() if p.name != "x.bin"]  # no temporary left behind


def test_dask_executor_without_dask_is_one_error_line(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    rc = main(["campaign", "paper-mc", "--executor", "dask", "--local-workers", "1",
               "--out", str(tmp_path / "mc"), "--quiet"])
    out, err = capsys.readouterr()
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert 'pip install "auvtrack[dask]"' in lines[0] and "distributed" in lines[0]
    assert "Traceback" not in err and out == ""
    assert not (tmp_path / "mc" / "results.csv").exists()


def test_scenarios_lists_every_shipped_file_with_its_description(capsys):
    import tomllib

    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    roots = (resources.files("auvtrack.scenarios"),
             resources.files("auvtrack.campaigns").joinpath("examples"))
    n = 0
    for root in roots:
        for p in root.iterdir():
            if p.name.endswith(".toml"):
                n += 1
                desc = tomllib.loads(p.read_text())["description"]
                assert f"\n  {p.name[:-5]}\n" in out
                assert " ".join(desc.split()[:6]) in " ".join(out.split())
    assert n >= 4


def _help(*argv) -> str:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    p = sub.choices[argv[0]]
    return " ".join(p.format_help().split())


def test_run_and_compare_help_name_every_shipped_scenario():
    names = [p.name[:-5] for p in resources.files("auvtrack.scenarios").iterdir()
             if p.name.endswith(".toml")]
    for cmd in ("run", "compare"):
        text = _help(cmd)
        for name in names:
            assert name in text, (cmd, name)
    assert "default auvtrack-out/SCENARIO-compare" in _help("compare")
    assert "default auvtrack-out/SCENARIO)" in _help("run")


def test_compare_out_default_is_what_help_says():
    from auvtrack.cli.run import _out_dir
    from auvtrack.scenarios.config import load_scenario

    class Args:
        out = None

    assert _out_dir(Args, load_scenario("paper"), "-compare") == Path("auvtrack-out/paper-compare")


def test_every_option_has_a_description():
    def walk(prefix, p):
        for a in p._actions:
            if a.__class__.__name__ == "_SubParsersAction":
                for name, q in a.choices.items():
                    yield from walk(f"{prefix} {name}", q)
            elif a.help is None and a.dest != "help":
                yield f"{prefix} {a.option_strings or a.dest}"

    missing = list(walk("auvtrack", build_parser()))
    assert not missing, missing


def test_packaging_files_present():
    assert "MIT License" in (REPO / "LICENSE").read_text()
    cff = (REPO / "CITATION.cff").read_text()
    assert "cff-version:" in cff and "least squares support vector machine" in cff
    assert (REPO / "CHANGELOG.md").is_file()
    assert resources.files("auvtrack").joinpath("py.typed").is_file()


def test_an_out_folder_that_cannot_be_made_fails_before_the_run(tmp_path, capsys, monkeypatch):
    def never(*a, **k):
        raise AssertionError("the run started")

    monkeypatch.setattr("auvtrack.analysis.runs.run_scenario", never)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    rc = main(["run", "paper", "--out", str(blocker / "sub"), "--no-figures", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--out" in err[0] and "cannot create" in err[0]


def test_a_value_where_a_section_belongs_names_the_section(capsys):
    rc = main(["run", "paper", "--set", "current=1", "--no-figures", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "[current] section" in err[0]
    assert "CurrentConfig" not in err[0]
