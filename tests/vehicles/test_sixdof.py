"""The six-degree-of-freedom plant against oracles written here: the horizontal-plane plant it
restricts to, energy conservation of the inviscid body, a steady-state solve of Prestero's
(2001) equations typed from the vehicle files, the closed forms of the roll period and of the
buoyant ascent, the linearisation against the nonlinear time response, Prestero's sea trial,
and the shipped files against the reference sheet."""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace
from importlib import resources

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import fsolve

from auvtrack.simulation.maneuvers import fly6, roll_release, turning_circle
from auvtrack.simulation.plant import Plant, PlantStepper
from auvtrack.vehicles import Remus100Params, VehicleFileError, load_vehicle
from auvtrack.vehicles.sixdof import (
    STATE,
    SixDofParams,
    SixDofStepper,
    dynamics,
    load_vehicle6,
    make_sixdof_scratch,
    rest_state,
    sixdof_steps,
)
from auvtrack.vehicles.trim import MOTION_STATES, trim

G = 9.81
RPM = 2 * math.pi / 60
FILES = {n: tomllib.loads(resources.files("auvtrack.vehicles").joinpath(f"{n}.toml").read_text())
         for n in ("remus100", "remus100-6dof", "remus100-fossen")}


# ----- Prestero's equations, typed here from a vehicle file's table -----------------------------
def _rot(phi, theta, psi=0.0):
    """Body to NED, z-y-x Euler angles."""
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))
    rz = np.array([[cp, -sp, 0], [sp, cp, 0], [0, 0, 1]])
    ry = np.array([[ct, 0, st], [0, 1, 0], [-st, 0, ct]])
    rx = np.array([[1, 0, 0], [0, cf, -sf], [0, sf, cf]])
    return rz @ ry @ rx


def _forces(t: dict, nu, phi, theta, n, dr, ds) -> np.ndarray:
    """The body-frame load on the vehicle of table ``t`` (all but the inertia M nu'): the
    rigid body in Newton-Euler vector form about the CB, Prestero's (2001, eq. 3.x and App. C)
    hydrodynamic sums, weight at the CG and buoyancy at the CB, the propeller."""
    rb, h, pr, act = t["rigid_body"], t["hydrodynamics"], t["propulsion"], t["actuators"]
    w_, b_ = rb["weight_n"], rb["buoyancy_n"]
    m = w_ / G
    rg = np.array([rb["cg_x_m"], 0.0, rb["cg_z_m"]])
    inertia = np.diag([rb["ixx_kg_m2"], rb["iyy_kg_m2"], rb["izz_kg_m2"]])
    u, v, w, p, q, r = nu
    lin, om = np.array([u, v, w]), np.array([p, q, r])
    f_rb = -m * (np.cross(om, lin) + np.cross(om, np.cross(om, rg)))
    m_rb = -(np.cross(om, inertia @ om) + m * np.cross(rg, np.cross(om, lin)))
    down = _rot(phi, theta).T @ np.array([0.0, 0.0, 1.0])  # NED down in the body frame
    f_hs = (w_ - b_) * down
    m_hs = np.cross(rg, w_ * down)
    fade = math.exp(-h.get("linear_damping_decay_s_m", 0.0) * math.sqrt(u * u + v * v + w * w))
    s = act["fin_lift_scale"]
    thrust = pr["thrust_coefficient"] * n * abs(n)
    if n > 0:
        thrust += pr["thrust_speed_coefficient"] * u * abs(n)
    torque = pr["propeller_torque_nm"] * n * abs(n) / (pr["propeller_torque_rpm"] * RPM) ** 2
    x = (h["X_uu"] * u * abs(u) + h["X_u"] * fade * u + h["X_wq"] * w * q + h["X_qq"] * q * q
         + h["X_vr"] * v * r + h["X_rr"] * r * r + thrust)
    y = (h["Y_vv"] * v * abs(v) + h["Y_v"] * fade * v + h["Y_rr"] * r * abs(r) + h["Y_uv"] * u * v
         + h["Y_ur"] * u * r + h["Y_wp"] * w * p + h["Y_pq"] * p * q + s * h["Y_uudr"] * u * u * dr)
    z = (h["Z_ww"] * w * abs(w) + h["Z_w"] * w + h["Z_qq"] * q * abs(q) + h["Z_uw"] * u * w
         + h["Z_uq"] * u * q + h["Z_vp"] * v * p + h["Z_rp"] * r * p + h["Z_uuds"] * u * u * ds)
    k = h["K_pp"] * p * abs(p) + h["K_p"] * p + torque
    mm = (h["M_ww"] * w * abs(w) + h["M_q"] * q + h["M_qq"] * q * abs(q) + h["M_uw"] * u * w
          + h["M_uq"] * u * q + h["M_vp"] * v * p + h["M_rp"] * r * p + h["M_uuds"] * u * u * ds)
    nn = (h["N_vv"] * v * abs(v) + h["N_r"] * r + h["N_rr"] * r * abs(r) + h["N_uv"] * u * v
          + h["N_ur"] * u * r + h["N_wp"] * w * p + h["N_pq"] * p * q + s * h["N_uudr"] * u * u * dr)
    return np.concatenate([f_rb + f_hs, m_rb + m_hs]) + np.array([x, y, z, k, mm, nn])


def _level_flight(t: dict, speed: float, guess) -> np.ndarray:
    """(u, v, w, phi, theta, n, dr, ds) of straight, level flight at ``speed``."""
    def eqs(zz):
        u, v, w, phi, theta, n, dr, ds = zz
        zdot = (_rot(phi, theta) @ np.array([u, v, w]))[2]
        return [*_forces(t, [u, v, w, 0, 0, 0], phi, theta, n, dr, ds), zdot,
                math.sqrt(u * u + v * v + w * w) - speed]

    zz, _, ok, msg = fsolve(eqs, guess, full_output=True, xtol=1e-13)
    assert ok == 1, msg
    return zz


def _steady_helix(t: dict, n, dr, ds, guess) -> np.ndarray:
    """(u, v, w, p, q, r, phi, theta) of a steady turn: every body acceleration zero and the
    heel and the pitch constant (phi' = theta' = 0) at fixed shaft speed and fins."""
    def eqs(zz):
        u, v, w, p, q, r, phi, theta = zz
        phidot = p + (q * math.sin(phi) + r * math.cos(phi)) * math.tan(theta)
        thetadot = q * math.cos(phi) - r * math.sin(phi)
        return [*_forces(t, [u, v, w, p, q, r], phi, theta, n, dr, ds), phidot, thetadot]

    zz, _, ok, msg = fsolve(eqs, guess, full_output=True, xtol=1e-13)
    assert ok == 1, msg
    return zz


# ----- the shipped files ----------------------------------------------------------------------
# Prestero Appendix C as restated in shared/reference/remus100-6dof.md (typed here)
APPENDIX_C = {
    "X_wq": -35.5, "X_qq": -1.93, "Y_wp": 35.5, "Y_pq": 1.93, "Z_qq": -0.632, "Z_uw": -28.6,
    "Z_uq": -5.22, "Z_vp": -35.5, "Z_rp": 1.93, "Z_wdot": -35.5, "Z_qdot": -1.93,
    "Z_uuds": -9.64, "K_pp": -0.130, "K_pdot": -0.0704, "M_ww": 3.18, "M_qq": -188.0,
    "M_uw": 24.0, "M_uq": -2.0, "M_vp": -1.93, "M_rp": 4.86, "M_wdot": -1.93, "M_qdot": -4.88,
    "M_uuds": -6.15, "N_wp": -1.93, "N_pq": -4.86,
}


def test_prestero_file_holds_appendix_c_and_the_horizontal_file():
    t, t3 = FILES["remus100-6dof"], FILES["remus100"]
    assert t["dof"] == 6
    for key, value in APPENDIX_C.items():
        assert t["hydrodynamics"][key] == value, key
    assert t["hydrodynamics"]["Z_ww"] == -1310.0  # the disputed choice 1 (C.2 prints -131)
    rb = t["rigid_body"]
    assert (rb["ixx_kg_m2"], rb["iyy_kg_m2"], rb["cg_x_m"], rb["cg_z_m"]) == (0.177, 3.45, 0.0,
                                                                              0.0196)
    assert t["propulsion"]["propeller_torque_nm"] == -0.543
    for sec in ("rigid_body", "hydrodynamics", "propulsion", "actuators", "hull"):
        for key, value in t3[sec].items():
            assert t[sec][key] == value, (sec, key)
    notes = t["provenance"]["notes"]
    for choice in ("(1) Z_ww", "(2) M_qq", "(3) K_pp", "(4) B = 306", "(5) Y_uv", "(6) Y_uudr",
                   "(7) X_uu"):
        assert choice in notes, choice
    assert "(1) Z_ww = -1310," in notes  # the note states the value the file uses
    # the horizontal-plane vehicle is this one restricted, the same numbers
    h = SixDofParams().horizontal()
    assert {k: v for k, v in h.to_dict().items() if k not in ("name", "provenance")} == \
        {k: v for k, v in Remus100Params().to_dict().items() if k not in ("name", "provenance")}


def test_fossen_file_follows_pythonvehiclesimulator_constants():
    """The Fossen file's numbers from PVS remus100.py @ c717e07 (its constants typed here)."""
    t = FILES["remus100-fossen"]
    rho, a, b = 1026.0, 0.8, 0.095
    m = 4 / 3 * math.pi * rho * a * b * b
    assert t["rigid_body"]["weight_n"] == pytest.approx(m * G, rel=1e-12)
    assert t["rigid_body"]["buoyancy_n"] == t["rigid_body"]["weight_n"]
    assert t["rigid_body"]["iyy_kg_m2"] == pytest.approx(m * (a * a + b * b) / 5 + m * 0.02 ** 2)
    h = t["hydrodynamics"]
    s_fin = 0.00665
    assert h["Z_uuds"] == pytest.approx(-0.5 * rho * 2 * s_fin * 0.7)
    assert h["M_uuds"] == pytest.approx(-a * 0.5 * rho * 2 * s_fin * 0.7)
    # the rudder sign mapped to Prestero's: a positive rudder turns to port (N < 0)
    assert h["Y_uudr"] > 0 and h["N_uudr"] == pytest.approx(-a * 0.5 * rho * 2 * s_fin * 0.5)
    assert h["M_uw"] == 0.0 and h["N_uv"] == 0.0  # the Munk moments zeroed, as PVS does
    assert "c717e073d7a839dcb5956cf20c595132f1fa249a" in t["provenance"]["source"]
    p = load_vehicle6("remus100-fossen")
    assert p.record.n_max == pytest.approx(1525 * RPM, rel=1e-9)  # PVS nMax


def test_every_parameter_is_in_the_file():
    from dataclasses import fields

    from auvtrack.vehicles.sixdof import FILE_KEYS

    assert {f for f, _ in FILE_KEYS.values()} | {"name", "hull", "provenance"} == \
        {f.name for f in fields(SixDofParams)}


def _write(path, table: dict):
    from test_vehicle_file import _write as write  # a vehicle file from a table

    return write(path, table)


@pytest.mark.parametrize("edit,match", [
    (lambda t: t.update(dof=4), r"dof=4: expected 3 \(horizontal plane\) or 6"),
    (lambda t: t["hydrodynamics"].pop("Z_ww"), r"missing key 'hydrodynamics.Z_ww'"),
    (lambda t: t["hydrodynamics"].update(M_q=1.0),
     r"hydrodynamics.M_q \(linear damping\) must be <= 0"),
    (lambda t: t["actuators"].update(stern_plane_limit_deg=70.0),
     r"actuators.stern_plane_limit_deg must be < 60"),
    (lambda t: t["rigid_body"].update(ixx_kg_m2=0.0), r"rigid_body.ixx_kg_m2 must be > 0"),
    (lambda t: t["propulsion"].update(propeller_torque_nm="big"),
     r"propulsion.propeller_torque_nm='big'"),
])
def test_bad_6dof_files_give_one_line_errors(tmp_path, edit, match):
    t = tomllib.loads(resources.files("auvtrack.vehicles").joinpath("remus100-6dof.toml")
                      .read_text())
    edit(t)
    path = _write(tmp_path / "bad.toml", t)
    with pytest.raises(VehicleFileError, match=match) as exc:
        load_vehicle6(str(path))
    assert "\n" not in str(exc.value) and "bad.toml" in str(exc.value)


def test_the_3dof_loaders_refuse_a_6dof_file_and_back():
    with pytest.raises(VehicleFileError, match=r"'remus100-6dof' is a six-degree-of-freedom "
                                               r"vehicle \(dof = 6\)"):
        load_vehicle("remus100-6dof")
    with pytest.raises(VehicleFileError, match=r"is a horizontal-plane \(3-DOF\) vehicle"):
        load_vehicle6("remus100")
    from auvtrack.scenarios.config import ScenarioError, load_scenario

    # a scenario flies a 6-DOF vehicle whose horizontal terms the nominal model can take
    assert load_scenario("paper", ["vehicle.name='remus100-6dof'"]).vehicle.name == \
        "remus100-6dof"
    with pytest.raises(ScenarioError, match="has x_u = -1.59"):
        load_scenario("paper", ["vehicle.name='remus100-fossen'"])


# ----- the plant ------------------------------------------------------------------------------
def test_restricted_to_the_horizontal_plane_it_is_the_3dof_plant():
    """w, p, q held (the mass matrix's free block for u, v, r) from phi = theta = 0: the 6-DOF
    plant flies the horizontal plant's run to integrator tolerance."""
    p6 = SixDofParams()
    rec = p6.record_holding("w p q")
    st3 = PlantStepper(Plant(p6.horizontal()).record)
    x3 = np.zeros(8)
    x3[3] = 1.2  # u of the horizontal plant's state
    x6 = rest_state(5.0)
    x6[STATE.u] = 1.2
    cur, tau, work = np.zeros(3), np.zeros(6), make_sixdof_scratch()
    worst = 0.0
    for k in range(2000):  # 100 s: a rudder sweep, a shaft step, the stern plane deflected
        t = 0.05 * k
        c3 = np.array([120.0 if t < 40 else 160.0, math.radians(12.0 * math.sin(0.15 * t))])
        st3.step(t, x3, c3, 0.025, 2)
        sixdof_steps(x6, np.array([c3[0], c3[1], math.radians(5.0)]), 0.025, 2, rec, cur, tau,
                     work)
        worst = max(worst, float(np.max(np.abs(x6[[STATE.x_n, STATE.y_e, STATE.psi, STATE.u,
                                                    STATE.v, STATE.r, STATE.shaft_speed,
                                                    STATE.rudder_angle]] - x3))))
    assert worst <= 1e-9
    assert abs(x3[5]) > 0.05 and abs(x3[1]) > 10  # it did manoeuvre
    for s in ("z_d", "phi", "theta", "w", "p", "q"):
        assert x6[getattr(STATE, s)] == (5.0 if s == "z_d" else 0.0), s
    # a current enters the kinematics alike
    from auvtrack.vehicles.remus100 import dynamics as dynamics3

    x3[2] = 0.7
    x6[STATE.psi] = 0.7
    d3 = dynamics3(0.0, x3, np.array([150.0, 0.1]), p6.horizontal(), current_ned=(0.3, -0.2))
    d6 = dynamics(0.0, x6, np.array([150.0, 0.1, 0.0]), rec, current_ned=(0.3, -0.2, 0.0))
    assert np.max(np.abs(d6[[0, 1, 5, 6, 7, 11, 12, 13]] - d3)) < 1e-12


@pytest.mark.parametrize("name", ["remus100-6dof", "remus100-fossen"])
def test_inviscid_body_conserves_energy(name):
    """No damping, lift or fins: 1/2 nu^T M nu plus the potential of weight (at the CG) and
    buoyancy (at the CB) is constant; a check of the rigid-body terms, the added-mass cross
    terms, the restoring forces and the kinematics together."""
    p = replace(load_vehicle6(name).inviscid(), buoyancy_n=load_vehicle6(name).weight_n + 4.0,
                cg_x=0.01)
    mm = p.mass_matrix

    def energy(x):
        nu = x[STATE.u:STATE.r + 1]
        ph, th = x[STATE.phi], x[STATE.theta]
        z_cg = x[STATE.z_d] - p.cg_x * math.sin(th) + p.cg_z * math.cos(th) * math.cos(ph)
        return 0.5 * nu @ mm @ nu - p.weight_n * z_cg + p.buoyancy_n * x[STATE.z_d]

    x = rest_state()
    x[STATE.phi], x[STATE.theta] = 0.3, 0.2
    x[STATE.u:STATE.r + 1] = [1.0, 0.2, -0.1, 0.8, 0.1, 0.3]
    e0 = energy(x)
    st = SixDofStepper(p.record)
    zero = np.zeros(3)
    drift = 0.0
    for _ in range(2000):  # 8 s
        st.step(x, zero, 0.002, 2)
        drift = max(drift, abs(energy(x) - e0))
    assert drift < 1e-8 * abs(0.5 * x[STATE.u:STATE.r + 1] @ mm @ x[STATE.u:STATE.r + 1]) + 1e-9
    assert abs(x[STATE.p]) > 0.01  # it moved


# ----- trim and linearisation -----------------------------------------------------------------
@pytest.mark.parametrize("name", ["remus100-6dof", "remus100-fossen"])
def test_trim_matches_an_independent_solve(name):
    t = FILES[name]
    tr = trim(load_vehicle6(name), 1.54)
    guess = [1.54, 0.0, 0.0, tr.heel_rad * 0.9, 0.0, tr.shaft_speed_rad_s * 0.95, 0.0, 0.0]
    u, v, w, phi, theta, n, dr, ds = _level_flight(t, 1.54, guess)
    got = (tr.surge_speed_m_s, tr.sway_speed_m_s, tr.heave_speed_m_s, tr.heel_rad,
           tr.pitch_rad, tr.rudder_rad, tr.stern_plane_rad)
    for a, b in zip(got, (u, v, w, phi, theta, dr, ds), strict=True):
        assert a == pytest.approx(b, abs=1e-6)
    assert tr.shaft_speed_rad_s == pytest.approx(n, rel=1e-8)
    assert tr.residual < 1e-10 and tr.within_limits


def test_prestero_trim_against_the_reference_sheet():
    """shared/reference/remus100-6dof.md sec. 7 and 10 (derived there from the Appendix C set,
    heel left out): theta -1.7 deg, delta_s -5.9 deg, pitch pair +0.18 +/- 0.66j with
    Z_w|w| = -1310; -2.5 deg, -8.7 deg, +0.26 +/- 0.13j with -131."""
    for zww, theta, ds, pair in ((-1310.0, -1.7, -5.9, 0.18 + 0.66j),
                                 (-131.0, -2.5, -8.7, 0.26 + 0.13j)):
        tr = trim(replace(SixDofParams(), z_ww=zww), 1.54)
        d = tr.to_dict()
        assert d["pitch_deg"] == pytest.approx(theta, abs=0.05)
        assert d["stern_plane_deg"] == pytest.approx(ds, abs=0.05)
        near = min(tr.eigenvalues, key=lambda e: abs(e - pair))
        assert abs(near.real - pair.real) < 0.015 and abs(near.imag - pair.imag) < 0.015
        assert not tr.stable
    assert SixDofParams().propeller_heel_at(1500 * RPM) == pytest.approx(
        math.asin(-0.543 / (0.0196 * 299.0)), rel=1e-12)  # -5.32 deg


@pytest.mark.parametrize("name", ["remus100-6dof", "remus100-fossen"])
def test_linearisation_predicts_the_nonlinear_response(name):
    """A small perturbation of the trim flown by the nonlinear plant against expm(A t) dx0: the
    Jacobian (and so its eigenvalues) is that of the plant."""
    p = load_vehicle6(name)
    tr = trim(p, 1.54)
    rng = np.random.default_rng(3)
    dx0 = 1e-6 * rng.standard_normal(len(MOTION_STATES))
    idx = [getattr(STATE, s) for s in MOTION_STATES]
    x = tr.state.copy()
    x[idx] += dx0
    st = SixDofStepper(p.record)
    for _ in range(400):  # 2 s
        st.step(x, tr.command, 0.005, 1)
    predicted = expm(tr.jacobian * 2.0) @ dx0
    assert np.linalg.norm((x - tr.state)[idx] - predicted) < 2e-3 * np.linalg.norm(predicted)
    assert np.all(np.isfinite(tr.eigenvalues))
    assert tr.stable == (name == "remus100-fossen")


# ----- manoeuvres against closed forms and the sea trial ---------------------------------------
@pytest.mark.parametrize("name", ["remus100-6dof", "remus100-fossen"])
def test_roll_release_period_is_the_hydrostatic_one(name):
    p = load_vehicle6(name)
    r = roll_release(p, 10.0)
    t_hydro = 2 * math.pi * math.sqrt((p.ixx - p.k_pdot) / (p.cg_z * p.weight_n))
    zeta = r["damping_ratio"]
    t_damped = t_hydro / math.sqrt(1 - zeta ** 2)
    assert r["hydrostatic_period_s"] == pytest.approx(t_hydro, rel=1e-12)
    assert min(abs(r["period_s"] / t_hydro - 1), abs(r["period_s"] / t_damped - 1)) < 0.05
    if name == "remus100-fossen":  # PVS's linear roll damping: zeta_roll = 0.3
        assert zeta == pytest.approx(0.3, rel=0.1)
    else:  # quadratic damping only: light, falling with the amplitude
        assert 0.0 < zeta < 0.1 and r["decrements"][0] > r["decrements"][-1]


@pytest.mark.parametrize("zww", [-1310.0, -131.0])
def test_buoyant_ascent_at_zero_thrust(zww):
    """At rest with B > W: the terminal heave rate sqrt((B - W)/(-Z_w|w|))."""
    p = replace(SixDofParams(), z_ww=zww)
    res = fly6(p, rest_state(50.0), 40.0, lambda k, t, x: np.zeros(3))
    w_t = -math.sqrt((p.buoyancy_n - p.weight_n) / -p.z_ww)
    assert res["w"][-1] == pytest.approx(w_t, rel=0.10)
    assert abs(res["w"][-1] - res["w"][-41]) < 1e-2 * abs(w_t)  # terminal
    # Fossen's REMUS, made 1 N buoyant: linear heave damping, w = (W - B) / -Z_w
    f = load_vehicle6("remus100-fossen")
    f = replace(f, buoyancy_n=f.weight_n + 1.0)
    res = fly6(f, rest_state(50.0), 200.0, lambda k, t, x: np.zeros(3), controller_period_s=0.1)
    assert res["w"][-1] == pytest.approx(-1.0 / -f.z_w, rel=0.01)


def test_turn_at_4_deg_matches_the_sea_trial_and_the_steady_helix():
    """Prestero (2001) sec. 7.5: 4 deg of rudder at 1.54 m/s gave about 10 deg/s (+-20 %). Flown
    open loop from the trim (stern plane held) the vehicle settles in a descending helix; its
    yaw rate, heel, pitch and depth rate are those of a steady-helix solve of the equations."""
    p = SixDofParams()
    tc = turning_circle(p, 4.0, 1.54)
    assert tc["status"] == "ok" and tc["steady_window_s"] is not None
    assert abs(tc["steady_yaw_rate_deg_s"]) == pytest.approx(10.0, rel=0.2)
    tr = trim(p, 1.54)
    guess = [1.3, 0.06, -0.05, 0.0, 0.02, -0.16, -0.12, -0.08]
    u, v, w, pp, q, r, phi, theta = _steady_helix(FILES["remus100-6dof"], tr.shaft_speed_rad_s,
                                                  math.radians(4.0), tr.stern_plane_rad, guess)
    zdot = (_rot(phi, theta) @ np.array([u, v, w]))[2]
    assert tc["steady_yaw_rate_deg_s"] == pytest.approx(math.degrees(r), rel=1e-3)
    assert tc["steady_heel_deg"] == pytest.approx(math.degrees(phi), abs=0.01)
    assert tc["steady_pitch_deg"] == pytest.approx(math.degrees(theta), abs=0.01)
    assert tc["steady_depth_rate_m_s"] == pytest.approx(zdot, rel=2e-3)
    assert tc["max_depth_change_m"] > 0 and tc["steady_heel_deg"] < tr.to_dict()["heel_deg"]


# ----- Fossen's REMUS against PythonVehicleSimulator's equations --------------------------------
class _PVSRemus100:
    """T. I. Fossen's REMUS 100 of PythonVehicleSimulator, ``vehicles/remus100.py`` and
    ``lib/gnc.py`` at commit c717e073d7a839dcb5956cf20c595132f1fa249a (github.com/cybergalactic/
    PythonVehicleSimulator), its equations written out here from Fossen (2021): M nu' =
    tau + tau_lift + tau_crossflow - (C_RB + C_A + D) nu - g, C_A with its pitch and yaw Munk
    entries zeroed, PVS's signs (the rudder opposite to Prestero's; a positive stern plane
    dives in both), still water, forward Euler at PVS's 0.02 s."""

    rho, g, length, diam = 1026.0, 9.81, 1.6, 0.19

    def __init__(self):
        a, b = self.length / 2, self.diam / 2
        self.a = a
        m = 4 / 3 * math.pi * self.rho * a * b * b
        ix, iy = 2 / 5 * m * b * b, m * (a * a + b * b) / 5
        zg = 0.02
        self.rg = np.array([0.0, 0.0, zg])
        s_rg = np.array([[0, -zg, 0], [zg, 0, 0], [0, 0, 0]])  # S(r_g)
        h = np.eye(6)
        h[0:3, 3:6] = s_rg.T
        self.mrb = h.T @ np.diag([m, m, m, ix, iy, iy]) @ h
        self.w = m * self.g
        e = math.sqrt(1 - (b / a) ** 2)
        lg = math.log((1 + e) / (1 - e))
        alpha0 = 2 * (1 - e * e) / e ** 3 * (0.5 * lg - e)
        beta0 = 1 / e ** 2 - (1 - e * e) / (2 * e ** 3) * lg
        k1, k2 = alpha0 / (2 - alpha0), beta0 / (2 - beta0)
        kp = e ** 4 * (beta0 - alpha0) / ((2 - e * e) * (2 * e * e - (2 - e * e) * (beta0 - alpha0)))
        self.ma = np.diag([m * k1, m * k2, m * k2, 0.3 * ix, kp * iy, kp * iy])
        self.mass = self.mrb + self.ma
        self.minv = np.linalg.inv(self.mass)
        w_roll = math.sqrt(self.w * zg / self.mass[3, 3])
        w_pitch = math.sqrt(self.w * zg / self.mass[4, 4])
        mdg = np.diag(self.mass)
        self.d = np.array([mdg[0] / 20, mdg[1] / 20, mdg[2] / 20, mdg[3] * 2 * 0.3 * w_roll,
                           mdg[4] * 2 * 0.8 * w_pitch, mdg[5] / 1.0])
        self.s = 0.7 * self.length * self.diam
        self.cd0 = 0.42 * math.pi * b * b / self.s
        self.fin = 2 * 0.00665

    @staticmethod
    def _coriolis(mm, nu):
        """Fossen (2021) eq. 3.x: C(nu) of a symmetric inertia matrix, Kirchhoff's form."""
        def skew(v):
            return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])

        a1 = mm[0:3, 0:3] @ nu[0:3] + mm[0:3, 3:6] @ nu[3:6]
        a2 = mm[3:6, 0:3] @ nu[0:3] + mm[3:6, 3:6] @ nu[3:6]
        c = np.zeros((6, 6))
        c[0:3, 3:6] = -skew(a1)
        c[3:6, 0:3] = -skew(a1)
        c[3:6, 3:6] = -skew(a2)
        return c

    def nu_dot(self, nu, phi, theta, dr, ds, n_rpm):
        u, v, w = nu[0:3]
        speed = math.sqrt(u * u + v * v + w * w)
        c = self._coriolis(self.mrb, nu)
        ca = self._coriolis(self.ma, nu)
        for i, j in ((4, 0), (0, 4), (4, 2), (2, 4), (5, 0), (0, 5), (5, 1), (1, 5)):
            ca[i, j] = 0.0
        d = np.diag(self.d * np.array([math.exp(-3 * speed), math.exp(-3 * speed), 1, 1, 1, 1]))
        # hull lift and drag on the angle of attack (Beard and McLain), at the origin
        alpha = math.atan2(w, u)
        ar = self.diam ** 2 / self.s
        cl = math.pi * ar / (1 + math.sqrt(1 + (ar / 2) ** 2)) * alpha
        cd = self.cd0 + cl * cl / (math.pi * 0.7 * ar)
        q_dyn = 0.5 * self.rho * speed * speed * self.s
        lift = np.array([-math.cos(alpha) * q_dyn * cd + math.sin(alpha) * q_dyn * cl, 0,
                         -math.sin(alpha) * q_dyn * cd - math.cos(alpha) * q_dyn * cl, 0, 0, 0])
        # cross flow in sway and yaw, 21 strips, Hoerner's 2-D coefficient at B/2T = 0.5
        cd2 = 1.2108 + (0.5 - 0.4933) / (0.5585 - 0.4933) * (1.0836 - 1.2108)
        ycf = ncf = 0.0
        for i in range(21):
            x = -self.length / 2 + i * self.length / 20
            ucf = abs(v + x * nu[5]) * (v + x * nu[5])
            ycf -= 0.5 * self.rho * self.diam * cd2 * ucf * self.length / 20
            ncf -= 0.5 * self.rho * self.diam * cd2 * x * ucf * self.length / 20
        cross = np.array([0, ycf, 0, 0, 0, ncf])
        # restoring, W = B at r_g from the origin
        st, ct, sf = math.sin(theta), math.cos(theta), math.sin(phi)
        zw = self.rg[2] * self.w
        g = np.array([0, 0, 0, zw * ct * sf, zw * st, 0])
        # Wageningen B3, linear in the advance ratio, D = 0.14 m, t = 0.1
        n = n_rpm / 60  # [rps]
        va, dp = 0.944 * speed, 0.14
        kt0, kq0, ktm, kqm, jm = 0.4566, 0.0700, 0.1798, 0.0312, 0.6632
        thrust = self.rho * dp ** 4 * (kt0 * abs(n) * n + (ktm - kt0) / jm * va / dp * abs(n))
        torque = self.rho * dp ** 5 * (kq0 * abs(n) * n + (kqm - kq0) / jm * va / dp * abs(n))
        u_h2, u_v2 = u * u + v * v, u * u + w * w
        x_r = -0.5 * self.rho * u_h2 * self.fin * 0.5 * dr * dr
        x_s = -0.5 * self.rho * u_v2 * self.fin * 0.7 * ds * ds
        y_r = -0.5 * self.rho * u_h2 * self.fin * 0.5 * dr
        z_s = -0.5 * self.rho * u_v2 * self.fin * 0.7 * ds
        tau = np.array([0.9 * thrust + x_r + x_s, y_r, z_s, torque / 10, self.a * z_s,
                        -self.a * y_r])
        return self.minv @ (tau + lift + cross - (c + ca + d) @ nu - g)

    def step_response(self, ds_deg, n_rpm, duration_s=200.0, h=0.02):
        """From rest, the stern plane commanded to ds_deg and the shaft to n_rpm: the final
        pitch [rad] and depth rate [m/s]."""
        nu = np.zeros(6)
        phi = theta = 0.0
        z = 0.0
        ds = n = 0.0
        for _ in range(round(duration_s / h)):
            nud = self.nu_dot(nu, phi, theta, 0.0, ds, n)
            r = _rot(phi, theta)
            zdot = (r @ nu[0:3])[2]
            phid = nu[3] + (nu[4] * math.sin(phi) + nu[5] * math.cos(phi)) * math.tan(theta)
            thetad = nu[4] * math.cos(phi) - nu[5] * math.sin(phi)
            nu = nu + h * nud
            phi, theta, z = phi + h * phid, theta + h * thetad, z + h * zdot
            ds += h * (math.radians(ds_deg) - ds) / 0.1
            n += h * (n_rpm - n) / 1.0
        return theta, zdot, float(np.hypot(nu[0], nu[2]))


def test_fossen_stern_plane_step_matches_pythonvehiclesimulator():
    from auvtrack.simulation.maneuvers import dive_step

    pvs_theta, pvs_zdot, pvs_speed = _PVSRemus100().step_response(5.0, 900.0)
    assert math.degrees(pvs_theta) == pytest.approx(-7.1, abs=0.2)  # the reference sheet's PVS
    d = dive_step(load_vehicle6("remus100-fossen"), 5.0, 900.0)
    assert d["status"] == "ok"
    assert d["steady_pitch_deg"] == pytest.approx(math.degrees(pvs_theta), rel=0.10)
    assert d["steady_depth_rate_m_s"] == pytest.approx(pvs_zdot, rel=0.10)
    assert d["steady_speed_m_s"] == pytest.approx(pvs_speed, rel=0.02)
