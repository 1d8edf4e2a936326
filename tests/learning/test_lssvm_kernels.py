import numpy as np
import pytest

from auvtrack.learning.kernels import (
    gram_lower,
    kernel_matrix,
    linear_kernel,
    poly_kernel,
    rbf_kernel,
)


def test_rbf_matches_explicit_differences(rng, ref):
    X = rng.normal(3.0, 2.0, (40, 3))  # offset on purpose: the fast path centres the data
    Z = rng.normal(3.0, 2.0, (25, 3))
    for sigma in (0.3, 1.0, 7.0):
        np.testing.assert_allclose(rbf_kernel(X, Z, sigma), ref.rbf(X, Z, sigma),
                                   rtol=1e-12, atol=1e-14)


def test_rbf_paper_eq19_value():
    # ||x - z||^2 = 25, 2 sigma^2 = 50: K = exp(-1/2), independent of the implementation.
    assert rbf_kernel([[0.0, 0.0]], [[3.0, 4.0]], sigma=5.0)[0, 0] == pytest.approx(np.exp(-0.5))


def test_linear_and_poly_match_definitions(rng):
    X, Z = rng.normal(size=(7, 4)), rng.normal(size=(5, 4))
    np.testing.assert_allclose(linear_kernel(X, Z), X @ Z.T, rtol=1e-14)
    np.testing.assert_allclose(poly_kernel(X, Z, degree=3, coef0=0.5), (X @ Z.T + 0.5) ** 3,
                               rtol=1e-13)


@pytest.mark.parametrize("kernel", ["rbf", "linear", "poly"])
@pytest.mark.parametrize("n", [1, 7, 1500])  # 1500 spans several row blocks
def test_gram_lower_is_lower_triangle_plus_ridge(rng, kernel, n):
    X = rng.normal(size=(n, 2))
    G = gram_lower(X, kernel, sigma=0.8, degree=2, coef0=1.0, ridge=0.25)
    full = kernel_matrix(X, X, kernel, 0.8, 2, 1.0) + 0.25 * np.eye(n)
    np.testing.assert_allclose(np.tril(G), np.tril(full), rtol=1e-12, atol=1e-14)
    assert not np.any(np.triu(G, k=1))  # the solver's layout relies on zeros above
    assert G.flags.c_contiguous


def test_kernel_matrix_writes_into_strided_view(rng, ref):
    X, Z = rng.normal(size=(6, 2)), rng.normal(size=(4, 2))
    out = np.zeros((6, 5))
    kernel_matrix(X, Z, "rbf", 1.0, out=out[:, 1:])
    np.testing.assert_allclose(out[:, 1:], ref.rbf(X, Z, 1.0), rtol=1e-13)
    assert not np.any(out[:, 0])


@pytest.mark.parametrize("sigma", [0.0, -1.0, np.nan, np.inf])
def test_rbf_rejects_bad_sigma(sigma):
    with pytest.raises(ValueError, match="sigma"):
        rbf_kernel([[0.0]], sigma=sigma)


def test_feature_mismatch_is_named():
    with pytest.raises(ValueError, match=r"X\.shape=\(1, 2\).*Z\.shape=\(1, 3\)"):
        linear_kernel([[0.0, 1.0]], [[0.0, 1.0, 2.0]])


def test_poly_rejects_negative_offset():
    with pytest.raises(ValueError, match="coef0"):
        poly_kernel([[1.0]], coef0=-1.0)
