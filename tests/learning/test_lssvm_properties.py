"""Laws that must hold for every input, checked with hypothesis."""

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from auvtrack.learning import LSSVR

SETTINGS = settings(max_examples=40, deadline=None)


@st.composite
def problems(draw):
    n = draw(st.integers(2, 25))
    d = draw(st.integers(1, 3))
    X = draw(arrays(np.float64, (n, d), elements=st.floats(-3.0, 3.0, width=64)))
    y = draw(arrays(np.float64, (n,), elements=st.floats(-10.0, 10.0, width=64)))
    # C <= 1e3 keeps cond(Omega + I/C) <= N C + 1, i.e. the well-conditioned regime.
    C = draw(st.floats(1e-2, 1e3))
    sigma = draw(st.floats(0.2, 5.0))
    return X, y, C, sigma


@SETTINGS
@given(problems())
def test_kkt_residual_is_small(ref, problem):
    X, y, C, sigma = problem
    assume(np.linalg.norm(y) > 1e-3)
    model = LSSVR(C=C, sigma=sigma).fit(X, y)
    H = ref.kkt_matrix(ref.rbf(X, X, sigma), C)
    rhs = ref.kkt_rhs(y)[:, 0]
    residual = np.linalg.norm(H @ model.weights_ - rhs) / np.linalg.norm(rhs)
    assert residual <= 1e-10


@SETTINGS
@given(problems(), st.randoms(use_true_random=False))
def test_predictions_invariant_under_permutation_of_training_samples(problem, random):
    X, y, C, sigma = problem
    perm = np.array(random.sample(range(X.shape[0]), X.shape[0]))
    X_new = np.linspace(-3.0, 3.0, 7 * X.shape[1]).reshape(7, X.shape[1])
    a = LSSVR(C=C, sigma=sigma).fit(X, y).predict(X_new)
    b = LSSVR(C=C, sigma=sigma).fit(X[perm], y[perm]).predict(X_new)
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * (1.0 + np.abs(y).max()))


@SETTINGS
@given(problems(), st.floats(-5.0, 5.0).filter(lambda a: abs(a) > 1e-2), st.floats(-100, 100))
def test_affine_change_of_target_carries_through(problem, scale, offset):
    # alpha is linear in y and b absorbs a constant: fit(a y + c) = a fit(y) + c, and LOO
    # residuals scale by a. (C is dimensionless: no retuning when y changes unit.)
    X, y, C, sigma = problem
    X_new = np.linspace(-3.0, 3.0, 5 * X.shape[1]).reshape(5, X.shape[1])
    base = LSSVR(C=C, sigma=sigma).fit(X, y)
    moved = LSSVR(C=C, sigma=sigma).fit(X, scale * y + offset)
    tol = 1e-8 * (abs(offset) + abs(scale) * (1.0 + np.abs(y).max()))
    np.testing.assert_allclose(moved.predict(X_new), scale * base.predict(X_new) + offset,
                               rtol=1e-8, atol=tol)
    np.testing.assert_allclose(moved.loo_residuals(), scale * base.loo_residuals(),
                               rtol=1e-6, atol=tol)
