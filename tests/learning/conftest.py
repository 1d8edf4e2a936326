"""Shared fixtures for the LS-SVM tests, including an independent dense reference.

The reference helpers are handed out as a fixture (not imported) so that the tests work under
any pytest import mode and never clash with other test folders' modules.
"""

import types

import numpy as np
import pytest
from threadpoolctl import threadpool_limits


def _rbf_reference(X, Z, sigma):
    """exp(-||x - z||^2 / (2 sigma^2)) from explicit differences (no expanded-norm trick)."""
    diff = X[:, None, :] - Z[None, :, :]
    return np.exp(-np.sum(diff**2, axis=-1) / (2.0 * sigma**2))


def _kkt_matrix(Omega, C):
    """Full (N+1) x (N+1) KKT matrix [[0, 1^T], [1, Omega + I/C]] of paper eq. (17)."""
    n = Omega.shape[0]
    H = np.zeros((n + 1, n + 1))
    H[0, 1:] = 1.0
    H[1:, 0] = 1.0
    H[1:, 1:] = Omega + np.eye(n) / C
    return H


def _kkt_rhs(y):
    """[0; Y] with Y as columns."""
    Y = y[:, None] if y.ndim == 1 else y
    return np.vstack((np.zeros((1, Y.shape[1])), Y))


@pytest.fixture(scope="session")
def ref():
    return types.SimpleNamespace(rbf=_rbf_reference, kkt_matrix=_kkt_matrix, kkt_rhs=_kkt_rhs)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def smooth_data(rng):
    """60 samples of a smooth 2-D function with a non-zero mean (so the bias matters)."""
    X = rng.uniform(-1.0, 1.0, (60, 2))
    y = 2.0 + np.sin(2.0 * X[:, 0]) * np.cos(X[:, 1]) + 0.05 * rng.standard_normal(60)
    return X, y


@pytest.fixture(autouse=True)
def _single_blas_thread():
    """Run each test with one BLAS thread.

    These tests use small matrices, where a second BLAS thread gains nothing; on a shared
    2-core machine, OpenBLAS threads waiting for a busy core made them up to 25x slower.
    """
    with threadpool_limits(limits=1, user_api="blas"):
        yield
