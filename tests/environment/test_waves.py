"""Wave generator, kinematics and hull loads, against closed forms derived in the tests."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats
from scipy.integrate import quad

from auvtrack.environment import (
    GRAVITY,
    WATER_DENSITY,
    WaveField,
    WaveParams,
    cylinder_strips,
    encounter_frequency,
    realise_waves,
)

REMUS_LENGTH_M = 1.33  # Prestero 2001 (remus100.md)
REMUS_DIAMETER_M = 0.191

PAPER_SEA = WaveParams("jonswap", significant_height_m=0.3, peak_period_s=2.5, n_components=200)


# --------------------------------------------------------------------------------------------
# Generator
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("spectrum", ["jonswap", "pierson-moskowitz"])
def test_significant_height_from_a_long_record_matches_the_request(seed, spectrum):
    params = WaveParams(spectrum, significant_height_m=0.3, peak_period_s=2.5, n_components=200)
    field = realise_waves(params, np.random.default_rng(seed))
    t = np.arange(0.0, 3600.0, 0.1)  # an hour: ~1400 peak periods
    zeta = field.elevation(t, 12.0, -7.0)
    hs_record = 4.0 * np.std(zeta)
    assert hs_record == pytest.approx(0.3, rel=0.05)
    # and the record agrees with the realised components' own variance (ergodicity)
    assert hs_record == pytest.approx(field.significant_height_m, rel=0.02)


def test_frequencies_are_drawn_inside_their_bins_not_on_a_grid():
    field = realise_waves(PAPER_SEA, np.random.default_rng(3))
    lo, hi = PAPER_SEA.omega_band()
    edges = np.linspace(lo, hi, PAPER_SEA.n_components + 1)
    assert np.all(field.omega >= edges[:-1]) and np.all(field.omega < edges[1:])
    d_omega = np.diff(field.omega)
    assert d_omega.std() > 0.1 * d_omega.mean()  # not equally spaced: no repeat period
    centres = 0.5 * (edges[:-1] + edges[1:])
    np.testing.assert_allclose(
        field.amplitude, np.sqrt(2 * PAPER_SEA.spectral_density(field.omega) * np.diff(edges))
    )
    assert not np.allclose(field.omega, centres)
    np.testing.assert_allclose(field.wavenumber, field.omega**2 / GRAVITY)
    assert np.all((field.phase >= 0) & (field.phase < 2 * math.pi))


def test_same_seed_gives_a_bit_identical_field_and_loads():
    p = WaveParams("jonswap", 0.5, 3.2, direction_to_deg=30.0, spreading="cos2")
    a = realise_waves(p, np.random.default_rng(42))
    b = realise_waves(p, np.random.default_rng(42))
    for name in ("omega", "amplitude", "wavenumber", "phase", "direction_rad"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    sx, sv = cylinder_strips(REMUS_LENGTH_M, REMUS_DIAMETER_M)
    for t in (0.0, 1.234, 100.0):
        np.testing.assert_array_equal(
            a.loads(t, 3.0, -2.0, 0.4, 2.0, sx, sv), b.loads(t, 3.0, -2.0, 0.4, 2.0, sx, sv)
        )


def test_different_seeds_give_different_waves():
    a = realise_waves(PAPER_SEA, np.random.default_rng(1))
    b = realise_waves(PAPER_SEA, np.random.default_rng(2))
    assert not np.array_equal(a.phase, b.phase)
    t = np.linspace(0.0, 60.0, 601)
    za, zb = a.elevation(t), b.elevation(t)
    assert np.corrcoef(za, zb)[0, 1] < 0.5
    assert np.max(np.abs(za - zb)) > 0.1


def test_still_water_needs_no_rng_and_gives_nothing():
    for p in (WaveParams(), WaveParams("jonswap", 0.0, 2.5)):
        field = realise_waves(p)
        assert field.n_components == 0
        assert field.elevation(3.0, 1.0, 2.0) == 0.0
        sx, sv = cylinder_strips(1.0, 0.2)
        np.testing.assert_array_equal(field.loads(1.0, 0, 0, 0, 2.0, sx, sv), np.zeros(3))


def test_cos2_spreading_draws_directions_from_the_cos2_law():
    p = WaveParams("jonswap", 0.3, 2.5, direction_to_deg=60.0, n_components=4000,
                   spreading="cos2")  # fmt: skip
    field = realise_waves(p, np.random.default_rng(7))
    offset = field.direction_rad - math.radians(60.0)
    assert np.all(np.abs(offset) <= math.pi / 2)

    def cdf(x):  # integral of (2/pi) cos^2 on [-pi/2, x], written independently
        x = np.clip(x, -math.pi / 2, math.pi / 2)
        return np.array([quad(lambda s: 2 / math.pi * math.cos(s) ** 2, -math.pi / 2, xi)[0]
                         for xi in np.atleast_1d(x)])  # fmt: skip

    sample = np.sort(offset)[::20]  # 200 points keep the quadrature-based CDF cheap
    assert stats.kstest(sample, cdf).pvalue > 1e-3
    # spreading does not change the energy
    long_crested = realise_waves(
        WaveParams("jonswap", 0.3, 2.5, n_components=4000), np.random.default_rng(7)
    )
    np.testing.assert_array_equal(field.amplitude, long_crested.amplitude)
    np.testing.assert_array_equal(long_crested.direction_rad, 0.0)


# --------------------------------------------------------------------------------------------
# Kinematics
# --------------------------------------------------------------------------------------------
def test_regular_wave_travels_toward_its_direction_at_the_phase_speed():
    beta = math.radians(60.0)
    f = WaveField.regular(0.2, 3.0, direction_to_deg=60.0, phase_rad=0.3)
    c = f.omega[0] / f.wavenumber[0]  # deep water: g T / (2 pi)
    assert c == pytest.approx(GRAVITY * 3.0 / (2 * math.pi))
    t, tau = 1.7, 0.9
    x, y = 4.0, -3.0
    z_here = f.elevation(t, x, y)
    z_moved = f.elevation(t + tau, x + c * tau * math.cos(beta), y + c * tau * math.sin(beta))
    assert z_moved == pytest.approx(z_here, abs=1e-12)
    assert f.elevation(t + tau, x, y) != pytest.approx(z_here, abs=1e-3)


def test_orbital_velocity_is_forward_under_a_crest_and_acceleration_is_its_derivative():
    f = WaveField.regular(0.2, 2.5, direction_to_deg=135.0)
    un, ue = f.orbital_velocity(0.0, 0.0, 0.0, 1.0)  # theta = 0: crest above
    assert f.elevation(0.0) == pytest.approx(0.2)
    beta = math.radians(135.0)
    speed = math.hypot(un, ue)
    assert un == pytest.approx(speed * math.cos(beta)) and ue == pytest.approx(
        speed * math.sin(beta)
    )
    # acceleration = d/dt velocity, checked by central differences on an irregular field
    field = realise_waves(
        WaveParams("jonswap", 0.5, 3.2, spreading="cos2"), np.random.default_rng(5)
    )
    t = np.linspace(0.0, 20.0, 57)
    h = 1e-4
    up = np.array(field.orbital_velocity(t + h, 2.0, 1.0, 1.5))
    um = np.array(field.orbital_velocity(t - h, 2.0, 1.0, 1.5))
    a = np.array(field.orbital_acceleration(t, 2.0, 1.0, 1.5))
    np.testing.assert_allclose(a, (up - um) / (2 * h), atol=1e-6)


@pytest.mark.parametrize("period_s,depth_m", [(2.5, 2.0), (2.5, 5.0), (4.0, 1.0), (1.5, 0.0)])
def test_acceleration_amplitude_decays_as_exp_minus_kz(period_s, depth_m):
    amp = 0.15
    f = WaveField.regular(amp, period_s, direction_to_deg=20.0)
    omega = 2 * math.pi / period_s
    k = omega**2 / GRAVITY
    # a(theta) = -omega^2 A e^{-kz} sin(theta): read at theta = pi/2 and theta = 0
    quarter = period_s / 4
    a1 = np.hypot(*f.orbital_acceleration(quarter, 0.0, 0.0, depth_m))
    a0 = np.hypot(*f.orbital_acceleration(0.0, 0.0, 0.0, depth_m))
    assert math.hypot(a1, a0) == pytest.approx(omega**2 * amp * math.exp(-k * depth_m), rel=1e-12)
    assert a0 == pytest.approx(0.0, abs=1e-12)


def test_a_2_5_s_wave_keeps_about_a_third_at_2_m_and_almost_nothing_at_5_m():
    f = WaveField.regular(0.15, 2.5)
    t = np.linspace(0.0, 2.5, 2001)
    surface = np.max(np.abs(f.orbital_acceleration(t, 0.0, 0.0, 0.0)[0]))
    at2 = np.max(np.abs(f.orbital_acceleration(t, 0.0, 0.0, 2.0)[0]))
    at5 = np.max(np.abs(f.orbital_acceleration(t, 0.0, 0.0, 5.0)[0]))
    assert 0.25 < at2 / surface < 0.35  # e^{-0.644 * 2} = 0.276
    assert at5 / surface < 0.05  # e^{-0.644 * 5} = 0.040


# --------------------------------------------------------------------------------------------
# Loads
# --------------------------------------------------------------------------------------------
def closed_form_cylinder_loads(amp, period, beta, phi, t, x_n, y_e, psi, depth, length, diameter,
                               ca=1.0, ca_axial=0.03, rho=WATER_DENSITY):  # fmt: skip
    """Regular wave on a uniform cylinder centred on the body origin, integrated analytically.

    a(s) = -w^2 A e^{-kz} sin(theta0 - kappa s) along beta, kappa = k cos(beta - psi), so with
    h = L/2:  int cos(kappa s) ds = L sin(kappa h)/(kappa h),
              int s sin(kappa s) ds = 2 (sin(kappa h)/kappa^2 - h cos(kappa h)/kappa).
    """
    omega = 2 * math.pi / period
    k = omega**2 / GRAVITY
    theta0 = omega * t - k * (x_n * math.cos(beta) + y_e * math.sin(beta)) + phi
    alpha = beta - psi
    kappa = k * math.cos(alpha)
    h = length / 2
    area = math.pi * diameter**2 / 4
    acc = omega**2 * amp * math.exp(-k * depth)
    if abs(kappa * h) < 1e-6:
        i0, i1 = length, 2 * kappa * h**3 / 3
    else:
        i0 = length * math.sin(kappa * h) / (kappa * h)
        i1 = 2 * (math.sin(kappa * h) / kappa**2 - h * math.cos(kappa * h) / kappa)
    x = -rho * (1 + ca_axial) * area * acc * math.cos(alpha) * math.sin(theta0) * i0
    y = -rho * (1 + ca) * area * acc * math.sin(alpha) * math.sin(theta0) * i0
    n = rho * (1 + ca) * area * acc * math.sin(alpha) * math.cos(theta0) * i1
    return np.array([x, y, n])


@settings(max_examples=60, deadline=None)
@given(
    beta=st.floats(-math.pi, math.pi),
    psi=st.floats(-math.pi, math.pi),
    period=st.floats(0.8, 8.0),
    depth=st.floats(0.0, 5.0),
    t=st.floats(0.0, 200.0),
    x_n=st.floats(-50.0, 50.0),
    y_e=st.floats(-50.0, 50.0),
    phi=st.floats(0.0, 2 * math.pi),
)
def test_strip_loads_match_the_closed_form_for_a_regular_wave_on_a_cylinder(
    beta, psi, period, depth, t, x_n, y_e, phi
):
    amp, length, diameter = 0.2, REMUS_LENGTH_M, REMUS_DIAMETER_M
    f = WaveField.regular(amp, period, direction_to_deg=math.degrees(beta), phase_rad=phi)
    sx, sv = cylinder_strips(length, diameter, 400)
    got = f.loads(t, x_n, y_e, psi, depth, sx, sv)
    want = closed_form_cylinder_loads(amp, period, beta, phi, t, x_n, y_e, psi, depth, length,
                                      diameter)  # fmt: skip
    omega = 2 * math.pi / period
    scale = (WATER_DENSITY * 2 * np.sum(sv) * omega**2 * amp
             * math.exp(-(omega**2 / GRAVITY) * depth))  # fmt: skip
    np.testing.assert_allclose(got[:2], want[:2], rtol=0, atol=1e-4 * scale)
    np.testing.assert_allclose(got[2], want[2], rtol=0, atol=1e-4 * scale * length)


def test_closed_form_has_the_sinc_factor_visible():
    # a 1 s wave (lambda = 1.56 m) at 45 deg: kappa L / 2 = 1.89, the hull spans most of an
    # apparent wavelength and the sway force per volume halves against a short body's
    f = WaveField.regular(0.1, 1.0, direction_to_deg=45.0, phase_rad=math.pi / 2)
    sx, sv = cylinder_strips(REMUS_LENGTH_M, REMUS_DIAMETER_M, 400)
    short_sx, short_sv = cylinder_strips(0.01, REMUS_DIAMETER_M, 4)
    y_long = f.loads(0.0, 0, 0, 0, 0.5, sx, sv)[1] / np.sum(sv)
    y_short = f.loads(0.0, 0, 0, 0, 0.5, short_sx, short_sv)[1] / np.sum(short_sv)
    k = (2 * math.pi) ** 2 / GRAVITY
    arg = k * math.cos(math.pi / 4) * REMUS_LENGTH_M / 2
    assert y_long / y_short == pytest.approx(math.sin(arg) / arg, rel=1e-4)
    assert 0.45 < y_long / y_short < 0.55


def test_head_seas_give_no_sway_and_beam_seas_give_no_surge():
    field = realise_waves(PAPER_SEA, np.random.default_rng(11))  # waves travel toward north
    sx, sv = cylinder_strips(REMUS_LENGTH_M, REMUS_DIAMETER_M)
    t = np.linspace(0.0, 30.0, 301)
    head = np.array([field.loads(ti, 0.0, 0.0, math.pi, 2.0, sx, sv) for ti in t])  # heading S
    beam = np.array([field.loads(ti, 0.0, 0.0, math.pi / 2, 2.0, sx, sv) for ti in t])  # E
    assert np.max(np.abs(head[:, 0])) > 1.0  # a real surge force
    np.testing.assert_allclose(head[:, 1:], 0.0, atol=1e-9)
    assert np.max(np.abs(beam[:, 1])) > 1.0
    np.testing.assert_allclose(beam[:, 0], 0.0, atol=1e-9)
    # a body symmetric fore-aft has no yaw moment in pure beam seas (every strip in phase)
    np.testing.assert_allclose(beam[:, 2], 0.0, atol=1e-9)


def test_loads_equal_the_strip_sum_of_the_water_acceleration():
    """The fast kernel against the field's own kinematics at the strips' NED positions."""
    field = realise_waves(WaveParams("jonswap", 0.5, 3.2, direction_to_deg=70.0, spreading="cos2"),
                          np.random.default_rng(9))  # fmt: skip
    sx = np.array([-0.6, -0.2, 0.1, 0.55])
    sv = np.array([0.004, 0.011, 0.012, 0.006])
    t, x_n, y_e, psi, depth = 12.3, 40.0, -15.0, 0.7, 1.8
    an, ae = field.orbital_acceleration(
        t, x_n + sx * math.cos(psi), y_e + sx * math.sin(psi), depth
    )
    ax = an * math.cos(psi) + ae * math.sin(psi)
    ay = -an * math.sin(psi) + ae * math.cos(psi)
    ca, cax, rho = 0.9, 0.05, 1020.0
    want = [rho * (1 + cax) * np.sum(sv * ax), rho * (1 + ca) * np.sum(sv * ay),
            rho * (1 + ca) * np.sum(sx * sv * ay)]  # fmt: skip
    got = field.loads(t, x_n, y_e, psi, depth, sx, sv, added_mass_coefficient=ca,
                      axial_added_mass_coefficient=cax, rho=rho)  # fmt: skip
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_remus_sway_force_is_tens_of_newtons_at_hs_0_5_m_and_2_m_depth():
    sx, sv = cylinder_strips(REMUS_LENGTH_M, REMUS_DIAMETER_M)
    p = WaveParams("jonswap", 0.5, 3.2, direction_to_deg=90.0)  # beam seas for heading north
    field = realise_waves(p, np.random.default_rng(4))
    t = np.arange(0.0, 600.0, 0.1)
    y2 = np.array([field.loads(ti, 0.0, 0.0, 0.0, 2.0, sx, sv)[1] for ti in t])
    y5 = np.array([field.loads(ti, 0.0, 0.0, 0.0, 5.0, sx, sv)[1] for ti in t])
    significant_amplitude = 2.0 * y2.std()  # like Hs/2 for the elevation
    assert 10.0 < significant_amplitude < 100.0  # measured ~32 N
    assert 20.0 < np.max(np.abs(y2)) < 150.0
    assert y5.std() < 0.4 * y2.std()  # depth matters a lot
    # regular wave of height Hs at Tp, by hand: rho (1+1) V w^2 (Hs/2) e^{-kz} = 34.3 N
    w = 2 * math.pi / 3.2
    by_hand = (
        WATER_DENSITY
        * 2
        * (math.pi / 4 * 0.191**2 * 1.33)
        * w**2
        * 0.25
        * math.exp(-(w**2 / GRAVITY) * 2.0)
    )
    assert by_hand == pytest.approx(34.3, abs=0.1)
    regular = WaveField.regular(0.25, 3.2, direction_to_deg=90.0, phase_rad=math.pi / 2)
    assert -regular.loads(0.0, 0, 0, 0, 2.0, sx, sv)[1] == pytest.approx(by_hand, rel=1e-3)


def test_loads_kernel_equals_the_strip_sum_written_out():
    """The compiled kernel (rotation recurrence along uniform strips, series sin/cos) against
    the strip sum evaluated term by term with NumPy's sin, here in the test."""
    field = realise_waves(PAPER_SEA, np.random.default_rng(0))
    sx, sv = cylinder_strips(REMUS_LENGTH_M, REMUS_DIAMETER_M, 20)
    t, xn, ye, psi, depth = 1.3, 2.0, -1.0, 0.4, 2.0
    k = field.omega**2 / GRAVITY
    g = -(field.omega**2) * field.amplitude * np.exp(-k * depth)
    beta = field.direction_rad
    kx, ky = k * np.cos(beta), k * np.sin(beta)
    # strip j at NED (xn + x_j cos psi, ye + x_j sin psi)
    pn = xn + sx[None, :] * math.cos(psi)
    pe = ye + sx[None, :] * math.sin(psi)
    sin_t = np.sin(field.omega[:, None] * t - kx[:, None] * pn - ky[:, None] * pe
                   + field.phase[:, None])
    acc_n = (g[:, None] * np.cos(beta)[:, None] * sin_t) @ sv  # sum_j V_j a_north,j
    acc_e = (g[:, None] * np.sin(beta)[:, None] * sin_t) @ sv
    ax = acc_n.sum() * math.cos(psi) + acc_e.sum() * math.sin(psi)
    ay_j = ((g[:, None] * np.sin(beta - psi)[:, None]) * sin_t) * sv[None, :]
    expect = [WATER_DENSITY * 1.03 * ax, WATER_DENSITY * 2.0 * ay_j.sum(),
              WATER_DENSITY * 2.0 * (ay_j * sx[None, :]).sum()]
    got = field.loads(t, xn, ye, psi, depth, sx, sv, 1.0, 0.03)
    np.testing.assert_allclose(got, expect, rtol=1e-10, atol=1e-9 * np.abs(expect).max())


# --------------------------------------------------------------------------------------------
# Encounter frequency
# --------------------------------------------------------------------------------------------
def test_encounter_frequency_closed_forms():
    w, u = 2.0, 1.5
    assert encounter_frequency(w, u, math.pi / 2) == pytest.approx(w, abs=1e-12)  # beam
    assert encounter_frequency(w, 0.0, 0.3) == w
    assert encounter_frequency(w, u, math.pi) == pytest.approx(w + w**2 * u / GRAVITY)  # head
    assert encounter_frequency(w, u, 0.0) == pytest.approx(w - w**2 * u / GRAVITY)  # following
    # riding a wave at its phase speed g/omega: it looks frozen
    assert encounter_frequency(w, GRAVITY / w, 0.0) == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(
        encounter_frequency(np.array([1.0, 2.0]), u, math.pi),
        [1 + u / GRAVITY, 2 + 4 * u / GRAVITY],
    )


def test_a_moving_hull_feels_the_encounter_frequency():
    # head seas: waves travel south, the vehicle heads north at U; its surge force is a
    # sinusoid at omega_e = omega + k U
    u, period = 1.4, 2.5
    f = WaveField.regular(0.15, period, direction_to_deg=180.0, phase_rad=0.4)
    sx, sv = cylinder_strips(REMUS_LENGTH_M, REMUS_DIAMETER_M)
    t = np.linspace(0.0, 20.0, 401)
    x = np.array([f.loads(ti, u * ti, 0.0, 0.0, 2.0, sx, sv)[0] for ti in t])
    omega_e = encounter_frequency(2 * math.pi / period, u, math.pi)
    basis = np.column_stack([np.sin(omega_e * t), np.cos(omega_e * t)])
    coef, *_ = np.linalg.lstsq(basis, x, rcond=None)
    np.testing.assert_allclose(basis @ coef, x, atol=1e-9 * np.max(np.abs(x)))


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"spectrum": "bretschneider"}, "spectrum must be one of .* got 'bretschneider'"),
        ({"significant_height_m": -0.3}, "significant_height_m must be >= 0, got -0.3"),
        ({"peak_period_s": 0.0}, "peak_period_s must be > 0, got 0.0"),
        ({"gamma": 0.5}, r"gamma must lie in \[1, 7\], got 0.5"),
        ({"n_components": 0}, "n_components must be >= 1, got 0"),
        ({"n_components": 10.5}, "n_components must be an integer, got 10.5"),
        ({"omega_min": -1.0}, "omega_min must be > 0, got -1.0"),
        ({"omega_min": 5.0, "omega_max": 2.0}, "omega_max must be > omega_min=5.0, got 2.0"),
        ({"spreading": "cos4"}, "spreading must be one of .* got 'cos4'"),
        ({"direction_to_deg": math.nan}, "direction_to_deg must be a finite number, got nan"),
        (
            {"spectrum": "none", "significant_height_m": 0.3},
            "must be 0 with spectrum='none', got 0.3",
        ),
    ],
)
def test_wave_params_validation_names_field_and_value(kwargs, match):
    base = {"spectrum": "jonswap", "significant_height_m": 0.3, "peak_period_s": 2.5}
    with pytest.raises(ValueError, match=match):
        WaveParams(**{**base, **kwargs})


def test_field_and_loads_validation():
    f = WaveField.regular(0.1, 2.0)
    sx, sv = cylinder_strips(1.0, 0.2)
    with pytest.raises(ValueError, match="depth must be >= 0 .* got -1.0"):
        f.loads(0.0, 0.0, 0.0, 0.0, -1.0, sx, sv)
    with pytest.raises(ValueError, match="same length"):
        f.loads(0.0, 0.0, 0.0, 0.0, 1.0, sx, sv[:-1])
    with pytest.raises(ValueError, match="depth must be >= 0"):
        f.orbital_acceleration(0.0, 0.0, 0.0, -0.5)
    with pytest.raises(ValueError, match="omega must be > 0"):
        WaveField([0.0], [0.1], [0.0], [0.0])
    with pytest.raises(ValueError, match="amplitude must have 1 elements"):
        WaveField([1.0], [0.1, 0.2], [0.0], [0.0])
    with pytest.raises(ValueError, match="period_s must be > 0, got -2.0"):
        WaveField.regular(0.1, -2.0)
    with pytest.raises(ValueError, match="rng must be a numpy.random.Generator"):
        realise_waves(PAPER_SEA)
    with pytest.raises(TypeError, match="params must be a WaveParams"):
        realise_waves({"spectrum": "jonswap"}, np.random.default_rng(0))
    with pytest.raises(ValueError, match="n_strips must be an integer >= 1, got 0"):
        cylinder_strips(1.0, 0.2, 0)
    with pytest.raises(ValueError, match="diameter_m must be > 0, got 0.0"):
        cylinder_strips(1.0, 0.0)


def test_field_arrays_are_read_only():
    f = realise_waves(PAPER_SEA, np.random.default_rng(0))
    with pytest.raises(ValueError):
        f.phase[0] = 1.0
