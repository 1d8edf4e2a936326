"""Small LS-SVM problems run on one BLAS thread; large ones keep the process's setting."""

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

from auvtrack.learning import tuning
from auvtrack.learning.threads import SMALL_PROBLEM_SAMPLES, blas_threads_for


def blas_threads():
    return {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}


def test_limit_applies_to_small_problems_only():
    with threadpool_limits(2, user_api="blas"):
        outside = blas_threads()
        assert outside == {2}
        with blas_threads_for(300):
            assert blas_threads() == {1}
        assert blas_threads() == outside  # restored
        with blas_threads_for(SMALL_PROBLEM_SAMPLES + 1):
            assert blas_threads() == outside


def test_tune_searches_on_one_thread(monkeypatch):
    seen = []
    real = tuning._eigen_errors

    def spy(*args):
        seen.append(blas_threads())
        return real(*args)

    monkeypatch.setattr(tuning, "_eigen_errors", spy)
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (40, 2))
    with threadpool_limits(2, user_api="blas"):
        tuning.tune(X, X[:, 0] ** 2, sigmas=[0.5, 1.0], Cs=[1.0, 10.0])
    assert seen == [{1}, {1}]
