"""Mercer kernels of the LS-SVM (paper eq. 18-19) and the Gram-matrix builders behind the solver.

Three kernels are provided, with the conventions of LS-SVMlab (Suykens et al.):

* ``"rbf"``: K(x, z) = exp(-||x - z||^2 / (2 sigma^2)), paper eq. (19) with sigma = delta;
* ``"linear"``: K(x, z) = <x, z>;
* ``"poly"``: K(x, z) = (<x, z> + coef0)^degree.

``sigma`` is used by the RBF kernel only. Distances are in the units of the inputs, so ``sigma``
carries the same unit as a feature (after whatever scaling the caller applied).
"""

from __future__ import annotations

import numbers

import numpy as np

__all__ = ["KERNELS", "kernel_matrix", "linear_kernel", "poly_kernel", "rbf_kernel"]

KERNELS = ("rbf", "linear", "poly")

# Rows per block when a Gram matrix is built block by block: the scratch block (rows x N doubles)
# then stays around a few MiB, so the clip/exp passes run from cache instead of main memory.
_BLOCK_ELEMENTS = 1 << 19


def check_kernel_params(kernel, sigma, degree, coef0):
    """Validate kernel hyper-parameters; raise ValueError naming the bad one.

    Parameters
    ----------
    kernel : str
        One of ``"rbf"``, ``"linear"``, ``"poly"``.
    sigma : float
        RBF width [same unit as the inputs], must be finite and > 0 (checked for every kernel,
        so that a typo is never silently ignored).
    degree : int
        Polynomial degree, an integer >= 1.
    coef0 : float
        Polynomial offset, finite; >= 0 for ``"poly"`` so that the kernel stays positive
        semi-definite.

    Returns
    -------
    tuple
        ``(kernel, float(sigma), int(degree), float(coef0))``.

    Examples
    --------
    >>> check_kernel_params("rbf", 0.5, 3, 1.0)
    ('rbf', 0.5, 3, 1.0)
    """
    if not isinstance(kernel, str) or kernel not in KERNELS:
        raise ValueError(f"kernel must be one of {KERNELS}, got kernel={kernel!r}")
    sigma = check_positive(sigma, "sigma")
    if (
        isinstance(degree, bool)
        or not isinstance(degree, numbers.Integral)
        or degree < 1
    ):
        raise ValueError(f"degree must be an integer >= 1, got degree={degree!r}")
    if isinstance(coef0, bool) or not isinstance(coef0, numbers.Real) or not np.isfinite(coef0):
        raise ValueError(f"coef0 must be a finite real number, got coef0={coef0!r}")
    if kernel == "poly" and coef0 < 0:
        # (x.z + c)^d is a sum of PSD kernels only for c >= 0; a negative offset can make
        # Omega + I/C indefinite and the Cholesky factorisation meaningless.
        raise ValueError(f"coef0 must be >= 0 for the 'poly' kernel, got coef0={coef0!r}")
    return kernel, sigma, int(degree), float(coef0)


def check_positive(value, name):
    """Return ``float(value)`` if it is a finite real number > 0, else raise ValueError.

    Parameters
    ----------
    value : object
        The value to check.
    name : str
        Parameter name used in the error message.

    Returns
    -------
    float

    Examples
    --------
    >>> check_positive(2, "C")
    2.0
    """
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not np.isfinite(value)
        or value <= 0
    ):
        raise ValueError(f"{name} must be a positive finite number, got {name}={value!r}")
    return float(value)


def _rbf_factors(X, Z, sigma):
    """Augmented factors P, Q with P @ Q.T = -||x - z||^2 / (2 sigma^2).

    Both sets are shifted by the mean of ``Z``; the RBF kernel is translation invariant, and the
    shift keeps ||x||^2 small so that the expanded distance loses fewer digits to cancellation.
    Folding the two squared norms into extra columns lets one BLAS product produce the whole
    exponent, instead of one product plus two broadcast passes over an N x M array.
    """
    gamma = 0.5 / sigma**2
    shift = Z.mean(axis=0)
    Xc = X - shift
    Zc = Xc if Z is X else Z - shift
    nx = np.einsum("ij,ij->i", Xc, Xc)
    nz = nx if Zc is Xc else np.einsum("ij,ij->i", Zc, Zc)
    root = np.sqrt(2.0 * gamma)
    P = np.empty((X.shape[0], X.shape[1] + 2))
    P[:, :-2] = root * Xc
    P[:, -2] = -gamma * nx
    P[:, -1] = 1.0
    Q = np.empty((Z.shape[0], Z.shape[1] + 2))
    Q[:, :-2] = root * Zc
    Q[:, -2] = 1.0
    Q[:, -1] = -gamma * nz
    return P, Q


def _finish_block(block, kernel, degree, coef0, out):
    """Turn a block of products into kernel values, writing into ``out`` (may alias block)."""
    if kernel == "rbf":
        # Rounding can push the exponent of two (nearly) equal points slightly above 0.
        np.minimum(block, 0.0, out=block)
        np.exp(block, out=out)
    elif kernel == "poly":
        block += coef0
        np.power(block, degree, out=out)
    elif out is not block:
        out[...] = block


def kernel_matrix(X, Z=None, kernel="rbf", sigma=1.0, degree=3, coef0=1.0, out=None):
    """Kernel matrix K[i, j] = K(X[i], Z[j]).

    Parameters
    ----------
    X : ndarray of shape (n, d)
        First set of points (float64, finite; not validated here, this is the inner loop).
    Z : ndarray of shape (m, d) or None
        Second set; ``None`` means ``X``.
    kernel : {"rbf", "linear", "poly"}
        Kernel name, see the module docstring.
    sigma : float
        RBF width [input units].
    degree : int
        Polynomial degree.
    coef0 : float
        Polynomial offset.
    out : ndarray of shape (n, m), optional
        Array (may be a strided view with a contiguous last axis) to write the result into.

    Returns
    -------
    ndarray of shape (n, m)

    Examples
    --------
    >>> import numpy as np
    >>> X = np.array([[0.0], [1.0]])
    >>> np.round(kernel_matrix(X, sigma=1.0), 4)
    array([[1.    , 0.6065],
           [0.6065, 1.    ]])
    """
    if Z is None:
        Z = X
    if out is None:
        out = np.empty((X.shape[0], Z.shape[0]))
    if kernel == "rbf":
        P, Q = _rbf_factors(X, Z, sigma)
    else:
        P, Q = X, Z
    if out.flags.c_contiguous:
        np.matmul(P, Q.T, out=out)
        _finish_block(out, kernel, degree, coef0, out)
    else:
        block = P @ Q.T
        _finish_block(block, kernel, degree, coef0, out)
    return out


def gram_lower(X, kernel="rbf", sigma=1.0, degree=3, coef0=1.0, ridge=0.0):
    """Lower triangle of the Gram matrix Omega + ridge * I, built in place, block by block.

    Only the lower triangle (diagonal included) is computed; the strict upper triangle is zero.
    LAPACK's Cholesky (potrf) and symmetric eigensolvers (syevd) read one triangle only, so the
    other half of the kernel evaluations would be wasted work.

    Parameters
    ----------
    X : ndarray of shape (N, d)
        Training inputs (float64, finite).
    kernel, sigma, degree, coef0
        Kernel and its parameters, see :func:`kernel_matrix`.
    ridge : float
        Added to the diagonal (the LS-SVM's 1/C).

    Returns
    -------
    ndarray of shape (N, N), C-ordered
        ``G`` with ``np.tril(G) == np.tril(Omega + ridge * I)`` and zeros above the diagonal.
        ``G.T`` is then a Fortran-ordered array whose *upper* triangle holds the matrix, which is
        what the LAPACK wrappers can use without a copy.

    Examples
    --------
    >>> import numpy as np
    >>> G = gram_lower(np.array([[0.0], [1.0]]), ridge=0.5)
    >>> np.round(G, 4)
    array([[1.5   , 0.    ],
           [0.6065, 1.5   ]])
    """
    n = X.shape[0]
    # np.zeros is a lazily zeroed allocation for large arrays, so the untouched upper triangle
    # costs no memory traffic, yet holds defined values (no uninitialised garbage).
    G = np.zeros((n, n))
    if kernel == "rbf":
        P, Q = _rbf_factors(X, X, sigma)
    else:
        P, Q = X, X
    rows = max(1, min(n, _BLOCK_ELEMENTS // max(n, 1)))
    scratch = np.empty(rows * n)
    # Lower-triangular ones: multiplying the block's diagonal square by it zeroes that square's
    # upper half (exact: x * 1 = x), much cheaper than fancy indexing with triu_indices.
    tri = np.tri(rows)
    for i0 in range(0, n, rows):
        i1 = min(n, i0 + rows)
        block = scratch[: (i1 - i0) * i1].reshape(i1 - i0, i1)
        np.matmul(P[i0:i1], Q[:i1].T, out=block)
        _finish_block(block, kernel, degree, coef0, G[i0:i1, :i1])
        # The square at the block's diagonal also got its upper half; keep that half zero so the
        # array is exactly "lower triangle, zeros above" (the factor inherits that layout).
        square = G[i0:i1, i0:i1]
        np.multiply(square, tri[: i1 - i0, : i1 - i0], out=square)
    diag = np.einsum("ii->i", G)
    if kernel == "rbf":
        # Exact: K(x, x) = 1; rounding in the expanded distance would otherwise leave 1 - 1e-16.
        diag[...] = 1.0
    diag += ridge
    return G


def rbf_kernel(X, Z=None, sigma=1.0):
    """Gaussian RBF kernel exp(-||x - z||^2 / (2 sigma^2)) (paper eq. 19).

    Parameters
    ----------
    X : array_like of shape (n, d)
    Z : array_like of shape (m, d), optional
    sigma : float
        Width delta [input units], > 0.

    Returns
    -------
    ndarray of shape (n, m)

    Examples
    --------
    >>> float(rbf_kernel([[0.0, 0.0]], [[3.0, 4.0]], sigma=5.0)[0, 0])  # exp(-25/50)
    0.6065306597126334
    """
    X, Z = _as_pair(X, Z)
    return kernel_matrix(X, Z, "rbf", check_positive(sigma, "sigma"))


def linear_kernel(X, Z=None):
    """Linear kernel <x, z>.

    Examples
    --------
    >>> float(linear_kernel([[1.0, 2.0]], [[3.0, 4.0]])[0, 0])
    11.0
    """
    X, Z = _as_pair(X, Z)
    return kernel_matrix(X, Z, "linear")


def poly_kernel(X, Z=None, degree=3, coef0=1.0):
    """Polynomial kernel (<x, z> + coef0)^degree.

    Examples
    --------
    >>> float(poly_kernel([[1.0, 2.0]], [[3.0, 4.0]], degree=2, coef0=1.0)[0, 0])
    144.0
    """
    X, Z = _as_pair(X, Z)
    _, _, degree, coef0 = check_kernel_params("poly", 1.0, degree, coef0)
    return kernel_matrix(X, Z, "poly", degree=degree, coef0=coef0)


def _as_pair(X, Z):
    X = np.atleast_2d(np.asarray(X, dtype=np.float64))
    Z = X if Z is None else np.atleast_2d(np.asarray(Z, dtype=np.float64))
    if X.shape[1] != Z.shape[1]:
        raise ValueError(
            f"X and Z must have the same number of features, got X.shape={X.shape}, "
            f"Z.shape={Z.shape}"
        )
    return X, Z
