import numpy as np
import pytest

from auvtrack.learning import LSSVR, FixedSizeLSSVR


@pytest.mark.parametrize("multi", [False, True])
def test_all_samples_as_landmarks_reproduce_lssvr(smooth_data, multi):
    # With m = N, Phi Phi^T = K_nm K_mm^{-1} K_mn = Omega: the primal ridge in Nystroem features
    # is the same optimisation problem as the LS-SVM (eq. 15), so the models must coincide.
    X, y = smooth_data
    if multi:
        y = np.column_stack((y, X[:, 1] ** 2))
    exact = LSSVR(C=10.0, sigma=0.8).fit(X, y)
    fixed = FixedSizeLSSVR(n_components=X.shape[0], C=10.0, sigma=0.8).fit(X, y)
    assert fixed.n_components_ == X.shape[0]
    X_new = np.random.default_rng(7).uniform(-1.0, 1.0, (40, 2))
    np.testing.assert_allclose(fixed.predict(X_new), exact.predict(X_new), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fixed.intercept_, exact.intercept_, rtol=1e-8)


def test_well_conditioned_landmarks_reproduce_lssvr_weights(smooth_data):
    # alpha itself is unique only if no eigen-direction of K_mm is cut off (sigma = 0.8 above
    # leaves K_mm numerically singular: alpha then differs along directions K maps to ~0, and
    # only the predictions agree). A narrow kernel keeps K_mm well conditioned.
    X, y = smooth_data
    exact = LSSVR(C=10.0, sigma=0.15).fit(X, y)
    fixed = FixedSizeLSSVR(n_components=X.shape[0], C=10.0, sigma=0.15).fit(X, y)
    assert fixed.coef_.shape == (X.shape[0],)  # nothing cut off
    np.testing.assert_allclose(fixed.weights_, exact.weights_, rtol=1e-8, atol=1e-10)


def test_more_components_than_samples_uses_all_samples(smooth_data):
    X, y = smooth_data
    fixed = FixedSizeLSSVR(n_components=10_000, C=3.0, sigma=0.5).fit(X, y)
    assert fixed.n_components_ == 60
    np.testing.assert_array_equal(fixed.support_vectors_, X)


def test_subset_of_landmarks_approximates_the_exact_model(rng):
    X = rng.uniform(-1.0, 1.0, (600, 2))
    y = np.sin(2.0 * X[:, 0]) * np.cos(X[:, 1])
    exact = LSSVR(C=100.0, sigma=0.6).fit(X, y)
    fixed = FixedSizeLSSVR(n_components=80, C=100.0, sigma=0.6, random_state=0).fit(X, y)
    X_new = rng.uniform(-1.0, 1.0, (200, 2))
    gap = np.abs(fixed.predict(X_new) - exact.predict(X_new)).max()
    assert gap < 1e-3
    assert fixed.support_vectors_.shape == (80, 2)


def test_predict_equals_kernel_vector_times_weights(smooth_data):
    X, y = smooth_data
    fixed = FixedSizeLSSVR(n_components=20, C=5.0, sigma=0.7, random_state=1).fit(X, y)
    X_new = np.random.default_rng(3).uniform(-1.0, 1.0, (11, 2))
    beta = fixed.kernel_vector(X_new)
    assert beta.shape == (11, 21)
    assert fixed.weights_.shape == (21,)
    np.testing.assert_allclose(fixed.predict(X_new), beta @ fixed.weights_, rtol=1e-12)
    assert fixed.kernel_vector(X_new[0]).shape == (21,)


def test_random_state_determines_the_landmarks(smooth_data):
    X, y = smooth_data
    a = FixedSizeLSSVR(n_components=15, random_state=5).fit(X, y)
    b = FixedSizeLSSVR(n_components=15, random_state=5).fit(X, y)
    c = FixedSizeLSSVR(n_components=15, random_state=6).fit(X, y)
    np.testing.assert_array_equal(a.support_vectors_, b.support_vectors_)
    np.testing.assert_array_equal(a.weights_, b.weights_)
    assert not np.array_equal(a.support_vectors_, c.support_vectors_)
    assert FixedSizeLSSVR(random_state=5).random_state == 5  # fit does not alter the parameter


@pytest.mark.parametrize(
    "params, match",
    [
        (dict(n_components=0), r"n_components=0"),
        (dict(n_components=2.5), r"n_components=2\.5"),
        (dict(C=-1.0), r"C=-1\.0"),
        (dict(sigma=0.0), r"sigma=0\.0"),
    ],
)
def test_bad_parameters_raise(smooth_data, params, match):
    X, y = smooth_data
    with pytest.raises(ValueError, match=match):
        FixedSizeLSSVR(**params).fit(X, y)


def test_one_hundred_thousand_samples_fit(rng):
    # Memory is O(m^2 + chunk * m); the exact solver would need an 80 GB Gram matrix here.
    # Its speed is measured in benchmarks/lssvm.py, not asserted in the suite.
    n = 100_000
    X = rng.uniform(-1.0, 1.0, (n, 3))
    truth = np.sin(2.0 * X[:, 0]) * X[:, 1] + 0.3 * X[:, 2] ** 2
    y = truth + 0.1 * rng.standard_normal(n)
    model = FixedSizeLSSVR(n_components=300, C=10.0, sigma=0.7, random_state=0).fit(X, y)
    X_test = rng.uniform(-1.0, 1.0, (5000, 3))
    truth_test = np.sin(2.0 * X_test[:, 0]) * X_test[:, 1] + 0.3 * X_test[:, 2] ** 2
    rmse = np.sqrt(np.mean((model.predict(X_test) - truth_test) ** 2))
    assert rmse < 0.01  # noise std 0.1: the 100k samples average it away
