"""Least-squares support vector regression (Suykens), paper eq. (14)-(20).

The LS-SVM of the paper solves, for N samples (x_i, y_i), the KKT system of eq. (17)::

    [ 0   1^T         ] [ b     ]   [ 0 ]
    [ 1   Omega + I/C ] [ alpha ] = [ Y ],      Omega_ij = K(x_i, x_j),

and predicts with eq. (18) y(x) = sum_i alpha_i K(x_i, x) + b, which eq. (20) writes as
y(x) = W^T beta(x) with W = [b, alpha_1, ..., alpha_N] and beta(x) = [1, K(x_1, x), ...].

The bordered matrix is indefinite, so it is not factorised as a whole. Its lower-right block
A = Omega + I/C is symmetric positive definite: one Cholesky factorisation A = U^T U, two
right-hand sides A [eta, nu] = [Y, 1] and the (scalar) Schur complement s = 1^T nu give
b = 1^T eta / s and alpha = eta - nu b.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import LinAlgError, cho_factor, cho_solve
from scipy.linalg.lapack import dtrtri
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils import check_X_y
from sklearn.utils.validation import check_is_fitted, validate_data

from .kernels import check_kernel_params, check_positive, gram_lower, kernel_matrix
from .threads import blas_threads_for

__all__ = ["LSSVR"]

# Rows of X per block in predict / kernel_vector: bounds the temporary kernel block to a few
# tens of MiB whatever the size of the batch.
_PREDICT_ROWS_ELEMENTS = 1 << 22


def _n_rows(a):
    """Number of samples of an array-like, or None when it cannot be told without converting."""
    shape = getattr(a, "shape", None)
    if shape is not None:
        return shape[0] if len(shape) else None
    try:
        return len(a)
    except TypeError:
        return None


def check_same_length(X, y):
    """Raise ValueError naming X and y when their numbers of samples differ.

    scikit-learn's own message ("inconsistent numbers of samples: [10, 9]") does not say which
    argument is which, so the public entry points check this first.

    Examples
    --------
    >>> check_same_length([[0.0], [1.0]], [0.0, 1.0])
    """
    if y is None:
        return
    nx, ny = _n_rows(X), _n_rows(y)
    if nx is not None and ny is not None and nx != ny:
        raise ValueError(
            f"X and y must have the same number of samples, got {nx} in X and {ny} in y"
        )


def bias_kernel_vector(est, x):
    """[1, K(c_1, x), ..., K(c_N, x)] over a fitted estimator's ``support_vectors_``, for one
    sample (1-D) or a batch (2-D); shared by :class:`LSSVR` and ``FixedSizeLSSVR``."""
    check_is_fitted(est)
    single = np.ndim(x) == 1
    if single:
        x = np.asarray(x)[None, :]
    X = validate_data(est, x, reset=False, dtype=np.float64)
    out = np.empty((X.shape[0], est.support_vectors_.shape[0] + 1))
    out[:, 0] = 1.0
    kernel_matrix(X, est.support_vectors_, *est._kernel_params(), out=out[:, 1:])
    return out[0] if single else out


def validate_xy(X, y, estimator=None):
    """Validate training data: finite float64, at least 2 samples, y 1-D or 2-D.

    With ``estimator`` given, scikit-learn's ``validate_data`` also records ``n_features_in_``
    (and ``feature_names_in_`` for data frames) on it.

    Returns
    -------
    X : ndarray of shape (N, d)
    y : ndarray of shape (N,) or (N, k), float64

    Examples
    --------
    >>> X, y = validate_xy([[0.0], [1.0]], [1, 2])
    >>> X.shape, y.dtype
    ((2, 1), dtype('float64'))
    """
    check_same_length(X, y)
    kwargs = dict(dtype=np.float64, multi_output=True, y_numeric=True, ensure_min_samples=2)
    if estimator is None:
        X, y = check_X_y(X, y, **kwargs)
    else:
        X, y = validate_data(estimator, X, y, **kwargs)
    y = np.asarray(y, dtype=np.float64)
    if y.ndim == 2 and y.shape[1] == 0:
        raise ValueError(f"y must have at least one output column, got y.shape={y.shape}")
    return X, y


def solve_kkt(G, Y):
    """Solve the LS-SVM KKT system from the lower triangle of A = Omega + I/C.

    Parameters
    ----------
    G : ndarray of shape (N, N), C-ordered
        Lower triangle holds A (as returned by :func:`~auvtrack.learning.kernels.gram_lower`).
        It is overwritten by the Cholesky factor.
    Y : ndarray of shape (N, k)
        Targets, one column per output.

    Returns
    -------
    b : ndarray of shape (k,)
        Bias.
    alpha : ndarray of shape (N, k)
        Lagrange multipliers (support values).
    factor : tuple
        ``(c, lower)`` for :func:`scipy.linalg.cho_solve`; ``c`` is ``G.T``.
    nu : ndarray of shape (N,)
        A^{-1} 1.
    s : float
        Schur complement 1^T A^{-1} 1 (> 0).

    Examples
    --------
    >>> import numpy as np
    >>> from auvtrack.learning.kernels import gram_lower
    >>> X = np.array([[0.0], [1.0], [2.0]]); Y = np.array([[1.0], [2.0], [3.0]])
    >>> b, alpha, _, _, _ = solve_kkt(gram_lower(X, ridge=1.0), Y)
    >>> bool(abs(alpha.sum()) < 1e-12)  # first KKT row: 1^T alpha = 0
    True
    """
    n, k = Y.shape
    # G is C-ordered with A in its lower triangle, so G.T is Fortran-ordered with A in its upper
    # triangle: LAPACK factorises it in place, without the transposing copy f2py would make.
    try:
        c, lower = cho_factor(G.T, lower=False, overwrite_a=True, check_finite=False)
    except LinAlgError as exc:
        raise ValueError(
            "Omega + I/C is not numerically positive definite; increase 1/C (smaller C) or "
            f"check the kernel parameters ({exc})"
        ) from exc
    rhs = np.empty((n, k + 1), order="F")
    rhs[:, :k] = Y
    rhs[:, k] = 1.0
    sol = cho_solve((c, lower), rhs, overwrite_b=True, check_finite=False)
    eta, nu = sol[:, :k], sol[:, k].copy()
    s = float(nu.sum())
    b = eta.sum(axis=0) / s
    alpha = eta - np.outer(nu, b)
    return b, alpha, (c, lower), nu, s


def diag_inverse_from_factor(factor):
    """Diagonal of A^{-1} from the upper Cholesky factor A = U^T U, in O(N^3 / 3).

    diag(A^{-1})_i = ||row i of U^{-1}||^2 since A^{-1} = U^{-1} U^{-T}. The factor's strict
    lower triangle must be zero (the layout :func:`solve_kkt` produces).

    Examples
    --------
    >>> import numpy as np
    >>> from scipy.linalg import cho_factor
    >>> A = np.array([[4.0, 1.0], [1.0, 3.0]])
    >>> c = cho_factor(np.triu(A), lower=False)
    >>> np.allclose(diag_inverse_from_factor(c), np.diag(np.linalg.inv(A)))
    True
    """
    c, lower = factor
    inv, info = dtrtri(c, lower=int(lower))
    if info != 0:
        raise ValueError(f"Cholesky factor is singular (dtrtri info={info})")
    # Lower: A = L L^T, A^{-1} = L^{-T} L^{-1}, so the diagonal holds squared column norms.
    return np.einsum("ij,ij->j" if lower else "ij,ij->i", inv, inv)


class LSSVR(RegressorMixin, BaseEstimator):
    """Least-squares support vector regression, paper eq. (14)-(20).

    Parameters
    ----------
    C : float, default=1.0
        Regularisation (the paper's gamma in eq. 17, C in eq. 15), > 0. Larger C fits the data
        more closely. Dimensionless; the fit does not change when y is rescaled.
    sigma : float, default=1.0
        RBF width (the paper's delta in eq. 19) in the units of the inputs, > 0. Used by the RBF
        kernel only.
    kernel : {"rbf", "linear", "poly"}, default="rbf"
        K(x, z) = exp(-||x - z||^2 / (2 sigma^2)), <x, z>, or (<x, z> + coef0)^degree.
    degree : int, default=3
        Degree of the polynomial kernel.
    coef0 : float, default=1.0
        Offset of the polynomial kernel (>= 0).

    Attributes
    ----------
    support_vectors_ : ndarray of shape (N, d)
        Training inputs x_i (every sample is a support vector in an LS-SVM).
    alpha_ : ndarray of shape (N,) or (N, k)
        Support values alpha_i; 2-D when y was 2-D.
    intercept_ : float or ndarray of shape (k,)
        Bias b.
    weights_ : ndarray of shape (N + 1,) or (N + 1, k)
        W = [b, alpha_1, ..., alpha_N] of eq. (20), so that ``predict(X) ==
        kernel_vector(X) @ weights_``.
    n_features_in_ : int
        Number of input features d.

    Notes
    -----
    ``fit`` costs one Cholesky factorisation of an N x N matrix (N^3 / 3 flops) and keeps the
    factor (N^2 doubles) for :meth:`loo_residuals`. Several outputs share the factorisation.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.linspace(0.0, 1.0, 30)[:, None]
    >>> model = LSSVR(C=100.0, sigma=0.2).fit(X, np.sin(2 * np.pi * X[:, 0]))
    >>> bool(np.abs(model.predict(X) - np.sin(2 * np.pi * X[:, 0])).max() < 0.05)
    True
    """

    def __init__(self, C=1.0, sigma=1.0, kernel="rbf", degree=3, coef0=1.0):
        self.C = C
        self.sigma = sigma
        self.kernel = kernel
        self.degree = degree
        self.coef0 = coef0

    def _kernel_params(self):
        return check_kernel_params(self.kernel, self.sigma, self.degree, self.coef0)

    def fit(self, X, y):
        """Fit the LS-SVM by solving the KKT system (eq. 17).

        Parameters
        ----------
        X : array_like of shape (N, d)
            Training inputs, finite, N >= 2.
        y : array_like of shape (N,) or (N, k)
            Targets; k outputs share one factorisation.

        Returns
        -------
        self : LSSVR

        Examples
        --------
        >>> LSSVR(C=10.0).fit([[0.0], [1.0], [2.0]], [0.0, 1.0, 4.0]).alpha_.shape
        (3,)
        """
        C = check_positive(self.C, "C")
        kernel, sigma, degree, coef0 = self._kernel_params()
        X, y = validate_xy(X, y, estimator=self)
        Y = y[:, None] if y.ndim == 1 else y
        with blas_threads_for(X.shape[0]):
            G = gram_lower(X, kernel, sigma, degree, coef0, ridge=1.0 / C)
            b, alpha, factor, nu, s = solve_kkt(G, Y)

        # validate_data hands back the caller's own array when it is already float64; copy it so
        # that later changes to that array cannot move the fitted model's centres.
        self.support_vectors_ = X.copy()
        if y.ndim == 1:
            self.alpha_ = alpha[:, 0]
            self.intercept_ = float(b[0])
            self.weights_ = np.concatenate(([b[0]], alpha[:, 0]))
        else:
            self.alpha_ = alpha
            self.intercept_ = b
            self.weights_ = np.vstack((b[None, :], alpha))
        # Private state for loo_residuals(); not part of the fitted model's description.
        self._factor = factor
        self._nu = nu
        self._schur = s
        self._loo_diag = None
        return self

    def kernel_vector(self, x):
        """beta(x) = [1, K(x_1, x), ..., K(x_N, x)] of eq. (20).

        Parameters
        ----------
        x : array_like of shape (d,) or (n, d)
            One sample or a batch.

        Returns
        -------
        ndarray of shape (N + 1,) for one sample, (n, N + 1) for a batch

        Examples
        --------
        >>> m = LSSVR().fit([[0.0], [1.0]], [0.0, 1.0])
        >>> m.kernel_vector([0.0]).shape, m.kernel_vector([[0.0], [1.0], [2.0]]).shape
        ((3,), (3, 3))
        """
        return bias_kernel_vector(self, x)

    def predict(self, X):
        """Predict with eq. (18): y(x) = sum_i alpha_i K(x_i, x) + b.

        Parameters
        ----------
        X : array_like of shape (n, d)

        Returns
        -------
        ndarray of shape (n,) or (n, k)

        Examples
        --------
        >>> m = LSSVR(C=1e6, sigma=1.0).fit([[0.0], [1.0], [2.0]], [0.0, 1.0, 4.0])
        >>> [round(float(v), 3) for v in m.predict([[1.0]])]
        [1.0]
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64)
        kernel, sigma, degree, coef0 = self._kernel_params()
        sv = self.support_vectors_
        out = np.empty((X.shape[0],) + self.alpha_.shape[1:])
        rows = max(1, _PREDICT_ROWS_ELEMENTS // max(sv.shape[0], 1))
        for i0 in range(0, X.shape[0], rows):
            K = kernel_matrix(X[i0 : i0 + rows], sv, kernel, sigma, degree, coef0)
            out[i0 : i0 + rows] = K @ self.alpha_ + self.intercept_
        return out

    def loo_residuals(self):
        """Exact leave-one-out residuals y_i - f^{(-i)}(x_i), without refitting.

        Uses the closed form of Cawley & Talbot (2004), r_i = alpha_i / (H^{-1})_{ii}, with H
        the full (N+1) x (N+1) KKT matrix and i running over the alpha rows. By the block
        inverse of the bordered matrix, that block of H^{-1} is A^{-1} - nu nu^T / s, so only
        diag(A^{-1}) is needed; it comes from the kept Cholesky factor (one triangular inverse,
        O(N^3 / 3), computed on the first call and cached).

        Returns
        -------
        ndarray of shape (N,) or (N, k)
            Same shape as ``alpha_``.

        Examples
        --------
        >>> import numpy as np
        >>> X = np.linspace(0.0, 1.0, 20)[:, None]
        >>> m = LSSVR(C=10.0, sigma=0.3).fit(X, X[:, 0] ** 2)
        >>> m.loo_residuals().shape
        (20,)
        """
        check_is_fitted(self)
        if self._loo_diag is None:
            diag = diag_inverse_from_factor(self._factor)
            self._loo_diag = diag - self._nu**2 / self._schur
        h = self._loo_diag
        return self.alpha_ / (h if self.alpha_.ndim == 1 else h[:, None])

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        tags.input_tags.sparse = False
        return tags
