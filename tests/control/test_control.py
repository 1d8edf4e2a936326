"""Tests of the controller's parts against independent results."""

import math

import numpy as np
import pytest
import scipy.linalg

from auvtrack.control import (
    ChannelDesign,
    ChannelGains,
    LSSVMElement,
    ModelErrors,
    NominalModel,
    PaperLaw,
    ReferenceModel,
    adapt_channel,
    channel_pseudo_control,
    lyapunov_p,
    lyapunov_p_closed_form,
)
from auvtrack.vehicles import Remus100Params


@pytest.mark.parametrize("kp,kd", [(4.0, 4.0), (9.0, 6.0), (0.5, 3.0), (12.25, 7.0)])
def test_lyapunov_residual_and_corrected_closed_form(kp, kd):
    g = ChannelGains(kp, kd)
    a = g.a_matrix
    p = lyapunov_p(g)
    assert np.allclose(p @ a + a.T @ p, -np.eye(2), atol=1e-12)
    assert np.all(np.linalg.eigvalsh(p) > 0)
    assert np.allclose(p, lyapunov_p_closed_form(g), atol=1e-12)
    # the paper's eq. (12) P11 misses a term: its residual is not zero
    p_paper = p.copy()
    p_paper[0, 0] = (kd / kp + kp / kd) / 2
    assert np.abs(p_paper @ a + a.T @ p_paper + np.eye(2)).max() > 1e-3


def test_reference_model_discretisation_is_exact():
    g = ChannelGains.from_frequency(2.0, 0.7)
    rm = ReferenceModel(g, 0.05)
    xm = (0.3, -0.1)
    for _ in range(40):
        xm = rm.step(xm, 1.0)
    # closed form: continuous step response from (0.3, -0.1) to r = 1 after 2 s
    a = g.a_matrix
    x0 = np.array([0.3 - 1.0, -0.1])
    xe = scipy.linalg.expm(a * 2.0) @ x0 + np.array([1.0, 0.0])
    assert np.allclose(xm, xe, atol=1e-12)


def test_shaped_input_makes_model_follow_a_ramp():
    g = ChannelGains.from_frequency(3.0)
    rm = ReferenceModel(g, 0.01)
    xm = (0.0, 0.5)
    for k in range(500):
        t = k * 0.01
        xm = rm.step(xm, rm.shaped_input(0.5 * t, 0.5, 0.0))
    # exact but for the zero-order hold of the input: a lag of order rate * period
    assert xm[0] == pytest.approx(0.5 * 5.0, abs=0.5 * 0.01)
    assert xm[1] == pytest.approx(0.5, abs=1e-3)


def _theorem1_error(period: float) -> float:
    """Speed channel: plant = the nominal model exactly, no disturbance, instant shaft.

    Returns the max deviation of the plant from the continuous reference model. The step is
    small enough (5 cm) that the shaft never saturates.
    """
    r = 0.05
    p = Remus100Params()
    nom = NominalModel.from_vehicle(p, ModelErrors(0.0, 0.0, 0.0, True))
    g = ChannelGains.from_frequency(1.5)
    rm = ReferenceModel(g, period)
    design = ChannelDesign(g)
    t_end = 6.0
    n = round(t_end / period)
    # continuous reference model for r = 1 m from rest, on a fine grid
    a = g.a_matrix

    def xm_true(t):
        return (scipy.linalg.expm(a * t) @ np.array([-r, 0.0]))[0] + r

    x = np.array([0.0, 0.0])  # s, u
    xm = (0.0, 0.0)
    err = 0.0
    for k in range(n):
        v, *_ = channel_pseudo_control(design, rm, xm, x[0], x[1], r, None)
        shaft, _vach = nom.invert_speed(x[1], v)

        def f(z, shaft=shaft):
            return np.array([z[1], nom.speed_accel(z[1], shaft)])

        h = period / 10
        for _ in range(10):  # accurate integration of the plant between samples
            k1 = f(x)
            k2 = f(x + 0.5 * h * k1)
            k3 = f(x + 0.5 * h * k2)
            k4 = f(x + h * k3)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        xm = rm.step(xm, r)
        err = max(err, abs(x[0] - xm_true((k + 1) * period)))
    return err


def test_theorem1_plant_follows_reference_model_error_falls_with_period():
    errs = [_theorem1_error(T) for T in (0.08, 0.04, 0.02)]
    assert errs[0] < 0.05 * 0.05
    # at least linear convergence in the controller period
    assert errs[1] <= 0.6 * errs[0]
    assert errs[2] <= 0.6 * errs[1]


def _element(n_centres=5, sat=2.0):
    rng = np.random.default_rng(0)
    centres = rng.normal(size=(n_centres, 5))
    return LSSVMElement(centres=centres, sigma=2.0, feature_mean=np.zeros(5),
                        feature_scale=np.ones(5), weights0=np.zeros(n_centres + 1),
                        v_saturation=sat, inputs="paper")


def test_constant_delta_is_learned_and_error_vanishes():
    """E' = A E + B (v_ad + Delta): the paper's law drives v_ad to -Delta, e to 0 (sign check)."""
    delta = 0.4
    g = ChannelGains.from_frequency(2.0)
    el = _element()
    design = ChannelDesign(g, el, PaperLaw(gamma=20.0, dead_zone=0.0, gains=g), 2.0)
    dt = 0.01
    rm = ReferenceModel(g, dt)
    x, xd = 0.0, 0.0
    xm = (0.0, 0.0)
    w = el.weights0.copy()
    es = []
    for _ in range(int(60 / dt)):
        v, vbar, vad, e, ed, beta = channel_pseudo_control(design, rm, xm, x, xd, 0.0, w)
        w, _ = adapt_channel(design, w, beta, e, ed, dt)
        acc = v + delta  # the plant: x'' = v + Delta
        x, xd = x + dt * xd + 0.5 * dt * dt * acc, xd + dt * acc
        xm = rm.step(xm, 0.0)
        es.append(e)
    assert abs(es[-1]) < 1e-3
    assert max(abs(e) for e in es[: int(2 / dt)]) > 0.02  # there was an error to remove
    assert vad == pytest.approx(-delta, abs=5e-3)
    # the opposite sign of the law diverges or does not converge
    bad = ChannelDesign(g, el, PaperLaw(gamma=20.0, dead_zone=0.0, gains=g), 2.0)
    w = el.weights0.copy()
    x, xd, xm = 0.0, 0.0, (0.0, 0.0)
    for _ in range(int(20 / dt)):
        v, vbar, vad, e, ed, beta = channel_pseudo_control(bad, rm, xm, x, xd, 0.0, w)
        w2, _ = adapt_channel(bad, w, beta, e, ed, dt)
        w = w - (w2 - w)  # reversed law
        acc = v + delta
        x, xd = x + dt * xd + 0.5 * dt * dt * acc, xd + dt * acc
        xm = rm.step(xm, 0.0)
        if not math.isfinite(x) or abs(x) > 10:
            break
    assert not (abs(e) < 1e-3)


def test_dead_zone_stops_adaptation():
    g = ChannelGains(4.0, 4.0)
    law = PaperLaw(1.0, 0.1, g)
    w = np.ones(3)
    w2, act = law.step(w, np.ones(3), 0.05, 0.05, w, type("C", (), {"dt": 0.1})())
    assert act == 0.0 and np.array_equal(w2, w)
    w3, act = law.step(w, np.ones(3), 0.5, 0.0, w, type("C", (), {"dt": 0.1})())
    p12 = lyapunov_p(g)[0, 1]
    assert act == 1.0 and np.allclose(w3, w - 1.0 * 0.1 * 0.5 * p12)


def test_nominal_inversion_round_trip_and_finite_at_rest():
    p = Remus100Params.paper_fins()
    nom = NominalModel.from_vehicle(p)
    for u in (0.5, 0.8, 1.0):  # inside the thrust limit
        for v in (-0.2, 0.0, 0.25):
            n, vach = nom.invert_speed(u, v)
            assert vach == pytest.approx(v, abs=1e-12)
            d, vach = nom.invert_heading(u, 0.0, 0.1, v * 0.3)
            assert abs(d) <= p.rudder_limit + 1e-15
    d, vach = nom.invert_heading(0.0, 0.0, 0.0, 1.0)
    assert math.isfinite(d) and abs(d) == pytest.approx(p.rudder_limit)
    assert vach == 0.0  # no authority at rest: the achieved pseudo-control says so


def test_model_errors_validation():
    with pytest.raises(ValueError, match="damping"):
        ModelErrors(damping=-1.5)
    with pytest.raises(ValueError, match="k_p"):
        ChannelGains(-1.0, 2.0)


def test_thrust_critical_ramp_rule():
    """On `paper` the ramp needs > 80 % of the thrust: with the rule the speed channel never
    throttles back below full thrust while behind the plan on the ramp, and the cruise error
    falls; with margin 0 it is the pure PD (which does throttle back)."""
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.control.controllers import LoopOptions
    from auvtrack.scenarios.config import load_scenario
    from auvtrack.simulation.scenario import vehicle_of

    n_max = vehicle_of(load_scenario("paper")).max_shaft_speed
    out = {}
    for margin in (0.2, 0.0):
        sc = load_scenario("paper", [f"controller.loop.thrust_critical_margin={margin}"])
        o = run_scenario(sc, controllers=("di-pd",))
        out[margin] = (o.results["di-pd"], o.metrics["di-pd"])
    for margin, (res, _) in out.items():
        t = res.time
        ramp = (t < sc.trajectory.cruise_speed_m_s / sc.trajectory.accel_m_s2) & \
            (res["e_along"] < 0.15)  # the plan accelerates from t = 0 for 7 s
        assert ramp.sum() > 50
        at_max = np.isclose(res["shaft_speed_cmd"][ramp], n_max, rtol=0, atol=1e-9)
        if margin > 0:
            assert at_max.all()
        else:
            assert not at_max.all()
    assert out[0.2][1]["rms_position_error_cruise_m"] < 0.7 * out[0.0][1]["rms_position_error_cruise_m"]
    for bad in ({"thrust_critical_margin": 1.0}, {"thrust_critical_margin": -0.1},
                {"thrust_critical_lead_m": -1.0}, {"thrust_critical_margin": float("nan")}):
        with pytest.raises(ValueError, match="controller.loop"):
            LoopOptions(**bad)
