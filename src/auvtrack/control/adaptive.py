"""The adaptive LSSVM element (paper eq. 18-23) and its online adaptation laws.

v_ad = W^T beta(x_bar), beta = [1, K(x_1, x_bar), ..., K(x_N, x_bar)], W = [b, alpha_1..alpha_N]
initialised from the offline LSSVM solution, the centres x_i the (scaled) training inputs.
x_bar = [x, x', e, e', v_bar] with v_bar the saturated pseudo-control before v_ad is added.

Sign convention (``docs/theory.md``, sec. 5): e = x - x_m, E = [e, e'],
E' = A E + B (v_ad + Delta); the offline target is -Delta; the paper's law in this convention is

    W' = -gamma * beta * (E^T P B)   if ||E|| > e_0,   W' = 0 otherwise        (eq. 23)

discretised with the controller period (forward Euler).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from auvtrack.control.reference_model import ChannelGains, lyapunov_p


@dataclass(frozen=True)
class LSSVMElement:
    """The kernel network of one channel: centres, width, feature scaling, initial weights.

    Inputs are scaled as (x_bar - feature_mean) / feature_scale before the kernel.
    """

    centres: np.ndarray  # (N, d), scaled
    sigma: float
    feature_mean: np.ndarray  # (d,)
    feature_scale: np.ndarray  # (d,)
    weights0: np.ndarray  # (N + 1,) = [b, alpha]
    v_saturation: float  # |v_bar| limit [channel acceleration units]
    _inv2s2: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        c = np.ascontiguousarray(self.centres, dtype=float)
        if c.ndim != 2 or self.weights0.shape != (c.shape[0] + 1,):
            raise ValueError(f"centres {c.shape} and weights0 {self.weights0.shape} do not match")
        if not (self.sigma > 0 and math.isfinite(self.sigma)):
            raise ValueError(f"sigma must be > 0, got {self.sigma!r}")
        if np.any(~(np.asarray(self.feature_scale) > 0)):
            raise ValueError(f"feature_scale must be > 0, got {self.feature_scale}")
        object.__setattr__(self, "centres", c)
        object.__setattr__(self, "_inv2s2", 1.0 / (2.0 * self.sigma**2))

    @classmethod
    def from_lssvr(cls, model, feature_mean, feature_scale, v_saturation: float) -> LSSVMElement:
        """From a fitted ``auvtrack.learning.LSSVR`` trained on scaled features."""
        if getattr(model, "kernel", "rbf") != "rbf":
            raise ValueError(f"the adaptive element needs an RBF LSSVR, got kernel={model.kernel!r}")
        return cls(centres=np.asarray(model.support_vectors_, dtype=float),
                   sigma=float(model.sigma), feature_mean=np.asarray(feature_mean, dtype=float),
                   feature_scale=np.asarray(feature_scale, dtype=float),
                   weights0=np.asarray(model.weights_, dtype=float).ravel().copy(),
                   v_saturation=float(v_saturation))

    @property
    def n_centres(self) -> int:
        return self.centres.shape[0]

    def saturate(self, v: float) -> float:
        s = self.v_saturation
        return min(max(v, -s), s)

    def beta(self, x_bar: np.ndarray) -> np.ndarray:
        """beta(x_bar) = [1, K(x_1, x_bar), ..., K(x_N, x_bar)] for one raw input (d,)."""
        z = (np.asarray(x_bar, dtype=float) - self.feature_mean) / self.feature_scale
        d2 = np.sum((self.centres - z) ** 2, axis=1)
        out = np.empty(self.n_centres + 1)
        out[0] = 1.0
        np.exp(-d2 * self._inv2s2, out=out[1:])
        return out


# ----- adaptation laws -------------------------------------------------------------------------
@dataclass(frozen=True)
class AdaptationContext:
    """What a law may look at besides W, beta and E."""

    dt: float
    saturated: bool = False


@dataclass(frozen=True)
class PaperLaw:
    """The paper's law (eq. 23) exactly: gradient with a hard dead zone on ||E||.

    Parameters
    ----------
    gamma : float
        Adaptation gain (> 0).
    dead_zone : float
        e_0: no adaptation while ||E|| <= e_0.
    gains : ChannelGains
        K_p, K_D of the channel, for A and P.
    """

    gamma: float
    dead_zone: float
    gains: ChannelGains
    name: str = "paper"
    _pb: tuple[float, float] = field(init=False, repr=False, default=(0.0, 0.0))

    def __post_init__(self) -> None:
        p = lyapunov_p(self.gains)
        object.__setattr__(self, "_pb", (float(p[0, 1]), float(p[1, 1])))
        if not (isinstance(self.gamma, (int, float)) and math.isfinite(self.gamma)
                and self.gamma > 0):
            raise ValueError(f"adaptation.gamma must be > 0, got {self.gamma!r}")
        if not (isinstance(self.dead_zone, (int, float)) and math.isfinite(self.dead_zone)
                and self.dead_zone >= 0):
            raise ValueError(f"adaptation.dead_zone must be >= 0, got {self.dead_zone!r}")

    @property
    def p_matrix(self) -> np.ndarray:
        return lyapunov_p(self.gains)

    def pb(self) -> tuple[float, float]:
        """P B = (P_12, P_22), so that E^T P B = P_12 e + P_22 e'."""
        return self._pb

    def step(self, w: np.ndarray, beta: np.ndarray, e: float, ed: float, w0: np.ndarray,
             ctx: AdaptationContext) -> tuple[np.ndarray, float]:
        """One period of adaptation. Returns (new W, activity in [0, 1])."""
        if math.hypot(e, ed) <= self.dead_zone:
            return w, 0.0
        p12, p22 = self._pb
        s = e * p12 + ed * p22  # E^T P B
        return w - (self.gamma * ctx.dt * s) * beta, 1.0
