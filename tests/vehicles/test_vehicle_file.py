"""Vehicle files (issue 13): the shipped REMUS 100 file, validation, overrides, steady turns of a
modified vehicle against an independent solve, and Prestero's sea trial."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import fsolve

from auvtrack.scenarios.config import ScenarioError, load_scenario
from auvtrack.simulation.loop import OpenLoop, simulate
from auvtrack.simulation.plant import Plant
from auvtrack.vehicles import MyringHull, TableHull, VehicleFileError, load_vehicle, shipped_vehicles
from auvtrack.vehicles.remus100 import Remus100Params, hull_strips

SHIPPED = resources.files("auvtrack.vehicles").joinpath("remus100.toml")

# Prestero (2001), as restated in shared/reference/remus100.md (typed here, not read from code)
PRESTERO = {
    ("rigid_body", "weight_n"): 299.0, ("rigid_body", "buoyancy_n"): 306.0,
    ("rigid_body", "izz_kg_m2"): 3.45, ("rigid_body", "length_m"): 1.33,
    ("rigid_body", "diameter_m"): 0.191,
    ("hydrodynamics", "X_uu"): -1.62, ("hydrodynamics", "X_udot"): -0.93,
    ("hydrodynamics", "X_vr"): 35.5, ("hydrodynamics", "X_rr"): -1.93,
    ("hydrodynamics", "Y_vv"): -1.31e3, ("hydrodynamics", "Y_rr"): 0.632,
    ("hydrodynamics", "Y_uv"): -28.6, ("hydrodynamics", "Y_ur"): 5.22,
    ("hydrodynamics", "Y_vdot"): -35.5, ("hydrodynamics", "Y_rdot"): 1.93,
    ("hydrodynamics", "Y_uudr"): 9.64, ("hydrodynamics", "N_vv"): -3.18,
    ("hydrodynamics", "N_rr"): -94.0, ("hydrodynamics", "N_uv"): -24.0,
    ("hydrodynamics", "N_ur"): -2.00, ("hydrodynamics", "N_vdot"): 1.93,
    ("hydrodynamics", "N_rdot"): -4.88, ("hydrodynamics", "N_uudr"): -6.15,
    ("actuators", "rudder_limit_deg"): 13.6, ("propulsion", "top_speed_m_s"): 2.6,
}


def _shipped_table() -> dict:
    return tomllib.loads(SHIPPED.read_text())


def _write(path: Path, table: dict) -> Path:
    """A vehicle file from a table (TOML written by hand: tomllib has no writer)."""
    def val(v):
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        return repr(v)

    lines = [f"{k} = {val(v)}" for k, v in table.items() if not isinstance(v, dict)]
    for k, v in table.items():
        if isinstance(v, dict):
            lines.append(f"[{k}]")
            lines += [f"{kk} = {val(vv)}" for kk, vv in v.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_shipped_file_holds_prestero_values_and_is_the_default():
    table = _shipped_table()
    for (sec, key), value in PRESTERO.items():
        assert table[sec][key] == value, (sec, key)
    # k_T from X_prop = 3.86 N at 1500 rpm (Prestero Table C.9)
    assert table["propulsion"]["thrust_coefficient"] == pytest.approx(
        3.86 / (1500 * 2 * math.pi / 60) ** 2, rel=1e-12)
    text = SHIPPED.read_text()
    for assumed in ("rudder_rate_limit_deg_s", "rudder_time_constant_s", "shaft_time_constant_s"):
        line = next(ln for ln in text.splitlines() if ln.startswith(assumed))
        assert "ASSUMED" in line, assumed
    assert "Prestero" in table["provenance"]["source"]
    assert "remus100" in shipped_vehicles()
    p = load_vehicle("remus100")
    d = Remus100Params()
    assert {k: v for k, v in p.to_dict().items() if k != "name"} == \
        {k: v for k, v in d.to_dict().items() if k != "name"}


def test_the_file_holds_every_parameter_of_the_plant():
    from dataclasses import fields

    from auvtrack.vehicles.remus100 import FILE_KEYS

    in_file = {f for f, _ in FILE_KEYS.values()} | {"name", "hull", "provenance"}
    assert in_file == {f.name for f in fields(Remus100Params)}


def test_vehicle_file_run_is_bit_identical_to_the_built_in_vehicle(tmp_path):
    from auvtrack.analysis.report import write_run
    from auvtrack.analysis.runs import run_scenario

    (tmp_path / "auv").mkdir()
    (tmp_path / "auv" / "mine.toml").write_text(SHIPPED.read_text())
    sc_file = tmp_path / "sc.toml"  # the paper scenario; its vehicle file relative to it
    paper = resources.files("auvtrack.scenarios").joinpath("paper.toml").read_text()
    sc_file.write_text(paper.replace("[vehicle]\n", '[vehicle]\nfile = "auv/mine.toml"\n', 1))
    built_in = load_scenario("paper", ['controller.name="di-pd"'])
    from_file = load_scenario(str(sc_file), ['controller.name="di-pd"'])
    assert from_file.vehicle.file == str((tmp_path / "auv" / "mine.toml").resolve())
    assert from_file.vehicle.rudder_rate_limit_deg_s == 40.0  # filled in from the file
    a = run_scenario(built_in, 3, ("di-pd",))
    b = run_scenario(from_file, 3, ("di-pd",))
    assert built_in.vehicle.file is None and built_in.model_dump(exclude={"vehicle"}) == \
        from_file.model_dump(exclude={"vehicle"})
    ra, rb = a.results["di-pd"], b.results["di-pd"]
    assert ra.labels == rb.labels
    assert np.array_equal(ra.data, rb.data, equal_nan=True)
    write_run(b, tmp_path / "out", figures=False)
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert m["vehicle"]["name"] == "remus100"
    assert "Prestero" in m["vehicle"]["provenance"]["source"]
    assert m["vehicle"]["file"].endswith("mine.toml")


def _modified(tmp_path) -> Path:
    t = _shipped_table()
    t["name"] = "modified"
    t["provenance"] = {"source": "test: REMUS 100 with changed coefficients"}
    h = t["hydrodynamics"]
    h.update(N_uv=-12.0, N_rr=-60.0, Y_uudr=14.0, N_uudr=-9.0, X_uu=-2.4, Y_vv=-900.0)
    t["rigid_body"]["izz_kg_m2"] = 4.2
    t["propulsion"]["thrust_coefficient"] = 2.0e-4
    return _write(tmp_path / "modified.toml", t)


def _steady_turn_fsolve(t: dict, shaft: float, delta: float) -> np.ndarray:
    """Steady (u, v, r) from the horizontal-plane equations of Prestero (2001, ch. 3), written
    here from the file's coefficients: every acceleration zero, thrust k_T n|n|."""
    h, rb = t["hydrodynamics"], t["rigid_body"]
    m = rb["weight_n"] / 9.81
    thrust = t["propulsion"]["thrust_coefficient"] * shaft * abs(shaft)

    def eqs(z):
        u, v, r = z
        return [m * v * r + h["X_uu"] * u * abs(u) + h["X_vr"] * v * r + h["X_rr"] * r * r + thrust,
                -m * u * r + h["Y_vv"] * v * abs(v) + h["Y_rr"] * r * abs(r) + h["Y_uv"] * u * v
                + h["Y_ur"] * u * r + h["Y_uudr"] * u * u * delta,
                h["N_vv"] * v * abs(v) + h["N_rr"] * r * abs(r) + h["N_uv"] * u * v
                + h["N_ur"] * u * r + h["N_uudr"] * u * u * delta]

    z, _, ok, msg = fsolve(eqs, [1.0, 0.0, -0.1 * np.sign(delta)], full_output=True, xtol=1e-12)
    assert ok == 1, msg
    return z


@pytest.mark.parametrize("rudder_deg,shaft", [(6.0, 120.0), (-10.0, 150.0), (12.0, 90.0)])
def test_modified_vehicle_steady_turns_match_an_independent_fsolve(tmp_path, rudder_deg, shaft):
    path = _modified(tmp_path)
    p = load_vehicle(str(path))
    assert p.name == "modified" and p.n_uv == -12.0 and p.thrust_coefficient == 2.0e-4
    delta = math.radians(rudder_deg)
    x0 = np.zeros(8)
    x0[3], x0[6], x0[7] = 1.0, shaft, delta
    res = simulate(Plant(p), OpenLoop(lambda t: (shaft, delta)), x0, 90.0, 0.05, 2)
    assert res.status == "ok"
    u, v, r = res["u"][-1], res["v"][-1], res["r"][-1]
    assert abs(res["r"][-1] - res["r"][-200]) < 1e-4 * abs(r)  # settled
    u_s, v_s, r_s = _steady_turn_fsolve(tomllib.loads(path.read_text()), shaft, delta)
    # the issue asks for 3 %; a settled run agrees far closer (1e-7 measured)
    assert u == pytest.approx(u_s, rel=1e-3)
    assert r == pytest.approx(r_s, rel=1e-3)
    assert v == pytest.approx(v_s, rel=1e-3)
    # and the change matters: the stock vehicle turns differently
    stock = simulate(Plant(Remus100Params()), OpenLoop(lambda t: (shaft, delta)), x0, 90.0)
    assert abs(stock["r"][-1] - r) > 0.05 * abs(r)


def test_prestero_sea_trial_4_deg_rudder_at_1500_rpm():
    """Prestero (2001) ch. 8: a 4 deg rudder step at 1500 rpm (trim speed about 1.5 m/s) gave
    about 10 deg/s of yaw rate (read off a graph: +-20 %)."""
    p = load_vehicle("remus100")
    shaft = 1500 * 2 * math.pi / 60
    x0 = np.zeros(8)
    x0[3], x0[6] = 1.54, shaft
    res = simulate(Plant(p), OpenLoop(lambda t: (shaft, math.radians(4.0))), x0, 40.0)
    r = abs(math.degrees(res["r"][-1]))
    assert 1.3 < res["u"][-1] < 1.6
    assert 8.0 <= r <= 12.0, r


@pytest.mark.parametrize("edit,match", [
    (lambda t: t["hydrodynamics"].pop("N_uv"), r"missing key 'hydrodynamics.N_uv'"),
    (lambda t: t["hydrodynamics"].update(N_uvw=1.0), r"unknown key 'hydrodynamics.N_uvw'"),
    (lambda t: t["rigid_body"].update(izz_kg_m2="big"), r"rigid_body.izz_kg_m2='big'"),
    (lambda t: t["rigid_body"].update(izz_kg_m2=-1.0), r"rigid_body.izz_kg_m2 must be > 0"),
    (lambda t: t["hydrodynamics"].update(X_uu=0.5), r"hydrodynamics.X_uu \(surge drag\) must be < 0"),
    (lambda t: t["actuators"].update(rudder_limit_deg=70.0), r"actuators.rudder_limit_deg must be < 60"),
    (lambda t: t.pop("provenance"), r"missing table \[provenance\]"),
    (lambda t: t["provenance"].update(source=""), r"provenance.source"),
    (lambda t: t["hull"].update(profile="cigar"), r"hull.profile='cigar'"),
    (lambda t: t["hull"].update(tail_length_m=0.9), r"the hull profile is 1.692 m long"),
    (lambda t: t.update(water_density_kg_m3=float("nan")), r"water_density_kg_m3=nan"),
])
def test_bad_vehicle_files_give_one_line_errors(tmp_path, edit, match):
    t = _shipped_table()
    edit(t)
    path = _write(tmp_path / "bad.toml", t)
    with pytest.raises(VehicleFileError, match=match) as exc:
        load_vehicle(str(path))
    assert "\n" not in str(exc.value) and "bad.toml" in str(exc.value)


def test_scenario_overrides_and_errors(tmp_path):
    path = _modified(tmp_path)
    sc = load_scenario("remus100-stock", [f'vehicle.file="{path}"', "vehicle.top_speed_m_s=2.0"])
    from auvtrack.simulation.scenario import vehicle_of

    p = vehicle_of(sc)
    assert p.name == "modified" and p.top_speed_m_s == 2.0 and p.rudder_limit_deg == 13.6
    assert sc.vehicle.rudder_limit_deg == 13.6  # the file's value, filled in
    with pytest.raises(ScenarioError, match="give vehicle.name or vehicle.file, not both"):
        load_scenario("paper", [f'vehicle.file="{path}"', "vehicle.name='remus100'"])
    with pytest.raises(ScenarioError, match="neither a shipped vehicle"):
        load_scenario("remus100-stock", ['vehicle.file="nope.toml"'])
    with pytest.raises(ScenarioError, match="vehicle.name='remus200'"):
        load_scenario("remus100-stock", ["vehicle.name='remus200'"])


def test_cli_maneuver_and_envelope_take_a_vehicle_file(tmp_path):
    path = _modified(tmp_path)
    env = subprocess.run([sys.executable, "-m", "auvtrack", "envelope", "--radius", "8",
                          "--speed", "1.4", "--vehicle", str(path), "--json"],
                         capture_output=True, text=True, timeout=120)
    assert env.returncode == 0, env.stderr
    d = json.loads(env.stdout)
    assert d["vehicle"] == "modified" and "changed coefficients" in d["vehicle_provenance"]["source"]
    bad = _write(tmp_path / "bad.toml", {**_shipped_table(), "name": ""})
    err = subprocess.run([sys.executable, "-m", "auvtrack", "maneuver", "turning-circle",
                          "--rudder-deg", "10", "--speed", "1.4", "--vehicle", str(bad)],
                         capture_output=True, text=True, timeout=120)
    assert err.returncode == 2
    assert err.stderr.startswith("error: vehicle file") and err.stderr.count("\n") == 1


def test_table_hull_reproduces_the_myring_strips():
    p = Remus100Params()
    assert isinstance(p.hull, MyringHull)
    x = np.linspace(0.0, p.length_m, 400)
    table = TableHull(tuple(float(v) for v in x), tuple(float(v) for v in p.hull.radius(x)))
    from dataclasses import replace

    a, b = hull_strips(p), hull_strips(replace(p, hull=table))
    np.testing.assert_allclose(b.volume, a.volume, rtol=5e-3)
    np.testing.assert_allclose(b.x, a.x, atol=1e-3)
    # the strips' volume is the Myring body's: cylinder + nose + tail, an independent sum
    assert a.volume.sum() == pytest.approx(math.pi * 0.0955**2 * 0.654 + np.trapezoid(
        math.pi * p.hull.radius(x[x < 0.1745]) ** 2, x[x < 0.1745]) + np.trapezoid(
        math.pi * p.hull.radius(x[x > 0.8285]) ** 2, x[x > 0.8285]), rel=1e-2)
