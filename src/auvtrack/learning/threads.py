"""BLAS threads for the dense linear algebra of an LS-SVM fit: one for a small problem.

A 300-sample fit (the offline training of a scenario) is a few milliseconds of work per
factorisation; spread over all BLAS threads it gains nothing, and beside other busy processes
the threads' spin-waiting makes it many times slower (measured: one 300x300 ``eigh`` took
0.07-0.3 s instead of 0.015 s). One thread also gives the same rounding in every process, so a
single run reproduces a campaign run (whose workers run single-threaded) bit for bit. Large
fits, above :data:`SMALL_PROBLEM_SAMPLES`, keep all cores.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

__all__ = ["SMALL_PROBLEM_SAMPLES", "blas_threads_for"]

#: Up to this many samples a fit runs on one BLAS thread (an N x N factorisation of 2000 is
#: ~0.1 s on one core, where threads start to pay off).
SMALL_PROBLEM_SAMPLES = 2000

_controller = None


@contextlib.contextmanager
def blas_threads_for(n_samples: int) -> Iterator[None]:
    """Limit BLAS to one thread inside the block when ``n_samples`` is small.

    Parameters
    ----------
    n_samples : int
        Size of the dense problem (number of training samples).

    Examples
    --------
    >>> import numpy as np
    >>> with blas_threads_for(300):
    ...     float(np.linalg.eigh(np.eye(3))[0].sum())
    3.0
    """
    global _controller
    if n_samples > SMALL_PROBLEM_SAMPLES:
        yield
        return
    if _controller is None:  # inspecting the loaded libraries costs ~0.5 ms: once per process
        from threadpoolctl import ThreadpoolController

        _controller = ThreadpoolController()
    with _controller.limit(limits=1, user_api="blas"):
        yield
