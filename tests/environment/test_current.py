"""Ocean current: constant and Gauss-Markov realisations, body-frame transformation."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvtrack.environment import (
    CurrentParams,
    CurrentRealisation,
    body_current,
    body_current_derivative,
    realise_current,
)

angles = st.floats(-4 * math.pi, 4 * math.pi)


def gm(**kwargs):
    base = {"speed_m_s": 0.2, "direction_to_deg": 60.0, "model": "gauss-markov"}
    return CurrentParams(**{**base, **kwargs})


@pytest.mark.parametrize("model", ["constant", "gauss-markov"])
def test_constant_current_is_exactly_constant_with_zero_acceleration(model):
    p = CurrentParams(speed_m_s=0.2, direction_to_deg=60.0, model=model)  # no noise
    c = realise_current(p, duration_s=100.0, dt_s=0.5)
    vn0, ve0 = 0.2 * math.cos(math.radians(60.0)), 0.2 * math.sin(math.radians(60.0))
    t = np.concatenate([np.linspace(-5.0, 110.0, 997), [0.0, 0.5, 100.0]])
    vn, ve = c.velocity_ned(t)
    an, ae = c.acceleration_ned(t)
    assert np.all(vn == vn0) and np.all(ve == ve0)
    assert np.all(an == 0.0) and np.all(ae == 0.0)
    for ti in (0.0, 33.3, 100.0, 250.0):  # scalar path
        assert c.velocity_ned(ti) == (vn0, ve0)
        assert c.acceleration_ned(ti) == (0.0, 0.0)


def test_grid_covers_the_duration():
    c = realise_current(CurrentParams(0.1), duration_s=10.05, dt_s=0.1)
    assert c.times[0] == 0.0 and c.times[-1] >= 10.05 - 1e-12
    assert c.times.size == 102 and c.dt_s == 0.1


def test_gauss_markov_stays_within_bounds_everywhere():
    p = gm(speed_noise_std=0.3, speed_time_constant_s=5.0, speed_min_m_s=0.1, speed_max_m_s=0.3,
           direction_noise_std_deg=30.0, direction_time_constant_s=5.0)  # fmt: skip
    c = realise_current(p, 2000.0, 0.5, np.random.default_rng(0))
    assert c.speed.min() == 0.1 and c.speed.max() == 0.3  # it does hit both bounds
    t = np.random.default_rng(1).uniform(0.0, 2000.0, 5000)
    speed = np.hypot(*c.velocity_ned(t))
    assert np.all(speed >= 0.1 - 1e-12) and np.all(speed <= 0.3 + 1e-12)


def test_gauss_markov_is_reproducible_with_a_seed():
    p = gm(speed_noise_std=0.05, direction_noise_std_deg=10.0, speed_time_constant_s=30.0)
    a = realise_current(p, 500.0, 1.0, np.random.default_rng(123))
    b = realise_current(p, 500.0, 1.0, np.random.default_rng(123))
    c = realise_current(p, 500.0, 1.0, np.random.default_rng(124))
    np.testing.assert_array_equal(a.speed, b.speed)
    np.testing.assert_array_equal(a.direction_to_rad, b.direction_to_rad)
    assert not np.array_equal(a.speed, c.speed)
    assert not np.array_equal(a.direction_to_rad, c.direction_to_rad)


def test_gauss_markov_sample_statistics_match_the_stationary_ou_values():
    tau, dt, n = 5.0, 1.0, 100_000
    sigma_v, sigma_b = 0.05, math.radians(8.0)
    p = CurrentParams(speed_m_s=1.0, direction_to_deg=60.0, model="gauss-markov",
                      speed_time_constant_s=tau, speed_noise_std=sigma_v,
                      direction_time_constant_s=tau, direction_noise_std_deg=8.0,
                      initial="stationary")  # fmt: skip
    c = realise_current(p, n * dt, dt, np.random.default_rng(2024))
    phi = math.exp(-dt / tau)
    # AR(1) sampling theory: sd(mean) = s sqrt((1+phi)/((1-phi) n)),
    # sd(var)/var = sqrt(2 (1+phi^2)/((1-phi^2) n)), sd(lag-1 corr) = sqrt((1-phi^2)/n)
    sd_mean = math.sqrt((1 + phi) / ((1 - phi) * n))
    sd_var = math.sqrt(2 * (1 + phi**2) / ((1 - phi**2) * n))
    sd_rho = math.sqrt((1 - phi**2) / n)
    for x, mean, sigma in (
        (c.speed, 1.0, sigma_v),
        (c.direction_to_rad, math.radians(60), sigma_b),
    ):
        assert abs(x.mean() - mean) < 5 * sigma * sd_mean
        assert abs(x.var() / sigma**2 - 1) < 5 * sd_var
        d = x - x.mean()
        rho1 = np.dot(d[1:], d[:-1]) / np.dot(d, d)
        assert abs(rho1 - phi) < 5 * sd_rho  # exact discretisation: e^{-dt/tau} for any dt


def test_exact_discretisation_is_independent_of_the_grid_step():
    # a coarse step must give the same stationary spread as a fine one (Euler would not)
    p = gm(speed_m_s=1.0, speed_noise_std=0.05, speed_time_constant_s=2.0, initial="stationary",
           speed_max_m_s=10.0)  # fmt: skip
    coarse = realise_current(p, 40_000.0, 4.0, np.random.default_rng(5))  # dt = 2 tau
    assert coarse.speed.std() == pytest.approx(0.05, rel=0.05)


def test_acceleration_is_the_derivative_of_velocity():
    p = gm(speed_noise_std=0.05, speed_time_constant_s=20.0, direction_noise_std_deg=20.0,
           direction_time_constant_s=20.0)  # fmt: skip
    c = realise_current(p, 200.0, 2.0, np.random.default_rng(8))
    t = np.random.default_rng(9).uniform(0.1, 199.9, 300)
    t = t[np.abs(t / 2.0 - np.round(t / 2.0)) > 1e-3]  # stay off the nodes' kinks
    h = 1e-6
    vp, vm = np.array(c.velocity_ned(t + h)), np.array(c.velocity_ned(t - h))
    np.testing.assert_allclose(np.array(c.acceleration_ned(t)), (vp - vm) / (2 * h), atol=1e-7)
    sample = c.at(t)
    np.testing.assert_allclose(np.hypot(sample.v_north, sample.v_east), sample.speed)
    # between nodes speed and direction are the linear interpolants of the node values
    np.testing.assert_allclose(sample.speed, np.interp(t, c.times, c.speed))
    np.testing.assert_allclose(sample.direction_to_rad, np.interp(t, c.times, c.direction_to_rad))
    # scalar and vector paths agree
    for ti in t[:20]:
        vec_v = [float(v[0]) for v in c.velocity_ned(np.array([ti]))]
        vec_a = [float(a[0]) for a in c.acceleration_ned(np.array([ti]))]
        assert c.velocity_ned(float(ti)) == pytest.approx(vec_v, rel=1e-14)
        assert c.acceleration_ned(float(ti)) == pytest.approx(vec_a, rel=1e-14)


def test_direction_convention_is_toward():
    c = realise_current(CurrentParams(0.3, direction_to_deg=90.0), 1.0, 1.0)
    vn, ve = c.velocity_ned(0.5)
    assert vn == pytest.approx(0.0, abs=1e-15) and ve == pytest.approx(0.3)  # flows east


@settings(max_examples=50, deadline=None)
@given(speed=st.floats(0.0, 3.0), beta=angles, psi=angles)
def test_body_current_is_speed_times_cos_sin_of_relative_angle(speed, beta, psi):
    u_c, v_c = body_current(speed * math.cos(beta), speed * math.sin(beta), psi)
    assert u_c == pytest.approx(speed * math.cos(beta - psi), abs=1e-12)
    assert v_c == pytest.approx(speed * math.sin(beta - psi), abs=1e-12)


def test_body_current_derivative_matches_finite_differences():
    p = gm(speed_noise_std=0.05, speed_time_constant_s=10.0, direction_noise_std_deg=15.0,
           direction_time_constant_s=10.0)  # fmt: skip
    c = realise_current(p, 100.0, 1.0, np.random.default_rng(3))
    psi0, r = 0.3, 0.29  # a turning vehicle: psi(t) = psi0 + r t

    def nu_c(t):
        return np.array(body_current(*c.velocity_ned(t), psi0 + r * t))

    for t in (10.3, 47.61, 88.2):
        s = c.at(t)
        got = body_current_derivative(s.v_north, s.v_east, s.a_north, s.a_east, psi0 + r * t, r)
        h = 1e-6
        np.testing.assert_allclose(got, (nu_c(t + h) - nu_c(t - h)) / (2 * h), atol=1e-7)
    # constant NED current: Fossen's nu_c_dot = [r v_c, -r u_c]
    u_c, v_c = body_current(0.1, 0.2, 0.5)
    assert body_current_derivative(0.1, 0.2, 0.0, 0.0, 0.5, r) == pytest.approx((r * v_c, -r * u_c))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"speed_m_s": -1.0}, "speed_m_s must be >= 0, got -1.0"),
        ({"model": "markov"}, "model must be one of .* got 'markov'"),
        ({"speed_time_constant_s": 0.0}, "speed_time_constant_s must be > 0, got 0.0"),
        ({"direction_time_constant_s": -5.0}, "direction_time_constant_s must be > 0, got -5.0"),
        ({"speed_noise_std": -0.1}, "speed_noise_std must be >= 0, got -0.1"),
        ({"direction_noise_std_deg": -1.0}, "direction_noise_std_deg must be >= 0, got -1.0"),
        ({"speed_max_m_s": 0.1}, r"speed_m_s must lie in .* got 0.2"),
        ({"speed_min_m_s": 0.5, "speed_max_m_s": 0.4}, "speed_max_m_s must be >= .* got 0.4"),
        ({"direction_to_deg": math.inf}, "direction_to_deg must be a finite number, got inf"),
        ({"speed_m_s": "fast"}, "speed_m_s must be a finite number, got 'fast'"),
        ({"initial": "random"}, "initial must be one of .* got 'random'"),
    ],
)
def test_current_params_validation_names_field_and_value(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gm(**kwargs)


def test_realise_current_validation():
    p = gm(speed_noise_std=0.05)
    with pytest.raises(ValueError, match="rng must be a numpy.random.Generator"):
        realise_current(p, 10.0, 1.0)
    with pytest.raises(ValueError, match="duration_s must be > 0, got 0.0"):
        realise_current(p, 0.0, 1.0, np.random.default_rng(0))
    with pytest.raises(ValueError, match="dt_s must be > 0, got -1.0"):
        realise_current(p, 10.0, -1.0, np.random.default_rng(0))
    with pytest.raises(TypeError, match="params must be a CurrentParams"):
        realise_current({"speed_m_s": 0.2}, 10.0, 1.0)
    with pytest.raises(ValueError, match="uniform grid"):
        CurrentRealisation(np.array([0.0, 1.0, 3.0]), np.zeros(3), np.zeros(3))
    c = realise_current(CurrentParams(0.2), 10.0, 1.0)
    with pytest.raises(ValueError):
        c.speed[0] = 1.0  # read-only arrays
