"""A NaN in a measurement or command, or a divergence, ends `auvtrack run` cleanly: a message
naming the signal and the time, every earlier sample saved, exit status 1, no traceback."""

import json
import math

import numpy as np
import pytest

import auvtrack.simulation.scenario as scenario_mod
from auvtrack.cli import main

CHEAP = ["--set", "controller.name=\"di-pd\"", "--set", "trajectory.cruise_speed_m_s=0.8",
         "--set", "waves.spectrum=\"none\""]


class NaNAt:
    """Hooks that turn one measured or commanded signal into NaN from ``t_nan`` on."""

    def __init__(self, where, index, t_nan):
        self.where, self.index, self.t_nan = where, index, t_nan

    def measurement(self, t, y):
        if self.where == "measurement" and t >= self.t_nan:
            y = np.array(y)
            y[self.index] = math.nan
        return y

    def command(self, t, cmd, x):
        if self.where == "command" and t >= self.t_nan:
            cmd = np.array(cmd)
            cmd[self.index] = math.inf
        return cmd


def _lines(text):
    return [ln for ln in text.splitlines() if ln.strip()]


@pytest.mark.parametrize("where,index,label,figures", [
    ("measurement", 5, "measurement 'r'", False),
    ("command", 1, "command 'rudder_angle_cmd'", True),
])
def test_nonfinite_stops_names_signal_and_time_and_saves_samples(
        monkeypatch, tmp_path, capsys, where, index, label, figures):
    monkeypatch.setattr(scenario_mod, "fault_hooks", lambda sc, streams: NaNAt(where, index, 3.0))
    out = tmp_path / "run"
    argv = ["run", "paper", *CHEAP, "--quiet", "--out", str(out)]
    rc = main(argv + ([] if figures else ["--no-figures"]))
    err = _lines(capsys.readouterr().err)
    assert rc == 1
    assert len(err) == 1 and err[0].startswith("error:"), err
    assert label in err[0] and "t = 3.000 s" in err[0] and "Traceback" not in err[0]
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "nonfinite" and label in m["message"]
    rows = (out / "timeseries.csv").read_text().splitlines()
    data_rows = [r for r in rows if r and r[0].isdigit()]
    assert len(data_rows) == 61  # t = 0, 0.05, ..., 3.0: all samples up to the stop
    assert float(data_rows[-1].split(",")[0]) == pytest.approx(3.0)
    if figures:
        assert any(p.suffix in (".png", ".svg", ".pdf") for p in out.rglob("*"))


def test_divergence_ends_as_failed_not_exception(tmp_path, capsys):
    out = tmp_path / "div"
    rc = main(["run", "paper", *CHEAP, "--set", "simulation.divergence_bound_m=0.05",
               "--set", "current.speed_m_s=0.5", "--quiet", "--no-figures", "--out", str(out)])
    err = _lines(capsys.readouterr().err)
    assert rc == 1 and len(err) == 1 and err[0].startswith("error:") and "diverged" in err[0]
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "diverged" and "divergence bound" in m["message"]
    assert (out / "timeseries.csv").is_file()


def test_healthy_run_exits_0_with_no_error(tmp_path, capsys):
    rc = main(["run", "paper", *CHEAP, "--quiet", "--no-figures", "--out", str(tmp_path / "ok")])
    assert rc == 0 and "error" not in capsys.readouterr().err
