"""Choice of the LS-SVM hyper-parameters (C, sigma) by exact leave-one-out or k-fold error.

For one sigma the RBF Gram matrix Omega does not depend on C. One symmetric eigendecomposition
Omega = V diag(lambda) V^T then gives A(C)^{-1} = V diag(1 / (lambda + 1/C)) V^T for every C, and
with it everything the closed-form cross-validation of the LS-SVM needs (Cawley & Talbot 2004;
An, Liu & Venkatesh 2007 for k folds):

* b(C) = 1^T A^{-1} Y / 1^T A^{-1} 1 and alpha(C) = A^{-1} (Y - b 1), from V^T Y and V^T 1;
* the alpha-block of the inverse KKT matrix, H^{-1} = A^{-1} - nu nu^T / s with nu = A^{-1} 1;
* leave-one-out residuals r_i = alpha_i / (H^{-1})_ii, whose diagonal is (V o V) (1/(lambda+1/C));
* k-fold residuals of a held-out fold F, r_F = (H^{-1})_FF^{-1} alpha_F.

So the search costs one O(N^3) eigendecomposition per sigma and O(N^2) per C (LOO), instead of
one O(N^3) factorisation per (sigma, C) pair.
By default (``search="descent"`` on the default widths) only the sigmas on a downhill walk
from the middle of the grid are evaluated.
"""

from __future__ import annotations

import numbers

import numpy as np
import pandas as pd
from scipy.linalg import cho_factor, cho_solve, eigh
from scipy.spatial.distance import pdist
from sklearn.model_selection import KFold

from .kernels import gram_lower
from .lssvr import LSSVR, validate_xy
from .threads import blas_threads_for

__all__ = ["default_Cs", "default_sigmas", "tune"]

# Points used to estimate the median pairwise distance: pdist on 1000 points is 5e5 distances,
# a few milliseconds, and the median of that many is already stable to a few per cent.
_MEDIAN_POINTS = 1000


def median_pairwise_distance(X):
    """Median Euclidean distance between distinct samples [input units].

    For more than 1000 samples an evenly strided subset of 1000 is used (deterministic, no RNG).

    Examples
    --------
    >>> median_pairwise_distance(np.array([[0.0], [1.0], [3.0]]))
    2.0
    """
    X = np.asarray(X, dtype=np.float64)
    if X.shape[0] > _MEDIAN_POINTS:
        X = X[np.linspace(0, X.shape[0] - 1, _MEDIAN_POINTS).astype(int)]
    d = pdist(X)
    return float(np.median(d)) if d.size else 0.0


def default_sigmas(X, n=10):
    """Default RBF widths: ``n`` values log-spaced from 0.05 m to 5 m, m = median distance.

    The median pairwise distance is the natural scale of an RBF kernel ("median heuristic");
    a factor of 20 either side covers kernels from nearly diagonal (interpolating) to nearly
    constant (almost linear) Gram matrices. If all samples coincide, m = 1 is used.

    Examples
    --------
    >>> s = default_sigmas(np.array([[0.0], [1.0], [3.0]]), n=3)
    >>> [round(float(v), 3) for v in s]
    [0.1, 1.0, 10.0]
    """
    m = median_pairwise_distance(X)
    if not m > 0:
        m = 1.0
    return m * np.geomspace(0.05, 5.0, n)


def default_Cs(n=10):
    """Default regularisation grid: ``n`` values log-spaced from 1e-2 to 1e4.

    C multiplies the squared errors in eq. (15), so it is independent of the scale of y; 1e-2
    is a heavily smoothed fit, 1e4 nearly interpolates (and keeps Omega + I/C well enough
    conditioned, cond <= N * 1e4, for an accurate solve).

    Examples
    --------
    >>> default_Cs(3).tolist()
    [0.01, 10.0, 10000.0]
    """
    return np.geomspace(1e-2, 1e4, n)


def _check_grid(values, name):
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(
        arr <= 0
    ):
        raise ValueError(
            f"{name} must be a non-empty 1-D sequence of positive finite numbers, "
            f"got {name}={values!r}"
        )
    return arr


def _check_cv(cv, n_samples):
    if isinstance(cv, str) and cv == "loo":
        return "loo"
    if isinstance(cv, numbers.Integral) and not isinstance(cv, bool) and 2 <= cv <= n_samples:
        return int(cv)
    raise ValueError(
        f"cv must be 'loo' or an integer number of folds in [2, n_samples={n_samples}], "
        f"got cv={cv!r}"
    )


def _eigen_errors(X, Y, sigma, Cs, folds):
    """CV mean squared errors for one sigma and every C, from one eigendecomposition."""
    n, k = Y.shape
    G = gram_lower(X, "rbf", sigma)
    # G.T is Fortran-ordered with Omega in its upper triangle: eigh works on it in place.
    # Divide and conquer ("evd") is the fastest LAPACK driver for all eigenvectors.
    lam, V = eigh(G.T, lower=False, overwrite_a=True, check_finite=False, driver="evd")
    del G
    # Omega is positive semi-definite; eigenvalues a few ulps below zero are rounding, and left
    # negative they could make lambda + 1/C vanish for large C.
    np.maximum(lam, 0.0, out=lam)
    D = 1.0 / (lam[:, None] + 1.0 / Cs[None, :])  # (n, nC): eigenvalues of A(C)^{-1}
    u1 = V.sum(axis=0)  # V^T 1
    UY = V.T @ Y  # (n, k)
    s = (u1**2) @ D  # 1^T A^{-1} 1, (nC,)
    b = ((u1[:, None] * UY).T @ D) / s  # (k, nC)
    nu = V @ (u1[:, None] * D)  # A^{-1} 1, (n, nC)
    eta = (V @ (UY[:, :, None] * D[:, None, :]).reshape(n, -1)).reshape(n, k, -1)
    alpha = eta - nu[:, None, :] * b[None, :, :]  # (n, k, nC)
    if folds is None:
        h = (V * V) @ D - nu**2 / s  # diag of the alpha-block of H^{-1}, (n, nC)
        r = alpha / h[:, None, :]
    else:
        r = np.empty_like(alpha)
        for fold in folds:
            Vf = V[fold]
            for j in range(Cs.size):
                W = Vf * np.sqrt(D[:, j])
                # W @ W.T on the same buffer runs as a symmetric rank-k update (syrk).
                B = W @ W.T - np.outer(nu[fold, j], nu[fold, j]) / s[j]
                # B is a principal block of the (PSD, null vector 1) alpha-block of H^{-1},
                # hence positive definite for any proper subset of the samples.
                factor = cho_factor(B, lower=False, overwrite_a=True, check_finite=False)
                r[fold, :, j] = cho_solve(factor, alpha[fold, :, j], check_finite=False)
    return np.mean(r**2, axis=(0, 1))


def _direct_errors(X, Y, sigma, Cs, folds):
    """Same errors from one Cholesky fit per C (and per fold): the slow reference path."""
    errors = np.empty(Cs.size)
    for j, C in enumerate(Cs):
        if folds is None:
            r = LSSVR(C=float(C), sigma=float(sigma)).fit(X, Y).loo_residuals()
        else:
            r = np.empty_like(Y)
            for fold in folds:
                train = np.setdiff1d(np.arange(X.shape[0]), fold)
                model = LSSVR(C=float(C), sigma=float(sigma)).fit(X[train], Y[train])
                r[fold] = Y[fold] - model.predict(X[fold])
        errors[j] = np.mean(r**2)
    return errors


def tune(X, y, sigmas=None, Cs=None, cv="loo", *, method="eigen", random_state=0,
         search="auto"):
    """Pick (C, sigma) of an RBF :class:`LSSVR` by minimising the cross-validated error.

    Parameters
    ----------
    X : array_like of shape (N, d)
        Training inputs.
    y : array_like of shape (N,) or (N, k)
        Targets.
    sigmas : array_like of float, optional
        RBF widths to try [input units]; default :func:`default_sigmas` (10 values around the
        median pairwise distance).
    Cs : array_like of float, optional
        Regularisation values to try; default :func:`default_Cs` (10 values, 1e-2 to 1e4).
    cv : "loo" or int, default="loo"
        Exact leave-one-out, or k-fold with this many folds (exact too: closed form, no refit).
    method : {"eigen", "direct"}, default="eigen"
        ``"eigen"``: one eigendecomposition per sigma, every C from it (fast). ``"direct"``: one
        Cholesky fit per (sigma, C) (and per fold for k-fold), the reference the fast path is
        tested against.
    random_state : int, RandomState or None, default=0
        Shuffles the k folds (``sklearn.model_selection.KFold``); unused for ``cv="loo"``.
        The default 0 keeps a search reproducible; None draws from NumPy's global RandomState,
        as in scikit-learn.
    search : {"auto", "descent", "grid"}, default="auto"
        ``"grid"``: every sigma. ``"descent"``: a walk on the sorted sigmas from the middle one
        (of the default grid: 0.39 times the median pairwise distance) toward lower error, one
        sigma at a time, stopping where neither neighbour is better. It returns the grid's
        choice whenever the error profile (the best C for each sigma) falls strictly to one
        minimum and rises strictly after it, at no more than 3 + (steps from the middle)
        eigendecompositions instead of one per sigma (3 or 4 of 10 on the ``paper``
        scenario's channels). ``"auto"``: descent on the default sigmas, the whole grid when
        ``sigmas`` is given.

    Returns
    -------
    model : LSSVR
        Refitted on all of (X, y) with the best pair (the first of any ties in table order).
    table : pandas.DataFrame
        One row per evaluated (sigma, C), sigma-major in the order of ``sigmas``, columns
        ``sigma``, ``C`` and ``error``: the mean squared CV residual over samples and outputs
        [units of y squared].

    Notes
    -----
    Cost with ``method="eigen"``: per sigma one Gram matrix and one ``eigh`` (about 9 Cholesky
    factorisations' worth), then O(N^2) per C for LOO; k-fold adds O(N^3 / k) per C.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(-1.0, 1.0, (80, 1))
    >>> y = np.sin(3.0 * X[:, 0]) + 0.05 * rng.standard_normal(80)
    >>> model, table = tune(X, y, search="grid")
    >>> len(table), bool(table["error"].min() < 0.01)
    (100, True)
    >>> quick, part = tune(X, y)  # descent over the default sigmas: fewer rows, same choice here
    >>> len(part) < 100, (quick.C, quick.sigma) == (model.C, model.sigma)
    (True, True)
    """
    X, y = validate_xy(X, y)
    Y = y[:, None] if y.ndim == 1 else y
    if search not in ("auto", "descent", "grid"):
        raise ValueError(f"search must be 'auto', 'descent' or 'grid', got search={search!r}")
    if search == "auto":
        search = "descent" if sigmas is None else "grid"
    sigmas = default_sigmas(X) if sigmas is None else _check_grid(sigmas, "sigmas")
    Cs = default_Cs() if Cs is None else _check_grid(Cs, "Cs")
    cv = _check_cv(cv, X.shape[0])
    if method not in ("eigen", "direct"):
        raise ValueError(f"method must be 'eigen' or 'direct', got method={method!r}")
    folds = None
    if cv != "loo":
        splitter = KFold(n_splits=cv, shuffle=True, random_state=random_state)
        folds = [test for _, test in splitter.split(X)]

    compute = _eigen_errors if method == "eigen" else _direct_errors
    errors = np.full((sigmas.size, Cs.size), np.nan)
    done = np.zeros(sigmas.size, dtype=bool)

    def profile(i):  # best finite CV error of sigma i, computed once
        if not done[i]:
            errors[i] = compute(X, Y, float(sigmas[i]), Cs, folds)
            done[i] = True
        row = errors[i][np.isfinite(errors[i])]
        return float(row.min()) if row.size else np.inf

    with blas_threads_for(X.shape[0]):  # small problems: one BLAS thread
        if search == "grid":
            for i in range(sigmas.size):
                profile(i)
        else:
            order = np.argsort(sigmas, kind="stable")
            at = (sigmas.size - 1) // 2
            while True:  # move to the better neighbour until neither is better
                here = profile(order[at])
                steps = [j for j in (at - 1, at + 1) if 0 <= j < sigmas.size]
                scores = [profile(order[j]) for j in steps]
                if not steps or min(scores) >= here:
                    break
                at = steps[int(np.argmin(scores))]
    sigmas, errors = sigmas[done], errors[done]

    table = pd.DataFrame(
        {
            "sigma": np.repeat(sigmas, Cs.size),
            "C": np.tile(Cs, sigmas.size),
            "error": errors.ravel(),
        }
    )
    # A numerically failed entry (NaN) must never win the search.
    score = np.where(np.isfinite(errors.ravel()), errors.ravel(), np.inf)
    best = int(np.argmin(score))
    model = LSSVR(C=float(table["C"].iloc[best]), sigma=float(table["sigma"].iloc[best]))
    return model.fit(X, y), table
