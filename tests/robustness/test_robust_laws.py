"""Properties of the robust adaptation laws (auvtrack.control.robust_laws)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvtrack.control.adaptive import AdaptationContext, PaperLaw
from auvtrack.control.reference_model import ChannelGains
from auvtrack.control.robust_laws import (
    PAPER_OPTIONS,
    EModLaw,
    ProjectionLaw,
    RobustLaw,
    SigmaModLaw,
    SmoothDeadZone,
    build_law,
    dead_zone_mu,
)

G = ChannelGains.from_frequency(3.0, 1.0)
CTX = AdaptationContext(dt=0.05)
finite = st.floats(-10, 10, allow_nan=False)


def _pb(g):
    # closed form of P (shared/reference/adaptive-law.md), independent of lyapunov_p
    kp, kd = g.k_p, g.k_d
    return 1.0 / (2 * kp), (1 + 1 / kp) / (2 * kd)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), e=finite, ed=finite, dz=st.floats(0, 0.5))
def test_robust_law_with_options_off_is_bit_identical_to_paper_law(seed, e, ed, dz):
    rng = np.random.default_rng(seed)
    w, beta, w0 = rng.normal(size=7) * 50, rng.random(7), rng.normal(size=7)
    paper = PaperLaw(0.7, dz, G)
    robust = RobustLaw(0.7, dz, G, **PAPER_OPTIONS)
    a, act_a = paper.step(w, beta, e, ed, w0, CTX)
    b, act_b = robust.step(w, beta, e, ed, w0, CTX)
    assert np.array_equal(a, b) and act_a == act_b
    # and the factory's "paper" is PaperLaw itself
    assert isinstance(build_law("paper", 0.7, dz, G, sigma=5.0), PaperLaw)


def test_paper_law_gradient_matches_closed_form_p():
    w, beta = np.zeros(3), np.array([1.0, 0.5, 0.25])
    p12, p22 = _pb(G)
    e, ed = 0.3, -0.1
    w1, _ = RobustLaw(2.0, 0.0, G, **PAPER_OPTIONS).step(w, beta, e, ed, w, CTX)
    np.testing.assert_allclose(w1, -2.0 * 0.05 * (p12 * e + p22 * ed) * beta, rtol=1e-12)


@pytest.mark.parametrize("gamma,sigma,dt", [(1.0, 0.1, 0.05), (3.0, 0.5, 0.01)])
def test_sigma_mod_with_zero_beta_decays_toward_w0_at_rate_gamma_sigma(gamma, sigma, dt):
    law = SigmaModLaw(gamma, 0.0, G, sigma=sigma)
    w0 = np.array([1.0, -2.0, 3.0])
    w = w0 + np.array([4.0, 5.0, -6.0])
    ctx = AdaptationContext(dt=dt)
    n = 400
    for _ in range(n):
        w, act = law.step(w, np.zeros(3), 0.5, 0.0, w0, ctx)
        assert act == 1.0
    # forward Euler of W' = -gamma sigma (W - W0): exactly (1 - gamma sigma dt)^n ...
    np.testing.assert_allclose(w - w0, (1 - gamma * sigma * dt) ** n * np.array([4.0, 5.0, -6.0]),
                               rtol=1e-10)
    # ... which is the continuous rate exp(-gamma sigma t) to O(dt)
    np.testing.assert_allclose(w - w0, np.exp(-gamma * sigma * n * dt) * np.array([4, 5, -6.0]),
                               rtol=gamma * sigma * dt * gamma * sigma * n * dt)


def test_emod_leakage_scales_with_abs_epb():
    law = EModLaw(1.0, 0.0, G, kappa=2.0)
    w0, w = np.zeros(2), np.array([1.0, 1.0])
    p12, p22 = _pb(G)
    for e in (0.2, -0.2):
        w1, _ = law.step(w, np.zeros(2), e, 0.0, w0, CTX)
        np.testing.assert_allclose(w1, w * (1 - 0.05 * 2.0 * abs(p12 * e)), rtol=1e-12)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), radius=st.floats(0.1, 20), eps=st.floats(0.01, 1.0),
       gamma=st.floats(0.1, 1e4), ellipsoid=st.booleans())
def test_projection_never_leaves_the_ball(seed, radius, eps, gamma, ellipsoid):
    rng = np.random.default_rng(seed)
    n = 6
    scale = tuple(rng.uniform(0.2, 5.0, n)) if ellipsoid else None
    law = ProjectionLaw(gamma, 0.0, G, projection_radius=radius, projection_epsilon=eps,
                        projection_scale=scale)
    w0 = rng.normal(size=n)
    w = w0.copy()
    d = 1.0 if scale is None else 1.0 / np.asarray(scale)
    for _ in range(200):
        e, ed = rng.normal(size=2) * 2
        w, _ = law.step(w, rng.random(n) * 3, e, ed, w0, CTX)
        assert np.linalg.norm((w - w0) * d) <= radius * (1 + 1e-12)


def test_projection_inactive_inside_the_inner_ball():
    law = ProjectionLaw(1.0, 0.0, G, projection_radius=10.0, projection_epsilon=0.1)
    free = RobustLaw(1.0, 0.0, G, **PAPER_OPTIONS)
    w0, w, beta = np.zeros(3), np.array([1.0, 0, 0]), np.ones(3)
    assert np.array_equal(law.step(w, beta, 0.1, 0.1, w0, CTX)[0],
                          free.step(w, beta, 0.1, 0.1, w0, CTX)[0])


def test_projection_keeps_inward_updates_in_the_boundary_layer():
    law = ProjectionLaw(1.0, 0.0, G, projection_radius=1.0, projection_epsilon=0.5)
    w0 = np.zeros(2)
    w = np.array([0.95, 0.0])  # inside the layer: f > 0
    # e > 0 gives dW along -beta: beta = (1, 0) moves inward, untouched
    w1, _ = law.step(w, np.array([1.0, 0.0]), 0.5, 0.0, w0, CTX)
    free = RobustLaw(1.0, 0.0, G, **PAPER_OPTIONS)
    np.testing.assert_allclose(w1, free.step(w, np.array([1.0, 0.0]), 0.5, 0.0, w0, CTX)[0])
    # outward update: its radial component is reduced
    w2, _ = law.step(w, np.array([-1.0, 0.0]), 0.5, 0.0, w0, CTX)
    free = free.step(w, np.array([-1.0, 0.0]), 0.5, 0.0, w0, CTX)[0]
    assert w[0] < w2[0] < free[0]


@pytest.mark.parametrize("norm,expected", [(0.0, 0.0), (0.1, 0.0), (0.15, 0.5), (0.2, 1.0),
                                           (0.5, 1.0)])
def test_smooth_dead_zone_values(norm, expected):
    # e0 = 0.2, delta = 0.5: 0 up to 0.1, linear to 1 at 0.2
    assert dead_zone_mu(norm, 0.2, 0.5) == pytest.approx(expected)
    law = SmoothDeadZone(PaperLaw(1.0, 0.2, G), delta=0.5)
    w, act = law.step(np.zeros(2), np.ones(2), norm, 0.0, np.zeros(2), CTX)
    assert act == pytest.approx(expected)
    p12 = _pb(G)[0]
    np.testing.assert_allclose(w, -0.05 * expected * p12 * norm * np.ones(2), atol=1e-15)


def test_smooth_dead_zone_option_equals_wrapper():
    a = RobustLaw(1.0, 0.2, G, base="sigma", sigma=0.3, smooth_dead_zone_delta=0.25)
    b = SmoothDeadZone(RobustLaw(1.0, 0.2, G, base="sigma", sigma=0.3), delta=0.25)
    rng = np.random.default_rng(3)
    for _ in range(20):
        w, beta, w0 = rng.normal(size=4), rng.random(4), rng.normal(size=4)
        e, ed = rng.normal(size=2) * 0.2
        ra, rb = a.step(w, beta, e, ed, w0, CTX), b.step(w, beta, e, ed, w0, CTX)
        assert np.array_equal(ra[0], rb[0]) and ra[1] == rb[1]


@pytest.mark.parametrize("law", [
    RobustLaw(1.0, 0.0, G, freeze_when_saturated=True),
    SigmaModLaw(1.0, 0.0, G, freeze_when_saturated=True),
    EModLaw(1.0, 0.0, G, freeze_when_saturated=True),
    ProjectionLaw(1.0, 0.0, G, projection_radius=1.0, freeze_when_saturated=True),
    SmoothDeadZone(RobustLaw(1.0, 0.1, G, freeze_when_saturated=True)),
])
def test_frozen_while_saturated(law):
    w, beta, w0 = np.array([1.0, 2.0]), np.ones(2), np.zeros(2)
    w1, act = law.step(w, beta, 1.0, 1.0, w0, AdaptationContext(0.05, saturated=True))
    assert act == 0.0 and np.array_equal(w1, w)
    w2, act2 = law.step(w, beta, 1.0, 1.0, w0, AdaptationContext(0.05, saturated=False))
    assert act2 > 0 and not np.array_equal(w2, w)


@pytest.mark.parametrize("kwargs,needle", [
    (dict(gamma=0.0), "gamma"), (dict(gamma=math.nan), "gamma"), (dict(dead_zone=-1), "dead_zone"),
    (dict(base="l2"), "base"), (dict(sigma=-1), "sigma"), (dict(projection_radius=0), "radius"),
    (dict(projection_epsilon=0), "epsilon"), (dict(smooth_dead_zone_delta=1.0), "delta"),
    (dict(projection_scale=(1.0, -1.0)), "projection_scale"),
])
def test_invalid_parameters_are_rejected_by_name(kwargs, needle):
    args = dict(gamma=1.0, dead_zone=0.0, gains=G) | kwargs
    with pytest.raises(ValueError, match=needle):
        RobustLaw(**args)


def test_build_law_names():
    for name, cls in (("sigma", SigmaModLaw), ("emod", EModLaw), ("projection", ProjectionLaw),
                      ("robust", RobustLaw)):
        law = build_law(name, 1.0, 0.02, G, projection_radius=5.0)
        assert type(law) is cls and law.name == name
    with pytest.raises(ValueError, match="law"):
        build_law("bogus", 1.0, 0.02, G)
    with pytest.raises(TypeError, match="sigmaa"):
        build_law("sigma", 1.0, 0.02, G, sigmaa=0.1)


def test_each_law_defaults_to_its_own_parameters():
    # a law not told otherwise: the paper's is eq. 23, the robust one the soak's combination,
    # each single remedy only its own leakage or projection
    assert not PaperLaw(1.0, 0.02, G).freeze_when_saturated
    r = RobustLaw(1.0, 0.02, G)
    assert (r.base, r.sigma, r.projection_radius, r.smooth_dead_zone_delta,
            r.freeze_when_saturated) == ("sigma", 0.01, 10.0, 0.5, True)
    assert not SigmaModLaw(1.0, 0.02, G).projects and not EModLaw(1.0, 0.02, G).projects
    assert ProjectionLaw(1.0, 0.02, G).base == "none"
    # the smooth dead zone wraps a PaperLaw as that law, not with the robust defaults
    wrapped = SmoothDeadZone(PaperLaw(1.0, 0.02, G)).law
    assert (wrapped.base, wrapped.projects, wrapped.freeze_when_saturated) == ("none", False,
                                                                                False)
