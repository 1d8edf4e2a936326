"""Fixed-size LS-SVM (Suykens et al., "Least Squares Support Vector Machines", 2002, ch. 6).

For large N the N x N system of the exact LS-SVM is out of reach (N = 100 000 would need 80 GB).
The fixed-size LS-SVM picks m landmark points z_1..z_m, builds the Nystroem feature map

    phi(x) = Lambda^{-1/2} U^T k(x),   k(x) = [K(z_1, x), ..., K(z_m, x)],   K_mm = U Lambda U^T,

whose inner products phi(x)^T phi(x') approximate K(x, x'), and solves the LS-SVM's primal
problem (eq. 15) in those features: min 1/2 ||w||^2 + C/2 sum_i e_i^2 with
e_i = y_i - w^T phi(x_i) - b. That is an (m + 1) x (m + 1) system, accumulated over the data in
chunks, so memory is O(m^2 + chunk * m) and time O(N m^2).

Relation to :class:`~auvtrack.learning.LSSVR`: the dual of this primal problem is the LS-SVM
KKT system with Omega replaced by Phi Phi^T = K_nm K_mm^{-1} K_mn. With every training sample a
landmark (m = N), K_nm = K_mm = Omega, so Phi Phi^T = Omega and the two models coincide up to
rounding (as long as no eigenvalue of K_mm falls below the cut-off described in ``fit``).
"""

from __future__ import annotations

import numbers

import numpy as np
from scipy.linalg import LinAlgError, cho_factor, cho_solve, eigh
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted, validate_data

from .kernels import check_kernel_params, check_positive, kernel_matrix
from .lssvr import bias_kernel_vector, validate_xy

__all__ = ["FixedSizeLSSVR"]

# Rows per chunk when streaming over the data: chunk x m kernel block of about 32 MiB.
_CHUNK_ELEMENTS = 1 << 22


class FixedSizeLSSVR(RegressorMixin, BaseEstimator):
    """Fixed-size (Nystroem) LS-SVM regression for large N.

    Parameters
    ----------
    n_components : int, default=500
        Number of landmarks m, drawn uniformly without replacement from the training samples.
        If it is >= N, every sample is a landmark and the model equals :class:`LSSVR`.
    C : float, default=1.0
        Regularisation, as in :class:`LSSVR`.
    sigma : float, default=1.0
        RBF width [input units], as in :class:`LSSVR`.
    kernel : {"rbf", "linear", "poly"}, default="rbf"
    degree : int, default=3
    coef0 : float, default=1.0
    random_state : int, RandomState or None, default=None
        Draws the landmarks; read only in ``fit`` (``sklearn.utils.check_random_state``).

    Attributes
    ----------
    support_vectors_ : ndarray of shape (m, d)
        The landmarks z_j.
    n_components_ : int
        m actually used (``min(n_components, N)``).
    coef_ : ndarray of shape (r,) or (r, k)
        Primal weights w on the r retained Nystroem features.
    alpha_ : ndarray of shape (m,) or (m, k)
        Equivalent weights on the landmark kernels, so that y(x) = k(x)^T alpha_ + b.
    intercept_ : float or ndarray of shape (k,)
        Bias b.
    weights_ : ndarray of shape (m + 1,) or (m + 1, k)
        [b, alpha_1, ..., alpha_m], with ``predict(X) == kernel_vector(X) @ weights_`` as for
        :class:`LSSVR` (eq. 20 with the landmarks as centres).
    n_features_in_ : int

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(-1.0, 1.0, (5000, 2))
    >>> y = np.sin(2.0 * X[:, 0]) * X[:, 1]
    >>> model = FixedSizeLSSVR(n_components=100, C=100.0, sigma=0.5, random_state=0).fit(X, y)
    >>> bool(np.sqrt(np.mean((model.predict(X) - y) ** 2)) < 1e-2)
    True
    """

    def __init__(
        self,
        n_components=500,
        C=1.0,
        sigma=1.0,
        kernel="rbf",
        degree=3,
        coef0=1.0,
        random_state=None,
    ):
        self.n_components = n_components
        self.C = C
        self.sigma = sigma
        self.kernel = kernel
        self.degree = degree
        self.coef0 = coef0
        self.random_state = random_state

    def _kernel_params(self):
        return check_kernel_params(self.kernel, self.sigma, self.degree, self.coef0)

    def fit(self, X, y):
        """Fit the primal LS-SVM in Nystroem features.

        Landmark eigen-directions with eigenvalue <= m * eps * lambda_max are dropped: they are
        numerically null, and keeping them would divide rounding noise by ~0 in
        Lambda^{-1/2} (the same cut-off as a pseudo-inverse).

        Parameters
        ----------
        X : array_like of shape (N, d)
        y : array_like of shape (N,) or (N, k)

        Returns
        -------
        self : FixedSizeLSSVR

        Examples
        --------
        >>> FixedSizeLSSVR(n_components=2).fit([[0.0], [1.0], [2.0]], [0.0, 1.0, 4.0]).alpha_.shape
        (2,)
        """
        n_comp = self.n_components
        if isinstance(n_comp, bool) or not isinstance(n_comp, numbers.Integral) or n_comp < 1:
            raise ValueError(
                f"n_components must be an integer >= 1, got n_components={n_comp!r}"
            )
        C = check_positive(self.C, "C")
        kernel, sigma, degree, coef0 = self._kernel_params()
        X, y = validate_xy(X, y, estimator=self)
        Y = y[:, None] if y.ndim == 1 else y
        n, k = Y.shape
        m = min(int(n_comp), n)
        if m < n:
            rng = check_random_state(self.random_state)
            landmarks = X[np.sort(rng.choice(n, size=m, replace=False))]
        else:
            landmarks = X.copy()  # never alias the caller's array (see LSSVR.fit)
        kp = (kernel, sigma, degree, coef0)

        lam, U = eigh(kernel_matrix(landmarks, None, *kp), check_finite=False)
        keep = lam > m * np.finfo(float).eps * max(lam[-1], 0.0)
        if not np.any(keep):
            raise ValueError("the landmark kernel matrix is numerically zero; check sigma/kernel")
        T = U[:, keep] / np.sqrt(lam[keep])  # phi(x) = T^T k(x)
        r = T.shape[1]

        # Normal equations of the primal problem, bordered by the bias:
        #   [Phi^T Phi + I/C, Phi^T 1] [w]   [Phi^T Y]
        #   [1^T Phi,          N     ] [b] = [1^T Y  ]
        gram = np.zeros((r, r))
        p = np.zeros(r)
        rhs = np.zeros((r, k))
        rows = max(1, _CHUNK_ELEMENTS // m)
        for i0 in range(0, n, rows):
            Phi = kernel_matrix(X[i0 : i0 + rows], landmarks, *kp) @ T
            gram += Phi.T @ Phi
            p += Phi.sum(axis=0)
            rhs += Phi.T @ Y[i0 : i0 + rows]
        gram[np.diag_indices(r)] += 1.0 / C
        try:
            factor = cho_factor(gram, lower=False, overwrite_a=True, check_finite=False)
        except LinAlgError as exc:  # pragma: no cover - I/C > 0 keeps it definite
            raise ValueError(f"primal normal equations are not positive definite ({exc})") from exc
        sol = cho_solve(factor, np.column_stack((rhs, p)), check_finite=False)
        w1, w2 = sol[:, :k], sol[:, k]
        # Schur complement of the bias row, as in the exact solver.
        s = n - p @ w2
        b = (Y.sum(axis=0) - p @ w1) / s
        w = w1 - np.outer(w2, b)
        alpha = T @ w

        self.support_vectors_ = landmarks
        self.n_components_ = m
        if y.ndim == 1:
            self.coef_, self.alpha_, self.intercept_ = w[:, 0], alpha[:, 0], float(b[0])
            self.weights_ = np.concatenate(([b[0]], alpha[:, 0]))
        else:
            self.coef_, self.alpha_, self.intercept_ = w, alpha, b
            self.weights_ = np.vstack((b[None, :], alpha))
        return self

    def kernel_vector(self, x):
        """beta(x) = [1, K(z_1, x), ..., K(z_m, x)] over the landmarks.

        Parameters
        ----------
        x : array_like of shape (d,) or (n, d)

        Returns
        -------
        ndarray of shape (m + 1,) or (n, m + 1)

        Examples
        --------
        >>> m = FixedSizeLSSVR(n_components=2, random_state=0).fit([[0.0], [1.0], [2.0]], [0, 1, 4])
        >>> m.kernel_vector([0.5]).shape
        (3,)
        """
        return bias_kernel_vector(self, x)

    def predict(self, X):
        """Predict y(x) = sum_j alpha_j K(z_j, x) + b, in chunks of rows.

        Parameters
        ----------
        X : array_like of shape (n, d)

        Returns
        -------
        ndarray of shape (n,) or (n, k)

        Examples
        --------
        >>> m = FixedSizeLSSVR(n_components=3, C=1e6).fit([[0.0], [1.0], [2.0]], [0.0, 1.0, 4.0])
        >>> [round(float(v), 3) for v in m.predict([[1.0]])]
        [1.0]
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64)
        kp = self._kernel_params()
        out = np.empty((X.shape[0],) + self.alpha_.shape[1:])
        rows = max(1, _CHUNK_ELEMENTS // self.support_vectors_.shape[0])
        for i0 in range(0, X.shape[0], rows):
            K = kernel_matrix(X[i0 : i0 + rows], self.support_vectors_, *kp)
            out[i0 : i0 + rows] = K @ self.alpha_ + self.intercept_
        return out

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        tags.input_tags.sparse = False
        return tags
