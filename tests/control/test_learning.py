"""The learning element (issue 11): Lyapunov property of the normalised law, inputs that stay in
range lap after lap, per-lap metrics, the law options, the new baselines and the plant change."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

from auvtrack.analysis.learning import learning_metrics, per_lap_cruise_rms
from auvtrack.control.adaptive import AdaptationContext, LSSVMElement, PaperLaw
from auvtrack.control.reference_model import ChannelGains
from auvtrack.control.robust_laws import PAPER_OPTIONS, RobustLaw, build_law
from auvtrack.guidance.trajectory import Trajectory
from auvtrack.scenarios.config import load_scenario
from auvtrack.simulation import scenario as S
from auvtrack.simulation.plant import Plant
from auvtrack.simulation.result import SimulationResult
from auvtrack.vehicles import Remus100Params
from auvtrack.vehicles.remus100 import dynamics


# ----- the normalised law on a synthetic channel ---------------------------------------------------
def _synthetic(law, sign: float = 1.0, dt: float = 2e-4, t_end: float = 6.0):
    """E' = A E + B (v_ad + Delta), Delta = -W*^T beta(x(t)) inside the kernels' span, the law
    stepped every dt (forward Euler, as the controller does). Returns the per-step Lyapunov
    terms: E^T P E, ||W~||^2, m^2 = 1 + beta^T beta."""
    rng = np.random.default_rng(7)
    n = 12
    centres = rng.uniform(-1.5, 1.5, size=(n, 6))
    el = LSSVMElement(centres=centres, sigma=1.0, feature_mean=np.zeros(6),
                      feature_scale=np.ones(6), weights0=np.zeros(n + 1), v_saturation=1.0,
                      inputs="stationary")
    w_star = rng.normal(0.0, 1.0, n + 1)
    kp, kd = law.gains.k_p, law.gains.k_d
    A = np.array([[0.0, 1.0], [-kp, -kd]])
    P = solve_continuous_lyapunov(A.T, -np.eye(2))  # P A + A^T P = -I, independently
    E = np.array([0.3, -0.2])
    w = np.zeros(n + 1)
    steps = int(t_end / dt)
    eps, wt2, m2 = np.empty(steps), np.empty(steps), np.empty(steps)
    for k in range(steps):
        t = k * dt
        x = np.array([math.cos(0.7 * t), math.sin(0.7 * t), 0.8 * math.sin(1.3 * t),
                      0.5 * math.cos(0.9 * t), 0.3 * math.sin(2.1 * t), -0.4 * math.cos(0.5 * t)])
        beta = el.beta(x)
        eps[k] = E @ P @ E
        wt2[k] = (w - w_star) @ (w - w_star)
        m2[k] = 1.0 + beta @ beta if law.normalise else 1.0
        v_ad, delta = w @ beta, -(w_star @ beta)
        w_new, _ = law.step(w, sign * beta, E[0], E[1], el.weights0, AdaptationContext(dt))
        E = E + dt * np.array([E[1], -kp * E[0] - kd * E[1] + v_ad + delta])
        w = w_new
    return eps, wt2, m2


@pytest.mark.parametrize("make", [
    lambda g: PaperLaw(20.0, 0.0, g, normalise=True),
    lambda g: RobustLaw(20.0, 0.0, g, normalise=True, **PAPER_OPTIONS),
])
def test_normalised_law_lyapunov_function_is_non_increasing(make):
    # V = E^T P E + m^2 ||W~||^2 / gamma has V' = -E^T E + (dm^2/dt) ||W~||^2 / gamma along the
    # normalised law (docstring of PaperLaw), so U = V - sum(dm^2 ||W~||^2 / gamma) never grows
    law = make(ChannelGains(9.0, 6.0))
    eps, wt2, m2 = _synthetic(law)
    v = eps + m2 * wt2 / law.gamma
    gain_term = np.concatenate([[0.0], np.cumsum(np.diff(m2) * wt2[:-1] / law.gamma)])
    u = v - gain_term
    du = np.diff(u)
    assert np.max(du) <= 1e-3 * np.max(np.abs(du))  # Euler's O(dt^2) only
    assert u[-1] < 0.9 * u[0]  # and it does decrease
    # where the kernel activity does not grow, V itself does not grow
    calm = np.diff(m2) <= 0
    assert np.max(np.diff(v)[calm]) <= 1e-3 * np.max(np.abs(np.diff(v)))


def test_lyapunov_check_fails_for_a_law_of_the_wrong_sign():
    law = PaperLaw(20.0, 0.0, ChannelGains(9.0, 6.0), normalise=True)
    eps, wt2, m2 = _synthetic(law, sign=-1.0, t_end=2.0)
    v = eps + m2 * wt2 / law.gamma
    u = v - np.concatenate([[0.0], np.cumsum(np.diff(m2) * wt2[:-1] / law.gamma)])
    assert np.max(np.diff(u)) > 0.1 * np.max(np.abs(np.diff(u)))


# ----- law options ---------------------------------------------------------------------------------
def test_options_hold_and_normalise_every_law():
    g = ChannelGains(9.0, 6.0)
    beta, w0 = np.array([1.0, 0.5, 0.5]), np.zeros(3)
    for name in ("paper", "sigma", "emod", "projection", "robust"):
        law = build_law(name, 2.0, 0.0, g, smooth_dead_zone_delta=None, sigma=0.0, kappa=0.0,
                        projection_radius=math.inf if name != "projection" else 1e6,
                        freeze_when_saturated=True, adapt_during_ramp=False, normalise=True)
        w, act = law.step(w0, beta, 0.1, 0.0, w0, AdaptationContext(0.1, saturated=True))
        assert act == 0.0 and np.array_equal(w, w0), name
        w, act = law.step(w0, beta, 0.1, 0.0, w0, AdaptationContext(0.1, ramp=True))
        assert act == 0.0 and np.array_equal(w, w0), name
        w, act = law.step(w0, beta, 0.1, 0.0, w0, AdaptationContext(0.1))
        p12 = law.pb()[0]
        expected = -(2.0 * 0.1 / (1.0 + 1.5)) * (0.1 * p12) * beta  # gamma dt / (1 + b^T b)
        np.testing.assert_allclose(w, expected, rtol=1e-12)


def test_auto_dead_zone_is_the_sensor_noise_floor():
    sc = load_scenario("learning", ["sensors.noise_std.x_n=0.03", "sensors.noise_std.y_e=0.04",
                                    "sensors.noise_std.vel_north=0.03"])
    assert S.make_law(sc, "speed", ChannelGains(9.0, 6.0)).dead_zone == pytest.approx(0.05)
    assert S.make_law(sc, "heading", ChannelGains(9.0, 6.0)).dead_zone == 0.0


# ----- inputs over many laps ---------------------------------------------------------------------
def _kernel_activity(el: LSSVMElement, X: np.ndarray) -> np.ndarray:
    z = (X - el.feature_mean) / el.feature_scale
    d2 = ((z[:, None, :] - el.centres[None, :, :]) ** 2).sum(axis=2)
    return np.exp(-d2.min(axis=1) / (2.0 * el.sigma ** 2))


@pytest.mark.parametrize("inputs", ["stationary",
                                    pytest.param("paper", marks=pytest.mark.slow)])
def test_inputs_stay_in_the_training_range_over_20_laps(inputs):
    sc = load_scenario("learning", ["trajectory.laps=20", f"controller.lssvm.inputs={inputs!r}"])
    out = S.run_scenario(sc, 3, ("adaptive-lssvm",))
    res = out.results["adaptive-lssvm"]
    assert res.status == "ok"
    traj = S.trajectory_of(sc)
    from auvtrack.analysis.learning import lap_of_samples
    from auvtrack.control.training import channel_dataset

    lap = lap_of_samples(traj, res.time)[:-1]
    for ch in ("speed", "heading"):
        el, rep = out.elements[ch], out.training[ch]
        X, _ = channel_dataset(res, ch, inputs)
        lo, hi = rep.X_train.min(axis=0), rep.X_train.max(axis=0)
        pad = 0.1 * (hi - lo)
        inside = np.all((X >= lo - pad) & (X <= hi + pad), axis=1)
        act = _kernel_activity(el, X)
        first, last = np.median(act[lap == 1]), np.median(act[lap == 19])
        if inputs == "stationary":
            assert np.mean(inside[lap == 19]) >= 0.97, ch
            assert last >= 0.5 * first, ch
        else:  # the published inputs leave the range after a lap: why "stationary" exists
            assert np.mean(inside[lap == 19]) < 0.05, ch
            assert last < 0.01 * first, ch


# ----- per-lap metrics against a hand computation -------------------------------------------------
def test_per_lap_metrics_on_a_constructed_log():
    radius, v, a = 2.0, 1.0, 0.5
    traj = Trajectory.circle(radius, (0.0, radius), v, a, laps=3)
    dt = 0.05
    t = np.arange(0.0, traj.duration + 1.0 + 1e-9, dt)
    length = 2 * math.pi * radius
    t_acc = v / a  # closed form of the trapezoid: the ramp, then cruise at v
    d_acc = 0.5 * a * t_acc ** 2
    t_end = [t_acc + ((k + 1) * length - d_acc) / v for k in range(3)]
    t_dec = traj.duration - v / a  # the deceleration starts here
    offsets = np.select([t < t_end[0], t < t_end[1]], [0.1, 0.2], 0.4)
    pos = np.array([traj.position(float(tk)) for tk in t])
    n = t.shape[0]
    labels = ("x_n", "y_e", "psi", "rudder_angle", "shaft_speed", "w_change_s", "w_change_psi",
              "vad_learned_s", "vad_learned_psi")
    data = np.zeros((n, len(labels)))
    data[:, 0] = pos[:, 0] + offsets
    data[:, 1] = pos[:, 1]
    data[:, 4] = 100.0 + 2.0 * t  # shaft acceleration 2 rad/s^2 throughout
    data[:, 5] = np.linspace(0.0, 0.3, n)
    data[:, 7] = np.where(np.arange(n) % 2 == 0, 0.5, -0.5)
    res = SimulationResult(t, data, labels, ("-",) * len(labels))
    m = learning_metrics(res, traj, load_scenario("paper"))
    assert m["per_lap_cruise_rms_m"] == pytest.approx([0.1, 0.2, 0.4], rel=1e-12)
    assert m["w_change_norm_speed"] == pytest.approx(0.3)
    assert m["rms_adaptive_contribution_speed"] == pytest.approx(0.5)
    assert m["rms_shaft_accel_rad_s2"] == pytest.approx(2.0)
    assert m["rudder_saturated_fraction_cruise"] == 0.0
    # the cruise samples really are those between the ramps
    sel = (t > t_acc + 1e-9) & (t < t_dec - 1e-9) & (t >= t_end[1])
    assert np.sqrt(np.mean(offsets[sel] ** 2)) == pytest.approx(0.4)


def test_per_lap_rms_skips_laps_without_cruise():
    assert per_lap_cruise_rms(np.ones(3), np.array([0, 0, 1]), np.array([True, True, False]),
                              2) == [1.0, None]


# ----- plant change and baselines -------------------------------------------------------------------
def test_plant_change_applies_from_its_start_only():
    p = Remus100Params.paper_fins()
    q = p.changed(fin_lift_factor=0.7, mass_factor=1.2, drag_factor=1.5)
    assert q.y_uudr * q.fin_lift_scale == pytest.approx(0.7 * p.y_uudr * p.fin_lift_scale)
    assert q.mass == pytest.approx(1.2 * p.mass) and q.x_udot == p.x_udot
    assert q.n_rr == pytest.approx(1.5 * p.n_rr)
    plant = Plant(p, changed=q, change_start_s=5.0)
    x = np.array([0, 0, 0, 1.4, 0.05, 0.1, 150.0, 0.2])
    cmd = np.array([150.0, 0.2])
    np.testing.assert_array_equal(plant.derivative(4.99, x, cmd), dynamics(4.99, x, cmd, p))
    np.testing.assert_array_equal(plant.derivative(5.0, x, cmd), dynamics(5.0, x, cmd, q))
    with pytest.raises(ValueError, match="plant_change.drag_factor"):
        p.changed(drag_factor=0.0)


def test_compiled_loop_flies_the_new_options_as_the_python_driver_does():
    from auvtrack.simulation.loop import simulate

    class PythonWrapped:  # the controller called from Python: the Python driver
        def __init__(self, inner):
            self.inner = inner
            self.output_labels, self.output_units = inner.output_labels, inner.output_units
            self.initial_state, self.update = inner.initial_state, inner.update

    sc = load_scenario("learning-fin-loss", ["trajectory.laps=1", "plant_change.start_s=12.0",
                                             "plant_change.drag_factor=1.3"])
    st = S.rngs(2)
    _, elements, _, _ = S.collect_and_train(sc, st)
    plant = S.make_plant(sc, st["current"], st["waves"], S.duration_of(sc), changed=True)
    assert plant.changed is not None
    for name in ("adaptive-lssvm", "di-pd-i"):
        ctrl = S.make_controller(sc, name, elements)
        a = simulate(plant, PythonWrapped(ctrl), S.initial_state(sc), 30.0)
        b = simulate(plant, ctrl, S.initial_state(sc), 30.0)
        assert (a.engine, b.engine) == ("python", "compiled")
        np.testing.assert_allclose(b.data, a.data, rtol=1e-9, atol=1e-9)
        for ch in ("speed", "heading"):
            np.testing.assert_allclose(b.final_weights[ch], a.final_weights[ch], atol=1e-9)
        assert np.max(a["w_change_s"]) > 0  # it did adapt


def test_learned_frozen_flies_the_adaptive_runs_final_weights():
    sc = load_scenario("learning", ["trajectory.laps=1"])
    out = S.run_scenario(sc, 4, ("lssvm-learned-frozen", "di-pd-i", "adaptive-lssvm"))
    assert list(out.results) == ["lssvm-learned-frozen", "di-pd-i", "adaptive-lssvm"]
    lf = out.results["lssvm-learned-frozen"]
    assert np.all(lf["w_change_s"] == 0) and np.all(lf["adapt_s"] == 0)
    adaptive = out.results["adaptive-lssvm"]
    assert np.max(adaptive["w_change_psi"]) > 0
    for ch in ("speed", "heading"):
        np.testing.assert_array_equal(lf.final_weights[ch], adaptive.final_weights[ch])
    di = out.results["di-pd-i"]  # integral action: one weight, the bias
    assert di.final_weights["speed"].shape == (1,) and abs(di.final_weights["speed"][0]) > 0
