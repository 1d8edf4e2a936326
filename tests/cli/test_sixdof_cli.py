"""``auvtrack trim`` and the 6-DOF manoeuvres from the command line."""

import json
import math

import pytest

from auvtrack.cli import main


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_trim_json_prestero_and_fossen(capsys):
    rc, out, _ = run(capsys, "trim", "--speed", "1.54", "--vehicle", "remus100-6dof", "--json")
    assert rc == 0
    d = json.loads(out)
    for key in ("pitch_deg", "stern_plane_deg", "shaft_speed_rpm", "heel_deg", "eigenvalues",
                "stable"):
        assert key in d
    assert d["stable"] is False
    assert all(len(e) == 2 for e in d["eigenvalues"]) and len(d["eigenvalues"]) == 8
    # the pitch pair of Prestero's set with Z_w|w| = -1310 (reference sheet: +0.18 +- 0.66j)
    assert any(abs(re - 0.18) < 0.015 and abs(abs(im) - 0.66) < 0.015 for re, im in d["eigenvalues"])
    assert d["pitch_deg"] == pytest.approx(-1.686, abs=1e-3)
    assert "Prestero" in d["vehicle_provenance"]["source"]
    rc, out, _ = run(capsys, "trim", "--shaft-rpm", "900", "--vehicle", "remus100-fossen", "--json")
    d = json.loads(out)
    assert rc == 0 and d["stable"] is True and d["speed_m_s"] == pytest.approx(1.5063, abs=1e-4)
    rc, out, _ = run(capsys, "trim", "--speed", "1.54")
    assert rc == 0 and "UNSTABLE" in out and "eigenvalues" in out


@pytest.mark.parametrize("argv,match", [
    (("trim", "--speed", "1.5", "--vehicle", "remus100"), "is a 3-DOF vehicle"),
    (("trim", "--speed", "9", "--vehicle", "remus100-6dof"), "--speed 9 is above the top speed"),
    (("trim", "--vehicle", "remus100-6dof"), "give --speed or --shaft-rpm"),
    (("maneuver", "dive-step", "--stern-plane-deg", "20", "--shaft-rpm", "1500"),
     "--stern-plane-deg 20: the trim"),
    (("maneuver", "dive-step", "--stern-plane-deg", "1", "--shaft-rpm", "-5"),
     "--shaft-rpm must be a finite number > 0"),
    (("maneuver", "roll-release", "--heel-deg", "80"), "--heel-deg must be non-zero"),
    (("maneuver", "roll-release", "--heel-deg", "5", "--vehicle", "remus100-stock"),
     "is a 3-DOF vehicle"),
    (("envelope", "--radius", "5", "--speed", "1.4", "--vehicle", "remus100-6dof"),
     "is a 6-DOF vehicle"),
])
def test_bad_flags_give_one_line_errors(capsys, argv, match):
    rc, out, err = run(capsys, *argv)
    assert rc == 2 and out == ""
    assert err.startswith("error: ") and match in err and err.count("\n") == 1


def test_dive_step_and_roll_release_json(capsys, tmp_path):
    rc, out, _ = run(capsys, "maneuver", "dive-step", "--stern-plane-deg", "5", "--shaft-rpm",
                     "900", "--vehicle", "remus100-fossen", "--out", str(tmp_path / "d"),
                     "--json")
    assert rc == 0
    d = json.loads(out)
    assert d["status"] == "ok"
    assert d["steady_pitch_deg"] == pytest.approx(-7.14, abs=0.01)
    assert d["steady_depth_rate_m_s"] == pytest.approx(0.170, abs=0.001)
    assert (tmp_path / "d" / "vertical.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Prestero's set as Table C.2 prints it (Z_w|w| = -131): the step diverges
    f = tmp_path / "c2.toml"
    from importlib import resources

    text = resources.files("auvtrack.vehicles").joinpath("remus100-6dof.toml").read_text()
    f.write_text(text.replace("Z_ww = -1310.0 ", "Z_ww = -131.0 "))
    rc, out, _ = run(capsys, "maneuver", "dive-step", "--stern-plane-deg", "1", "--shaft-rpm",
                     "1500", "--vehicle", str(f), "--no-figures", "--out", str(tmp_path / "c"),
                     "--json")
    d = json.loads(out)
    assert rc == 0 and d["status"] == "diverged" and 0 < d["diverged_at_s"] < 10
    assert d["steady_pitch_deg"] is None
    rc, out, _ = run(capsys, "maneuver", "roll-release", "--heel-deg", "10", "--out",
                     str(tmp_path / "r"), "--json", "--no-figures")
    d = json.loads(out)
    assert rc == 0
    t = 2 * math.pi * math.sqrt((0.177 + 0.0704) / (0.0196 * 299.0))
    assert d["period_s"] == pytest.approx(t, rel=0.05) and 0 < d["damping_ratio"] < 0.1


def test_turning_circle_of_a_6dof_vehicle(capsys, tmp_path):
    rc, out, _ = run(capsys, "maneuver", "turning-circle", "--rudder-deg", "4", "--speed",
                     "1.54", "--vehicle", "remus100-6dof", "--out", str(tmp_path), "--json")
    assert rc == 0
    d = json.loads(out)
    for key in ("steady_radius_m", "steady_yaw_rate_deg_s", "advance_m", "tactical_diameter_m",
                "max_depth_change_m", "max_pitch_deg", "steady_heel_deg"):
        assert d[key] is not None, key
    assert d["dof"] == 6 and d["turn_direction"] == "port"
    assert -12.0 < d["steady_yaw_rate_deg_s"] < -8.0
    for name in ("trajectory.png", "heading.png", "rudder.png", "vertical.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    rc, out, _ = run(capsys, "maneuver", "zigzag", "--rudder-deg", "10", "--heading-deg", "10",
                     "--speed", "1.54", "--vehicle", "remus100-fossen", "--no-figures", "--out",
                     str(tmp_path / "z"))
    assert rc == 0 and "max depth change" in out and "first overshoot" in out
