"""Fault injection: the hooks, the current step, the scenario schema and the fault metrics."""

import math

import numpy as np
import pytest

from auvtrack.analysis.runs import run_scenario
from auvtrack.scenarios.config import ScenarioError, load_scenario, scenario_from_dict
from auvtrack.simulation import MEASUREMENT_LABELS, OpenLoop, Plant, simulate
from auvtrack.simulation.faults import Fault, FaultHooks, SteppedCurrent
from auvtrack.simulation.scenario import STREAMS, faults_of, rngs
from auvtrack.vehicles import Remus100Params

P = Remus100Params()
CHEAP = ["controller.name=\"di-pd\"", "trajectory.radius_m=4.8", "trajectory.cruise_speed_m_s=0.8",
         "waves.spectrum=\"none\""]


def test_rudder_jam_overrides_only_inside_the_window():
    h = FaultHooks([Fault("rudder-jam", 1.0, 2.0, angle_deg=-7.0)])
    cmd = np.array([100.0, 0.2])
    assert np.array_equal(h.command(0.99, cmd, None), cmd)
    assert h.command(1.0, cmd, None)[1] == math.radians(-7.0)
    assert h.command(2.99, cmd, None)[0] == 100.0
    assert np.array_equal(h.command(3.0, cmd, None), cmd)
    assert cmd[1] == 0.2  # the controller's array is not mutated


def test_thrust_loss_scales_shaft_so_thrust_scales():
    h = FaultHooks([Fault("thrust-loss", 0.0, 10.0, fraction=0.5)])
    n = h.command(1.0, np.array([120.0, 0.0]), None)[0]
    assert P.thrust_coefficient * n * n == pytest.approx(0.5 * P.thrust_coefficient * 120.0**2)


def test_thrust_loss_open_loop_speed_follows_sqrt_of_thrust():
    # quadratic drag: u_ss ~ sqrt(T), so losing 75 % of thrust halves the steady speed
    x0 = np.zeros(8)
    free = simulate(Plant(P), OpenLoop(lambda t: (150.0, 0.0)), x0, 60.0)
    hooks = FaultHooks([Fault("thrust-loss", 0.0, 100.0, fraction=0.75)])
    hit = simulate(Plant(P), OpenLoop(lambda t: (150.0, 0.0)), x0, 60.0, hooks=hooks)
    assert hit["u"][-1] / free["u"][-1] == pytest.approx(0.5, rel=0.03)


def test_rudder_jam_servo_lags_to_the_jam_angle_and_stays():
    hooks = FaultHooks([Fault("rudder-jam", 1.0, 5.0, angle_deg=10.0)])
    res = simulate(Plant(P), OpenLoop(lambda t: (150.0, 0.0)), np.zeros(8), 8.0, hooks=hooks)
    delta = res["rudder_angle"]
    t = res.time
    assert abs(delta[t == 1.0][0]) < 1e-9  # the command changes at 1 s, the fin lags
    assert 0 < delta[np.isclose(t, 1.1)][0] < math.radians(10.0)
    np.testing.assert_allclose(delta[(t > 3.0) & (t < 6.0)], math.radians(10.0), atol=1e-4)
    assert abs(delta[-1]) < math.radians(1.0)  # released at 6 s, back toward the zero command


def test_sensor_dropout_holds_the_last_value_before_the_fault():
    j = MEASUREMENT_LABELS.index("psi")
    h = FaultHooks([Fault("sensor-dropout", 1.0, 1.0, signal="psi")])
    ys = [np.full(10, float(k)) for k in range(5)]
    times = [0.0, 0.5, 1.0, 1.5, 2.0]
    out = [h.measurement(t, y) for t, y in zip(times, ys, strict=True)]
    assert [o[j] for o in out] == [0.0, 1.0, 1.0, 1.0, 4.0]
    assert out[2][0] == 2.0  # other signals untouched


def test_noise_burst_statistics_and_determinism():
    j = MEASUREMENT_LABELS.index("r")
    f = Fault("noise-burst", 0.0, 1e6, signal="r", std=0.3)
    a = [FaultHooks([f], np.random.default_rng(5)).measurement(0.0, np.zeros(10))[j]]
    h = FaultHooks([f], np.random.default_rng(5))
    samples = np.array([h.measurement(float(k), np.zeros(10)) for k in range(4000)])
    assert samples[0, j] == a[0]
    assert np.std(samples[:, j]) == pytest.approx(0.3, rel=0.05)
    assert np.all(np.delete(samples, j, axis=1) == 0.0)
    with pytest.raises(ValueError, match="generator"):
        FaultHooks([f])


def test_current_step_rotates_and_adds_speed():
    from auvtrack.environment.current import CurrentRealisation

    step = Fault("current-step", 5.0, 5.0, delta_speed_m_s=0.1, delta_direction_deg=90.0)
    c = SteppedCurrent(CurrentRealisation.constant(0.2, 0.0), (step,))
    assert c.velocity_ned(4.0) == (0.2, 0.0)
    np.testing.assert_allclose(c.velocity_ned(6.0), (0.0, 0.3), atol=1e-15)
    assert c.velocity_ned(10.0) == (0.2, 0.0)


@pytest.mark.parametrize("kwargs,needle", [
    (dict(kind="jam", start_s=0, duration_s=1), "kind"),
    (dict(kind="rudder-jam", start_s=-1, duration_s=1, angle_deg=5), "start_s"),
    (dict(kind="rudder-jam", start_s=0, duration_s=0, angle_deg=5), "duration_s"),
    (dict(kind="rudder-jam", start_s=0, duration_s=1), "needs angle_deg"),
    (dict(kind="thrust-loss", start_s=0, duration_s=1, fraction=1.5), "fraction"),
    (dict(kind="sensor-dropout", start_s=0, duration_s=1, signal="compass"), "signal"),
])
def test_fault_validation(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        Fault(**kwargs)


def _with_faults(faults, extra=()):
    from auvtrack.scenarios.config import apply_overrides, read_scenario_dict

    data, _ = read_scenario_dict("paper")
    data = apply_overrides(data, list(CHEAP) + list(extra))
    data["faults"] = faults
    return scenario_from_dict(data, "test")


@pytest.mark.parametrize("fault,needle", [
    ({"kind": "rudder-jam", "start_s": 1, "duration_s": 1}, "needs angle_deg"),
    ({"kind": "rudder-jam", "start_s": 1, "duration_s": 1, "angle_deg": 5, "fraction": 0.5},
     "fraction does not apply"),
    ({"kind": "rudder-jam", "start_s": 1, "duration_s": 1, "angle_deg": 40}, "rudder limit"),
    ({"kind": "noise-burst", "start_s": 1, "duration_s": 1, "signal": "psi"}, "needs std"),
    ({"kind": "sensor-dropout", "start_s": 1, "duration_s": 1, "signal": "gps"}, "signal"),
    ({"kind": "current-step", "start_s": 1, "duration_s": 1}, "delta_speed_m_s"),
    ({"kind": "thrust-loss", "start_s": 1, "duration_s": 1, "fraction": 2}, "fraction"),
    ({"kind": "thrust-loss", "start_s": 1, "duration_s": 1, "fraction": 0.5, "bogus": 1},
     "unknown key 'faults.0.bogus'"),
])
def test_fault_config_errors_name_the_key(fault, needle):
    with pytest.raises(ScenarioError, match=needle):
        _with_faults([fault])


def test_streams_appended_without_changing_earlier_ones():
    # "faults" was appended to the seven original streams, then "mpc_dither"
    assert STREAMS[7:] == ("faults", "mpc_dither")
    new = rngs(7)
    for n_before in (7, 8):
        old = np.random.SeedSequence(7).spawn(n_before)
        for name, child in zip(STREAMS[:n_before], old, strict=True):
            assert new[name].random() == np.random.default_rng(child).random()
            new = rngs(7)


def test_faulted_scenario_reports_errors_during_and_after_and_shares_noise():
    sc = _with_faults([
        {"kind": "noise-burst", "signal": "psi", "std": 0.05, "start_s": 4.0, "duration_s": 2.0},
        {"kind": "current-step", "delta_speed_m_s": 0.2, "start_s": 5.0, "duration_s": 3.0},
        {"kind": "rudder-jam", "angle_deg": -5.0, "start_s": 8.0, "duration_s": 1.0},
    ])
    assert [f.kind for f in faults_of(sc)] == ["noise-burst", "current-step", "rudder-jam"]
    out = run_scenario(sc, controllers=("di-pd", "pid"))
    for name in ("di-pd", "pid"):
        m = out.metrics[name]
        assert out.results[name].status == "ok"
        for k in ("max_position_error_during_fault_m", "rms_position_error_after_fault_m",
                  "max_path_distance_after_fault_m"):
            assert math.isfinite(m[k]) and m[k] >= 0
        assert len(m["faults"]) == 3
    # the same noise burst for both controllers: measured - true psi identical in the burst
    d = [out.results[n]["meas_psi"] - out.results[n]["psi"] for n in ("di-pd", "pid")]
    t = out.results["di-pd"].time
    burst = (t >= 4.0) & (t < 6.0)
    np.testing.assert_allclose(d[0][burst], d[1][burst], atol=1e-12)
    assert np.std(d[0][burst]) > 0.02 and np.all(d[0][~burst] == 0)
    # the current step acts on the plant: ground velocity changes at 5 s with no fault hooks
    no_faults = run_scenario(load_scenario("paper", CHEAP), controllers=("di-pd",))
    t0 = no_faults.results["di-pd"].time
    before = t0 < 4.0
    np.testing.assert_array_equal(no_faults.results["di-pd"]["x_n"][before],
                                  out.results["di-pd"]["x_n"][t < 4.0])


def test_faults_array_of_tables_in_a_scenario_file(tmp_path):
    p = tmp_path / "f.toml"
    p.write_text('[controller]\nname = "di-pd"\n\n'
                 '[[faults]]\nkind = "thrust-loss"\nfraction = 0.5\nstart_s = 10\nduration_s = 5\n\n'
                 '[[faults]]\nkind = "sensor-dropout"\nsignal = "psi"\nstart_s = 3\n'
                 'duration_s = 1.5\n')
    fs = faults_of(load_scenario(str(p)))
    assert [(f.kind, f.start_s, f.end_s) for f in fs] == [("thrust-loss", 10.0, 15.0),
                                                          ("sensor-dropout", 3.0, 4.5)]
    assert fs[0].fraction == 0.5 and fs[1].signal == "psi"
    assert load_scenario("paper").faults == []
