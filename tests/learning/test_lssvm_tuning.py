import numpy as np
import pytest
from sklearn.compose import TransformedTargetRegressor
from sklearn.kernel_ridge import KernelRidge
from sklearn.model_selection import GridSearchCV
from sklearn.preprocessing import StandardScaler

from auvtrack.learning import LSSVR, tune
from auvtrack.learning.tuning import default_Cs, default_sigmas, median_pairwise_distance

SIGMAS = np.array([0.1, 0.3, 1.0, 3.0])
CS = np.array([1e-2, 1.0, 1e2, 1e4])


def known_function(X):
    return 1.5 + np.sin(3.0 * X[:, 0]) * np.exp(-X[:, 1] ** 2)


@pytest.fixture
def problem(rng):
    X = rng.uniform(-1.0, 1.0, (70, 2))
    return X, known_function(X) + 0.05 * rng.standard_normal(70)


@pytest.mark.parametrize("cv", ["loo", 4])
def test_eigen_path_equals_direct_cholesky_path(problem, cv):
    X, y = problem
    fast_model, fast = tune(X, y, SIGMAS, CS, cv=cv, method="eigen")
    slow_model, slow = tune(X, y, SIGMAS, CS, cv=cv, method="direct")
    np.testing.assert_array_equal(fast[["sigma", "C"]].to_numpy(), slow[["sigma", "C"]].to_numpy())
    np.testing.assert_allclose(fast["error"], slow["error"], rtol=1e-6)
    assert (fast_model.C, fast_model.sigma) == (slow_model.C, slow_model.sigma)


def test_eigen_path_multi_output(problem):
    X, y = problem
    Y = np.column_stack((y, X[:, 0] ** 3))
    _, fast = tune(X, Y, SIGMAS, CS, method="eigen")
    _, slow = tune(X, Y, SIGMAS, CS, method="direct")
    np.testing.assert_allclose(fast["error"], slow["error"], rtol=1e-6)


def test_table_lists_every_pair_and_the_chosen_model_minimises_it(problem):
    X, y = problem
    model, table = tune(X, y, SIGMAS, CS)
    assert list(table.columns) == ["sigma", "C", "error"]
    assert len(table) == SIGMAS.size * CS.size
    np.testing.assert_array_equal(table["sigma"], np.repeat(SIGMAS, CS.size))
    np.testing.assert_array_equal(table["C"], np.tile(CS, SIGMAS.size))
    best = table.loc[table["error"].idxmin()]
    assert (model.C, model.sigma) == (best["C"], best["sigma"])
    # The table's error is the mean squared LOO residual of the refitted model.
    assert np.mean(model.loo_residuals() ** 2) == pytest.approx(best["error"], rel=1e-8)
    assert isinstance(model, LSSVR) and model.alpha_.shape == (70,)


def test_tune_picks_a_sensible_model_on_a_known_function(rng):
    X = rng.uniform(-1.0, 1.0, (200, 2))
    y = known_function(X) + 0.05 * rng.standard_normal(200)
    model, _ = tune(X, y)  # default grids
    X_test = rng.uniform(-1.0, 1.0, (500, 2))
    rmse = np.sqrt(np.mean((model.predict(X_test) - known_function(X_test)) ** 2))
    # Noise std is 0.05: a good fit is well under it, a bad (sigma, C) is several times over.
    assert rmse < 0.03
    worst, _ = tune(X, y, sigmas=[3.0], Cs=[1e-2])
    assert np.sqrt(np.mean((worst.predict(X_test) - known_function(X_test)) ** 2)) > 5 * rmse


def test_tune_matches_or_beats_gridsearch_kernel_ridge(rng):
    n = 400
    X = rng.uniform(-1.0, 1.0, (n, 2))
    y = known_function(X) + 0.1 * rng.standard_normal(n)
    X_test = rng.uniform(-1.0, 1.0, (2000, 2))
    y_test = known_function(X_test) + 0.1 * rng.standard_normal(2000)
    # The default 10 x 10 grid for both; benchmarks/lssvm.py repeats this at N = 2000.
    sigmas, Cs = default_sigmas(X), default_Cs()
    model, _ = tune(X, y, sigmas, Cs)
    # KernelRidge has no bias: centre y inside each fold so that it is not handicapped.
    grid = GridSearchCV(
        TransformedTargetRegressor(
            regressor=KernelRidge(kernel="rbf"), transformer=StandardScaler(with_std=False)
        ),
        {"regressor__alpha": list(1.0 / Cs), "regressor__gamma": list(0.5 / sigmas**2)},
        cv=5,
        scoring="neg_mean_squared_error",
    ).fit(X, y)
    mse_lssvr = np.mean((model.predict(X_test) - y_test) ** 2)
    mse_kr = np.mean((grid.predict(X_test) - y_test) ** 2)
    # "Matches" allows 0.5 %: the two searches use different CV (LOO vs 5-fold) and the two
    # models differ by the bias term, so equal-quality choices differ in the last digits.
    assert mse_lssvr <= 1.005 * mse_kr


def test_default_grids():
    X = np.array([[0.0], [1.0], [3.0]])
    assert median_pairwise_distance(X) == 2.0
    s = default_sigmas(X)
    assert s.size == 10
    np.testing.assert_allclose([s[0], s[-1]], [0.1, 10.0])
    np.testing.assert_allclose(np.diff(np.log(s)), np.log(s[1] / s[0]))
    np.testing.assert_allclose(default_Cs()[[0, -1]], [1e-2, 1e4])
    # All samples equal: the median distance is 0 and the unit scale is used instead.
    np.testing.assert_allclose(default_sigmas(np.zeros((4, 2)), n=2), [0.05, 5.0])


def test_kfold_is_deterministic_and_depends_on_the_split(problem):
    X, y = problem
    _, a = tune(X, y, SIGMAS, CS, cv=5, random_state=3)
    _, b = tune(X, y, SIGMAS, CS, cv=5, random_state=3)
    _, c = tune(X, y, SIGMAS, CS, cv=5, random_state=4)
    np.testing.assert_array_equal(a["error"], b["error"])
    assert not np.allclose(a["error"], c["error"])


def test_kfold_with_n_folds_is_leave_one_out(problem):
    X, y = problem
    _, loo = tune(X, y, SIGMAS, CS, cv="loo")
    _, nfold = tune(X, y, SIGMAS, CS, cv=X.shape[0])
    np.testing.assert_allclose(nfold["error"], loo["error"], rtol=1e-8)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(sigmas=[]), r"sigmas=\[\]"),
        (dict(sigmas=[1.0, -1.0]), r"sigmas=\[1\.0, -1\.0\]"),
        (dict(sigmas=[np.nan]), r"sigmas"),
        (dict(sigmas=[[1.0, 2.0]]), r"sigmas"),
        (dict(sigmas="wide"), r"sigmas='wide'"),
        (dict(Cs=[0.0, 1.0]), r"Cs=\[0\.0, 1\.0\]"),
        (dict(Cs=[np.inf]), r"Cs"),
        (dict(cv=1), r"cv=1"),
        (dict(cv=71), r"cv=71"),
        (dict(cv="kfold"), r"cv='kfold'"),
        (dict(cv=True), r"cv=True"),
        (dict(method="lu"), r"method='lu'"),
    ],
)
def test_bad_grids_and_options_raise(problem, kwargs, match):
    X, y = problem
    with pytest.raises(ValueError, match=match):
        tune(X, y, **kwargs)


def test_tune_validates_data(problem):
    X, y = problem
    with pytest.raises(ValueError, match="70 in X and 69 in y"):
        tune(X, y[:-1])
    with pytest.raises(ValueError, match="NaN"):
        tune(np.where(X > 0.9, np.nan, X), y)
