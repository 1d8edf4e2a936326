"""The ideal compensator of the error budget (analysis/error_budget.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from auvtrack.analysis.error_budget import ideal_compensator
from auvtrack.cli import main
from auvtrack.cli.budget import _seeds
from auvtrack.scenarios.config import load_scenario
from auvtrack.simulation import scenario as S
from auvtrack.simulation.loop import simulate

CALM = ["current.speed_m_s=0", 'waves.spectrum="none"']


def _steady_position_rms(sc, ctrl):
    dur = S.duration_of(sc)
    st = S.rngs(1)
    plant = S.make_plant(sc, st["current"], st["waves"], dur)
    traj = S.trajectory_of(sc)
    r = simulate(plant, ctrl, S.initial_state(sc), dur, sc.simulation.controller_period_s,
                 sc.simulation.substeps, S.sensors_of(sc), np.random.default_rng(0), 20.0,
                 traj.position)
    t = r.time
    cruise_end = sc.simulation.settle_s + traj.duration - sc.trajectory.cruise_speed_m_s / \
        sc.trajectory.accel_m_s2
    w = (t > 12.0) & (t < cruise_end)
    return float(np.sqrt(np.mean(r["e_along"][w] ** 2 + r["e_cross"][w] ** 2))), r


def test_ideal_compensator_removes_the_steady_inversion_error_in_calm_water():
    """Declared model errors, calm water: DI + PD keeps a steady error in the turn (its PD needs
    an error to make up for the wrong model); the exact one-period-late cancellation of the
    inversion error leaves well under half of it."""
    sc = load_scenario("paper", CALM)
    di, _ = _steady_position_rms(sc, S.make_controller(sc, "di-pd"))
    ideal, res = _steady_position_rms(sc, ideal_compensator(sc))
    assert res.status == "ok"
    assert di > 0.015  # there is an error to remove
    assert ideal < 0.5 * di
    # and it is the compensation doing it: v_ad is the size of the declared error's effect
    assert np.max(np.abs(res["vad_psi"][res.time > 12])) > 0.01


@pytest.mark.parametrize("text,seeds", [("3", (1, 2, 3)), ("4-6", (4, 5, 6)), ("0,7", (0, 7))])
def test_seed_specs(text, seeds):
    assert _seeds(text) == seeds


@pytest.mark.parametrize("text", ["0", "-3", "a", "5-2", "1,,2", "1,-1"])
def test_bad_seed_specs_name_the_option(text):
    with pytest.raises(ValueError, match="--seeds"):
        _seeds(text)


def test_budget_cli_writes_rows_for_every_variant(tmp_path, capsys):
    assert main(["budget", "paper", "--seeds", "1", "--out", str(tmp_path), "--quiet",
                 "--no-figures"]) == 0
    data = json.loads((tmp_path / "budget.json").read_text())
    assert data["complete"] and data["seeds_requested"] == [1]
    got = {(r["label"].split(" (")[0], r["controller"]) for r in data["rows"]}
    assert got == {("as configured", "di-pd"), ("as configured", "di-pd-lssvm-frozen"),
                   ("as configured", "adaptive-lssvm"), ("perfect nominal model", "di-pd"),
                   ("ideal compensator", "ideal-compensator"), ("calm water", "di-pd"),
                   ("calm water", "adaptive-lssvm"), ("more authority", "di-pd"),
                   ("thrust-critical ramp rule", "di-pd"),
                   ("thrust-critical ramp rule", "adaptive-lssvm"),
                   ("more authority", "adaptive-lssvm")}
    for r in data["rows"]:
        (m,) = r["metrics"]
        assert np.isfinite(m["rms_position_error_cruise_m"]) and m["status"] == "ok"
        # the compiled loop wherever it can run; the ideal compensator is Python by design
        assert m["engine"] == ("python" if r["controller"] == "ideal-compensator" else "compiled")
    text = capsys.readouterr().out
    assert "ideal compensator" in text and (tmp_path / "budget.txt").exists()


def test_budget_cli_bad_input_is_one_line(capsys):
    assert main(["budget", "paper", "--seeds", "x"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "--seeds" in err and "\n" not in err
    assert main(["budget", "paper", "--seeds", "1", "--rudder-limit", "95"]) == 2
    assert "authority" in capsys.readouterr().err
