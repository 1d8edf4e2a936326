"""Fixed-step integrators for the plant between controller samples."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def rk4_step(f: Callable[[float, np.ndarray, np.ndarray], np.ndarray], t: float, x: np.ndarray,
             u: np.ndarray, h: float) -> np.ndarray:
    """One classical fourth-order Runge–Kutta step of x' = f(t, x, u) with u held constant.

    Examples
    --------
    >>> import numpy as np
    >>> x1 = rk4_step(lambda t, x, u: -x, 0.0, np.array([1.0]), None, 0.1)
    >>> float(x1[0])  # 1 - h + h^2/2 - h^3/6 + h^4/24 at h = 0.1; exp(-0.1) = 0.90483742
    0.9048375
    """
    k1 = f(t, x, u)
    k2 = f(t + 0.5 * h, x + (0.5 * h) * k1, u)
    k3 = f(t + 0.5 * h, x + (0.5 * h) * k2, u)
    k4 = f(t + h, x + h * k3, u)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def integrate_zoh(f, t0: float, x0: np.ndarray, u: np.ndarray, period: float, substeps: int
                  ) -> np.ndarray:
    """Integrate over one controller period with the input held (zero-order hold)."""
    h = period / substeps
    x = x0
    for i in range(substeps):
        x = rk4_step(f, t0 + i * h, x, u, h)
    return x
