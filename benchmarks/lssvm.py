"""Benchmark of the LS-SVM solver and tuner against scikit-learn, measured side by side.

Run from the repository root::

    python benchmarks/lssvm.py            # table
    python benchmarks/lssvm.py --json     # one JSON object

Fit times (minimum over ``--repeats`` runs, same data, same RBF kernel, C = 10, sigma = 0.5):

* ``LSSVR``: auvtrack's solver (Gram lower triangle, Cholesky, two right-hand sides, Schur).
* ``KernelRidge``: ``sklearn.kernel_ridge.KernelRidge(alpha=1/C, gamma=1/(2 sigma^2))``; it has
  no bias term, so it solves a slightly different problem of the same size and kind.
* ``dense KKT``: build the full (N+1) x (N+1) KKT matrix and ``np.linalg.solve`` it (LU).
* ``cho_factor``: a bare ``scipy.linalg.cho_factor`` of an N x N SPD matrix (prepared, Fortran
  ordered, outside the timer; ``overwrite_a=True, check_finite=False``): the floor for any
  Cholesky-based solver.

Then ``tune`` over the default 10 sigma x 10 C grid at N = 2000 (LOO, and 5-fold), against
``GridSearchCV`` over ``KernelRidge`` on the same grid (alpha = 1/C, gamma = 1/(2 sigma^2),
5-fold; y centred inside each fold by ``TransformedTargetRegressor`` because KernelRidge has no
intercept), with the test MSE of each chosen model on 2000 held-out samples.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

import numpy as np
import scipy
import scipy.linalg
import sklearn
from sklearn.compose import TransformedTargetRegressor
from sklearn.kernel_ridge import KernelRidge
from sklearn.model_selection import GridSearchCV
from sklearn.preprocessing import StandardScaler
from threadpoolctl import threadpool_limits

from auvtrack.learning import LSSVR, tune
from auvtrack.learning.kernels import kernel_matrix
from auvtrack.learning.tuning import default_Cs, default_sigmas

C_BENCH = 10.0
SIGMA_BENCH = 0.5


def make_data(n, seed):
    """Smooth 3-D test function plus noise; X in [-1, 1]^3."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (n, 3))
    y = np.sin(2.0 * X[:, 0]) * np.cos(1.5 * X[:, 1]) + 0.5 * X[:, 2] ** 2 + 1.0
    return X, y + 0.1 * rng.standard_normal(n)


def best_times(cases, repeats):
    """Minimum wall time of each case over ``repeats`` rounds.

    ``cases`` maps a name to ``(fn, setup)``; ``fn(setup())`` is timed, ``setup`` (may be None)
    is not. The rounds are interleaved (every case once per round), so that a burst of load
    from other processes on a shared machine hits all cases alike instead of one of them.
    Returns ``(times, results)`` dictionaries keyed by case name.
    """
    times = {name: [] for name in cases}
    results = {}
    for _ in range(repeats):
        for name, (fn, setup) in cases.items():
            arg = setup() if setup is not None else None
            t0 = time.perf_counter()
            results[name] = fn(arg)
            times[name].append(time.perf_counter() - t0)
            del arg
    return {name: min(ts) for name, ts in times.items()}, results


def warm_up_memory(n):
    """Touch an n x n float64 array a few times before timing anything.

    On a fresh virtual machine the first touch of memory the guest has never used costs up to
    ten times more than later touches (the host backs the pages lazily); without this the first
    round of the largest size would measure the hypervisor, not the solver.
    """
    for _ in range(3):
        a = np.ones((n, n))
        del a


def dense_kkt_fit(X, y, C, sigma):
    n = X.shape[0]
    H = np.empty((n + 1, n + 1))
    H[0, 0] = 0.0
    H[0, 1:] = 1.0
    H[1:, 0] = 1.0
    kernel_matrix(X, X, "rbf", sigma, out=H[1:, 1:])
    H[1:, 1:][np.diag_indices(n)] += 1.0 / C
    return np.linalg.solve(H, np.concatenate(([0.0], y)))


def bench_fit(n, repeats, seed=0):
    X, y = make_data(n, seed)
    spd = kernel_matrix(X, X, "rbf", SIGMA_BENCH)
    spd[np.diag_indices(n)] += 1.0 / C_BENCH
    kr = KernelRidge(alpha=1.0 / C_BENCH, kernel="rbf", gamma=0.5 / SIGMA_BENCH**2)
    cases = {
        "lssvr": (lambda _: LSSVR(C=C_BENCH, sigma=SIGMA_BENCH).fit(X, y), None),
        "kernel_ridge": (lambda _: kr.fit(X, y), None),
        "dense_kkt": (lambda _: dense_kkt_fit(X, y, C_BENCH, SIGMA_BENCH), None),
        "cho_factor": (
            lambda a: scipy.linalg.cho_factor(a, overwrite_a=True, check_finite=False),
            lambda: np.asfortranarray(spd),
        ),
    }
    t, res = best_times(cases, repeats)
    model, w_dense = res["lssvr"], res["dense_kkt"]
    # Guard against timing the wrong thing: the fast solver must agree with the dense solve.
    agree = float(np.max(np.abs(model.weights_ - w_dense)) / np.max(np.abs(w_dense)))
    return {
        "n": n,
        "lssvr_s": t["lssvr"],
        "kernel_ridge_s": t["kernel_ridge"],
        "dense_kkt_s": t["dense_kkt"],
        "cho_factor_s": t["cho_factor"],
        "lssvr_over_kernel_ridge": t["lssvr"] / t["kernel_ridge"],
        "lssvr_over_cho_factor": t["lssvr"] / t["cho_factor"],
        "weights_rel_diff_vs_dense": agree,
    }


def bench_tune(n, repeats, seed=1):
    X, y = make_data(n, seed)
    X_test, y_test = make_data(2000, seed + 100)
    sigmas, Cs = default_sigmas(X), default_Cs()

    def mse(model):
        return float(np.mean((model.predict(X_test) - y_test) ** 2))

    t, _ = best_times({"loo": (lambda _: tune(X, y, sigmas, Cs, cv="loo"), None)}, repeats)
    t_loo = t["loo"]
    m_loo, _ = tune(X, y, sigmas, Cs, cv="loo")
    # The 5-fold search and GridSearchCV take long; one run each.
    t0 = time.perf_counter()
    m_k5, _ = tune(X, y, sigmas, Cs, cv=5)
    t_k5 = time.perf_counter() - t0
    grid = GridSearchCV(
        TransformedTargetRegressor(
            regressor=KernelRidge(kernel="rbf"), transformer=StandardScaler(with_std=False)
        ),
        {"regressor__alpha": list(1.0 / Cs), "regressor__gamma": list(0.5 / sigmas**2)},
        cv=5,
        scoring="neg_mean_squared_error",
    )
    t0 = time.perf_counter()
    grid.fit(X, y)
    t_gs = time.perf_counter() - t0
    best = grid.best_params_
    return {
        "n": n,
        "grid": f"{sigmas.size} sigma x {Cs.size} C",
        "tune_loo_s": t_loo,
        "tune_loo_test_mse": mse(m_loo),
        "tune_loo_C": m_loo.C,
        "tune_loo_sigma": m_loo.sigma,
        "tune_5fold_s": t_k5,
        "tune_5fold_test_mse": mse(m_k5),
        "gridsearch_kernel_ridge_s": t_gs,
        "gridsearch_kernel_ridge_test_mse": mse(grid.best_estimator_),
        "gridsearch_C": 1.0 / best["regressor__alpha"],
        "gridsearch_sigma": float(np.sqrt(0.5 / best["regressor__gamma"])),
        "test_noise_variance": 0.01,
        "tune_over_gridsearch_test_mse": mse(m_loo) / mse(grid.best_estimator_),
    }


def environment():
    try:
        from threadpoolctl import threadpool_info

        blas = [
            f"{i.get('internal_api')} {i.get('version')} threads={i.get('num_threads')}"
            for i in threadpool_info()
            if i.get("user_api") == "blas"
        ]
    except ImportError:  # pragma: no cover - threadpoolctl comes with scikit-learn
        blas = []
    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "sklearn": sklearn.__version__,
        "cpus": os.cpu_count(),
        "blas": blas,
        "load_average_1min": os.getloadavg()[0],
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--sizes", type=int, nargs="+", default=[300, 2000, 8000])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--tune-n", type=int, default=2000)
    parser.add_argument("--skip-tune", action="store_true")
    parser.add_argument("--threads", type=int, default=None, help="limit BLAS threads")
    args = parser.parse_args(argv)

    if args.threads is not None:
        # Applies to every method alike; useful on a shared machine, where a second BLAS thread
        # that waits for a busy core can make small and medium problems many times slower.
        threadpool_limits(limits=args.threads, user_api="blas")
    env = environment()
    env["blas_threads_limit"] = args.threads
    warm_up_memory(max(args.sizes))
    fits = []
    for n in args.sizes:
        fits.append(bench_fit(n, args.repeats))
        if not args.json:
            print(f"  measured N={n}", file=sys.stderr, flush=True)
    tuned = None if args.skip_tune else bench_tune(args.tune_n, args.repeats)
    env["load_average_1min_end"] = os.getloadavg()[0]

    targets = {}
    big = [f for f in fits if f["n"] == 8000]
    if big:
        targets["N=8000 LSSVR <= 0.8 x KernelRidge"] = big[0]["lssvr_over_kernel_ridge"] <= 0.8
        targets["N=8000 LSSVR <= 1.4 x cho_factor"] = big[0]["lssvr_over_cho_factor"] <= 1.4
    if tuned is not None:
        targets["tune 10x10 at N=2000 <= 10 s"] = tuned["tune_loo_s"] <= 10.0
        # "No worse" up to 0.1 %: when both searches pick the same (C, sigma), the models differ
        # only by LSSVR's bias versus KernelRidge on centred y, a difference in the 4th digit.
        targets["tune test MSE <= 1.001 x GridSearchCV(KernelRidge)'s"] = (
            tuned["tune_loo_test_mse"] <= 1.001 * tuned["gridsearch_kernel_ridge_test_mse"]
        )

    if args.json:
        print(json.dumps({"environment": env, "fit": fits, "tune": tuned, "targets": targets}))
        return 0

    print(
        f"auvtrack LSSVM benchmark: Python {env['python']}, numpy {env['numpy']}, "
        f"scipy {env['scipy']}, scikit-learn {env['sklearn']}, {env['cpus']} CPUs, "
        f"{'; '.join(env['blas'])}; load average "
        f"{env['load_average_1min']:.2f} -> {env['load_average_1min_end']:.2f}"
    )
    print(
        f"fit times [s], minimum of {args.repeats}; RBF C={C_BENCH}, sigma={SIGMA_BENCH}, "
        "X ~ U[-1,1]^3"
    )
    header = (
        f"{'N':>6} {'LSSVR':>9} {'KernelRidge':>12} {'dense KKT':>10} {'cho_factor':>11} "
        f"{'LSSVR/KR':>9} {'LSSVR/chol':>11} {'|dW|/|W|':>9}"
    )
    print(header)
    for f in fits:
        print(
            f"{f['n']:>6} {f['lssvr_s']:>9.4f} {f['kernel_ridge_s']:>12.4f} "
            f"{f['dense_kkt_s']:>10.4f} {f['cho_factor_s']:>11.4f} "
            f"{f['lssvr_over_kernel_ridge']:>9.2f} {f['lssvr_over_cho_factor']:>11.2f} "
            f"{f['weights_rel_diff_vs_dense']:>9.1e}"
        )
    if tuned is not None:
        print(f"\ntune at N={tuned['n']} over {tuned['grid']} (test MSE on 2000 held-out samples,")
        print(f"noise variance {tuned['test_noise_variance']}):")
        print(f"{'method':<34} {'time [s]':>9} {'test MSE':>10} {'C':>10} {'sigma':>8}")
        print(
            f"{f'tune, LOO (min of {args.repeats})':<34} {tuned['tune_loo_s']:>9.2f} "
            f"{tuned['tune_loo_test_mse']:>10.6g} {tuned['tune_loo_C']:>10.4g} "
            f"{tuned['tune_loo_sigma']:>8.4g}"
        )
        print(
            f"{'tune, 5-fold':<34} {tuned['tune_5fold_s']:>9.2f} "
            f"{tuned['tune_5fold_test_mse']:>10.6g}"
        )
        print(
            f"{'GridSearchCV(KernelRidge), 5-fold':<34} "
            f"{tuned['gridsearch_kernel_ridge_s']:>9.2f} "
            f"{tuned['gridsearch_kernel_ridge_test_mse']:>10.6g} "
            f"{tuned['gridsearch_C']:>10.4g} {tuned['gridsearch_sigma']:>8.4g}"
        )
    if tuned is not None:
        print(
            "test MSE ratio tune(LOO) / GridSearchCV: "
            f"{tuned['tune_over_gridsearch_test_mse']:.6f}"
        )
    print("\ntargets:")
    for name, ok in targets.items():
        print(f"  {'met   ' if ok else 'MISSED'} {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
