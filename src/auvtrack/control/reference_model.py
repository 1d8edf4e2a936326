"""Second-order reference model (paper eq. 3) and the Lyapunov matrix of the error dynamics."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np
import scipy.linalg

from auvtrack._jit import jit


def _gain(name: str, value: float) -> float:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if value <= 0:
        raise ValueError(f"{name} must be > 0 for a Hurwitz A = [[0, 1], [-K_p, -K_D]], "
                         f"got {value!r}")
    return float(value)


@dataclass(frozen=True)
class ChannelGains:
    """Gains of one channel. By Theorem 1 the PD gains equal the reference model's:
    K_p = K_m1, K_D = K_m2.

    ``natural_frequency`` [rad/s] and ``damping_ratio`` give K_m1 = w^2, K_m2 = 2 zeta w.

    Attributes
    ----------
    k_p : float
        The proportional gain K_p = K_m1 [1/s^2] (on the arc-length error [m] in the speed
        channel, on the heading error [rad] in the heading channel).
    k_d : float
        The derivative gain K_D = K_m2 [1/s].

    Examples
    --------
    >>> g = ChannelGains.from_frequency(2.0, 1.0)
    >>> g.k_p, g.k_d
    (4.0, 4.0)
    """

    k_p: float
    k_d: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "k_p", _gain("k_p", self.k_p))
        object.__setattr__(self, "k_d", _gain("k_d", self.k_d))

    @classmethod
    def from_frequency(cls, natural_frequency: float, damping_ratio: float = 1.0) -> ChannelGains:
        w = _gain("natural_frequency", natural_frequency)
        z = _gain("damping_ratio", damping_ratio)
        return cls(w * w, 2.0 * z * w)

    @property
    def a_matrix(self) -> np.ndarray:
        """A of the error dynamics E' = A E + B (v_ad + Delta), E = [e, e']."""
        return np.array([[0.0, 1.0], [-self.k_p, -self.k_d]])


def lyapunov_p(gains: ChannelGains, q: np.ndarray | None = None) -> np.ndarray:
    """P solving P A + A^T P = -Q (paper eq. 11), Q = I by default.

    SciPy's ``solve_continuous_lyapunov(a, q)`` solves a X + X a^H = q, so it is called with
    a = A^T and q = -Q. (The paper's closed form, eq. 12, is misprinted; see
    ``docs/theory.md``, sec. 6.)

    Examples
    --------
    >>> g = ChannelGains(4.0, 4.0)
    >>> P = lyapunov_p(g)
    >>> bool(np.allclose(P @ g.a_matrix + g.a_matrix.T @ P, -np.eye(2)))
    True
    """
    a = gains.a_matrix
    q = np.eye(2) if q is None else np.asarray(q, dtype=float)
    p = scipy.linalg.solve_continuous_lyapunov(a.T, -q)
    return 0.5 * (p + p.T)


def lyapunov_p_closed_form(gains: ChannelGains) -> np.ndarray:
    """The corrected closed form of P for Q = I (docs/theory.md, sec. 5)."""
    kp, kd = gains.k_p, gains.k_d
    return np.array([[kd / (2 * kp) + (kp + 1) / (2 * kd), 1 / (2 * kp)],
                     [1 / (2 * kp), (1 + 1 / kp) / (2 * kd)]])


@dataclass(frozen=True)
class ReferenceModel:
    """x_m'' = -K_m1 x_m - K_m2 x_m' + K_m1 r (paper eq. 3), discretised exactly for a
    zero-order-held input r at period ``period`` [s].

    ``step(xm, r, hedge)`` advances one period; ``hedge`` (pseudo-control hedging) subtracts
    the part of the pseudo-control the plant could not receive.
    """

    gains: ChannelGains
    period: float
    _phi: np.ndarray = field(init=False, repr=False)
    _gam: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not (isinstance(self.period, (int, float)) and math.isfinite(self.period)
                and self.period > 0):
            raise ValueError(f"period must be > 0, got {self.period!r}")
        a = self.gains.a_matrix
        m = np.zeros((3, 3))
        m[:2, :2] = a
        m[1, 2] = 1.0  # input enters the acceleration
        e = scipy.linalg.expm(m * self.period)
        object.__setattr__(self, "_phi", e[:2, :2].copy())
        object.__setattr__(self, "_gam", e[:2, 2].copy())

    @cached_property
    def record(self) -> RefModelRecord:
        """The kernels' typed record: the gains and the discretisation Phi, Gamma."""
        p, g = self._phi, self._gam
        return RefModelRecord(kp=float(self.gains.k_p), kd=float(self.gains.k_d),
                              p00=float(p[0, 0]), p01=float(p[0, 1]), p10=float(p[1, 0]),
                              p11=float(p[1, 1]), g0=float(g[0]), g1=float(g[1]))

    def step(self, xm: tuple[float, float], r: float, hedge: float = 0.0) -> tuple[float, float]:
        """x_m at the next sample for input r (and hedge) held over the period."""
        a, b = ref_step(self.record, float(xm[0]), float(xm[1]), float(r), float(hedge))
        return float(a), float(b)

    def shaped_input(self, y: float, yd: float, ydd: float) -> float:
        """The input r that makes x_m follow a smooth planned y(t) exactly:
        r = y + (K_m2 / K_m1) y' + y'' / K_m1."""
        return float(ref_shaped_input(self.record, float(y), float(yd), float(ydd)))


class RefModelRecord(NamedTuple):
    """A reference model as the kernels read it: K_m1 = ``kp``, K_m2 = ``kd`` and the exact
    discretisation x_m+ = Phi x_m + Gamma (K_m1 r - hedge)."""

    kp: float
    kd: float
    p00: float
    p01: float
    p10: float
    p11: float
    g0: float
    g1: float


@jit
def ref_step(rm, x0, x1, r, hedge):
    """x_m at the next sample for input ``r`` and ``hedge`` held over the period."""
    acc_in = rm.kp * r - hedge
    return (rm.p00 * x0 + rm.p01 * x1 + rm.g0 * acc_in,
            rm.p10 * x0 + rm.p11 * x1 + rm.g1 * acc_in)


@jit
def ref_accel(rm, x0, x1, r, hedge):
    """x_m'' at a sample (the feedforward v_m of eq. 9)."""
    return -rm.kp * x0 - rm.kd * x1 + rm.kp * r - hedge


@jit
def ref_shaped_input(rm, y, yd, ydd):
    """r = y + (K_m2 y' + y'') / K_m1: x_m then follows a smooth y(t) exactly."""
    return y + (rm.kd * yd + ydd) / rm.kp
