"""One small ``auvtrack run`` shared by the CLI tests (DI + PD: no LSSVM training; fast engine)."""

import os

import pytest

from auvtrack.cli import main


@pytest.fixture(scope="session")
def paper_run_dir(tmp_path_factory):
    """``auvtrack run paper`` (DI + PD, compiled engine, figures) written under umask 022."""
    out = tmp_path_factory.mktemp("run") / "paper"
    old = os.umask(0o022)
    try:
        rc = main(["run", "paper", "--set", "controller.name=di-pd",
                   "--out", str(out), "--quiet"])
    finally:
        os.umask(old)
    assert rc == 0
    return out
