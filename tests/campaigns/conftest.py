"""Tiny campaigns (DI + PD and PID only: no LSSVM training, < 1 s per run)."""

import pytest
from tiny_campaign import TINY  # noqa: E402


@pytest.fixture
def tiny_campaign(tmp_path):
    def make(runs=3, extra=""):
        path = tmp_path / f"tiny-{runs}.toml"
        path.write_text(TINY.format(runs=runs) + extra)
        return path
    return make
