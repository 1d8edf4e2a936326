"""``auvtrack maneuver`` and ``auvtrack envelope`` from the command line."""

import json

import pytest

from auvtrack.cli import main


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_turning_circle_json_and_figures(capsys, tmp_path):
    rc, out, err = run(capsys, "maneuver", "turning-circle", "--rudder-deg", "13.6", "--speed",
                       "1.4", "--out", str(tmp_path), "--json")
    assert rc == 0
    d = json.loads(out)  # stdout holds exactly one JSON object
    for key in ("steady_radius_m", "steady_yaw_rate_deg_s", "steady_speed_m_s", "advance_m",
                "tactical_diameter_m", "transfer_m", "turn_direction", "files"):
        assert key in d
    assert d["steady_radius_m"] == pytest.approx(6.04, abs=0.01)
    assert d["vehicle"] == "remus100-stock"
    for name in ("trajectory.png", "heading.png", "rudder.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert json.loads((tmp_path / "metrics.json").read_text())["advance_m"] == d["advance_m"]
    assert (tmp_path / "timeseries.npz").stat().st_size > 0


def test_zigzag_json(capsys, tmp_path):
    rc, out, _ = run(capsys, "maneuver", "zigzag", "--rudder-deg", "10", "--heading-deg", "10",
                     "--speed", "1.4", "--out", str(tmp_path), "--json", "--no-figures")
    assert rc == 0
    d = json.loads(out)
    for key in ("first_overshoot_deg", "second_overshoot_deg", "initial_turning_time_s",
                "reversal_times_s"):
        assert key in d
    assert d["first_overshoot_deg"] > 0


def test_maneuver_with_declared_fins_and_human_summary(capsys, tmp_path):
    rc, out, _ = run(capsys, "maneuver", "turning-circle", "--rudder-deg", "-25", "--speed",
                     "1.4", "--fin-lift-scale", "2", "--rudder-limit-deg", "25", "--out",
                     str(tmp_path), "--no-figures")
    assert rc == 0
    assert "tactical diameter" in out and "steady radius" in out and "starboard" in out


def test_envelope_json(capsys):
    rc, out, _ = run(capsys, "envelope", "--radius", "4.8", "--speed", "1.4", "--json")
    assert rc == 0
    d = json.loads(out)
    for key in ("required_rudder_deg", "required_thrust_n", "required_shaft_speed_rpm",
                "rudder_limit_deg", "feasible", "reasons", "min_feasible_radius_m"):
        assert key in d
    assert d["feasible"] is False and d["required_rudder_deg"] == pytest.approx(-25.2, abs=0.1)
    rc, out, _ = run(capsys, "envelope", "--radius", "4.8", "--speed", "1.4", "--vehicle",
                     "remus100-paper-fins", "--json")
    assert json.loads(out)["feasible"] is True
    rc, out, _ = run(capsys, "envelope", "--radius", "4.8", "--speed", "1.4")
    assert rc == 0 and "feasible: no" in out and "rudder" in out


@pytest.mark.parametrize(("argv", "flag"), [
    (["maneuver", "turning-circle", "--rudder-deg", "20", "--speed", "1.4"], "--rudder-deg"),
    (["maneuver", "turning-circle", "--rudder-deg", "0", "--speed", "1.4"], "--rudder-deg"),
    (["maneuver", "turning-circle", "--rudder-deg", "10", "--speed", "0"], "--speed"),
    (["maneuver", "turning-circle", "--rudder-deg", "10", "--speed", "-1"], "--speed"),
    (["maneuver", "turning-circle", "--rudder-deg", "10", "--speed", "nan"], "--speed"),
    (["maneuver", "turning-circle", "--rudder-deg", "10", "--speed", "9"], "--speed"),
    (["maneuver", "turning-circle", "--rudder-deg", "10", "--speed", "1", "--vehicle", "alvin"],
     "--vehicle"),
    (["maneuver", "turning-circle", "--rudder-deg", "10", "--speed", "1", "--fin-lift-scale",
      "-2"], "--fin-lift-scale"),
    (["maneuver", "zigzag", "--rudder-deg", "10", "--heading-deg", "0", "--speed", "1.4"],
     "--heading-deg"),
    (["maneuver", "zigzag", "--rudder-deg", "10", "--speed", "1.4"], "--heading-deg"),
    (["maneuver", "turning-circle", "--rudder-deg", "ten", "--speed", "1.4"], "--rudder-deg"),
    (["envelope", "--radius", "0", "--speed", "1.4"], "--radius"),
    (["envelope", "--radius", "5", "--speed", "-1"], "--speed"),
    (["envelope", "--radius", "5", "--speed", "1", "--vehicle", "alvin"], "--vehicle"),
    (["envelope", "--radius", "5", "--speed", "1", "--rudder-limit-deg", "70"],
     "--rudder-limit-deg"),
])
def test_bad_values_give_one_error_line_and_exit_2(capsys, argv, flag):
    # argparse's own errors (missing flag, not a number) exit via SystemExit(2); value errors
    # are turned into status 2 by auvtrack.cli.main. Either way: one line on stderr.
    try:
        rc = main(argv)
    except SystemExit as exc:
        rc = exc.code
    out, err = capsys.readouterr()
    assert rc == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and flag in lines[0]
