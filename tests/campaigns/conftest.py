"""Tiny campaigns (DI + PD and PID only: no LSSVM training, < 1 s per run)."""

import pytest

TINY = """
name = "tiny"
scenario = "paper"
controllers = ["di-pd", "pid"]
runs = {runs}
seed = 11
[parameters]
"current.speed_m_s" = {{dist = "uniform", low = 0.0, high = 0.3}}
current.direction_from_deg = {{dist = "uniform", low = 0.0, high = 360.0}}
"waves.significant_height_m" = {{dist = "choice", values = [0.1, 0.3]}}
[scenario_overrides]
trajectory.radius_m = 3.0
trajectory.cruise_speed_m_s = 1.0
"controller.name" = "di-pd"
"""


@pytest.fixture
def tiny_campaign(tmp_path):
    def make(runs=3, extra=""):
        path = tmp_path / f"tiny-{runs}.toml"
        path.write_text(TINY.format(runs=runs) + extra)
        return path
    return make
