"""The loop flying a six-degree-of-freedom vehicle: the plant it steps against the bare 6-DOF
plant, the depth autopilot against its own closed forms (zero steady error, the trim), the
broached status against the buoyant ascent's closed form, the 3-D current and the wave loads in
heave and pitch against direct evaluations, and the paper-6dof scenario."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.control.depth import DEPTH_OUT, DepthAutopilot
from auvtrack.environment.waves import WaveField, make_wave_scratch, wave_kernel, wave_kernel6, wave_record
from auvtrack.simulation.loop import OpenLoop, simulate
from auvtrack.simulation.maneuvers import fly6
from auvtrack.simulation.plant import Plant6
from auvtrack.vehicles.measurements import MEAS6
from auvtrack.vehicles.remus100 import Remus100Params, hull_strips
from auvtrack.vehicles.sixdof import LOAD, STATE, SixDofParams, load_vehicle6, rest_state
from auvtrack.vehicles.trim import trim


def test_the_loop_steps_the_6dof_plant():
    """Still water, commands played open loop: the loop's run is the bare plant's, bit for bit,
    and the log has the 6-DOF columns."""
    p = SixDofParams()
    x0 = rest_state(5.0)
    x0[STATE.u] = 1.2

    def cmd(t):
        return (150.0, math.radians(8.0 * math.sin(0.3 * t)))

    res = simulate(Plant6(p), OpenLoop(cmd), x0, 20.0)
    bare = fly6(p, x0, 20.0, lambda k, t, x: np.array([*cmd(t), 0.0]))
    for label in ("x_n", "y_e", "z_d", "phi", "theta", "psi", "u", "w", "q", "r"):
        assert np.array_equal(res[label], bare[label]), label
    assert res["meas_z_d"][-1] == res["z_d"][-1] and "stern_plane_cmd" in res
    assert res.status == "ok" and res.engine == "python"


@pytest.mark.parametrize("name", ["remus100-6dof", "remus100-fossen"])
def test_depth_autopilot_holds_a_commanded_depth(name):
    """From level flight at 2 m, a step to 4 m: the cascade settles on the new depth (integral
    action: no steady error) with the pitch back at the level-flight trim; Prestero's vehicle,
    open-loop unstable in pitch, is held."""
    p = load_vehicle6(name)
    tr = trim(p, 1.5)
    x0 = tr.state.copy()
    x0[STATE.z_d] = 2.0
    ap = DepthAutopilot(schedule=((0.0, 2.0), (5.0, 4.0)), kp_depth=0.5, ki_depth=0.05,
                        pitch_limit_deg=20.0, reference_time_constant_s=5.0,
                        stern_plane_trim_deg=math.degrees(tr.stern_plane_rad),
                        stern_plane_limit_deg=p.stern_plane_limit_deg)
    hold = (tr.shaft_speed_rad_s, tr.rudder_rad)
    res = simulate(Plant6(p), OpenLoop(lambda t: hold), x0, 120.0, depth_autopilot=ap)
    assert res.status == "ok"
    assert res["z_d"][-1] == pytest.approx(4.0, abs=0.005)
    assert np.max(res["z_d"]) < 4.1  # overshoot below 10 cm
    late = res.time > 60.0
    assert np.ptp(res["z_d"][late]) < 0.01
    assert math.degrees(np.max(np.abs(res["theta"]))) < 20.0 + 1e-9
    assert res["depth_autopilot_depth_cmd"][-1] == 4.0
    # the steady pitch of level flight: the trim's (at the speed the run settled to)
    u_end = float(np.hypot(np.hypot(res["u"][-1], res["v"][-1]), res["w"][-1]))
    assert res["theta"][-1] == pytest.approx(trim(p, u_end).pitch_rad, abs=math.radians(0.5))
    assert len(DEPTH_OUT) == 3


def test_broached_when_the_buoyant_vehicle_reaches_the_surface():
    """At rest at 1 m, no autopilot: the vehicle rises at the terminal heave rate
    sqrt((B - W)/(-Z_w|w|)) and the run ends "broached" when the CB is half a diameter deep."""
    p = SixDofParams()
    res = simulate(Plant6(p), OpenLoop(lambda t: (0.0, 0.0)), rest_state(1.0), 60.0)
    assert res.status == "broached" and "broached" in res.message
    w_t = math.sqrt((p.buoyancy_n - p.weight_n) / -p.z_ww)
    rise = 1.0 - 0.5 * p.diameter_m
    # the terminal rate after a transient of a few time constants (m - Z_wdot) / (2 |Z_ww| w_t)
    tau = (p.mass - p.z_wdot) / (2 * -p.z_ww * w_t)
    assert res.time[-1] == pytest.approx(rise / w_t + tau * math.log(2.0), rel=0.08)
    assert res["z_d"][-1] > 0.5 * p.diameter_m - 0.01


def test_vertical_current_and_power_law_profile():
    """A neutrally buoyant vehicle at rest in a sinking current sinks with it; the horizontal
    current follows the seabed boundary layer's power law (DNV-RP-C205), written out here:
    V(z) = V ((D - z) / (D - z_ref))^a, zero at the seabed, the surface's value above it."""
    f = load_vehicle6("remus100-fossen")
    plant = Plant6(f, current_down_m_s=0.1, depth_m=3.0)
    res = simulate(plant, OpenLoop(lambda t: (0.0, 0.0)), rest_state(3.0), 10.0)
    assert res["z_d"][-1] - 3.0 == pytest.approx(1.0, abs=1e-9)
    from auvtrack.environment.current import CurrentRealisation

    bed, a = 20.0, 1.0 / 7.0
    plant = Plant6(f, current=CurrentRealisation.constant(0.2, 0.0), depth_m=3.0,
                   current_profile_exponent=a, seabed_depth_m=bed)
    for z in (3.0, 0.5, 10.0, 19.9):
        want = 0.2 * ((bed - z) / (bed - 3.0)) ** a
        assert plant.current_at(0.0, z) == pytest.approx([want, 0.0, 0.0], rel=1e-14)
    assert plant.current_at(0.0, -0.2)[0] == plant.current_at(0.0, 0.0)[0]  # above: the surface
    assert plant.current_at(0.0, 25.0) == pytest.approx([0.0, 0.0, 0.0])  # below the seabed
    # constant (exponent 0, the default): the same current at every depth
    flat = Plant6(f, current=CurrentRealisation.constant(0.2, 0.0), depth_m=3.0)
    assert flat.current_at(0.0, 15.0)[0] == 0.2
    # the vehicle at rest at 10 m drifts with the current at its depth, and its sensors see it
    res = simulate(plant, OpenLoop(lambda t: (0.0, 0.0)), rest_state(10.0), 5.0)
    v10 = 0.2 * ((bed - 10.0) / (bed - 3.0)) ** a
    assert res["x_n"][-1] == pytest.approx(v10 * 5.0, rel=1e-9)
    assert res["meas_vel_north"][-1] == pytest.approx(v10, abs=1e-9)
    with pytest.raises(ValueError, match="seabed_depth_m must be below depth_m=3.0, got 2.0"):
        Plant6(f, depth_m=3.0, current_profile_exponent=a, seabed_depth_m=2.0)


def test_the_profile_from_a_scenario():
    """``current.profile = "power-law"`` reaches the plant; its errors are one line each."""
    from auvtrack.scenarios.config import ScenarioError, load_scenario, scenario_from_dict
    from auvtrack.simulation.scenario import make_plant

    base = load_scenario("paper-6dof").model_dump(mode="json", exclude_none=True)
    base["current"] = {**base["current"], "profile": "power-law", "seabed_depth_m": 30.0}
    sc = scenario_from_dict(base)
    plant = make_plant(sc, np.random.default_rng(0), np.random.default_rng(1), 10.0)
    rec = plant.record
    assert (rec.profile_exponent, rec.seabed, rec.ref_depth) == (1.0 / 7.0, 30.0, 5.0)
    # the nominal current at the scenario's depth, less of it deeper down
    assert np.hypot(*plant.current_at(0.0, 5.0)[:2]) == pytest.approx(0.2, rel=1e-12)
    assert np.hypot(*plant.current_at(0.0, 20.0)[:2]) == pytest.approx(
        0.2 * (10.0 / 25.0) ** (1.0 / 7.0), rel=1e-12)
    bad = {**base, "current": {**base["current"], "seabed_depth_m": None}}
    bad["current"].pop("seabed_depth_m")
    with pytest.raises(ScenarioError, match="current.seabed_depth_m is required"):
        scenario_from_dict(bad)
    shallow = {**base, "current": {**base["current"], "seabed_depth_m": 4.0}}
    with pytest.raises(ScenarioError, match="current.seabed_depth_m=4.0 must be below "
                                            "environment.depth_m=5.0"):
        scenario_from_dict(shallow)
    flat = load_scenario("paper").model_dump(mode="json", exclude_none=True)
    flat["current"] = {**flat["current"], "profile": "power-law", "seabed_depth_m": 30.0}
    with pytest.raises(ScenarioError, match="current.profile='power-law': the 3-D current acts "
                                            "on a 6-DOF vehicle only"):
        scenario_from_dict(flat)


def test_wave_loads_in_heave_and_pitch_match_a_direct_sum():
    """The vertical orbital acceleration omega^2 A e^{-kz} cos(theta) summed over the hull's
    strips by hand; surge, sway and yaw as the horizontal plant's kernel at that depth."""
    f = WaveField.regular(0.2, 3.0, direction_to_deg=30.0, phase_rad=0.7)
    hs = hull_strips(Remus100Params())
    t, xn, ye, psi = 1.3, 0.5, -0.2, 0.4
    for z in (2.0, 3.5):
        w = wave_record(f, 2.0, hs.x, hs.volume)  # made at 2 m, evaluated at z
        out = np.zeros(len(LOAD))
        wave_kernel6(t, xn, ye, z, psi, w, True, make_wave_scratch(w), out)
        k, a, om, beta = f.wavenumber[0], f.amplitude[0], f.omega[0], f.direction_rad[0]
        xs, ys = xn + hs.x * math.cos(psi), ye + hs.x * math.sin(psi)
        theta = om * t - k * (math.cos(beta) * xs + math.sin(beta) * ys) + f.phase[0]
        dz = 1025.0 * 2.0 * hs.volume * om * om * a * math.exp(-k * z) * np.cos(theta)
        assert out[LOAD.Z] == pytest.approx(dz.sum(), rel=1e-10)
        assert out[LOAD.M] == pytest.approx(-(hs.x * dz).sum(), rel=1e-10)
        o3 = np.zeros(3)
        w3 = wave_record(f, z, hs.x, hs.volume)
        wave_kernel(t, xn, ye, psi, w3, True, make_wave_scratch(w3), o3)
        assert out[[LOAD.X, LOAD.Y, LOAD.N]] == pytest.approx(o3, rel=1e-10)


def test_6dof_sensor_noise_and_signals():
    p = SixDofParams()
    from auvtrack.simulation.sensors import SensorParams

    s = SensorParams(noise_std={"z_d": 0.01})
    res = simulate(Plant6(p), OpenLoop(lambda t: (0.0, 0.0)), rest_state(5.0), 1.0, sensors=s,
                   rng=np.random.default_rng(1))
    err = res["meas_z_d"] - res["z_d"]
    assert 0.002 < np.std(err) < 0.03 and len(MEAS6) == 17
    from auvtrack.simulation.plant import Plant
    from auvtrack.vehicles import Remus100Params as R

    with pytest.raises(ValueError, match="measured only on a 6-DOF vehicle"):
        simulate(Plant(R()), OpenLoop(lambda t: (0.0, 0.0)), np.zeros(8), 1.0, sensors=s,
                 rng=np.random.default_rng(1))
    with pytest.raises(ValueError, match="depth_autopilot needs a 6-DOF plant"):
        simulate(Plant(R()), OpenLoop(lambda t: (0.0, 0.0)), np.zeros(8), 1.0,
                 depth_autopilot=DepthAutopilot())


def test_paper_6dof_scenario_flies_the_circle_and_holds_depth(tmp_path):
    from auvtrack.analysis.figures import run_figures
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import load_scenario
    from auvtrack.simulation.scenario import trajectory_of

    sc = load_scenario("paper-6dof")
    oc = run_scenario(sc, controllers=("di-pd",))
    res, m = oc.results["di-pd"], oc.metrics["di-pd"]
    assert res.status == "ok" and res.engine == "compiled"
    three = run_scenario(load_scenario("paper"), controllers=("di-pd",)).metrics["di-pd"]
    assert m["rms_position_error_cruise_m"] < 1.5 * three["rms_position_error_cruise_m"]
    depth = sc.environment.depth_m
    assert depth == 5.0  # the depth (paper flies at 2 m)
    assert np.all(np.abs(res["z_d"] - depth) < 0.4)
    assert abs(res["z_d"][-1] - depth) < 0.3
    assert res["depth_autopilot_depth_cmd"][0] == depth
    # the vertical plane's metrics, from the log (a horizontal run has none of them)
    assert m["max_vertical_error_m"] == pytest.approx(np.max(np.abs(res["z_d"] - depth)),
                                                      rel=1e-12)
    assert m["max_abs_pitch_deg"] == pytest.approx(np.degrees(np.max(np.abs(res["theta"]))))
    assert m["max_abs_heel_deg"] == pytest.approx(np.degrees(np.max(np.abs(res["phi"]))))
    assert m["max_vertical_error_m"] < 0.5  # the target
    assert not {"max_vertical_error_m", "max_abs_pitch_deg", "max_abs_heel_deg"} & set(three)
    written = {p.name for p in run_figures(res, trajectory_of(sc), tmp_path)}
    assert "vertical.png" in written and "actuators.png" in written


def test_scenario_checks_of_the_vertical_plane():
    from auvtrack.scenarios.config import ScenarioError, load_scenario

    with pytest.raises(ScenarioError, match="depth_autopilot needs a 6-DOF vehicle"):
        load_scenario("paper", ["controller.depth_autopilot.kp_depth=0.1"])
    with pytest.raises(ScenarioError, match="current.vertical_speed_m_s=0.1: the 3-D current"):
        load_scenario("paper", ["current.vertical_speed_m_s=0.1"])
    with pytest.raises(ScenarioError, match="sensors.noise_std.z_d"):
        load_scenario("paper", ["sensors.noise_std.z_d=0.1"])
    with pytest.raises(ScenarioError, match="plant_change: a change of the plant during the "
                                            "run is not available for a 6-DOF vehicle"):
        load_scenario("paper-6dof", ["plant_change.mass_factor=1.2"])
    sc = load_scenario("paper-6dof", ["sensors.noise_std.z_d=0.1"])
    assert sc.sensors.noise_std["z_d"] == 0.1
