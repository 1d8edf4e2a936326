import numpy as np
import pytest
from sklearn.linear_model import Ridge
from sklearn.utils.estimator_checks import parametrize_with_checks

from auvtrack.learning import LSSVR, FixedSizeLSSVR
from auvtrack.learning.kernels import kernel_matrix


def relative_residual(H, z, rhs):
    return np.linalg.norm(H @ z - rhs) / np.linalg.norm(rhs)


@pytest.mark.parametrize(
    "params",
    [
        dict(kernel="rbf", C=10.0, sigma=0.7),
        dict(kernel="rbf", C=1e3, sigma=0.2),
        dict(kernel="linear", C=5.0),
        dict(kernel="poly", C=2.0, degree=2, coef0=1.0),
    ],
)
def test_kkt_system_residual_and_dense_reference(smooth_data, ref, params):
    X, y = smooth_data
    model = LSSVR(**params).fit(X, y)
    Omega = (
        ref.rbf(X, X, params["sigma"])
        if params["kernel"] == "rbf"
        else kernel_matrix(X, X, params["kernel"], 1.0, params.get("degree", 3),
                           params.get("coef0", 1.0))
    )
    H = ref.kkt_matrix(Omega, params["C"])
    rhs = ref.kkt_rhs(y)[:, 0]
    z = np.concatenate(([model.intercept_], model.alpha_))
    assert relative_residual(H, z, rhs) <= 1e-10
    np.testing.assert_allclose(model.weights_, z)
    dense = np.linalg.solve(H, rhs)
    np.testing.assert_allclose(z, dense, rtol=1e-9, atol=1e-9 * np.abs(dense).max())


def test_first_kkt_row_sum_alpha_is_zero(smooth_data):
    X, y = smooth_data
    model = LSSVR(C=100.0, sigma=0.5).fit(X, y)
    assert abs(model.alpha_.sum()) <= 1e-10 * np.abs(model.alpha_).sum()


def test_multi_output_equals_one_output_at_a_time(smooth_data, ref):
    X, y = smooth_data
    Y = np.column_stack((y, np.cos(3.0 * X[:, 1]), -5.0 * y + 1.0))
    multi = LSSVR(C=20.0, sigma=0.6).fit(X, Y)
    assert multi.alpha_.shape == (60, 3)
    assert multi.intercept_.shape == (3,)
    assert multi.weights_.shape == (61, 3)
    H = ref.kkt_matrix(ref.rbf(X, X, 0.6), 20.0)
    assert relative_residual(H, multi.weights_, ref.kkt_rhs(Y)) <= 1e-10
    X_new = np.random.default_rng(1).uniform(-1, 1, (15, 2))
    for j in range(3):
        single = LSSVR(C=20.0, sigma=0.6).fit(X, Y[:, j])
        np.testing.assert_allclose(multi.alpha_[:, j], single.alpha_, rtol=1e-12, atol=1e-12)
        assert multi.intercept_[j] == pytest.approx(single.intercept_, rel=1e-12)
        np.testing.assert_allclose(multi.predict(X_new)[:, j], single.predict(X_new),
                                   rtol=1e-12)


def test_attribute_shapes_and_types_for_1d_target(smooth_data):
    X, y = smooth_data
    model = LSSVR().fit(X, y)
    assert model.support_vectors_.shape == (60, 2)
    assert model.alpha_.shape == (60,)
    assert isinstance(model.intercept_, float)
    assert model.weights_.shape == (61,)
    assert model.weights_[0] == model.intercept_
    assert model.n_features_in_ == 2


def test_kernel_vector_matches_eq20_and_predict(smooth_data, ref):
    X, y = smooth_data
    model = LSSVR(C=50.0, sigma=0.4).fit(X, y)
    x = np.array([0.1, -0.3])
    beta = model.kernel_vector(x)
    assert beta.shape == (61,)
    assert beta[0] == 1.0
    np.testing.assert_allclose(beta[1:], ref.rbf(X, x[None, :], 0.4)[:, 0], rtol=1e-12)
    X_new = np.random.default_rng(2).uniform(-1, 1, (9, 2))
    B = model.kernel_vector(X_new)
    assert B.shape == (9, 61)
    np.testing.assert_allclose(model.predict(X_new), B @ model.weights_, rtol=1e-13)
    assert model.predict(x[None, :])[0] == pytest.approx(beta @ model.weights_, rel=1e-13)


def test_loo_residuals_equal_brute_force_refits(smooth_data):
    X, y = smooth_data
    Y = np.column_stack((y, X[:, 0] ** 2))
    model = LSSVR(C=30.0, sigma=0.5).fit(X, Y)
    loo = model.loo_residuals()
    assert loo.shape == Y.shape
    brute = np.empty_like(Y)
    for i in range(X.shape[0]):
        keep = np.arange(X.shape[0]) != i
        refit = LSSVR(C=30.0, sigma=0.5).fit(X[keep], Y[keep])
        brute[i] = Y[i] - refit.predict(X[i : i + 1])[0]
    np.testing.assert_allclose(loo, brute, rtol=1e-8, atol=1e-8)
    single = LSSVR(C=30.0, sigma=0.5).fit(X, y).loo_residuals()
    assert single.shape == (60,)
    np.testing.assert_allclose(single, brute[:, 0], rtol=1e-8, atol=1e-8)


def test_linear_kernel_equals_ridge_with_free_intercept(smooth_data):
    # The LS-SVM primal (eq. 15) with phi(x) = x is ridge regression with an unpenalised bias.
    X, y = smooth_data
    model = LSSVR(kernel="linear", C=4.0).fit(X, y)
    ridge = Ridge(alpha=1.0 / 4.0, fit_intercept=True, solver="cholesky").fit(X, y)
    np.testing.assert_allclose(model.alpha_ @ X, ridge.coef_, rtol=1e-10)
    assert model.intercept_ == pytest.approx(ridge.intercept_, rel=1e-12)


def test_refit_resets_loo_cache(smooth_data):
    X, y = smooth_data
    model = LSSVR(C=10.0, sigma=0.5).fit(X, y)
    first = model.loo_residuals()
    model.set_params(C=0.1).fit(X, y)
    assert not np.allclose(model.loo_residuals(), first)


# --- bad input -------------------------------------------------------------------------------

X_OK = np.array([[0.0, 1.0], [1.0, 0.0], [2.0, 2.0]])
Y_OK = np.array([0.0, 1.0, 2.0])


@pytest.mark.parametrize(
    "params, match",
    [
        (dict(C=0.0), r"C=0\.0"),
        (dict(C=-1.0), r"C=-1\.0"),
        (dict(C=np.inf), r"C=inf"),
        (dict(sigma=0.0), r"sigma=0\.0"),
        (dict(sigma=-2.0), r"sigma=-2\.0"),
        (dict(sigma=np.nan), r"sigma=nan"),
        (dict(kernel="cubic"), r"kernel='cubic'"),
        (dict(kernel="poly", degree=0), r"degree=0"),
        (dict(kernel="poly", degree=2.5), r"degree=2\.5"),
        (dict(kernel="poly", coef0=-1.0), r"coef0=-1\.0"),
    ],
)
def test_bad_hyper_parameters_raise_naming_them(params, match):
    with pytest.raises(ValueError, match=match):
        LSSVR(**params).fit(X_OK, Y_OK)


@pytest.mark.parametrize(
    "X, y, match",
    [
        ([[0.0, np.nan], [1.0, 0.0], [2.0, 2.0]], Y_OK, r"X contains NaN"),
        ([[0.0, np.inf], [1.0, 0.0], [2.0, 2.0]], Y_OK, r"X contains infinity"),
        (X_OK, [0.0, np.nan, 1.0], r"y contains NaN"),
        (X_OK, [0.0, -np.inf, 1.0], r"y contains infinity"),
        (X_OK, [0.0, 1.0], r"3 in X and 2 in y"),
        (X_OK[:1], Y_OK[:1], r"1 sample\(s\)"),
        (X_OK[:0], Y_OK[:0], r"0 sample\(s\)"),
    ],
)
def test_bad_data_raises_naming_it(X, y, match):
    with pytest.raises(ValueError, match=match):
        LSSVR().fit(X, y)


def test_predict_with_wrong_number_of_features_raises():
    model = LSSVR().fit(X_OK, Y_OK)
    with pytest.raises(ValueError, match="3 features"):
        model.predict(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="3 features"):
        model.kernel_vector(np.zeros(3))
    with pytest.raises(ValueError, match="NaN"):
        model.kernel_vector([np.nan, 0.0])


def test_init_only_stores():
    model = LSSVR(C=-1.0, sigma="nonsense")  # validated in fit, as scikit-learn requires
    assert model.get_params()["sigma"] == "nonsense"


@parametrize_with_checks(
    [
        LSSVR(),
        LSSVR(kernel="linear"),
        LSSVR(kernel="poly", degree=2),
        FixedSizeLSSVR(random_state=0),
    ]
)
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)


def test_fitted_model_does_not_alias_the_training_array(smooth_data):
    X, y = smooth_data
    X, X0 = X.copy(), X.copy()
    model = LSSVR(C=10.0, sigma=0.5).fit(X, y)
    before = model.predict(X0)
    X += 1.0  # the caller reuses its buffer
    np.testing.assert_array_equal(model.support_vectors_, X0)
    np.testing.assert_array_equal(model.predict(X0), before)
