"""Wave spectra and WMO sea-state presets, checked against closed forms and quadrature."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.optimize import minimize_scalar

from auvtrack.environment import (
    WMO_SEA_STATES,
    JonswapValidityWarning,
    WaveParams,
    jonswap,
    jonswap_validity_ratio,
    pierson_moskowitz,
    sea_state,
)


def _m0(spectrum, peak_omega):
    """Zeroth moment by adaptive quadrature, split at the peak where JONSWAP has its kink."""
    lo = quad(spectrum, 1e-6, peak_omega, limit=200)[0]
    hi = quad(spectrum, peak_omega, np.inf, limit=200)[0]
    return lo + hi


@settings(max_examples=25, deadline=None)
@given(hs=st.floats(0.05, 8.0), t0=st.floats(1.0, 15.0))
def test_pierson_moskowitz_m0_is_a_over_4b(hs, t0):
    # closed form of the integral: m0 = A/(4B) = 487/(4*1949) Hs^2 = 0.062468 Hs^2 (~Hs^2/16)
    m0 = _m0(lambda w: pierson_moskowitz(w, hs, t0), 2 * math.pi / t0)
    assert m0 == pytest.approx(487.0 / (4.0 * 1949.0) * hs**2, rel=1e-7)
    assert m0 == pytest.approx(hs**2 / 16.0, rel=6e-4)


def test_jonswap_m0_matches_hs_squared_over_16_within_normalisation_accuracy():
    hs, tp = 0.3, 2.5
    wp = 2 * math.pi / tp
    # gamma = 3.3: the (1 - 0.287 ln gamma) normalisation gives m0 0.19 % above Hs^2/16
    m0 = _m0(lambda w: jonswap(w, hs, tp, 3.3), wp)
    assert m0 == pytest.approx(hs**2 / 16.0, rel=5e-3)
    # over DNV's range 1..7 it drifts to -1.8 % at gamma = 7: the formula's own accuracy
    for gamma in (1.0, 2.0, 5.0, 7.0):
        m0 = _m0(lambda w, g=gamma: jonswap(w, hs, tp, g), wp)
        assert m0 == pytest.approx(hs**2 / 16.0, rel=2e-2), gamma


def test_jonswap_with_gamma_one_is_pierson_moskowitz():
    w = np.linspace(0.1, 12.0, 500)
    np.testing.assert_array_equal(jonswap(w, 0.5, 3.0, gamma=1.0), pierson_moskowitz(w, 0.5, 3.0))


@pytest.mark.parametrize("spectrum", ["pm", "jonswap"])
@pytest.mark.parametrize("tp", [2.5, 8.0])
def test_spectral_peak_is_at_the_requested_period(spectrum, tp):
    wp = 2 * math.pi / tp

    def s(w):
        return pierson_moskowitz(w, 1.0, tp) if spectrum == "pm" else jonswap(w, 1.0, tp)

    res = minimize_scalar(lambda w: -s(w), bounds=(0.5 * wp, 2 * wp), method="bounded",
                          options={"xatol": 1e-10 * wp})  # fmt: skip
    # the rounded ITTC constants put the PM peak at 6.2838/T0 instead of 2 pi/T0: 1e-4 relative
    assert res.x == pytest.approx(wp, rel=2e-4)
    assert 2 * math.pi / res.x == pytest.approx(tp, rel=2e-4)


def test_spectra_vanish_for_non_positive_frequency():
    w = np.array([-3.0, -1e-3, 0.0])
    np.testing.assert_array_equal(pierson_moskowitz(w, 1.0, 5.0), 0.0)
    np.testing.assert_array_equal(jonswap(w, 1.0, 5.0), 0.0)
    assert float(pierson_moskowitz(0.0, 1.0, 5.0)) == 0.0


def test_jonswap_outside_validity_band_warns_but_pm_does_not():
    # Tp/sqrt(Hs) = 6/0.548 = 11: a swell, far outside 3.6..5
    with pytest.warns(JonswapValidityWarning, match="outside its validity band"):
        WaveParams("jonswap", significant_height_m=0.3, peak_period_s=6.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        WaveParams("pierson-moskowitz", significant_height_m=0.3, peak_period_s=6.0)
        WaveParams("jonswap", significant_height_m=0.3, peak_period_s=2.5)


def test_jonswap_validity_band_matches_the_stated_period_range():
    # environment.md: for Hs = 0.3 m the band is a peak period of about 2.0 - 2.75 s
    assert 1.25 <= jonswap_validity_ratio(0.3, 2.75) < jonswap_validity_ratio(0.3, 2.0) <= 1.75
    assert jonswap_validity_ratio(0.3, 3.2) < 1.25


def test_wmo_table_is_contiguous_and_presets_are_inside_their_band():
    codes = [row.code for row in WMO_SEA_STATES]
    assert codes == list(range(7))
    for prev, row in zip(WMO_SEA_STATES[1:], WMO_SEA_STATES[2:], strict=False):
        assert prev.hs_max_m == row.hs_min_m
    expected_bands = [(0, 0), (0, 0.1), (0.1, 0.5), (0.5, 1.25), (1.25, 2.5), (2.5, 4), (4, 6)]
    assert [(r.hs_min_m, r.hs_max_m) for r in WMO_SEA_STATES] == expected_bands
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # every preset lies in JONSWAP's validity band
        for row in WMO_SEA_STATES[1:]:
            assert row.hs_min_m <= row.significant_height_m <= row.hs_max_m
            p = sea_state(row.code)
            assert p.spectrum == "jonswap"
            assert 1.25 <= jonswap_validity_ratio(p.significant_height_m, p.peak_period_s) <= 1.75


def test_sea_state_presets_and_overrides():
    p = sea_state(2)
    assert (p.significant_height_m, p.peak_period_s, p.gamma) == (0.3, 2.5, 3.3)
    assert sea_state(0).spectrum == "none"
    q = sea_state(3, direction_to_deg=60.0, n_components=50)
    assert (q.direction_to_deg, q.n_components, q.significant_height_m) == (60.0, 50, 0.875)


@pytest.mark.parametrize("code", [-1, 7, 2.0, True])
def test_sea_state_rejects_unknown_codes(code):
    with pytest.raises(ValueError, match=f"code must be .* got {code!r}"):
        sea_state(code)
